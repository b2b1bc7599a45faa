"""Monaghan's artificial stress against the tensile instability (NumericalSettings.
artificial_stress; Monaghan 2000, Gray, Monaghan & Swift 2001): a study option, off in every
frozen physics version."""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from .columns import MASS, TAU0, V0
from .kernels import grad_factor_q
from .kernels import w as kernel_w


#: Exponent n of the pair weight (W(r)/W(dp))^n (Monaghan 2000; Gray, Monaghan & Swift 2001).
ARTIFICIAL_STRESS_N = 4


@nb.njit(parallel=True, cache=True)
def artificial_stress_tensors(D, eps, R):
    """R_i = -eps sum_k max(lambda_k, 0) e_k e_k^T from the eigen-decomposition of
    tau_i = sigma_i/rho_i^2 (columns TAU0.. of D): a repulsion only along principal
    directions in tension (Gray, Monaghan & Swift 2001, eqs. 22-24).  R is (N, 6) in the
    order xx, yy, zz, xy, xz, yz of tau."""
    for i in nb.prange(D.shape[0]):
        a = np.empty((3, 3))
        a[0, 0] = D[i, TAU0 + 0]
        a[1, 1] = D[i, TAU0 + 1]
        a[2, 2] = D[i, TAU0 + 2]
        a[0, 1] = a[1, 0] = D[i, TAU0 + 3]
        a[0, 2] = a[2, 0] = D[i, TAU0 + 4]
        a[1, 2] = a[2, 1] = D[i, TAU0 + 5]
        lam, e = np.linalg.eigh(a)
        for q in range(6):
            R[i, q] = 0.0
        for k in range(3):
            if lam[k] <= 0.0:
                continue
            c = -eps * lam[k]
            R[i, 0] += c * e[0, k] * e[0, k]
            R[i, 1] += c * e[1, k] * e[1, k]
            R[i, 2] += c * e[2, k] * e[2, k]
            R[i, 3] += c * e[0, k] * e[1, k]
            R[i, 4] += c * e[0, k] * e[2, k]
            R[i, 5] += c * e[1, k] * e[2, k]


@nb.njit(cache=True, fastmath=True)
def artificial_stress_forces(D, R, offsets, nbrs, h, kind, w_dp, half, acc, du_num):
    """Add the artificial-stress acceleration sum_j m_j (R_i + R_j) f_ij^n . grad_i W_ij,
    f_ij = W(r_ij)/W(dp), to ``acc`` and its work -1/2 sum_j m_j w_ij . (...) to the
    numerical-heating rate ``du_num`` (it is not material physics).  ``half``: the list holds
    each pair once (both sides are updated); else each row gathers its own neighbours.
    Serial: a study option, not on the production path."""
    n = D.shape[0]
    supp2 = 4.0 * h * h
    hinv = 1.0 / h
    inv_h5 = hinv ** 5
    tiny2 = 1e-24 * h * h
    for i in range(n):
        for k in range(offsets[i], offsets[i + 1]):
            j = nbrs[k]
            dx = D[i, 0] - D[j, 0]
            dy = D[i, 1] - D[j, 1]
            dz = D[i, 2] - D[j, 2]
            r2 = dx * dx + dy * dy + dz * dz
            if r2 >= supp2:
                continue
            rinv = 1.0 / math.sqrt(max(r2, tiny2))
            r = r2 * rinv
            f = grad_factor_q(r * hinv, h * rinv, inv_h5, kind)
            fn = (kernel_w(r, h, kind) / w_dp) ** ARTIFICIAL_STRESS_N
            gx, gy, gz = f * dx, f * dy, f * dz
            rxx = (R[i, 0] + R[j, 0]) * fn
            ryy = (R[i, 1] + R[j, 1]) * fn
            rzz = (R[i, 2] + R[j, 2]) * fn
            rxy = (R[i, 3] + R[j, 3]) * fn
            rxz = (R[i, 4] + R[j, 4]) * fn
            ryz = (R[i, 5] + R[j, 5]) * fn
            fx = rxx * gx + rxy * gy + rxz * gz
            fy = rxy * gx + ryy * gy + ryz * gz
            fz = rxz * gx + ryz * gy + rzz * gz
            wf = ((D[i, V0] - D[j, V0]) * fx + (D[i, V0 + 1] - D[j, V0 + 1]) * fy
                  + (D[i, V0 + 2] - D[j, V0 + 2]) * fz)
            mj = D[j, MASS]
            acc[i, 0] += mj * fx
            acc[i, 1] += mj * fy
            acc[i, 2] += mj * fz
            du_num[i] -= 0.5 * mj * wf
            if half:
                mi = D[i, MASS]
                acc[j, 0] -= mi * fx
                acc[j, 1] -= mi * fy
                acc[j, 2] -= mi * fz
                du_num[j] -= 0.5 * mi * wf
