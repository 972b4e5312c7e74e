"""Elementary functions in plain arithmetic, so that compiled loops around them vectorise.

A call to libm's ``tanh`` inside a numba loop is an opaque scalar call: the loop over the
lanes of :mod:`seapilot.sim.fastengine` cannot be turned into SIMD code around it, and the
sliding-mode law (:func:`seapilot.control.controllers.sliding_mode_command`) calls it
once per run and step.  :func:`tanh_arithmetic` is additions, multiplications, one
division, ``abs``, ``min``, ``copysign`` and an integer shift only, which LLVM vectorises.
:func:`tanh` is the function to call: compiled code inlines that arithmetic, and on floats
and arrays (the numpy path of the engine) it runs the same arithmetic compiled over the
elements, so both paths get the same bits.

:func:`sin`, :func:`cos` and :func:`atan` are for the library ships'
kernels (:mod:`seapilot.ships`), scalar code that runs compiled and as plain Python: the
rudder's, roll's and drift's angles at every Runge-Kutta stage, on the stages' dependent
chain, where libm's are calls (which also make the compiler save and restore registers
around them).  Each is fdlibm's polynomial on the range a ship's angles
stay in, and libm itself beyond it (a branch never taken there), within 1 ulp.
"""

from __future__ import annotations

import math

import numpy as np
from numba.core import types
from numba.extending import overload, register_jitable

from .jitcache import kernel_jit

__all__ = ["tanh", "tanh_arithmetic", "TANH_MAX_ULP", "TANH_SMALL", "TANH_SATURATED",
           "TANH_POLY", "EXPM1_POLY", "sin", "cos", "atan", "SINCOS_POLY_MAX",
           "SIN_POLY", "COS_POLY", "SINCOS_SMALL", "SIN_SMALL_POLY", "COS_SMALL_POLY",
           "ATAN_POLY_MAX", "ATAN_POLY", "ATAN_SMALL", "ATAN_SMALL_POLY", "atan2", "ATAN2_MAX_ULP",
           "exp", "EXP_POLY_MAX", "clip"]

TANH_MAX_ULP = 1.0
"""Largest error of :func:`tanh` against the exact ``tanh``, in units in the last place,
that ``tests/test_fastmath.py`` asserts (``scripts/tanh_accuracy.py`` measures 0.88)."""

TANH_SMALL = 0.55
"""Below this ``|x|`` the polynomial branch; at and above it ``1 - 2 / (e^{2|x|} + 1)``.
Just above ``atanh(1/2) = 0.5493``, so that the subtracted ``2 / (e^{2|x|} + 1)`` is
below 1/2 and its rounding costs at most half an ulp of the result."""

TANH_SATURATED = 20.0
"""Arguments clamped to this: beyond ``|x| = 55 ln(2) / 2 = 19.06`` ``tanh`` rounds to 1."""

TANH_POLY = (-2.060276537636634e-05, 8.511313685577671e-05, -0.0002346347410887237,
              0.0005889360520074057, -0.001455661830100716, 0.003592110378689024,
              -0.008863234397814355, 0.021869488493666944, -0.053968253967434016,
              0.13333333333332714, -0.3333333333333333)
"""``(tanh(x) - x) / x^3`` in ``z = x^2`` on ``|x| <= TANH_SMALL``, highest degree first
(a Chebyshev fit, ``scripts/fit_tanh.py``)."""

EXPM1_POLY = (2.0914679376583935e-09, 2.510520637395701e-08, 2.7557273661348637e-07,
              2.7557255425746435e-06, 2.4801587325533363e-05, 0.00019841269874800493,
              0.0013888888888883752, 0.008333333333326141, 0.04166666666666667,
              0.1666666666666667, 0.5)
"""``(e^r - 1 - r) / r^2`` on ``|r| <= ln(2) / 2``, highest degree first (as
:data:`TANH_POLY`)."""

