"""Speed candidates measured against error: each candidate (NumericalSettings overrides on
the newest frozen version) reruns the runs that bracket the frozen version's thresholds at
one tier, and is kept only if no outcome changes (and, later, a bisected threshold moves by
less than 0.25 m/s).  Per scene: outcome, m1/m_t, decision time, steps and ms/step beside the
frozen run's.

Records: ``data/study/speed/<candidate>/<tier>/p<version>/``; the noise floor (the frozen
setting on a lattice jittered far below the spacing) under ``speed/noise_floor``.
"""
from __future__ import annotations

BASE_VERSION = 5
TIER = "x3"

#: NumericalSettings overrides of each candidate: the correction matrices one evaluation
#: old (one pair pass instead of two); the neighbour-list skin halved or doubled (fewer
#: listed pairs beyond the support against fewer rebuilds; the frozen skin is 0.1 of the
#: support); the packed rows in float32 (half the bytes the pair passes gather)
CANDIDATES = {"correction_lag": {"correction_lag": True}, "skin_0.05": {"skin": 0.05},
              "skin_0.2": {"skin": 0.2}, "pack_float32": {"pack_float32": True}}


def check_candidate(name: str) -> str:
    from .. import checks
    return checks.one_of("candidate", name, CANDIDATES)


def candidate_root(name: str):
    from .records import study_root
    return study_root(f"speed/{check_candidate(name)}")


def scene_set(tier: str = TIER) -> list:
    """The frozen version's runs either side of each bracketed threshold at ``tier`` (the
    corner lattice): [(scenario, frozen record)], slowest configuration first."""
    from . import pareto
    from .published import Scenario
    from .records import near_threshold
    from .timestep import version_records
    recs = version_records(tier, BASE_VERSION)
    out = []
    for c in pareto.CONFIGS:
        near = near_threshold(recs, c)
        if near["growth"] is None or near["fragmentation"] is None:
            continue
        for side in ("growth", "fragmentation"):
            r = near[side]
            out.append((Scenario(**r["scenario"]), r))
    return out


def run_candidate(name: str, tier: str = TIER, threads: int = 1,
                  checkpoint: bool = True) -> list[dict]:
    """Every scene of :func:`scene_set` under a candidate (recorded runs reused; each run
    checkpoints, so a killed job resumes mid-run)."""
    from .records import load_records
    from .runs import run_scenario
    check_candidate(name)
    root = candidate_root(name)
    have = load_records(tier, root, BASE_VERSION)
    return [have.get(sc) or run_scenario(sc, tier, root, threads, settings=CANDIDATES[name],
                                         checkpoint=checkpoint, physics_version=BASE_VERSION)
            for sc, _ in scene_set(tier)]


def _decision_time(rec):
    return rec.get("t_decided") or rec.get("t_stop")


def _rows(mine: dict, tier: str, key) -> list[dict]:
    """One row per scene of :func:`scene_set` whose record ``mine[key(scene)]`` finished:
    the frozen and the other run's outcome, m1/m_t, decision time [s], steps, ms/step."""
    rows = []
    for sc, ref in scene_set(tier):
        r = mine.get(key(sc))
        if r is None or r.get("status") != "ok":
            continue
        rows.append(dict(
            scene=sc.name, outcome_frozen="growth" if ref["growth"] else "fragmentation",
            outcome=("growth" if r["growth"] else "fragmentation"),
            same_outcome=bool(r["growth"]) == bool(ref["growth"]),
            m1_frozen=ref["m1"] / ref["m_t"], m1=r["m1"] / r["m_t"],
            t_frozen=_decision_time(ref), t=_decision_time(r), steps_frozen=ref["steps"],
            steps=r["steps"], ms_frozen=1e3 * ref["wall_s"] / ref["steps"],
            ms=1e3 * r["wall_s"] / r["steps"]))
    return rows


