"""The general compiled loop, assembled from the components' kernel specs.

One closed loop for any plant and controller that declares its compiled form
(:mod:`seapilot.kernels`): the plant's ``derivative`` and the controller's ``command``,
``state_rate``, ``project`` and ``update`` passed in as compiled functions, a block of runs
at a time (phase by phase, so that the processor overlaps their dependent chains).
numba specialises :func:`run` for each combination of functions the first time it meets
it, and :mod:`seapilot.jitcache` caches that specialisation on disk under the sources of
exactly those functions: a new ship or controller compiles its own loop, once, and an edit
to one component recompiles only the loops that use it.

The loop is that of the numpy path (:mod:`seapilot.sim.engine`): the command at the start
of each step, held (or recomputed at every stage), classical RK4 over plant, rudder,
controller state and track, with the wave excitation at ``t``, ``t + dt/2`` and ``t + dt``
and the environment's loads at each stage; then the rudder stop and the controller's
projection.  Sensors, the wave filter, wind and current, and the track are switched by
:class:`LoopOptions`.  The Table 2 sums are accumulated in the loop
(:data:`SUMS`), and the :data:`CATALOGUE` signals of a recorded run written to its slot.

Examples
--------
>>> CATALOGUE[:3]
('yaw_rad', 'yaw_rate_rad_s', 'rudder_rad')
>>> SUMS.index("max_heading_deviation")
8
"""

from __future__ import annotations

import math
import platform
from typing import NamedTuple

import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

from .. import angles as an
from ..control import guidance as gd
from ..control import sensors as se
from ..jitcache import inline_jit, kernel_jit, referenced_functions
from ..kernels import MAX_CONTROLLER_STATES, MAX_PLANT_STATES, compiled, no_state_rate
from ..models import steering as st
from ..sea import current as cu
from ..sea import wind as wi
from .metrics import RATE_LIMIT_TOLERANCE

__all__ = ["CATALOGUE", "SUMS", "N_SUMS", "AT_LIMIT", "LoopOptions", "ReferenceSeries",
           "ObserverMatrices", "observer_matrices", "EnvironmentParameters", "RunInputs",
           "GuidanceInputs", "RunStatus", "run",
           "step_all", "step_all_track", "no_guidance"]

CATALOGUE = ("yaw_rad", "yaw_rate_rad_s", "rudder_rad", "rudder_command_rad", "wave_moment_Nm",
             "heading_reference_rad", "sliding_variable", "adaptive_gain",
             "disturbance_estimate_Nm", "surge_speed_m_s", "sway_speed_m_s", "roll_rate_rad_s",
             "roll_rad", "measured_yaw_rad", "measured_yaw_rate_rad_s", "controller_yaw_rad",
             "controller_yaw_rate_rad_s", "wave_heading_estimate_rad", "north_m", "east_m",
             "shaft_speed_rps", "wind_sway_force_N", "wind_roll_moment_Nm",
             "wind_yaw_moment_Nm", "cross_track_error_m", "along_track_m", "leg",
             "course_over_ground_rad")
"""Signals the compiled loops can record, in the order of their recording array."""

SUMS = ("yaw", "yaw_rate", "rudder", "rudder_rate", "wave_moment", "ndo_estimate", "roll",
        "speed_loss", "max_heading_deviation", "at_rate_limit")
"""Accumulated per run: e^2, r^2, delta^2, rate^2, d^2, d_hat^2, phi^2, u0 - u, max |e|
and the count of steps at the rate limit."""
N_SUMS = len(SUMS)

# Columns of the sums and rows of the recording, by name (numba reads module constants).
S_YAW, S_RATE, S_RUDDER, S_RUDDER_RATE = (SUMS.index(n) for n in
                                          ("yaw", "yaw_rate", "rudder", "rudder_rate"))
S_WAVE, S_NDO, S_ROLL, S_SPEED, S_MAX, S_LIMIT = (
    SUMS.index(n) for n in ("wave_moment", "ndo_estimate", "roll", "speed_loss",
                            "max_heading_deviation", "at_rate_limit"))
R_YAW, R_RATE, R_RUDDER, R_COMMAND, R_WAVE, R_REF, R_S, R_GAIN, R_DHAT = range(9)
R_SURGE, R_SWAY, R_ROLL_RATE, R_ROLL = (CATALOGUE.index(n) for n in (
    "surge_speed_m_s", "sway_speed_m_s", "roll_rate_rad_s", "roll_rad"))
R_SEEN_YAW, R_SEEN_RATE, R_CTL_YAW, R_CTL_RATE, R_WAVE_YAW = (CATALOGUE.index(n) for n in (
    "measured_yaw_rad", "measured_yaw_rate_rad_s", "controller_yaw_rad",
    "controller_yaw_rate_rad_s", "wave_heading_estimate_rad"))
R_NORTH, R_EAST, R_SHAFT, R_WIND = (CATALOGUE.index(n) for n in (
    "north_m", "east_m", "shaft_speed_rps", "wind_sway_force_N"))
R_XTE, R_ALONG, R_LEG, R_COG = (CATALOGUE.index(n) for n in (
    "cross_track_error_m", "along_track_m", "leg", "course_over_ground_rad"))
assert CATALOGUE[:R_DHAT + 1] == ("yaw_rad", "yaw_rate_rad_s", "rudder_rad",
                                  "rudder_command_rad", "wave_moment_Nm",
                                  "heading_reference_rad", "sliding_variable",
                                  "adaptive_gain", "disturbance_estimate_Nm")

AT_LIMIT = 1.0 - RATE_LIMIT_TOLERANCE
"""A step is at the rate limit when its realised rate reaches this fraction of it."""

