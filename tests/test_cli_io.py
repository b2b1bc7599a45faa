import json
from pathlib import Path
import subprocess
import sys

import h5py
import numpy as np
import pytest

from porosph import io
from porosph.cli import main

REQUIRED = ["m1", "m2", "m_t", "m_p", "growth", "neutral", "E_init", "E_diss", "phi_largest",
            "n_target", "n_projectile", "steps", "t_stop", "stop_reason", "wall_s",
            "momentum_drift", "energy_error"]


def test_dry_run_prints_scene(capsys):
    assert main(["run", "--dry-run", "--spacing-mm", "2.6"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["n_target"] == 238238 and rec["n_projectile"] == 51477
    assert rec["simulated"] is False
    assert rec["provenance"]["version"]


@pytest.mark.parametrize("args,word", [
    (["--phi", "0.7"], "phi"), (["--rp", "0"], "--rp"), (["--v", "-1"], "v="),
    (["--spacing-mm", "60"], "spacing"), (["--lattice", "bcc"], "lattice"),
    (["--anchor", "middle"], "anchor"), (["--t-end", "0"], "t_end"),
])
def test_bad_input_is_one_clear_line(args, word, capsys):
    assert main(["run", "--dry-run" if word != "t_end" else "--quiet"] + args) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("porosph: error:") and word in err and "\n" not in err


def test_small_run_writes_record_and_snapshots(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["run", "--rt", "4", "--rp", "2", "--v", "3", "--spacing-mm", "8",
                 "--t-end", "0.01", "--quiet", "--out", str(out),
                 "--snapshot-interval", "0.005"]) == 0
    rec = json.loads(capsys.readouterr().out)
    for k in REQUIRED:
        assert k in rec, k
    files = sorted(p.name for p in out.iterdir())
    assert any(f.endswith(".json") for f in files) and any(f.endswith(".xdmf") for f in files)
    h5 = next(out.glob("*.h5"))
    names = io.snapshot_names(h5)
    assert len(names) >= 3
    snap = io.read_snapshot(h5, -1)
    n = rec["n_target"] + rec["n_projectile"]
    assert snap["position"].shape == (n, 3) and snap["stress_deviator"].shape == (n, 6)
    assert np.all(snap["pid"] == np.arange(n))
    xdmf = (out / h5.name).with_suffix(".xdmf").read_text()
    assert xdmf.count("<Grid Name=\"step_") == len(names)
    with h5py.File(h5) as f:  # every dataset the index names exists
        import re
        for ref in re.findall(r"\.h5:(/[\w/]+)<", xdmf):
            assert ref in f


def test_atomic_write_leaves_no_temp(tmp_path):
    p = io.write_json_atomic(tmp_path / "a" / "r.json", {"x": np.float64(1.5)})
    assert json.loads(p.read_text()) == {"x": 1.5}
    assert [q.name for q in p.parent.iterdir()] == ["r.json"]
    assert p.stat().st_mode & 0o777 == 0o644  # readable by all, like any committed file


def test_console_script_runs():
    r = subprocess.run([sys.executable, "-m", "porosph.cli", "run", "--dry-run"],
                       capture_output=True, text=True)
    assert r.returncode == 0 and json.loads(r.stdout)["name"] == "10cm-6cm-35%-12.5m/s"


def test_interrupted_run_exits_with_the_signal_code(monkeypatch, capsys):
    """A checkpointed run stopped by SIGTERM: one line saying where it stopped, exit 143."""
    import signal

    from porosph.run import simulation

    def interrupted(*a, **k):
        raise simulation.RunInterrupted("X stopped by signal 15; its checkpoint c continues it",
                                        signal.SIGTERM)
    monkeypatch.setattr(simulation, "run_collision", interrupted)
    assert main(["run", "--quiet", "--spacing-mm", "12", "--checkpoint", "c.npz"]) == 143
    err = capsys.readouterr().err.strip()
    assert err.startswith("porosph: X stopped by signal 15") and "\n" not in err
    # a plain Ctrl-C outside a checkpointed run: one line too, exit 130 (128 + SIGINT)
    monkeypatch.setattr(simulation, "run_collision",
                        lambda *a, **k: (_ for _ in ()).throw(KeyboardInterrupt()))
    assert main(["run", "--quiet", "--spacing-mm", "12"]) == 130
    err = capsys.readouterr().err.strip()
    assert "interrupted" in err and "\n" not in err


def test_study_command_refuses_bad_options_before_any_run(monkeypatch, capsys):
    from porosph import cli
    from porosph.replication import dissipation, paper_spacing
    monkeypatch.setattr(dissipation, "run_study", lambda **k: pytest.fail("ran"))
    assert cli.main(["study", "dissipation", "--workers", "0"]) == 2
    assert "workers" in capsys.readouterr().err
    assert cli.main(["study", "timestep", "--keep-unfinished"]) == 2
    assert "paper-spacing and dissipation studies" in capsys.readouterr().err
    monkeypatch.setattr(dissipation, "keep_unfinished_runs",
                        lambda: [dict(name="10cm-6cm-35%-25.37m/s")])
    monkeypatch.setattr(dissipation, "remove_superseded",
                        lambda: [Path("10cm-6cm-25pc-15.25ms_d5.2mm_centred.json")])
    assert cli.main(["study", "dissipation", "--keep-unfinished"]) == 0
    out = capsys.readouterr().out
    assert "kept 1 unfinished run(s): 10cm-6cm-35%-25.37m/s" in out
    assert "removed 1 a decided run superseded: 10cm-6cm-25pc-15.25ms_d5.2mm_centred" in out
    monkeypatch.setattr(paper_spacing, "keep_unfinished_runs",
                        lambda: [dict(name="10cm-6cm-35%-12.25m/s")])
    monkeypatch.setattr(paper_spacing, "remove_superseded", lambda: [])
    assert cli.main(["study", "paper-spacing", "--keep-unfinished"]) == 0
    out = capsys.readouterr().out
    assert "kept 1 unfinished run(s): 10cm-6cm-35%-12.25m/s" in out and "removed" not in out


def test_the_paper_spacing_study_prints_each_rungs_result(monkeypatch, capsys):
    from porosph import cli
    from porosph.replication import paper_spacing
    monkeypatch.setattr(paper_spacing, "run_campaign", lambda threads=2: [
        ("projectile size", (0.35, 0.10, 0.10), "q2", dict(v_th=7.12, err=0.5))])
    assert cli.main(["study", "paper-spacing", "--threads", "1"]) == 0
    assert "projectile size (0.35, 0.1, 0.1) q2: v_th 7.12 +- 0.5" in capsys.readouterr().out


def test_sweep_runs_the_drop_rows_checkpointed_at_a_quarter_tier(monkeypatch, capsys):
    """'porosph sweep --tier q2 --subset drop --checkpoint' asks for the paper's 18 drop rows
    at the quarter tier with checkpoints (the issue's resumable drop campaign)."""
    from porosph import replication as rp
    got = {}

    def fake_sweep(scen, tier, **kw):
        got.update(scen=list(scen), tier=tier, **kw)
        return {}
    monkeypatch.setattr(rp, "sweep", fake_sweep)
    main(["sweep", "--tier", "q2", "--subset", "drop", "--checkpoint",
          "--physics-version", "5"])
    assert got["tier"] == "q2" and got["checkpoint"] is True
    assert got["scen"] == rp.select("drop") and got["physics_version"] == 5
    main(["sweep", "--tier", "q2", "--subset", "drop"])
    assert got["checkpoint"] is False
