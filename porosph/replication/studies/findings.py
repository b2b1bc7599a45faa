"""The numbers behind the "what we found" boxes of the fidelity and performance chapters,
read from the records and benchmark files (report.findings words them; a test recomputes
them against the committed records)."""
from __future__ import annotations

import numpy as np

from ..published import published_brackets
from ..records import load_records, near_threshold, unfinished_records
from ..tiers import PAPER_SPACING_MM

REFERENCE = (0.35, 0.10, 0.06)


def _spacing(r) -> float:
    return round(float(r["spacing_mm"]), 2)


def reference_by_version(versions=(3, 5)) -> list[dict]:
    """Per physics version: the reference case's two-sided thresholds, coarsest and finest,
    the finest record of any kind (a one-sided limit where that is all there is), and
    between which spacings the threshold crosses the paper's value (None: it does not)."""
    from ..timestep import reference_ladder
    paper = published_brackets()[REFERENCE]
    out = []
    for v in versions:
        mine = sorted((r for r in reference_ladder() if r["physics_version"] == v),
                      key=lambda r: (-r["spacing_mm"], r["geometry"] != "quarter"))
        if not mine:
            continue
        two = [r for r in mine if r["v_th"] is not None]
        per_spacing = {}
        for r in two:  # one threshold per spacing: the quarter solver's where both ran
            per_spacing.setdefault(_spacing(r), r)
        seq = sorted(per_spacing.values(), key=lambda r: -r["spacing_mm"])
        crossing = None
        for a, b in zip(seq, seq[1:]):
            if (a["v_th"] - paper.v_th) * (b["v_th"] - paper.v_th) < 0:
                crossing = (_spacing(a), _spacing(b))
        finest = mine[-1]
        undecided = []
        for t in dict.fromkeys(r["tier"] for r in mine):
            for sc, rec in unfinished_records(t, v).items():
                h = rec.get("history", {})
                if sc.config == REFERENCE and h.get("m1"):
                    undecided.append(dict(tier=t, spacing_mm=_spacing(
                        next(r for r in mine if r["tier"] == t)), v=sc.v,
                        t_stop=round(rec["t_stop"], 3),
                        m1_over_mt=round(h["m1"][-1] / rec["m_t"], 3)))
        out.append(dict(
            physics_version=v,
            coarsest=dict(spacing_mm=_spacing(seq[0]), ours=seq[0]["ours"],
                          tier=seq[0]["tier"], v_th=round(seq[0]["v_th"], 2)) if seq else None,
            finest_two_sided=dict(spacing_mm=_spacing(seq[-1]), ours=seq[-1]["ours"],
                                  tier=seq[-1]["tier"], geometry=seq[-1]["geometry"],
                                  v_th=round(seq[-1]["v_th"], 2),
                                  minus_paper=round(seq[-1]["v_th"] - paper.v_th, 2))
            if seq else None,
            finest=dict(spacing_mm=_spacing(finest), ours=finest["ours"],
                        tier=finest["tier"], geometry=finest["geometry"]),
            crossing_mm=crossing, undecided=undecided))
    return out


def centred_shift_finest(physics: str = "v3") -> dict | None:
    """The axis-centred lattice's threshold minus the corner lattice's at the finest
    spacing where both are bracketed (reference case, one physics version)."""
    from .lattices import lattice_ladder, lattice_shifts
    rows = [s for s in lattice_shifts(lattice_ladder(REFERENCE)) if s["physics"] == physics]
    if not rows:
        return None
    s = min(rows, key=lambda s: s["spacing_mm"])
    return dict(spacing_mm=round(s["spacing_mm"], 2), physics=physics,
                shift=round(s["shift"], 2), err=round(s["err"], 2))


def bracketing_runs(tiers=("x4", "x3", "x2", "q2", "q1.5", "q1"), version: int = 3,
                    config=REFERENCE) -> list[tuple]:
    """(tier, side, record) of the two runs that bracket ``config``'s threshold at each
    tier: the fastest growth run and the slowest fragmenting one (the quarter tiers'
    axis-centred lattice, the others' corner lattice)."""
    from ..tiers import tier_geometry
    out = []
    for t in tiers:
        anchor = "centred" if tier_geometry(t) == "quarter" else "corner"
        near = near_threshold(load_records(t, physics_version=version), config, anchor)
        out += [(t, side, near[side]) for side in ("growth", "fragmentation")
                if near[side] is not None]
    return out


