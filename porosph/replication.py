"""Replication pipeline: the paper's table rows as scenarios, resolution tiers, resumable
sweeps, thresholds by bisection, and the comparison with the published tables.

Records live under ``data/results/<tier>/p<PHYSICS_VERSION>/<stem>.json`` (one per scenario,
tier and physics version), written atomically: a sweep killed at any moment resumes with
nothing lost or corrupted, and finished records are skipped.
"""
from __future__ import annotations

import csv
import json
import math
import os
import time
import traceback
from collections import defaultdict
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from . import checks, io

#: The default physics version (porosph.physics: the frozen setting of each version).
from .physics import FROZEN as PHYSICS_VERSIONS, PHYSICS_VERSION, check_version  # noqa: E402,F401

PAPER_SPACING_MM = 2.6
#: Resolution tiers, named by their lattice spacing as a multiple of the paper's 2.6 mm:
#: x<k> in 3-D, a<k> in the axisymmetric fast mode (porosph.axisym; rings in (r, z)),
#: q<k> the quarter-symmetry 3-D runs of the axis-centred lattice (porosph.symmetry).
TIERS = {"x4": 4.0, "x3": 3.0, "x2": 2.0, "x1.5": 1.5, "x1": 1.0,
         "a4": 4.0, "a3": 3.0, "a2": 2.0, "a1.5": 1.5, "a1": 1.0, "a0.5": 0.5,
         "q4": 4.0, "q3": 3.0, "q2": 2.0, "q1.5": 1.5, "q1": 1.0}
TIER_ALIASES = {"ci": "x4", "book": "x2", "paper": "x1", "axisym": "a1"}
GEOMETRIES = {"3d": "x", "axisym": "a", "quarter": "q"}

#: The paper's tables ship inside the package (found from an installed package too).
PUBLISHED = Path(__file__).resolve().parent / "published"


def data_root() -> Path:
    """Where records, baselines and studies live: $POROSPH_DATA if set, else the checkout's
    ``data/`` when the package runs from one, else ``./data``."""
    env = os.environ.get("POROSPH_DATA")
    if env:
        return Path(env)
    checkout = Path(__file__).resolve().parents[1]
    if (checkout / "pyproject.toml").exists() and (checkout / "data").is_dir():
        return checkout / "data"
    return Path.cwd() / "data"


ROOT = data_root().parent
RESULTS = data_root() / "results"


def tier_name(tier: str) -> str:
    t = TIER_ALIASES.get(tier, tier)
    if t not in TIERS:
        raise ValueError(f"tier={tier!r} is unknown; valid: {sorted(TIERS)} or aliases "
                         f"{sorted(TIER_ALIASES)}")
    return t


def tier_geometry(tier: str) -> str:
    """'3d', 'axisym' (tiers a<k>) or 'quarter' (tiers q<k>)."""
    return {v: k for k, v in GEOMETRIES.items()}[tier_name(tier)[0]]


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


@dataclass(frozen=True)
class Scenario:
    """One collision of the paper's tables (SI units)."""

    phi: float
    R_t: float
    R_p: float
    v: float
    lattice: str = "cubic"
    anchor: str = "corner"
    rotate_target: float = 0.0
    rotate_projectile: float = 0.0
    jitter: float = 0.0

    def __post_init__(self):
        from .scenes import validate_bodies
        validate_bodies(self.R_t, self.R_p, self.phi, self.v)

    @property
    def config(self):
        return (self.phi, self.R_t, self.R_p)

    @property
    def name(self) -> str:
        from .simulation import scenario_name
        return scenario_name(asdict(self))

    def stem(self, spacing: float) -> str:
        from .simulation import record_stem
        return record_stem(dict(asdict(self), spacing=spacing))


def _f(x):
    return float(x)


def published_runs(path: Path | None = None) -> list[dict]:
    """Rows of runs.csv with typed values and a Scenario each."""
    with open(path or PUBLISHED / "runs.csv") as f:
        rows = list(csv.DictReader(f))
    out = []
    for r in rows:
        sc = Scenario(round(_f(r["phi"]), 6), _f(r["R_t_cm"]) / 100, _f(r["R_p_cm"]) / 100,
                      _f(r["v_ms"]))
        out.append(dict(r, scenario=sc, growth=r["growth"] == "Yes",
                        neutral=r["neutral"] == "True",
                        four_population=r["four_population"] == "True"))
    return out


def bracketing_scenarios(rows=None) -> list[Scenario]:
    """The published bracketing pair (highest growth, lowest fragmentation speed) of every
    configuration that has both, plus the single row of one-sided configurations."""
    rows = rows or published_runs()
    out = []
    for c, b in published_brackets(rows).items():
        for v in (b.v_grow, b.v_frag):
            if v is not None:
                out.append(Scenario(c[0], c[1], c[2], v))
    return list(dict.fromkeys(out))


def select(subset: str = "all") -> list[Scenario]:
    """Scenarios of a named subset: 'all' (138 distinct runs), 'brackets' (bracketing pairs),
    or a table name (projectile_size, target_size, constant_ratio, porosity)."""
    rows = published_runs()
    if subset == "all":
        return distinct_scenarios(rows)
    if subset == "brackets":
        return bracketing_scenarios(rows)
    tables = {r["table"] for r in rows}
    if subset in tables:
        return distinct_scenarios([r for r in rows if r["table"] == subset])
    raise ValueError(f"subset={subset!r} is unknown; valid: all, brackets, {sorted(tables)}")


def distinct_scenarios(rows=None) -> list[Scenario]:
    seen = {}
    for r in rows or published_runs():
        seen.setdefault(r["scenario"], None)
    return list(seen)


@dataclass
class Bracket:
    """Highest growth and lowest fragmentation speed of a configuration."""

    v_grow: float | None
    v_frag: float | None

    @property
    def v_th(self):
        """Midpoint (paper's definition); a one-sided bracket gives None."""
        if self.v_grow is None or self.v_frag is None:
            return None
        return 0.5 * (self.v_grow + self.v_frag)

    @property
    def err(self):
        if self.v_th is None:
            return None
        return 0.5 * (self.v_frag - self.v_grow)

    @property
    def kind(self) -> str:
        if self.v_grow is not None and self.v_frag is not None:
            return "bracket" if self.v_grow < self.v_frag else "inverted"
        if self.v_grow is None and self.v_frag is None:
            return "none"  # no runs: neither limit is known
        return "lower_limit" if self.v_grow is not None else "upper_limit"

    def describe(self) -> str:
        if self.kind == "none":
            return "no runs"
        if self.kind == "lower_limit":
            return f"> {self.v_grow:g}"
        if self.kind == "upper_limit":
            return f"< {self.v_frag:g}"
        return f"{self.v_th:g} +- {self.err:g}"


