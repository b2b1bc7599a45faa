"""The speed-candidate study's run control: the scene set is the frozen version's runs
either side of each threshold, candidates are valid settings, the table compares each
scene with its frozen run."""
import pytest

from porosph.physics import frozen_settings
from porosph.replication import speed_candidates as sc
from porosph.replication.published import Scenario


def _rec(v, growth, m1, steps=100, wall=2.0, phi=0.25):
    return dict(status="ok", growth=growth, m1=m1, m_t=1.0, steps=steps, wall_s=wall,
                t_decided=0.1, scenario=dict(phi=phi, R_t=0.10, R_p=0.06, v=v))


def test_every_candidate_is_a_valid_setting_of_the_base_version():
    for name, over in sc.CANDIDATES.items():
        frozen_settings(sc.BASE_VERSION, **over)
    with pytest.raises(ValueError, match="candidate='fast'.*valid"):
        sc.run_candidate("fast")


def test_scene_set_takes_the_runs_either_side_of_each_threshold(monkeypatch):
    import porosph.replication.timestep as ts
    recs = {Scenario(0.25, 0.10, 0.06, v): _rec(v, g, 1.2 if g else 0.8)
            for v, g in ((16.5, True), (17.5, True), (18.5, False), (19.5, False))}
    monkeypatch.setattr(ts, "version_records", lambda tier, version: recs)
    got = [(s.v, r["growth"]) for s, r in sc.scene_set()]
    assert got == [(17.5, True), (18.5, False)]


def test_table_flags_a_changed_outcome(monkeypatch):
    ref_g, ref_f = _rec(17.5, True, 1.2), _rec(18.5, False, 0.8)
    monkeypatch.setattr(sc, "scene_set", lambda tier=sc.TIER: [
        (Scenario(0.25, 0.10, 0.06, 17.5), ref_g), (Scenario(0.25, 0.10, 0.06, 18.5), ref_f)])
    import porosph.replication.records as records
    mine = {Scenario(0.25, 0.10, 0.06, 17.5): _rec(17.5, False, 0.9, steps=90, wall=1.5)}
    monkeypatch.setattr(records, "load_records", lambda *a, **k: mine)
    (row,) = sc.table("correction_lag")
    assert row["same_outcome"] is False and row["outcome"] == "fragmentation"
    assert row["m1_frozen"] == 1.2 and row["m1"] == 0.9
    assert row["ms_frozen"] == pytest.approx(20.0) and row["ms"] == pytest.approx(1500 / 90)


def _bench(**ratios):
    return [dict(candidate=k, ratio=v) for k, v in ratios.items()]


def test_a_candidate_that_is_not_faster_is_rejected_before_its_error_runs(monkeypatch):
    monkeypatch.setattr(sc, "table", lambda name, tier=sc.TIER: [])
    monkeypatch.setattr(sc, "scene_set", lambda tier=sc.TIER: [None] * 4)
    # every benchmark run that timed the candidate counts: mean of 0.90 and 1.02 is 0.96,
    # above the 0.95 a candidate must reach
    d = sc.decision("skin_0.2", bench=_bench(frozen=1.0) + [
        dict(candidate="skin_0.2", ratio=0.90), dict(candidate="skin_0.2", ratio=1.02)])
    assert d["decision"] == ("rejected: not measurably faster (0.96x the frozen ms/step, "
                             "mean of 2 benchmark runs)") and d["timing_runs"] == 2
    assert sc.decision("skin_0.05", bench=[])["decision"] == "pending: no cost measured"
    faster = _bench(**{"skin_0.05": 0.8})
    assert sc.decision("skin_0.05", bench=faster)["decision"] == "pending: 0 of 4 scenes run"


def test_a_faster_candidate_is_rejected_by_a_changed_outcome_and_kept_otherwise(monkeypatch):
    monkeypatch.setattr(sc, "scene_set", lambda tier=sc.TIER: [None] * 2)
    rows = [dict(same_outcome=True), dict(same_outcome=False)]
    monkeypatch.setattr(sc, "table", lambda name, tier=sc.TIER: rows)
    bench = _bench(correction_lag=0.81)
    assert sc.decision("correction_lag", bench=bench)["decision"] == \
        "rejected: 1 of 2 outcomes change"
    rows[1] = dict(same_outcome=True)
    d = sc.decision("correction_lag", bench=bench)
    assert d["decision"].startswith("keeps every outcome") and d["outcomes_changed"] == 0


def test_the_noise_floor_reruns_the_scene_set_on_a_jittered_lattice(monkeypatch):
    """Each scene again under the frozen setting with the lattice moved by NOISE_JITTER of
    the spacing (a run already recorded is not repeated), and the table compares each
    jittered run with the frozen run of its unjittered scene."""
    import porosph.replication.records as records
    import porosph.replication.runs as runs
    near, far = Scenario(0.25, 0.10, 0.06, 17.5), Scenario(0.25, 0.10, 0.06, 18.5)
    ref = {near: _rec(17.5, True, 1.04), far: _rec(18.5, False, 0.99)}
    monkeypatch.setattr(sc, "scene_set", lambda tier=sc.TIER: list(ref.items()))
    jit = Scenario(0.25, 0.10, 0.06, 17.5, jitter=sc.NOISE_JITTER)
    have = {jit: _rec(17.5, False, 0.95), near: _rec(17.5, True, 1.2)}  # near: not jittered
    monkeypatch.setattr(records, "load_records", lambda *a, **k: have)
    ran = []
    monkeypatch.setattr(runs, "run_scenario", lambda s, tier, root, threads, **kw: ran.append(
        (s, kw["physics_version"])) or _rec(s.v, False, 0.9))
    sc.run_noise_floor()
    assert ran == [(Scenario(0.25, 0.10, 0.06, 18.5, jitter=1e-6), sc.BASE_VERSION)]
    (row,) = sc.noise_table()
    assert row["scene"] == near.name and row["same_outcome"] is False and row["m1"] == 0.95
