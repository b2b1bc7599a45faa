"""Comparison with the published tables: agreement per row, thresholds, refitted power laws,
tiers and versions side by side."""
from __future__ import annotations

from collections import defaultdict
from pathlib import Path
import csv
import math
import os

import numpy as np

from .. import io
from ..physics import PHYSICS_VERSION, runs_in
from .tiers import (PAPER_SPACING_MM, TIERS, tier_geometry, tier_name, tier_spacing,
                    tier_version, tier_scenario, tier_anchor)
from .published import PUBLISHED, Scenario, published_brackets, published_runs
from .records import lattice_bracket, lattice_records, load_records, near_threshold


# ---------------------------------------------------------------------- comparison ---
def power_law_fit(x, y, yerr=None):
    """v = eta x^sigma by scipy curve_fit (in log space when errors are absent)."""
    from scipy.optimize import curve_fit
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if len(x) < 3:
        return None
    sig = None if yerr is None else np.maximum(np.asarray(yerr, float), 1e-3)
    p, cov = curve_fit(lambda t, e, s: e * t ** s, x, y, p0=(y[0] * x[0] ** 0.7, -0.7),
                       sigma=sig, absolute_sigma=sig is not None, maxfev=20000)
    err = np.sqrt(np.diag(cov))
    return dict(eta=float(p[0]), eta_err=float(err[0]), sigma=float(p[1]),
                sigma_err=float(err[1]), n=int(len(x)))


def _records(tier: str, root: Path | None, version: int) -> dict:
    """A version's records at a tier (timestep.version_records)."""
    from .timestep import version_records
    return version_records(tier, version, root)