NO_WIND = (0.0,) * len(wi.WIND_PARAMETERS)
""":attr:`EnvironmentParameters.wind_parameters` without wind."""

NO_NEAR_WIND = (0.0, 0.0, 0.0)
"""The ``near`` of :func:`environment_loads` that has it take
:func:`seapilot.angles.atan2` (the zero vector is near no direction)."""

NO_NEAR = (math.nan, 0.0, 0.0) + NO_NEAR_WIND
"""The ``near`` of :func:`_rates` that has it take libm's ``cos`` and ``sin`` and
:func:`seapilot.angles.atan2` (a NaN heading is near no heading): that of a step's first
stage."""

Y_SIZE = MAX_PLANT_STATES + 1 + 2
"""Length of the state array of plant, rudder and track (the controller's is apart)."""


class LoopOptions(NamedTuple):
    """What the loop integrates besides plant, rudder and controller."""

    dt_s: float
    n_steps: int
    per_stage: bool
    """The command recomputed at every RK4 stage (else once per step and held)."""
    track: bool
    max_yaw_rate_rad_s: float
    has_sensors: bool
    has_observer: bool
    has_environment: bool
    guided: bool
    """A guidance law gives the heading reference (:func:`_guide`), not ``ref``."""


class ReferenceSeries(NamedTuple):
    """The heading reference at every step."""

    heading_rad: np.ndarray
    rate_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray


class ObserverMatrices(NamedTuple):
    """The wave filter's ``(Phi, Gamma, H, K)`` (:meth:`WaveFilter.matrices`), as tuples
    (of tuples) of floats: an array here would cost its reference counting at every step,
    and LLVM keeps a tuple's entries as constants (:func:`observer_matrices`)."""

    phi: tuple
    gamma: tuple
    h: tuple
    gain: tuple


def observer_matrices(observer) -> ObserverMatrices:
    """The :class:`ObserverMatrices` of a wave filter (None: zeros, never read).

    Examples
    --------
    >>> m = observer_matrices(None)
    >>> len(m.phi), len(m.phi[0]), len(m.gamma), len(m.h), len(m.gain[0])
    (5, 5, 5, 2, 2)
    """
    if observer is None:
        return ObserverMatrices(((0.0,) * 5,) * 5, (0.0,) * 5, ((0.0,) * 5,) * 2,
                                ((0.0,) * 2,) * 5)

    def floats(a):
        a = np.asarray(a, dtype=float)
        return tuple(floats(row) for row in a) if a.ndim > 1 else tuple(float(x) for x in a)

    return ObserverMatrices(*(floats(a) for a in observer.matrices()))


class EnvironmentParameters(NamedTuple):
    """Wind and current as the loop reads them (``wind_model`` 0: no wind)."""

    wind_model: int
    wind_from_rad: float
    current_speed_m_s: float
    current_towards_rad: float
    current_north_m_s: float
    current_east_m_s: float
    wind_parameters: tuple
    """:data:`seapilot.sea.wind.WIND_PARAMETERS` of the ship, floats (an array here would
    cost its reference counting at every stage)."""


class RunInputs(NamedTuple):
    """The inputs of a block of runs (:func:`run`), a row per run."""

    excitation: np.ndarray
    """``(n_runs, n_dof, 2 n_steps + 1)``: yaw moment, or sway force, roll and yaw moment."""
    heading_error_rad: np.ndarray
    """``(n_runs, n_steps + 1)``: sensor errors of each step (``(n_runs, 0)`` without
    sensors)."""
    yaw_rate_error_rad_s: np.ndarray
    wind_speed_m_s: np.ndarray
    """``(n_runs, 2 n_steps + 1)``: the wind speed on the excitation's grid (``(n_runs, 0)``
    without wind)."""
    plant_state: np.ndarray
    """``(n_runs, n_states)``: plant state at ``t = 0``."""
    controller_state: np.ndarray
    """``(n_runs, n_controller_states)``."""
    speed_m_s: float
    """Forward speed of a plant without a surge state (for the track and the wind)."""


class GuidanceInputs(NamedTuple):
    """A guided run's route and guidance state (:mod:`seapilot.control.guidance`)."""

    route: object
    """The law's :class:`~seapilot.control.guidance.RouteArrays`."""
    state: np.ndarray
    """``(n_runs, n)``: each run's guidance state at ``t = 0``
    (:data:`~seapilot.control.guidance.GUIDANCE_STATE`), advanced in place."""
    start_north_m: float
    start_east_m: float
    cross_track_m: np.ndarray
    """``(n_runs, n_steps + 1)``: each run's cross-track error at every step, written by
    the loop (for the metrics)."""


_jit = kernel_jit(nogil=True, error_model="numpy")
_inline = inline_jit(error_model="numpy")
# Inlined by LLVM into the loop (a call per stage, with its arrays' reference counting,
# costs more than the body), typed once rather than at every call site.
_llvm_inline = kernel_jit(nogil=True, error_model="numpy", forceinline=True)
# The stage takes the kernels as arguments too, and is inlined into run(): it is not cached
# on its own (run's cache holds it; a copy loaded apart, with its kernels unpickled as
# other objects, could not be called from a run() compiled in this process).
_stage = kernel_jit(nogil=True, error_model="numpy", forceinline=True, cache=False)
heading_error = _inline(an.heading_error)
rudder_rate = _inline(st.rudder_rate)
rudder_stop = _inline(st.rudder_stop)
wave_filter_correct = _inline(se.wave_filter_correct)
wave_filter_predict = _inline(se.wave_filter_predict)
wind_loads_relative = _inline(wi.wind_loads_relative)
relative_wind_components_at = _inline(wi.relative_wind_components_at)
current_body_at = _inline(cu.current_body_at)
cos_sin_near = _inline(an.cos_sin_near)
atan2_near = _inline(an.atan2_near)


