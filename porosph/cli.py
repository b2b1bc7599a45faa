"""Command line: ``porosph run ...`` simulates one head-on collision and prints its record."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import __version__


def _directory(text: str) -> Path:
    """A path option: never empty (Path('') would be the current directory)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path: give a directory")
    return Path(text)


def _add_run(sub):
    p = sub.add_parser("run", help="simulate one head-on collision and print its JSON record")
    p.add_argument("--rt", type=float, default=10.0, help="target radius [cm] (default 10)")
    p.add_argument("--rp", type=float, default=6.0, help="projectile radius [cm] (default 6)")
    p.add_argument("--phi", type=float, default=0.35,
                   help="initial filling factor of both bodies, in (0.12, 0.58) (default 0.35)")
    p.add_argument("--v", type=float, default=12.5, help="collision speed [m/s] (default 12.5)")
    p.add_argument("--spacing-mm", type=float, default=12.0,
                   help="lattice spacing [mm] (paper: 2.6; default 12, a coarse demo)")
    p.add_argument("--lattice", default="cubic", help="cubic | hcp (default cubic)")
    p.add_argument("--anchor", default="corner",
                   help="corner (paper's counts) | centred (mirror-symmetric) (default corner)")
    p.add_argument("--geometry", default="3d",
                   help="3d | axisym (rings in (r, z), porosph.solvers.axisym; default 3d)")
    p.add_argument("--device", default="cpu",
                   help="cpu | gpu (3-D pair loop on a CUDA GPU, porosph.solvers.gpu; default cpu)")
    p.add_argument("--rotate-target", type=float, default=0.0, metavar="DEG",
                   help="rotate the target's lattice about the y axis, across the collision "
                        "axis [deg] (default 0)")
    p.add_argument("--rotate-projectile", type=float, default=0.0, metavar="DEG",
                   help="rotate the projectile's lattice about the y axis [deg] (default 0)")
    p.add_argument("--t-end", type=float, default=1.0, help="physical end time [s] (default 1)")
    p.add_argument("--check-interval", type=float, default=0.01,
                   help="time between fragment checks [s] (default 0.01)")
    p.add_argument("--no-stop", action="store_true",
                   help="run to --t-end even after fragmentation (m1 < m_t)")
    p.add_argument("--early-stop", action="store_true",
                   help="stop a growth run once decided (quiet and no crack opening; see "
                        "porosph.run.simulation.DecisionRule)")
    p.add_argument("--snapshot-interval", type=float, default=None, metavar="S",
                   help="write HDF5 snapshots (with an XDMF index) every S seconds into --out")
    p.add_argument("--out", type=_directory, default=None,
                   help="directory for record and snapshots")
    p.add_argument("--checkpoint", type=_directory, default=None, metavar="FILE.npz",
                   help="3-D runs: keep the run's state in FILE (every 10 min and on "
                        "--max-wall); started again with the same FILE, the run continues")
    p.add_argument("--max-wall", type=float, default=None, metavar="S",
                   help="stop after S seconds of wall time (with --checkpoint: pause)")
    p.add_argument("--dry-run", action="store_true", help="build the scene only")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--threads", type=int, default=None, help="numba threads")
    p.add_argument("--physics-version", type=int, default=None,
                   help="frozen setting and material model of this physics version "
                        "(porosph.physics; default: the pipeline's)")
    g = p.add_argument_group("numerical setting (frozen defaults; change only for studies)")
    g.add_argument("--h-factor", type=float, default=None,
                   help="smoothing length / lattice spacing, in [0.8, 3] (frozen: 1.2)")
    g.add_argument("--kernel", default=None, help="cubic | wendland (frozen: cubic)")
    g.add_argument("--alpha", type=float, default=None,
                   help="linear artificial viscosity, in [0, 10] (frozen: 1)")
    g.add_argument("--beta", type=float, default=None,
                   help="quadratic artificial viscosity, in [0, 20] (frozen: 2)")
    g.add_argument("--cfl", type=float, default=None,
                   help="Courant factor of the time step, in [0.001, 1] (frozen: the "
                        "physics version's)")
    p.set_defaults(func=cmd_run)


