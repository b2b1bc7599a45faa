"""Running scenarios: one run with its record, resumable sweeps (process pool or dask),
bisection of a threshold, unfinished records and snapshot runs."""
from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
import json
import os
import time
import traceback

import numpy as np

from .. import checks
from .. import io
from ..physics import FROZEN as PHYSICS_VERSIONS
from ..physics import frozen_material, frozen_settings
from ..solvers.contract import solver_class
from .tiers import tier_geometry, tier_name, tier_scenario, tier_spacing, tier_version
from .published import Bracket, Scenario, published_brackets
from .records import (load_records, record_dir, record_lock, record_path,
                      record_name_problem, record_problem, snapshot_path,
                      unfinished_root)


def scene_of(sc: Scenario, tier: str, h_factor: float = 1.2):
    """The collision scene of a scenario at a tier's lattice spacing."""
    from ..scenes import collision
    return collision(sc.R_t, sc.R_p, sc.phi, sc.v, tier_spacing(tier), lattice=sc.lattice,
                     anchor=sc.anchor, rotate_target=sc.rotate_target,
                     rotate_projectile=sc.rotate_projectile, h_factor=h_factor,
                     jitter=sc.jitter, geometry=tier_geometry(tier))


def _check_scene(sc: Scenario, tier: str) -> None:
    """Raise ValueError, naming the scenario, where :func:`scene_of` would refuse it (a body
    too small for the tier's spacing, an invalid parameter): called before anything is
    written, so bad input never becomes a failed record."""
    from ..scenes import validate_collision
    if not isinstance(sc, Scenario):
        raise TypeError(f"scenario {sc!r} is a {type(sc).__name__}, not a "
                        "replication.Scenario")
    try:
        validate_collision(sc.R_t, sc.R_p, sc.phi, sc.v, tier_spacing(tier))
        if tier_geometry(tier) == "quarter" and tier_scenario(sc, tier).anchor != "centred":
            raise ValueError(f"quarter tier {tier_name(tier)} runs only the axis-centred "
                             "cubic lattice, unrotated, without jitter (got lattice="
                             f"{sc.lattice!r}, anchor={sc.anchor!r}, rotations "
                             f"{sc.rotate_target:g}/{sc.rotate_projectile:g} deg, jitter "
                             f"{sc.jitter:g})")
    except ValueError as e:
        raise ValueError(f"scenario {sc.name}: {e}") from None


def check_version_runs(version: int, tier: str) -> None:
    """Refuse a physics version that has no form in the tier's solver (ValueError)."""
    from ..physics import runs_in
    geometry = tier_geometry(tier)
    if not runs_in(version, geometry):
        raise ValueError(f"physics_version={version} is not available in the {geometry} "
                         f"tier {tier_name(tier)} (gradient correction): valid there are "
                         f"{[v for v in PHYSICS_VERSIONS if runs_in(v, geometry)]}")


def run_scenario(sc: Scenario, tier: str, root: Path | None = None, threads: int | None = None,
                 max_wall_s: float | None = None, t_end: float = 1.0,
                 early_stop: bool = True, settings: dict | None = None,
                 material: dict | None = None, checkpoint: bool = False,
                 stop_after_steps: int | None = None,
                 physics_version: int | None = None) -> dict:
    """Simulate one scenario at a tier and write its record atomically (also on failure).

    ``physics_version`` (default: the tier geometry's, physics.default_version): the frozen
    setting and material model it runs with (porosph.physics) and the records directory
    p<version> it writes to.

    ``checkpoint`` (3-D and quarter tiers): keep the run's state beside the record
    (``<record>.ckpt.npz``, not committed) and, with ``max_wall_s`` or ``stop_after_steps``
    (of this call), pause there instead of failing: no record is written for a paused run
    (status 'paused'); calling again continues it.

    ``early_stop``: stop a growth run once decided (simulation.DecisionRule); False runs
    every non-fragmenting collision to ``t_end`` (the paper's protocol, for validation).
    ``settings``: overrides of the frozen NumericalSettings, for studies only (give such
    runs their own ``root``, e.g. data/study/<name>, never the tier records).
    ``material``: fields of a material.MaterialVariant (hypothesis tests; own root too)."""
    from ..sph.integrator import set_threads
    from ..run.simulation import check_stop_after_steps

    # refused before the try below: a failed record would land among the tier records
    check_stop_after_steps(stop_after_steps, checkpoint)
    version = tier_version(tier, physics_version)
    _check_scene(sc, tier)
    sc = tier_scenario(sc, tier)
    check_version_runs(version, tier)
    # every argument checked here, before the try below turns errors into failed records
    ns, mat = _check_run_arguments(version, settings, material, t_end, max_wall_s, root)
    if threads is not None:
        import numba
        checks.whole("threads", threads, 1, numba.config.NUMBA_NUM_THREADS)
        set_threads(threads)
    path = record_path(sc, tier, root, version)
    try:
        with io.exclusive(record_lock(path), f"record {path}"):
            return _run_and_record(sc, tier, path, max_wall_s, t_end, early_stop, ns,
                                   mat, checkpoint, stop_after_steps, version)
    except io.Busy as e:  # another sweep or bisection is running this scenario
        return dict(status="busy", error=str(e), scenario=asdict(sc))


