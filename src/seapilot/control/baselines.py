"""Classical baseline autopilots: PID by pole placement and LQR, both on a Nomoto model.

The design model is the first-order Nomoto model ``T r' + r = K delta`` identified from
the vessel's eq. (6) coefficients by linearisation about ``r = 0`` (the quadratic damping
``a2 r|r|`` has zero slope there): ``r' = a1 r + a3 delta`` gives

    T = -1 / a1,      K = -a3 / a1

(``K < 0``: positive rudder turns to port, as in eq. 4).
:func:`seapilot.studies.manoeuvres.nomoto_step_fit` fits ``K, T`` to a simulated rudder step of
the full nonlinear plant instead; for small steps it agrees with the linearisation, for
large ones it shows the effect of ``a2``.

Both controllers share the structure

    delta_c = delta_ff - kp e - kd (r - r_d) - ki z,     z' = e,     e = psi - psi_d,

with the Nomoto feed-forward ``delta_ff = (T a_d + r_d) / K`` of the reference model's
rate and acceleration, and the same anti-windup: the integrator is frozen while the rudder
rests on its stop and the error would drive it further (conditional integration), and
``|ki z|`` is kept below the rudder limit (:meth:`project`).  They differ in where the
gains come from:

* :class:`PID`: pole placement, closed-loop characteristic polynomial
  ``(s^2 + 2 zeta w_n s + w_n^2)(s + p)`` with ``p = integral_ratio * w_n``;
* :class:`LQR`: the continuous algebraic Riccati equation on ``[z, e, r - r_d]`` with
  diagonal weights (``scipy.linalg.solve_continuous_are``).

Units are SI and radians; gains act on radians (``kp`` rad/rad, ``kd`` s, ``ki`` 1/s).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, fields
from typing import NamedTuple

import numpy as np
from numba.extending import register_jitable
from scipy.linalg import solve_continuous_are

from ..angles import heading_error
from ..bounds import Range, check_ranges
from ..errors import ParameterError
from ..kernels import ControllerKernel, no_update
from ..models.vessel import YawCoefficients
from ..protocols import Signal

__all__ = ["nomoto_from_coefficients", "nomoto_feedforward",
           "integral_autopilot_command", "integral_state_rate", "PID", "LQR"]
# Beyond 10 rad/s (or 10x) the pole placement asks for gains no rudder can follow and the
# arithmetic overflows; the bounds keep designs physical and finite.  Only the ratios of
# the LQR weights matter; 1e-6..1e6 keeps the Riccati equation well conditioned.
BASELINE_GAIN_RANGES: dict[str, dict[str, Range]] = {
    "pid": {
        "natural_frequency_rad_s": Range(0.0, 10.0, low_open=True, unit="rad/s",
                                         doc="w_n of the dominant closed-loop pair"),
        "damping": Range(0.0, 10.0, low_open=True, doc="zeta of the dominant pair"),
        "integral_ratio": Range(0.0, 10.0, low_open=True,
                                doc="Third pole at -integral_ratio * w_n (integral action)"),
    },
    "lqr": {
        "heading_weight": Range(1e-6, 1e6, unit="1/rad^2", doc="q_e, weight of the heading error"),
        "rate_weight": Range(0.0, 1e6, unit="s^2/rad^2", doc="q_r, weight of the rate error"),
        "integral_weight": Range(0.0, 1e6, unit="1/(rad^2 s^2)",
                                 doc="q_z, weight of the heading-error integral"),
        "rudder_weight": Range(1e-6, 1e6, unit="1/rad^2", doc="r_u, weight of the rudder"),
    },
}
"""Allowed range, unit and meaning of the PID and LQR gains (see
:data:`seapilot.control.controllers.GAIN_RANGES`)."""


def nomoto_from_coefficients(design: YawCoefficients) -> tuple[float, float]:
    """Nomoto gain ``K`` (1/s) and time constant ``T`` (s) from linearising eq. (6).

    Examples
    --------
    >>> from seapilot.models.vessel import YawModel
    >>> k, t = nomoto_from_coefficients(YawModel().coefficients)
    >>> round(k, 4), round(t, 3)
    (-0.2156, 3.232)
    """
    # An unstable ship (a1 > 0, T < 0, e.g. the library's tanker) has a Nomoto model too;
    # the pole placement and the LQR stabilise it.  Only a1 = 0 (no time constant) has none.
    if not (math.isfinite(design.a1) and design.a1 != 0):
        raise ParameterError("YawCoefficients", "a1",
                             f"must be finite and non-zero for a Nomoto model, got "
                             f"{design.a1:.6g} 1/s", "!= 0 1/s")
    return -design.a3 / design.a1, -1.0 / design.a1


@register_jitable
def nomoto_feedforward(r_d, a_d, gain_k: float, time_constant_s: float):
    """Rudder that makes the Nomoto model follow ``r_d, a_d``: ``(T a_d + r_d) / K``."""
    return (time_constant_s * a_d + r_d) / gain_k


def integral_autopilot_command(e, r, r_d, a_d, z, kp, kd, ki, gain_k, time_constant_s):
    """``delta_c = delta_ff - kp e - kd (r - r_d) - ki z`` (floats or arrays; compiles)."""
    return (nomoto_feedforward(r_d, a_d, gain_k, time_constant_s) - kp * e - kd * (r - r_d)
            - ki * z)


def integral_state_rate(e, delta, ki, rudder_limit_rad):
    """``z' = e``, frozen while the rudder is on its stop and ``e`` pushes it further.

    The integrator's push on the rudder is ``-ki e``; integration stops when that push
    drives the rudder into the stop (conditional integration).
    """
    at_stop = np.abs(delta) >= rudder_limit_rad * (1.0 - 1e-9)
    winding = at_stop & (np.sign(-ki * e) == np.sign(delta))
    return e * (1.0 - winding)


class IntegralParameters(NamedTuple):
    """The gains of :class:`PID` and :class:`LQR` as their kernels read them."""

    kp: float
    kd: float
    ki: float
    nomoto_gain_1_s: float
    nomoto_time_constant_s: float
    rudder_limit_rad: float


def integral_kernel_command(q, r, psi, delta, c, psi_d, r_d, a_d):
    """:meth:`PID.command`: ``(delta_c, nan, nan, nan)``."""
    dc = integral_autopilot_command(heading_error(psi, psi_d), r, r_d, a_d, c[0], q.kp, q.kd,
                                    q.ki, q.nomoto_gain_1_s, q.nomoto_time_constant_s)
    return dc, math.nan, math.nan, math.nan


def integral_kernel_state_rate(q, r, psi, delta, c, psi_d, r_d, out):
    """:meth:`PID.state_derivative`."""
    out[0] = integral_state_rate(heading_error(psi, psi_d), delta, q.ki, q.rudder_limit_rad)


def integral_kernel_project(q, c):
    """:meth:`PID.project`."""
    if q.ki != 0.0:
        bound = q.rudder_limit_rad / abs(q.ki)
        c[0] = min(max(c[0], -bound), bound)


@dataclass(frozen=True)
class _IntegralAutopilot:
    """PID structure and anti-windup shared by :class:`PID` and :class:`LQR`."""

    design: YawCoefficients
    rudder_limit_rad: float = math.radians(25.0)

    name = "base"
    label = "base"
    state_names: tuple[str, ...] = field(default=("heading_integral_rad_s",), init=False,
                                         repr=False)
    signals: tuple[Signal, ...] = field(default=(), init=False, repr=False)

    def __post_init__(self) -> None:
        Range(0.0, math.pi / 2, low_open=True, unit="rad").check(
            type(self).__name__, "rudder_limit_rad", self.rudder_limit_rad)
        gain_k, t_s = nomoto_from_coefficients(self.design)
        object.__setattr__(self, "_nomoto", (gain_k, t_s))
        kp, kd, ki = self._design_gains(gain_k, t_s)
        object.__setattr__(self, "_gains", (float(kp), float(kd), float(ki)))

    def _design_gains(self, gain_k: float, t_s: float):  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def nomoto(self) -> tuple[float, float]:
        """Design model ``(K, T)``."""
        return self._nomoto

    @property
    def gains(self) -> tuple[float, float, float]:
        """``(kp, kd, ki)`` acting on radians."""
        return self._gains

    def closed_loop_poles(self) -> np.ndarray:
        """Poles of the linear Nomoto model under the feedback (for checks and docs)."""
        gain_k, t_s = self._nomoto
        kp, kd, ki = self._gains
        return np.roots([t_s, 1.0 + gain_k * kd, gain_k * kp, gain_k * ki])

    def parameters(self) -> dict[str, float]:
        """Design parameters, the resulting gains and the Nomoto design model."""
        out = {f.name: getattr(self, f.name) for f in fields(self)
               if f.init and f.name != "design"}
        kp, kd, ki = self._gains
        gain_k, t_s = self._nomoto
        return {**out, "kp": kp, "kd": kd, "ki": ki, "nomoto_gain_1_s": gain_k,
                "nomoto_time_constant_s": t_s}

    def check_step(self, dt_s: float) -> None:
        """Nothing to check: the integrator is slow at any sensible step."""

    def update(self, state, r, psi, psi_d):
        """No discrete state: the integrator is integrated."""
        return state

    def initial_state(self, n_runs: int) -> np.ndarray:
        """Integral of the heading error at ``t = 0`` (zero), shape ``(1, n_runs)``."""
        return np.zeros((1, n_runs))

    def command(self, r, psi, delta, state, psi_d, r_d, a_d):
        """Rudder command at the start of a step (no internal signal to record)."""
        kp, kd, ki = self._gains
        e = heading_error(psi, psi_d)
        dc = integral_autopilot_command(e, r, r_d, a_d, state[0], kp, kd, ki, *self._nomoto)
        return dc, {}

    def state_derivative(self, r, psi, delta, state, psi_d, r_d):
        """``z' = e`` with conditional integration (:func:`integral_state_rate`)."""
        e = heading_error(psi, psi_d)
        return integral_state_rate(e, delta, self._gains[2], self.rudder_limit_rad)[None, :]

    def project(self, state):
        """Keep ``|ki z|`` within the rudder limit."""
        ki = abs(self._gains[2])
        if ki == 0:
            return state
        bound = self.rudder_limit_rad / ki
        return np.clip(state, -bound, bound)

    def _kernel_spec(self) -> ControllerKernel:
        """The compiled form (:mod:`seapilot.kernels`) of PID and LQR (each declares it, so
        that a subclass of either runs on the numpy path unless it declares its own)."""
        kp, kd, ki = self._gains
        gain_k, t_s = self._nomoto
        q = IntegralParameters(kp, kd, ki, float(gain_k), float(t_s),
                               float(self.rudder_limit_rad))
        return ControllerKernel(integral_kernel_command, integral_kernel_state_rate,
                                integral_kernel_project, no_update, q, (0.0,))