# The coefficients of SIN_POLY, COS_POLY and ATAN_POLY, and the evaluation of sin and cos,
# are fdlibm's, whose notice reads: "Copyright (C) 1993 by Sun Microsystems, Inc. All
# rights reserved.  Developed at SunPro, a Sun Microsystems, Inc. business.  Permission
# to use, copy, modify, and distribute this software is freely granted, provided that
# this notice is preserved."
SINCOS_POLY_MAX = 0.7853981633974483
"""Up to this ``|x|`` (pi/4, rounded down) :func:`sin` and :func:`cos` are polynomials;
beyond it they call libm (``math.sin``, ``math.cos``)."""

SIN_POLY = (-1.66666666666666324348e-01, 8.33333333332248946124e-03,
            -1.98412698298579493134e-04, 2.75573137070700676789e-06,
            -2.50507602534068634195e-08, 1.58969099521155010221e-10)
"""``sin(x) = x + x^3 (S1 + S2 z + ... + S6 z^5)``, ``z = x^2``, on ``|x| <= pi/4``: the
coefficients of fdlibm's ``__kernel_sin`` (Sun Microsystems 1993, as FreeBSD's msun and
musl keep them), lowest degree first."""

COS_POLY = (4.16666666666666019037e-02, -1.38888888888741095749e-03,
            2.48015872894767294178e-05, -2.75573143513906633035e-07,
            2.08757232129817482790e-09, -1.13596475577881948265e-11)
"""``cos(x) = 1 - z/2 + z^2 (C1 + C2 z + ... + C6 z^5)`` on ``|x| <= pi/4``: fdlibm's
``__kernel_cos``, lowest degree first."""

ATAN_POLY_MAX = 0.4375
"""Below this ``|x|`` :func:`atan` is a polynomial (fdlibm's range without reduction, a
drift angle up to 23.6 deg); at and beyond it ``math.atan``."""

ATAN_POLY = (3.33333333333329318027e-01, -1.99999999998764832476e-01,
             1.42857142725034663711e-01, -1.11111104054623557880e-01,
             9.09088713343650656196e-02, -7.69187620504482999495e-02,
             6.66107313738753120669e-02, -5.83357013379057348645e-02,
             4.97687799461593236017e-02, -3.65315727442169155270e-02,
             1.62858201153657823623e-02)
"""``atan(x) = x - x z (T0 + T1 z + ... + T10 z^10)``, ``z = x^2``, on ``|x| < 7/16``:
fdlibm's ``atan`` (its ``aT``), lowest degree first."""

ATAN2_MAX_ULP = 2.0
"""Largest error of :func:`atan2` against the exact value, in ulps, that
``tests/test_fastmath.py`` asserts: :func:`atan`'s and the quotient's roundings (the
quotient's half ulp can be nearly one of the result where ``|y / x|`` is just above a power
of two, as 1/4; ``scripts/ship_math_accuracy.py`` measures 1.46 there).  fdlibm's own ``atan2``
computes the same quotient."""

EXP_POLY_MAX = 708.0
"""Up to this ``|x|`` :func:`exp` is arithmetic (``e^-708`` is still a normal float);
beyond it ``math.exp``."""

SINCOS_SMALL = 0.125
"""Below this ``|x|`` :func:`sin` and :func:`cos` are shorter polynomials
(:data:`SIN_SMALL_POLY`, :data:`COS_SMALL_POLY`): a rudder angle up to 7.2 deg, a ship
keeping its course."""

SIN_SMALL_POLY = (-1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0)
"""``sin(x) = x + x z (B1 + B2 z + B3 z^2 + B4 z^3)``, ``z = x^2``, for ``|x| < 1/8``: the
Taylor series, whose first term left out is below ``2^-55`` of the result there
(``scripts/ship_math_accuracy.py`` measures 0.71 ulp, the rounding of the last sum just
below 1/8), lowest degree first."""

COS_SMALL_POLY = (1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0, -1.0 / 3628800.0)
"""``cos(x) = 1 - z/2 + z^2 (D1 + D2 z + D3 z^2 + D4 z^3)`` for ``|x| < 1/8``: the Taylor
series, whose first term left out is below ``2^-61`` there (0.50 ulp measured), lowest
degree first."""