def _check_run_arguments(version, settings, material, t_end, max_wall_s, root):
    """The frozen setting and material of ``version`` with the study overrides, and the run
    options, checked (ValueError or TypeError naming the parameter)."""
    from ..run.simulation import check_run_options
    if root is not None and not isinstance(root, (str, os.PathLike)):
        raise TypeError(f"root={root!r} must be a path (str or pathlib.Path) or None")
    for name, d in (("settings", settings), ("material", material)):
        if d is not None and not isinstance(d, dict):
            raise TypeError(f"{name}={d!r} must be a dict of field overrides or None")
    try:
        ns = frozen_settings(version, **(settings or {}))
        mat = frozen_material(version, **(material or {}))
    except TypeError as e:  # an unknown field: name the valid ones
        from dataclasses import fields
        from ..sph.integrator import NumericalSettings
        from ..material import MaterialVariant
        raise TypeError(f"{e}; valid settings: {[f.name for f in fields(NumericalSettings)]}, "
                        f"material: {[f.name for f in fields(MaterialVariant)]}") from None
    check_run_options(t_end, 0.01, None, None, max_wall_s, 1.0, None)
    if root is not None:
        checks.writable_dir("root", root)
    return ns, mat


def _run_and_record(sc, tier, path, max_wall_s, t_end, early_stop, ns, mat,
                    checkpoint, stop_after_steps, version) -> dict:
    from ..run.simulation import DECIDING_STOPS, run_collision
    if path.exists():  # finished while this caller waited for the lock
        try:
            rec = io.read_json_object(path, "record")
            if record_problem(rec) is None and record_name_problem(path, rec, tier) is None:
                return rec
        except io.DamagedFile:
            pass  # damaged: run it again and replace it
    t0 = time.perf_counter()
    try:
        scene = scene_of(sc, tier, ns.h_factor)
        ck = path.with_suffix(".ckpt.npz") if checkpoint else None
        rec = run_collision(scene, ns, t_end=t_end, progress=False, max_wall_s=max_wall_s,
                            early_stop=early_stop, material=mat,
                            checkpoint_path=ck, stop_after_steps=stop_after_steps)
        rec["status"] = "ok" if rec["stop_reason"] in DECIDING_STOPS else rec["stop_reason"]
        if rec["status"] == "paused":
            return rec
    except Exception as e:  # recorded, and the sweep goes on
        rec = dict(status="failed", error=f"{type(e).__name__}: {e}",
                   traceback=traceback.format_exc(), wall_s=time.perf_counter() - t0,
                   provenance=io.provenance())
    rec.update(scenario=asdict(sc), tier=tier_name(tier), physics_version=version)
    io.write_json_atomic(path, rec)
    return rec