def bracket_of(outcomes) -> Bracket:
    """Bracket from (v, growth) pairs."""
    g = [v for v, grow in outcomes if grow]
    f = [v for v, grow in outcomes if not grow]
    return Bracket(max(g) if g else None, min(f) if f else None)


def published_brackets(rows=None) -> dict:
    by = defaultdict(set)
    for r in rows or published_runs():
        by[r["scenario"].config].add((r["scenario"].v, r["growth"]))
    return {c: bracket_of(o) for c, o in by.items()}


# ------------------------------------------------------------------------- records ---
def record_dir(tier: str, root: Path | str | None = None,
               physics_version: int | None = None) -> Path:
    """Records of a tier for one physics version (default: the code's) under ``root``
    (default data/results)."""
    return (Path(root) if root else RESULTS) / tier_name(tier) / f"p{physics_version or PHYSICS_VERSION}"


def record_path(sc: Scenario, tier: str, root: Path | None = None,
                physics_version: int | None = None) -> Path:
    return record_dir(tier, root, physics_version) / (sc.stem(tier_spacing(tier)) + ".json")


def record_problem(rec) -> str | None:
    """Why a parsed record cannot be used as a result (None: it can).  A record is an
    object with a valid ``scenario``; status 'ok' also needs the outcome fields."""
    if not isinstance(rec, dict):
        return f"a JSON {type(rec).__name__}, not an object"
    s = rec.get("scenario")
    if not isinstance(s, dict):
        return "no 'scenario' object"
    try:
        sc = Scenario(**s)
        for k in ("phi", "R_t", "R_p", "v"):
            checks.positive(f"scenario.{k}", getattr(sc, k))
    except (TypeError, ValueError) as e:
        return f"invalid scenario ({e})"
    status = rec.get("status")
    if not isinstance(status, str):
        return "no 'status'"
    if status == "ok":
        if not isinstance(rec.get("growth"), bool):
            return "status 'ok' without a growth outcome (true/false)"
        for k in ("m1", "m_t"):
            if isinstance(rec.get(k), bool) or not isinstance(rec.get(k), (int, float)):
                return f"status 'ok' without a number '{k}'"
    return None


def record_lock(path: Path) -> Path:
    """The lock a run holds on its record while it simulates and writes it."""
    return path.with_name(f".{path.stem}.lock")


def load_records(tier: str, root: Path | None = None,
                 physics_version: int | None = None, damaged: list | None = None) -> dict:
    """Finished records of a tier by Scenario (failed runs included, flagged); an older
    ``physics_version`` reads the records kept from before a physics change.

    Hidden files (temporaries, locks) are never read.  A record that cannot be read or
    used (truncated, not an object, no scenario, 'ok' without an outcome) is never taken
    for a result: it is left out with a warning naming it, and appended to ``damaged``
    as (path, reason) when a list is given (a sweep then runs that scenario again)."""
    import warnings
    out = {}
    d = record_dir(tier, root, physics_version)
    if not d.exists():
        return out
    for p in sorted(d.glob("*.json")):
        if p.name.startswith("."):
            continue
        try:
            rec = io.read_json_object(p, "record")
            why = record_problem(rec)
        except io.DamagedFile as e:
            why = str(e)
        if why is not None:
            msg = why if why.startswith("record ") else f"record {p} is damaged: {why}"
            warnings.warn(msg + "; ignored", RuntimeWarning, stacklevel=2)
            if damaged is not None:
                damaged.append((p, why))
            continue
        out[Scenario(**rec["scenario"])] = rec
    return out


def scene_of(sc: Scenario, tier: str, h_factor: float = 1.2):
    """The collision scene of a scenario at a tier's lattice spacing."""
    from .scenes import collision
    return collision(sc.R_t, sc.R_p, sc.phi, sc.v, tier_spacing(tier), lattice=sc.lattice,
                     anchor=sc.anchor, rotate_target=sc.rotate_target,
                     rotate_projectile=sc.rotate_projectile, h_factor=h_factor,
                     jitter=sc.jitter, geometry=tier_geometry(tier))


def run_scenario(sc: Scenario, tier: str, root: Path | None = None, threads: int | None = None,
                 max_wall_s: float | None = None, t_end: float = 1.0,
                 early_stop: bool = True, settings: dict | None = None,
                 material: dict | None = None, checkpoint: bool = False,
                 stop_after_steps: int | None = None,
                 physics_version: int | None = None) -> dict:
    """Simulate one scenario at a tier and write its record atomically (also on failure).

    ``physics_version`` (default PHYSICS_VERSION): the frozen setting and material model it
    runs with (porosph.physics) and the records directory p<version> it writes to.

    ``checkpoint`` (3-D tiers): keep the run's state beside the record (``<record>.ckpt.npz``,
    not committed) and, with ``max_wall_s`` or ``stop_after_steps`` (of this call), pause
    there instead of failing: no record is written for a paused run (status 'paused');
    calling again continues it.

    ``early_stop``: stop a growth run once decided (simulation.DecisionRule); False runs
    every non-fragmenting collision to ``t_end`` (the paper's protocol, for validation).
    ``settings``: overrides of the frozen NumericalSettings, for studies only (give such
    runs their own ``root``, e.g. data/study/<name>, never the tier records).
    ``material``: fields of a material.MaterialVariant (hypothesis tests; own root too)."""
    from .integrator import set_threads
    from .physics import axisym_available
    from .simulation import check_stop_after_steps

    # refused before the try below: a failed record would land among the tier records
    check_stop_after_steps(stop_after_steps, checkpoint)
    version = check_version(PHYSICS_VERSION if physics_version is None else physics_version)
    if tier_geometry(tier) == "axisym" and not axisym_available(version):
        raise ValueError(f"physics_version={version} is not available in the axisymmetric "
                         f"tier {tier_name(tier)} (gradient correction): valid there are "
                         f"{[v for v in PHYSICS_VERSIONS if axisym_available(v)]}")
    if threads:
        set_threads(threads)
    path = record_path(sc, tier, root, version)
    try:
        with io.exclusive(record_lock(path), f"record {path}"):
            return _run_and_record(sc, tier, path, max_wall_s, t_end, early_stop, settings,
                                   material, checkpoint, stop_after_steps, version)
    except io.Busy as e:  # another sweep or bisection is running this scenario
        return dict(status="busy", error=str(e), scenario=asdict(sc))


