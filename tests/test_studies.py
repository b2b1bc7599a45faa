"""The study chapters' queries (porosph.replication.studies) on small hand-made data files."""
import json

import pytest

from porosph.replication import studies


@pytest.fixture
def data(tmp_path, monkeypatch):
    monkeypatch.setenv("POROSPH_DATA", str(tmp_path))
    (tmp_path / "benchmarks").mkdir()
    (tmp_path / "stability").mkdir()
    return tmp_path


def write(path, obj):
    path.write_text(json.dumps(obj))


def test_missing_files_are_none(data):
    assert studies.read_data("benchmarks", "nothing.json") is None
    assert studies.symmetry_speed() is None
    assert studies.step_profile() is None
    assert studies.tensile_grid_comparison() is None


def test_symmetry_speed_ratios(data):
    runs = [("full, centred", 8.0), ("quarter, centred", 2.0), ("full, corner", 9.0),
            ("axisymmetric", 0.1)]
    write(data / "benchmarks" / "symmetry_speed.json",
          dict(results=[dict(spacing_mm=5.2, run=r, wall_s=w) for r, w in runs]
               + [dict(spacing_mm=10.4, run="full, centred", wall_s=1.0)]))
    rows = studies.symmetry_speed()
    assert [r["spacing_mm"] for r in rows] == [5.2, 10.4]
    assert rows[0]["quarter_speedup"] == pytest.approx(4.0)
    assert rows[0]["axisym_speedup_vs_corner"] == pytest.approx(90.0)
    assert "quarter_speedup" not in rows[1]  # nothing to compare with at 10.4 mm


def test_tensile_grid_pairs_rows_by_scene(data):
    cols = dict(paired_fraction=0.1, min_pair_ratio=0.5, energy_error=1e-5, dt_ratio=0.2)
    a = [dict(phi=0.15, v=3.0, R_p=0.06, wall_s=2.0, **cols),
         dict(phi=0.35, v=3.0, R_p=0.06, wall_s=1.0, **cols)]
    b = [dict(phi=0.35, v=3.0, R_p=0.06, wall_s=3.0, **cols)]  # only one scene in both
    write(data / "stability" / "grid_as0.json", dict(runs=a))
    write(data / "stability" / "grid_as0.3.json", dict(runs=b))
    rows = studies.tensile_grid_comparison()
    assert len(rows) == 1 and rows[0]["phi"] == 0.35
    assert rows[0]["wall_ratio"] == pytest.approx(3.0)
    assert rows[0]["wall_s_as0.3"] == 3.0 and rows[0]["wall_s_frozen"] == 1.0


def test_benchmark_rows_drop_provenance(data):
    write(data / "benchmarks" / "pysph_ratio.json",
          dict(results=[dict(n=8, ratio_per_step=10.0, provenance=dict(host="x"))]))
    assert studies.benchmark_rows("pysph_ratio") == [dict(n=8, ratio_per_step=10.0)]


def test_dt_limit_summary_from_a_run(tmp_path):
    """A short recorded collision: every check names its limit, the shares add up to one,
    and the limiting particle is at least as stiff as the starting material."""
    from porosph import replication as rp
    sc = rp.Scenario(0.35, 0.04, 0.02, 5.0)
    rec = rp.run_scenario(sc, "x4", root=tmp_path, threads=1, max_wall_s=120)
    assert rec["status"] == "ok"
    rows = studies.dt_limit_summary(("x4",), root=tmp_path)
    assert len(rows) == 1 and rows[0]["runs"] == 1
    shares = [v for k, v in rows[0].items() if k.startswith("limited_by_")]
    assert sum(shares) == pytest.approx(1.0)
    assert rows[0]["checks"] == len(rec["history"]["t"])
    assert rows[0]["sound_speed_ratio_median"] >= 0.99


