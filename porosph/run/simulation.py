"""Run control of collision scenes: a short loop over the named stop rules
(porosph.run.stop_rules), with progress, checks, snapshots, checkpoints and the result record."""
from __future__ import annotations

import bisect
import contextlib
import json
import math
import signal
import threading
import time
from dataclasses import asdict
from pathlib import Path

import numba as nb
import numpy as np

from .. import checks, io, physics
from ..sph import diagnostics as dg
from .checkpoint import checkpoint_lock, load_checkpoint, save_checkpoint_file  # noqa: F401
from ..sph.integrator import NumericalSettings
from ..io import SnapshotWriter, git_commit, provenance
from ..sph.kernels import SUPPORT
from .naming import record_stem, scenario_name  # noqa: F401
from ..scenes import CollisionScene
from ..solvers.contract import solver_class, solver_for
from .stop_rules import DECIDING_STOPS, DecisionRule  # noqa: F401

#: the solver of a scene (porosph.solvers.contract.solver_for; a name here so tests can wrap it)
integrator_for = solver_for


def dry_record(scene: CollisionScene, settings: NumericalSettings) -> dict:
    """The record of a scene before any simulation (``--dry-run``)."""
    return dict(name=scenario_name(scene.params), params=scene.params,
                settings=settings.__dict__.copy(), m_t=scene.m_t, m_p=scene.m_p,
                n_target=scene.n_t, n_projectile=scene.n_p, n_particles=scene.n_t + scene.n_p,
                E_init=scene.e_init, h=settings.h_factor * scene.spacing,
                provenance=provenance(), simulated=False)


class RunInterrupted(KeyboardInterrupt):
    """A checkpointed run stopped by SIGINT or SIGTERM after its current step; raised once
    the checkpoint is written, so the run continues from there when started again."""

    def __init__(self, message: str, signum: int):
        super().__init__(message)
        self.signum = signum


def _defer_signals(active: bool):
    """While ``active`` (and in the main thread): SIGINT and SIGTERM only note the signal,
    so the run loop can stop between steps with a consistent state to save (a step is
    several Python calls; raising inside one would leave half-updated arrays).  A second
    signal interrupts at once, as usual.  Returns the list of noted signals and the
    function that puts the caller's handlers back."""
    got: list[int] = []
    old = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    # None: a handler installed outside Python, which could not be put back
    if (not active or threading.current_thread() is not threading.main_thread()
            or None in old.values()):
        return got, lambda: None

    def note(signum, frame):
        if got:
            raise KeyboardInterrupt
        got.append(signum)

    for sig in old:
        signal.signal(sig, note)

    def restore():
        for sig, handler in old.items():
            signal.signal(sig, handler)
    return got, restore


def check_stop_after_steps(n, checkpointed: bool) -> None:
    """Refuse a pause after ``n`` steps that a run cannot make (None: no such pause): a
    paused run lives on only in its checkpoint."""
    if n is None:
        return
    if not checkpointed:
        raise ValueError("stop_after_steps pauses a run: it needs a checkpoint "
                         "(run_collision: checkpoint_path; run_scenario: checkpoint=True)")
    if int(n) != n or n < 1:
        raise ValueError(f"stop_after_steps must be a whole number >= 1, got {n!r}")


#: the longest physical time a run may ask for [s] (the paper's runs end at 1 s)
T_END_MAX = 10.0