def _run_and_record(sc, tier, path, max_wall_s, t_end, early_stop, settings, material,
                    checkpoint, stop_after_steps, version) -> dict:
    from .physics import frozen_material, frozen_settings
    from .simulation import DECIDING_STOPS, run_collision
    if path.exists():  # finished while this caller waited for the lock
        try:
            rec = io.read_json_object(path, "record")
            if record_problem(rec) is None:
                return rec
        except io.DamagedFile:
            pass  # damaged: run it again and replace it
    t0 = time.perf_counter()
    try:
        ns = frozen_settings(version, **(settings or {}))
        scene = scene_of(sc, tier, ns.h_factor)
        from .material import MaterialVariant
        ck = path.with_suffix(".ckpt.npz") if checkpoint else None
        rec = run_collision(scene, ns, t_end=t_end, progress=False, max_wall_s=max_wall_s,
                            early_stop=early_stop, material=frozen_material(version, **(material or {})),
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


UNFINISHED = data_root() / "study" / "unfinished"


def keep_unfinished(sc: Scenario, tier: str, root: Path | None = None,
                    out_root: Path | None = None) -> dict:
    """Keep what a paused or stopped checkpointed run showed, as a committable record.

    A checkpoint (``<record>.ckpt.npz``, tens of MB at x1) dies with its machine; this writes
    its history, calls and settings under ``out_root`` (default data/study/unfinished) with
    status 'unfinished' and no outcome -- never into the tier records, which hold only
    decided runs.  Also kept: the projectile's closing speed on the target along the axis
    (positive: approaching), which says which way an undecided contact was heading."""
    from .particles import PROJECTILE, TARGET
    ck = record_path(sc, tier, root).with_suffix(".ckpt.npz")
    if not ck.exists():
        raise FileNotFoundError(f"no checkpoint of {sc.name} at tier {tier}: {ck}")
    with np.load(ck) as z:
        loop = json.loads(str(z["loop"]))
        t, steps, _, builds = (float(c) for c in z["clock"])
        v, m, body = z["P_v"], z["P_m"], z["P_body"]
    m_t, m_p = float(m[body == TARGET].sum()), float(m[body == PROJECTILE].sum())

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
               m_t=m_t, m_p=m_p, E_init=0.5 * m_t * m_p * sc.v ** 2 / (m_t + m_p),
               scenario=asdict(sc), physics_version=PHYSICS_VERSION,
               closing_speed_ms=closing,
               closing_speed_note="projectile centre of mass towards the target centre of "
                                  "mass, along the collision axis, at t_stop (positive: "
                                  "approaching)")
    io.write_json_atomic(record_path(sc, tier, out_root or UNFINISHED), rec)
    return rec


def _run_job(args):
    sc, tier, root, threads, max_wall_s, early_stop, settings, material, version = args
    rec = run_scenario(sc, tier, root, threads, max_wall_s, early_stop=early_stop,
                       settings=settings, material=material, physics_version=version)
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


def sweep(scenarios, tier: str, root: Path | None = None, workers: int | None = None,
          threads: int | None = None, scheduler: str | None = None,
          max_wall_s: float | None = None, progress: bool = True, rerun_failed: bool = False,
          early_stop: bool = True, settings: dict | None = None,
          material: dict | None = None, physics_version: int | None = None):
    """Run every scenario without a finished record at ``tier``; returns the records.

    Local: a process pool of ``workers`` (default: cores // threads) with ``threads`` numba
    threads each (default: 1 per worker when several scenarios are pending, else all
    cores, at most NUMBA_NUM_THREADS).  ``scheduler``: address of a dask.distributed
    scheduler to run the same jobs on a cluster ("local" starts a LocalCluster).  ``settings``, ``material``: see
    run_scenario (studies)."""
    from tqdm.auto import tqdm

    tier = tier_name(tier)
    version = check_version(PHYSICS_VERSION if physics_version is None else physics_version)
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
    jobs = [(s, tier, root, threads, max_wall_s, early_stop, settings, material, version)
            for s in todo]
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
    return {s: recs[s] for s in dict.fromkeys(scenarios) if s in recs}


def bisect_threshold(config, tier: str, tol: float = 0.25, root: Path | None = None,
                     bracket: Bracket | None = None, max_runs: int = 12,
                     threads: int | None = None, progress: bool = False,
                     v_max: float = 30.0, settings: dict | None = None,
                     checkpoint: bool = False, physics_version: int | None = None,
                     **lattice) -> dict:
    """Our v_th of a configuration (phi, R_t, R_p) to +-tol, starting from a bracket
    (default: the published one; one-sided brackets are widened by factors of 1.5, never
    beyond ``v_max``: the paper's model holds only below the sound speed of SiO2 dust,
    about 30 m/s, so a configuration still growing at v_max gets the lower limit v_max).
    ``lattice``: Scenario fields of the lattice study (lattice, anchor, rotate_*, jitter);
    ``settings``: a numerical-setting study (NumericalSettings fields; give its own root).
    ``checkpoint`` (3-D tiers; ignored by the ghost solvers): each run keeps its state beside
    its record, so a bisection killed mid-run (SIGTERM, a session's end) continues that run
    where it stopped when called again, instead of starting it over."""
    from .scenes import validate_bodies
    phi, R_t, R_p = config
    validate_bodies(R_t, R_p, phi)
    tier_name(tier)
    checks.positive("tol", tol, "m/s")
    checks.whole("max_runs", max_runs, 1)
    from .scenes import V_MAX
    checks.number("v_max", v_max, 0.0, V_MAX, lo_open=True, unit="m/s")
    for name, v in (("bracket.v_grow", bracket and bracket.v_grow),
                    ("bracket.v_frag", bracket and bracket.v_frag)):
        if v is not None:
            checks.number(name, v, 0.0, V_MAX, lo_open=True, unit="m/s")
    if root is not None:
        checks.writable_dir("root", root)
    version = check_version(PHYSICS_VERSION if physics_version is None else physics_version)
    checkpoint = checkpoint and tier_geometry(tier) == "3d"
    b = bracket or published_brackets().get(config) or Bracket(None, None)
    lo = b.v_grow if b.v_grow is not None else (b.v_frag / 1.5 if b.v_frag else 5.0)
    hi = b.v_frag if b.v_frag is not None else min(lo * 1.5, max(v_max, lo))
    runs = []

    def outcome(v):
        sc = Scenario(phi, R_t, R_p, round(v, 4), **lattice)
        rec = load_records(tier, root, version).get(sc) or run_scenario(
            sc, tier, root, threads, settings=settings, checkpoint=checkpoint,
            physics_version=version)
        if rec.get("status") != "ok":
            raise RuntimeError(f"{sc.name} at {tier}: {rec.get('status')} {rec.get('error')}")
        runs.append((sc.v, bool(rec["growth"])))
        return bool(rec["growth"])

    while not outcome(lo) and len(runs) < max_runs:
        hi, lo = lo, lo / 1.5
    while outcome(hi) and len(runs) < max_runs:
        if hi >= v_max:
            return dict(config=config, v_th=None, err=None, v_grow=hi, v_frag=None,
                        runs=runs, converged=False)
        lo, hi = hi, min(hi * 1.5, v_max)
    while hi - lo > 2 * tol + 1e-9 and len(runs) < max_runs:
        mid = round(0.5 * (lo + hi), 4)
        if outcome(mid):
            lo = mid
        else:
            hi = mid
    ours = Bracket(lo, hi)
    return dict(config=config, v_th=ours.v_th, err=ours.err, v_grow=lo, v_frag=hi, runs=runs,
                converged=hi - lo <= 2 * tol + 1e-9)


