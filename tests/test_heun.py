"""NumericalSettings.integrator='heun': second-order Runge-Kutta (two evaluations per step)
beside the frozen kick-drift-kick leapfrog."""
import numpy as np
import pytest

from porosph.material import RHO_S, SHEAR_TO_BULK, bulk_modulus
from porosph.physics import frozen_material, frozen_settings
from porosph.scenes import block, collision
from porosph.solvers.symmetry import MirrorIntegrator
from porosph.sph import diagnostics as dg
from porosph.sph.integrator import Integrator, NumericalSettings
from collision_state import advanced_collision
from wave_front import front_speed

HEUN = frozen_settings(5, integrator="heun")
MAT = frozen_material(5)


def _elastic_block(n_steps, settings, t_end=2e-4):
    d = 0.01
    P = block((8, 8, 8), d, 0.35)
    P.v[:, 0] = 1e-3 * np.sin(2 * np.pi * P.x[:, 2] / 0.08)  # a small shear wave
    it = Integrator(P, d, settings, material=MAT)
    for _ in range(n_steps):
        it.step(t_end / n_steps)
    Q = it.P.in_original_order()
    return np.concatenate([Q.x.ravel(), 1e-2 * Q.v.ravel()])


@pytest.mark.parametrize("settings", [HEUN, frozen_settings(5)], ids=["heun", "kdk"])
def test_second_order_in_the_step(settings):
    """Halving a fixed step shrinks the change of the end state about fourfold."""
    y = [_elastic_block(n, settings) for n in (8, 16, 32)]
    d1, d2 = np.abs(y[0] - y[1]).max(), np.abs(y[1] - y[2]).max()
    assert 3.0 < d1 / d2 < 5.5


def test_p_wave_speed():
    phi, dx = 0.35, 0.01
    P = block((24, 24, 60), dx, phi)
    v0 = 2e-3
    P.v[:, 2] = np.where(P.x[:, 2] < 0, 0.5 * v0, -0.5 * v0)
    it = Integrator(P, dx, HEUN, material=MAT)
    K = bulk_modulus(phi)
    c_p = np.sqrt((K + 4 / 3 * SHEAR_TO_BULK * K) / (phi * RHO_S))
    c = front_speed(it, lambda x: (np.abs(x[:, 0]) < 3 * dx) & (np.abs(x[:, 1]) < 3 * dx), dx, v0)
    assert c == pytest.approx(c_p, rel=0.05)


def test_collision_conserves_momentum_and_closes_the_energy_budget():
    sc, it, e0, p0 = advanced_collision(HEUN, MAT, t_end=0.003)
    p1, _ = dg.momentum(it.P)
    assert np.linalg.norm(p1 - p0) / (sc.m_p * sc.v) < 1e-12
    eb = dg.energy_budget(it.P)
    assert abs(eb["total"] - e0) / sc.e_init < 2e-3
    assert it.nlist.builds > 2  # rebuilt mid-run: the carried start-of-step state followed


def test_with_the_group_codes_other_defaults_momentum_and_energy_still_close():
    """Heun with variable h and the viscosity on the support (the dissipation study's
    group_code variant): the pieces compose without breaking the conservation laws."""
    from porosph.replication.dissipation import VARIANTS
    st = frozen_settings(5, **VARIANTS["group_code"])
    sc, it, e0, p0 = advanced_collision(st, MAT, t_end=0.003)
    p1, _ = dg.momentum(it.P)
    assert np.linalg.norm(p1 - p0) / (sc.m_p * sc.v) < 1e-12
    eb = dg.energy_budget(it.P)
    assert abs(eb["total"] - e0) / sc.e_init < 2e-3
    assert it._hv is not None and np.ptp(it._hv) > 0  # the lengths do follow the volumes


def test_refused_where_the_predictor_is_not_mirrored_and_for_unknown_names():
    q = collision(0.04, 0.02, 0.35, 10.0, 0.008, anchor="centred", geometry="quarter")
    with pytest.raises(ValueError, match="integrator='heun' runs in the full 3-D solver only"):
        MirrorIntegrator(q.particles, q.spacing, HEUN, material=MAT)
    with pytest.raises(ValueError, match="integrator='rk4' is unknown"):
        NumericalSettings(integrator="rk4")
