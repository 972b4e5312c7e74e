"""Angle arithmetic shared by controllers, observers and metrics."""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

__all__ = ["heading_error"]


@register_jitable
def heading_error(psi, psi_d):
    """Heading error ``psi - psi_d`` wrapped to (-pi, pi] (floats or arrays; compiles)."""
    return math.pi - np.mod(math.pi - (psi - psi_d), 2.0 * math.pi)
