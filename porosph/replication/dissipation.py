"""The dissipation study: which unstated numerical choice makes φ <= 25 % too sticky.

One numerical choice changed at a time on top of the newest frozen version (v5), at 7.8 mm
(x3), where a bisection costs about half an hour: v_th of the 10cm-6cm families at 15, 25
and 35 % to +-0.5 m/s, the outcome of three drop scenes, the energy split of the runs that
bracket each threshold and the cost per step.  The variants (NumericalSettings fields):

- ``av_support``: the viscosity on the kernel support, mu = 2h v.r/(r^2 + 0.04 h^2), the
  group code's length convention (``av_length=2``);
- ``h1.0``, ``h1.5``: the smoothing length 1.0 and 1.5 lattice spacings instead of 1.2;
- ``balsara``: the viscosity suppressed in shear by Balsara's (1995) switch;
- ``heun``: Heun's second-order Runge-Kutta instead of the leapfrog (two evaluations per
  step, as the group code's RK2 without its error control).
- ``variable_h``: each particle's smoothing length follows its volume (a constant
  neighbour number where the material compacts), as the group code's variable h;
- ``group_code``: the three group-code defaults above at once (``av_support``,
  ``variable_h``, ``heun``): the setting provenance points to, not a one-at-a-time change.

A variant that moves a family by more than 1 m/s is bisected again at 5.2 mm in quarter
symmetry (q2), beside the frozen setting there (:func:`finer_jobs`).

Records: ``data/study/dissipation/<variant>/<tier>/p5/``; the frozen setting's own thresholds
are the tier records of v5 (and, for the reference case, the time-step study's, which ran
the same numerics before v5 was frozen).
"""
from __future__ import annotations

from .published import Bracket, Scenario, bracket_of
from .records import (lattice_bracket, lattice_records, load_records, near_threshold,
                      study_root)
from .tiers import tier_anchor

BASE_VERSION = 5
TIER = "x3"

#: (phi, R_t [m], R_p [m]) of each family
FAMILIES = {"10cm-6cm-15%": (0.15, 0.10, 0.06), "10cm-6cm-25%": (0.25, 0.10, 0.06),
            "10cm-6cm-35%": (0.35, 0.10, 0.06)}

#: the drop scenes (the paper: no growth)
DROP_SCENES = (Scenario(0.40, 0.10, 0.06, 2.0), Scenario(0.45, 0.10, 0.06, 2.5),
               Scenario(0.50, 0.10, 0.06, 2.5))

#: NumericalSettings overrides of each variant
VARIANTS = {"av_support": {"av_length": 2.0}, "h1.0": {"h_factor": 1.0},
            "h1.5": {"h_factor": 1.5}, "balsara": {"balsara": True},
            "heun": {"integrator": "heun"}, "variable_h": {"variable_h": True},
            "group_code": {"av_length": 2.0, "variable_h": True, "integrator": "heun"}}

#: the variants that combine one-at-a-time ones: {name: its parts}
COMBINED = {"group_code": ("av_support", "variable_h", "heun")}


def check_variant(variant: str) -> str:
    from .. import checks
    return checks.one_of("variant", variant, VARIANTS)


def check_family(family: str) -> str:
    from .. import checks
    return checks.one_of("family", family, FAMILIES)


def variant_root(variant: str):
    return study_root(f"dissipation/{check_variant(variant)}")


def _root_of(variant: str | None):
    """Where a variant's runs go (None: the frozen setting's, the tier records)."""
    return None if variant is None else variant_root(variant)


def _settings_of(variant: str | None):
    return None if variant is None else VARIANTS[check_variant(variant)]


def frozen_records(tier: str = TIER) -> dict:
    """The frozen setting's records at a tier (v5's, with the time-step study's runs of
    the same numerics)."""
    from .timestep import version_records
    return version_records(tier, BASE_VERSION)


def records(variant: str | None, tier: str = TIER) -> dict:
    """A variant's records at a tier (None: the frozen setting's)."""
    if variant is None:
        return frozen_records(tier)
    return load_records(tier, variant_root(variant), BASE_VERSION)