def compare(tier: str, root: Path | None = None, out_dir: Path | None = None,
            physics_version: int | None = None) -> dict:
    """Per-row agreement, per-configuration thresholds and refitted power laws.

    Returns a dict with 'rows', 'configs', 'fits' and 'summary'; writes rows.csv,
    configs.csv and fits.csv under ``out_dir`` when given."""
    tier = tier_name(tier)
    rows = published_runs()
    physics_version = tier_version(tier, physics_version)  # reading: any version's records
    recs = _records(tier, root, physics_version)
    pub_b = published_brackets(rows)
    row_out = []
    for r in rows:
        sc = r["scenario"]
        rec = recs.get(tier_scenario(sc, tier))
        ok = rec is not None and rec.get("status") == "ok"
        g = bool(rec["growth"]) if ok else None
        row_out.append(dict(table=r["table"], name=r["name"], phi=sc.phi, R_t_cm=sc.R_t * 100,
                            R_p_cm=sc.R_p * 100, v_ms=sc.v, published=r["growth"],
                            ours=g, agree=None if g is None else g == r["growth"],
                            published_neutral=r["neutral"],
                            ours_neutral=rec.get("neutral") if ok else None,
                            m1_over_mt=(rec["m1"] / rec["m_t"]) if ok else None,
                            E_diss_frac=(rec["E_diss"] / rec["E_init"]) if ok else None,
                            phi_largest=rec.get("phi_largest") if ok else None,
                            wall_s=rec.get("wall_s") if rec else None,
                            status=rec.get("status") if rec else "missing"))
    conf_out = []
    for c, pb in pub_b.items():
        # table rows and extra (bisection) runs of the configuration, paper's lattice
        ob = lattice_bracket(recs, c, anchor=tier_anchor(tier))
        inside = None
        delta = None
        if pb.v_th is not None and ob.v_th is not None:
            inside = pb.v_grow <= ob.v_th <= pb.v_frag
            delta = ob.v_th - pb.v_th
        conf_out.append(dict(phi=c[0], R_t_cm=c[1] * 100, R_p_cm=c[2] * 100,
                             published=pb.describe(), published_v_grow=pb.v_grow,
                             published_v_frag=pb.v_frag, ours_v_grow=ob.v_grow,
                             ours_v_frag=ob.v_frag, published_v_th=pb.v_th,
                             published_err=pb.err, ours=ob.describe() if ob.kind != "none" else "",
                             ours_v_th=ob.v_th, ours_err=ob.err,
                             ours_kind=ob.kind,
                             inside_published_bracket=inside, delta_v_th=delta))
    fits = []
    with open(PUBLISHED / "fits.csv") as f:
        pub_fits = {float(r["phi"]): r for r in csv.DictReader(f)}
    for phi, pf in pub_fits.items():
        sel = [c for c in conf_out if c["phi"] == phi and c["R_t_cm"] == 10.0
               and c["ours_v_th"] is not None]
        rp = [c["R_p_cm"] for c in sel]
        vt = [c["ours_v_th"] for c in sel]
        er = [c["ours_err"] for c in sel]
        mp = [4 / 3 * math.pi * x ** 3 * phi * 2.0 for x in rp]  # grams (rho_s = 2 g/cm^3)
        fr = power_law_fit(rp, vt, er) if len(sel) >= 3 else None
        fm = power_law_fit(mp, vt, er) if len(sel) >= 3 else None
        fits.append(dict(phi=phi, n=len(sel),
                         eta_r=fr and fr["eta"], eta_r_err=fr and fr["eta_err"],
                         sigma_r=fr and fr["sigma"], sigma_r_err=fr and fr["sigma_err"],
                         eta_m=fm and fm["eta"], eta_m_err=fm and fm["eta_err"],
                         sigma_m=fm and fm["sigma"], sigma_m_err=fm and fm["sigma_err"],
                         pub_eta_r=float(pf["eta_r"]), pub_sigma_r=float(pf["sigma_r"]),
                         pub_eta_m=float(pf["eta_m"]), pub_sigma_m=float(pf["sigma_m"])))
    simulated = [r for r in row_out if r["agree"] is not None]
    distinct = {(r["phi"], r["R_t_cm"], r["R_p_cm"], r["v_ms"]): r for r in simulated}
    both = [c for c in conf_out if c["inside_published_bracket"] is not None]
    summary = dict(tier=tier, geometry=tier_geometry(tier),
                   spacing_mm=TIERS[tier] * PAPER_SPACING_MM,
                   physics_version=physics_version, rows=len(row_out),
                   rows_simulated=len(simulated),
                   rows_agree=sum(r["agree"] for r in simulated),
                   growth_rows_simulated=sum(bool(r["published"]) for r in simulated),
                   growth_rows_agree=sum(r["agree"] for r in simulated if r["published"]),
                   fragmentation_rows_simulated=sum(not r["published"] for r in simulated),
                   fragmentation_rows_agree=sum(r["agree"] for r in simulated
                                                if not r["published"]),
                   distinct_simulated=len(distinct),
                   distinct_agree=sum(r["agree"] for r in distinct.values()),
                   configs=len(conf_out), configs_with_both=len(both),
                   configs_inside_bracket=sum(c["inside_published_bracket"] for c in both),
                   wall_s_total=float(sum(r.get("wall_s") or 0 for r in recs.values())))
    res = dict(summary=summary, rows=row_out, configs=conf_out, fits=fits)
    if out_dir:
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        for key in ("rows", "configs", "fits"):
            _write_csv(out_dir / f"{key}.csv", res[key])
        io.write_json_atomic(out_dir / "summary.json", summary)
    return res


