"""The gain structure of pypilot's basic pilot, as a seapilot controller (``pypilot``).

pypilot (https://pypilot.org, GPL-3.0) is free autopilot software for small boats.  This
module is written from its public documentation only, not from its code:

* the *pypilot user manual*, "Gains adjustment" and its "Explanation" (pypilot.org/doc,
  mirrored in the repository ``jeanMarc13/pypilot_doc``, ``pypilot/docs/index.en.md``)
  names the terms of the basic pilot's "enhanced PID filter": P on the heading error, I on
  its accumulation, D on the rate of turn (the gyros), DD on the rate of the rate of turn,
  PR on the square root of the heading error and FF on the change of the heading command;
  and it gives the units: "a P gain of 0.003 means to move the rudder at 0.3% of its
  maximum speed for each degree of heading error", "a D gain of 0.06 means the rudder would
  be commanded to move 6% of the maximum speed for each degree per second the boat is
  yawing", "the other gains are computed similarly";
* the same manual's screenshots of the gains dialog and the web gain page (the values and
  their slider positions) and the *pypilot workbook* (``pypilot/workbook``, "Parameters":
  the gains are the ``ap.pilot.*`` values of the pilot ``ap.pilot = basic``) give the
  settings' names and ranges; the manual's "pypilot Client" section gives the way to set
  one (``pypilot_client NAME=VALUE``).

The law.  With the heading error ``e = psi - psi_d`` in degrees (wrapped to +-180), the yaw
rate ``r`` in deg/s, its rate ``r'`` in deg/s^2 and the heading command's rate ``r_d`` in
deg/s, the motor command, a fraction of the drive's full speed, is

    u = sat( P e + PR sgn(e) sqrt(|e|) + D r + DD r' - FF r_d ),   sat = clip to [-1, 1]

and the rudder command moves at ``u`` times the steering machine's full rate:

    delta_c' = -sgn(a3) * u * max_rate,   |delta_c| <= rudder limit.

Decisions where the documents are silent, each taken once here:

* **The mapping to a rudder angle.**  pypilot's output is a speed of the rudder drive, not
  a rudder angle (the manual's units above; the basic pilot needs no rudder feedback).  So
  the controller integrates it: its state ``delta_c`` is the rudder angle its drive has
  reached, moving at ``u`` times the full speed of the scenario's steering machine
  (``[steering] max_rate_deg_s``, the drive's "maximum speed"; the factory receives it as
  ``rudder_rate_rad_s``), held within the rudder limit (the drive's end of travel), and
  seapilot's steering machine follows that angle.  A gain therefore acts one integration
  lower than its name: P is integral action on the rudder angle, D proportional, DD
  derivative (why the manual says most of the correction should come from D).  Gains tuned
  here hold for a drive of that full speed; the manual's rule for another drive (a drive
  twice as slow needs the gains doubled) carries them over: scale every gain by
  ``simulated rate / real rate``.
* **Signs.**  pypilot's gains are not negative (its sliders start at 0), and seapilot's
  convention is ``e = psi - psi_d`` with psi to starboard.  A positive ``u`` steers to port
  (it reduces a positive error, damps a starboard yaw rate); the direction of the rudder
  that does so is the sign of the design model's rudder coefficient ``a3`` (``a3 < 0``:
  positive rudder turns to port, eq. 4), as a real installation's motor direction is wired
  once.  FF is subtracted: a command turning to starboard (``r_d > 0``) asks for starboard
  rudder motion.
* **PR's square root.**  The manual says "square root of heading error"; the term must
  steer back from either side, so it is the signed root ``sgn(e) sqrt(|e|)`` (an odd
  function, continuous, with an unbounded slope at ``e = 0``), of the error in degrees.
* **DD's rate of the rate of turn.**  No document says how pypilot differentiates the
  gyro's rate; here it is a first-order filtered derivative, ``r' ~ (r - r_f) / tau`` with
  ``r_f' = (r - r_f) / tau`` and ``tau = dd_filter_s`` (seapilot's own parameter, not a
  pypilot setting).  On a steady yaw acceleration it converges to that acceleration.
* **FF's "change in heading command"** is the rate of seapilot's reference model, ``r_d``
  in deg/s.
* **D's rate of turn** is the measured yaw rate itself (not its error), as the manual says:
  during a course change FF balances it.
* **I is left out** (the issue names five terms; the manual: "most users can use a value
  of 0"); the exported settings set ``ap.pilot.basic.I`` to 0.
* **Not modelled**: pypilot's motor bursts (``servo.period``), its minimum speed
  (``servo.speed.min``) and slew limits; seapilot's steering machine (dead band, time
  constant, rate limit) is the drive.
* **The ranges** (:data:`PYPILOT_GAIN_RANGES`).  The documentation states no bounds; the
  upper bounds are the ends of the sliders as the manual's screenshots show them (each
  value over its slider's fraction: P 0.0027 at about 9 %, PR 0.0048 at 23 %, D 0.062 at
  25 %, DD 0.0532 at 21 %, FF 0.333 at 13 %), rounded: P <= 0.03, PR <= 0.02, D <= 0.25,
  DD <= 0.25, FF <= 3, all >= 0.  They are read off pictures, to about 10 %; ``seapilot
  tune`` searches well inside them (:data:`PYPILOT_TUNE_BOUNDS`), so that a tuned gain can
  be set on a real pypilot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..angles import heading_error
from ..bounds import RK4_REAL_STABILITY, Range, check_ranges
from ..errors import ParameterError
from ..fastmath import clip
from ..kernels import ControllerKernel, no_update
from ..models.vessel import YawCoefficients
from ..protocols import Signal

__all__ = ["PYPILOT_GAIN_RANGES", "PYPILOT_TUNE_BOUNDS", "PYPILOT_GAINS", "DEG_PER_RAD",
           "pypilot_motor_command", "PypilotBasic", "pypilot_settings", "pypilot_export"]

DEG_PER_RAD = 180.0 / math.pi
"""pypilot's gains act on degrees; seapilot's signals are radians."""

PYPILOT_GAINS = ("P", "PR", "D", "DD", "FF")
"""The modelled gains of the basic pilot, in pypilot's names (``ap.pilot.basic.NAME``)."""

