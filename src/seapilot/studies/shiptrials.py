"""MSS-style turning circles and zig-zags of any plant: the old names of
:func:`seapilot.studies.manoeuvres.turning_circle` and :func:`~seapilot.studies.manoeuvres.zigzag`.

Kept so that code written against this module keeps working; the measurements exist once,
in :mod:`seapilot.studies.manoeuvres`, which the verdict (:mod:`seapilot.studies.verdict`)
uses too.  :func:`turning_circle_trial` is ``turning_circle(..., approach_s=...,
definition="mss")`` with the rudder in radians: MSS ``turncircle.m``'s figures, measured
from the position at rudder execute along and across the initial course, at the first
sample whose heading rounded to a whole degree reaches 90 and 180 deg
(:data:`~seapilot.studies.manoeuvres.TURNING_DEFINITIONS`).  :func:`zigzag_trial` is
``zigzag(..., approach_s=..., first_side=...)``; its reversal times count from the start of
the approach, as in MSS.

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

from .manoeuvres import OpenLoopRun, turning_circle, zigzag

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


def turning_circle_trial(plant, steering, rudder_rad: float, duration_s: float, *,
                         dt_s: float = 0.1, approach_s: float = 100.0,
                         initial_state=None) -> TurningCircleTrial:
    """``manoeuvres.turning_circle(..., definition="mss")`` with the rudder in radians.

    Parameters
    ----------
    plant : Plant
        Any plant of the engine with a track.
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
    tc = turning_circle(plant, math.degrees(rudder_rad), duration_s=duration_s, dt_s=dt_s,
                        steering=steering, approach_s=approach_s, initial_state=initial_state,
                        definition="mss")
    return TurningCircleTrial(tc.advance_m, tc.transfer_m, tc.tactical_diameter_m,
                              tc.max_advance_m, tc.max_transfer_m, tc.steady_radius_m, tc.run)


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
    """``manoeuvres.zigzag(...)`` with angles in radians; reversal times from the approach.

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
        Side of the first rudder (``+1`` port, ``-1`` starboard).
    initial_state : array_like, optional
        Plant state at the start of the approach.

    Returns
    -------
    ZigzagTrial
    """
    z = zigzag(plant, math.degrees(rudder_rad), math.degrees(heading_rad),
               duration_s=duration_s, dt_s=dt_s, steering=steering, approach_s=approach_s,
               first_side=first_side, initial_state=initial_state)
    return ZigzagTrial(z.first_overshoot_rad, z.second_overshoot_rad,
                       tuple(approach_s + t for t in z.reversal_times_s), z.run)
