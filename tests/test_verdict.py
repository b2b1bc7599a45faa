"""The verdict's choice of spacing: quarter tiers count, on the lattice they run."""
from porosph import replication as rp
from porosph.replication import timestep
from porosph.report import verdict as vd


def _records(anchor):
    mk = lambda v: rp.Scenario(0.35, 0.10, 0.06, v, anchor=anchor)
    return {mk(10.0): dict(status="ok", growth=True), mk(11.0): dict(status="ok", growth=False)}


def test_a_quarter_tier_is_judged_on_its_axis_centred_lattice(monkeypatch):
    monkeypatch.setattr(timestep, "version_records", lambda t, version: _records("centred"))
    (b,) = vd._brackets([(0.35, 0.10, 0.06)], "q1", 3)
    assert (b.v_grow, b.v_frag) == (10.0, 11.0)
    (b,) = vd._brackets([(0.35, 0.10, 0.06)], "x1", 3)  # the full tiers: the corner lattice
    assert b.kind == "none"


def test_the_finest_spacing_wins_and_the_full_solver_first_at_equal_spacing(monkeypatch):
    have = {"q1": _records("centred"), "x1": _records("corner"), "x2": _records("corner")}
    monkeypatch.setattr(timestep, "version_records", lambda t, version: have.get(t, {}))
    assert vd.best_common_tier([(0.35, 0.10, 0.06)], 3)[0] == "x1"
    del have["x1"]
    t, _ = vd.best_common_tier([(0.35, 0.10, 0.06)], 3)
    assert t == "q1" and "quarter symmetry" in vd._spacing(t)


def test_verdicts_resting_only_on_7_8_or_10_4_mm_are_provisional():
    rows = [dict(claim=f"c{t}", paper="1", ours="1", tier=vd._spacing(t) if t else "-",
                 verdict=vd.PARTLY if t else vd.MISSING) for t in ("q1", "x2", "x3", "x4", None)]
    for r in rows:
        r["provisional"] = vd.is_provisional(r)
    assert [r["provisional"] for r in rows] == [False, False, True, True, False]
    line2 = vd.headline(rows, 3)[1]
    assert "2 of 5 verdicts rest only on 7.8 or 10.4 mm and are provisional" in line2
    assert "1 more may still move" in line2
    one = vd.headline([r for r in rows if r["tier"] != vd._spacing("x4")], 3)[1]
    assert "1 of 4 verdicts rests only on 7.8 or 10.4 mm and is provisional" in one


def _lattice_records(brackets):
    """Records of the reference case per appendix lattice name ('cubic' too): (grow, frag)."""
    from porosph.replication.studies.lattices import APPENDIX_LATTICES
    out = {}
    for name, (g, f) in brackets.items():
        kw = APPENDIX_LATTICES.get(name, {})
        for v, grow in ((g, True), (f, False)):
            if v is not None:
                out[rp.Scenario(0.35, 0.10, 0.06, v, **kw)] = dict(status="ok", growth=grow)
    return out


def test_the_appendix_is_judged_by_bisected_shifts_not_by_far_outcomes(monkeypatch):
    from porosph.replication.studies.lattices import appendix_shifts
    # cubic 20.5 +- 0.5; hcp +0.5 +- 1.0 (paper 0 +- 0.5): agrees; 0/20 +3.0 +- 1.0
    # (paper +0.75 +- 0.75): does not; 10/20 +1.0 +- 1.0: agrees
    recs = _lattice_records({"cubic": (20.0, 21.0), "hcp": (20.5, 21.5),
                             "rotated 0/20": (23.0, 24.0), "rotated 10/20": (21.0, 22.0)})
    rows = {r["lattice"]: r for r in appendix_shifts(recs)}
    assert [rows[k]["agree"] for k in ("hcp", "rotated 0/20", "rotated 10/20")] == \
        [True, False, True]
    assert (rows["hcp"]["paper_shift"], rows["rotated 0/20"]["paper_shift"]) == (0.0, 0.75)
    monkeypatch.setattr(timestep, "version_records",
                        lambda t, version: recs if t == "x3" else {})
    row = vd._appendix(5)
    assert (row["tier"], row["verdict"]) == (vd._spacing("x3"), vd.PARTLY)
    assert "hcp +0.50 +- 1.00" in row["ours"]


def test_appendix_outcomes_without_a_bisected_shift_leave_the_claim_undetermined(monkeypatch):
    # every lattice grows at the paper's speeds (as at 10.4 mm): outcomes, no shift
    recs = _lattice_records({"cubic": (20.0, 21.0), "hcp": (12.5, None),
                             "rotated 0/20": (13.5, None), "rotated 10/20": (13.5, None)})
    monkeypatch.setattr(timestep, "version_records",
                        lambda t, version: recs if t == "x4" else {})
    row = vd._appendix(3)
    assert (row["tier"], row["verdict"]) == (vd._spacing("x4"), vd.UNDETERMINED)
    assert row["ours"] == "hcp > 12.5, rotated 0/20 > 13.5, rotated 10/20 > 13.5"