ATAN_SMALL = 0.0625
"""Below this ``|x|`` :func:`atan` is a shorter polynomial (:data:`ATAN_SMALL_POLY`): a
drift angle up to 3.6 deg, a ship keeping its course."""

ATAN_SMALL_POLY = (1.0 / 3.0, -1.0 / 5.0, 1.0 / 7.0, -1.0 / 9.0, 1.0 / 11.0, -1.0 / 13.0)
"""``atan(x) = x - x z (A0 + A1 z + ... + A5 z^5)``, ``z = x^2``, for ``|x| < 1/16``: the
Taylor series, whose first term left out is ``x^15 / 15``, below ``2^-56`` of the result
there; ``scripts/ship_math_accuracy.py`` measures 0.51 ulp, lowest degree first."""

(_S1, _S2, _S3, _S4, _S5, _S6) = SIN_POLY
(_C1, _C2, _C3, _C4, _C5, _C6) = COS_POLY
(_T0, _T1, _T2, _T3, _T4, _T5, _T6, _T7, _T8, _T9, _T10) = ATAN_POLY
(_A0, _A1, _A2, _A3, _A4, _A5) = ATAN_SMALL_POLY
(_B1, _B2, _B3, _B4) = SIN_SMALL_POLY
(_D1, _D2, _D3, _D4) = COS_SMALL_POLY

# ln 2 split so that k * _LN2_HI is exact for the k here (its last 21 bits are zero).
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.4426950408889634
_SHIFT = 6755399441055744.0  # 1.5 * 2^52
_SHIFT_BITS = 0x4338000000000000  # its bits
# Below this |x| the reduction rounds x / ln 2 to k = 0 (|x / ln 2| < 0.4906) and gives r = x.
_EXP_UNREDUCED = 0.34
# Scalars for the compiled code (numba freezes module globals into it).
(_P0, _P1, _P2, _P3, _P4, _P5, _P6, _P7, _P8, _P9, _P10) = TANH_POLY
(_Q0, _Q1, _Q2, _Q3, _Q4, _Q5, _Q6, _Q7, _Q8, _Q9, _Q10) = EXPM1_POLY


def tanh(x):
    """Hyperbolic tangent, within 1 ulp on all of float64, in code that compiles to SIMD.

    Odd (``tanh(-0.0) = -0.0``), ``tanh(+-inf) = +-1``, NaN in NaN out, and within
    :data:`TANH_MAX_ULP` (1 ulp) of the exact value: ``scripts/tanh_accuracy.py``
    measures 0.88 ulp at most against ``mpmath`` and at most 2 ulp from ``math.tanh``
    (glibc's, itself up to 2.16 ulp off).  Inside compiled code (numba) this is
    :func:`tanh_arithmetic`, inlined; called from Python on a float or an array it runs
    that arithmetic compiled over the elements (the same bits; a few microseconds a call,
    against under one for ``np.tanh``).

    Why: the compiled lane loop of :mod:`seapilot.sim.fastengine` calls the sliding-mode
    law once per run and step; with libm's ``tanh`` that loop stayed scalar, with this one
    it vectorises (``docs/performance.md``: the 1-DOF SMC+NDO loop of
    ``benchmarks/bench_lane_loop.py`` went from 2.9e7 to 4.1e7 run-steps per second on
    one core).

    Parameters
    ----------
    x : float or array_like
        Argument.

    Returns
    -------
    float or ndarray
        ``tanh(x)``, a float for a scalar, else an array of the shape of ``x``.

    Examples
    --------
    >>> import math
    >>> abs(tanh(0.5) - math.tanh(0.5)) <= math.ulp(math.tanh(0.5))
    True
    >>> tanh(-0.0), tanh(math.inf), tanh(-30.0)
    (-0.0, 1.0, -1.0)
    >>> tanh(np.array([-1.0, 0.0, 1.0])).round(6).tolist()
    [-0.761594, 0.0, 0.761594]
    """
    values = np.asarray(x, dtype=float)
    flat = np.ascontiguousarray(values).reshape(-1)
    out = np.empty_like(flat)
    _tanh_loop(flat, out)
    if values.ndim == 0:
        return float(out[0])
    return out.reshape(values.shape)


