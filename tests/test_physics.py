"""Whole-solver physics: wave speed, conservation, energy budget, SPH velocity gradient."""
import numpy as np
import pytest

from porosph.sph import diagnostics as dg
from porosph.sph.equations import velocity_gradient
from porosph.sph.integrator import Integrator, NumericalSettings
from porosph.material import RHO_S, SHEAR_TO_BULK, bulk_modulus
from porosph.scenes import block, collision
from collision_state import advanced_collision
from wave_front import front_speed


def test_p_wave_speed_in_elastic_slab():
    """Two half-blocks meet at z = 0 with +-v0/2: compression fronts run outwards at
    c_P = sqrt((K + 4 mu/3)/rho) while the centre of the cross-section is in uniaxial
    strain (before the lateral release arrives)."""
    phi, d = 0.35, 0.01
    P = block((24, 24, 60), d, phi)
    v0 = 2e-3  # elastic: p ~ rho c v0/2 ~ 12 Pa << Sigma(0.35) = 260 Pa
    P.v[:, 2] = np.where(P.x[:, 2] < 0, 0.5 * v0, -0.5 * v0)
    it = Integrator(P, d)
    K = bulk_modulus(phi)
    c_p = np.sqrt((K + 4 / 3 * SHEAR_TO_BULK * K) / (phi * RHO_S))

    c_meas = front_speed(it, lambda x: (np.abs(x[:, 0]) < 3 * d) & (np.abs(x[:, 1]) < 3 * d),
                         d, v0)
    assert c_meas == pytest.approx(c_p, rel=0.05)
    assert np.all(it.regime == 0)  # stayed elastic


def test_velocity_gradient_of_rigid_rotation_is_antisymmetric_in_bulk():
    d = 0.01
    P = block((12, 12, 12), d, 0.35)
    w = 2.0
    P.v[:] = np.cross(np.array([0.0, 0.0, w]), P.x)
    it = Integrator(P, d, pairs="full")  # velocity_gradient gathers over a full list
    L = np.zeros((P.n, 3, 3))
    velocity_gradient(it.P.x, it.P.v, it.P.m, it.P.rho, it.nlist.offsets, it.nlist.indices,
                      it.h, it.kind, L)
    inner = np.all(np.abs(it.P.x) < 3 * d, axis=1)
    sym = 0.5 * (L + L.transpose(0, 2, 1))[inner]
    assert np.abs(sym).max() < 1e-10 * w
    # the SPH gradient of a linear field on a cubic lattice at h = 1.2 spacing is 0.982 of
    # the exact one (first kernel moment on the lattice), hence the 3 % tolerance
    np.testing.assert_allclose(L[inner][:, 1, 0], w, rtol=0.03)


@pytest.fixture(scope="module")
def short_collision():
    return advanced_collision()


def test_momentum_conserved_to_round_off(short_collision):
    sc, it, e0, p0 = short_collision
    p1, _ = dg.momentum(it.P)
    assert np.linalg.norm(p1 - p0) / (sc.m_p * sc.v) < 1e-12
    assert it.steps > 50


def test_energy_budget_closes(short_collision):
    sc, it, e0, p0 = short_collision
    eb = dg.energy_budget(it.P)
    assert abs(eb["total"] - e0) / sc.e_init < 2e-3
    # the collision did something: compaction, viscous heating, stored elastic energy
    assert eb["artificial_viscosity"] > 0 and eb["plastic"] > 0 and eb["elastic"] > 0
    e_cm = eb["kinetic"] - eb["kinetic_cm_motion"]
    parts = e_cm + eb["elastic"] + eb["plastic"] + eb["artificial_viscosity"]
    assert parts == pytest.approx(sc.e_init, rel=2e-3)
    assert (it.P.rho > sc.phi * RHO_S * 1.001).any()  # compaction took place


def test_settings_validation():
    with pytest.raises(ValueError, match="cfl"):
        NumericalSettings(cfl=2.0)
    with pytest.raises(ValueError, match="kernel"):
        NumericalSettings(kernel="gauss")


def test_half_list_pair_loop_matches_gather_loop(short_collision):
    """rates_half (each pair once, per-thread buffers) == rates (gather, full list)."""
    sc, it, e0, p0 = short_collision
    P = it.P.copy()
    full = Integrator(P.copy(), sc.spacing, pairs="full")
    half = Integrator(P.copy(), sc.spacing, pairs="half")
    fo, ho = np.argsort(full.P.pid), np.argsort(half.P.pid)
    for name, scale in (("acc", np.abs(full.acc).max()), ("drho", np.abs(full.drho).max()),
                        ("ds", np.abs(full.ds).max()), ("dus", np.abs(full.dus).max()),
                        ("dua", np.abs(full.dua).max()), ("vsig", full.vsig.max())):
        a = getattr(full, name)[fo]
        b = getattr(half, name)[ho]
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-11 * scale, err_msg=name)
