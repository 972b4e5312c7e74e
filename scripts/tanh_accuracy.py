"""Accuracy of ``seapilot.fastmath.tanh``: the largest error by range of the argument.

Against ``mpmath.tanh`` at 40 digits (in ulps of the exact value) and against
``math.tanh`` (the platform's libm; distance in ulps), ``N`` random arguments of random
sign in each of seven ranges from 1e-320 to 1e300 (needs mpmath)::

    PYTHONPATH=src python scripts/tanh_accuracy.py [N]

The figures of ``docs/performance.md`` (N = 200000, about 70 s).
"""

from __future__ import annotations

import math
import sys

import mpmath as mp
import numpy as np

from seapilot.fastmath import tanh


def ulp_error(y: float, x: float) -> float:
    """``|y - tanh(x)|`` in ulps of the exact value (the ulp of its binade)."""
    exact = mp.tanh(mp.mpf(x))
    nearest = float(exact)
    if nearest == 0.0:
        return 0.0 if y == 0.0 else math.inf
    ulp = math.ulp(nearest)
    if abs(mp.mpf(nearest)) > abs(exact) and math.frexp(nearest)[0] in (0.5, -0.5):
        ulp /= 2.0  # rounded up to a power of two: the exact value is in the binade below
    return float(abs(mp.mpf(y) - exact) / ulp)


def ordered(values) -> np.ndarray:
    """float64 -> int64, monotone, adjacent floats 1 apart (so differences count ulps)."""
    bits = np.asarray(values, dtype=float).view(np.int64)
    return np.where(bits < 0, -(bits & 0x7FFFFFFFFFFFFFFF), bits)


def main() -> None:
    mp.mp.dps = 40
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 40000
    rng = np.random.default_rng(7)
    log = math.log
    ranges = [("|x| < 1e-8", lambda: np.exp(rng.uniform(-744.0, log(1e-8), n))),
              ("[1e-8, 0.1)", lambda: np.exp(rng.uniform(log(1e-8), log(0.1), n))),
              ("[0.1, 0.55)", lambda: rng.uniform(0.1, 0.55, n)),
              ("[0.55, 1)", lambda: rng.uniform(0.55, 1.0, n)),
              ("[1, 3)", lambda: rng.uniform(1.0, 3.0, n)),
              ("[3, 19.1)", lambda: rng.uniform(3.0, 19.1, n)),
              ("[19.1, 1e300)", lambda: np.exp(rng.uniform(log(19.1), 690.0, n)))]
    worst = worst_libm = widest = 0.0
    for name, draw in ranges:
        x = draw() * rng.choice([-1.0, 1.0], n)
        mine = tanh(x)
        libm = np.array([math.tanh(v) for v in x])
        err = np.array([ulp_error(a, b) for a, b in zip(mine, x, strict=True)])
        err_libm = np.array([ulp_error(a, b) for a, b in zip(libm, x, strict=True)])
        apart = np.abs(ordered(mine) - ordered(libm)).max()
        print(f"{name:14s} fastmath.tanh max {err.max():.3f} ulp (mean {err.mean():.3f}), "
              f"math.tanh max {err_libm.max():.3f} ulp, apart at most {apart} ulp")
        worst, worst_libm = max(worst, err.max()), max(worst_libm, err_libm.max())
        widest = max(widest, apart)
    print(f"all {7 * n} arguments: fastmath.tanh within {worst:.3f} ulp of mpmath, math.tanh "
          f"within {worst_libm:.3f} ulp, the two at most {widest:.0f} ulp apart")


if __name__ == "__main__":
    main()
