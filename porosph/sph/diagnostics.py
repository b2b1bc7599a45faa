"""Outcome analysis: fragments, growth/neutral classification, energies, filling factors.

Fragments are friends-of-friends groups (scipy cKDTree pairs + csgraph connected
components) with linking length = kernel support 2h by default: particles that interact
belong to one body.  A lone particle is a fragment of its own.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..material import RHO_S, elastic_energy_density, SHEAR_TO_BULK

NEUTRAL_TOLERANCE = 0.06  # paper eqs. neutral_ml / neutral_ms: 6 % of the projectile mass
#: m1 and m_t are sums of particle masses: they differ by round-off (<= N eps ~ 3e-11 at
#: 290k particles) or by at least one particle (>= 1/N ~ 3e-6 of m_t).  Growth needs
#: m1 > m_t (1 + MASS_RTOL), fragmentation m1 < m_t (1 - MASS_RTOL); in between the target
#: kept exactly its mass (e.g. a projectile passing by): neither.
MASS_RTOL = 1e-9


def grew(m1: float, m_t: float) -> bool:
    """The largest body is heavier than the target by more than round-off."""
    return bool(m1 > m_t * (1.0 + MASS_RTOL))


def fragmented(m1: float, m_t: float) -> bool:
    """The largest body is lighter than the target by more than round-off (m1 < m_t)."""
    return bool(m1 < m_t * (1.0 - MASS_RTOL))


def fragments(x: np.ndarray, link: float):
    """Friends-of-friends labels (N,) with label 0 the most massive when masses are equal
    per particle; use :func:`fragment_masses` for the ordering by mass."""
    n = len(x)
    pairs = cKDTree(x).query_pairs(link, output_type="ndarray")
    g = coo_matrix((np.ones(len(pairs), np.int8), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(g, directed=False)
    return labels


def fragment_masses(labels: np.ndarray, m: np.ndarray):
    """Masses of all fragments, sorted descending, and labels renumbered so that 0 is the
    largest, 1 the second largest, ..."""
    mass = np.bincount(labels, weights=m)
    order = np.argsort(-mass, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return mass[order], rank[labels]


def classify(m1: float, m2: float, m_t: float, m_p: float) -> dict:
    """Growth: m1 > m_t beyond round-off (paper Sect. 5; :data:`MASS_RTOL`).  Neutral (bouncing): |m1 - m_t| <= 0.06 m_p and
    |m2 - m_p| <= 0.06 m_p.  (The paper's eq. neutral_ms prints m_t for the second body; a
    bouncing pair keeps the projectile's mass, so we compare m2 with m_p.)"""
    tol = NEUTRAL_TOLERANCE * m_p
    return dict(growth=grew(m1, m_t),
                neutral=bool(abs(m1 - m_t) <= tol and abs(m2 - m_p) <= tol))


def outcome_class(growth: bool, neutral: bool) -> str:
    """The paper's three outcome classes (its gain/loss/neutral sketch): a neutral
    (bouncing) outcome is 'neutral' even with some mass transfer, else 'gain' on growth,
    'loss' otherwise."""
    return "neutral" if neutral else ("gain" if growth else "loss")


def touches_axis(x: np.ndarray, link: float) -> np.ndarray:
    """Axisymmetric rings whose fragment can contain the axis (r below half a link length),
    the ``on_axis`` mask of :func:`bulk_kinetic_energy`."""
    return x[:, 0] < 0.5 * link


def receding_piece(x, v, m, link: float) -> dict:
    """The two largest bodies of a 3-D state and how the second moves from the first: masses,
    separation, receding speed (along the line between their centres), and how much of the
    kinetic energy in the centre-of-mass frame is fragments moving apart (E_bulk)."""
    masses, ranked = fragment_masses(fragments(x, link), m)
    if len(masses) < 2:
        raise ValueError("the state is one body: no receding piece")
    com = [((x[ranked == k] * m[ranked == k, None]).sum(0) / masses[k],
            (v[ranked == k] * m[ranked == k, None]).sum(0) / masses[k]) for k in (0, 1)]
    dx, dv = com[1][0] - com[0][0], com[1][1] - com[0][1]
    vcm = (v * m[:, None]).sum(0) / m.sum()
    e_kin = 0.5 * float((m * ((v - vcm) ** 2).sum(1)).sum())
    e_bulk = bulk_kinetic_energy(ranked, m, v)
    return dict(n_fragments=int(len(masses)), m1=float(masses[0]), m2=float(masses[1]),
                separation_m=float(np.linalg.norm(dx)),
                receding_speed_ms=float(dv @ dx / np.linalg.norm(dx)),
                E_kin_cm=e_kin, E_bulk=e_bulk, bulk_share=e_bulk / e_kin)


def bulk_kinetic_energy(labels, m, v, on_axis=None):
    """Sum over fragments of 1/2 M_f |V_f - V_cm|^2 (kinetic energy of bulk motion).

    Axisymmetric rings (``on_axis``: per particle, True where the ring touches the axis):
    a fragment that contains the axis moves only along it; a ring fragment off the axis
    stands for pieces flying radially apart, so its mean radial speed counts as bulk
    motion (in 3-D such a ring breaks into fragments).  Totals have no radial part."""
    nf = labels.max() + 1
    M = np.bincount(labels, weights=m, minlength=nf)
    P = np.stack([np.bincount(labels, weights=m * v[:, k], minlength=nf) for k in range(3)], 1)
    vcm = P.sum(axis=0) / M.sum()
    if on_axis is not None:
        vcm[:2] = 0.0
        touches = np.bincount(labels, weights=on_axis.astype(float), minlength=nf) > 0
        P[touches, 0] = 0.0
    V = P / M[:, None] - vcm
    return 0.5 * float((M * (V * V).sum(axis=1)).sum())


def filling_factor_histograms(labels, m, rho, bins=None, rho_s: float = RHO_S,
                              min_particles: int = 1):
    """Number and mass distributions of the fragments' mean filling factor.

    A fragment's filling factor is the simple mean of its particles' phi (as the paper
    averages the largest fragment).  Returns dict(bins, number, mass)."""
    if bins is None:
        bins = np.linspace(0.0, 0.6, 25)
    phi = rho / rho_s
    nf = labels.max() + 1
    cnt = np.bincount(labels, minlength=nf)
    mean_phi = np.bincount(labels, weights=phi, minlength=nf) / np.maximum(cnt, 1)
    M = np.bincount(labels, weights=m, minlength=nf)
    keep = cnt >= min_particles
    number, _ = np.histogram(mean_phi[keep], bins=bins)
    mass, _ = np.histogram(mean_phi[keep], bins=bins, weights=M[keep])
    return dict(bins=np.asarray(bins).tolist(), number=number.tolist(), mass=mass.tolist())


def energy_budget(P, rho_s: float = RHO_S, axisym: bool = False,
                  shear_to_bulk: float = SHEAR_TO_BULK) -> dict:
    """Totals [J]: kinetic (lab), kinetic of the centre of mass, stored elastic, stress work,
    artificial-viscosity heat, and plastic work = stress work - stored elastic.
    ``axisym``: P holds rings (porosph.solvers.axisym); the centre of mass moves along the axis.
    ``shear_to_bulk``: mu/K of the material (a MaterialVariant's, for studies)."""
    m = P.m
    ekin = 0.5 * float((m * (P.v * P.v).sum(axis=1)).sum())
    mom = momentum(P, axisym)[0]
    ecm = 0.5 * float((mom * mom).sum() / m.sum())
    mu = shear_to_bulk * P.k_ref
    e_el = float((m * elastic_energy_density(P.rho, P.rho_ref, P.k_ref, P.s, mu)).sum())
    w_st = float((m * P.u_stress).sum())
    w_av = float((m * P.u_av).sum())
    return dict(kinetic=ekin, kinetic_cm_motion=ecm, elastic=e_el, stress_work=w_st,
                plastic=w_st - e_el, artificial_viscosity=w_av, total=ekin + w_st + w_av,
                n_invalid_reference=int((P.rho_ref <= 0).sum()))


def momentum(P, axisym: bool = False):
    """Linear and angular momentum (about the origin) totals.  For rings (``axisym``) the
    radial momenta cancel around each ring and the angular momentum is zero."""
    lin = (P.m[:, None] * P.v).sum(axis=0)
    if axisym:
        return np.array([0.0, 0.0, lin[2]]), np.zeros(3)
    ang = (P.m[:, None] * np.cross(P.x, P.v)).sum(axis=0)
    return lin, ang


def analyse(P, m_t: float, m_p: float, e_init: float, link: float,
            rho_s: float = RHO_S, axisym: bool = False) -> dict:
    """Full outcome of a collision state: fragment masses, classification, E_diss,
    filling factor of the largest fragment and the fragments' phi histograms."""
    labels = fragments(P.x, link)
    masses, ranked = fragment_masses(labels, P.m)
    m1 = float(masses[0])
    m2 = float(masses[1]) if len(masses) > 1 else 0.0
    phi = P.rho / rho_s
    largest = ranked == 0
    out = dict(m1=m1, m2=m2, m_rest=float(masses[2:].sum()), n_fragments=int(len(masses)),
               phi_largest=float(phi[largest].mean()),
               E_bulk=bulk_kinetic_energy(ranked, P.m, P.v,
                                          touches_axis(P.x, link) if axisym else None))
    out["E_diss"] = e_init - out["E_bulk"]
    out.update(classify(m1, m2, m_t, m_p))
    out["phi_histograms"] = filling_factor_histograms(ranked, P.m, P.rho, rho_s=rho_s)
    return out, ranked


def sphere_mass(radius, phi, rho_s: float = RHO_S):
    """Mass of a homogeneous sphere of filling factor phi [kg]."""
    return 4.0 / 3.0 * np.pi * np.asarray(radius) ** 3 * phi * rho_s


def e_diss_max(m_t, m_p, v):
    """Energy available for dissipation = kinetic energy in the centre-of-mass frame,
    1/2 m_t m_p v^2 / (m_t + m_p) (paper eq. Ediss; perfect sticking dissipates all of it)."""
    return 0.5 * m_t * m_p * np.asarray(v) ** 2 / (m_t + m_p)


def q_proxy(m_t, m_p, v):
    """Catastrophic-disruption proxy Q = 1/2 mu v^2 / (m_p + m_t), mu the reduced mass
    (paper eq. Qproxy, after Stewart & Leinhardt) [J/kg]."""
    mu = m_t * m_p / (m_t + m_p)
    return 0.5 * mu * np.asarray(v) ** 2 / (m_t + m_p)


def combined_radius(R_t, R_p):
    """R_c = (R_t^3 + R_p^3)^(1/3) (paper, after Stewart & Leinhardt)."""
    return (np.asarray(R_t) ** 3 + np.asarray(R_p) ** 3) ** (1.0 / 3.0)
