"""Fixed-step RK4 engine over plant, steering machine and controller states.

One step of length ``dt``:

1. the controller is sampled at the start of the step and its rudder command is held
   (zero-order hold), as a digital autopilot would;
2. plant, rudder and controller states (the ASMC gain, the NDO's ``z``) are advanced
   together by the classical fourth-order Runge-Kutta method, with the wave moment
   evaluated at ``t``, ``t + dt/2`` and ``t + dt`` from a series sampled at ``dt/2``;
3. the rudder's mechanical stop and the controller's bounds are applied.

The engine is vectorised over runs: every state is an array with one entry per run, so a
batch of seeds costs little more than one run.  :func:`simulate_batch` is the only
integrator; a single run is a batch of one.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import SimulationError
from .steering import SteeringMachine, rudder_rate, rudder_stop

SIGNALS = (
    ("yaw_rad", "heading psi"),
    ("yaw_rate_rad_s", "yaw rate r"),
    ("rudder_rad", "rudder angle delta"),
    ("rudder_command_rad", "commanded rudder angle delta_c"),
    ("wave_moment_Nm", "wave yaw moment d"),
    ("wave_elevation_m", "wave elevation at the ship"),
    ("sliding_variable", "sliding variable s (rad/s)"),
    ("adaptive_gain", "ASMC gain eta_hat (rad/s^2)"),
    ("disturbance_estimate_Nm", "NDO estimate d_hat"),
    ("heading_reference_rad", "desired heading psi_d"),
)
"""Recorded signals: name and meaning.  Units are in the names."""

MAX_YAW_RATE_RAD_S = 1.0
"""Runaway bound on the yaw rate, rad/s (57 deg/s).

