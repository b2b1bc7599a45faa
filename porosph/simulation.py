"""Run control for collision scenes: stop rules, progress, snapshots, result records."""
from __future__ import annotations

import math
import time

import numpy as np

from . import diagnostics as dg
from .integrator import Integrator, NumericalSettings
from .io import SnapshotWriter, provenance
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
    return "_".join([s, f"d{params['spacing'] * 1000:g}mm"] + extra)


def dry_record(scene: CollisionScene, settings: NumericalSettings) -> dict:
    """The record of a scene before any simulation (``--dry-run``)."""
    return dict(name=scenario_name(scene.params), params=scene.params,
                settings=settings.__dict__.copy(), m_t=scene.m_t, m_p=scene.m_p,
                n_target=scene.n_t, n_projectile=scene.n_p, n_particles=scene.n_t + scene.n_p,
                E_init=scene.e_init, h=settings.h_factor * scene.spacing,
                provenance=provenance(), simulated=False)


def run_collision(scene: CollisionScene, settings: NumericalSettings | None = None,
                  t_end: float = 1.0, check_interval: float = 0.01,
                  stop_on_fragmentation: bool = True, snapshot_path=None,
                  snapshot_interval: float | None = None, progress: bool = True,
                  max_wall_s: float | None = None, link_factor: float = 1.0) -> dict:
    """Simulate a collision and return its result record (a JSON-able dict).

    Stops at ``t_end`` or, with ``stop_on_fragmentation``, as soon as the largest fragment
    is lighter than the initial target (the paper's rule: m1 < m_t).  Fragments are
    friends-of-friends groups with linking length ``link_factor`` x kernel support 2h."""
    from tqdm.auto import tqdm

    settings = settings or NumericalSettings()
    if not (t_end > 0 and math.isfinite(t_end)):
        raise ValueError(f"t_end={t_end} must be > 0 (seconds)")
    if not check_interval > 0:
        raise ValueError(f"check_interval={check_interval} must be > 0 (seconds)")
    rec = dry_record(scene, settings)
    wall0 = time.perf_counter()
    integ = Integrator(scene.particles, scene.spacing, settings)
    link = link_factor * SUPPORT * integ.h
    e0 = dg.energy_budget(integ.P)["total"]
    lin0, ang0 = dg.momentum(integ.P)
    pscale = scene.m_p * scene.v
    m_t = scene.m_t
    history = {k: [] for k in ("t", "m1", "m2", "E_kin_cm", "E_elastic", "E_plastic", "E_av",
                               "dt")}
    writer = SnapshotWriter(snapshot_path) if snapshot_path else None
    next_snap = math.inf
    if writer:
        writer.write(0, 0.0, integ.P, integ.p, np.zeros(integ.P.n, int), integ.rho_s)
        next_snap = snapshot_interval or math.inf
    next_check = check_interval
    stop_reason = "t_end"
    dts = []
    updates = 0

    def record_state():
        P = integ.P
        labels = dg.fragments(P.x, link)
        masses, ranked = dg.fragment_masses(labels, P.m)
        eb = dg.energy_budget(P)
        history["t"].append(integ.t)
        history["m1"].append(float(masses[0]))
        history["m2"].append(float(masses[1]) if len(masses) > 1 else 0.0)
        history["E_kin_cm"].append(eb["kinetic"] - eb["kinetic_cm_motion"])
        history["E_elastic"].append(eb["elastic"])
        history["E_plastic"].append(eb["plastic"])
        history["E_av"].append(eb["artificial_viscosity"])
        history["dt"].append(integ.dt)
        return masses, ranked

    bar = tqdm(total=t_end, unit="s", desc=rec["name"], disable=not progress,
               bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s [{elapsed}<{remaining}]")
    try:
        while integ.t < t_end - 1e-12:
            dt = integ.step()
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
                    writer.write(integ.steps, integ.t, integ.P, integ.p, ranked, integ.rho_s)
                    next_snap += snapshot_interval or math.inf
                while next_check <= integ.t:
                    next_check += check_interval
                if stop_on_fragmentation and masses[0] < m_t * (1.0 - 1e-9):
                    stop_reason = "fragmented"
                    break
            if max_wall_s is not None and time.perf_counter() - wall0 > max_wall_s:
                stop_reason = "wall_limit"
                break
    finally:
        bar.close()
    wall = time.perf_counter() - wall0
    P = integ.P
    finite = bool(np.isfinite(P.x).all() and np.isfinite(P.v).all())
    if finite:
        out, ranked = dg.analyse(P, scene.m_t, scene.m_p, scene.e_init, link)
        if writer and writer.last_step != integ.steps:
            writer.write(integ.steps, integ.t, P, integ.p, ranked, integ.rho_s)
    else:
        out = dict(growth=None, neutral=None)
        stop_reason = "nan"
    if writer:
        writer.close()
    eb = dg.energy_budget(P) if finite else {}
    lin, ang = dg.momentum(P)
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
        history=history, snapshot=str(snapshot_path) if snapshot_path else None)
    return rec
