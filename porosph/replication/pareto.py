"""Run time against error: v_th of a fixed set of configurations bisected at every tier
(3-D and axisymmetric), with the wall time each answer cost (issue "Fast and stable").

The ladder walks from the coarsest tier to the finest; each bisection starts from the
bracket found one tier coarser (widened where the guess is wrong, see
``replication.bisect_threshold``), so a finer tier costs a few runs, not a blind search.
Everything the chapter shows is recomputed from the records in ``data/results``: the
bracket of a configuration at a tier is ``lattice_bracket`` over all its records there, its
cost the wall time of those records.
"""
from __future__ import annotations

import numpy as np

from .. import replication as rp
from ..physics import runs_in

# (phi, R_t, R_p): small and large projectiles, low and high phi, the reference case first.
CONFIGS = ((0.35, 0.1, 0.06), (0.35, 0.1, 0.10), (0.15, 0.1, 0.04), (0.15, 0.1, 0.06),
           (0.25, 0.1, 0.06), (0.25, 0.1, 0.10))

LADDERS = {"3d": ("x4", "x3", "x2", "x1.5", "x1"), "axisym": ("a4", "a3", "a2", "a1.5", "a1")}


def config_name(c) -> str:
    return f"{c[1] * 100:g}cm-{c[2] * 100:g}cm-{c[0] * 100:g}%"


def start_bracket(v_prev: float | None, shrink: float = 0.75) -> rp.Bracket | None:
    """First guess at a finer tier: between ``shrink`` times the coarser v_th and that v_th
    (in 3-D the threshold falls with resolution; a wrong guess is widened by the bisection)."""
    if v_prev is None:
        return None
    return rp.Bracket(round(shrink * v_prev, 2), round(v_prev, 2))


def bisect_ladder(config, tiers, tol: float = 0.5, threads: int | None = 1,
                  root=None, progress: bool = False, checkpoint: bool = True,
                  physics_version: int | None = None) -> list[dict]:
    """Bisect ``config`` at each tier in order, each start taken from the previous answer.
    Existing records (of ``physics_version``, default the pipeline's) are reused and 3-D runs
    are checkpointed (``checkpoint``), so a killed ladder resumes where it stopped, inside the
    run it was in."""
    out, v_prev = [], None
    for t in tiers:
        have = rp.lattice_bracket(rp.load_records(t, root, physics_version), config)
        if (have.kind == "bracket" and have.err <= tol + 1e-9) or have.kind == "inverted":
            res = dict(config=config, v_th=have.v_th, err=have.err, v_grow=have.v_grow,
                       v_frag=have.v_frag, runs=[], converged=True)
        else:
            start = have if have.kind == "bracket" else start_bracket(v_prev)
            res = rp.bisect_threshold(config, t, tol=tol, root=root, bracket=start,
                                      threads=threads, progress=progress,
                                      checkpoint=checkpoint, physics_version=physics_version)
        res["tier"] = t
        out.append(res)
        v_prev = res["v_th"] if res["v_th"] is not None else v_prev
    return out


def table(configs=CONFIGS, tiers=None, root=None,
          physics_version: int | None = None) -> list[dict]:
    """One row per (configuration, tier) with records (of ``physics_version``, default the
    pipeline's; with the time-step study's runs of the same numerics, as compare reads
    them): our bracket on the tier's lattice (quarter tiers: the axis-centred one they run),
    its distance from the published one, and what the records of that configuration cost."""
    from .tiers import tier_anchor, tier_version
    from .timestep import version_records
    tiers = tiers or LADDERS["3d"] + LADDERS["axisym"]
    pub = rp.published_brackets()
    rows = []
    for t in tiers:
        recs = version_records(t, tier_version(t, physics_version), root)
        for c in configs:
            mine = rp.lattice_records(recs, c, anchor=tier_anchor(t))
            if not mine:
                continue
            b, pb = rp.lattice_bracket(mine, c, anchor=tier_anchor(t)), pub[c]
            walls = [r["wall_s"] for r in mine.values()]
            rows.append(dict(config=config_name(c), phi=c[0], R_p_cm=c[2] * 100, tier=t,
                             geometry=rp.tier_geometry(t), spacing_mm=rp.tier_spacing(t) * 1e3,
                             ours=b.describe() if b.kind != "none" else "",
                             bracket_kind=b.kind, v_th=b.v_th,
                             err=abs(b.err) if b.err is not None else None,
                             published=pb.describe(), v_th_pub=pb.v_th, err_pub=pb.err,
                             abs_error=abs(b.v_th - pb.v_th) if b.v_th and pb.v_th else None,
                             within_published=(abs(b.v_th - pb.v_th) <= pb.err + abs(b.err or 0))
                             if b.v_th and pb.v_th else None,
                             runs=len(mine), wall_run_median_s=float(np.median(walls)),
                             # particle-updates (particles x steps): cost without contention
                             work_per_run=float(np.median([r["updates_per_s"] * r["wall_s"]
                                                           for r in mine.values()])),
                             wall_total_s=float(sum(walls)),
                             particles=int(np.median([r["n_particles"] for r in mine.values()]))))
    return rows


