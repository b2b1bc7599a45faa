"""The integrator's clock as a checkpoint stores it: one row of floats."""
from __future__ import annotations

import numpy as np

#: the row's layout; a checkpoint written before the reflection count holds the first four
FIELDS = ("t", "steps", "dt", "builds", "reflections")


def pack(t: float, steps: int, dt: float, builds: int, reflections: int | None) -> np.ndarray:
    """The clock row; an unknown reflection count is stored as -1."""
    return np.array([t, steps, dt, builds, -1 if reflections is None else reflections], float)


def unpack(row) -> dict:
    """The clock of a stored row: t and dt as floats, the counts as ints, ``reflections``
    None where the row was written without a known count."""
    row = [float(c) for c in np.asarray(row).ravel()]
    c = dict(zip(FIELDS, row))
    for k in ("steps", "builds"):
        c[k] = int(c[k])
    n = int(c.get("reflections", -1))
    c["reflections"] = n if n >= 0 else None
    return c