def test_further_tier_series_take_each_configuration_at_its_newest_version(tmp_path):
    """near_threshold_series and row_series: one series per tier and version; a
    configuration with v3 records there is not drawn again from v2."""
    import shutil
    from porosph import replication as rp
    src = rp.record_dir("x3", physics_version=3)
    files = sorted(src.glob("10cm-6cm-35pc-*_d7.8mm.json"))[:3]
    assert files, "the committed x3 v3 records of the reference case"
    for ver in (2, 3):
        d = rp.record_dir("x3", tmp_path, ver)
        d.mkdir(parents=True)
        for f in files:
            shutil.copy(f, d / f.name)
    conf = [dict(phi=0.35, R_t_cm=10.0, R_p_cm=6.0)]
    near = rp.near_threshold_series(conf, tiers=("x3",), root=tmp_path)
    assert [(s["tier"], s["physics_version"]) for s in near] == [("x3", 3)]
    assert near[0]["runs"] == sum(p is not None for p in near[0]["pairs"][0].values())
    runs = rp.config_series([(0.35, 0.10, 0.06)], tiers=("x3",), root=tmp_path)
    assert [(s["tier"], s["physics_version"], s["runs"]) for s in runs] == [("x3", 3, len(files))]
    vs = [r["v"] for r in runs[0]["records"]]
    assert vs == sorted(vs)
    # a table row (10cm-6cm-35 % at 12.5 m/s) at x4 in both versions: drawn once, from v3
    row_file = rp.record_dir("x4", physics_version=3) / "10cm-6cm-35pc-12.5ms_d10.4mm.json"
    for ver in (2, 3):
        d = rp.record_dir("x4", tmp_path, ver)
        d.mkdir(parents=True)
        shutil.copy(row_file, d / row_file.name)
    rows = rp.row_series(lambda r: True, tiers=("x4",), root=tmp_path)
    assert [(s["tier"], s["physics_version"]) for s in rows] == [("x4", 3)]
    assert {r["name"] for r in rows[0]["rows"]} == {"10cm-6cm-35%-12.5m/s"}


def test_large_n_rows_per_case(data):
    r = dict(case="collision", tier="x1", curve="rows", physics_version=3, n=1000, steps=3,
             threads=2, rebuild_every_steps=4.0, ms_per_step=2.0, updates_per_s=5e5,
             shares={"pair loop (rates_half)": 0.5, "correction (half)": 0.2,
                     "neighbour rebuild": 0.1}, label="t", provenance={})
    write(data / "benchmarks" / "large_n.json", dict(results=[r]))
    (row,) = studies.large_n()
    assert row["per_particle_us"] == pytest.approx(2.0)
    assert (row["pair_loop_share"], row["correction_share"], row["rebuild_share"]) == (0.5, 0.2, 0.1)


def test_dt_step_tally_sums_the_records(tmp_path):
    """The per-step tally of a short run adds up to its steps; the limiting particle's
    filling factor lies in the range of the run's material."""
    from porosph import replication as rp
    sc = rp.Scenario(0.35, 0.04, 0.02, 5.0)
    rec = rp.run_scenario(sc, "x4", root=tmp_path, threads=1, max_wall_s=120)
    (row,) = studies.dt_step_tally(("x4",), root=tmp_path)
    assert row["runs"] == 1 and row["steps"] == rec["steps"]
    assert sum(v for k, v in row.items() if k.startswith("share ")) == pytest.approx(1.0)
    assert 0.3 <= row["limiting_phi_median"] <= 0.6


def test_timestep_bins_summary(data):
    s = [dict(t=0.01, step=10, dt=1e-5, limit="signal", work_fraction=0.5,
              work_fraction_limited=0.8, smallest_bin_share=0.4, median_over_min=1.5),
         dict(t=0.02, step=20, dt=1e-5, limit="signal", work_fraction=0.7,
              work_fraction_limited=0.8, smallest_bin_share=0.6, median_over_min=1.7)]
    write(data / "benchmarks" / "timestep_bins.json",
          dict(results=[dict(tier="x3", v=12.5, physics_version=3, n=100, steps=20,
                             t_end=0.02, samples=s, provenance={})]))
    (row,) = studies.timestep_bins()
    assert row["work_fraction"] == pytest.approx(0.6)
    assert row["gain_bound"] == pytest.approx(1.25)
    assert row["smallest_bin_share"] == pytest.approx(0.5) and row["samples"] == 2


