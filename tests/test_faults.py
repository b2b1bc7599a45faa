"""Faults a hostile but fair user tries: every bad argument refused in one line naming it,
before any work and before anything is written; damaged records and checkpoints named and
never trusted."""
from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from porosph import io
from porosph import replication as rp
from porosph.cli import main
from porosph.sph.integrator import NumericalSettings
from porosph.material import MaterialVariant
from porosph.scenes import collision


def _written(root) -> list:
    return [p for p in root.rglob("*") if p.is_file()]


@pytest.mark.parametrize("args, word", [
    (["run", "--rt", "1e308"], "--rt"), (["run", "--rt", "1000"], "--rt"),
    (["run", "--rt", "-1"], "--rt"), (["run", "--spacing-mm", "0.01"], "--spacing-mm"),
    (["run", "--spacing-mm", "1e-300"], "--spacing-mm"), (["run", "--t-end", "1e9"], "t_end"),
    (["run", "--cfl", "5"], "cfl"), (["run", "--geometry", "ring"], "--geometry"),
    (["run", "--rotate-target", "1e4"], "--rotate-target"),
    (["bisect", "--lo", "20", "--hi", "5"], "--lo"),
    (["bisect", "--lo", "10", "--hi", "10"], "--lo"),
    (["bisect", "--rt", "1000"], "--rt"), (["bisect", "--lo", "50"], "--lo"),
    (["sweep", "--tier", "a4", "--physics-version", "3"], "physics_version"),
    (["sweep", "--scheduler", "bogus"], "scheduler"),
    (["sweep", "--scheduler", "tcp://127.0.0.1:9"], "cannot be reached"),
    (["baseline", "--tier", "x4", "--subset", "brackets"], "no record"),
])
def test_cli_refuses_in_one_line_and_writes_nothing(args, word, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("POROSPH_DATA", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("porosph: error:") and word in err and "\n" not in err, err
    assert len(err) < 400, err
    assert _written(tmp_path) == []


def test_an_empty_path_is_refused_by_the_parser(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as e:
        main(["run", "--out", ""])
    assert e.value.code == 2 and "--out" in capsys.readouterr().err
    assert _written(tmp_path) == []


def test_an_out_whose_record_path_is_a_directory_is_refused_before_the_run(tmp_path, capsys):
    (tmp_path / "10cm-6cm-35pc-12.5ms_d12mm.json").mkdir()
    assert main(["run", "--out", str(tmp_path), "--quiet"]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_ctrl_c_and_broken_pipes_are_one_line(monkeypatch, capsys):
    import porosph.cli.pipeline as commands

    def interrupted(args):
        raise KeyboardInterrupt
    monkeypatch.setattr(commands, "cmd_compare", interrupted)
    assert main(["compare"]) == 130
    err = capsys.readouterr().err.strip()
    assert "interrupted" in err and "\n" not in err

    def broken(args):
        raise BrokenPipeError
    monkeypatch.setattr(commands, "cmd_compare", broken)
    assert main(["compare"]) == 0


def test_every_option_has_help():
    import argparse
    from porosph import cli
    parser = argparse.ArgumentParser(prog="porosph")
    sub = parser.add_subparsers()
    cli._add_run(sub)
    cli._add_pipeline(sub)
    bare = [f"{name} {'/'.join(a.option_strings)}" for name, p in sub.choices.items()
            for a in p._actions if a.option_strings and not a.help]
    assert bare == []


@pytest.mark.parametrize("kw, exc", [
    (dict(settings={"cfl": 5}), ValueError), (dict(settings={"bogus": 1}), TypeError),
    (dict(settings="cfl=0.2"), TypeError), (dict(max_wall_s=-1), ValueError),
    (dict(t_end=-1), ValueError), (dict(t_end=1e9), ValueError),
    (dict(material={"sigma_factor": -1}), ValueError),
    (dict(material={"radial_return": "no"}), TypeError),
])
def test_api_refuses_bad_arguments_without_a_failed_record(kw, exc, tmp_path):
    sc = rp.Scenario(0.35, 0.10, 0.06, 12.5)
    with pytest.raises(exc):
        rp.run_scenario(sc, "a4", root=tmp_path, **kw)
    swept = {k: v for k, v in kw.items() if k in ("settings", "material", "max_wall_s")}
    if swept:  # a sweep refuses the same before its first run
        with pytest.raises(exc):
            rp.sweep([sc], "x4", root=tmp_path, progress=False, **swept)
    assert _written(tmp_path) == []


@pytest.mark.parametrize("kw", [dict(lattice="foo"), dict(anchor=3), dict(jitter=5.0),
                                dict(R_t=10.0), dict(rotate_target=float("nan"))])
def test_scenario_refuses_bad_fields(kw):
    base = dict(phi=0.35, R_t=0.10, R_p=0.06, v=12.5)
    with pytest.raises(ValueError):
        rp.Scenario(**{**base, **kw})


def test_scene_and_settings_checks():
    with pytest.raises(ValueError, match="v="):
        collision(0.10, 0.06, 0.35, None, 0.0104)
    with pytest.raises(ValueError, match="rho_s"):
        collision(0.10, 0.06, 0.35, 5.0, 0.0104, rho_s=-1)
    from porosph.sph.integrator import Integrator
    scene = collision(0.03, 0.015, 0.35, 5.0, 0.005)
    for kw, word in ((dict(spacing=-0.01), "spacing"), (dict(spacing=0.005, rho_s=-1), "rho_s")):
        with pytest.raises(ValueError, match=word):
            Integrator(scene.particles, **kw)
    assert NumericalSettings(cfl=np.float32(0.3)).cfl == pytest.approx(0.3)
    with pytest.raises(TypeError, match="cfl"):
        NumericalSettings(cfl="0.3")
    with pytest.raises(TypeError, match="radial_return"):
        MaterialVariant(radial_return="no")


def _good_record(sc, tier="x4") -> dict:
    return dict(scenario=sc.__dict__, status="ok", growth=True, m1=3.5, m_t=2.9, m_p=0.6,
                E_diss=1.0, E_init=1.0, neutral=False, phi_largest=0.4, wall_s=1.0)


@pytest.mark.parametrize("change", [
    dict(m_t=0.0), dict(E_init=0.0), dict(E_diss=None), dict(m1=float("nan")),
    dict(growth=False), dict(m_p=-1.0), "other_scenario",
])
def test_untrustworthy_records_are_named_and_left_out(change, tmp_path):
    sc = rp.Scenario(0.35, 0.10, 0.06, 12.0)
    rec = _good_record(sc)
    if change == "other_scenario":
        rec["scenario"] = rp.Scenario(0.35, 0.10, 0.06, 12.5).__dict__
    else:
        rec.update(change)
        rec = {k: v for k, v in rec.items() if v is not None}
    path = rp.record_path(sc, "x4", tmp_path)
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps(rec, allow_nan=True))
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        assert rp.load_records("x4", tmp_path) == {}
        res = rp.compare("x4", root=tmp_path)  # never crashes, never counts it
    assert res["summary"]["rows_simulated"] == 0
    assert any(str(path) in str(x.message) for x in w)


def test_a_record_under_another_name_does_not_block_its_scenario(tmp_path, monkeypatch):
    sc = rp.Scenario(0.35, 0.10, 0.06, 12.0)
    rec = _good_record(rp.Scenario(0.35, 0.10, 0.06, 12.5))
    path = rp.record_path(sc, "x4", tmp_path)
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps(rec))
    ran = []

    def fake(scene, settings, **kw):
        ran.append(scene)
        return dict(_good_record(sc), stop_reason="decided")
    monkeypatch.setattr("porosph.run.simulation.run_collision", fake)
    out = rp.run_scenario(sc, "x4", root=tmp_path)
    assert ran and out["scenario"]["v"] == 12.0


@pytest.mark.parametrize("damage", ["next_check", "clock"])
def test_damaged_checkpoint_state_is_refused(damage, tmp_path):
    from porosph.run.checkpoint import load_checkpoint, save_checkpoint_file
    from porosph.sph.integrator import Integrator
    from porosph.physics import frozen_settings
    scene = collision(0.03, 0.015, 0.35, 5.0, 0.005)
    integ = Integrator(scene.particles, scene.spacing, frozen_settings())
    loop = dict(name="x", settings={}, material={}, history={}, decided=False,
                quiet_since=None, next_check=0.01, dts=[], updates=0, elapsed=0.0, calls=[])
    path = tmp_path / "c.npz"
    if damage == "next_check":
        loop["next_check"] = "soon"
        save_checkpoint_file(path, integ, loop)
    else:
        save_checkpoint_file(path, integ, loop)
        with np.load(path) as z:
            arrays = {k: z[k] for k in z.files}
        arrays["clock"] = np.array([-1.0, *np.asarray(arrays["clock"])[1:]])
        io.write_npz_atomic(path, arrays)
    with pytest.raises(io.DamagedFile, match="damaged"):
        load_checkpoint(path, integ)


def test_checkpoint_debris_goes_and_the_progress_bar_stops_at_its_end(tmp_path, capsys):
    """A killed checkpoint write leaves .<name>.npz.<random>.part: gone at the next start;
    a run that stops at t_end never pushes its bar past the total (TqdmWarning)."""
    from porosph.physics import frozen_settings
    from porosph.run.simulation import run_collision
    ck = tmp_path / "run.npz"
    debris = tmp_path / ".run.npz.k3j2.part"
    debris.write_bytes(b"half a checkpoint")
    other = tmp_path / ".other.npz.k3j2.part"  # another run's: not ours to remove
    other.write_bytes(b"x")
    scene = collision(0.03, 0.015, 0.35, 5.0, 0.005)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run_collision(scene, frozen_settings(), t_end=0.0012, progress=True,
                      checkpoint_path=ck)
    assert not debris.exists() and other.exists()
    assert "-00:00" not in capsys.readouterr().err


@pytest.mark.parametrize("call", [
    lambda root: rp.run_scenario("x", "x4", root=root),
    lambda root: rp.run_scenario(rp.Scenario(0.35, 0.10, 0.06, 12.5), "x4", root=root,
                                 threads="2"),
    lambda root: rp.run_scenario(rp.Scenario(0.35, 0.10, 0.06, 12.5), "x4", root=5),
    lambda root: rp.sweep(["x"], "x4", root=root),
    lambda root: rp.Scenario(0.35, 0.10, 0.06, None),
    lambda root: __import__("porosph.run.simulation").run.simulation.run_collision("x"),
    lambda root: __import__("porosph.sph.integrator").sph.integrator.Integrator("x", 0.01),
], ids=["scenario str", "threads str", "root int", "sweep of str", "v None",
        "run_collision str", "Integrator str"])
def test_wrong_types_are_named_not_attribute_errors(call, tmp_path):
    with pytest.raises((TypeError, ValueError)):
        call(tmp_path)
    assert _written(tmp_path) == []


def test_fast_mode_run_defaults_to_its_own_physics_version(capsys):
    """`porosph run --geometry axisym` runs the newest version the fast mode has (v2), as
    the README says, instead of failing on the 3-D default."""
    from porosph.physics import default_version
    assert main(["run", "--geometry", "axisym", "--quiet", "--spacing-mm", "12",
                 "--t-end", "0.002"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert default_version("axisym") == 2
    assert rec["settings"]["gradient_correction"] is False
