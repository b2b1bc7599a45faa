"""ms/step of each speed candidate (replication.speed_candidates.CANDIDATES) beside the frozen
setting, on the reference collision 10cm-6cm-35 % at 12.5 m/s, alternating frozen and
candidate runs in one process so that both see the same machine; the least of the repeats
counts.  Only ratios measured in one run compare (machines differ by 2-3x).

    python benchmarks/speed_candidates.py [--tier x2] [--steps 60] [--repeats 3]
        [--threads 2] [--candidates skin_0.05 skin_0.2]
        [--out data/benchmarks/speed_candidates.json]
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numba

from porosph import physics
from porosph.replication import Scenario, scene_of
from porosph.replication import speed_candidates as sc
from porosph.sph.integrator import Integrator


def ms_per_step(tier: str, settings: dict, steps: int, warmup: int = 10) -> float:
    scene = scene_of(Scenario(0.35, 0.10, 0.06, 12.5), tier)
    it = Integrator(scene.particles, scene.spacing,
                    physics.frozen_settings(sc.BASE_VERSION, **settings),
                    material=physics.frozen_material(sc.BASE_VERSION))
    for _ in range(warmup):
        it.step()
    t0 = time.perf_counter()
    for _ in range(steps):
        it.step()
    return 1e3 * (time.perf_counter() - t0) / steps


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tier", default="x2")
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--candidates", nargs="+", default=list(sc.CANDIDATES),
                    help="candidates timed beside the frozen setting (default: all)")
    ap.add_argument("--label", default="")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    numba.set_num_threads(a.threads)
    runs = {"frozen": {}, **{sc.check_candidate(k): sc.CANDIDATES[k] for k in a.candidates}}
    ms = {k: [] for k in runs}
    for _ in range(a.repeats):
        for name, over in runs.items():
            ms[name].append(ms_per_step(a.tier, over, a.steps))
    base = min(ms["frozen"])
    rows = [dict(candidate=k, tier=a.tier, physics_version=sc.BASE_VERSION, steps=a.steps,
                 threads=a.threads, ms_per_step=min(v), ms_repeats=v, ratio=min(v) / base)
            for k, v in ms.items()]
    for r in rows:
        print(f"{r['candidate']:16s} {r['ms_per_step']:7.1f} ms/step  x{r['ratio']:.3f}  "
              f"({', '.join(f'{x:.1f}' for x in r['ms_repeats'])})")
    if a.out:
        from step_profile import append_results
        append_results(a.out, rows, a.label)


if __name__ == "__main__":
    main()
