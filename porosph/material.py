"""Sirono/Geretshauser porosity model for SiO2 dust (Meru et al. 2013, Sect. 3).

Every formula exists once as a plain Python function of scalars.  Each is compiled twice:
as a numba ``njit`` scalar function (``*_nb``, called from the hot kernels) and as a numba
ufunc (the public name, vectorised over numpy arrays).  The calibrated constants are the
paper's and are not parameters.

Equation numbers refer to the paper's LaTeX labels:
``eq:bulk-modulus``, ``eq:tensile-strength``, ``eq:compressive-strength``,
``eq:shear-strength`` and ``eq:hydro_eos``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real

import numba as nb
import numpy as np

# --- calibrated constants (paper, Sect. 3; Guettler et al. 2009, Geretshauser et al. 2010) ---
RHO_S = 2000.0          # matrix density of SiO2 [kg/m^3]
K0 = 4.5e3              # bulk modulus at phi_RBD [Pa]
GAMMA = 4               # bulk-modulus exponent (an integer: numba raises to it by multiplication)
PHI_RBD = 0.15          # filling factor of uncompressed (random ballistic deposition) dust
PHI_1 = 0.12            # lower porosity limit of the compressive strength
PHI_2 = 0.58            # upper porosity limit: Sigma -> infinity (fully compact)
P_M = 260.0             # mean pressure p_m [Pa]
DELTA = 0.58            # compressive-strength exponent Delta (times ln 10)
A_T = 2.8               # tensile strength: T = -10^(a + b phi) Pa
B_T = 1.48

# Shear modulus.  The paper does not state it.  The group's open code (miluphcuda, same
# porosity model) uses mu = K/2, i.e. Poisson ratio nu = (3K - 2mu)/(2(3K + mu)) = 2/7.
# We adopt the same ratio and apply it to the modulus of the current elastic line (K_ref).
SHEAR_TO_BULK = 0.5

_EXPONENT = DELTA * math.log(10.0)


def _bulk_modulus(phi):
    # eq:bulk-modulus  K(phi) = K0 (phi/phi_RBD)^gamma
    return K0 * (phi / PHI_RBD) ** GAMMA


def _compressive_strength(phi):
    # eq:compressive-strength  Sigma = p_m ((phi2-phi1)/(phi2-phi) - 1)^(Delta ln 10).
    # Below phi1 the base is negative: the aggregate offers no compressive resistance (0).
    # At and above phi2 the strength is infinite (compact material, no more compaction).
    if phi >= PHI_2:
        return math.inf
    base = (PHI_2 - PHI_1) / (PHI_2 - phi) - 1.0
    if base <= 0.0:
        return 0.0
    return P_M * base ** _EXPONENT


def _tensile_strength(phi):
    # eq:tensile-strength  T = -10^(a + b phi) Pa  (negative: tension)
    return -(10.0 ** (A_T + B_T * phi))


bulk_modulus_nb = nb.njit(cache=True)(_bulk_modulus)
compressive_strength_nb = nb.njit(cache=True)(_compressive_strength)
tensile_strength_nb = nb.njit(cache=True)(_tensile_strength)


@nb.njit(cache=True, inline="always")
def compressive_strength_slope_from(phi, sigma):
    """d Sigma / d phi from Sigma(phi) itself (hot loops have it already)."""
    if phi >= PHI_2 or phi <= PHI_1:
        return 0.0
    return sigma * _EXPONENT * (1.0 / (phi - PHI_1) + 1.0 / (PHI_2 - phi))


@nb.njit(cache=True)
def compressive_strength_slope_nb(phi):
    """d Sigma / d phi, for the signal speed on the compressive yield surface."""
    return compressive_strength_slope_from(phi, compressive_strength_nb(phi))


@nb.njit(cache=True, inline="always")
def shear_strength_from(sigma, t):
    # eq:shear-strength  Y = sqrt(Sigma |T|); infinite beyond phi2 like Sigma.
    return math.sqrt(sigma * abs(t))


@nb.njit(cache=True)
def shear_strength_nb(phi):
    return shear_strength_from(compressive_strength_nb(phi), tensile_strength_nb(phi))


_sig = ["float64(float64)"]
bulk_modulus = nb.vectorize(_sig, cache=True)(_bulk_modulus)
bulk_modulus.__doc__ = "K(phi) = K0 (phi/phi_RBD)^gamma [Pa] (paper eq. bulk-modulus)."


@nb.vectorize(_sig, cache=True)
def compressive_strength(phi):
    """Sigma(phi) [Pa] (paper eq. compressive-strength); 0 below phi1, inf at/above phi2."""
    return compressive_strength_nb(phi)


@nb.vectorize(_sig, cache=True)
def tensile_strength(phi):
    """T(phi) = -10^(a + b phi) [Pa] (paper eq. tensile-strength); negative."""
    return tensile_strength_nb(phi)


@nb.vectorize(_sig, cache=True)
def shear_strength(phi):
    """Y(phi) = sqrt(Sigma |T|) [Pa] (paper eq. shear-strength)."""
    return shear_strength_nb(phi)


def shear_modulus(bulk):
    """Shear modulus used with a bulk modulus K: mu = K/2 (see SHEAR_TO_BULK)."""
    return SHEAR_TO_BULK * np.asarray(bulk)


# --------------------------------------------------------------------------------------
# Equation of state with a moving reference state (paper eq. hydro_eos, Sirono 2004)
# --------------------------------------------------------------------------------------
# Each particle carries the reference (zero-pressure) density rho_ref and the modulus K_ref
# of its current elastic line  p_el = K_ref (rho/rho_ref - 1)  (= K(phi')(phi/phi' - 1)).
# Leaving the elastic band [T(phi), Sigma(phi)] is plastic: p is clamped to the strength and
# the elastic line is moved so that it passes through the current state.

ELASTIC = 0
PLASTIC_COMPRESSION = 1
PLASTIC_TENSION = 2


#: Floor of the bulk modulus of an elastic line [Pa] (group code, Geretshauser et al.); it
#: acts only below phi ~ 0.123, i.e. on rarefied material, never on an initial state.
K_MIN = 2.0e3


@nb.njit(cache=True)
def line_modulus_nb(phi_ref):
    """Modulus of the elastic line with zero-stress filling factor phi': max(K(phi'), K_MIN)."""
    return max(bulk_modulus_nb(phi_ref), K_MIN)


@nb.njit(cache=True)
def _line_residual(q, phi, p):
    # paper: p = K(phi')(phi/phi' - 1) as a function of the unknown phi' = q, and its slope
    k = line_modulus_nb(q)
    dk = GAMMA * k / q if k > K_MIN else 0.0
    return k * (phi / q - 1.0) - p, dk * (phi / q - 1.0) - k * phi / (q * q)


@nb.njit(cache=True)
def _reference_for(rho, p, rho_ref_old, rho_s):
    # New elastic line through the yield point (rho, p) in the paper's implicit form
    # p = K(phi')(phi/phi' - 1).  The root lies between the current phi and the old phi'
    # (residual -p at phi' = phi; trial - p, of the other sign, at the old phi'), so it is
    # bracketed: phi' moves up in compression and down in tension, as the paper says.
    # Newton from the old line's estimate, bisecting whenever a step leaves the bracket;
    # 2-3 iterations to 1e-10 of p.  (Physics v1 iterated a fixed point that diverged in
    # tension below phi ~ 0.15.)
    phi = rho / rho_s
    q_old = rho_ref_old / rho_s
    f_old, _ = _line_residual(q_old, phi, p)
    if p == 0.0:
        return rho, line_modulus_nb(phi)
    if f_old * (-p) > 0.0:
        # not bracketed: only for a state whose modulus is not K(phi') (never produced by
        # this module); take the line of modulus K(phi) through the point
        k = line_modulus_nb(phi)
        return rho / (1.0 + p / k), k
    lo, hi = (phi, q_old) if phi < q_old else (q_old, phi)
    f_lo = -p if phi < q_old else f_old  # sign of the residual at lo
    q = phi / (1.0 + p / line_modulus_nb(q_old))  # the old line's modulus: a close start
    if not lo < q < hi:
        q = 0.5 * (lo + hi)
    tol = 1e-10 * abs(p)  # the line passes through the yield point to 1e-10 of p
    for _ in range(60):
        f, df = _line_residual(q, phi, p)
        if abs(f) <= tol:
            break
        if (f < 0.0) == (f_lo < 0.0):
            lo = q
        else:
            hi = q
        step = f / df if df != 0.0 else 0.0
        q_new = q - step
        if not lo < q_new < hi or df == 0.0:
            q_new = 0.5 * (lo + hi)
        q = q_new
    return q * rho_s, line_modulus_nb(q)


@nb.njit(cache=True, inline="always")
def compaction_strength_nb(phi, sigma_factor):
    """Sigma(phi) as the EOS uses it: the paper's (sigma_factor = 1) or, for the
    hypothesis tests of the fidelity study only, scaled; inf disables compaction (the
    paper's own test, Sect. porosity: 'we set the compressive strength to infinity')."""
    return _scaled(compressive_strength_nb(phi), sigma_factor)


@nb.njit(cache=True, inline="always")
def _scaled(strength, factor):
    # a hypothesis test's factor on a strength: 1 is the paper's, inf switches the
    # yielding off (inf * 0 would be nan below phi1, so inf is not multiplied)
    if factor == 1.0:
        return strength
    if math.isinf(factor):
        return math.inf
    return factor * strength


@nb.njit(cache=True, inline="always")
def yield_strength_nb(phi, shear_factor):
    """Y(phi) as the von Mises criterion uses it: the paper's (shear_factor = 1) or, for the
    hypothesis tests only, scaled (inf: no shear yielding)."""
    return _scaled(shear_strength_nb(phi), shear_factor)


@nb.njit(cache=True, inline="always")
def strengths_nb(phi, sigma_factor, shear_factor, sigma_floor_phi=0.0):
    """(Sigma_paper, Sigma_EOS, T, Y) at phi with one evaluation of each strength law: the
    hot loops need all of them for every particle, and the power laws dominate their cost.
    Identical, bit for bit, to compressive_strength_nb, compaction_strength_nb,
    tensile_strength_nb and yield_strength_nb called one by one.  ``sigma_floor_phi`` > 0:
    below that filling factor Sigma keeps its value there (MaterialVariant)."""
    sig = compressive_strength_nb(phi if phi >= sigma_floor_phi else sigma_floor_phi)
    t = tensile_strength_nb(phi)
    return sig, _scaled(sig, sigma_factor), t, _scaled(shear_strength_from(sig, t), shear_factor)


@dataclass(frozen=True)
class MaterialVariant:
    """Departures from the paper's material model, for hypothesis tests only (records of
    a variant carry it and live under data/study/).  Defaults are the model every table
    run uses.  sigma_factor scales the compressive strength in the EOS (inf: no compaction;
    the shear strength keeps the paper's Y = sqrt(Sigma |T|) unless shear_factor scales it
    too: sqrt(sigma_factor) is 'Y from the scaled Sigma', inf disables shear yielding);
    shear_to_bulk is mu/K (the paper does not state the shear modulus; 0.5 is the group
    code's choice); radial_return scales S by sqrt(f) (back onto the yield surface, the
    textbook return) instead of the paper's f = min(1, Y^2/(3 J2)).

    Reference-state rules after yielding (the EOS hypotheses of the fidelity study):
    tension_update=False keeps the zero-stress density in plastic tension (p is clamped to
    T but the line does not move: stretched material pulls back along its old line instead
    of setting at a lower density — the paper moves phi' down in tension);
    line_modulus='yield' gives the new line the modulus K(phi) of the yield density and
    puts it through the yield point, phi' = phi / (1 + p / K(phi)), instead of the
    paper's implicit p = K(phi')(phi/phi' - 1) ('reference').

    sigma_floor_phi: the paper's Sigma(phi) is defined on (phi1, phi2) only; 0 (physics v2)
    sets Sigma = 0, hence Y = 0, below phi1; a value phi_f holds Sigma at Sigma(phi_f) below
    phi_f (physics v3: 0.125, where the group code's Sirono strength switches to a constant),
    so stretched material keeps a shear strength."""

    sigma_factor: float = 1.0
    shear_to_bulk: float = SHEAR_TO_BULK
    shear_factor: float = 1.0
    radial_return: bool = False
    tension_update: bool = True
    line_modulus: str = "reference"
    sigma_floor_phi: float = 0.0

    def __post_init__(self):
        for name in ("radial_return", "tension_update"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise TypeError(f"{name}={getattr(self, name)!r} must be True or False")
        for name in ("sigma_factor", "shear_to_bulk", "shear_factor", "sigma_floor_phi"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, Real) or math.isnan(v):
                raise TypeError(f"{name}={v!r} must be a number")
        if not (self.sigma_floor_phi == 0.0 or PHI_1 < self.sigma_floor_phi < 0.2):
            raise ValueError(f"sigma_floor_phi={self.sigma_floor_phi!r} must be 0 (Sigma = 0 "
                             f"below phi1) or in ({PHI_1}, 0.2)")
        if not (self.sigma_factor > 0):
            raise ValueError(f"sigma_factor={self.sigma_factor} must be > 0 (inf allowed)")
        if not (self.shear_factor > 0):
            raise ValueError(f"shear_factor={self.shear_factor} must be > 0 (inf allowed)")
        if not (0.0 < self.shear_to_bulk <= 1.5):
            raise ValueError(f"shear_to_bulk={self.shear_to_bulk} is outside (0, 1.5] "
                             "(1.5: Poisson ratio 0)")
        if self.line_modulus not in ("reference", "yield"):
            raise ValueError(f"line_modulus={self.line_modulus!r} must be 'reference' (the "
                             "paper's K(phi')) or 'yield' (K at the yield density)")

    @property
    def yield_modulus(self) -> bool:
        """True when new elastic lines take K at the yield density (line_modulus='yield')."""
        return self.line_modulus == "yield"

    @property
    def is_paper(self) -> bool:
        return self == MaterialVariant()


@nb.njit(cache=True)
def eos_trial(rho, rho_ref, k_ref, rho_s, sigma_factor=1.0):
    """Pressure of a state without moving its reference: the elastic trial clamped to
    [T(phi), Sigma(phi)].  Used for predicted (not yet committed) states."""
    phi = rho / rho_s
    return eos_trial_from(rho, rho_ref, k_ref, compaction_strength_nb(phi, sigma_factor),
                          tensile_strength_nb(phi))


@nb.njit(cache=True, inline="always")
def eos_trial_from(rho, rho_ref, k_ref, sigma, t):
    """:func:`eos_trial` given the strengths Sigma (as the EOS uses it) and T at phi."""
    p = k_ref * (rho / rho_ref - 1.0)
    if p > sigma:
        return sigma
    if p < t:
        return t
    return p


@nb.njit(cache=True, inline="always")
def _line_through(rho, p, rho_ref, rho_s, yield_modulus):
    # New elastic line through the yield point (rho, p): the paper's implicit form, or
    # (hypothesis test) the line of modulus K(phi) at the yield density.  The explicit
    # reference is positive: 1 + p/K > 1 in compression, and in tension |T| < K/2 at every
    # phi (K floored at K_MIN).
    if yield_modulus:
        k = line_modulus_nb(rho / rho_s)
        return rho / (1.0 + p / k), k
    return _reference_for(rho, p, rho_ref, rho_s)


@nb.njit(cache=True)
def eos_update(rho, rho_ref, k_ref, rho_s, sigma_factor=1.0, tension_update=True,
               yield_modulus=False):
    """Committed EOS step.  Returns (p, rho_ref, k_ref, regime).

    Compression beyond Sigma(phi) or tension beyond T(phi) is plastic: p is the strength
    and the reference state moves (rho_ref up in compression, down in tension), so that
    unloading follows a new, stiffer (compression) elastic line.  For phi >= phi2 Sigma is
    infinite: compression is elastic, no further compaction.  The new line solves the paper's
    p = K(phi')(phi/phi' - 1) by a bracketed root (see _reference_for; physics version 2 —
    version 1's fixed point diverged in tension below phi ~ 0.15).
    ``tension_update`` and ``yield_modulus``: the hypothesis-test rules of MaterialVariant
    (defaults: the paper's)."""
    phi = rho / rho_s
    return eos_update_from(rho, rho_ref, k_ref, rho_s, compaction_strength_nb(phi, sigma_factor),
                           tensile_strength_nb(phi), tension_update, yield_modulus)


@nb.njit(cache=True, inline="always")
def eos_update_from(rho, rho_ref, k_ref, rho_s, sigma, t, tension_update, yield_modulus):
    """:func:`eos_update` given the strengths Sigma (as the EOS uses it) and T at phi."""
    p = k_ref * (rho / rho_ref - 1.0)
    if p > sigma:
        rr, kk = _line_through(rho, sigma, rho_ref, rho_s, yield_modulus)
        return sigma, rr, kk, PLASTIC_COMPRESSION
    if p < t:
        if not tension_update:
            return t, rho_ref, k_ref, PLASTIC_TENSION
        rr, kk = _line_through(rho, t, rho_ref, rho_s, yield_modulus)
        return t, rr, kk, PLASTIC_TENSION
    return p, rho_ref, k_ref, ELASTIC


@nb.njit(cache=True)
def eos_path(rho_path, rho_ref0, k_ref0, rho_s, tension_update=True, yield_modulus=False):
    """Drive one material point along a density path (confined compression/tension tests,
    strength figures).  Returns pressure, reference density, modulus and regime per point."""
    n = rho_path.shape[0]
    p = np.empty(n)
    rr = np.empty(n)
    kk = np.empty(n)
    reg = np.empty(n, np.int64)
    r0 = rho_ref0
    k0 = k_ref0
    for i in range(n):
        p[i], r0, k0, reg[i] = eos_update(rho_path[i], r0, k0, rho_s, 1.0, tension_update,
                                            yield_modulus)
        rr[i] = r0
        kk[i] = k0
    return p, rr, kk, reg


# --------------------------------------------------------------------------------------
# Deviatoric stress: Hooke's law with the Jaumann rate, von Mises yielding
# --------------------------------------------------------------------------------------
# S is stored as 6 components [xx, yy, zz, xy, xz, yz] (symmetric, traceless).

@nb.njit(cache=True)
def j2_invariant(s):
    """J2 = 1/2 S:S for S given as [xx, yy, zz, xy, xz, yz]."""
    return (0.5 * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2])
            + s[3] * s[3] + s[4] * s[4] + s[5] * s[5])


