"""What LLVM's auto-vectorised neighbour gathers cost on this CPU, against scalar code.

The pair loop reads particle j's data through the neighbour list (an indirect load).  When
LLVM vectorises such a loop it uses AVX2/AVX-512 gather instructions; whether that pays
depends on the CPU (and its microcode).  This script times, on the neighbour list of the
reference collision after contact, a distance-only walk over the list (load j, its
position, r^2, a masked sum: the part of the pair loop before any physics) and the
production pair loop ``equations.rates_half``, each in two fresh processes: numba's loop
vectoriser on (the default) and off (``NUMBA_LOOP_VECTORIZE=0``, private numba cache).  It
prints ns per list entry and whether the walk's assembly has gather instructions.

    python benchmarks/gather_cost.py [--tier x2] [--threads 1]

Finding on the session-8 machine (Xeon @ 2.0 GHz, AVX-512): the vectorised walk (with
``vgatherqpd``) took 13.0-13.4 ns per entry, the scalar one 3.6 - gathers 3.7x slower
than scalar loads; the production loop is not vectorised (no gathers either way).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

CHILD = r"""
import json, re, sys
import numba, numpy as np
from porosph.sph import equations, integrator
from porosph.replication import Scenario, scene_of
from porosph.solvers.contract import solver_for as integrator_for

# the first lines of the pair loop (equations.rates_half) on purpose, without the physics
@numba.njit(parallel=True, fastmath=True)
def walk(X, offsets, nbrs, bounds, h):
    supp2 = 4.0 * h * h
    tot = np.zeros(bounds.shape[0] - 1)
    for t in numba.prange(bounds.shape[0] - 1):
        a = 0.0
        for i in range(bounds[t], bounds[t + 1]):
            for k in range(offsets[i], offsets[i + 1]):
                j = nbrs[k]
                dx = X[i, 0] - X[j, 0]
                dy = X[i, 1] - X[j, 1]
                dz = X[i, 2] - X[j, 2]
                r2 = dx * dx + dy * dy + dz * dz
                if r2 < supp2:
                    a += r2
        tot[t] = a
    return tot

tier, threads = sys.argv[1], int(sys.argv[2])
sys.path.insert(0, sys.argv[3])
from timing import best_rate  # the benchmarks' timing rule

def ns_per_entry(fn, args, entries):
    return 1e9 / best_rate(lambda: fn(*args), entries, 1, warm=1, repeats=5)

numba.set_num_threads(threads)
it = integrator_for(scene_of(Scenario(0.35, 0.10, 0.06, 12.5), tier),
                    integrator.NumericalSettings(), None)
for _ in range(20):
    it.step()
off, idx, n = it.nlist.offsets, it.nlist.indices, it.P.n
bounds = equations.chunk_bounds(off, threads)
X = np.ascontiguousarray(it._D[:, :3])
walk_ns = ns_per_entry(walk, (X, off, idx, bounds, it.h), idx.size)
from timing import rates_half_args
pair_ns = ns_per_entry(equations.rates_half, rates_half_args(it)[0], idx.size)
asm = "\n".join(walk.inspect_asm().values())
print(json.dumps(dict(n=n, entries=int(idx.size), walk_ns=walk_ns, pair_ns=pair_ns,
                      walk_gathers=len(re.findall(r"\bvgather", asm)))))
"""


def measure(tier: str, threads: int, vectorise: bool) -> dict:
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, NUMBA_LOOP_VECTORIZE=str(int(vectorise)))
        out = subprocess.run([sys.executable, "-c", CHILD, tier, str(threads),
                              str(Path(__file__).resolve().parent)], env=env,
                             capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tier", default="x2", help="3-D tier of the reference collision")
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args()
    res = {v: measure(a.tier, a.threads, v) for v in (True, False)}
    r = res[True]
    print(f"reference collision at {a.tier}: {r['n']} particles, {r['entries']} list entries, "
          f"{a.threads} thread(s)")
    for v, r in res.items():
        print(f"  loop vectoriser {'on ' if v else 'off'}: walk {r['walk_ns']:.1f} ns/entry "
              f"({r['walk_gathers']} gather instructions), pair loop {r['pair_ns']:.1f} ns/entry")
    print(f"gathered walk / scalar walk: {res[True]['walk_ns'] / res[False]['walk_ns']:.2f}x")


if __name__ == "__main__":
    main()