def energy_split(tiers=("x4", "x3", "x2", "q2", "q1.5", "q1"), version: int = 3,
                 config=REFERENCE) -> list[dict]:
    """Where the collision energy goes in :func:`bracketing_runs`: fractions of E_init
    (centre-of-mass frame) per run."""
    from ..tiers import TIERS
    rows = []
    for t, side, r in bracketing_runs(tiers, version, config):
        e, E = r["energy"], r["E_init"]
        rows.append(dict(tier=t, spacing_mm=round(TIERS[t] * PAPER_SPACING_MM, 2),
                         physics_version=version, v=r["scenario"]["v"], outcome=side,
                         AV=e["artificial_viscosity"] / E, plastic=e["plastic"] / E,
                         elastic=e["elastic"] / E, kinetic=e["kinetic_cm_frame"] / E))
    return rows


def av_share_range(rows) -> dict | None:
    """The artificial-viscosity share of E_init of :func:`energy_split` rows at their
    coarsest and finest spacing (mean over the bracketing runs)."""
    if not rows:
        return None
    by = {}
    for r in rows:
        by.setdefault(r["spacing_mm"], []).append(r["AV"])
    hi, lo = max(by), min(by)
    return dict(coarse_mm=hi, coarse=round(float(np.mean(by[hi])), 2),
                fine_mm=lo, fine=round(float(np.mean(by[lo])), 2))


def drop_at_finest(version: int) -> dict | None:
    """The drop scenes (studies.drop: 10cm-6cm, phi 0.37-0.50) at the finest tier of
    ``version`` with records: how many have a paper row, how many of those fall in the
    paper's class, how many of ours gain mass, and the largest filling factor reached
    (None: no phi history)."""
    from .drop import drop_scene_summary
    rows = [r for r in drop_scene_summary() if r["physics"] == f"v{version}" and r["scenes"]]
    if not rows:
        return None
    from ..tiers import TIERS
    r = min(rows, key=lambda r: TIERS[r["tier"]])
    return dict(tier=r["tier"], spacing_mm=round(TIERS[r["tier"]] * PAPER_SPACING_MM, 2),
                physics_version=version, scenes=r["scenes"], with_paper_row=r["with_paper_row"],
                paper_class_agrees=r["paper_class_agrees"], ours_gain=r["ours_gain"],
                phi_max=None if r["phi_max"] is None else round(float(r["phi_max"]), 3))


def dissipation_shifts() -> list[dict]:
    """Per family of the dissipation study: v5's threshold at its tier, the shift that
    would reach the paper's, and each variant bisected on both sides with its shift."""
    from .. import dissipation as ds
    rows = ds.table()
    pub = published_brackets()
    out = []
    for fam, config in ds.FAMILIES.items():
        frozen = next((r for r in rows if r["family"] == fam and r["variant"].startswith(
            "frozen")), None)
        if frozen is None or frozen["v_th"] is None:
            continue
        out.append(dict(family=fam, tier=ds.TIER, frozen=frozen["ours"],
                        to_paper=round(pub[config].v_th - frozen["v_th"], 2),
                        variants=[dict(variant=r["variant"], ours=r["ours"],
                                       dv_th=round(r["dv_th"], 2)) for r in rows
                                  if r["family"] == fam and r is not frozen
                                  and r["dv_th"] is not None]))
    return out


def drop_settings() -> dict | None:
    """The dissipation study's drop scenes over every setting: their filling factors, the
    settings with all scenes run, the runs, how many gain mass, and the largest filling
    factor any reached."""
    from collections import Counter
    from .. import dissipation as ds
    rows = ds.drop_table()
    count = Counter(r["variant"] for r in rows)
    full = [v for v, n in count.items() if n == len(ds.DROP_SCENES)]
    rows = [r for r in rows if r["variant"] in full]
    if not rows:
        return None
    phis = [r["phi_max"] for r in rows if r["phi_max"] is not None]
    start = [sc.phi for sc in ds.DROP_SCENES]
    return dict(tier=ds.TIER, phi=[min(start), max(start)], settings=len(full), runs=len(rows),
                grow=sum(r["growth"] for r in rows),
                phi_max=round(max(phis), 3) if phis else None)


