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
    monkeypatch.setattr(ps, "_bracket", lambda t, c, recs=None: table.get(
        (t, tuple(c)), Bracket(None, None)))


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


def test_a_q2_seed_comes_from_the_finest_full_3d_tier_both_have(monkeypatch):
    c, ref = (0.35, 0.10, 0.10), ps.REFERENCE
    table = {("q2", ref): Bracket(13.5, 14.5), ("x4", ref): Bracket(21.0, 22.0),
             ("x4", c): Bracket(11.5, 12.5), ("x3", c): Bracket(10.0, 11.0)}
    _brackets(monkeypatch, table)
    got = ps.seed(c, "q2")  # x3 lacks the reference: 12 x 14 / 21.5 = 7.81
    assert (got.v_grow, got.v_frag) == (7.31, 8.31)
    table[("x3", ref)] = Bracket(20.5, 21.5)
    got = ps.seed(c, "q2")  # 10.5 x 14 / 21 = 7.0
    assert (got.v_grow, got.v_frag) == (6.5, 7.5)


def test_seed_falls_back_to_the_papers_bracket(monkeypatch):
    _brackets(monkeypatch, {})
    assert ps.seed((0.35, 0.08, 0.06)).describe() == "10.5 +- 0.5"
    assert ps.seed((0.35, 0.08, 0.06), "q2").describe() == "10.5 +- 0.5"


def test_a_rung_outside_the_campaign_is_refused():
    with pytest.raises(ValueError, match="tier='x1' is unknown"):
        ps.seed(ps.REFERENCE, "x1")
    with pytest.raises(ValueError, match="tier='q3' is unknown"):
        ps.run_campaign(rungs=("q2", "q3"), progress=False)


def test_a_bracket_already_bisected_elsewhere_is_not_run_again(monkeypatch):
    import porosph.replication.runs as runs
    monkeypatch.setattr(runs, "bisect_threshold", lambda *a, **k: pytest.fail("ran"))
    _brackets(monkeypatch, {("q2", ps.REFERENCE): Bracket(13.9, 14.4)})
    got = ps.bisect(ps.REFERENCE, "q2")
    assert (got["v_th"], got["runs"], got["converged"]) == (14.15, [], True)


def test_the_campaign_climbs_the_coarser_rung_for_every_job_first(monkeypatch):
    asked = []
    monkeypatch.setattr(ps, "bisect", lambda c, t, threads=1: asked.append((t, c)) or {})
    ps.run_campaign(ps.JOBS[:2], progress=False)
    assert asked == [("q2", ps.JOBS[0][1]), ("q2", ps.JOBS[1][1]),
                     ("q1", ps.JOBS[0][1]), ("q1", ps.JOBS[1][1])]


def test_the_ladder_names_each_configurations_finest_two_sided_tier(monkeypatch):
    c = (0.35, 0.10, 0.10)
    _brackets(monkeypatch, {("x4", c): Bracket(11.875, 12.5), ("x3", c): Bracket(10.0, 11.0),
                            ("q2", c): Bracket(7.0, None)})
    row, = ps.ladder([("projectile size", c)])
    assert (row["x4"], row["q2"], row["q1"]) == ("12.19 +- 0.31", "> 7", "-")
    assert (row["finest"], row["paper"], row["config"]) == ("x3", "8.75 +- 1.25",
                                                            "10cm-10cm-35%")


def test_the_campaigns_decided_runs_retire_their_unfinished_records(tmp_path, monkeypatch):
    from dataclasses import asdict

    from porosph import io
    from porosph.replication.published import Scenario
    from porosph.replication.records import record_path, results_root, unfinished_root
    monkeypatch.setenv("POROSPH_DATA", str(tmp_path))
    done, open_ = (Scenario(0.35, 0.06, 0.06, v, anchor="centred") for v in (8.0, 9.0))
    for sc in (done, open_):
        io.write_json_atomic(record_path(sc, ps.TIER, unfinished_root(), ps.VERSION),
                             dict(status="unfinished", t_stop=0.03, scenario=asdict(sc)))
    io.write_json_atomic(record_path(done, ps.TIER, results_root(), ps.VERSION),
                         dict(status="ok", growth=True, m1=1.6, m_t=0.9, m_p=0.9,
                              E_init=1.0, E_diss=0.5, scenario=asdict(done)))
    assert ps.remove_superseded() == [record_path(done, ps.TIER, unfinished_root(),
                                                  ps.VERSION)]
    assert record_path(open_, ps.TIER, unfinished_root(), ps.VERSION).exists()