def check_run_options(t_end, check_interval, snapshot_path, snapshot_interval, max_wall_s,
                      link_factor, checkpoint_path, checkpoint_every_s=600.0) -> None:
    """Refuse run options out of range (one line naming the option), before any work."""
    # the paper runs 1 s; longer runs are allowed up to T_END_MAX
    checks.number("t_end", t_end, 0.0, T_END_MAX, lo_open=True, unit="seconds")
    # a check is also made at t_end, so an interval longer than the run is harmless
    checks.positive("check_interval", check_interval, "seconds")
    if snapshot_interval is not None:
        checks.positive("snapshot_interval", snapshot_interval, "seconds")
        if snapshot_path is None:
            raise ValueError("snapshot_interval needs a snapshot path (CLI: --out DIR)")
    if max_wall_s is not None:
        checks.positive("max_wall_s", max_wall_s, "seconds of wall time")
    checks.number("link_factor", link_factor, 0.25, 4.0,
                  unit="linking length in kernel supports 2h")
    checks.positive("checkpoint_every_s", checkpoint_every_s, "seconds")
    if checkpoint_path is not None and snapshot_path is not None:
        raise ValueError("checkpoint_path cannot be combined with snapshot_path")
    if checkpoint_path is not None:
        checks.writable_file("checkpoint_path", checkpoint_path)
    if snapshot_path is not None:
        checks.writable_file("snapshot_path", snapshot_path)


#: the time series a record's ``history`` holds, one value per check
HISTORY_KEYS = ("t", "m1", "m2", "m1_tight", "E_kin_cm", "E_bulk", "E_elastic", "E_plastic",
                "E_av", "dt", "dt_limit", "dt_limit_phi", "dt_limit_regime", "phi_max",
                "f_phi55")

#: names of the solver's regime codes (0 elastic, 1 on the compressive, 2 on the tensile
#: yield surface) in the per-step tally of what set dt
REGIMES = ("elastic", "compressive", "tensile")
#: filling-factor bins of the limiting particle in that tally: [0.30, 0.31), ... [0.60, 0.61)
DT_PHI_EDGES = tuple(round(0.30 + 0.01 * k, 2) for k in range(32))

#: stop reasons after which a checkpoint is written and kept (the run continues from it)
_RESUMABLE = ("wall_limit", "paused", "interrupted")


def new_dt_tally(partial: bool = False) -> dict:
    """An empty per-step tally of what set dt: steps per 'limit/regime' ('signal/elastic',
    'acceleration/compressive', 'approach', ...) and per DT_PHI_EDGES bin of the limiting
    particle's filling factor (below and above the edges in the first and last count);
    ``partial``: the run started counting after its first step."""
    return dict(by_limit={}, phi_edges=list(DT_PHI_EDGES),
                phi_counts=[0] * (len(DT_PHI_EDGES) + 1), partial=partial)


def tally_dt_limit(tally: dict, integ) -> None:
    """Count the step just taken in ``tally`` (new_dt_tally) by what set its dt."""
    kind, k = integ.dt_limit
    if k < 0:
        key = kind
    else:
        key = f"{kind}/{REGIMES[int(integ.regime[k])]}"
        phi = float(integ.P.rho[k] / integ.rho_s)
        tally["phi_counts"][bisect.bisect_right(DT_PHI_EDGES, phi)] += 1
    tally["by_limit"][key] = tally["by_limit"].get(key, 0) + 1


