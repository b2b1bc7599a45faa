"""Initial conditions: lattice spheres and head-on collision scenes.

Lattices (spacing ``spacing`` = Delta, the same number density Delta^-3 for all types):

* ``cubic``/``corner``: simple cubic, nodes at -R + i Delta, kept where r <= R.  At
  Delta = 2.6 mm this gives exactly the paper's 238,238 (R = 10 cm) and 51,477 (R = 6 cm).
* ``cubic``/``centred``: nodes at (k + 1/2) Delta about the body centre: mirror-symmetric
  about the three planes through the centre, with no node on a plane.
* ``hcp``: hexagonal close packing (layers stacked ABAB along z), nearest-neighbour distance
  a = 2^(1/6) Delta so that each particle again occupies Delta^3; anchored at the corner.

``rotation_deg`` turns a body's lattice about the y axis (perpendicular to the collision
axis z) about its centre, as in the paper's appendix tests.
"""
from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np

from . import checks
from .sph.diagnostics import e_diss_max
from .sph.kernels import SUPPORT
from .material import RHO_S, bulk_modulus, check_filling_factor
from .sph.particles import PROJECTILE, TARGET, Particles

LATTICES = ("cubic", "hcp")
GEOMETRIES = ("3d", "axisym", "quarter")
ANCHORS = ("corner", "centred")
MIN_ACROSS = 3  # the projectile must be at least this many spacings across (its diameter)


def _keep_sphere(p, radius):
    r2 = (p * p).sum(axis=1)
    return p[r2 <= radius * radius * (1.0 + 1e-12)]


def lattice_sphere(radius: float, spacing: float, lattice: str = "cubic",
                   anchor: str = "corner", rotation_deg: float = 0.0, jitter: float = 0.0,
                   seed: int = 0) -> np.ndarray:
    """Positions (N, 3) of a sphere of ``radius`` centred at the origin."""
    if lattice not in LATTICES:
        raise ValueError(f"lattice={lattice!r} is unknown; valid: {list(LATTICES)}")
    if anchor not in ANCHORS:
        raise ValueError(f"anchor={anchor!r} is unknown; valid: {list(ANCHORS)}")
    if not radius > 0:
        raise ValueError(f"radius={radius} must be > 0")
    if not spacing > 0:
        raise ValueError(f"spacing={spacing} must be > 0")
    R, d = float(radius), float(spacing)
    if lattice == "cubic":
        if anchor == "corner":
            n = int(np.floor(2.0 * R / d + 1e-9)) + 1
            ax = -R + d * np.arange(n)
        else:
            k = int(np.ceil(R / d)) + 1
            ax = d * (np.arange(-k, k) + 0.5)
        g = np.stack(np.meshgrid(ax, ax, ax, indexing="ij"), axis=-1).reshape(-1, 3)
    else:
        a = d * 2.0 ** (1.0 / 6.0)
        dz = a * np.sqrt(2.0 / 3.0)
        dy = a * np.sqrt(3.0) / 2.0
        ni = int(np.ceil(2 * R / a)) + 2
        nj = int(np.ceil(2 * R / dy)) + 2
        nk = int(np.ceil(2 * R / dz)) + 2
        i, j, k = np.meshgrid(np.arange(ni), np.arange(nj), np.arange(nk), indexing="ij")
        bx = np.where(k % 2 == 1, 0.5 * a, 0.0)
        by = np.where(k % 2 == 1, a / (2.0 * np.sqrt(3.0)), 0.0)
        gx = -R + i * a + 0.5 * a * (j % 2) + bx
        gy = -R + j * dy + by
        gz = -R + k * dz
        g = np.stack([gx, gy, gz], axis=-1).reshape(-1, 3)
    if jitter:
        g = g + jitter * d * np.random.default_rng(seed).uniform(-1, 1, g.shape)
    if rotation_deg:
        t = np.deg2rad(rotation_deg)
        rot = np.array([[np.cos(t), 0, np.sin(t)], [0, 1, 0], [-np.sin(t), 0, np.cos(t)]])
        g = g @ rot.T
    return np.ascontiguousarray(_keep_sphere(g, R))