def fidelity(versions=(3, 5)) -> dict:
    """Everything the fidelity chapter's box states."""
    paper = published_brackets()[REFERENCE]
    return dict(paper=paper.describe(), reference=reference_by_version(versions),
                centred_shift=centred_shift_finest(), av_share=av_share_range(energy_split()),
                drop=[d for v in versions if (d := drop_at_finest(v))],
                dissipation=dissipation_shifts(),
                drop_settings=drop_settings())


def baseline_steps(version: int) -> dict | None:
    """Steps and wall time summed over the tier records of a CI baseline's scenarios (the
    cost of one version on the same 22 collisions)."""
    from ..ci import read_baseline
    from ..published import Scenario
    from ..records import baselines_root
    path = baselines_root() / f"x4-p{version}.json"
    if not path.exists():
        return None
    base = read_baseline(path)
    recs = load_records(base["tier"], physics_version=version)
    got = [recs.get(Scenario(**s)) for s in base["scenarios"]]
    got = [r for r in got if r is not None and r.get("status") == "ok"]
    if len(got) < len(base["scenarios"]):
        return None
    return dict(physics_version=version, scenarios=len(got),
                steps=int(sum(r["steps"] for r in got)),
                agree=base["agree"], simulated=base["simulated"])


def performance(versions=(3, 5)) -> dict:
    """Everything the performance chapter's box states."""
    from .data import (benchmark_rows, quarter_budget, reference_wall, step_profile,
                       timestep_bins)
    from .early_stop import early_stop_rules, rule_in_use_replay, tier_costs
    costs = [dict(tier=r["tier"], spacing_mm=round(r["spacing_mm"], 2), runs=r["runs"],
                  wall_s_median=round(r["wall_s_median"])) for r in
             tier_costs(("x4", "x3", "x2"), (versions[0],))]
    rule = [r for r in early_stop_rules(("x4", "x3", "x2"), physics_version=2)
            if r["kinetic_fraction"] == 1e-5]
    internal = rule_in_use_replay()[1]
    wall = reference_wall() or []
    cube = [r for r in benchmark_rows("pysph_ratio") or [] if r["threads"] == 2]
    prof = [r for r in step_profile() or [] if r["tier"] == "x1" and "one-pass" in r["build"]]
    bins = timestep_bins() or []
    steps = {v: baseline_steps(v) for v in versions}
    qb = quarter_budget()
    return dict(
        costs=costs,
        early_stop=dict(runs=rule[0]["runs"], growth_runs=rule[0]["growth_runs"],
                        decided=rule[0]["decided"], false_decisions=rule[0]["false_decisions"],
                        speed_up=rule[0]["speed_up"]) if rule else None,
        rule_in_use=dict(runs=internal["runs"], decided=internal["decided"],
                         wrong=internal["wrong"],
                         saved_share=round(internal["saved_h"] / internal["wall_h"], 3))
        if internal["runs"] else None,
        reference_wall=[dict(tier=r["tier"], solver=r["solver"], wall_min=round(r["wall_min"], 1),
                             speedup=round(r["speedup"], 2), outcome=r["outcome"])
                        for r in wall],
        cube=dict(updates_per_s=round(cube[0]["porosph_updates_per_s"], -4),
                  pysph_ratio=round(cube[0]["ratio_per_step"], 1)) if cube else None,
        profile=dict(pair_loop=round(prof[-1]["pair_loop_share"], 2),
                     rebuild=round(prof[-1]["rebuild_share"], 2),
                     ms_per_step=round(prof[-1]["ms_per_step"])) if prof else None,
        block_steps=round(max(r["gain_bound"] for r in bins), 2) if bins else None,
        steps={str(v): s for v, s in steps.items()},
        quarter_budget=dict(physics=qb["physics"], v=qb["v"], steps=qb["steps"],
                            wall_min=round(qb["wall_min"], 1),
                            pair_loop_min=sum(m for k, m in qb["parts"].items()
                                              if k.startswith("pair loop")),
                            ms_per_step=round(qb["ms_per_step"], 1),
                            ms_per_step_needed=round(qb["ms_per_step_needed"], 1))
        if qb else None)
