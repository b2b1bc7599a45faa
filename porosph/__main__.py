"""python -m porosph: the command line (porosph.cli)."""
import sys

from .cli import main

sys.exit(main())