@dataclass(frozen=True)
class PID(_IntegralAutopilot):
    """PID heading autopilot by pole placement on the Nomoto model.

    Parameters
    ----------
    design : YawCoefficients
        Design model (its linearisation gives ``K, T``).
    rudder_limit_rad : float
        Rudder angle at which the rudder counts as saturated, for the anti-windup (the
        scenario passes the steering machine's limit less its dead band, since the servo
        stops within the dead band of a saturated command).
    natural_frequency_rad_s : float
        ``w_n`` of the dominant closed-loop pair, rad/s; ``0 < w_n <= 10``.
    damping : float
        ``zeta`` of the dominant pair, dimensionless; ``0 < zeta <= 10``.
    integral_ratio : float
        Third pole at ``-integral_ratio * w_n`` (slow integral action), dimensionless;
        ``0 < integral_ratio <= 10``.

    A gain outside its range (:data:`BASELINE_GAIN_RANGES`) raises
    :class:`~seapilot.errors.ParameterError` naming it.

    Examples
    --------
    >>> from seapilot.models.vessel import YawModel
    >>> pid = PID(YawModel().coefficients, natural_frequency_rad_s=0.2, damping=0.9)
    >>> sorted(np.round(pid.closed_loop_poles().real, 3).tolist())
    [-0.18, -0.18, -0.02]
    """

    natural_frequency_rad_s: float = 0.2
    damping: float = 0.9
    integral_ratio: float = 0.1
    name = "pid"
    label = "PID"

    def __post_init__(self) -> None:
        check_ranges(self, BASELINE_GAIN_RANGES["pid"])
        super().__post_init__()

    kernel_spec = _IntegralAutopilot._kernel_spec

    def _design_gains(self, gain_k: float, t_s: float):
        wn, zeta = self.natural_frequency_rad_s, self.damping
        p = self.integral_ratio * wn
        # Match T s^3 + (1 + K kd) s^2 + K kp s + K ki to T (s^2 + 2 zeta wn s + wn^2)(s + p).
        kd = (t_s * (2 * zeta * wn + p) - 1.0) / gain_k
        kp = t_s * (wn**2 + 2 * zeta * wn * p) / gain_k
        ki = t_s * wn**2 * p / gain_k
        return kp, kd, ki


