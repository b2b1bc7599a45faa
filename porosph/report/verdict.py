"""Does the paper replicate?  One row per claim of Meru et al. (2013): the paper's value,
ours at the best-resolved tier that has it, and a verdict by a stated rule.

Rules (fixed here, not per claim after the fact):

* a **threshold** is *reproduced* when our bracket [v_grow, v_frag] overlaps the paper's,
  *partly* when the midpoints differ by at most 20 % of the paper's, else *not*;
* a **trend** (v_th against one parameter over the paper's configurations) is *reproduced*
  when our thresholds order the configurations as the paper's do (same sign of every
  step), *partly* when only the overall direction (first to last) agrees, else *not*;
* a **power law** v_th = eta R_p^sigma is *reproduced* when |sigma - sigma_paper| is
  within twice the combined uncertainty, *partly* when sigma has the paper's sign;
* a **set of outcomes** (rows, or records of a kind) is *reproduced* at >= 80 % agreement,
  *partly* when at least one agrees, else *not*;
* a **set of shifts** (the appendix: each lattice's threshold minus the cubic one's, with the
  sum of the two half-widths) is judged as a set of outcomes, a shift agreeing when our
  interval overlaps the paper's.

Thresholds come from the corner-anchored cubic lattice (the paper's); the best tier is the
finest 3-D tier at which every configuration of the claim is bracketed on both sides.
"""
from __future__ import annotations

import numpy as np

from .. import replication as rp
from .. import physics

#: 3-D tiers from the finest (the paper's spacing) to the coarsest; at each spacing the
#: full solver on the paper's lattice first, then quarter symmetry on the axis-centred one
BEST_FIRST = ("x1", "q1", "x1.5", "q1.5", "x2", "q2", "x3", "q3", "x4")
REPRODUCED, PARTLY, NOT, MISSING = "reproduced", "partly", "not reproduced", "no data"
#: the records bound some thresholds from one side only: the trend cannot be judged
UNDETERMINED = "undetermined (one-sided)"


def _brackets(configs, tier, version):
    """Our brackets at a tier: the paper's corner lattice, or the axis-centred lattice of a
    quarter tier (the only one it runs); a version's records with the time-step study's
    runs of the same numerics (timestep.version_records), as the time-step chapter reads
    them."""
    from ..replication.timestep import version_records
    recs = version_records(tier, physics.PHYSICS_VERSION if version is None else version)
    return [rp.lattice_bracket(recs, c, anchor=rp.tier_anchor(tier)) for c in configs]


def _tier_records(tier, version) -> dict:
    """A version's records at a tier (timestep.version_records) keyed by the paper's
    scenario: a quarter tier's axis-centred twin of a table row counts as that row."""
    from ..replication.timestep import version_records
    recs = version_records(tier, version)
    if rp.tier_geometry(tier) != "quarter":
        return recs
    from dataclasses import replace
    return {replace(s, anchor="corner") if s.anchor == "centred" else s: r
            for s, r in recs.items()}


def best_common_tier(configs, version=None, tiers=BEST_FIRST):
    """The finest tier at which every configuration has a two-sided bracket, with the
    brackets; (None, None) when no tier has them all."""
    for t in tiers:
        b = _brackets(configs, t, version)
        if all(x.kind == "bracket" for x in b):
            return t, b
    return None, None


def _spacing(tier):
    quarter = ", quarter symmetry" if rp.tier_geometry(tier) == "quarter" else ""
    return f"{tier} ({rp.TIERS[tier] * rp.PAPER_SPACING_MM:.1f} mm{quarter})"


def threshold_verdict(ours: rp.Bracket, paper: rp.Bracket) -> str:
    if ours is None or ours.kind != "bracket":
        return MISSING
    if ours.v_grow <= paper.v_frag and paper.v_grow <= ours.v_frag:
        return REPRODUCED
    return PARTLY if abs(ours.v_th - paper.v_th) <= 0.2 * paper.v_th else NOT


def trend_verdict(ours, paper) -> str:
    d_o, d_p = np.sign(np.diff(ours)), np.sign(np.diff(paper))
    if np.array_equal(d_o, d_p):
        return REPRODUCED
    return PARTLY if np.sign(ours[-1] - ours[0]) == np.sign(paper[-1] - paper[0]) else NOT


