"""Turning circle and zig-zag of any plant, with MSS's ``turncircle.m`` figures.

The library ships (:mod:`seapilot.ships`) have no ``vessel`` particulars and other state
orders than the 4-DOF model of :mod:`~seapilot.studies.manoeuvres`; these trials find the
states by name.  The manoeuvre is MSS's: a straight approach of ``approach_s`` with the
rudder amidships, then the rudder command held; the figures are those
``LIBRARY/maneuvering/turncircle.m`` prints, all measured from the position at rudder
execute along and across the initial course:

* advance and transfer at 90 deg heading change, tactical diameter (transfer) at 180 deg;
* maximum advance and maximum transfer over the run;
* steady turning radius ``U / |r|`` at the end of the run.

seapilot interpolates the instant the heading change crosses 90 and 180 deg; MSS takes the
first Euler sample whose heading, rounded to a whole degree, reaches them (about half a
degree early), so its advance and transfer come out a few metres shorter.

Examples
--------
>>> from seapilot.ships.library import ship
>>> e = ship("mariner")
>>> tc = turning_circle_trial(e.plant(), e.steering_machine(), math.radians(35), 400.0,
...                           dt_s=0.5, approach_s=20.0)
>>> 500 < tc.steady_radius_m < 650
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control.controllers import OpenLoop, ZigZag
from ..errors import ConfigError
from .manoeuvres import OpenLoopRun, simulate_open_loop

__all__ = ["TurningCircleTrial", "turning_circle_trial", "ZigzagTrial", "zigzag_trial"]


@dataclass(frozen=True)
class TurningCircleTrial:
    """MSS ``turncircle.m`` figures of a run (m, positive), and the run.

    Attributes
    ----------
    advance_90_m, transfer_90_m : float
        Advance and transfer at 90 deg heading change.
    tactical_diameter_m : float
        Transfer at 180 deg heading change.
    max_advance_m, max_transfer_m : float
        Largest advance (ahead of the rudder-execute position) and largest transfer.
    steady_radius_m : float
        ``U / |r|`` at the end of the run.
    run : OpenLoopRun
    """

    advance_90_m: float
    transfer_90_m: float
    tactical_diameter_m: float
    max_advance_m: float
    max_transfer_m: float
    steady_radius_m: float
    run: OpenLoopRun


def _crossing(time_s, signal, level) -> float:
    above = np.flatnonzero(signal >= level)
    if above.size == 0:
        return math.nan
    i = int(above[0])
    if i == 0:
        return float(time_s[0])
    frac = (level - signal[i - 1]) / (signal[i] - signal[i - 1])
    return float(time_s[i - 1] + frac * (time_s[i] - time_s[i - 1]))


def turning_circle_trial(plant, steering, rudder_rad: float, duration_s: float, *,
                         dt_s: float = 0.1, approach_s: float = 100.0,
                         initial_state=None) -> TurningCircleTrial:
    """A turning circle of ``plant`` with the rudder command ``rudder_rad`` after ``approach_s``.

    Parameters
    ----------
    plant : Plant
        With ``surge_speed_m_s``, ``sway_speed_m_s``, ``yaw_rate_rad_s`` and ``yaw_rad``
        states.
    steering : SteeringMachine
        The ship's steering machine (it limits the command, as MSS's ships do).
    rudder_rad : float
        Rudder command (positive: a turn to port).
    duration_s : float
        Length of the run, approach included; must reach 180 deg of heading change.
    dt_s : float
        RK4 step.
    approach_s : float
        Straight run before the rudder is put over, s.
    initial_state : array_like, optional
        Plant state at ``t = 0`` (default ``plant.initial_state``).

    Returns
    -------
    TurningCircleTrial
    """
    names = list(plant.state_names)
    command = OpenLoop((0.0, approach_s), (0.0, float(rudder_rad)))
    run = simulate_open_loop(plant, command, duration_s, steering=steering, dt_s=dt_s,
                             initial_state=initial_state)
    psi = run.states[names.index("yaw_rad")]
    side = -math.copysign(1.0, rudder_rad)
    turned = side * psi
    t90, t180 = _crossing(run.time_s, turned, math.pi / 2), _crossing(run.time_s, turned, math.pi)
    if math.isnan(t180):
        raise ConfigError("manoeuvre.duration_s",
                          f"the run of {duration_s} s does not reach 180 deg of heading change")
    north0 = float(np.interp(approach_s, run.time_s, run.north_m))
    advance = run.north_m - north0
    u = run.states[names.index("surge_speed_m_s"), -1]
    v = run.states[names.index("sway_speed_m_s"), -1]
    r = run.states[names.index("yaw_rate_rad_s"), -1]
    return TurningCircleTrial(
        advance_90_m=abs(float(np.interp(t90, run.time_s, advance))),
        transfer_90_m=abs(float(np.interp(t90, run.time_s, run.east_m))),
        tactical_diameter_m=abs(float(np.interp(t180, run.time_s, run.east_m))),
        max_advance_m=float(np.max(advance)),
        max_transfer_m=float(np.max(np.abs(run.east_m))),
        steady_radius_m=float(math.hypot(u, v) / abs(r)),
        run=run,
    )


class _ZigZagFrom(ZigZag):
    """:class:`ZigZag` whose first rudder is on a chosen side (+1 port, -1 starboard)."""

    def __init__(self, rudder_rad: float, heading_rad: float, first_side: float) -> None:
        super().__init__(rudder_rad, heading_rad)
        object.__setattr__(self, "_first_side", float(first_side))

    def initial_state(self, n_runs: int) -> np.ndarray:
        """The rudder starts on ``first_side``."""
        return np.full((1, n_runs), self._first_side)


@dataclass(frozen=True)
class ZigzagTrial:
    """Overshoots of a zig-zag (rad, positive) and the run (after the approach).

    Attributes
    ----------
    first_overshoot_rad, second_overshoot_rad : float
        Heading change beyond the order after the first and the second reversal.
    reversal_times_s : tuple of float
        Times of the reversals, from the start of the approach.
    run : OpenLoopRun
    """

    first_overshoot_rad: float
    second_overshoot_rad: float
    reversal_times_s: tuple[float, ...]
    run: OpenLoopRun


def zigzag_trial(plant, steering, rudder_rad: float, heading_rad: float, duration_s: float,
                 *, dt_s: float = 0.1, approach_s: float = 0.0, first_side: float = 1.0,
                 initial_state=None) -> ZigzagTrial:
    """A zig-zag ``rudder / heading`` of any plant (states found by name).

    After a straight approach of ``approach_s`` with the rudder amidships (MSS's
    ``zigzag.m`` waits 10 s), the rudder goes to ``first_side * rudder_rad`` (``+1``: to
    port, the IMO convention of :func:`seapilot.studies.manoeuvres.zigzag`; ``-1``: to
    starboard, MSS's examples) and is reversed each time the heading reaches
    ``heading_rad`` on the side the rudder drives it.  Headings are absolute, as in MSS.

    Parameters
    ----------
    plant, steering
        As :func:`turning_circle_trial`.
    rudder_rad, heading_rad : float
        The manoeuvre, rad (> 0).
    duration_s : float
        Length of the zig-zag after the approach; must hold three reversals.
    dt_s : float
        RK4 step (the reversal is decided once per step).
    approach_s : float
        Straight run first, s.
    first_side : {1.0, -1.0}
        Side of the first rudder.
    initial_state : array_like, optional
        Plant state at the start of the approach.

    Returns
    -------
    ZigzagTrial
    """
    x0 = initial_state
    if approach_s > 0:
        straight = simulate_open_loop(plant, 0.0, approach_s, steering=steering, dt_s=dt_s,
                                      initial_state=initial_state)
        x0 = straight.states[:, -1]
    run = simulate_open_loop(plant, _ZigZagFrom(rudder_rad, heading_rad, first_side),
                             duration_s, steering=steering, dt_s=dt_s, initial_state=x0)
    flips = np.flatnonzero(np.diff(np.sign(run.rudder_command_rad)) != 0) + 1
    if flips.size < 3:
        raise ConfigError("manoeuvre.duration_s",
                          f"the run of {duration_s} s holds fewer than 3 rudder reversals")
    psi = run.states[list(plant.state_names).index("yaw_rad")]
    overshoots = []
    for n in range(2):
        # After reversal n the heading still moves on the side of the previous rudder.
        side = -math.copysign(1.0, run.rudder_command_rad[flips[n] - 1])
        overshoots.append(float((side * psi[flips[n]:flips[n + 1]]).max() - heading_rad))
    return ZigzagTrial(overshoots[0], overshoots[1],
                       tuple(float(approach_s + run.time_s[i]) for i in flips), run)