class _Run:
    """One run_collision call: the solver, the run-loop state a checkpoint keeps, and the
    stop rules tested each step (each returns its stop reason or None)."""

    def __init__(self, scene, settings, material, rule, t_end, check_interval,
                 stop_on_fragmentation, early_stop, link_factor, max_wall_s, ckpt,
                 checkpoint_every_s, stop_after_steps, device="cpu"):
        self.scene, self.settings, self.material, self.rule = scene, settings, material, rule
        self.t_end, self.check_interval = t_end, check_interval
        self.stop_on_fragmentation, self.early_stop = stop_on_fragmentation, early_stop
        self.max_wall_s, self.ckpt, self.checkpoint_every_s = max_wall_s, ckpt, checkpoint_every_s
        self.stop_after_steps = stop_after_steps
        self.rec = dry_record(scene, settings)
        self.wall0 = time.perf_counter()
        self.integ = integrator_for(scene, settings, material, device)
        self.link = link_factor * SUPPORT * self.integ.h
        self.tight = rule.tight_link * scene.spacing
        self.S0, self.p0 = self.integ.state()
        self.e0 = self.integ.energy_budget(self.S0)["total"]
        self.lin0, self.ang0 = self.integ.momentum(self.S0)
        # the run-loop state (what a checkpoint keeps besides the solver's arrays)
        self.history = {k: [] for k in HISTORY_KEYS}
        self.decided = dict(t=None, m1=None, wall_s=None)
        self.quiet_since = None
        self.next_check = check_interval
        self.dts, self.updates, self.calls = [], 0, []
        self.dt_steps = new_dt_tally()
        self.writer, self.next_snap, self.snapshot_interval = None, math.inf, None
        self.snapshot_path = None
        self.signals = []

    # -- set-up ---------------------------------------------------------------------
    def open_snapshots(self, path, interval) -> None:
        self.writer, self.snapshot_path = SnapshotWriter(path), path
        self.writer.write(0, 0.0, self.S0, self.p0, np.zeros(self.S0.n, int),
                          self.integ.rho_s)
        self.snapshot_interval = interval
        self.next_snap = interval or math.inf

    def resume(self) -> None:
        """Continue from the checkpoint file, if there is one (refusing another scene's)."""
        self.commit = git_commit() if self.ckpt else None
        if not (self.ckpt and self.ckpt.exists()):
            return
        loop = load_checkpoint(self.ckpt, self.integ)
        same = json.loads(json.dumps(dict(settings=self.rec["settings"],
                                          material=asdict(self.material))))
        # a setting added after the checkpoint was written ran at its default there
        saved = dict(loop)
        saved["settings"] = {**json.loads(json.dumps(asdict(NumericalSettings()))),
                             **loop["settings"]}
        if loop["name"] != self.rec["name"] or {k: saved[k] for k in same} != same:
            raise ValueError(f"checkpoint {self.ckpt} is of {loop['name']} with other settings "
                             f"or material, not of {self.rec['name']}")
        self.history, self.decided = loop["history"], loop["decided"]
        self.quiet_since = loop["quiet_since"]
        # checkpoints written before a series was recorded: unknown for their checks
        for key in HISTORY_KEYS:
            self.history.setdefault(key, [None] * len(self.history["t"]))
        self.next_check, self.dts, self.updates = loop["next_check"], loop["dts"], loop["updates"]
        # a checkpoint written before the per-step tally existed: tally from here on
        self.dt_steps = loop.get("dt_steps") or new_dt_tally(partial=True)
        self.wall0 -= loop["elapsed"]
        # the calls so far (threads change the summation order: same physics, not the bits)
        self.calls = loop["calls"]

    def start_clock(self) -> None:
        # the wall limit counts this call (a continued run's wall_s counts every call)
        self.call0 = time.perf_counter() if self.ckpt else self.wall0
        self.last_ckpt = self.call0
        self.steps_here = 0

    # -- the stop rules (porosph.run.stop_rules.STOP_REASONS), in the order they are tested --
    def reached_t_end(self):
        return "t_end" if self.integ.t >= self.t_end - 1e-12 else None

    def paused(self):
        n = self.stop_after_steps
        return "paused" if n is not None and self.steps_here >= n else None

    def interrupted(self):
        return "interrupted" if self.signals else None

    def advance(self):
        """One step; a non-finite or non-positive dt stops the run ('nan')."""
        integ = self.integ
        dt = integ.step()
        self.steps_here += 1
        self.updates += integ.P.n
        self.dts.append(dt)
        tally_dt_limit(self.dt_steps, integ)
        # the last step may end past t_end: the bar stops at its total
        self.bar.update(max(0.0, min(dt, self.bar.total - self.bar.n)))
        return None if math.isfinite(dt) and dt > 0 else "nan"

    def check(self):
        """At check and snapshot times: the history, snapshot, fragmentation and growth
        decision ('nan', 'fragmented' or, with early_stop, 'decided')."""
        integ = self.integ
        due = integ.t >= self.next_check or integ.t >= self.t_end - 1e-12
        if not (integ.t >= self.next_snap or due):
            return None
        if not np.isfinite(integ.P.x).all() or not np.isfinite(integ.P.v).all():
            return "nan"
        masses, ranked = self.record_check()
        if self.writer and integ.t >= self.next_snap:
            S, p_s = integ.state()
            self.writer.write(integ.steps, integ.t, S, p_s, ranked, integ.rho_s)
            self.next_snap += self.snapshot_interval or math.inf
        while self.next_check <= integ.t:
            self.next_check += self.check_interval
        if self.stop_on_fragmentation and dg.fragmented(masses[0], self.scene.m_t):
            return "fragmented"
        h = self.history
        self.quiet_since, done = self.rule.step(
            self.quiet_since, integ.t, self.rule.kinetic(h, -1), self.scene.e_init,
            h["m1_tight"][-1], self.scene.m_t)
        if self.decided["t"] is None and done:
            self.decided.update(t=integ.t, m1=float(masses[0]),
                                wall_s=time.perf_counter() - self.wall0)
            if self.early_stop:
                return "decided"
        return None

    def over_wall(self):
        """The wall limit of this call; also writes the periodic checkpoint."""
        now = time.perf_counter()
        if self.max_wall_s is not None and now - self.call0 > self.max_wall_s:
            return "wall_limit"
        if self.ckpt and now - self.last_ckpt > self.checkpoint_every_s:
            self.save_checkpoint()
            self.last_ckpt = time.perf_counter()
        return None

    def next_stop(self):
        """Test the stop rules around one step; the first reason that applies, or None."""
        return (self.reached_t_end() or self.paused() or self.interrupted()
                or self.advance() or self.check() or self.over_wall())

    # -- what a check records --------------------------------------------------------
    def record_check(self):
        """Append one check to the history; returns the fragment masses and ranks."""
        integ, h = self.integ, self.history
        P, _ = integ.state()
        masses, ranked = dg.fragment_masses(dg.fragments(P.x, self.link), P.m)
        eb = integ.energy_budget(P)
        h["t"].append(integ.t)
        h["m1"].append(float(masses[0]))
        h["m2"].append(float(masses[1]) if len(masses) > 1 else 0.0)
        tight_masses, _ = dg.fragment_masses(dg.fragments(P.x, self.tight), P.m)
        h["m1_tight"].append(float(tight_masses[0]))
        h["E_kin_cm"].append(eb["kinetic"] - eb["kinetic_cm_motion"])
        # the part of E_kin_cm that is fragments moving apart (Koenig: the rest is motion
        # inside them); a piece receding from a settled body keeps E_kin_cm up for good
        h["E_bulk"].append(integ.bulk_kinetic_energy(ranked, P, self.link))
        h["E_elastic"].append(eb["elastic"])
        h["E_plastic"].append(eb["plastic"])
        h["E_av"].append(eb["artificial_viscosity"])
        h["dt"].append(integ.dt)
        # what set the last step: the limit, and the limiting particle's phi and regime
        # (0 elastic, 1 on the compressive, 2 on the tensile yield surface)
        kind, k = integ.dt_limit
        h["dt_limit"].append(kind)
        h["dt_limit_phi"].append(float(integ.P.rho[k] / integ.rho_s) if k >= 0 else None)
        h["dt_limit_regime"].append(int(integ.regime[k]) if k >= 0 else None)
        # how close the material gets to the compaction limit phi2 = 0.58 (Sigma -> inf):
        # the largest filling factor and the mass fraction above 0.55 (Sigma > 9 kPa)
        phi = P.rho / integ.rho_s
        h["phi_max"].append(float(phi.max()))
        h["f_phi55"].append(float(P.m[phi > 0.55].sum() / P.m.sum()))
        return masses, ranked

    # -- checkpoints and the record ----------------------------------------------------
    def calls_so_far(self):
        return self.calls + [dict(threads=int(nb.get_num_threads()), steps=self.steps_here,
                                  wall_s=time.perf_counter() - self.call0,
                                  git_commit=self.commit)]

    def save_checkpoint(self):
        save_checkpoint_file(self.ckpt, self.integ, dict(
            name=self.rec["name"], settings=self.rec["settings"],
            material=asdict(self.material), history=self.history, decided=self.decided,
            quiet_since=self.quiet_since, next_check=self.next_check, dts=self.dts,
            dt_steps=self.dt_steps,
            updates=self.updates, elapsed=time.perf_counter() - self.wall0,
            calls=self.calls_so_far()))

    def settle_checkpoint(self, stop: str) -> str:
        """Keep the checkpoint of a run that stopped before its end (its reason becomes
        'paused'; a signal raises RunInterrupted once it is written), else remove it."""
        if stop in _RESUMABLE:
            self.save_checkpoint()
            if stop == "interrupted":
                integ = self.integ
                raise RunInterrupted(f"{self.rec['name']} stopped by signal {self.signals[0]} "
                                     f"at t = {integ.t:.4f} s after {integ.steps} steps; its "
                                     f"checkpoint {self.ckpt} continues it", self.signals[0])
            return "paused"
        if self.ckpt.exists():
            self.ckpt.unlink()
        return stop

    def finish(self, stop: str) -> dict:
        """The result record of the run that stopped for ``stop``."""
        integ, scene = self.integ, self.scene
        wall = time.perf_counter() - self.wall0
        P, p_full = integ.state()
        finite = bool(np.isfinite(P.x).all() and np.isfinite(P.v).all())
        if finite:
            out, ranked = integ.analyse(P, scene.m_t, scene.m_p, scene.e_init, self.link)
            if self.writer and self.writer.last_step != integ.steps:
                self.writer.write(integ.steps, integ.t, P, p_full, ranked, integ.rho_s)
        else:
            out = dict(growth=None, neutral=None)
            stop = "nan"
        if stop not in DECIDING_STOPS:
            # paused, wall-limited or broken off: the state is kept, the outcome is not known
            out["growth_at_stop"], out["growth"] = out.get("growth"), None
            out["neutral_at_stop"], out["neutral"] = out.get("neutral"), None
        if self.writer:
            self.writer.close()
        eb = integ.energy_budget(P) if finite else {}
        lin, ang = integ.momentum(P)
        pscale = scene.m_p * scene.v
        rec, dts, decided = self.rec, self.dts, self.decided
        rec.update(out)
        rec.update(
            simulated=True, steps=integ.steps, t_stop=integ.t, stop_reason=stop,
            wall_s=wall, updates_per_s=self.updates / wall if wall > 0 else None,
            dt_min=float(min(dts)) if dts else None, dt_max=float(max(dts)) if dts else None,
            neighbour_builds=integ.nlist.builds, mirror_reflections=integ.reflections,
            dt_steps=self.dt_steps,
            momentum_drift=float(np.linalg.norm(lin - self.lin0) / pscale),
            angular_momentum_drift=float(np.linalg.norm(ang - self.ang0)
                                         / (pscale * scene.R_t)),
            energy_error=float(abs(eb.get("total", math.nan) - self.e0) / scene.e_init),
            energy=dict(eb, E_init=scene.e_init,
                        kinetic_cm_frame=eb.get("kinetic", math.nan)
                        - eb.get("kinetic_cm_motion", math.nan)),
            history=self.history,
            snapshot=str(self.snapshot_path) if self.snapshot_path else None,
            early_stop=bool(self.early_stop), decision_rule=asdict(self.rule),
            t_decided=decided["t"], m1_decided=decided["m1"],
            wall_s_decided=decided["wall_s"])
        if self.ckpt:
            rec["calls"] = self.calls_so_far()  # each part: threads, steps, wall, code commit
        if not self.material.is_paper:
            rec["material"] = asdict(self.material)
        if integ.device != "cpu":
            rec["device"] = integ.device
        return rec


