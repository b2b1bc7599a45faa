"""Figures shared by the notebooks (kept here so that they are tested)."""
from __future__ import annotations

import numpy as np

from .. import material as M
from ..sph.diagnostics import outcome_class


def strengths_figure(phi=None, ax=None):
    """The paper's strengths figure (fig:strengths): |T|, Sigma and Y against phi, with the
    elastic compression band (0 < p < Sigma, grey) and the elastic tension band
    (T < p < 0, hatched).  Returns the matplotlib Figure."""
    if phi is None:
        phi = np.linspace(M.PHI_1 + 1e-3, M.PHI_2 - 1e-3, 400)
    fig, ax = _axes(ax)
    sig = M.compressive_strength(phi)
    ten = M.tensile_strength(phi)
    y = M.shear_strength(phi)
    ax.fill_between(phi, 1e-2, sig, color="0.85", label="elastic compression (0 < p < Σ)")
    ax.fill_between(phi, 1e-2, np.abs(ten), facecolor="none", hatch="///", edgecolor="0.5",
                    linewidth=0, label="elastic tension (T < p < 0)")
    ax.plot(phi, np.abs(ten), "k-", label="|T(φ)| tensile")
    ax.plot(phi, sig, "k:", label="Σ(φ) compressive")
    ax.plot(phi, y, "k--", label="Y(φ) shear")
    ax.set_yscale("log")
    ax.set_ylim(1.0, 1e6)
    ax.set_xlim(phi[0], phi[-1])
    ax.set_xlabel("filling factor φ")
    ax.set_ylabel("strength [Pa]")
    ax.legend(loc="upper left", fontsize=8)
    return fig


def _bracket(ax, x, v_grow, v_frag, color, marker, filled, label, ms=6.0, alpha=1.0,
             mew=1.0):
    """One threshold: midpoint with half-gap error bar, or an arrow for a one-sided limit
    (up: only growth seen, the threshold lies above; down: only fragmentation)."""
    face = color if filled else "white"
    kw = dict(fmt=marker, color=color, mfc=face, ms=ms, alpha=alpha, mew=mew, label=label)
    if v_grow is not None and v_frag is not None:
        mid, err = 0.5 * (v_grow + v_frag), 0.5 * (v_frag - v_grow)
        ax.errorbar([x], [mid], yerr=[err], capsize=3, **kw)
    elif v_grow is not None:
        ax.errorbar([x], [v_grow], yerr=[[0], [0.12 * v_grow]], lolims=[True], **kw)
    elif v_frag is not None:
        ax.errorbar([x], [v_frag], yerr=[[0.12 * v_frag], [0]], uplims=[True], **kw)


def group_label(field: str, value) -> str:
    """Legend text of a configuration field: 'φ = 35 %', 'R_p = 6 cm', 'R_t = 10 cm'."""
    if field == "phi":
        return f"φ = {value * 100:g} %"
    if field.endswith("_cm"):
        return f"{field[:-3]} = {value:g} cm"
    return f"{field} = {value:g}"


#: marker of each finer tier's series in the threshold figures (the ci tier keeps the
#: paper's marker of its group, open)
TIER_MARKERS = {"x4": "o", "x3": "v", "x2": "D", "x1.5": "P", "x1": "*", "a1": "X",
                "q4": "8", "q3": "<", "q2": "d", "q1.5": "p", "q1": "h"}


#: what a threshold figure's marker sizes mean (for its caption)
LEAD_NOTE = ("large markers: each configuration at its finest 3-D spacing (full or quarter "
             "symmetry); small and light: its coarser tiers")


def _has_ours(c) -> bool:
    return c["ours_v_grow"] is not None or c["ours_v_frag"] is not None


def finest_3d_tiers(tiers_configs, x, groups) -> dict:
    """{(x value, group key): tier} of the finest 3-D tier (full or quarter symmetry) that
    has a threshold (two- or one-sided) of each configuration among (tier, compare()
    configurations) pairs; at equal spacing the first listed."""
    from ..replication.tiers import TIERS, tier_geometry
    lead = {}
    for t, confs in tiers_configs:
        if tier_geometry(t) == "axisym":
            continue
        for c in confs:
            k = (c[x], tuple(c[g] for g in groups))
            if _has_ours(c) and (k not in lead or TIERS[t] < TIERS[lead[k]]):
                lead[k] = t
    return lead