# ---------------------------------------------------------------------- comparison ---
def power_law_fit(x, y, yerr=None):
    """v = eta x^sigma by scipy curve_fit (in log space when errors are absent)."""
    from scipy.optimize import curve_fit
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if len(x) < 3:
        return None
    sig = None if yerr is None else np.maximum(np.asarray(yerr, float), 1e-3)
    p, cov = curve_fit(lambda t, e, s: e * t ** s, x, y, p0=(y[0] * x[0] ** 0.7, -0.7),
                       sigma=sig, absolute_sigma=sig is not None, maxfev=20000)
    err = np.sqrt(np.diag(cov))
    return dict(eta=float(p[0]), eta_err=float(err[0]), sigma=float(p[1]),
                sigma_err=float(err[1]), n=int(len(x)))


def compare(tier: str, root: Path | None = None, out_dir: Path | None = None,
            physics_version: int | None = None) -> dict:
    """Per-row agreement, per-configuration thresholds and refitted power laws.

    Returns a dict with 'rows', 'configs', 'fits' and 'summary'; writes rows.csv,
    configs.csv and fits.csv under ``out_dir`` when given."""
    tier = tier_name(tier)
    rows = published_runs()
    physics_version = physics_version or PHYSICS_VERSION  # reading: any version's records
    recs = load_records(tier, root, physics_version)
    pub_b = published_brackets(rows)
    row_out = []
    for r in rows:
        sc = r["scenario"]
        rec = recs.get(sc)
        ok = rec is not None and rec.get("status") == "ok"
        g = bool(rec["growth"]) if ok else None
        row_out.append(dict(table=r["table"], name=r["name"], phi=sc.phi, R_t_cm=sc.R_t * 100,
                            R_p_cm=sc.R_p * 100, v_ms=sc.v, published=r["growth"],
                            ours=g, agree=None if g is None else g == r["growth"],
                            published_neutral=r["neutral"],
                            ours_neutral=rec.get("neutral") if ok else None,
                            m1_over_mt=(rec["m1"] / rec["m_t"]) if ok else None,
                            E_diss_frac=(rec["E_diss"] / rec["E_init"]) if ok else None,
                            phi_largest=rec.get("phi_largest") if ok else None,
                            wall_s=rec.get("wall_s") if rec else None,
                            status=rec.get("status") if rec else "missing"))
    conf_out = []
    for c, pb in pub_b.items():
        # table rows and extra (bisection) runs of the configuration, paper's lattice
        ob = lattice_bracket(recs, c)
        inside = None
        delta = None
        if pb.v_th is not None and ob.v_th is not None:
            inside = pb.v_grow <= ob.v_th <= pb.v_frag
            delta = ob.v_th - pb.v_th
        conf_out.append(dict(phi=c[0], R_t_cm=c[1] * 100, R_p_cm=c[2] * 100,
                             published=pb.describe(), published_v_grow=pb.v_grow,
                             published_v_frag=pb.v_frag, ours_v_grow=ob.v_grow,
                             ours_v_frag=ob.v_frag, published_v_th=pb.v_th,
                             published_err=pb.err, ours=ob.describe() if ob.kind != "none" else "",
                             ours_v_th=ob.v_th, ours_err=ob.err,
                             ours_kind=ob.kind,
                             inside_published_bracket=inside, delta_v_th=delta))
    fits = []
    with open(PUBLISHED / "fits.csv") as f:
        pub_fits = {float(r["phi"]): r for r in csv.DictReader(f)}
    for phi, pf in pub_fits.items():
        sel = [c for c in conf_out if c["phi"] == phi and c["R_t_cm"] == 10.0
               and c["ours_v_th"] is not None]
        rp = [c["R_p_cm"] for c in sel]
        vt = [c["ours_v_th"] for c in sel]
        er = [c["ours_err"] for c in sel]
        mp = [4 / 3 * math.pi * x ** 3 * phi * 2.0 for x in rp]  # grams (rho_s = 2 g/cm^3)
        fr = power_law_fit(rp, vt, er) if len(sel) >= 3 else None
        fm = power_law_fit(mp, vt, er) if len(sel) >= 3 else None
        fits.append(dict(phi=phi, n=len(sel),
                         eta_r=fr and fr["eta"], eta_r_err=fr and fr["eta_err"],
                         sigma_r=fr and fr["sigma"], sigma_r_err=fr and fr["sigma_err"],
                         eta_m=fm and fm["eta"], eta_m_err=fm and fm["eta_err"],
                         sigma_m=fm and fm["sigma"], sigma_m_err=fm and fm["sigma_err"],
                         pub_eta_r=float(pf["eta_r"]), pub_sigma_r=float(pf["sigma_r"]),
                         pub_eta_m=float(pf["eta_m"]), pub_sigma_m=float(pf["sigma_m"])))
    simulated = [r for r in row_out if r["agree"] is not None]
    distinct = {(r["phi"], r["R_t_cm"], r["R_p_cm"], r["v_ms"]): r for r in simulated}
    both = [c for c in conf_out if c["inside_published_bracket"] is not None]
    summary = dict(tier=tier, geometry=tier_geometry(tier),
                   spacing_mm=TIERS[tier] * PAPER_SPACING_MM,
                   physics_version=physics_version, rows=len(row_out),
                   rows_simulated=len(simulated),
                   rows_agree=sum(r["agree"] for r in simulated),
                   growth_rows_simulated=sum(bool(r["published"]) for r in simulated),
                   growth_rows_agree=sum(r["agree"] for r in simulated if r["published"]),
                   fragmentation_rows_simulated=sum(not r["published"] for r in simulated),
                   fragmentation_rows_agree=sum(r["agree"] for r in simulated
                                                if not r["published"]),
                   distinct_simulated=len(distinct),
                   distinct_agree=sum(r["agree"] for r in distinct.values()),
                   configs=len(conf_out), configs_with_both=len(both),
                   configs_inside_bracket=sum(c["inside_published_bracket"] for c in both),
                   wall_s_total=float(sum(r.get("wall_s") or 0 for r in recs.values())))
    res = dict(summary=summary, rows=row_out, configs=conf_out, fits=fits)
    if out_dir:
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        for key in ("rows", "configs", "fits"):
            _write_csv(out_dir / f"{key}.csv", res[key])
        io.write_json_atomic(out_dir / "summary.json", summary)
    return res


