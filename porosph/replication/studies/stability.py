"""The numerical stress tests: the stability grid and the tensile-instability comparison."""
from __future__ import annotations

from .data import read_data


def stability_grid(name: str = "grid") -> dict | None:
    """The stability grid data/stability/<name>.json (benchmarks/stability_grid.py)."""
    return read_data("stability", f"{name}.json")


def tensile_grid_comparison(frozen: str = "grid_as0", other: str = "grid_as0.3",
                            cols=("paired_fraction", "min_pair_ratio", "energy_error",
                                  "dt_ratio", "wall_s")) -> list[dict] | None:
    """The stability grid without and with artificial stress, row by row (phi, v, R_p)."""
    a, b = stability_grid(frozen), stability_grid(other)
    if a is None or b is None:
        return None
    key = ("phi", "v", "R_p")
    other_rows = {tuple(r[k] for k in key): r for r in b["runs"]}
    rows = []
    for r in a["runs"]:
        o = other_rows.get(tuple(r[k] for k in key))
        if o is None:
            continue
        row = {k: r[k] for k in key}
        row.update({f"{c}_frozen": r[c] for c in cols})
        row.update({f"{c}_{other.split('_', 1)[-1]}": o[c] for c in cols})
        row["wall_ratio"] = o["wall_s"] / r["wall_s"] if r["wall_s"] else None
        rows.append(row)
    return rows