@overload(tanh, inline="always")
def _tanh_compiled(x):
    """In compiled code :func:`tanh` is the arithmetic itself (inlined, vectorisable)."""
    return tanh_arithmetic


@register_jitable(inline="always")
def _exp_reduction(y):
    """``(2^k, r)`` with ``y = k ln 2 + r``, ``|r| <= ln(2)/2`` (float or array; ``|y| < 708``).

    Adding 1.5 2^52 rounds ``y / ln 2`` to the integer ``k`` in the low bits of the sum;
    ``2^k`` is then ``k + 1023`` written into the exponent bits, and ``r`` is ``y - k ln 2``
    with ``ln 2`` in two parts, the first exact times ``k``.  The reduction of
    :func:`tanh_arithmetic` and :func:`exp`.
    """
    shifted = y * _INV_LN2 + _SHIFT
    k = shifted - _SHIFT
    scale = np.int64((np.float64(shifted).view(np.int64) - _SHIFT_BITS + 1023) << 52).view(
        np.float64)
    return scale, (y - k * _LN2_HI) - k * _LN2_LO


@register_jitable(inline="always")
def _expm1_polynomial(r):
    """``e^r - 1 = r + r^2 Q(r)`` on ``|r| <= ln(2)/2`` (:data:`EXPM1_POLY`; float or array).

    Estrin's scheme: a dependency chain of 6 operations from ``r``, not Horner's 20.
    """
    r2 = r * r
    r4 = r2 * r2
    q = (((_Q10 + _Q9 * r) + (_Q8 + _Q7 * r) * r2)
         + ((_Q6 + _Q5 * r) + (_Q4 + _Q3 * r) * r2) * r4
         + ((_Q2 + _Q1 * r) + _Q0 * r2) * (r4 * r4))
    return r + r2 * q


@register_jitable(inline="always")
def tanh_arithmetic(x):
    """The arithmetic of :func:`tanh`, on a float or (with numpy's functions) an array.

    Both branches are evaluated and one is selected by arithmetic (a branch per element
    would stop the vectorisation):

    * ``|x| < 0.55`` (:data:`TANH_SMALL`): ``x + x^3 P(x^2)``, ``P`` a degree-10 fit of
      ``(tanh(x) - x) / x^3`` (:data:`TANH_POLY`);
    * otherwise ``1 - 2 / (e^{2|x|} + 1)``, ``e^y = 2^k e^r`` with ``y = k ln 2 + r``,
      ``|r| <= ln(2)/2``, ``e^r - 1 = r + r^2 Q(r)`` (:data:`EXPM1_POLY`, degree 10) and
      ``2^k`` written into the exponent bits (``|x|`` clamped at 20, where ``tanh`` is 1
      to double precision); the sum ``e^y + 1`` and the difference ``1 - 2/(...)`` carry
      their rounding errors (Fast2Sum), so that only the division's and the last rounding
      are left.

    Evaluated by numpy on an array it gives the bits of the compiled code (IEEE arithmetic,
    no fused multiply-adds), but takes about 30 array operations: :func:`tanh` runs it
    compiled instead.

    Examples
    --------
    >>> float(tanh_arithmetic(0.25)) == tanh(0.25)
    True
    """
    a = np.abs(x)
    # Small |x|: odd polynomial; its correction x^3 P is at most 10 % of the result.  Both
    # polynomials in Estrin's scheme: a dependency chain of 8 operations, not Horner's 20
    # (the loops around this are bound by the latency of one lane's chain).
    xs = np.minimum(a, TANH_SMALL)
    z = xs * xs
    z2 = z * z
    z4 = z2 * z2
    p = (((_P10 + _P9 * z) + (_P8 + _P7 * z) * z2)
         + ((_P6 + _P5 * z) + (_P4 + _P3 * z) * z2) * z4
         + ((_P2 + _P1 * z) + _P0 * z2) * (z4 * z4))
    small = xs + xs * (z * p)
    # Large |x|: e^y = 2^k e^r, y = 2 |x| = k ln 2 + r (_exp_reduction, as exp's).  Not
    # clamped below: for |x| < 0.55 (not selected) the values stay finite.
    y = 2.0 * np.minimum(a, TANH_SATURATED)
    scale, r = _exp_reduction(y)
    em1 = _expm1_polynomial(r)
    # e^y + 1 = (2^k + 1) + 2^k (e^r - 1) = s + s_lo exactly (2^k + 1 exact, k <= 58 and
    # the product a power-of-two scaling; |2^k (e^r - 1)| < 2^k + 1, so Fast2Sum applies).
    head = scale + 1.0
    tail = scale * em1
    s = head + tail
    s_lo = tail - (s - head)
    # 1 - 2 / (s + s_lo) = (d + d_lo) + w^2 s_lo / 2 with w = 2 / s, d + d_lo = 1 - w
    # exactly: the roundings of s and of 1 - w (a quarter and half an ulp of the result
    # near |x| = 0.55, where w is 1/2) are taken back; the division's stays.
    w = 2.0 / s
    d = 1.0 - w
    d_lo = (1.0 - d) - w
    large = d + (d_lo + w * (0.5 * w) * s_lo)
    # Select by arithmetic (both values finite, or both NaN when x is): exact, since one
    # product is the value times 1 and the other +0.
    is_small = a < TANH_SMALL
    return np.copysign(small * is_small + large * (1.0 - is_small), x)


