"""The 2.6 mm campaign's run control: jobs checked first, seeds from the records."""
import pytest

from porosph.replication import paper_spacing as ps
from porosph.replication.published import Bracket


def test_a_configuration_outside_the_campaign_is_refused_before_any_run(monkeypatch):
    import porosph.replication.runs as runs
    monkeypatch.setattr(runs, "bisect_threshold", lambda *a, **k: pytest.fail("ran"))
    with pytest.raises(ValueError, match="not a job of the paper-spacing campaign"):
        ps.run_campaign([ps.JOBS[0], ("typo", (0.35, 0.10, 0.07))], progress=False)


def _brackets(monkeypatch, table):
    monkeypatch.setattr(ps, "load_records", lambda t, physics_version=None: t)
    monkeypatch.setattr(ps, "_centred", lambda recs, c: table.get((recs, tuple(c)),
                                                                 Bracket(None, None)))


def test_seed_prefers_the_configurations_own_runs(monkeypatch):
    c = (0.35, 0.10, 0.10)
    _brackets(monkeypatch, {("q1", c): Bracket(None, 9.0)})
    assert ps.seed(c) == Bracket(8.0, 9.0)
    _brackets(monkeypatch, {("q1", c): Bracket(8.0, 9.0)})
    assert ps.seed(c) == Bracket(8.0, 9.0)


def test_seed_scales_the_coarser_threshold_by_the_reference_ratio(monkeypatch):
    c, ref = (0.35, 0.10, 0.10), ps.REFERENCE
    _brackets(monkeypatch, {("q1", ref): Bracket(11.0, 12.0), ("q2", ref): Bracket(13.5, 14.5),
                            ("q2", c): Bracket(9.5, 10.5)})
    got = ps.seed(c)  # 10 x 11.5 / 14 = 8.21
    assert (got.v_grow, got.v_frag) == (7.71, 8.71)


def test_seed_falls_back_to_the_papers_bracket(monkeypatch):
    _brackets(monkeypatch, {})
    assert ps.seed((0.35, 0.08, 0.06)).describe() == "10.5 +- 0.5"
