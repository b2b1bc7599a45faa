"""Wall time to decision of the reference collision at the paper's resolution, before and
after the quarter solver, on one machine in one run.

Runs 10cm-6cm-35 % at ``--v`` (12.5 m/s: it fragments at ~0.1 s) with the early stop, one
run after the other with the same thread count: the full 3-D solver on the paper's corner
lattice (tier x<k>, the only way before) and the quarter solver on the axis-centred
lattice (tier q<k>).  Each run is an ordinary checkpointed run with its record under
``--root`` (default data/study/reference_wall), so an interrupted benchmark continues
inside the run it was in; a run whose record is there already is not repeated, and its
row says so (``rerun: false``: a wall from an earlier call).  The figures: wall to
decision, steps, mean ms per step and the outcome.  Appends to
data/benchmarks/reference_wall.json (--out).

    python benchmarks/reference_wall.py [--tiers x1 q1] [--v 12.5] [--threads 2]
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from porosph import physics
from porosph import replication as rp
from step_profile import append_results

ROOT = Path(__file__).resolve().parents[1] / "data" / "study" / "reference_wall"
CONFIG = (0.35, 0.10, 0.06)


def run_row(tier: str, v: float, threads: int, version: int, root: Path) -> dict:
    """One run to decision and its row (the record's wall, steps and outcome)."""
    quarter = rp.tier_geometry(tier) == "quarter"
    sc = rp.Scenario(*CONFIG, v, anchor="centred" if quarter else "corner")
    rerun = not rp.record_path(sc, tier, root, version).exists()
    t0 = time.perf_counter()
    rec = rp.run_scenario(sc, tier, root=root, threads=threads, checkpoint=True,
                          physics_version=version)
    if rec.get("status") != "ok":
        raise RuntimeError(f"{sc.name} at {tier}: {rec.get('status')} {rec.get('error', '')}")
    n = rec["n_particles"]
    return dict(tier=tier, solver="quarter" if quarter else "full 3-D", lattice=sc.anchor,
                physics_version=version, v=v, threads=threads, rerun=rerun,
                n=n, n_body=4 * n if quarter else n,
                outcome="grows" if rec["growth"] else "fragments",
                m1_over_mt=rec["m1"] / rec["m_t"], stop_reason=rec["stop_reason"],
                t_stop=rec["t_stop"], steps=rec["steps"], wall_s=rec["wall_s"],
                ms_per_step=1e3 * rec["wall_s"] / rec["steps"],
                wall_this_call_s=time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tiers", nargs="+", default=["x1", "q1"],
                    help="tiers in the order they run (3-D x<k> and quarter q<k>)")
    ap.add_argument("--v", type=float, default=12.5, help="impact speed [m/s]")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--physics-version", type=int, default=None)
    ap.add_argument("--root", type=Path, default=ROOT, help="where the runs' records go")
    ap.add_argument("--label", default="")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    version = physics.check_version(a.physics_version or physics.PHYSICS_VERSION)
    for t in a.tiers:
        if rp.tier_geometry(t) == "axisym":
            raise SystemExit(f"--tiers: {t} is an axisymmetric tier; valid: x<k> and q<k>")
    a.root.mkdir(parents=True, exist_ok=True)
    rows = []
    for t in a.tiers:
        r = run_row(t, a.v, a.threads, version, a.root)
        print(f"{t} ({r['solver']}, {r['lattice']}): {r['outcome']} (m1/m_t "
              f"{r['m1_over_mt']:.2f}) at {r['t_stop']:.3f} s, {r['steps']} steps, "
              f"wall {r['wall_s']:.0f} s ({r['ms_per_step']:.0f} ms/step)"
              + ("" if r["rerun"] else " [record of an earlier call]"), flush=True)
        rows.append(r)
    base = rows[0]["wall_s"]
    for r in rows[1:]:
        print(f"{r['tier']} vs {rows[0]['tier']}: wall {base / r['wall_s']:.2f}x, "
              f"steps {r['steps'] / rows[0]['steps']:.2f}", flush=True)
    if a.out:
        append_results(a.out, rows, a.label)


if __name__ == "__main__":
    main()
