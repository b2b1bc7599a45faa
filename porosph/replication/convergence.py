"""Convergence: extrapolation of thresholds measured at several lattice spacings."""
from __future__ import annotations

import numpy as np

from .tiers import PAPER_SPACING_MM


# ------------------------------------------------------------------- convergence ---
def extrapolate_threshold(spacing, v_th, err, at=(0.0, PAPER_SPACING_MM), draws: int = 2000,
                          seed: int = 0) -> dict:
    """Richardson-style extrapolation of thresholds measured at several lattice spacings:
    fit v(D) = v0 + C D^p (p free with >= 3 spacings, else p = 1) and evaluate at the
    spacings ``at`` (default: the continuum limit and the paper's 2.6 mm).

    A threshold is only known inside its bracket, so the uncertainty comes from refitting
    ``draws`` times with each v_th drawn uniformly within +-err; returns the median and the
    16/84 % quantiles of each prediction and of p (fits that fail or give p outside
    [0.25, 6] are dropped and counted; with none left the predictions and p are None).
    ``determined``: whether the fit says something beyond its points -- more points than
    parameters (>= 4 spacings), an order p >= 1 and a positive continuum limit (median over
    the refits, when ``at`` starts with 0); a figure draws the fit only then."""
    import warnings

    from scipy.optimize import OptimizeWarning, curve_fit
    d = np.asarray(spacing, float)
    v = np.asarray(v_th, float)
    e = np.asarray(err, float)
    if len(d) < 2 or not (len(d) == len(v) == len(e)):
        raise ValueError("spacing, v_th and err need the same length >= 2")
    rng = np.random.default_rng(seed)
    at = np.atleast_1d(np.asarray(at, float))
    preds, ps, dropped = [], [], 0
    for k in range(draws):
        vk = v if k == 0 else v + rng.uniform(-1, 1, len(v)) * e
        try:
            if len(d) >= 3:
                with warnings.catch_warnings():  # 3 points, 3 parameters: no covariance
                    warnings.simplefilter("ignore", OptimizeWarning)
                    (v0, c, p), _ = curve_fit(lambda x, a, b, q: a + b * x ** q, d, vk,
                                              p0=(vk.min(), 0.1, 2.0), maxfev=5000)
            else:
                p = 1.0
                c = (vk[1] - vk[0]) / (d[1] - d[0])
                v0 = vk[0] - c * d[0]
        except RuntimeError:
            dropped += 1
            continue
        if not 0.25 <= p <= 6.0:
            dropped += 1
            continue
        preds.append(v0 + c * at ** p)
        ps.append(p)
    if not preds:  # no refit gave an admissible order: nothing to predict
        return dict(at_mm=at.tolist(), predictions=[None] * len(at), order=None, fits=0,
                    dropped=dropped, determined=False)
    preds = np.array(preds)
    q = lambda a: dict(median=float(np.median(a)), lo=float(np.quantile(a, 0.16)),
                       hi=float(np.quantile(a, 0.84)))
    order = q(np.array(ps))
    v0_ok = at[0] != 0.0 or float(np.median(preds[:, 0])) > 0.0
    return dict(at_mm=at.tolist(), predictions=[q(preds[:, i]) for i in range(len(at))],
                order=order, fits=len(ps), dropped=dropped,
                determined=bool(len(d) >= 4 and order["median"] >= 1.0 and v0_ok))
