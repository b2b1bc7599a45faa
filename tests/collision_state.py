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


def quarter_and_full(args, settings=None, material=None, t_end: float = 0.006):
    """The same centred-lattice collision ``args`` (R_t, R_p, phi, v, spacing) advanced with
    the full and the quarter solver at the full run's steps: (full, quarter) particles in
    their original order and, per quarter particle, its full-run counterpart's index."""
    from scipy.spatial import cKDTree
    from porosph.solvers.symmetry import MirrorIntegrator
    f = collision(*args, anchor="centred")
    q = collision(*args, anchor="centred", geometry="quarter")
    x0f, x0q = f.particles.x.copy(), q.particles.x.copy()
    itf = Integrator(f.particles, f.spacing, settings, material=material)
    itq = MirrorIntegrator(q.particles, q.spacing, settings, material=material)
    while itf.t < t_end:
        dt = itf.timestep()
        itf.step(dt)
        itq.step(dt)
    _, j = cKDTree(x0f).query(x0q)
    return itf, itq, itf.P.in_original_order(), itq.P.in_original_order(), j
