"""The claims at the paper's 2.6 mm: the bisections that decide them in quarter symmetry
(tier q1, the axis-centred lattice), under the version the time-step study froze, run
resumably and in the order of the claims they decide.

A q1 run costs one to three hours on one core, so the campaign spans sessions: every run
checkpoints (a killed campaign resumes inside the run it was in, on the same machine), and
:func:`keep_unfinished_runs` turns the checkpoints of runs still undecided into committable
``unfinished`` records before a machine is given back.  Each bisection starts from the
configuration's threshold one rung coarser (q2, 5.2 mm) scaled by the reference case's
q1/q2 ratio where both are known, else from the paper's bracket.
"""
from __future__ import annotations

from .published import Bracket, Scenario, published_brackets
from .records import lattice_bracket, load_records, record_path

VERSION = 5
TIER = "q1"
COARSER = "q2"

#: (claim, (phi, R_t [m], R_p [m])) in the order they run: the reference case, the large
#: projectile, the target-size series and the constant-ratio series, all at phi = 35 %
JOBS = (("reference case", (0.35, 0.10, 0.06)), ("projectile size", (0.35, 0.10, 0.10)),
        ("target size", (0.35, 0.06, 0.06)), ("target size", (0.35, 0.08, 0.06)),
        ("constant ratio", (0.35, 0.05, 0.03)), ("constant ratio", (0.35, 0.083, 0.05)),
        ("constant ratio", (0.35, 0.15, 0.09)))

REFERENCE = JOBS[0][1]


def _centred(recs, config) -> Bracket:
    return lattice_bracket(recs, config, anchor="centred")


def seed(config, tol: float = 0.5) -> Bracket:
    """Where a configuration's bisection starts: its own q1 runs where it has some (their
    bracket, or 2 tol beyond a one-sided one), else its q2 threshold times the reference
    case's q1/q2 ratio +- tol, else the paper's bracket."""
    fine, coarse = (load_records(t, physics_version=VERSION) for t in (TIER, COARSER))
    have = _centred(fine, config)
    if have.kind == "bracket":
        return have
    if have.v_frag is not None and have.v_grow is None:
        return Bracket(round(have.v_frag - 2 * tol, 2), have.v_frag)
    if have.v_grow is not None and have.v_frag is None:
        return Bracket(have.v_grow, round(have.v_grow + 2 * tol, 2))
    ref_f, ref_c, mine = _centred(fine, REFERENCE), _centred(coarse, REFERENCE), \
        _centred(coarse, config)
    if None in (ref_f.v_th, ref_c.v_th, mine.v_th):
        return published_brackets()[tuple(config)]
    v = mine.v_th * ref_f.v_th / ref_c.v_th
    return Bracket(round(v - tol, 2), round(v + tol, 2))


def check_jobs(jobs) -> list:
    known = {c for _, c in JOBS}
    jobs = list(jobs)
    for claim, config in jobs:
        if tuple(config) not in known:
            raise ValueError(f"config={config!r} is not a job of the paper-spacing campaign; "
                             f"valid: {sorted(known)}")
    return jobs


def bisect(config, tol: float = 0.5, threads: int = 1, max_runs: int = 6) -> dict:
    """v_th of one configuration at q1 to +-tol (recorded runs reused, each checkpointed)."""
    from .runs import bisect_threshold
    check_jobs([("", config)])
    return bisect_threshold(tuple(config), TIER, tol=tol, bracket=seed(config, tol),
                            max_runs=max_runs, threads=threads, checkpoint=True,
                            physics_version=VERSION, step=2 * tol)


def run_campaign(jobs=JOBS, threads: int = 2, progress: bool = True) -> list:
    """Every job in order, in this process with ``threads`` numba threads (one q1 run
    uses two cores 1.8x better than one); all jobs are checked before the first run."""
    from tqdm import tqdm
    jobs = check_jobs(jobs)
    out = []
    for claim, config in tqdm(jobs, desc="2.6 mm campaign", unit="bisection",
                              disable=not progress):
        out.append((claim, config, bisect(config, threads=threads)))
    return out


def pending_checkpoints(jobs=JOBS) -> list[Scenario]:
    """The q1 scenarios of the campaign's configurations with a checkpoint beside their
    (absent) record: runs started and not decided."""
    from .tiers import tier_scenario
    out = []
    for _, config in check_jobs(jobs):
        root = record_path(tier_scenario(Scenario(*config, 1.0), TIER), TIER, None,
                           VERSION).parent
        for ck in sorted(root.glob("*.ckpt.npz")):
            name = ck.name[:-len(".ckpt.npz")]
            for sc in _scenarios_named(config, name):
                out.append(sc)
    return out


def _scenarios_named(config, name: str) -> list[Scenario]:
    """The q1 scenario of ``config`` whose record file is ``name`` (.json), if any."""
    from .tiers import tier_scenario
    import re
    m = re.search(r"-([0-9.]+)ms_", name)
    if not m:
        return []
    sc = tier_scenario(Scenario(*config, float(m.group(1))), TIER)
    return [sc] if record_path(sc, TIER, None, VERSION).name == name + ".json" else []


def keep_unfinished_runs(jobs=JOBS) -> list[dict]:
    """``runs.keep_unfinished`` for every pending checkpoint of the campaign: what those
    runs showed, as records a session can commit before its machine goes."""
    from .runs import keep_unfinished
    return [keep_unfinished(sc, TIER, physics_version=VERSION)
            for sc in pending_checkpoints(jobs)]
