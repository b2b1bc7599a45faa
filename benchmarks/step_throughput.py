"""Particle-updates per second of the full physics step, and the reference collision's cost.

Prints, for cubes of ~30k and ~150k particles (simple cubic lattice, phi = 0.35, random
velocities of 5 cm/s so that the artificial viscosity is active), the throughput
(particles x steps / wall s) on 1 and 2 numba threads, and the wall time and step count of
the reference collision 10cm-6cm-35 % at 12.5 m/s at a coarse spacing.  Run on a quiet
machine; compare ratios from one run, not absolute numbers across machines.

    python benchmarks/step_throughput.py [--sizes 32 53] [--steps 20] [--spacing-mm 12]
"""
from __future__ import annotations

import argparse

import numba
import numpy as np

from porosph.sph.integrator import Integrator
from porosph.scenes import block, collision
from porosph.run.simulation import run_collision
from timing import best_rate


def throughput(k: int, steps: int, threads: int) -> tuple[int, float, float]:
    P = block((k, k, k), 0.01, 0.35)
    P.v[:] = 0.05 * np.random.default_rng(1).standard_normal(P.v.shape)
    numba.set_num_threads(threads)
    it = Integrator(P, 0.01)
    return P.n, best_rate(it.step, P.n, steps), it.nlist.indices.size / P.n


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[32, 53],
                    help="cube edge in particles (32^3 = 32,768; 53^3 = 148,877)")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--spacing-mm", type=float, default=12.0)
    ap.add_argument("--no-collision", action="store_true")
    a = ap.parse_args()
    nmax = numba.config.NUMBA_NUM_THREADS
    print(f"numba {numba.__version__}, threading layer: ", end="")
    for k in a.sizes:
        for th in sorted({1, min(2, nmax)}):
            n, ups, nb = throughput(k, a.steps, th)
            if k == a.sizes[0] and th == 1:
                print(numba.threading_layer())
            print(f"N = {n:7d}  threads = {th}  {ups:.3g} particle-updates/s  "
                  f"(list entries/particle {nb:.0f})", flush=True)
    if not a.no_collision:
        numba.set_num_threads(min(2, nmax))
        sc = collision(0.10, 0.06, 0.35, 12.5, a.spacing_mm / 1000)
        rec = run_collision(sc, progress=False)
        print(f"reference 10cm-6cm-35%-12.5m/s at {a.spacing_mm:g} mm "
              f"({sc.n_t + sc.n_p} particles): {rec['steps']} steps to t = "
              f"{rec['t_stop']:.3f} s ({rec['stop_reason']}), wall {rec['wall_s']:.1f} s, "
              f"{rec['updates_per_s']:.3g} updates/s incl. analysis; growth = {rec['growth']}")


if __name__ == "__main__":
    main()
