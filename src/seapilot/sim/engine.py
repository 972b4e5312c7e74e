"""The simulation engine: one entry point, compiled for the built-ins, numpy as the oracle.

One step of length ``dt``:

1. the sensors are read and the estimator updated (when present), and the controller is
   sampled at the start of the step; its rudder command is held over the step
   (zero-order hold), as a digital autopilot would;
2. plant, rudder and controller states (the ASMC gain, the NDO's ``z``, an integrator,
   and the track when asked) are advanced together by the classical fourth-order
   Runge-Kutta method, with the wave excitation evaluated at ``t``, ``t + dt/2`` and
   ``t + dt`` from a series sampled at ``dt/2``;
3. the rudder's mechanical stop and the controller's bounds are applied.

:func:`simulate_batch` is the only entry point, for one run or many.  It chooses, in
:func:`engine_path` and nowhere else, between the compiled loop of
:mod:`seapilot.sim.fastengine` (every built-in component) and the vectorised numpy loop of
this module (any component that follows :mod:`seapilot.protocols`; also the test oracle
the compiled loop is checked against).  Both accumulate the metrics of every run and
keep the time series only of the runs asked for, so memory does not grow with the number
of runs.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Iterator, Sequence
from contextvars import ContextVar
from types import SimpleNamespace

import numpy as np

from ..control.reference import Reference
from ..errors import ConfigError, SeapilotWarning, SimulationError
from . import fastengine
from .metrics import (
    TABLE2_ROWS,
    max_heading_deviation_deg,
    metrics_from_signals,
    rate_limit_fraction,
    track_metrics,
)
from .results import (
    ENVIRONMENT_SIGNALS,
    GUIDANCE_SIGNALS,
    SENSING_SIGNALS,
    SIGNALS,
    TRACK_SIGNALS,
    BatchResult,
    SimulationResult,
    recorded_signal_names,
)

__all__ = ["MAX_YAW_RATE_RAD_S", "PurePythonWarning", "ColdStartWarning", "COLD_START_RUN_STEPS",
           "numpy_until_compiled", "engine_path", "record_indices", "simulate_batch",
           "Reference", "BatchResult", "SimulationResult", "SIGNALS", "SENSING_SIGNALS",
           "TRACK_SIGNALS"]

MAX_YAW_RATE_RAD_S = 1.0
"""Runaway bound on the yaw rate, rad/s (57 deg/s).