def test_a_quarter_tiers_twin_of_a_table_row_counts_as_that_row(monkeypatch):
    row = rp.Scenario(0.45, 0.10, 0.06, 2.5)
    twin = rp.tier_scenario(row, "q1.5")
    assert twin.anchor == "centred"
    monkeypatch.setattr(timestep, "version_records",
                        lambda t, version: {twin: dict(status="ok", growth=True)})
    assert row in vd._tier_records("q1.5", 5) and twin not in vd._tier_records("q1.5", 5)
    assert row not in vd._tier_records("x3", 5)  # a full tier keeps the lattice it ran


def test_the_fidelity_box_says_which_side_of_the_paper_a_family_lies():
    from porosph.report.findings import fidelity_box
    f = dict(reference=[], av_share=None, drop=[], centred_shift=None,
             dissipation=[dict(family="10cm-6cm-15%", frozen="9.78 +- 0.5", to_paper=-3.03,
                               variants=[]),
                          dict(family="x", frozen="5 +- 0.5", to_paper=1.25, variants=[])])
    box = fidelity_box(f)
    assert "9.78 ± 0.5 m/s, 3.03 above the paper's" in box
    assert "1.25 below the paper's" in box
    assert "drop scenes" not in box.split("No setting is frozen")[1]
    box = fidelity_box(dict(f, drop_settings=dict(tier="x3", phi=[0.4, 0.5], settings=8,
                                                  runs=24, grow=24, phi_max=0.595)))
    assert "(φ 40–50 %) gain mass in 24 of 24 runs over 8 settings (φ_max 0.595)" in box
    box = fidelity_box(dict(f, drop_settings=dict(tier="x3", phi=[0.4, 0.5], settings=8,
                                                  runs=24, grow=24, phi_max=None)))
    assert "over 8 settings." in box and "φ_max" not in box.split("No setting")[1]


def test_drop_settings_count_only_settings_with_every_scene(monkeypatch):
    from porosph.replication import dissipation
    from porosph.replication.studies import findings as sf
    row = dict(variant="a", growth=True, phi_max=0.57)
    rows = [row] * 3 + [dict(row, variant="b", growth=False, phi_max=0.6)] * 2
    monkeypatch.setattr(dissipation, "drop_table", lambda: rows)
    assert sf.drop_settings() == dict(tier=dissipation.TIER, phi=[0.4, 0.5], settings=1,
                                      runs=3, grow=3, phi_max=0.57)
    monkeypatch.setattr(dissipation, "drop_table", lambda: [dict(row, phi_max=None)] * 3)
    assert sf.drop_settings()["phi_max"] is None
    monkeypatch.setattr(dissipation, "drop_table", lambda: [])
    assert sf.drop_settings() is None


def test_the_performance_box_prices_the_quarter_run_against_its_target():
    from porosph.report.findings import performance_box
    p = dict(costs=[], reference_wall=[], early_stop=None, rule_in_use=None, cube=None,
             profile=None, block_steps=None, steps={},
             quarter_budget=dict(physics="v5", v=12.25, steps=14546, wall_min=27.4,
                                 pair_loop_min=14.1, ms_per_step=113.0,
                                 ms_per_step_needed=24.7))
    box = performance_box(p)
    assert "takes 14,546 steps to its decision (12.25 m/s): 27 min" in box
    assert "the pair loop alone 14 min" in box and "needs 25 ms per step, not 113" in box
    assert "6-minute" not in performance_box(dict(p, quarter_budget=None))


def test_the_fidelity_box_calls_the_drop_absent_only_when_every_scene_gains():
    from porosph.report.findings import fidelity_box
    f = dict(reference=[], av_share=None, centred_shift=None, dissipation=[])
    v3 = dict(spacing_mm=5.2, physics_version=3, scenes=9, ours_gain=9, with_paper_row=7,
              paper_class_agrees=2, phi_max=0.575)
    v5 = dict(v3, spacing_mm=7.8, physics_version=5, scenes=10, ours_gain=10, phi_max=None)
    box = fidelity_box(dict(f, drop=[v3, v5]))
    assert ("The drop at φ ≥ 37 % is absent: of the drop scenes, 9 of 9 gain mass at 5.2 mm "
            "(v3; 2 of the 7 with a paper row in its class, φ_max 0.575); 10 of 10 gain mass "
            "at 7.8 mm (v5; 2 of the 7 with a paper row in its class).") in box
    box = fidelity_box(dict(f, drop=[v3, dict(v5, ours_gain=8)]))
    assert "absent" not in box and "Of the drop scenes at φ ≥ 37 %, 9 of 9" in box
    assert "; 8 of 10 gain mass" in box
    assert "drop" not in fidelity_box(dict(f, drop=[]))
