"""Physics versions: the frozen numerical setting and material model behind each records
directory ``p<version>``.  One setting serves every run of a version; a change that can
alter an outcome is a new version (records of the old one are kept beside it).

* **v2** -- the paper's equations with porosph's own numerics: uncorrected kernel gradients,
  the longitudinal sound speed in the artificial viscosity, Sigma = 0 below phi1, no bound
  of the time step by the approach speed.
* **v3** -- the numerics of the group's code where the paper is silent (chosen from the
  verification tests in tests/test_correction.py and the group's open code, before any
  table row was compared; see the fidelity chapter): the kernel-gradient (tensorial)
  correction in velocity gradient, density rate, stress force and viscosity; the bulk
  sound speed sqrt(K/rho'_0) in the viscosity; Sigma held at Sigma(0.125) below
  phi = 0.125 so stretched material keeps a shear strength; and dt <= 0.3 h / v_approach
  (no pair closes more than 0.3 h in a step before contact).  3-D solvers only: the
  axisymmetric solver has no corrected form.
* **v4** -- v3 with the von Mises return put on the yield surface, S -> sqrt(f) S
  (the radial return, the dt -> 0 limit of the paper's S -> f S, which leaves plastic flow
  below the surface by O(dt)), at the same Courant factor 0.3: chosen from the time-step
  study (replication.timestep; tests/test_timestep.py), where at 10.4 mm the paper's rule
  moves thresholds with the step and the radial return does not beyond the bisection width
  (at 7.8 mm the reference case still moved between 0.3 and 0.2: see the time-step chapter).
* **v5** -- v4 at a Courant factor of 0.2: the largest step at which the time-step study's
  thresholds agree with those at the next smaller step to the bisection width (+-0.25 m/s)
  in every configuration measured -- at 10.4 mm for phi = 15, 25 and 35 % (0.3 and 0.2
  agree there too) and at 7.8 mm for the reference case, where 0.3 does not (17.87 against
  20.87 m/s at 0.2 and at 0.15).  1.3 times v4's steps per run (1.5 times v3's).

``PHYSICS_VERSION`` (v3) is the version the pipeline uses unless told otherwise; the
axisymmetric fast mode, which has no corrected form, runs the newest version it can (v2):
``default_version(geometry)``.
"""
from __future__ import annotations

from .settings import NumericalSettings
from .material import MaterialVariant

#: The default version of sweeps, comparisons and the book (3-D; see default_version).
PHYSICS_VERSION = 3

FROZEN = {
    2: dict(settings={}, material={}),
    3: dict(settings=dict(gradient_correction=True, av_sound="bulk", approach_cfl=0.3),
            material=dict(sigma_floor_phi=0.125)),
    4: dict(settings=dict(gradient_correction=True, av_sound="bulk", approach_cfl=0.3,
                          cfl=0.3),
            material=dict(sigma_floor_phi=0.125, radial_return=True)),
    5: dict(settings=dict(gradient_correction=True, av_sound="bulk", approach_cfl=0.3,
                          cfl=0.2),
            material=dict(sigma_floor_phi=0.125, radial_return=True)),
}


def check_version(version) -> int:
    if isinstance(version, bool) or version not in FROZEN:
        raise ValueError(f"physics_version={version!r} is unknown; valid: {sorted(FROZEN)}")
    return int(version)


def frozen_settings(version: int | None = None, **overrides) -> NumericalSettings:
    """The NumericalSettings of a physics version (default: PHYSICS_VERSION), with study
    ``overrides`` on top (such runs belong under data/study/, never the tier records)."""
    v = check_version(PHYSICS_VERSION if version is None else version)
    return NumericalSettings(**{**FROZEN[v]["settings"], **overrides})


def frozen_material(version: int | None = None, **overrides) -> MaterialVariant:
    """The MaterialVariant of a physics version, with hypothesis ``overrides`` on top."""
    v = check_version(PHYSICS_VERSION if version is None else version)
    return MaterialVariant(**{**FROZEN[v]["material"], **overrides})


def axisym_available(version: int) -> bool:
    """Whether the axisymmetric fast mode can run a version (no gradient correction)."""
    return not frozen_settings(version).gradient_correction


def runs_in(version: int, geometry: str) -> bool:
    """Whether a version has a form in a geometry's solver (the axisymmetric one has no
    gradient correction)."""
    return geometry != "axisym" or axisym_available(version)


def default_version(geometry: str = "3d") -> int:
    """The version a geometry's runs and records use unless told otherwise: PHYSICS_VERSION,
    or, for the axisymmetric fast mode where it has no form, the newest version it runs."""
    if runs_in(PHYSICS_VERSION, geometry):
        return PHYSICS_VERSION
    return max(v for v in FROZEN if runs_in(v, geometry))


def version_of(settings: NumericalSettings, material: MaterialVariant) -> int | None:
    """The newest frozen version whose setting and material are exactly these (None: a
    study setting that no version froze)."""
    got = [v for v in FROZEN if (frozen_settings(v), frozen_material(v)) == (settings, material)]
    return max(got) if got else None


def resolve(settings: NumericalSettings | None, material: MaterialVariant | None,
            physics_version: int | None = None, geometry: str = "3d"):
    """The (settings, material, version) a solver or run uses: what is given explicitly,
    the rest from ``physics_version`` (default: the geometry's, :func:`default_version`).
    The version returned is the frozen one the final pair matches, or ``"custom"`` where
    an explicit setting or material matches none -- never None, so every record says
    which numerics ran."""
    v = default_version(geometry) if physics_version is None else check_version(physics_version)
    if not runs_in(v, geometry):
        raise ValueError(f"physics_version={v} has no form in the {geometry} solver: valid "
                         f"there {[u for u in sorted(FROZEN) if runs_in(u, geometry)]}")
    if settings is not None and not isinstance(settings, NumericalSettings):
        raise TypeError(f"settings is a {type(settings).__name__}, not a NumericalSettings")
    if material is not None and not isinstance(material, MaterialVariant):
        raise TypeError(f"material is a {type(material).__name__}, not a MaterialVariant")
    settings = frozen_settings(v) if settings is None else settings
    material = frozen_material(v) if material is None else material
    if (settings, material) == (frozen_settings(v), frozen_material(v)):
        return settings, material, v
    return settings, material, version_of(settings, material) or "custom"
