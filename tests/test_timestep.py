"""Time-step convergence: the yield return under the paper's rule f = min(1, Y^2/(3 J2))
weakens the material by O(dt); its dt -> 0 limit, the radial return, does not.  Checked on
a stress path (exact) and on a collision decided in seconds next to its threshold."""
from __future__ import annotations

import numpy as np
import pytest

from porosph import replication as rp
from porosph.physics import FROZEN, frozen_material, frozen_settings
from porosph.analysis.verification import steady_shear_stress


def test_paper_return_sits_below_the_yield_surface_by_order_dt():
    """Steady plastic flow: the paper's factor leaves sqrt(3 J2) below Y by a deficit that
    halves with dt (first order); the radial return sits on the surface at every dt."""
    deficits = [1.0 - steady_shear_stress(dt, radial_return=False) for dt in (0.04, 0.02, 0.01)]
    print("paper rule, 1 - sqrt(3 J2)/Y at dt 0.04, 0.02, 0.01:", deficits)
    assert all(d > 0 for d in deficits)
    for coarse, fine in zip(deficits, deficits[1:]):
        assert coarse / fine == pytest.approx(2.0, rel=0.05)
    for dt in (0.04, 0.02, 0.01):
        assert steady_shear_stress(dt, radial_return=True) == pytest.approx(1.0, abs=1e-12)


#: a collision decided in seconds next to its threshold at 10.4 mm, where the paper's rule
#: changes the outcome with the Courant factor (measured: it fragments at cfl 0.3 and 0.2
#: and grows at 0.15)
SCENE = rp.Scenario(0.35, 0.05, 0.03, 22.0)


def _outcome(tmp_path, cfl, radial, t_end=1.0):
    """(status, m1/m_t, steps, wall) of SCENE at 10.4 mm, stopped at ``t_end``."""
    root = tmp_path / f"{'radial' if radial else 'paper'}-{cfl:g}"
    rec = rp.run_scenario(SCENE, "x4", root=root, threads=2, settings=dict(cfl=cfl),
                          material=dict(radial_return=radial), physics_version=max(FROZEN),
                          t_end=t_end)
    assert rec["status"] in ("ok", "t_end"), rec.get("error")
    return rec["status"], rec["m1"] / rec["m_t"], rec["steps"], rec["wall_s"]


@pytest.mark.slow
def test_frozen_time_step_is_converged_next_to_a_threshold(tmp_path):
    """The newest frozen version's outcome and m1/m_t agree at its Courant factor, 0.2 and
    0.15, on a scene where the paper's rule does not (so the scene keeps its teeth: at
    cfl 0.3 it has fragmented by 0.06 s, at 0.15 the merged body is intact at 0.15 s)."""
    newest = max(FROZEN)
    frozen = frozen_settings(newest).cfl
    radial = frozen_material(newest).radial_return
    rows = {cfl: _outcome(tmp_path, cfl, radial) for cfl in sorted({frozen, 0.2, 0.15})}
    paper = {0.3: _outcome(tmp_path, 0.3, False), 0.15: _outcome(tmp_path, 0.15, False, 0.15)}
    for name, got in ((f"v{newest}", rows), ("paper rule", paper)):
        for cfl, (status, m, steps, wall) in got.items():
            print(f"{SCENE.name} at 10.4 mm, {name}, cfl {cfl:g}: {status}, m1/m_t {m:.3f}, "
                  f"{steps} steps, {wall:.1f} s")
    assert paper[0.3][1] < 1.0 < paper[0.15][1], "the scene no longer tells the rules apart"
    assert {status for status, *_ in rows.values()} == {"ok"}
    ref = rows[min(rows)][1]
    for cfl, (_, m, _, _) in rows.items():
        assert m == pytest.approx(ref, rel=0.01), cfl
        assert m > 1.0  # growth at every step size