def family_bracket(family: str, variant: str | None, tier: str = TIER) -> Bracket:
    """A family's bracket under a variant at a tier (its own lattice: corner, or centred
    on a quarter tier)."""
    runs = lattice_records(records(variant, tier), FAMILIES[check_family(family)],
                           anchor=tier_anchor(tier))
    return bracket_of([(s.v, bool(r["growth"])) for s, r in runs.items()])


def bisect_variant(family: str, variant: str, tol: float = 0.5, threads: int = 1,
                   max_runs: int = 8, checkpoint: bool = True) -> dict:
    """v_th of a family under a variant to +-tol, seeded at the frozen setting's threshold
    +-tol (widened by 2 tol, 4 tol, ...); recorded runs are reused and each run
    checkpoints, so a killed bisection resumes mid-run."""
    from .runs import bisect_threshold
    check_variant(variant)
    b = family_bracket(family, None)
    if b.v_th is None:
        raise ValueError(f"{family} has no two-sided threshold of the frozen setting at "
                         f"{TIER} to seed the bisection from: bisect it first")
    seed = Bracket(round(b.v_th - tol, 2), round(b.v_th + tol, 2))
    return bisect_threshold(FAMILIES[family], TIER, tol=tol, root=variant_root(variant),
                            bracket=seed, max_runs=max_runs, threads=threads,
                            checkpoint=checkpoint, settings=VARIANTS[variant],
                            physics_version=BASE_VERSION, step=2 * tol)


def run_drop_scenes(variant: str | None, threads: int = 1,
                    checkpoint: bool = True) -> list[dict]:
    """The drop scenes under a variant (None: the frozen setting, into the tier records);
    recorded runs are reused."""
    from .runs import run_scenario
    root, settings = _root_of(variant), _settings_of(variant)
    have = records(variant)
    return [have.get(sc) or run_scenario(sc, TIER, root, threads, settings=settings,
                                         checkpoint=checkpoint, physics_version=BASE_VERSION)
            for sc in DROP_SCENES]


def energy_split(recs) -> dict | None:
    """Mean fractions of E_init (centre-of-mass frame) over records: viscous, plastic,
    elastic and kinetic at the decision."""
    recs = [r for r in recs if r is not None and r.get("status") == "ok"]
    if not recs:
        return None
    keys = {"viscous": "artificial_viscosity", "plastic": "plastic", "elastic": "elastic",
            "kinetic": "kinetic_cm_frame"}
    return {k: sum(r["energy"][e] / r["E_init"] for r in recs) / len(recs)
            for k, e in keys.items()}


def table(variants=tuple(VARIANTS), tier: str = TIER) -> list[dict]:
    """One row per (family, setting) with records at ``tier``: the bracket, its shift
    against the frozen setting's there, the energy split of the two bracketing runs, the
    runs, and the cost per step (median wall time per step of its runs, ms).  At a tier
    other than the study's, only the families some variant has runs of."""
    import numpy as np
    rows = []
    anchor = tier_anchor(tier)
    by_variant = {v: records(v, tier) for v in (None, *variants)}  # each read once
    for fam, config in FAMILIES.items():
        mine, f0 = [], Bracket(None, None)  # the frozen bracket, first of the loop
        for variant, recs in by_variant.items():
            runs = list(lattice_records(recs, config, anchor=anchor).values())
            if not runs:
                continue
            b = bracket_of([(r["scenario"]["v"], bool(r["growth"])) for r in runs])
            if variant is None:
                f0 = b
            mine.append(dict(
                family=fam, tier=tier, variant=variant or "frozen (v5)", ours=b.describe(),
                v_th=b.v_th, err=b.err, v_grow=b.v_grow, v_frag=b.v_frag,
                dv_th=(b.v_th - f0.v_th) if (b.v_th and f0.v_th) else None, runs=len(runs),
                energy=energy_split(near_threshold(recs, config, anchor).values()),
                ms_per_step=float(np.median([1e3 * r["wall_s"] / r["steps"] for r in runs]))))
        if tier == TIER or any(not r["variant"].startswith("frozen") for r in mine):
            rows += mine
    return rows


