"""``python -m graspmap.sim``: the ``graspmap-sim`` command."""

import sys

from .cli import main

sys.exit(main())