def ring_section(radius: float, spacing: float, anchor: str = "corner", jitter: float = 0.0,
                 seed: int = 0) -> np.ndarray:
    """Meridional section of a sphere for the axisymmetric solver: points (N, 3) = (r, 0, z)
    of a square lattice with rows r = (k + 1/2) Delta (no node on the axis) and columns
    z = -R + j Delta (``corner``, the 3-D corner lattice's planes) or (j + 1/2) Delta
    (``centred``).  Each point is a ring of volume 2 pi r Delta^2."""
    if anchor not in ANCHORS:
        raise ValueError(f"anchor={anchor!r} is unknown; valid: {list(ANCHORS)}")
    if not (0.0 <= jitter < 0.5):
        raise ValueError(f"jitter={jitter} is outside [0, 0.5) (fraction of the spacing)")
    R, d = float(radius), float(spacing)
    r = d * (np.arange(int(np.ceil(R / d)) + 1) + 0.5)
    if anchor == "corner":
        z = -R + d * np.arange(int(np.floor(2.0 * R / d + 1e-9)) + 1)
    else:
        k = int(np.ceil(R / d)) + 1
        z = d * (np.arange(-k, k) + 0.5)
    rr, zz = np.meshgrid(r, z, indexing="ij")
    g = np.stack([rr.ravel(), np.zeros(rr.size), zz.ravel()], axis=-1)
    if jitter:
        rng = np.random.default_rng(seed)
        g[:, 0] += jitter * d * rng.uniform(-1, 1, len(g))
        g[:, 2] += jitter * d * rng.uniform(-1, 1, len(g))
    return np.ascontiguousarray(_keep_sphere(g, R))


@dataclass
class CollisionScene:
    """A head-on collision: target at rest at the origin, projectile moving along +z."""

    particles: Particles
    spacing: float
    R_t: float
    R_p: float
    phi: float
    v: float
    m_t: float
    m_p: float
    n_t: int
    n_p: int
    params: dict = field(default_factory=dict)
    geometry: str = "3d"

    @property
    def e_init(self) -> float:
        """Centre-of-mass kinetic energy 1/2 m_t m_p v^2/(m_t + m_p) (paper eq. Ediss)."""
        return float(e_diss_max(self.m_t, self.m_p, self.v))


#: Highest collision speed accepted [m/s].  The paper's code is valid to about 30 m/s (its
#: Sect. 5.1: "cannot be used for simulations involving collision velocities above ~30
#: m/s"), the tables reach 27.5 m/s; beyond it the material model does not apply.
V_MAX = 30.0

#: the largest body radius accepted [m] (the paper's bodies are 2-15 cm)
R_MAX = 1.0

#: the most particles a scene may hold (the paper's reference has ~290,000; 24 GiB holds
#: a few million with their neighbour lists)
MAX_PARTICLES = 4_000_000


def validate_bodies(R_t, R_p, phi, v=None) -> None:
    """Raise ValueError naming the first invalid body parameter and its valid range: the
    paper's set-up has a target at least as large as the projectile."""
    check_filling_factor(phi, "phi")
    checks.number("R_t", R_t, 0.0, R_MAX, lo_open=True, unit="target radius, metres")
    checks.number("R_p", R_p, 0.0, float(R_t), lo_open=True,
                  unit=f"projectile radius, metres, at most R_t={float(R_t):g}")
    if v is not None:
        checks.number("v", v, 0.0, V_MAX, lo_open=True,
                      unit="collision speed, m/s; the paper's model holds to ~30 m/s")