def _version(args) -> int:
    """The physics version a run uses: --physics-version, else its geometry's default."""
    from .physics import check_version, default_version
    from .scenes import GEOMETRIES
    if args.geometry not in GEOMETRIES:
        raise ValueError(f"--geometry {args.geometry!r} is unknown; valid: {list(GEOMETRIES)}")
    if args.physics_version is not None:
        return check_version(args.physics_version)
    return default_version(args.geometry)


def _settings(args):
    from .physics import frozen_settings
    kw = {k: getattr(args, k) for k in ("h_factor", "kernel", "alpha", "beta", "cfl")
          if getattr(args, k) is not None}
    try:
        return frozen_settings(_version(args), **kw)
    except (TypeError, ValueError) as e:
        raise ValueError(f"--{str(e).replace('_', '-')}") from None


def check_radii_cm(rt, rp) -> None:
    """--rt and --rp in the CLI's units (cm), before they become metres."""
    from . import checks
    from .scenes import R_MAX
    checks.number("--rt", rt, 0.0, R_MAX * 100, lo_open=True, unit="target radius, cm")
    checks.number("--rp", rp, 0.0, rt, lo_open=True,
                  unit=f"projectile radius, cm, at most --rt {rt:g}")


def check_out(out) -> None:
    from . import checks
    if out is not None:
        checks.writable_dir("--out", out)


def _check_run_args(args):
    """Every option of ``run`` checked before any work (one line naming it, exit 2)."""
    from . import checks
    from .scenes import validate_collision
    from .run.naming import record_stem
    from .run.simulation import check_run_options
    from .solvers.contract import solver_class
    from .scenes import MAX_PARTICLES, estimated_particles
    check_radii_cm(args.rt, args.rp)
    checks.positive("--spacing-mm", args.spacing_mm, "mm")
    n = estimated_particles(args.rt / 100.0, args.rp / 100.0, args.spacing_mm / 1000.0)
    if not n <= MAX_PARTICLES:
        raise ValueError(f"--spacing-mm {args.spacing_mm:g} is too fine for --rt {args.rt:g} "
                         f"--rp {args.rp:g}: about {n:.3g} particles, more than "
                         f"{MAX_PARTICLES:,} (memory)")
    try:
        validate_collision(args.rt / 100.0, args.rp / 100.0, args.phi, args.v,
                           args.spacing_mm / 1000.0)
    except ValueError as e:
        raise ValueError(str(e).replace("spacing=", "--spacing-mm (in metres) ")) from None
    for name in ("rotate_target", "rotate_projectile"):
        checks.number(f"--{name.replace('_', '-')}", getattr(args, name), -360, 360,
                      unit="degrees")
    if args.threads is not None:
        import numba
        checks.whole("--threads", args.threads, 1, numba.config.NUMBA_NUM_THREADS)
    check_out(args.out)
    if args.out is not None:
        checks.writable_file("--out (its record)", args.out / (record_stem(dict(
            R_t=args.rt / 100, R_p=args.rp / 100, phi=args.phi, v=args.v,
            spacing=args.spacing_mm / 1000)) + ".json"))
    if args.snapshot_interval is not None and args.out is None:
        raise ValueError("--snapshot-interval needs --out DIR")
    snap = None
    if args.snapshot_interval is not None:
        snap = args.out / (record_stem(dict(R_t=args.rt / 100, R_p=args.rp / 100,
                                            phi=args.phi, v=args.v,
                                            spacing=args.spacing_mm / 1000)) + ".h5")
    try:
        cls = solver_class(args.geometry, args.device)
    except ValueError as e:
        raise ValueError(f"--device {args.device}: {e}") from None
    if args.device == "gpu":
        from .solvers.gpu import cuda_module
        try:
            cuda_module()
        except RuntimeError as e:
            raise ValueError(f"--device gpu: {e}") from None
    if args.checkpoint is not None and not cls.checkpointable:
        raise ValueError(f"--checkpoint: checkpoints are implemented for 3-D and quarter "
                         f"scenes only, not --geometry {args.geometry}")
    check_run_options(args.t_end, args.check_interval, snap, args.snapshot_interval,
                      args.max_wall, 1.0, args.checkpoint)