def version_summary(tier: str, physics_version: int, root: Path | None = None) -> dict:
    """One physics version at one tier, as the fidelity chapter compares versions: table
    rows and distinct runs agreeing (growth and fragmentation rows apart), thresholds inside
    the published bracket, mean |v_th - published| per filling factor, the median share of
    E_init taken by the artificial viscosity, the largest filling factor reached and the
    wall time per run (table rows only; configurations bracketed by both)."""
    res = compare(tier, root=root, physics_version=physics_version)
    recs = load_records(tier, root, physics_version)
    table = {r["scenario"] for r in published_runs()}
    ok = [r for s, r in recs.items() if s in table and r.get("status") == "ok"]
    by_phi = defaultdict(list)
    for c in res["configs"]:
        if c["delta_v_th"] is not None:
            by_phi[c["phi"]].append(abs(c["delta_v_th"]))
    s = res["summary"]

    def med(vals):
        vals = [v for v in vals if v is not None]
        return float(np.median(vals)) if vals else None
    return dict(tier=s["tier"], physics_version=physics_version,
                distinct=f"{s['distinct_agree']}/{s['distinct_simulated']}",
                rows=f"{s['rows_agree']}/{s['rows_simulated']}",
                growth_rows=f"{s['growth_rows_agree']}/{s['growth_rows_simulated']}",
                fragmentation_rows=(f"{s['fragmentation_rows_agree']}/"
                                    f"{s['fragmentation_rows_simulated']}"),
                thresholds_inside=f"{s['configs_inside_bracket']}/{s['configs_with_both']}",
                mean_abs_dv_by_phi={f"{k:g}": float(np.mean(v))
                                    for k, v in sorted(by_phi.items())},
                av_share_median=med([(r.get("energy") or {}).get("artificial_viscosity", 0.0)
                                     / r["E_init"] for r in ok if r.get("E_init")]),
                phi_max_median=med([max(r["history"]["phi_max"]) for r in ok
                                    if r.get("history", {}).get("phi_max")]),
                wall_s_median=med([r.get("wall_s") for r in ok]), runs=len(ok))


def _write_csv(path: Path, rows: list[dict]):
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="") as f:
        if rows:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    os.replace(tmp, path)


def format_comparison(res: dict) -> str:
    s = res["summary"]
    lines = [f"tier {s['tier']} (spacing {s['spacing_mm']:.2f} mm, physics v{s['physics_version']}):",
             f"  table rows: {s['rows_agree']}/{s['rows_simulated']} agree "
             f"({s['rows_simulated']} of {s['rows']} simulated); distinct runs "
             f"{s['distinct_agree']}/{s['distinct_simulated']}",
             f"  thresholds: {s['configs_inside_bracket']}/{s['configs_with_both']} "
             f"configurations have our v_th inside the published bracket",
             "  disagreeing rows:"]
    seen = set()
    for r in res["rows"]:
        if r["agree"] is False and r["name"] not in seen:
            seen.add(r["name"])
            lines.append(f"    {r['name']}: paper {r['published']}, ours "
                         f"{'Yes' if r['ours'] else 'No'} (m1/m_t = {r['m1_over_mt']:.3f})")
    lines.append("  thresholds (published | ours | delta):")
    for c in res["configs"]:
        if c["ours"]:
            d = "" if c["delta_v_th"] is None else f"{c['delta_v_th']:+.2f}"
            lines.append(f"    {c['R_t_cm']:g}cm-{c['R_p_cm']:g}cm-{c['phi'] * 100:g}%: "
                         f"{c['published']:>12} | {c['ours']:>12} | {d}")
    lines.append("  power-law fits v_th = eta R_p^sigma (R_p in cm), ours vs paper:")
    for f in res["fits"]:
        if f["eta_r"] is not None:
            lines.append(f"    phi={f['phi']:.2f}: eta_r {f['eta_r']:.1f}+-{f['eta_r_err']:.1f} "
                         f"(paper {f['pub_eta_r']:g}), sigma_r {f['sigma_r']:.2f}+-"
                         f"{f['sigma_r_err']:.2f} (paper {f['pub_sigma_r']:g}), n={f['n']}")
        else:
            lines.append(f"    phi={f['phi']:.2f}: too few thresholds ({f['n']}) to fit")
    return "\n".join(lines)


def format_side_by_side(results: list) -> str:
    """Several tiers (3-D and axisymmetric) in one table: agreement per tier, then every
    configuration's published bracket beside each tier's."""
    head = [f"{r['summary']['tier']} ({r['summary']['geometry']}, "
            f"{r['summary']['spacing_mm']:.2f} mm)" for r in results]
    lines = ["tier: distinct runs agreeing with the paper / simulated; thresholds inside the "
             "published bracket / bracketed"]
    for h, r in zip(head, results):
        s = r["summary"]
        lines.append(f"  {h}: {s['distinct_agree']}/{s['distinct_simulated']}; "
                     f"{s['configs_inside_bracket']}/{s['configs_with_both']}")
    tiers = [r["summary"]["tier"] for r in results]
    lines.append("configuration".ljust(16) + "published".rjust(15)
                 + "".join(t.rjust(22) for t in tiers))
    by = [{(c["phi"], c["R_t_cm"], c["R_p_cm"]): c for c in r["configs"]} for r in results]
    for key, c in by[0].items():
        if not any(b[key]["ours"] for b in by):
            continue
        lines.append(f"{c['R_t_cm']:g}cm-{c['R_p_cm']:g}cm-{c['phi'] * 100:g}%".ljust(16)
                     + c["published"].rjust(15)
                     + "".join((b[key]["ours"] or "-").rjust(22) for b in by))
    return "\n".join(lines)


