"""One step of many ships at once, for callers that choose the rudder command step by step.

:func:`seapilot.sim.engine.simulate_batch` owns the whole closed loop: it asks a controller
for the command at every step.  A learning environment turns that loop inside out: the
agent chooses the command, and the simulation advances one step at a time.  This module
is that one step, for ``N`` ships of the 1-DOF plant at once, with the engine's
conventions exactly (nothing is re-derived here):

* the rudder command ``delta_c`` is held over the step (zero-order hold);
* ``(r, psi, delta)`` advance by the classical RK4, the wave yaw moment taken at ``t``,
  ``t + dt/2`` and ``t + dt`` from a series sampled every ``dt/2`` (samples ``2k``,
  ``2k + 1``, ``2k + 2`` of step ``k``), the increments summed as ``k1 + 2 k2 + 2 k3 + k4``;
* the rudder rate is :func:`~seapilot.models.steering.rudder_rate` at every stage, or,
  for the ideal servo (time constant 0), computed once at the start and held;
* the mechanical stop :func:`~seapilot.models.steering.rudder_stop` after the step.

The yaw acceleration is :func:`seapilot.models.vessel.yaw_acceleration`, compiled as it is
(as :mod:`seapilot.sim.fastengine` does).  :func:`step_ships` is the compiled step;
:func:`step_ships_reference` is the same step in numpy, its test oracle.  Every ship has
its own state, its own step index and its own row of the excitation table; all share one
set of parameters (:func:`stepper_parameters`).

Examples
--------
>>> from seapilot.models.vessel import YawModel
>>> from seapilot.models.steering import SteeringMachine
>>> q = stepper_parameters(YawModel(), SteeringMachine(), 0.1)
>>> r, psi, delta = np.zeros(2), np.zeros(2), np.zeros(2)
>>> exc = np.full((2, 21), 2e5)            # two ships, 1 s of a constant moment
>>> k = np.zeros(2, dtype=np.int64)
>>> active = np.ones(2, dtype=np.bool_)
>>> for _ in range(10):
...     step_ships(r, psi, delta, np.zeros(2), exc, k, active, q, 0.1)
>>> k.tolist(), bool(r[0] > 0 and r[0] == r[1])
([10, 10], True)
"""

from __future__ import annotations

import numpy as np

from ..jitcache import inline_jit, kernel_jit
from ..models import steering as st
from ..models import vessel as ve

__all__ = ["N_STEPPER_PARAMS", "stepper_parameters", "step_ships", "step_ships_reference"]

_jit = kernel_jit(nogil=True, error_model="numpy")
_inline = inline_jit(error_model="numpy")
yaw_acceleration = _inline(ve.yaw_acceleration)
rudder_rate = _inline(st.rudder_rate)
rudder_stop = _inline(st.rudder_stop)

# Entries of the parameter tuple.
A1, A2, A3, A4, MAX_ANGLE, MAX_RATE, DEAD_BAND, T_C, HOLD_RATE = range(9)
N_STEPPER_PARAMS = 9
"""Length of the parameter tuple of :func:`stepper_parameters`."""


def stepper_parameters(plant, steering, dt_s: float) -> tuple[float, ...]:
    """The shared parameters of :func:`step_ships`, as a tuple of floats.

    Parameters
    ----------
    plant : YawModel
        The 1-DOF plant (its eq. (6) coefficients ``a1..a4``).
    steering : SteeringMachine
        The steering machine (limits, dead band, time constant).
    dt_s : float
        The step (the ideal servo's time constant is ``dt``, as in the engine).

    Returns
    -------
    tuple of float
        ``(a1, a2, a3, a4, max_angle, max_rate, dead_band, t_c, hold_rate)``; a tuple, so
        that the compiled step sees loop-invariant scalars.

    Raises
    ------
    TypeError
        For a plant other than the 1-DOF yaw model.

    Examples
    --------
    >>> from seapilot.models.vessel import YawModel
    >>> from seapilot.models.steering import SteeringMachine
    >>> len(stepper_parameters(YawModel(), SteeringMachine(), 0.1))
    9
    """
    if type(plant) is not ve.YawModel:
        raise TypeError(f"the stepper integrates the 1-DOF YawModel, got {type(plant).__name__}")
    c = plant.coefficients
    return (float(c.a1), float(c.a2), float(c.a3), float(c.a4),
            float(steering.max_angle_rad), float(steering.max_rate_rad_s),
            float(steering.dead_band_rad), float(steering.effective_time_constant(dt_s)),
            1.0 if steering.holds_rate_over_step else 0.0)


