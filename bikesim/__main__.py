import sys

from bikesim.cli import run

sys.exit(run())
