"""Numerical stress tests of collision scenes: no NaN/inf, no runaway particles, a closing
energy budget, a time step that does not collapse, and no tensile clumping.

One run = one collision at a coarse spacing for a short time; the checks are measured
numbers with a stated tolerance each (``TOLERANCES``), so a grid over (phi, v, R_p) gives
a table that says where the scheme holds and by how much."""
from __future__ import annotations

import math
import time

import numpy as np
from scipy.spatial import cKDTree

#: Pass limits of each check (documented in the performance chapter).
TOLERANCES = dict(
    energy_error=1e-2,       # |E(t) - E(0)| / E_init
    speed_ratio=2.0,         # max particle speed in the cm frame / collision speed
    dt_ratio=0.1,            # smallest dt / first dt
    paired_fraction=0.01,    # particles closer than half the local spacing (m/rho)^(1/3)
                             # to a neighbour: pairing / clumping (tensile instability) or
                             # interpenetration at the contact
)


def stress_run(phi: float, v: float, R_p: float, R_t: float = 0.10,
               spacing: float = 0.012, t_end: float = 0.1, settings=None,
               material=None, physics_version: int | None = None) -> dict:
    """Simulate one collision without stopping at fragmentation and measure the checks.
    A projectile larger than the target is simulated as the same collision seen from the
    other body (the larger one at rest).  ``settings`` / ``material`` not given: the frozen
    ones of ``physics_version`` (default: physics.default_version())."""
    from ..sph.integrator import Integrator
    from ..sph.diagnostics import energy_budget
    from ..scenes import collision

    scene = collision(max(R_t, R_p), min(R_t, R_p), phi, v, spacing)
    it = Integrator(scene.particles, scene.spacing, settings, material=material,
                    physics_version=physics_version)
    e0 = energy_budget(it.P)["total"]
    t0 = time.perf_counter()
    dts, worst_speed, finite = [], 0.0, True
    while it.t < t_end - 1e-12:
        dt = it.step()
        dts.append(dt)
        if not (math.isfinite(dt) and dt > 0):
            finite = False
            break
        if len(dts) % 50 == 0 or it.t >= t_end - 1e-12:
            P = it.P
            if not (np.isfinite(P.x).all() and np.isfinite(P.v).all()):
                finite = False
                break
            vcm = (P.m[:, None] * P.v).sum(0) / P.m.sum()
            worst_speed = max(worst_speed, float(np.sqrt(((P.v - vcm) ** 2).sum(1)).max()))
    P = it.P
    out = dict(phi=phi, v=v, R_p=R_p, R_t=R_t, spacing=spacing, t_end=t_end,
               n_particles=int(P.n), steps=len(dts), wall_s=time.perf_counter() - t0,
               finite=finite, physics_version=it.physics_version)
    if finite:
        eb = energy_budget(P)
        d, _ = cKDTree(P.x).query(P.x, k=2)
        local = (P.m / P.rho) ** (1.0 / 3.0)  # compaction legitimately shrinks spacings
        out.update(energy_error=abs(eb["total"] - e0) / scene.e_init,
                   speed_ratio=worst_speed / v,
                   dt_ratio=min(dts) / dts[0],
                   min_pair_ratio=float((d[:, 1] / local).min()),
                   paired_fraction=float((d[:, 1] < 0.5 * local).mean()))
        # stable: the integration holds (finite, energy, speeds, time step); pairing is
        # reported beside it: compaction runs pair 20-40 % of particles at 12 mm with both
        # kernels (cubic and Wendland C2), an open item of the physics-fidelity study
        out["stable"] = bool(out["energy_error"] <= TOLERANCES["energy_error"]
                             and out["speed_ratio"] <= TOLERANCES["speed_ratio"]
                             and out["dt_ratio"] >= TOLERANCES["dt_ratio"])
        out["pairing"] = bool(out["paired_fraction"] > TOLERANCES["paired_fraction"])
    else:
        out["stable"] = False
        out["pairing"] = None
    return out


def grid(phis=(0.13, 0.25, 0.35, 0.45, 0.57), speeds=(0.1, 3.0, 30.0),
         radii=(0.02, 0.06, 0.15), **kw) -> list[dict]:
    """stress_run over the product of filling factors, speeds and projectile radii."""
    from tqdm import tqdm  # plain: tqdm.auto warns in notebooks without ipywidgets
    cases = [(f, v, r) for f in phis for v in speeds for r in radii]
    return [stress_run(f, v, r, **kw) for f, v, r in tqdm(cases, desc="stability grid")]
