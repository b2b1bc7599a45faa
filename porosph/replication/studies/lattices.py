"""Lattice type and anchor: the lattice ladder, its trends and shifts."""
from __future__ import annotations

import numpy as np

from ..published import published_brackets
from ..records import lattice_bracket, load_records
from ..tiers import PAPER_SPACING_MM, TIERS


def centred_lattice_shift(tier: str = "x4", physics_version: int | None = None) -> list[dict]:
    """Per configuration with centred-lattice records at ``tier``: its threshold beside the
    corner lattice's, the shift and whether it stays inside the published half-width (the
    condition for the quarter-symmetry shortcut)."""
    recs = load_records(tier, physics_version=physics_version)
    pub = published_brackets()
    rows = []
    for c in sorted({s.config for s in recs if s.anchor == "centred"}):
        bc, bs = lattice_bracket(recs, c), lattice_bracket(recs, c, anchor="centred")
        pb = pub[c]
        shift = (bs.v_th - bc.v_th) if bs.v_th and bc.v_th else None
        rows.append(dict(config=f"{c[1] * 100:g}cm-{c[2] * 100:g}cm-{c[0] * 100:g}%",
                         published=pb.describe(),
                         corner=bc.describe() if (bc.v_grow or bc.v_frag) else "",
                         centred=bs.describe(), shift=shift, published_half_width=pb.err,
                         shortcut_allowed=(abs(shift) <= pb.err)
                         if shift is not None and pb.err else None))
    return rows


def lattice_ladder(config=(0.35, 0.10, 0.06),
                   tiers=("x4", "q4", "x3", "q3", "x2", "q2", "x1.5", "q1.5", "x1", "q1"),
                   versions=(2, 3), root=None) -> list[dict]:
    """The threshold of ``config`` per tier, lattice and physics version: the paper's
    corner-anchored lattice (full 3-D runs) and the axis-centred one (quarter tiers q<k>,
    and full 3-D runs with ``anchor="centred"``), with the paper's bracket, the run count
    and the wall time those runs cost.  Without ``root``, a version's records include the
    time-step study's runs of its numerics (timestep.version_records)."""
    from ..tiers import tier_geometry
    from ..timestep import version_records
    pub = published_brackets()[tuple(config)]
    rows = []
    for t in tiers:
        anchors = ("centred",) if tier_geometry(t) == "quarter" else ("corner", "centred")
        for v in versions:
            recs = version_records(t, v, root)
            for a in anchors:
                mine = [r for s, r in recs.items() if s.config == tuple(config)
                        and s.anchor == a and s.lattice == "cubic" and not s.jitter
                        and not s.rotate_target and not s.rotate_projectile]
                if not mine:
                    continue
                b = lattice_bracket(recs, config, anchor=a)
                rows.append(dict(tier=t, spacing_mm=TIERS[t] * PAPER_SPACING_MM,
                                 solver="quarter" if tier_geometry(t) == "quarter" else "full 3-D",
                                 lattice=a, physics=f"v{v}", ours=b.describe(),
                                 v_th=b.v_th, err=b.err, paper=pub.describe(),
                                 dv_th=(b.v_th - pub.v_th) if b.v_th else None,
                                 runs=len(mine),
                                 wall_h=sum(r["wall_s"] for r in mine) / 3600.0))
    return rows


def _bracketed(rows) -> dict:
    """:func:`lattice_ladder` rows with a two-sided threshold, one per (spacing, version,
    lattice): the quarter tier's where both solvers ran it."""
    out = {}
    for r in rows:
        key = (r["spacing_mm"], r["physics"], r["lattice"])
        if r["v_th"] is not None and (key not in out or r["solver"] == "quarter"):
            out[key] = r
    return out


def ladder_trend(rows, lattice: str, physics: str, grid=()) -> dict | None:
    """The spacing trend of one lattice and physics version in :func:`lattice_ladder` rows:
    ``extrapolate_threshold`` over its two-sided thresholds, or None with fewer than three
    spacings. Returns the tiers used, the order p, v_th at 2.6 mm and in the limit Δ -> 0,
    and at the spacings ``grid`` [mm] (``curve``; for a plot), each median and 16-84 %."""
    from ..convergence import extrapolate_threshold
    sel = sorted((r for (_, ver, lat), r in _bracketed(rows).items()
                  if lat == lattice and ver == physics), key=lambda r: -r["spacing_mm"])
    if len(sel) < 3:
        return None
    fit = extrapolate_threshold([r["spacing_mm"] for r in sel], [r["v_th"] for r in sel],
                                [r["err"] for r in sel],
                                at=(0.0, PAPER_SPACING_MM, *np.asarray(grid, float)))
    v0, v26, *curve = fit["predictions"]
    return dict(lattice=lattice, physics=physics, tiers=[r["tier"] for r in sel],
                order=fit["order"], v_paper_spacing=v26, v_continuum=v0, curve=curve,
                fits=fit["fits"], determined=fit["determined"])


