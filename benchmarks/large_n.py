"""The collision step at the paper's resolution against the small cube, in one run.

Times, on one machine in one process: the 64k cube (40^3 particles, phi = 0.35, random
velocities of 5 cm/s, no contact), and the reference collision 10cm-6cm-35 % at 12.5 m/s
(bodies touching) at x2 (36k particles) and x1 (290k, the paper's 2.6 mm), under the
pipeline's physics version; x1 with both cell orderings (row-major, Morton) and with 1 and
2 threads.  So the per-particle cost of the large collision step is set beside the small
cube's and the small collision's, and what limits it (memory order, thread scaling, the
parts of the step) is read off one table.  Writes data/benchmarks/large_n.json (--out).

    python benchmarks/large_n.py [--steps 30] [--out data/benchmarks/large_n.json]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numba
import numpy as np

from porosph import physics
from porosph.sph.integrator import Integrator
from porosph.scenes import block
from step_profile import append_results, collision_solver, profile, report


def cube_solver(k: int, version: int):
    P = block((k, k, k), 0.01, 0.35)
    P.v[:] = 0.05 * np.random.default_rng(1).standard_normal(P.v.shape)
    return Integrator(P, 0.01, physics.frozen_settings(version),
                      material=physics.frozen_material(version))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--warmup", type=int, default=8)
    ap.add_argument("--physics-version", type=int, default=None)
    ap.add_argument("--label", default="")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    version = physics.check_version(a.physics_version or physics.PHYSICS_VERSION)
    cases = [("cube 40^3", None, "rows", 2), ("collision", "x2", "rows", 2),
             ("collision", "x1", "rows", 2), ("collision", "x1", "morton", 2),
             ("collision", "x1", "rows", 1)]
    rows = []
    for case, tier, curve, threads in cases:
        numba.set_num_threads(threads)
        it = cube_solver(40, version) if tier is None else collision_solver(tier, version, curve)
        if tier is None:
            it.nlist.curve = curve
        r = profile(it, a.steps, a.warmup)
        name = f"{case} {tier or ''} v{version} {curve} {threads} thr"
        report(name, r)
        rows.append(dict(case=case, tier=tier, curve=curve, physics_version=version, **r))
        del it
    x1 = {(r["curve"], r["threads"]): r for r in rows if r["tier"] == "x1"}
    cube = rows[0]["updates_per_s"]
    print(f"x1 collision / cube (updates/s): {x1['rows', 2]['updates_per_s'] / cube:.2f}; "
          f"Morton / rows: {x1['morton', 2]['updates_per_s'] / x1['rows', 2]['updates_per_s']:.2f}; "
          f"2 / 1 threads: {x1['rows', 2]['updates_per_s'] / x1['rows', 1]['updates_per_s']:.2f}")
    if a.out:
        append_results(a.out, rows, a.label)


if __name__ == "__main__":
    main()
