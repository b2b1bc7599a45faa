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
