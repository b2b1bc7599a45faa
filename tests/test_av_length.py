"""NumericalSettings.av_length: the viscosity's length l in mu_ij = l v.r/(r^2 + 0.01 l^2)
(1: Monaghan's, the frozen setting; 2: the kernel support, the group code's convention)."""
import numpy as np
import pytest

from porosph.sph import diagnostics as dg
from porosph.sph.equations import pair_terms
from porosph.sph.columns import BAL, INVRHO, PACK_WIDTH, SOUND
from porosph.sph.integrator import NumericalSettings
from collision_state import advanced_collision


def _pair(l_over_h, wz=-3.0, dz=0.012, h=0.012, alpha=1.0, beta=2.0):
    D = np.zeros((2, PACK_WIDTH))
    D[:, BAL] = 1.0  # no Balsara switch
    D[:, SOUND] = (40.0, 60.0)
    D[:, INVRHO] = (1 / 900.0, 1 / 1100.0)
    D[0, 5] = wz  # particle 0 moves towards 1 (which sits at -dz)
    hav = l_over_h * h
    out = pair_terms(D, 0, 1, 0.0, 0.0, dz, dz * dz, h, 1 / h, h ** -5, 1e-24 * h * h,
                     0.01 * hav * hav, 0, alpha, beta, hav)
    return out[9], out[10]


def test_viscosity_of_one_pair_follows_the_formula_for_either_length():
    """Pi_ij = (-alpha cbar mu + beta mu^2)/rhobar with mu = l w.r/(r^2 + 0.01 l^2)."""
    h, dz, wz = 0.012, 0.012, -3.0
    for L in (1.0, 2.0):
        l = L * h
        mu = l * wz * dz / (dz * dz + 0.01 * l * l)
        expect = (-1.0 * 50.0 * mu + 2.0 * mu * mu) * 0.5 * (1 / 900.0 + 1 / 1100.0)
        pi, mmu = _pair(L, wz, dz, h)
        assert pi == pytest.approx(expect, rel=1e-14)
        assert mmu == pytest.approx(-mu, rel=1e-14)
    # on the support the group code's viscosity is about twice ours (linear term) here
    assert _pair(2.0)[0] / _pair(1.0)[0] == pytest.approx(2.0, rel=0.1)


def test_receding_pairs_feel_no_viscosity_at_either_length():
    for L in (1.0, 2.0):
        assert _pair(L, wz=+3.0) == (0.0, 0.0)


def test_validation_names_the_parameter_and_its_range():
    with pytest.raises(ValueError, match=r"av_length.*\[0.5, 4.0\]"):
        NumericalSettings(av_length=8.0)


@pytest.fixture(scope="module")
def support_length_collision():
    return advanced_collision(NumericalSettings(av_length=2.0, gradient_correction=True,
                                                av_sound="bulk"))


def test_momentum_and_energy_budget_hold_with_the_support_length(support_length_collision):
    sc, it, e0, p0 = support_length_collision
    p1, _ = dg.momentum(it.P)
    assert np.linalg.norm(p1 - p0) / (sc.m_p * sc.v) < 1e-12
    eb = dg.energy_budget(it.P)
    assert abs(eb["total"] - e0) / sc.e_init < 2e-3
    assert eb["artificial_viscosity"] > 0


def test_the_support_length_dissipates_more_than_monaghans():
    """The same short collision: the larger length puts more energy into viscous heat."""
    base = NumericalSettings(gradient_correction=True, av_sound="bulk")
    heat = {}
    for L in (1.0, 2.0):
        sc, it, e0, p0 = advanced_collision(NumericalSettings(
            **{**base.__dict__, "av_length": L}), t_end=0.002)
        heat[L] = dg.energy_budget(it.P)["artificial_viscosity"] / sc.e_init
    assert heat[2.0] > 1.3 * heat[1.0] > 0


def test_the_frozen_length_is_bit_identical_to_the_default():
    sc, a, _, _ = advanced_collision(NumericalSettings(), t_end=0.001)
    _, b, _, _ = advanced_collision(NumericalSettings(av_length=1.0), t_end=0.001)
    assert np.array_equal(a.P.x, b.P.x) and np.array_equal(a.P.v, b.P.v)
