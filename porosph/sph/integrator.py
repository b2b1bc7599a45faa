"""Time integration: kick-drift-kick leapfrog with one force evaluation per step.

All rate-driven quantities (v, rho, S, u) are kicked; positions drift.  The rates at the
new positions are evaluated on a *predicted* state (v, rho, S advanced by a full step with
the old rates, then projected onto the yield surface without moving the reference state),
as in SWIFT/Gadget's predicted velocities.  After the second kick the state is *committed*:
the EOS moves reference states of particles that yielded and von Mises scales S.  For
position-only forces this is velocity Verlet (symplectic, 2nd order).

Time step: dt = C h / max_i v_sig,i  (v_sig from the longitudinal elastic speed plus the
artificial-viscosity term), and dt <= 0.25 sqrt(h / max|a|).
"""
from __future__ import annotations

import math
from dataclasses import fields

import numba as nb
import numpy as np

from . import artificial_stress, clock, correction, equations, updates
from .. import physics
from . import diagnostics as dg
from .kernels import SUPPORT, kernel_id, smoothing_lengths
from .kernels import w as w_kernel
from ..material import (RHO_S, MaterialVariant, compressive_strength_slope_from,
                        eos_trial_from, eos_update_from, j2_invariant, strengths_nb,
                        von_mises_factor)
from .neighbours import VerletList
from .step_limits import (ACCELERATION_CFL, approach_speed, step_limits,  # noqa: F401
                          step_limits_variable)
from .particles import Particles
from ..settings import AV_SOUND, NumericalSettings  # noqa: F401  (re-exported)


def set_threads(threads: int) -> None:
    """numba threads for the kernels; a clear error outside numba's pool."""
    top = nb.config.NUMBA_NUM_THREADS
    if not 1 <= threads <= top:
        raise ValueError(f"threads={threads} is outside [1, {top}] (numba's thread pool, "
                         "NUMBA_NUM_THREADS)")
    nb.set_num_threads(threads)


@nb.njit(cache=True, inline="always")
def _signal_modulus(phi, p, k_ref, sigma_paper, sigma_eos):
    # Bulk stiffness for the signal speed: the elastic line's K, or, for a particle on the
    # compressive yield surface, its tangent phi Sigma'(phi) if larger (it is, close to
    # phi2).  Elastic particles never feel the yield surface's steep end.
    if p < sigma_eos:
        return k_ref
    kp = phi * compressive_strength_slope_from(phi, sigma_paper)
    return k_ref if k_ref > kp else kp


@nb.njit(parallel=True, cache=True)
def _project(x, v, m, rho, rho_ref, k_ref, s_in, rho_s, s_out, mu, D, csig, sigma_factor,
             shear_to_bulk, shear_factor, radial_return, sigma_floor_phi, av_bulk):
    """Pressure and yielded deviator of a (predicted) state, reference state untouched;
    packs everything the pair loop reads about particle j into row j of D.  ``csig``: the
    longitudinal signal speed (time step); the sound speed packed for the artificial
    viscosity is the same, or with ``av_bulk`` the bulk speed sqrt(K/rho'_0) of the
    particle's elastic line."""
    for i in nb.prange(rho.shape[0]):
        r = rho[i]
        phi = r / rho_s
        sig, sig_eos, t, y = strengths_nb(phi, sigma_factor, shear_factor, sigma_floor_phi)
        p = eos_trial_from(r, rho_ref[i], k_ref[i], sig_eos, t)
        f = von_mises_factor(j2_invariant(s_in[i]), y, radial_return)
        for q in range(6):
            s_out[i, q] = f * s_in[i, q]
        mu[i] = shear_to_bulk * k_ref[i]
        c = math.sqrt((_signal_modulus(phi, p, k_ref[i], sig, sig_eos)
                       + 4.0 / 3.0 * mu[i]) / r)
        csig[i] = c
        if av_bulk:
            c = math.sqrt(k_ref[i] / rho_ref[i])
        equations.pack_row(D, i, x, v, m, rho, p, s_out, c)


