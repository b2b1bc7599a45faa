"""Queries behind the study chapters (performance, stability): tables built from records,
benchmark files and study records, so that the notebooks only call and plot.

Every function returns plain rows (lists of dicts) or None where its data are not recorded.
"""
from __future__ import annotations

import json

import numpy as np

from ..diagnostics import outcome_class
from ..material import bulk_modulus
from ..stop_rules import DecisionRule
from .ci import validate_early_stop
from .published import Scenario, published_brackets, published_runs
from .records import data_root, lattice_bracket, load_records, study_root
from .tiers import PAPER_SPACING_MM, TIERS


def read_data(*parts: str) -> dict | None:
    """A JSON file under the data root (e.g. ``read_data('benchmarks', 'step_profile.json')``),
    or None if it is not there."""
    path = data_root().joinpath(*parts)
    return json.loads(path.read_text()) if path.exists() else None


def early_stop_rules(tiers, rules=(DecisionRule(kinetic_fraction=1e-3), DecisionRule()),
                     physics_version: int | None = None):
    """Each growth-decision rule checked against every full-length run of ``tiers``
    (replication.validate_early_stop): runs, decisions, false decisions, worst m1 change
    and the wall time it saves."""
    rows = []
    for rule in rules:
        s = validate_early_stop(tiers, rule=rule, physics_version=physics_version)["summary"]
        rows.append(dict(kinetic_fraction=rule.kinetic_fraction, runs=s["runs"],
                         growth_runs=s["growth_runs"], decided=s["decided"],
                         false_decisions=s["false_decisions"],
                         worst_m1_change=s["worst_m1_rel_change"],
                         median_t_decided=s["median_t_decided"],
                         wall_full_s=round(s["wall_s_full"]),
                         wall_early_stop_s=round(s["wall_s_early_stop"]),
                         speed_up=round(s["wall_s_full"] / max(s["wall_s_early_stop"], 1), 2),
                         passed=s["passed"]))
    return rows


#: looser growth rules replayed against the rule in use (the what-we-tried appendix)
LOOSER_RULES = tuple(DecisionRule(kinetic_fraction=k, hold=h)
                     for k in (1e-5, 1e-4, 3e-4) for h in (0.05, 0.1, 0.2))

#: the rule in use beside the same thresholds on the bodies' internal motion only
ENERGY_RULES = tuple(DecisionRule(kinetic_fraction=k, energy=e)
                     for k in (1e-5, 3e-5, 1e-4) for e in ("total", "internal"))


def looser_rule_replay(tiers=("x4", "x3", "x2", "x1.5", "x1"), versions=(2, 3),
                       rules=LOOSER_RULES, fine=("x2", "x1.5", "x1"), mass_tol=0.01,
                       common: bool = False, root=None):
    """Each rule replayed on every record of ``tiers`` and ``versions`` whose history shows
    the whole run (validate_early_stop with complete=True; ``common``: only the records
    every rule can read, so the rows compare like with like): runs, wrong decisions (growth
    decided in a run that fragments, or m1 at the decision more than ``mass_tol`` off the
    end) and the wall time it would save in all and at the ``fine`` tiers.  ``root``: the
    records' root (default data/results)."""
    replays = [[dict(x, version=v) for v in versions for t in tiers
                for x in validate_early_stop(t, root, mass_tol, rule, v,
                                             complete=True)["rows"]] for rule in rules]
    if common:  # only the records every rule reads
        shared = set.intersection(*({(x["tier"], x["version"], x["name"]) for x in got}
                                    for got in replays))
        replays = [[x for x in got if (x["tier"], x["version"], x["name"]) in shared]
                   for got in replays]
    rows = []
    for rule, got in zip(rules, replays):
        dec = [x for x in got if x["t_decided"] is not None]
        wrong = [x for x in dec if x["wrong"]]

        def saved(xs):
            return sum(x["wall_s"] - x["wall_s_decided"] for x in xs
                       if x["t_decided"] is not None) / 3600

        fine_rows = [x for x in got if x["tier"] in fine]
        rows.append(dict(kinetic_fraction=rule.kinetic_fraction, hold_s=rule.hold,
                         energy=rule.energy,
                         runs=len(got), decided=len(dec), wrong=len(wrong),
                         fragments_after=sum(x["changed"] for x in wrong),
                         wall_h=sum(x["wall_s"] for x in got) / 3600,
                         saved_h=saved(got),
                         fine_wall_h=sum(x["wall_s"] for x in fine_rows) / 3600,
                         fine_saved_h=saved(fine_rows),
                         wrong_runs=", ".join(f"{x['tier']} v{x['version']} {x['name']}"
                                              for x in wrong)))
    return rows


