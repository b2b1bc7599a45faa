"""NumericalSettings.integrator='heun': second-order Runge-Kutta (two evaluations per step)
beside the frozen kick-drift-kick leapfrog."""
import numpy as np
import pytest

from porosph.material import RHO_S, SHEAR_TO_BULK, bulk_modulus
from porosph.physics import frozen_material, frozen_settings
from porosph.scenes import block, collision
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


def test_refused_in_the_axisymmetric_solver_and_for_unknown_names():
    from porosph.solvers.axisym import AxisymIntegrator
    a = collision(0.04, 0.02, 0.35, 10.0, 0.008, geometry="axisym")
    with pytest.raises(ValueError, match="integrator='heun' runs in the full 3-D and quarter"):
        AxisymIntegrator(a.particles, a.spacing, frozen_settings(2, integrator="heun"),
                         material=frozen_material(2))
    with pytest.raises(ValueError, match="integrator='rk4' is unknown"):
        NumericalSettings(integrator="rk4")


@pytest.mark.parametrize("variant", ["heun", "group_code"])
def test_the_quarter_solver_follows_the_full_one(variant):
    """Under Heun (alone, and with the group code's other defaults) the quarter solver gives
    its full-solver counterpart's state through contact and compaction (crossing a mirror
    plane: test_symmetry), so the dissipation study's 5.2 mm re-measures of these variants
    run in quarter symmetry."""
    from collision_state import quarter_and_full
    from porosph.replication.dissipation import VARIANTS
    st = frozen_settings(5, **VARIANTS[variant])
    itf, itq, F, Q, j = quarter_and_full((0.04, 0.02, 0.35, 10.0, 0.008), st, MAT)
    assert np.abs(F.x[j] - Q.x).max() < 1e-12
    assert np.abs(F.v[j] - Q.v).max() < 1e-10 * 10.0
    assert np.abs(F.s[j] - Q.s).max() < 1e-9 * np.abs(F.s).max()