def keep_unfinished(sc: Scenario, tier: str, root: Path | None = None,
                    out_root: Path | None = None, physics_version: int | None = None) -> dict:
    """Keep what a paused or stopped checkpointed run showed, as a committable record.

    A checkpoint (``<record>.ckpt.npz``, tens of MB at x1) dies with its machine; this writes
    its history, calls and settings under ``out_root`` (default data/study/unfinished) with
    status 'unfinished' and no outcome -- never into the tier records, which hold only
    decided runs.  Also kept: the projectile's closing speed on the target along the axis
    (positive: approaching), which says which way an undecided contact was heading."""
    from ..sph import clock
    from ..sph.diagnostics import e_diss_max
    from ..sph.particles import PROJECTILE, TARGET
    version = tier_version(tier, physics_version)
    ck = record_path(sc, tier, root, version).with_suffix(".ckpt.npz")
    if not ck.exists():
        raise FileNotFoundError(f"no checkpoint of {sc.name} at tier {tier}: {ck}")
    with np.load(ck) as z:
        loop = json.loads(str(z["loop"]))
        c = clock.unpack(z["clock"])
        t, steps, builds = c["t"], c["steps"], c["builds"]
        v, m, body = z["P_v"], z["P_m"], z["P_body"]
    # the whole bodies' masses (a quarter tier's checkpoint holds a quarter of them)
    images = 4 if tier_geometry(tier) == "quarter" else 1
    m_t = images * float(m[body == TARGET].sum())
    m_p = images * float(m[body == PROJECTILE].sum())

    def axial_velocity(b):
        return float((m[body == b] * v[body == b, 2]).sum() / m[body == b].sum())
    # the projectile starts below the target moving in +z (scenes.collision)
    closing = axial_velocity(PROJECTILE) - axial_velocity(TARGET)
    rec = dict(name=loop["name"], status="unfinished", tier=tier_name(tier),
               spacing_mm=tier_spacing(tier) * 1000.0,
               note="checkpointed run stopped before the decision rule or fragmentation "
                    "decided it; its checkpoint is not committed",
               t_stop=t, steps=int(steps), neighbour_builds=int(builds), calls=loop["calls"],
               settings=loop["settings"], material=loop["material"], history=loop["history"],
               quiet_since=loop["quiet_since"], decided=loop["decided"],
               provenance=loop["calls"][-1] if loop["calls"] else io.provenance(),
               m_t=m_t, m_p=m_p, E_init=float(e_diss_max(m_t, m_p, sc.v)),
               scenario=asdict(sc), physics_version=version,
               closing_speed_ms=closing,
               closing_speed_note="projectile centre of mass towards the target centre of "
                                  "mass, along the collision axis, at t_stop (positive: "
                                  "approaching)")
    io.write_json_atomic(record_path(sc, tier, out_root or unfinished_root(), version), rec)
    return rec


def _run_job(args):
    sc, tier, root, threads, max_wall_s, early_stop, settings, material, version, ck = args
    rec = run_scenario(sc, tier, root, threads, max_wall_s, early_stop=early_stop,
                       settings=settings, material=material, checkpoint=ck,
                       physics_version=version)
    return sc, rec.get("status"), rec.get("growth"), rec.get("wall_s")


def _end_with_parent(parent_pid: int, poll_s: float = 0.5) -> None:
    """Worker initializer: exit as soon as the sweep that started this worker is gone
    (SIGKILL or SIGTERM to the parent leaves no orphan running or writing records)."""
    import threading

    def watch():
        while True:
            time.sleep(poll_s)
            if os.getppid() != parent_pid:
                os._exit(1)
    threading.Thread(target=watch, daemon=True, name="porosph-parent-watch").start()


def check_scheduler(scheduler: str, timeout_s: float = 5.0) -> None:
    """Refuse, before any run, a dask scheduler that is not 'local' or a reachable
    ``[tcp://]host:port`` address, or dask.distributed missing (the ``cluster`` extra)."""
    import re
    import socket
    checks.requires("sweep on a dask scheduler", "cluster", "distributed")
    if scheduler == "local":
        return
    m = re.fullmatch(r"(?:tcp://)?\[?([^\s/\[\]]+?)\]?:(\d{1,5})", str(scheduler))
    if m is None:
        raise ValueError(f"scheduler={scheduler!r} is neither 'local' nor an address such "
                         "as tcp://host:8786")
    try:
        socket.create_connection((m.group(1), int(m.group(2))), timeout=timeout_s).close()
    except OSError as e:
        raise ValueError(f"scheduler={scheduler!r} cannot be reached within {timeout_s:g} s "
                         f"({e.strerror or e})") from None