@kernel_jit(nogil=True, error_model="numpy")
def _tanh_loop(x, out):
    """``out[i] = tanh(x[i])`` (1-D contiguous arrays), the loop vectorised."""
    for i in range(x.size):
        out[i] = tanh_arithmetic(x[i])


@register_jitable
def sin(x):
    """``sin(x)`` of a float, without libm for ``|x| <= pi/4`` (a rudder or a roll angle).

    fdlibm's kernel (:data:`SIN_POLY`: its error before the last rounding is below
    2^-58 relative), evaluated as fdlibm does; beyond :data:`SINCOS_POLY_MAX`, and for
    NaN and infinities, ``math.sin`` itself (a branch that a ship's angles never take, so
    the call is never made).  ``tests/test_fastmath.py`` checks it within 1 ulp of
    ``mpmath`` and of ``math.sin`` (hypothesis, over the whole polynomial range).

    Below :data:`SINCOS_SMALL` (1/8) a Taylor polynomial of 4 terms
    (:data:`SIN_SMALL_POLY`) takes the place of fdlibm's 6 (within 0.71 ulp): KVLCC2's
    loop runs 3 % faster with it, the container ship's 2 % (``benchmarks/ab_kernel.py``).

    Why: a library ship's kernel takes the sine and cosine of the rudder angle at every
    Runge-Kutta stage, on the stages' dependent chain; libm's are calls (``sincos``) that
    also make the compiler save and restore registers around them.

    Examples
    --------
    >>> import math
    >>> abs(sin(0.5) - math.sin(0.5)) <= math.ulp(math.sin(0.5))
    True
    >>> sin(-0.0), sin(2.0) == math.sin(2.0)
    (-0.0, True)
    """
    if abs(x) < SINCOS_SMALL:
        z = x * x
        r = (_B1 + _B2 * z) + (_B3 + _B4 * z) * (z * z)
        y = x + (x * z) * r
        return y if y != 0.0 else x
    if abs(x) <= SINCOS_POLY_MAX:
        z = x * x
        w = z * z
        r = _S2 + z * (_S3 + z * _S4) + z * w * (_S5 + z * _S6)
        y = x + (z * x) * (_S1 + z * r)
        return y if y != 0.0 else x  # sin(-0.0) is -0.0 (the sum gives +0.0)
    return math.sin(x)