def drop_table(variants=tuple(VARIANTS)) -> list[dict]:
    """The drop scenes per setting: outcome, m1/m_t, the largest filling factor, the
    energy split at the decision and the cost per step (ms)."""
    rows = []
    for variant in (None, *variants):
        recs = records(variant)
        for sc in DROP_SCENES:
            r = recs.get(sc)
            if r is None or r.get("status") != "ok":
                continue
            h = r.get("history", {})
            rows.append(dict(scenario=sc.name, variant=variant or "frozen (v5)",
                             growth=bool(r["growth"]), m1_over_mt=r["m1"] / r["m_t"],
                             phi_max=max(h["phi_max"]) if h.get("phi_max") else None,
                             energy=energy_split([r]),
                             ms_per_step=1e3 * r["wall_s"] / r["steps"]))
    return rows


def systematic_range(variants=tuple(VARIANTS), tier: str = TIER) -> list[dict]:
    """Per family at ``tier``: the span of v_th over the frozen setting and every variant
    bisected on both sides (the replication's systematic uncertainty from choices the paper
    does not state), the settings at its ends, and the paper's bracket beside it.  At a
    tier other than the study's, only families with two settings bisected there."""
    from .published import published_brackets
    pub = published_brackets()
    out = []
    tab = table(variants, tier)
    for fam, config in FAMILIES.items():
        rows = [r for r in tab if r["family"] == fam and r["v_th"] is not None]
        if len(rows) < (1 if tier == TIER else 2):
            continue
        lo = min(rows, key=lambda r: r["v_th"])
        hi = max(rows, key=lambda r: r["v_th"])
        paper = pub[config]
        out.append(dict(family=fam, tier=tier, physics_version=BASE_VERSION,
                        low=lo["v_th"], low_setting=lo["variant"], high=hi["v_th"],
                        high_setting=hi["variant"], settings=len(rows),
                        paper=paper.describe(), paper_v_th=paper.v_th,
                        paper_inside=bool(lo["v_th"] - lo["err"] <= paper.v_frag
                                          and paper.v_grow <= hi["v_th"] + hi["err"])))
    return out


def reference_fall() -> dict | None:
    """How far the frozen setting's reference threshold (10cm-6cm-35 %) still falls from
    the study's spacing to the finest one bisected: the caveat on a 7.8 mm span."""
    from .timestep import reference_ladder
    rows = [r for r in reference_ladder()
            if r["physics_version"] == BASE_VERSION and r["v_th"] is not None]
    at = [r for r in rows if r["tier"] == TIER]
    if not at:
        return None
    fine = min(rows, key=lambda r: r["spacing_mm"])
    return dict(physics_version=BASE_VERSION, coarse=round(at[0]["v_th"], 2),
                coarse_mm=round(at[0]["spacing_mm"], 1), fine=round(fine["v_th"], 2),
                fine_mm=round(fine["spacing_mm"], 1), fine_geometry=fine["geometry"],
                fall=round(at[0]["v_th"] - fine["v_th"], 2))


#: the spacings of the smoothing-length series, coarsest first
SERIES_TIERS = ("x4", "x3", "q2", "q1")


def smoothing_length_series() -> list[dict]:
    """Per family, every two-sided threshold of the frozen setting and of the variants that
    change only h/spacing, at every spacing bisected, with its smoothing length
    h = h_factor x spacing: whether v_th follows the kernel's physical size or the
    lattice spacing (the same h reached with another spacing and factor)."""
    from ..physics import frozen_settings
    from .tiers import tier_geometry, tier_spacing
    only_h = [v for v, over in VARIANTS.items() if set(over) == {"h_factor"}]
    rows = []
    for fam in FAMILIES:
        for variant in (None, *only_h):
            hf = frozen_settings(BASE_VERSION, **VARIANTS.get(variant, {})).h_factor
            for tier in SERIES_TIERS:
                b = family_bracket(fam, variant, tier)
                if b.v_th is None:
                    continue
                dx = 1e3 * tier_spacing(tier)
                rows.append(dict(family=fam, variant=variant or f"frozen (v{BASE_VERSION})",
                                 tier=tier, geometry=tier_geometry(tier),
                                 spacing_mm=round(dx, 3),
                                 h_factor=hf, h_mm=round(hf * dx, 3), v_th=b.v_th,
                                 err=b.err))
    return rows


