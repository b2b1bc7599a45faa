"""The "what we found" boxes of the fidelity and performance chapters, worded from the
numbers of replication.studies.findings (MyST Markdown, shown as a notebook output)."""
from __future__ import annotations


def _pm(text: str) -> str:
    return text.replace("+-", "±")


def _box(title: str, bullets) -> str:
    body = "\n".join(f"- {b}" for b in bullets if b)
    return f"```{{admonition}} {title}\n:class: tip\n{body}\n```\n"


def _mm(x: float) -> str:
    return f"{x:g} mm"


def fidelity_box(f: dict) -> str:
    """The reference threshold by spacing per version against the paper, the lattice shift,
    the energy split's trend, the dissipation study's shifts and decision (with its drop
    scenes over every setting) and the drop scenes at the finest tier."""
    out = []
    for r in f["reference"]:
        v, c, two, fin = r["physics_version"], r["coarsest"], r["finest_two_sided"], r["finest"]
        if c is None:
            continue
        s = (f"**Physics v{v}**: the reference threshold (10cm-6cm-35 %) falls from "
             f"{_pm(c['ours'])} m/s at {_mm(c['spacing_mm'])} to {_pm(two['ours'])} at "
             f"{_mm(two['spacing_mm'])}"
             f"{' (quarter symmetry, axis-centred lattice)' if two['geometry'] == 'quarter' else ''}")
        if two["spacing_mm"] == 2.6:
            s += (f", {abs(two['minus_paper']):.2f} m/s {'below' if two['minus_paper'] < 0 else 'above'}"
                  f" the paper's {_pm(f['paper'])} at the same spacing")
        else:
            s += f", {two['minus_paper']:+.2f} m/s from the paper's {_pm(f['paper'])} (at 2.6 mm)"
        if fin["spacing_mm"] < two["spacing_mm"]:
            s += f"; the finest run so far, at {_mm(fin['spacing_mm'])}, gives v_th {_pm(fin['ours'])}"
        for u in r.get("undecided", []):
            s += (f"; a run at {u['v']:g} m/s ({_mm(u['spacing_mm'])}) was still "
                  f"{'one body' if u['m1_over_mt'] > 1 else 'broken'} (m1/m_t "
                  f"{u['m1_over_mt']:.2f}) when stopped undecided at t = {u['t_stop']:.2f} s")
        if r["crossing_mm"]:
            a, b = r["crossing_mm"]
            s += f"; it crosses the paper's value between {_mm(a)} and {_mm(b)}"
        out.append(s + ".")
    refs = [r for r in f["reference"] if r["coarsest"] and r["finest_two_sided"]]
    if refs:
        a = refs[0]
        c, fin = a["coarsest"], a["finest_two_sided"]
        s = (f"From {_mm(c['spacing_mm'])} to {_mm(fin['spacing_mm'])} the v{a['physics_version']} "
             f"threshold moves by {fin['v_th'] - c['v_th']:+.2f} m/s")
        for b in refs[1:]:
            if b["coarsest"]["spacing_mm"] == c["spacing_mm"]:
                s += (f"; from v{a['physics_version']} to v{b['physics_version']} at "
                      f"{_mm(c['spacing_mm'])}, by {b['coarsest']['v_th'] - c['v_th']:+.2f}")
        out.append(s + ": at φ = 35 % the spacing, more than the version, decides where the "
                   "reference case lands, so a verdict judged at 10.4 mm says little about "
                   "the paper's 2.6 mm.")
    cs = f["centred_shift"]
    if cs:
        out.append(f"The axis-centred lattice that quarter symmetry needs shifts v_th by "
                   f"{cs['shift']:+.2f} ± {cs['err']:.2f} m/s against the paper's corner "
                   f"lattice at {_mm(cs['spacing_mm'])} ({cs['physics']}): within the bisection.")
    av = f["av_share"]
    if av:
        out.append(f"Artificial viscosity takes {100 * av['coarse']:.0f} % of the collision "
                   f"energy in the runs that bracket the reference threshold at "
                   f"{_mm(av['coarse_mm'])} and {100 * av['fine']:.0f} % at {_mm(av['fine_mm'])} "
                   "(v3); nearly all the rest is plastic work. The coarser the lattice, the "
                   "more the viscosity dissipates, and the stickier the aggregates.")
    for ds in f.get("dissipation", []):
        moved = "; ".join(f"{v['variant']} {v['dv_th']:+.2f}" for v in ds["variants"])
        out.append(f"At 7.8 mm under v5, {ds['family']} has v_th {_pm(ds['frozen'])} m/s, "
                   f"{abs(ds['to_paper']):.2f} {'below' if ds['to_paper'] > 0 else 'above'}"
                   " the paper's; the study's variants "
                   "move it by " + (moved + " m/s" if moved else
                                    "— (no variant bisected yet)") + ".")
    if f.get("dissipation"):
        drops, sets = "", f.get("drop_settings")
        if sets:
            lo, hi = (100 * x for x in sets["phi"])
            phi = f" (φ_max {sets['phi_max']:.3f})" if sets["phi_max"] is not None else ""
            drops = (f" The drop scenes (φ {lo:.0f}–{hi:.0f} %) gain mass in {sets['grow']} of "
                     f"{sets['runs']} runs over {sets['settings']} settings{phi}.")
        out.append("No setting is frozen from this study: the paper states none of these "
                   "choices, and the group code's defaults are a later code's; per family, "
                   "the span of these thresholds is the systematic range on the verdict page."
                   + drops)
    finest = f.get("drop") or []
    if finest:
        absent = all(d["ours_gain"] == d["scenes"] for d in finest)
        out.append(("The drop at φ ≥ 37 % is absent: of the drop scenes, " if absent else
                    "Of the drop scenes at φ ≥ 37 %, ")
                   + "; ".join(_drop_clause(d) for d in finest) + ".")
    return _box("What we found", out)