def thresholds_figure(configs, x="R_p_cm", groups=("phi",), select=None, ax=None,
                      xlabel=None, offset=0.08, series=(), tier_label=None, styles=None,
                      ours=True):
    """Threshold velocities against ``x`` for the configurations of :func:`compare`: the
    published bracket (filled, the paper's marker of each group) beside ours (open, shifted
    by ``offset`` in x).  ``series`` (replication.tier_series): ours at further tiers, one
    marker per tier (TIER_MARKERS), each shifted a further 0.6 ``offset``.  Each
    configuration leads with its finest 3-D tier (large, full colour); its other tiers
    (and the fast mode's, where given) are drawn small and light.  ``tier_label``: the tier of ``configs``
    (legend, below the axes); ``styles``: {group key: (colour, marker)} where the paper's
    figure fixes them; ``ours=False``: the paper's brackets of ``configs`` only (a figure of
    ``series`` alone, e.g. one version's ladder)."""
    fig, ax = _axes(ax, figsize=(8, 5.2))
    rows = [c for c in configs if select is None or select(c)]
    if not ours:
        rows = [dict(c, ours_v_grow=None, ours_v_frag=None) for c in rows]
        tier_label = None
    # descending, so that phi = 35, 25, 15 % get black squares, red triangles, blue circles
    # as in the paper
    keys = sorted({tuple(c[g] for g in groups) for c in rows}, reverse=True)
    colors = ["k", "tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange"]
    markers = ["s", "^", "o", "D", "v", "P"]
    style = {key: (colors[k % len(colors)], markers[k % len(markers)])
             for k, key in enumerate(keys)}
    style.update({k: v for k, v in (styles or {}).items() if k in style})
    lead = finest_3d_tiers([(tier_label, rows)] if tier_label else [], x, groups)
    lead_s = finest_3d_tiers([(tier_label, rows)] * bool(tier_label)
                             + [(s["tier"], s["configs"]) for s in series], x, groups)
    lead = lead_s or lead

    def look(c, t):
        big = lead.get((c[x], tuple(c[g] for g in groups))) == t
        return dict(ms=9.0, alpha=1.0, mew=1.6) if big else dict(ms=5.0, alpha=0.35, mew=1.0)

    ours_name = f"porosph {tier_label}" if tier_label else "porosph"
    for key in keys:
        col, mk = style[key]
        name = ", ".join(group_label(g, v) for g, v in zip(groups, key))
        first_p, first_o = True, True
        for c in rows:
            if tuple(c[g] for g in groups) != key:
                continue
            _bracket(ax, c[x], c["published_v_grow"], c["published_v_frag"], col, mk, True,
                     f"paper {name}" if first_p else None)
            first_p = False
            if _has_ours(c):
                _bracket(ax, c[x] + offset, c["ours_v_grow"], c["ours_v_frag"], col, mk,
                         False, None, **look(c, tier_label))
                if first_o:
                    ax.plot([], [], mk, color=col, mfc="white", label=f"{ours_name} {name}")
                first_o = False
    tiers = list(dict.fromkeys(s["tier"] for s in series))
    for s in series:
        k = tiers.index(s["tier"])  # one marker and x shift per tier, whatever the version
        mk = TIER_MARKERS.get(s["tier"], "h")
        label = f"porosph {s['tier']} ({s['spacing_mm']:.1f} mm, v{s['physics_version']})"
        first = True
        for c in s["configs"]:
            key = tuple(c[g] for g in groups)
            if key not in style or (select is not None and not select(c)):
                continue
            _bracket(ax, c[x] + offset * (1 + 0.6 * (k + 1)), c["ours_v_grow"], c["ours_v_frag"],
                     style[key][0], mk, False, None, **look(c, s["tier"]))
            if first:  # one legend entry per tier, in grey
                ax.plot([], [], mk, color="0.4", mfc="white", label=label)
                first = False
    if lead:
        ax.plot([], [], "o", color="0.2", mfc="white", ms=9, mew=1.6,
                label="large: finest 3-D spacing of each")
    ax.set_xlabel(xlabel or x)
    ax.set_ylabel("threshold velocity v_th [m/s]")
    ax.legend(fontsize=9, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.13),
              frameon=False)
    fig.tight_layout()
    return fig


def _axes(ax, figsize=(7, 4.6)):
    import matplotlib.pyplot as plt
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize)
    return ax.figure, ax


