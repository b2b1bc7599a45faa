"""The time-step convergence study: v_th against the Courant factor, under the paper's von
Mises rule f = min(1, Y^2/(3 J2)) and under its dt -> 0 limit, the radial return
f = sqrt(min(1, Y^2/(3 J2))) (material.von_mises_factor).

A step that overshoots the yield surface by a fraction d comes back below it by about d
under the paper's rule, an O(dt) weakening; the radial return lands on the surface.  So
v_th(cfl) under the paper's rule should approach the radial-return value as cfl -> 0.

Records: ``data/study/timestep/<rule>-cfl<c>/<tier>/p3/``, one per run, written by
:func:`bisect_family` through the ordinary bisection on top of physics v3; a point that is
a frozen version's setting (v3: the paper's rule at 0.3; v4: the radial return at 0.3) runs
into, and reads, that version's tier records too.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..physics import frozen_settings
from .published import Bracket, Scenario, bracket_of
from .records import load_records, study_root

#: the version whose setting the study varies (its rule and Courant factor)
BASE_VERSION = 3

#: the material rules compared (MaterialVariant fields, on top of the base version's)
RULES = {"paper": {"radial_return": False}, "radial": {"radial_return": True}}

#: the Courant factors measured
CFLS = (0.15, 0.2, 0.3, 0.4, 0.6)


@dataclass(frozen=True)
class Family:
    """A configuration at a tier, with the frozen v3 threshold the bisection starts from."""

    name: str
    config: tuple  # (phi, R_t [m], R_p [m])
    tier: str
    v3_threshold: float  # m/s, from the committed v3 tier records


FAMILIES = {f.name: f for f in (
    Family("reference 10.4 mm", (0.35, 0.10, 0.06), "x4", 19.63),
    Family("reference 7.8 mm", (0.35, 0.10, 0.06), "x3", 16.87),
    Family("reference 5.2 mm quarter", (0.35, 0.10, 0.06), "q2", 13.05),
    Family("10cm-6cm-25% 10.4 mm", (0.25, 0.10, 0.06), "x4", 16.76),
    Family("10cm-6cm-15% 10.4 mm", (0.15, 0.10, 0.06), "x4", 11.56),
)}


#: (family, rule, cfl) of the study, in the order they run: the reference case at 10.4 mm
#: under both rules, then the radial return at 0.3 and 0.2 for the other families, then
#: the paper's rule elsewhere and the radial return at 0.4
STUDY = (
    ("reference 10.4 mm", "radial", 0.4), ("reference 10.4 mm", "radial", 0.2),
    ("reference 10.4 mm", "paper", 0.2), ("reference 10.4 mm", "paper", 0.15),
    ("reference 10.4 mm", "radial", 0.3),
    ("10cm-6cm-25% 10.4 mm", "radial", 0.3), ("10cm-6cm-15% 10.4 mm", "radial", 0.3),
    ("10cm-6cm-25% 10.4 mm", "radial", 0.2), ("10cm-6cm-15% 10.4 mm", "radial", 0.2),
    ("reference 7.8 mm", "radial", 0.3), ("reference 7.8 mm", "radial", 0.2),
    ("reference 10.4 mm", "paper", 0.4),
    ("10cm-6cm-25% 10.4 mm", "paper", 0.2), ("10cm-6cm-15% 10.4 mm", "paper", 0.2),
    ("10cm-6cm-25% 10.4 mm", "radial", 0.4), ("10cm-6cm-15% 10.4 mm", "radial", 0.4),
    ("reference 7.8 mm", "radial", 0.4), ("reference 7.8 mm", "paper", 0.2),
    ("reference 5.2 mm quarter", "radial", 0.2), ("reference 5.2 mm quarter", "radial", 0.15),
)


def check_rule(rule: str) -> str:
    if rule not in RULES:
        raise ValueError(f"rule={rule!r} is unknown; valid: {sorted(RULES)}")
    return rule


def study_name(rule: str, cfl: float) -> str:
    return f"timestep/{check_rule(rule)}-cfl{cfl:g}"


def versions_at(rule: str, cfl: float) -> list[int]:
    """The physics versions whose frozen setting is the study's base version with this
    (rule, cfl) (v3 at the paper's rule and 0.3; v4 at the radial return and 0.3)."""
    from ..physics import FROZEN, frozen_material
    want = (frozen_settings(BASE_VERSION, cfl=cfl),
            frozen_material(BASE_VERSION, **RULES[check_rule(rule)]))
    return [v for v in sorted(FROZEN) if (frozen_settings(v), frozen_material(v)) == want]


def study_point(version: int):
    """The (rule, cfl) of the study at which a frozen version's setting is the base
    version's with only the rule and the Courant factor changed, or None."""
    cfl = frozen_settings(version).cfl
    for rule in RULES:
        if version in versions_at(rule, cfl):
            return rule, cfl
    return None


def version_records(tier: str, version: int, root=None) -> dict:
    """A version's records at a tier: its tier records and, where its setting is a point
    of this study, the study's records there (the same numerics, run before the version was
    frozen; a tier record wins where both have a scenario).  ``root``: that results root's
    records alone (a study or test root holds no time-step study runs)."""
    if root is not None:
        return load_records(tier, root, version)
    recs = load_records(tier, None, version)
    point = study_point(version)
    if point is None:
        return recs
    return {**load_records(tier, study_root(study_name(*point)), BASE_VERSION), **recs}


def family_root(rule: str, cfl: float):
    """Where a (rule, cfl) point's runs go, and as which version: the tier records of the
    newest version frozen at that setting, else the study's own root (base version)."""
    frozen = versions_at(rule, cfl)
    if frozen:
        return None, frozen[-1]
    return study_root(study_name(rule, cfl)), BASE_VERSION


def bisect_family(family: str, rule: str, cfl: float, tol: float = 0.25,
                  threads: int = 1, max_runs: int = 10, bracket: Bracket | None = None,
                  checkpoint: bool = True) -> dict:
    """v_th of a family at one (rule, cfl) to +-tol, seeded at ``bracket`` (default: the v3
    threshold +- tol) and widened by steps of 2 tol, 4 tol, ... (runs already recorded are
    reused; each run checkpoints, so a killed bisection resumes mid-run)."""
    fam = FAMILIES[family]
    from .runs import bisect_threshold
    root, version = family_root(rule, cfl)
    v0 = fam.v3_threshold
    seed = bracket or Bracket(round(v0 - tol, 4), round(v0 + tol, 4))
    return bisect_threshold(fam.config, fam.tier, tol=tol, root=root, bracket=seed,
                            max_runs=max_runs, threads=threads, checkpoint=checkpoint,
                            settings=None if root is None else dict(cfl=cfl),
                            material=None if root is None else RULES[rule], step=2 * tol,
                            physics_version=version)


def family_runs(family: str, rule: str, cfl: float) -> list:
    """The finished records of a family at one (rule, cfl), (v, record) sorted by v: the
    study's own and those of every version frozen at that setting (the same numerics)."""
    from .tiers import tier_scenario
    fam = FAMILIES[family]
    sources = [(study_root(study_name(rule, cfl)), BASE_VERSION)]
    sources += [(None, v) for v in versions_at(rule, cfl)]
    got = {}
    for root, version in sources:  # a quarter tier's runs are the axis-centred twins
        for sc, r in load_records(fam.tier, root, version).items():
            if (sc == tier_scenario(Scenario(*fam.config, sc.v), fam.tier)
                    and r.get("status") == "ok"):
                got[sc.v] = r
    return sorted(got.items(), key=lambda x: x[0])


def vth_table(families=None, rules=tuple(RULES), cfls=CFLS) -> list[dict]:
    """One row per (family, rule, cfl) with records: the bracket from the records, its
    v_th and half-width, the runs and their wall time, and the mean steps per run."""
    rows = []
    for fam in families or FAMILIES:
        for rule in rules:
            for cfl in cfls:
                runs = family_runs(fam, rule, cfl)
                if not runs:
                    continue
                b = bracket_of([(v, bool(r["growth"])) for v, r in runs])
                rows.append(dict(family=fam, rule=rule, cfl=cfl, v_grow=b.v_grow,
                                 v_frag=b.v_frag, v_th=b.v_th, err=b.err, bracket=b.kind,
                                 runs=len(runs),
                                 wall_min=sum(r["wall_s"] for _, r in runs) / 60,
                                 steps_mean=sum(r["steps"] for _, r in runs) / len(runs),
                                 frozen_as=versions_at(rule, cfl)))
    return rows


def _study_job(job):
    family, rule, cfl = job
    return job, bisect_family(family, rule, cfl)


def run_study(jobs=STUDY, workers: int = 2, progress: bool = True) -> list:
    """Every (family, rule, cfl) bisection of ``jobs`` on a process pool of ``workers``
    (one numba thread each); finished runs are reused, so a killed study resumes.
    Returns (job, bisection result) pairs in the order they finish."""
    from .jobs import run_pool
    for family, rule, cfl in jobs:  # all refused before the first run
        if family not in FAMILIES:
            raise ValueError(f"family={family!r} is unknown; valid: {sorted(FAMILIES)}")
        check_rule(rule)
        frozen_settings(BASE_VERSION, cfl=cfl)
    return run_pool(_study_job, jobs, workers, "time-step study", "bisection", progress)


RULE_LABELS = {"paper": "the paper's rule", "radial": "the radial return"}


def _overlap(a: dict, b: dict) -> bool:
    """Whether two rows' brackets [v_grow, v_frag] share a speed (both two-sided)."""
    if None in (a["v_grow"], a["v_frag"], b["v_grow"], b["v_frag"]):
        return False
    return max(a["v_grow"], b["v_grow"]) <= min(a["v_frag"], b["v_frag"])


def findings(rows) -> list[str]:
    """One sentence per (family, rule) with two or more bracketed thresholds: the range of
    v_th over the Courant factors measured; then every point whose runs are not monotonic
    in speed (a growth run faster than a fragmentation run)."""
    out = []
    for fam in dict.fromkeys(r["family"] for r in rows):
        for rule in RULES:
            got = sorted((r for r in rows if r["family"] == fam and r["rule"] == rule
                          and r["bracket"] == "bracket"), key=lambda r: r["cfl"])
            if len(got) < 2:
                continue
            vs = [r["v_th"] for r in got]
            cfls = ", ".join(f"{r['cfl']:g}" for r in got)
            out.append(f"{fam}, {RULE_LABELS[rule]}: v_th from {min(vs):.2f} to {max(vs):.2f} "
                       f"m/s over Courant factors {cfls} "
                       f"(spread {max(vs) - min(vs):.2f} m/s; bisection half-widths up to "
                       f"{max(r['err'] for r in got):.2f} m/s)")
    for big, small in ((0.3, 0.2), (0.2, 0.15)):  # the radial return, step against step
        pairs = []
        for fam in dict.fromkeys(r["family"] for r in rows):
            at = {r["cfl"]: r for r in rows if r["family"] == fam and r["rule"] == "radial"}
            if big in at and small in at:
                pairs.append((fam, at[big], at[small]))
        if not pairs:
            continue
        same = [f for f, a, b in pairs if _overlap(a, b)]
        out.append(f"The radial return at Courant factors {big:g} and {small:g}: brackets "
                   f"that overlap (the same threshold to the bisection width) in {len(same)} "
                   f"of {len(pairs)} configurations measured at both"
                   + (f" ({', '.join(same)})" if same else "") + ".")
        for fam, a, b in pairs:
            if fam not in same:
                at_big = Bracket(a["v_grow"], a["v_frag"]).describe()
                at_small = Bracket(b["v_grow"], b["v_frag"]).describe()
                out.append(f"{fam}, the radial return: {at_big} m/s at {big:g} against "
                           f"{at_small} m/s at {small:g}.")
    for r in rows:
        if r["bracket"] == "inverted":
            out.append(f"{r['family']}, {RULE_LABELS[r['rule']]}, Courant factor "
                       f"{r['cfl']:g}: not monotonic in speed (grows at {r['v_grow']:g}, "
                       f"fragments at {r['v_frag']:g} m/s)")
    return out


#: the reference configuration (phi, R_t, R_p) of the ladder
REFERENCE = (0.35, 0.10, 0.06)


def reference_ladder(tiers=("x4", "x3", "x2", "q2", "q1.5", "x1.5", "q1", "x1"),
                     versions=(3, 4, 5)) -> list[dict]:
    """The reference case's bracket per tier and physics version from its records
    (:func:`version_records`; 3-D tiers on the paper's corner lattice, quarter tiers on the
    axis-centred one), beside the paper's 12.25 +- 0.25 m/s at 2.6 mm; tiers without runs
    are left out."""
    from .published import published_brackets
    from .records import lattice_bracket, lattice_records
    from .tiers import PAPER_SPACING_MM, TIERS, tier_geometry, tier_scenario
    paper = published_brackets()[REFERENCE]
    rows = []
    for t in tiers:
        anchor = tier_scenario(Scenario(*REFERENCE, 1.0), t).anchor
        for v in versions:
            recs = version_records(t, v)
            n = len(lattice_records(recs, REFERENCE, anchor=anchor))
            if not n:
                continue
            b = lattice_bracket(recs, REFERENCE, anchor=anchor)
            rows.append(dict(tier=t, spacing_mm=TIERS[t] * PAPER_SPACING_MM,
                             geometry=tier_geometry(t), physics_version=v, v_grow=b.v_grow,
                             v_frag=b.v_frag, v_th=b.v_th, err=b.err, ours=b.describe(),
                             runs=n, paper=paper.describe()))
    return rows


def six_configurations(tiers=("x4", "x3"), versions=(3, 5)) -> list[dict]:
    """The run-time-against-error chapter's six configurations (replication.pareto) at each
    tier, one row per configuration and version with runs: our bracket over all runs of
    that version's numerics (:func:`version_records`), the paper's, the runs and the median
    wall time of a run."""
    import numpy as np
    from . import pareto
    from .published import published_brackets
    from .records import lattice_records
    if isinstance(tiers, str):
        tiers = (tiers,)
    pub = published_brackets()
    rows = []
    for tier in tiers:
        for v in versions:
            recs = version_records(tier, v)
            for c in pareto.CONFIGS:
                mine = lattice_records(recs, c)
                if not mine:
                    continue
                b = bracket_of([(s.v, bool(r["growth"])) for s, r in mine.items()])
                rows.append(dict(config=pareto.config_name(c), physics_version=v, tier=tier,
                                 ours=b.describe(), paper=pub[c].describe(), v_th=b.v_th,
                                 runs=len(mine), wall_run_median_s=float(np.median(
                                     [r["wall_s"] for r in mine.values()]))))
    return rows