def early_stopped_counts(tiers, physics_version: int | None = None) -> list[dict]:
    """How many records of each tier stopped at a growth decision, per rule threshold."""
    counts: dict = {}
    for t in tiers:
        for r in load_records(t, physics_version=physics_version).values():
            if r.get("stop_reason") == "decided":
                key = (t, r["decision_rule"]["kinetic_fraction"])
                counts[key] = counts.get(key, 0) + 1
    return [dict(tier=t, kinetic_fraction=k, records=n) for (t, k), n in sorted(counts.items())]


def tier_costs(tiers, versions) -> list[dict]:
    """Per tier, the records of the first of ``versions`` that has any: runs, particles and
    the median and total wall time, median particle-updates per second."""
    rows = []
    for t in tiers:
        for ver in versions:
            ok = [r for r in load_records(t, physics_version=ver).values()
                  if r.get("status") == "ok"]
            if not ok:
                continue
            rows.append(dict(tier=t, physics_version=ver,
                             spacing_mm=TIERS[t] * PAPER_SPACING_MM, runs=len(ok),
                             particles_median=int(np.median([r["n_particles"] for r in ok])),
                             wall_s_median=float(np.median([r["wall_s"] for r in ok])),
                             wall_s_total=float(sum(r["wall_s"] for r in ok)),
                             updates_per_s_median=float(np.median([r["updates_per_s"]
                                                                   for r in ok]))))
            break
    return rows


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


def centred_lattice_shift(tier: str = "x4", physics_version: int | None = None) -> list[dict]:
    """Per configuration with centred-lattice records at ``tier``: its threshold beside the
    corner lattice's, the shift and whether it stays inside the published half-width (the
    condition for the quarter-symmetry shortcut)."""
    recs = load_records(tier, physics_version=physics_version)
    pub = published_brackets()
    rows = []
    for c in sorted({s.config for s in recs if s.anchor == "centred"}):
        bc, bs = lattice_bracket(recs, c), lattice_bracket(recs, c, anchor="centred")
        pb = pub[c]
        shift = (bs.v_th - bc.v_th) if bs.v_th and bc.v_th else None
        rows.append(dict(config=f"{c[1] * 100:g}cm-{c[2] * 100:g}cm-{c[0] * 100:g}%",
                         published=pb.describe(),
                         corner=bc.describe() if (bc.v_grow or bc.v_frag) else "",
                         centred=bs.describe(), shift=shift, published_half_width=pb.err,
                         shortcut_allowed=(abs(shift) <= pb.err)
                         if shift is not None and pb.err else None))
    return rows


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


def energy_drift(tiers, limit: float = 0.01):
    """Energy error of every record per tier (full 1 s runs and all runs) and the runs above
    ``limit`` x E_init.  Returns (per-tier rows, worst runs)."""
    drift, worst = [], []
    for t in tiers:
        recs = {s: r for s, r in load_records(t).items() if r.get("status") == "ok"}
        full = [r["energy_error"] for r in recs.values() if r.get("stop_reason") == "t_end"]
        allr = [r["energy_error"] for r in recs.values()]
        if not allr:
            continue
        drift.append(dict(tier=t, full_1s_runs=len(full),
                          median_1s=float(np.median(full)) if full else None,
                          max_1s=float(np.max(full)) if full else None,
                          runs=len(allr), median_all=float(np.median(allr)),
                          max_all=float(np.max(allr)),
                          above_limit=int(sum(e > limit for e in allr))))
        worst += [dict(tier=t, scenario=s.name, energy_error=r["energy_error"],
                       stop=r["stop_reason"], t_stop=r["t_stop"])
                  for s, r in recs.items() if r["energy_error"] > limit]
    return drift, worst


