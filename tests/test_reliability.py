"""No lost or misread record, no silent wrong answer: temporaries, locks, damaged files,
bad input refused before any work, orphaned workers, classification at round-off."""
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from porosph.sph import diagnostics as dg
from porosph import io
from porosph import replication as rp
from porosph.cli import main
from porosph.scenes import collision
from porosph.run.simulation import checkpoint_lock, run_collision


def _scene():
    return collision(0.02, 0.012, 0.35, 8.0, 0.004)


def _files(root: Path):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


# --------------------------------------------------------------- temporaries ---
def test_temporaries_match_no_reader_glob(tmp_path, monkeypatch):
    """A write killed between temp file and rename leaves a hidden .part file that no
    *.json / *.npz glob sees, and a sweep removes it on resume."""
    seen = []
    real = os.replace

    def spy(src, dst):
        seen.append(Path(src).name)
        real(src, dst)
    monkeypatch.setattr(os, "replace", spy)
    io.write_json_atomic(tmp_path / "a.json", {"x": 1})
    io.write_npz_atomic(tmp_path / "b.npz", {"x": np.arange(3)})
    assert all(n.startswith(".") and n.endswith(io.TEMP_SUFFIX) for n in seen)
    debris = tmp_path / seen[0]
    debris.write_text(json.dumps({"scenario": {"phi": 0.35, "R_t": 0.04, "R_p": 0.02,
                                               "v": 1.0}, "status": "ok", "growth": True,
                                  "m1": 1.0, "m_t": 0.5}))
    assert not [p for p in tmp_path.glob("*.json") if p.name != "a.json"]
    assert not [p for p in tmp_path.glob("*.npz") if p.name != "b.npz"]
    assert io.remove_stale_temps(tmp_path) == 0  # fresh: a writer may be alive
    with io.exclusive(tmp_path / ".a.lock", "a"):  # its writer holds the lock: kept
        assert io.remove_stale_temps(tmp_path, lock_for=lambda n: tmp_path / ".a.lock") == 0
    assert io.remove_stale_temps(tmp_path, lock_for=lambda n: tmp_path / ".a.lock") == 1
    assert not debris.exists()
    other = tmp_path / f".b.json.x{io.TEMP_SUFFIX}"
    other.write_text("")
    old = time.time() - 3600
    os.utime(other, (old, old))
    assert io.remove_stale_temps(tmp_path) == 1 and not other.exists()


def test_a_complete_temporary_is_never_taken_for_a_record(tmp_path):
    sc = rp.Scenario(0.35, 0.04, 0.02, 1.0)
    d = rp.record_dir("ci", tmp_path)
    d.mkdir(parents=True)
    temp = d / f".{sc.stem(rp.tier_spacing('ci'))}.json.abcd{io.TEMP_SUFFIX}"
    temp.write_text(json.dumps(dict(scenario=sc.__dict__, status="ok", growth=False,
                                    m1=0.1, m_t=1.0)))
    assert rp.load_records("ci", tmp_path) == {}


# ------------------------------------------------------------ damaged files ---
DAMAGED_RECORDS = {
    "list": "[]",
    "no_fields": json.dumps({"scenario": {}}),
    "ok_without_growth": json.dumps({"scenario": {"phi": 0.35, "R_t": 0.1, "R_p": 0.06,
                                                  "v": 12.0}, "status": "ok"}),
    "truncated": '{"scenario": {"phi": 0.35, "R_t": 0.1',
    "string_phi": json.dumps({"scenario": {"phi": "0.35", "R_t": 0.1, "R_p": 0.06,
                                           "v": 12.0}, "status": "failed"}),
    "empty": "",
}


@pytest.mark.parametrize("kind", sorted(DAMAGED_RECORDS))
def test_damaged_record_is_reported_by_name_and_ignored(kind, tmp_path, capsys):
    d = rp.record_dir("ci", tmp_path)
    d.mkdir(parents=True)
    bad = d / f"{kind}.json"
    bad.write_text(DAMAGED_RECORDS[kind])
    damaged = []
    with pytest.warns(RuntimeWarning, match=str(bad.name)):
        assert rp.load_records("ci", tmp_path, damaged=damaged) == {}
    assert damaged and damaged[0][0] == bad
    with pytest.warns(RuntimeWarning):
        assert main(["compare", "--tier", "ci", "--root", str(tmp_path)]) == 0
    assert "0/0" in capsys.readouterr().out


def _checkpoint(tmp_path) -> Path:
    ck = tmp_path / "run.npz"
    run_collision(_scene(), t_end=0.004, progress=False, checkpoint_path=ck,
                  stop_after_steps=2)
    assert ck.exists()
    return ck


