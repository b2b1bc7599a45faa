"""python -m porosph.cli: the same command line as python -m porosph."""
import sys

from . import main

sys.exit(main())