def validate_lattice(lattice="cubic", anchor="corner", rotate_target=0.0,
                     rotate_projectile=0.0, jitter=0.0) -> None:
    """Raise ValueError naming the first invalid lattice parameter and its valid values."""
    if not isinstance(lattice, str) or lattice not in LATTICES:
        raise ValueError(f"lattice={lattice!r} is unknown; valid: {list(LATTICES)}")
    if not isinstance(anchor, str) or anchor not in ANCHORS:
        raise ValueError(f"anchor={anchor!r} is unknown; valid: {list(ANCHORS)}")
    for name, deg in (("rotate_target", rotate_target),
                      ("rotate_projectile", rotate_projectile)):
        checks.number(name, deg, -360.0, 360.0, unit="degrees")
    checks.number("jitter", jitter, 0.0, 0.5, hi_open=True, unit="fraction of the spacing")


def estimated_particles(R_t: float, R_p: float, spacing: float) -> float:
    """About how many particles two spheres hold on a lattice of ``spacing`` (inf where
    spacing**3 underflows)."""
    cube = float(spacing) ** 3
    return 4.0 / 3.0 * math.pi * (R_t ** 3 + R_p ** 3) / cube if cube > 0 else math.inf


def validate_collision(R_t, R_p, phi, v, spacing):
    """Raise ValueError naming the first invalid parameter and its valid range."""
    validate_bodies(R_t, R_p, phi, v)
    checks.positive("spacing", spacing, "metres")
    rmin = min(R_t, R_p)
    n = estimated_particles(R_t, R_p, spacing)
    if not n <= MAX_PARTICLES:
        finest = (4.0 / 3.0 * math.pi * (R_t ** 3 + R_p ** 3) / MAX_PARTICLES) ** (1 / 3)
        raise ValueError(f"spacing={spacing:g} m is too fine: about {n:.3g} particles for "
                         f"these bodies, more than {MAX_PARTICLES:,} (memory); it must be >= "
                         f"{finest:.3g} m")
    if spacing > 2 * rmin / MIN_ACROSS:
        raise ValueError(f"spacing={spacing} is too coarse: it must be <= "
                         f"{2 * rmin / MIN_ACROSS:.4g} m to put >= {MIN_ACROSS} particles "
                         f"across the smaller body (radius {rmin} m)")


