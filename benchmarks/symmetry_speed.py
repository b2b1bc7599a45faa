"""Wall time of the quarter-symmetry run against the full run of the same (axis-centred)
lattice, and of the axisymmetric run at the same spacing: the reference collision
10cm-6cm-35 %-12.5 m/s for a fixed physical time.  Run on a quiet machine; the ratios
printed in one run are the figures to quote.

    python benchmarks/symmetry_speed.py [--spacing-mm 10.4 5.2] [--t-end 0.03] [--threads 2]
        [--out data/benchmarks/symmetry_speed.json]
"""
from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numba

from porosph.scenes import collision
from porosph.run.simulation import run_collision


def wall(scene, t_end):
    t0 = time.perf_counter()
    rec = run_collision(scene, t_end=t_end, progress=False, stop_on_fragmentation=False,
                        check_interval=t_end / 3)
    return time.perf_counter() - t0, rec


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spacing-mm", type=float, nargs="+", default=[10.4, 5.2])
    ap.add_argument("--t-end", type=float, default=0.03)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None, help="also write the figures as JSON")
    a = ap.parse_args()
    results = []
    numba.set_num_threads(a.threads)
    args = (0.10, 0.06, 0.35, 12.5)
    for d in a.spacing_mm:
        sp = d / 1000
        for kw in (dict(anchor="centred", geometry="quarter"), dict(geometry="axisym"), {}):
            wall(collision(0.04, 0.02, 0.35, 5.0, 0.008, **kw), 0.002)  # compile, warm
        out = {}
        for label, kw in (("full, centred", dict(anchor="centred")),
                          ("quarter, centred", dict(anchor="centred", geometry="quarter")),
                          ("full, corner", dict()),
                          ("axisymmetric", dict(geometry="axisym"))):
            w, rec = wall(collision(*args, sp, **kw), a.t_end)
            out[label] = (w, rec)
            results.append(dict(spacing_mm=d, run=label, particles=rec["n_particles"],
                                steps=rec["steps"], wall_s=w, t_end=a.t_end))
            print(f"{d:5.1f} mm  {label:17s} {rec['n_particles']:7d} particles  "
                  f"{rec['steps']:6d} steps  wall {w:7.2f} s", flush=True)
        f, q = out["full, centred"][0], out["quarter, centred"][0]
        print(f"{d:5.1f} mm  quarter speed-up {f / q:.2f}x; axisymmetric speed-up over the "
              f"full corner run {out['full, corner'][0] / out['axisymmetric'][0]:.1f}x")
    if a.out:
        from porosph.io import provenance, write_json_atomic
        write_json_atomic(a.out, dict(results=results, threads=a.threads,
                                      cpu=platform.processor() or platform.machine(),
                                      provenance=provenance()))


if __name__ == "__main__":
    main()
