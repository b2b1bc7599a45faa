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