@nb.njit(cache=True)
def von_mises_factor(j2, y, radial_return=False):
    """f = min(1, Y^2 / (3 J2)) (paper, after Benz & Asphaug): S -> f S.

    The factor itself, as the paper writes it (not its square root); ``radial_return``
    (hypothesis tests only) gives sqrt(f), which puts S exactly on the yield surface."""
    if 3.0 * j2 <= y * y:
        return 1.0
    f = y * y / (3.0 * j2)
    return math.sqrt(f) if radial_return else f


@nb.njit(cache=True, inline="always")
def deviatoric_rate_components(l00, l01, l02, l10, l11, l12, l20, l21, l22,
                               sxx, syy, szz, sxy, sxz, syz, mu):
    """dS/dt = 2 mu (eps_dot - tr(eps_dot)/3 I) + Omega S - S Omega  (Hooke + Jaumann).

    l_ab = d v_a / d x_b; eps_dot is its symmetric and Omega = (L - L^T)/2 its
    antisymmetric part, so that under a rigid rotation S follows Q S Q^T.  Returns the six
    rate components [xx, yy, zz, xy, xz, yz] as a tuple (no allocation in hot loops)."""
    exx = l00
    eyy = l11
    ezz = l22
    exy = 0.5 * (l01 + l10)
    exz = 0.5 * (l02 + l20)
    eyz = 0.5 * (l12 + l21)
    wxy = 0.5 * (l01 - l10)
    wxz = 0.5 * (l02 - l20)
    wyz = 0.5 * (l12 - l21)
    tr3 = (exx + eyy + ezz) / 3.0
    # (Omega S - S Omega)_ab with Omega = [[0, wxy, wxz], [-wxy, 0, wyz], [-wxz, -wyz, 0]]
    rxx = 2.0 * (wxy * sxy + wxz * sxz)
    ryy = 2.0 * (-wxy * sxy + wyz * syz)
    rzz = 2.0 * (-wxz * sxz - wyz * syz)
    rxy = wxy * (syy - sxx) + wxz * syz + wyz * sxz
    rxz = wxz * (szz - sxx) + wxy * syz - wyz * sxy
    ryz = wyz * (szz - syy) - wxy * sxz - wxz * sxy
    g = 2.0 * mu
    return (g * (exx - tr3) + rxx, g * (eyy - tr3) + ryy, g * (ezz - tr3) + rzz,
            g * exy + rxy, g * exz + rxz, g * eyz + ryz)