def series_label(s: dict) -> str:
    """Legend text of a further tier's series: 'porosph x2 (5.2 mm, v3)'."""
    return f"porosph {s['tier']} ({s['spacing_mm']:.1f} mm, v{s['physics_version']})"


def _tier_entries(ax, series, base_label=None, base_marker="o"):
    """One grey legend entry per tier: the figure's own tier and each series' marker."""
    if base_label:
        ax.plot([], [], base_marker, color="0.4", mfc="white", label=base_label)
    for s in series:
        ax.plot([], [], TIER_MARKERS.get(s["tier"], "h"), color="0.4", mfc="white",
                label=series_label(s))


def _legend_below(ax, fig, ncol=3):
    ax.legend(fontsize=9, ncol=ncol, loc="upper center", bbox_to_anchor=(0.5, -0.14),
              frameon=False)
    fig.tight_layout()


def energy_fraction_figure(pairs, x="R_p_cm", absolute=False, ax=None, xlabel=None,
                           series=(), tier_label=None):
    """Energy dissipated near the threshold (paper figs. ediss_boundary_analytical,
    ediss_tsize_boundary_analytical, abs_ediss_boundary): for each configuration our
    fastest growth run (black) and slowest fragmentation run (red), as a percentage of
    E_diss,max (dotted 100 % line: perfect sticking) or in joules.  ``pairs``: list of
    replication.near_threshold() results at the figure's tier (``tier_label``, squares);
    ``series`` (replication.near_threshold_series): the same at further tiers, one marker
    per tier (TIER_MARKERS), shifted right by 2 % of the x range per tier."""
    fig, ax = _axes(ax)
    key = "E_diss" if absolute else "E_diss_percent"
    from ..replication import record_row
    every = [("", pairs, "s")] + [(s["tier"], s["pairs"], TIER_MARKERS.get(s["tier"], "h"))
                                  for s in series]
    xs = [record_row(p[side])[x] for _, ps, _ in every for p in ps
          for side in ("growth", "fragmentation") if p[side] is not None]
    step = 0.02 * (max(xs) - min(xs) or 1.0) if xs else 0.0
    for k, (_, ps, mk) in enumerate(every):
        for side, col in (("growth", "k"), ("fragmentation", "tab:red")):
            rows = [record_row(p[side]) for p in ps if p[side] is not None]
            if rows:
                ax.plot([r[x] + k * step for r in rows], [r[key] for r in rows], mk,
                        mfc="white", color=col, ls="none")
    ax.plot([], [], "s", color="k", mfc="white", label="growth (fastest)")
    ax.plot([], [], "s", color="tab:red", mfc="white", label="fragmentation (slowest)")
    _tier_entries(ax, series, f"porosph {tier_label}" if tier_label else None, "s")
    if not absolute:
        ax.axhline(100.0, color="k", ls=":", label="perfect sticking (100 %)")
        ax.set_ylabel("E_diss / E_diss,max [%]")
    else:
        ax.set_ylabel("E_diss [J]")
    ax.set_xlabel(xlabel or x)
    _legend_below(ax, fig)
    return fig


def q_proxy_figure(configs, ax=None, series=(), tier_label=None):
    """Q_proxy = 1/2 mu v_th^2/(m_p + m_t) against R_c = (R_t^3 + R_p^3)^(1/3) for the
    phi = 35 % configurations (paper fig. Qstar_Rc): published thresholds (filled) beside
    ours (open circles at the figure's tier, ``tier_label``; ``series``
    (replication.tier_series) at further tiers, one marker per tier); the error bar spans
    the bracket ends.  Only two-sided brackets are drawn."""
    from ..sph.diagnostics import combined_radius, q_proxy, sphere_mass

    fig, ax = _axes(ax)

    def draw(cs, who, mk, face, dx):
        for c in cs:
            lo, hi = c[f"{who}_v_grow"], c[f"{who}_v_frag"]
            if lo is None or hi is None:
                continue
            mt = sphere_mass(c["R_t_cm"] / 100, c["phi"])
            mp = sphere_mass(c["R_p_cm"] / 100, c["phi"])
            q = q_proxy(mt, mp, np.array([lo, 0.5 * (lo + hi), hi]))
            rc = float(combined_radius(c["R_t_cm"], c["R_p_cm"]))
            ax.errorbar([rc + dx], [q[1]], yerr=[[q[1] - q[0]], [q[2] - q[1]]], fmt=mk,
                        color="k", mfc=face, capsize=2)
    draw(configs, "published", "s", "k", 0.0)
    ax.plot([], [], "s", color="k", label="paper")
    draw(configs, "ours", "o", "white", 0.1)
    for k, s in enumerate(series):
        draw(s["configs"], "ours", TIER_MARKERS.get(s["tier"], "h"), "white", 0.1 * (k + 2))
    _tier_entries(ax, series, f"porosph {tier_label}" if tier_label else "porosph", "o")
    ax.set_xlabel("combined radius R_c [cm]")
    ax.set_ylabel("Q_proxy [J/kg]")
    _legend_below(ax, fig)
    return fig


