"""Resolution tiers: lattice spacings as multiples of the paper's 2.6 mm, in 3-D, the
axisymmetric fast mode and quarter symmetry."""
from __future__ import annotations

from ..physics import check_version, default_version
from ..scenes import GEOMETRIES as _SCENE_GEOMETRIES

PAPER_SPACING_MM = 2.6


#: Resolution tiers, named by their lattice spacing as a multiple of the paper's 2.6 mm:
#: x<k> in 3-D, a<k> in the axisymmetric fast mode (porosph.solvers.axisym; rings in (r, z)),
#: q<k> the quarter-symmetry 3-D runs of the axis-centred lattice (porosph.solvers.symmetry).
TIERS = {"x4": 4.0, "x3": 3.0, "x2": 2.0, "x1.5": 1.5, "x1": 1.0,
         "a4": 4.0, "a3": 3.0, "a2": 2.0, "a1.5": 1.5, "a1": 1.0, "a0.5": 0.5,
         "q4": 4.0, "q3": 3.0, "q2": 2.0, "q1.5": 1.5, "q1": 1.0}


TIER_ALIASES = {"ci": "x4", "book": "x2", "paper": "x1", "axisym": "a1"}


#: the tier-name prefix of each scene geometry (porosph.scenes.GEOMETRIES)
GEOMETRIES = dict(zip(_SCENE_GEOMETRIES, ("x", "a", "q")))


def tier_name(tier: str) -> str:
    t = TIER_ALIASES.get(tier, tier)
    if t not in TIERS:
        raise ValueError(f"tier={tier!r} is unknown; valid: {sorted(TIERS)} or aliases "
                         f"{sorted(TIER_ALIASES)}")
    return t


def tier_geometry(tier: str) -> str:
    """'3d', 'axisym' (tiers a<k>) or 'quarter' (tiers q<k>)."""
    return {v: k for k, v in GEOMETRIES.items()}[tier_name(tier)[0]]


def tier_anchor(tier: str) -> str:
    """The lattice anchor a tier's thresholds are read on: a quarter tier's axis-centred
    lattice (the only one it runs), else the paper's corner lattice."""
    return "centred" if tier_geometry(tier) == "quarter" else "corner"


def tier_for(tier: str, geometry: str | None = None) -> str:
    """The tier of the same spacing in another geometry ('x4', 'axisym' -> 'a4')."""
    t = tier_name(tier)
    if geometry is None:
        return t
    if geometry not in GEOMETRIES:
        raise ValueError(f"geometry={geometry!r} is unknown; valid: {sorted(GEOMETRIES)}")
    return tier_name(GEOMETRIES[geometry] + t[1:])


def tier_spacing(tier: str) -> float:
    """Lattice spacing [m] of a tier."""
    return TIERS[tier_name(tier)] * PAPER_SPACING_MM / 1000.0


def tier_version(tier: str, physics_version: int | None = None) -> int:
    """The physics version of a tier's runs and records: ``physics_version`` if given, else
    the default of the tier's geometry (porosph.physics.default_version)."""
    if physics_version is not None:
        return check_version(physics_version)
    return default_version(tier_geometry(tier))


def tier_scenario(sc, tier: str):
    """The scenario (replication.Scenario) as a tier runs it: a quarter tier simulates only
    the mirror-symmetric axis-centred lattice, so a scenario on the paper's default lattice
    (cubic, corner-anchored, unrotated, no jitter) becomes its axis-centred twin there; any
    other scenario is returned as it is (and a quarter tier refuses it)."""
    from dataclasses import replace
    if (tier_geometry(tier) != "quarter" or sc.anchor != "corner" or sc.lattice != "cubic"
            or sc.rotate_target or sc.rotate_projectile or sc.jitter):
        return sc
    return replace(sc, anchor="centred")
