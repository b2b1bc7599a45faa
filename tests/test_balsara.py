"""NumericalSettings.balsara: the viscosity scaled by the pair mean of Balsara's factor
|div v|/(|div v| + |curl v| + 1e-4 c/h), computed in the kernel-gradient correction pass."""
import numpy as np
import pytest

from porosph.physics import frozen_material, frozen_settings
from porosph.scenes import block
from porosph.sph import diagnostics as dg
from porosph.sph.columns import BAL
from porosph.sph.correction import balsara_factor
from porosph.sph.integrator import Integrator, NumericalSettings
from collision_state import advanced_collision, quarter_and_full

ON = frozen_settings(5, balsara=True)
MAT = frozen_material(5)


def test_the_factor_is_one_in_compression_and_zero_in_rigid_rotation():
    a = 10.0  # |div v| = 30/s against the floor 1e-4 c/h = 0.5/s
    assert balsara_factor(-a, 0, 0, 0, -a, 0, 0, 0, -a, 50.0, 100.0) == pytest.approx(30 / 30.5)
    assert balsara_factor(0, -a, 0, a, 0, 0, 0, 0, 0, 50.0, 100.0) == 0.0
    assert 0.0 < balsara_factor(-a, -a, 0, a, 0, 0, 0, 0, 0, 50.0, 100.0) < 1.0


@pytest.mark.parametrize("pairs", ["half", "full"])
def test_factors_of_a_rotating_and_of_a_compressed_block(pairs):
    d = 0.01
    inner = None
    got = {}
    for name, field in (("rotation", lambda x: np.cross([0.0, 0.0, 5.0], x)),
                        ("compression", lambda x: -300.0 * x)):  # far above 1e-4 c/h
        P = block((10, 10, 10), d, 0.35)
        P.v[:] = field(P.x)
        it = Integrator(P, d, ON, material=MAT, pairs=pairs)
        inner = np.all(np.abs(it.P.x) < 2.5 * d, axis=1)
        got[name] = it._D[inner, BAL]
    assert got["rotation"].max() < 1e-6
    assert got["compression"].min() > 0.999


def test_off_leaves_every_factor_at_one():
    P = block((8, 8, 8), 0.01, 0.35)
    P.v[:] = np.cross([0.0, 0.0, 5.0], P.x)
    it = Integrator(P, 0.01, frozen_settings(5), material=MAT)
    assert np.all(it._D[:, BAL] == 1.0)


def test_refused_without_the_correction_pass():
    with pytest.raises(ValueError, match="balsara=True needs gradient_correction"):
        NumericalSettings(balsara=True)


def test_collision_conserves_momentum_and_closes_the_energy_budget():
    sc, it, e0, p0 = advanced_collision(ON, MAT, t_end=0.003)
    p1, _ = dg.momentum(it.P)
    assert np.linalg.norm(p1 - p0) / (sc.m_p * sc.v) < 1e-12
    eb = dg.energy_budget(it.P)
    assert abs(eb["total"] - e0) / sc.e_init < 3e-3 and eb["artificial_viscosity"] > 0
    assert (it._D[:, BAL] < 0.5).any() and (it._D[:, BAL] > 0.9).any()


def test_the_quarter_solver_follows_the_full_one_with_the_switch():
    args = (0.04, 0.02, 0.35, 10.0, 0.006)
    _, itq, F, Q, j = quarter_and_full(args, ON, MAT, t_end=0.004)
    assert (itq._Dc[:, BAL] < 0.5).any()  # the switch acted
    assert np.abs(F.x[j] - Q.x).max() < 1e-12
    assert np.abs(F.v[j] - Q.v).max() < 1e-10 * args[3]