def share_verdict(agree: int, total: int) -> str:
    if total == 0:
        return MISSING
    return REPRODUCED if agree >= 0.8 * total else (PARTLY if agree >= 1 else NOT)


def _fmt(b: rp.Bracket) -> str:
    """A bracket as the book shows it: 'v ± e' to two decimals, or '> v' / '< v'."""
    if b is None or b.kind == "none":
        return "-"
    if b.kind == "bracket":
        return f"{b.v_th:.2f} ± {b.err:.2f}"
    return b.describe()


def _v(x: float) -> str:
    return f"{x:.2f}".rstrip("0").rstrip(".")


def _trend(claim, configs, label_of, version):
    pub = rp.published_brackets()
    paper = [pub[c] for c in configs]
    tier, ours = best_common_tier(configs, version)
    row = dict(claim=claim, paper=", ".join(f"{label_of(c)}: {b.v_th:g}"
                                              for c, b in zip(configs, paper)))
    if tier is None:  # the finest tier with a run of every configuration, as it stands
        for t in BEST_FIRST:
            b = _brackets(configs, t, version)
            if all(x.kind != "none" for x in b):
                return dict(row, ours=", ".join(f"{label_of(c)}: {_fmt(x)}"
                                                for c, x in zip(configs, b)),
                            tier=_spacing(t), verdict=UNDETERMINED)
        return dict(row, ours="-", tier="-", verdict=MISSING)
    return dict(row, ours=", ".join(f"{label_of(c)}: {_v(b.v_th)}" for c, b in zip(configs, ours)),
                tier=_spacing(tier),
                verdict=trend_verdict([b.v_th for b in ours], [b.v_th for b in paper]))


def _fits(version):
    """Our sigma_r per filling factor, at the finest tier with >= 3 thresholds."""
    rows = {}
    for t in BEST_FIRST:  # finest first
        for f in rp.compare(t, physics_version=version)["fits"]:
            if f["sigma_r"] is not None and f["phi"] not in rows:
                rows[f["phi"]] = dict(tier=t, sigma=f["sigma_r"], err=f["sigma_r_err"],
                                      n=f["n"])
    return rows


def _paper_fits():
    """The paper's fit table (sigma_r and its uncertainty per filling factor)."""
    import csv
    with open(rp.PUBLISHED / "fits.csv") as f:
        return {float(r["phi"]): (float(r["sigma_r"]), float(r["sigma_r_err"]))
                for r in csv.DictReader(f)}


def _appendix(version) -> dict:
    """The appendix claim: per lattice (hcp; rotated 0/20 and 10/20 deg) our threshold
    minus the cubic corner lattice's beside the paper's, at the finest full-3-D tier where
    all three are bisected (the lattices have no mirror symmetry: no quarter tier); else,
    at the finest tier with a run of every lattice, our brackets as they stand."""
    from ..replication.studies.lattices import appendix_shifts
    from ..replication.timestep import version_records
    claim = "lattice type and rotation do not move v_th (appendix)"
    by_tier = {t: appendix_shifts(version_records(t, version))
               for t in BEST_FIRST if rp.tier_geometry(t) == "3d"}
    paper = ", ".join(f"{r['lattice']} {r['paper_shift']:+.2f} +- {r['paper_err']:.2f}"
                      for r in next(iter(by_tier.values())))
    for t, rows in by_tier.items():
        if all(r["agree"] is not None for r in rows):
            return dict(claim=claim, paper=f"shift against cubic: {paper}",
                        ours=", ".join(f"{r['lattice']} {r['shift']:+.2f} +- {r['err']:.2f}"
                                       for r in rows), tier=_spacing(t),
                        verdict=share_verdict(sum(r["agree"] for r in rows), len(rows)))
    for t, rows in by_tier.items():
        if all(r["ours"] != "no runs" for r in rows):
            return dict(claim=claim, paper=f"shift against cubic: {paper}",
                        ours=", ".join(f"{r['lattice']} {r['ours']}" for r in rows),
                        tier=_spacing(t), verdict=UNDETERMINED)
    return dict(claim=claim, paper=f"shift against cubic: {paper}", ours="-", tier="-",
                verdict=MISSING)


