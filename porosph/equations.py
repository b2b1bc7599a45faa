"""SPH equations for an elastic-plastic porous solid: one fused, gather-only pair loop.

For every particle i (numba ``prange``, no atomics) and its neighbours j:

* continuity density   d rho_i/dt = sum_j m_j (v_i - v_j) . grad_i W_ij
* velocity gradient    L_i[a,b]   = (1/rho_i) sum_j m_j (v_j - v_i)_a d_b W_ij
* momentum             d v_i/dt   = sum_j m_j (sigma_i/rho_i^2 + sigma_j/rho_j^2 - Pi_ij I) . grad_i W_ij
* energy (bookkeeping) d u_i/dt   = -1/2 sum_j m_j (v_i - v_j) . [(...) . grad_i W_ij],
  split into the stress part (elastic + plastic work) and the artificial-viscosity part.

sigma = -p I + S.  Pi_ij is Monaghan's (1992) artificial viscosity for approaching pairs.
Density and velocity gradient use the 1/rho_i (Monaghan 1992) rather than the m_j/rho_j
weighting: with it the stress work in the energy equation equals, pair for pair, the power
p d(rho)/rho^2 + S:eps_dot/rho of the constitutive law, so "stress work - stored elastic
energy" is the plastic work without a discretisation residual (the m_j/rho_j form leaves one
at density jumps such as the contact surface).  Both agree on a uniform lattice.
Pair terms are antisymmetric bit for bit, so linear momentum is conserved to round-off.
The deviatoric rate (Hooke + Jaumann) is evaluated in the same loop once L_i is known.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from .kernels import grad_factor, grad_factor_q
from .material import deviatoric_rate_components


# Columns of the packed neighbour-data array D (one row per particle, read for every j).
X0, V0, VOL, MASS, INVRHO, SOUND, TAU0 = 0, 3, 6, 7, 8, 9, 10
PACK_WIDTH = 16


@nb.njit(cache=True, inline="always")
def pack_row(D, i, x, v, m, rho, p, s, c):
    """Fill row i of D: x, v, m/rho, m, 1/rho, c and tau = sigma/rho^2 (sigma = -p I + S)."""
    for q in range(3):
        D[i, X0 + q] = x[i, q]
        D[i, V0 + q] = v[i, q]
    r = rho[i]
    D[i, VOL] = m[i] / r
    D[i, MASS] = m[i]
    D[i, INVRHO] = 1.0 / r
    D[i, SOUND] = c
    f = 1.0 / (r * r)
    D[i, TAU0 + 0] = (s[i, 0] - p) * f
    D[i, TAU0 + 1] = (s[i, 1] - p) * f
    D[i, TAU0 + 2] = (s[i, 2] - p) * f
    D[i, TAU0 + 3] = s[i, 3] * f
    D[i, TAU0 + 4] = s[i, 4] * f
    D[i, TAU0 + 5] = s[i, 5] * f


@nb.njit(parallel=True, cache=True, fastmath=True)
def rates(D, s, mu, offsets, nbrs, h, kind, alpha, beta,
          acc, drho, ds, du_stress, du_av, vsig):
    """Evaluate all time derivatives from the packed state D (see :func:`pack_row`).

    Writes acc (N,3), drho (N), ds (N,6), du_stress, du_av and the signal speed vsig
    (c_i + 0.6 (alpha c_i + beta max_j |mu_ij|), Monaghan 1992, eq. 4.12) for the time step.
    Branch-free artificial viscosity: mu_ij = h min(v_ij.r_ij, 0)/(r^2 + 0.01 h^2).
    fastmath only reassociates; each pair term stays antisymmetric in (i, j)."""
    n = D.shape[0]
    supp2 = 4.0 * h * h
    eps2 = 0.01 * h * h
    hinv = 1.0 / h
    inv_h5 = hinv ** 5
    tiny2 = 1e-24 * h * h
    for i in nb.prange(n):
        xi0 = D[i, 0]
        xi1 = D[i, 1]
        xi2 = D[i, 2]
        vi0 = D[i, 3]
        vi1 = D[i, 4]
        vi2 = D[i, 5]
        irhoi = D[i, INVRHO]
        ci = D[i, SOUND]
        t0 = D[i, 10]
        t1 = D[i, 11]
        t2 = D[i, 12]
        t3 = D[i, 13]
        t4 = D[i, 14]
        t5 = D[i, 15]
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        dr = 0.0
        l00 = 0.0
        l01 = 0.0
        l02 = 0.0
        l10 = 0.0
        l11 = 0.0
        l12 = 0.0
        l20 = 0.0
        l21 = 0.0
        l22 = 0.0
        dst = 0.0
        dav = 0.0
        mumax = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = nbrs[k]
            dx = xi0 - D[j, 0]
            dy = xi1 - D[j, 1]
            dz = xi2 - D[j, 2]
            r2 = dx * dx + dy * dy + dz * dz
            if r2 >= supp2:
                continue
            # one sqrt and one division give r/h and h/r; coincident particles (r = 0)
            # have zero separation vector, so any finite F gives zero gradient
            rinv = 1.0 / math.sqrt(max(r2, tiny2))
            f = grad_factor_q(r2 * rinv * hinv, h * rinv, inv_h5, kind)
            gx = f * dx
            gy = f * dy
            gz = f * dz
            wx = vi0 - D[j, 3]
            wy = vi1 - D[j, 4]
            wz = vi2 - D[j, 5]
            mj = D[j, MASS]
            vg = wx * gx + wy * gy + wz * gz
            dr += mj * vg
            l00 -= mj * wx * gx
            l01 -= mj * wx * gy
            l02 -= mj * wx * gz
            l10 -= mj * wy * gx
            l11 -= mj * wy * gy
            l12 -= mj * wy * gz
            l20 -= mj * wz * gx
            l21 -= mj * wz * gy
            l22 -= mj * wz * gz
            sxx = t0 + D[j, 10]
            syy = t1 + D[j, 11]
            szz = t2 + D[j, 12]
            sxy = t3 + D[j, 13]
            sxz = t4 + D[j, 14]
            syz = t5 + D[j, 15]
            fx = sxx * gx + sxy * gy + sxz * gz
            fy = sxy * gx + syy * gy + syz * gz
            fz = sxz * gx + syz * gy + szz * gz
            vr = wx * dx + wy * dy + wz * dz
            muij = h * min(vr, 0.0) / (r2 + eps2)
            # Pi_ij = (-alpha cbar mu + beta mu^2) / rhobar (Monaghan 1992); 1/rhobar is
            # taken as the pair mean of 1/rho (equal to 2nd order in the density contrast,
            # and one division less per pair)
            pi_ij = (-0.5 * alpha * (ci + D[j, SOUND]) * muij + beta * muij * muij) * 0.5 * (
                irhoi + D[j, INVRHO])
            mumax = max(mumax, -muij)
            a0 += mj * (fx - pi_ij * gx)
            a1 += mj * (fy - pi_ij * gy)
            a2 += mj * (fz - pi_ij * gz)
            dst -= 0.5 * mj * (wx * fx + wy * fy + wz * fz)
            dav += 0.5 * mj * pi_ij * vg
        acc[i, 0] = a0
        acc[i, 1] = a1
        acc[i, 2] = a2
        drho[i] = dr
        du_stress[i] = dst
        du_av[i] = dav
        vsig[i] = ci + 0.6 * (alpha * ci + beta * mumax)
        r6 = deviatoric_rate_components(l00 * irhoi, l01 * irhoi, l02 * irhoi,
                                        l10 * irhoi, l11 * irhoi, l12 * irhoi,
                                        l20 * irhoi, l21 * irhoi, l22 * irhoi,
                                        s[i, 0], s[i, 1], s[i, 2], s[i, 3], s[i, 4], s[i, 5],
                                        mu[i])
        for q in range(6):
            ds[i, q] = r6[q]


@nb.njit(parallel=True, cache=True)
def velocity_gradient(x, v, m, rho, offsets, nbrs, h, kind, out):
    """L_i[a, b] = (1/rho_i) sum_j m_j (v_j - v_i)_a d_b W_ij, as in :func:`rates`."""
    supp2 = 4.0 * h * h
    for i in nb.prange(x.shape[0]):
        for a in range(3):
            for b in range(3):
                out[i, a, b] = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = nbrs[k]
            d0 = x[i, 0] - x[j, 0]
            d1 = x[i, 1] - x[j, 1]
            d2 = x[i, 2] - x[j, 2]
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            if r2 >= supp2:
                continue
            f = grad_factor(math.sqrt(r2), h, kind)
            g = (f * d0, f * d1, f * d2)
            volj = m[j] / rho[i]
            for a in range(3):
                dv = v[j, a] - v[i, a]
                for b in range(3):
                    out[i, a, b] += volj * dv * g[b]