def cmd_run(args) -> int:
    from . import io
    from .sph.integrator import set_threads
    from .scenes import collision
    from .run.simulation import dry_record, record_stem, run_collision

    from .physics import frozen_material
    settings = _settings(args)
    material = frozen_material(_version(args))
    _check_run_args(args)
    if args.threads is not None:
        set_threads(args.threads)
    scene = collision(args.rt / 100.0, args.rp / 100.0, args.phi, args.v,
                      args.spacing_mm / 1000.0, lattice=args.lattice, anchor=args.anchor,
                      rotate_target=args.rotate_target,
                      rotate_projectile=args.rotate_projectile, h_factor=settings.h_factor,
                      geometry=args.geometry)
    if args.dry_run:
        rec = dry_record(scene, settings)
    else:
        snap = None
        if args.snapshot_interval is not None:
            snap = args.out / (record_stem(scene.params) + ".h5")
        rec = run_collision(scene, settings, t_end=args.t_end,
                            check_interval=args.check_interval,
                            stop_on_fragmentation=not args.no_stop, snapshot_path=snap,
                            snapshot_interval=args.snapshot_interval, progress=not args.quiet,
                            early_stop=args.early_stop, max_wall_s=args.max_wall,
                            checkpoint_path=args.checkpoint, material=material,
                            device=args.device)
    if args.out is not None:
        io.write_json_atomic(args.out / (record_stem(scene.params) + ".json"), rec)
    print(io.dumps(rec))
    if rec.get("stop_reason") == "paused":
        print(f"porosph: {rec['name']} paused at t = {rec['t_stop']:.4f} s after "
              f"{rec['steps']} steps; run again with --checkpoint {args.checkpoint} to "
              "continue", file=sys.stderr)
    elif rec.get("simulated") and rec.get("growth") is None:
        print(f"porosph: {rec['name']} at {args.spacing_mm:g} mm: undecided (stop: "
              f"{rec['stop_reason']} at t = {rec['t_stop']:.3f} s, {rec['steps']} steps)",
              file=sys.stderr)
    elif rec.get("simulated"):
        verdict = "growth" if rec["growth"] else "no growth"
        if not rec["growth"] and rec["m1"] < rec["m_t"]:
            verdict = "fragmentation"
        print(f"porosph: {rec['name']} at {args.spacing_mm:g} mm: {verdict} "
              f"(m1 = {rec['m1']:.3f} kg vs m_t = {rec['m_t']:.3f} kg, "
              f"neutral={rec['neutral']}), stop: {rec['stop_reason']} at "
              f"t = {rec['t_stop']:.3f} s, {rec['steps']} steps, {rec['wall_s']:.1f} s wall",
              file=sys.stderr)
    return 0


def _add_version(p):
    p.add_argument("--physics-version", type=int, default=None,
                   help="records (and, for runs, the frozen setting) of this physics "
                        "version (porosph.physics; default: the pipeline's)")


