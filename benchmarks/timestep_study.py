"""The time-step convergence study's bisections (porosph.replication.timestep.run_study):
one bisection per job on a process pool, one numba thread per worker.

Each run is an ordinary record under data/study/timestep/<rule>-cfl<c>/, so a killed
study continues where it stopped when started again (finished runs are reused).

    python benchmarks/timestep_study.py [--workers 2] [--jobs "reference 10.4 mm:radial:0.4" ...]
"""
from __future__ import annotations

import argparse

from porosph.replication import timestep


def parse_job(text: str):
    family, rule, cfl = text.rsplit(":", 2)
    return family, rule, float(cfl)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2, help="processes, one thread each")
    ap.add_argument("--jobs", nargs="*", type=parse_job, default=None,
                    help='"family:rule:cfl" (default: the whole study, in order)')
    args = ap.parse_args()
    for (family, rule, cfl), res in timestep.run_study(args.jobs or timestep.STUDY,
                                                       args.workers, progress=False):
        print(f"{family} | {rule} | cfl {cfl:g} | v_th {res['v_th']} +- {res['err']} "
              f"({res['v_grow']} / {res['v_frag']}, {len(res['runs'])} runs)", flush=True)


if __name__ == "__main__":
    main()
