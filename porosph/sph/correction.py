"""Kernel-gradient (tensorial) correction (NumericalSettings.gradient_correction; as in the
group's code, Schaefer et al. 2007).

M_i = (1/rho_i) sum_j m_j (x_j - x_i) (x) grad_i W_ij and C_i = M_i^-1: with C_i grad W_ij in
place of grad W_ij, every linear velocity field has its exact gradient at every particle,
free surfaces included.  C_i = I where M_i is ill-conditioned or an entry of C_i exceeds 5.
C_i is symmetric and stored as (xx yy zz xy xz yz).  The pair loops that use it are in
porosph.sph.equations.
"""
from __future__ import annotations

import math

import numba as nb

from .columns import INVRHO, MASS, TAU0
from .kernels import grad_factor_q

#: Largest entry of a correction matrix C_i before it is replaced by the identity.
CORRECTION_MAX_ENTRY = 5.0
#: Smallest det(M_i) / (tr(M_i)/3)^3 accepted (an ill-conditioned M_i gets C_i = I).
CORRECTION_MIN_CONDITION = 1e-3


@nb.njit(cache=True, inline="always")
def sym_apply(C, i, x, y, z):
    """C_i (symmetric, stored xx yy zz xy xz yz) times the vector (x, y, z)."""
    return (C[i, 0] * x + C[i, 3] * y + C[i, 4] * z,
            C[i, 3] * x + C[i, 1] * y + C[i, 5] * z,
            C[i, 4] * x + C[i, 5] * y + C[i, 2] * z)


@nb.njit(cache=True, inline="always")
def tau_apply(D, i, x, y, z):
    """tau_i = sigma_i / rho_i^2 (columns TAU0.. of D) times the vector (x, y, z)."""
    return (D[i, TAU0 + 0] * x + D[i, TAU0 + 3] * y + D[i, TAU0 + 4] * z,
            D[i, TAU0 + 3] * x + D[i, TAU0 + 1] * y + D[i, TAU0 + 5] * z,
            D[i, TAU0 + 4] * x + D[i, TAU0 + 5] * y + D[i, TAU0 + 2] * z)


@nb.njit(cache=True, inline="always")
def corrected_pair(D, C, i, j, gx, gy, gz):
    """C_i g, C_j g, their mean and the corrected stress term tau_i C_i g + tau_j C_j g."""
    gix, giy, giz = sym_apply(C, i, gx, gy, gz)
    gjx, gjy, gjz = sym_apply(C, j, gx, gy, gz)
    fix, fiy, fiz = tau_apply(D, i, gix, giy, giz)
    fjx, fjy, fjz = tau_apply(D, j, gjx, gjy, gjz)
    return (gix, giy, giz, gjx, gjy, gjz, 0.5 * (gix + gjx), 0.5 * (giy + gjy),
            0.5 * (giz + gjz), fix + fjx, fiy + fjy, fiz + fjz)


@nb.njit(cache=True, inline="always")
def invert_moments(m0, m1, m2, m3, m4, m5):
    """C = M^-1 of the symmetric moment matrix M (xx yy zz xy xz yz), or the identity where
    M is ill-conditioned (det below CORRECTION_MIN_CONDITION (tr M / 3)^3) or an entry of
    C exceeds CORRECTION_MAX_ENTRY."""
    c0 = m1 * m2 - m5 * m5
    c1 = m0 * m2 - m4 * m4
    c2 = m0 * m1 - m3 * m3
    c3 = m4 * m5 - m3 * m2
    c4 = m3 * m5 - m4 * m1
    c5 = m3 * m4 - m0 * m5
    det = m0 * c0 + m3 * c3 + m4 * c4
    tr = (m0 + m1 + m2) / 3.0
    if not (tr > 0.0) or not (det > CORRECTION_MIN_CONDITION * tr * tr * tr):
        return 1.0, 1.0, 1.0, 0.0, 0.0, 0.0
    inv = 1.0 / det
    out = (c0 * inv, c1 * inv, c2 * inv, c3 * inv, c4 * inv, c5 * inv)
    for q in range(6):
        if abs(out[q]) > CORRECTION_MAX_ENTRY:
            return 1.0, 1.0, 1.0, 0.0, 0.0, 0.0
    return out