A ship's yaw rate is limited by its rudder and its damping: the paper's vessel turns at
about 4 deg/s with full rudder, and no displacement ship turns at tens of degrees per
second.  A run beyond this bound has left the region where the manoeuvring model means
anything (a disturbance or a gain far out of range), so :func:`simulate_batch` stops it
with a :class:`~seapilot.errors.SimulationError` instead of returning numbers that look
like results.
"""


class PurePythonWarning(SeapilotWarning):
    """A component without a compiled form: the batch runs on the slower numpy path (one
    ``seapilot: note:`` line on the command line)."""


class ColdStartWarning(SeapilotWarning):
    """A batch ran on the numpy path because its compiled loops are not cached yet and
    compiling them would take longer than the batch (:func:`numpy_until_compiled`)."""


COLD_START_RUN_STEPS = 2_000_000
"""Run-steps (runs times steps) of numpy-path work a process under
:func:`numpy_until_compiled` spends on batches whose loops are not compiled yet, before it
compiles them: about 8 s of the numpy path on one core, against 5-30 s to compile."""

_COLD_START: ContextVar[list[int] | None] = ContextVar("seapilot_cold_start", default=None)


@contextlib.contextmanager
def numpy_until_compiled(budget_run_steps: int = COLD_START_RUN_STEPS) -> Iterator[None]:
    """Within the block, a batch whose compiled loops are neither in memory nor in the
    disk cache runs on the numpy path (a :class:`ColdStartWarning` says so), until the
    block has spent ``budget_run_steps`` of such work; later batches compile.

    The command line runs every command in this block: a first run of a small job (the
    paper's ``reproduce``, 720,000 run-steps) answers in seconds instead of compiling,
    and a large or long one (a campaign, a tuning) still compiles, once.  The two paths
    agree within 1e-12 relative (tests/test_core.py), so the written results, at eight
    significant digits, are the same; ``seapilot cache --warm`` compiles ahead.
    """
    token = _COLD_START.set([int(budget_run_steps)])
    try:
        yield
    finally:
        _COLD_START.reset(token)


def _cold_start(run_steps: int, batch_args, environment, guidance=None) -> bool:
    """Whether this batch takes the numpy path because its loops are not compiled yet."""
    budget = _COLD_START.get()
    if budget is None or run_steps > budget[0]:
        return False
    if fastengine.ready(*batch_args, environment=environment, guidance=guidance):
        return False
    budget[0] -= run_steps
    return True


def engine_path(plants, steerings, controllers, observer=None, environment=None,
                guidance=None) -> str:
    """``"compiled"`` if every component has a compiled form, else ``"reference"``.

    This is the one place where the engine is chosen.  An environment (wind, current) is
    compiled when it is a :class:`~seapilot.sea.environment.RealisedEnvironment` of the
    built-in wind and current.

    Examples
    --------
    >>> from seapilot.io.scenario import load_scenario
    >>> s = load_scenario("liu2019")
    >>> engine_path([s.plant()], [s.steering_machine()], [s.controller("lqr")])
    'compiled'
    """
    parts = [*plants, *steerings, *controllers] + [c for c in (observer, environment, guidance)
                                                   if c is not None]
    # Each distinct component once: a batch's runs usually share theirs.
    distinct = {id(c): c for c in parts}.values()
    return "compiled" if all(fastengine.is_compiled(c) for c in distinct) else "reference"


def _per_run(value, n_runs: int, name: str) -> list:
    if isinstance(value, Sequence) and not isinstance(value, str):
        if len(value) != n_runs:
            raise ValueError(f"{name}: need one per run ({n_runs}), got {len(value)}")
        return list(value)
    return [value] * n_runs


def record_indices(record, n_runs: int) -> np.ndarray:
    """Indices of the runs whose series ``record`` keeps (see :func:`simulate_batch`).

    Raises
    ------
    ConfigError
        Naming ``record`` and what is allowed.

    Examples
    --------
    >>> record_indices(2, 5).tolist(), record_indices([4, 1], 5).tolist()
    ([0, 1], [1, 4])
    """
    if isinstance(record, str):
        if record == "all":
            return np.arange(n_runs)
        if record == "none":
            return np.arange(0)
        raise ConfigError("record", f"must be 'all', 'none', a count or run indices, "
                                    f"got {record!r}")
    if isinstance(record, int | np.integer):
        if record < 0:
            raise ConfigError("record", f"a count must be >= 0, got {record}")
        return np.arange(min(int(record), n_runs))
    idx = np.unique(np.asarray(record, dtype=np.int64))
    if idx.size and (idx[0] < 0 or idx[-1] >= n_runs):
        raise ConfigError("record", f"run indices must lie in [0, {n_runs}), "
                                    f"got {idx.tolist()}")
    return idx


def _excitation_table(excitation) -> np.ndarray:
    e = np.asarray(excitation, dtype=float)
    if e.ndim == 1:
        e = e[None, None, :]
    elif e.ndim == 2:
        e = e[:, None, :]
    elif e.ndim != 3:
        raise ValueError("excitation must have shape (n_rows, n_samples) or "
                         "(n_rows, n_dof, n_samples)")
    if e.shape[1] not in (1, 3):
        raise ValueError(f"excitation must have 1 (yaw) or 3 (sway, roll, yaw) rows per run, "
                         f"got {e.shape[1]}")
    return np.ascontiguousarray(e)


@np.errstate(over="ignore", invalid="ignore")  # a diverging run is reported, not warned
def simulate_batch(
    plant,
    steering,
    controller,
    moments_Nm: np.ndarray,
    dt_s: float,
    n_steps: int,
    *,
    elevations_m: np.ndarray | None = None,
    reference: Reference | None = None,
    seeds: Sequence[int] | None = None,
    controller_sampling: str = "step",
    max_yaw_rate_rad_s: float = MAX_YAW_RATE_RAD_S,
    sensors=None,
    observer=None,
    record="all",
    track: bool = False,
    wave_rows: Sequence[int] | None = None,
    initial_state: np.ndarray | None = None,
    on_divergence: str = "raise",
    path: str = "auto",
    environment=None,
    guidance=None,
) -> BatchResult:
    """Integrate a batch of closed-loop runs (one run is a batch of one).

    Parameters
    ----------
    plant, steering, controller : component or sequence of components
        A :class:`~seapilot.protocols.Plant`, :class:`~seapilot.protocols.SteeringGear`
        and :class:`~seapilot.protocols.Controller`; one for every run, or one per run
        (runs may differ in speed, gains, controller).
    moments_Nm : ndarray, shape (n_rows, n_samples) or (n_rows, n_dof, n_samples)
        Wave excitation sampled every ``dt/2`` (``n_samples >= 2 n_steps + 1``): a yaw
        moment, or sway force, roll moment and yaw moment stacked (``n_dof = 3``) for a
        plant excited in sway and roll.  The recorded ``wave_moment_Nm`` is the yaw row.
    dt_s : float
        RK4 step.
    n_steps : int
        Number of steps.
    elevations_m : ndarray, shape (n_rows, n_samples), optional
        Wave elevation on the same grid, recorded for plots.
    reference : Reference, optional
        Desired heading, shared by all runs; default course keeping at 0.
    seeds : sequence of int, optional
        Seed of each run, kept in the result and named in errors.
    controller_sampling : {"step", "stage"}
        ``"step"`` (default): the command is computed once per step and held (a digital
        autopilot); ``"stage"``: recomputed at every RK4 stage (a continuous controller).
    max_yaw_rate_rad_s : float
        Runaway bound (default :data:`MAX_YAW_RATE_RAD_S`).
    sensors : SensorErrors, optional
        Compass and gyro errors of each run (:class:`~seapilot.control.sensors.SensorErrors`); the
        controller then sees measured ``(r, psi)``, sampled once per step.
    observer : Estimator, optional
        A state observer (:class:`~seapilot.control.sensors.WaveFilter`) between the sensors and
        the controller, updated once per step; the controller sees its estimate.
    record : {"all", "none"}, int or sequence of int
        Runs whose time series are kept: all, none, the first ``n``, or these indices.
        The metrics of every run are kept whatever this says.
    track : bool
        Also integrate the horizontal track (``north_m``, ``east_m``) from the plant's
        body velocities and heading.
    wave_rows : sequence of int, optional
        Row of ``moments_Nm`` of each run (default run ``i`` uses row ``i``); runs of
        different controllers in one sea share a row (common random numbers).
    initial_state : ndarray, shape (n_plant_states,), optional
        Plant state of every run at ``t = 0`` (e.g. an initial heel for a roll decay);
        default the plant's ``initial_state``.
    on_divergence : {"raise", "nan"}
        A run whose state stops being finite or whose yaw rate exceeds the bound raises
        :class:`~seapilot.errors.SimulationError`, or gets NaN metrics.
    path : {"auto", "compiled", "reference"}
        ``"auto"`` chooses by :func:`engine_path`; the others force a path (the compiled
        one needs built-in components).
    environment : EnvironmentLoad, optional
        State-dependent loads and drift (wind and current,
        :class:`~seapilot.sea.environment.RealisedEnvironment`), one realisation per row of
        ``moments_Nm`` (taken with ``wave_rows`` like the waves).  Its loads are added to
        the excitation at every stage (``N`` for a 1-DOF plant, ``Y, K, N`` for one
        excited in sway, roll and yaw; ``X`` is not applied), the plant's velocities being
        read as velocities through the water, and the current's drift is added to the
        track.  The compiled path takes a
        :class:`~seapilot.sea.environment.RealisedEnvironment` of the built-in wind and
        current; any other :class:`~seapilot.protocols.EnvironmentLoad` runs on the numpy
        path.
    guidance : LineOfSight, optional
        A guidance law on a route (:class:`~seapilot.control.guidance.LineOfSight`): it
        gives the heading reference of every step from the ship's position, course over
        ground and heading (``reference`` is then not used), the track is integrated, and
        the ship starts on the first leg's bearing (unless ``initial_state`` says
        otherwise).  The runs take the general compiled loop, not the lane loops; the
        metrics gain :data:`~seapilot.sim.metrics.TRACK_ROWS` and the series
        :data:`~seapilot.sim.results.GUIDANCE_SIGNALS`.

    With sensors or an observer the controller's own state (ASMC gain, NDO) is driven by
    the values the controller sees, held over the step; both need ``"step"`` sampling.

    Returns
    -------
    BatchResult
        ``metrics`` for every run, ``signals`` for the recorded ones.

    Raises
    ------
    SimulationError
        If a state becomes non-finite or the yaw rate exceeds ``max_yaw_rate_rad_s``
        (with ``on_divergence="raise"``); the message names the time, the state and the
        run's seed.

    Examples
    --------
    >>> from seapilot.io.scenario import load_scenario
    >>> s = load_scenario("liu2019")
    >>> n = 50
    >>> moments = np.full((2, 2 * n + 1), 2e5)  # two runs, constant 0.2 MN m
    >>> b = simulate_batch(s.plant(), s.steering_machine(), s.controller("smc"), moments,
    ...                    0.1, n)
    >>> b.signals["yaw_rad"].shape, b.metrics["yaw_deg"].shape
    ((2, 51), (2,))
    """
    table = _excitation_table(moments_Nm)
    if table.shape[-1] < 2 * n_steps + 1:
        raise ValueError("moments_Nm must hold 2 n_steps + 1 samples per run")
    rows = (np.arange(table.shape[0]) if wave_rows is None
            else np.asarray(wave_rows, dtype=np.int64).reshape(-1))
    if rows.size and (rows.min() < 0 or rows.max() >= table.shape[0]):
        raise ValueError("wave_rows must index rows of moments_Nm")
    n_runs = rows.size
    if controller_sampling not in ("step", "stage"):
        raise ValueError("controller_sampling must be 'step' or 'stage', "
                         f"got {controller_sampling!r}")
    if (sensors is not None or observer is not None) and controller_sampling == "stage":
        raise ValueError("sensors and observers need controller_sampling = 'step'")
    if on_divergence not in ("raise", "nan"):
        raise ValueError(f"on_divergence must be 'raise' or 'nan', got {on_divergence!r}")
    if path not in ("auto", "compiled", "reference"):
        raise ValueError(f"path must be 'auto', 'compiled' or 'reference', got {path!r}")
    seeds = tuple(int(s) for s in seeds) if seeds is not None else tuple(range(n_runs))
    if len(seeds) != n_runs:
        raise ValueError(f"seeds: need one per run ({n_runs}), got {len(seeds)}")
    plants = _per_run(plant, n_runs, "plant")
    steerings = _per_run(steering, n_runs, "steering")
    controllers = _per_run(controller, n_runs, "controller")
    if reference is None:
        reference = Reference.constant(0.0, n_steps)
    for con in {id(c): c for c in controllers}.values():
        con.check_step(dt_s)
    keep = record_indices(record, n_runs)
    if guidance is not None:
        track = True
        if initial_state is None:
            initial_state = _guided_start(plants[0], guidance)
    if initial_state is not None:
        initial_state = np.asarray(initial_state, dtype=float).reshape(-1)
        for p in {id(p): p for p in plants}.values():
            if initial_state.size != len(p.state_names):
                raise ValueError(f"initial_state: need {len(p.state_names)} values "
                                 f"({', '.join(p.state_names)}), got {initial_state.size}")
    chosen = (engine_path(plants, steerings, controllers, observer, environment, guidance)
              if path == "auto" else path)
    if environment is not None:
        if environment.n_runs != table.shape[0]:
            raise ValueError(f"environment: need one realisation per row of moments_Nm "
                             f"({table.shape[0]}), got {environment.n_runs}")
        if path == "compiled" and not fastengine.is_compiled(environment):
            raise ValueError(f"path='compiled' takes a RealisedEnvironment of the built-in "
                             f"wind and current, got {type(environment).__name__}; use "
                             f"'auto' or 'reference'")
        if chosen == "compiled" and environment.wind_speed_m_s.shape[-1] < 2 * n_steps + 1:
            raise ValueError("environment: its wind speed must hold 2 n_steps + 1 samples "
                             "per run")
    args = (plants, steerings, controllers, table, rows, dt_s, n_steps, reference,
            controller_sampling, max_yaw_rate_rad_s, sensors, observer, keep, track,
            initial_state)
    if chosen == "compiled" and path == "auto" and _cold_start(n_runs * n_steps, args,
                                                               environment, guidance):
        warnings.warn("the compiled loops of this batch are not cached yet: it runs on the "
                      "numpy path, which is quicker than compiling for a batch this small "
                      "(the same results within 1e-12; `seapilot cache --warm` compiles "
                      "them once)", ColdStartWarning, stacklevel=2)
        chosen = "cold"
    if chosen == "compiled":
        try:
            metrics, status, signals = fastengine.integrate(*args, environment, guidance)
        except fastengine.KernelCompileError as exc:
            if path != "auto":
                raise
            warnings.warn(f"a component's kernel spec does not compile ({exc}): running on "
                          "the numpy path (slower)", PurePythonWarning, stacklevel=2)
            chosen = "fallback"
    if chosen != "compiled":
        if path == "auto" and chosen == "reference":
            slow = [type(c).__name__ for c in (*plants, *steerings, *controllers, observer,
                                               environment, guidance)
                    if c is not None and not fastengine.is_compiled(c)]
            warnings.warn(f"{', '.join(sorted(set(slow)))} has no compiled form: running "
                          "on the numpy path (slower)", PurePythonWarning, stacklevel=3)
        metrics, status, signals = _integrate_reference(*args, on_divergence == "raise",
                                                        environment, guidance)
    failed = np.flatnonzero(status["step"] > 0)
    if failed.size and on_divergence == "raise":
        _raise_failure(status, failed, seeds, dt_s, max_yaw_rate_rad_s, plants, controllers)
    for key in metrics:
        metrics[key][failed] = np.nan
    if elevations_m is not None:
        elev = np.atleast_2d(np.asarray(elevations_m, dtype=float))
        signals["wave_elevation_m"] = np.array(elev[rows[keep], 0:2 * n_steps + 1:2])
    names = {c.name for c in controllers}
    return BatchResult(
        time_s=np.arange(n_steps + 1) * dt_s,
        seeds=seeds,
        controller=names.pop() if len(names) == 1 else "mixed",
        signals=signals,
        dt_s=dt_s,
        metrics=metrics,
        recorded=tuple(int(i) for i in keep),
    )


def _guided_start(plant, guidance) -> np.ndarray:
    """The plant's initial state turned onto the route's first leg."""
    x0 = np.array(plant.initial_state(1)[:, 0], dtype=float)
    if "yaw_rad" not in plant.state_names:
        raise ValueError(f"guidance: the plant {type(plant).__name__} has no yaw_rad state "
                         f"to start on the route")
    x0[list(plant.state_names).index("yaw_rad")] = guidance.initial_heading_rad
    return x0


def _raise_failure(status, failed, seeds, dt_s, bound, plants, controllers) -> None:
    i = failed[np.argmin(status["step"][failed])]
    t = status["step"][i] * dt_s
    if status["state"][i] < 0:
        value = status["value"][i]
        raise SimulationError(
            f"simulation ran away at t = {t:.2f} s (seed {seeds[i]}): state "
            f"yaw_rate_rad_s = {value:.3g} rad/s exceeds the bound "
            f"{bound:g} rad/s ({np.degrees(bound):.0f} deg/s)")
    names = (*plants[i].state_names, "rudder_rad", *controllers[i].state_names,
             "north_m", "east_m")
    raise SimulationError(f"simulation diverged at t = {t:.2f} s (seed {seeds[i]}): state "
                          f"{names[status['state'][i]]} is not finite")


def _integrate_reference(plants, steerings, controllers, table, rows, dt_s, n_steps, reference,
                         sampling, bound, sensors, observer, keep, track, x0, stop_at_failure,
                         environment=None, guidance=None):
    """The numpy path: one vectorised loop per distinct set of components."""
    n_runs = rows.size
    groups: dict[tuple[int, int, int], list[int]] = {}
    for i in range(n_runs):
        groups.setdefault((id(plants[i]), id(steerings[i]), id(controllers[i])), []).append(i)
    metrics = {key: np.full(n_runs, np.nan) for key, _, _ in TABLE2_ROWS}
    status = {"step": np.zeros(n_runs, np.int64), "state": np.zeros(n_runs, np.int64),
              "value": np.zeros(n_runs)}
    keep_set = set(keep.tolist())
    pieces: dict[int, dict[str, np.ndarray]] = {}
    for members in groups.values():
        idx = np.asarray(members)
        i0 = members[0]
        group_sensors = None
        if sensors is not None:
            group_sensors = type(sensors)(sensors.heading_rad[idx], sensors.yaw_rate_rad_s[idx])
        signals, step, state, value = _reference_loop(
            plants[i0], steerings[i0], controllers[i0], table[rows[idx]], dt_s, n_steps,
            reference, sampling, bound, group_sensors, observer, track, x0, stop_at_failure,
            environment.take(rows[idx]) if environment is not None else None, guidance)
        status["step"][idx], status["state"][idx], status["value"][idx] = step, state, value
        values = metrics_from_signals(signals, dt_s)
        record = SimpleNamespace(dt_s=dt_s, **signals)
        values["max_heading_deviation_deg"] = max_heading_deviation_deg(record)
        max_rate = steerings[i0].parameters().get("max_rate_rad_s", math.nan)
        values["rate_limit_fraction"] = rate_limit_fraction(record, max_rate)
        if guidance is not None:
            values.update(track_metrics(signals["cross_track_error_m"]))
        for key, v in values.items():
            if key not in metrics:
                metrics[key] = np.full(n_runs, np.nan)
            metrics[key][idx] = v
        for j, i in enumerate(members):
            if i in keep_set:
                pieces[i] = {k: v[j] for k, v in signals.items()}
    out = ({name: np.stack([pieces[i][name] for i in keep]) for name in pieces[keep[0]]}
           if keep.size else {})
    return metrics, status, out


def _reference_loop(plant, steering, controller, table, dt_s, n_steps, reference, sampling,
                    bound, sensors, observer, track, x0=None, stop_at_failure=False,
                    environment=None, guidance=None):
    """Integrate runs sharing one set of components; series of all of them."""
    n_runs = table.shape[0]
    # Sample-major (n_samples, n_dof, n_runs) so that each sample is the plant's (n_dof, n_runs).
    samples = np.ascontiguousarray(table.transpose(2, 1, 0))
    yaw_moments = table[:, -1, :]
    if plant.n_excitation == 1:
        samples = samples[:, -1, :]
    per_stage = sampling == "stage"
    sensing = sensors is not None or observer is not None
    hold_rate = steering.holds_rate_over_step

    x0 = (plant.initial_state(n_runs) if x0 is None
          else np.repeat(np.asarray(x0, dtype=float)[:, None], n_runs, axis=1))
    nx = x0.shape[0]
    nc = len(controller.state_names)
    parts = [x0, np.zeros((1, n_runs)), controller.initial_state(n_runs)]
    if track:
        parts.append(np.zeros((2, n_runs)))
    y = np.vstack(parts)

    def rhs(y, d, delta_c, rate, psi_d, r_d, a_d, seen, j):
        x, delta, c = y[:nx], y[nx], y[nx + 1:nx + 1 + nc]
        if environment is not None:
            # Wind depends on the state: evaluated at every stage, added to the waves.
            u, v = plant.velocity(x)
            _, f_y, f_k, f_n = environment.loads(u, v, plant.yaw_rate(x), plant.heading(x), j)
            if plant.n_excitation == 1:
                d = d + f_n
            elif np.ndim(d) == 2 and np.shape(d)[0] == 3:
                d = d + np.stack([f_y, f_k, f_n])
            else:  # a yaw-only wave moment on a plant excited in sway, roll and yaw
                d = np.stack([f_y, f_k, (d[-1] if np.ndim(d) == 2 else d) + f_n])
        if per_stage:
            delta_c = controller.command(plant.yaw_rate(x), plant.heading(x), delta, c,
                                         psi_d, r_d, a_d)[0]
        ddelta = rate if hold_rate else steering.rate(delta, delta_c, dt_s)
        out = [plant.derivative(x, delta, d), ddelta[None, :]]
        if nc:
            r_c, psi_c = seen if seen is not None else (plant.yaw_rate(x), plant.heading(x))
            out.append(controller.state_derivative(r_c, psi_c, delta, c, psi_d, r_d))
        if track:
            u, v = plant.velocity(x)
            psi = plant.heading(x)
            cos, sin = np.cos(psi), np.sin(psi)
            drift = ((environment.current_north_m_s, environment.current_east_m_s)
                     if environment is not None else (0.0, 0.0))
            out.append(np.stack([u * cos - v * sin + drift[0], u * sin + v * cos + drift[1]]))
        return np.concatenate(out)

    names = recorded_signal_names([plant], [controller], sensing, observer, track)
    if environment is not None:
        names += [s.name for s in ENVIRONMENT_SIGNALS]
    if guidance is not None:
        names += [s.name for s in GUIDANCE_SIGNALS]
        guide = _Guide(guidance, dt_s, n_runs, environment)
    rec = {name: np.full((n_steps + 1, n_runs), np.nan) for name in names}
    step = np.zeros(n_runs, np.int64)
    state = np.zeros(n_runs, np.int64)
    value = np.zeros(n_runs)
    half = 0.5 * dt_s
    seen, previous_delta = None, None
    estimate = observer.initial_state(n_runs) if observer is not None else None
    for k in range(n_steps + 1):
        x = y[:nx]
        r, psi, delta = plant.yaw_rate(x), plant.heading(x), y[nx]
        psi_d, r_d, a_d = (reference.heading_rad[k], reference.rate_rad_s[k],
                           reference.acceleration_rad_s2[k])
        if guidance is not None:
            psi_d, r_d, a_d = guide.step(plant, x, y[nx + 1 + nc], y[nx + 2 + nc], rec, k)
        r_c, psi_c = r, psi
        if sensing:
            r_c, psi_c = sensors.measure(k, r, psi) if sensors is not None else (r, psi)
            rec["measured_yaw_rad"][k] = psi_c
            rec["measured_yaw_rate_rad_s"][k] = r_c
            if observer is not None:
                if k > 0:
                    estimate = observer.predict(estimate, 0.5 * (previous_delta + delta))
                estimate = observer.correct(estimate, r_c, psi_c)
                r_c, psi_c = observer.low_frequency(estimate)
                for name, v in observer.record(estimate).items():
                    rec[name][k] = v
            rec["controller_yaw_rad"][k] = psi_c
            rec["controller_yaw_rate_rad_s"][k] = r_c
            seen = (r_c, psi_c)
            previous_delta = delta.copy()
        if nc:
            y[nx + 1:nx + 1 + nc] = controller.update(y[nx + 1:nx + 1 + nc], r_c, psi_c, psi_d)
        delta_c, internals = controller.command(r_c, psi_c, delta, y[nx + 1:nx + 1 + nc],
                                                psi_d, r_d, a_d)
        rec["yaw_rad"][k] = psi
        rec["yaw_rate_rad_s"][k] = r
        rec["rudder_rad"][k] = delta
        rec["rudder_command_rad"][k] = delta_c
        rec["wave_moment_Nm"][k] = yaw_moments[:, 2 * k]
        rec["heading_reference_rad"][k] = psi_d
        for name, v in (*internals.items(), *plant.record(x).items()):
            rec[name][k] = v
        if environment is not None:
            u, v = plant.velocity(x)
            _, f_y, f_k, f_n = environment.loads(u, v, r, psi, 2 * k)
            rec["wind_sway_force_N"][k] = f_y
            rec["wind_roll_moment_Nm"][k] = f_k
            rec["wind_yaw_moment_Nm"][k] = f_n
        if track:
            rec["north_m"][k] = y[nx + 1 + nc]
            rec["east_m"][k] = y[nx + 2 + nc]
        if k == n_steps:
            break
        rate = steering.rate(delta, delta_c, dt_s) if hold_rate else None
        d0, dm, d1 = samples[2 * k], samples[2 * k + 1], samples[2 * k + 2]
        k1 = rhs(y, d0, delta_c, rate, psi_d, r_d, a_d, seen, 2 * k)
        k2 = rhs(y + half * k1, dm, delta_c, rate, psi_d, r_d, a_d, seen, 2 * k + 1)
        k3 = rhs(y + half * k2, dm, delta_c, rate, psi_d, r_d, a_d, seen, 2 * k + 1)
        k4 = rhs(y + dt_s * k3, d1, delta_c, rate, psi_d, r_d, a_d, seen, 2 * k + 2)
        y = y + (dt_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        y[nx] = steering.stop(y[nx])
        if nc:
            y[nx + 1:nx + 1 + nc] = controller.project(y[nx + 1:nx + 1 + nc])
        finite = np.isfinite(y)
        r_next = np.abs(plant.yaw_rate(y[:nx]))
        bad = (~finite.all(axis=0) | (r_next > bound)) & (step == 0)
        if bad.any():
            for j in np.flatnonzero(bad):
                step[j] = k + 1
                if finite[:, j].all():
                    state[j], value[j] = -1, r_next[j]
                else:
                    state[j] = int(np.flatnonzero(~finite[:, j])[0])
            if stop_at_failure:
                break
            # Runs are independent: a failed run is parked at rest, the others go on.
            y[:, bad] = 0.0
    for j in np.flatnonzero(step):
        for name in rec:
            rec[name][step[j]:, j] = np.nan
    signals = {name: rec[name].T.copy() for name in rec}
    return signals, step, state, value


class _Guide:
    """The guidance stage of the numpy path: :func:`~seapilot.control.guidance.guidance_step`
    for each run, on plain floats (the equations the compiled loop runs)."""

    def __init__(self, guidance, dt_s, n_runs, environment):
        from ..control.guidance import guidance_step

        self.spec = guidance.kernel_spec(dt_s)
        self.step_function = guidance_step
        self.dt_s = dt_s
        self.state = np.tile(np.array(self.spec.initial_state, dtype=float), (n_runs, 1))
        self.drift = ((environment.current_north_m_s, environment.current_east_m_s)
                      if environment is not None else (0.0, 0.0))

    def step(self, plant, x, north, east, rec, k):
        """``(psi_d, r_d, a_d)`` of every run at step ``k``; the guidance signals into
        ``rec``."""
        u, v = plant.velocity(x)
        psi = plant.heading(x)
        cos, sin = np.cos(psi), np.sin(psi)
        v_n = u * cos - v * sin + self.drift[0]
        v_e = u * sin + v * cos + self.drift[1]
        n_runs = psi.shape[0]
        out = np.empty((6, n_runs))
        chi = np.empty(n_runs)
        spec, (n0, e0) = self.spec, self.spec.start_m
        for j in range(n_runs):
            chi[j] = math.atan2(float(v_e[j]), float(v_n[j]))
            out[:, j] = self.step_function(
                spec.law, spec.parameters, spec.route, n0 + float(north[j]),
                e0 + float(east[j]), chi[j], float(psi[j]), self.state[j], self.dt_s)
        rec["cross_track_error_m"][k] = out[3]
        rec["along_track_m"][k] = out[4]
        rec["leg"][k] = out[5]
        rec["course_over_ground_rad"][k] = chi
        return out[0], out[1], out[2]
