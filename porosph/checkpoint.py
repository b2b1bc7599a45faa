"""Checkpoint files of a run: the solver's arrays and the run-loop state in one .npz."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from . import io


def save_checkpoint_file(path: Path, integ, loop: dict) -> None:
    """Integrator state (arrays) and run-loop state (JSON) in one .npz, written atomically
    under a temporary name of its own (two writers never share one)."""
    arrays = integ.checkpoint_state()
    arrays["loop"] = np.array(json.dumps(loop))
    io.write_npz_atomic(path, arrays)


#: the run-loop state a checkpoint must hold
LOOP_KEYS = ("name", "settings", "material", "history", "decided", "quiet_since",
             "next_check", "dts", "updates", "elapsed", "calls")


def load_checkpoint(path: Path, integ) -> dict:
    """Restore the integrator from a checkpoint; returns the run-loop state.  A truncated,
    empty, corrupted or foreign file raises io.DamagedFile naming it (nothing restored)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        loop = json.loads(str(arrays["loop"]))
        if not isinstance(loop, dict) or any(k not in loop for k in LOOP_KEYS):
            raise ValueError("its run-loop state is incomplete")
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