def claims(version: int | None = None) -> list[dict]:
    """The verdict table: one dict per claim (claim, paper, ours, tier, verdict)."""
    version = version or rp.PHYSICS_VERSION
    pub = rp.published_brackets()
    out = []
    # 1. the reference case
    ref = (0.35, 0.10, 0.06)
    t, b = best_common_tier([ref], version)
    out.append(dict(claim="reference case 10cm-6cm-35 %: v_th", paper=_fmt(pub[ref]),
                    ours=_fmt(b[0]) if b else "-", tier=_spacing(t) if t else "-",
                    verdict=threshold_verdict(b[0] if b else None, pub[ref])))
    # 2. projectile size: the power law per filling factor
    fits = _fits(version)
    for phi, (paper_sigma, paper_err) in sorted(_paper_fits().items()):
        f = fits.get(phi)
        row = dict(claim=f"v_th falls with R_p (phi = {phi:.0%}): sigma_r",
                   paper=f"{paper_sigma:g} +- {paper_err:g}")
        if f is None:
            out.append(dict(row, ours="-", tier="-", verdict=MISSING))
            continue
        tol = 2 * np.hypot(paper_err, f["err"])
        v = REPRODUCED if abs(f["sigma"] - paper_sigma) <= tol else (
            PARTLY if f["sigma"] < 0 else NOT)
        out.append(dict(row, ours=f"{f['sigma']:.2f} +- {f['err']:.2f} ({f['n']} thresholds)",
                        tier=_spacing(f["tier"]), verdict=v))
    # 3-5. trends
    out.append(_trend("v_th rises with R_t (R_p = 6 cm, 35 %)",
                      [(0.35, 0.06, 0.06), (0.35, 0.08, 0.06), (0.35, 0.10, 0.06)],
                      lambda c: f"R_t {c[1] * 100:g}", version))
    out.append(_trend("constant mass ratio: v_th falls with size (35 %)",
                      [(0.35, 0.05, 0.03), (0.35, 0.083, 0.05), (0.35, 0.10, 0.06),
                       (0.35, 0.15, 0.09)], lambda c: f"{c[1] * 100:g}/{c[2] * 100:g}",
                      version))
    out.append(_trend("v_th rises with phi up to 35 % (10cm-6cm)",
                      [(phi, 0.10, 0.06) for phi in (0.15, 0.2, 0.25, 0.3, 0.35)],
                      lambda c: f"{c[0]:.0%}", version))
    # 6. the drop: rows at phi >= 39 % that fragment or bounce in the paper
    scen = rp.select("drop")
    for t in BEST_FIRST:
        recs = _tier_records(t, version)
        have = [s for s in scen if recs.get(s, {}).get("status") == "ok"]
        if len(have) == len(scen):
            agree = sum(not recs[s]["growth"] for s in have)
            out.append(dict(claim="growth lost at phi >= 39 % (the drop at ~37 %)",
                            paper=f"{len(scen)} runs at 39-55 %, 1-11.5 m/s: no growth",
                            ours=f"{agree}/{len(scen)} no growth", tier=_spacing(t),
                            verdict=share_verdict(agree, len(scen))))
            break
    else:
        out.append(dict(claim="growth lost at phi >= 39 % (the drop at ~37 %)",
                        paper=f"{len(scen)} runs: no growth", ours="-", tier="-",
                        verdict=MISSING))
    # 7. compaction of the largest body after growth
    table = {r["scenario"] for r in rp.published_runs()}
    for t in BEST_FIRST:
        recs = {s: r for s, r in _tier_records(t, version).items()
                if s in table and r.get("status") == "ok" and r["growth"]
                and r.get("phi_largest") is not None}
        if len(recs) >= 10:
            comp = sum(r["phi_largest"] > s.phi for s, r in recs.items())
            out.append(dict(claim="the largest body is compacted (mean phi above the start)",
                            paper="on average compressed (Sect. 6)",
                            ours=f"{comp}/{len(recs)} growth runs", tier=_spacing(t),
                            verdict=share_verdict(comp, len(recs))))
            break
    # 8. lattice independence (appendix): the bisected shifts of each lattice
    out.append(_appendix(version))
    for r in out:
        r["provisional"] = is_provisional(r)
    for r in out:  # as printed: symbols, not ASCII stand-ins
        for k in ("claim", "paper", "ours"):
            r[k] = (r[k].replace("+-", "±").replace(">=", "≥").replace("phi", "φ")
                    .replace("sigma_r", "σ_r"))
    return out