A ship's yaw rate is limited by its rudder and its damping: the paper's vessel turns at
about 4 deg/s with full rudder, and no displacement ship turns at tens of degrees per
second.  A run beyond this bound has left the region where the manoeuvring model means
anything (a disturbance or a gain far out of range), so :func:`simulate_batch` stops it
with a :class:`~seapilot.errors.SimulationError` instead of returning numbers that look
like results.
"""

SENSING_SIGNALS = (
    ("measured_yaw_rad", "compass reading"),
    ("measured_yaw_rate_rad_s", "rate gyro reading"),
    ("controller_yaw_rad", "heading the controller sees (measured or estimated)"),
    ("controller_yaw_rate_rad_s", "yaw rate the controller sees"),
    ("wave_heading_estimate_rad", "wave filter's wave-frequency heading psi_w"),
)
"""Signals recorded in addition when sensors or an observer are in the loop."""


@dataclass(frozen=True)
class Reference:
    """Desired heading, rate and acceleration sampled at the step times.

    Arrays of shape ``(n_steps + 1,)``.  Course keeping is the all-zero reference.
    """

    heading_rad: np.ndarray
    rate_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray

    @classmethod
    def constant(cls, heading_rad: float, n_steps: int) -> Reference:
        """A fixed desired heading."""
        return cls(np.full(n_steps + 1, float(heading_rad)), np.zeros(n_steps + 1),
                   np.zeros(n_steps + 1))


@dataclass
class BatchResult:
    """Time series of a batch of runs of one controller.

    Attributes
    ----------
    time_s : ndarray, shape (n_time,)
        Sample times ``k dt``.
    seeds : tuple of int
        Wave seed of each run.
    controller : str
        Controller name (``"smc_ndo"``, ``"asmc"``, ``"smc"``).
    signals : dict of str to ndarray, shape (n_runs, n_time)
        Recorded signals (see :data:`SIGNALS`); a signal a controller lacks is NaN.
    dt_s : float
        Step.
    meta : dict
        Free-form provenance (``{"scenario": "liu2019"}``).

    Examples
    --------
    >>> from seapilot import load_scenario, simulate_scenario
    >>> s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 5, "seeds": 2})
    >>> b = simulate_scenario(s, ["smc"])["smc"]
    >>> b.n_runs, b.yaw_rad.shape, b.run(1).seed
    (2, (2, 51), 1)
    """

    time_s: np.ndarray
    seeds: tuple[int, ...]
    controller: str
    signals: dict[str, np.ndarray]
    dt_s: float
    meta: dict = field(default_factory=dict)

    def __getattr__(self, name: str):
        signals = self.__dict__.get("signals", {})
        if name in signals:
            return signals[name]
        raise AttributeError(name)

    @property
    def n_runs(self) -> int:
        """Number of runs."""
        return len(self.seeds)

    def run(self, i: int) -> SimulationResult:
        """The ``i``-th run as a :class:`SimulationResult`.

        Parameters
        ----------
        i : int
            Index of the run (not its seed).
        """
        return SimulationResult(
            time_s=self.time_s,
            seed=self.seeds[i],
            controller=self.controller,
            signals={k: v[i] for k, v in self.signals.items()},
            dt_s=self.dt_s,
            meta=dict(self.meta),
        )

    def to_pandas(self):
        """Long-format ``pandas.DataFrame``: one row per run and time sample."""
        import pandas as pd

        frames = [self.run(i).to_pandas().assign(seed=s) for i, s in enumerate(self.seeds)]
        return pd.concat(frames, ignore_index=True)


@dataclass
class SimulationResult:
    """Time series of one run (the fields of :class:`BatchResult`, 1-D arrays).

    Attributes
    ----------
    time_s : ndarray
        Sample times ``k dt``.
    seed : int
        Wave seed.
    controller : str
        Controller name.
    signals : dict of str to ndarray
        Recorded signals (see :data:`SIGNALS`), also readable as attributes.
    dt_s : float
        Step.
    meta : dict
        Free-form provenance.

    Examples
    --------
    >>> r = SimulationResult(np.arange(3) * 0.1, 3, "smc", {"yaw_rad": np.zeros(3)}, 0.1)
    >>> r.yaw_rad.shape, list(r.to_pandas(degrees=True).columns)
    ((3,), ['controller', 'time_s', 'yaw_deg'])
    """

    time_s: np.ndarray
    seed: int
    controller: str
    signals: dict[str, np.ndarray]
    dt_s: float
    meta: dict = field(default_factory=dict)

    def __getattr__(self, name: str):
        signals = self.__dict__.get("signals", {})
        if name in signals:
            return signals[name]
        raise AttributeError(name)

    def to_pandas(self, degrees: bool = False):
        """A ``pandas.DataFrame`` with a column per signal.

        Parameters
        ----------
        degrees : bool
            Give angles in degrees (columns renamed ``*_deg``, ``*_deg_s``) for tables
            and plots; SI radians otherwise.
        """
        import pandas as pd

        data = {"time_s": self.time_s}
        for name, values in self.signals.items():
            if degrees and "_rad" in name:
                data[name.replace("_rad", "_deg")] = np.degrees(values)
            else:
                data[name] = values
        frame = pd.DataFrame(data)
        frame.insert(0, "controller", self.controller)
        return frame


@np.errstate(over="ignore", invalid="ignore")  # a diverging run is reported, not warned
def simulate_batch(
    plant,
    steering: SteeringMachine,
    controller,
    moments_Nm: np.ndarray,
    dt_s: float,
    n_steps: int,
    *,
    elevations_m: np.ndarray | None = None,
    reference: Reference | None = None,
    seeds: tuple[int, ...] | None = None,
    controller_sampling: str = "step",
    max_yaw_rate_rad_s: float = MAX_YAW_RATE_RAD_S,
    sensors=None,
    observer=None,
) -> BatchResult:
    """Integrate a batch of closed-loop runs.

    Parameters
    ----------
    plant : object
        Plant with ``initial_state``, ``derivative(x, delta, d)``, ``yaw_rate(x)`` and
        ``heading(x)`` (e.g. :class:`~seapilot.vessel.YawModel`).
    steering : SteeringMachine
        Steering machine.
    controller : object
        A controller from :mod:`seapilot.controllers`.
    moments_Nm : ndarray, shape (n_runs, 2 n_steps + 1) or (n_runs, n_dof, 2 n_steps + 1)
        Wave yaw moment sampled every ``dt/2``; or, for a plant excited in several degrees
        of freedom (e.g. :class:`~seapilot.fourdof.FourDofModel`: sway, roll, yaw), the
        stacked excitation, handed to the plant as ``d`` of shape ``(n_dof, n_runs)``.  The
        recorded ``wave_moment_Nm`` is then row ``plant.yaw_excitation_index``.
    dt_s : float
        RK4 step.
    n_steps : int
        Number of steps.
    elevations_m : ndarray, optional
        Wave elevation on the same grid, recorded for plots.
    reference : Reference, optional
        Desired heading; default course keeping at 0.
    seeds : tuple of int, optional
        Seeds of the runs, kept in the result.
    controller_sampling : {"step", "stage"}
        ``"step"`` (default): the command is computed once per step and held (a digital
        autopilot); ``"stage"``: recomputed at every RK4 stage (a continuous controller).
    max_yaw_rate_rad_s : float
        Runaway bound (default :data:`MAX_YAW_RATE_RAD_S`): a run whose ``|r|`` exceeds
        it stops the batch.
    sensors : SensorErrors, optional
        Compass and gyro errors (:class:`~seapilot.sensors.SensorErrors`); the controller
        then sees measured ``(r, psi)``, sampled once per step.  Default: perfect sensors.
    observer : object, optional
        A state observer (:class:`~seapilot.sensors.WaveFilter`) between the sensors and
        the controller, updated once per step; the controller sees its estimate.

    With sensors or an observer the controller's own state (ASMC gain, NDO) is driven by
    the values the controller sees, held over the step; both need ``"step"`` sampling.

    Returns
    -------
    BatchResult

    Raises
    ------
    SimulationError
        If a state becomes non-finite or the yaw rate exceeds ``max_yaw_rate_rad_s``;
        the message names the time, the state and the run's seed.

    Examples
    --------
    >>> from seapilot.scenario import load_scenario
    >>> s = load_scenario("liu2019")
    >>> n = 50
    >>> moments = np.full((2, 2 * n + 1), 2e5)  # two runs, constant 0.2 MN m
    >>> b = simulate_batch(s.plant(), s.steering_machine(), s.controller("smc"), moments,
    ...                    0.1, n)
    >>> b.signals["yaw_rad"].shape
    (2, 51)
    """
    moments = np.atleast_2d(np.asarray(moments_Nm, dtype=float))
    n_runs = moments.shape[0]
    if moments.shape[-1] < 2 * n_steps + 1:
        raise ValueError("moments_Nm must hold 2 n_steps + 1 samples per run")
    if moments.ndim == 3:
        # Sample-major (n_samples, n_dof, n_runs) so each sample is the plant's (n_dof, n_runs).
        yaw_row = getattr(plant, "yaw_excitation_index", -1)
        yaw_moments = moments[:, yaw_row, :]
        moments = np.ascontiguousarray(moments.transpose(2, 1, 0))
    elif moments.ndim == 2:
        yaw_moments = moments
        moments = moments.T
    else:
        raise ValueError("moments_Nm must have shape (n_runs, n_samples) or "
                         "(n_runs, n_dof, n_samples)")
    extra_signals = tuple(getattr(plant, "extra_signals", ()))
    if reference is None:
        reference = Reference.constant(0.0, n_steps)
    if hasattr(controller, "check_step"):
        controller.check_step(dt_s)
    max_angle, max_rate = steering.max_angle_rad, steering.max_rate_rad_s
    dead_band, t_c = steering.dead_band_rad, steering.effective_time_constant(dt_s)
    hold_rate = steering.holds_rate_over_step
    if controller_sampling not in ("step", "stage"):
        raise ValueError("controller_sampling must be 'step' or 'stage', "
                         f"got {controller_sampling!r}")
    per_stage = controller_sampling == "stage"
    sensing = sensors is not None or observer is not None
    if sensing and per_stage:
        raise ValueError("sensors and observers need controller_sampling = 'step'")

    x0 = plant.initial_state(n_runs)
    nx = x0.shape[0]
    y = np.vstack([x0, np.zeros((1, n_runs)), controller.initial_state(n_runs)])

    def rhs(y, d, delta_c, rate, psi_d, r_d, a_d, seen=None):
        x, delta, c = y[:nx], y[nx], y[nx + 1:]
        if per_stage:
            delta_c = controller.command(plant.yaw_rate(x), plant.heading(x), delta, c,
                                         psi_d, r_d, a_d)[0]
        ddelta = rate if hold_rate else rudder_rate(delta, delta_c, max_angle, max_rate,
                                                    dead_band, t_c)
        parts = [plant.derivative(x, delta, d), ddelta[None, :]]
        if c.shape[0]:
            r_c, psi_c = seen if seen is not None else (plant.yaw_rate(x), plant.heading(x))
            parts.append(controller.state_derivative(r_c, psi_c, delta, c, psi_d, r_d))
        return np.concatenate(parts)

    rec = {name: np.full((n_steps + 1, n_runs), np.nan) for name, _ in SIGNALS}
    for name, _ in extra_signals:
        rec[name] = np.full((n_steps + 1, n_runs), np.nan)
    if sensing:
        for name, _ in SENSING_SIGNALS:
            rec[name] = np.full((n_steps + 1, n_runs), np.nan)
    half = 0.5 * dt_s
    seen, previous_delta = None, None
    estimate = observer.initial_state(n_runs) if observer is not None else None
    for k in range(n_steps + 1):
        x = y[:nx]
        r, psi, delta = plant.yaw_rate(x), plant.heading(x), y[nx]
        psi_d, r_d, a_d = (reference.heading_rad[k], reference.rate_rad_s[k],
                           reference.acceleration_rad_s2[k])
        if sensing:
            r_m, psi_m = sensors.measure(k, r, psi) if sensors is not None else (r, psi)
            rec["measured_yaw_rad"][k] = psi_m
            rec["measured_yaw_rate_rad_s"][k] = r_m
            if observer is not None:
                if k > 0:
                    estimate = observer.predict(estimate, 0.5 * (previous_delta + delta))
                estimate = observer.correct(estimate, r_m, psi_m)
                r_m, psi_m = observer.low_frequency(estimate)
                rec["wave_heading_estimate_rad"][k] = observer.wave_heading(estimate)
            rec["controller_yaw_rad"][k] = psi_m
            rec["controller_yaw_rate_rad_s"][k] = r_m
            seen = (r_m, psi_m)
            previous_delta = delta.copy()
            delta_c, internals = controller.command(r_m, psi_m, delta, y[nx + 1:], psi_d, r_d,
                                                    a_d)
        else:
            delta_c, internals = controller.command(r, psi, delta, y[nx + 1:], psi_d, r_d, a_d)
        rec["yaw_rad"][k] = psi
        rec["yaw_rate_rad_s"][k] = r
        rec["rudder_rad"][k] = delta
        rec["rudder_command_rad"][k] = delta_c
        rec["wave_moment_Nm"][k] = yaw_moments[:, 2 * k]
        for name, row in extra_signals:
            rec[name][k] = x[row]
        rec["heading_reference_rad"][k] = psi_d
        if elevations_m is not None:
            rec["wave_elevation_m"][k] = elevations_m[:, 2 * k]
        rec["sliding_variable"][k] = internals["s"]
        if "eta_hat" in internals:
            rec["adaptive_gain"][k] = internals["eta_hat"]
        if "d_hat" in internals:
            rec["disturbance_estimate_Nm"][k] = internals["d_hat"]
        if k == n_steps:
            break
        rate = (rudder_rate(delta, delta_c, max_angle, max_rate, dead_band, t_c)
                if hold_rate else None)
        d0, dm, d1 = moments[2 * k], moments[2 * k + 1], moments[2 * k + 2]
        k1 = rhs(y, d0, delta_c, rate, psi_d, r_d, a_d, seen)
        k2 = rhs(y + half * k1, dm, delta_c, rate, psi_d, r_d, a_d, seen)
        k3 = rhs(y + half * k2, dm, delta_c, rate, psi_d, r_d, a_d, seen)
        k4 = rhs(y + dt_s * k3, d1, delta_c, rate, psi_d, r_d, a_d, seen)
        y = y + (dt_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        y[nx] = rudder_stop(y[nx], max_angle)
        if y.shape[0] > nx + 1:
            y[nx + 1:] = controller.project(y[nx + 1:])
        if not np.isfinite(y).all():
            bad = int(np.flatnonzero(~np.isfinite(y).all(axis=1))[0])
            names = (*plant.state_names, "rudder_rad", *controller.state_names)
            raise SimulationError(
                f"simulation diverged at t = {(k + 1) * dt_s:.2f} s: state {names[bad]} "
                "is not finite"
            )
        r_next = np.abs(plant.yaw_rate(y[:nx]))
        if (r_next > max_yaw_rate_rad_s).any():
            run = int(np.argmax(r_next))
            seed = f" (seed {seeds[run]})" if seeds is not None else ""
            raise SimulationError(
                f"simulation ran away at t = {(k + 1) * dt_s:.2f} s{seed}: state "
                f"yaw_rate_rad_s = {r_next[run]:.3g} rad/s exceeds the bound "
                f"{max_yaw_rate_rad_s:g} rad/s ({np.degrees(max_yaw_rate_rad_s):.0f} deg/s)"
            )

    signals = {name: rec[name].T.copy() for name in rec}
    return BatchResult(
        time_s=np.arange(n_steps + 1) * dt_s,
        seeds=tuple(seeds) if seeds is not None else tuple(range(n_runs)),
        controller=controller.name,
        signals=signals,
        dt_s=dt_s,
    )