@_inline
def _rhs(r, delta, d, dc, rate, q):
    if q[HOLD_RATE] > 0.0:
        ddelta = rate
    else:
        ddelta = rudder_rate(delta, dc, q[MAX_ANGLE], q[MAX_RATE], q[DEAD_BAND], q[T_C])
    return yaw_acceleration(r, delta, d, q[A1], q[A2], q[A3], q[A4]), r, ddelta


@_jit
def step_ships(r, psi, delta, command, excitation, k, active, q, dt):
    """Advance every active ship one step, in place (compiled).

    Parameters
    ----------
    r, psi, delta : ndarray, shape (n,)
        Yaw rate (rad/s), heading (rad) and rudder angle (rad); overwritten.
    command : ndarray, shape (n,)
        Rudder command (rad), held over the step.
    excitation : ndarray, shape (n, n_samples)
        Each ship's wave yaw moment (N m) every ``dt/2``; ship ``j`` at step ``k[j]``
        reads samples ``2 k[j]``, ``2 k[j] + 1`` and ``2 k[j] + 2``.
    k : ndarray of int64, shape (n,)
        Each ship's step index; incremented for the active ships.
    active : ndarray of bool, shape (n,)
        Ships to advance; the others are left as they are.
    q : tuple of float
        :func:`stepper_parameters`.
    dt : float
        The step, s.
    """
    half = 0.5 * dt
    sixth = dt / 6.0
    for j in range(r.shape[0]):
        if not active[j]:
            continue
        i0 = 2 * k[j]
        d0 = excitation[j, i0]
        dm = excitation[j, i0 + 1]
        d1 = excitation[j, i0 + 2]
        rj, pj, dj, dc = r[j], psi[j], delta[j], command[j]
        rate = 0.0
        if q[HOLD_RATE] > 0.0:
            rate = rudder_rate(dj, dc, q[MAX_ANGLE], q[MAX_RATE], q[DEAD_BAND], q[T_C])
        a_r, a_p, a_d = _rhs(rj, dj, d0, dc, rate, q)
        b_r, b_p, b_d = _rhs(rj + half * a_r, dj + half * a_d, dm, dc, rate, q)
        c_r, c_p, c_d = _rhs(rj + half * b_r, dj + half * b_d, dm, dc, rate, q)
        e_r, e_p, e_d = _rhs(rj + dt * c_r, dj + dt * c_d, d1, dc, rate, q)
        r[j] = rj + sixth * (a_r + 2.0 * b_r + 2.0 * c_r + e_r)
        psi[j] = pj + sixth * (a_p + 2.0 * b_p + 2.0 * c_p + e_p)
        delta[j] = rudder_stop(dj + sixth * (a_d + 2.0 * b_d + 2.0 * c_d + e_d), q[MAX_ANGLE])
        k[j] += 1


def step_ships_reference(r, psi, delta, command, excitation, k, active, q, dt) -> None:
    """:func:`step_ships` in numpy: the same step, the oracle it is tested against.

    Parameters
    ----------
    r, psi, delta, command, excitation, k, active, q, dt
        As :func:`step_ships`.

    Examples
    --------
    >>> from seapilot.models.vessel import YawModel
    >>> from seapilot.models.steering import SteeringMachine
    >>> q = stepper_parameters(YawModel(), SteeringMachine(), 0.1)
    >>> r, psi, delta = np.zeros(1), np.zeros(1), np.zeros(1)
    >>> k, on = np.zeros(1, dtype=np.int64), np.ones(1, dtype=bool)
    >>> step_ships_reference(r, psi, delta, np.array([0.2]), np.zeros((1, 3)), k, on, q, 0.1)
    >>> bool(delta[0] > 0), k.tolist()
    (True, [1])
    """
    j = np.flatnonzero(active)
    if not j.size:
        return
    a1, a2, a3, a4, max_angle, max_rate, dead_band, t_c, hold = q
    i0 = 2 * k[j]
    d0, dm, d1 = excitation[j, i0], excitation[j, i0 + 1], excitation[j, i0 + 2]
    y = np.stack([r[j], psi[j], delta[j]])
    dc = command[j]
    rate = st.rudder_rate(y[2], dc, max_angle, max_rate, dead_band, t_c) if hold else None

    def rhs(y, d):
        ddelta = rate if hold else st.rudder_rate(y[2], dc, max_angle, max_rate, dead_band,
                                                  t_c)
        return np.stack([ve.yaw_acceleration(y[0], y[2], d, a1, a2, a3, a4), y[0], ddelta])

    half = 0.5 * dt
    k1 = rhs(y, d0)
    k2 = rhs(y + half * k1, dm)
    k3 = rhs(y + half * k2, dm)
    k4 = rhs(y + dt * k3, d1)
    y = y + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    r[j], psi[j], delta[j] = y[0], y[1], st.rudder_stop(y[2], max_angle)
    k[j] += 1