def _staged(func):
    """``func`` as a stage of :func:`run`, compiled with it (as ``_stage``: a copy cached
    on its own, taking a kernel as argument, could not be called from a run() compiled in
    this process), the plain functions it calls made callable from compiled code."""
    from numba.extending import register_jitable

    for callee in referenced_functions(func)[1:]:
        register_jitable(callee)
    return _stage(func)


guidance_step = _staged(gd.guidance_step)


@_inline
def _velocity(lay, speed, y):
    """The plant's ``(u, v)`` through the water, as its ``velocity`` gives them."""
    if lay.surge < 0:
        # A plant at constant speed may still sway (the identified sway-yaw model).
        return speed, (y[lay.sway] if lay.sway >= 0 else 0.0)
    v = y[lay.sway]
    if lay.sway_cos_roll:
        v = v * math.cos(y[lay.roll])
    return y[lay.surge], v


@_llvm_inline
def environment_loads(u, v, cos_psi, sin_psi, env, wind_speed, near):
    """Wind loads ``(X, Y, K, N)`` on the plant moving at ``(u, v)`` through the water on
    the heading of cosine ``cos_psi`` and sine ``sin_psi`` (RealisedEnvironment.loads),
    and the relative wind ``(u_rw, v_rw, theta)`` they come from.

    The relative wind sees the velocity over ground, i.e. plus the current's velocity in
    body axes.  Its angle ``theta = atan2(v_rw, u_rw)`` is :func:`seapilot.angles.atan2`
    when ``near`` is :data:`NO_NEAR_WIND`, else :func:`seapilot.angles.atan2_near` of the
    relative wind ``near`` of the step's first stage (:func:`_rates`).
    """
    if env.wind_model == 0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    u_c, v_c = current_body_at(cos_psi, sin_psi, env.current_speed_m_s,
                               env.current_towards_rad)
    u_rw, v_rw = relative_wind_components_at(u + u_c, v + v_c, cos_psi, sin_psi, wind_speed,
                                             env.wind_from_rad)
    theta = atan2_near(v_rw, u_rw, near[1], near[0], near[2])
    x, y, k, n = wind_loads_relative(u_rw, v_rw, theta, env.wind_model, env.wind_parameters)
    return x, y, k, n, u_rw, v_rw, theta


@_inline
def track_rate(u, v, cos_psi, sin_psi, env, opt):
    """``(north', east')`` of a ship moving at ``(u, v)`` through the water on the heading
    of cosine ``cos_psi`` and sine ``sin_psi``, plus the current's drift with
    ``opt.has_environment`` (the track's rows of :func:`_rates`, and the guided lane
    loops' track)."""
    rate_n = u * cos_psi - v * sin_psi
    rate_e = u * sin_psi + v * cos_psi
    if opt.has_environment:
        rate_n += env.current_north_m_s
        rate_e += env.current_east_m_s
    return rate_n, rate_e


@_stage
def _rates(derivative, p, lay, command, state_rate, q, s, opt, env, speed, y, c, loads, d_y,
           d_k, d_n, wind_speed, dc, rate, r_seen, psi_seen, psi_d, r_d, a_d, out, out_c,
           near):
    """Derivatives of plant, rudder and track ``y`` into ``out`` and of the controller state
    ``c`` into ``out_c``.

    With an environment its wind loads at ``y`` are added to the wave excitation
    ``d_y, d_k, d_n`` (the surge force is not applied, as on the numpy path) and the
    current's drift to the track.  The kernels get the whole arrays (the plant's states
    first, the controller's in their own): a slice per stage would cost its reference
    counting at every stage.

    Returns ``(psi, cos psi, sin psi, u_rw, v_rw, theta)``, the stage's heading and
    relative wind (:func:`environment_loads`), the ``near`` of the step's next stages: the
    first stage, given :data:`NO_NEAR`, takes libm's ``cos`` and ``sin`` and
    :func:`seapilot.angles.atan2`, the three others have them from the first's in a few
    multiplications (:func:`seapilot.angles.cos_sin_near`,
    :func:`seapilot.angles.atan2_near`; within a few ulp), where libm's ``sincos`` and
    ``atan2`` at every stage were the loop's hottest functions in wind (an array in which
    to leave them would cost its reference counting at every stage).
    """
    nx = lay.n_states
    here = NO_NEAR
    if opt.has_environment or opt.track:
        u, v = _velocity(lay, speed, y)
        psi = y[lay.yaw]
        cos_psi, sin_psi = cos_sin_near(psi, near[0], near[1], near[2])
        u_rw = v_rw = theta = 0.0
        if opt.has_environment:
            _, w_y, w_k, w_n, u_rw, v_rw, theta = environment_loads(
                u, v, cos_psi, sin_psi, env, wind_speed, (near[3], near[4], near[5]))
            d_y = d_y + w_y
            d_k = d_k + w_k
            d_n = d_n + w_n
        if opt.track:
            out[nx + 1], out[nx + 2] = track_rate(u, v, cos_psi, sin_psi, env, opt)
        here = (psi, cos_psi, sin_psi, u_rw, v_rw, theta)
    delta = y[nx]
    if opt.per_stage:
        dc = command(q, y[lay.yaw_rate], y[lay.yaw], delta, c, psi_d, r_d, a_d)[0]
    if s.holds_rate:
        out[nx] = rate
    else:
        out[nx] = rudder_rate(delta, dc, s.max_angle_rad, s.max_rate_rad_s, s.dead_band_rad,
                              s.time_constant_s)
    loads[0] = 0.0
    loads[1] = d_y
    loads[2] = d_k
    loads[3] = d_n
    derivative(y, delta, loads, p, out)
    sensing = opt.has_sensors or opt.has_observer
    r_c = r_seen if sensing else y[lay.yaw_rate]
    psi_c = psi_seen if sensing else y[lay.yaw]
    state_rate(q, r_c, psi_c, delta, c, psi_d, r_d, out_c)
    return here


