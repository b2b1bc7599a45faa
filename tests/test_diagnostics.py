import numpy as np
import pytest

from porosph.sph import diagnostics as dg
from porosph.sph.particles import Particles


def test_fof_and_masses():
    rng = np.random.default_rng(0)
    a = rng.uniform(0, 1, (200, 3))
    b = rng.uniform(0, 0.5, (50, 3)) + 5.0
    c = np.array([[20.0, 0, 0]])
    x = np.concatenate([a, b, c])
    m = np.ones(len(x))
    labels = dg.fragments(x, 0.5)
    masses, ranked = dg.fragment_masses(labels, m)
    np.testing.assert_allclose(masses, [200, 50, 1])
    assert np.all(ranked[:200] == 0) and np.all(ranked[200:250] == 1) and ranked[-1] == 2


def test_classify_paper_rules():
    mt, mp = 2.93, 0.63
    assert dg.classify(mt + 0.5 * mp, 0.01, mt, mp) == dict(growth=True, neutral=False)
    assert dg.classify(mt - 0.1, 0.5, mt, mp)["growth"] is False
    # bouncing: both bodies keep their masses within 6 % of m_p
    assert dg.classify(mt + 0.03 * mp, 0.97 * mp, mt, mp) == dict(growth=True, neutral=True)
    assert dg.classify(mt - 0.05 * mp, 0.95 * mp, mt, mp) == dict(growth=False, neutral=True)
    assert dg.classify(mt + 0.07 * mp, 0.93 * mp, mt, mp)["neutral"] is False


def test_bulk_kinetic_energy_and_histograms():
    labels = np.array([0, 0, 1, 1])
    m = np.array([1.0, 1.0, 1.0, 1.0])
    v = np.array([[1.0, 0, 0], [1.0, 0, 0], [-1.0, 0, 0], [-1.0, 0, 0]])
    assert dg.bulk_kinetic_energy(labels, m, v) == pytest.approx(2.0)
    v2 = v + np.array([5.0, 0, 0])  # Galilean invariant
    assert dg.bulk_kinetic_energy(labels, m, v2) == pytest.approx(2.0)
    rho = np.array([700.0, 700.0, 1000.0, 1000.0])
    hst = dg.filling_factor_histograms(labels, np.array([1.0, 1.0, 2.0, 2.0]), rho,
                                       bins=[0.3, 0.4, 0.6])
    assert hst["number"] == [1, 1] and hst["mass"] == [2.0, 4.0]


def test_energy_budget_of_state_at_rest_is_zero():
    P = Particles.create(np.zeros((3, 3)), np.zeros((3, 3)), np.ones(3), np.full(3, 700.0),
                         np.full(3, 1e5), np.zeros(3))
    eb = dg.energy_budget(P)
    assert all(abs(val) < 1e-15 for val in eb.values())


def test_receding_piece_of_two_rigid_blocks():
    # a 3 kg block at rest and a 1 kg block moving away along x at 0.4 m/s: all the kinetic
    # energy in the CM frame is the blocks moving apart, 1/2 mu v^2 with mu = 0.75 kg
    g = np.stack(np.meshgrid(*[np.arange(3) * 0.01] * 3, indexing="ij"), -1).reshape(-1, 3)
    x = np.vstack([g, g + [0.2, 0.0, 0.0]])
    m = np.r_[np.full(27, 3 / 27), np.full(27, 1 / 27)]
    v = np.zeros_like(x)
    v[27:, 0] = 0.4
    r = dg.receding_piece(x, v, m, link=0.015)
    assert r["n_fragments"] == 2 and r["m1"] == pytest.approx(3) and r["m2"] == pytest.approx(1)
    assert r["separation_m"] == pytest.approx(0.2)
    assert r["receding_speed_ms"] == pytest.approx(0.4)
    assert r["E_kin_cm"] == pytest.approx(0.5 * 0.75 * 0.4 ** 2)
    assert r["bulk_share"] == pytest.approx(1.0)
    v[27:, 0] = -0.4  # approaching
    assert dg.receding_piece(x, v, m, link=0.015)["receding_speed_ms"] == pytest.approx(-0.4)
    with pytest.raises(ValueError, match="one body"):
        dg.receding_piece(x[:27], v[:27], m[:27], link=0.015)