@nb.njit(cache=True, inline="always")
def moment_terms(D, i, j, h, hinv, inv_h5, tiny2, kind):
    """-f d (x) d of a pair (g = f d, d = x_i - x_j): its contribution to M_i and M_j
    before 1/rho; ``inside`` False when the pair is beyond the kernel support."""
    dx = D[i, 0] - D[j, 0]
    dy = D[i, 1] - D[j, 1]
    dz = D[i, 2] - D[j, 2]
    r2 = dx * dx + dy * dy + dz * dz
    if r2 >= 4.0 * h * h:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    rinv = 1.0 / math.sqrt(max(r2, tiny2))
    f = -grad_factor_q(r2 * rinv * hinv, h * rinv, inv_h5, kind)
    return True, f * dx * dx, f * dy * dy, f * dz * dz, f * dx * dy, f * dx * dz, f * dy * dz


@nb.njit(cache=True, inline="always")
def store_correction(C, i, ir, m0, m1, m2, m3, m4, m5):
    """C_i from the accumulated moments (times 1/rho_i = ``ir``)."""
    c = invert_moments(m0 * ir, m1 * ir, m2 * ir, m3 * ir, m4 * ir, m5 * ir)
    for q in range(6):
        C[i, q] = c[q]


@nb.njit(parallel=True, cache=True, fastmath=True)
def correction_full(D, offsets, nbrs, h, kind, active, C):
    """Correction matrices C_i (N, 6) of the ``active`` rows over a full list (gather)."""
    for i in nb.prange(D.shape[0]):
        if active[i]:
            correction_row(D, offsets, nbrs, h, kind, C, i)


@nb.njit(cache=True, inline="always", fastmath=True)
def correction_row(D, offsets, nbrs, h, kind, C, i):
    """C_i of particle i over its full neighbour row (one GPU thread as well)."""
    hinv = 1.0 / h
    inv_h5 = hinv ** 5
    tiny2 = 1e-24 * h * h
    m0 = m1 = m2 = m3 = m4 = m5 = 0.0
    for k in range(offsets[i], offsets[i + 1]):
        j = nbrs[k]
        inside, t0, t1, t2, t3, t4, t5 = moment_terms(D, i, j, h, hinv, inv_h5, tiny2, kind)
        if inside:
            mj = D[j, MASS]
            m0 += mj * t0
            m1 += mj * t1
            m2 += mj * t2
            m3 += mj * t3
            m4 += mj * t4
            m5 += mj * t5
    store_correction(C, i, D[i, INVRHO], m0, m1, m2, m3, m4, m5)


@nb.njit(parallel=True, cache=True, fastmath=True)
def correction_half(D, offsets, nbrs, bounds, reach, h, kind, buf, C):
    """Correction matrices C_i (N, 6) from a half list: each pair once, per-chunk buffers
    (the first 6 columns of rates_half's ``buf``, rows [bounds[t], reach[t])) as in
    :func:`porosph.sph.equations.rates_half`."""
    n = D.shape[0]
    nchunk = bounds.shape[0] - 1
    hinv = 1.0 / h
    inv_h5 = hinv ** 5
    tiny2 = 1e-24 * h * h
    for t in nb.prange(nchunk):
        b = buf[t]
        b[bounds[t]:reach[t], :6] = 0.0
        for i in range(bounds[t], bounds[t + 1]):
            mi = D[i, MASS]
            for k in range(offsets[i], offsets[i + 1]):
                j = nbrs[k]
                inside, t0, t1, t2, t3, t4, t5 = moment_terms(D, i, j, h, hinv, inv_h5,
                                                               tiny2, kind)
                if not inside:
                    continue
                # the j side: (x_i - x_j) (x) grad_j W_ji is the same -f d (x) d
                mj = D[j, MASS]
                for q, tq in enumerate((t0, t1, t2, t3, t4, t5)):
                    b[i, q] += mj * tq
                    b[j, q] += mi * tq
    for i in nb.prange(n):
        m0 = m1 = m2 = m3 = m4 = m5 = 0.0  # scalars: no heap allocation per row
        for t in range(nchunk):
            if i < bounds[t] or i >= reach[t]:
                continue
            m0 += buf[t, i, 0]
            m1 += buf[t, i, 1]
            m2 += buf[t, i, 2]
            m3 += buf[t, i, 3]
            m4 += buf[t, i, 4]
            m5 += buf[t, i, 5]
        store_correction(C, i, D[i, INVRHO], m0, m1, m2, m3, m4, m5)
