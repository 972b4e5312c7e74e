"""Angle arithmetic shared by controllers, observers and metrics."""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

__all__ = ["heading_error"]


@register_jitable
def heading_error(psi, psi_d):
    """Heading error ``psi - psi_d`` wrapped to (-pi, pi] (floats or arrays; compiles).

    ``pi - mod(pi - e, 2 pi)`` with the modulo written as ``y - 2 pi floor(y / 2 pi)``:
    compiled, ``floor`` is one instruction where ``np.mod`` calls ``fmod`` (a third of the
    compiled loop's time).  Equal to ``np.mod``'s result wherever ``y`` is in
    ``[0, 2 pi)`` (then ``floor`` is 0), and within rounding elsewhere.

    Examples
    --------
    >>> round(math.degrees(heading_error(math.radians(350.0), 0.0)), 6)
    -10.0
    >>> bool(heading_error(-math.pi, 0.0) == math.pi)
    True
    """
    y = math.pi - (psi - psi_d)
    return math.pi - (y - 2.0 * math.pi * np.floor(y * (0.5 / math.pi)))
