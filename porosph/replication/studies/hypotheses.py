"""Study records beside the frozen setting, thresholds by physics version, the runs at the
paper's spacing."""
from __future__ import annotations

from ..published import published_brackets, published_runs
from ..records import lattice_bracket, load_records, study_root
from ..tiers import PAPER_SPACING_MM, TIERS


def study_beside_frozen(study: str, tier: str = "x4",
                        physics_version: int | None = None) -> list[dict] | None:
    """Records of a numerical study (data/study/<study>) run on top of ``physics_version``
    (default: the pipeline's) beside that version's records of the same scenarios and the
    paper's outcome (None if the study has no records of that version)."""
    study_recs = load_records(tier, root=study_root(study), physics_version=physics_version)
    if not study_recs:
        return None
    base = load_records(tier, physics_version=physics_version)
    pub = {r["scenario"]: r["growth"] for r in published_runs()}

    def says(r):
        return f"{'growth' if r['growth'] else 'no growth'} ({r['m1'] / r['m_t']:.2f})"

    rows = []
    for s, r in sorted(study_recs.items(), key=lambda t: (t[0].config, t[0].v)):
        if r.get("status") != "ok":
            rows.append(dict(scenario=s.name, status=r.get("status")))
            continue
        b0 = base.get(s)
        rows.append(dict(scenario=s.name,
                         paper={True: "growth", False: "no growth"}.get(pub.get(s), "—"),
                         frozen="—" if b0 is None else says(b0), study=says(r),
                         wall_s=r["wall_s"]))
    return rows


def study_bracket(study: str, config, tier: str = "x4",
                  physics_version: int | None = None) -> dict:
    """A configuration's bracket under a numerical study on top of ``physics_version``
    (default: the pipeline's), under that version's frozen setting, and the paper's."""
    study_recs = load_records(tier, root=study_root(study), physics_version=physics_version)
    base = load_records(tier, physics_version=physics_version)
    return dict(study=lattice_bracket(study_recs, config).describe(),
                frozen=lattice_bracket(base, config).describe(),
                paper=published_brackets()[config].describe())


def thresholds_by_version(configs, tiers=("x4", "x3", "x2", "x1.5", "x1"),
                          versions=(2, 3)) -> list[dict]:
    """One row per (configuration, tier) with records of any of ``versions``: the paper's
    bracket and ours under each version ("—" where that version has no run there), and
    |v_th - paper| where both sides are bracketed.  A version's records include the
    time-step study's runs of its numerics (timestep.version_records); a quarter tier is
    read on the axis-centred lattice it runs."""
    from ..tiers import tier_anchor
    from ..timestep import version_records
    pub = published_brackets()
    recs = {(t, v): version_records(t, v) for t in tiers for v in versions}
    rows = []
    for c in configs:
        for t in tiers:
            b = {v: lattice_bracket(recs[t, v], c, anchor=tier_anchor(t)) for v in versions}
            if all(x.kind == "none" for x in b.values()):
                continue
            row = dict(configuration=f"{c[1] * 100:g}cm-{c[2] * 100:g}cm-{c[0]:.0%}",
                       tier=t, spacing_mm=TIERS[t] * PAPER_SPACING_MM,
                       paper=pub[c].describe())
            for v, x in b.items():
                row[f"v{v}"] = x.describe() if x.kind != "none" else "—"
                row[f"|Δv_th| v{v}"] = (abs(x.v_th - pub[c].v_th)
                                        if x.kind == "bracket" and pub[c].v_th else None)
            rows.append(row)
    return rows


def paper_resolution_runs(config=(0.35, 0.10, 0.06),
                          tiers=(("x1", 2), ("x1", 3), ("q1", 3), ("q1", 5)),
                          root=None) -> list[dict]:
    """Every record of ``config`` at the paper's 2.6 mm, per (tier, physics version): the
    full 3-D runs on the paper's lattice and the quarter runs of the axis-centred one, with
    the outcome, when it was decided and the wall time that cost (the headline of the
    performance chapter)."""
    out = []
    for tier, version in tiers:
        recs = load_records(tier, root, physics_version=version)
        for sc, r in sorted(recs.items(), key=lambda kv: kv[0].v):
            if (sc.phi, sc.R_t, sc.R_p) != tuple(config) or r.get("status") != "ok":
                continue
            grew = bool(r["growth"])
            out.append(dict(tier=tier, physics=f"v{version}", v=sc.v, lattice=sc.anchor,
                            particles=r["n_particles"],
                            outcome="growth" if grew else "fragmentation",
                            m1_over_mt=r["m1"] / r["m_t"], t_stop_s=r["t_stop"],
                            steps=r["steps"], wall_s=r["wall_s"],
                            wall_min=r["wall_s"] / 60.0,
                            threads=(r.get("provenance") or {}).get("numba_threads")))
    return out