PYPILOT_GAIN_RANGES: dict[str, Range] = {
    "P": Range(0.0, 0.03, unit="1/deg",
               doc="Motor speed (fraction of full) per degree of heading error"),
    "PR": Range(0.0, 0.02, unit="1/sqrt(deg)",
                doc="Motor speed per square root of a degree of heading error (signed)"),
    "D": Range(0.0, 0.25, unit="s/deg", doc="Motor speed per deg/s of yaw rate"),
    "DD": Range(0.0, 0.25, unit="s^2/deg", doc="Motor speed per deg/s^2 of yaw acceleration"),
    "FF": Range(0.0, 3.0, unit="s/deg", doc="Motor speed per deg/s of heading-command rate"),
    "dd_filter_s": Range(0.0, 100.0, low_open=True, unit="s",
                         doc="Time constant of the filtered derivative behind DD "
                             "(seapilot's own; dd_filter_s > dt_s / 2.785)"),
}
"""Allowed range, unit and meaning of each gain (the module docstring says where the bounds
come from); :class:`PypilotBasic` checks them."""

PYPILOT_TUNE_BOUNDS: dict[str, tuple[float, float, str]] = {
    "P": (1e-4, 0.025, "log"), "PR": (1e-4, 0.015, "log"), "D": (1e-3, 0.2, "log"),
    "DD": (1e-3, 0.2, "log")}
"""What ``seapilot tune`` searches: inside :data:`PYPILOT_GAIN_RANGES`, so that a tuned gain
is within the real sliders whatever the 10 % of reading them off the screenshots.  FF is
not searched: tune's cost is course keeping, where FF has no effect (the manual: "for
holding heading it has no effect"); it keeps the scenario's value."""


def pypilot_motor_command(e_rad, r, r_dot, r_d, p, pr, d, dd, ff):
    """The motor command ``u`` in [-1, 1], a fraction of full speed (floats or arrays;
    compiles): ``sat(P e + PR sgn(e) sqrt|e| + D r + DD r' - FF r_d)`` in degrees."""
    e = DEG_PER_RAD * e_rad
    u = (p * e + pr * np.sign(e) * np.sqrt(np.abs(e)) + d * DEG_PER_RAD * r
         + dd * DEG_PER_RAD * r_dot - ff * DEG_PER_RAD * r_d)
    return clip(u, -1.0, 1.0)


def filtered_rate(r, r_filtered, tau_s):
    """``(r - r_f) / tau``: the yaw acceleration the DD term sees (and ``r_f'``)."""
    return (r - r_filtered) / tau_s


class PypilotParameters(NamedTuple):
    """The gains of :class:`PypilotBasic` as its kernel reads them."""

    p: float
    pr: float
    d: float
    dd: float
    ff: float
    dd_filter_s: float
    rudder_speed_rad_s: float
    """``-sgn(a3)`` times the full rudder rate: the rudder rate of ``u = 1``, rad/s."""
    rudder_limit_rad: float


def pypilot_kernel_command(q, r, psi, delta, c, psi_d, r_d, a_d):
    """:meth:`PypilotBasic.command`: the drive's rudder angle ``c[0]`` (no signals)."""
    return c[0], math.nan, math.nan, math.nan