def study_beside_frozen(study: str, tier: str = "x4") -> list[dict] | None:
    """Records of a numerical study (data/study/<study>) beside the frozen setting's records
    of the same scenarios and the paper's outcome (None if the study has no records)."""
    study_recs = load_records(tier, root=study_root(study))
    if not study_recs:
        return None
    base = load_records(tier)
    pub = {r["scenario"]: r["growth"] for r in published_runs()}

    def says(r):
        return f"{'growth' if r['growth'] else 'no growth'} ({r['m1'] / r['m_t']:.2f})"

    rows = []
    for s, r in sorted(study_recs.items(), key=lambda t: (t[0].config, t[0].v)):
        if r.get("status") != "ok":
            rows.append(dict(scenario=s.name, status=r.get("status")))
            continue
        b0 = base.get(s)
        rows.append(dict(scenario=s.name,
                         paper={True: "growth", False: "no growth"}.get(pub.get(s), "—"),
                         frozen="—" if b0 is None else says(b0), study=says(r),
                         wall_s=r["wall_s"]))
    return rows


def study_bracket(study: str, config, tier: str = "x4") -> dict:
    """A configuration's bracket under a numerical study, the frozen setting and the paper."""
    study_recs = load_records(tier, root=study_root(study))
    return dict(study=lattice_bracket(study_recs, config).describe(),
                frozen=lattice_bracket(load_records(tier), config).describe(),
                paper=published_brackets()[config].describe())


def thresholds_by_version(configs, tiers=("x4", "x3", "x2", "x1.5", "x1"),
                          versions=(2, 3)) -> list[dict]:
    """One row per (configuration, tier) with records of any of ``versions``: the paper's
    bracket and ours under each version ("—" where that version has no run there), and
    |v_th - paper| where both sides are bracketed."""
    pub = published_brackets()
    recs = {(t, v): load_records(t, physics_version=v) for t in tiers for v in versions}
    rows = []
    for c in configs:
        for t in tiers:
            b = {v: lattice_bracket(recs[t, v], c) for v in versions}
            if all(x.kind == "none" for x in b.values()):
                continue
            row = dict(configuration=f"{c[1] * 100:g}cm-{c[2] * 100:g}cm-{c[0]:.0%}",
                       tier=t, spacing_mm=TIERS[t] * PAPER_SPACING_MM,
                       paper=pub[c].describe())
            for v, x in b.items():
                row[f"v{v}"] = x.describe() if x.kind != "none" else "—"
                row[f"|Δv_th| v{v}"] = (abs(x.v_th - pub[c].v_th)
                                        if x.kind == "bracket" and pub[c].v_th else None)
            rows.append(row)
    return rows


def lattice_ladder(config=(0.35, 0.10, 0.06),
                   tiers=("x4", "q4", "x3", "q3", "x2", "q2", "x1.5", "q1.5", "x1", "q1"),
                   versions=(2, 3), root=None) -> list[dict]:
    """The threshold of ``config`` per tier, lattice and physics version: the paper's
    corner-anchored lattice (full 3-D runs) and the axis-centred one (quarter tiers q<k>,
    and full 3-D runs with ``anchor="centred"``), with the paper's bracket, the run count
    and the wall time those runs cost."""
    from .tiers import tier_geometry
    pub = published_brackets()[tuple(config)]
    rows = []
    for t in tiers:
        anchors = ("centred",) if tier_geometry(t) == "quarter" else ("corner", "centred")
        for v in versions:
            recs = load_records(t, root, physics_version=v)
            for a in anchors:
                mine = [r for s, r in recs.items() if s.config == tuple(config)
                        and s.anchor == a and s.lattice == "cubic" and not s.jitter
                        and not s.rotate_target and not s.rotate_projectile]
                if not mine:
                    continue
                b = lattice_bracket(recs, config, anchor=a)
                rows.append(dict(tier=t, spacing_mm=TIERS[t] * PAPER_SPACING_MM,
                                 solver="quarter" if tier_geometry(t) == "quarter" else "full 3-D",
                                 lattice=a, physics=f"v{v}", ours=b.describe(),
                                 v_th=b.v_th, err=b.err, paper=pub.describe(),
                                 dv_th=(b.v_th - pub.v_th) if b.v_th else None,
                                 runs=len(mine),
                                 wall_h=sum(r["wall_s"] for r in mine) / 3600.0))
    return rows