def lattice_shifts(rows) -> list[dict]:
    """Per spacing and physics version of :func:`lattice_ladder` rows with both lattices
    bracketed: the axis-centred threshold minus the corner one, its uncertainty the sum of
    the two half-widths."""
    two = _bracketed(rows)
    out = []
    for (d, ver, lat), cen in sorted(two.items(), key=lambda kv: (-kv[0][0], kv[0][1])):
        cor = two.get((d, ver, "corner"))
        if lat == "centred" and cor is not None:
            out.append(dict(spacing_mm=d, physics=ver, corner=cor["tier"], centred=cen["tier"],
                            shift=cen["v_th"] - cor["v_th"], err=cen["err"] + cor["err"]))
    return out


#: the appendix's lattices beside the cubic corner one (Scenario fields), as the paper ran
#: them on the reference case
APPENDIX_LATTICES = {"hcp": dict(lattice="hcp"),
                     "rotated 0/20": dict(rotate_projectile=20.0),
                     "rotated 10/20": dict(rotate_target=10.0, rotate_projectile=20.0)}
APPENDIX_CONFIG = (0.35, 0.10, 0.06)


def _appendix_brackets(recs: dict) -> dict:
    """{name: Bracket} of the cubic corner lattice ('cubic') and each appendix lattice."""
    from ..records import lattice_bracket
    out = {"cubic": lattice_bracket(recs, APPENDIX_CONFIG)}
    for name, kw in APPENDIX_LATTICES.items():
        out[name] = lattice_bracket(recs, APPENDIX_CONFIG, **kw)
    return out


def _check_appendix_lattice(name: str) -> str:
    from ... import checks
    return checks.one_of("lattice", name, APPENDIX_LATTICES)


def bisect_appendix(name: str, tier: str = "x3", tol: float = 0.5, threads: int = 1,
                    physics_version: int = 5, max_runs: int = 6) -> dict:
    """v_th of the reference case on one appendix lattice, full 3-D at ``tier``, to +-tol:
    seeded at the cubic corner lattice's threshold there +- tol (widened in steps of
    2 tol), into the tier records, each run checkpointed."""
    from ..runs import bisect_threshold
    from ..published import Bracket
    from ..timestep import version_records
    from ..tiers import tier_geometry
    _check_appendix_lattice(name)
    if tier_geometry(tier) != "3d":
        raise ValueError(f"tier={tier!r}: the appendix lattices have no mirror symmetry; "
                         "valid: a full 3-D tier (x1 ... x4)")
    cubic = _appendix_brackets(version_records(tier, physics_version))["cubic"]
    if cubic.kind != "bracket":
        raise ValueError(f"the cubic corner lattice has no two-sided threshold at "
                         f"tier={tier!r} under v{physics_version}: bisect it first")
    seed = Bracket(round(cubic.v_th - tol, 2), round(cubic.v_th + tol, 2))
    return bisect_threshold(APPENDIX_CONFIG, tier, tol=tol, bracket=seed, max_runs=max_runs,
                            threads=threads, checkpoint=True, physics_version=physics_version,
                            step=2 * tol, **APPENDIX_LATTICES[name])


def appendix_shifts(recs: dict | None = None, tier: str = "x3",
                    physics_version: int = 5) -> list[dict]:
    """Per appendix lattice: its threshold minus the cubic corner lattice's, ours (from
    ``recs``, default the version's records at ``tier``) beside the paper's, each with the
    sum of the two half-widths; ``agree`` when the two shift intervals overlap (None where
    either side lacks a two-sided bracket)."""
    from ..published import appendix_runs, bracket_of, published_brackets
    if recs is None:
        from ..timestep import version_records
        recs = version_records(tier, physics_version)
    ours = _appendix_brackets(recs)
    runs = appendix_runs()
    paper = {"cubic": published_brackets()[APPENDIX_CONFIG]}
    for name, kw in APPENDIX_LATTICES.items():
        want = dict(dict(lattice="cubic", rotate_target=0.0, rotate_projectile=0.0), **kw)
        paper[name] = bracket_of([(a["scenario"].v, a["growth"]) for a in runs
                                  if all(getattr(a["scenario"], k) == v
                                         for k, v in want.items())])

    def shift(b, name):
        if b[name].kind != "bracket" or b["cubic"].kind != "bracket":
            return None, None
        return b[name].v_th - b["cubic"].v_th, b[name].err + b["cubic"].err

    rows = []
    for name in APPENDIX_LATTICES:
        (d, e), (dp, ep) = shift(ours, name), shift(paper, name)
        rows.append(dict(lattice=name, ours=ours[name].describe(), shift=d, err=e,
                         paper=paper[name].describe(), paper_shift=dp, paper_err=ep,
                         agree=None if d is None else abs(d - dp) <= e + ep + 1e-9))
    return rows
