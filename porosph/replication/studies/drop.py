"""The drop scenes near phi = 37 %, the finest fragmenting record of a scene, and renders."""
from __future__ import annotations

from ...sph.diagnostics import outcome_class
from ..published import Scenario, published_runs
from ..records import load_records
from ..tiers import tier_scenario


#: the drop scenes (10cm-6cm, phi x v) and the (tier, version) columns they are shown in
#: (a quarter tier's column reads its axis-centred twins of the scenes)
DROP_PHIS, DROP_SPEEDS = (0.37, 0.40, 0.45, 0.50), (1.0, 2.0, 2.5, 5.0)
DROP_COLUMNS = (("x4", 2), ("x4", 3), ("x3", 3), ("x2", 3), ("q3", 5), ("q2", 5))


def _drop_outcomes(phis, speeds, columns, config, root):
    """The scenes, the paper's outcome class of those it has, and per column our decided
    runs as {scene: (class, phi_max, mass fraction above 0.55)} (None, None: no phi
    history in an older record)."""
    scenes = [Scenario(phi, config[0], config[1], v) for phi in phis for v in speeds]
    paper = {r["scenario"]: outcome_class(r["growth"], r["neutral"]) for r in published_runs()
             if r["scenario"] in scenes}
    ours = {}
    for t, ver in columns:
        recs, col = load_records(t, root, physics_version=ver), {}
        for sc in scenes:
            r = recs.get(tier_scenario(sc, t))
            if r is None or r.get("status") != "ok":
                continue
            h = r.get("history", {})
            phi = (max(h["phi_max"]), max(h["f_phi55"])) if h.get("phi_max") else (None, None)
            col[sc] = (outcome_class(r["growth"], bool(r.get("neutral"))),) + phi
        ours[t, ver] = col
    return scenes, paper, ours


def drop_scenes(phis=DROP_PHIS, speeds=DROP_SPEEDS, columns=DROP_COLUMNS,
                config=(0.10, 0.06), root=None) -> list[dict]:
    """The scenes of the drop at phi ~ 37 % (R_t, R_p = ``config``): one row per (phi, v),
    the paper's outcome where it has the run ("—" where not), and per (tier, version) in
    ``columns`` our outcome (diagnostics.outcome_class: gain / neutral / loss), the largest
    filling factor reached and the largest mass fraction above phi = 0.55 ("—": no
    record; records older than the phi_max history give the outcome only)."""
    scenes, paper, ours = _drop_outcomes(phis, speeds, columns, config, root)
    rows = []
    for sc in scenes:
        row = dict(scene=sc.name, paper=paper.get(sc, "—"))
        for t, ver in columns:
            cls, phi_max, f55 = ours[t, ver].get(sc, ("—", None, None))
            row[f"v{ver} {t}"] = (cls if phi_max is None else
                                  f"{cls}; φ_max {phi_max:.3f}; above 0.55: {f55:.1%}")
        rows.append(row)
    return rows


def drop_scene_summary(phis=DROP_PHIS, speeds=DROP_SPEEDS, columns=DROP_COLUMNS,
                       config=(0.10, 0.06), root=None) -> list[dict]:
    """Per (tier, version) column of the drop-scene table: how many scenes have a record,
    how many of those the paper has, how many of them fall in the paper's outcome class
    (gain / loss / neutral), how many of our runs gain mass, and the largest filling factor
    and mass fraction above phi = 0.55 any of them reached (None: no phi history)."""
    _, paper, ours = _drop_outcomes(phis, speeds, columns, config, root)
    out = []
    for t, ver in columns:
        col = ours[t, ver]
        phis_ = [x[1] for x in col.values() if x[1] is not None]
        f55 = [x[2] for x in col.values() if x[2] is not None]
        out.append(dict(tier=t, physics=f"v{ver}", scenes=len(col),
                        with_paper_row=sum(sc in paper for sc in col),
                        paper_class_agrees=sum(paper.get(sc) == x[0] for sc, x in col.items()),
                        ours_gain=sum(x[0] == "gain" for x in col.values()),
                        phi_max=max(phis_, default=None), above_055_max=max(f55, default=None)))
    return out


#: tiers searched for a record, finest first (3-D, then the fast mode at 2.6 mm)
FINEST_FIRST = ("x1", "x1.5", "x2", "x3", "x4", "a1")


def fragment_count(rec: dict) -> int:
    """The number of fragments in a record's filling-factor histogram."""
    return int(sum(rec.get("phi_histograms", {}).get("number", [])))


def fragmenting_record(sc, tiers=FINEST_FIRST, versions=None, min_fragments: int = 10):
    """The finest-tier record of scenario ``sc`` that fragments (no growth) into at least
    ``min_fragments`` fragments (else the fragmenting record with the most, the finer tier
    first among equals), as (tier, physics version, record), or (None, None, None) when
    none fragments: a fragment histogram of a run that grew is one bar at the target's
    filling factor, and one of two or three fragments says little about a distribution."""
    from ...physics import PHYSICS_VERSION
    versions = versions or tuple(dict.fromkeys((PHYSICS_VERSION, 2)))
    found = []
    for t in tiers:
        for v in versions:
            r = load_records(t, physics_version=v).get(sc)
            if r is not None and r.get("status") == "ok" and r.get("growth") is False:
                if fragment_count(r) >= min_fragments:
                    return t, v, r
                found.append((t, v, r))
    if not found:
        return None, None, None
    return max(found, key=lambda f: fragment_count(f[2]))  # max keeps the first (finest)


def render_snapshots(scenes, tier, simulate: bool = False, versions=None):
    """Snapshot files of ``scenes`` for a render panel: of the tier's physics version
    (simulated first with ``simulate``), else of the newest older version that has one.
    Returns (paths, titles); a title names the version when it is not the tier's, and a
    path is None where no version has the snapshot."""
    from ..runs import snapshot_run
    from ..tiers import tier_version
    own = tier_version(tier)
    versions = versions or tuple(v for v in (own, 2) if v <= own)
    paths, titles = [], []
    for sc in scenes:
        path, ver = None, None
        for k, v in enumerate(dict.fromkeys(versions)):
            path = snapshot_run(sc, tier, simulate=simulate and k == 0, physics_version=v)
            if path is not None:
                ver = v
                break
        paths.append(path)
        titles.append(sc.name if ver in (None, own) else f"{sc.name} (physics v{ver})")
    return paths, titles
