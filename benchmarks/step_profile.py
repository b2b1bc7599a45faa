"""Where a collision step's time goes: neighbour rebuilds, state projection, correction,
pair loop, EOS/yield commit, kicks and drifts.

Runs the reference collision 10cm-6cm-35 % at 12.5 m/s at one tier for a number of steps
after contact (the bodies start touching: every step is a collision step) and prints the
share of each part of :meth:`porosph.sph.integrator.Integrator.step`, the rebuild interval and
the particle-updates per second of the pair loop alone and of the whole step.  Shares are
meaningful on a busy machine too; absolute rates only on a quiet one.

    python benchmarks/step_profile.py [--tier x2] [--steps 300] [--threads 2]
        [--physics-version 3] [--curve rows|morton] [--out F]

``--out`` appends the figures (with provenance) to a JSON file, e.g.
data/benchmarks/step_profile.json, which the performance chapter shows.
"""
from __future__ import annotations

import argparse
import time
from collections import defaultdict
from pathlib import Path

import numba

from porosph.sph import correction, equations, integrator; from porosph import physics; from porosph.solvers import symmetry
from porosph.replication import Scenario, scene_of, tier_geometry
from porosph.solvers.contract import solver_class

#: the parts of a step that profile() times (module attributes step() looks up per call)
_MODULE_PARTS = ((integrator, ("_kick", "_drift", "_predict", "_commit", "_project")),
                 (equations, ("rates_half", "rates")), (correction, ("correction_half",
                                                                     "correction_full")),
                 # the quarter solver's own parts (its list build, mirror images)
                 (symmetry, ("cell_order", "build_list", "pack_images", "mirror_tensor_rows",
                             "reflect_across")))
_LABELS = {"rates_half": "pair loop (rates_half)", "rates": "pair loop (rates)",
           "cell_order": "ghost list: cell sort", "build_list": "ghost list: build",
           "correction_half": "correction (half)", "correction_full": "correction (full)"}


def collision_solver(tier: str, version: int, curve: str = "rows", pairs: str | None = None):
    """The reference collision's solver at ``tier`` under a physics version (the
    axis-centred lattice for quarter tiers q<k>), its neighbour list ordered along
    ``curve``; ``pairs``: the solver's pair-list form ('half' | 'full'; default its own)."""
    anchor = "centred" if tier_geometry(tier) == "quarter" else "corner"
    scene = scene_of(Scenario(0.35, 0.10, 0.06, 12.5, anchor=anchor), tier)
    kw = {} if pairs is None else dict(pairs=pairs)
    it = solver_class(scene.geometry)(scene.particles, scene.spacing,
                                      physics.frozen_settings(version),
                                      material=physics.frozen_material(version), **kw)
    it.nlist.curve = curve
    it.nlist.offsets = None  # the first step rebuilds along that curve
    it._built = None  # (ghost-list solvers)
    return it


def profile(it, steps: int, warmup: int = 20) -> dict:
    """Time ``steps`` steps of solver ``it`` after ``warmup`` untimed ones: ms per step,
    particle-updates per second (whole step and pair loop), rebuild interval, list size and
    the share of each part."""
    for _ in range(warmup):  # compile and settle
        it.step()
    T = defaultdict(float)

    def timed(name, fn):
        def wrapper(*a, **kw):
            t0 = time.perf_counter()
            out = fn(*a, **kw)
            T[name] += time.perf_counter() - t0
            return out
        return wrapper

    saved = []
    for mod, names in _MODULE_PARTS:
        for name in names:
            saved.append((mod, name, getattr(mod, name)))
            setattr(mod, name, timed(_LABELS.get(name, name), getattr(mod, name)))
    it.nlist.rebuild = timed("neighbour rebuild", it.nlist.rebuild)
    it.nlist.needs_rebuild = timed("rebuild check", it.nlist.needs_rebuild)
    try:
        b0 = it.nlist.builds
        t0 = time.perf_counter()
        for _ in range(steps):
            it.step()
        wall = time.perf_counter() - t0
    finally:
        for mod, name, fn in saved:
            setattr(mod, name, fn)
        del it.nlist.rebuild, it.nlist.needs_rebuild
    n = it.P.n
    n_body = it.state()[0].n  # the whole body (4 n for the quarter solver)
    builds = it.nlist.builds - b0
    pair = sum(s for k, s in T.items() if k.startswith("pair loop"))
    return dict(n=n, n_body=n_body, steps=steps, threads=numba.get_num_threads(),
                rebuild_every_steps=steps / max(builds, 1),
                list_entries_per_particle=it.nlist.indices.size / n,
                ms_per_step=wall / steps * 1e3, updates_per_s=n * steps / wall,
                body_updates_per_s=n_body * steps / wall,
                pair_loop_updates_per_s=n * steps / pair if pair else None,
                shares={k: v / wall for k, v in T.items()})


def append_results(path: Path, rows, label: str = "") -> None:
    """Append benchmark rows, stamped with ``label`` and the provenance, to the JSON file
    ``path`` (its ``results`` list; created when missing), atomically."""
    from porosph import io
    old = io.read_json(path) if path.exists() else dict(results=[])
    stamp = dict(label=label, provenance=io.provenance())
    old["results"].extend(dict(r, **stamp) for r in rows)
    io.write_json_atomic(path, old)


def report(name: str, r: dict) -> None:
    print(f"{name}: {r['n']} particles, {r['steps']} steps, {r['threads']} thread(s), "
          f"rebuild every {r['rebuild_every_steps']:.1f} steps, "
          f"list entries/particle {r['list_entries_per_particle']:.1f}")
    print(f"  whole step: {r['updates_per_s']:.3g} particle-updates/s "
          f"({r['ms_per_step']:.1f} ms/step)")
    for k, s in sorted(r["shares"].items(), key=lambda kv: -kv[1]):
        if s > 0:
            print(f"    {k:26s} {100 * s:5.1f} %  {s * r['ms_per_step']:7.2f} ms/step")
    print(f"    {'other (Python, reorder)':26s} {100 * (1 - sum(r['shares'].values())):5.1f} %")
    if r["pair_loop_updates_per_s"]:
        print(f"  pair loop alone: {r['pair_loop_updates_per_s']:.3g} particle-updates/s")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tier", default="x2", help="3-D tier (x4, x3, x2, x1.5, x1)")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--warmup", type=int, default=20)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--physics-version", type=int, default=None,
                    help="frozen setting (default: the pipeline's)")
    ap.add_argument("--curve", default="rows", help="cell order of the neighbour list")
    ap.add_argument("--label", default="", help="free text stored with --out (e.g. the build)")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    numba.set_num_threads(a.threads)
    version = physics.check_version(a.physics_version or physics.PHYSICS_VERSION)
    r = profile(collision_solver(a.tier, version, a.curve), a.steps, a.warmup)
    report(f"{a.tier} v{version} {a.curve}", r)
    if a.out:
        append_results(a.out, [dict(tier=a.tier, physics_version=version, curve=a.curve, **r)],
                       a.label)


if __name__ == "__main__":
    main()