def test_quarter_step_speedup_against_the_full_step_of_the_same_run(data):
    def row(tier, pairs, n, ms, label="a"):
        return dict(tier=tier, pairs=pairs, n=n, n_body=4 * n if tier[0] == "q" else n,
                    threads=2, physics_version=3, list_entries_per_particle=40.0,
                    ms_per_step=ms, body_updates_per_s=1.0, label=label, provenance={})
    write(data / "benchmarks" / "quarter_step.json",
          dict(results=[row("x1", "half", 400, 40.0), row("q1", "half", 100, 10.0),
                        row("q1", "full", 100, 20.0), row("q1", "half", 100, 8.0, "b")]))
    rows = studies.quarter_step()
    assert [r["speedup_vs_full"] for r in rows] == [1.0, 4.0, 2.0, None]  # "b": no full run
    assert rows[1]["whole_body"] == 400 and rows[1]["solver"] == "quarter"


def test_quarter_budget_prices_each_part_of_the_step_over_the_decisive_run(data, monkeypatch):
    """The profile's ms per part times the steps of the fragmenting run nearest 12.5 m/s
    (not the growth run, not the farther one), against the target."""
    import porosph.replication.timestep as ts
    from porosph.replication.published import Scenario
    write(data / "benchmarks" / "quarter_step.json", dict(results=[dict(
        tier="q1", pairs="half", threads=2, physics_version=3, ms_per_step=100.0,
        shares={"pair loop": 0.5, "correction": 0.2}, label="a", provenance={})]))

    def rec(growth, steps):
        return dict(status="ok", growth=growth, steps=steps, t_stop=0.1)
    recs = {Scenario(0.35, 0.10, 0.06, 12.0): rec(True, 9000),
            Scenario(0.35, 0.10, 0.06, 12.25): rec(False, 6000),
            Scenario(0.35, 0.10, 0.06, 14.0): rec(False, 3000),
            Scenario(0.35, 0.10, 0.10, 12.5): rec(False, 100)}
    monkeypatch.setattr(ts, "version_records", lambda tier, version:
                        recs if (tier, version) == ("q1", 5) else {})
    b = studies.quarter_budget(target_min=6.0)
    assert b["v"] == 12.25 and b["steps"] == 6000
    assert b["wall_min"] == pytest.approx(10.0)  # 100 ms x 6000 steps
    assert b["parts"] == {"pair loop": 5.0, "other": 3.0, "correction": 2.0}
    assert b["ms_per_step_needed"] == pytest.approx(60.0)
    assert studies.quarter_budget(version=3) is None  # no v3 records here


def test_reference_wall_speedup_over_the_first_run_of_each_call(data):
    def row(tier, wall, label):
        return dict(tier=tier, solver="full 3-D" if tier[0] == "x" else "quarter",
                    lattice="corner" if tier[0] == "x" else "centred", physics_version=3,
                    v=12.5, threads=2, n_body=400, outcome="fragments", m1_over_mt=0.3,
                    t_stop=0.1, steps=100, ms_per_step=wall * 10.0, wall_s=wall,
                    label=label, provenance={})
    write(data / "benchmarks" / "reference_wall.json",
          dict(results=[row("x1", 40.0, "a"), row("q1", 10.0, "a"), row("q1", 8.0, "b")]))
    assert studies.reference_wall() is not None
    assert [r["speedup"] for r in studies.reference_wall()] == [1.0, 4.0, 1.0]
    assert studies.reference_wall()[1]["wall_min"] == pytest.approx(10.0 / 60.0)