@register_jitable
def cos(x):
    """``cos(x)`` of a float, without libm for ``|x| <= pi/4``: as :func:`sin`.

    fdlibm's ``__kernel_cos`` (:data:`COS_POLY`), ``1 - z/2`` and its rounding error
    carried as fdlibm does; below :data:`SINCOS_SMALL` the Taylor polynomial
    :data:`COS_SMALL_POLY` in its place; ``math.cos`` beyond :data:`SINCOS_POLY_MAX`.

    Examples
    --------
    >>> import math
    >>> abs(cos(0.5) - math.cos(0.5)) <= math.ulp(math.cos(0.5))
    True
    >>> cos(0.0), cos(2.0) == math.cos(2.0)
    (1.0, True)
    """
    if abs(x) < SINCOS_SMALL:
        z = x * x
        w = z * z
        r = (_D1 + _D2 * z) + (_D3 + _D4 * z) * w
        hz = 0.5 * z
        v = 1.0 - hz
        return v + (((1.0 - v) - hz) + w * r)
    if abs(x) <= SINCOS_POLY_MAX:
        z = x * x
        w = z * z
        r = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
        hz = 0.5 * z
        w = 1.0 - hz
        return w + (((1.0 - w) - hz) + z * r)
    return math.cos(x)


@register_jitable
def atan(x):
    """``atan(x)`` of a float, without libm for ``|x| < 7/16`` (a ship's drift angle).

    fdlibm's polynomial (:data:`ATAN_POLY`) in Estrin's scheme (a chain of 7 operations from
    ``z`` where Horner's has 20; the polynomial's part is at most 6.4 % of the result, so the
    order of its roundings does not show); ``math.atan`` at and beyond
    :data:`ATAN_POLY_MAX` and for NaN.  ``tests/test_fastmath.py`` checks it within 1 ulp
    of ``mpmath`` and of ``math.atan``.

    Below :data:`ATAN_SMALL` (1/16) a Taylor polynomial of 6 terms (:data:`ATAN_SMALL_POLY`)
    takes its place: 8 operations from ``x`` where fdlibm's takes 11, within 0.51 ulp.

    Why: the tanker's drift angle ``atan(v / u)`` is the longest chain of its kernel, at
    every Runge-Kutta stage (libm's ``atan`` is a call; this is a chain of 11 multiplications
    and additions after the comparison), and KVLCC2's heads its own (:func:`atan2`); a ship
    keeping its course drifts by less than 3.6 deg.

    Examples
    --------
    >>> import math
    >>> abs(atan(0.3) - math.atan(0.3)) <= math.ulp(math.atan(0.3))
    True
    >>> atan(-0.0), atan(2.0) == math.atan(2.0)
    (-0.0, True)
    """
    if abs(x) < ATAN_SMALL:
        z = x * x
        w = z * z
        q = ((_A0 + _A1 * z) + (_A2 + _A3 * z) * w) + (_A4 + _A5 * z) * (w * w)
        # x z beside q, not z q after it: one multiplication off the chain.
        y = x - (x * z) * q
        return y if y != 0.0 else x
    if abs(x) < ATAN_POLY_MAX:
        z = x * x
        w = z * z
        w2 = w * w
        q = (((_T0 + _T1 * z) + (_T2 + _T3 * z) * w)
             + ((_T4 + _T5 * z) + (_T6 + _T7 * z) * w) * w2
             + ((_T8 + _T9 * z) + _T10 * w) * (w2 * w2))
        y = x - x * (z * q)
        return y if y != 0.0 else x  # atan(-0.0) is -0.0 (the difference gives +0.0)
    return math.atan(x)


@register_jitable
def atan2(y, x):
    """``atan2(y, x)`` of floats, without libm for ``x > 0`` and ``|y / x| < 7/16``.

    There it is :func:`atan` of the quotient, as fdlibm's ``atan2`` computes it (its
    ordinary case); elsewhere (``x <= 0``, a wider angle, NaN, infinite quotients)
    ``math.atan2`` itself.  ``tests/test_fastmath.py`` checks it within
    :data:`ATAN2_MAX_ULP` of ``mpmath`` and of ``math.atan2``.

    Why: KVLCC2's drift angle ``beta = atan2(-v, u)`` heads the longest chain of its kernel
    at every Runge-Kutta stage; the division starts from the state, beside ``U``'s square
    root, and the polynomial is a short chain where libm's is a call.

    Examples
    --------
    >>> import math
    >>> abs(atan2(-0.3, 2.0) - math.atan2(-0.3, 2.0)) <= math.ulp(math.atan2(-0.3, 2.0))
    True
    >>> atan2(-0.0, 1.0), atan2(1.0, -1.0) == math.atan2(1.0, -1.0)
    (-0.0, True)
    """
    if x > 0.0:
        t = y / x
        if abs(t) < ATAN_POLY_MAX:
            return atan(t)
    return math.atan2(y, x)


