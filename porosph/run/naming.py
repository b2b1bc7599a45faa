"""Names of collision scenarios and of their record files."""
from __future__ import annotations


def scenario_name(params: dict) -> str:
    """Paper-style name, e.g. '10cm-6cm-35%-12.5m/s' (file-safe variant in record_stem)."""
    def g(x):
        return f"{x:g}"
    return (f"{g(params['R_t'] * 100)}cm-{g(params['R_p'] * 100)}cm-"
            f"{g(round(params['phi'] * 100, 6))}%-{g(params['v'])}m/s")


def record_stem(params: dict) -> str:
    s = scenario_name(params).replace("%", "pc").replace("/", "")
    extra = []
    if params.get("lattice", "cubic") != "cubic":
        extra.append(params["lattice"])
    if params.get("anchor", "corner") != "corner":
        extra.append(params["anchor"])
    if params.get("rotate_target"):
        extra.append(f"rt{params['rotate_target']:g}")
    if params.get("rotate_projectile"):
        extra.append(f"rp{params['rotate_projectile']:g}")
    if params.get("jitter"):
        extra.append(f"j{params['jitter']:g}")
    if params.get("geometry", "3d") != "3d":
        extra.append(params["geometry"])
    return "_".join([s, f"d{params['spacing'] * 1000:g}mm"] + extra)
