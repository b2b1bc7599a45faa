"""Verification problems of the SPH scheme with known answers (no table row involved):
linear velocity fields, rigid rotation and a free spinning sphere.  The tests assert on
them; the fidelity chapter prints them for each physics version."""
from __future__ import annotations

import numpy as np

from ..sph import diagnostics as dg
from ..sph.integrator import Integrator, NumericalSettings
from ..material import RHO_S, SHEAR_TO_BULK, bulk_modulus
from ..sph.particles import Particles
from ..scenes import lattice_sphere

#: a generic velocity gradient [1/s] (not symmetric, non-zero trace)
LINEAR_FIELD = np.array([[0.3, -1.2, 0.5], [0.7, -0.4, 0.9], [-0.2, 1.1, 0.6]])


def sphere(radius: float = 0.05, spacing: float = 0.005, phi: float = 0.35) -> Particles:
    """A resting sphere on the corner-anchored cubic lattice (free surface all round)."""
    x = lattice_sphere(radius, spacing)
    n = len(x)
    rho = phi * RHO_S
    return Particles.create(x, np.zeros_like(x), np.full(n, rho * spacing ** 3),
                            np.full(n, rho), np.full(n, float(bulk_modulus(phi))),
                            np.zeros(n))


def strain_rates(P: Particles, spacing: float, settings: NumericalSettings, v_of_x):
    """(integrator, dev(eps_dot) as 6 components, div v) of the velocity field v(x) on P
    from the solver's own first evaluation: with S = 0, dS/dt = 2 mu dev(eps_dot) and
    d rho/dt = -rho div v."""
    P.v[:] = v_of_x(P.x)
    it = Integrator(P, spacing, settings)
    return (it, it.ds / (2 * SHEAR_TO_BULK * it.P.k_ref[:, None]), -it.drho / it.P.rho)


def _dev6(a):
    e = 0.5 * (a + a.T) - np.trace(a) / 3 * np.eye(3)
    return np.array([e[0, 0], e[1, 1], e[2, 2], e[0, 1], e[0, 2], e[1, 2]])


def linear_field_error(settings: NumericalSettings, radius: float = 0.05,
                       spacing: float = 0.005, a=LINEAR_FIELD) -> dict:
    """Largest relative error of dev(eps_dot) and div v for v = A x on a sphere, at the
    surface (outer 1.5 spacings) and inside."""
    it, dev, div = strain_rates(sphere(radius, spacing), spacing, settings, lambda x: x @ a.T)
    want = _dev6(a)
    err = np.abs(dev - want).max(axis=1) / np.abs(want).max()
    div_err = np.abs(div - np.trace(a)) / abs(np.trace(a))
    surf = np.linalg.norm(it.P.x, axis=1) > radius - 1.5 * spacing
    return dict(dev_surface=float(err[surf].max()), dev_inside=float(err[~surf].max()),
                div_surface=float(div_err[surf].max()), div_inside=float(div_err[~surf].max()),
                dev_max=float(err.max()), div_max=float(div_err.max()))


def rigid_rotation_strain(settings: NumericalSettings, omega=(6.0, -10.0, 20.0),
                          radius: float = 0.05, spacing: float = 0.005) -> dict:
    """Spurious strain rate [1/s] of a rigid rotation (exact answer: 0 everywhere): its
    maximum, and the medians in the shell r > 0.9 R and at 0.8-0.9 R."""
    w = np.asarray(omega, float)
    it, dev, div = strain_rates(sphere(radius, spacing), spacing, settings,
                                lambda x: np.cross(w, x))
    s = np.maximum(np.abs(dev).max(axis=1), np.abs(div))
    r = np.linalg.norm(it.P.x, axis=1) / radius
    return dict(omega=float(np.linalg.norm(w)), max=float(s.max()),
                shell=float(np.median(s[r > 0.9])),
                below_shell=float(np.median(s[(r > 0.8) & (r <= 0.9)])))


def spinning_sphere(settings: NumericalSettings, material=None, t_end: float = 0.05,
                    surface_speed: float = 1.0, radius: float = 0.05,
                    spacing: float = 0.005) -> dict:
    """A free elastic sphere spinning about z: relative drift of L_z and the fraction of
    its kinetic energy kept after ``t_end`` (exact: 0 and 1; nothing should stress it)."""
    P = sphere(radius, spacing)
    P.v[:] = np.cross(np.array([0.0, 0.0, surface_speed / radius]), P.x)
    it = Integrator(P, spacing, settings, material=material)
    _, l0 = dg.momentum(it.P)
    e0 = dg.energy_budget(it.P)["kinetic"]
    while it.t < t_end:
        it.step()
    _, l1 = dg.momentum(it.P)
    return dict(L_z_drift=float(abs(l1[2] - l0[2]) / abs(l0[2])),
                kinetic_kept=float(dg.energy_budget(it.P)["kinetic"] / e0),
                steps=int(it.steps))


def steady_shear_stress(dt: float, radial_return: bool, strain_rate: float = 1.0,
                        mu: float = 1.0, y: float = 1.0, t_end: float = 20.0) -> float:
    """sqrt(3 J2) / Y of a material point loaded in pure shear at a constant strain rate far
    past yield, the von Mises return (material.von_mises_factor) applied after every step
    of ``dt`` as the solver commits it.  Plastic flow sits on the yield surface (1); the
    paper's factor leaves it below by O(mu strain_rate dt / Y), the radial return on it."""
    from ..material import j2_invariant, von_mises_factor
    s = np.zeros(6)
    for _ in range(int(round(t_end / dt))):
        s[3] += 2.0 * mu * strain_rate * dt  # dS_xy/dt = 2 mu eps_xy
        s *= von_mises_factor(j2_invariant(s), y, radial_return)
    return float(np.sqrt(3.0 * j2_invariant(s)) / y)
