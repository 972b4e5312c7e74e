"""Allowed ranges of component parameters, checked where the parameter lives.

A :class:`Range` states the bounds and unit of one parameter; :func:`check_ranges` checks
a component's parameters against its table of ranges and raises
:class:`~seapilot.errors.ParameterError` naming the component's own parameter in its own
unit.  The same tables feed the scenario reference (``docs/scenarios.md``), so the
documented bounds are the enforced ones.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from .errors import ParameterError

__all__ = ["Range", "check_ranges", "RK4_REAL_STABILITY"]

RK4_REAL_STABILITY = 2.785293563405282
"""RK4 is stable for ``x_dot = -a x`` while ``a dt`` stays below this value (the real
stability limit): it bounds the NDO gain and the servo time constant at a step."""


@dataclass(frozen=True)
class Range:
    """Bounds of a parameter: ``low < x`` (or ``<=``) and ``x < high`` (or ``<=``).

    Parameters
    ----------
    low, high : float
        Bounds (``-inf``/``inf``: none); both are always checked, and the value must be
        finite.
    low_open, high_open : bool
        True for a strict bound (``>``, ``<``).
    unit : str
        Unit of the parameter (``"rad/s^2"``; empty when dimensionless).
    doc : str
        One line saying what the parameter does (for the scenario reference).

    Examples
    --------
    >>> Range(0.0, 1e6, low_open=True, unit="rad/s^2").text()
    '> 0 and <= 1e+06 rad/s^2'
    >>> Range(0.0, 1e6, low_open=True).contains(-1.0)
    False
    """

    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    unit: str = ""
    doc: str = ""

    def contains(self, value: float) -> bool:
        """True when ``value`` is a finite number inside the range."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        if not math.isfinite(value):
            return False
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def bounds(self) -> list[str]:
        """Each finite bound as text, without the unit: ``["> 0", "<= 1e+06"]``."""
        parts = []
        if math.isfinite(self.low):
            parts.append(f"{'>' if self.low_open else '>='} {self.low:g}")
        if math.isfinite(self.high):
            parts.append(f"{'<' if self.high_open else '<='} {self.high:g}")
        return parts

    def text(self) -> str:
        """The range as text, ``"> 0 and <= 1e+06 rad/s^2"``."""
        text = " and ".join(self.bounds()) or "finite"
        return f"{text} {self.unit}".rstrip()

    def check(self, owner: str, name: str, value: float) -> None:
        """Raise :class:`~seapilot.errors.ParameterError` unless ``value`` is in the range."""
        if not self.contains(value):
            raise ParameterError(owner, name, f"must be {self.text()}, got {value!r}",
                                 self.text())


def check_ranges(component: object, ranges: Mapping[str, Range]) -> None:
    """Check each parameter of ``component`` named in ``ranges``.

    Parameters
    ----------
    component : object
        The component (its class name names it in the error).
    ranges : mapping of str to Range
        Parameter name to its range.

    Raises
    ------
    ParameterError
        For the first parameter outside its range.
    """
    owner = type(component).__name__
    for name, allowed in ranges.items():
        allowed.check(owner, name, getattr(component, name))