def collision(R_t: float, R_p: float, phi: float, v: float, spacing: float,
              lattice: str = "cubic", anchor: str = "corner",
              rotate_target: float = 0.0, rotate_projectile: float = 0.0,
              h_factor: float = 1.2, jitter: float = 0.0, seed: int = 0,
              rho_s: float = RHO_S, geometry: str = "3d") -> CollisionScene:
    """Build the head-on collision of two homogeneous spheres of filling factor ``phi``.

    The projectile starts just outside kernel reach: the axial gap between the two lattices
    is the kernel support 2h plus 1 % of a spacing, so no pair interacts at t = 0.
    ``geometry='axisym'``: rings in the (r, z) half-plane (:func:`ring_section`, ring
    masses; for porosph.solvers.axisym), only the cubic lattice, unrotated.  ``'quarter'``: the
    quarter x > 0, y > 0 of the mirror-symmetric centred lattice (porosph.solvers.symmetry); m_t
    and m_p are the full bodies' masses, n_t and n_p the simulated particles."""
    checks.number("v", v, 0.0, V_MAX, lo_open=True, unit="collision speed, m/s")
    validate_collision(R_t, R_p, phi, v, spacing)
    # h_factor: the range NumericalSettings accepts; the gap 2h keeps the bodies apart
    checks.number("h_factor", h_factor, 0.8, 3.0, unit="smoothing length / spacing")
    checks.positive("rho_s", rho_s, "matrix density, kg/m^3")
    validate_lattice(lattice, anchor, rotate_target, rotate_projectile, jitter)
    if geometry not in GEOMETRIES:
        raise ValueError(f"geometry={geometry!r} is unknown; valid: {list(GEOMETRIES)}")
    axisym = geometry == "axisym"
    if geometry == "quarter" and (anchor != "centred" or lattice != "cubic" or jitter
                                  or rotate_target or rotate_projectile):
        raise ValueError("geometry='quarter' needs the mirror-symmetric lattice: "
                         "lattice='cubic', anchor='centred', no rotation, jitter=0 (got "
                         f"{lattice!r}, {anchor!r}, rotations {rotate_target}, "
                         f"{rotate_projectile}, jitter {jitter})")
    if axisym:
        if lattice != "cubic" or rotate_target or rotate_projectile:
            raise ValueError("geometry='axisym' takes lattice='cubic' unrotated "
                             f"(got lattice={lattice!r}, rotations {rotate_target}, "
                             f"{rotate_projectile})")
        xt = ring_section(R_t, spacing, anchor, jitter, seed)
        xp = ring_section(R_p, spacing, anchor, jitter, seed + 1)
    else:
        xt = lattice_sphere(R_t, spacing, lattice, anchor, rotate_target, jitter, seed)
        xp = lattice_sphere(R_p, spacing, lattice, anchor, rotate_projectile, jitter, seed + 1)
    h = h_factor * spacing
    gap = SUPPORT * h + 0.01 * spacing
    shift = xt[:, 2].min() - xp[:, 2].max() - gap
    xp = xp + np.array([0.0, 0.0, shift])
    if geometry == "quarter":  # simulate x > 0, y > 0 only (porosph.solvers.symmetry)
        xt = xt[(xt[:, 0] > 0) & (xt[:, 1] > 0)]
        xp = xp[(xp[:, 0] > 0) & (xp[:, 1] > 0)]
    x = np.concatenate([xt, xp])
    n_t, n_p = len(xt), len(xp)
    rho0 = phi * rho_s
    if axisym:
        mass = rho0 * spacing ** 2 * 2.0 * np.pi * x[:, 0]  # ring masses
    else:
        mass = np.full(len(x), rho0 * spacing ** 3)
    vel = np.zeros_like(x)
    vel[n_t:, 2] = v
    body = np.concatenate([np.full(n_t, TARGET), np.full(n_p, PROJECTILE)])
    P = Particles.create(x, vel, mass, np.full(len(x), rho0),
                         np.full(len(x), float(bulk_modulus(phi))), body)
    params = dict(R_t=R_t, R_p=R_p, phi=phi, v=v, spacing=spacing, lattice=lattice,
                  anchor=anchor, rotate_target=rotate_target,
                  rotate_projectile=rotate_projectile, jitter=jitter, seed=seed)
    if geometry != "3d":
        params["geometry"] = geometry
    if axisym:
        m_t, m_p = float(mass[:n_t].sum()), float(mass[n_t:].sum())
    elif geometry == "quarter":
        m_t, m_p = 4 * n_t * mass[0], 4 * n_p * mass[0]  # the full bodies
    else:
        m_t, m_p = n_t * mass[0], n_p * mass[0]
    return CollisionScene(P, spacing, R_t, R_p, phi, v, float(m_t), float(m_p), n_t, n_p,
                          params, geometry)


def block(shape, spacing, phi, rho_s: float = RHO_S) -> Particles:
    """A cuboid of nx*ny*nz particles on a simple cubic lattice, at rest (for tests)."""
    nx, ny, nz = shape
    ax = [spacing * (np.arange(k) - (k - 1) / 2.0) for k in (nx, ny, nz)]
    x = np.stack(np.meshgrid(*ax, indexing="ij"), axis=-1).reshape(-1, 3)
    rho0 = phi * rho_s
    n = len(x)
    return Particles.create(x, np.zeros_like(x), np.full(n, rho0 * spacing ** 3),
                            np.full(n, rho0), np.full(n, float(bulk_modulus(phi))),
                            np.zeros(n))
