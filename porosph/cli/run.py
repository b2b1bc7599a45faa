"""``porosph run``: one head-on collision, its options checked before any work."""
from __future__ import annotations

import sys

from .options import directory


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
    p.add_argument("--out", type=directory, default=None,
                   help="directory for record and snapshots")
    p.add_argument("--checkpoint", type=directory, default=None, metavar="FILE.npz",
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
    from ..physics import check_version, default_version
    from ..scenes import GEOMETRIES
    if args.geometry not in GEOMETRIES:
        raise ValueError(f"--geometry {args.geometry!r} is unknown; valid: {list(GEOMETRIES)}")
    if args.physics_version is not None:
        return check_version(args.physics_version)
    return default_version(args.geometry)


def _settings(args):
    from ..physics import frozen_settings
    kw = {k: getattr(args, k) for k in ("h_factor", "kernel", "alpha", "beta", "cfl")
          if getattr(args, k) is not None}
    try:
        return frozen_settings(_version(args), **kw)
    except (TypeError, ValueError) as e:
        raise ValueError(f"--{str(e).replace('_', '-')}") from None


def check_radii_cm(rt, rp) -> None:
    """--rt and --rp in the CLI's units (cm), before they become metres."""
    from .. import checks
    from ..scenes import R_MAX
    checks.number("--rt", rt, 0.0, R_MAX * 100, lo_open=True, unit="target radius, cm")
    checks.number("--rp", rp, 0.0, rt, lo_open=True,
                  unit=f"projectile radius, cm, at most --rt {rt:g}")


def check_out(out) -> None:
    from .. import checks
    if out is not None:
        checks.writable_dir("--out", out)


def _check_run_args(args):
    """Every option of ``run`` checked before any work (one line naming it, exit 2)."""
    from .. import checks
    from ..scenes import validate_collision
    from ..run.naming import record_stem
    from ..run.simulation import check_run_options
    from ..solvers.contract import solver_class
    from ..scenes import MAX_PARTICLES, estimated_particles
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
    stem = record_stem(dict(R_t=args.rt / 100, R_p=args.rp / 100, phi=args.phi, v=args.v,
                            spacing=args.spacing_mm / 1000))
    if args.out is not None:
        checks.writable_file("--out (its record)", args.out / (stem + ".json"))
    if args.snapshot_interval is not None and args.out is None:
        raise ValueError("--snapshot-interval needs --out DIR")
    snap = None
    if args.snapshot_interval is not None:
        snap = args.out / (stem + ".h5")
    try:
        cls = solver_class(args.geometry, args.device)
    except ValueError as e:
        raise ValueError(f"--device {args.device}: {e}") from None
    if args.device == "gpu":
        from ..solvers.gpu import cuda_module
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
    from .. import io
    from ..sph.integrator import set_threads
    from ..scenes import collision
    from ..run.simulation import dry_record, record_stem, run_collision

    from ..physics import frozen_material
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
