"""A run paused with a checkpoint and continued gives the uninterrupted run's record."""
import numpy as np
import pytest

from porosph.scenes import collision
from porosph.run.simulation import run_collision


def _scene():
    return collision(0.02, 0.012, 0.35, 8.0, 0.004)


def test_checkpoint_resume_is_bit_identical(tmp_path):
    kw = dict(t_end=0.004, check_interval=0.001, progress=False, early_stop=False)
    full = run_collision(_scene(), **kw)
    ck = tmp_path / "run.npz"
    part = run_collision(_scene(), checkpoint_path=ck, stop_after_steps=37, **kw)
    assert part["stop_reason"] == "paused" and part["steps"] == 37 and ck.exists()
    part2 = run_collision(_scene(), checkpoint_path=ck, stop_after_steps=41, **kw)
    assert part2["stop_reason"] == "paused" and part2["steps"] == 78
    done = run_collision(_scene(), checkpoint_path=ck, **kw)
    assert not ck.exists()  # removed when the run ends
    assert done["steps"] == full["steps"] and done["stop_reason"] == full["stop_reason"]
    for k in ("m1", "m2", "t_stop", "energy_error", "dt_min", "dt_max", "neighbour_builds"):
        assert done[k] == full[k], k
    assert full["mirror_reflections"] == done["mirror_reflections"] == 0  # no mirrors in 3-D
    assert done["energy"] == full["energy"]
    # the record lists its three parts: steps add up, each call's threads are known
    assert [c["steps"] for c in done["calls"]] == [37, 41, full["steps"] - 78]
    assert all(c["threads"] >= 1 and c["wall_s"] > 0 and c["git_commit"]
               for c in done["calls"])
    assert "calls" not in full
    for k, v in full["history"].items():
        np.testing.assert_array_equal(done["history"][k], v, err_msg=k)


def test_checkpoint_resumes_under_another_cell_ordering():
    """A checkpoint written with one cell ordering continues under the other: the state is
    re-sorted with it (the same particles, positions and rates), and the next step agrees
    with the uninterrupted one to round-off."""
    from porosph.sph.integrator import Integrator
    sc = _scene()
    a = Integrator(sc.particles, sc.spacing)
    for _ in range(30):
        a.step()
    d = {k: np.copy(v) if isinstance(v, np.ndarray) else v
         for k, v in a.checkpoint_state().items()}
    b = Integrator(_scene().particles, sc.spacing)
    b.nlist.curve = "morton"
    b.restore_state(d)
    order = b.nlist.rebuild(b.P.x)
    assert np.array_equal(order, np.arange(b.P.n))  # sorted along its own curve
    key_a = np.lexsort(a.P.x.T)
    key_b = np.lexsort(b.P.x.T)
    np.testing.assert_array_equal(a.P.x[key_a], b.P.x[key_b])
    np.testing.assert_array_equal(a.acc[key_a], b.acc[key_b])
    a.step()
    b.step()
    ka, kb = np.lexsort(a.P.x.T), np.lexsort(b.P.x.T)
    np.testing.assert_allclose(b.P.v[kb], a.P.v[ka], rtol=0, atol=1e-12 * np.abs(a.P.v).max())


def test_checkpoint_of_another_scene_is_refused(tmp_path):
    ck = tmp_path / "run.npz"
    run_collision(_scene(), t_end=0.004, progress=False, checkpoint_path=ck,
                  stop_after_steps=3)
    other = collision(0.02, 0.012, 0.35, 9.0, 0.004)
    with pytest.raises(ValueError, match="checkpoint"):
        run_collision(other, t_end=0.004, progress=False, checkpoint_path=ck)


def test_paused_scenario_writes_no_record(tmp_path):
    """run_scenario with checkpoint and a wall limit pauses: the sweep sees no record (so
    it neither skips nor trusts a half-run), and the state waits beside the record path."""
    from porosph import replication as rp
    sc = rp.Scenario(0.35, 0.10, 0.06, 12.5)
    rec = rp.run_scenario(sc, "x4", root=tmp_path, max_wall_s=0.5, checkpoint=True)
    assert rec["status"] == "paused"
    path = rp.record_path(sc, "x4", tmp_path)
    assert not path.exists() and path.with_suffix(".ckpt.npz").exists()
    assert rp.load_records("x4", tmp_path) == {}