@_inline
def record_signals(rec, slot, k, psi, r, delta, dc, d_yaw, psi_d, s, gain, d_hat):
    """The signals every run records, at step ``k``, in the rows of :data:`CATALOGUE`
    (every loop's, the lane loops' too)."""
    rec[slot, R_YAW, k] = psi
    rec[slot, R_RATE, k] = r
    rec[slot, R_RUDDER, k] = delta
    rec[slot, R_COMMAND, k] = dc
    rec[slot, R_WAVE, k] = d_yaw
    rec[slot, R_REF, k] = psi_d
    rec[slot, R_S, k] = s
    rec[slot, R_GAIN, k] = gain
    rec[slot, R_DHAT, k] = d_hat


@_jit
def _record(rec, slot, k, lay, y, opt, psi_d, dc, d_yaw, signals, seen, est, env, speed,
            wind_speed):
    """The :data:`CATALOGUE` signals of step ``k`` into the run's ``slot``."""
    nx = lay.n_states
    _, s, gain, d_hat = signals
    r_m, psi_m, r_c, psi_c = seen
    psi, r, delta = y[lay.yaw], y[lay.yaw_rate], y[nx]
    record_signals(rec, slot, k, psi, r, delta, dc, d_yaw, psi_d, s, gain, d_hat)
    if lay.surge >= 0:
        rec[slot, R_SURGE, k] = y[lay.surge]
    if lay.sway >= 0:
        rec[slot, R_SWAY, k] = y[lay.sway]
    if lay.roll >= 0:
        rec[slot, R_ROLL_RATE, k] = y[lay.roll_rate]
        rec[slot, R_ROLL, k] = y[lay.roll]
    if lay.shaft >= 0:
        rec[slot, R_SHAFT, k] = y[lay.shaft]
    rec[slot, R_SEEN_YAW, k] = psi_m
    rec[slot, R_SEEN_RATE, k] = r_m
    rec[slot, R_CTL_YAW, k] = psi_c
    rec[slot, R_CTL_RATE, k] = r_c
    rec[slot, R_WAVE_YAW, k] = est[1]
    if opt.track:
        rec[slot, R_NORTH, k] = y[nx + 1]
        rec[slot, R_EAST, k] = y[nx + 2]
    if opt.has_environment:
        u, v = _velocity(lay, speed, y)
        psi = y[lay.yaw]
        _, w_y, w_k, w_n, _, _, _ = environment_loads(u, v, math.cos(psi), math.sin(psi), env,
                                                      wind_speed, NO_NEAR_WIND)
        rec[slot, R_WIND, k] = w_y
        rec[slot, R_WIND + 1, k] = w_k
        rec[slot, R_WIND + 2, k] = w_n


@_llvm_inline
def _accumulate(sums, lay, y, psi, psi_d, r, delta, d_yaw, d_hat, u0):
    """Add step's state to the run's :data:`SUMS`."""
    e = heading_error(psi, psi_d)
    sums[S_YAW] += e * e
    sums[S_MAX] = max(sums[S_MAX], abs(e))
    sums[S_RATE] += r * r
    sums[S_RUDDER] += delta * delta
    sums[S_WAVE] += d_yaw * d_yaw
    if not math.isnan(d_hat):
        sums[S_NDO] += d_hat * d_hat
    if lay.roll >= 0:
        sums[S_ROLL] += y[lay.roll] * y[lay.roll]
    if lay.surge >= 0:
        sums[S_SPEED] += u0 - y[lay.surge]


@_llvm_inline
def _observe(opt, heading_errors, rate_errors, obs, est, scratch, j, k, r, psi, delta,
             previous_delta):
    """What run ``j``'s controller sees at step ``k``: ``(r_m, psi_m, r_c, psi_c)``,
    measured (the sensor errors ``heading_errors[j, k]``, ``rate_errors[j, k]`` added)
    and after the wave filter (updated in place in ``est[j]``: its updates read the state
    before they write; the filter runs on ``scratch``, a copy of ``est[j]``).  The error
    arrays come read out of :class:`RunInputs` before the loop (an array taken from a tuple
    here costs its reference counting), and they and ``est`` are indexed here: a row of
    each handed in would be a view whose reference counting numba cannot prune across
    this function's branches (a quarter of the time of a loop with sensors, a tenth with
    the wave filter, measured with ``perf``)."""
    r_m = r
    psi_m = psi
    if opt.has_sensors:
        r_m = r + rate_errors[j, k]
        psi_m = psi + heading_errors[j, k]
    r_c = r_m
    psi_c = psi_m
    if opt.has_observer:
        for i in range(5):
            scratch[i] = est[j, i]
        if k > 0:
            wave_filter_predict(scratch, 0.5 * (previous_delta + delta), obs.phi, obs.gamma,
                                scratch)
        wave_filter_correct(scratch, r_m, psi_m, obs.h, obs.gain, scratch)
        for i in range(5):
            est[j, i] = scratch[i]
        r_c = scratch[3]
        psi_c = scratch[2]
    return r_m, psi_m, r_c, psi_c