def _bracketed(rows) -> dict:
    """:func:`lattice_ladder` rows with a two-sided threshold, one per (spacing, version,
    lattice): the quarter tier's where both solvers ran it."""
    out = {}
    for r in rows:
        key = (r["spacing_mm"], r["physics"], r["lattice"])
        if r["v_th"] is not None and (key not in out or r["solver"] == "quarter"):
            out[key] = r
    return out


def ladder_trend(rows, lattice: str, physics: str, grid=()) -> dict | None:
    """The spacing trend of one lattice and physics version in :func:`lattice_ladder` rows:
    ``extrapolate_threshold`` over its two-sided thresholds, or None with fewer than three
    spacings. Returns the tiers used, the order p, v_th at 2.6 mm and in the limit Δ -> 0,
    and at the spacings ``grid`` [mm] (``curve``; for a plot), each median and 16-84 %."""
    from .convergence import extrapolate_threshold
    sel = sorted((r for (_, ver, lat), r in _bracketed(rows).items()
                  if lat == lattice and ver == physics), key=lambda r: -r["spacing_mm"])
    if len(sel) < 3:
        return None
    fit = extrapolate_threshold([r["spacing_mm"] for r in sel], [r["v_th"] for r in sel],
                                [r["err"] for r in sel],
                                at=(0.0, PAPER_SPACING_MM, *np.asarray(grid, float)))
    v0, v26, *curve = fit["predictions"]
    return dict(lattice=lattice, physics=physics, tiers=[r["tier"] for r in sel],
                order=fit["order"], v_paper_spacing=v26, v_continuum=v0, curve=curve,
                fits=fit["fits"])


def lattice_shifts(rows) -> list[dict]:
    """Per spacing and physics version of :func:`lattice_ladder` rows with both lattices
    bracketed: the axis-centred threshold minus the corner one, its uncertainty the sum of
    the two half-widths."""
    two = _bracketed(rows)
    out = []
    for (d, ver, lat), cen in sorted(two.items(), key=lambda kv: (-kv[0][0], kv[0][1])):
        cor = two.get((d, ver, "corner"))
        if lat == "centred" and cor is not None:
            out.append(dict(spacing_mm=d, physics=ver, corner=cor["tier"], centred=cen["tier"],
                            shift=cen["v_th"] - cor["v_th"], err=cen["err"] + cor["err"]))
    return out


#: the drop scenes (10cm-6cm, phi x v) and the (tier, version) columns they are shown in
DROP_PHIS, DROP_SPEEDS = (0.37, 0.40, 0.45, 0.50), (1.0, 2.0, 2.5, 5.0)
DROP_COLUMNS = (("x4", 2), ("x4", 3), ("x3", 3), ("x2", 3))


def _drop_outcomes(phis, speeds, columns, config, root):
    """The scenes, the paper's outcome class of those it has, and per column our decided
    runs as {scene: (class, phi_max, mass fraction above 0.55)} (None, None: no phi
    history in an older record)."""
    scenes = [Scenario(phi, config[0], config[1], v) for phi in phis for v in speeds]
    paper = {r["scenario"]: outcome_class(r["growth"], r["neutral"]) for r in published_runs()
             if r["scenario"] in scenes}
    ours = {}
    for t, ver in columns:
        recs, col = load_records(t, root, physics_version=ver), {}
        for sc in scenes:
            r = recs.get(sc)
            if r is None or r.get("status") != "ok":
                continue
            h = r.get("history", {})
            phi = (max(h["phi_max"]), max(h["f_phi55"])) if h.get("phi_max") else (None, None)
            col[sc] = (outcome_class(r["growth"], bool(r.get("neutral"))),) + phi
        ours[t, ver] = col
    return scenes, paper, ours


def drop_scenes(phis=DROP_PHIS, speeds=DROP_SPEEDS, columns=DROP_COLUMNS,
                config=(0.10, 0.06), root=None) -> list[dict]:
    """The scenes of the drop at phi ~ 37 % (R_t, R_p = ``config``): one row per (phi, v),
    the paper's outcome where it has the run ("—" where not), and per (tier, version) in
    ``columns`` our outcome (diagnostics.outcome_class: gain / neutral / loss), the largest
    filling factor reached and the largest mass fraction above phi = 0.55 ("—": no
    record; records older than the phi_max history give the outcome only)."""
    scenes, paper, ours = _drop_outcomes(phis, speeds, columns, config, root)
    rows = []
    for sc in scenes:
        row = dict(scene=sc.name, paper=paper.get(sc, "—"))
        for t, ver in columns:
            cls, phi_max, f55 = ours[t, ver].get(sc, ("—", None, None))
            row[f"v{ver} {t}"] = (cls if phi_max is None else
                                  f"{cls}; φ_max {phi_max:.3f}; above 0.55: {f55:.1%}")
        rows.append(row)
    return rows


