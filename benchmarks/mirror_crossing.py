"""Particles crossing a mirror plane: how often they do in collision runs, and what leaving
the rates of a reflected particle unmirrored (the quarter solver before the fix) costs.

1. The test scene of tests/test_symmetry.py (4cm-2cm-35 %, 8 mm, 100 m/s inflow onto x = 0,
   45 steps): the quarter run against its full-3-D counterpart, with the rates mirrored (the
   solver) and with a reflection that leaves them as they were (a copy of the old one).
2. Collision runs of the 10cm-6cm families (v5 quarter; v2 axisymmetric fast mode) to a
   fixed time: how many particles were put back across a plane.

    python benchmarks/mirror_crossing.py [--out data/benchmarks/mirror_crossing.json]
"""
from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numba as nb
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

#: (geometry, spacing [m], phi, v [m/s], t_end [s]) of the collision runs (10cm-6cm)
RUNS = (("quarter", 0.0104, 0.35, 14.0, 0.15), ("quarter", 0.0078, 0.15, 9.5, 0.25),
        ("quarter", 0.0052, 0.35, 14.0, 0.08), ("axisym", 0.0052, 0.35, 12.0, 0.1),
        ("axisym", 0.0026, 0.15, 9.0, 0.2), ("axisym", 0.0026, 0.45, 25.0, 0.1))


@nb.njit
def _reflect_positions_only(x, v, s, acc, ds, axis):
    """The old reflection: x, v and S mirrored, the rates left as they were."""
    odd = 4 if axis == 0 else 5
    n = 0
    for i in range(x.shape[0]):
        if x[i, axis] < 0.0:
            x[i, axis] = -x[i, axis]
            v[i, axis] = -v[i, axis]
            s[i, 3] = -s[i, 3]
            s[i, odd] = -s[i, odd]
            n += 1
    return n


def test_scene(rates_mirrored: bool) -> dict:
    import porosph.solvers.symmetry as sym
    from collision_state import mirrored, quarter_and_full
    from porosph.physics import frozen_material, frozen_settings
    keep = sym.reflect_across
    if not rates_mirrored:
        sym.reflect_across = _reflect_positions_only
    try:
        itf, itq, F, Q, j = quarter_and_full((0.04, 0.02, 0.35, 10.0, 0.008),
                                             frozen_settings(5), frozen_material(5),
                                             inflow=100.0, steps=45)
    finally:
        sym.reflect_across = keep
    x, v, s = mirrored(F, j)
    return dict(rates_mirrored=rates_mirrored, steps=itq.steps, crossings=itq.reflections,
                max_dx_m=float(np.abs(x - Q.x).max()), max_dv_ms=float(np.abs(v - Q.v).max()),
                max_ds_rel=float(np.abs(s - Q.s).max() / np.abs(F.s).max()))


def collision_run(geometry, spacing, phi, v, t_end) -> dict:
    from porosph.physics import frozen_material, frozen_settings
    from porosph.scenes import collision
    from porosph.solvers.axisym import AxisymIntegrator
    from porosph.solvers.symmetry import MirrorIntegrator
    if geometry == "quarter":
        sc = collision(0.10, 0.06, phi, v, spacing, anchor="centred", geometry="quarter")
        it = MirrorIntegrator(sc.particles, sc.spacing, frozen_settings(5),
                              material=frozen_material(5))
    else:
        sc = collision(0.10, 0.06, phi, v, spacing, geometry="axisym")
        it = AxisymIntegrator(sc.particles, sc.spacing)
    t0 = time.perf_counter()
    while it.t < t_end:
        it.step()
    return dict(geometry=geometry, physics_version=it.physics_version, R_t_cm=10, R_p_cm=6,
                phi=phi, v=v,
                spacing_mm=spacing * 1e3, t_end=t_end, steps=it.steps,
                crossings=it.reflections, wall_s=time.perf_counter() - t0)


def main():
    from porosph import io
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("data/benchmarks/mirror_crossing.json"))
    args = ap.parse_args()
    scene = [test_scene(True), test_scene(False)]
    # spawn: a forked child of a process whose numba threads have started can hang or die
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        runs = list(pool.map(collision_run, *zip(*RUNS)))
    out = dict(test_scene=scene, runs=runs, provenance=io.provenance())
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
