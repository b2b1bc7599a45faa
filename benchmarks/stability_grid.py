"""Stability stress grid: phi x v x R_p at a coarse spacing (see porosph.analysis.stability).

Writes data/stability/grid.json (atomically) and prints one line per run.

    python benchmarks/stability_grid.py [--spacing-mm 12] [--t-end 0.1]
    python benchmarks/stability_grid.py --artificial-stress 0.3 --speeds 3 30 --radii 0.06
        (the tensile-instability check: writes data/stability/grid_as0.3.json)
    python benchmarks/stability_grid.py --physics-version 3
        (the grid with physics v3's frozen setting: writes data/stability/grid_p3.json)
"""
from __future__ import annotations

import argparse
from pathlib import Path

from porosph import io
from porosph.physics import frozen_material, frozen_settings
from porosph.analysis.stability import TOLERANCES, grid

DATA = Path(__file__).resolve().parents[1] / "data" / "stability"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--spacing-mm", type=float, default=12.0)
    ap.add_argument("--t-end", type=float, default=0.1)
    ap.add_argument("--phis", type=float, nargs="+", default=[0.13, 0.25, 0.35, 0.45, 0.57])
    ap.add_argument("--speeds", type=float, nargs="+", default=[0.1, 3.0, 30.0])
    ap.add_argument("--radii", type=float, nargs="+", default=[0.02, 0.06, 0.15],
                    help="projectile radii [m]")
    ap.add_argument("--artificial-stress", type=float, default=0.0,
                    help="epsilon of Monaghan's artificial stress (0: the frozen setting)")
    ap.add_argument("--physics-version", type=int, default=2,
                    help="frozen setting and material of this physics version (default 2)")
    ap.add_argument("--out", type=Path, default=None,
                    help="default data/stability/grid.json (grid_as<eps>.json with --artificial-stress)")
    a = ap.parse_args()
    eps = a.artificial_stress
    ver = a.physics_version
    name = "grid" + (f"_as{eps:g}" if eps > 0 else "") + (f"_p{ver}" if ver != 2 else "")
    out = a.out or DATA / f"{name}.json"
    rows = grid(a.phis, a.speeds, a.radii, spacing=a.spacing_mm / 1000, t_end=a.t_end,
                settings=frozen_settings(ver, artificial_stress=eps),
                material=frozen_material(ver))
    io.write_json_atomic(out, dict(tolerances=TOLERANCES, spacing_mm=a.spacing_mm,
                                   t_end=a.t_end, artificial_stress=eps, physics_version=ver,
                                   runs=rows,
                                   provenance=io.provenance()))
    for r in rows:
        print(f"phi={r['phi']:.2f} v={r['v']:5.1f} R_p={r['R_p'] * 100:4.0f}cm "
              f"n={r['n_particles']:6d} steps={r['steps']:5d} "
              + ("NaN" if not r["finite"] else
                 f"dE={r['energy_error']:.1e} vmax/v={r['speed_ratio']:.2f} "
                 f"dt_min/dt0={r['dt_ratio']:.2f} dmin/d={r['min_pair_ratio']:.2f} "
                 f"paired={r['paired_fraction']:.3f}")
              + f" {'stable' if r['stable'] else 'UNSTABLE'}"
              + (" paired" if r.get("pairing") else "") + f" ({r['wall_s']:.0f} s)")
    print(f"{sum(r['stable'] for r in rows)}/{len(rows)} runs stable, "
          f"{sum(bool(r.get('pairing')) for r in rows)} with pairing (tolerances {TOLERANCES})")


if __name__ == "__main__":
    main()
