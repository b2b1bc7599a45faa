"""The time-step convergence study's bisections (porosph.replication.timestep), run as a
queue on a process pool: one bisection per job, one numba thread per worker.

Each run is an ordinary record under data/study/timestep/<rule>-cfl<c>/, so a killed
campaign continues where it stopped when started again (finished runs are reused).

    python benchmarks/timestep_study.py [--workers 2] [--jobs "reference 10.4 mm:radial:0.4" ...]
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import time

#: (family, rule, cfl) in the order they run: the reference case first, the paper's rule
#: against its dt -> 0 limit, then the other families, then the 7.8 mm reference
DEFAULT_JOBS = [
    ("reference 10.4 mm", "radial", 0.4), ("reference 10.4 mm", "radial", 0.2),
    ("reference 10.4 mm", "paper", 0.2), ("reference 10.4 mm", "paper", 0.15),
    ("reference 10.4 mm", "radial", 0.3), ("reference 10.4 mm", "paper", 0.4),
    ("10cm-6cm-25% 10.4 mm", "radial", 0.4), ("10cm-6cm-25% 10.4 mm", "radial", 0.2),
    ("10cm-6cm-15% 10.4 mm", "radial", 0.4), ("10cm-6cm-15% 10.4 mm", "radial", 0.2),
    ("10cm-6cm-25% 10.4 mm", "paper", 0.2), ("10cm-6cm-15% 10.4 mm", "paper", 0.2),
    ("reference 7.8 mm", "radial", 0.4), ("reference 7.8 mm", "radial", 0.2),
    ("reference 10.4 mm", "radial", 0.6),
    ("reference 7.8 mm", "paper", 0.2),
]


def run_job(job):
    from porosph.replication import timestep
    family, rule, cfl = job
    t0 = time.perf_counter()
    res = timestep.bisect_family(family, rule, cfl)
    return job, res, time.perf_counter() - t0


def parse_job(text: str):
    family, rule, cfl = text.rsplit(":", 2)
    return family, rule, float(cfl)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2, help="processes, one thread each")
    ap.add_argument("--jobs", nargs="*", type=parse_job, default=None,
                    help='"family:rule:cfl" (default: the whole study, in order)')
    args = ap.parse_args()
    jobs = args.jobs or DEFAULT_JOBS
    with mp.get_context("spawn").Pool(args.workers, maxtasksperchild=1) as pool:
        for (family, rule, cfl), res, wall in pool.imap_unordered(run_job, jobs):
            b = f"{res['v_grow']} / {res['v_frag']}"
            print(f"{family} | {rule} | cfl {cfl:g} | v_th {res['v_th']} +- {res['err']} "
                  f"({b}, {len(res['runs'])} runs, {wall / 60:.1f} min)", flush=True)


if __name__ == "__main__":
    main()