def outcome_map_figure(rows, ax=None, offset=0.004, series=(), tier_label=None):
    """Outcomes in the (phi, v) plane (the paper's gain/loss/neutral sketch, fig. sketch,
    redrawn from outcomes): gain (growth, green), loss (fragmentation, red), neutral
    (bouncing, blue); the paper filled at phi, porosph open at phi + offset (circles at the
    figure's tier, ``tier_label``), each further tier of ``series`` (replication.row_series)
    one more offset to the right with its marker (TIER_MARKERS).
    ``rows``: replication.compare()['rows']."""
    fig, ax = _axes(ax, figsize=(8, 5.2))
    colour = {"gain": "tab:green", "loss": "tab:red", "neutral": "tab:blue"}
    for r in rows:
        c = outcome_class(r["published"], r["published_neutral"])
        ax.plot([r["phi"]], [r["v_ms"]], "s", color=colour[c], mfc=colour[c], ms=6)
    every = [("o", rows)] + [(TIER_MARKERS.get(s["tier"], "h"), s["rows"]) for s in series]
    for k, (mk, rs) in enumerate(every):
        for r in rs:
            if r["ours"] is None:
                continue
            c = outcome_class(r["ours"], bool(r["ours_neutral"]))
            ax.plot([r["phi"] + (k + 1) * offset], [r["v_ms"]], mk, color=colour[c],
                    mfc="white", ms=7)
    for c, col in colour.items():
        ax.plot([], [], "s", color=col, label=f"{c} (paper filled, ours open)")
    _tier_entries(ax, series, f"porosph {tier_label}" if tier_label else "porosph", "o")
    ax.axvline(0.37, color="0.5", ls="--", lw=0.8)
    ax.set_xlabel("filling factor φ")
    ax.set_ylabel("collision velocity [m/s]")
    ax.set_yscale("log")
    _legend_below(ax, fig)
    return fig


