"""The numerical setting of a run: choices the paper does not state (kernel, smoothing
length, artificial viscosity, time step, corrections).  The dataclass holds no physics
version; porosph.physics names the frozen settings, and every solver defaults to the
frozen setting of the default version (physics.resolve)."""
from __future__ import annotations

from dataclasses import dataclass
from numbers import Real

#: the SPH kernels a setting may name (porosph.sph.kernels implements them)
KERNEL_NAMES = ("cubic", "wendland")

AV_SOUND = ("longitudinal", "bulk")

#: the time integrators a setting may name: kick-drift-kick leapfrog (one force evaluation
#: per step) or Heun's second-order Runge-Kutta (two)
INTEGRATORS = ("kdk", "heun")


@dataclass(frozen=True)
class NumericalSettings:
    """Numerical choices (not physics).  The field defaults are physics v2's, the base that
    porosph.physics.FROZEN builds each version on: use ``physics.frozen_settings(version)``
    for a version's setting.

    h_factor: smoothing length over lattice spacing; kernel: 'cubic' | 'wendland';
    alpha, beta: Monaghan artificial viscosity; cfl: Courant factor on the signal speed;
    skin: Verlet-list skin as a fraction of the kernel support; artificial_stress: epsilon of
    Monaghan's (2000) artificial stress against the tensile instability (0 = off, the frozen
    setting; 3-D solver only; a study option, see the performance chapter); approach_cfl:
    C of dt <= C h / v_approach, v_approach the largest relative speed of any two
    particles (bounded by the spread of the velocities), so that no pair closes more than
    C h in a step -- before contact the signal speed knows nothing of the approaching body
    (0 = off); gradient_correction: the kernel-gradient (tensorial) correction, see
    correction.correction_half; av_sound: the sound speed in the artificial viscosity,
    'longitudinal' sqrt((K_sig + 4 mu/3)/rho) as in the time step or 'bulk' sqrt(K/rho'_0)
    (the group code's for the Sirono EOS); av_length: the length l in the viscosity's
    mu_ij = l v.r/(r^2 + 0.01 l^2) in units of h (1: Monaghan's, the frozen setting; 2: the
    kernel support, the group code's convention for the cubic spline); balsara: scale the
    artificial viscosity of each pair by the mean of Balsara's (1995) factors
    |div v|/(|div v| + |curl v| + 1e-4 c/h), which suppress it in shear (a study option;
    needs gradient_correction, whose pass computes the factors); integrator: 'kdk' (the
    frozen leapfrog) or 'heun' (second-order Runge-Kutta, two evaluations per step, as the
    group code's RK2 without its error control; a study option, 3-D and quarter solvers);
    variable_h: each particle's smoothing length follows its volume,
    h_i = h min(1, (V_i/V_0)^(1/3)) with V_i = m_i/rho_i and V_0 the particle volume of the
    start lattice, so compacted material keeps its neighbour number; pairs use the mean
    h_ij = (h_i + h_j)/2, and h never exceeds the set h, so the neighbour list stays valid
    (a study option, 3-D and quarter solvers with the half pair list only); correction_lag: the
    kernel-gradient correction matrices C_i of one evaluation are summed in its pair loop
    and used by the next (one pair pass instead of two; C_i is then one evaluation old, and
    computed fresh at the start and after a restore without them); needs
    gradient_correction, not balsara (a speed candidate; full 3-D solver, half list);
    pack_float32: the packed rows every neighbour reads (positions, velocities, stresses,
    density; equations.pack_row) stored in float32, so the pair passes gather half the
    bytes and compute in float32 where both operands are; the state and every sum stay
    float64 (a speed candidate; 3-D and quarter CPU solvers)."""

    h_factor: float = 1.2
    kernel: str = "cubic"
    alpha: float = 1.0
    beta: float = 2.0
    cfl: float = 0.3
    skin: float = 0.1
    artificial_stress: float = 0.0
    approach_cfl: float = 0.0
    gradient_correction: bool = False
    av_sound: str = "longitudinal"
    av_length: float = 1.0
    balsara: bool = False
    integrator: str = "kdk"
    variable_h: bool = False
    correction_lag: bool = False
    pack_float32: bool = False

    def __post_init__(self):
        if self.kernel not in KERNEL_NAMES:
            raise ValueError(f"kernel={self.kernel!r} is unknown; valid: {sorted(KERNEL_NAMES)}")
        if not isinstance(self.gradient_correction, bool):
            raise ValueError(f"gradient_correction={self.gradient_correction!r} must be "
                             "True or False")
        if not isinstance(self.balsara, bool):
            raise ValueError(f"balsara={self.balsara!r} must be True or False")
        if self.balsara and not self.gradient_correction:
            raise ValueError("balsara=True needs gradient_correction=True (the correction "
                             "pass computes the Balsara factors)")
        if not isinstance(self.variable_h, bool):
            raise ValueError(f"variable_h={self.variable_h!r} must be True or False")
        if not isinstance(self.pack_float32, bool):
            raise ValueError(f"pack_float32={self.pack_float32!r} must be True or False")
        if not isinstance(self.correction_lag, bool):
            raise ValueError(f"correction_lag={self.correction_lag!r} must be True or False")
        if self.correction_lag and (not self.gradient_correction or self.balsara):
            raise ValueError("correction_lag=True needs gradient_correction=True and "
                             "balsara=False (the lagged sums are the correction's only)")
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator={self.integrator!r} is unknown; valid: "
                             f"{list(INTEGRATORS)}")
        if self.av_sound not in AV_SOUND:
            raise ValueError(f"av_sound={self.av_sound!r} is unknown; valid: {list(AV_SOUND)}")
        for name, lo, hi in (("h_factor", 0.8, 3.0), ("alpha", 0.0, 10.0),
                             ("beta", 0.0, 20.0), ("cfl", 1e-3, 1.0), ("skin", 0.0, 1.0),
                             ("artificial_stress", 0.0, 1.0), ("approach_cfl", 0.0, 1.0),
                             ("av_length", 0.5, 4.0)):
            val = getattr(self, name)
            if isinstance(val, bool) or not isinstance(val, Real):
                raise TypeError(f"{name}={val!r} must be a number in [{lo}, {hi}]")
            if not (lo <= val <= hi):
                raise ValueError(f"{name}={val!r} is outside its valid range [{lo}, {hi}]")
            object.__setattr__(self, name, float(val))
        if self.variable_h and self.artificial_stress > 0:
            raise ValueError("variable_h=True cannot be combined with artificial_stress > 0 "
                             "(its pair loop uses one smoothing length)")