def test_paper_resolution_runs_list_each_record(tmp_path):
    from porosph import replication as rp
    sc = rp.Scenario(0.35, 0.04, 0.02, 5.0)
    rec = rp.run_scenario(sc, "x4", root=tmp_path, threads=1, max_wall_s=120)
    (row,) = studies.paper_resolution_runs((0.35, 0.04, 0.02), (("x4", 3),), root=tmp_path)
    assert row["outcome"] == ("growth" if rec["growth"] else "fragmentation")
    assert row["steps"] == rec["steps"] and row["wall_min"] == pytest.approx(rec["wall_s"] / 60)
    assert studies.paper_resolution_runs((0.35, 0.04, 0.02), (("x4", 2),), root=tmp_path) == []


def _copy_drop_record(root):
    """The committed x4 v3 record of 10cm-6cm-40 % at 2 m/s, copied under ``root``."""
    import shutil
    from porosph import replication as rp
    name = "10cm-6cm-40pc-2ms_d10.4mm.json"
    src = rp.record_dir("x4", physics_version=3) / name
    d = rp.record_dir("x4", root, 3)
    d.mkdir(parents=True)
    shutil.copy(src, d / name)
    return json.loads(src.read_text())


def test_drop_scenes_give_each_tier_and_version_its_own_column(tmp_path):
    """The drop-scene table: the paper's outcome class where it has the run, ours from the
    record of each (tier, version) column, with the record's largest phi, and "—" where
    either side has no run."""
    rec = _copy_drop_record(tmp_path)
    rows = studies.drop_scenes(phis=(0.39, 0.40), speeds=(2.0,),
                               columns=(("x4", 3), ("x3", 3)), root=tmp_path)
    assert [r["scene"] for r in rows] == ["10cm-6cm-39%-2m/s", "10cm-6cm-40%-2m/s"]
    assert rows[0]["paper"] == "—" and rows[0]["v3 x4"] == "—"
    # the paper's 40 % at 2 m/s gains mass but is marked neutral (a rebound with transfer)
    assert rows[1]["paper"] == "neutral"
    ours = rows[1]["v3 x4"]
    assert rec["growth"] and not rec["neutral"] and ours.startswith("gain;")
    assert f"φ_max {max(rec['history']['phi_max']):.3f}" in ours
    assert rows[1]["v3 x3"] == "—"


def test_a_quarter_column_of_the_drop_table_reads_the_scenes_axis_centred_twins(tmp_path):
    """A quarter tier runs only the axis-centred lattice: its record of a scene's twin is
    that scene's entry in the q3 column, and no full-3-D column reads it."""
    from dataclasses import asdict
    from porosph import io
    from porosph import replication as rp
    sc = rp.Scenario(0.40, 0.10, 0.06, 2.0)
    twin = rp.tier_scenario(sc, "q3")
    assert twin.anchor == "centred"
    io.write_json_atomic(rp.record_path(twin, "q3", tmp_path, physics_version=5),
                         dict(status="ok", growth=False, neutral=False, m1=0.5, m_t=1.0,
                              m_p=0.4, E_init=1.0, E_diss=0.9, scenario=asdict(twin),
                              history={}))
    (row,) = studies.drop_scenes(phis=(0.40,), speeds=(2.0,),
                                 columns=(("q3", 5), ("x3", 5)), root=tmp_path)
    assert row["v5 q3"] == "loss" and row["v5 x3"] == "—"
    (q3, x3) = studies.drop_scene_summary(phis=(0.40,), speeds=(2.0,),
                                          columns=(("q3", 5), ("x3", 5)), root=tmp_path)
    assert (q3["scenes"], q3["ours_gain"], q3["phi_max"]) == (1, 0, None)
    assert x3["scenes"] == 0