def version_summary(tier: str, physics_version: int, root: Path | None = None) -> dict:
    """One physics version at one tier, as the fidelity chapter compares versions: table
    rows and distinct runs agreeing (growth and fragmentation rows apart), thresholds inside
    the published bracket, mean |v_th - published| per filling factor, the median share of
    E_init taken by the artificial viscosity, the largest filling factor reached and the
    wall time per run (table rows only; configurations bracketed by both)."""
    res = compare(tier, root=root, physics_version=physics_version)
    recs = load_records(tier, root, physics_version)
    table = {r["scenario"] for r in published_runs()}
    ok = [r for s, r in recs.items() if s in table and r.get("status") == "ok"]
    by_phi = defaultdict(list)
    for c in res["configs"]:
        if c["delta_v_th"] is not None:
            by_phi[c["phi"]].append(abs(c["delta_v_th"]))
    s = res["summary"]

    def med(vals):
        vals = [v for v in vals if v is not None]
        return float(np.median(vals)) if vals else None
    return dict(tier=s["tier"], physics_version=physics_version,
                distinct=f"{s['distinct_agree']}/{s['distinct_simulated']}",
                rows=f"{s['rows_agree']}/{s['rows_simulated']}",
                growth_rows=f"{s['growth_rows_agree']}/{s['growth_rows_simulated']}",
                fragmentation_rows=(f"{s['fragmentation_rows_agree']}/"
                                    f"{s['fragmentation_rows_simulated']}"),
                thresholds_inside=f"{s['configs_inside_bracket']}/{s['configs_with_both']}",
                mean_abs_dv_by_phi={f"{k:g}": float(np.mean(v))
                                    for k, v in sorted(by_phi.items())},
                av_share_median=med([(r.get("energy") or {}).get("artificial_viscosity", 0.0)
                                     / r["E_init"] for r in ok if r.get("E_init")]),
                phi_max_median=med([max(r["history"]["phi_max"]) for r in ok
                                    if r.get("history", {}).get("phi_max")]),
                wall_s_median=med([r.get("wall_s") for r in ok]), runs=len(ok))


def _write_csv(path: Path, rows: list[dict]):
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as f:
        if rows:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    os.replace(tmp, path)


def format_comparison(res: dict) -> str:
    s = res["summary"]
    lines = [f"tier {s['tier']} (spacing {s['spacing_mm']:.2f} mm, "
             f"physics v{s['physics_version']}):",
             f"  table rows: {s['rows_agree']}/{s['rows_simulated']} agree "
             f"({s['rows_simulated']} of {s['rows']} simulated); distinct runs "
             f"{s['distinct_agree']}/{s['distinct_simulated']}",
             f"  thresholds: {s['configs_inside_bracket']}/{s['configs_with_both']} "
             f"configurations have our v_th inside the published bracket",
             "  disagreeing rows:"]
    seen = set()
    for r in res["rows"]:
        if r["agree"] is False and r["name"] not in seen:
            seen.add(r["name"])
            lines.append(f"    {r['name']}: paper {r['published']}, ours "
                         f"{'Yes' if r['ours'] else 'No'} (m1/m_t = {r['m1_over_mt']:.3f})")
    lines.append("  thresholds (published | ours | delta):")
    for c in res["configs"]:
        if c["ours"]:
            d = "" if c["delta_v_th"] is None else f"{c['delta_v_th']:+.2f}"
            lines.append(f"    {c['R_t_cm']:g}cm-{c['R_p_cm']:g}cm-{c['phi'] * 100:g}%: "
                         f"{c['published']:>12} | {c['ours']:>12} | {d}")
    lines.append("  power-law fits v_th = eta R_p^sigma (R_p in cm), ours vs paper:")
    for f in res["fits"]:
        if f["eta_r"] is not None:
            lines.append(f"    phi={f['phi']:.2f}: eta_r {f['eta_r']:.1f}+-{f['eta_r_err']:.1f} "
                         f"(paper {f['pub_eta_r']:g}), sigma_r {f['sigma_r']:.2f}+-"
                         f"{f['sigma_r_err']:.2f} (paper {f['pub_sigma_r']:g}), n={f['n']}")
        else:
            lines.append(f"    phi={f['phi']:.2f}: too few thresholds ({f['n']}) to fit")
    return "\n".join(lines)


