"""Figures drawn from records: what is plotted, not how it looks."""
import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from porosph.report.plotting import settling_figure  # noqa: E402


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


def _rec(v, growth, e_diss, R_p=0.06):
    from porosph.sph import diagnostics as dg
    m_t, m_p = dg.sphere_mass(0.10, 0.35), dg.sphere_mass(R_p, 0.35)
    return dict(name=f"r{v}", scenario=dict(phi=0.35, R_t=0.10, R_p=R_p, v=v), growth=growth,
                neutral=False, m1=m_t, m_t=m_t, m_p=m_p, E_diss=e_diss, E_init=1.0,
                phi_largest=0.4, wall_s=1.0, t_stop=0.1, stop_reason="decided")


def test_energy_fraction_figure_draws_every_tier_with_its_marker():
    from porosph.report.plotting import TIER_MARKERS, energy_fraction_figure
    base = [dict(growth=_rec(10.0, True, 0.5), fragmentation=_rec(12.0, False, 0.4))]
    x2 = dict(tier="x2", spacing_mm=5.2, physics_version=3,
              pairs=[dict(growth=_rec(11.0, True, 0.6), fragmentation=None)])
    fig = energy_fraction_figure(base, series=[x2], tier_label="x4")
    ax = fig.axes[0]
    pts = [ln for ln in ax.get_lines() if len(ln.get_xdata())]
    squares = [ln for ln in pts if ln.get_marker() == "s"]
    assert len(squares) == 2  # growth and fragmentation at the base tier
    tier_pts = [ln for ln in pts if ln.get_marker() == TIER_MARKERS["x2"]]
    assert len(tier_pts) == 1 and tier_pts[0].get_xdata()[0] > 6.0  # shifted right
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "porosph x4" in labels and "porosph x2 (5.2 mm, v3)" in labels


def test_outcome_map_draws_the_paper_and_each_tier():
    from porosph.report.plotting import TIER_MARKERS, outcome_map_figure
    row = dict(phi=0.35, v_ms=12.0, published=False, published_neutral=False, ours=True,
               ours_neutral=False)
    fine = dict(row, ours=False)
    fig = outcome_map_figure([row], series=[dict(tier="x2", spacing_mm=5.2,
                                                 physics_version=3, rows=[fine])])
    pts = [ln for ln in fig.axes[0].get_lines() if len(ln.get_xdata())
           and ln.get_linestyle() == "None"]
    by_marker = {ln.get_marker(): ln for ln in pts}
    assert by_marker["s"].get_mfc() == "tab:red"  # the paper: loss, filled
    assert by_marker["o"].get_color() == "tab:green"  # ours at the base tier: gain
    assert by_marker[TIER_MARKERS["x2"]].get_color() == "tab:red"  # x2: loss
    assert by_marker[TIER_MARKERS["x2"]].get_xdata()[0] > by_marker["o"].get_xdata()[0]


def test_captions_are_numbered_and_name_every_tier(capsys):
    from porosph.report.book import Figures, tiers_text
    figs = Figures()
    summary = dict(tier="x4", spacing_mm=10.4, physics_version=3)
    series = [dict(tier="x2", spacing_mm=5.2, physics_version=3, configs=[{}, {}], runs=9),
              dict(tier="a1", spacing_mm=2.6, physics_version=2, rows=[{}])]
    text = tiers_text(summary, series)
    assert text == ("ours at x4 (10.4 mm, v3, open markers); further tiers: "
                    "x2 (5.2 mm, v3, 2 configurations, 9 runs); a1 (2.6 mm, v2, 1 table row)")
    assert figs.caption("a").startswith("**Figure 1.**")
    assert figs.caption("b") == "**Figure 2.** b"
    assert "**Figure 2.** b" in capsys.readouterr().out


def test_a_caption_is_shown_once_and_a_table_id_is_stable():
    """A caption as a cell's last value adds no second, raw output; a table's HTML is the
    same on every execution (no random id), and differs when its content does."""
    import pandas as pd
    from IPython.core.interactiveshell import InteractiveShell

    from porosph.report.book import Figures, table
    shell = InteractiveShell.instance()
    fmt = shell.display_formatter.format(Figures().caption("x"))
    assert fmt == ({}, {})  # _ipython_display_ handled it: no text/plain repr
    df = pd.DataFrame(dict(a=[1.0, 2.0], b=["x", "y"]))
    assert table(df).to_html() == table(df.copy()).to_html()
    assert table(df).to_html() != table(df.assign(a=[1.0, 3.0])).to_html()


