"""Accuracy of ``seapilot.fastmath``'s ship functions: the largest error on their ranges.

Against ``mpmath`` at 120 bits (in ulps of the exact value's float) and against ``math``
(the platform's libm; distance in ulps), ``N`` random arguments per range: for ``atan2``,
``x`` log-uniform in [e^-5, e^5] with ``y / x`` uniform in (-7/16, 7/16) and, apart, just
above 1/4, 1/8 and 1/16 (where the quotient's rounding costs most); for ``sin``, ``cos``
and ``atan``, uniform over their Taylor branches (``|x| < 1/8, 1/8, 1/16``); for ``exp``,
uniform in [-708, 708] and in [-0.34, 0.34] (the branch without range reduction)::

    PYTHONPATH=src python scripts/ship_math_accuracy.py [N]

The figures of ``fastmath.ATAN2_MAX_ULP``'s docstring and of the small branches'
(N = 100000, about ten seconds).
"""

from __future__ import annotations

import math
import sys

import mpmath as mp
import numpy as np

from seapilot import fastmath


def ulp_error(y: float, exact) -> float:
    """``|y - exact|`` in ulps of the float nearest ``exact``."""
    return float(abs(mp.mpf(y) - exact) / math.ulp(float(exact)))


def main(n: int) -> None:
    mp.mp.prec = 120
    rng = np.random.default_rng(20261225)
    x = np.exp(rng.uniform(-5.0, 5.0, n))
    ranges = {"atan2 |y/x| < 7/16": rng.uniform(-1.0, 1.0, n) * fastmath.ATAN_POLY_MAX,
              "atan2 y/x just above 2^-2, 2^-3, 2^-4": rng.choice([0.25, 0.125, 0.0625], n)
              * (1.0 + rng.uniform(0.0, 0.02, n)) * rng.choice([-1.0, 1.0], n)}
    for name, t in ranges.items():
        worst = libm = 0.0
        for xi, yi in zip(x, t * x, strict=True):
            got = fastmath.atan2(float(yi), float(xi))
            worst = max(worst, ulp_error(got, mp.atan2(mp.mpf(float(yi)), mp.mpf(float(xi)))))
            ref = math.atan2(yi, xi)
            libm = max(libm, abs(got - ref) / math.ulp(ref))
        print(f"{name:40s} mpmath {worst:.2f} ulp   libm {libm:.0f} ulp")
    for name, fast, exact, edge in (("sin |x| < 1/8", fastmath.sin, mp.sin, fastmath.SINCOS_SMALL),
                                    ("cos |x| < 1/8", fastmath.cos, mp.cos, fastmath.SINCOS_SMALL),
                                    ("atan |x| < 1/16", fastmath.atan, mp.atan,
                                     fastmath.ATAN_SMALL)):
        worst = 0.0
        for v in rng.uniform(-1.0, 1.0, n) * edge:
            worst = max(worst, ulp_error(fast(float(v)), exact(mp.mpf(float(v)))))
        print(f"{name:40s} mpmath {worst:.2f} ulp")
    for name, lo in (("exp [-708, 708]", -708.0), ("exp [-0.34, 0.34]", -0.34)):
        worst = libm = 0.0
        for v in rng.uniform(lo, -lo, n):
            got = fastmath.exp(float(v))
            worst = max(worst, ulp_error(got, mp.exp(mp.mpf(float(v)))))
            ref = math.exp(v)
            libm = max(libm, abs(got - ref) / math.ulp(ref))
        print(f"{name:40s} mpmath {worst:.2f} ulp   libm {libm:.0f} ulp")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