# ------------------------------------------------------------------------ CI check ---
BASELINES = data_root() / "baselines"


def outcome_agreement(recs: dict, rows=None) -> dict:
    """Agreement of records (by Scenario) with the published outcome of each distinct run."""
    pub = {}
    for r in rows or published_runs():
        pub[r["scenario"]] = r["growth"]
    ok = {s: bool(r["growth"]) for s, r in recs.items() if r.get("status") == "ok"}
    agree = {s.name: ok[s] == pub[s] for s in ok if s in pub}
    return dict(simulated=len(agree), agree=int(sum(agree.values())),
                per_run={k: bool(v) for k, v in sorted(agree.items())},
                outcomes={s.name: g for s, g in sorted(ok.items(), key=lambda t: t[0].name)})


def lattice_records(recs: dict, config, lattice: str = "cubic", anchor: str = "corner",
                    jitter: float = 0.0) -> dict:
    """The finished records of a configuration on one (unrotated) lattice."""
    return {s: r for s, r in recs.items()
            if s.config == config and r.get("status") == "ok"
            and s.lattice == lattice and s.anchor == anchor and s.jitter == jitter
            and not s.rotate_target and not s.rotate_projectile}


def lattice_bracket(recs: dict, config, lattice: str = "cubic", anchor: str = "corner",
                    jitter: float = 0.0) -> Bracket:
    """Our bracket of a configuration from the records of one (unrotated) lattice."""
    return bracket_of([(s.v, bool(r["growth"])) for s, r in
                       lattice_records(recs, config, lattice, anchor, jitter).items()])



def geometry_agreement(tier_a: str, tier_b: str, root: Path | None = None) -> dict:
    """Validate one tier against another (the axisymmetric against the 3-D one at the same
    spacing): outcome of every scenario simulated in both, largest-fragment masses, and the
    thresholds of configurations bracketed in both.  Returns dict(rows, configs, summary)."""
    ra, rb = load_records(tier_a, root), load_records(tier_b, root)
    rows = []
    for sc in sorted(set(ra) & set(rb), key=lambda s: (s.config, s.v)):
        a, b = ra[sc], rb[sc]
        if a.get("status") != "ok" or b.get("status") != "ok":
            continue
        if sc.lattice != "cubic" or sc.rotate_target or sc.rotate_projectile:
            continue
        rows.append(dict(name=sc.name, phi=sc.phi, R_t_cm=sc.R_t * 100, R_p_cm=sc.R_p * 100,
                         v_ms=sc.v, anchor=sc.anchor, growth_a=bool(a["growth"]),
                         growth_b=bool(b["growth"]), agree=bool(a["growth"]) == bool(b["growth"]),
                         m1_mt_a=a["m1"] / a["m_t"], m1_mt_b=b["m1"] / b["m_t"],
                         phi_largest_a=a.get("phi_largest"), phi_largest_b=b.get("phi_largest"),
                         wall_a=a.get("wall_s"), wall_b=b.get("wall_s")))
    pub = published_brackets()
    configs = []
    for c in sorted({s.config for s in ra} & {s.config for s in rb}):
        ba, bb = lattice_bracket(ra, c), lattice_bracket(rb, c)
        pb = pub.get(c)
        within = None
        if ba.v_th is not None and bb.v_th is not None and pb is not None and pb.err:
            within = abs(ba.v_th - bb.v_th) <= 2 * pb.err  # one published bracket width
        configs.append(dict(phi=c[0], R_t_cm=c[1] * 100, R_p_cm=c[2] * 100,
                            a=ba.describe() if (ba.v_grow or ba.v_frag) else "",
                            b=bb.describe() if (bb.v_grow or bb.v_frag) else "",
                            v_th_a=ba.v_th, v_th_b=bb.v_th,
                            delta=(ba.v_th - bb.v_th) if ba.v_th and bb.v_th else None,
                            published=pb.describe() if pb else "",
                            within_published_width=within))
    both = [c for c in configs if c["within_published_width"] is not None]
    table = {r["scenario"].name for r in published_runs()}
    for r in rows:
        r["table_row"] = r["name"] in table and r["anchor"] == "corner"
    tab = [r for r in rows if r["table_row"]]
    summary = dict(tier_a=tier_name(tier_a), tier_b=tier_name(tier_b), rows=len(rows),
                   agree=sum(r["agree"] for r in rows), table_rows=len(tab),
                   table_agree=sum(r["agree"] for r in tab),
                   table_growth_a_frag_b=sum(r["growth_a"] and not r["growth_b"] for r in tab),
                   table_frag_a_growth_b=sum(r["growth_b"] and not r["growth_a"] for r in tab),
                   growth_a_frag_b=sum(r["growth_a"] and not r["growth_b"] for r in rows),
                   frag_a_growth_b=sum(r["growth_b"] and not r["growth_a"] for r in rows),
                   configs_both=len(both),
                   configs_within=sum(c["within_published_width"] for c in both),
                   wall_a=float(sum(r["wall_a"] or 0 for r in rows)),
                   wall_b=float(sum(r["wall_b"] or 0 for r in rows)))
    return dict(rows=rows, configs=configs, summary=summary)


def baseline_name(tier: str, physics_version: int) -> str:
    """File name of a tier's CI baseline: x4.json for the default version, else
    x4-p<version>.json."""
    t = tier_name(tier)
    return f"{t}.json" if physics_version == PHYSICS_VERSION else f"{t}-p{physics_version}.json"


def make_baseline(tier: str, scenarios, root: Path | None = None,
                  physics_version: int | None = None) -> dict:
    """Baseline from the committed records of ``scenarios`` at ``tier`` (what we measured)."""
    physics_version = physics_version or PHYSICS_VERSION  # reading: any version's records
    recs = load_records(tier, root, physics_version)
    missing = [s.name for s in scenarios if s not in recs]
    if missing:
        raise ValueError(f"no record at tier {tier} for: {', '.join(missing)}")
    sel = {s: recs[s] for s in scenarios}
    ag = outcome_agreement(sel)
    return dict(tier=tier_name(tier), physics_version=physics_version,
                scenarios=[asdict(s) for s in scenarios], agree=ag["agree"],
                simulated=ag["simulated"], outcomes=ag["outcomes"],
                wall_s=float(sum(expected_wall(r) for r in sel.values())),  # with early stop
                numba_threads=1)


