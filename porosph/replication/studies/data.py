"""Benchmark and data files behind the performance chapter, read as table rows."""
from __future__ import annotations

import json

import numpy as np

from ..records import data_root


def read_data(*parts: str) -> dict | None:
    """A JSON file under the data root (e.g. ``read_data('benchmarks', 'step_profile.json')``),
    or None if it is not there."""
    path = data_root().joinpath(*parts)
    return json.loads(path.read_text()) if path.exists() else None


def benchmark_rows(name: str, drop=("provenance",)) -> list[dict] | None:
    """The ``results`` rows of data/benchmarks/<name>.json (without the ``drop`` fields)."""
    d = read_data("benchmarks", f"{name}.json")
    if d is None:
        return None
    return [{k: v for k, v in r.items() if k not in drop} for r in d["results"]]


def step_profile() -> list[dict] | None:
    """The step profile (benchmarks/step_profile.py): cost per step and the shares of the
    neighbour rebuild, the pair loop and the EOS commit, per build and tier."""
    rows = benchmark_rows("step_profile", drop=())
    if rows is None:
        return None
    out = []
    for r in rows:
        sh = r["shares"]
        out.append(dict(build=r["label"], tier=r["tier"], particles=r["n"],
                        threads=r["threads"], steps=r["steps"],
                        rebuild_every=round(r["rebuild_every_steps"], 1),
                        ms_per_step=r["ms_per_step"], updates_per_s=r["updates_per_s"],
                        rebuild_share=sh.get("neighbour rebuild", 0.0),
                        pair_loop_share=sh.get("pair loop (rates_half)", 0.0),
                        eos_commit_share=sh.get("_commit", 0.0)))
    return out


def symmetry_speed() -> list[dict] | None:
    """Wall time of the full, quarter and axisymmetric solvers per spacing
    (benchmarks/symmetry_speed.py) and the speed-ups of the symmetric ones."""
    rows = benchmark_rows("symmetry_speed")
    if rows is None:
        return None
    walls: dict = {}
    for r in rows:
        walls.setdefault(r["spacing_mm"], {})[r["run"]] = r["wall_s"]
    out = []
    for dx, w in sorted(walls.items()):
        row = dict(spacing_mm=dx, **w)
        if "full, centred" in w and "quarter, centred" in w:
            row["quarter_speedup"] = w["full, centred"] / w["quarter, centred"]
        if "full, corner" in w and "axisymmetric" in w:
            row["axisym_speedup_vs_corner"] = w["full, corner"] / w["axisymmetric"]
        out.append(row)
    return out


def timestep_bins() -> list[dict] | None:
    """What individual time steps could gain (benchmarks/timestep_bins.py): per recorded
    run, the mean work fraction of a block scheme over its samples without and with the
    neighbour limiter, the largest gain that bounds (1 / limited work fraction), the mean
    share of particles in the smallest bin and the median ratio of a particle's own limit to
    the smallest."""
    rows = benchmark_rows("timestep_bins")
    if rows is None:
        return None
    out = []
    for r in rows:
        s = r["samples"]
        if not s:
            continue
        mean = {k: float(np.mean([x[k] for x in s])) for k in
                ("work_fraction", "work_fraction_limited", "smallest_bin_share")}
        out.append(dict(tier=r["tier"], v=r["v"], physics=f"v{r['physics_version']}",
                        particles=r["n"], steps=r["steps"], t_end=r["t_end"], samples=len(s),
                        work_fraction=mean["work_fraction"],
                        work_fraction_limited=mean["work_fraction_limited"],
                        gain_bound=1.0 / mean["work_fraction_limited"],
                        smallest_bin_share=mean["smallest_bin_share"],
                        median_over_min=float(np.median([x["median_over_min"] for x in s]))))
    return out


def code_label(label: str) -> str:
    """A benchmark's label for a reader: which code it timed, without its commit hash
    ('before: 25a14dd (full-buffer zeroing)' -> 'earlier code (full-buffer zeroing)')."""
    import re
    label = re.sub(r"^before:\s*[0-9a-f]{7,40}\s*", "earlier code ", label)
    label = re.sub(r"^after:\s*", "current code: ", label)
    return re.sub(r"\b[0-9a-f]{7,40}\b", "", label).strip()