# --- guidance (issue 22): the heading reference of a guided run, once per step -----------
@_inline
def course_over_ground(lay, speed, y, env, opt):
    """The course over ground of the state ``y``, rad: the velocity through the water
    (:func:`_velocity`) turned to north-east by the heading, plus the current's."""
    u, v = _velocity(lay, speed, y)
    psi = y[lay.yaw]
    cos = math.cos(psi)
    sin = math.sin(psi)
    c_n = env.current_north_m_s if opt.has_environment else 0.0
    c_e = env.current_east_m_s if opt.has_environment else 0.0
    return math.atan2(u * sin + v * cos + c_e, u * cos - v * sin + c_n)


@_stage
def _guide(law, g, route, start_north_m, start_east_m, state, lay, speed, y, env, opt):
    """``(psi_d, r_d, a_d, y_e, along, leg, chi)`` of the step from the state ``y``:
    :func:`seapilot.control.guidance.guidance_step` at the position (the track plus the
    route's start), the course over ground (through the water plus the current) and the
    heading, the guidance ``state`` advanced in place, as the numpy path's ``_Guide``."""
    nx = lay.n_states
    psi = y[lay.yaw]
    chi = course_over_ground(lay, speed, y, env, opt)
    psi_d, r_d, a_d, y_e, along, leg = guidance_step(
        law, g, route, start_north_m + y[nx + 1], start_east_m + y[nx + 2], chi, psi, state,
        opt.dt_s)
    return psi_d, r_d, a_d, y_e, along, leg, chi


@_inline
def _record_guidance(rec, slot, k, y_e, along, leg, chi):
    """The guidance signals of step ``k`` into the run's ``slot``."""
    rec[slot, R_XTE, k] = y_e
    rec[slot, R_ALONG, k] = along
    rec[slot, R_LEG, k] = leg
    rec[slot, R_COG, k] = chi


def no_guidance(g, route, n, e, chi, psi, state, dt):
    """The law of a run without guidance: never called (``opt.guided`` is False)."""
    return 0.0, 0.0, 0.0, 0


# ------------------------------------------------------------------------------------------
class RunStatus(NamedTuple):
    """How each run of a block ended, written by :func:`run`: all 0 for a run that ran to
    the end."""

    step: np.ndarray
    """int64: the step after which the run failed."""
    state: np.ndarray
    """int64: the first non-finite entry of the state (plant, rudder, controller, track, in
    that order); -1: the yaw rate passed ``opt.max_yaw_rate_rad_s``."""
    value: np.ndarray
    """``|r|`` at the failure."""


@_inline
def _excitation_at(exc, j, i):
    """Run ``j``'s sea ``(Y, K, N)`` at sample ``i`` (a yaw moment alone: no sway, no
    roll)."""
    if exc.shape[1] == 3:
        return exc[j, 0, i], exc[j, 1, i], exc[j, 2, i]
    return 0.0, 0.0, exc[j, 0, i]


@_stage
def _run_stage(derivative, p, lay, command, state_rate, q, s, opt, env, speed, exc, wind, j,
               i, ys, cs, loads, held, out, out_c, stage, near):
    """Run ``j``'s stage of :func:`_rates` at the state ``ys[j], cs[j]`` and sample ``i``
    of its sea and wind, into ``out[stage, j], out_c[stage, j]``; ``held[j]`` is its
    step's ``(dc, rate, r_c, psi_c, psi_d, r_d, a_d)``.  Returns the stage's ``near``."""
    d_y, d_k, d_n = _excitation_at(exc, j, i)
    w = wind[j, i] if opt.has_environment else 0.0
    h = held[j]
    return _rates(derivative, p, lay, command, state_rate, q, s, opt, env, speed, ys[j],
                  cs[j], loads[j], d_y, d_k, d_n, w, h[H_COMMAND], h[H_RATE], h[H_RATE_SEEN],
                  h[H_YAW_SEEN], h[H_YAW_REF], h[H_RATE_REF], h[H_ACC_REF], out[stage, j],
                  out_c[stage, j], near)


_FLOAT_REGISTERS = {"x86_64": "x", "AMD64": "x", "aarch64": "w", "arm64": "w"}
"""The register class of a float in an inline assembly statement, by processor
(``platform.machine()``)."""
_FLOAT_REGISTER = _FLOAT_REGISTERS.get(platform.machine())


def _empty_asm(builder, value, register):
    """``value`` (an LLVM double) through an empty assembly statement that keeps it in a
    register of class ``register``."""
    return builder.asm(ir.FunctionType(ir.DoubleType(), [ir.DoubleType()]), "",
                       f"={register},0", [value], side_effect=False)


@intrinsic
def _scalar(typingctx, x):
    """``x``, compiled through an empty assembly statement: a loop reading it stays scalar.

    The rates a stage has just written, one store each, are read back by the next stage's
    Euler row and by the step's update; LLVM vectorises those loops, and a load of four
    entries at once cannot be forwarded from four stores: it waits until they reach the
    cache, on the stages' dependent chain (6 % of KVLCC2's loop time on that load, perf;
    docs/performance.md).  The statement is empty (no instruction) and LLVM does not
    vectorise it.  On a processor not listed in ``_FLOAT_REGISTERS`` it is ``x`` itself.
    """
    def codegen(context, builder, signature, args):
        if _FLOAT_REGISTER is None:
            return args[0]
        return _empty_asm(builder, args[0], _FLOAT_REGISTER)
    if isinstance(x, types.Float):
        return types.float64(types.float64), codegen
    return None


@_inline
def _euler_row(out, out_c, y, c, h, k, k_c, stage, j, ny, nc):
    """Run ``j``'s state ``h`` along the rates ``k[stage, j], k_c[stage, j]`` from ``y[j],
    c[j]``, into ``out[j], out_c[j]`` (the next RK4 stage's state; the rates read one by
    one, as they were written: :func:`_scalar`)."""
    for i in range(ny):
        out[j, i] = y[j, i] + h * _scalar(k[stage, j, i])
    for i in range(nc):
        out_c[j, i] = c[j, i] + h * _scalar(k_c[stage, j, i])