def same_h_pairs(rows) -> list[dict]:
    """Pairs of :func:`smoothing_length_series` rows of one family at the same smoothing
    length from two spacings: the finer spacing's v_th minus the coarser's, with the two
    half-widths summed (a difference within it: v_th follows h, not the spacing)."""
    out = []
    for i, a in enumerate(rows):
        for b in rows[i + 1:]:
            if (a["family"] == b["family"] and abs(a["h_mm"] - b["h_mm"]) < 1e-6
                    and a["spacing_mm"] != b["spacing_mm"]):
                fine, coarse = sorted((a, b), key=lambda r: r["spacing_mm"])
                out.append(dict(family=a["family"], h_mm=a["h_mm"],
                                fine=fine["tier"], coarse=coarse["tier"],
                                dv_th=round(fine["v_th"] - coarse["v_th"], 2),
                                err=round(fine["err"] + coarse["err"], 2)))
    return out


#: the re-measure tier of a variant that moves a family by more than 1 m/s: 5.2 mm in
#: quarter symmetry (every variant has a quarter form)
FINER_TIER = "q2"


def finer_seed(family: str, variant: str | None, tol: float = 0.5) -> Bracket:
    """Where a 5.2 mm bisection starts: its own runs' bracket where two-sided; else, for the
    frozen setting, its 7.8 mm threshold times v3's 5.2/7.8 mm ratio of the family (v3 has
    both tiers bisected), for a variant the frozen 5.2 mm threshold times the variant's
    7.8 mm ratio to the frozen one; +- tol."""
    from .timestep import version_records
    have = family_bracket(family, variant, FINER_TIER)
    if have.kind == "bracket":
        return have
    if variant is None:
        config = FAMILIES[family]
        v3 = [lattice_bracket(version_records(t, 3), config).v_th for t in ("x2", "x3")]
        v = family_bracket(family, None).v_th
        if v is None:
            raise ValueError(f"{family} has no two-sided threshold of the frozen setting at "
                             f"{TIER}: bisect it first")
        if None not in v3:
            v *= v3[0] / v3[1]
    else:
        f0, fv = family_bracket(family, None, FINER_TIER), family_bracket(family, variant)
        g0 = family_bracket(family, None)
        if None in (f0.v_th, fv.v_th, g0.v_th):
            raise ValueError(f"{family} under {variant!r} needs two-sided thresholds of the "
                             f"frozen setting at {FINER_TIER} and {TIER} and of the variant "
                             f"at {TIER} to seed its {FINER_TIER} bisection")
        v = f0.v_th * fv.v_th / g0.v_th
    return Bracket(round(v - tol, 2), round(v + tol, 2))


def bisect_finer(family: str, variant: str | None, tol: float = 0.5, threads: int = 1,
                 max_runs: int = 8, checkpoint: bool = True) -> dict:
    """v_th of a family at 5.2 mm (quarter) under a variant (None: the frozen setting, into
    the tier records) to +-tol, seeded by :func:`finer_seed`; resumable as
    :func:`bisect_variant`."""
    from .runs import bisect_threshold, bisected
    check_family(family)
    if variant is not None:
        check_variant(variant)
    # the frozen setting's runs may sit in another study's root
    done = bisected(FAMILIES[family], family_bracket(family, variant, FINER_TIER), tol)
    if done is not None:
        return done
    seed = finer_seed(family, variant, tol)
    return bisect_threshold(FAMILIES[family], FINER_TIER, tol=tol,
                            root=_root_of(variant), bracket=seed, max_runs=max_runs,
                            threads=threads, checkpoint=checkpoint,
                            settings=_settings_of(variant),
                            physics_version=BASE_VERSION, step=2 * tol)