def pypilot_kernel_state_rate(q, r, psi, delta, c, psi_d, r_d, out):
    """:meth:`PypilotBasic.state_derivative`: ``[delta_c', r_f']``."""
    r_dot = filtered_rate(r, c[1], q.dd_filter_s)
    u = pypilot_motor_command(heading_error(psi, psi_d), r, r_dot, r_d, q.p, q.pr, q.d,
                              q.dd, q.ff)
    out[0] = q.rudder_speed_rad_s * u
    out[1] = r_dot


def pypilot_kernel_project(q, c):
    """:meth:`PypilotBasic.project`: the drive stops at the rudder limit."""
    c[0] = min(max(c[0], -q.rudder_limit_rad), q.rudder_limit_rad)


@dataclass(frozen=True)
class PypilotBasic:
    """pypilot's basic pilot: P, PR, D, DD and FF on a rudder drive's speed.

    Parameters
    ----------
    design : YawCoefficients
        Design model: only the sign of its rudder coefficient ``a3`` is used (which way
        the drive turns the ship); pypilot has no ship model.
    rudder_limit_rad : float
        The drive's end of travel, rad (the scenario: the steering limit less its dead
        band); ``0 < rudder_limit_rad <= pi/2``.
    rudder_rate_rad_s : float
        The drive's full speed, rad/s (the scenario: ``[steering] max_rate_deg_s``);
        ``0 < rudder_rate_rad_s <= 10``.
    P, PR, D, DD, FF : float
        pypilot's gains in its own units (module docstring): motor speed, as a fraction of
        full, per deg, per sqrt(deg), per deg/s, per deg/s^2 and per deg/s of the heading
        command's rate; ``0 <= P <= 0.03``, ``0 <= PR <= 0.02``, ``0 <= D <= 0.25``,
        ``0 <= DD <= 0.25``, ``0 <= FF <= 3``.  Defaults: the values of the gains dialog in
        the manual's screenshot (profile ``default``).
    dd_filter_s : float
        Time constant of the filtered derivative behind DD, s; ``0 < dd_filter_s <= 100``
        and ``dd_filter_s > dt_s / 2.785`` (RK4, :meth:`check_step`).

    A gain outside its range (:data:`PYPILOT_GAIN_RANGES`) raises
    :class:`~seapilot.errors.ParameterError` naming it (a scenario reports it on
    ``controllers.pypilot.NAME``).

    Examples
    --------
    >>> from seapilot.models.vessel import YawModel
    >>> pilot = PypilotBasic(YawModel().coefficients, P=0.003, D=0.062)
    >>> pilot.P, pilot.rudder_rate_rad_s == math.radians(15.0)
    (0.003, True)
    """

    design: YawCoefficients
    rudder_limit_rad: float = math.radians(25.0)
    rudder_rate_rad_s: float = math.radians(15.0)
    P: float = 0.0027
    PR: float = 0.0048
    D: float = 0.062
    DD: float = 0.0532
    FF: float = 0.333
    dd_filter_s: float = 0.5

    name = "pypilot"
    label = "pypilot"
    state_names: tuple[str, ...] = field(default=("drive_rudder_rad", "filtered_yaw_rate_rad_s"),
                                         init=False, repr=False)
    signals: tuple[Signal, ...] = field(default=(), init=False, repr=False)

    def __post_init__(self) -> None:
        check_ranges(self, PYPILOT_GAIN_RANGES)
        Range(0.0, math.pi / 2, low_open=True, unit="rad").check(
            "PypilotBasic", "rudder_limit_rad", self.rudder_limit_rad)
        Range(0.0, 10.0, low_open=True, unit="rad/s").check(
            "PypilotBasic", "rudder_rate_rad_s", self.rudder_rate_rad_s)
        a3 = self.design.a3
        if not (math.isfinite(a3) and a3 != 0.0):
            raise ParameterError("PypilotBasic", "a3", f"the design model's rudder coefficient "
                                                       f"must be finite and non-zero, got {a3}",
                                 "!= 0")

    @property
    def rudder_speed_rad_s(self) -> float:
        """The rudder rate of ``u = +1``, rad/s: ``-sgn(a3)`` times the full rate."""
        return -math.copysign(self.rudder_rate_rad_s, self.design.a3)

    def parameters(self) -> dict[str, float]:
        """The gains and the drive's limits."""
        return {"P": self.P, "PR": self.PR, "D": self.D, "DD": self.DD, "FF": self.FF,
                "dd_filter_s": self.dd_filter_s, "rudder_limit_rad": self.rudder_limit_rad,
                "rudder_rate_rad_s": self.rudder_rate_rad_s}

    def check_step(self, dt_s: float) -> None:
        """Reject a DD filter that RK4 cannot integrate stably at ``dt_s``."""
        if dt_s >= RK4_REAL_STABILITY * self.dd_filter_s:
            raise ParameterError(
                "PypilotBasic", "dd_filter_s",
                f"dt / dd_filter_s must be < {RK4_REAL_STABILITY:.3f} for a stable RK4 "
                f"filter, got {dt_s} / {self.dd_filter_s}",
                f"> {dt_s / RK4_REAL_STABILITY:.4g} s at dt = {dt_s:g} s")

    def motor_command(self, r, psi, state, psi_d, r_d):
        """The motor command ``u`` in [-1, 1] (:func:`pypilot_motor_command`)."""
        r_dot = filtered_rate(r, state[1], self.dd_filter_s)
        return pypilot_motor_command(heading_error(psi, psi_d), r, r_dot, r_d, self.P,
                                     self.PR, self.D, self.DD, self.FF)

    def update(self, state, r, psi, psi_d):
        """No discrete state."""
        return state

    def initial_state(self, n_runs: int) -> np.ndarray:
        """Rudder amidships and no filtered rate at ``t = 0``, shape ``(2, n_runs)``."""
        return np.zeros((2, n_runs))

    def command(self, r, psi, delta, state, psi_d, r_d, a_d):
        """The rudder command: the angle the drive has reached."""
        return state[0].copy(), {}

    def state_derivative(self, r, psi, delta, state, psi_d, r_d):
        """``[delta_c', r_f']``: the drive's rate and the DD filter's."""
        u = self.motor_command(r, psi, state, psi_d, r_d)
        return np.stack([self.rudder_speed_rad_s * u,
                         filtered_rate(r, state[1], self.dd_filter_s)])

    def project(self, state):
        """The drive stops at its end of travel."""
        out = state.copy()
        out[0] = np.clip(out[0], -self.rudder_limit_rad, self.rudder_limit_rad)
        return out

    def kernel_spec(self) -> ControllerKernel:
        """The compiled form (:mod:`seapilot.kernels`)."""
        q = PypilotParameters(float(self.P), float(self.PR), float(self.D), float(self.DD),
                              float(self.FF), float(self.dd_filter_s),
                              float(self.rudder_speed_rad_s), float(self.rudder_limit_rad))
        return ControllerKernel(pypilot_kernel_command, pypilot_kernel_state_rate,
                                pypilot_kernel_project, no_update, q, (0.0, 0.0))


