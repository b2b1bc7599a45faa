"""Clear-cut outcomes of the paper's reference pair at a coarse spacing (12 mm).

10cm-6cm-35 % grows at 5 m/s (paper: fragment-porosity runs and Table 4 growth rows) and
fragments at 25 m/s (a destructive run of the paper's fragment-porosity figure).  Speeds
near the threshold (12.25 m/s) need finer spacings (see shared notes, pitfalls)."""
import numpy as np
import pytest

from porosph.scenes import collision
from porosph.run.simulation import run_collision


@pytest.mark.slow
def test_reference_pair_fragments_at_25_m_s():
    rec = run_collision(collision(0.10, 0.06, 0.35, 25.0, 0.012), progress=False)
    assert rec["stop_reason"] == "fragmented"
    assert rec["growth"] is False and rec["m1"] < rec["m_t"]
    assert rec["t_stop"] < 0.7  # paper: break-up always within 0.7 s
    assert rec["momentum_drift"] < 1e-12
    assert rec["energy_error"] < 2e-3
    assert rec["n_fragments"] > 2
    assert rec["t_decided"] is None
    # the fragments' bulk motion is part of the kinetic energy in the CM frame (Koenig), and
    # after break-up the pieces fly apart
    h = rec["history"]
    bulk, kin = np.array(h["E_bulk"]), np.array(h["E_kin_cm"])
    assert np.all(bulk >= 0.0) and np.all(bulk <= kin * (1 + 1e-9) + 1e-12)
    assert bulk[-1] > 0.1 * kin[-1]


#: the run-control tests below pin physics v2, the version they were sized on (under v3 the
#: merged body at 12 mm rings past 0.3 s before the growth decision)
V = 2


@pytest.mark.slow
def test_reference_pair_grows_at_5_m_s():
    rec = run_collision(collision(0.10, 0.06, 0.35, 5.0, 0.012), t_end=0.3, progress=False,
                        physics_version=V)
    assert rec["physics_version"] == V
    assert rec["stop_reason"] == "t_end"
    assert rec["growth"] is True
    assert rec["m1"] == pytest.approx(rec["m_t"] + rec["m_p"], rel=1e-9)  # perfect sticking
    assert rec["E_diss"] == pytest.approx(rec["E_init"], rel=0.01)
    assert rec["phi_largest"] > 0.35  # the merged body is compacted
    assert rec["energy_error"] < 2e-3
    # the record's energy split accounts for the collision energy
    e = rec["energy"]
    split = e["kinetic_cm_frame"] + e["elastic"] + e["plastic"] + e["artificial_viscosity"]
    assert split == pytest.approx(rec["E_init"], rel=2e-3)
    assert np.all(np.diff(rec["history"]["t"]) > 0)
    # one merged body: no kinetic energy of fragments moving apart
    assert rec["history"]["E_bulk"][-1] == 0.0
    # the growth decision was taken on the way and agrees with the end state
    assert rec["t_decided"] is not None and rec["t_decided"] < 0.3
    assert rec["m1_decided"] == pytest.approx(rec["m1"], rel=0.01)
    # and is never taken in a run that fragments (the 25 m/s run above never decides)


@pytest.mark.slow
def test_early_stop_gives_the_full_run_outcome_sooner():
    full = run_collision(collision(0.10, 0.06, 0.35, 5.0, 0.012), t_end=0.3, progress=False,
                         physics_version=V)
    short = run_collision(collision(0.10, 0.06, 0.35, 5.0, 0.012), t_end=0.3, progress=False,
                          early_stop=True, physics_version=V)
    assert short["stop_reason"] == "decided" and short["t_stop"] < full["t_stop"]
    assert short["growth"] is full["growth"] is True
    assert short["m1"] == pytest.approx(full["m1"], rel=0.01)
    assert short["t_stop"] == pytest.approx(full["t_decided"])


def test_decision_rule_validates_its_parameters():
    from porosph.run.simulation import DecisionRule
    with pytest.raises(ValueError, match="tight_link"):
        DecisionRule(tight_link=3.0)
    r = DecisionRule()
    assert r.quiet(1e-6, 1.0, 2.0, 1.0) and not r.quiet(1e-4, 1.0, 2.0, 1.0)
    assert not r.quiet(1e-6, 1.0, 1.0, 1.0)  # a crack at the tight link: not decided


def test_internal_energy_rule_ignores_ejecta_but_not_a_linked_piece():
    """A settled body with ejecta flying off: the total kinetic energy stays at the
    ejecta's 1e-4 E_init, so the total-energy rule never decides; the internal-energy rule
    (the rule in use) subtracts the bodies' bulk motion and decides.  A piece still linked
    to the body moves inside it (no bulk motion): neither rule decides.  No E_bulk:
    undecidable."""
    from porosph.run.simulation import DecisionRule
    t = [0.01 * k for k in range(1, 31)]
    inside = [10 ** (-1 - 0.3 * k) for k in range(30)]
    ejecta = dict(t=t, m1=[2.0] * 30, m1_tight=[2.0] * 30,
                  E_kin_cm=[e + 1e-4 for e in inside], E_bulk=[1e-4] * 30)
    total, internal = DecisionRule(energy="total"), DecisionRule(energy="internal")
    assert DecisionRule() == internal
    assert total.decide(ejecta, 1.0, 1.0) is None
    i = internal.decide(ejecta, 1.0, 1.0)
    assert i is not None and i == total.decide(dict(ejecta, E_kin_cm=inside), 1.0, 1.0)
    linked = dict(ejecta, E_bulk=[0.0] * 30)
    assert internal.decide(linked, 1.0, 1.0) is None
    old = {k: v for k, v in ejecta.items() if k != "E_bulk"}
    assert internal.kinetic(old, -1) is None and internal.decide(old, 1.0, 1.0) is None
    with pytest.raises(ValueError, match="energy"):
        DecisionRule(energy="bulk")


def test_decision_from_history_matches_the_rule():
    """The after-the-fact decision used for validation: quiet for `hold` seconds, never
    after fragmentation; a kinetic-energy plateau above the threshold (a drifting piece)
    is never decided."""
    from porosph.run.simulation import DecisionRule
    t = [0.01 * k for k in range(1, 31)]
    settled = dict(t=t, m1=[2.0] * 30, m1_tight=[2.0] * 30,
                   E_kin_cm=[10 ** (-1 - 0.3 * k) for k in range(30)], E_bulk=[0.0] * 30)
    r = DecisionRule()
    i = r.decide(settled, 1.0, 1.0)
    first_quiet = next(k for k, e in enumerate(settled["E_kin_cm"]) if e < 1e-5)
    assert i is not None and t[i] - t[first_quiet] == pytest.approx(0.05)
    drifting = dict(settled, E_kin_cm=[1e-4] * 30)
    assert r.decide(drifting, 1.0, 1.0) is None
    broken = dict(settled, m1=[2.0] * 10 + [0.9] * 20)
    assert r.decide(broken, 1.0, 1.0) is None
