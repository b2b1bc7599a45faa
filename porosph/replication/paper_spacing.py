"""The claims at the paper's 2.6 mm: the bisections that decide them in quarter symmetry
(tier q1, the axis-centred lattice), under the version the time-step study froze, run
resumably and in the order of the claims they decide.

The campaign climbs two rungs: every configuration is first bisected at q2 (5.2 mm, minutes
a run), then at q1 (2.6 mm, one to three hours a run on one core).  Each rung starts from the
configuration's threshold one rung coarser scaled by the reference case's ratio between the
two rungs (for q2 the finest full-3-D tier where both are bisected), else from the paper's
bracket.  Every run checkpoints (a killed campaign resumes inside the run it was in, on the
same machine), and :func:`keep_unfinished_runs` turns the checkpoints of runs still undecided
into committable ``unfinished`` records before a machine is given back.
"""
from __future__ import annotations

from .published import Bracket, Scenario, published_brackets
from .records import lattice_bracket

VERSION = 5
TIER = "q1"
COARSER = "q2"
#: the rungs in the order the campaign climbs them
RUNGS = (COARSER, TIER)
#: full-3-D tiers a q2 bisection may be seeded from, finest first
FULL_3D = ("x3", "x4")

#: (claim, (phi, R_t [m], R_p [m])) in the order they run: the reference case, the large
#: projectile, the target-size series, the constant-ratio series and the third projectile
#: size of the sigma_r fit at 35 % (with 6 and 10 cm), all at phi = 35 %
JOBS = (("reference case", (0.35, 0.10, 0.06)), ("projectile size", (0.35, 0.10, 0.10)),
        ("target size", (0.35, 0.06, 0.06)), ("target size", (0.35, 0.08, 0.06)),
        ("constant ratio", (0.35, 0.05, 0.03)), ("constant ratio", (0.35, 0.083, 0.05)),
        ("constant ratio", (0.35, 0.15, 0.09)), ("σ_r at 35 %", (0.35, 0.10, 0.08)))

REFERENCE = JOBS[0][1]


def _bracket(tier: str, config, recs: dict | None = None) -> Bracket:
    """Our bracket of a configuration at a tier under VERSION (quarter tiers: the
    axis-centred lattice they run; full-3-D tiers: the paper's corner lattice), from
    ``recs`` (default: the version's records there)."""
    from .tiers import tier_anchor
    from .timestep import version_records
    recs = version_records(tier, VERSION) if recs is None else recs
    return lattice_bracket(recs, config, anchor=tier_anchor(tier))


def _check_rung(tier: str) -> str:
    from .. import checks
    return checks.one_of("tier", tier, RUNGS)


def seed(config, tier: str = TIER, tol: float = 0.5) -> Bracket:
    """Where a configuration's bisection at ``tier`` (q2 or q1) starts: its own runs there
    where it has some (their bracket, or 2 tol beyond a one-sided one), else its threshold one
    rung coarser times the reference case's ratio between the rungs, +- tol, else the
    paper's bracket."""
    _check_rung(tier)
    have = _bracket(tier, config)
    if have.kind == "bracket":
        return have
    if have.v_frag is not None and have.v_grow is None:
        return Bracket(round(have.v_frag - 2 * tol, 2), have.v_frag)
    if have.v_grow is not None and have.v_frag is None:
        return Bracket(have.v_grow, round(have.v_grow + 2 * tol, 2))
    ref = _bracket(tier, REFERENCE).v_th
    for coarse in ((COARSER,) if tier == TIER else FULL_3D):
        ref_c, mine = _bracket(coarse, REFERENCE).v_th, _bracket(coarse, config).v_th
        if None not in (ref, ref_c, mine):
            v = mine * ref / ref_c
            return Bracket(round(v - tol, 2), round(v + tol, 2))
    return published_brackets()[tuple(config)]


def check_jobs(jobs) -> list:
    known = {c for _, c in JOBS}
    jobs = list(jobs)
    for claim, config in jobs:
        if tuple(config) not in known:
            raise ValueError(f"config={config!r} is not a job of the paper-spacing campaign; "
                             f"valid: {sorted(known)}")
    return jobs


