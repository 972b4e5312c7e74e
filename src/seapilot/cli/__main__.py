"""``python -m seapilot.cli``: the ``seapilot`` command."""

import sys

from .commands import console

sys.exit(console())
