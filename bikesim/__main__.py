import sys

from bikesim.cli import main

sys.exit(main())