def _add_pipeline(sub):
    p = sub.add_parser("sweep", help="simulate table rows at a resolution tier (resumable)")
    p.add_argument("--tier", default="ci",
                   help="x4..x1 (3-D), q4..q1 (quarter), a4..a0.5 (axisym), ci|book|paper|axisym")
    p.add_argument("--geometry", default=None,
                   help="3d | axisym: the tier of the same spacing in that geometry")
    p.add_argument("--subset", default="all",
                   help="all | brackets | drop | projectile_size | target_size | "
                        "constant_ratio | porosity")
    p.add_argument("--workers", type=int, default=None,
                   help="runs at once (default: cores / threads)")
    p.add_argument("--threads", type=int, default=None, help="numba threads per worker")
    p.add_argument("--scheduler", default=None,
                   help="dask.distributed scheduler address ('local' for a LocalCluster)")
    p.add_argument("--max-wall", type=float, default=None, help="per-run wall limit [s]")
    p.add_argument("--root", type=_directory, default=None, help="results root (data/results)")
    p.add_argument("--rerun-failed", action="store_true", help="rerun failed records' scenarios")
    p.add_argument("--full-length", action="store_true", help="growth runs to 1 s (validation)")
    p.add_argument("--checkpoint", action="store_true",
                   help="keep each run's state: a killed sweep resumes mid-run (3-D, quarter)")
    p.add_argument("--list", action="store_true", help="list the scenarios and exit")
    _add_version(p)
    p.set_defaults(func=cmd_sweep)
    c = sub.add_parser("compare", help="agreement of a tier's records with the tables")
    c.add_argument("--tier", default=["ci"], nargs="+",
                   help="one tier, or several (e.g. x4 a4 a1) for a side-by-side table")
    c.add_argument("--geometry", default=None, help="3d | axisym (see sweep)")
    c.add_argument("--root", type=_directory, default=None, help="results root (data/results)")
    c.add_argument("--out", type=_directory, default=None, help="directory for the CSV files")
    _add_version(c)
    c.set_defaults(func=cmd_compare)
    bl = sub.add_parser("baseline", help="write the CI baseline from committed records")
    bl.add_argument("--tier", default="ci", help="tier of the records (default ci = x4)")
    bl.add_argument("--subset", default="brackets",
                    help="table rows measured (see sweep --subset; default brackets)")
    bl.add_argument("--limit", type=int, default=None, help="first N scenarios of the subset")
    bl.add_argument("--budget-s", type=float, default=None,
                    help="choose the bracketing pairs that fit this wall time on 2 workers")
    bl.add_argument("--root", type=_directory, default=None, help="results root (data/results)")
    bl.add_argument("--out", type=_directory, default=None,
                    help="baseline file (default data/baselines/<tier>-p<version>.json)")
    _add_version(bl)
    bl.set_defaults(func=cmd_baseline)
    ck = sub.add_parser("check", help="re-simulate the CI subset and compare with the baseline")
    ck.add_argument("--baseline", type=_directory, default=None,
                    help="one baseline (default: those of the default and of the newest "
                         "physics version in data/baselines/)")
    ck.add_argument("--all", action="store_true", dest="every",
                    help="every baseline in data/baselines/ (older versions too)")
    ck.add_argument("--workers", type=int, default=2, help="runs at once (default 2)")
    ck.set_defaults(func=cmd_check)
    bk = sub.add_parser("book", help="execute every notebook with papermill and build the book")
    bk.set_defaults(func=cmd_book)
    b = sub.add_parser("bisect", help="our v_th of one configuration by bisection")
    b.add_argument("--rt", type=float, default=10.0, help="target radius [cm] (default 10)")
    b.add_argument("--rp", type=float, default=6.0, help="projectile radius [cm] (default 6)")
    b.add_argument("--phi", type=float, default=0.35,
                   help="initial filling factor, in (0.12, 0.58) (default 0.35)")
    b.add_argument("--tier", default="ci", help="resolution tier (see sweep; default ci)")
    b.add_argument("--geometry", default=None, help="3d | axisym (see sweep)")
    b.add_argument("--tol", type=float, default=0.25, help="half-width of the result [m/s]")
    b.add_argument("--root", type=_directory, default=None, help="results root (data/results)")
    b.add_argument("--lo", type=float, default=None,
                   help="start bracket: a speed expected to grow (default: published)")
    b.add_argument("--hi", type=float, default=None,
                   help="start bracket: a speed expected to fragment (default: published)")
    b.add_argument("--checkpoint", action="store_true",
                   help="3-D and quarter tiers: checkpoint each run beside its record, so "
                        "a bisection killed mid-run continues that run when started again")
    _add_version(b)
    b.set_defaults(func=cmd_bisect)
    st = sub.add_parser("study", help="run a study's missing bisections (resumable)")
    st.add_argument("name", choices=("timestep", "dissipation", "paper-spacing"))
    st.add_argument("--workers", type=int, default=2, help="parallel runs (default 2)")
    st.add_argument("--threads", type=int, default=2, help="paper-spacing: threads (default 2)")
    st.add_argument("--keep-unfinished", action="store_true", help="paper-spacing, dissipation: "
                    "write undecided runs' checkpoints as committable 'unfinished' records")
    st.set_defaults(func=cmd_study)