def sweep(scenarios, tier: str, root: Path | None = None, workers: int | None = None,
          threads: int | None = None, scheduler: str | None = None,
          max_wall_s: float | None = None, progress: bool = True, rerun_failed: bool = False,
          early_stop: bool = True, settings: dict | None = None,
          material: dict | None = None, physics_version: int | None = None,
          checkpoint: bool = False):
    """Run every scenario without a finished record at ``tier``; returns the records.

    Local: a process pool of ``workers`` (default: cores // threads) with ``threads`` numba
    threads each (default: 1 per worker when several scenarios are pending, else all
    cores, at most NUMBA_NUM_THREADS).  ``scheduler``: address of a dask.distributed
    scheduler to run the same jobs on a cluster ("local" starts a LocalCluster).
    ``settings``, ``material``, ``physics_version``, ``checkpoint`` (a killed sweep resumes
    inside the runs it was in; ignored by the axisymmetric solver): see run_scenario."""
    from tqdm import tqdm  # plain: tqdm.auto warns in notebooks without ipywidgets

    tier = tier_name(tier)
    version = tier_version(tier, physics_version)
    check_version_runs(version, tier)
    _check_run_arguments(version, settings, material, 1.0, max_wall_s, root)
    import numba
    ncores = min(os.cpu_count() or 1, numba.config.NUMBA_NUM_THREADS)
    if threads is not None:
        checks.whole("threads", threads, 1, numba.config.NUMBA_NUM_THREADS)
    if workers is not None:
        checks.whole("workers", workers, 1, 256)
    if max_wall_s is not None:
        checks.positive("max_wall_s", max_wall_s, "seconds per run")
    if root is not None:
        checks.writable_dir("root", root)
    if scheduler is not None:
        check_scheduler(scheduler)
    asked = list(scenarios)
    for s in asked:  # all refused before the first run, not one by one as failed records
        _check_scene(s, tier)
    scenarios = [tier_scenario(s, tier) for s in asked]
    d = record_dir(tier, root, version)  # temporaries of a killed sweep, no writer alive:
    io.remove_stale_temps(d, lock_for=lambda name: record_lock(d / name))
    done = load_records(tier, root, version)  # damaged records are left out: run again
    todo = [s for s in dict.fromkeys(scenarios)
            if s not in done or (rerun_failed and done[s].get("status") != "ok")]
    # the default never asks for more threads than numba's pool (NUMBA_NUM_THREADS) holds
    if threads is None:
        threads = 1 if len(todo) > 1 else ncores
    if workers is None:
        workers = max(1, ncores // threads)
    checkpoint = bool(checkpoint) and solver_class(tier_geometry(tier)).checkpointable
    jobs = [(s, tier, root, threads, max_wall_s, early_stop, settings, material, version,
             checkpoint) for s in todo]
    bar = tqdm(total=len(jobs), desc=f"sweep {tier}", unit="run", disable=not progress)
    try:
        if jobs and scheduler:
            from dask.distributed import Client, LocalCluster, as_completed
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                   processes=True) if scheduler == "local" else None
            with Client(cluster or scheduler) as client:
                for fut in as_completed(client.map(_run_job, jobs, pure=False)):
                    fut.result()
                    bar.update()
            if cluster:
                cluster.close()
        elif jobs and workers == 1:
            for j in jobs:
                _run_job(j)
                bar.update()
        elif jobs:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor, as_completed as done_iter
            ctx = mp.get_context("spawn")  # numba/OpenMP state is not fork-safe
            with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_end_with_parent,
                                     initargs=(os.getpid(),)) as ex:
                for fut in done_iter([ex.submit(_run_job, j) for j in jobs]):
                    fut.result()
                    bar.update()
    finally:
        bar.close()
    recs = load_records(tier, root, version)
    return {a: recs[s] for a, s in dict.fromkeys(zip(asked, scenarios)) if s in recs}