@nb.njit(cache=True)
def deviatoric_rate(l, s, mu):
    """Array form of :func:`deviatoric_rate_components`: l (3x3), s (6,) -> rate (6,)."""
    r = deviatoric_rate_components(l[0, 0], l[0, 1], l[0, 2], l[1, 0], l[1, 1], l[1, 2],
                                   l[2, 0], l[2, 1], l[2, 2],
                                   s[0], s[1], s[2], s[3], s[4], s[5], mu)
    out = np.empty(6)
    for k in range(6):
        out[k] = r[k]
    return out


def elastic_energy_density(rho, rho_ref, k_ref, s, mu):
    """Stored elastic energy per unit mass [J/kg] of a state (numpy, vectorised).

    Volumetric: integral of p d(rho)/rho^2 along the current elastic line from rho_ref,
    = K (ln(rho/rho_ref)/rho_ref + 1/rho - 1/rho_ref); deviatoric: S:S / (4 mu rho)."""
    rho = np.asarray(rho, float)
    # rho_ref > 0 always holds since physics v2 (K floor); records of v1 could hold
    # rho_ref <= 0 for rarefied debris, counted with zero volumetric energy.
    ok = rho_ref > 0
    safe = np.where(ok, rho_ref, 1.0)
    vol = np.where(ok, k_ref * (np.log(rho / safe) / safe + 1.0 / rho - 1.0 / safe), 0.0)
    ss = (s[:, 0] ** 2 + s[:, 1] ** 2 + s[:, 2] ** 2
          + 2.0 * (s[:, 3] ** 2 + s[:, 4] ** 2 + s[:, 5] ** 2))
    dev = ss / (4.0 * mu * rho)
    return vol + dev


def check_filling_factor(phi, name="phi"):
    """Raise ValueError unless PHI_1 < phi < PHI_2 (the model's valid range)."""
    if isinstance(phi, (bool, str, bytes)) or not np.isscalar(phi):
        raise ValueError(f"{name}={phi!r} must be a number in ({PHI_1}, {PHI_2}) "
                         "(filling factor)")
    phi = float(phi)
    if not (PHI_1 < phi < PHI_2) or not np.isfinite(phi):
        raise ValueError(f"{name}={phi!r} is outside the model's range ({PHI_1}, {PHI_2}) "
                         f"(filling factor, exclusive)")
    return phi