def drop_scene_summary(phis=DROP_PHIS, speeds=DROP_SPEEDS, columns=DROP_COLUMNS,
                       config=(0.10, 0.06), root=None) -> list[dict]:
    """Per (tier, version) column of the drop-scene table: how many scenes have a record,
    how many of those the paper has, how many of them fall in the paper's outcome class
    (gain / loss / neutral), how many of our runs gain mass, and the largest filling factor
    and mass fraction above phi = 0.55 any of them reached (None: no phi history)."""
    _, paper, ours = _drop_outcomes(phis, speeds, columns, config, root)
    out = []
    for t, ver in columns:
        col = ours[t, ver]
        phis_ = [x[1] for x in col.values() if x[1] is not None]
        f55 = [x[2] for x in col.values() if x[2] is not None]
        out.append(dict(tier=t, physics=f"v{ver}", scenes=len(col),
                        with_paper_row=sum(sc in paper for sc in col),
                        paper_class_agrees=sum(paper.get(sc) == x[0] for sc, x in col.items()),
                        ours_gain=sum(x[0] == "gain" for x in col.values()),
                        phi_max=max(phis_, default=None), above_055_max=max(f55, default=None)))
    return out


#: tiers searched for a record, finest first (3-D, then the fast mode at 2.6 mm)
FINEST_FIRST = ("x1", "x1.5", "x2", "x3", "x4", "a1")


def fragmenting_record(sc, tiers=FINEST_FIRST, versions=None):
    """The finest-tier record of scenario ``sc`` that fragments (no growth), as
    (tier, physics version, record), or (None, None, None) when none does: a fragment
    histogram of a run that grew is one bar at the target's filling factor."""
    from ..physics import PHYSICS_VERSION
    versions = versions or tuple(dict.fromkeys((PHYSICS_VERSION, 2)))
    for t in tiers:
        for v in versions:
            r = load_records(t, physics_version=v).get(sc)
            if r is not None and r.get("status") == "ok" and r.get("growth") is False:
                return t, v, r
    return None, None, None


def dt_limit_summary(tiers=("x4", "x3", "x2"), physics_version: int | None = None,
                     config=None, root=None) -> list[dict]:
    """What sets the time step, from the records' per-check history (records that carry
    it): per tier, the share of checks limited by the signal speed, the acceleration or the
    approach bound, the median filling factor of the limiting particle and how often it is
    elastic (regime 0), the median mass fraction above phi = 0.55, and the median ratio of
    the limiting particle's elastic sound speed sqrt(K/rho) to the starting material's: the
    most individual time steps could gain if the limiting particles were few.
    ``config``: one (phi, R_t, R_p) only."""
    rows = []
    for t in tiers:
        kinds, phis, elastic, f55, dts, steps, gain = {}, [], [], [], [], [], []
        for sc, r in load_records(t, root, physics_version).items():
            h = r.get("history", {})
            if r.get("status") != "ok" or not h.get("dt_limit") or (
                    config is not None and sc.config != tuple(config)):
                continue
            for k, phi, reg, f in zip(h["dt_limit"], h["dt_limit_phi"], h["dt_limit_regime"],
                                      h["f_phi55"]):
                if k is None:
                    continue
                kinds[k] = kinds.get(k, 0) + 1
                if phi is not None:
                    phis.append(phi)
                    elastic.append(reg == 0)
                    gain.append(float(np.sqrt(bulk_modulus(phi) / phi
                                              / (bulk_modulus(sc.phi) / sc.phi))))
                f55.append(f)
            dts.append(r["t_stop"] / max(r["steps"], 1))
            steps.append(r["steps"])
        total = sum(kinds.values())
        if not total:
            continue
        rows.append(dict(tier=t, runs=len(steps), checks=total,
                         **{f"limited_by_{k}": v / total for k, v in sorted(kinds.items())},
                         limiting_phi_median=float(np.median(phis)) if phis else None,
                         limiting_elastic=float(np.mean(elastic)) if elastic else None,
                         mass_above_055_median=float(np.median(f55)) if f55 else None,
                         sound_speed_ratio_median=float(np.median(gain)) if gain else None,
                         mean_dt_s=float(np.median(dts)), steps_median=float(np.median(steps))))
    return rows


