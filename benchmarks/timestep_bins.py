"""What individual (power-of-two) time steps could gain: the reference collision's particle
limits binned every few steps (porosph.analysis.timestep_bins).

Runs 10cm-6cm-35 % at ``--v`` m/s (bodies touching at t = 0) under the pipeline's physics
version at one tier to ``--t-end`` and, every ``--every`` steps, records the work fraction
of a block time-step scheme (without and with the neighbour limiter, bins relative to the
smallest particle limit), the share of particles in the smallest bin, the median/smallest
ratio of their own limits, and the global dt and what set it (v3's approach bound, which
a block scheme would have to keep for the approaching particles, is not in the bins).  Appends
the samples to ``--out`` (data/benchmarks/timestep_bins.json), which the performance chapter
summarises.

    python benchmarks/timestep_bins.py --tier x3 [--v 12.5] [--t-end 0.15] [--every 50]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numba
from tqdm import tqdm

from porosph import io, physics
from porosph.analysis import timestep_bins as tb
from porosph.replication import Scenario, scene_of
from porosph.solvers.contract import solver_for


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tier", default="x3")
    ap.add_argument("--v", type=float, default=12.5)
    ap.add_argument("--t-end", type=float, default=0.15)
    ap.add_argument("--every", type=int, default=50)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    numba.set_num_threads(a.threads)
    version = physics.PHYSICS_VERSION
    st = physics.frozen_settings(version)
    it = solver_for(scene_of(Scenario(0.35, 0.10, 0.06, a.v), a.tier), st,
                    physics.frozen_material(version))
    samples = []
    with tqdm(total=a.t_end, unit="s sim", bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s") as bar:
        while it.t < a.t_end:
            dt = it.step()
            bar.update(dt)
            if it.steps % a.every == 0:
                dt_next = it.timestep()  # the global rule, approach bound included
                s = tb.summary(it.vsig, it.acc, it.h, st.cfl, it.nlist.offsets,
                               it.nlist.indices)
                samples.append(dict(t=it.t, step=it.steps, dt=dt_next, limit=it.dt_limit[0], **s))
    n = len(samples)
    mean = {k: sum(s[k] for s in samples) / n for k in ("work_fraction", "work_fraction_limited",
                                                        "smallest_bin_share")}
    print(f"{a.tier}, {it.P.n} particles, {it.steps} steps to t = {it.t:.3f} s: work fraction "
          f"{mean['work_fraction']:.3f} (limited {mean['work_fraction_limited']:.3f}), i.e. at most "
          f"{1 / mean['work_fraction_limited']:.2f}x fewer particle-steps; smallest bin holds "
          f"{100 * mean['smallest_bin_share']:.1f} % of the particles")
    if a.out:
        old = io.read_json(a.out) if a.out.exists() else dict(results=[])
        old["results"].append(dict(tier=a.tier, v=a.v, physics_version=version, n=it.P.n,
                                   steps=it.steps, t_end=it.t, samples=samples,
                                   provenance=io.provenance()))
        io.write_json_atomic(a.out, old)


if __name__ == "__main__":
    main()