def test_wall_limit_counts_this_call_only(tmp_path):
    """A continued run gets its own wall limit, while the record's wall_s sums every call.

    The first call's recorded time is set to 100 s in its checkpoint (as if it had run that
    long) and the continued call gets a 50 s limit: counted over the whole run it would
    pause after its first step, counted per call both steps run; and the 100 s must show
    in wall_s. (Timing two real calls against each other was flaky on a loaded machine.)"""
    import json
    ck = tmp_path / "run.npz"
    kw = dict(t_end=0.004, progress=False, checkpoint_path=ck)
    a = run_collision(_scene(), stop_after_steps=5, **kw)
    assert a["wall_s"] < 50
    with np.load(ck) as z:
        arrays = {k: z[k] for k in z.files}
    loop = json.loads(str(arrays["loop"]))
    loop["elapsed"] = 100.0
    arrays["loop"] = np.array(json.dumps(loop))
    np.savez(ck, **arrays)
    b = run_collision(_scene(), stop_after_steps=2, max_wall_s=50.0, **kw)
    assert b["stop_reason"] == "paused" and b["steps"] == 7
    assert 100.0 <= b["wall_s"] < 150.0  # the first call's time is carried over
    with pytest.raises(ValueError, match="checkpoint_path"):
        run_collision(_scene(), t_end=0.004, progress=False, stop_after_steps=3)


def test_checkpoint_refused_for_ghost_solvers(tmp_path):
    scene = collision(0.02, 0.012, 0.35, 8.0, 0.004, geometry="axisym")
    with pytest.raises(ValueError, match="3-D and quarter scenes only"):
        run_collision(scene, t_end=0.004, progress=False, checkpoint_path=tmp_path / "a.npz")


def test_signal_stops_a_checkpointed_run_between_steps(tmp_path, monkeypatch):
    """SIGTERM during a checkpointed run: the step in progress finishes, the checkpoint is
    written, RunInterrupted is raised, the caller's handler is back; continuing gives the
    uninterrupted run bit for bit.  (A run without the deferral would see the test's own
    handler raise mid-step instead.)"""
    import os
    import signal

    from porosph.run import simulation as sim

    kw = dict(t_end=0.004, check_interval=0.001, progress=False, early_stop=False)
    full = run_collision(_scene(), **kw)
    ck = tmp_path / "run.npz"

    class Killed(Exception):
        pass

    def die(signum, frame):
        raise Killed

    real = sim.integrator_for

    def signalling_integrator(*a, **k):
        integ = real(*a, **k)
        step, n = integ.step, [0]

        def step_then_signal():
            dt = step()
            n[0] += 1
            if n[0] == 20:
                os.kill(os.getpid(), signal.SIGTERM)
            return dt
        integ.step = step_then_signal
        return integ

    old = signal.signal(signal.SIGTERM, die)
    try:
        monkeypatch.setattr(sim, "integrator_for", signalling_integrator)
        with pytest.raises(sim.RunInterrupted) as err:
            run_collision(_scene(), checkpoint_path=ck, **kw)
        assert err.value.signum == signal.SIGTERM and ck.exists()
        assert signal.getsignal(signal.SIGTERM) is die  # the caller's handler restored
    finally:
        signal.signal(signal.SIGTERM, old)
    monkeypatch.undo()
    done = run_collision(_scene(), checkpoint_path=ck, **kw)
    assert [c["steps"] for c in done["calls"]] == [20, full["steps"] - 20]
    for k in ("m1", "m2", "t_stop", "steps", "energy_error", "dt_min", "dt_max"):
        assert done[k] == full[k], k
    assert done["energy"] == full["energy"]


def test_keep_unfinished_keeps_a_paused_run_without_an_outcome(tmp_path):
    """A paused run's checkpoint becomes a committable 'unfinished' record outside the tier
    records: its calls and history, the full bodies' masses and E_init, the closing speed
    (20 steps in, just after the first contact: just below the impact speed), and no outcome.
    Paused by step count, not wall time: how far 0.5 s of wall got depended on the machine."""
    from porosph import replication as rp
    sc = rp.Scenario(0.35, 0.10, 0.06, 12.5)
    paused = rp.run_scenario(sc, "x4", root=tmp_path / "res", stop_after_steps=20,
                             checkpoint=True)
    assert paused["status"] == "paused"
    with pytest.raises(ValueError, match="checkpoint=True"):
        rp.run_scenario(sc, "x4", root=tmp_path / "res", stop_after_steps=20)
    with pytest.raises(ValueError, match="stop_after_steps must be a whole number >= 1"):
        rp.run_scenario(sc, "x4", root=tmp_path / "bad", stop_after_steps=0, checkpoint=True)
    assert not (tmp_path / "bad").exists()  # refused, not recorded as a failed run
    rec = rp.keep_unfinished(sc, "x4", root=tmp_path / "res", out_root=tmp_path / "unf")
    scene = rp.scene_of(sc, "x4")
    assert rec["status"] == "unfinished" and "growth" not in rec and "m1" not in rec
    assert rec["steps"] == sum(c["steps"] for c in rec["calls"]) == 20
    assert rec["m_t"] == pytest.approx(scene.m_t) and rec["m_p"] == pytest.approx(scene.m_p)
    assert rec["E_init"] == pytest.approx(scene.e_init)
    assert 0.9 * 12.5 < rec["closing_speed_ms"] < 12.5
    assert rp.load_records("x4", tmp_path / "res") == {}  # the tier records stay empty
    assert rp.load_records("x4", tmp_path / "unf")[sc]["status"] == "unfinished"
    with pytest.raises(FileNotFoundError, match="checkpoint"):
        rp.keep_unfinished(rp.Scenario(0.35, 0.10, 0.06, 9.0), "x4", root=tmp_path / "res")


