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
