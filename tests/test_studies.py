"""The study chapters' queries (porosph.replication.studies) on small hand-made data files."""
import json

import pytest

from porosph.replication import studies


@pytest.fixture
def data(tmp_path, monkeypatch):
    monkeypatch.setenv("POROSPH_DATA", str(tmp_path))
    (tmp_path / "benchmarks").mkdir()
    (tmp_path / "stability").mkdir()
    return tmp_path


def write(path, obj):
    path.write_text(json.dumps(obj))


def test_missing_files_are_none(data):
    assert studies.read_data("benchmarks", "nothing.json") is None
    assert studies.symmetry_speed() is None
    assert studies.step_profile() is None
    assert studies.tensile_grid_comparison() is None


def test_symmetry_speed_ratios(data):
    runs = [("full, centred", 8.0), ("quarter, centred", 2.0), ("full, corner", 9.0),
            ("axisymmetric", 0.1)]
    write(data / "benchmarks" / "symmetry_speed.json",
          dict(results=[dict(spacing_mm=5.2, run=r, wall_s=w) for r, w in runs]
               + [dict(spacing_mm=10.4, run="full, centred", wall_s=1.0)]))
    rows = studies.symmetry_speed()
    assert [r["spacing_mm"] for r in rows] == [5.2, 10.4]
    assert rows[0]["quarter_speedup"] == pytest.approx(4.0)
    assert rows[0]["axisym_speedup_vs_corner"] == pytest.approx(90.0)
    assert "quarter_speedup" not in rows[1]  # nothing to compare with at 10.4 mm


def test_tensile_grid_pairs_rows_by_scene(data):
    cols = dict(paired_fraction=0.1, min_pair_ratio=0.5, energy_error=1e-5, dt_ratio=0.2)
    a = [dict(phi=0.15, v=3.0, R_p=0.06, wall_s=2.0, **cols),
         dict(phi=0.35, v=3.0, R_p=0.06, wall_s=1.0, **cols)]
    b = [dict(phi=0.35, v=3.0, R_p=0.06, wall_s=3.0, **cols)]  # only one scene in both
    write(data / "stability" / "grid_as0.json", dict(runs=a))
    write(data / "stability" / "grid_as0.3.json", dict(runs=b))
    rows = studies.tensile_grid_comparison()
    assert len(rows) == 1 and rows[0]["phi"] == 0.35
    assert rows[0]["wall_ratio"] == pytest.approx(3.0)
    assert rows[0]["wall_s_as0.3"] == 3.0 and rows[0]["wall_s_frozen"] == 1.0


def test_benchmark_rows_drop_provenance(data):
    write(data / "benchmarks" / "pysph_ratio.json",
          dict(results=[dict(n=8, ratio_per_step=10.0, provenance=dict(host="x"))]))
    assert studies.benchmark_rows("pysph_ratio") == [dict(n=8, ratio_per_step=10.0)]


def test_dt_limit_summary_from_a_run(tmp_path):
    """A short recorded collision: every check names its limit, the shares add up to one,
    and the limiting particle is at least as stiff as the starting material."""
    from porosph import replication as rp
    sc = rp.Scenario(0.35, 0.04, 0.02, 5.0)
    rec = rp.run_scenario(sc, "x4", root=tmp_path, threads=1, max_wall_s=120)
    assert rec["status"] == "ok"
    rows = studies.dt_limit_summary(("x4",), root=tmp_path)
    assert len(rows) == 1 and rows[0]["runs"] == 1
    shares = [v for k, v in rows[0].items() if k.startswith("limited_by_")]
    assert sum(shares) == pytest.approx(1.0)
    assert rows[0]["checks"] == len(rec["history"]["t"])
    assert rows[0]["sound_speed_ratio_median"] >= 0.99
