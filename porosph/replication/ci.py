"""The CI check: baselines (measured, per physics version), the early-stop replay that prices
them, and the re-simulation against them."""
from __future__ import annotations

from collections import defaultdict
from dataclasses import asdict
from pathlib import Path
import time

import numpy as np

from .. import io
from ..physics import check_version
from .tiers import tier_name, tier_version
from .published import Scenario, bracketing_scenarios
from .records import load_records, record_dir
from .runs import sweep
from .comparison import outcome_agreement


def baseline_name(tier: str, physics_version: int) -> str:
    """File name of a tier's CI baseline of one physics version: x4-p<version>.json."""
    return f"{tier_name(tier)}-p{check_version(physics_version)}.json"


def make_baseline(tier: str, scenarios, root: Path | None = None,
                  physics_version: int | None = None) -> dict:
    """Baseline from the committed records of ``scenarios`` at ``tier`` (what we measured)."""
    physics_version = tier_version(tier, physics_version)  # reading: any version's records
    recs = load_records(tier, root, physics_version)
    missing = [s.name for s in scenarios if s not in recs]
    if missing:
        more = f" and {len(missing) - 3} more" if len(missing) > 3 else ""
        raise ValueError(f"no record at tier {tier} in {record_dir(tier, root, physics_version)}"
                         f" for {len(missing)} of {len(scenarios)} scenarios: "
                         f"{', '.join(missing[:3])}{more} (run porosph sweep first)")
    sel = {s: recs[s] for s in scenarios}
    ag = outcome_agreement(sel)
    return dict(tier=tier_name(tier), physics_version=physics_version,
                scenarios=[asdict(s) for s in scenarios], agree=ag["agree"],
                simulated=ag["simulated"], outcomes=ag["outcomes"],
                wall_s=float(sum(expected_wall(r) for r in sel.values())),  # with early stop
                numba_threads=1)


def replayable(rec: dict, complete: bool = False) -> bool:
    """Whether a record's history shows its whole run to a rule replayed on it: a finished
    run with the tight-link history, run without early stop, or (``complete``) any run that
    ended at t_end or at fragmentation (an early-stopped run that fragmented still
    recorded every check up to it; one stopped at a growth decision did not)."""
    if rec.get("status") != "ok" or "m1_tight" not in rec.get("history", {}):
        return False
    if not rec.get("early_stop", True):
        return True
    return complete and rec.get("stop_reason") in ("t_end", "fragmented")


def decision_of(rec: dict, rule=None, complete: bool = False):
    """(t, m1, wall) at which ``rule`` (default: the current DecisionRule) decides growth in
    a record whose history is replayable (``replayable``; ``complete`` as there), replayed
    from its history; the wall pro rata of simulated time (steps cost about the same).
    None when the rule never decides or the record cannot tell."""
    from ..run.stop_rules import DecisionRule
    h = rec.get("history", {})
    if not replayable(rec, complete):
        return None
    i = (rule or DecisionRule()).decide(h, rec["E_init"], rec["m_t"])
    if i is None:
        return None
    t = h["t"][i]
    return t, h["m1"][i], rec["wall_s"] * t / rec["t_stop"]


def expected_wall(rec: dict) -> float:
    """Wall time of a run with early stop: a full-length growth record's wall up to the
    current rule's decision, else its measured wall."""
    d = decision_of(rec) if rec.get("growth") else None
    return float(d[2]) if d else float(rec.get("wall_s") or 0.0)


def validate_early_stop(tiers=("x4", "x3", "x2"), root: Path | None = None,
                        mass_tol: float = 0.01, rule=None,
                        physics_version: int | None = None,
                        complete: bool = False) -> dict:
    """Check a growth-decision rule (default: simulation.DecisionRule()) against every
    full-length run of the given tiers, after the fact from each record's history: the
    rule must never decide in a run that later fragments, and m1 at the decision must be
    within ``mass_tol`` of m1 at the end (a row breaking either is ``wrong``).  Returns
    per-run rows and a summary (runs, decided, false decisions, worst mass change, wall
    time saved).  ``physics_version``:
    whose records (default: each tier's).  ``complete``: also the early-stopped runs that
    ended at t_end or fragmented (``replayable``), which test a rule looser than the one
    they ran with.  Records without what the rule reads (DecisionRule.reads) are left out."""
    from ..run.stop_rules import DecisionRule
    rule = rule or DecisionRule()
    rows = []
    for tier in ([tiers] if isinstance(tiers, str) else tiers):
        recs = load_records(tier, root, physics_version)
        for sc, r in sorted(recs.items(), key=lambda t: t[0].name):
            if not replayable(r, complete) or not rule.reads(r["history"]):
                continue
            d = decision_of(r, rule, complete)
            dec = d is not None
            t_dec, w_dec = (d[0], d[2]) if dec else (None, None)
            dm = abs(d[1] - r["m1"]) / r["m1"] if dec else None
            rows.append(dict(tier=tier_name(tier), name=sc.name, phi=sc.phi,
                             R_t_cm=sc.R_t * 100, R_p_cm=sc.R_p * 100, v=sc.v,
                             growth=bool(r["growth"]), stop_reason=r["stop_reason"],
                             t_stop=r["t_stop"], t_decided=t_dec,
                             changed=bool(dec and not r["growth"]), m1_rel_change=dm,
                             wrong=bool(dec and (not r["growth"] or dm > mass_tol)),
                             wall_s=r["wall_s"], wall_s_decided=w_dec))
    dec = [x for x in rows if x["t_decided"] is not None]
    grow = [x for x in rows if x["growth"]]
    wall_full = sum(x["wall_s"] for x in rows)
    wall_es = sum(x["wall_s_decided"] if x["t_decided"] is not None else x["wall_s"]
                  for x in rows)
    worst = max((x["m1_rel_change"] for x in dec), default=None)
    summary = dict(tiers=[tier_name(t) for t in ([tiers] if isinstance(tiers, str) else tiers)],
                   rule=asdict(rule), runs=len(rows), growth_runs=len(grow),
                   fragmentation_runs=len(rows) - len(grow), decided=len(dec),
                   false_decisions=sum(x["changed"] for x in rows),
                   undecided_growth=[x["name"] for x in grow if x["t_decided"] is None],
                   worst_m1_rel_change=worst, mass_tol=mass_tol,
                   m1_changes_beyond_tol=sum(x["m1_rel_change"] > mass_tol for x in dec),
                   passed=bool(rows) and not any(x["wrong"] for x in rows),
                   wall_s_full=wall_full, wall_s_early_stop=wall_es,
                   median_t_decided=float(np.median([x["t_decided"] for x in dec]))
                   if dec else None)
    return dict(summary=summary, rows=rows)


