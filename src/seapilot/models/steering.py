"""Steering machine: command saturation, dead band, rate limit and servo time constant.

Structure (Perez; van Amerongen; paper Fig. 2): the commanded angle is saturated to
``+-max_angle``, the error ``e = sat(delta_c) - delta`` passes a dead band (no motion while
``|e| < dead_band``), is divided by the servo time constant and rate-limited, and is
integrated to give the rudder angle::

    delta_dot = sat_rate( db(sat(delta_c) - delta) / t_c )

``time_constant_s = 0`` selects the ideal servo: the rate that closes the error within the
step (``e / dt``, rate-limited) is held over the step, the fastest servo possible.

A mechanical stop keeps ``|delta| <= max_angle`` after every step, whatever the command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..fastmath import clip
from ..kernels import SteeringParameters
from ..protocols import Signal

__all__ = ["SteeringMachine", "rudder_rate", "rudder_stop"]
from ..bounds import RK4_REAL_STABILITY, Range, check_ranges

STEERING_RANGES = {
    "max_angle_rad": Range(0.0, math.pi / 2, low_open=True, unit="rad",
                           doc="Rudder angle limit"),
    "max_rate_rad_s": Range(0.0, 1e6, low_open=True, unit="rad/s", doc="Rudder rate limit"),
    "dead_band_rad": Range(0.0, math.pi / 2, high_open=True, unit="rad",
                           doc="Dead band on the angle error"),
    "time_constant_s": Range(0.0, 1000.0, unit="s", doc="Servo time constant (0: ideal)"),
}
"""Allowed ranges of the :class:`SteeringMachine` parameters, in its units."""


@dataclass(frozen=True)
class SteeringMachine:
    """Steering machine parameters (radians and seconds).

    Parameters
    ----------
    max_angle_rad : float
        Rudder angle limit (the paper's 25 deg, the stall angle).
    max_rate_rad_s : float
        Rudder rate limit (the paper's 15 deg/s).
    dead_band_rad : float
        Dead band on the angle error (the paper's delta_min = 0.5 deg).
    time_constant_s : float
        Servo time constant ``t_c``, s; 0 selects the ideal per-step servo.  The default
        0.8 s is the scenario default (``[steering] time_constant_s``) and the value the
        reproduction of Liu (2019) is calibrated with (``docs/reproduction.md``); Fossen's
        vessel models use 1 s (the manoeuvres pass it explicitly).

    Allowed ranges (:data:`STEERING_RANGES`; a scenario's ``[steering]`` section is
    stricter, in degrees): ``0 < max_angle_rad <= pi/2``, ``0 < max_rate_rad_s <= 1e6``,
    ``0 <= dead_band_rad < pi/2``, ``0 <= time_constant_s <= 1000``.  A value outside
    raises :class:`~seapilot.errors.ParameterError` naming the parameter.

    Examples
    --------
    >>> SteeringMachine().time_constant_s
    0.8
    >>> SteeringMachine(max_angle_rad=-0.1)
    Traceback (most recent call last):
    ...
    seapilot.errors.ParameterError: SteeringMachine.max_angle_rad: must be > 0 ... got -0.1
    """

    max_angle_rad: float = math.radians(25.0)
    max_rate_rad_s: float = math.radians(15.0)
    dead_band_rad: float = math.radians(0.5)
    time_constant_s: float = 0.8

    def __post_init__(self) -> None:
        check_ranges(self, STEERING_RANGES)

    @classmethod
    def from_degrees(
        cls,
        max_angle_deg: float = 25.0,
        max_rate_deg_s: float = 15.0,
        dead_band_deg: float = 0.5,
        time_constant_s: float = 0.8,
    ) -> SteeringMachine:
        """Build from limits given in degrees (the units of the paper and of scenarios)."""
        return cls(
            max_angle_rad=math.radians(max_angle_deg),
            max_rate_rad_s=math.radians(max_rate_deg_s),
            dead_band_rad=math.radians(dead_band_deg),
            time_constant_s=time_constant_s,
        )

    state_names = ("rudder_rad",)
    signals: tuple[Signal, ...] = ()

    def parameters(self) -> dict[str, float]:
        """Limits and time constant, SI units."""
        return {"max_angle_rad": self.max_angle_rad, "max_rate_rad_s": self.max_rate_rad_s,
                "dead_band_rad": self.dead_band_rad, "time_constant_s": self.time_constant_s}

    def rate(self, delta, delta_c, dt_s: float):
        """Rudder rate for command ``delta_c`` at angle ``delta`` (:func:`rudder_rate`)."""
        return rudder_rate(delta, delta_c, self.max_angle_rad, self.max_rate_rad_s,
                           self.dead_band_rad, self.effective_time_constant(dt_s))

    def stop(self, delta):
        """The mechanical stop (:func:`rudder_stop`)."""
        return rudder_stop(delta, self.max_angle_rad)

    def check_step(self, dt_s: float) -> None:
        """Refuse a servo time constant that RK4 cannot integrate at step ``dt_s``.

        In the servo's linear range the error decays as ``exp(-t / time_constant_s)``; RK4
        is stable on it only while ``dt_s / time_constant_s <= 2.785`` (the real stability
        limit), so a faster servo would chatter about its command by the rate limit's
        amplitude.  The ideal servo (0) is stepped exactly instead.

        Examples
        --------
        >>> SteeringMachine(time_constant_s=0.8).check_step(0.1)
        >>> SteeringMachine(time_constant_s=0.02).check_step(0.1)
        Traceback (most recent call last):
        ...
        seapilot.errors.ParameterError: SteeringMachine.time_constant_s: must be 0 (ideal \
servo) or >= 0.0359 s for RK4 at dt = 0.1 s (dt / 2.785), got 0.02
        """
        limit = dt_s / RK4_REAL_STABILITY
        if 0.0 < self.time_constant_s < limit:
            raise ParameterError(
                "SteeringMachine", "time_constant_s",
                f"must be 0 (ideal servo) or >= {limit:.3g} s for RK4 at dt = {dt_s:g} s "
                f"(dt / {RK4_REAL_STABILITY:.3f}), got {self.time_constant_s:g}",
                f"0 or >= {limit:.3g} s")

    def effective_time_constant(self, dt_s: float) -> float:
        """Time constant used in :func:`rudder_rate`: ``dt`` for the ideal servo."""
        return self.time_constant_s if self.time_constant_s > 0 else dt_s

    def kernel_parameters(self, dt_s: float) -> SteeringParameters:
        """The machine as the compiled loops read it, at the step ``dt_s``."""
        return SteeringParameters(float(self.max_angle_rad), float(self.max_rate_rad_s),
                                  float(self.dead_band_rad),
                                  float(self.effective_time_constant(dt_s)),
                                  bool(self.holds_rate_over_step))

    @property
    def holds_rate_over_step(self) -> bool:
        """True for the ideal servo, whose rate is computed once per step and held."""
        return self.time_constant_s == 0


def rudder_rate(delta, delta_c, max_angle, max_rate, dead_band, time_constant):
    """Rudder rate of the steering machine for a command ``delta_c`` at angle ``delta``.

    Works on floats and arrays and compiles with numba (one implementation for all engines).
    """
    error = clip(delta_c, -max_angle, max_angle) - delta
    error = error * (np.abs(error) >= dead_band)
    return clip(error / time_constant, -max_rate, max_rate)


def rudder_stop(delta, max_angle):
    """Mechanical stop: clip the rudder angle to ``+-max_angle``."""
    return clip(delta, -max_angle, max_angle)