def pending_checkpoints() -> list[tuple[str | None, str, Scenario]]:
    """(variant, tier, scenario) of the study's runs with a checkpoint beside their absent
    record, at the study's and the re-measure tier (variant None: the frozen setting's, in
    the tier records)."""
    from .records import pending_scenarios
    configs = [*FAMILIES.values(), *dict.fromkeys(sc.config for sc in DROP_SCENES)]
    return [(v, tier, sc) for v in (None, *VARIANTS) for tier in (TIER, FINER_TIER)
            for sc in pending_scenarios(tier, configs, _root_of(v), BASE_VERSION)]


def _unfinished_of(variant: str | None):
    """Where a variant's unfinished records go (None: the default unfinished root)."""
    from .records import unfinished_root
    return None if variant is None else unfinished_root() / "dissipation" / variant


def keep_unfinished_runs() -> list[dict]:
    """``runs.keep_unfinished`` for every pending checkpoint of the study (a variant's
    under data/study/unfinished/dissipation/<variant>): what those runs showed, as records
    a session can commit before its machine goes."""
    from .runs import keep_unfinished
    return [keep_unfinished(sc, tier, root=_root_of(v), out_root=_unfinished_of(v),
                            physics_version=BASE_VERSION)
            for v, tier, sc in pending_checkpoints()]


def remove_superseded() -> list:
    """The study's unfinished records whose run has since been decided, deleted
    (``records.remove_superseded_unfinished`` per variant and tier); their paths."""
    from .records import remove_superseded_unfinished
    return [path for v in (None, *VARIANTS) for tier in (TIER, FINER_TIER)
            for path in remove_superseded_unfinished(tier, BASE_VERSION, _unfinished_of(v),
                                                     _root_of(v))]


#: (family or drop scenes, variant) in the order they run: the stickiest family first
STUDY = tuple((f, v) for v in VARIANTS for f in ("10cm-6cm-25%", "10cm-6cm-15%",
                                                  "10cm-6cm-35%", "drop"))


def finer_jobs(min_shift: float = 1.0) -> list:
    """The 5.2 mm re-measures the 7.8 mm records call for: ((FINER_TIER, family), variant)
    for every variant that moves a family by more than ``min_shift`` m/s, after the frozen
    setting's own ((FINER_TIER, family), None)."""
    out = []
    for r in table():
        if r["dv_th"] is not None and abs(r["dv_th"]) > min_shift:
            q = (FINER_TIER, r["family"])
            out += [j for j in ((q, None), (q, r["variant"])) if j not in out]
    return out


def _job(job):
    what, variant = job
    if what == "drop":
        return job, run_drop_scenes(variant)
    if isinstance(what, tuple):
        return job, bisect_finer(what[1], variant)
    return job, bisect_variant(what, variant)


def run_study(jobs=None, workers: int = 2, progress: bool = True) -> list:
    """Every job of ``jobs`` (default: :data:`STUDY`, then :func:`finer_jobs`) on a process
    pool of ``workers`` (one numba thread each): (family, variant) bisects at 7.8 mm,
    ("drop", variant) runs the drop scenes, ((FINER_TIER, family), variant) bisects at
    5.2 mm.  Finished runs are reused, so a killed study resumes.  All jobs are checked
    before the first run."""
    from .jobs import run_pool
    jobs = list(STUDY) + finer_jobs() if jobs is None else list(jobs)
    for what, variant in jobs:
        if isinstance(what, tuple):
            check_family(what[1])
            if variant is not None:
                check_variant(variant)
            continue
        if what != "drop" or variant is not None:
            check_variant(variant)
        if what != "drop":
            check_family(what)
    return run_pool(_job, jobs, workers, "dissipation study", "job", progress)