def budgeted_subset(tier: str, budget_s: float, workers: int = 2,
                    root: Path | None = None,
                    physics_version: int | None = None) -> list[Scenario]:
    """Bracketing pairs of as many configurations as fit in ``budget_s`` of wall time on
    ``workers`` single-thread workers, cheapest configurations first (measured walls of
    the committed records at ``tier`` and ``physics_version``)."""
    recs = load_records(tier, root, physics_version)
    by = defaultdict(list)
    for s in bracketing_scenarios():
        by[s.config].append(s)
    cost = {}
    for c, ss in by.items():
        if all(s in recs and recs[s].get("status") == "ok" for s in ss):
            cost[c] = sum(expected_wall(recs[s]) for s in ss)
    chosen, total = [], 0.0
    for c in sorted(cost, key=cost.get):
        if (total + cost[c]) / workers > budget_s:
            break
        total += cost[c]
        chosen.extend(by[c])
    return chosen


def read_baseline(path) -> dict:
    """A CI baseline, checked: a missing or damaged file, or one without scenarios, raises
    io.DamagedFile naming it (a check against nothing must not pass)."""
    base = io.read_json_object(path, "baseline")
    need = {"tier": str, "physics_version": int, "scenarios": list, "agree": int,
            "simulated": int, "outcomes": dict}
    for k, typ in need.items():
        if not isinstance(base.get(k), typ) or isinstance(base.get(k), bool):
            raise io.DamagedFile(f"baseline {path} is damaged: no {typ.__name__} '{k}'")
    if not base["scenarios"]:
        raise io.DamagedFile(f"baseline {path} lists no scenarios: it would check nothing")
    try:
        [Scenario(**s) for s in base["scenarios"]]
        tier_name(base["tier"])
    except (TypeError, ValueError) as e:
        raise io.DamagedFile(f"baseline {path} is damaged: {e}") from None
    return base


def checked_baselines(paths, every: bool = False) -> list:
    """The baselines ``porosph check`` runs by default: those of the pipeline's default
    version and of the newest frozen version (what the next records will be held to);
    ``every``: all of them.  Each is read (and refused if damaged) first."""
    from ..physics import FROZEN, PHYSICS_VERSION
    read = [(Path(p), read_baseline(p)) for p in paths]
    if every:
        return [p for p, _ in read]
    want = {PHYSICS_VERSION, max(FROZEN)}
    return [p for p, b in read if b["physics_version"] in want]


def ci_check(baseline: Path, root: Path, workers: int = 2, progress: bool = True) -> dict:
    """Re-simulate the baseline's scenarios from scratch under ``root`` and compare.

    Fails (``passed`` False) if the outcome agreement with the published tables falls
    below the committed baseline.  Outcome changes against the baseline are listed.  The
    runs use the physics version the baseline was measured with."""
    base = read_baseline(baseline)
    version = check_version(base["physics_version"])  # the version it was measured with
    scen = [Scenario(**s) for s in base["scenarios"]]
    t0 = time.perf_counter()
    recs = sweep(scen, base["tier"], root=root, workers=workers, threads=1,
                 progress=progress, physics_version=version)
    ag = outcome_agreement(recs)
    changed = {k: (base["outcomes"].get(k), v) for k, v in ag["outcomes"].items()
               if base["outcomes"].get(k) != v}
    failed = [s.name for s, r in recs.items() if r.get("status") != "ok"]
    return dict(passed=ag["agree"] >= base["agree"] and not failed, agree=ag["agree"],
                physics_version=version,
                simulated=ag["simulated"], baseline_agree=base["agree"],
                baseline_simulated=base["simulated"], changed=changed, failed=failed,
                wall_s=time.perf_counter() - t0)