@_inline
def _near_of(near, j):
    """Run ``j``'s ``near`` (:func:`_rates`) as the tuple the stages take."""
    return near[j, 0], near[j, 1], near[j, 2], near[j, 3], near[j, 4], near[j, 5]


HELD = ("command", "rate", "rate_seen", "yaw_seen", "yaw_ref", "rate_ref", "acc_ref")
"""What :func:`run` holds of each run over a step's stages, in ``held[j]``: the rudder
command and the rudder's rate (a machine that holds it), what the controller saw (yaw rate,
yaw) and the reference (heading, rate, acceleration)."""
H_COMMAND, H_RATE, H_RATE_SEEN, H_YAW_SEEN, H_YAW_REF, H_RATE_REF, H_ACC_REF = range(len(HELD))


@_jit
def run(derivative, p, lay, command, state_rate, project, update, q, nc, s, inputs, opt, ref,
        obs, env, slots, rec, sums, status, law, g, gin):
    """Integrate a block of runs of one plant, controller and steering machine together.

    The runs differ only in their :class:`RunInputs` (each array with a leading axis of
    one row per run: their seas, sensor errors, winds and initial states).  Each phase of a
    step (the controller's, then each RK4 stage, then the update) is done for every run of
    the block before the next phase: the runs' dependent chains are independent of each
    other, so the processor overlaps them (a run alone waits on its stages' latency:
    docs/performance.md).  Each run's arithmetic is the same as alone, bit for bit.

    ``derivative, p, lay``: the plant's :class:`~seapilot.kernels.PlantKernel`;
    ``command, state_rate, project, update, q``: the controller's
    :class:`~seapilot.kernels.ControllerKernel` with ``nc`` states; ``s``: the steering
    machine (:class:`~seapilot.kernels.SteeringParameters`); ``inputs``
    (:class:`RunInputs`), ``opt`` (:class:`LoopOptions`), ``ref``
    (:class:`ReferenceSeries`), ``obs`` (:class:`ObserverMatrices`), ``env``
    (:class:`EnvironmentParameters`).  Run ``j``'s :data:`SUMS` go to ``sums[j]``, its
    signals to ``rec[slots[j]]`` when ``slots[j] >= 0``, how it ended to ``status``
    (:class:`RunStatus`).  With ``opt.guided`` the guidance ``law`` with its parameters
    ``g`` (:class:`~seapilot.control.guidance.GuidanceParameters`) and
    :class:`GuidanceInputs` ``gin`` (``state`` and ``cross_track_m`` a row per run) gives
    the heading reference (``ref`` is not read).  A run that fails stops at the failing
    step; the others go on.
    """
    exc = inputs.excitation
    n = exc.shape[0]
    nx = lay.n_states
    ir = lay.yaw_rate
    ip = lay.yaw
    ny = nx + 1 + (2 if opt.track else 0)
    dt = opt.dt_s
    half = 0.5 * dt
    sixth = dt / 6.0
    speed = inputs.speed_m_s
    # Plant, rudder and track in y[j]; the controller's state in c[j].
    y = np.zeros((n, Y_SIZE))
    tmp = np.zeros((n, Y_SIZE))
    ks = np.zeros((4, n, Y_SIZE))  # the rates of RK4's stages, a row per run
    c = np.zeros((n, MAX_CONTROLLER_STATES))
    ctmp = np.zeros((n, MAX_CONTROLLER_STATES))
    cks = np.zeros((4, n, MAX_CONTROLLER_STATES))
    loads = np.zeros((n, 4))
    est = np.zeros((n, 5))
    scratch = np.zeros(5)
    held = np.zeros((n, len(HELD)))
    near = np.zeros((n, len(NO_NEAR)))
    u0 = np.zeros(n)
    previous_delta = np.zeros(n)
    alive = np.ones(n, dtype=np.bool_)
    for j in range(n):
        for i in range(nx):
            y[j, i] = inputs.plant_state[j, i]
        for i in range(nc):
            c[j, i] = inputs.controller_state[j, i]
        u0[j] = y[j, lay.surge] if lay.surge >= 0 else 0.0
    # Arrays read out of the tuples once: one taken from a tuple inside the loop, or a tuple
    # of arrays handed to a function there, costs two atomic reference-count operations
    # each time (44 % of the loop's time before, measured with perf).
    psi_ref = ref.heading_rad
    r_ref = ref.rate_rad_s
    a_ref = ref.acceleration_rad_s2
    heading_errors = inputs.heading_error_rad
    rate_errors = inputs.yaw_rate_error_rad_s
    wind = inputs.wind_speed_m_s
    guidance_state = gin.state
    cross_track = gin.cross_track_m
    failed_step = status.step
    failed_state = status.state
    failed_value = status.value
    sensing = opt.has_sensors or opt.has_observer
    n_alive = n
    for k in range(opt.n_steps + 1):
        i0 = 2 * k
        for j in range(n):
            if not alive[j]:
                continue
            r = y[j, ir]
            psi = y[j, ip]
            delta = y[j, nx]
            psi_d = psi_ref[k]
            r_d = r_ref[k]
            a_d = a_ref[k]
            if opt.guided:
                psi_d, r_d, a_d, y_e, along, leg, chi = _guide(
                    law, g, gin.route, gin.start_north_m, gin.start_east_m, guidance_state[j],
                    lay, speed, y[j], env, opt)
                cross_track[j, k] = y_e
                if slots[j] >= 0:
                    _record_guidance(rec, slots[j], k, y_e, along, leg, chi)
            seen = (r, psi, r, psi)
            if sensing:
                seen = _observe(opt, heading_errors, rate_errors, obs, est, scratch, j, k,
                                r, psi, delta, previous_delta[j])
            r_c, psi_c = seen[2], seen[3]
            previous_delta[j] = delta
            update(q, c[j], r_c, psi_c, psi_d)
            signals = command(q, r_c, psi_c, delta, c[j], psi_d, r_d, a_d)
            dc = signals[0]
            d_yaw = exc[j, exc.shape[1] - 1, i0]
            _accumulate(sums[j], lay, y[j], psi, psi_d, r, delta, d_yaw, signals[3], u0[j])
            if slots[j] >= 0:
                w = wind[j, i0] if opt.has_environment else 0.0
                _record(rec, slots[j], k, lay, y[j], opt, psi_d, dc, d_yaw, signals, seen,
                        est[j], env, speed, w)
            rate = 0.0
            if s.holds_rate:
                rate = rudder_rate(delta, dc, s.max_angle_rad, s.max_rate_rad_s,
                                   s.dead_band_rad, s.time_constant_s)
            held[j, H_COMMAND] = dc
            held[j, H_RATE] = rate
            held[j, H_RATE_SEEN] = r_c
            held[j, H_YAW_SEEN] = psi_c
            held[j, H_YAW_REF] = psi_d
            held[j, H_RATE_REF] = r_d
            held[j, H_ACC_REF] = a_d
        if k == opt.n_steps:
            break
        # RK4's four stages in a loop: two copies of the stage's code (the first stage's,
        # from the step's state, and the three others'), where four inlined ones were a
        # fifth more machine code and a third more compile time for the same speed.  One
        # call for all four, choosing its state and near per stage, ran 3-7 % slower in
        # alternated runs.
        for stage in range(4):
            i_stage = i0 + (stage + 1) // 2  # the sea at t, t + dt/2 twice, t + dt
            for j in range(n):
                if not alive[j]:
                    continue
                if stage == 0:
                    here = _run_stage(derivative, p, lay, command, state_rate, q, s, opt, env,
                                      speed, exc, wind, j, i_stage, y, c, loads, held, ks,
                                      cks, stage, NO_NEAR)
                    near[j, 0], near[j, 1], near[j, 2] = here[0], here[1], here[2]
                    near[j, 3], near[j, 4], near[j, 5] = here[3], here[4], here[5]
                else:
                    _run_stage(derivative, p, lay, command, state_rate, q, s, opt, env, speed,
                               exc, wind, j, i_stage, tmp, ctmp, loads, held, ks, cks, stage,
                               _near_of(near, j))
                if stage < 3:
                    _euler_row(tmp, ctmp, y, c, half if stage < 2 else dt, ks, cks, stage, j,
                               ny, nc)
        for j in range(n):
            if not alive[j]:
                continue
            delta = y[j, nx]
            for i in range(ny):
                y[j, i] = y[j, i] + sixth * (ks[0, j, i] + 2.0 * ks[1, j, i]
                                             + 2.0 * ks[2, j, i] + _scalar(ks[3, j, i]))
            for i in range(nc):
                c[j, i] = c[j, i] + sixth * (cks[0, j, i] + 2.0 * cks[1, j, i]
                                             + 2.0 * cks[2, j, i] + _scalar(cks[3, j, i]))
            y[j, nx] = rudder_stop(y[j, nx], s.max_angle_rad)
            project(q, c[j])
            rate_real = (y[j, nx] - delta) / dt
            sums[j, S_RUDDER_RATE] += rate_real * rate_real
            sums[j, S_LIMIT] += abs(rate_real) >= AT_LIMIT * s.max_rate_rad_s
            bad = _failure(y[j], c[j], nx, nc, ny, ir, opt.max_yaw_rate_rad_s)
            if bad != FINITE:
                alive[j] = False
                n_alive -= 1
                failed_step[j] = k + 1
                failed_state[j] = bad
                failed_value[j] = abs(y[j, ir])
        if n_alive == 0:
            break