def test_study_table_and_findings_from_records(tmp_path, monkeypatch):
    """vth_table brackets each (family, rule, cfl) from its records (study root plus the
    tier records of the version frozen there), and findings flags a non-monotonic point."""
    from porosph import io
    from porosph.replication import timestep as ts
    monkeypatch.setenv("POROSPH_DATA", str(tmp_path))
    fam = ts.FAMILIES["reference 10.4 mm"]

    def put(root, version, v, grows):
        sc = rp.Scenario(*fam.config, v)
        m1 = 3.5 if grows else 2.0
        io.write_json_atomic(rp.record_path(sc, fam.tier, root, version),
                             dict(scenario=sc.__dict__, status="ok", growth=grows, m1=m1,
                                  m_t=2.9, m_p=0.6, E_init=1.0, E_diss=0.9, wall_s=60.0,
                                  steps=100))
    study = ts.study_root(ts.study_name("radial", 0.3))
    put(study, 3, 21.0, True)
    put(None, 4, 22.0, False)  # v4 is the radial return at 0.3: its tier records count
    put(ts.study_root(ts.study_name("paper", 0.2)), 3, 19.9, True)
    put(ts.study_root(ts.study_name("paper", 0.2)), 3, 19.8, False)
    assert ts.versions_at("radial", 0.3) == [4] and ts.versions_at("paper", 0.3) == [3]
    rows = {(r["rule"], r["cfl"]): r for r in ts.vth_table(["reference 10.4 mm"])}
    assert (rows["radial", 0.3]["v_grow"], rows["radial", 0.3]["v_frag"]) == (21.0, 22.0)
    assert rows["radial", 0.3]["frozen_as"] == [4] and rows["radial", 0.3]["runs"] == 2
    assert rows["paper", 0.2]["bracket"] == "inverted"
    assert any("not monotonic" in line for line in ts.findings(list(rows.values())))


def test_each_frozen_version_is_located_in_the_study(tmp_path, monkeypatch):
    """v3, v4 and v5 are points of the study (rule, Courant factor) and v2 is not; a
    version's records at a tier include the study's runs at its setting, a tier record
    winning where both have a scenario."""
    from porosph import io
    from porosph.replication import timestep as ts
    assert ts.study_point(3) == ("paper", 0.3)
    assert ts.study_point(4) == ("radial", 0.3)
    assert ts.study_point(5) == ("radial", 0.2)
    assert ts.study_point(2) is None
    monkeypatch.setenv("POROSPH_DATA", str(tmp_path))
    study = ts.study_root(ts.study_name("radial", 0.2))
    a, b = rp.Scenario(0.35, 0.10, 0.06, 21.0), rp.Scenario(0.35, 0.10, 0.06, 22.0)
    for root, ver, sc, tag in ((study, 3, a, "study"), (study, 3, b, "study"),
                               (None, 5, b, "tier")):
        io.write_json_atomic(rp.record_path(sc, "x4", root, ver),
                             dict(scenario=sc.__dict__, status="ok", growth=True, m1=3.5,
                                  m_t=2.9, m_p=0.6, E_init=1.0, E_diss=0.9, wall_s=1.0,
                                  steps=10, tag=tag))
    recs = ts.version_records("x4", 5)
    assert {sc.v: r["tag"] for sc, r in recs.items()} == {21.0: "study", 22.0: "tier"}
    assert set(ts.version_records("x4", 4)) == set()


def test_findings_compare_steps_by_overlapping_brackets():
    """Two steps agree when their brackets share a speed (a bisection with more runs
    narrows a bracket without moving the threshold); disjoint brackets are named."""
    from porosph.replication import timestep as ts

    def row(fam, cfl, g, f):
        return dict(family=fam, rule="radial", cfl=cfl, v_grow=g, v_frag=f,
                    v_th=(g + f) / 2, err=(f - g) / 2, bracket="bracket")
    rows = [row("A", 0.3, 21.38, 21.88), row("A", 0.2, 21.38, 21.68),
            row("B", 0.3, 17.62, 18.12), row("B", 0.2, 20.62, 21.12)]
    lines = ts.findings(rows)
    assert any("overlap" in ln and "1 of 2" in ln and "(A)" in ln for ln in lines), lines
    assert any(ln.startswith("B, the radial return") and "0.3 against" in ln for ln in lines)