def test_drop_at_finest_takes_a_versions_finest_column_with_records(monkeypatch):
    """A version's finest column that holds no record is passed over, a version without
    records gives None, and a column without phi history gives phi_max None."""
    from porosph.replication.studies import drop, findings as sf
    col = dict(with_paper_row=8, paper_class_agrees=0, above_055_max=None)
    rows = [dict(col, tier="x2", physics="v3", scenes=16, ours_gain=16, phi_max=0.58491),
            dict(col, tier="q2", physics="v5", scenes=0, ours_gain=0, phi_max=None),
            dict(col, tier="q3", physics="v5", scenes=8, ours_gain=8, phi_max=None)]
    monkeypatch.setattr(drop, "drop_scene_summary", lambda: rows)
    assert sf.drop_at_finest(3)["tier"] == "x2" and sf.drop_at_finest(3)["phi_max"] == 0.585
    v5 = sf.drop_at_finest(5)
    assert (v5["tier"], v5["spacing_mm"], v5["scenes"], v5["phi_max"]) == ("q3", 7.8, 8, None)
    assert sf.drop_at_finest(2) is None


def test_rule_replay_compares_rules_on_the_records_all_of_them_read(tmp_path):
    """A settled body with ejecta (history with E_bulk) and an older record without E_bulk:
    the internal-energy rule reads only the first, so with ``common`` both rules are
    replayed on it alone; only the internal rule decides it, and saves wall time."""
    from dataclasses import asdict

    from porosph import io
    from porosph import replication as rp
    from porosph.run.stop_rules import DecisionRule
    t = [0.01 * k for k in range(1, 41)]
    inside = [10 ** (-1 - 0.3 * k) for k in range(40)]
    for v, bulk in ((5.0, True), (6.0, False)):
        sc = rp.Scenario(0.35, 0.10, 0.06, v)
        h = dict(t=t, m1=[2.0] * 40, m1_tight=[2.0] * 40, E_kin_cm=[e + 1e-4 for e in inside])
        if bulk:
            h["E_bulk"] = [1e-4] * 40
        io.write_json_atomic(rp.record_path(sc, "x4", tmp_path, physics_version=3),
                             dict(status="ok", growth=True, early_stop=True, m1=2.0, m_t=1.0,
                                  E_init=1.0, m_p=0.5, E_diss=0.5, wall_s=100.0,
                                  stop_reason="t_end", t_stop=0.4,
                                  scenario=asdict(sc), history=h))
    rules = (DecisionRule(energy="total"), DecisionRule())
    every = studies.looser_rule_replay(tiers=("x4",), versions=(3,), rules=rules,
                                       root=tmp_path)
    assert [r["runs"] for r in every] == [2, 1]
    total, internal = studies.looser_rule_replay(tiers=("x4",), versions=(3,), rules=rules,
                                                 common=True, root=tmp_path)
    assert total["runs"] == internal["runs"] == 1
    assert (total["decided"], internal["decided"]) == (0, 1) and internal["wrong"] == 0
    assert internal["saved_h"] > 0 and total["saved_h"] == 0


def test_lattice_ladder_rows_per_tier_lattice_and_version(tmp_path):
    """The reference case's ladder: one row per (tier, lattice, version) with records, the
    bracket of those records beside the paper's 12.25 +- 0.25, quarter tiers on the
    axis-centred lattice only; a tier without records has no row."""
    import shutil
    from porosph import replication as rp
    src = rp.record_dir("q2", physics_version=3)
    files = sorted(src.glob("10cm-6cm-35pc-*_centred.json"))
    assert len(files) >= 2, "the committed q2 v3 records of the reference case"
    d = rp.record_dir("q2", tmp_path, 3)
    d.mkdir(parents=True)
    for f in files:
        shutil.copy(f, d / f.name)
    rows = studies.lattice_ladder(tiers=("x2", "q2", "q1.5"), versions=(2, 3), root=tmp_path)
    (row,) = rows
    b = rp.lattice_bracket(rp.load_records("q2", tmp_path, 3), (0.35, 0.10, 0.06),
                           anchor="centred")
    assert (row["tier"], row["solver"], row["lattice"], row["physics"]) == \
        ("q2", "quarter", "centred", "v3")
    assert row["ours"] == b.describe() and row["paper"] == "12.25 +- 0.25"
    assert row["dv_th"] == pytest.approx(b.v_th - 12.25) and row["runs"] == len(files)
    assert row["spacing_mm"] == pytest.approx(5.2)