def phi_histogram_figure(records, labels, title=None):
    """Number (left) and mass (right) distributions of the fragments' filling factor
    (paper figs. dens_dis_lowff, dens_0.35_high_vcoll, dens_dis_highff), one step line
    per record."""
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    styles = ["-", ":", "--", "-.", (0, (5, 1)), (0, (1, 3))]
    for k, (rec, lab) in enumerate(zip(records, labels)):
        if rec is None:
            continue
        h = rec["phi_histograms"]
        edges = np.asarray(h["bins"])
        n = np.asarray(h["number"], float)
        m = np.asarray(h["mass"], float)
        for ax, y in ((a, n / max(n.sum(), 1)), (b, m / max(m.sum(), 1e-300))):
            ax.stairs(y, edges, ls=styles[k % len(styles)], color="k", label=lab)
    a.set_ylabel("fraction of fragments")
    b.set_ylabel("fraction of mass")
    drawn = any(r is not None for r in records)
    for ax in (a, b):
        ax.set_xlabel("fragment filling factor φ")
        if drawn:
            ax.legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def settling_figure(runs, rule_fraction: float | None = None, ax=None):
    """Kinetic energy left in the centre-of-mass frame, E_kin / E_init, against time for
    result records with a history: ``runs`` is a list of (label, record, colour); solid
    where the run grew, dashed with a cross at the end where it fragmented, dotted with an
    open circle at the end where it was stopped undecided (status 'unfinished').
    ``rule_fraction``: the growth rule's threshold (simulation.DecisionRule), drawn dotted.
    Near a threshold the two sides often part here long before the outcome does."""
    fig, ax = _axes(ax)
    for label, rec, colour in runs:
        h = rec["history"]
        t = np.asarray(h["t"])
        e = np.asarray(h["E_kin_cm"]) / rec["E_init"]
        if rec.get("status") == "unfinished":
            ls, end = ":", dict(marker="o", mfc="none")
        elif rec["growth"]:
            ls, end = "-", None
        else:
            ls, end = "--", dict(marker="x")
        ax.semilogy(t, e, ls=ls, color=colour, label=label)
        if end:
            ax.plot(t[-1:], e[-1:], ls="none", color=colour, **end)
    if rule_fraction:
        ax.axhline(rule_fraction, color="0.5", lw=0.8, ls=":",
                   label=f"growth rule: {rule_fraction:g} E_init")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("E_kin (centre-of-mass frame) / E_init")
    # beside the axes: the lines fill them
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def timestep_figure(rows, families=None):
    """v_th against the Courant factor, one panel per family (replication.timestep rows):
    the paper's von Mises rule (black squares) and the radial return (red circles); a
    point that is a physics version's frozen setting is ringed and named.  Returns the
    matplotlib Figure."""
    import matplotlib.pyplot as plt
    fams = list(dict.fromkeys(families or [r["family"] for r in rows]))
    ncol = min(3, len(fams))
    nrow = -(-len(fams) // ncol)
    fig, grid = plt.subplots(nrow, ncol, figsize=(3.6 * ncol, 3.3 * nrow + 0.6), squeeze=False)
    for ax in grid.flat[len(fams):]:
        ax.set_visible(False)
    axes = [list(grid.flat[:len(fams)])]
    style = {"paper": ("s", "k", "paper's rule f = min(1, Y²/3J₂)"),
             "radial": ("o", "C3", "radial return √f")}
    for ax, fam in zip(axes[0], fams):
        for rule, (marker, color, label) in style.items():
            got = sorted((r for r in rows if r["family"] == fam and r["rule"] == rule),
                         key=lambda r: r["cfl"])
            for r in got:
                if r["bracket"] == "inverted":  # fragments below a speed that grows
                    ax.plot([r["cfl"]] * 2, [r["v_frag"], r["v_grow"]], ":", color=color,
                            lw=2.5)
                    ax.plot([r["cfl"]], [0.5 * (r["v_frag"] + r["v_grow"])], marker,
                            color=color, mfc="white")
                    continue
                _bracket(ax, r["cfl"], r["v_grow"], r["v_frag"], color, marker, True, None)
                if r.get("frozen_as"):
                    y = r["v_th"] or r["v_grow"] or r["v_frag"]
                    ax.plot([r["cfl"]], [y], "o", ms=14, mfc="none", mec="0.5")
                    ax.annotate("/".join(f"v{v}" for v in r["frozen_as"]), (r["cfl"], y),
                                xytext=(9, -3), textcoords="offset points", fontsize=8,
                                color="0.4")
            done = [r for r in got if r["v_th"] is not None]
            ax.plot([r["cfl"] for r in done], [r["v_th"] for r in done], "-", color=color,
                    lw=0.8, alpha=0.6)
            ax.plot([], [], marker, color=color, label=label)
        ax.set_title(fam, fontsize=10)
        ax.set_xlabel("Courant factor")
        ax.set_xlim(0.1, 0.65)
    for row in grid:
        row[0].set_ylabel("v_th [m/s]")
    axes[0][0].plot([], [], "o", ms=12, mfc="none", mec="0.5",
                    label="a physics version's setting")
    if any(r["bracket"] == "inverted" for r in rows):
        axes[0][0].plot([], [], ":", color="0.3", lw=2.5,
                        label="not monotonic: fragments below a speed that grows")
    fig.legend(*axes[0][0].get_legend_handles_labels(), loc="lower center", ncol=3,
               fontsize=9, frameon=False)
    fig.tight_layout(rect=(0, 0.6 / (3.3 * nrow + 0.6), 1, 1))
    return fig


def tornado_figure(rows, paper: dict):
    """One panel per family of replication.dissipation.table() rows: the shift of v_th
    against the frozen setting under each variant (bars, with the two brackets' half-widths
    summed as error), and the shift that would reach the paper's value (shaded: the
    paper's v_th minus the frozen one, +- the paper's half-width).  ``paper``: {family:
    published Bracket}.  A variant bracketed on one side only is a triangle at its bound
    ('>': still grows there, '<': fragments there)."""
    import matplotlib.pyplot as plt
    fams = list(dict.fromkeys(r["family"] for r in rows))
    ncol = min(max(len(fams), 1), 3)
    nrow = -(-max(len(fams), 1) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.6 * ncol, 3.2 * nrow), squeeze=False)
    for ax in axes.flat[len(fams):]:
        ax.set_visible(False)
    for ax, fam in zip(axes.flat, fams):
        mine = [r for r in rows if r["family"] == fam]
        frozen = next((r for r in mine if r["variant"].startswith("frozen")), None)
        pb = paper.get(fam)
        if frozen and frozen["v_th"] is not None and pb is not None and pb.v_th is not None:
            gap = pb.v_th - frozen["v_th"]
            ax.axvspan(gap - (pb.err or 0), gap + (pb.err or 0), color="C2", alpha=0.25,
                       label="to the paper's v_th")
        ax.axvline(0.0, color="k", lw=0.8)
        var = [r for r in mine if r is not frozen]
        xs = [0.0] + ([gap - (pb.err or 0), gap + (pb.err or 0)] if frozen and pb is not None
                      and frozen["v_th"] is not None and pb.v_th is not None else [])
        for k, r in enumerate(var):
            if r["dv_th"] is not None:
                e = (r["err"] or 0) + (frozen["err"] or 0)
                ax.barh(k, r["dv_th"], xerr=e, color="C0", capsize=3)
                xs += [r["dv_th"] - e, r["dv_th"] + e]
            elif frozen and frozen["v_th"] is not None:
                # one-sided: grows at v_grow at least (threshold above), or fragments at v_frag
                one = [(r.get("v_grow"), ">"), (r.get("v_frag"), "<")]
                for v, mk in one:
                    if v is not None and (mk == ">" or r.get("v_grow") is None):
                        ax.plot([v - frozen["v_th"]], [k], mk, color="C0", ms=9)
                        xs.append(v - frozen["v_th"])
                        break
        ax.set_xlim(min(xs) - 0.8, max(xs) + 0.8)
        ax.set_yticks(range(len(var)), [r["variant"] for r in var])
        ax.set_ylim(-0.7, max(len(var), 1) - 0.3)
        ax.set_title(fam, fontsize=10)
        ax.set_xlabel("Δv_th against the frozen setting [m/s]")
    axes[0][0].legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    return fig


