"""Angle arithmetic shared by controllers, observers and metrics."""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

__all__ = ["heading_error", "NEAR_MAX", "cos_sin_near", "atan2", "atan2_near", "ATAN_STEPS",
           "ATAN_OF_STEPS"]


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


NEAR_MAX = 0.02
"""Largest angle (rad) between an angle and its reference for which :func:`cos_sin_near`
and :func:`atan2_near` use their series (beyond, libm's ``cos`` and ``sin``, and
:func:`atan2`).  At 0.02 the first neglected term is below 1e-18 of the result, under a
hundredth of an ulp."""


@register_jitable
def cos_sin_near(psi, psi0, cos0, sin0):
    """``(cos psi, sin psi)`` from ``cos0 = cos psi0`` and ``sin0 = sin psi0`` of a nearby
    angle (floats; compiles): the sum formulas with the cosine and sine of ``d = psi -
    psi0`` as their Taylor series, within 2 ulp of libm's; libm's when ``|d| >``
    :data:`NEAR_MAX`.

    Why: a Runge-Kutta stage's heading is within ``dt r`` of the step's, and the series is
    a few multiplications where libm's ``sincos`` is a call (which also spills every
    live register) at every stage.

    Examples
    --------
    >>> c, s = cos_sin_near(0.71, 0.7, math.cos(0.7), math.sin(0.7))
    >>> abs(c - math.cos(0.71)) < 1e-15, abs(s - math.sin(0.71)) < 1e-15
    (True, True)
    """
    d = psi - psi0
    if not abs(d) <= NEAR_MAX:
        return math.cos(psi), math.sin(psi)
    d2 = d * d
    d4 = d2 * d2
    # Estrin's scheme: the heading is on the stage's chain (to the wind and the track).
    cos_d = (1.0 - 0.5 * d2) + d4 * ((1.0 / 24.0) - d2 * (1.0 / 720.0))
    sin_d = d - (d * d2) * (((1.0 / 6.0) - d2 * (1.0 / 120.0)) + d4 * (1.0 / 5040.0))
    return cos0 * cos_d - sin0 * sin_d, sin0 * cos_d + cos0 * sin_d


ATAN_STEPS = 8
""":func:`atan2` reduces the tangent ``t`` in [0, 1] to that of the angle from the nearest
``k / ATAN_STEPS``: at most ``1 / (2 ATAN_STEPS)``, where :func:`_atan_tail` is exact to
below a hundredth of an ulp."""

ATAN_OF_STEPS = tuple(math.atan(k / ATAN_STEPS) for k in range(ATAN_STEPS + 1))
"""``atan(k / ATAN_STEPS)``, ``k = 0 .. ATAN_STEPS`` (libm's ``atan``, within an ulp)."""

_ATAN_OF_STEPS = np.array(ATAN_OF_STEPS)
# An array, which numba freezes into the compiled code: a tuple indexed at run time is a
# switch, whose blocks keep numba from pruning reference counts in a compiled loop's stage.


@register_jitable
def _atan_tail(t):
    """``t - atan(t)`` for ``|t| <= 1/16`` (floats; compiles): its Taylor series to
    ``t^13``, whose first neglected term ``t^15 / 15`` is below ``2^-56 t / 15``.

    In Estrin's scheme (powers of ``z = t^2``, the pairs in parallel): in a compiled
    Runge-Kutta stage the angle is on the chain from the state to the wind's yaw moment,
    and Horner's six steps of a multiplication and an addition are twice as long."""
    z = t * t
    z2 = z * z
    z4 = z2 * z2
    return (t * z) * (((1.0 / 3.0) - z * (1.0 / 5.0)) + z2 * ((1.0 / 7.0) - z * (1.0 / 9.0))
                      + z4 * ((1.0 / 11.0) - z * (1.0 / 13.0)))


@register_jitable
def atan2(y, x):
    """``atan2(y, x)`` without libm (floats; compiles; the same bits as plain Python),
    within 2 ulp of libm's, with its signs of zero; libm's for a zero, infinite or NaN
    vector (or one whose ``|x| + |y|`` overflows).

    The octant folds the tangent into ``t = min(|x|, |y|) / max(|x|, |y|)`` in [0, 1], and
    ``atan(t) = atan(c) + atan((t - c) / (1 + t c))`` with ``c = k / ATAN_STEPS`` the
    nearest step (:data:`ATAN_OF_STEPS`) leaves the series (:func:`_atan_tail`) of at
    most 1/16.

    Why: the wind loads take the relative wind's angle at every Runge-Kutta stage, and
    libm's ``atan2`` (that of the step's first stage, :func:`atan2_near` for the others)
    was an eighth of the compiled loop's time in wind and current (``perf record``); this
    is two divisions and a polynomial, inlined, with no call (which also makes the compiler
    save and restore registers around it).  Its few branches are selects once compiled:
    more blocks in a stage (a tuple indexed at run time is a switch) kept numba from
    pruning the stage's reference counts (``benchmarks/bench_general_loop.py``).

    Examples
    --------
    >>> abs(atan2(1.0, -3.0) - math.atan2(1.0, -3.0)) <= 2 * math.ulp(math.atan2(1.0, -3.0))
    True
    >>> atan2(-0.0, 2.0), atan2(0.0, -2.0) == math.pi, atan2(0.0, 0.0)
    (-0.0, True, 0.0)
    """
    ax = abs(x)
    ay = abs(y)
    steep = ay > ax
    low = min(ax, ay)
    high = max(ax, ay)
    if not ((high > 0.0) & (ax + ay < math.inf)):  # a zero, an infinity or a NaN
        return math.atan2(y, x)
    k = int(low / high * ATAN_STEPS + 0.5)
    c = k * (1.0 / ATAN_STEPS)
    t = (low - c * high) / (high + c * low)
    a = _ATAN_OF_STEPS[k] + (t - _atan_tail(t))
    a = 0.5 * math.pi - a if steep else a
    a = math.pi - a if x < 0.0 else a
    return math.copysign(a, y)


@register_jitable
def atan2_near(y, x, y0, x0, theta0):
    """``atan2(y, x)`` from ``theta0 = atan2(y0, x0)`` of a nearby direction (floats;
    compiles): ``theta0 + atan(t)`` with ``t`` the tangent of the angle between the two
    vectors (their cross over their dot product) and ``atan`` its Taylor series, wrapped
    to (-pi, pi]; :func:`atan2` when that angle is above :data:`NEAR_MAX` (or the
    reference is the zero vector).  Within a few ulp of libm's, except across the branch
    cut at ``+-pi``, where the two may differ by ``2 pi`` (give it to functions continuous
    there, as the wind loads are).

    Examples
    --------
    >>> t0 = math.atan2(1.0, -3.0)
    >>> abs(atan2_near(1.01, -3.0, 1.0, -3.0, t0) - math.atan2(1.01, -3.0)) < 1e-15
    True
    >>> atan2_near(-1e-9, -1.0, 1e-9, -1.0, math.atan2(1e-9, -1.0)) == math.atan2(-1e-9, -1.0)
    True
    """
    cross = x0 * y - y0 * x
    dot = x0 * x + y0 * y
    if not (dot > 0.0 and abs(cross) <= NEAR_MAX * dot):
        return atan2(y, x)
    t = cross / dot
    theta = (theta0 + t) - _atan_tail(t)  # the sum in parallel with the tail
    if theta > math.pi:
        theta -= 2.0 * math.pi
    elif theta <= -math.pi:
        theta += 2.0 * math.pi
    return theta