def format_side_by_side(results: list) -> str:
    """Several tiers (3-D and axisymmetric) in one table: agreement per tier, then every
    configuration's published bracket beside each tier's."""
    head = [f"{r['summary']['tier']} ({r['summary']['geometry']}, "
            f"{r['summary']['spacing_mm']:.2f} mm)" for r in results]
    lines = ["tier: distinct runs agreeing with the paper / simulated; thresholds inside the "
             "published bracket / bracketed"]
    for h, r in zip(head, results):
        s = r["summary"]
        lines.append(f"  {h}: {s['distinct_agree']}/{s['distinct_simulated']}; "
                     f"{s['configs_inside_bracket']}/{s['configs_with_both']}")
    tiers = [r["summary"]["tier"] for r in results]
    lines.append("configuration".ljust(16) + "published".rjust(15)
                 + "".join(t.rjust(22) for t in tiers))
    by = [{(c["phi"], c["R_t_cm"], c["R_p_cm"]): c for c in r["configs"]} for r in results]
    for key, c in by[0].items():
        if not any(b[key]["ours"] for b in by):
            continue
        lines.append(f"{c['R_t_cm']:g}cm-{c['R_p_cm']:g}cm-{c['phi'] * 100:g}%".ljust(16)
                     + c["published"].rjust(15)
                     + "".join((b[key]["ours"] or "-").rjust(22) for b in by))
    return "\n".join(lines)


def outcome_agreement(recs: dict, rows=None) -> dict:
    """Agreement of records (by Scenario) with the published outcome of each distinct run."""
    pub = {}
    for r in rows or published_runs():
        pub[r["scenario"]] = r["growth"]
    ok = {s: bool(r["growth"]) for s, r in recs.items() if r.get("status") == "ok"}
    agree = {s.name: ok[s] == pub[s] for s in ok if s in pub}
    return dict(simulated=len(agree), agree=int(sum(agree.values())),
                per_run={k: bool(v) for k, v in sorted(agree.items())},
                outcomes={s.name: g for s, g in sorted(ok.items(), key=lambda t: t[0].name)})


def geometry_agreement(tier_a: str, tier_b: str, root: Path | None = None,
                       physics_version: int | None = None) -> dict:
    """Validate one tier against another (the axisymmetric against the 3-D one at the same
    spacing), both under one physics version (default: ``tier_a``'s): outcome of every
    scenario simulated in both, largest-fragment masses, and the thresholds of
    configurations bracketed in both.  Returns dict(rows, configs, summary)."""
    version = tier_version(tier_a, physics_version)
    ra, rb = load_records(tier_a, root, version), load_records(tier_b, root, version)
    rows = []
    for sc in sorted(set(ra) & set(rb), key=lambda s: (s.config, s.v)):
        a, b = ra[sc], rb[sc]
        if a.get("status") != "ok" or b.get("status") != "ok":
            continue
        if sc.lattice != "cubic" or sc.rotate_target or sc.rotate_projectile:
            continue
        rows.append(dict(name=sc.name, phi=sc.phi, R_t_cm=sc.R_t * 100, R_p_cm=sc.R_p * 100,
                         v_ms=sc.v, anchor=sc.anchor, growth_a=bool(a["growth"]),
                         growth_b=bool(b["growth"]), agree=bool(a["growth"]) == bool(b["growth"]),
                         m1_mt_a=a["m1"] / a["m_t"], m1_mt_b=b["m1"] / b["m_t"],
                         phi_largest_a=a.get("phi_largest"), phi_largest_b=b.get("phi_largest"),
                         wall_a=a.get("wall_s"), wall_b=b.get("wall_s")))
    pub = published_brackets()
    configs = []
    for c in sorted({s.config for s in ra} & {s.config for s in rb}):
        ba, bb = lattice_bracket(ra, c), lattice_bracket(rb, c)
        pb = pub.get(c)
        within = None
        if ba.v_th is not None and bb.v_th is not None and pb is not None and pb.err:
            within = abs(ba.v_th - bb.v_th) <= 2 * pb.err  # one published bracket width
        configs.append(dict(phi=c[0], R_t_cm=c[1] * 100, R_p_cm=c[2] * 100,
                            a=ba.describe() if (ba.v_grow or ba.v_frag) else "",
                            b=bb.describe() if (bb.v_grow or bb.v_frag) else "",
                            v_th_a=ba.v_th, v_th_b=bb.v_th,
                            delta=(ba.v_th - bb.v_th) if ba.v_th and bb.v_th else None,
                            published=pb.describe() if pb else "",
                            within_published_width=within))
    both = [c for c in configs if c["within_published_width"] is not None]
    table = {r["scenario"].name for r in published_runs()}
    for r in rows:
        r["table_row"] = r["name"] in table and r["anchor"] == "corner"
    tab = [r for r in rows if r["table_row"]]
    summary = dict(tier_a=tier_name(tier_a), tier_b=tier_name(tier_b), rows=len(rows),
                   agree=sum(r["agree"] for r in rows), table_rows=len(tab),
                   table_agree=sum(r["agree"] for r in tab),
                   table_growth_a_frag_b=sum(r["growth_a"] and not r["growth_b"] for r in tab),
                   table_frag_a_growth_b=sum(r["growth_b"] and not r["growth_a"] for r in tab),
                   growth_a_frag_b=sum(r["growth_a"] and not r["growth_b"] for r in rows),
                   frag_a_growth_b=sum(r["growth_b"] and not r["growth_a"] for r in rows),
                   configs_both=len(both),
                   configs_within=sum(c["within_published_width"] for c in both),
                   wall_a=float(sum(r["wall_a"] or 0 for r in rows)),
                   wall_b=float(sum(r["wall_b"] or 0 for r in rows)))
    return dict(rows=rows, configs=configs, summary=summary)