def smoothing_length_figure(rows, paper: dict):
    """One panel per family of replication.dissipation.smoothing_length_series() rows: v_th
    against the smoothing length h, one colour per lattice spacing and one marker per
    h/spacing, the paper's bracket as a band.  Points at one h from different spacings
    that agree say the threshold follows the kernel's size, not the spacing."""
    import matplotlib.pyplot as plt
    fams = list(dict.fromkeys(r["family"] for r in rows))
    fig, axes = plt.subplots(1, max(len(fams), 1), figsize=(3.8 * max(len(fams), 1), 3.6),
                             squeeze=False)
    spacings = sorted({r["spacing_mm"] for r in rows}, reverse=True)
    markers = {1.0: "v", 1.2: "o", 1.5: "^"}
    for ax, fam in zip(axes[0], fams):
        pb = paper.get(fam)
        if pb is not None and pb.v_th is not None:
            ax.axhspan(pb.v_th - (pb.err or 0), pb.v_th + (pb.err or 0), color="0.8",
                       label="paper (2.6 mm)")
        for r in (r for r in rows if r["family"] == fam):
            k = spacings.index(r["spacing_mm"])
            ax.errorbar(r["h_mm"], r["v_th"], yerr=r["err"], fmt=markers.get(r["h_factor"], "s"),
                        color=f"C{k}", capsize=3, ms=7)
        ax.set_title(fam, fontsize=10)
        ax.set_xlabel("smoothing length h [mm]")
    axes[0][0].set_ylabel("v_th [m/s]")
    handles = [plt.Line2D([], [], color=f"C{k}", marker="o", ls="", label=f"Δ = {dx:g} mm")
               for k, dx in enumerate(spacings)]
    handles += [plt.Line2D([], [], color="k", marker=m, ls="", label=f"h = {f:g} Δ")
                for f, m in markers.items() if any(r["h_factor"] == f for r in rows)]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8,
               frameon=False)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    return fig
