"""Option types the commands share."""
from __future__ import annotations

import argparse
from pathlib import Path


def directory(text: str) -> Path:
    """A path option: never empty (Path('') would be the current directory)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path: give a directory")
    return Path(text)


def add_physics_version(p):
    p.add_argument("--physics-version", type=int, default=None,
                   help="records (and, for runs, the frozen setting) of this physics "
                        "version (porosph.physics; default: the pipeline's)")
