"""One step of many ships at once, for callers that choose the rudder command step by step.

:func:`seapilot.sim.engine.simulate_batch` owns the whole closed loop: it asks a controller
for the command at every step.  A learning environment turns that loop inside out: the
agent chooses the command, and the simulation advances one step at a time.  This module
is that one step, for ``N`` ships at once (of the 1-DOF plant, :func:`step_ships`, or
of the 4-DOF plant, :func:`step_fourdof_ships`), with the engine's conventions exactly
(nothing is re-derived here):

* the rudder command ``delta_c`` is held over the step (zero-order hold);
* ``(r, psi, delta)`` advance by the classical RK4, the wave yaw moment taken at ``t``,
  ``t + dt/2`` and ``t + dt`` from a series sampled every ``dt/2`` (samples ``2k``,
  ``2k + 1``, ``2k + 2`` of step ``k``), the increments summed as ``k1 + 2 k2 + 2 k3 + k4``;
* the rudder rate is :func:`~seapilot.models.steering.rudder_rate` at every stage, or,
  for the ideal servo (time constant 0), computed once at the start and held;
* the mechanical stop :func:`~seapilot.models.steering.rudder_stop` after the step.

The accelerations are :func:`seapilot.models.vessel.yaw_acceleration` and
:func:`seapilot.models.fourdof.fourdof_accelerations`, compiled as they are (as
:mod:`seapilot.sim.fastengine` does).  :func:`step_ships` and :func:`step_fourdof_ships`
are the compiled steps; :func:`step_ships_reference` and
:func:`step_fourdof_ships_reference` are the same steps in numpy, their test oracles.
Every ship has its own state, its own step index and its own row of the excitation
table; all share one set of parameters (:func:`stepper_parameters`).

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
from ..models import fourdof as fd
from ..models import steering as st
from ..models import vessel as ve

__all__ = ["N_STEPPER_PARAMS", "stepper_parameters", "fourdof_parameters", "step_ships",
           "step_ships_reference", "step_fourdof_ships", "step_fourdof_ships_reference"]

_jit = kernel_jit(nogil=True, error_model="numpy")
_inline = inline_jit(error_model="numpy")
yaw_acceleration = _inline(ve.yaw_acceleration)
fourdof_accelerations = _inline(fd.fourdof_accelerations)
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
    plant : YawModel or FourDofModel
        The plant (the eq. (6) coefficients ``a1..a4`` of the 1-DOF plant, or of the
        4-DOF plant's design model, unused by :func:`step_fourdof_ships`).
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
        For a plant other than the built-in 1-DOF and 4-DOF models.

    Examples
    --------
    >>> from seapilot.models.vessel import YawModel
    >>> from seapilot.models.steering import SteeringMachine
    >>> len(stepper_parameters(YawModel(), SteeringMachine(), 0.1))
    9
    """
    if type(plant) not in (ve.YawModel, fd.FourDofModel):
        raise TypeError(f"the stepper integrates the built-in YawModel and FourDofModel, got "
                        f"{type(plant).__name__}")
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


def fourdof_parameters(plant) -> tuple:
    """The plant arguments of :func:`step_fourdof_ships`: force matrix, inverse mass
    matrix and the scalars of :func:`~seapilot.models.fourdof.fourdof_accelerations`.

    Parameters
    ----------
    plant : FourDofModel
        The 4-DOF plant.

    Returns
    -------
    tuple
        ``(force_matrix, mass_inverse, scalars)``, ``scalars`` a tuple of nine: thrust,
        rudder flow angle (as 0 or 1), lever, depth, stall angle, pressure area, lift
        slope, ``c_d0`` and the induced-drag factor.

    Examples
    --------
    >>> f, m, scalars = fourdof_parameters(fd.FourDofModel())
    >>> f.shape, m.shape, len(scalars)
    ((4, 22), (4, 4), 9)
    """
    if type(plant) is not fd.FourDofModel:
        raise TypeError(f"step_fourdof_ships integrates the FourDofModel, got "
                        f"{type(plant).__name__}")
    force, mass_inv, *rest = plant.kernel_parameters()
    scalars = tuple(float(v) for v in rest)
    return (np.ascontiguousarray(force, dtype=float), np.ascontiguousarray(mass_inv, dtype=float),
            scalars)


@_inline
def _fourdof_rhs(u, v, p, r, b, delta, dy, dk, dn, dc, rate, f, m, c, q):
    if q[HOLD_RATE] > 0.0:
        ddelta = rate
    else:
        ddelta = rudder_rate(delta, dc, q[MAX_ANGLE], q[MAX_RATE], q[DEAD_BAND], q[T_C])
    au, av, ap, ar = fourdof_accelerations(u, v, p, r, b, delta, dy, dk, dn, f, m, c[0],
                                           c[1] > 0.5, c[2], c[3], c[4], c[5], c[6], c[7],
                                           c[8])
    return au, av, ap, ar, p, r, ddelta