def bisect_threshold(config, tier: str, tol: float = 0.25, root: Path | None = None,
                     bracket: Bracket | None = None, max_runs: int = 12,
                     threads: int | None = None, progress: bool = False,
                     v_max: float = 30.0, settings: dict | None = None,
                     checkpoint: bool = False, physics_version: int | None = None,
                     material: dict | None = None, step: float | None = None,
                     **lattice) -> dict:
    """Our v_th of a configuration (phi, R_t, R_p) to +-tol, starting from a bracket
    (default: the published one; one-sided brackets are widened by factors of 1.5, never
    beyond ``v_max``: the paper's model holds only below the sound speed of SiO2 dust,
    about 30 m/s, so a configuration still growing at v_max gets the lower limit v_max).
    ``lattice``: Scenario fields of the lattice study (lattice, anchor, rotate_*, jitter);
    ``settings``: a numerical-setting study (NumericalSettings fields; give its own root);
    ``material``: a material-rule study (MaterialVariant fields; its own root too).
    ``step`` (m/s): widen a bracket whose end moved by step, 2 step, 4 step, ... instead of
    by factors of 1.5 (a bracket seeded close to a known threshold).
    ``checkpoint`` (3-D and quarter tiers; ignored by the axisymmetric solver): each run
    keeps its state beside its record, so a bisection killed mid-run (SIGTERM, a session's
    end) continues that run where it stopped when called again, instead of starting it
    over."""
    from ..scenes import validate_collision
    phi, R_t, R_p = config
    tier_name(tier)
    validate_collision(R_t, R_p, phi, None, tier_spacing(tier))
    checks.positive("tol", tol, "m/s")
    checks.whole("max_runs", max_runs, 1)
    from ..scenes import V_MAX
    checks.number("v_max", v_max, 0.0, V_MAX, lo_open=True, unit="m/s")
    for name, v in (("bracket.v_grow", bracket and bracket.v_grow),
                    ("bracket.v_frag", bracket and bracket.v_frag)):
        if v is not None:
            checks.number(name, v, 0.0, V_MAX, lo_open=True, unit="m/s")
    if step is not None:
        checks.positive("step", step, "m/s")
    if root is not None:
        checks.writable_dir("root", root)
    version = tier_version(tier, physics_version)
    check_version_runs(version, tier)
    _check_run_arguments(version, settings, material, 1.0, None, root)
    checkpoint = checkpoint and solver_class(tier_geometry(tier)).checkpointable
    b = bracket or published_brackets().get(config) or Bracket(None, None)
    lo = b.v_grow if b.v_grow is not None else (b.v_frag / 1.5 if b.v_frag else 5.0)
    hi = b.v_frag if b.v_frag is not None else min(lo * 1.5, max(v_max, lo))
    runs = []
    known = {}  # speed -> outcome: an end re-tested after widening costs no run slot

    def outcome(v):
        if round(v, 4) in known:
            return known[round(v, 4)]
        sc = tier_scenario(Scenario(phi, R_t, R_p, round(v, 4), **lattice), tier)
        rec = load_records(tier, root, version).get(sc) or run_scenario(
            sc, tier, root, threads, settings=settings, material=material,
            checkpoint=checkpoint, physics_version=version)
        if rec.get("status") == "busy":
            raise ValueError(f"{sc.name} at {tier} is being run by another sweep or bisection "
                             "on this root: wait for it, or bisect into another root")
        if rec.get("status") != "ok":
            raise RuntimeError(f"{sc.name} at {tier}: {rec.get('status')} {rec.get('error')}")
        runs.append((sc.v, bool(rec["growth"])))
        known[round(v, 4)] = bool(rec["growth"])
        return bool(rec["growth"])

    widen = step

    def lower(v):
        nonlocal widen
        if step is None:
            return v / 1.5
        w, widen = widen, 2 * widen
        return v - w if v - w > 0.0 else 0.5 * v

    def higher(v):
        nonlocal widen
        if step is None:
            return min(v * 1.5, v_max)
        v, widen = min(v + widen, v_max), 2 * widen
        return v

    while not outcome(lo) and len(runs) < max_runs:
        hi, lo = lo, lower(lo)
    widen = step
    while outcome(hi) and len(runs) < max_runs:
        if hi >= v_max:
            return dict(config=config, v_th=None, err=None, v_grow=hi, v_frag=None,
                        runs=runs, converged=False)
        lo, hi = hi, higher(hi)
    while hi - lo > 2 * tol + 1e-9 and len(runs) < max_runs:
        mid = round(0.5 * (lo + hi), 4)
        if outcome(mid):
            lo = mid
        else:
            hi = mid
    ours = Bracket(lo, hi)
    return dict(config=config, v_th=ours.v_th, err=ours.err, v_grow=lo, v_frag=hi, runs=runs,
                converged=hi - lo <= 2 * tol + 1e-9)


def bisected(config, have: Bracket, tol: float) -> dict | None:
    """The result :func:`bisect_threshold` would return for a bracket already bisected to
    +-tol (two-sided, at most 2 tol wide), else None: for callers whose runs may sit in
    another root than the one a bisection would read."""
    if have.kind != "bracket" or have.v_frag - have.v_grow > 2 * tol + 1e-9:
        return None
    return dict(config=tuple(config), v_th=have.v_th, err=have.err, v_grow=have.v_grow,
                v_frag=have.v_frag, runs=[], converged=True)


def snapshot_run(sc: Scenario, tier: str, t_end: float = 0.3, root: Path | None = None,
                 simulate: bool = True, physics_version: int | None = None) -> Path | None:
    """HDF5 snapshots (t = 0 and ``t_end``, not stopping at fragmentation) of a scenario for
    renders, with the frozen setting of ``physics_version`` (default: the tier's);
    reuses an existing file, or returns None when it is missing and ``simulate`` is False."""
    from ..run.simulation import run_collision
    version = tier_version(tier, physics_version)
    path = snapshot_path(sc, tier, root, version)
    if path.exists():
        return path
    if not simulate:
        return None
    tmp = path.with_name(path.stem + ".partial.h5")
    rec = run_collision(scene_of(sc, tier), settings=frozen_settings(version),
                        material=frozen_material(version), t_end=t_end,
                        stop_on_fragmentation=False, snapshot_path=tmp, progress=False)
    rec["physics_version"] = version
    io.write_json_atomic(path.with_suffix(".json"),
                         {k: v for k, v in rec.items() if k not in ("history", "phi_histograms")})
    os.replace(tmp, path)
    tmp.with_suffix(".xdmf").unlink(missing_ok=True)
    io.reindex_snapshot(path)
    return path
