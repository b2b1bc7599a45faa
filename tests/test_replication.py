"""Pipeline: scenarios, brackets, resumable sweeps, bisection, comparison."""
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from porosph import replication as rp
from porosph.physics import default_version

SMALL = [rp.Scenario(0.35, 0.04, 0.02, v) for v in (1.0, 30.0)]


def test_published_brackets_match_the_paper():
    b = rp.published_brackets()
    ref = b[(0.35, 0.10, 0.06)]
    assert (ref.v_grow, ref.v_frag, ref.v_th, ref.err) == (12.0, 12.5, 12.25, 0.25)
    assert b[(0.35, 0.10, 0.02)].kind == "lower_limit"  # 10cm-2cm-35 %: growth only
    assert b[(0.39, 0.10, 0.06)].kind == "upper_limit"
    assert b[(0.39, 0.10, 0.06)].describe() == "< 2.5"
    # a configuration without runs (a tier not yet reached) is neither limit
    assert rp.Bracket(None, None).kind == "none" and rp.Bracket(None, None).describe() == "no runs"
    assert len(rp.select("all")) == 138
    assert all(len({s.config for s in rp.select("brackets") if s.config == c}) == 1
               for c in b)


def test_the_drop_subset_is_the_papers_18_rows_above_39_percent_that_do_not_grow():
    drop = rp.select("drop")
    growth = {r["scenario"]: r["growth"] for r in rp.published_runs()}
    assert len(drop) == 18 and len(set(drop)) == 18
    assert all(s.phi >= 0.39 and not growth[s] for s in drop)
    # every such row of the tables, and nothing at 37 % or below
    assert {s for s, g in growth.items() if s.phi >= 0.39 and not g} == set(drop)
    assert min(s.phi for s in drop) == 0.39 and max(s.phi for s in drop) == 0.55
    with pytest.raises(ValueError, match="subset='drops'.*drop"):
        rp.select("drops")


def test_tiers():
    assert rp.tier_spacing("ci") == pytest.approx(0.0104)
    assert rp.tier_spacing("x1") == pytest.approx(0.0026)
    with pytest.raises(ValueError, match="tier"):
        rp.tier_name("x7")
    assert rp.tier_for("ci", "axisym") == "a4" and rp.tier_for("a2", "3d") == "x2"
    assert rp.tier_geometry("a0.5") == "axisym" and rp.tier_geometry("paper") == "3d"
    assert rp.tier_spacing("a4") == rp.tier_spacing("x4")
    with pytest.raises(ValueError, match="geometry"):
        rp.tier_for("x4", "2d")


def test_data_paths_follow_porosph_data_set_after_import(tmp_path, monkeypatch):
    """A test (or a user) pointing $POROSPH_DATA elsewhere after import moves every default
    path there: no record of a test can land in the checkout's data/."""
    monkeypatch.setenv("POROSPH_DATA", str(tmp_path))
    sc = rp.Scenario(0.35, 0.10, 0.06, 12.0)
    paths = [rp.record_path(sc, "x4"), rp.record_dir("x2", physics_version=3),
             rp.snapshot_path(sc, "x4"), rp.results_root(), rp.unfinished_root(),
             rp.baselines_root(), rp.snapshots_root(), rp.study_root("av_off")]
    for p in paths:
        assert tmp_path in p.parents, p
    assert rp.load_records("x4") == {}
    monkeypatch.delenv("POROSPH_DATA")
    assert tmp_path not in rp.record_path(sc, "x4").parents


def test_an_unfinished_record_is_not_shown_once_its_run_is_decided(tmp_path):
    from dataclasses import asdict
    from porosph import io
    unf, res = tmp_path / "unfinished", tmp_path / "results"
    a, b = rp.Scenario(0.45, 0.10, 0.06, 2.0), rp.Scenario(0.40, 0.10, 0.06, 2.5)
    for sc in (a, b):
        io.write_json_atomic(rp.record_path(sc, "x2", unf, 3),
                             dict(status="unfinished", t_stop=0.1, scenario=asdict(sc)))
    assert set(rp.unfinished_records("x2", 3, unf, res)) == {a, b}
    io.write_json_atomic(rp.record_path(a, "x2", res, 3),
                         dict(status="ok", growth=True, m1=4.5, m_t=3.8, m_p=0.6, E_init=1.0,
                              E_diss=0.5, scenario=asdict(a)))
    assert set(rp.unfinished_records("x2", 3, unf, res)) == {b}
    # a failed run decides nothing: the undecided state stays
    io.write_json_atomic(rp.record_path(b, "x2", res, 3),
                         dict(status="failed", error="x", scenario=asdict(b)))
    assert set(rp.unfinished_records("x2", 3, unf, res)) == {b}
    assert rp.unfinished_records("x2", 2, unf, res) == {}


