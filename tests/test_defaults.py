"""One source of defaults: every public entry with no options runs the frozen setting of
the default physics version of its geometry, and says so."""
import pytest

from porosph import physics
from porosph.physics import default_version, frozen_material, frozen_settings
from porosph.scenes import collision
from porosph.settings import NumericalSettings
from porosph.solvers.contract import solver_class


@pytest.fixture(scope="module")
def scene():
    return collision(0.03, 0.015, 0.35, 5.0, 0.01)


@pytest.mark.parametrize("geometry", ["3d", "quarter", "axisym"])
def test_each_solver_defaults_to_its_geometrys_frozen_version(geometry):
    sc = collision(0.03, 0.015, 0.35, 5.0, 0.01, geometry=geometry,
                   anchor="centred" if geometry == "quarter" else "corner")
    s = solver_class(geometry)(sc.particles, sc.spacing)
    v = default_version(geometry)
    assert s.physics_version == v
    assert (s.settings, s.material) == (frozen_settings(v), frozen_material(v))


def test_the_3d_default_is_the_pipeline_version_and_differs_from_v2():
    assert default_version("3d") == physics.PHYSICS_VERSION
    assert frozen_settings(physics.PHYSICS_VERSION) != NumericalSettings()


def test_run_collision_records_the_version_it_ran(scene):
    from porosph.run.simulation import run_collision
    r = run_collision(scene, t_end=0.0005, progress=False)
    v = physics.PHYSICS_VERSION
    assert r["physics_version"] == v
    assert r["settings"] == frozen_settings(v).__dict__
    r4 = run_collision(scene, t_end=0.0005, progress=False, physics_version=4)
    assert r4["physics_version"] == 4 and r4["material"]["radial_return"] is True
    rc = run_collision(scene, frozen_settings(v, cfl=0.25), t_end=0.0005, progress=False)
    assert rc["physics_version"] == "custom"


def test_stress_run_records_the_version():
    from porosph.analysis.stability import stress_run
    out = stress_run(0.35, 1.0, 0.015, R_t=0.03, spacing=0.01, t_end=0.0003)
    assert out["physics_version"] == physics.PHYSICS_VERSION


def test_resolve_refuses_a_version_without_a_form_and_wrong_types():
    with pytest.raises(ValueError, match="physics_version=3 has no form in the axisym"):
        physics.resolve(None, None, 3, "axisym")
    with pytest.raises(ValueError, match="physics_version=9 is unknown"):
        physics.resolve(None, None, 9)
    with pytest.raises(TypeError, match="settings is a dict"):
        physics.resolve({"cfl": 0.3}, None)
    # an explicit pair that is a frozen version is named as that version
    assert physics.resolve(frozen_settings(2), frozen_material(2))[2] == 2


def test_check_runs_the_default_and_the_newest_versions_baselines(tmp_path):
    import json

    from porosph.physics import FROZEN, PHYSICS_VERSION
    from porosph.replication import ci
    sc = [dict(phi=0.35, R_t=0.1, R_p=0.06, v=10.0)]
    paths = []
    for v in sorted(FROZEN):
        p = tmp_path / f"x4-p{v}.json"
        p.write_text(json.dumps(dict(tier="x4", physics_version=v, scenarios=sc, agree=1,
                                     simulated=1, outcomes={})))
        paths.append(p)
    got = {int(p.stem.split("-p")[1]) for p in ci.checked_baselines(paths)}
    assert got == {PHYSICS_VERSION, max(FROZEN)}
    assert len(ci.checked_baselines(paths, every=True)) == len(FROZEN)
    (tmp_path / "x4-p2.json").write_text("{")  # a damaged one is refused, even unchosen
    import pytest as _pt
    from porosph import io
    with _pt.raises(io.DamagedFile):
        ci.checked_baselines(paths)