def pypilot_settings(pilot: PypilotBasic) -> str:
    """The gains in the form pypilot's settings use: one ``ap.pilot.basic.NAME=VALUE`` a line.

    Each line is an argument of ``pypilot_client`` (the manual: ``pypilot_client
    ap.enabled=true`` sets a value); ``ap.pilot.basic.I`` is 0 (not modelled).  The
    comments say the drive speed they hold for and how to scale them for another.

    Examples
    --------
    >>> from seapilot.models.vessel import YawModel
    >>> text = pypilot_settings(PypilotBasic(YawModel().coefficients, P=0.004))
    >>> [line for line in text.splitlines() if not line.startswith("#")][:2]
    ['ap.pilot=basic', 'ap.pilot.basic.P=0.004']
    """
    rate_deg_s = math.degrees(pilot.rudder_rate_rad_s)
    limit_deg = math.degrees(pilot.rudder_limit_rad)
    hard_over_s = 2.0 * limit_deg / rate_deg_s
    lines = ["# pypilot basic pilot gains found by seapilot tune",
             f"# for a rudder drive of full speed {rate_deg_s:.4g} deg/s (hard over "
             f"{-limit_deg:.3g} to {limit_deg:.3g} deg in {hard_over_s:.3g} s);",
             "# for a drive of another full speed multiply every gain by "
             f"{rate_deg_s:.4g} / (its deg/s).",
             "# set each line with: pypilot_client LINE",
             "ap.pilot=basic"]
    # In the order of pypilot's web gain page; I is not modelled, so 0.
    values = {"P": pilot.P, "I": 0.0, "D": pilot.D, "DD": pilot.DD, "PR": pilot.PR,
              "FF": pilot.FF}
    lines += [f"ap.pilot.basic.{name}={value:.6g}" for name, value in values.items()]
    return "\n".join(lines) + "\n"


def pypilot_export(pilot: PypilotBasic) -> tuple[str, str]:
    """The registry entry's ``export``: ``("pypilot_settings.txt", pypilot_settings(pilot))``."""
    return "pypilot_settings.txt", pypilot_settings(pilot)