def decision_of(rec: dict, rule=None):
    """(t, m1, wall) at which ``rule`` (default: the current DecisionRule) decides growth in
    a full-length record, replayed from its history; the wall pro rata of simulated time
    (steps cost about the same).  None when the rule never decides or the record cannot
    tell (early-stopped, or older than the tight-link history)."""
    from .simulation import DecisionRule
    h = rec.get("history", {})
    if rec.get("early_stop", True) or "m1_tight" not in h:
        return None
    i = (rule or DecisionRule()).decide(h, rec["E_init"], rec["m_t"])
    if i is None:
        return None
    t = h["t"][i]
    return t, h["m1"][i], rec["wall_s"] * t / rec["t_stop"]


def expected_wall(rec: dict) -> float:
    """Wall time of a run with early stop: a full-length growth record's wall up to the
    current rule's decision, else its measured wall."""
    d = decision_of(rec) if rec.get("growth") else None
    return float(d[2]) if d else float(rec.get("wall_s") or 0.0)


def validate_early_stop(tiers=("x4", "x3", "x2"), root: Path | None = None,
                        mass_tol: float = 0.01, rule=None) -> dict:
    """Check a growth-decision rule (default: simulation.DecisionRule()) against every
    full-length run of the given tiers, after the fact from each record's history: the
    rule must never decide in a run that later fragments, and m1 at the decision must be
    within ``mass_tol`` of m1 at the end.  Returns per-run rows and a summary (runs,
    decided, false decisions, worst mass change, wall time saved)."""
    from .simulation import DecisionRule
    rule = rule or DecisionRule()
    rows = []
    for tier in ([tiers] if isinstance(tiers, str) else tiers):
        for sc, r in sorted(load_records(tier, root).items(), key=lambda t: t[0].name):
            if (r.get("status") != "ok" or r.get("early_stop", True)
                    or "m1_tight" not in r.get("history", {})):
                continue
            d = decision_of(r, rule)
            dec = d is not None
            t_dec, w_dec = (d[0], d[2]) if dec else (None, None)
            dm = abs(d[1] - r["m1"]) / r["m1"] if dec else None
            rows.append(dict(tier=tier_name(tier), name=sc.name, phi=sc.phi,
                             R_t_cm=sc.R_t * 100, R_p_cm=sc.R_p * 100, v=sc.v,
                             growth=bool(r["growth"]), stop_reason=r["stop_reason"],
                             t_stop=r["t_stop"], t_decided=t_dec,
                             changed=bool(dec and not r["growth"]), m1_rel_change=dm,
                             wall_s=r["wall_s"], wall_s_decided=w_dec))
    dec = [x for x in rows if x["t_decided"] is not None]
    grow = [x for x in rows if x["growth"]]
    wall_full = sum(x["wall_s"] for x in rows)
    wall_es = sum(x["wall_s_decided"] if x["t_decided"] is not None else x["wall_s"]
                  for x in rows)
    worst = max((x["m1_rel_change"] for x in dec), default=None)
    summary = dict(tiers=[tier_name(t) for t in ([tiers] if isinstance(tiers, str) else tiers)],
                   rule=asdict(rule), runs=len(rows), growth_runs=len(grow),
                   fragmentation_runs=len(rows) - len(grow), decided=len(dec),
                   false_decisions=sum(x["changed"] for x in rows),
                   undecided_growth=[x["name"] for x in grow if x["t_decided"] is None],
                   worst_m1_rel_change=worst, mass_tol=mass_tol,
                   passed=bool(rows) and not any(x["changed"] for x in rows)
                   and (worst is None or worst <= mass_tol),
                   wall_s_full=wall_full, wall_s_early_stop=wall_es,
                   median_t_decided=float(np.median([x["t_decided"] for x in dec]))
                   if dec else None)
    return dict(summary=summary, rows=rows)


def budgeted_subset(tier: str, budget_s: float, workers: int = 2,
                    root: Path | None = None) -> list[Scenario]:
    """Bracketing pairs of as many configurations as fit in ``budget_s`` of wall time on
    ``workers`` single-thread workers, cheapest configurations first (measured walls of
    the committed records at ``tier``)."""
    recs = load_records(tier, root)
    by = defaultdict(list)
    for s in bracketing_scenarios():
        by[s.config].append(s)
    cost = {}
    for c, ss in by.items():
        if all(s in recs and recs[s].get("status") == "ok" for s in ss):
            cost[c] = sum(expected_wall(recs[s]) for s in ss)
    chosen, total = [], 0.0
    for c in sorted(cost, key=cost.get):
        if (total + cost[c]) / workers > budget_s:
            break
        total += cost[c]
        chosen.extend(by[c])
    return chosen


def read_baseline(path) -> dict:
    """A CI baseline, checked: a missing or damaged file, or one without scenarios, raises
    io.DamagedFile naming it (a check against nothing must not pass)."""
    base = io.read_json_object(path, "baseline")
    need = {"tier": str, "physics_version": int, "scenarios": list, "agree": int,
            "simulated": int, "outcomes": dict}
    for k, typ in need.items():
        if not isinstance(base.get(k), typ) or isinstance(base.get(k), bool):
            raise io.DamagedFile(f"baseline {path} is damaged: no {typ.__name__} '{k}'")
    if not base["scenarios"]:
        raise io.DamagedFile(f"baseline {path} lists no scenarios: it would check nothing")
    try:
        [Scenario(**s) for s in base["scenarios"]]
        tier_name(base["tier"])
    except (TypeError, ValueError) as e:
        raise io.DamagedFile(f"baseline {path} is damaged: {e}") from None
    return base


def ci_check(baseline: Path, root: Path, workers: int = 2, progress: bool = True) -> dict:
    """Re-simulate the baseline's scenarios from scratch under ``root`` and compare.

    Fails (``passed`` False) if the outcome agreement with the published tables falls
    below the committed baseline.  Outcome changes against the baseline are listed.  The
    runs use the physics version the baseline was measured with."""
    base = read_baseline(baseline)
    version = check_version(base["physics_version"])  # the version it was measured with
    scen = [Scenario(**s) for s in base["scenarios"]]
    t0 = time.perf_counter()
    recs = sweep(scen, base["tier"], root=root, workers=workers, threads=1,
                 progress=progress, physics_version=version)
    ag = outcome_agreement(recs)
    changed = {k: (base["outcomes"].get(k), v) for k, v in ag["outcomes"].items()
               if base["outcomes"].get(k) != v}
    failed = [s.name for s, r in recs.items() if r.get("status") != "ok"]
    return dict(passed=ag["agree"] >= base["agree"] and not failed, agree=ag["agree"],
                simulated=ag["simulated"], baseline_agree=base["agree"],
                baseline_simulated=base["simulated"], changed=changed, failed=failed,
                wall_s=time.perf_counter() - t0)