@_jit
def step_fourdof_ships(x, delta, command, excitation, k, active, f, m, c, q, dt):
    """Advance every active 4-DOF ship one step, in place (compiled).

    Parameters
    ----------
    x : ndarray, shape (6, n)
        State ``[u, v, p, r, phi, psi]`` of each ship (SI); overwritten.
    delta : ndarray, shape (n,)
        Rudder angle (rad); overwritten.
    command : ndarray, shape (n,)
        Rudder command (rad), held over the step.
    excitation : ndarray, shape (n, 3, n_samples)
        Sway force, roll moment and yaw moment of each ship every ``dt/2``.
    k, active, q, dt
        As :func:`step_ships`.
    f, m, c
        :func:`fourdof_parameters`.
    """
    half = 0.5 * dt
    sixth = dt / 6.0
    for j in range(delta.shape[0]):
        if not active[j]:
            continue
        i0 = 2 * k[j]
        u, v, p, r, b, psi = x[0, j], x[1, j], x[2, j], x[3, j], x[4, j], x[5, j]
        dl = delta[j]
        dc = command[j]
        rate = 0.0
        if q[HOLD_RATE] > 0.0:
            rate = rudder_rate(dl, dc, q[MAX_ANGLE], q[MAX_RATE], q[DEAD_BAND], q[T_C])
        y0, k0, n0 = excitation[j, 0, i0], excitation[j, 1, i0], excitation[j, 2, i0]
        y1, k1, n1 = (excitation[j, 0, i0 + 1], excitation[j, 1, i0 + 1],
                      excitation[j, 2, i0 + 1])
        y2, k2, n2 = (excitation[j, 0, i0 + 2], excitation[j, 1, i0 + 2],
                      excitation[j, 2, i0 + 2])
        a = _fourdof_rhs(u, v, p, r, b, dl, y0, k0, n0, dc, rate, f, m, c, q)
        bb = _fourdof_rhs(u + half * a[0], v + half * a[1], p + half * a[2], r + half * a[3],
                          b + half * a[4], dl + half * a[6], y1, k1, n1, dc, rate, f, m, c, q)
        cc = _fourdof_rhs(u + half * bb[0], v + half * bb[1], p + half * bb[2],
                          r + half * bb[3], b + half * bb[4], dl + half * bb[6], y1, k1, n1,
                          dc, rate, f, m, c, q)
        e = _fourdof_rhs(u + dt * cc[0], v + dt * cc[1], p + dt * cc[2], r + dt * cc[3],
                         b + dt * cc[4], dl + dt * cc[6], y2, k2, n2, dc, rate, f, m, c, q)
        x[0, j] = u + sixth * (a[0] + 2.0 * bb[0] + 2.0 * cc[0] + e[0])
        x[1, j] = v + sixth * (a[1] + 2.0 * bb[1] + 2.0 * cc[1] + e[1])
        x[2, j] = p + sixth * (a[2] + 2.0 * bb[2] + 2.0 * cc[2] + e[2])
        x[3, j] = r + sixth * (a[3] + 2.0 * bb[3] + 2.0 * cc[3] + e[3])
        x[4, j] = b + sixth * (a[4] + 2.0 * bb[4] + 2.0 * cc[4] + e[4])
        x[5, j] = psi + sixth * (a[5] + 2.0 * bb[5] + 2.0 * cc[5] + e[5])
        delta[j] = rudder_stop(dl + sixth * (a[6] + 2.0 * bb[6] + 2.0 * cc[6] + e[6]),
                               q[MAX_ANGLE])
        k[j] += 1


def step_fourdof_ships_reference(x, delta, command, excitation, k, active, plant, q,
                                 dt) -> None:
    """:func:`step_fourdof_ships` in numpy, with the plant's own ``derivative``.

    Parameters
    ----------
    x, delta, command, excitation, k, active, q, dt
        As :func:`step_fourdof_ships`.
    plant : FourDofModel
        The plant.

    Examples
    --------
    >>> from seapilot.models.steering import SteeringMachine
    >>> plant = fd.FourDofModel()
    >>> q = stepper_parameters(plant, SteeringMachine(), 0.1)
    >>> x, delta = plant.initial_state(1), np.zeros(1)
    >>> k, on = np.zeros(1, dtype=np.int64), np.ones(1, dtype=bool)
    >>> step_fourdof_ships_reference(x, delta, np.array([0.2]), np.zeros((1, 3, 3)), k, on,
    ...                              plant, q, 0.1)
    >>> bool(delta[0] > 0 and x[0, 0] > 0), k.tolist()
    (True, [1])
    """
    j = np.flatnonzero(active)
    if not j.size:
        return
    max_angle, max_rate, dead_band, t_c, hold = q[MAX_ANGLE:]
    i0 = 2 * k[j]
    d0, dm, d1 = (excitation[j, :, i0].T, excitation[j, :, i0 + 1].T,
                  excitation[j, :, i0 + 2].T)
    y = np.vstack([x[:, j], delta[j][None]])
    dc = command[j]
    rate = st.rudder_rate(y[6], dc, max_angle, max_rate, dead_band, t_c) if hold else None

    def rhs(y, d):
        ddelta = rate if hold else st.rudder_rate(y[6], dc, max_angle, max_rate, dead_band,
                                                  t_c)
        return np.vstack([plant.derivative(y[:6], y[6], d), ddelta[None]])

    half = 0.5 * dt
    k1 = rhs(y, d0)
    k2 = rhs(y + half * k1, dm)
    k3 = rhs(y + half * k2, dm)
    k4 = rhs(y + dt * k3, d1)
    y = y + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    x[:, j] = y[:6]
    delta[j] = st.rudder_stop(y[6], max_angle)
    k[j] += 1