#: 3-D and fast-mode tiers, finest last, that a section figure draws beside its own tier
SERIES_TIERS = ("x4", "x3", "x2", "x1.5", "x1", "a1")


def _tier_versions(tiers, exclude, versions):
    """(tier, version, seen) for every tier but ``exclude`` and each of ``versions``
    (default: PHYSICS_VERSION, then 2) that runs in its geometry; ``seen`` is one set per
    tier, so that a series function takes each item at the first version that has it."""
    versions = versions or tuple(dict.fromkeys((PHYSICS_VERSION, 2)))
    for t in tiers:
        if exclude is not None and tier_name(t) == tier_name(exclude):
            continue
        seen: set = set()
        for v in versions:
            if runs_in(v, tier_geometry(t)):
                yield t, v, seen


def _series(t, v, **payload) -> dict:
    return dict(tier=tier_name(t), spacing_mm=tier_spacing(t) * 1e3, geometry=tier_geometry(t),
                physics_version=v, **payload)


def _config_key(c) -> tuple:
    """(phi, R_t, R_p) in metres of a compare() configuration or row."""
    return (c["phi"], c["R_t_cm"] / 100, c["R_p_cm"] / 100)


def tier_series(select, tiers=SERIES_TIERS, exclude: str | None = None,
                versions=None, root: Path | None = None) -> list[dict]:
    """Our thresholds of the configurations ``select(config)`` keeps, as series of
    dict(tier, spacing_mm, geometry, physics_version, configs, runs): per tier, each
    configuration at the first of ``versions`` (default: PHYSICS_VERSION, then 2) that has
    runs of it, one series per version, so no series mixes versions and none drops a
    configuration that only an older version has run.  ``exclude``: the tier the figure
    already draws."""
    out = []
    for t, v, seen in _tier_versions(tiers, exclude, versions):
        confs = [c for c in compare(t, root, physics_version=v)["configs"]
                 if select(c) and _config_key(c) not in seen
                 and (c["ours_v_grow"] is not None or c["ours_v_frag"] is not None)]
        if confs:
            seen |= {_config_key(c) for c in confs}
            recs = _records(t, root, v)
            runs = sum(len(lattice_records(recs, _config_key(c), anchor=tier_anchor(t)))
                       for c in confs)
            out.append(_series(t, v, configs=confs, runs=runs))
    return out


def ladder_series(select, version: int | None = None) -> list[dict]:
    """:func:`tier_series` of one frozen version (default the newest) over the spacings of
    the paper-spacing campaign (paper_spacing.LADDER: 10.4 and 7.8 mm full 3-D, 5.2 and
    2.6 mm quarter symmetry): where a claim's configurations stand at the paper's spacing."""
    from ..physics import FROZEN
    from .paper_spacing import LADDER
    return tier_series(select, tiers=LADDER, versions=(version or max(FROZEN),))


