"""Autopilot design models for any plant: Nomoto K and T and the eq. (6) coefficients.

The controllers (SMC, ASMC, SMC+NDO, PID, LQR) are designed on the 1-DOF model of eq. (6),
``r_dot = a1 r + a2 r|r| + a3 delta + a4 N``, equivalently the first-order Nomoto model
``T r_dot + r = K delta`` with ``a1 = -1/T`` and ``a3 = K/T``.  :func:`design_model`
derives it from any plant that follows the protocol (a library ship, the naval vessel's
1-DOF or 4-DOF model):

* **Linearisation.**  Central differences of ``plant.derivative`` about the straight
  course at the plant's initial (nominal) state and zero rudder give ``x_dot = A x + b
  delta`` over every state but the heading (a pure integrator).
* **K and T.**  The transfer function ``G(s) = c (sI - A)^-1 b`` from rudder to yaw rate
  is matched to ``K / (1 + T s)`` in its first two moments at ``s = 0``:
  ``K = G(0) = -c A^-1 b`` and ``T = -G'(0) / K = c A^-2 b / K``.  For the 2-state
  sway-yaw model ``K (1 + T3 s) / ((1 + T1 s)(1 + T2 s))`` this is exactly Nomoto's
  ``T = T1 + T2 - T3`` (the time constants are reported too, from the sway-yaw block of
  ``A``); with roll (the container ship) and the slow surge and shaft states it is the
  same low-frequency fit of the full linear model.  An unstable ship (the tanker) has
  ``T < 0``, i.e. ``a1 > 0``.
* **a4** is the yaw acceleration per unit yaw moment, ``d r_dot / d N`` of the plant
  (``1 / (I_z - N_rdot)`` for a 1-DOF model; with sway coupling, the inverse mass
  matrix's yaw entry).
* **a2** is fitted to the plant's own steady turning (spiral) curve: the steady yaw rate
  ``r_ss`` of the nonlinear model at rudder angles of 40 to 100 % of the steering limit,
  both sides, solved from ``x_dot = 0`` (all states but heading); ``a2`` is the least
  squares solution of ``a1 r + a2 r|r| + a3 delta = 0`` with ``a1, a3`` from the
  linearisation.  It is Norrbin's quadratic term, the one that makes the 1-DOF model turn
  as tightly as the ship at large rudder (speed loss included); for the 1-DOF model of
  eq. (6) it returns that model's ``a2`` exactly.

Examples
--------
>>> from seapilot.models.vessel import YawModel
>>> m = design_model(YawModel(), max_rudder_rad=0.4)
>>> c = YawModel().coefficients
>>> bool(abs(m.coefficients.a1 / c.a1 - 1) < 1e-6), bool(abs(m.coefficients.a2 / c.a2 - 1) < 1e-6)
(True, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, SeapilotError, one_line
from ..models.vessel import YawCoefficients

__all__ = ["DesignModel", "linearise", "steady_turn", "design_model"]


@dataclass(frozen=True)
class DesignModel:
    """A plant's autopilot design model.

    Attributes
    ----------
    K_per_s : float
        Nomoto gain ``K``, (rad/s) per rad of rudder (negative: positive rudder turns to
        port in the project's convention).
    T_s : float
        Nomoto time constant ``T``, s (negative for a directionally unstable ship).
    T1_s, T2_s, T3_s : float
        Second-order Nomoto time constants of the sway-yaw block (NaN without sway).
    coefficients : YawCoefficients
        ``a1 = -1/T``, ``a2`` (steady-turn fit), ``a3 = K/T``, ``a4 = d r_dot / d N``.
    speed_m_s : float
        Surge speed of the linearisation point.
    turn_rudder_rad, turn_rate_rad_s : tuple of float
        The steady-turn points ``(delta, r_ss)`` the ``a2`` fit used.
    """

    K_per_s: float
    T_s: float
    T1_s: float
    T2_s: float
    T3_s: float
    coefficients: YawCoefficients
    speed_m_s: float
    turn_rudder_rad: tuple[float, ...]
    turn_rate_rad_s: tuple[float, ...]


def _rows(plant):
    names = tuple(plant.state_names)
    heading = names.index("yaw_rad")
    dynamic = [i for i in range(len(names)) if i != heading]
    return names, heading, dynamic


def _excitation(plant, n_runs: int, yaw_moment: float = 0.0):
    if plant.n_excitation == 1:
        return np.full(n_runs, yaw_moment)
    d = np.zeros((plant.n_excitation, n_runs))
    d[-1] = yaw_moment
    return d


def linearise(plant, step: float = 1e-8):
    """``(A, b, x0)``: the plant linearised about its initial state at zero rudder.

    ``A`` and ``b`` cover every state but the heading, in the plant's order; ``x0`` is the
    full initial state.  Central differences with step ``step * max(1, |x_i|)``.
    """
    x0 = np.asarray(plant.initial_state(1), dtype=float)[:, 0]
    names, heading, dynamic = _rows(plant)
    n = len(dynamic)
    steps = np.array([step * max(1.0, abs(x0[i])) for i in dynamic])
    x = np.repeat(x0[:, None], 2 * n + 2, axis=1)
    for k, i in enumerate(dynamic):
        x[i, 2 * k] += steps[k]
        x[i, 2 * k + 1] -= steps[k]
    delta = np.zeros(2 * n + 2)
    delta[-2], delta[-1] = step, -step
    f = np.asarray(plant.derivative(x, delta, _excitation(plant, 2 * n + 2)))[dynamic]
    a = (f[:, 0:2 * n:2] - f[:, 1:2 * n:2]) / (2.0 * steps)
    b = (f[:, -2] - f[:, -1]) / (2.0 * step)
    return a, b, x0


def steady_turn(plant, delta_rad: float, guess: np.ndarray | None = None) -> np.ndarray:
    """The steady turning state of the nonlinear plant at a constant rudder angle.

    Solves ``x_dot = 0`` for every state but the heading (``scipy.optimize.fsolve``);
    ``guess`` defaults to the initial state with the yaw rate of a turn of radius 2.5 L
    (0.4 U/L, L = 150 m) away from the rudder.  Raises ``ValueError`` if no steady state
    is found.
    """
    x0 = np.asarray(plant.initial_state(1), dtype=float)[:, 0]
    names, heading, dynamic = _rows(plant)
    r_row = names.index("yaw_rate_rad_s")
    if guess is None:
        guess = x0.copy()
        u0 = abs(x0[names.index("surge_speed_m_s")]) if "surge_speed_m_s" in names else 7.0
        guess[r_row] = -math.copysign(0.4 * u0 / 150.0, delta_rad)
    scale = np.array([max(1e-3, abs(x0[i])) for i in dynamic])
    d = _excitation(plant, 1)

    def residual(z):
        x = x0.copy()
        x[dynamic] = z * scale
        return np.asarray(plant.derivative(x[:, None], np.array([delta_rad]), d))[dynamic, 0] \
            / scale

    from scipy.optimize import fsolve  # here: a tenth of a second, for the few who turn

    z, _, ok, message = fsolve(residual, np.asarray(guess)[dynamic] / scale, full_output=True,
                               xtol=1e-12)
    if ok != 1 or not np.all(np.abs(residual(z)) < 1e-8):
        raise ValueError(f"no steady turn of {plant.name} at rudder {delta_rad:.4f} rad: "
                         f"{message}")
    x = x0.copy()
    x[dynamic] = z * scale
    return x


def design_model(plant, max_rudder_rad: float, fractions=(0.4, 0.6, 0.8, 1.0)) -> DesignModel:
    """Nomoto K, T and the eq. (6) coefficients of ``plant`` (see the module docstring).

    A plant without one (its linearisation singular, a rudder without effect on the yaw
    rate, no steady turn) raises one ``ConfigError`` on ``vessel.model`` naming the plant
    and its particulars (:meth:`parameters`), not numpy's ``LinAlgError``.

    Parameters
    ----------
    plant : Plant
        With ``yaw_rate_rad_s`` and ``yaw_rad`` among its ``state_names``.
    max_rudder_rad : float
        The steering machine's limit; the ``a2`` fit uses rudder angles of ``fractions``
        of it on both sides.
    fractions : sequence of float
        Fractions of ``max_rudder_rad`` for the steady-turn fit.

    Returns
    -------
    DesignModel
    """
    try:
        return _design_model(plant, max_rudder_rad, fractions)
    except SeapilotError:
        raise
    except (np.linalg.LinAlgError, ZeroDivisionError, ValueError) as exc:
        raise ConfigError("vessel.model", f"the {getattr(plant, 'name', 'ship')} plant has no "
                                          f"autopilot design model ({one_line(str(exc))}): "
                                          f"its linearisation about the straight course is "
                                          f"singular or its yaw rate does not answer the "
                                          f"rudder; its particulars: {_particulars(plant)}"
                          ) from None


def _particulars(plant) -> str:
    """The plant's scalar parameters, ``name = value`` (what a user checks first)."""
    try:
        items = plant.parameters().items()
    except Exception:  # noqa: BLE001 - a user's plant: the message must not fail too
        return "(parameters() failed)"
    text = [f"{k} = {v:.6g}" for k, v in items
            if isinstance(v, int | float) and not isinstance(v, bool)]
    return ", ".join(text) or "(none given by parameters())"


def _design_model(plant, max_rudder_rad: float, fractions) -> DesignModel:
    a, b, x0 = linearise(plant)
    names, heading, dynamic = _rows(plant)
    rows = [names[i] for i in dynamic]
    c = np.zeros(len(dynamic))
    c[rows.index("yaw_rate_rad_s")] = 1.0
    a_inv_b = np.linalg.solve(a, b)
    gain = float(-c @ a_inv_b)
    t_s = float(c @ np.linalg.solve(a, a_inv_b) / gain)

    t1 = t2 = t3 = math.nan
    if "sway_speed_m_s" in rows:
        iv, ir = rows.index("sway_speed_m_s"), rows.index("yaw_rate_rad_s")
        a2x2 = a[np.ix_([iv, ir], [iv, ir])]
        b2 = b[[iv, ir]]
        det = float(np.linalg.det(a2x2))
        numerator0 = float(a2x2[1, 0] * b2[0] - a2x2[0, 0] * b2[1])
        # 1 + (T1 + T2) s + T1 T2 s^2 = det(sI - A) / det(A)
        t_sum, t_prod = -float(np.trace(a2x2)) / det, 1.0 / det
        disc = math.sqrt(max(t_sum * t_sum - 4.0 * t_prod, 0.0))
        t1, t2 = 0.5 * (t_sum + disc), 0.5 * (t_sum - disc)
        t3 = float(b2[1]) / numerator0

    # a4: yaw acceleration per unit yaw moment, exact for loads that enter linearly.
    load = 1e6
    x = np.repeat(x0[:, None], 2, axis=1)
    d = _excitation(plant, 2)
    if plant.n_excitation == 1:
        d[1] = load
    else:
        d[-1, 1] = load
    f = np.asarray(plant.derivative(x, np.zeros(2), d))
    a4 = float((f[names.index("yaw_rate_rad_s"), 1] - f[names.index("yaw_rate_rad_s"), 0])
               / load)

    a1, a3 = -1.0 / t_s, gain / t_s
    deltas, rates = [], []
    r_row = names.index("yaw_rate_rad_s")
    for sign in (1.0, -1.0):
        guess = None
        for fraction in sorted(fractions, reverse=True):
            delta = sign * fraction * max_rudder_rad
            x_ss = steady_turn(plant, delta, guess)
            guess = x_ss
            deltas.append(delta)
            rates.append(float(x_ss[r_row]))
    r = np.array(rates)
    rr = r * np.abs(r)
    a2 = float(-(rr @ (a1 * r + a3 * np.array(deltas))) / (rr @ rr))
    u_row = names.index("surge_speed_m_s") if "surge_speed_m_s" in names else None
    speed = float(x0[u_row]) if u_row is not None else float(plant.parameters().get(
        "speed_m_s", math.nan))
    return DesignModel(gain, t_s, t1, t2, t3, YawCoefficients(a1, a2, a3, a4), speed,
                       tuple(deltas), tuple(rates))
