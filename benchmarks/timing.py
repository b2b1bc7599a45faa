"""The timing rule every benchmark here uses (import it from a script in this folder)."""
from __future__ import annotations

import time


def best_rate(step, n: int, steps: int, warm: int = 3, repeats: int = 3) -> float:
    """Best particle-updates per second (n x steps / wall s) over ``repeats`` timed blocks of
    ``steps`` calls of ``step()``, after ``warm`` untimed calls (JIT compilation, caches).
    The best block, not the mean: other processes only ever slow a block down."""
    for _ in range(warm):
        step()
    best = 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            step()
        best = max(best, n * steps / (time.perf_counter() - t0))
    return best


def rates_half_args(it, D=None):
    """The arguments the solver ``it`` passes to ``equations.rates_half`` (its
    ``_rates_half_args``), with fresh output arrays and buffers and ``D`` in place of the
    packed rows when given: (args, outputs), outputs = (acc, drho, ds, du_stress, du_av,
    vsig).  ``it`` must have evaluated once (chunk bounds and correction matrices set)."""
    import numpy as np
    n = it.P.n
    out = (np.zeros((n, 3)), np.zeros(n), np.zeros((n, 6)), np.zeros(n), np.zeros(n),
           np.zeros(n))
    return it._rates_half_args(D, out, np.zeros_like(it._buf)), out