def near_threshold_series(configs, tiers=SERIES_TIERS, exclude: str | None = None,
                          versions=None, root: Path | None = None) -> list[dict]:
    """Our runs closest to the threshold (records.near_threshold) of each of ``configs``
    (compare() configurations) at further tiers, as series of dict(tier, spacing_mm,
    geometry, physics_version, pairs, runs), each configuration at the first version with
    runs of it (as :func:`tier_series`)."""
    out = []
    for t, v, seen in _tier_versions(tiers, exclude, versions):
        recs = _records(t, root, v)
        pairs = []
        for key in (_config_key(c) for c in configs):
            p = near_threshold(recs, key) if key not in seen else None
            if p and (p["growth"] is not None or p["fragmentation"] is not None):
                pairs.append(p)
                seen.add(key)
        if pairs:
            runs = sum((p["growth"] is not None) + (p["fragmentation"] is not None)
                       for p in pairs)
            out.append(_series(t, v, pairs=pairs, runs=runs))
    return out


def config_series(configs, tiers=SERIES_TIERS, exclude: str | None = None, versions=None,
                  root: Path | None = None) -> list[dict]:
    """Every finished run of each of ``configs`` ((phi, R_t, R_p) in metres) on the paper's
    lattice at further tiers, as series of dict(tier, spacing_mm, geometry,
    physics_version, runs, records) with ``records`` the runs' record_row dicts sorted by v,
    each configuration at the first version with runs of it (as :func:`tier_series`)."""
    from .records import record_row
    out = []
    for t, v, seen in _tier_versions(tiers, exclude, versions):
        recs = _records(t, root, v)
        rows = []
        for c in map(tuple, configs):
            mine = lattice_records(recs, c) if c not in seen else {}
            if mine:
                seen.add(c)
                rows += [record_row(r) for _, r in sorted(mine.items(), key=lambda kv: kv[0].v)]
        if rows:
            out.append(_series(t, v, runs=len(rows), records=rows))
    return out


def row_series(select, tiers=SERIES_TIERS, exclude: str | None = None, versions=None,
               root: Path | None = None) -> list[dict]:
    """The simulated table rows ``select(row)`` keeps (compare()['rows']) at further tiers,
    as series of dict(tier, spacing_mm, geometry, physics_version, rows), each row at the
    first version that simulated it (as :func:`tier_series`)."""
    out = []
    for t, v, seen in _tier_versions(tiers, exclude, versions):
        rows = [r for r in compare(t, root, physics_version=v)["rows"]
                if r["ours"] is not None and select(r) and r["name"] not in seen]
        if rows:
            seen |= {r["name"] for r in rows}
            out.append(_series(t, v, rows=rows))
    return out


def fit_table(res: dict) -> list[dict]:
    """The power-law fits of a ``compare`` result beside the paper's fit table (fits.csv),
    as display rows: v_th = eta R_p^sigma from the thresholds (r) and the largest-fragment
    fits (m), ours and the paper's, each with its uncertainty."""
    with open(PUBLISHED / "fits.csv") as f:
        paper = {float(r["phi"]): r for r in csv.DictReader(f)}

    def pm(v, e, digits):
        return "—" if v is None else f"{v:.{digits}f} ± {abs(e):.{digits}f}"
    rows = []
    for fit in res["fits"]:
        p = paper.get(fit["phi"], {})
        row = {"φ": f"{fit['phi']:.0%}", "thresholds": fit["n"]}
        for q, digits in (("eta_r", 1), ("sigma_r", 2), ("eta_m", 1), ("sigma_m", 2)):
            row[f"{q} ours"] = pm(fit.get(q), fit.get(f"{q}_err") or 0.0, digits)
            row[f"{q} paper"] = (pm(float(p[q]), float(p[f"{q}_err"]), digits) if p else "—")
        rows.append(row)
    return rows
