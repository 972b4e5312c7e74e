"""MSS-compatible ship functions: MSS's signatures, state order, units and rudder limits.

A user porting a script from Fossen's Marine Systems Simulator (MSS, MATLAB/Octave) calls
these with the same arguments and gets the same numbers (checked against MSS run in GNU
Octave, ``tests/data/mss/``).  Each calls the one kernel of its ship
(:mod:`~seapilot.ships.mariner`, :mod:`~seapilot.ships.container`,
:mod:`~seapilot.ships.tanker`) after converting MSS's state (positions included, rpm,
MSS's rudder sign) and before adding MSS's kinematics and its rudder (and shaft) machinery:
MSS limits the commanded rudder and its rate inside these functions, and so do they,
exactly as MSS does.  The seapilot plants leave that to the steering machine.

``xdot`` is a 1-D array in MSS's state order; ``U`` is the speed in m/s.

The wind models ``isherwood72`` and ``blendermann94`` (MSS's
``LIBRARY/environment/*.m``, same signatures and outputs) are here too, from
:mod:`seapilot.sea.wind` where they are implemented, so that one import serves a port.

Examples
--------
>>> xdot, U = mariner([0.0] * 7, 0.0)
>>> U, round(float(xdot[3]), 4)
(7.7175, 7.7175)
"""

from __future__ import annotations

import math

import numpy as np

from ..sea.wind import blendermann94, isherwood72
from .container import container_derivative, container_parameters
from .mariner import MARINER_NOMINAL_SPEED_M_S, mariner_derivative, mariner_parameters
from .tanker import TANKER_MIN_DEPTH_M, tanker_derivative, tanker_parameters

__all__ = ["mariner", "container", "tanker", "isherwood72", "blendermann94"]

_NO_LOADS = np.zeros(4)


def _vector(x, n: int, what: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64).reshape(-1)
    if a.size != n:
        raise ValueError(f"{what} must have dimension {n}, got {a.size}")
    return a


def _rudder_machine(delta_c: float, delta: float, max_deg: float, max_rate_deg_s: float):
    """MSS's rudder: command limited to ``max_deg``, ``delta_dot = delta_c - delta`` limited."""
    max_rad = max_deg * math.pi / 180.0
    if abs(delta_c) >= max_rad:
        delta_c = math.copysign(max_rad, delta_c)
    delta_dot = delta_c - delta
    max_rate = max_rate_deg_s * math.pi / 180.0
    if abs(delta_dot) >= max_rate:
        delta_dot = math.copysign(max_rate, delta_dot)
    return delta_dot


def mariner(x, ui, U0: float = MARINER_NOMINAL_SPEED_M_S):
    """MSS ``mariner.m``: the Mariner-class cargo ship.

    Parameters
    ----------
    x : array_like, shape (7,)
        ``[u v r x y psi delta]``: surge speed perturbed about ``U0`` (m/s), sway (m/s),
        yaw rate (rad/s), position (m, m), heading (rad), actual rudder angle (rad).
    ui : float
        Commanded rudder angle, rad (MSS's sign: the rudder follows ``-ui``; limits 40 deg,
        5 deg/s).
    U0 : float
        Nominal speed, m/s (default 15 kn).

    Returns
    -------
    xdot : ndarray, shape (7,)
    U : float
        Speed, m/s.

    Examples
    --------
    >>> xdot, U = mariner([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0.1)
    >>> round(math.degrees(xdot[6]), 6)  # the rudder moves at its 5 deg/s limit
    -5.0
    """
    x = _vector(x, 7, "x-vector")
    ui = _vector(ui, 1, "ui")[0]
    delta_dot = _rudder_machine(-ui, x[6], 40.0, 5.0)
    out = np.empty(4)
    U = mariner_derivative(np.array([U0 + x[0], x[1], x[2], x[5]]), x[6], _NO_LOADS,
                           mariner_parameters(U0), out)
    c, s = math.cos(x[5]), math.sin(x[5])
    u = U0 + x[0]
    return np.array([out[0], out[1], out[2], c * u - s * x[1], s * u + c * x[1], out[3],
                     delta_dot]), U