def run_collision(scene: CollisionScene, settings: NumericalSettings | None = None,
                  t_end: float = 1.0, check_interval: float = 0.01,
                  stop_on_fragmentation: bool = True, snapshot_path=None,
                  snapshot_interval: float | None = None, progress: bool = True,
                  max_wall_s: float | None = None, link_factor: float = 1.0,
                  early_stop: bool = False, rule: DecisionRule | None = None,
                  material=None, checkpoint_path=None, checkpoint_every_s: float = 600.0,
                  stop_after_steps: int | None = None, device: str = "cpu",
                  physics_version: int | None = None) -> dict:
    """Simulate a collision and return its result record (a JSON-able dict).

    Stops at ``t_end`` or, with ``stop_on_fragmentation``, as soon as the largest fragment
    is lighter than the initial target (the paper's rule: m1 < m_t).  Fragments are
    friends-of-friends groups with linking length ``link_factor`` x kernel support 2h.
    The growth decision of ``rule`` (:class:`DecisionRule`) is always evaluated and
    recorded (``t_decided``, ``m1_decided``); with ``early_stop`` the run also stops there.
    ``settings`` / ``material``: a NumericalSettings / material.MaterialVariant for a study;
    what is not given is the frozen setting of ``physics_version`` (default: the scene
    geometry's, physics.default_version), and the record's ``physics_version`` says which
    frozen version ran ("custom" for a study setting no version froze).
    Every stop reason is one of porosph.run.stop_rules.STOP_REASONS.  ``device``: 'cpu', or
    'gpu' for the 3-D pair loop on a CUDA GPU (porosph.solvers.gpu).

    ``checkpoint_path`` (3-D and quarter scenes): the run's whole state is written there
    (atomically) every ``checkpoint_every_s`` of wall time and when it stops after ``max_wall_s`` or
    ``stop_after_steps`` of this call (stop_reason 'paused'); a run started with an
    existing checkpoint continues from it bit for bit (wall_s counts every part); the file
    is removed when the run ends.  For runs longer than a session.  SIGINT or SIGTERM (Ctrl-C,
    ``kill``) stops such a run after its current step, writes the checkpoint and raises
    :class:`RunInterrupted`: a killed sweep loses no simulated time."""
    from tqdm import tqdm  # plain: tqdm.auto warns in notebooks without ipywidgets

    from ..scenes import CollisionScene
    if not isinstance(scene, CollisionScene):
        raise TypeError(f"scene is a {type(scene).__name__}, not a scenes.CollisionScene "
                        "(build one with porosph.scenes.collision)")
    settings, material, version = physics.resolve(settings, material, physics_version,
                                                  scene.geometry)
    check_run_options(t_end, check_interval, snapshot_path, snapshot_interval, max_wall_s,
                      link_factor, checkpoint_path, checkpoint_every_s)
    ckpt = Path(checkpoint_path) if checkpoint_path else None
    cls = solver_class(scene.geometry, device)  # an unknown device or geometry: refused here
    if ckpt:  # refuse now, not at the first save ten minutes in
        if not cls.checkpointable:
            raise ValueError(f"checkpoint_path: checkpoints are implemented for 3-D and quarter "
                             f"scenes only, not geometry={scene.geometry!r}")
    check_stop_after_steps(stop_after_steps, ckpt is not None)
    run = _Run(scene, settings, material, rule or DecisionRule(), t_end,
               check_interval, stop_on_fragmentation, early_stop, link_factor, max_wall_s,
               ckpt, checkpoint_every_s, stop_after_steps, device)
    run.rec["physics_version"] = version
    # one run per checkpoint: a second one is refused, not interleaved
    lock = (io.exclusive(checkpoint_lock(ckpt), f"checkpoint {ckpt}") if ckpt
            else contextlib.nullcontext())
    with lock:
        if ckpt:  # what a write killed mid-way left: no live writer while we hold the lock
            for p in ckpt.parent.glob(f".{ckpt.name}.*{io.TEMP_SUFFIX}"):
                p.unlink(missing_ok=True)
        if snapshot_path:
            run.open_snapshots(snapshot_path, snapshot_interval)
        run.resume()
        run.start_clock()
        run.bar = tqdm(total=t_end, initial=min(run.integ.t, t_end), unit="s", desc=run.rec["name"],
                       disable=not progress,
                       bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s [{elapsed}<{remaining}]")
        run.signals, restore_signals = _defer_signals(ckpt is not None)
        try:
            stop = None
            while stop is None:
                stop = run.next_stop()
        finally:
            restore_signals()
            run.bar.close()
        if ckpt:
            stop = run.settle_checkpoint(stop)
        return run.finish(stop)