def _known(x) -> bool:
    """A value is there (None and NaN, which pandas puts for None, are not)."""
    return x is not None and x == x


def per_tier(rows) -> list[dict]:
    """Aggregate ``table`` rows per tier over the configurations bracketed there: how many,
    their mean and largest |v_th - published|, how many lie within the published bracket, and
    the median cost of a run. Sorted by that cost (the x axis of the front)."""
    groups: dict = {}
    for r in rows:
        if _known(r["abs_error"]):
            groups.setdefault((r["tier"], r["geometry"], r["spacing_mm"]), []).append(r)
    out = []
    for (t, geo, dx), g in groups.items():
        err = [r["abs_error"] for r in g]
        out.append(dict(tier=t, geometry=geo, spacing_mm=dx, configs=len(g),
                        mean_abs_error=float(np.mean(err)), max_abs_error=float(max(err)),
                        within_published=sum(bool(r["within_published"] == 1) for r in g),
                        wall_run_median_s=float(np.median([r["wall_run_median_s"] for r in g])),
                        work_per_run=float(np.median([r["work_per_run"] for r in g]))))
    return sorted(out, key=lambda d: d["wall_run_median_s"])


def shared_comparison(rows, ladder=LADDERS["3d"]) -> list[dict]:
    """Neighbouring tiers of ``ladder`` compared on the configurations both have bracketed.
    ``per_tier`` means are over different sets while a ladder is incomplete, and a finer tier
    that has only the easier configurations would look better than it is."""
    by = _bracketed(rows, ladder)
    have = [t for t in ladder if t in by]
    out = []
    for t0, t1 in zip(have, have[1:]):
        shared = sorted(set(by[t0]) & set(by[t1]))
        if shared:
            out.append(dict(coarse=t0, fine=t1, configs=shared,
                            coarse_mean_abs_error=float(np.mean([by[t0][c]["abs_error"]
                                                                 for c in shared])),
                            fine_mean_abs_error=float(np.mean([by[t1][c]["abs_error"]
                                                               for c in shared]))))
    return out


def _bracketed(rows, ladder) -> dict:
    """``table`` rows with a two-sided threshold error, by tier (of ``ladder``) and config."""
    out: dict = {}
    for r in rows:
        if _known(r["abs_error"]) and r["tier"] in ladder:
            out.setdefault(r["tier"], {})[r["config"]] = r
    return out


def version_comparison(rows_by_version: dict, ladder=LADDERS["3d"]) -> list[dict]:
    """Physics versions compared tier by tier on the configurations every version has
    bracketed there (``rows_by_version``: version -> ``table`` rows).  Per tier: the shared
    configurations, each version's mean |v_th - published| and signed mean (ours - paper)
    over them, and how many lie within the published bracket; a tier where fewer than two
    versions have brackets, or they share none, is left out (a mean over different sets is
    no comparison)."""
    per_ver = {ver: _bracketed(rows, ladder) for ver, rows in rows_by_version.items()}
    out = []
    for t in ladder:
        by = {ver: b[t] for ver, b in per_ver.items() if t in b}
        if len(by) < 2:
            continue
        shared = sorted(set.intersection(*(set(d) for d in by.values())))
        if not shared:
            continue
        row = dict(tier=t, spacing_mm=rp.tier_spacing(t) * 1e3, configs=shared)
        for ver in sorted(by):
            sel = [by[ver][c] for c in shared]
            row[f"v{ver}_mean_abs_error"] = float(np.mean([r["abs_error"] for r in sel]))
            row[f"v{ver}_mean_signed_error"] = float(np.mean([r["v_th"] - r["v_th_pub"]
                                                              for r in sel]))
            row[f"v{ver}_within_published"] = sum(bool(r["within_published"] == 1) for r in sel)
        out.append(row)
    return out


