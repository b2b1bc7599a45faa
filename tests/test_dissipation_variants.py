"""Verification of each variant of the dissipation study (replication.dissipation.VARIANTS)
on top of its base version: linear velocity fields exact with the correction, the P-wave
speed, momentum to round-off and a closed energy budget in a collision, and a stability
slice (the stress grid's hardest low-phi corner)."""
import numpy as np
import pytest

from porosph.analysis import verification as vf
from porosph.analysis.stability import stress_run
from porosph.material import RHO_S, SHEAR_TO_BULK, bulk_modulus
from porosph.physics import frozen_material, frozen_settings
from porosph.replication import dissipation as d
from porosph.scenes import block
from porosph.sph import diagnostics as dg
from porosph.sph.integrator import Integrator
from collision_state import advanced_collision
from wave_front import front_speed

VARIANTS = sorted(d.VARIANTS)


def settings_of(variant):
    return frozen_settings(d.BASE_VERSION, **d.VARIANTS[variant])


@pytest.mark.parametrize("variant", VARIANTS)
def test_linear_fields_stay_exact_wherever_corrected(variant):
    """Exact at every particle whose correction matrix is used; with fewer neighbours
    (h = 1.0 spacing) the six lattice tips on the axes of the sphere have an ill-conditioned
    moment matrix and fall back to C = I, so they alone are not exact."""
    it, dev, div = vf.strain_rates(vf.sphere(), 0.005, settings_of(variant),
                                   lambda x: x @ vf.LINEAR_FIELD.T)
    fallback = np.all(it._C == np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]), axis=1)
    want = vf._dev6(vf.LINEAR_FIELD)
    err = np.abs(dev - want).max(axis=1) / np.abs(want).max()
    tr = np.trace(vf.LINEAR_FIELD)
    assert err[~fallback].max() < 1e-10
    assert (np.abs(div - tr)[~fallback] / abs(tr)).max() < 1e-10
    assert fallback.sum() <= 6


@pytest.mark.parametrize("variant", VARIANTS)
def test_p_wave_speed(variant):
    phi, dx = 0.35, 0.01
    P = block((24, 24, 60), dx, phi)
    v0 = 2e-3
    P.v[:, 2] = np.where(P.x[:, 2] < 0, 0.5 * v0, -0.5 * v0)
    it = Integrator(P, dx, settings_of(variant), material=frozen_material(d.BASE_VERSION))
    K = bulk_modulus(phi)
    c_p = np.sqrt((K + 4 / 3 * SHEAR_TO_BULK * K) / (phi * RHO_S))
    c = front_speed(it, lambda x: (np.abs(x[:, 0]) < 3 * dx) & (np.abs(x[:, 1]) < 3 * dx), dx, v0)
    assert c == pytest.approx(c_p, rel=0.06)


@pytest.mark.parametrize("variant", VARIANTS)
def test_collision_conserves_momentum_and_closes_the_energy_budget(variant):
    sc, it, e0, p0 = advanced_collision(settings_of(variant), frozen_material(d.BASE_VERSION),
                                        t_end=0.003)
    p1, _ = dg.momentum(it.P)
    assert np.linalg.norm(p1 - p0) / (sc.m_p * sc.v) < 1e-12
    assert abs(dg.energy_budget(it.P)["total"] - e0) / sc.e_init < 3e-3


@pytest.mark.parametrize("variant", VARIANTS)
def test_stability_slice_low_phi_fast(variant):
    """phi = 0.25 at 30 m/s, 12 mm, 0.02 s: finite, energy error within 1 %, time step
    above 0.1 of the first (the grid's pass criteria)."""
    r = stress_run(0.25, 30.0, 0.06, spacing=0.012, t_end=0.02, settings=settings_of(variant),
                   material=frozen_material(d.BASE_VERSION))
    assert r["finite"] and r["energy_error"] < 0.01 and r["dt_ratio"] > 0.1