def test_drop_scene_summary_counts_each_column(tmp_path):
    """Per column: scenes with a record, those the paper has, agreement with the paper's
    class, our gains, and the largest phi reached; a column without records counts zero."""
    rec = _copy_drop_record(tmp_path)
    x4, x3 = studies.drop_scene_summary(phis=(0.39, 0.40), speeds=(2.0, 5.0),
                                        columns=(("x4", 3), ("x3", 3)), root=tmp_path)
    assert (x4["scenes"], x4["with_paper_row"], x4["ours_gain"]) == (1, 1, 1)
    assert x4["paper_class_agrees"] == 0  # the paper: neutral; this record: gain
    assert x4["phi_max"] == pytest.approx(max(rec["history"]["phi_max"]))
    assert x4["above_055_max"] == pytest.approx(max(rec["history"]["f_phi55"]))
    assert (x3["scenes"], x3["with_paper_row"], x3["phi_max"]) == (0, 0, None)


def test_ladder_trend_and_lattice_shifts():
    """Thresholds on v = 10 + 0.3 Δ² (brackets ±1e-4) give v(0) = 10 and p = 2; the quarter
    row is taken where both solvers ran a spacing; other lattices and versions are left out,
    and fewer than three spacings give no trend; the lattice shift is taken where both
    lattices of one version are bracketed."""
    def row(tier, d, solver, v, lattice="centred", physics="v3"):
        return dict(tier=tier, spacing_mm=d, solver=solver, lattice=lattice, physics=physics,
                    v_th=v, err=1e-4)
    law = lambda d: 10.0 + 0.3 * d ** 2
    rows = [row("q4", 10.4, "quarter", law(10.4)), row("q3", 7.8, "quarter", law(7.8)),
            row("x2", 5.2, "full 3-D", 99.0), row("q2", 5.2, "quarter", law(5.2)),
            row("q1", 2.6, "quarter", law(2.6)), row("x1", 2.6, "full 3-D", 1.0, "corner"),
            row("x2", 5.2, "full 3-D", 7.0, "corner", "v2"),
            row("q1.5", 3.9, "quarter", 50.0, physics="v2"),
            dict(row("q3", 7.8, "quarter", None), err=None, physics="v2")]
    tr = studies.ladder_trend(rows, "centred", "v3", grid=[1.0, 5.0])
    assert tr["tiers"] == ["q4", "q3", "q2", "q1"]
    assert [c["median"] for c in tr["curve"]] == pytest.approx([law(1.0), law(5.0)], abs=1e-2)
    assert tr["v_continuum"]["median"] == pytest.approx(10.0, abs=1e-2)
    assert tr["order"]["median"] == pytest.approx(2.0, abs=1e-2)
    assert tr["v_paper_spacing"]["median"] == pytest.approx(law(2.6), abs=1e-2)
    assert studies.ladder_trend(rows, "centred", "v2") is None
    assert studies.ladder_trend(rows, "corner", "v3") is None

    shifts = studies.lattice_shifts(rows)
    assert [(x["spacing_mm"], x["corner"], x["centred"]) for x in shifts] == [(2.6, "x1", "q1")]
    assert shifts[0]["shift"] == pytest.approx(law(2.6) - 1.0)
    assert shifts[0]["err"] == pytest.approx(2e-4)


def test_benchmark_labels_name_the_code_not_its_commit():
    from porosph.replication.studies.data import code_label
    assert code_label("before: 25a14dd (full-buffer zeroing)") == \
        "earlier code (full-buffer zeroing)"
    assert code_label("after: chunk_reach") == "current code: chunk_reach"


