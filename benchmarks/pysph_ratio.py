"""porosph's step against PySPH's elastic-solid step on the same particle cube.

Both codes advance the same simple-cubic cube (spacing 1 cm, h = 1.2 spacing, cubic spline,
random velocities of 5 cm/s so the artificial viscosity acts) with the same number of
threads; the figure is particle-updates per second (particles x steps / wall s) and their
ratio, measured in one run.  PySPH's step is its solid-mechanics set of Gray, Monaghan &
Swift (2001) in 3-D: isothermal EOS, velocity gradient, continuity, momentum with stress,
Monaghan AV, Hooke's deviatoric rate, advanced by its EPEC integrator (two force
evaluations per step; ours: one per kick-drift-kick step), so the per-evaluation ratio is
printed as well.  porosph's step does more per particle (porous EOS with compaction and
tension limits, von Mises yielding, energy bookkeeping).

PySPH is optional: without it the script prints a message and only porosph's figure.  It
does not build from PyPI as is on Python 3.11 / Cython 3 (see benchmarks/README.md for the
recipe used: Cython < 3, cyarray, compyle, OpenCL extensions skipped).

    python benchmarks/pysph_ratio.py [--edge 32] [--steps 10] [--threads 2] [--pysph-python PY]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from timing import best_rate


def cube(edge: int, dx: float):
    g = (np.arange(edge) + 0.5) * dx
    x, y, z = (a.ravel() for a in np.meshgrid(g, g, g, indexing="ij"))
    v = 0.05 * np.random.default_rng(1).standard_normal((x.size, 3))
    return x, y, z, v


def porosph_rate(edge: int, steps: int, threads: int) -> float:
    import numba
    from porosph.sph.integrator import Integrator
    from porosph.scenes import block
    numba.set_num_threads(threads)
    P = block((edge, edge, edge), 0.01, 0.35)
    P.v[:] = cube(edge, 0.01)[3]
    it = Integrator(P, 0.01)
    return best_rate(it.step, P.n, steps)


def pysph_rate(edge: int, steps: int, threads: int, K: float) -> float:
    os.environ["OMP_NUM_THREADS"] = str(threads)
    from compyle.config import get_config
    from pysph.base.kernels import CubicSpline
    from pysph.base.nnps import LinkedListNNPS
    from pysph.sph.basic_equations import (ContinuityEquation, MonaghanArtificialViscosity,
                                           VelocityGradient3D)
    from pysph.sph.equation import Group
    from pysph.sph.integrator import EPECIntegrator
    from pysph.sph.integrator_step import SolidMechStep
    from pysph.sph.solid_mech.basic import (HookesDeviatoricStressRate, IsothermalEOS,
                                            MomentumEquationWithStress,
                                            get_particle_array_elastic_dynamics)
    from pysph.solver.solver import Solver

    get_config().use_openmp = threads > 1
    dx, rho0 = 0.01, 700.0            # phi = 0.35 of 2000 kg/m^3, as the porosph cube
    nu = 2.0 / 7.0                    # mu = 0.5 K, porosph's shear-to-bulk ratio
    E = 3 * K * (1 - 2 * nu)          # with porosph's K(0.35)
    x, y, z, v = cube(edge, dx)
    pa = get_particle_array_elastic_dynamics(
        name="solid", x=x, y=y, z=z, u=v[:, 0], v=v[:, 1], w=v[:, 2], m=rho0 * dx ** 3,
        rho=rho0, h=1.2 * dx, constants=dict(E=E, nu=nu, rho_ref=rho0))
    pa.cs[:] = pa.c0_ref[0]
    eqs = [Group([IsothermalEOS("solid", None), VelocityGradient3D("solid", ["solid"])]),
           Group([ContinuityEquation("solid", ["solid"]),
                  MomentumEquationWithStress("solid", ["solid"]),
                  MonaghanArtificialViscosity("solid", ["solid"], alpha=1.0, beta=2.0),
                  HookesDeviatoricStressRate("solid", None)])]
    kernel = CubicSpline(dim=3)
    solver = Solver(dim=3, integrator=EPECIntegrator(solid=SolidMechStep()), kernel=kernel,
                    dt=1e-5, tf=1.0)
    nnps = LinkedListNNPS(dim=3, particles=[pa], radius_scale=kernel.radius_scale)
    solver.pm = None  # serial (Application sets it)
    solver.setup([pa], eqs, nnps, kernel)
    integ = solver.integrator
    dt = 0.3 * 1.2 * dx / pa.c0_ref[0]
    t = [0.0]

    def step():
        integ.step(t[0], dt)
        t[0] += dt

    best = best_rate(step, pa.get_number_of_particles(), steps)
    if not (np.isfinite(pa.u).all() and np.isfinite(pa.p).all()):
        raise RuntimeError("PySPH run went non-finite")
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--edge", type=int, default=32, help="cube edge in particles")
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--pysph-python", default=sys.executable,
                    help="interpreter with PySPH installed (it may live in its own venv)")
    ap.add_argument("--out", type=Path, help="append the figures to this JSON file")
    ap.add_argument("--only", choices=("porosph", "pysph"), help=argparse.SUPPRESS)
    ap.add_argument("--bulk", type=float, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.only == "pysph":
        print(json.dumps(pysph_rate(a.edge, a.steps, a.threads, a.bulk)))
        return
    from porosph.material import bulk_modulus
    ours = porosph_rate(a.edge, a.steps, a.threads)
    print(f"porosph: N = {a.edge ** 3}, threads = {a.threads}: {ours:.3g} particle-updates/s "
          f"(one force evaluation per step)", flush=True)
    cmd = [a.pysph_python, __file__, "--only", "pysph", "--edge", str(a.edge),
           "--steps", str(a.steps), "--threads", str(a.threads), "--bulk", str(bulk_modulus(0.35))]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        last = (r.stderr.strip().splitlines() or ["?"])[-1]
        print(f"PySPH not available with {a.pysph_python} ({last}): ratio skipped "
              f"(optional; see benchmarks/README.md)")
        return
    theirs = json.loads(r.stdout.strip().splitlines()[-1])
    print(f"PySPH: {theirs:.3g} particle-updates/s (EPEC: two evaluations per step)")
    print(f"ratio porosph / PySPH: {ours / theirs:.2f} per step, "
          f"{ours / (2 * theirs):.2f} per force evaluation")
    if a.out:
        from porosph import io
        old = io.read_json(a.out) if a.out.exists() else dict(results=[])
        old["results"].append(dict(n=a.edge ** 3, threads=a.threads, steps=a.steps,
                                   porosph_updates_per_s=ours, pysph_updates_per_s=theirs,
                                   ratio_per_step=ours / theirs,
                                   ratio_per_evaluation=ours / (2 * theirs),
                                   provenance=io.provenance()))
        io.write_json_atomic(a.out, old)


if __name__ == "__main__":
    main()
