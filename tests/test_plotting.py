"""Figures drawn from records: what is plotted, not how it looks."""
import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from porosph.plotting import settling_figure  # noqa: E402


def test_settling_figure_scales_by_e_init_and_marks_outcomes():
    grow = dict(growth=True, E_init=2.0, history=dict(t=[0.01, 0.02], E_kin_cm=[1.0, 1e-5]))
    frag = dict(growth=False, E_init=4.0, history=dict(t=[0.01, 0.02], E_kin_cm=[2.0, 0.4]))
    fig = settling_figure([("g", grow, "C0"), ("f", frag, "C1")], rule_fraction=1e-5)
    lines = {ln.get_label(): ln for ln in fig.axes[0].get_lines()}
    np.testing.assert_allclose(lines["g"].get_ydata(), [0.5, 5e-6])
    np.testing.assert_allclose(lines["f"].get_ydata(), [0.5, 0.1])
    assert lines["g"].get_linestyle() == "-" and lines["f"].get_linestyle() == "--"
    crosses = [ln for ln in fig.axes[0].get_lines() if ln.get_marker() == "x"]
    assert len(crosses) == 1 and crosses[0].get_xydata().tolist() == [[0.02, 0.1]]
    assert fig.axes[0].get_yscale() == "log"
    assert not [ln for ln in fig.axes[0].get_lines() if ln.get_marker() == "o"]
    assert any(np.allclose(ln.get_ydata(), 1e-5) for ln in fig.axes[0].get_lines()
               if ln.get_label().startswith("growth rule"))


def test_settling_figure_draws_an_unfinished_run_without_an_outcome():
    # a stopped, undecided run has no 'growth': drawn dotted, its last point circled
    open_run = dict(status="unfinished", E_init=10.0,
                    history=dict(t=[0.01, 0.02, 0.03], E_kin_cm=[5.0, 0.1, 0.2]))
    fig = settling_figure([("u", open_run, "C2")])
    lines = {ln.get_label(): ln for ln in fig.axes[0].get_lines()}
    np.testing.assert_allclose(lines["u"].get_ydata(), [0.5, 0.01, 0.02])
    assert lines["u"].get_linestyle() == ":"
    circles = [ln for ln in fig.axes[0].get_lines() if ln.get_marker() == "o"]
    assert len(circles) == 1 and circles[0].get_xydata().tolist() == [[0.03, 0.02]]
    assert not [ln for ln in fig.axes[0].get_lines() if ln.get_marker() == "x"]