def tier_agreement(tiers=None, root=None, physics_version: int | None = None) -> list[dict]:
    """Outcome agreement with the tables of every table row simulated at each tier (records
    of ``physics_version``, default each tier's), and the median wall time of those runs
    (the other axis of the front)."""
    tiers = tiers or LADDERS["3d"] + LADDERS["axisym"]
    table_rows = {r["scenario"] for r in rp.published_runs()}
    out = []
    for t in tiers:
        recs = {s: r for s, r in rp.load_records(t, root, physics_version).items()
                if s in table_rows}
        if not recs:
            continue
        a = rp.outcome_agreement(recs)
        walls = [r["wall_s"] for r in recs.values() if r.get("status") == "ok"]
        out.append(dict(tier=t, geometry=rp.tier_geometry(t), spacing_mm=rp.tier_spacing(t) * 1e3,
                        table_runs=a["simulated"], agree=a["agree"],
                        agreement=a["agree"] / a["simulated"] if a["simulated"] else None,
                        wall_run_median_s=float(np.median(walls)) if walls else None))
    return out


def front(points) -> list[int]:
    """Indices of the Pareto-optimal points of (cost, error) pairs: no other point is both
    cheaper and at most as wrong."""
    pts = [(i, c, e) for i, (c, e) in enumerate(points) if c is not None and e is not None]
    keep = []
    for i, c, e in pts:
        if not any((c2 <= c and e2 < e) or (c2 < c and e2 <= e) for j, c2, e2 in pts if j != i):
            keep.append(i)
    return sorted(keep, key=lambda i: points[i][0])


STAGES = (("x4", "x3"), ("a4", "a3", "a2", "a1.5"), ("x2",), ("a1",), ("x1.5",))


def main(argv=None) -> int:
    """``python -m porosph.replication.pareto [--stages N]``: run the ladders of every
    configuration, cheapest tiers first (a stage is finished for all configurations before
    the next).  Each tier runs its geometry's default physics version unless
    ``--physics-version`` names one; axisymmetric stages are skipped for a version the fast
    mode cannot run (porosph.physics.runs_in)."""
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stages", type=int, default=len(STAGES), help=f"how many of {STAGES}")
    ap.add_argument("--tol", type=float, default=0.5)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--root", default=None, help="results root (data/results)")
    ap.add_argument("--physics-version", type=int, default=None,
                    help="frozen setting and records of this physics version")
    ap.add_argument("--configs", default=None,
                    help="comma-separated indices into CONFIGS (default: all)")
    a = ap.parse_args(argv)
    configs = (CONFIGS if a.configs is None
               else [CONFIGS[int(i)] for i in a.configs.split(",")])
    root = a.root and __import__("pathlib").Path(a.root)
    version = None if a.physics_version is None else rp.check_version(a.physics_version)
    for stage in STAGES[:a.stages]:
        geometry = rp.tier_geometry(stage[0])
        if version is not None and not runs_in(version, geometry):
            print(f"stage {stage}: skipped (physics v{version} has no axisymmetric form)")
            continue
        ladder = LADDERS[geometry]
        tiers = ladder[:ladder.index(stage[-1]) + 1]
        for c in configs:
            for res in bisect_ladder(c, tiers, tol=a.tol, threads=a.threads, root=root,
                                     physics_version=version):
                if res["tier"] in stage:
                    print(config_name(c), res["tier"], res["v_th"], res["err"], len(res["runs"]),
                          flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