def container(x, ui):
    """MSS ``container.m``: the Son & Nomoto container ship.

    Parameters
    ----------
    x : array_like, shape (10,)
        ``[u v r x y psi p phi delta n]``: surge, sway (m/s), yaw rate (rad/s), position
        (m, m), heading (rad), roll rate (rad/s), roll (rad), actual rudder angle (rad, MSS's
        sign), shaft speed (rpm).
    ui : array_like, shape (2,)
        ``[delta_c, n_c]``: commanded rudder (rad; limits 10 deg, 5 deg/s) and shaft speed
        (rpm; limit 160 rpm).

    Returns
    -------
    xdot : ndarray, shape (10,)
    U : float

    Examples
    --------
    >>> xdot, U = container([8.0, 0, 0, 0, 0, 0, 0, 0, 0, 70.0], [0.0, 80.0])
    >>> U, round(float(xdot[9]), 4)  # the shaft accelerates towards 80 rpm
    (8.0, 2.0649)
    """
    x = _vector(x, 10, "x-vector")
    ui = _vector(ui, 2, "u-vector")
    U = math.sqrt(x[0] ** 2 + x[1] ** 2)
    if U <= 0:
        raise ValueError("The ship must have speed greater than zero")
    if x[9] <= 0:
        raise ValueError("The propeller RPM must be greater than zero")
    delta_dot = _rudder_machine(ui[0], x[8], 10.0, 5.0)
    out = np.empty(7)
    # MSS's rudder angle is minus the kernel's (the project's) convention.
    U = container_derivative(np.array([x[0], x[1], x[6], x[2], x[7], x[5], x[9] / 60.0]),
                             -x[8], _NO_LOADS, container_parameters(ui[1]), out)
    c, s, cphi = math.cos(x[5]), math.sin(x[5]), math.cos(x[7])
    return np.array([out[0], out[1], out[3], c * x[0] - s * cphi * x[1],
                     s * x[0] + c * cphi * x[1], out[5], out[2], out[4], delta_dot,
                     60.0 * out[6]]), U


def tanker(x, ui):
    """MSS ``tanker.m``: the Esso Bernicia 190,000 dwt tanker (MSS: "Esso Osaka").

    Parameters
    ----------
    x : array_like, shape (8,)
        ``[u v r x y psi delta n]``: surge (> 0) and sway (m/s), yaw rate (rad/s), position
        (m, m), heading (rad), actual rudder angle (rad), shaft speed (rpm).
    ui : array_like, shape (3,)
        ``[delta_c, n_c, h]``: commanded rudder (rad; limits 10 deg, 2.33 deg/s), shaft speed
        (rpm; limit 80 rpm) and water depth (m, > 18.5).

    Returns
    -------
    xdot : ndarray, shape (8,)
    U : float

    Examples
    --------
    >>> xdot, U = tanker([8.23, 0, 0, 0, 0, 0, 0, 80.0], [0.0, 80.0, 200.0])
    >>> U, round(float(xdot[0]), 5)
    (8.23, -0.00014)
    """
    x = _vector(x, 8, "x-vector")
    ui = _vector(ui, 3, "u-vector")
    if ui[2] < TANKER_MIN_DEPTH_M:
        raise ValueError("The depth must be larger than the draft (18.5 m)")
    delta_dot = _rudder_machine(ui[0], x[6], 10.0, 2.33)
    if x[0] <= 0:
        raise ValueError("u must be larger than zero")
    out = np.empty(5)
    U = tanker_derivative(np.array([x[0], x[1], x[2], x[5], x[7] / 60.0]), x[6], _NO_LOADS,
                          tanker_parameters(ui[1], ui[2]), out)
    c, s = math.cos(x[5]), math.sin(x[5])
    return np.array([out[0], out[1], out[2], c * x[0] - s * x[1], s * x[0] + c * x[1], out[3],
                     delta_dot, 60.0 * out[4]]), U
