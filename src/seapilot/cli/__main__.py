"""``python -m seapilot.cli``: the ``seapilot`` command."""

import sys

from .commands import main

sys.exit(main())
