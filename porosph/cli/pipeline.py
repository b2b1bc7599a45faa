"""The pipeline's commands: sweep, compare, baseline, check, book, bisect, study."""
from __future__ import annotations

import sys
from pathlib import Path

from .options import add_physics_version, directory
from .run import check_radii_cm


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
    p.add_argument("--root", type=directory, default=None, help="results root (data/results)")
    p.add_argument("--rerun-failed", action="store_true", help="rerun failed records' scenarios")
    p.add_argument("--full-length", action="store_true", help="growth runs to 1 s (validation)")
    p.add_argument("--checkpoint", action="store_true",
                   help="keep each run's state: a killed sweep resumes mid-run (3-D, quarter)")
    p.add_argument("--list", action="store_true", help="list the scenarios and exit")
    add_physics_version(p)
    p.set_defaults(func=cmd_sweep)
    c = sub.add_parser("compare", help="agreement of a tier's records with the tables")
    c.add_argument("--tier", default=["ci"], nargs="+",
                   help="one tier, or several (e.g. x4 a4 a1) for a side-by-side table")
    c.add_argument("--geometry", default=None, help="3d | axisym (see sweep)")
    c.add_argument("--root", type=directory, default=None, help="results root (data/results)")
    c.add_argument("--out", type=directory, default=None, help="directory for the CSV files")
    add_physics_version(c)
    c.set_defaults(func=cmd_compare)
    bl = sub.add_parser("baseline", help="write the CI baseline from committed records")
    bl.add_argument("--tier", default="ci", help="tier of the records (default ci = x4)")
    bl.add_argument("--subset", default="brackets",
                    help="table rows measured (see sweep --subset; default brackets)")
    bl.add_argument("--limit", type=int, default=None, help="first N scenarios of the subset")
    bl.add_argument("--budget-s", type=float, default=None,
                    help="choose the bracketing pairs that fit this wall time on 2 workers")
    bl.add_argument("--root", type=directory, default=None, help="results root (data/results)")
    bl.add_argument("--out", type=directory, default=None,
                    help="baseline file (default data/baselines/<tier>-p<version>.json)")
    add_physics_version(bl)
    bl.set_defaults(func=cmd_baseline)
    ck = sub.add_parser("check", help="re-simulate the CI subset and compare with the baseline")
    ck.add_argument("--baseline", type=directory, default=None,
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
    b.add_argument("--root", type=directory, default=None, help="results root (data/results)")
    b.add_argument("--lo", type=float, default=None,
                   help="start bracket: a speed expected to grow (default: published)")
    b.add_argument("--hi", type=float, default=None,
                   help="start bracket: a speed expected to fragment (default: published)")
    b.add_argument("--checkpoint", action="store_true",
                   help="3-D and quarter tiers: checkpoint each run beside its record, so "
                        "a bisection killed mid-run continues that run when started again")
    add_physics_version(b)
    b.set_defaults(func=cmd_bisect)
    st = sub.add_parser("study", help="run a study's missing bisections (resumable)")
    st.add_argument("name", choices=("timestep", "dissipation", "paper-spacing"))
    st.add_argument("--workers", type=int, default=2, help="parallel runs (default 2)")
    st.add_argument("--threads", type=int, default=2, help="paper-spacing: threads (default 2)")
    st.add_argument("--keep-unfinished", action="store_true", help="paper-spacing, dissipation: "
                    "write undecided runs' checkpoints as committable 'unfinished' records")
    st.set_defaults(func=cmd_study)


def cmd_baseline(args) -> int:
    from .. import checks, io
    from .. import replication as rp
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

    from .. import checks
    from .. import replication as rp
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
    from .. import checks
    from .. import replication as rp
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
    from .. import checks
    from .. import replication as rp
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
    from .. import checks, io
    from .. import replication as rp
    from ..scenes import validate_bodies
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
    from .. import checks
    for name in ("workers", "threads"):
        checks.whole(name, getattr(args, name), 1)
    if args.keep_unfinished and args.name == "timestep":
        raise ValueError("--keep-unfinished applies to the paper-spacing and dissipation studies")
    from ..replication import dissipation, paper_spacing, timestep
    if args.keep_unfinished:
        study = paper_spacing if args.name == "paper-spacing" else dissipation
        gone = study.remove_superseded()
        kept = study.keep_unfinished_runs()
        print(f"porosph study: kept {len(kept)} unfinished run(s): "
              + ", ".join(r["name"] for r in kept)
              + (f"; removed {len(gone)} a decided run superseded: "
                 + ", ".join(p.stem for p in gone) if gone else ""))
    elif args.name == "paper-spacing":
        for claim, config, tier, res in paper_spacing.run_campaign(threads=args.threads):
            print(f"{claim} {config} {tier}: v_th {res['v_th']} +- {res['err']}")
    else:
        mod = timestep if args.name == "timestep" else dissipation
        for job, res in mod.run_study(workers=args.workers):
            print(f"{job}: {res}")
    return 0


def cmd_book(args) -> int:
    from ..report import book
    html = book.run_all()
    print(f"porosph book: built {html / 'index.html'}")
    return 0