FINITE = -2
"""What :func:`_failure` returns of a state that is finite and within the yaw-rate limit."""


@_inline
def _failure(y, c, nx, nc, ny, ir, max_yaw_rate):
    """The first non-finite entry of the state (plant, rudder, controller, track, in that
    order), -1 for a yaw rate beyond ``max_yaw_rate``, else :data:`FINITE`."""
    for i in range(nx + 1):
        if not math.isfinite(y[i]):
            return i
    for i in range(nc):
        if not math.isfinite(c[i]):
            return nx + 1 + i
    for i in range(nx + 1, ny):
        if not math.isfinite(y[i]):
            return i + nc
    if abs(y[ir]) > max_yaw_rate:
        return -1
    return FINITE


def held_command(q, r, psi, delta, c, psi_d, r_d, a_d):
    """The command of a step whose rudder command comes from outside (:func:`step_all`):
    never called, since the command is held over the step."""
    return 0.0, math.nan, math.nan, math.nan


_HELD = compiled(held_command)
_NO_STATE_RATE = compiled(no_state_rate)


# --- the stepper of the environments: step_all, and step_all_track (issue 22) ------------
@_jit
def step_all(derivative, p, lay, s, x, delta, command, excitation, k, active, dt):
    """Advance every active ship one step, in place: the stage of :func:`run` with the
    rudder command given (an agent's), no controller state, no track.

    ``derivative, p, lay``: the plant's kernel spec; ``s``: the steering machine; ``x``
    ``(n_states, n)`` and ``delta`` ``(n,)`` the plant states and rudder angles
    (overwritten); ``command`` ``(n,)`` held over the step; ``excitation``
    ``(n, n_dof, n_samples)`` each ship's sea every ``dt/2`` (ship ``j`` at step ``k[j]``
    reads samples ``2 k[j]`` to ``2 k[j] + 2``); ``k`` incremented for the ``active`` ships.
    """
    opt = LoopOptions(dt, 0, False, False, math.inf, False, False, False, False)
    env = EnvironmentParameters(0, 0.0, 0.0, 0.0, 0.0, 0.0, NO_WIND)
    none = np.zeros((0, 0))
    _step_ships(derivative, p, lay, s, opt, env, 0.0, x, delta, none, np.zeros(0), command,
                excitation, none, k, active, dt)


