"""Command line: ``porosph run ...`` simulates one head-on collision and prints its record.

One module per group of commands (``run``, ``pipeline``); option types they share in
``options``.  May import every layer below it."""
from __future__ import annotations

import argparse
import sys

from .. import __version__
from .pipeline import _add_pipeline
from .run import _add_run

__all__ = ["main"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="porosph", description=__doc__.split("\n\n")[0])
    parser.add_argument("--version", action="version", version=f"porosph {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    _add_run(sub)
    _add_pipeline(sub)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, TypeError, FileNotFoundError, IsADirectoryError, PermissionError) as e:
        print(f"porosph: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        # simulation.RunInterrupted (not imported here: --help stays fast) has written the
        # checkpoint; either way one line and the shell's code for the signal
        signum = getattr(e, "signum", None)
        print(f"porosph: {e}" if signum else "porosph: interrupted (Ctrl-C); finished "
              "records are kept, a sweep resumes where it stopped", file=sys.stderr)
        return 128 + (signum or 2)
    except BrokenPipeError:  # e.g. `porosph compare | head`: the reader left
        import os
        try:  # no second error when Python flushes stdout at exit
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return 0