def cmd_baseline(args) -> int:
    from . import checks, io
    from . import replication as rp
    rp.tier_name(args.tier)
    if args.out is not None:
        checks.writable_file("--out", args.out)
    if args.limit is not None:
        checks.whole("--limit", args.limit, 1)
    if args.budget_s is not None:
        checks.positive("--budget-s", args.budget_s, "seconds")
    if args.root is not None:
        checks.readable_dir("--root", args.root)
    if args.budget_s:
        scen = rp.budgeted_subset(args.tier, args.budget_s, root=args.root,
                                  physics_version=args.physics_version)
    else:
        scen = rp.select(args.subset)[: args.limit]
    base = rp.make_baseline(args.tier, scen, root=args.root,
                            physics_version=args.physics_version)
    path = args.out or rp.baselines_root() / rp.baseline_name(args.tier, base["physics_version"])
    io.write_json_atomic(path, base)
    print(f"baseline {path}: {base['agree']}/{base['simulated']} runs agree with the "
          f"tables; {base['wall_s']:.0f} s of simulation (1 thread each)")
    return 0


def cmd_check(args) -> int:
    import tempfile

    from . import checks
    from . import replication as rp
    checks.whole("--workers", args.workers, 1, 256)
    if args.baseline:
        bases = [args.baseline]
        rp.read_baseline(args.baseline)  # missing, damaged or empty: refused before any run
    else:
        bases = rp.ci.checked_baselines(sorted(rp.baselines_root().glob("*.json")), args.every)
    if not bases:
        raise ValueError(f"no baseline in {rp.baselines_root()}"
                         + ("" if args.every else " for the default or the newest physics version")
                         + ": measure one (porosph baseline)")
    results = []
    for base in bases:
        with tempfile.TemporaryDirectory(prefix="porosph-ci-") as tmp:
            res = rp.ci_check(base, Path(tmp), workers=args.workers)
        print(f"porosph check {Path(base).name} (physics v{res['physics_version']}): "
              f"{res['agree']}/{res['simulated']} runs agree with the tables (baseline "
              f"{res['baseline_agree']}/{res['baseline_simulated']}); {res['wall_s']:.0f} s wall")
        for k, (old, new) in res["changed"].items():
            print(f"  outcome changed vs baseline: {k}: growth {old} -> {new}")
        for k in res["failed"]:
            print(f"  run failed: {k}")
        print("porosph check: " + ("PASSED" if res["passed"] else "FAILED"))
        results.append(res["passed"])
    # one test per baseline; the closing line in the plain form test runners print
    print(f"check: {sum(results)} passed, {len(results) - sum(results)} failed")
    return 0 if all(results) else 1


def cmd_sweep(args) -> int:
    from . import checks
    from . import replication as rp
    scen = rp.select(args.subset)
    tier = rp.tier_for(args.tier, args.geometry)
    if args.root is not None:
        checks.writable_dir("--root", args.root)
    if args.list:
        for s in scen:
            print(s.name)
        return 0
    recs = rp.sweep(scen, tier, root=args.root, workers=args.workers, threads=args.threads,
                    scheduler=args.scheduler, max_wall_s=args.max_wall,
                    rerun_failed=args.rerun_failed, early_stop=not args.full_length,
                    physics_version=args.physics_version, checkpoint=args.checkpoint)
    bad = [s.name for s, r in recs.items() if r.get("status") != "ok"]
    busy = [s.name for s in scen if s not in recs]
    if busy:
        print(f"porosph sweep: {len(busy)} scenarios left to another running sweep or "
              "unfinished", file=sys.stderr)
    print(f"porosph sweep: {len(recs)}/{len(scen)} records at tier {tier}"
          + (f"; not ok: {', '.join(bad)}" if bad else ""))
    return 0


