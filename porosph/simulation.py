"""Run control for collision scenes: stop rules, progress, snapshots, result records."""
from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import threading
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numba as nb
import numpy as np

from . import diagnostics as dg
from .integrator import Integrator, NumericalSettings
from .material import MaterialVariant
from . import checks, io
from .io import SnapshotWriter, git_commit, provenance
from .kernels import SUPPORT
from .scenes import CollisionScene


def scenario_name(params: dict) -> str:
    """Paper-style name, e.g. '10cm-6cm-35%-12.5m/s' (file-safe variant in record_stem)."""
    def g(x):
        return f"{x:g}"
    return (f"{g(params['R_t'] * 100)}cm-{g(params['R_p'] * 100)}cm-"
            f"{g(round(params['phi'] * 100, 6))}%-{g(params['v'])}m/s")


def record_stem(params: dict) -> str:
    s = scenario_name(params).replace("%", "pc").replace("/", "")
    extra = []
    if params.get("lattice", "cubic") != "cubic":
        extra.append(params["lattice"])
    if params.get("anchor", "corner") != "corner":
        extra.append(params["anchor"])
    if params.get("rotate_target"):
        extra.append(f"rt{params['rotate_target']:g}")
    if params.get("rotate_projectile"):
        extra.append(f"rp{params['rotate_projectile']:g}")
    if params.get("jitter"):
        extra.append(f"j{params['jitter']:g}")
    if params.get("geometry", "3d") != "3d":
        extra.append(params["geometry"])
    return "_".join([s, f"d{params['spacing'] * 1000:g}mm"] + extra)


@dataclass(frozen=True)
class DecisionRule:
    """When a run that has not fragmented is decided as growth (early termination).

    Growth is decided once, at every check during the last ``hold`` seconds, (1) the kinetic
    energy left in the centre-of-mass frame is below ``kinetic_fraction`` x E_init and (2)
    the largest body is heavier than the target even when bodies are linked only by
    nearest/face-diagonal neighbours (``tight_link`` x lattice spacing instead of the
    kernel support 2h = 2.4 spacings).

    Why 1e-5: a first rule with 1e-3 was refuted in shadow mode by 10cm-6cm-35%-12 m/s at
    5.2 mm: it would have stopped at 0.13 s as growth, but a quarter of the target drifted
    off at ~0.1 m/s (E_kin plateau at 1.0-1.3e-4 E_init, undamped) and separated at 0.27 s;
    the tight link saw the crack only 0.03 s before the outcome analysis did.  Settled
    growth runs decay below 1e-5 (25 full-length runs at 10.4 mm: by 0.07-0.49 s), a
    drifting piece does not.  Validated on every full-length record
    (replication.validate_early_stop, performance chapter)."""

    kinetic_fraction: float = 1e-5
    tight_link: float = 1.5
    hold: float = 0.05

    def __post_init__(self):
        for name, lo, hi in (("kinetic_fraction", 0.0, 1.0), ("tight_link", 0.5, 2.4),
                             ("hold", 0.0, 1.0)):
            v = getattr(self, name)
            if not (lo < v <= hi):
                raise ValueError(f"{name}={v!r} is outside ({lo}, {hi}]")

    def quiet(self, e_kin_cm: float, e_init: float, m1_tight: float, m_t: float) -> bool:
        """Both conditions at one check."""
        return e_kin_cm < self.kinetic_fraction * e_init and dg.grew(m1_tight, m_t)

    def step(self, since, t: float, e_kin_cm: float, e_init: float, m1_tight: float,
             m_t: float):
        """One check: returns (start of the current quiet stretch or None, decided?)."""
        if self.quiet(e_kin_cm, e_init, m1_tight, m_t):
            since = t if since is None else since
        else:
            since = None
        return since, since is not None and t - since >= self.hold - 1e-9

    def decide(self, history: dict, e_init: float, m_t: float):
        """Index of the check at which this rule decides growth in a run's history (the
        same steps as run_collision), or None: lets a full-length record validate any
        rule after the fact."""
        since = None
        for i, t in enumerate(history["t"]):
            if dg.fragmented(history["m1"][i], m_t):
                return None  # fragmented first
            since, done = self.step(since, t, history["E_kin_cm"][i], e_init,
                                    history["m1_tight"][i], m_t)
            if done:
                return i
        return None


