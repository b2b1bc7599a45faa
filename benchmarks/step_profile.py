"""Where a collision step's time goes: neighbour rebuilds, state projection, pair loop,
EOS/yield commit, kicks and drifts.

Runs the reference collision 10cm-6cm-35 % at 12.5 m/s at one tier for a number of steps
after contact (the bodies start touching: every step is a collision step) and prints the
share of each part of :meth:`porosph.integrator.Integrator.step`, the rebuild interval and
the particle-updates per second of the pair loop alone and of the whole step.  Shares are
meaningful on a busy machine too; absolute rates only on a quiet one.

    python benchmarks/step_profile.py [--tier x2] [--steps 300] [--threads 2] [--out F]

``--out`` appends the figures (with provenance) to a JSON file, e.g.
data/benchmarks/step_profile.json, which the performance chapter shows.
"""
from __future__ import annotations

import argparse
import time
from collections import defaultdict
from pathlib import Path

import numba

from porosph import equations, integrator
from porosph.replication import Scenario, scene_of
from porosph.solver import solver_for as integrator_for


def timed(table, name, fn):
    def wrapper(*a, **kw):
        t0 = time.perf_counter()
        out = fn(*a, **kw)
        table[name] += time.perf_counter() - t0
        return out
    return wrapper


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tier", default="x2", help="3-D tier (x4, x3, x2, x1.5, x1)")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--label", default="", help="free text stored with --out (e.g. the build)")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    numba.set_num_threads(a.threads)
    scene = scene_of(Scenario(0.35, 0.10, 0.06, 12.5), a.tier)
    it = integrator_for(scene, integrator.NumericalSettings(), None)
    for _ in range(a.warmup):  # compile and settle
        it.step()
    T = defaultdict(float)
    # step() looks these up as module globals / attributes at call time
    for name in ("_kick", "_drift", "_predict", "_commit", "_project"):
        setattr(integrator, name, timed(T, name, getattr(integrator, name)))
    equations.rates_half = timed(T, "pair loop (rates_half)", equations.rates_half)
    equations.rates = timed(T, "pair loop (rates)", equations.rates)
    it.nlist.rebuild = timed(T, "neighbour rebuild", it.nlist.rebuild)
    it.nlist.needs_rebuild = timed(T, "rebuild check", it.nlist.needs_rebuild)
    b0 = it.nlist.builds
    t0 = time.perf_counter()
    for _ in range(a.steps):
        it.step()
    wall = time.perf_counter() - t0
    n = it.P.n
    builds = it.nlist.builds - b0
    print(f"{a.tier}: {n} particles, {a.steps} steps, {a.threads} thread(s), "
          f"{builds} rebuilds (every {a.steps / max(builds, 1):.1f} steps), "
          f"list entries/particle {it.nlist.indices.size / n:.1f}")
    print(f"whole step: {n * a.steps / wall:.3g} particle-updates/s ({wall / a.steps * 1e3:.1f} ms/step)")
    for name, s in sorted(T.items(), key=lambda kv: -kv[1]):
        print(f"  {name:26s} {100 * s / wall:5.1f} %  {s / a.steps * 1e3:7.2f} ms/step")
    rest = wall - sum(T.values())
    print(f"  {'other (Python, reorder)':26s} {100 * rest / wall:5.1f} %")
    pl = sum(s for k, s in T.items() if k.startswith("pair loop"))
    if pl:
        print(f"pair loop alone: {n * a.steps / pl:.3g} particle-updates/s")
    if a.out:
        from porosph import io
        old = io.read_json(a.out) if a.out.exists() else dict(results=[])
        old["results"].append(dict(
            label=a.label, tier=a.tier, n=n, steps=a.steps, threads=a.threads,
            rebuild_every_steps=a.steps / max(builds, 1), ms_per_step=wall / a.steps * 1e3,
            updates_per_s=n * a.steps / wall,
            shares={k: v / wall for k, v in T.items()}, provenance=io.provenance()))
        io.write_json_atomic(a.out, old)


if __name__ == "__main__":
    main()
