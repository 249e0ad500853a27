"""``python -m firmware_sim``: the same as ``ddmr emulate``."""

import sys

from firmware_sim.cli import main

sys.exit(main())