@nb.njit(parallel=True, cache=True)
def _commit(rho, rho_ref, k_ref, s, rho_s, p, regime, sigma_factor, shear_factor,
            radial_return, tension_update, yield_modulus, sigma_floor_phi):
    """Irreversible plasticity: EOS reference-state update and von Mises scaling."""
    for i in nb.prange(rho.shape[0]):
        # the strengths at the committed density, once (they serve the EOS and von Mises)
        _, sig_eos, t, y = strengths_nb(rho[i] / rho_s, sigma_factor, shear_factor,
                                        sigma_floor_phi)
        p[i], rho_ref[i], k_ref[i], regime[i] = eos_update_from(
            rho[i], rho_ref[i], k_ref[i], rho_s, sig_eos, t, tension_update, yield_modulus)
        f = von_mises_factor(j2_invariant(s[i]), y, radial_return)
        if f < 1.0:
            for q in range(6):
                s[i, q] *= f


class Integrator:
    """Advances :class:`Particles` in time.  ``spacing`` sets h = h_factor * spacing.
    ``settings`` / ``material`` not given: the frozen ones of ``physics_version`` (default:
    the geometry's, physics.default_version); ``physics_version`` after set-up: the frozen
    version they are, or "custom"."""

    geometry = "3d"  #: the scene geometry this solver runs (physics.default_version)

    def __init__(self, particles: Particles, spacing: float,
                 settings: NumericalSettings | None = None, rho_s: float = RHO_S,
                 pairs: str = "half", material: MaterialVariant | None = None,
                 physics_version: int | None = None):
        from .. import checks
        if not isinstance(particles, Particles):
            raise TypeError(f"particles is a {type(particles).__name__}, not a "
                            "particles.Particles")
        checks.positive("spacing", spacing, "lattice spacing, metres")
        checks.positive("rho_s", rho_s, "matrix density, kg/m^3")
        self.P = particles
        self.settings, self.material, self.physics_version = physics.resolve(
            settings, material, physics_version, self.geometry)
        if self.settings.integrator == "heun" and self.geometry not in ("3d", "quarter"):
            raise ValueError(f"integrator='heun' runs in the full 3-D and quarter solvers "
                             f"only, not in {type(self).__name__}")
        if self.settings.correction_lag and (
                self.geometry != "3d" or pairs != "half" or self.device != "cpu"
                or type(self)._maybe_rebuild is not Integrator._maybe_rebuild):
            raise ValueError(f"correction_lag=True runs in the full 3-D CPU solver with "
                             f"pairs='half' only, not in {type(self).__name__} with "
                             f"pairs={pairs!r}")
        if self.settings.variable_h and (self.geometry not in ("3d", "quarter")
                                         or pairs != "half" or self.device != "cpu"):
            raise ValueError(f"variable_h=True runs in the 3-D and quarter CPU solvers with "
                             f"pairs='half' only, not in {type(self).__name__} with "
                             f"pairs={pairs!r}")
        if self.settings.pack_float32 and (self.geometry == "axisym" or self.device != "cpu"):
            raise ValueError(f"pack_float32=True runs in the 3-D and quarter CPU solvers "
                             f"only, not in {type(self).__name__}")
        self.h = self.settings.h_factor * float(spacing)
        self.kind = kernel_id(self.settings.kernel)
        self.rho_s = float(rho_s)
        if pairs not in ("half", "full"):
            raise ValueError(f"pairs={pairs!r} must be 'half' (each pair once) or 'full'")
        self.pairs = pairs
        self.nlist = VerletList(SUPPORT * self.h, self.settings.skin, half=pairs == "half")
        n = particles.n
        self._nchunk = 0  # per-thread accumulation buffers: sized in _evaluate
        self._buf = None
        self._bounds = None
        self.acc = np.zeros((n, 3))
        self.drho = np.zeros(n)
        self.ds = np.zeros((n, 6))
        self.dus = np.zeros(n)
        self.dua = np.zeros(n)
        self.vsig = np.zeros(n)
        self.p = np.zeros(n)
        self.regime = np.zeros(n, np.int64)
        self._v_p = np.zeros((n, 3))
        self._rho_p = np.zeros(n)
        self._s_p = np.zeros((n, 6))
        self._s_y = np.zeros((n, 6))
        self._mu = np.zeros(n)
        self._D = np.zeros((n, equations.PACK_WIDTH),
                           np.float32 if self.settings.pack_float32 else np.float64)
        self.csig = np.zeros(n)  # longitudinal signal speed (time step)
        # kernel-gradient correction matrices (symmetric, xx yy zz xy xz yz); unused rows
        # when the correction is off
        self._C = np.zeros((n if self.settings.gradient_correction else 1, 6))
        # per-particle smoothing lengths (NumericalSettings.variable_h; None when off: the
        # pair loops then compile their one-h form) and the particle volume of the start
        # lattice they are measured against
        self._hv = np.zeros(n) if self.settings.variable_h else None
        self._v0 = float(np.median(particles.m / particles.rho))
        # correction_lag: the matrices this evaluation sums for the next; until a first
        # evaluation has summed them, C is computed by its own pass
        self._C_next = np.zeros((n, 6)) if self.settings.correction_lag else None
        self._lag_ready = False
        self._all_rows = np.ones(n, np.bool_)  # the full pair loop evaluates every row
        self._R = np.zeros((n, 6)) if self.settings.artificial_stress > 0 else None
        # kernel at the mean particle spacing: the reference of the artificial-stress weight
        self._w_dp = w_kernel(float(spacing), self.h, self.kind)
        self.t = 0.0
        self.steps = 0
        self.dt = 0.0
        self.dt_limit = ("signal", 0)
        self._commit_state()
        self._maybe_rebuild()
        self._evaluate(self.P.v, self.P.rho, self.P.s)

    # -- pieces ---------------------------------------------------------------------
    def project_state(self, v, rho, s, m=None):
        """Pressures, yielded deviators (self._s_y), shear moduli and the packed rows D of
        a (predicted) state: what every pair loop reads.  ``m``: the masses the pair loop
        weighs with (the axisymmetric solver's planar ones), default the particles'."""
        P, mat = self.P, self.material
        _project(P.x, v, P.m if m is None else m, rho, P.rho_ref, P.k_ref, s, self.rho_s,
                 self._s_y, self._mu, self._D, self.csig, mat.sigma_factor,
                 mat.shear_to_bulk, mat.shear_factor, mat.radial_return, mat.sigma_floor_phi,
                 self.settings.av_sound == "bulk")

    def _commit_state(self):
        """Commit plasticity of the current state (EOS reference states, von Mises)."""
        P, mat = self.P, self.material
        _commit(P.rho, P.rho_ref, P.k_ref, P.s, self.rho_s, self.p, self.regime,
                mat.sigma_factor, mat.shear_factor, mat.radial_return, mat.tension_update,
                mat.yield_modulus, mat.sigma_floor_phi)

    def _maybe_rebuild(self, reflect: bool = True):
        """Rebuild the list if a particle moved too far (``reflect``: see GhostIntegrator)."""
        if self.nlist.needs_rebuild(self.P.x):
            order = self.nlist.rebuild(self.P.x)
            self._bounds = None
            self._apply_order(order)

    def _apply_order(self, order):
        """Re-sort the particles and every per-particle rate by ``order`` (a rebuild's
        permutation); the limiting particle of dt_limit keeps its identity."""
        self.P.permute(order)
        for name in self._RATES + self._carried + (("_C",) if self._lag_ready else ()):
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[order]))
        kind, k = self.dt_limit
        if k >= 0:
            self.dt_limit = (kind, int(np.flatnonzero(order == k)[0]))

    def _evaluate(self, v, rho, s):
        """Rates at the current positions for the given (predicted) v, rho, S."""
        st = self.settings
        self.project_state(v, rho, s)
        if st.variable_h:
            smoothing_lengths(self.P.m, rho, self.h, self._v0, self._hv)
        corrected = st.gradient_correction
        if self.pairs == "full":
            if corrected:
                correction.correction_full(self._D, self.nlist.offsets, self.nlist.indices,
                                          self.h, self.kind, self._all_rows, self._C,
                                          st.balsara)
            equations.rates(self._D, self._s_y, self._mu, self.csig, self._C, corrected,
                            self.nlist.offsets, self.nlist.indices, self.h, self.kind,
                            st.alpha, st.beta, st.av_length, self.acc, self.drho, self.ds,
                            self.dus,
                            self.dua, self.vsig, self._all_rows)
            self._artificial_stress()
            return
        nchunk = max(1, nb.get_num_threads())
        if nchunk != self._nchunk:
            self._nchunk = nchunk
            width = equations.BUF_WIDTH_LAG if st.correction_lag else equations.BUF_WIDTH
            self._buf = np.zeros((nchunk, self.P.n, width))
            self._bounds = None
        if self._bounds is None:
            self._bounds = equations.chunk_bounds(self.nlist.offsets, nchunk)
            self._reach = equations.chunk_reach(self.nlist.offsets, self.nlist.indices,
                                                self._bounds)
        if corrected and not (st.correction_lag and self._lag_ready):
            correction.correction_half(self._D, self.nlist.offsets, self.nlist.indices,
                                      self._bounds, self._reach, self.h, self.kind,
                                      self._buf, self._C, st.balsara, self._hv)
        equations.rates_half(*self._rates_half_args())
        if st.correction_lag:  # this evaluation's matrices serve the next
            self._C, self._C_next = self._C_next, self._C
            self._lag_ready = True
        self._artificial_stress()

    def _rates_half_args(self, D=None, out=None, buf=None) -> tuple:
        """The arguments of equations.rates_half for the packed state: ``D`` (default the
        packed rows), ``out`` (acc, drho, ds, du_stress, du_av, vsig; default the solver's)
        and ``buf`` (the per-thread buffers) replace the solver's own where given, as the
        benchmarks do.  Needs the chunk bounds of a first half-list evaluation."""
        st = self.settings
        out = (self.acc, self.drho, self.ds, self.dus, self.dua, self.vsig) if out is None else out
        return (self._D if D is None else D, self._s_y, self._mu, self.csig, self._C,
                st.gradient_correction, self.nlist.offsets, self.nlist.indices, self._bounds,
                self._reach, self.h, self.kind, st.alpha, st.beta, st.av_length,
                self._buf if buf is None else buf, *out, self._hv, self._C_next)

    def _artificial_stress(self):
        """Monaghan's artificial stress (only when settings.artificial_stress > 0)."""
        eps = self.settings.artificial_stress
        if not eps > 0:
            return
        artificial_stress.artificial_stress_tensors(self._D, eps, self._R)
        artificial_stress.artificial_stress_forces(self._D, self._R, self.nlist.offsets,
                                           self.nlist.indices, self.h, self.kind, self._w_dp,
                                           self.pairs == "half", self.acc, self.dua)

    # -- whole-body measures (porosph.solvers.contract.Solver) ---------------------------------
    #: particles are 3-D points; the axisymmetric solver's are rings
    rings = False
    #: where the pair loop runs (porosph.solvers.gpu.GpuIntegrator: 'gpu')
    device = "cpu"

    def energy_budget(self, P) -> dict:
        """Energy split of a whole-body state (``state()``), with this run's material."""
        return dg.energy_budget(P, axisym=self.rings,
                                shear_to_bulk=self.material.shear_to_bulk)

    def momentum(self, P):
        """(linear, angular) momentum of a whole-body state."""
        return dg.momentum(P, axisym=self.rings)

    def analyse(self, P, m_t: float, m_p: float, e_init: float, link: float):
        """Outcome record and fragment ranks of a whole-body state (diagnostics.analyse)."""
        return dg.analyse(P, m_t, m_p, e_init, link, rho_s=self.rho_s, axisym=self.rings)

    def bulk_kinetic_energy(self, ranked, P, link: float) -> float:
        """Kinetic energy of the fragments moving apart (rings on the axis form one body)."""
        return dg.bulk_kinetic_energy(ranked, P.m, P.v,
                                      dg.touches_axis(P.x, link) if self.rings else None)

    # -- checkpoints ----------------------------------------------------------------
    _RATES = ("acc", "drho", "ds", "dus", "dua", "vsig", "p", "regime")
    #: arrays a step holds across a rebuild besides the rates (Heun's start of step)
    _carried: tuple = ()
    #: a symmetry solver's mirror planes x[axis] = 0 and the particles put back across them
    mirror_axes: tuple = ()
    reflections: int = 0
    _HEUN = ("_h_x", "_h_v", "_h_rho", "_h_s", "_h_us", "_h_ua",
             "_h_acc", "_h_drho", "_h_ds", "_h_dus", "_h_dua")
    #: the state below is all a step reads; solvers with more (ghost lists) set False
    checkpointable = True

    def require_checkpointable(self) -> None:
        """Refuse (ValueError) where checkpoint_state would not hold the whole state."""
        if not self.checkpointable:
            raise ValueError(f"checkpoints are implemented for 3-D and quarter scenes only, "
                             f"not {type(self).__name__}")

    def checkpoint_state(self) -> dict:
        """Everything the next step reads, as plain arrays: the particles, the rates of the
        last evaluation (the next half kick uses them), the positions at the last list build
        and the clock.  :meth:`restore_state` continues bit for bit."""
        self.require_checkpointable()
        d = {f"P_{f.name}": getattr(self.P, f.name) for f in fields(self.P)}
        d.update({k: getattr(self, k) for k in self._RATES})
        d["x_built"] = self.nlist.x_built
        d["clock"] = clock.pack(self.t, self.steps, self.dt, self.nlist.builds,
                                self.reflections)
        if self._lag_ready:  # correction_lag: the matrices the next evaluation uses
            d["C_lagged"] = self._C
        return d

    def _restore_arrays(self, d) -> None:
        """The particles and rates of a checkpoint (refused for another particle count)."""
        self.require_checkpointable()
        if d["P_x"].shape != self.P.x.shape:
            raise ValueError(f"checkpoint of {d['P_x'].shape[0]} particles, scene has "
                             f"{self.P.n}")
        for f in fields(self.P):
            setattr(self.P, f.name, np.ascontiguousarray(d[f"P_{f.name}"]))
        for k in self._RATES:
            setattr(self, k, np.ascontiguousarray(d[k]))

    def _restore_clock(self, d) -> None:
        c = clock.unpack(d["clock"])
        self.t, self.steps, self.dt, self.nlist.builds = c["t"], c["steps"], c["dt"], c["builds"]
        n = c["reflections"]  # unknown in a mirror solver's old checkpoint, else 0 or the count
        self.reflections = n if n is not None else (None if self.mirror_axes else 0)

    def restore_state(self, d) -> None:
        """Continue from :meth:`checkpoint_state` (the same scene and settings)."""
        self._restore_arrays(d)
        self._lag_ready = self.settings.correction_lag and "C_lagged" in d
        if self._lag_ready:
            self._C = np.ascontiguousarray(d["C_lagged"])
        # the list of the last build: its positions are cell-sorted in the current order,
        # so the rebuild's permutation is the identity and the list is the same -- unless
        # the checkpoint was written with another cell ordering (neighbours.CURVES): then
        # the state is permuted as at any rebuild (the same physics, other summation order)
        order = self.nlist.rebuild(np.ascontiguousarray(d["x_built"]))
        if not np.array_equal(order, np.arange(self.P.n)):
            self._apply_order(order)
        self._bounds = None
        self._restore_clock(d)

    def state(self):
        """(particles, pressures) of the whole body, for analysis and snapshots (symmetry
        solvers rebuild it from the simulated part)."""
        return self.P, self.p

    def timestep(self) -> float:
        """The next dt; ``self.dt_limit`` = (limit, particle index) says what set it."""
        st = self.settings
        if st.variable_h:  # each particle's limits with its own h (of the committed state)
            smoothing_lengths(self.P.m, self.P.rho, self.h, self._v0, self._hv)
            t_sig, t_acc, iv, ia = step_limits_variable(self.vsig, self.acc, self._hv)
            dt = st.cfl * t_sig
            self.dt_limit = ("signal", int(iv))
            if ACCELERATION_CFL * t_acc < dt:
                dt = ACCELERATION_CFL * t_acc
                self.dt_limit = ("acceleration", int(ia))
        else:
            vmax, a2max, iv, ia = step_limits(self.vsig, self.acc)
            dt = st.cfl * self.h / vmax
            self.dt_limit = ("signal", int(iv))
            amax = math.sqrt(a2max)
            if amax > 0.0 and ACCELERATION_CFL * math.sqrt(self.h / amax) < dt:
                dt = ACCELERATION_CFL * math.sqrt(self.h / amax)
                self.dt_limit = ("acceleration", int(ia))
        if st.approach_cfl > 0.0:
            va = approach_speed(self.P.v)
            if va > 0.0 and st.approach_cfl * self.h / va < dt:
                dt = st.approach_cfl * self.h / va
                self.dt_limit = ("approach", -1)
        return dt

    def step(self, dt: float | None = None) -> float:
        """One step of the setting's integrator (KDK leapfrog, or Heun); returns the dt."""
        dt = self.timestep() if dt is None else float(dt)
        if self.settings.integrator == "heun":
            return self._step_heun(dt)
        P = self.P
        half = 0.5 * dt
        updates.kick(P.v, self.acc, P.rho, self.drho, P.s, self.ds, P.u_stress, self.dus,
                     P.u_av, self.dua, half)
        updates.drift(P.x, P.v, dt)
        self._maybe_rebuild()
        P = self.P
        updates.predict(P.v, self.acc, P.rho, self.drho, P.s, self.ds, half,
                        self._v_p, self._rho_p, self._s_p)
        self._evaluate(self._v_p, self._rho_p, self._s_p)
        updates.kick(P.v, self.acc, P.rho, self.drho, P.s, self.ds, P.u_stress, self.dus,
                     P.u_av, self.dua, half)
        self._commit_state()
        self.t += dt
        self.steps += 1
        self.dt = dt
        return dt

    def _step_heun(self, dt: float) -> float:
        """Heun's RK2: rates f0 at the committed state y0, an Euler predictor
        y* = y0 + dt f0 (positions with v0), rates f* there, and y1 = y0 + dt (f0 + f*)/2;
        then plasticity is committed as after a leapfrog step.  Two evaluations per step."""
        P = self.P
        self._evaluate(P.v, P.rho, P.s)
        for name, a in zip(self._HEUN, (P.x, P.v, P.rho, P.s, P.u_stress, P.u_av, self.acc,
                                        self.drho, self.ds, self.dus, self.dua)):
            setattr(self, name, a.copy())
        self._carried = self._HEUN  # permuted with the particles if the list is rebuilt
        try:
            updates.drift(P.x, P.v, dt)
            updates.kick(P.v, self.acc, P.rho, self.drho, P.s, self.ds, P.u_stress, self.dus,
                         P.u_av, self.dua, dt)
            self._maybe_rebuild(reflect=False)  # y* and y0 stay on the same side
            P = self.P
            self._evaluate(P.v, P.rho, P.s)
            updates.heun_combine(self._h_x, self._h_v, self._h_rho, self._h_s, self._h_us,
                                 self._h_ua, self._h_acc, self._h_drho, self._h_ds, self._h_dus,
                                 self._h_dua, P.v, self.acc, self.drho, self.ds, self.dus,
                                 self.dua, dt, P.x, P.v, P.rho, P.s, P.u_stress, P.u_av)
        finally:
            self._carried = ()
            for name in self._HEUN:
                setattr(self, name, None)
        self._maybe_rebuild()
        self._commit_state()
        self.t += dt
        self.steps += 1
        self.dt = dt
        return dt
