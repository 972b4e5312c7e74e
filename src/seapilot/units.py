"""Unit conversions used at the edges (scenario files, tables, plots).

Inside seapilot everything is SI and radians; knots and degrees appear only in names that
say so (``speed_kn``, ``rudder_deg``).
"""

from __future__ import annotations

__all__ = ["KNOT_M_S", "knots_to_m_s"]

KNOT_M_S = 1852.0 / 3600.0
"""One knot in m/s (the international nautical mile, 1852 m, per hour)."""


def knots_to_m_s(speed_kn: float) -> float:
    """Convert a speed in knots to metres per second.

    Examples
    --------
    >>> round(knots_to_m_s(15.0), 4)
    7.7167
    """
    return speed_kn * KNOT_M_S