@dataclass(frozen=True)
class LQR(_IntegralAutopilot):
    """LQR heading autopilot with integral action on the linearised (Nomoto) model.

    State ``x = [z, e, r - r_d]`` with ``z' = e``, ``e' = r - r_d`` and
    ``(r - r_d)' = -(r - r_d) / T + (K / T) delta_fb``; cost
    ``int q_z z^2 + q_e e^2 + q_r (r - r_d)^2 + r_u delta_fb^2 dt`` (radians and seconds),
    ``delta_fb = -[ki, kp, kd] x``.

    Parameters
    ----------
    design : YawCoefficients
        Design model.
    rudder_limit_rad : float
        Rudder limit for the anti-windup.
    heading_weight : float
        ``q_e``, 1/rad^2; ``1e-6 <= q_e <= 1e6``.
    rate_weight : float
        ``q_r``, s^2/rad^2; ``0 <= q_r <= 1e6``.
    integral_weight : float
        ``q_z``, 1/(rad^2 s^2); ``0 <= q_z <= 1e6``.
    rudder_weight : float
        ``r_u``, 1/rad^2; ``1e-6 <= r_u <= 1e6``.

    Weights outside their ranges raise :class:`~seapilot.errors.ParameterError`; weights
    whose Riccati equation has no solution raise it for ``heading_weight``.

    Examples
    --------
    >>> from seapilot.models.vessel import YawModel
    >>> lqr = LQR(YawModel().coefficients)
    >>> bool(np.all(lqr.closed_loop_poles().real < 0))
    True
    """

    heading_weight: float = 1.0
    rate_weight: float = 10.0
    integral_weight: float = 0.001
    rudder_weight: float = 3.0
    name = "lqr"
    label = "LQR"

    def __post_init__(self) -> None:
        check_ranges(self, BASELINE_GAIN_RANGES["lqr"])
        super().__post_init__()

    kernel_spec = _IntegralAutopilot._kernel_spec

    def _design_gains(self, gain_k: float, t_s: float):
        a = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0 / t_s]])
        b = np.array([[0.0], [0.0], [gain_k / t_s]])
        # Without a weight on z, (A, Q^1/2) loses detectability of z; a tiny weight keeps the
        # ARE solvable (and a subnormal one, 1e-300, would break scipy's balancing).
        q = np.diag([max(self.integral_weight, 1e-12), self.heading_weight,
                     self.rate_weight])
        try:
            with warnings.catch_warnings(), np.errstate(all="ignore"):
                # A failed solve is reported below; its numpy warnings would be noise.
                warnings.simplefilter("ignore", RuntimeWarning)
                p = solve_continuous_are(a, b, q, np.array([[self.rudder_weight]]))
            if not np.all(np.isfinite(p)):
                raise ValueError("non-finite solution")
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise ParameterError("LQR", "heading_weight", f"these weights have no finite LQR "
                                                          f"solution ({exc})") from None
        ki, kp, kd = (b.T @ p / self.rudder_weight)[0]
        return kp, kd, ki