def _damage(ck: Path, kind: str) -> None:
    raw = ck.read_bytes()
    if kind == "empty":
        ck.write_bytes(b"")
    elif kind.startswith("truncated"):
        ck.write_bytes(raw[: int(len(raw) * float(kind.split("_")[1]))])
    elif kind.startswith("flipped"):
        b = bytearray(raw)
        b[int(len(b) * float(kind.split("_")[1]))] ^= 0xFF
        ck.write_bytes(bytes(b))
    elif kind == "text":
        ck.write_text("not a checkpoint")
    elif kind == "no_loop":
        with np.load(ck) as z:
            arrays = {k: z[k] for k in z.files if k != "loop"}
        np.savez(ck, **arrays)
    elif kind == "bad_loop":
        with np.load(ck) as z:
            arrays = {k: z[k] for k in z.files}
        arrays["loop"] = np.array("{not json")
        np.savez(ck, **arrays)
    elif kind == "other_scene":
        with np.load(ck) as z:
            arrays = {k: z[k] for k in z.files}
        arrays["P_x"] = arrays["P_x"][:-1]
        np.savez(ck, **arrays)
    elif kind == "zip_of_nothing":
        with zipfile.ZipFile(ck, "w") as z:
            z.writestr("readme.txt", "hello")


CHECKPOINT_DAMAGE = ["empty", "truncated_0.1", "truncated_0.5", "truncated_0.99",
                     "flipped_0.3", "flipped_0.7", "flipped_0.999", "text", "no_loop",
                     "bad_loop", "other_scene", "zip_of_nothing"]


@pytest.mark.parametrize("kind", CHECKPOINT_DAMAGE)
def test_damaged_checkpoint_is_named_not_a_traceback(kind, tmp_path):
    ck = _checkpoint(tmp_path)
    _damage(ck, kind)
    try:
        rec = run_collision(_scene(), t_end=0.004, progress=False, checkpoint_path=ck)
    except io.DamagedFile as e:
        assert str(ck) in str(e)
        return
    # a flipped byte in stored data that the zip CRC does not cover would be undetectable;
    # then the run must at least be complete and sane
    assert kind.startswith("flipped") and rec["stop_reason"] in ("t_end", "fragmented")