def table(name: str, tier: str = TIER) -> list[dict]:
    """One row per scene with a candidate record: the frozen and the candidate's outcome,
    m1/m_t, decision time [s], steps and ms/step."""
    from .records import load_records
    return _rows(load_records(tier, candidate_root(name), BASE_VERSION), tier, lambda sc: sc)


#: the noise floor's perturbation: every lattice site moved by up to this fraction of the
#: spacing (uniform, fixed seed) -- physically nothing, so an outcome it flips is one that
#: no change of the numerics can be judged by
NOISE_JITTER = 1e-6


def _jittered(sc):
    from dataclasses import replace
    return replace(sc, jitter=NOISE_JITTER)


def noise_root():
    from .records import study_root
    return study_root("speed/noise_floor")


def run_noise_floor(tier: str = TIER, threads: int = 1, checkpoint: bool = True) -> list:
    """Every scene of :func:`scene_set` again under the frozen setting, its lattice jittered
    by NOISE_JITTER of the spacing (recorded runs reused; each run checkpoints)."""
    from .records import load_records
    from .runs import run_scenario
    root = noise_root()
    have = load_records(tier, root, BASE_VERSION)
    return [have.get(_jittered(sc)) or run_scenario(
                _jittered(sc), tier, root, threads, checkpoint=checkpoint,
                physics_version=BASE_VERSION) for sc, _ in scene_set(tier)]


def noise_table(tier: str = TIER) -> list[dict]:
    """:func:`table`'s rows for the jittered reruns of the frozen setting: how many of the
    scene set's outcomes a perturbation far below the physics flips."""
    from .records import load_records
    return _rows(load_records(tier, noise_root(), BASE_VERSION), tier, _jittered)


#: a candidate must save at least 5 % per step to be worth its error runs: the same
#: candidate's ratio varies by 5-7 % from one benchmark run to the next on these machines
#: (skin_0.2: 1.09, 0.95, 1.00), so a smaller gain cannot be told from timing noise
MAX_COST_RATIO = 0.95


def cost_ratio(name: str, bench: list[dict] | None = None) -> tuple[float, int] | None:
    """The candidate's ms/step over the frozen setting's, averaged over the benchmark runs
    that timed it (benchmarks/speed_candidates.py; each ratio is from one run, since only
    ratios measured together compare), and how many runs; None if never timed."""
    from .studies.data import benchmark_rows
    rows = benchmark_rows("speed_candidates", drop=()) if bench is None else bench
    timed = [float(r["ratio"]) for r in rows or [] if r["candidate"] == check_candidate(name)]
    return (sum(timed) / len(timed), len(timed)) if timed else None


def decision(name: str, tier: str = TIER, bench: list[dict] | None = None) -> dict:
    """Kept or rejected, and why: a candidate whose mean cost ratio is above
    MAX_COST_RATIO is rejected without its error runs; one that changes any scene's outcome
    is rejected; one that keeps every outcome of :func:`scene_set` still needs its bisected
    thresholds (< 0.25 m/s)."""
    cost = cost_ratio(name, bench)
    ratio = None if cost is None else cost[0]
    rows = table(name, tier)
    n_set = len(scene_set(tier))
    changed = sum(not r["same_outcome"] for r in rows)
    if cost is None:
        state = "pending: no cost measured"
    elif ratio > MAX_COST_RATIO:
        state = (f"rejected: not measurably faster ({ratio:.2f}x the frozen ms/step, mean "
                 f"of {cost[1]} benchmark run{'s' if cost[1] > 1 else ''})")
    elif changed:
        state = f"rejected: {changed} of {len(rows)} outcomes change"
    elif len(rows) < n_set:
        state = f"pending: {len(rows)} of {n_set} scenes run"
    else:
        state = "keeps every outcome: bisected thresholds pending"
    return dict(candidate=name, ms_ratio=None if ratio is None else round(ratio, 3),
                timing_runs=0 if cost is None else cost[1], scenes_run=len(rows),
                scenes=n_set, outcomes_changed=changed, decision=state)
