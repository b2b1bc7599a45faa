"""Axisymmetric (r, z) solver: wave speed, radial symmetry, conservation, outcomes."""
import numpy as np
import pytest

from porosph.sph import diagnostics as dg
from porosph.solvers.axisym import AxisymIntegrator
from porosph.material import (RHO_S, SHEAR_TO_BULK, bulk_modulus, compressive_strength)
from porosph.sph.particles import Particles
from porosph.scenes import collision, ring_section
from porosph.run.simulation import run_collision
from wave_front import front_speed


def rings(points, d, phi):
    """Rings at rest at the points (r, 0, z) of a square lattice of spacing d."""
    rho0 = phi * RHO_S
    m = rho0 * d * d * 2 * np.pi * points[:, 0]
    n = len(points)
    return Particles.create(points, np.zeros_like(points), m, np.full(n, rho0),
                            np.full(n, float(bulk_modulus(phi))), np.zeros(n))


def cylinder(nr, nz, d):
    r = d * (np.arange(nr) + 0.5)
    z = d * (np.arange(nz) - (nz - 1) / 2.0)
    rr, zz = np.meshgrid(r, z, indexing="ij")
    return np.stack([rr.ravel(), np.zeros(rr.size), zz.ravel()], axis=-1)


def test_ring_section_mass_is_the_sphere_mass():
    for R, d in ((0.10, 0.0104), (0.06, 0.0052)):
        x = ring_section(R, d)
        assert (x[:, 0] > 0).all() and np.allclose(x[:, 1], 0)
        mass = (2 * np.pi * x[:, 0] * d * d).sum()
        assert mass == pytest.approx(4 / 3 * np.pi * R ** 3, rel=0.03)
    with pytest.raises(ValueError, match="geometry"):
        collision(0.1, 0.06, 0.35, 10.0, 0.01, geometry="2d")
    with pytest.raises(ValueError, match="lattice"):
        collision(0.1, 0.06, 0.35, 10.0, 0.01, lattice="hcp", geometry="axisym")


def test_p_wave_speed_along_the_axis():
    """Two half-cylinders meet at z = 0 with +-v0/2; near the axis the material is in
    uniaxial strain until the lateral release arrives: the front runs at c_P."""
    phi, d = 0.35, 0.01
    P = rings(cylinder(24, 80, d), d, phi)
    v0 = 2e-3
    P.v[:, 2] = np.where(P.x[:, 2] < 0, 0.5 * v0, -0.5 * v0)
    it = AxisymIntegrator(P, d)
    K = bulk_modulus(phi)
    c_p = np.sqrt((K + 4 / 3 * SHEAR_TO_BULK * K) / (phi * RHO_S))

    assert front_speed(it, lambda x: x[:, 0] < 3 * d, d, v0) == pytest.approx(c_p, rel=0.05)
    assert np.all(it.regime == 0)


def test_uniform_compression_of_a_sphere_is_radially_symmetric():
    """v = -eps x: every interior ring, next to the axis included, sees div v = -3 eps
    (the hoop rate v_r/r is a third of it) and no deviatoric rate."""
    d, R, eps = 0.005, 0.06, 0.1
    P = rings(ring_section(R, d), d, 0.35)
    P.v[:] = -eps * P.x
    it = AxisymIntegrator(P, d)
    x = it.P.x
    inner = np.hypot(x[:, 0], x[:, 2]) < R - 2.5 * it.h
    rho = it.P.rho[inner]
    np.testing.assert_allclose(it.drho[inner], 3 * eps * rho, rtol=0.03)
    near_axis = inner & (x[:, 0] < 2 * d)
    assert near_axis.sum() > 5
    np.testing.assert_allclose(it.drho[near_axis], 3 * eps * it.P.rho[near_axis], rtol=0.03)
    mu = SHEAR_TO_BULK * it.P.k_ref[inner]
    assert np.abs(it.ds[inner]).max() < 0.03 * 2 * mu.max() * eps


@pytest.mark.parametrize("compatible", [True, False])
def test_uniform_pressure_force_inside(compatible):
    """Isotropic stress: planar pressure gradient and hoop term cancel inside.  Petschek &
    Libersky's force cancels at every ring; the energy-compatible force (default) leaves a
    residual at the first rows next to the axis, measured here, and none further out."""
    d, R = 0.005, 0.06
    P = rings(ring_section(R, d), d, 0.35)
    P.rho_ref[:] = P.rho / 1.001  # p = K (rho/rho_ref - 1) > 0, everywhere the same
    it = AxisymIntegrator(P, d, compatible=compatible)
    p = it.p.max()
    assert p > 0 and np.ptp(it.p) < 1e-9 * p
    x = it.P.x
    inner = np.hypot(x[:, 0], x[:, 2]) < R - 2.5 * it.h
    scale = p / (it.P.rho.mean() * d)  # the force of a pressure jump p over one spacing
    a = np.abs(it.acc)
    off_axis = inner & (x[:, 0] > 2.5 * it.h)
    assert a[off_axis].max() < (1e-12 if not compatible else 5e-3) * scale
    assert a[inner].max() < (1e-12 if not compatible else 1.2) * scale
    assert a[~inner].max() > 0.1 * scale  # the free surface does feel it


@pytest.fixture(scope="module")
def axisym_collision():
    sc = collision(0.10, 0.06, 0.35, 12.0, 0.0052, geometry="axisym")
    it = AxisymIntegrator(sc.particles, sc.spacing)
    e0 = dg.energy_budget(it.P, axisym=True)["total"]
    p0, _ = dg.momentum(it.P, axisym=True)
    while it.t < 0.02:
        it.step()
    return sc, it, e0, p0


def test_axial_momentum_and_energy(axisym_collision):
    sc, it, e0, p0 = axisym_collision
    p1, _ = dg.momentum(it.P, axisym=True)
    # ring-pair AV and the compatible stress force conserve both to round-off/time error
    assert abs(p1[2] - p0[2]) / (sc.m_p * sc.v) < 1e-12
    eb = dg.energy_budget(it.P, axisym=True)
    assert abs(eb["total"] - e0) / sc.e_init < 2e-3
    assert eb["artificial_viscosity"] > 0 and eb["plastic"] > 0
    assert (it.P.x[:, 0] > 0).all()


def test_axisym_compaction_follows_the_same_material_model(axisym_collision):
    """Rings that yielded in compression sit on the paper's Sigma(phi), as in 3-D."""
    sc, it, _, _ = axisym_collision
    comp = it.regime == 1
    assert comp.sum() > 20
    np.testing.assert_allclose(it.p[comp], compressive_strength(it.P.rho[comp] / RHO_S),
                               rtol=1e-9)


@pytest.mark.parametrize("v, growth", [(3.0, True), (28.0, False)])
def test_axisym_outcomes_far_from_threshold(v, growth):
    sc = collision(0.10, 0.06, 0.35, v, 0.0104, geometry="axisym")
    rec = run_collision(sc, t_end=0.6, progress=False, early_stop=True)
    assert rec["growth"] is growth
    assert rec["stop_reason"] == ("decided" if growth else "fragmented")
    assert rec["params"]["geometry"] == "axisym"
    assert rec["momentum_drift"] < 1e-12
    assert rec["energy_error"] < 5e-3
