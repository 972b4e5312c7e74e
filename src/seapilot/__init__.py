"""seapilot: design and judge ship heading autopilots in waves."""

from __future__ import annotations

__version__ = "0.1.0"