def dt_step_tally(tiers=("x4", "x3", "x2", "x1.5", "x1"), physics_version: int | None = None,
                  root=None) -> list[dict]:
    """What set dt, step by step, summed over the records that carry the per-step tally
    (``dt_steps``; simulation.new_dt_tally): per tier, the runs and steps counted, the share
    of steps per 'limit/regime', and the median and 90th percentile of the limiting
    particle's filling factor (from the tally's bins, lower bin edges)."""
    rows = []
    for t in tiers:
        by, phi_counts, edges, runs, partial = {}, None, None, 0, 0
        for r in load_records(t, root, physics_version).values():
            tally = r.get("dt_steps")
            if r.get("status") != "ok" or not tally:
                continue
            runs += 1
            partial += bool(tally.get("partial"))
            for k, n in tally["by_limit"].items():
                by[k] = by.get(k, 0) + n
            c = np.asarray(tally["phi_counts"], float)
            phi_counts = c if phi_counts is None else phi_counts + c
            edges = tally["phi_edges"]
        total = sum(by.values())
        if not total:
            continue
        row = dict(tier=t, runs=runs, runs_counted_from_a_resume=partial, steps=total,
                   **{f"share {k}": n / total for k, n in sorted(by.items(), key=lambda kv: -kv[1])})
        if phi_counts is not None and phi_counts.sum() > 0:
            cdf = np.cumsum(phi_counts) / phi_counts.sum()
            lower = [edges[0]] + list(edges)  # bin k >= 1 starts at edges[k - 1]
            row["limiting_phi_median"] = lower[int(np.searchsorted(cdf, 0.5))]
            row["limiting_phi_p90"] = lower[int(np.searchsorted(cdf, 0.9))]
        rows.append(row)
    return rows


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
        out.append(dict(run=r.get("label", ""), case=r["case"], tier=r["tier"] or "—",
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


def paper_resolution_runs(config=(0.35, 0.10, 0.06),
                          tiers=(("x1", 2), ("x1", 3), ("q1", 3)), root=None) -> list[dict]:
    """Every record of ``config`` at the paper's 2.6 mm, per (tier, physics version): the
    full 3-D runs on the paper's lattice and the quarter runs of the axis-centred one, with
    the outcome, when it was decided and the wall time that cost (the headline of the
    performance chapter)."""
    out = []
    for tier, version in tiers:
        recs = load_records(tier, root, physics_version=version)
        for sc, r in sorted(recs.items(), key=lambda kv: kv[0].v):
            if (sc.phi, sc.R_t, sc.R_p) != tuple(config) or r.get("status") != "ok":
                continue
            grew = bool(r["growth"])
            out.append(dict(tier=tier, physics=f"v{version}", v=sc.v, lattice=sc.anchor,
                            particles=r["n_particles"],
                            outcome="growth" if grew else "fragmentation",
                            m1_over_mt=r["m1"] / r["m_t"], t_stop_s=r["t_stop"],
                            steps=r["steps"], wall_s=r["wall_s"],
                            wall_min=r["wall_s"] / 60.0,
                            threads=(r.get("provenance") or {}).get("numba_threads")))
    return out


def render_snapshots(scenes, tier, simulate: bool = False, versions=None):
    """Snapshot files of ``scenes`` for a render panel: of the tier's physics version
    (simulated first with ``simulate``), else of the newest older version that has one.
    Returns (paths, titles); a title names the version when it is not the tier's, and a
    path is None where no version has the snapshot."""
    from .runs import snapshot_run
    from .tiers import tier_version
    own = tier_version(tier)
    versions = versions or tuple(v for v in (own, 2) if v <= own)
    paths, titles = [], []
    for sc in scenes:
        path, ver = None, None
        for k, v in enumerate(dict.fromkeys(versions)):
            path = snapshot_run(sc, tier, simulate=simulate and k == 0, physics_version=v)
            if path is not None:
                ver = v
                break
        paths.append(path)
        titles.append(sc.name if ver in (None, own) else f"{sc.name} (physics v{ver})")
    return paths, titles