def test_check_refuses_missing_damaged_or_empty_baselines(tmp_path, capsys):
    empty = tmp_path / "empty.json"
    empty.write_text(json.dumps(dict(tier="x4", physics_version=rp.PHYSICS_VERSION,
                                     scenarios=[], agree=0, simulated=0, outcomes={})))
    broken = tmp_path / "broken.json"
    broken.write_text("{")
    for path, word in ((tmp_path / "missing.json", "does not exist"),
                       (empty, "no scenarios"), (broken, "damaged")):
        assert main(["check", "--baseline", str(path)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("porosph: error:") and word in err and str(path) in err


# -------------------------------------------------------------------- locks ---
def test_second_run_on_one_checkpoint_is_refused(tmp_path):
    ck = tmp_path / "run.npz"
    with io.exclusive(checkpoint_lock(ck), "checkpoint"):
        with pytest.raises(io.Busy, match="in use"):
            run_collision(_scene(), t_end=0.004, progress=False, checkpoint_path=ck,
                          stop_after_steps=2)
    assert not ck.exists()
    rec = run_collision(_scene(), t_end=0.004, progress=False, checkpoint_path=ck,
                        stop_after_steps=2)
    assert rec["stop_reason"] == "paused" and not checkpoint_lock(ck).exists()


def test_two_sweeps_into_one_root_run_each_scenario_once(tmp_path):
    sc = rp.Scenario(0.35, 0.04, 0.02, 30.0)
    path = rp.record_path(sc, "ci", tmp_path)
    with io.exclusive(rp.record_lock(path), "record"):
        rec = rp.run_scenario(sc, "ci", tmp_path)  # as a second sweep would
        assert rec["status"] == "busy" and not path.exists()
    rec = rp.run_scenario(sc, "ci", tmp_path)
    assert rec["status"] == "ok"
    again = rp.run_scenario(sc, "ci", tmp_path)  # finished meanwhile: not re-run
    assert again["wall_s"] == rec["wall_s"]
    assert _files(rp.record_dir("ci", tmp_path)) == [path.name]


def test_bodies_too_small_for_the_tier_are_refused_before_any_record(tmp_path):
    # 1.6 mm across the projectile: not 3 particles at 10.4 mm; must not leave a failed record
    sc = rp.Scenario(0.35, 0.001, 0.0008, 5.0)
    with pytest.raises(ValueError, match="spacing"):
        rp.run_scenario(sc, "ci", tmp_path)
    with pytest.raises(ValueError, match="spacing"):
        rp.bisect_threshold((0.35, 0.001, 0.0008), "ci", root=tmp_path)
    assert _files(tmp_path) == []


# ---------------------------------------------------------- outcome honesty ---
def test_growth_needs_more_than_round_off():
    m_t, m_p = 2.93, 0.63
    assert not dg.classify(m_t * (1 + 2.4e-15), m_p, m_t, m_p)["growth"]
    assert dg.classify(m_t * (1 + 1e-6), m_p, m_t, m_p)["growth"]
    assert not dg.fragmented(m_t * (1 - 2.4e-15), m_t) and dg.fragmented(0.99 * m_t, m_t)


def test_wall_limited_run_carries_no_outcome():
    rec = run_collision(_scene(), t_end=0.004, progress=False, max_wall_s=1e-6)
    assert rec["stop_reason"] == "wall_limit" and rec["growth"] is None
    assert rec["neutral"] is None and rec["growth_at_stop"] is not None


def test_time_step_bounded_by_the_approach_speed():
    from porosph.sph.integrator import Integrator, NumericalSettings
    sc = collision(0.04, 0.02, 0.15, 30.0, 0.008)
    plain = Integrator(sc.particles, sc.spacing, NumericalSettings())  # no bound (v2's)
    bounded = Integrator(collision(0.04, 0.02, 0.15, 30.0, 0.008).particles, sc.spacing,
                         NumericalSettings(approach_cfl=0.3))
    # before contact only the body's own signal speed limits dt: the projectile closes
    # more than one smoothing length in a step at 30 m/s and phi = 0.15
    assert 30.0 * plain.timestep() > plain.h
    assert 30.0 * bounded.timestep() == pytest.approx(0.3 * bounded.h, rel=1e-12)
    assert bounded.dt_limit == ("approach", -1)  # what set dt is recorded
    kind, k = plain.dt_limit
    assert kind == "signal" and plain.vsig[k] == plain.vsig.max()


def test_limiting_particle_keeps_its_identity_through_a_rebuild():
    """dt_limit's index follows its particle when a rebuild re-sorts the arrays."""
    from porosph.sph.integrator import Integrator
    sc = collision(0.04, 0.02, 0.15, 5.0, 0.008)
    it = Integrator(sc.particles, sc.spacing)
    it.step()
    k = int(np.argmin(it.P.x[:, 2]))  # a particle far from the middle of the sort order
    x_k = it.P.x[k].copy()
    it.P.x[:] = it.P.x[::-1].copy()  # a permutation the rebuild must undo
    it.dt_limit = ("signal", it.P.n - 1 - k)  # x_k's index now
    it.nlist.offsets = None
    it._maybe_rebuild()
    kind, k2 = it.dt_limit
    assert kind == "signal" and np.array_equal(it.P.x[k2], x_k)


def test_record_tallies_what_set_every_step():
    rec = run_collision(_scene(), t_end=0.002, progress=False)
    tally = rec["dt_steps"]
    assert sum(tally["by_limit"].values()) == rec["steps"] and not tally["partial"]
    with_particle = sum(n for k, n in tally["by_limit"].items() if "/" in k)
    assert sum(tally["phi_counts"]) == with_particle > 0
    assert set(tally["by_limit"]) <= {f"{a}/{b}" for a in ("signal", "acceleration")
                                      for b in ("elastic", "compressive", "tensile")} | {"approach"}


# ------------------------------------------------------------ orphaned workers ---
def _children(pid: int) -> list[int]:
    kids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                kids.append(int(d.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_sweep_workers_end_with_their_parent(sig, tmp_path):
    code = textwrap.dedent(f"""
        from pathlib import Path
        from porosph import replication as rp
        scen = [rp.Scenario(0.35, 0.10, 0.06, v) for v in (11.0, 12.0, 13.0, 14.0)]
        rp.sweep(scen, "ci", root=Path({str(tmp_path)!r}), workers=2, threads=1,
                 progress=False)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code])
    t0 = time.time()
    kids = []
    while time.time() - t0 < 60:
        kids = [k for k in _children(proc.pid) if _alive(k)]
        if len(kids) >= 2:
            break
        time.sleep(0.1)
    assert len(kids) >= 2, "the sweep started no workers"
    time.sleep(1.0)
    proc.send_signal(sig)
    proc.wait(timeout=30)
    t1 = time.time()
    while time.time() - t1 < 20 and any(_alive(k) for k in kids):
        time.sleep(0.1)
    assert not any(_alive(k) for k in kids), "workers outlived their sweep"


# ------------------------------------------------------------------ CLI fuzz ---
RUN = ["run", "--quiet", "--spacing-mm", "8", "--rt", "4", "--rp", "2"]
BAD_ARGS = [
    (RUN + ["--v", "1000"], "v="), (RUN + ["--v", "300"], "v="), (RUN + ["--v", "nan"], "v="),
    (RUN + ["--v", "inf"], "v="), (RUN + ["--v", "0"], "v="), (RUN + ["--phi", "nan"], "phi"),
    (RUN + ["--phi", "0.12"], "phi"), (RUN + ["--phi", "0.58"], "phi"),
    (["run", "--quiet", "--rt", "2", "--rp", "4", "--spacing-mm", "8"], "--rp"),
    (RUN + ["--rt", "-4"], "--rt"), (RUN + ["--spacing-mm", "0"], "spacing"),
    (RUN + ["--spacing-mm", "nan"], "spacing"), (RUN + ["--max-wall", "0"], "max_wall"),
    (RUN + ["--max-wall", "-1"], "max_wall"), (RUN + ["--max-wall", "nan"], "max_wall"),
    (RUN + ["--snapshot-interval", "0", "--out", "o"], "snapshot_interval"),
    (RUN + ["--snapshot-interval", "-0.1", "--out", "o"], "snapshot_interval"),
    (RUN + ["--snapshot-interval", "nan", "--out", "o"], "snapshot_interval"),
    (RUN + ["--snapshot-interval", "0.01"], "--out"),
    (RUN + ["--snapshot-interval", "0.01", "--out", "o", "--checkpoint", "c.npz"],
     "checkpoint"),
    (RUN + ["--check-interval", "inf"], "check_interval"),
    (RUN + ["--check-interval", "0"], "check_interval"),
    (RUN + ["--t-end", "-1", "--dry-run"], "t_end"), (RUN + ["--t-end", "nan"], "t_end"),
    (RUN + ["--t-end", "inf"], "t_end"), (RUN + ["--threads", "0"], "threads"),
    (RUN + ["--threads", "100000"], "threads"), (RUN + ["--h-factor", "-1"], "--h-factor"),
    (RUN + ["--alpha", "nan"], "alpha"), (RUN + ["--cfl", "0"], "cfl"),
    (RUN + ["--kernel", "gauss"], "kernel"), (RUN + ["--lattice", "bcc"], "lattice"),
    (RUN + ["--anchor", "x"], "anchor"), (RUN + ["--geometry", "2d"], "geometry"),
    (RUN + ["--rotate-target", "nan"], "rotate"),
    (RUN + ["--geometry", "axisym", "--checkpoint", "c.npz"], "checkpoint"),
    (RUN + ["--out", "afile/sub"], "--out"), (RUN + ["--out", "/proc/porosph"], "--out"),
    (RUN + ["--checkpoint", "adir"], "checkpoint"),
    (["sweep", "--root", "afile"], "--root"), (["sweep", "--threads", "0"], "threads"),
    (["sweep", "--workers", "0"], "workers"), (["sweep", "--max-wall", "-1"], "max_wall"),
    (["sweep", "--tier", "x7"], "tier"), (["sweep", "--subset", "none"], "subset"),
    (["compare", "--out", "afile"], "--out"), (["compare", "--tier", "zz"], "tier"),
    (["compare", "--root", "nowhere"], "--root"),
    (["baseline", "--out", "adir"], "--out"), (["baseline", "--out", "afile/x.json"], "--out"),
    (["baseline", "--limit", "0"], "--limit"),
    (["bisect", "--tol", "0"], "tol"), (["bisect", "--tol", "-1"], "tol"),
    (["bisect", "--tol", "nan"], "tol"), (["bisect", "--rt", "-4"], "--rt"),
    (["bisect", "--rt", "2", "--rp", "4"], "--rp"), (["bisect", "--phi", "0.9"], "phi"),
    (["bisect", "--hi", "500"], "--hi"), (["bisect", "--tier", "x9"], "tier"),
    (["bisect", "--root", "afile"], "root"),
    (["bisect", "--rt", "0.1", "--rp", "0.08"], "spacing"),
    (["check", "--workers", "0"], "workers"),
    (["check", "--baseline", "nothing.json"], "does not exist"),
]


@pytest.mark.parametrize("argv,word", BAD_ARGS, ids=[" ".join(a[0][:1] + a[0][7:])
                                                     for a in BAD_ARGS])
def test_cli_fuzz_bad_values_exit_2_with_one_line_and_write_nothing(argv, word, tmp_path,
                                                                     capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("POROSPH_DATA", str(tmp_path / "data"))
    (tmp_path / "afile").write_text("")
    (tmp_path / "adir").mkdir()
    before = _files(tmp_path)
    t0 = time.perf_counter()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("porosph: error:") and word in err and "\n" not in err, err
    assert _files(tmp_path) == before  # nothing written
    assert time.perf_counter() - t0 < 20  # refused before any simulation