def large_n() -> list[dict] | None:
    """The collision step at x2 and x1 beside the 64k cube (benchmarks/large_n.py): one
    row per case with its particle-updates per second, ms per step, rebuild interval and
    the shares of pair loop, correction and neighbour rebuild."""
    rows = benchmark_rows("large_n")
    if rows is None:
        return None
    out = []
    for r in rows:
        sh = r["shares"]
        out.append(dict(run=code_label(r.get("label", "")), case=r["case"], tier=r["tier"] or "—",
                        particles=r["n"], order=r["curve"], threads=r["threads"],
                        physics=f"v{r['physics_version']}", ms_per_step=r["ms_per_step"],
                        updates_per_s=r["updates_per_s"],
                        per_particle_us=r["ms_per_step"] * 1e3 / r["n"],
                        rebuild_every=r["rebuild_every_steps"],
                        pair_loop_share=sum(v for k, v in sh.items() if k.startswith("pair loop")),
                        correction_share=sum(v for k, v in sh.items() if k.startswith("correction")),
                        rebuild_share=sh.get("neighbour rebuild", 0.0)))
    return out


def quarter_step() -> list[dict] | None:
    """The quarter solver's step beside the full 3-D step (benchmarks/quarter_step.py):
    one row per case with ms per step, the whole body's particle-updates per second (four
    times the quarter's particles) and the speed-up over the full step of the same run and
    spacing."""
    rows = benchmark_rows("quarter_step")
    if rows is None:
        return None
    full = {(r.get("label", ""), r["tier"][1:]): r["ms_per_step"] for r in rows
            if r["tier"].startswith("x")}
    out = []
    for r in rows:
        base = full.get((r.get("label", ""), r["tier"][1:]))
        out.append(dict(run=r.get("label", ""), tier=r["tier"],
                        solver="full 3-D" if r["tier"].startswith("x") else "quarter",
                        pairs=r["pairs"], particles=r["n"], whole_body=r["n_body"],
                        threads=r["threads"], physics=f"v{r['physics_version']}",
                        list_entries_per_particle=r["list_entries_per_particle"],
                        ms_per_step=r["ms_per_step"],
                        body_updates_per_s=r["body_updates_per_s"],
                        speedup_vs_full=base / r["ms_per_step"] if base else None))
    return out


def reference_wall() -> list[dict] | None:
    """Wall time to decision of the reference collision before (full 3-D, the paper's
    lattice) and after (quarter, axis-centred lattice), one machine and one call
    (benchmarks/reference_wall.py): one row per run with its outcome, steps, ms per step and
    the speed-up over the first run of the same call."""
    rows = benchmark_rows("reference_wall")
    if rows is None:
        return None
    first: dict = {}
    out = []
    for r in rows:
        base = first.setdefault(r.get("label", ""), r["wall_s"])
        out.append(dict(run=r.get("label", ""), tier=r["tier"], solver=r["solver"],
                        lattice=r["lattice"], physics=f"v{r['physics_version']}", v=r["v"],
                        threads=r["threads"], whole_body=r["n_body"], outcome=r["outcome"],
                        m1_over_mt=r["m1_over_mt"], t_stop_s=r["t_stop"], steps=r["steps"],
                        ms_per_step=r["ms_per_step"], wall_s=r["wall_s"],
                        wall_min=r["wall_s"] / 60.0, speedup=base / r["wall_s"]))
    return out


def quarter_budget(target_min: float = 6.0, version: int = 5, v: float = 12.5,
                   config=(0.35, 0.10, 0.06)) -> dict | None:
    """What limits the reference run at 2.6 mm in quarter symmetry: the q1 step profile
    (half list, benchmarks/quarter_step.py; ms per step by part) times the steps of the
    ``version`` q1 run of ``config`` that fragments nearest ``v`` (its decision), against
    ``target_min`` minutes.  ``parts``: minutes each part costs over that run;
    ``ms_per_step_needed``: the whole step the target allows.  None without both."""
    from ..timestep import version_records
    prof = [r for r in benchmark_rows("quarter_step") or []
            if r["tier"] == "q1" and r["pairs"] == "half"]
    recs = version_records("q1", version)
    runs = [(abs(sc.v - v), sc.v, r) for sc, r in recs.items()
            if (sc.phi, sc.R_t, sc.R_p) == tuple(config) and r.get("status") == "ok"
            and not r["growth"]]
    if not prof or not runs:
        return None
    p = prof[-1]
    _, v_run, rec = min(runs, key=lambda t: t[0])
    steps = rec["steps"]
    ms = p["ms_per_step"]
    parts = {k: s * ms for k, s in p["shares"].items()}
    parts["other"] = ms - sum(parts.values())
    minutes = {k: m * steps / 6e4 for k, m in sorted(parts.items(), key=lambda kv: -kv[1])}
    return dict(v=v_run, physics=f"v{version}", steps=steps, t_decided_s=rec["t_stop"],
                ms_per_step=ms, threads=p["threads"],
                profile_physics=f"v{p['physics_version']}", wall_min=ms * steps / 6e4,
                target_min=target_min, ms_per_step_needed=target_min * 6e4 / steps,
                parts={k: round(m, 2) for k, m in minutes.items()})