def test_tables_use_words_units_symbols_and_readable_numbers():
    from porosph.report.book import cell, header, table
    assert header("wall_run_median_s") == "wall run median (s)"
    assert header("spacing_mm") == "spacing (mm)"
    assert header("v_th") == "v_th (m/s)" and header("phi") == "φ"
    assert header("mean_abs_error") == "mean |error|"
    assert header("Courant factor") == "Courant factor"  # already a reader's name
    assert cell(1e-5, 3) == "1.00e-05"  # not 0.000
    assert cell(12.25, 2) == "12.25" and cell(None, 2) == "—" and cell(float("nan"), 2) == "—"
    assert cell("19.63 +- 0.29", 2) == "19.63 ± 0.29"
    html = table([dict(v_th=19.63, kinetic_fraction=1e-5, ours="1 +- 2")], digits=2).to_html()
    assert "v_th (m/s)" in html and "1.00e-05" in html and "1 ± 2" in html
    assert "kinetic_fraction" not in html


def test_timestep_figure_has_one_panel_per_family():
    import matplotlib
    matplotlib.use("Agg")
    from porosph.report.plotting import timestep_figure
    rows = [dict(family=f"f{k}", rule=rule, cfl=c, v_grow=10.0 + k, v_frag=10.5 + k,
                 v_th=10.25 + k, err=0.25, bracket="bracket", frozen_as=[5] if c == 0.2 else [])
            for k in range(5) for rule in ("paper", "radial") for c in (0.2, 0.3)]
    fig = timestep_figure(rows)
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in shown] == [f"f{k}" for k in range(5)]
    assert fig.get_size_inches()[0] < 12  # at most three panels side by side


def test_tornado_draws_each_variants_shift_and_the_gap_to_the_paper():
    import pytest
    from porosph.replication.published import Bracket
    from porosph.report.plotting import tornado_figure
    rows = [dict(family="A", variant="frozen (v5)", v_th=18.0, err=0.5, dv_th=0.0),
            dict(family="A", variant="h1.0", v_th=16.0, err=0.5, dv_th=-2.0),
            dict(family="A", variant="av_support", v_th=None, err=None, dv_th=None,
                 v_grow=19.0, v_frag=None),
            dict(family="B", variant="frozen (v5)", v_th=10.0, err=0.25, dv_th=0.0)]
    fig = tornado_figure(rows, {"A": Bracket(10.0, 11.0), "B": Bracket(12.0, 12.5)})
    a, b = fig.axes
    bars = [p for p in a.patches if p.get_height() < 1.0 and p.get_width() != 0]
    assert [round(p.get_width(), 6) for p in bars if p.get_y() > -1][:1] == [-2.0]
    span = [p for p in a.patches if p.get_alpha() == 0.25][0]  # the gap: 10.5 - 18 +- 0.5
    x0, w = span.get_x(), span.get_width()
    assert (x0, x0 + w) == (pytest.approx(-8.0), pytest.approx(-7.0))
    assert [t.get_text() for t in a.get_yticklabels()] == ["h1.0", "av_support"]
    assert a.get_xlim()[1] > 1.0  # the one-sided point (grows at 19.0: +1.0) is on the axes


def test_smoothing_length_figure_has_a_panel_per_family_and_a_point_per_threshold():
    import matplotlib
    matplotlib.use("Agg")
    from porosph.replication.published import Bracket
    from porosph.report.plotting import smoothing_length_figure
    rows = [dict(family=f, spacing_mm=dx, h_factor=hf, h_mm=hf * dx, v_th=v, err=0.5)
            for f, dx, hf, v in (("A", 7.8, 1.2, 18.0), ("A", 5.2, 1.5, 16.0),
                                 ("B", 7.8, 1.0, 9.0))]
    fig = smoothing_length_figure(rows, {"A": Bracket(10.0, 11.0)})
    axes = [a for a in fig.axes if a.get_visible()]
    assert [a.get_title() for a in axes] == ["A", "B"]
    assert len(axes[0].containers) == 2 and len(axes[1].containers) == 1  # error bars
    assert len(axes[0].patches) == 1  # the paper's band
    assert axes[0].get_xlabel() == "smoothing length h [mm]"