def test_rule_in_use_is_validated_on_the_quarter_tiers_of_every_bulk_version(tmp_path):
    """The rule-in-use replay reads v3-v5 records of the x and q tiers: a quarter record at
    2.6 mm whose ejecta keep the total energy up is decided by the rule in use only, and a
    v2 record (no E_bulk series, outside BULK_VERSIONS) is not replayed."""
    from dataclasses import asdict

    from porosph import io
    from porosph import replication as rp
    t = [0.01 * k for k in range(1, 41)]
    inside = [10 ** (-1 - 0.3 * k) for k in range(40)]
    h = dict(t=t, m1=[2.0] * 40, m1_tight=[2.0] * 40, E_kin_cm=[e + 1e-4 for e in inside],
             E_bulk=[1e-4] * 40)
    for tier, version in (("q1", 5), ("x4", 2)):
        sc = rp.Scenario(0.35, 0.10, 0.06, 10.0)
        io.write_json_atomic(rp.record_path(sc, tier, tmp_path, physics_version=version),
                             dict(status="ok", growth=True, early_stop=True, m1=2.0, m_t=1.0,
                                  E_init=1.0, m_p=0.5, E_diss=0.5, wall_s=100.0,
                                  stop_reason="t_end", t_stop=0.4,
                                  scenario=asdict(sc), history=h))
    total, internal = studies.rule_in_use_replay(root=tmp_path)
    assert (total["energy"], internal["energy"]) == ("total", "internal")
    assert total["runs"] == internal["runs"] == 1
    assert (total["decided"], internal["decided"], internal["wrong"]) == (0, 1, 0)
    assert internal["fine_saved_h"] == internal["saved_h"] > 0


def test_an_appendix_bisection_refuses_bad_input_before_any_run(monkeypatch):
    import porosph.replication.runs as runs
    from porosph.replication.studies import lattices
    monkeypatch.setattr(runs, "bisect_threshold", lambda *a, **k: pytest.fail("ran"))
    with pytest.raises(ValueError, match="lattice='fcc' is unknown"):
        lattices.bisect_appendix("fcc")
    with pytest.raises(ValueError, match="no mirror symmetry"):
        lattices.bisect_appendix("hcp", "q2")
    import porosph.replication.timestep as ts
    monkeypatch.setattr(ts, "version_records", lambda t, v: {})
    with pytest.raises(ValueError, match="cubic corner lattice has no two-sided threshold"):
        lattices.bisect_appendix("hcp", "x3")


def test_an_appendix_bisection_starts_at_the_cubic_threshold_on_its_own_lattice(monkeypatch):
    import porosph.replication.runs as runs
    import porosph.replication.timestep as ts
    from porosph.replication.studies import lattices
    from porosph.replication.published import Scenario
    cubic = {Scenario(0.35, 0.10, 0.06, v): dict(status="ok", growth=g)
             for v, g in ((20.62, True), (21.12, False))}
    monkeypatch.setattr(ts, "version_records", lambda t, v: cubic)
    got = {}
    monkeypatch.setattr(runs, "bisect_threshold", lambda *a, **k: got.update(k) or {})
    lattices.bisect_appendix("rotated 10/20", "x3")
    assert (got["bracket"].v_grow, got["bracket"].v_frag) == (20.37, 21.37)
    assert (got["rotate_target"], got["rotate_projectile"]) == (10.0, 20.0)
    assert got["physics_version"] == 5 and got["checkpoint"]