@register_jitable
def exp(x):
    """``e^x`` of a float, without libm for ``|x| <= 708`` (:data:`EXP_POLY_MAX`).

    ``e^x = 2^k (1 + (e^r - 1))``, ``x = k ln 2 + r``: the range reduction and the
    polynomial of :func:`tanh_arithmetic` (:data:`EXPM1_POLY`), then one rounding of
    ``1 + (e^r - 1)`` and an exact scaling by ``2^k``; ``math.exp`` beyond (underflow to
    subnormals, overflow), and for NaN and infinities.  ``tests/test_fastmath.py`` checks
    it within 1 ulp of ``mpmath`` and of ``math.exp``.

    Why: KVLCC2's wake ``w_P`` falls off with the exponential of the propeller's drift
    angle (:func:`seapilot.ships.kvlcc2.mmg_wake_factor`), on its kernel's longest chain.

    Examples
    --------
    >>> import math
    >>> abs(exp(-0.4) - math.exp(-0.4)) <= math.ulp(math.exp(-0.4))
    True
    >>> exp(0.0), exp(-math.inf), exp(-745.0) == math.exp(-745.0)
    (1.0, 0.0, True)
    """
    if abs(x) < _EXP_UNREDUCED:
        # k = 0 and r = x here: the reduction's result, without its chain of six operations
        # (a ship's wake argument is small in course keeping).
        return 1.0 + _expm1_polynomial(x)
    if abs(x) <= EXP_POLY_MAX:
        scale, r = _exp_reduction(x)
        return float(scale) * (1.0 + _expm1_polynomial(r))
    return math.exp(x)


def clip(x, low, high):
    """``x`` clipped to ``[low, high]``, on floats and arrays; NaN in NaN out.

    ``np.minimum(np.maximum(x, low), high)`` for bounds that are not NaN, ``low <= high``.
    Compiled on a float it is two comparisons, ``m = low if x <= low else x`` and
    ``high if m >= high else m``: numpy's NaN-propagating ``maximum`` and ``minimum``
    compile to a comparison, two NaN tests and three selects each, and the steering
    machine's clips were about a sixth of the general loop's instructions (``callgrind``,
    docs/performance.md).  The value is numpy's, bit for bit, for every ``x`` and bounds
    that are not NaN: a NaN fails both comparisons and comes out, and an ``x`` equal to a
    bound gives the bound, as numpy gives its second argument (``-0.0`` against a bound
    of ``0.0`` gives ``0.0``).

    Examples
    --------
    >>> [float(clip(x, -0.5, 0.5)) for x in (0.7, -0.7, -0.0)]
    [0.5, -0.5, -0.0]
    >>> clip(np.array([-1.0, 0.2, 3.0]), -0.5, 0.5).tolist()
    [-0.5, 0.2, 0.5]
    >>> import math; math.isnan(clip(math.nan, -0.5, 0.5))
    True
    """
    return np.minimum(np.maximum(x, low), high)


def _clip_float(x, low, high):
    # numpy's maximum and minimum with a NaN test taken out: a NaN fails both comparisons
    # and comes out, and an x equal to a bound gives the bound (numpy's second argument:
    # its sign of zero).
    at_least_low = low if x <= low else x
    return high if at_least_low >= high else at_least_low


@overload(clip)
def _clip_compiled(x, low, high):
    """In compiled code on a float, :func:`clip` is two comparisons (the same value)."""
    return _clip_float if isinstance(x, types.Float) else clip