def _tier_of(row) -> str | None:
    """The tier name of a verdict row ('x2' of 'x2 (5.2 mm)'), None without data."""
    return row["tier"].split(" ")[0] if row["tier"] != "-" else None


#: the coarsest lattice spacing (in paper spacings) whose verdict is not provisional: a
#: claim judged only at 7.8 or 10.4 mm rests where our thresholds are not converged
PROVISIONAL_ABOVE = 2.0


def is_provisional(row) -> bool:
    """Whether a verdict rests only on 7.8 or 10.4 mm (tiers coarser than 5.2 mm)."""
    t = _tier_of(row)
    return t is not None and rp.TIERS[t] > PROVISIONAL_ABOVE


def headline(rows: list[dict], version: int | None = None) -> list[str]:
    """Three lines a reader sees first (front page and verdict page), from the verdict
    rows: how many claims replicate; at which spacing they were judged; what fails, and
    the reference threshold beside the paper's."""
    version = version or rp.PHYSICS_VERSION
    n = len(rows)
    count = {k: sum(r["verdict"] == k for r in rows)
             for k in (REPRODUCED, PARTLY, NOT, UNDETERMINED, MISSING)}
    rest = [f"{count[k]} {k}" for k in (UNDETERMINED, MISSING) if count[k]]
    line1 = (f"Of the paper's {n} claims, {count[REPRODUCED]} are reproduced, "
             f"{count[PARTLY]} partly and {count[NOT]} not by porosph (physics v{version})"
             + (f"; {', '.join(rest)}" if rest else "") + ".")
    by_tier = {}
    for r in rows:
        t = _tier_of(r)
        if t is not None:
            by_tier[t] = by_tier.get(t, 0) + 1
    spacing = "; ".join(f"{k} at {rp.TIERS[t] * rp.PAPER_SPACING_MM:.1f} mm"
                        for t, k in sorted(by_tier.items(), key=lambda x: rp.TIERS[x[0]]))
    prov = sum(bool(r.get("provisional")) for r in rows)
    finer = sum(k for t, k in by_tier.items() if 1 < rp.TIERS[t] <= PROVISIONAL_ABOVE)
    verb, be = ("rests", "is") if prov == 1 else ("rest", "are")
    line2 = (f"Judged at the finest spacing each claim has: {spacing} (the paper's is 2.6 mm)"
             + (f"; {prov} of {n} verdicts {verb} only on 7.8 or 10.4 mm and {be} provisional"
                if prov else "")
             + (f"; {finer} more may still move, since our thresholds change between 5.2 "
                "and 2.6 mm" if finer else "") + ".")
    failed = [r["claim"] for r in rows if r["verdict"] == NOT]
    ref = rows[0]
    line3 = ((f"Not reproduced: {'; '.join(failed)}. " if failed else "")
             + f"The reference case 10cm-6cm-35 %: ours {ref['ours']} m/s at {ref['tier']}, "
             f"the paper's {ref['paper']} m/s at 2.6 mm.")
    return [line1, line2, line3]


HEADLINE_START, HEADLINE_END = "<!-- headline: porosph.report.verdict.headline -->", "<!-- /headline -->"


def headline_block(lines) -> str:
    """The front page's headline block (between the two markers)."""
    return "\n\n".join([HEADLINE_START, *[f"**{ln}**" if i == 0 else ln
                                            for i, ln in enumerate(lines)], HEADLINE_END])


def stamp_payload(rows: list[dict], version: int | None = None) -> dict:
    """What the verdict page records of its table (re-checked by the tests)."""
    return dict(physics_version=version or rp.PHYSICS_VERSION, rows=rows)


def stamp(rows: list[dict], version: int | None = None) -> None:
    """Record the page's verdict table in the executed notebook (book.emit_stamp)."""
    from .book import emit_stamp
    emit_stamp("verdict", stamp_payload(rows, version))