def test_the_v5_ladder_reads_quarter_tiers_on_their_lattice_with_the_studys_runs(monkeypatch):
    """ladder_series: a quarter tier is read on the axis-centred lattice it runs, from the
    version's records with the time-step study's runs of the same numerics."""
    from porosph import replication as rp
    from porosph.replication import timestep
    from porosph.report import plotting as pl

    def rec(sc, grow):
        return dict(status="ok", growth=grow, m1=1.0, m_t=1.0, E_diss=0.0, E_init=1.0,
                    scenario=dict(phi=sc.phi, R_t=sc.R_t, R_p=sc.R_p, v=sc.v))
    runs = {"q2": [(13.9, True), (14.4, False)], "x3": [(20.62, True), (21.12, False)]}
    table = {}
    for t, vs in runs.items():
        anchor = "centred" if t == "q2" else "corner"
        table[t] = {s: rec(s, g) for s, g in
                    ((rp.Scenario(0.35, 0.10, 0.06, v, anchor=anchor), g) for v, g in vs)}
    asked = []
    monkeypatch.setattr(timestep, "version_records",
                        lambda t, v, root=None: asked.append((t, v)) or table.get(t, {}))
    got = {s["tier"]: s for s in rp.ladder_series(
        lambda c: (c["phi"], c["R_t_cm"], c["R_p_cm"]) == (0.35, 10.0, 6.0), version=5)}
    assert set(got) == {"q2", "x3"} and {v for _, v in asked} == {5}
    c, = got["q2"]["configs"]
    assert (c["ours_v_grow"], c["ours_v_frag"], got["q2"]["runs"]) == (13.9, 14.4, 2)
    # the quarter tier leads (finest), and a figure of the series alone draws no tier of ours
    lead = pl.finest_3d_tiers([(t, s["configs"]) for t, s in got.items()], "R_p_cm", ("phi",))
    assert lead == {(6.0, (0.35,)): "q2"}
    fig = pl.thresholds_figure([dict(c, ours_v_grow=30.0)], series=list(got.values()),
                               ours=False)
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert not any(lab.startswith("porosph ") and "mm" not in lab for lab in labels)


def test_thresholds_by_version_read_each_versions_runs_on_the_tiers_lattice(monkeypatch):
    """A version's bracket comes from timestep.version_records (the study's runs of its
    numerics included) and, at a quarter tier, from the axis-centred runs; a version
    without runs there shows a dash."""
    import porosph.replication.timestep as ts
    from porosph.replication.published import Scenario

    def rec(growth):
        return dict(status="ok", growth=growth)
    c = (0.35, 0.10, 0.06)
    recs = {("x4", 5): {Scenario(*c, 21.0): rec(True), Scenario(*c, 22.0): rec(False)},
            ("q1", 5): {Scenario(*c, 10.0, anchor="centred"): rec(True),
                        Scenario(*c, 11.0, anchor="centred"): rec(False),
                        Scenario(*c, 9.0): rec(False)}}  # a corner run: not read at q1
    monkeypatch.setattr(ts, "version_records", lambda t, v, root=None: recs.get((t, v), {}))
    rows = {r["tier"]: r for r in studies.thresholds_by_version([c], ("x4", "q1"), (3, 5))}
    assert rows["x4"]["v5"] == "21.5 +- 0.5" and rows["x4"]["v3"] == "—"
    assert rows["q1"]["v5"] == "10.5 +- 0.5"
    assert rows["q1"]["|Δv_th| v5"] == pytest.approx(1.75)


def test_the_lattice_ladder_reads_a_versions_runs_as_the_verdict_does(monkeypatch):
    """Without a root, each version's rungs come from timestep.version_records (the
    time-step study's runs of its numerics included)."""
    import porosph.replication.timestep as ts
    from porosph.replication.published import Scenario
    c = (0.35, 0.10, 0.06)
    recs = {("x3", 5): {Scenario(*c, 20.62): dict(status="ok", growth=True, wall_s=3600.0),
                        Scenario(*c, 21.12): dict(status="ok", growth=False, wall_s=0.0)}}
    monkeypatch.setattr(ts, "version_records", lambda t, v, root=None: recs.get((t, v), {}))
    (row,) = studies.lattice_ladder(c, tiers=("x3",), versions=(5,))
    assert (row["lattice"], row["ours"], row["runs"]) == ("corner", "20.87 +- 0.25", 2)
    assert row["wall_h"] == pytest.approx(1.0)
