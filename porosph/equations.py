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

Kernel-gradient (tensorial) correction (NumericalSettings.gradient_correction; as in the
group's code, Schaefer et al. 2007): with C_i = M_i^-1 and
M_i = (1/rho_i) sum_j m_j (x_j - x_i) (x) grad_i W_ij, every linear velocity field gives
its exact gradient L_i at every particle, free surfaces included, when L_i, d rho_i/dt use
C_i grad W_ij.  The stress force uses tau_i C_i grad W_ij + tau_j C_j grad W_ij and the
viscosity 1/2 (C_i + C_j) grad W_ij: both still antisymmetric in (i, j), so linear momentum
stays exact.  C_i = I where M_i is ill-conditioned or an entry of C_i exceeds 5.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from .kernels import grad_factor, grad_factor_q
from .kernels import w as kernel_w
from .material import deviatoric_rate_components


# Columns of the packed neighbour-data array D (one row per particle, read for every j).
X0, V0, MASS, INVRHO, SOUND, TAU0 = 0, 3, 6, 7, 8, 9
PACK_WIDTH = 15

#: Largest entry of a correction matrix C_i before it is replaced by the identity.
CORRECTION_MAX_ENTRY = 5.0
#: Smallest det(M_i) / (tr(M_i)/3)^3 accepted (an ill-conditioned M_i gets C_i = I).
CORRECTION_MIN_CONDITION = 1e-3


@nb.njit(cache=True, inline="always")
def pack_row(D, i, x, v, m, rho, p, s, c):
    """Fill row i of D: x, v, m, 1/rho, c and tau = sigma/rho^2 (sigma = -p I + S)."""
    for q in range(3):
        D[i, X0 + q] = x[i, q]
        D[i, V0 + q] = v[i, q]
    r = rho[i]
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


@nb.njit(cache=True, inline="always", fastmath=True)
def pair_terms(D, i, j, dx, dy, dz, r2, h, hinv, inv_h5, tiny2, eps2, kind, alpha, beta):
    """Kernel gradient g = grad_i W_ij, relative velocity w = v_i - v_j, the stress part
    f = (tau_i + tau_j) . g and the artificial viscosity Pi_ij of one interacting pair.

    Pi_ij = (-alpha cbar mu_ij + beta mu_ij^2)/rhobar (Monaghan 1992) with the branch-free
    mu_ij = h min(w.r, 0)/(r^2 + 0.01 h^2); 1/rhobar is the pair mean of 1/rho (equal to
    2nd order in the density contrast, one division less per pair)."""
    # one sqrt and one division give r/h and h/r; coincident particles (r = 0) have a zero
    # separation vector, so any finite F gives a zero gradient
    rinv = 1.0 / math.sqrt(max(r2, tiny2))
    f = grad_factor_q(r2 * rinv * hinv, h * rinv, inv_h5, kind)
    gx = f * dx
    gy = f * dy
    gz = f * dz
    wx = D[i, 3] - D[j, 3]
    wy = D[i, 4] - D[j, 4]
    wz = D[i, 5] - D[j, 5]
    sxx = D[i, TAU0 + 0] + D[j, TAU0 + 0]
    syy = D[i, TAU0 + 1] + D[j, TAU0 + 1]
    szz = D[i, TAU0 + 2] + D[j, TAU0 + 2]
    sxy = D[i, TAU0 + 3] + D[j, TAU0 + 3]
    sxz = D[i, TAU0 + 4] + D[j, TAU0 + 4]
    syz = D[i, TAU0 + 5] + D[j, TAU0 + 5]
    fx = sxx * gx + sxy * gy + sxz * gz
    fy = sxy * gx + syy * gy + syz * gz
    fz = sxz * gx + syz * gy + szz * gz
    muij = h * min(wx * dx + wy * dy + wz * dz, 0.0) / (r2 + eps2)
    pi_ij = (-0.5 * alpha * (D[i, SOUND] + D[j, SOUND]) * muij + beta * muij * muij) * 0.5 * (
        D[i, INVRHO] + D[j, INVRHO])
    return gx, gy, gz, wx, wy, wz, fx, fy, fz, pi_ij, -muij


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
def _moment_terms(D, i, j, h, hinv, inv_h5, tiny2, kind):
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
def _store_correction(C, i, ir, m0, m1, m2, m3, m4, m5):
    """C_i from the accumulated moments (times 1/rho_i = ``ir``)."""
    c = invert_moments(m0 * ir, m1 * ir, m2 * ir, m3 * ir, m4 * ir, m5 * ir)
    for q in range(6):
        C[i, q] = c[q]


@nb.njit(parallel=True, cache=True, fastmath=True)
def correction_full(D, offsets, nbrs, h, kind, active, C):
    """Correction matrices C_i (N, 6) of the ``active`` rows over a full list (gather)."""
    hinv = 1.0 / h
    inv_h5 = hinv ** 5
    tiny2 = 1e-24 * h * h
    for i in nb.prange(D.shape[0]):
        if not active[i]:
            continue
        m0 = m1 = m2 = m3 = m4 = m5 = 0.0
        for k in range(offsets[i], offsets[i + 1]):
            j = nbrs[k]
            inside, t0, t1, t2, t3, t4, t5 = _moment_terms(D, i, j, h, hinv, inv_h5, tiny2,
                                                           kind)
            if inside:
                mj = D[j, MASS]
                m0 += mj * t0
                m1 += mj * t1
                m2 += mj * t2
                m3 += mj * t3
                m4 += mj * t4
                m5 += mj * t5
        _store_correction(C, i, D[i, INVRHO], m0, m1, m2, m3, m4, m5)


@nb.njit(parallel=True, cache=True, fastmath=True)
def correction_half(D, offsets, nbrs, bounds, h, kind, buf, C):
    """Correction matrices C_i (N, 6) from a half list: each pair once, per-chunk buffers
    (the first 6 columns of rates_half's ``buf``) as in :func:`rates_half`."""
    n = D.shape[0]
    nchunk = bounds.shape[0] - 1
    hinv = 1.0 / h
    inv_h5 = hinv ** 5
    tiny2 = 1e-24 * h * h
    for t in nb.prange(nchunk):
        b = buf[t]
        b[:, :6] = 0.0
        for i in range(bounds[t], bounds[t + 1]):
            mi = D[i, MASS]
            for k in range(offsets[i], offsets[i + 1]):
                j = nbrs[k]
                inside, t0, t1, t2, t3, t4, t5 = _moment_terms(D, i, j, h, hinv, inv_h5,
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
            m0 += buf[t, i, 0]
            m1 += buf[t, i, 1]
            m2 += buf[t, i, 2]
            m3 += buf[t, i, 3]
            m4 += buf[t, i, 4]
            m5 += buf[t, i, 5]
        _store_correction(C, i, D[i, INVRHO], m0, m1, m2, m3, m4, m5)


@nb.njit(parallel=True, cache=True, fastmath=True)
def rates(D, s, mu, csig, C, corrected, offsets, nbrs, h, kind, alpha, beta,
          acc, drho, ds, du_stress, du_av, vsig, active):
    """Evaluate all time derivatives from the packed state D (see :func:`pack_row`) over a
    full neighbour list (gather form: each pair visited from both sides).

    Writes acc (N,3), drho (N), ds (N,6), du_stress, du_av and the signal speed vsig
    (c_i + 0.6 (alpha c_i + beta max_j |mu_ij|), Monaghan 1992, eq. 4.12, c_i = csig_i the
    longitudinal speed) for the time step.  ``corrected``: with the correction matrices C.
    fastmath only reassociates; each pair term stays antisymmetric in (i, j).  The
    production path is :func:`rates_half`; this form is its independent check, and the pair
    loop of the symmetry solver, which evaluates only the ``active`` rows (the simulated
    particles, not their mirror ghosts)."""
    n = D.shape[0]
    supp2 = 4.0 * h * h
    eps2 = 0.01 * h * h
    hinv = 1.0 / h
    inv_h5 = hinv ** 5
    tiny2 = 1e-24 * h * h
    for i in nb.prange(n):
        if not active[i]:
            continue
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
        irhoi = D[i, INVRHO]
        ci = csig[i]
        for k in range(offsets[i], offsets[i + 1]):
            j = nbrs[k]
            dx = D[i, 0] - D[j, 0]
            dy = D[i, 1] - D[j, 1]
            dz = D[i, 2] - D[j, 2]
            r2 = dx * dx + dy * dy + dz * dz
            if r2 >= supp2:
                continue
            gx, gy, gz, wx, wy, wz, fx, fy, fz, pi_ij, mmu = pair_terms(
                D, i, j, dx, dy, dz, r2, h, hinv, inv_h5, tiny2, eps2, kind, alpha, beta)
            # gradients of the i-side sums and of the viscosity (equal unless corrected)
            gix, giy, giz, gbx, gby, gbz = gx, gy, gz, gx, gy, gz
            if corrected:
                gix, giy, giz, _, _, _, gbx, gby, gbz, fx, fy, fz = corrected_pair(
                    D, C, i, j, gx, gy, gz)
            mj = D[j, MASS]
            vg = wx * gix + wy * giy + wz * giz
            dr += mj * vg
            l00 -= mj * wx * gix
            l01 -= mj * wx * giy
            l02 -= mj * wx * giz
            l10 -= mj * wy * gix
            l11 -= mj * wy * giy
            l12 -= mj * wy * giz
            l20 -= mj * wz * gix
            l21 -= mj * wz * giy
            l22 -= mj * wz * giz
            a0 += mj * (fx - pi_ij * gbx)
            a1 += mj * (fy - pi_ij * gby)
            a2 += mj * (fz - pi_ij * gbz)
            dst -= 0.5 * mj * (wx * fx + wy * fy + wz * fz)
            dav += 0.5 * mj * pi_ij * (wx * gbx + wy * gby + wz * gbz)
            mumax = max(mumax, mmu)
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


# Accumulator columns of the per-chunk buffers used by rates_half:
# per particle: acc (3), drho, L (9), du_stress, du_av, max |mu_ij|
BUF_WIDTH = 16


def chunk_bounds(offsets: np.ndarray, nchunk: int) -> np.ndarray:
    """Split particles into ``nchunk`` contiguous ranges with equal numbers of pairs."""
    total = offsets[-1]
    b = np.searchsorted(offsets, np.linspace(0, total, nchunk + 1)).astype(np.int64)
    b[0], b[-1] = 0, offsets.shape[0] - 1
    return b


@nb.njit(parallel=True, cache=True, fastmath=True)
def rates_half(D, s, mu, csig, C, corrected, offsets, nbrs, bounds, h, kind, alpha, beta,
               buf, acc, drho, ds, du_stress, du_av, vsig):
    """Same derivatives as :func:`rates` from a half list (each pair once, j > i).

    Every pair term is computed once and added to i and, with the opposite sign where the
    physics says so, to j.  Each chunk of particles (one per thread) accumulates into its
    own buffer ``buf[chunk]`` (N x 16), so no atomics are needed; a second parallel pass sums
    the buffers and evaluates the deviatoric rate."""
    n = D.shape[0]
    nchunk = bounds.shape[0] - 1
    supp2 = 4.0 * h * h
    eps2 = 0.01 * h * h
    hinv = 1.0 / h
    inv_h5 = hinv ** 5
    tiny2 = 1e-24 * h * h
    for t in nb.prange(nchunk):
        b = buf[t]
        for i in range(n):
            for q in range(BUF_WIDTH):
                b[i, q] = 0.0
        for i in range(bounds[t], bounds[t + 1]):
            mi = D[i, MASS]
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
                dx = D[i, 0] - D[j, 0]
                dy = D[i, 1] - D[j, 1]
                dz = D[i, 2] - D[j, 2]
                r2 = dx * dx + dy * dy + dz * dz
                if r2 >= supp2:
                    continue
                gx, gy, gz, wx, wy, wz, fx, fy, fz, pi_ij, mmu = pair_terms(
                    D, i, j, dx, dy, dz, r2, h, hinv, inv_h5, tiny2, eps2, kind, alpha, beta)
                mj = D[j, MASS]
                vg = wx * gx + wy * gy + wz * gz
                wxgx = wx * gx
                wxgy = wx * gy
                wxgz = wx * gz
                wygx = wy * gx
                wygy = wy * gy
                wygz = wy * gz
                wzgx = wz * gx
                wzgy = wz * gy
                wzgz = wz * gz
                # the j side's products w (x) g: the same unless corrected (C_j g there)
                vgj, jxgx, jxgy, jxgz, jygx, jygy, jygz, jzgx, jzgy, jzgz = (
                    vg, wxgx, wxgy, wxgz, wygx, wygy, wygz, wzgx, wzgy, wzgz)
                if corrected:
                    (gix, giy, giz, gjx, gjy, gjz, gx, gy, gz, fx, fy,
                     fz) = corrected_pair(D, C, i, j, gx, gy, gz)
                    vg = wx * gix + wy * giy + wz * giz
                    wxgx, wxgy, wxgz = wx * gix, wx * giy, wx * giz
                    wygx, wygy, wygz = wy * gix, wy * giy, wy * giz
                    wzgx, wzgy, wzgz = wz * gix, wz * giy, wz * giz
                    vgj = wx * gjx + wy * gjy + wz * gjz
                    jxgx, jxgy, jxgz = wx * gjx, wx * gjy, wx * gjz
                    jygx, jygy, jygz = wy * gjx, wy * gjy, wy * gjz
                    jzgx, jzgy, jzgz = wz * gjx, wz * gjy, wz * gjz
                # (g is now the viscosity's gradient: 1/2 (C_i + C_j) g when corrected)
                px = fx - pi_ij * gx
                py = fy - pi_ij * gy
                pz = fz - pi_ij * gz
                wf = wx * fx + wy * fy + wz * fz
                pvg = pi_ij * (vg if not corrected else wx * gx + wy * gy + wz * gz)
                # i side
                a0 += mj * px
                a1 += mj * py
                a2 += mj * pz
                dr += mj * vg
                l00 -= mj * wxgx
                l01 -= mj * wxgy
                l02 -= mj * wxgz
                l10 -= mj * wygx
                l11 -= mj * wygy
                l12 -= mj * wygz
                l20 -= mj * wzgx
                l21 -= mj * wzgy
                l22 -= mj * wzgz
                dst -= 0.5 * mj * wf
                dav += 0.5 * mj * pvg
                mumax = max(mumax, mmu)
                # j side: grad_j W_ji = -g and v_j - v_i = -w, so products w g keep their sign
                b[j, 0] -= mi * px
                b[j, 1] -= mi * py
                b[j, 2] -= mi * pz
                b[j, 3] += mi * vgj
                b[j, 4] -= mi * jxgx
                b[j, 5] -= mi * jxgy
                b[j, 6] -= mi * jxgz
                b[j, 7] -= mi * jygx
                b[j, 8] -= mi * jygy
                b[j, 9] -= mi * jygz
                b[j, 10] -= mi * jzgx
                b[j, 11] -= mi * jzgy
                b[j, 12] -= mi * jzgz
                b[j, 13] -= 0.5 * mi * wf
                b[j, 14] += 0.5 * mi * pvg
                b[j, 15] = max(b[j, 15], mmu)
            b[i, 0] += a0
            b[i, 1] += a1
            b[i, 2] += a2
            b[i, 3] += dr
            b[i, 4] += l00
            b[i, 5] += l01
            b[i, 6] += l02
            b[i, 7] += l10
            b[i, 8] += l11
            b[i, 9] += l12
            b[i, 10] += l20
            b[i, 11] += l21
            b[i, 12] += l22
            b[i, 13] += dst
            b[i, 14] += dav
            b[i, 15] = max(b[i, 15], mumax)
    for i in nb.prange(n):
        # scalar sums (a per-particle temporary array would be a heap allocation per row)
        a0 = a1 = a2 = dr = dst = dav = mumax = 0.0
        l00 = l01 = l02 = l10 = l11 = l12 = l20 = l21 = l22 = 0.0
        for t in range(nchunk):
            a0 += buf[t, i, 0]
            a1 += buf[t, i, 1]
            a2 += buf[t, i, 2]
            dr += buf[t, i, 3]
            l00 += buf[t, i, 4]
            l01 += buf[t, i, 5]
            l02 += buf[t, i, 6]
            l10 += buf[t, i, 7]
            l11 += buf[t, i, 8]
            l12 += buf[t, i, 9]
            l20 += buf[t, i, 10]
            l21 += buf[t, i, 11]
            l22 += buf[t, i, 12]
            dst += buf[t, i, 13]
            dav += buf[t, i, 14]
            mumax = max(mumax, buf[t, i, 15])
        acc[i, 0] = a0
        acc[i, 1] = a1
        acc[i, 2] = a2
        drho[i] = dr
        du_stress[i] = dst
        du_av[i] = dav
        ci = csig[i]
        vsig[i] = ci + 0.6 * (alpha * ci + beta * mumax)
        ir = D[i, INVRHO]
        r6 = deviatoric_rate_components(l00 * ir, l01 * ir, l02 * ir, l10 * ir, l11 * ir,
                                        l12 * ir, l20 * ir, l21 * ir, l22 * ir,
                                        s[i, 0], s[i, 1], s[i, 2], s[i, 3], s[i, 4], s[i, 5],
                                        mu[i])
        for q in range(6):
            ds[i, q] = r6[q]


# ------------------------------------------------------------- artificial stress ---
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