def save_checkpoint_file(path: Path, integ, loop: dict) -> None:
    """Integrator state (arrays) and run-loop state (JSON) in one .npz, written atomically
    under a temporary name of its own (two writers never share one)."""
    arrays = integ.checkpoint_state()
    arrays["loop"] = np.array(json.dumps(loop))
    io.write_npz_atomic(path, arrays)


_LOOP_KEYS = ("name", "settings", "material", "history", "decided", "quiet_since",
              "next_check", "dts", "updates", "elapsed", "calls")


def load_checkpoint(path: Path, integ) -> dict:
    """Restore the integrator from a checkpoint; returns the run-loop state.  A truncated,
    empty, corrupted or foreign file raises io.DamagedFile naming it (nothing restored)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        loop = json.loads(str(arrays["loop"]))
        if not isinstance(loop, dict) or any(k not in loop for k in _LOOP_KEYS):
            raise ValueError("its run-loop state is incomplete")
    except Exception as e:  # zipfile, EOF, pickle refusal, missing keys, bad JSON ...
        raise io.DamagedFile(f"checkpoint {path} is damaged ({type(e).__name__}: {e}); "
                             "delete it to start the run afresh") from None
    try:
        integ.restore_state(arrays)
    except Exception as e:
        raise io.DamagedFile(f"checkpoint {path} does not fit this scene or is damaged "
                             f"({type(e).__name__}: {e})") from None
    return loop


def dry_record(scene: CollisionScene, settings: NumericalSettings) -> dict:
    """The record of a scene before any simulation (``--dry-run``)."""
    return dict(name=scenario_name(scene.params), params=scene.params,
                settings=settings.__dict__.copy(), m_t=scene.m_t, m_p=scene.m_p,
                n_target=scene.n_t, n_projectile=scene.n_p, n_particles=scene.n_t + scene.n_p,
                E_init=scene.e_init, h=settings.h_factor * scene.spacing,
                provenance=provenance(), simulated=False)


def integrator_for(scene: CollisionScene, settings: NumericalSettings,
                   material: MaterialVariant):
    """The solver of a scene's geometry: 3-D, axisymmetric rings or the quarter of a
    mirror-symmetric scene (all share scheme, material model and analysis)."""
    if scene.geometry == "axisym":
        from .axisym import AxisymIntegrator as cls
    elif scene.geometry == "quarter":
        from .symmetry import MirrorIntegrator as cls
    else:
        cls = Integrator
    return cls(scene.particles, scene.spacing, settings, material=material)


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


def checkpoint_lock(ckpt: Path) -> Path:
    """The lock file that guards a checkpoint while a run uses it."""
    return ckpt.with_name(f".{ckpt.name}.lock")


def check_run_options(t_end, check_interval, snapshot_path, snapshot_interval, max_wall_s,
                      link_factor, checkpoint_path, checkpoint_every_s=600.0) -> None:
    """Refuse run options out of range (one line naming the option), before any work."""
    checks.positive("t_end", t_end, "seconds")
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

#: stop reasons that decide a run (an outcome); any other stop leaves it undecided
DECIDING_STOPS = ("t_end", "fragmented", "decided")


def run_collision(scene: CollisionScene, settings: NumericalSettings | None = None,
                  t_end: float = 1.0, check_interval: float = 0.01,
                  stop_on_fragmentation: bool = True, snapshot_path=None,
                  snapshot_interval: float | None = None, progress: bool = True,
                  max_wall_s: float | None = None, link_factor: float = 1.0,
                  early_stop: bool = False, rule: DecisionRule | None = None,
                  material=None, checkpoint_path=None, checkpoint_every_s: float = 600.0,
                  stop_after_steps: int | None = None) -> dict:
    """Simulate a collision and return its result record (a JSON-able dict).

    Stops at ``t_end`` or, with ``stop_on_fragmentation``, as soon as the largest fragment
    is lighter than the initial target (the paper's rule: m1 < m_t).  Fragments are
    friends-of-friends groups with linking length ``link_factor`` x kernel support 2h.
    The growth decision of ``rule`` (:class:`DecisionRule`) is always evaluated and
    recorded (``t_decided``, ``m1_decided``); with ``early_stop`` the run also stops there.
    ``material``: a material.MaterialVariant for hypothesis tests (default: the paper's).

    ``checkpoint_path`` (3-D scenes): the run's whole state is written there (atomically)
    every ``checkpoint_every_s`` of wall time and when it stops after ``max_wall_s`` or
    ``stop_after_steps`` of this call (stop_reason 'paused'); a run started with an
    existing checkpoint continues from it bit for bit (wall_s counts every part); the file
    is removed when the run ends.  For runs longer than a session.  SIGINT or SIGTERM (Ctrl-C,
    ``kill``) stops such a run after its current step, writes the checkpoint and raises
    :class:`RunInterrupted`: a killed sweep loses no simulated time."""
    from tqdm import tqdm  # plain: tqdm.auto warns in notebooks without ipywidgets

    settings = settings or NumericalSettings()
    check_run_options(t_end, check_interval, snapshot_path, snapshot_interval, max_wall_s,
                      link_factor, checkpoint_path, checkpoint_every_s)
    if checkpoint_path is not None and scene.geometry != "3d":
        raise ValueError(f"checkpoint_path: checkpoints are implemented for 3-D scenes only, "
                         f"not geometry={scene.geometry!r}")
    check_stop_after_steps(stop_after_steps, checkpoint_path is not None)
    rule = rule or DecisionRule()
    rec = dry_record(scene, settings)
    wall0 = time.perf_counter()
    material = material or MaterialVariant()
    axisym = scene.geometry == "axisym"
    integ = integrator_for(scene, settings, material)
    link = link_factor * SUPPORT * integ.h
    tight = rule.tight_link * scene.spacing
    S0, p0 = integ.state()
    e0 = dg.energy_budget(S0, axisym=axisym, shear_to_bulk=material.shear_to_bulk)["total"]
    lin0, ang0 = dg.momentum(S0, axisym=axisym)
    pscale = scene.m_p * scene.v
    m_t = scene.m_t
    history = {k: [] for k in HISTORY_KEYS}
    decided = dict(t=None, m1=None, wall_s=None)
    quiet_since = None
    next_check = check_interval
    stop_reason = "t_end"
    dts = []
    updates = 0
    ckpt = Path(checkpoint_path) if checkpoint_path else None
    if ckpt:
        integ._check_3d()  # refuse now, not at the first save ten minutes in
    check_stop_after_steps(stop_after_steps, ckpt is not None)
    # one run per checkpoint: a second one is refused, not interleaved
    lock = (io.exclusive(checkpoint_lock(ckpt), f"checkpoint {ckpt}") if ckpt
            else contextlib.nullcontext())
    with lock:
        writer = SnapshotWriter(snapshot_path) if snapshot_path else None
        next_snap = math.inf
        if writer:
            writer.write(0, 0.0, S0, p0, np.zeros(S0.n, int), integ.rho_s)
            next_snap = snapshot_interval or math.inf
        if ckpt and ckpt.exists():
            loop = load_checkpoint(ckpt, integ)
            same = json.loads(json.dumps(dict(settings=rec["settings"], material=asdict(material))))
            if loop["name"] != rec["name"] or {k: loop[k] for k in same} != same:
                raise ValueError(f"checkpoint {ckpt} is of {loop['name']} with other settings or "
                                 f"material, not of {rec['name']}")
            history, decided, quiet_since = loop["history"], loop["decided"], loop["quiet_since"]
            # checkpoints written before a series was recorded: unknown for their checks
            for key in HISTORY_KEYS:
                history.setdefault(key, [None] * len(history["t"]))
            next_check, dts, updates = loop["next_check"], loop["dts"], loop["updates"]
            wall0 -= loop["elapsed"]
            # the calls so far (threads change the summation order: same physics, not the
            # same bits)
            calls = loop["calls"]
        else:
            calls = []

        commit_here = git_commit() if ckpt else None

        def calls_so_far():
            return calls + [dict(threads=int(nb.get_num_threads()), steps=steps_here,
                                 wall_s=time.perf_counter() - call0, git_commit=commit_here)]

        def save_checkpoint():
            save_checkpoint_file(ckpt, integ, dict(
                name=rec["name"], settings=rec["settings"], material=asdict(material),
                history=history, decided=decided,
                quiet_since=quiet_since, next_check=next_check, dts=dts, updates=updates,
                elapsed=time.perf_counter() - wall0, calls=calls_so_far()))
        # the wall limit counts this call (a continued run's wall_s counts every call)
        call0 = time.perf_counter() if ckpt else wall0
        last_ckpt = call0
        steps_here = 0

        def record_state():
            P, _ = integ.state()
            labels = dg.fragments(P.x, link)
            masses, ranked = dg.fragment_masses(labels, P.m)
            eb = dg.energy_budget(P, axisym=axisym, shear_to_bulk=material.shear_to_bulk)
            history["t"].append(integ.t)
            history["m1"].append(float(masses[0]))
            history["m2"].append(float(masses[1]) if len(masses) > 1 else 0.0)
            tight_masses, _ = dg.fragment_masses(dg.fragments(P.x, tight), P.m)
            history["m1_tight"].append(float(tight_masses[0]))
            history["E_kin_cm"].append(eb["kinetic"] - eb["kinetic_cm_motion"])
            # the part of E_kin_cm that is fragments moving apart (König: the rest is motion
            # inside them); a piece receding from a settled body keeps E_kin_cm up for good
            history["E_bulk"].append(dg.bulk_kinetic_energy(
                ranked, P.m, P.v, dg.touches_axis(P.x, link) if axisym else None))
            history["E_elastic"].append(eb["elastic"])
            history["E_plastic"].append(eb["plastic"])
            history["E_av"].append(eb["artificial_viscosity"])
            history["dt"].append(integ.dt)
            # what set the last step: the limit, and the limiting particle's phi and regime
            # (0 elastic, 1 on the compressive, 2 on the tensile yield surface)
            kind, k = integ.dt_limit
            history["dt_limit"].append(kind)
            history["dt_limit_phi"].append(float(integ.P.rho[k] / integ.rho_s) if k >= 0
                                           else None)
            history["dt_limit_regime"].append(int(integ.regime[k]) if k >= 0 else None)
            # how close the material gets to the compaction limit phi2 = 0.58 (Sigma -> inf):
            # the largest filling factor and the mass fraction above 0.55 (Sigma > 9 kPa)
            phi = P.rho / integ.rho_s
            history["phi_max"].append(float(phi.max()))
            history["f_phi55"].append(float(P.m[phi > 0.55].sum() / P.m.sum()))
            return masses, ranked

        bar = tqdm(total=t_end, initial=integ.t, unit="s", desc=rec["name"], disable=not progress,
                   bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s [{elapsed}<{remaining}]")
        signals, restore_signals = _defer_signals(ckpt is not None)
        try:
            while integ.t < t_end - 1e-12:
                if stop_after_steps is not None and steps_here >= stop_after_steps:
                    stop_reason = "paused"
                    break
                if signals:
                    stop_reason = "interrupted"
                    break
                dt = integ.step()
                steps_here += 1
                updates += integ.P.n
                dts.append(dt)
                bar.update(dt)
                if not math.isfinite(dt) or dt <= 0:
                    stop_reason = "nan"
                    break
                due_check = integ.t >= next_check or integ.t >= t_end - 1e-12
                if integ.t >= next_snap or due_check:
                    if not np.isfinite(integ.P.x).all() or not np.isfinite(integ.P.v).all():
                        stop_reason = "nan"
                        break
                    masses, ranked = record_state()
                    if writer and integ.t >= next_snap:
                        S, p_s = integ.state()
                        writer.write(integ.steps, integ.t, S, p_s, ranked, integ.rho_s)
                        next_snap += snapshot_interval or math.inf
                    while next_check <= integ.t:
                        next_check += check_interval
                    if stop_on_fragmentation and dg.fragmented(masses[0], m_t):
                        stop_reason = "fragmented"
                        break
                    quiet_since, done = rule.step(quiet_since, integ.t, history["E_kin_cm"][-1],
                                                  scene.e_init, history["m1_tight"][-1], m_t)
                    if decided["t"] is None and done:
                        decided.update(t=integ.t, m1=float(masses[0]),
                                       wall_s=time.perf_counter() - wall0)
                        if early_stop:
                            stop_reason = "decided"
                            break
                if max_wall_s is not None and time.perf_counter() - call0 > max_wall_s:
                    stop_reason = "wall_limit"
                    break
                if ckpt and time.perf_counter() - last_ckpt > checkpoint_every_s:
                    save_checkpoint()
                    last_ckpt = time.perf_counter()
        finally:
            restore_signals()
            bar.close()
        if ckpt:
            if stop_reason in ("wall_limit", "paused", "interrupted"):
                save_checkpoint()
                if stop_reason == "interrupted":
                    raise RunInterrupted(f"{rec['name']} stopped by signal {signals[0]} at t = "
                                         f"{integ.t:.4f} s after {integ.steps} steps; its "
                                         f"checkpoint {ckpt} continues it", signals[0])
                stop_reason = "paused"
            elif ckpt.exists():
                ckpt.unlink()
        wall = time.perf_counter() - wall0
        P, p_full = integ.state()
        finite = bool(np.isfinite(P.x).all() and np.isfinite(P.v).all())
        if finite:
            out, ranked = dg.analyse(P, scene.m_t, scene.m_p, scene.e_init, link, axisym=axisym)
            if writer and writer.last_step != integ.steps:
                writer.write(integ.steps, integ.t, P, p_full, ranked, integ.rho_s)
        else:
            out = dict(growth=None, neutral=None)
            stop_reason = "nan"
        if stop_reason not in DECIDING_STOPS:
            # paused, wall-limited or broken off: the state is kept, the outcome is not known
            out["growth_at_stop"], out["growth"] = out.get("growth"), None
            out["neutral_at_stop"], out["neutral"] = out.get("neutral"), None
        if writer:
            writer.close()
        eb = (dg.energy_budget(P, axisym=axisym, shear_to_bulk=material.shear_to_bulk)
              if finite else {})
        lin, ang = dg.momentum(P, axisym=axisym)
        rec.update(out)
        rec.update(
            simulated=True, steps=integ.steps, t_stop=integ.t, stop_reason=stop_reason,
            wall_s=wall, updates_per_s=updates / wall if wall > 0 else None,
            dt_min=float(min(dts)) if dts else None, dt_max=float(max(dts)) if dts else None,
            neighbour_builds=integ.nlist.builds,
            momentum_drift=float(np.linalg.norm(lin - lin0) / pscale),
            angular_momentum_drift=float(np.linalg.norm(ang - ang0) / (pscale * scene.R_t)),
            energy_error=float(abs(eb.get("total", math.nan) - e0) / scene.e_init),
            energy=dict(eb, E_init=scene.e_init,
                        kinetic_cm_frame=eb.get("kinetic", math.nan)
                        - eb.get("kinetic_cm_motion", math.nan)),
            history=history, snapshot=str(snapshot_path) if snapshot_path else None,
            early_stop=bool(early_stop), decision_rule=asdict(rule), t_decided=decided["t"],
            m1_decided=decided["m1"], wall_s_decided=decided["wall_s"])
        if ckpt:
            rec["calls"] = calls_so_far()  # each part: threads, steps, wall, code commit
        if not material.is_paper:
            rec["material"] = asdict(material)
        return rec
