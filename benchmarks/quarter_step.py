"""The quarter-symmetry step against the full 3-D step at the paper's resolution, in one run.

Times the reference collision 10cm-6cm-35 % at 12.5 m/s (bodies touching, every step a
collision step) under the pipeline's physics version: the full 3-D solver on the paper's
corner lattice (x<k>), and the quarter solver (q<k>, axis-centred lattice) with its half
list and with the gather form it had before.  The figure to quote is ms per step, and the
whole-body particle-updates per second (four times the quarter's particles), printed with
the ratios of this run.  Writes data/benchmarks/quarter_step.json (--out).

    python benchmarks/quarter_step.py [--spacing x1] [--steps 30] [--out F]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numba

from porosph import physics
from step_profile import append_results, collision_solver, profile, report


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spacing", nargs="+", default=["x1"],
                    help="3-D tiers to compare with their quarter tiers (x2, x1.5, x1)")
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--warmup", type=int, default=8)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--physics-version", type=int, default=None)
    ap.add_argument("--label", default="")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    numba.set_num_threads(a.threads)
    version = physics.check_version(a.physics_version or physics.PHYSICS_VERSION)
    rows = []
    for x in a.spacing:
        q = "q" + x[1:]
        got = {}
        for tier, pairs in ((x, None), (q, "half"), (q, "full")):
            it = collision_solver(tier, version, pairs=pairs)
            r = profile(it, a.steps, a.warmup)
            del it
            r["pairs"] = pairs or "half"
            report(f"{tier} v{version} pairs={r['pairs']}", r)
            print(f"  whole body: {r['n_body']} particles, "
                  f"{r['body_updates_per_s']:.3g} particle-updates/s", flush=True)
            got[tier, r["pairs"]] = r
            rows.append(dict(tier=tier, physics_version=version, **r))
        full = got[x, "half"]["ms_per_step"]
        print(f"{x}: full {full:.1f} ms/step; quarter half list "
              f"{got[q, 'half']['ms_per_step']:.1f} ({full / got[q, 'half']['ms_per_step']:.2f}x), "
              f"quarter gather {got[q, 'full']['ms_per_step']:.1f} "
              f"({full / got[q, 'full']['ms_per_step']:.2f}x)", flush=True)
    if a.out:
        append_results(a.out, rows, a.label)


if __name__ == "__main__":
    main()
