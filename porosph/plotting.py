"""Figures shared by the notebooks (kept here so that they are tested)."""
from __future__ import annotations

import numpy as np

from . import material as M


def strengths_figure(phi=None, ax=None):
    """The paper's strengths figure (fig:strengths): |T|, Sigma and Y against phi, with the
    elastic compression band (0 < p < Sigma, grey) and the elastic tension band
    (T < p < 0, hatched).  Returns the matplotlib Figure."""
    import matplotlib.pyplot as plt

    if phi is None:
        phi = np.linspace(M.PHI_1 + 1e-3, M.PHI_2 - 1e-3, 400)
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 4.2))
    else:
        fig = ax.figure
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


def _bracket(ax, x, v_grow, v_frag, color, marker, filled, label):
    """One threshold: midpoint with half-gap error bar, or an arrow for a one-sided limit
    (up: only growth seen, the threshold lies above; down: only fragmentation)."""
    face = color if filled else "white"
    if v_grow is not None and v_frag is not None:
        mid, err = 0.5 * (v_grow + v_frag), 0.5 * (v_frag - v_grow)
        ax.errorbar([x], [mid], yerr=[err], fmt=marker, color=color, mfc=face, capsize=3,
                    label=label)
    elif v_grow is not None:
        ax.errorbar([x], [v_grow], yerr=[[0], [0.12 * v_grow]], lolims=[True], fmt=marker,
                    color=color, mfc=face, label=label)
    elif v_frag is not None:
        ax.errorbar([x], [v_frag], yerr=[[0.12 * v_frag], [0]], uplims=[True], fmt=marker,
                    color=color, mfc=face, label=label)


def thresholds_figure(configs, x="R_p_cm", groups=("phi",), select=None, ax=None,
                      xlabel=None, offset=0.08):
    """Threshold velocities against ``x`` for the configurations of :func:`compare`: the
    published bracket (filled) beside ours (open, shifted by ``offset`` in x)."""
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 4.2))
    else:
        fig = ax.figure
    rows = [c for c in configs if select is None or select(c)]
    # descending, so that phi = 35, 25, 15 % get black squares, red triangles, blue circles
    # as in the paper
    keys = sorted({tuple(c[g] for g in groups) for c in rows}, reverse=True)
    colors = ["k", "tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange"]
    markers = ["s", "^", "o", "D", "v", "P"]
    for k, key in enumerate(keys):
        col, mk = colors[k % len(colors)], markers[k % len(markers)]
        name = ", ".join(f"{g}={v:g}" for g, v in zip(groups, key))
        first_p, first_o = True, True
        for c in rows:
            if tuple(c[g] for g in groups) != key:
                continue
            _bracket(ax, c[x], c["published_v_grow"], c["published_v_frag"], col, mk, True,
                     f"paper {name}" if first_p else None)
            first_p = False
            if c["ours_v_grow"] is not None or c["ours_v_frag"] is not None:
                _bracket(ax, c[x] + offset, c["ours_v_grow"], c["ours_v_frag"], col, mk,
                         False, f"porosph {name}" if first_o else None)
                first_o = False
    ax.set_xlabel(xlabel or x)
    ax.set_ylabel("threshold velocity v_th [m/s]")
    ax.legend(fontsize=7, ncol=2)
    return fig
