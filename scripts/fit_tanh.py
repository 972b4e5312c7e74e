"""Fit the two polynomials of :func:`seapilot.fastmath.tanh` (needs mpmath)::

    python scripts/fit_tanh.py

prints the coefficients (highest degree first, as ``fastmath`` evaluates them) and the
fit errors.  Chebyshev fits (``mpmath.chebyfit``) at 50 digits:

* ``P(z) = (tanh(x) - x) / x^3`` with ``z = x^2`` on ``0 <= x <= SMALL`` (11 terms);
* ``Q(r) = (e^r - 1 - r) / r^2`` on ``|r| <= ln(2) / 2`` (11 terms), the reduced
  exponential of the large-argument branch.

``fastmath`` holds the printed values; ``tests/test_fastmath.py`` checks it against this
script when mpmath is installed, and its accuracy against ``mpmath.tanh``.
"""

from __future__ import annotations

import mpmath as mp

SMALL = 0.55
TERMS = 11


def tanh_series(z):
    """``(tanh(x) - x) / x^3`` at ``z = x^2`` (its limit -1/3 at 0)."""
    if z == 0:
        return -mp.mpf(1) / 3
    x = mp.sqrt(z)
    return (mp.tanh(x) - x) / x**3


def exp_series(r):
    """``(e^r - 1 - r) / r^2`` (its limit 1/2 at 0)."""
    if r == 0:
        return mp.mpf(1) / 2
    return (mp.expm1(r) - r) / r**2


def fits() -> dict[str, tuple[list[float], float]]:
    """Coefficients rounded to float (highest degree first) and the fit's max error."""
    mp.mp.dps = 50
    half_ln2 = mp.log(2) / 2
    out = {}
    for name, f, interval in (("P", tanh_series, [0, mp.mpf(SMALL) ** 2]),
                              ("Q", exp_series, [-half_ln2, half_ln2])):
        try:  # mpmath >= 1.4 deprecates the descending order that 1.3 only has
            coefficients, error = mp.chebyfit(f, interval, TERMS, error=True, asc=True)
            coefficients = coefficients[::-1]
        except TypeError:
            coefficients, error = mp.chebyfit(f, interval, TERMS, error=True)
        out[name] = ([float(c) for c in coefficients], float(error))
    return out


def main() -> None:
    names = {"P": "TANH_POLY", "Q": "EXPM1_POLY"}
    for name, (coefficients, error) in fits().items():
        values = ", ".join(repr(c) for c in coefficients)
        print(f"{names[name]} = ({values})  # max error {error:.2g}")


if __name__ == "__main__":
    main()
