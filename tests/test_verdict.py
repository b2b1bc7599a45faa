"""The verdict's choice of spacing: quarter tiers count, on the lattice they run."""
from porosph import replication as rp
from porosph.report import verdict as vd


def _records(anchor):
    mk = lambda v: rp.Scenario(0.35, 0.10, 0.06, v, anchor=anchor)
    return {mk(10.0): dict(status="ok", growth=True), mk(11.0): dict(status="ok", growth=False)}


def test_a_quarter_tier_is_judged_on_its_axis_centred_lattice(monkeypatch):
    monkeypatch.setattr(rp, "load_records", lambda t, physics_version=None: _records("centred"))
    (b,) = vd._brackets([(0.35, 0.10, 0.06)], "q1", 3)
    assert (b.v_grow, b.v_frag) == (10.0, 11.0)
    (b,) = vd._brackets([(0.35, 0.10, 0.06)], "x1", 3)  # the full tiers: the corner lattice
    assert b.kind == "none"


def test_the_finest_spacing_wins_and_the_full_solver_first_at_equal_spacing(monkeypatch):
    have = {"q1": _records("centred"), "x1": _records("corner"), "x2": _records("corner")}
    monkeypatch.setattr(rp, "load_records", lambda t, physics_version=None: have.get(t, {}))
    assert vd.best_common_tier([(0.35, 0.10, 0.06)], 3)[0] == "x1"
    del have["x1"]
    t, _ = vd.best_common_tier([(0.35, 0.10, 0.06)], 3)
    assert t == "q1" and "quarter symmetry" in vd._spacing(t)
