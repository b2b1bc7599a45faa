"""Float32 storage of the packed rows (issue: cheaper fine tiers), measured before it is built:
the production pair loop ``equations.rates_half`` on the reference collision after contact,
once with the packed rows as they are (float64) and once with a float32 copy (numba then
compiles a float32 form: half the bytes per gathered row, and the arithmetic on two float32
operands in float32).  Both forms alternate in one process on the same neighbour list; the
least of the repeats counts.  Also the error the copy makes in every rate, as the largest
|difference| over the largest |value| of that rate.

    python benchmarks/pack_precision.py [--tier x2] [--threads 1] [--repeats 5]
        [--out data/benchmarks/pack_precision.json] [--label TEXT]
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numba
import numpy as np

from porosph import physics
from porosph.replication import Scenario, scene_of
from porosph.solvers.contract import solver_for
from porosph.sph import equations

from timing import rates_half_args

RATES = ("acc", "drho", "ds", "du_stress", "du_av", "vsig")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tier", default="x2", help="3-D tier of the reference collision")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--calls", type=int, default=5, help="calls per timed block")
    ap.add_argument("--label", default="")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    numba.set_num_threads(a.threads)
    version = max(physics.FROZEN)
    it = solver_for(scene_of(Scenario(0.35, 0.10, 0.06, 12.5), a.tier),
                    physics.frozen_settings(version), physics.frozen_material(version))
    for _ in range(40):  # past contact: compressed material, full neighbour lists
        it.step()
    forms = {"float64": rates_half_args(it), "float32": rates_half_args(
        it, np.ascontiguousarray(it._D, dtype=np.float32))}
    best = {k: np.inf for k in forms}
    for k, (args, _) in forms.items():  # compile both forms first
        equations.rates_half(*args)
    for _ in range(a.repeats):
        for k, (args, _) in forms.items():
            t0 = time.perf_counter()
            for _ in range(a.calls):
                equations.rates_half(*args)
            best[k] = min(best[k], (time.perf_counter() - t0) / a.calls)
    err = {}
    for name, x64, x32 in zip(RATES, forms["float64"][1], forms["float32"][1]):
        scale = float(np.max(np.abs(x64))) or 1.0
        err[name] = float(np.max(np.abs(x32 - x64))) / scale
    entries = int(it.nlist.indices.size)
    row = dict(tier=a.tier, physics_version=version, n=int(it.P.n), entries=entries,
               threads=a.threads, ms_float64=1e3 * best["float64"],
               ms_float32=1e3 * best["float32"], ratio=best["float32"] / best["float64"],
               ns_per_entry_float64=1e9 * best["float64"] / entries,
               relative_error=err)
    print(f"rates_half at {a.tier} ({row['n']} particles, {entries} list entries, "
          f"{a.threads} thread(s)): float64 {row['ms_float64']:.1f} ms, float32 "
          f"{row['ms_float32']:.1f} ms (x{row['ratio']:.3f})")
    for name, e in err.items():
        print(f"  {name:10s} largest |float32 - float64| / largest |value| = {e:.2e}")
    if a.out:
        from step_profile import append_results
        append_results(a.out, [row], a.label)


if __name__ == "__main__":
    main()
