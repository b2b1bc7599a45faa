"""The growth decision (early stop) against full-length records; run costs, time-step limits
and energy drift per tier."""
from __future__ import annotations

import numpy as np

from ...material import bulk_modulus
from ...run.stop_rules import DecisionRule
from ..ci import validate_early_stop
from ..records import load_records
from ..tiers import PAPER_SPACING_MM, TIERS


#: the rules replayed on v2's full-length runs, which predate E_bulk: the 10^-3 rule and the
#: 10^-5 rule on the total kinetic energy
TOTAL_RULES = (DecisionRule(kinetic_fraction=1e-3, energy="total"),
               DecisionRule(energy="total"))


def early_stop_rules(tiers, rules=TOTAL_RULES, physics_version: int | None = None):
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
LOOSER_RULES = tuple(DecisionRule(kinetic_fraction=k, hold=h, energy="total")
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


#: the tiers and versions whose records carry the bodies' bulk motion (history E_bulk)
BULK_TIERS = ("x4", "x3", "x2", "x1.5", "x1", "q4", "q3", "q2", "q1.5", "q1")
BULK_VERSIONS = (3, 4, 5)


def rule_in_use_replay(root=None) -> list[dict]:
    """The rule in use (the bodies' internal motion) beside the total-energy rule it
    replaced, replayed on the same records: every record of BULK_TIERS and BULK_VERSIONS
    whose history shows the whole run (looser_rule_replay, common=True)."""
    return looser_rule_replay(tiers=BULK_TIERS, versions=BULK_VERSIONS,
                              rules=(DecisionRule(energy="total"), DecisionRule()),
                              fine=("x2", "x1.5", "x1", "q2", "q1.5", "q1"), common=True,
                              root=root)


def early_stopped_counts(tiers, physics_version: int | None = None) -> list[dict]:
    """How many records of each tier stopped at a growth decision, per rule threshold."""
    counts: dict = {}
    for t in tiers:
        for r in load_records(t, physics_version=physics_version).values():
            if r.get("stop_reason") == "decided":
                d = r["decision_rule"]
                key = (t, d["kinetic_fraction"], d.get("energy", "total"))
                counts[key] = counts.get(key, 0) + 1
    return [dict(tier=t, kinetic_fraction=k, energy=e, records=n)
            for (t, k, e), n in sorted(counts.items())]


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
