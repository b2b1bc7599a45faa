"""Axisymmetric (r, z) SPH for head-on collisions: a second solver behind the 3-D interface.

A head-on collision of two homogeneous spheres is symmetric about the collision axis.  Each
particle here is a *ring* about the z axis: it carries the ring mass m_i (so every
diagnostic, fragment mass and energy of the 3-D code applies unchanged), lives in the
meridional half-plane r >= 0 and is stored in the 3-D arrays as x = (r, 0, z),
v = (v_r, 0, v_z), S = [S_rr, S_thth, S_zz, 0, S_rz, 0] (y plays the hoop direction theta).

Strain rate (Petschek & Libersky 1993, J. Comput. Phys. 109, 76, "Cylindrical smoothed
particle hydrodynamics"): planar 2-D SPH in (r, z) with the planar mass m'_j = m_j/(2 pi r_j),
so that the estimates are those of a uniform planar lattice, plus the hoop rate:

* velocity gradient  L_i = (1/rho_i) sum_j m'_j (v_j - v_i) (x) grad W_ij  (2x2 block, as in
  3-D) and L_thth = v_r,i / r_i; Hooke + Jaumann (material.deviatoric_rate_components) then
  evolve S_thth too, and the continuity equation is d rho/dt = -rho tr L.

Force (default, ``compatible=True``): the exact adjoint of that strain rate, so that the
stress power sum_i m_i v_i . a_i equals -sum_i m_i sigma_i : L_i / rho_i pair for pair (the
discrete principle of virtual work; cf. the compatible discretisations of Caramana et al.
1998):

* d v_i/dt = sum_j m'_j (sigma_i/rho_i^2 + (|r_j|/r_i) sigma_j/rho_j^2) . grad W_ij
             - e_r sigma_thth,i / (rho_i r_i)

It conserves axial momentum and energy to round-off.  Petschek & Libersky's own force
(``compatible=False``: weight 1 instead of |r_j|/r_i, plus hoop sources (sigma_rr -
sigma_thth)/(rho r) and sigma_rz/(rho r)) is equal to leading order and balances a uniform
pressure exactly next to the axis, but it is not energy-consistent: in the settled
10cm-6cm-35%-3 m/s merger at 10.4 mm it pumped 11 % of the collision energy into the
system by 0.6 s (its kinetic energy never fell below 5e-5 E_init), while the compatible force
keeps the energy to < 1e-4 and the merger settles (E_kin 1.6e-6 E_init).  The price of the
compatible force: under uniform pressure the first row of rings (r = Delta/2) feels a
residual force of order p/(rho Delta) (ring weights |r_j| have a kink at the axis); from the
third row on it is < 0.3 % of that (tests/test_axisym.py measures both).

* stress power (bookkeeping) d u_i/dt = sigma_i : L_i / rho_i, the constitutive power, so
  the plastic work is again stress work - stored elastic energy.
* artificial viscosity (Monaghan 1992 Pi_ij, as in 3-D) acts between *rings*: the planar
  weight m'_j is replaced by m'_j 2|r_j|/(r_i + |r_j|), i.e. the pair force is
  m_i m_j Pi_ij/(2 pi rbar_ij) grad W with rbar the mean radius.  It is antisymmetric in the
  ring masses, so AV conserves axial momentum exactly and its heating equals its work.
  (Planar AV without a hoop counterpart lost 11 % of the axial momentum in 0.05 s of the
  reference collision at 5.2 mm.)

Near the axis particles see mirror ghosts (r -> -r, v_r -> -v_r, S_rz -> -S_rz; all other
components even), which make every field smooth across r = 0 (Petschek & Libersky's
reflection).  The planar kernels are the 2-D cubic spline (norm 10/(7 pi h^2)) and Wendland C2
(7/(4 pi h^2)).  The material model, time integration, neighbour search, outcome analysis
and records are the 3-D code's.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..sph import equations
from .. import physics
from ..sph.columns import INVRHO, MASS, TAU0
from ..sph.kernels import CUBIC_SPLINE, kernel_id
from ..material import deviatoric_rate_components
from .symmetry import POS_SIGN, S_SIGN, GhostIntegrator, pack_images

TWO_PI = 2.0 * math.pi


def planar_norm_factor(h: float, kind: int) -> float:
    """The argument that makes equations.pair_terms' 3-D kernel gradient the 2-D one.

    pair_terms evaluates F = norm3 * inv_h5 * f(q); the planar kernel needs
    norm2 / h^4 * f(q), i.e. inv_h5 -> (norm2 / norm3) / h^4."""
    ratio = (10.0 / 7.0) if kind == CUBIC_SPLINE else (7.0 / 4.0) / (21.0 / 16.0)
    return ratio / h ** 4


@nb.njit(parallel=True, cache=True, fastmath=True)
def rates_axisym(D, src, image, s, mu, csig, offsets, nbrs, h, kind, alpha, beta, lav, inv_h4,
                 r_floor, compatible, acc, drho, ds, du_stress, du_av, vsig):
    """Time derivatives of the real rings (see the module docstring) from the packed sorted
    ring+ghost rows D (MASS holds the planar mass; ``image`` 0: the ring itself) over a
    full neighbour list."""
    supp2 = 4.0 * h * h
    hav = lav * h  # the viscosity's length (NumericalSettings.av_length)
    eps2 = 0.01 * hav * hav
    hinv = 1.0 / h
    tiny2 = 1e-24 * h * h
    for k0 in nb.prange(src.shape[0]):
        if image[k0] != 0:
            continue
        i = src[k0]
        a0 = 0.0
        a2 = 0.0
        dr = 0.0
        l00 = 0.0
        l02 = 0.0
        l20 = 0.0
        l22 = 0.0
        dav = 0.0
        mumax = 0.0
        ri = D[k0, 0]
        for k in range(offsets[k0], offsets[k0 + 1]):
            j = nbrs[k]
            dx = D[k0, 0] - D[j, 0]
            dz = D[k0, 2] - D[j, 2]
            r2 = dx * dx + dz * dz
            if r2 >= supp2:
                continue
            gx, gy, gz, wx, wy, wz, fx, fy, fz, pi_ij, mmu = equations.pair_terms(
                D, k0, j, dx, 0.0, dz, r2, h, hinv, inv_h4, tiny2, eps2, kind, alpha, beta, hav)
            mj = D[j, MASS]
            vg = wx * gx + wz * gz
            dr += mj * vg
            l00 -= mj * wx * gx
            l02 -= mj * wx * gz
            l20 -= mj * wz * gx
            l22 -= mj * wz * gz
            # AV between rings: symmetric ring-pair weight (see module docstring)
            rj = abs(D[j, 0])
            pw = mj * pi_ij * 2.0 * rj / (ri + rj)
            if compatible:
                # adjoint of the strain rate: j's stress weighted by its ring radius
                cj = mj * (rj / ri - 1.0)
                fjx = D[j, TAU0 + 0] * gx + D[j, TAU0 + 4] * gz
                fjz = D[j, TAU0 + 4] * gx + D[j, TAU0 + 2] * gz
                a0 += mj * fx + cj * fjx - pw * gx
                a2 += mj * fz + cj * fjz - pw * gz
            else:
                a0 += mj * fx - pw * gx
                a2 += mj * fz - pw * gz
            dav += 0.5 * pw * vg
            mumax = max(mumax, mmu)
        irho = D[k0, INVRHO]
        rho = 1.0 / irho
        r = max(D[k0, 0], r_floor)
        vr_r = D[k0, 3] / r
        # sigma / rho = tau * rho
        srr = D[k0, TAU0 + 0] * rho
        stt = D[k0, TAU0 + 1] * rho
        szz = D[k0, TAU0 + 2] * rho
        srz = D[k0, TAU0 + 4] * rho
        if compatible:
            acc[i, 0] = a0 - stt / r
            acc[i, 2] = a2
        else:
            acc[i, 0] = a0 + (srr - stt) / r
            acc[i, 2] = a2 + srz / r
        acc[i, 1] = 0.0
        drho[i] = dr - rho * vr_r
        lrr = l00 * irho
        lrz = l02 * irho
        lzr = l20 * irho
        lzz = l22 * irho
        du_stress[i] = srr * lrr + szz * lzz + srz * (lrz + lzr) + stt * vr_r
        du_av[i] = dav
        ci = csig[i]
        vsig[i] = ci + 0.6 * (alpha * ci + beta * mumax)
        r6 = deviatoric_rate_components(lrr, 0.0, lrz, 0.0, vr_r, 0.0, lzr, 0.0, lzz,
                                        s[i, 0], s[i, 1], s[i, 2], s[i, 3], s[i, 4], s[i, 5],
                                        mu[i])
        for q in range(6):
            ds[i, q] = r6[q]
        ds[i, 3] = 0.0  # S_r theta and S_theta z vanish by symmetry
        ds[i, 5] = 0.0


class AxisymIntegrator(GhostIntegrator):
    """:class:`~porosph.sph.integrator.Integrator` for rings in the (r, z) half-plane.

    Same kick-drift-kick scheme, predictor, EOS commit and time step; the neighbour list
    covers the rings and their mirror ghosts across the axis (rebuilt when a ring moved
    more than skin/2, ghosts for every ring within list range of the axis)."""

    mirror_axes = (0,)
    rings = True

    geometry = "axisym"

    def __init__(self, particles, spacing, settings=None, compatible=True, material=None,
                 physics_version=None, **kw):
        settings, material, _ = physics.resolve(settings, material, physics_version,
                                                self.geometry)
        if settings.gradient_correction:
            raise ValueError("gradient_correction=True is not available in the axisymmetric "
                             "solver (its Petschek-Libersky strain rate has no corrected "
                             "form here): valid there is False")
        self.compatible = bool(compatible)
        # hoop terms divide by r: floor it far inside the first lattice row (r = spacing/2)
        self._r_floor = 1e-2 * settings.h_factor * float(spacing)
        self._inv_h4 = planar_norm_factor(settings.h_factor * float(spacing),
                                          kernel_id(settings.kernel))
        super().__init__(particles, spacing, settings, material=material,
                         physics_version=physics_version, **kw)

    def _on_rebuild(self, m):
        self._Dc = np.zeros((m, equations.PACK_WIDTH))

    def _evaluate(self, v, rho, s):
        P, st = self.P, self.settings
        m_planar = P.m / (TWO_PI * np.maximum(P.x[:, 0], self._r_floor))
        self.project_state(v, rho, s, m_planar)
        pack_images(self._D, self._src, self._image, POS_SIGN, S_SIGN, self._Dc)
        rates_axisym(self._Dc, self._src, self._image, self._s_y, self._mu, self.csig,
                     self.nlist.offsets, self.nlist.indices, self.h, self.kind, st.alpha,
                     st.beta, st.av_length, self._inv_h4,
                     self._r_floor, self.compatible, self.acc, self.drho, self.ds, self.dus,
                     self.dua, self.vsig)