def test_keep_unfinished_of_a_quarter_run_gives_the_whole_bodies(tmp_path):
    """A quarter tier's checkpoint holds a quarter of the particles; the kept record's
    masses and E_init are the whole bodies', as its history's m1 is."""
    from porosph import replication as rp
    sc = rp.tier_scenario(rp.Scenario(0.35, 0.10, 0.06, 12.5), "q4")
    assert rp.run_scenario(sc, "q4", root=tmp_path / "res", stop_after_steps=10,
                           checkpoint=True)["status"] == "paused"
    rec = rp.keep_unfinished(sc, "q4", root=tmp_path / "res", out_root=tmp_path / "unf")
    scene = rp.scene_of(sc, "q4")
    assert rec["m_t"] == pytest.approx(scene.m_t) and rec["m_p"] == pytest.approx(scene.m_p)
    assert rec["E_init"] == pytest.approx(scene.e_init)


def test_quarter_checkpoint_resume_is_bit_identical(tmp_path):
    """The quarter solver's list is rebuilt from the checkpoint's anchor: the continued
    run is the uninterrupted one, bit for bit."""
    def scene():
        return collision(0.02, 0.012, 0.35, 8.0, 0.004, anchor="centred", geometry="quarter")
    kw = dict(t_end=0.004, check_interval=0.001, progress=False, early_stop=False)
    full = run_collision(scene(), **kw)
    ck = tmp_path / "q.npz"
    part = run_collision(scene(), checkpoint_path=ck, stop_after_steps=33, **kw)
    assert part["stop_reason"] == "paused" and ck.exists()
    done = run_collision(scene(), checkpoint_path=ck, **kw)
    assert done["steps"] == full["steps"] and done["neighbour_builds"] == full["neighbour_builds"]
    for k in ("m1", "m2", "t_stop", "energy_error", "dt_min", "dt_max", "mirror_reflections"):
        assert done[k] == full[k], k
    assert done["energy"] == full["energy"]
    for k, v in full["history"].items():
        np.testing.assert_array_equal(done["history"][k], v, err_msg=k)


def test_a_checkpointed_sweep_pauses_its_runs_and_the_axisymmetric_tier_runs_without(
        tmp_path, monkeypatch):
    """sweep(checkpoint=True) hands the flag to every 3-D run (a paused run: no record, its
    state beside the record path, so the next sweep continues it), and drops it on the
    axisymmetric tier, whose solver refuses checkpoints."""
    from porosph import replication as rp
    sc = rp.Scenario(0.35, 0.10, 0.06, 12.5)
    recs = rp.sweep([sc], "x4", root=tmp_path, workers=1, threads=1, max_wall_s=0.5,
                    progress=False, checkpoint=True)
    path = rp.record_path(sc, "x4", tmp_path)
    assert recs == {} and not path.exists() and path.with_suffix(".ckpt.npz").exists()
    seen = []
    monkeypatch.setattr(rp.runs, "_run_job", lambda job: seen.append((job[1], job[-1])))
    rp.sweep([sc], "a4", root=tmp_path, workers=1, progress=False, checkpoint=True)
    assert seen == [("a4", False)]


def test_the_clock_row_round_trips_and_reads_rows_without_the_reflection_count():
    from porosph.sph import clock
    row = clock.pack(0.0125, 812, 1.5e-6, 214, 7)
    assert clock.unpack(row) == dict(t=0.0125, steps=812, dt=1.5e-6, builds=214,
                                     reflections=7)
    assert clock.unpack(clock.pack(0.0, 0, 1e-6, 1, None))["reflections"] is None
    old = clock.unpack(row[:4])  # written before the count existed
    assert old["reflections"] is None and old["steps"] == 812