def bisect(config, tier: str = TIER, tol: float = 0.5, threads: int = 1,
           max_runs: int = 6) -> dict:
    """v_th of one configuration at ``tier`` (q2 or q1) to +-tol (recorded runs reused,
    each checkpointed)."""
    from .runs import bisect_threshold, bisected
    check_jobs([("", config)])
    # the reference case's q2 runs sit in the time-step study's root
    done = bisected(config, _bracket(tier, config), tol)
    if done is not None:
        return done
    return bisect_threshold(tuple(config), tier, tol=tol, bracket=seed(config, tier, tol),
                            max_runs=max_runs, threads=threads, checkpoint=True,
                            physics_version=VERSION, step=2 * tol)


def run_campaign(jobs=JOBS, threads: int = 2, progress: bool = True,
                 rungs=RUNGS) -> list:
    """Every job at every rung, the coarser rung first for all jobs, in this process with
    ``threads`` numba threads (one q1 run uses two cores 1.8x better than one); all jobs
    and rungs are checked before the first run.  Returns (claim, config, tier, result)."""
    from tqdm import tqdm
    jobs = check_jobs(jobs)
    rungs = [_check_rung(t) for t in rungs]
    out = []
    todo = [(t, claim, config) for t in rungs for claim, config in jobs]
    for tier, claim, config in tqdm(todo, desc="paper-spacing campaign", unit="bisection",
                                    disable=not progress):
        out.append((claim, config, tier, bisect(config, tier, threads=threads)))
    return out


def pending_checkpoints(jobs=JOBS, rungs=RUNGS) -> list[tuple[str, Scenario]]:
    """(tier, scenario) of the campaign's runs with a checkpoint beside their (absent)
    record: runs started and not decided, at every rung."""
    from .records import pending_scenarios
    configs = list(dict.fromkeys(config for _, config in check_jobs(jobs)))
    return [(tier, sc) for tier in [_check_rung(t) for t in rungs]
            for sc in pending_scenarios(tier, configs, None, VERSION)]


def keep_unfinished_runs(jobs=JOBS) -> list[dict]:
    """``runs.keep_unfinished`` for every pending checkpoint of the campaign: what those
    runs showed, as records a session can commit before its machine goes."""
    from .runs import keep_unfinished
    return [keep_unfinished(sc, tier, physics_version=VERSION)
            for tier, sc in pending_checkpoints(jobs)]


def remove_superseded(rungs=RUNGS) -> list:
    """The campaign's unfinished records whose run has since been decided, deleted
    (``records.remove_superseded_unfinished`` at every rung); their paths."""
    from .records import remove_superseded_unfinished
    return [path for tier in [_check_rung(t) for t in rungs]
            for path in remove_superseded_unfinished(tier, VERSION)]


#: the tiers a configuration's ladder shows, coarsest first: full 3-D on the paper's corner
#: lattice, then the campaign's quarter rungs on the axis-centred one
LADDER = (*reversed(FULL_3D), *RUNGS)


def ladder(jobs=JOBS) -> list[dict]:
    """Per campaign configuration: its claim, our bracket under VERSION at every tier of
    LADDER ('-' where none ran), the finest tier with a two-sided one and the paper's."""
    from .timestep import version_records
    pub = published_brackets()
    recs = {t: version_records(t, VERSION) for t in LADDER}  # each tier read once
    rows = []
    for claim, config in check_jobs(jobs):
        row = dict(claim=claim, config=f"{config[1] * 100:g}cm-{config[2] * 100:g}cm-"
                   f"{config[0] * 100:g}%")
        finest = None
        for t in LADDER:
            b = _bracket(t, config, recs[t])
            row[t] = b.describe() if b.kind != "none" else "-"
            finest = t if b.kind == "bracket" else finest
        rows.append(dict(row, finest=finest, paper=pub[tuple(config)].describe()))
    return rows
