"""Shared test state: a short 3-D collision advanced well into contact."""
from porosph.sph import diagnostics as dg
from porosph.sph.integrator import Integrator
from porosph.scenes import collision


def advanced_collision(settings=None, material=None, t_end: float = 0.004):
    """(scene, integrator, initial total energy, initial momentum) of 5cm-3cm-35 % at
    10 m/s, 8 mm, advanced to ``t_end`` (about 10 mm of approach)."""
    sc = collision(0.05, 0.03, 0.35, 10.0, 0.008)
    it = Integrator(sc.particles, sc.spacing, settings, material=material)
    e0 = dg.energy_budget(it.P)["total"]
    p0, _ = dg.momentum(it.P)
    while it.t < t_end:
        it.step()
    return sc, it, e0, p0


def quarter_and_full(args, settings=None, material=None, t_end: float = 0.006,
                     inflow: float = 0.0, steps: int | None = None):
    """The same centred-lattice collision ``args`` (R_t, R_p, phi, v, spacing) advanced with
    the full and the quarter solver at the full run's steps (to ``t_end``, or ``steps``
    steps): (full, quarter) particles in their original order and, per quarter particle,
    its full-run counterpart's index.  ``inflow`` [m/s]: the particles within a spacing of
    the plane x = 0 start moving toward it (mirror-symmetrically), so some cross it.  A
    quarter particle that crossed a plane was put back as its own mirror image: compare it
    with its counterpart through :func:`mirrored`."""
    import numpy as np
    from scipy.spatial import cKDTree
    from porosph.solvers.symmetry import MirrorIntegrator
    f = collision(*args, anchor="centred")
    q = collision(*args, anchor="centred", geometry="quarter")
    for sc in (f, q):
        x, v = sc.particles.x, sc.particles.v
        near = np.abs(x[:, 0]) < sc.spacing
        v[near, 0] -= inflow * np.sign(x[near, 0])
    x0f, x0q = f.particles.x.copy(), q.particles.x.copy()
    itf = Integrator(f.particles, f.spacing, settings, material=material)
    itq = MirrorIntegrator(q.particles, q.spacing, settings, material=material)
    while (itf.t < t_end) if steps is None else (itf.steps < steps):
        dt = itf.timestep()
        itf.step(dt)
        itq.step(dt)
    _, j = cKDTree(x0f).query(x0q)
    return itf, itq, itf.P.in_original_order(), itq.P.in_original_order(), j


def mirrored(F, j):
    """Positions, velocities and stresses of the full run's particles ``j`` reflected into
    the quarter x > 0, y > 0 as the quarter solver reflects its own."""
    import numpy as np
    from porosph.solvers.symmetry import reflect_across
    x, v, s = F.x[j].copy(), F.v[j].copy(), F.s[j].copy()
    for axis in (0, 1):
        reflect_across(x, v, s, np.zeros_like(x), np.zeros_like(s), axis)
    return x, v, s