def cmd_compare(args) -> int:
    from . import checks
    from . import replication as rp
    tiers = [rp.tier_for(t, args.geometry) for t in args.tier]
    if args.out is not None:
        checks.writable_dir("--out", args.out)
    if args.root is not None:
        checks.readable_dir("--root", args.root)
    if len(tiers) > 1:
        print(rp.format_side_by_side([rp.compare(t, root=args.root,
                                                 physics_version=args.physics_version)
                                      for t in tiers]))
        return 0
    res = rp.compare(tiers[0], root=args.root, out_dir=args.out,
                     physics_version=args.physics_version)
    print(rp.format_comparison(res))
    if not res["summary"]["rows_simulated"]:
        where = rp.record_dir(tiers[0], args.root, res["summary"]["physics_version"])
        print(f"porosph compare: no records of tier {tiers[0]} in {where} (POROSPH_DATA "
              "or --root set where records live)", file=sys.stderr)
    return 0


def cmd_bisect(args) -> int:
    from . import checks, io
    from . import replication as rp
    from .scenes import validate_bodies
    check_radii_cm(args.rt, args.rp)
    validate_bodies(args.rt / 100, args.rp / 100, args.phi)
    rp.tier_for(args.tier, args.geometry)
    for name in ("lo", "hi"):
        if getattr(args, name) is not None:
            checks.number(f"--{name}", getattr(args, name), 0.0, 30.0, lo_open=True,
                          unit="m/s")
    if args.lo is not None and args.hi is not None and not args.lo < args.hi:
        raise ValueError(f"--lo {args.lo:g} must be below --hi {args.hi:g} (a speed that "
                         "grows below one that fragments)")
    if args.root is not None:
        checks.writable_dir("--root", args.root)
    conf = (round(args.phi, 6), args.rt / 100, args.rp / 100)
    start = None
    if args.lo is not None or args.hi is not None:
        pub = rp.published_brackets().get(conf) or rp.Bracket(None, None)
        start = rp.Bracket(args.lo if args.lo is not None else pub.v_grow,
                           args.hi if args.hi is not None else pub.v_frag)
    res = rp.bisect_threshold(conf, rp.tier_for(args.tier, args.geometry), tol=args.tol,
                              root=args.root, bracket=start, checkpoint=args.checkpoint,
                              physics_version=args.physics_version)
    print(io.dumps(res))
    return 0


def cmd_study(args) -> int:
    from . import checks
    for name in ("workers", "threads"):
        checks.whole(name, getattr(args, name), 1)
    if args.keep_unfinished and args.name == "timestep":
        raise ValueError("--keep-unfinished applies to the paper-spacing and dissipation studies")
    from .replication import dissipation, paper_spacing, timestep
    if args.keep_unfinished:
        kept = (paper_spacing if args.name == "paper-spacing" else dissipation
                ).keep_unfinished_runs()
        print(f"porosph study: kept {len(kept)} unfinished run(s): "
              + ", ".join(r["name"] for r in kept))
    elif args.name == "paper-spacing":
        for claim, config, tier, res in paper_spacing.run_campaign(threads=args.threads):
            print(f"{claim} {config} {tier}: v_th {res['v_th']} +- {res['err']}")
    else:
        mod = timestep if args.name == "timestep" else dissipation
        for job, res in mod.run_study(workers=args.workers):
            print(f"{job}: {res}")
    return 0


def cmd_book(args) -> int:
    from .report import book
    html = book.run_all()
    print(f"porosph book: built {html / 'index.html'}")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="porosph", description=__doc__)
    parser.add_argument("--version", action="version", version=f"porosph {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_run(sub)
    _add_pipeline(sub)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, TypeError, FileNotFoundError, IsADirectoryError, PermissionError) as e:
        print(f"porosph: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        # simulation.RunInterrupted (not imported here: --help stays fast) has written the
        # checkpoint; either way one line and the shell's code for the signal
        signum = getattr(e, "signum", None)
        print(f"porosph: {e}" if signum else "porosph: interrupted (Ctrl-C); finished "
              "records are kept, a sweep resumes where it stopped", file=sys.stderr)
        return 128 + (signum or 2)
    except BrokenPipeError:  # e.g. `porosph compare | head`: the reader left
        import os
        try:  # no second error when Python flushes stdout at exit
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return 0


if __name__ == "__main__":
    sys.exit(main())