def test_superseded_unfinished_records_are_removed_and_the_others_kept(tmp_path):
    from dataclasses import asdict
    from porosph import io
    unf, res = tmp_path / "unfinished", tmp_path / "results"
    a, b, c = (rp.Scenario(0.35, 0.10, 0.06, v) for v in (12.0, 13.0, 14.0))
    for sc in (a, b, c):
        io.write_json_atomic(rp.record_path(sc, "q2", unf, 5),
                             dict(status="unfinished", t_stop=0.1, scenario=asdict(sc)))
    io.write_json_atomic(rp.record_path(a, "q2", res, 5),
                         dict(status="ok", growth=True, m1=4.5, m_t=3.8, m_p=0.6, E_init=1.0,
                              E_diss=0.5, scenario=asdict(a)))
    io.write_json_atomic(rp.record_path(b, "q2", res, 5),
                         dict(status="failed", error="x", scenario=asdict(b)))
    # another physics version's decided run does not supersede this version's state
    io.write_json_atomic(rp.record_path(c, "q2", res, 3),
                         dict(status="ok", growth=False, m1=3.0, m_t=3.8, m_p=0.6,
                              E_init=1.0, E_diss=0.5, scenario=asdict(c)))
    gone = rp.records.remove_superseded_unfinished("q2", 5, unf, res)
    assert gone == [rp.record_path(a, "q2", unf, 5)] and not gone[0].exists()
    assert set(rp.unfinished_records("q2", 5, unf, res)) == {b, c}
    assert rp.records.remove_superseded_unfinished("q2", 5, unf, res) == []


def test_axisym_tier_records_and_geometry_agreement(tmp_path):
    """The same scenarios through the 3-D and the axisymmetric tier: records in their own
    directories, scenes of the right geometry, outcomes compared scenario by scenario."""
    recs_a = rp.sweep(SMALL, "a4", root=tmp_path, workers=1, threads=1, progress=False)
    assert all(r["params"]["geometry"] == "axisym" for r in recs_a.values())
    # the fast mode keeps the newest version it can run (no corrected form for v3)
    assert rp.record_dir("a4", tmp_path).name == f"p{default_version('axisym')}"
    assert rp.record_dir("x4", tmp_path).name == f"p{rp.PHYSICS_VERSION}"
    assert rp.record_dir("a4", tmp_path).parent.name == "a4"
    rp.sweep(SMALL, "x4", root=tmp_path, workers=1, threads=1, progress=False,
             physics_version=default_version("axisym"))
    g = rp.geometry_agreement("a4", "x4", root=tmp_path)
    assert g["summary"]["rows"] == 2 and g["summary"]["agree"] == 2
    assert recs_a[SMALL[0]]["n_particles"] < rp.load_records(
        "x4", tmp_path, default_version("axisym"))[SMALL[0]]["n_particles"] / 3


def test_sweep_writes_atomic_records_and_skips_finished(tmp_path):
    recs = rp.sweep(SMALL, "ci", root=tmp_path, workers=1, threads=1, progress=False)
    assert set(recs) == set(SMALL)
    assert all(r["status"] == "ok" for r in recs.values())
    assert recs[SMALL[0]]["growth"] is True and recs[SMALL[1]]["growth"] is False
    files = sorted(rp.record_dir("ci", tmp_path).iterdir())
    assert len(files) == 2 and all(f.suffix == ".json" for f in files)
    mt = [f.stat().st_mtime_ns for f in files]
    rp.sweep(SMALL, "ci", root=tmp_path, workers=1, threads=1, progress=False)
    assert [f.stat().st_mtime_ns for f in files] == mt  # nothing re-run


def test_failing_run_is_recorded_and_sweep_goes_on(tmp_path, monkeypatch):
    from porosph.replication import runs
    bad, scene_of = rp.Scenario(0.35, 0.04, 0.02, 5.0), runs.scene_of

    def failing(sc, *a, **kw):  # a run that breaks inside the simulation
        if sc == bad:
            raise FloatingPointError("density went negative")
        return scene_of(sc, *a, **kw)
    monkeypatch.setattr(runs, "scene_of", failing)
    recs = rp.sweep([bad, SMALL[1]], "ci", root=tmp_path, workers=1, threads=1,
                    progress=False)
    assert recs[bad]["status"] == "failed" and "negative" in recs[bad]["error"]
    assert recs[SMALL[1]]["status"] == "ok"