@_jit
def step_all_track(derivative, p, lay, s, opt, env, speed, x, delta, track, chi, command,
                   excitation, wind, k, active, dt):
    """:func:`step_all` with the track, wind and current of :func:`run`: ``opt.track``
    True, ``opt.has_environment`` with ``env`` (:class:`EnvironmentParameters`) and
    ``wind`` ``(n, n_samples)`` each ship's wind speed every ``dt/2`` (``(0, 0)``
    without); ``speed`` the forward speed of a plant without a surge state; ``track``
    ``(2, n)`` each ship's north and east from its start (overwritten); ``chi`` ``(n,)``
    each ship's course over ground after the step (written for every ship, active or not).
    """
    _step_ships(derivative, p, lay, s, opt, env, speed, x, delta, track, chi, command,
                excitation, wind, k, active, dt)


@_stage
def _step_ships(derivative, p, lay, s, opt, env, speed, x, delta, track, chi, command,
                excitation, wind, k, active, dt):
    """The body of :func:`step_all` and :func:`step_all_track`."""
    n_exc = excitation.shape[1]
    nx = lay.n_states
    ny = nx + 1 + (2 if opt.track else 0)
    half = 0.5 * dt
    sixth = dt / 6.0
    y = np.zeros(Y_SIZE)
    tmp = np.zeros(Y_SIZE)
    k1 = np.zeros(Y_SIZE)
    k2 = np.zeros(Y_SIZE)
    k3 = np.zeros(Y_SIZE)
    k4 = np.zeros(Y_SIZE)
    c = np.zeros(MAX_CONTROLLER_STATES)
    c_rate = np.zeros(MAX_CONTROLLER_STATES)
    loads = np.zeros(4)
    for j in range(delta.shape[0]):
        for i in range(nx):
            y[i] = x[i, j]
        y[nx] = delta[j]
        if opt.track:
            y[nx + 1] = track[0, j]
            y[nx + 2] = track[1, j]
        if not active[j]:
            if opt.track:
                chi[j] = course_over_ground(lay, speed, y, env, opt)
            continue
        dc = command[j]
        rate = 0.0
        if s.holds_rate:
            rate = rudder_rate(y[nx], dc, s.max_angle_rad, s.max_rate_rad_s, s.dead_band_rad,
                               s.time_constant_s)
        i0 = 2 * k[j]
        if n_exc == 3:
            y0, kk0, n0 = excitation[j, 0, i0], excitation[j, 1, i0], excitation[j, 2, i0]
            y1, kk1, n1 = (excitation[j, 0, i0 + 1], excitation[j, 1, i0 + 1],
                           excitation[j, 2, i0 + 1])
            y2, kk2, n2 = (excitation[j, 0, i0 + 2], excitation[j, 1, i0 + 2],
                           excitation[j, 2, i0 + 2])
        else:
            y0, kk0, n0 = 0.0, 0.0, excitation[j, 0, i0]
            y1, kk1, n1 = 0.0, 0.0, excitation[j, 0, i0 + 1]
            y2, kk2, n2 = 0.0, 0.0, excitation[j, 0, i0 + 2]
        w0 = w1 = w2 = 0.0
        if opt.has_environment and wind.shape[0] > 0:
            w0, w1, w2 = wind[j, i0], wind[j, i0 + 1], wind[j, i0 + 2]
        near = _rates(derivative, p, lay, _HELD, _NO_STATE_RATE, 0.0, s, opt, env, speed, y,
                      c, loads, y0, kk0, n0, w0, dc, rate, 0.0, 0.0, 0.0, 0.0, 0.0, k1,
                      c_rate, NO_NEAR)
        for i in range(ny):
            tmp[i] = y[i] + half * _scalar(k1[i])
        _rates(derivative, p, lay, _HELD, _NO_STATE_RATE, 0.0, s, opt, env, speed, tmp, c,
               loads, y1, kk1, n1, w1, dc, rate, 0.0, 0.0, 0.0, 0.0, 0.0, k2, c_rate,
               near)
        for i in range(ny):
            tmp[i] = y[i] + half * _scalar(k2[i])
        _rates(derivative, p, lay, _HELD, _NO_STATE_RATE, 0.0, s, opt, env, speed, tmp, c,
               loads, y1, kk1, n1, w1, dc, rate, 0.0, 0.0, 0.0, 0.0, 0.0, k3, c_rate,
               near)
        for i in range(ny):
            tmp[i] = y[i] + dt * _scalar(k3[i])
        _rates(derivative, p, lay, _HELD, _NO_STATE_RATE, 0.0, s, opt, env, speed, tmp, c,
               loads, y2, kk2, n2, w2, dc, rate, 0.0, 0.0, 0.0, 0.0, 0.0, k4, c_rate,
               near)
        for i in range(ny):
            y[i] = y[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + _scalar(k4[i]))
        for i in range(nx):
            x[i, j] = y[i]
        delta[j] = rudder_stop(y[nx], s.max_angle_rad)
        if opt.track:
            track[0, j] = y[nx + 1]
            track[1, j] = y[nx + 2]
            chi[j] = course_over_ground(lay, speed, y, env, opt)
        k[j] += 1
