"""Checkpoint files of a run: the solver's arrays and the run-loop state in one .npz."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .. import io


def save_checkpoint_file(path: Path, integ, loop: dict) -> None:
    """Integrator state (arrays) and run-loop state (JSON) in one .npz, written atomically
    under a temporary name of its own (two writers never share one)."""
    arrays = integ.checkpoint_state()
    arrays["loop"] = np.array(json.dumps(loop))
    io.write_npz_atomic(path, arrays)


#: the run-loop state a checkpoint must hold
LOOP_KEYS = ("name", "settings", "material", "history", "decided", "quiet_since",
             "next_check", "dts", "updates", "elapsed", "calls")


def _number(x) -> bool:
    return not isinstance(x, bool) and isinstance(x, (int, float)) and np.isfinite(x)


def loop_problem(loop: dict, arrays: dict) -> None:
    """Raise ValueError where the run-loop state or the clock is not what a run writes:
    numbers where numbers belong, a clock at t >= 0 with whole step counts."""
    for k in ("next_check", "updates", "elapsed"):
        if not _number(loop[k]) or loop[k] < 0:
            raise ValueError(f"loop.{k} = {loop[k]!r} is not a number >= 0")
    if loop["quiet_since"] is not None and not _number(loop["quiet_since"]):
        raise ValueError(f"loop.quiet_since = {loop['quiet_since']!r} is not a number")
    for k, kind in (("history", dict), ("settings", dict), ("material", dict),
                    ("calls", list), ("dts", list)):
        if not isinstance(loop[k], kind):
            raise ValueError(f"loop.{k} is not a JSON {kind.__name__}")
    if "clock" in arrays:
        clock = np.asarray(arrays["clock"], dtype=float).ravel()
        if clock.size < 2 or not np.all(np.isfinite(clock)) or clock[0] < 0 \
                or clock[1] < 0 or clock[1] != int(clock[1]):
            raise ValueError(f"its clock {clock.tolist()} is not a time >= 0 and a step count")


def load_checkpoint(path: Path, integ) -> dict:
    """Restore the integrator from a checkpoint; returns the run-loop state.  A truncated,
    empty, corrupted or foreign file raises io.DamagedFile naming it (nothing restored)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        loop = json.loads(str(arrays["loop"]))
        if not isinstance(loop, dict) or any(k not in loop for k in LOOP_KEYS):
            raise ValueError("its run-loop state is incomplete")
        loop_problem(loop, arrays)
    except Exception as e:  # zipfile, EOF, pickle refusal, missing keys, bad JSON ...
        raise io.DamagedFile(f"checkpoint {path} is damaged ({type(e).__name__}: {e}); "
                             "delete it to start the run afresh") from None
    try:
        integ.restore_state(arrays)
    except Exception as e:
        raise io.DamagedFile(f"checkpoint {path} does not fit this scene or is damaged "
                             f"({type(e).__name__}: {e})") from None
    return loop


def checkpoint_lock(ckpt: Path) -> Path:
    """The lock file that guards a checkpoint while a run uses it."""
    return ckpt.with_name(f".{ckpt.name}.lock")