def test_sweep_refuses_a_scenario_too_small_for_the_tier_before_any_run(tmp_path):
    bad = rp.Scenario(0.35, 0.04, 0.001, 5.0)  # 2 mm across: not 3 particles at 10.4 mm
    with pytest.raises(ValueError, match=r"4cm-0.1cm-35%-5m/s.*spacing"):
        rp.sweep([SMALL[1], bad], "ci", root=tmp_path, workers=1, threads=1, progress=False)
    assert not any(tmp_path.rglob("*"))


def test_killed_sweep_resumes_losslessly(tmp_path):
    scen = [rp.Scenario(0.35, 0.04, 0.02, v) for v in (1.0, 2.0, 3.0, 30.0)]
    code = textwrap.dedent(f"""
        from porosph import replication as rp
        from pathlib import Path
        scen = [rp.Scenario(0.35, 0.04, 0.02, v) for v in (1.0, 2.0, 3.0, 30.0)]
        rp.sweep(scen, "ci", root=Path({str(tmp_path)!r}), workers=1, threads=1,
                 progress=False)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code])
    d = rp.record_dir("ci", tmp_path)
    t0 = time.time()
    while time.time() - t0 < 120 and not (d.exists() and any(d.glob("*.json"))):
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    # pathlib's glob("*.json") matches hidden files too: no temporary may end in .json
    first = {p.name: p.read_text() for p in d.glob("*.json")}
    assert not [n for n in first if n.startswith(".")]
    assert 1 <= len(first) < 4
    for text in first.values():
        json.loads(text)  # complete, parseable
    recs = rp.sweep(scen, "ci", root=tmp_path, workers=1, threads=1, progress=False)
    assert len(recs) == 4 and all(r["status"] == "ok" for r in recs.values())
    for name, text in first.items():
        assert (d / name).read_text() == text  # finished records untouched
    # no temp or lock debris, hidden files included
    assert not [p.name for p in d.iterdir() if p.suffix != ".json" or p.name.startswith(".")]


def test_dask_local_cluster(tmp_path):
    pytest.importorskip("distributed")
    recs = rp.sweep(SMALL[:1], "ci", root=tmp_path, workers=1, scheduler="local",
                    progress=False)
    assert recs[SMALL[0]]["status"] == "ok"


def test_bisection_converges_to_tolerance(tmp_path):
    res = rp.bisect_threshold((0.35, 0.04, 0.02), "ci", tol=2.0, root=tmp_path,
                              bracket=rp.Bracket(1.0, 30.0))
    assert res["converged"] and res["v_frag"] - res["v_grow"] <= 4.0 + 1e-9
    outcomes = dict(res["runs"])
    assert all(outcomes[v] for v in outcomes if v <= res["v_grow"])
    assert not any(outcomes[v] for v in outcomes if v >= res["v_frag"])


def test_compare_counts_agreement(tmp_path):
    ref = [rp.Scenario(0.35, 0.10, 0.06, v) for v in (12.0, 12.5)]
    d = rp.record_dir("ci", tmp_path)
    d.mkdir(parents=True)
    from porosph import io
    for sc, g in zip(ref, (True, True)):  # hand-made records: ours grows at both speeds
        io.write_json_atomic(rp.record_path(sc, "ci", tmp_path),
                             dict(scenario=sc.__dict__, status="ok", growth=g, m1=3.5,
                                  m_t=2.9, m_p=0.6, E_diss=1.0, E_init=1.0, neutral=False,
                                  phi_largest=0.4, wall_s=1.0))
    res = rp.compare("ci", root=tmp_path, out_dir=tmp_path / "cmp")
    s = res["summary"]
    # the two speeds appear in all four tables: 8 rows, 2 distinct, one disagreement
    assert s["rows_simulated"] == 8 and s["distinct_simulated"] == 2
    assert s["distinct_agree"] == 1
    # split by the published outcome: the 12.0 rows (growth) agree, the 12.5 rows do not
    assert (s["growth_rows_simulated"], s["growth_rows_agree"]) == (4, 4)
    assert (s["fragmentation_rows_simulated"], s["fragmentation_rows_agree"]) == (4, 0)
    conf = [c for c in res["configs"] if c["R_p_cm"] == 6.0 and c["phi"] == 0.35][0]
    assert conf["ours_kind"] == "lower_limit" and conf["ours"] == "> 12.5"
    assert (tmp_path / "cmp" / "rows.csv").exists()
    assert "10cm-6cm-35%-12.5m/s" in rp.format_comparison(res)


def test_ci_check_against_a_baseline(tmp_path, monkeypatch):
    """A baseline made from committed records passes when re-simulated, and fails when the
    baseline claims more agreement than the code delivers."""
    from porosph import io
    # two of the paper's runs are needed for agreement; use small stand-ins by patching
    # the published table lookup to our SMALL scenarios (1 m/s grows, 30 m/s fragments)
    rows = [dict(scenario=SMALL[0], growth=True), dict(scenario=SMALL[1], growth=False)]
    monkeypatch.setattr(rp.comparison, "published_runs", lambda path=None: rows)
    rp.sweep(SMALL, "ci", root=tmp_path / "committed", workers=1, threads=1, progress=False)
    base = rp.make_baseline("ci", SMALL, root=tmp_path / "committed")
    assert base["agree"] == 2 and base["simulated"] == 2
    bpath = io.write_json_atomic(tmp_path / "base.json", base)
    res = rp.ci_check(bpath, tmp_path / "fresh", workers=1, progress=False)
    assert res["passed"] and res["changed"] == {} and res["agree"] == 2
    base["agree"] = 3  # a baseline the code cannot reach
    io.write_json_atomic(bpath, base)
    assert not rp.ci_check(bpath, tmp_path / "fresh2", workers=1, progress=False)["passed"]


def test_budgeted_subset_picks_cheapest_whole_pairs(tmp_path):
    from porosph import io
    ref = rp.published_brackets()
    cheap, dear = (0.35, 0.10, 0.06), (0.35, 0.10, 0.10)
    for conf, wall in ((cheap, 10.0), (dear, 100.0)):
        b = ref[conf]
        for v in (b.v_grow, b.v_frag):
            sc = rp.Scenario(*conf, v)
            io.write_json_atomic(rp.record_path(sc, "ci", tmp_path),
                                 dict(scenario=sc.__dict__, status="ok", growth=True,
                                      wall_s=wall, m1=1.5, m_t=1.0, m_p=0.5, E_init=1.0,
                                      E_diss=0.5))
    got = rp.budgeted_subset("ci", 50.0, workers=2, root=tmp_path)
    assert {s.config for s in got} == {cheap} and len(got) == 2
    assert len(rp.budgeted_subset("ci", 1000.0, workers=2, root=tmp_path)) == 4


def _fake_record(root, sc, growth, e_kin, m1_end, frag_at=None):
    """A full-length record whose history has a constant kinetic energy e_kin (x E_init)
    and, with frag_at (an index), the largest body falling below m_t from there on."""
    from dataclasses import asdict

    from porosph import io
    t = [0.01 * k for k in range(1, 41)]
    m1 = [2.0] * 40 if frag_at is None else [2.0] * frag_at + [0.9] * (40 - frag_at)
    rec = dict(status="ok", growth=growth, early_stop=False, m1=m1_end, m_t=1.0, E_init=1.0,
               m_p=0.5, E_diss=0.5,
               wall_s=100.0, stop_reason="t_end", t_stop=0.4, scenario=asdict(sc),
               history=dict(t=t, m1=m1, m1_tight=list(m1), E_kin_cm=[e_kin] * 40,
                            E_bulk=[0.0] * 40))
    io.write_json_atomic(rp.record_path(sc, "ci", root), rec)


def test_early_stop_validation_flags_a_false_decision(tmp_path):
    from porosph.run.simulation import DecisionRule
    a, b, c = (rp.Scenario(0.35, 0.10, 0.06, v) for v in (5.0, 11.0, 30.0))
    _fake_record(tmp_path, a, True, 1e-7, 2.0)        # settled growth: decided
    _fake_record(tmp_path, c, False, 1e-2, 0.5, 5)    # fast fragmentation: never quiet
    v = rp.validate_early_stop("ci", tmp_path)
    assert v["summary"]["passed"] and v["summary"]["decided"] == 1
    assert v["summary"]["wall_s_early_stop"] < v["summary"]["wall_s_full"]
    _fake_record(tmp_path, b, False, 1e-4, 0.9, 30)   # quiet at 1e-4, cracks at 0.3 s
    assert rp.validate_early_stop("ci", tmp_path)["summary"]["passed"]  # 1e-5 rule holds
    loose = rp.validate_early_stop("ci", tmp_path, rule=DecisionRule(kinetic_fraction=1e-3))
    assert not loose["summary"]["passed"] and loose["summary"]["false_decisions"] == 1


def test_complete_replay_reads_early_stopped_runs_that_fragmented(tmp_path):
    """An early-stopped run that fragmented recorded its whole history: the complete replay
    tests a looser rule on it (a false decision), the default replay leaves it out, and a
    run stopped at a growth decision stays out of both (its history ends there)."""
    import json

    from porosph.run.simulation import DecisionRule
    a, b = (rp.Scenario(0.35, 0.10, 0.06, v) for v in (11.0, 5.0))
    _fake_record(tmp_path, a, False, 1e-4, 0.9, 30)   # quiet at 1e-4, cracks at 0.3 s
    _fake_record(tmp_path, b, True, 1e-7, 2.0)
    for sc, why in ((a, "fragmented"), (b, "decided")):
        p = rp.record_path(sc, "ci", tmp_path)
        rec = json.loads(p.read_text())
        p.write_text(json.dumps(dict(rec, early_stop=True, stop_reason=why)))
    loose = DecisionRule(kinetic_fraction=1e-3)
    assert rp.validate_early_stop("ci", tmp_path, rule=loose)["summary"]["runs"] == 0
    s = rp.validate_early_stop("ci", tmp_path, rule=loose, complete=True)["summary"]
    assert s["runs"] == 1 and s["false_decisions"] == 1 and s["m1_changes_beyond_tol"] == 1
    assert rp.validate_early_stop("ci", tmp_path, complete=True)["summary"]["passed"]


def test_extrapolation_recovers_a_known_convergence_law():
    d = np.array([10.4, 7.8, 5.2, 3.9])
    v = 10.0 + 0.05 * d ** 2
    r = rp.extrapolate_threshold(d, v, np.full(4, 1e-6), draws=50)
    assert r["predictions"][0]["median"] == pytest.approx(10.0, abs=1e-3)
    assert r["predictions"][1]["median"] == pytest.approx(10.0 + 0.05 * 2.6 ** 2, abs=1e-3)
    assert r["order"]["median"] == pytest.approx(2.0, abs=1e-3)
    wide = rp.extrapolate_threshold(d, v, np.full(4, 0.5), draws=300)
    p = wide["predictions"][1]
    assert p["lo"] < 10.34 < p["hi"]  # brackets widen the interval around the truth
    assert r["determined"]  # four spacings, p = 2, v0 = 10 > 0


def test_a_fit_through_three_points_or_to_a_negative_limit_is_not_determined():
    """Three spacings fit three parameters exactly (nothing is tested); a fit with p < 1 or
    a negative continuum limit extrapolates past what the points say: neither is drawn."""
    d = np.array([10.4, 7.8, 5.2])
    three = rp.extrapolate_threshold(d, 10.0 + 0.05 * d ** 2, np.full(3, 1e-6), draws=20)
    assert three["fits"] and not three["determined"]
    d4 = np.array([10.4, 7.8, 5.2, 2.6])
    neg = rp.extrapolate_threshold(d4, -7.0 + 8.0 * d4 ** 0.42, np.full(4, 1e-6), draws=20)
    assert neg["fits"] and neg["predictions"][0]["median"] < 0 and not neg["determined"]


def test_extrapolation_without_an_admissible_fit_predicts_nothing():
    """Thresholds that no power law v0 + C D^p with 0.25 <= p <= 6 passes through (flat,
    then a jump) give no prediction rather than an error or a number."""
    r = rp.extrapolate_threshold([10.4, 7.8, 5.2], [10.0, 10.0, 20.0], [1e-6] * 3, draws=20)
    assert r["fits"] == 0 and r["dropped"] == 20
    assert r["predictions"] == [None, None] and r["order"] is None


def test_pareto_table_and_front_from_records(tmp_path):
    """The run-time-against-error table is recomputed from records: our bracket per tier,
    its distance from the published one, and the cost; the front keeps only the points no
    other point beats in both cost and error."""
    from dataclasses import asdict

    from porosph import io
    from porosph.replication import pareto as pa
    c = (0.35, 0.1, 0.06)  # published 12.25 +- 0.25
    for tier, v, grows, wall in (("x4", 18.0, True, 30.0), ("x4", 20.0, False, 20.0),
                                 ("x2", 11.0, True, 600.0), ("x2", 12.0, False, 500.0)):
        sc = rp.Scenario(*c, v)
        io.write_json_atomic(rp.record_path(sc, tier, tmp_path),
                             dict(status="ok", growth=grows, wall_s=wall, updates_per_s=1e6,
                                  n_particles=100, scenario=asdict(sc), m1=1.5 if grows else 0.9,
                                  m_t=1.0, m_p=0.5, E_init=1.0, E_diss=0.5))
    rows = {r["tier"]: r for r in pa.table([c], ["x4", "x2"], root=tmp_path)}
    assert rows["x4"]["v_th"] == 19.0 and rows["x4"]["abs_error"] == 19.0 - 12.25
    assert rows["x2"]["v_th"] == 11.5 and rows["x2"]["within_published"]  # 0.75 <= 0.25 + 0.5
    assert rows["x2"]["wall_total_s"] == 1100.0 and rows["x2"]["work_per_run"] == 5.5e8
    pts = [(25.0, 6.75), (550.0, 0.75), (600.0, 1.0), (10.0, 9.0)]
    assert pa.front(pts) == [3, 0, 1]
    assert pa.start_bracket(16.0).v_grow == 12.0 and pa.start_bracket(None) is None


def test_pareto_table_reads_a_quarter_tier_on_its_centred_lattice(tmp_path):
    """At a quarter tier the bracket comes from the axis-centred runs it makes (a corner
    record there, as the full solver would run, is not read)."""
    from dataclasses import asdict

    from porosph import io
    from porosph.replication import pareto as pa
    c = (0.35, 0.1, 0.06)
    for v, grows, anchor in ((10.0, True, "centred"), (11.0, False, "centred"),
                             (8.0, False, "corner")):
        sc = rp.Scenario(*c, v, anchor=anchor)
        io.write_json_atomic(rp.record_path(sc, "q1", tmp_path, 5),
                             dict(status="ok", growth=grows, wall_s=100.0, updates_per_s=1e6,
                                  n_particles=100, scenario=asdict(sc),
                                  m1=1.5 if grows else 0.9, m_t=1.0, m_p=0.5, E_init=1.0,
                                  E_diss=0.5))
    (row,) = pa.table([c], ["q1"], root=tmp_path, physics_version=5)
    assert row["v_th"] == 10.5 and row["runs"] == 2 and row["ours"] == "10.5 +- 0.5"


def test_per_tier_means_and_the_shared_set_comparison():
    """Per-tier means are over whatever is bracketed; the shared-set comparison of
    neighbouring tiers uses only the configurations both have, so a finer tier that has
    only the easy configuration does not look better than the coarser one on that one."""
    from porosph.replication import pareto as pa

    def row(cfg, tier, e, wall):
        return dict(config=cfg, tier=tier, geometry="3d", spacing_mm=rp.tier_spacing(tier) * 1e3,
                    abs_error=e, within_published=e is not None and e < 1.0,
                    wall_run_median_s=wall, work_per_run=wall * 1e6)
    rows = [row("easy", "x2", 1.0, 800.0), row("hard", "x2", 5.0, 900.0),
            row("easy", "x1.5", 2.0, 2000.0), row("hard", "x1.5", None, 3000.0),
            row("easy", "x4", 4.0, 30.0)]
    per = {d["tier"]: d for d in pa.per_tier(rows)}
    assert [d["tier"] for d in pa.per_tier(rows)] == ["x4", "x2", "x1.5"]
    assert per["x2"]["mean_abs_error"] == 3.0 and per["x2"]["configs"] == 2
    assert per["x1.5"]["mean_abs_error"] == 2.0 and per["x1.5"]["configs"] == 1
    assert per["x2"]["wall_run_median_s"] == 850.0 and per["x2"]["max_abs_error"] == 5.0
    assert per["x2"]["within_published"] == 0
    sh = pa.shared_comparison(rows)
    assert [(d["coarse"], d["fine"]) for d in sh] == [("x4", "x2"), ("x2", "x1.5")]
    # on the shared set x1.5 is worse than x2 (2.0 vs 1.0), though its mean over all is lower
    assert sh[1]["configs"] == ["easy"]
    assert (sh[1]["coarse_mean_abs_error"], sh[1]["fine_mean_abs_error"]) == (1.0, 2.0)
    nan = [dict(r, abs_error=float("nan"), within_published=float("nan"))
           if r["abs_error"] is None else r for r in rows]  # what pandas' to_dict gives
    assert pa.per_tier(nan) == pa.per_tier(rows) and pa.shared_comparison(nan) == sh


def test_version_comparison_uses_the_configurations_both_versions_have():
    """Versions are compared per tier only on the configurations both have bracketed: a
    version whose ladder has only the easy configuration there is not credited with it."""
    from porosph.replication import pareto as pa

    def row(cfg, tier, v_th, pub=10.0, err=0.5):
        e = None if v_th is None else abs(v_th - pub)
        return dict(config=cfg, tier=tier, geometry="3d", v_th=v_th, v_th_pub=pub,
                    abs_error=e, within_published=None if e is None else e <= err + 0.5)
    v2 = [row("easy", "x2", 10.5), row("hard", "x2", 16.0), row("easy", "x4", 14.0),
          row("hard", "x4", 18.0)]
    v3 = [row("easy", "x2", 8.5), row("hard", "x2", None), row("easy", "x4", 13.0),
          row("hard", "x4", 17.0), row("easy", "x1", 10.0)]
    out = {d["tier"]: d for d in pa.version_comparison({2: v2, 3: v3})}
    assert list(out) == ["x4", "x2"]  # x1: only v3 has it
    assert out["x2"]["configs"] == ["easy"]
    assert (out["x2"]["v2_mean_abs_error"], out["x2"]["v3_mean_abs_error"]) == (0.5, 1.5)
    assert out["x2"]["v3_mean_signed_error"] == -1.5
    assert (out["x2"]["v2_within_published"], out["x2"]["v3_within_published"]) == (1, 0)
    assert out["x4"]["configs"] == ["easy", "hard"]
    assert (out["x4"]["v2_mean_abs_error"], out["x4"]["v3_mean_abs_error"]) == (6.0, 5.0)


def test_results_root_may_be_a_string(tmp_path):
    sc = rp.Scenario(0.35, 0.1, 0.06, 12.5)
    assert rp.record_path(sc, "x4", str(tmp_path)) == rp.record_path(sc, "x4", tmp_path)
    assert rp.record_path(sc, "x4", str(tmp_path)).is_relative_to(tmp_path)


def test_near_threshold_uses_the_papers_lattice_only():
    """The runs nearest the threshold come from the corner cubic lattice: a jittered,
    hcp, centred or rotated run closer to the threshold is not picked."""
    cfg = (0.35, 0.10, 0.06)
    S = rp.Scenario
    ok = lambda g: dict(status="ok", growth=g)  # noqa: E731
    recs = {S(*cfg, 18.0): ok(True), S(*cfg, 20.0): ok(False),
            S(*cfg, 19.5, jitter=0.05): ok(True), S(*cfg, 19.0, lattice="hcp"): ok(True),
            S(*cfg, 19.0, anchor="centred"): ok(False),
            S(*cfg, 19.2, rotate_target=10.0): ok(True),
            S(0.35, 0.10, 0.04, 19.8): ok(True)}
    near = rp.near_threshold(recs, cfg)
    assert near["growth"] is recs[S(*cfg, 18.0)]
    assert near["fragmentation"] is recs[S(*cfg, 20.0)]


def test_bisection_checkpoints_its_3d_and_quarter_runs_only(tmp_path, monkeypatch):
    """checkpoint=True reaches every 3-D and quarter run of a bisection (a killed ladder
    continues the run it was in); the axisymmetric solver, which refuses checkpoints, runs
    without."""
    seen = []

    def fake_run(sc, tier, root=None, threads=None, checkpoint=False, **kw):
        seen.append((tier, checkpoint))
        return dict(status="ok", growth=sc.v < 10.2)
    monkeypatch.setattr(rp.runs, "run_scenario", fake_run)
    for tier in ("x4", "q4", "a4"):
        kw = dict(anchor="centred") if tier == "q4" else {}
        res = rp.bisect_threshold((0.35, 0.10, 0.06), tier, tol=0.5, root=tmp_path,
                                  bracket=rp.Bracket(8.0, 12.0), checkpoint=True, **kw)
        assert res["v_grow"] < 10.2 < res["v_frag"] and res["converged"]
    assert {c for t, c in seen if t in ("x4", "q4")} == {True}
    assert {c for t, c in seen if t == "a4"} == {False}


def test_sweep_default_threads_fit_numbas_pool(tmp_path, monkeypatch):
    """With NUMBA_NUM_THREADS below the core count, the default threads of a one-run sweep
    stay inside the pool (they used to be the core count: set_threads then refused)."""
    import numba
    seen = []
    monkeypatch.setattr(numba.config, "NUMBA_NUM_THREADS", 1)
    monkeypatch.setattr(rp.os, "cpu_count", lambda: 2)
    monkeypatch.setattr(rp.runs, "_run_job", lambda job: seen.append(job[3]))
    rp.sweep(SMALL[:1], "ci", root=tmp_path, progress=False)
    assert seen == [1]


@pytest.mark.parametrize("v_true, first", [
    (7.3, [9.75, 9.25, 8.25, 6.25]), (10.2, [9.75, 10.25]),
    (14.9, [9.75, 10.25, 10.75, 11.75, 13.75, 17.75])])
def test_bisection_widens_by_steps_and_passes_the_material_rule(tmp_path, monkeypatch,
                                                                  v_true, first):
    """A bracket seeded near a threshold that lies outside it is widened by step, 2 step,
    4 step, ... (not by factors of 1.5), the material rule reaches every run, and the
    result still brackets the true threshold to the tolerance."""
    seen = []

    def fake_run(sc, tier, root=None, threads=None, material=None, **kw):
        seen.append((sc.v, material))
        return dict(status="ok", growth=sc.v < v_true)
    monkeypatch.setattr(rp.runs, "run_scenario", fake_run)
    res = rp.bisect_threshold((0.35, 0.10, 0.06), "x4", tol=0.25, root=tmp_path,
                              bracket=rp.Bracket(9.75, 10.25), step=0.5,
                              material=dict(radial_return=True))
    assert res["converged"] and res["v_grow"] < v_true < res["v_frag"]
    assert res["v_frag"] - res["v_grow"] <= 0.5 + 1e-9
    assert {m["radial_return"] for _, m in seen} == {True}
    # widening: an end moves by 0.5, 1, 2, 4 m/s from the seed, then bisection
    assert [v for v, _ in seen][:len(first)] == first and len(seen) <= len(first) + 3
    # each speed once: the end kept from widening is not run (or counted) again
    assert len({v for v, _ in seen}) == len(seen) == len(res["runs"])


def test_bisection_refuses_a_bad_step_before_any_run(tmp_path, monkeypatch):
    monkeypatch.setattr(rp.runs, "run_scenario", lambda *a, **k: pytest.fail("ran"))
    with pytest.raises(ValueError, match="step"):
        rp.bisect_threshold((0.35, 0.10, 0.06), "x4", root=tmp_path, step=-1.0)


def test_quarter_tiers_imply_their_lattice(tmp_path, monkeypatch):
    """A table row (paper's corner lattice) runs on a q tier as its axis-centred twin: a
    record, never a failed one; a rotated lattice is refused before anything is written."""
    sc = rp.Scenario(0.35, 0.10, 0.06, 12.0)
    rec = rp.run_scenario(sc, "q4", root=tmp_path, t_end=0.001)
    assert rec["status"] != "failed" and rec["scenario"]["anchor"] == "centred"
    assert rp.record_path(rp.tier_scenario(sc, "q4"), "q4", tmp_path).exists()
    with pytest.raises(ValueError, match="axis-centred"):
        rp.run_scenario(rp.Scenario(0.35, 0.10, 0.06, 12.0, rotate_projectile=20.0), "q4",
                        root=tmp_path / "rot")
    assert not (tmp_path / "rot").exists()
    seen = []

    def fake_run(s, tier, root=None, threads=None, **kw):
        seen.append(s.anchor)
        return dict(status="ok", growth=s.v < 15.0)
    monkeypatch.setattr(rp.runs, "run_scenario", fake_run)
    res = rp.bisect_threshold((0.35, 0.10, 0.06), "q4", tol=1.0, root=tmp_path / "b",
                              bracket=rp.Bracket(12.0, 18.0))
    assert res["converged"] and set(seen) == {"centred"}
    got = rp.sweep([sc], "q4", root=tmp_path, workers=1, progress=False)
    assert list(got) == [sc]  # keyed by the scenario asked for