def book_summary(res: dict, configs) -> dict:
    """The numbers a book page shows: agreement counts and each configuration's brackets."""
    s = res["summary"]
    keep = ("tier", "physics_version", "distinct_simulated", "distinct_agree",
            "configs_with_both", "configs_inside_bracket")
    return dict({k: s[k] for k in keep},
                configs=[{k: c[k] for k in ("phi", "R_t_cm", "R_p_cm", "published", "ours")}
                         for c in configs])


def book_stamp(res: dict, configs) -> None:
    """Print the page's numbers as one JSON line (``book-stamp: {...}``) so that a test can
    recompute them from the committed records and fail when book and records differ."""
    print("book-stamp: " + json.dumps(book_summary(res, configs), sort_keys=True))


def near_threshold(recs: dict, config) -> dict:
    """Our runs of a configuration closest to its threshold: the fastest growth run and the
    slowest fragmentation run (the paper's lattice: cubic, corner-anchored, unrotated, no
    jitter; None where a side is missing)."""
    runs = sorted(((s.v, r) for s, r in lattice_records(recs, tuple(config)).items()),
                  key=lambda t: t[0])
    grow = [r for v, r in runs if r["growth"]]
    frag = [r for v, r in runs if not r["growth"]]
    return dict(growth=grow[-1] if grow else None, fragmentation=frag[0] if frag else None)


def record_row(rec: dict) -> dict:
    """The quantities a figure reads from one result record (flat dict)."""
    sc = rec["scenario"]
    from .diagnostics import e_diss_max
    return dict(name=rec["name"], phi=sc["phi"], R_t_cm=sc["R_t"] * 100,
                R_p_cm=sc["R_p"] * 100, v=sc["v"], growth=bool(rec["growth"]),
                neutral=bool(rec.get("neutral")), m1_over_mt=rec["m1"] / rec["m_t"],
                E_diss=rec["E_diss"], E_init=rec["E_init"],
                E_diss_percent=100.0 * rec["E_diss"] / float(e_diss_max(rec["m_t"],
                                                                       rec["m_p"], sc["v"])),
                phi_largest=rec["phi_largest"], wall_s=rec["wall_s"],
                t_stop=rec["t_stop"], stop_reason=rec["stop_reason"])


# ------------------------------------------------------------------------ snapshots ---
SNAPSHOTS = data_root() / "snapshots"


def snapshot_path(sc: Scenario, tier: str, root: Path | None = None) -> Path:
    return (root or SNAPSHOTS) / tier_name(tier) / f"p{PHYSICS_VERSION}" / (
        sc.stem(tier_spacing(tier)) + ".h5")


def snapshot_run(sc: Scenario, tier: str, t_end: float = 0.3, root: Path | None = None,
                 simulate: bool = True) -> Path | None:
    """HDF5 snapshots (t = 0 and ``t_end``, not stopping at fragmentation) of a scenario for
    renders; reuses an existing file, or returns None when it is missing and ``simulate``
    is False."""
    from .simulation import run_collision
    path = snapshot_path(sc, tier, root)
    if path.exists():
        return path
    if not simulate:
        return None
    tmp = path.with_name(path.stem + ".partial.h5")
    rec = run_collision(scene_of(sc, tier), t_end=t_end, stop_on_fragmentation=False,
                        snapshot_path=tmp, progress=False)
    io.write_json_atomic(path.with_suffix(".json"),
                         {k: v for k, v in rec.items() if k not in ("history", "phi_histograms")})
    os.replace(tmp, path)
    tmp.with_suffix(".xdmf").unlink(missing_ok=True)
    io.reindex_snapshot(path)
    return path


# ------------------------------------------------------------------- convergence ---
def extrapolate_threshold(spacing, v_th, err, at=(0.0, PAPER_SPACING_MM), draws: int = 2000,
                          seed: int = 0) -> dict:
    """Richardson-style extrapolation of thresholds measured at several lattice spacings:
    fit v(D) = v0 + C D^p (p free with >= 3 spacings, else p = 1) and evaluate at the
    spacings ``at`` (default: the continuum limit and the paper's 2.6 mm).

    A threshold is only known inside its bracket, so the uncertainty comes from refitting
    ``draws`` times with each v_th drawn uniformly within +-err; returns the median and the
    16/84 % quantiles of each prediction and of p (fits that fail or give p outside
    [0.25, 6] are dropped and counted)."""
    import warnings

    from scipy.optimize import OptimizeWarning, curve_fit
    d = np.asarray(spacing, float)
    v = np.asarray(v_th, float)
    e = np.asarray(err, float)
    if len(d) < 2 or not (len(d) == len(v) == len(e)):
        raise ValueError("spacing, v_th and err need the same length >= 2")
    rng = np.random.default_rng(seed)
    at = np.atleast_1d(np.asarray(at, float))
    preds, ps, dropped = [], [], 0
    for k in range(draws):
        vk = v if k == 0 else v + rng.uniform(-1, 1, len(v)) * e
        try:
            if len(d) >= 3:
                with warnings.catch_warnings():  # 3 points, 3 parameters: no covariance
                    warnings.simplefilter("ignore", OptimizeWarning)
                    (v0, c, p), _ = curve_fit(lambda x, a, b, q: a + b * x ** q, d, vk,
                                              p0=(vk.min(), 0.1, 2.0), maxfev=5000)
            else:
                p = 1.0
                c = (vk[1] - vk[0]) / (d[1] - d[0])
                v0 = vk[0] - c * d[0]
        except RuntimeError:
            dropped += 1
            continue
        if not 0.25 <= p <= 6.0:
            dropped += 1
            continue
        preds.append(v0 + c * at ** p)
        ps.append(p)
    preds = np.array(preds)
    q = lambda a: dict(median=float(np.median(a)), lo=float(np.quantile(a, 0.16)),
                       hi=float(np.quantile(a, 0.84)))
    return dict(at_mm=at.tolist(), predictions=[q(preds[:, i]) for i in range(len(at))],
                order=q(np.array(ps)), fits=len(ps), dropped=dropped)