def _drop_clause(d: dict) -> str:
    """One version's drop scenes at its finest tier (studies.findings.drop_at_finest)."""
    phi = "" if d["phi_max"] is None else f", φ_max {d['phi_max']:.3f}"
    return (f"{d['ours_gain']} of {d['scenes']} gain mass at {_mm(d['spacing_mm'])} "
            f"(v{d['physics_version']}; {d['paper_class_agrees']} of the "
            f"{d['with_paper_row']} with a paper row in its class{phi})")


def performance_box(p: dict) -> str:
    """The cost per run per tier, the 2.6 mm reference run in both solvers, the early stop's
    validation, the step throughput and where a step goes, the price of v5's step."""
    out = []
    if p["costs"]:
        out.append("A run costs (median wall time, physics v3) " + ", ".join(
            f"{c['wall_s_median']:,} s at {_mm(c['spacing_mm'])} ({c['runs']} runs)"
            for c in p["costs"]) + ".")
    w = {r["solver"]: r for r in p["reference_wall"]}
    if "full 3-D" in w and "quarter" in w:
        f3, q = w["full 3-D"], w["quarter"]
        out.append(f"The reference run at the paper's 2.6 mm takes {f3['wall_min']:.1f} min in "
                   f"full 3-D and {q['wall_min']:.1f} min in quarter symmetry "
                   f"({q['speedup']:.2f}× faster; 2 threads, to its decision).")
    e = p["early_stop"]
    if e:
        out.append(f"The early stop (kinetic energy in the centre-of-mass frame below "
                   f"10⁻⁵ E_init for 0.05 s) decides "
                   f"{e['decided']} of {e['growth_runs']} growth runs among {e['runs']} "
                   f"full-length runs (v2) with {e['false_decisions']} wrong decisions, "
                   f"{e['speed_up']:.2f}× less wall time on that set.")
    u = p.get("rule_in_use")
    if u:
        out.append(f"Read on the motion inside the bodies only (ejecta that have left no "
                   f"longer count), the rule in use decides {u['decided']} of the "
                   f"{u['runs']} v3–v5 runs that the total-energy rule left undecided to 1 s "
                   f"or to fragmentation, with {u['wrong']} wrong decisions, saving "
                   f"{100 * u['saved_share']:.0f} % of their wall time.")
    c, pr = p["cube"], p["profile"]
    if c:
        out.append(f"The step runs at {c['updates_per_s'] / 1e6:.2f} × 10⁶ particle-updates/s "
                   f"on 2 threads (64,000-particle cube; {c['pysph_ratio']:.1f}× PySPH's "
                   "elastic-solid step), short of the 4 × 10⁶ goal"
                   + (f"; at 2.6 mm the pair loop is {100 * pr['pair_loop']:.0f} % of a step and "
                      f"the neighbour rebuild {100 * pr['rebuild']:.0f} %" if pr else "") + ".")
    if p["block_steps"]:
        out.append(f"Individual (block) time steps could save at most {p['block_steps']:.2f}×: "
                   "the compacted material that sets the step is most of the body.")
    s3, s5 = p["steps"].get("3"), p["steps"].get("5")
    if s3 and s5:
        out.append(f"Physics v5's smaller step costs {s5['steps'] / s3['steps']:.2f}× v3's steps "
                   f"on the {s3['scenarios']} CI collisions ({s5['steps']:,} against "
                   f"{s3['steps']:,}).")
    b = p.get("quarter_budget")
    if b:
        out.append(f"Under {b['physics']} the quarter reference run at 2.6 mm takes "
                   f"{b['steps']:,} steps to its decision ({b['v']:g} m/s): "
                   f"{b['wall_min']:.0f} min on the measured step, the pair loop alone "
                   f"{b['pair_loop_min']:.0f} min; a 6-minute run needs "
                   f"{b['ms_per_step_needed']:.0f} ms per step, not {b['ms_per_step']:.0f}.")
    return _box("What we found", out)
