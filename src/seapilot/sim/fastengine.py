"""The compiled path of the engine: every component with a kernel spec, metrics in the loop.

The same closed loop as the numpy path of :mod:`seapilot.sim.engine` (zero-order-hold command
at the start of each step, classical RK4 over plant, rudder, controller state and track
with the wave excitation at ``t``, ``t + dt/2``, ``t + dt``, then the rudder stop and the
controller's projection), compiled with numba.  The equations are not rewritten: each
component's kernel spec (:mod:`seapilot.kernels`) is compiled as it is and called here.

Five loops:

* the *general* loop, :func:`seapilot.sim.loop.run`, for any plant and controller with a
  spec (the library ships, PID, LQR, open loop, a user's own; sensors, the wave filter,
  the track, an initial state, wind and current), the runs of one plant, controller and
  steering machine in blocks of :data:`GENERAL_BLOCK`, specialised by numba on the
  components' kernels.  A lane run that fails is run again there, which
  names the failing state;
* the *lane* loop, the hand-tuned specialisation of the paper's case (the 1-DOF plant with
  the sliding-mode kernels ``smc_command``, ``asmc_command``, ``ndo_command``, perfect
  sensors): runs with identical parameters are integrated together in lanes of
  :data:`LANES`, the four RK4 stages as one loop over the lanes that the compiler
  vectorises; it reads :class:`LaneParameters` (the variant is the controller
  parameters' ``adaptive`` and ``observer``);
* the *4-DOF lane* loop, the same for the 4-DOF plant (sway, roll and yaw excitation;
  without the rudder flow angle): :func:`_lane4_all`;
* the *guided lane* loops, the two lane loops with a route (issue 22): the heading
  reference of each lane from the guidance law at its position and course over ground
  (with the current; no wind, perfect sensors), the track integrated with the plant, and
  every lane's reference model advanced together, substep by substep:
  :func:`_lane_guided_all`, :func:`_lane4_guided_all`.  They give the general loop's bits.

Every run has its own parameters (plant, gains, steering machine) and its own row of the
excitation table.  The Table 2 metrics (and roll and speed loss) are accumulated inside the
loop, so memory stays at the excitation table however many runs there are; time series
are written only for the runs asked for.  :func:`integrate` is called by
:func:`seapilot.sim.engine.simulate_batch` alone, which decides when it applies.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import types
from numba.extending import overload

from .. import kernels as kn
from ..control import controllers as ctl
from ..control import guidance as gd
from ..control import reference as rf
from ..control import sensors as se
from ..control.guidance import (
    G_ACCEL,
    G_PSI,
    G_RATE,
    N_GUIDANCE_STATES,
    GuidanceParameters,
    LineOfSight,
    RouteArrays,
)
from ..jitcache import inline_jit, kernel_jit
from ..models import fourdof as fd
from ..models import steering as st
from ..models import vessel as ve
from ..sea.current import UniformCurrent
from ..sea.environment import RealisedEnvironment
from ..sea.wind import WindField
from ..units import KNOT_M_S
from . import loop as lp
from .loop import (
    AT_LIMIT,
    CATALOGUE,
    N_SUMS,
    R_EAST,
    R_NORTH,
    R_ROLL,
    R_ROLL_RATE,
    R_SURGE,
    R_SWAY,
    R_WIND,
    S_LIMIT,
    S_MAX,
    S_NDO,
    S_RATE,
    S_ROLL,
    S_RUDDER,
    S_RUDDER_RATE,
    S_SPEED,
    S_WAVE,
    S_YAW,
    SUMS,
    heading_error,
    record_signals,
    rudder_rate,
    rudder_stop,
)
from .metrics import track_metrics
from .results import ENVIRONMENT_SIGNALS, GUIDANCE_SIGNALS, recorded_signal_names

__all__ = ["LANES", "GENERAL_BLOCK", "FOURDOF_LANES", "GUIDED_LANES", "CATALOGUE",
           "KernelCompileError", "is_compiled", "ready", "integrate", "environment_parameters"]

# One implementation of each equation: the library's own kernels, compiled.  Cached on
# disk under a hash of the sources they use (seapilot.jitcache).  nogil: chunks of runs
# may be integrated on several threads by a caller of simulate_batch.
_jit = kernel_jit(nogil=True, error_model="numpy")
# Inlined into the loop at numba-IR level: a call per stage would cost more than its body.
_inline = inline_jit(error_model="numpy")
# Inlined by LLVM (alwaysinline) rather than at numba-IR level: the same machine code for
# a fraction of the compile time (numba types an IR-inlined body at every call site).
_llvm_inline = kernel_jit(nogil=True, error_model="numpy", forceinline=True)
# The 4-DOF lane loop calls the plant's kernel compiled on its own: LLVM inlines it
# (and its helpers) all the same, and numba types it once rather than at every stage.
_fourdof_called = _jit(fd.fourdof_accelerations)
yaw_acceleration = _inline(ve.yaw_acceleration)
sliding_variable = _inline(ctl.sliding_variable)
sliding_mode_command = _inline(ctl.sliding_mode_command)
adaptive_gain_rate = _inline(ctl.adaptive_gain_rate)
ndo_state_rate = _inline(ctl.ndo_state_rate)
ndo_estimate = _inline(ctl.ndo_estimate)
reference_substep = _inline(rf.reference_substep)
# The law comes in as an argument (compiled by kernels.compiled): this is compiled with the
# loop that calls it, not cached apart, as sim.loop's guidance stage is.
guidance_order = kernel_jit(nogil=True, error_model="numpy", forceinline=True,
                            cache=False)(gd.guidance_order)

# The lane loops are hand-tuned specialisations for the sliding-mode family on the 1-DOF
# and 4-DOF plants: the variant, a constant in each specialised branch, is the one choice
# they make inside (everything else runs on the general loop, sim.loop).
_LANE_COMMANDS = (ctl.smc_command, ctl.asmc_command, ctl.ndo_command)
"""The controller kernels the lane loops are hand-tuned specialisations of (the variant
is the parameters' ``adaptive`` and ``observer``)."""
_OTHERS = (st.SteeringMachine, se.WaveFilter, LineOfSight)

# A run without guidance passes a law that is never called, and placeholders of its types.
_NO_GUIDANCE = (kn.compiled(lp.no_guidance),
                GuidanceParameters(1.0, 0.0, True, 0.0, False, False, 0.0, 0.0, 0.0, 1.0, 1.0,
                                   1.0, 1),
                lp.GuidanceInputs(RouteArrays(np.zeros(2), np.ones(2), np.zeros(2)),
                                  np.zeros((1, N_GUIDANCE_STATES)), 0.0, 0.0,
                                  np.zeros((1, 0))))



class LaneParameters(NamedTuple):
    """What the runs of a block of lanes share, by name.  A row of a lane loop's table
    holds these flat, in this order (:func:`_lane_row`); :func:`_lane_params` reads it."""

    ctl: ctl.SlidingModeParameters
    plant: ve.YawParameters
    """The 1-DOF plant's (zeros in the 4-DOF lane loop, which reads :class:`FourDofScalars`)."""
    gear: kn.SteeringParameters
    max_yaw_rate_rad_s: float


FourDofScalars = NamedTuple("FourDofScalars", [
    *((name, float) for name in fd.FourDofParameters._fields[2:]), ("speed_m_s", float)])
"""The 4-DOF plant's scalars as its lane loop reads them: the fields of
:class:`~seapilot.models.fourdof.FourDofParameters` after its two matrices (the flow angle
as a float), then the speed (after :class:`LaneParameters` in a row; then the force
matrix and the inverse mass matrix, row by row)."""


# Where each part of a row starts.
ROW_CTL = 0
ROW_PLANT = ROW_CTL + len(ctl.SlidingModeParameters._fields)
ROW_GEAR = ROW_PLANT + len(ve.YawParameters._fields)
ROW_MAX_R = ROW_GEAR + len(kn.SteeringParameters._fields)
N_LANE_PARAMS = ROW_MAX_R + 1
P4_SCALARS = N_LANE_PARAMS
P4_FORCE = P4_SCALARS + len(FourDofScalars._fields)
P4_MASS = P4_FORCE + 4 * 22
N_LANE4_PARAMS = P4_MASS + 16

LANES = 32
"""Runs integrated together, stage by stage (their arithmetic overlaps in the processor)."""

GENERAL_BLOCK = 8
"""Runs the general loop integrates together, phase by phase (their dependent chains
overlap in the processor; 1: one run at a time, as before, for A/B timing and tests).
Eight measured 2-5 % above four for the container ship and in wind, the same for the
others (``bench_general_loop.py --blocks 4 8 4 8``, docs/performance.md)."""

FOURDOF_LANES = True
"""Whether the 4-DOF plant with a sliding-mode controller and perfect sensors takes its
lane loop (False: the general loop, as before it existed; for A/B timing and tests)."""

GUIDED_LANES = True
"""Whether a guided run (a route) of the 1-DOF or 4-DOF plant with a sliding-mode
controller, perfect sensors and no wind takes a guided lane loop (False: the general
loop, as before they existed; for A/B timing and tests; the 4-DOF's with
:data:`FOURDOF_LANES` too)."""


class KernelCompileError(RuntimeError):
    """A component's kernel spec does not compile (the engine runs it on the numpy path)."""


def is_compiled(component) -> bool:
    """True if the engine runs this component compiled.

    A plant or controller is compiled when it declares its kernel spec
    (:mod:`seapilot.kernels`) at the level of its numpy equations (a subclass that
    overrides an equation without declaring its own spec runs on the numpy path); the
    steering machine, the wave filter and the guidance law are compiled as built-ins of
    exact type.

    Examples
    --------
    >>> from seapilot.models.steering import SteeringMachine
    >>> is_compiled(SteeringMachine()), is_compiled(object())
    (True, False)
    """
    kind = type(component)
    if kind is RealisedEnvironment:
        # The compiled loop reads the wind and current's numbers, not their methods.
        return (type(component.wind) in (WindField, type(None))
                and type(component.current) in (UniformCurrent, type(None)))
    if kind in _OTHERS:
        return True
    if hasattr(component, "derivative"):
        return kn.plant_kernel(component) is not None
    if hasattr(component, "command"):
        return kn.controller_kernel(component) is not None
    return False


# ---------------------------------------------------------------------------------------
# The lane loop: 1-DOF plant, sliding-mode family, perfect sensors
# ---------------------------------------------------------------------------------------

def _lane_value(x, j):
    """Lane ``j``'s value of ``x``: ``x[j]`` of an array (a guided block's own heading
    reference), ``x`` itself of a scalar (the reference series' step, the same in every
    lane: loop-invariant, as the lane loop had it before guided blocks)."""
    return x[j]


@overload(_lane_value, inline="always")
def _lane_value_typed(x, j):
    """:func:`_lane_value` by the type of ``x``, chosen when the loop is compiled."""
    if isinstance(x, types.Array):
        return lambda x, j: x[j]
    return lambda x, j: x


@_inline
def _gear_rate(delta, delta_c, gear):
    """The steering machine's rudder rate (:func:`~seapilot.models.steering.rudder_rate`)."""
    return rudder_rate(delta, delta_c, gear.max_angle_rad, gear.max_rate_rad_s,
                       gear.dead_band_rad, gear.time_constant_s)


@_inline
def _sm_command(r, e, c, r_d, a_d, q):
    """Sliding-mode command, sliding variable and NDO estimate for heading error ``e``."""
    s = sliding_variable(r - r_d, e, q.ctl.h1, q.ctl.h2)
    d_hat = math.nan
    d_bar = 0.0
    gain = q.ctl.gain
    if q.ctl.adaptive:
        gain = c
    elif q.ctl.observer:
        d_hat = ndo_estimate(c, r, q.ctl.ndo_gain, q.ctl.a4)
        d_bar = q.ctl.a4 * d_hat
    dc = sliding_mode_command(r, r_d, a_d, s, d_bar, gain, q.ctl.k, q.ctl.phi, q.ctl.h1, q.ctl.h2,
                              q.ctl.a2, q.ctl.a3)
    return dc, s, d_hat


@_inline
def _lane_control_rate(q, r, psi, delta, c, psi_d, r_d):
    """Derivative of a sliding-mode controller's state (none for SMC)."""
    if q.ctl.adaptive:
        s = sliding_variable(r - r_d, heading_error(psi, psi_d), q.ctl.h1, q.ctl.h2)
        return adaptive_gain_rate(s, c, q.ctl.alpha, q.ctl.eta_max)
    if q.ctl.observer:
        return ndo_state_rate(c, r, delta, q.ctl.ndo_gain, q.ctl.a1, q.ctl.a2, q.ctl.a3, q.ctl.a4)
    return 0.0


@_inline
def _lane_commands(q, n, r_, psi_, delta_, c_, d0_, dc_, rate_, sums, worst_, psi_d_, r_d_,
                   a_d_):
    """Every lane's command (and held rudder rate) at the start of a step, and the sums
    (each lane's heading reference ``psi_d_, r_d_, a_d_``: arrays, or scalars the same
    in every lane; :func:`_lane_value`).

    Straight-line arithmetic per lane (the heading wrap's ``floor`` and
    :func:`seapilot.fastmath.tanh` included), so that the loop vectorises across lanes.
    """
    for j in range(n):
        r, psi, delta, c = r_[j], psi_[j], delta_[j], c_[j]
        psi_d, r_d, a_d = _lane_value(psi_d_, j), _lane_value(r_d_, j), _lane_value(a_d_, j)
        e = heading_error(psi, psi_d)
        dcj, _, d_hat = _sm_command(r, e, c, r_d, a_d, q)
        d0 = d0_[j]
        sums[S_YAW, j] += e * e
        worst_[j] = max(worst_[j], abs(e))
        sums[S_RATE, j] += r * r
        sums[S_RUDDER, j] += delta * delta
        sums[S_WAVE, j] += d0 * d0
        if q.ctl.observer:
            sums[S_NDO, j] += d_hat * d_hat
        dc_[j] = dcj
        if q.gear.holds_rate:
            rate_[j] = _gear_rate(delta, dcj, q.gear)


@_inline
def _lane_rhs(per_stage, r, psi, delta, c, d, delta_c, rate, psi_d, r_d, a_d, q):
    """Derivatives of ``(r, psi, delta, controller state)`` of one run."""
    if per_stage:
        delta_c = _sm_command(r, heading_error(psi, psi_d), c, r_d, a_d, q)[0]
    if q.gear.holds_rate:
        ddelta = rate
    else:
        ddelta = _gear_rate(delta, delta_c, q.gear)
    dr = yaw_acceleration(r, delta, d, q.plant.a1, q.plant.a2, q.plant.a3, q.plant.a4)
    return dr, r, ddelta, _lane_control_rate(q, r, psi, delta, c, psi_d, r_d)


@_inline
def _rk4_lanes(per_stage, q, r_, psi_, delta_, c_, rates_, limit_, bad_, d0_, dm_, d1_,
               dc_, rate_, n, k, psi_d_, r_d_, a_d_, dt, track, heads_):
    """One RK4 step of every lane, then the rudder stop and the controller's bounds
    (each lane's heading reference ``psi_d_, r_d_, a_d_``, as :func:`_lane_commands`;
    with ``track``, the heading of each stage into ``heads_``, for :func:`_track_lanes`).

    All lanes share the parameters ``q``, so the divisions of the kernels by parameters
    are loop-invariant (the variant, ``q.ctl.adaptive`` and ``q.ctl.observer``, among
    them); the per-lane state and inputs are 1-D arrays, so that the compiler can
    vectorise across lanes.
    """
    half = 0.5 * dt
    sixth = dt / 6.0
    for j in range(n):
        r, psi, delta, c = r_[j], psi_[j], delta_[j], c_[j]
        d0, dm, d1, dcj, rate = d0_[j], dm_[j], d1_[j], dc_[j], rate_[j]
        psi_d, r_d, a_d = _lane_value(psi_d_, j), _lane_value(r_d_, j), _lane_value(a_d_, j)
        a_r, a_p, a_dl, a_c = _lane_rhs(per_stage, r, psi, delta, c, d0, dcj, rate,
                                        psi_d, r_d, a_d, q)
        b_r, b_p, b_d, b_c = _lane_rhs(per_stage, r + half * a_r, psi + half * a_p,
                                       delta + half * a_dl, c + half * a_c, dm, dcj, rate,
                                       psi_d, r_d, a_d, q)
        c_r, c_p, c_d, c_c = _lane_rhs(per_stage, r + half * b_r, psi + half * b_p,
                                       delta + half * b_d, c + half * b_c, dm, dcj, rate,
                                       psi_d, r_d, a_d, q)
        e_r, e_p, e_d, e_c = _lane_rhs(per_stage, r + dt * c_r, psi + dt * c_p,
                                       delta + dt * c_d, c + dt * c_c, d1, dcj, rate, psi_d,
                                       r_d, a_d, q)
        # k1 + 2 k2 + 2 k3 + k4, summed in that order as the numpy path does.
        rn = r + sixth * (a_r + 2.0 * b_r + 2.0 * c_r + e_r)
        pn = psi + sixth * (a_p + 2.0 * b_p + 2.0 * c_p + e_p)
        dn = rudder_stop(delta + sixth * (a_dl + 2.0 * b_d + 2.0 * c_d + e_d),
                         q.gear.max_angle_rad)
        cn = c + sixth * (a_c + 2.0 * b_c + 2.0 * c_c + e_c)
        if q.ctl.adaptive:
            cn = min(max(cn, q.ctl.eta_min), q.ctl.eta_max)
        rate_real = (dn - delta) / dt
        rates_[j] += rate_real * rate_real
        limit_[j] += abs(rate_real) >= AT_LIMIT * q.gear.max_rate_rad_s
        # NaN or inf anywhere makes this sum non-finite; so does a runaway yaw rate.  The
        # first such step is kept (the general loop names the state when it matters).
        probe = rn + pn + dn + cn
        failed = (probe - probe != 0.0) | (abs(rn) > q.max_yaw_rate_rad_s)
        bad_[j] += (bad_[j] == 0.0) * failed * (k + 1.0)
        r_[j], psi_[j], delta_[j], c_[j] = rn, pn, dn, cn
        if track:
            heads_[0, j] = psi
            heads_[1, j] = psi + half * a_p
            heads_[2, j] = psi + half * b_p
            heads_[3, j] = psi + dt * c_p


@_inline
def _lane_excitation(exc, rows, yaw, k, n_steps, n, d0_, dm_, d1_):
    """Each lane's yaw excitation at ``t``, ``t + dt/2``, ``t + dt`` of step ``k``
    (gathers from its row), apart from the arithmetic so that the lane loops are
    unit-stride."""
    for j in range(n):
        d0_[j] = exc[rows[j], yaw, 2 * k]
    if k < n_steps:
        for j in range(n):
            dm_[j] = exc[rows[j], yaw, 2 * k + 1]
            d1_[j] = exc[rows[j], yaw, 2 * k + 2]


@_inline
def _lane_record(q, n, lane_slots, rec, k, r_, psi_, delta_, c_, dc_, d0_, psi_d_, r_d_,
                 a_d_):
    """The signals of the recorded lanes at step ``k`` (:func:`record_signals`)."""
    for j in range(n):
        slot = lane_slots[j]
        if slot >= 0:
            rj, pj, cj = r_[j], psi_[j], c_[j]
            psi_d, r_d, a_d = _lane_value(psi_d_, j), _lane_value(r_d_, j), _lane_value(a_d_, j)
            ej = heading_error(pj, psi_d)
            # Recomputed (the same bits) rather than stored by the loop above.
            _, sj, hj = _sm_command(rj, ej, cj, r_d, a_d, q)
            # Plain locals as arguments: with the array reads and the conditional
            # written into the call, the inlined record's writes were lost (numba
            # 0.68, caught by tests/test_core.py).
            dj, uj, wj = delta_[j], dc_[j], d0_[j]
            gj = cj if q.ctl.adaptive else math.nan
            record_signals(rec, slot, k, pj, rj, dj, uj, wj, psi_d, sj, gj, hj)


@_inline
def _lane_finish(n, runs, status, bad_, sums, rates_, acc, worst_, limit_):
    """Each lane's status and sums into its run's row of ``status`` and ``acc``."""
    for j in range(n):
        i = runs[j]
        status[i] = int(bad_[j])
        sums[S_RUDDER_RATE, j] = rates_[j]
        for m in range(S_NDO + 1):
            acc[i, m] = sums[m, j]
        acc[i, S_MAX] = worst_[j]
        acc[i, S_LIMIT] = limit_[j]


@_inline
def _lane_arrays(n, c0):
    """The 1-DOF lane loops' per-lane arrays, ``(r, psi, delta, c, rates, limit, worst,
    bad, d0, dm, d1, dc, rate)``: zeros, but the controller state ``c0``."""
    return (np.zeros(n), np.zeros(n), np.zeros(n), np.full(n, c0), np.zeros(n), np.zeros(n),
            np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
            np.zeros(n))


@_jit
def _lane_block(q, runs, rows, exc, psi_ref, r_ref, a_ref, dt, n_steps, per_stage,
                slots, rec, acc, status):
    """Integrate the runs ``runs`` (same parameters ``q``, controller among them) together.

    ``q`` comes in as an argument, a tuple of scalars, so that the compiler knows it
    invariant and hoists the kernels' divisions by parameters out of the loops.
    """
    n = runs.shape[0]
    yaw = exc.shape[1] - 1
    (r_, psi_, delta_, c_, rates_, limit_, worst_, bad_, d0_, dm_, d1_, dc_,
     rate_) = _lane_arrays(n, q.ctl.initial)
    heads_ = np.zeros((4, 0))
    sums = np.zeros((S_NDO + 1, n))  # the sums up to the NDO estimate's; the others apart
    lane_slots = slots[runs]
    records = (lane_slots >= 0).any()
    for k in range(n_steps + 1):
        psi_d = psi_ref[k]
        r_d = r_ref[k]
        a_d = a_ref[k]
        _lane_excitation(exc, rows, yaw, k, n_steps, n, d0_, dm_, d1_)
        # The commands and the metric sums: one loop over the lanes without branches,
        # which the compiler vectorises (the variant loop-invariant).
        _lane_commands(q, n, r_, psi_, delta_, c_, d0_, dc_, rate_, sums, worst_,
                       psi_d, r_d, a_d)
        if records:
            _lane_record(q, n, lane_slots, rec, k, r_, psi_, delta_, c_, dc_, d0_, psi_d,
                         r_d, a_d)
        if k == n_steps:
            break
        _rk4_lanes(per_stage, q, r_, psi_, delta_, c_, rates_, limit_, bad_, d0_, dm_,
                   d1_, dc_, rate_, n, k, psi_d, r_d, a_d, dt, False, heads_)
    _lane_finish(n, runs, status, bad_, sums, rates_, acc, worst_, limit_)


@_jit
def _blocks(groups, lanes):
    """The runs in order of ``groups`` (stable) and, in that order, the start and stop of
    each block of up to ``lanes`` runs with the same group."""
    order = np.argsort(groups, kind="mergesort")
    n_runs = groups.shape[0]
    bounds = np.empty((n_runs, 2), dtype=np.int64)
    count = 0
    start = 0
    while start < n_runs:
        group = groups[order[start]]
        stop = start
        while stop < n_runs and stop - start < lanes and groups[order[stop]] == group:
            stop += 1
        bounds[count, 0] = start
        bounds[count, 1] = stop
        count += 1
        start = stop
    return order, bounds[:count]


@_inline
def _lane_params(a):
    """A row's :class:`LaneParameters`: scalars, loop-invariant, no reference counting in
    the loops (both lane loops)."""
    c, p, g = ROW_CTL, ROW_PLANT, ROW_GEAR
    return LaneParameters(
        ctl.SlidingModeParameters(a[c], a[c + 1], a[c + 2], a[c + 3], a[c + 4], a[c + 5],
                                  a[c + 6], a[c + 7], a[c + 8], a[c + 9], a[c + 10],
                                  a[c + 11], a[c + 12], a[c + 13], a[c + 14] > 0.0,
                                  a[c + 15] > 0.0),
        ve.YawParameters(a[p], a[p + 1], a[p + 2], a[p + 3]),
        kn.SteeringParameters(a[g], a[g + 1], a[g + 2], a[g + 3], a[g + 4] > 0.0),
        a[ROW_MAX_R])


@_jit
def _lane_all(groups, params, rows, exc, psi_ref, r_ref, a_ref, dt, n_steps, per_stage,
              slots, rec, acc, status, lanes):
    """Blocks of up to ``lanes`` runs with identical parameters (``groups``), in turn."""
    order, bounds = _blocks(groups, lanes)
    for b in range(bounds.shape[0]):
        runs = order[bounds[b, 0]:bounds[b, 1]].copy()
        q = _lane_params(params[runs[0]])
        _lane_block(q, runs, rows[runs], exc, psi_ref, r_ref, a_ref, dt,
                    n_steps, per_stage, slots, rec, acc, status)


# ---------------------------------------------------------------------------------------
# The guided lane loop: the lane loop with a route (issue 22)
# ---------------------------------------------------------------------------------------

ST_U, ST_V, ST_PHI, ST_PSI = range(4)
N_ST = 4
"""What the guided 4-DOF lane loop keeps of each RK4 stage for the track, by index:
``u, v, phi, psi`` (of stage ``i`` and lane ``j`` in row ``Z_STAGE + i * N_ST + m``)."""


@_inline
def _track_rate(u, v, psi, near, env, opt):
    """``(north', east', here)`` of a ship moving at ``(u, v)`` through the water on heading
    ``psi``: the general loop's :func:`~seapilot.sim.loop.track_rate`, with the cosine
    and sine, as there, from the step's first stage (``near``, its ``(psi, cos psi, sin
    psi)``; ``lp.NO_NEAR`` for the first stage itself) through
    :func:`seapilot.angles.cos_sin_near`, so the bits are the general loop's; ``here`` is
    this stage's ``near``."""
    cos_psi, sin_psi = lp.cos_sin_near(psi, near[0], near[1], near[2])
    rate_n, rate_e = lp.track_rate(u, v, cos_psi, sin_psi, env, opt)
    return rate_n, rate_e, (psi, cos_psi, sin_psi)


@_inline
def _track_step(north_, east_, j, a_n, a_e, b_n, b_e, c_n, c_e, e_n, e_e, dt):
    """Lane ``j``'s track one RK4 step on from the rates of its four stages."""
    sixth = dt / 6.0
    north_[j] = north_[j] + sixth * (a_n + 2.0 * b_n + 2.0 * c_n + e_n)
    east_[j] = east_[j] + sixth * (a_e + 2.0 * b_e + 2.0 * c_e + e_e)


@_inline
def _track_lanes(n, speed, env, opt, heads_, north_, east_, dt):
    """The RK4 step of every 1-DOF lane's track (``u = speed``, ``v = 0``) from the
    headings of its stages (``heads_``, written by :func:`_rk4_lanes`): apart from that
    step, so that its loop keeps vectorising (``cos`` and ``sin`` are calls)."""
    for j in range(n):
        a_n, a_e, near = _track_rate(speed, 0.0, heads_[0, j], lp.NO_NEAR, env, opt)
        b_n, b_e, _ = _track_rate(speed, 0.0, heads_[1, j], near, env, opt)
        c_n, c_e, _ = _track_rate(speed, 0.0, heads_[2, j], near, env, opt)
        e_n, e_e, _ = _track_rate(speed, 0.0, heads_[3, j], near, env, opt)
        _track_step(north_, east_, j, a_n, a_e, b_n, b_e, c_n, c_e, e_n, e_e, dt)


@_inline
def _stage_track_rate4(lay, speed, y, z, i, j, near, env, opt):
    """:func:`_track_rate` of RK4 stage ``i`` of 4-DOF lane ``j`` (its ``u, v, phi, psi``
    in the rows from ``Z_STAGE``), the velocity through the water as the general loop's
    (:func:`seapilot.sim.loop._velocity` of the plant state ``y`` they are copied into)."""
    at = (Z_STAGE + i * N_ST) * LANES + j
    psi = z[at + ST_PSI * LANES]
    y[lay.yaw] = psi
    y[lay.surge] = z[at + ST_U * LANES]
    y[lay.sway] = z[at + ST_V * LANES]
    y[lay.roll] = z[at + ST_PHI * LANES]
    u, v = lp._velocity(lay, speed, y)
    return _track_rate(u, v, psi, near, env, opt)


@_inline
def _track_lanes4(lay, speed, env, opt, z, n, north_, east_, y, dt):
    """:func:`_track_lanes` for the 4-DOF lanes (the stages' states written by
    :func:`_rk4_lanes4_track`)."""
    for j in range(n):
        a_n, a_e, near = _stage_track_rate4(lay, speed, y, z, 0, j, lp.NO_NEAR, env, opt)
        b_n, b_e, _ = _stage_track_rate4(lay, speed, y, z, 1, j, near, env, opt)
        c_n, c_e, _ = _stage_track_rate4(lay, speed, y, z, 2, j, near, env, opt)
        e_n, e_e, _ = _stage_track_rate4(lay, speed, y, z, 3, j, near, env, opt)
        _track_step(north_, east_, j, a_n, a_e, b_n, b_e, c_n, c_e, e_n, e_e, dt)


@_inline
def _guide_lanes(n, k, runs, lane_slots, lay, speed, y, u_, v_, phi_, psi_, north_, east_,
                 law, g, route, start, gs, env, opt, psi_d_, r_d_, a_d_, target_, xte, rec):
    """The guidance stage of every lane at step ``k``, as the general loop's: the course
    over ground of its state (:func:`seapilot.sim.loop.course_over_ground`, with the
    current) and :func:`~seapilot.control.guidance.guidance_order` at its position (the
    track plus the route's ``start``) give its ``psi_d, r_d, a_d`` and the order its
    reference model moves toward; the cross-track error into ``xte``, the guidance
    signals of a recorded run into ``rec``."""
    for j in range(n):
        psi = psi_[j]
        y[lay.yaw] = psi
        if lay.surge >= 0:
            y[lay.surge] = u_[j]
            y[lay.sway] = v_[j]
        if lay.roll >= 0:
            y[lay.roll] = phi_[j]
        chi = lp.course_over_ground(lay, speed, y, env, opt)
        psi_d, r_d, a_d, y_e, along, leg, target = guidance_order(
            law, g, route, start[0] + north_[j], start[1] + east_[j], chi, psi, gs[j],
            opt.dt_s)
        psi_d_[j], r_d_[j], a_d_[j], target_[j] = psi_d, r_d, a_d, target
        xte[runs[j], k] = y_e
        slot = lane_slots[j]
        if slot >= 0:
            lp._record_guidance(rec, slot, k, y_e, along, leg, chi)
            rec[slot, R_NORTH, k] = north_[j]
            rec[slot, R_EAST, k] = east_[j]
            if opt.has_environment:  # no wind on these loops: no wind loads
                for i in range(3):
                    rec[slot, R_WIND + i, k] = 0.0


@_inline
def _reference_lanes(g, n, psi_d_, r_d_, a_d_, target_, gs):
    """Every lane's reference model one step on toward its order: substep by substep,
    each a loop over the lanes that vectorises (a lane alone would wait on the chain of
    its own substeps); the result into the lanes' guidance state."""
    for _ in range(g.substeps):
        for j in range(n):
            psi_d_[j], r_d_[j], a_d_[j] = reference_substep(
                psi_d_[j], r_d_[j], a_d_[j], target_[j], g.c0, g.c1, g.c2,
                g.max_rate_rad_s, g.max_accel_rad_s2, g.substep_s)
    for j in range(n):
        gs[j, G_PSI] = psi_d_[j]
        gs[j, G_RATE] = r_d_[j]
        gs[j, G_ACCEL] = a_d_[j]


@_inline
def _guidance_arrays(n, g0):
    """A guided block's per-lane arrays: ``(psi_d, r_d, a_d, target, north, east)`` and
    the guidance state of each lane (rows), from ``g0``."""
    gs = np.empty((n, g0.shape[0]))
    for j in range(n):
        gs[j, :] = g0
    return (np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
            gs)


@_jit
def _lane_guided_block(q, speed, runs, rows, exc, x0, lay, law, g, route, g0, start,
                       env, opt, slots, rec, xte, acc, status):
    """:func:`_lane_block` with the runs' heading reference from the guidance ``law`` on
    ``route`` (and the track it reads), as the general loop's guidance stage.

    Each step: the guidance stage of every lane (:func:`_guide_lanes`: ``psi_d, r_d,
    a_d`` and the cross-track error into ``xte``), the commands and sums, the RK4 step of
    every lane, the track's, and every lane's reference model advanced together
    (:func:`_reference_lanes`).  ``x0`` is the plant's initial state (layout ``lay``),
    ``g0`` the guidance state's, ``env`` and ``opt`` the general loop's
    :class:`~seapilot.sim.loop.EnvironmentParameters` and
    :class:`~seapilot.sim.loop.LoopOptions`.
    """
    n = runs.shape[0]
    yaw = exc.shape[1] - 1
    dt = opt.dt_s
    n_steps = opt.n_steps
    (r_, psi_, delta_, c_, rates_, limit_, worst_, bad_, d0_, dm_, d1_, dc_,
     rate_) = _lane_arrays(n, q.ctl.initial)
    r_[:] = x0[lay.yaw_rate]
    psi_[:] = x0[lay.yaw]
    psi_d_, r_d_, a_d_, target_, north_, east_, gs = _guidance_arrays(n, g0)
    heads_ = np.zeros((4, n))
    y = np.zeros(lp.Y_SIZE)  # a lane's plant state, for the velocity through the water
    sums = np.zeros((S_NDO + 1, n))
    lane_slots = slots[runs]
    records = (lane_slots >= 0).any()
    for k in range(n_steps + 1):
        _guide_lanes(n, k, runs, lane_slots, lay, speed, y, psi_, psi_, psi_, psi_, north_,
                     east_, law, g, route, start, gs, env, opt, psi_d_, r_d_, a_d_, target_,
                     xte, rec)
        _lane_excitation(exc, rows, yaw, k, n_steps, n, d0_, dm_, d1_)
        _lane_commands(q, n, r_, psi_, delta_, c_, d0_, dc_, rate_, sums, worst_,
                       psi_d_, r_d_, a_d_)
        if records:
            _lane_record(q, n, lane_slots, rec, k, r_, psi_, delta_, c_, dc_, d0_, psi_d_,
                         r_d_, a_d_)
        if k == n_steps:
            break
        _rk4_lanes(opt.per_stage, q, r_, psi_, delta_, c_, rates_, limit_, bad_, d0_, dm_,
                   d1_, dc_, rate_, n, k, psi_d_, r_d_, a_d_, dt, True, heads_)
        _track_lanes(n, speed, env, opt, heads_, north_, east_, dt)
        if g.reference:
            _reference_lanes(g, n, psi_d_, r_d_, a_d_, target_, gs)
    _lane_finish(n, runs, status, bad_, sums, rates_, acc, worst_, limit_)


@_jit
def _lane_guided_all(groups, params, rows, exc, x0, lay, law, g, route, g0, start, env, opt,
                     slots, rec, xte, acc, status, lanes):
    """Blocks of up to ``lanes`` guided runs with identical parameters (``groups``; a
    row is the lane row and the plant's speed), in turn."""
    order, bounds = _blocks(groups, lanes)
    for b in range(bounds.shape[0]):
        runs = order[bounds[b, 0]:bounds[b, 1]].copy()
        q = _lane_params(params[runs[0]])
        speed = params[runs[0], N_LANE_PARAMS]
        _lane_guided_block(q, speed, runs, rows[runs], exc, x0, lay, law, g, route, g0,
                           start, env, opt, slots, rec, xte, acc, status)


# ---------------------------------------------------------------------------------------
# The 4-DOF lane loop: FourDofModel, sliding-mode family, perfect sensors
# ---------------------------------------------------------------------------------------

@_inline
def _row22(a, o):
    """``a[o:o + 22]`` as a tuple of scalars (a force-matrix row, loop-invariant)."""
    return (a[o], a[o + 1], a[o + 2], a[o + 3], a[o + 4], a[o + 5], a[o + 6], a[o + 7],
            a[o + 8], a[o + 9], a[o + 10], a[o + 11], a[o + 12], a[o + 13], a[o + 14],
            a[o + 15], a[o + 16], a[o + 17], a[o + 18], a[o + 19], a[o + 20], a[o + 21])


@_llvm_inline
def _lane4_rhs(per_stage, u, v, p, r, b, psi, delta, c, dy, dk, dn, delta_c, rate,
               psi_d, r_d, a_d, q, w, f, mi):
    """Derivatives of ``(u, v, p, r, phi, psi, delta, controller state)`` of one run.

    The terms of :func:`_derivative` for the 4-DOF plant, in its order; ``w`` is the
    plant's scalars, ``f`` and ``mi`` its force and inverse mass matrices as tuples.
    """
    if per_stage:
        delta_c = _sm_command(r, heading_error(psi, psi_d), c, r_d, a_d, q)[0]
    if q.gear.holds_rate:
        ddelta = rate
    else:
        ddelta = _gear_rate(delta, delta_c, q.gear)
    # No rudder flow angle (its atan2 would keep the loop from vectorising): a plant with
    # it takes the general loop.
    au, av, ap, ar = _fourdof_called(u, v, p, r, b, delta, dy, dk, dn, f, mi, w.thrust_n,
                                     False, w.lever_m, w.depth_m, w.stall_rad,
                                     w.pressure_area_per_u2, w.lift_slope_per_rad, w.cd0,
                                     w.induced_drag_factor)
    return (au, av, ap, ar, p, r, ddelta,
            _lane_control_rate(q, r, psi, delta, c, psi_d, r_d))


# Rows of the 4-DOF lane loop's work array (each row LANES wide): the eight states, the
# sums the RK4 step accumulates, the excitation at t, t + dt/2, t + dt and the command.
Z_ROWS = ("u", "v", "p", "r", "phi", "psi", "delta", "c", "rates", "limit", "bad",
          *(f"excitation_{i}" for i in range(9)), "command", "rate", "s", "d_hat",
          *(f"sum_{name}" for name in SUMS),
          *(f"stage_{i}_{m}" for i in range(4) for m in ("u", "v", "phi", "psi")))
"""The rows by name: the eight states, the sums the RK4 step accumulates, the excitation
(sway, roll, yaw) at ``t``, ``t + dt/2``, ``t + dt``, the command and held rate, the
sliding variable and NDO estimate, the :data:`SUMS` accumulators, then (a guided block's)
the ``u, v, phi, psi`` of each RK4 stage for the track (:data:`N_ST`)."""
(Z_U, Z_V, Z_P, Z_R, Z_PHI, Z_PSI, Z_DELTA, Z_C, Z_RATES, Z_LIMIT, Z_BAD, Z_EX, Z_DC, Z_RATE,
 Z_S, Z_DHAT, Z_SUM) = (Z_ROWS.index(name) for name in (
     "u", "v", "p", "r", "phi", "psi", "delta", "c", "rates", "limit", "bad", "excitation_0",
     "command", "rate", "s", "d_hat", f"sum_{SUMS[0]}"))
Z_STAGE = Z_ROWS.index("stage_0_u")
N_Z = len(Z_ROWS)


@_inline
def _rk4_lane4(per_stage, q, w, f, mi, z, j, k, psi_d_, r_d_, a_d_, dt):
    """One RK4 step of lane ``j`` of the 4-DOF plant, rudder stop and bounds, into the
    work array; returns the ``u, v, phi, psi`` of its four stages, stage by stage (for
    the track of a guided block; unused, they cost nothing)."""
    half = 0.5 * dt
    sixth = dt / 6.0
    n = LANES
    u, v, p, r = z[Z_U * n + j], z[Z_V * n + j], z[Z_P * n + j], z[Z_R * n + j]
    b, psi, delta, c = (z[Z_PHI * n + j], z[Z_PSI * n + j], z[Z_DELTA * n + j],
                        z[Z_C * n + j])
    dcj, rate = z[Z_DC * n + j], z[Z_RATE * n + j]
    psi_d, r_d, a_d = _lane_value(psi_d_, j), _lane_value(r_d_, j), _lane_value(a_d_, j)
    e0 = Z_EX * n + j
    k1 = _lane4_rhs(per_stage, u, v, p, r, b, psi, delta, c, z[e0], z[e0 + n],
                    z[e0 + 2 * n], dcj, rate, psi_d, r_d, a_d, q, w, f, mi)
    k2 = _lane4_rhs(per_stage, u + half * k1[0], v + half * k1[1], p + half * k1[2],
                    r + half * k1[3], b + half * k1[4], psi + half * k1[5],
                    delta + half * k1[6], c + half * k1[7], z[e0 + 3 * n], z[e0 + 4 * n],
                    z[e0 + 5 * n], dcj, rate, psi_d, r_d, a_d, q, w, f, mi)
    k3 = _lane4_rhs(per_stage, u + half * k2[0], v + half * k2[1], p + half * k2[2],
                    r + half * k2[3], b + half * k2[4], psi + half * k2[5],
                    delta + half * k2[6], c + half * k2[7], z[e0 + 3 * n], z[e0 + 4 * n],
                    z[e0 + 5 * n], dcj, rate, psi_d, r_d, a_d, q, w, f, mi)
    k4 = _lane4_rhs(per_stage, u + dt * k3[0], v + dt * k3[1], p + dt * k3[2],
                    r + dt * k3[3], b + dt * k3[4], psi + dt * k3[5], delta + dt * k3[6],
                    c + dt * k3[7], z[e0 + 6 * n], z[e0 + 7 * n], z[e0 + 8 * n], dcj,
                    rate, psi_d, r_d, a_d, q, w, f, mi)
    # k1 + 2 k2 + 2 k3 + k4, summed in that order as the other paths do.
    un = u + sixth * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
    vn = v + sixth * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
    pn = p + sixth * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
    rn = r + sixth * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3])
    bn = b + sixth * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4])
    psin = psi + sixth * (k1[5] + 2.0 * k2[5] + 2.0 * k3[5] + k4[5])
    dn = rudder_stop(delta + sixth * (k1[6] + 2.0 * k2[6] + 2.0 * k3[6] + k4[6]),
                     q.gear.max_angle_rad)
    cn = c + sixth * (k1[7] + 2.0 * k2[7] + 2.0 * k3[7] + k4[7])
    if q.ctl.adaptive:
        cn = min(max(cn, q.ctl.eta_min), q.ctl.eta_max)
    rate_real = (dn - delta) / dt
    z[Z_RATES * n + j] += rate_real * rate_real
    z[Z_LIMIT * n + j] += abs(rate_real) >= AT_LIMIT * q.gear.max_rate_rad_s
    # As _rk4_lanes: the first non-finite or runaway step is kept, the general loop
    # names the state.
    probe = un + vn + pn + rn + bn + psin + dn + cn
    failed = (probe - probe != 0.0) | (abs(rn) > q.max_yaw_rate_rad_s)
    bad = z[Z_BAD * n + j]
    z[Z_BAD * n + j] = bad + (bad == 0.0) * failed * (k + 1.0)
    z[Z_U * n + j], z[Z_V * n + j], z[Z_P * n + j], z[Z_R * n + j] = un, vn, pn, rn
    z[Z_PHI * n + j], z[Z_PSI * n + j], z[Z_DELTA * n + j], z[Z_C * n + j] = (bn, psin,
                                                                              dn, cn)
    return (u, v, b, psi, u + half * k1[0], v + half * k1[1], b + half * k1[4],
            psi + half * k1[5], u + half * k2[0], v + half * k2[1], b + half * k2[4],
            psi + half * k2[5], u + dt * k3[0], v + dt * k3[1], b + dt * k3[4],
            psi + dt * k3[5])


@_inline
def _rk4_lanes4(per_stage, q, w, f, mi, z, k, psi_d_, r_d_, a_d_, dt):
    """One RK4 step of all :data:`LANES` lanes of the 4-DOF plant, rudder stop and bounds
    (each lane's heading reference as :func:`_lane_commands` reads it).

    ``z`` is the work array, row ``i`` of lane ``j`` at ``z[i * LANES + j]``: one array
    and a constant trip count, so that the compiler can prove the rows apart and
    vectorise across lanes without run-time alias checks (with a row per array there are
    too many).  As :func:`_rk4_lanes`: shared parameters, the variant among them.
    """
    for j in range(LANES):
        _rk4_lane4(per_stage, q, w, f, mi, z, j, k, psi_d_, r_d_, a_d_, dt)


@_inline
def _rk4_lanes4_track(per_stage, q, w, f, mi, z, k, psi_d_, r_d_, a_d_, dt):
    """:func:`_rk4_lanes4` with the ``u, v, phi, psi`` of each stage into the rows from
    ``Z_STAGE``, for the track (a function of its own: the stores in the loop without a
    route, even never made, slowed it by 10 %)."""
    for j in range(LANES):
        stages = _rk4_lane4(per_stage, q, w, f, mi, z, j, k, psi_d_, r_d_, a_d_, dt)
        for m in range(4 * N_ST):
            z[(Z_STAGE + m) * LANES + j] = stages[m]


@_inline
def _lane4_command(q, z, psi_d_, r_d_, a_d_, u0):
    """The command of every lane at the step's start, and the sums of the state there.

    A loop over all :data:`LANES` lanes with a constant trip count and no branch that
    depends on a lane (the variant is the same in all), so that it vectorises as far as its
    kernels do (``tanh`` is the one call).  Sums in the order of the general loop.
    """
    n = LANES
    for j in range(LANES):
        u, r, b = z[Z_U * n + j], z[Z_R * n + j], z[Z_PHI * n + j]
        psi, delta, c = z[Z_PSI * n + j], z[Z_DELTA * n + j], z[Z_C * n + j]
        psi_d, r_d, a_d = _lane_value(psi_d_, j), _lane_value(r_d_, j), _lane_value(a_d_, j)
        e = heading_error(psi, psi_d)
        dcj, s, d_hat = _sm_command(r, e, c, r_d, a_d, q)
        d0 = z[(Z_EX + 2) * n + j]
        z[(Z_SUM + S_YAW) * n + j] += e * e
        z[(Z_SUM + S_MAX) * n + j] = max(z[(Z_SUM + S_MAX) * n + j], abs(e))
        z[(Z_SUM + S_RATE) * n + j] += r * r
        z[(Z_SUM + S_RUDDER) * n + j] += delta * delta
        z[(Z_SUM + S_WAVE) * n + j] += d0 * d0
        z[(Z_SUM + S_NDO) * n + j] += d_hat * d_hat if q.ctl.observer else 0.0
        z[(Z_SUM + S_ROLL) * n + j] += b * b
        z[(Z_SUM + S_SPEED) * n + j] += u0 - u
        z[Z_DC * n + j] = dcj
        z[Z_S * n + j] = s
        z[Z_DHAT * n + j] = d_hat
        hold = _gear_rate(delta, dcj, q.gear)
        z[Z_RATE * n + j] = hold if q.gear.holds_rate else 0.0


@_inline
def _lane4_excitation(z, exc, rows, n, k, n_steps):
    """The 4-DOF lanes' excitation of step ``k`` gathered into the work array (the runs'
    lanes only)."""
    L = LANES
    n_exc = exc.shape[1]
    samples = 3 if k < n_steps else 1
    for j in range(n):
        row = rows[j]
        for i in range(samples):
            at = (Z_EX + 3 * i) * L + j
            if n_exc == 3:
                z[at] = exc[row, 0, 2 * k + i]
                z[at + L] = exc[row, 1, 2 * k + i]
            z[at + 2 * L] = exc[row, n_exc - 1, 2 * k + i]


@_inline
def _lane4_record(q, z, n, runs, slots, rec, k, psi_d_):
    """The signals of the recorded 4-DOF lanes at step ``k``."""
    L = LANES
    for j in range(n):
        slot = slots[runs[j]]
        if slot >= 0:
            # Plain locals as arguments (see _lane_record): with the reference's read
            # written into the call, the inlined record's writes were lost (numba 0.68,
            # caught by tests/test_lane_bits.py).
            c = z[Z_C * L + j]
            gj = c if q.ctl.adaptive else math.nan
            pj, rj, dj, uj = z[Z_PSI * L + j], z[Z_R * L + j], z[Z_DELTA * L + j], z[Z_DC * L + j]
            wj, sj, hj = z[(Z_EX + 2) * L + j], z[Z_S * L + j], z[Z_DHAT * L + j]
            psi_d = _lane_value(psi_d_, j)
            record_signals(rec, slot, k, pj, rj, dj, uj, wj, psi_d, sj, gj, hj)
            rec[slot, R_SURGE, k] = z[Z_U * L + j]
            rec[slot, R_SWAY, k] = z[Z_V * L + j]
            rec[slot, R_ROLL_RATE, k] = z[Z_P * L + j]
            rec[slot, R_ROLL, k] = z[Z_PHI * L + j]


@_inline
def _lane4_finish(z, n, runs, status, acc):
    """Each 4-DOF lane's status and sums into its run's row of ``status`` and ``acc``."""
    L = LANES
    for j in range(n):
        i = runs[j]
        status[i] = int(z[Z_BAD * L + j])
        for m in range(N_SUMS):
            acc[i, m] = z[(Z_SUM + m) * L + j]
        acc[i, S_RUDDER_RATE] = z[Z_RATES * L + j]
        acc[i, S_LIMIT] = z[Z_LIMIT * L + j]


@_jit
def _lane4_block(q, w, f, mi, runs, rows, exc, psi_ref, r_ref, a_ref, dt, n_steps,
                 per_stage, slots, rec, acc, status):
    """Integrate the 4-DOF runs ``runs`` (at most :data:`LANES`; same parameters,
    controller among them) together.

    ``q`` (controller and steering machine, as :func:`_lane_block`), ``w`` (the plant's
    scalars) and the matrices ``f`` and ``mi`` come in as tuples of scalars: loop-invariant.
    The lanes past ``len(runs)`` hold a ship at rest in still water (no excitation, no
    command), integrated alongside and never read: every lane's arithmetic is the same
    vector code, whatever the number of runs in the block.  A step: the excitation
    gathered into the work array (the runs' lanes only), the command and sums of every
    lane, the recorded runs' signals, the RK4 step of every lane.
    """
    n = runs.shape[0]
    L = LANES
    z = np.zeros(Z_STAGE * L)  # without a route, no stage rows for the track
    z[Z_U * L:(Z_U + 1) * L] = w.speed_m_s
    z[Z_C * L:(Z_C + 1) * L] = q.ctl.initial
    u0 = w.speed_m_s
    recorded = False
    for j in range(n):
        recorded = recorded or slots[runs[j]] >= 0
    for k in range(n_steps + 1):
        psi_d = psi_ref[k]
        r_d = r_ref[k]
        a_d = a_ref[k]
        _lane4_excitation(z, exc, rows, n, k, n_steps)
        _lane4_command(q, z, psi_d, r_d, a_d, u0)
        if recorded:
            _lane4_record(q, z, n, runs, slots, rec, k, psi_d)
        if k == n_steps:
            break
        # Constant sampling in each branch (the per-stage command's tanh is a call); the
        # variant, the same in every lane, is left to the compiler.
        if per_stage:
            _rk4_lanes4(True, q, w, f, mi, z, k, psi_d, r_d, a_d, dt)
        else:
            _rk4_lanes4(False, q, w, f, mi, z, k, psi_d, r_d, a_d, dt)
    _lane4_finish(z, n, runs, status, acc)


@_jit
def _lane4_guided_block(q, w, f, mi, runs, rows, exc, x0, lay, law, g, route, g0, start,
                        env, opt, slots, rec, xte, acc, status):
    """:func:`_lane4_block` with a route, as :func:`_lane_guided_block` is
    :func:`_lane_block` with one: the lanes start from the plant state ``x0`` (the idle
    lanes too, in still water, steered toward a zero reference they keep: never read);
    the lanes' heading reference, guidance state and track in arrays of their own (not
    rows of the work array, which the compiler then proves apart from them)."""
    n = runs.shape[0]
    L = LANES
    dt = opt.dt_s
    n_steps = opt.n_steps
    z = np.zeros(N_Z * L)
    for row, i in ((Z_U, lay.surge), (Z_V, lay.sway), (Z_P, lay.roll_rate),
                   (Z_R, lay.yaw_rate), (Z_PHI, lay.roll), (Z_PSI, lay.yaw)):
        z[row * L:(row + 1) * L] = x0[i]
    z[Z_C * L:(Z_C + 1) * L] = q.ctl.initial
    u0 = x0[lay.surge]
    psi_d_, r_d_, a_d_, target_, north_, east_, gs = _guidance_arrays(L, g0)
    y = np.zeros(lp.Y_SIZE)  # a lane's plant state, for the velocity through the water
    lane_slots = slots[runs]
    recorded = (lane_slots >= 0).any()
    # The lanes' states as rows of the work array (views, read by the guidance stage).
    u_, v_ = z[Z_U * L:(Z_U + 1) * L], z[Z_V * L:(Z_V + 1) * L]
    phi_, psi_ = z[Z_PHI * L:(Z_PHI + 1) * L], z[Z_PSI * L:(Z_PSI + 1) * L]
    for k in range(n_steps + 1):
        _guide_lanes(n, k, runs, lane_slots, lay, w.speed_m_s, y, u_, v_, phi_, psi_, north_,
                     east_, law, g, route, start, gs, env, opt, psi_d_, r_d_, a_d_, target_,
                     xte, rec)
        _lane4_excitation(z, exc, rows, n, k, n_steps)
        _lane4_command(q, z, psi_d_, r_d_, a_d_, u0)
        if recorded:
            _lane4_record(q, z, n, runs, slots, rec, k, psi_d_)
        if k == n_steps:
            break
        if opt.per_stage:
            _rk4_lanes4_track(True, q, w, f, mi, z, k, psi_d_, r_d_, a_d_, dt)
        else:
            _rk4_lanes4_track(False, q, w, f, mi, z, k, psi_d_, r_d_, a_d_, dt)
        _track_lanes4(lay, w.speed_m_s, env, opt, z, n, north_, east_, y, dt)
        if g.reference:
            _reference_lanes(g, n, psi_d_, r_d_, a_d_, target_, gs)
    _lane4_finish(z, n, runs, status, acc)


@_jit
def _lane4_all(groups, params, rows, exc, psi_ref, r_ref, a_ref, dt, n_steps, per_stage,
               slots, rec, acc, status, lanes):
    """Blocks of up to ``lanes`` 4-DOF runs with identical parameters (``groups``), in turn."""
    order, bounds = _blocks(groups, lanes)
    for b in range(bounds.shape[0]):
        runs = order[bounds[b, 0]:bounds[b, 1]].copy()
        q, w, f, mi = _lane4_params(params[runs[0]])
        _lane4_block(q, w, f, mi, runs, rows[runs], exc, psi_ref, r_ref, a_ref,
                     dt, n_steps, per_stage, slots, rec, acc, status)


@_jit
def _lane4_guided_all(groups, params, rows, exc, x0, lay, law, g, route, g0, start, env,
                      opt, slots, rec, xte, acc, status, lanes):
    """Blocks of up to ``lanes`` guided 4-DOF runs with identical parameters
    (``groups``), in turn."""
    order, bounds = _blocks(groups, lanes)
    for b in range(bounds.shape[0]):
        runs = order[bounds[b, 0]:bounds[b, 1]].copy()
        q, w, f, mi = _lane4_params(params[runs[0]])
        _lane4_guided_block(q, w, f, mi, runs, rows[runs], exc, x0, lay, law, g, route, g0,
                            start, env, opt, slots, rec, xte, acc, status)


@_inline
def _lane4_params(a):
    """A 4-DOF row's ``(q, w, f, mi)``: :class:`LaneParameters`, :class:`FourDofScalars`,
    the force and inverse mass matrices as tuples of scalars (loop-invariant)."""
    q = _lane_params(a)
    o = P4_SCALARS
    w = FourDofScalars(a[o], a[o + 1], a[o + 2], a[o + 3], a[o + 4], a[o + 5], a[o + 6],
                       a[o + 7], a[o + 8], a[o + 9])
    o = P4_FORCE
    f = (_row22(a, o), _row22(a, o + 22), _row22(a, o + 44), _row22(a, o + 66))
    o = P4_MASS
    mi = ((a[o], a[o + 1], a[o + 2], a[o + 3]), (a[o + 4], a[o + 5], a[o + 6], a[o + 7]),
          (a[o + 8], a[o + 9], a[o + 10], a[o + 11]),
          (a[o + 12], a[o + 13], a[o + 14], a[o + 15]))
    return q, w, f, mi


# ---------------------------------------------------------------------------------------
# Parameter tables and the dispatch of runs to the loops
# ---------------------------------------------------------------------------------------

def _by_id(components, build):
    """``build(c)`` of each distinct component (compared by id), in a dict by id."""
    out: dict[int, object] = {}
    for comp in components:
        if id(comp) not in out:
            out[id(comp)] = build(comp)
    return out


def _lane_row(con, plant, steering, dt_s, max_r) -> np.ndarray:
    """A lane's parameter row (see :data:`N_LANE_PARAMS`)."""
    q = con.kernel_parameters()
    p = plant.kernel_spec().parameters if type(plant) is ve.YawModel else (0.0,) * 4
    return np.array([*q, *p, *steering.kernel_parameters(dt_s), max_r], dtype=float)


def _lane_guided_row(con, plant, steering, dt_s, max_r) -> np.ndarray:
    """A guided lane's row: the lane's, then the plant's speed (for the track)."""
    return np.append(_lane_row(con, plant, steering, dt_s, max_r),
                     float(plant.kernel_spec().speed_m_s))


def _lane4_row(con, plant, steering, dt_s, max_r) -> np.ndarray:
    """A 4-DOF lane's row: the 1-DOF lane's, then the plant's scalars (the arguments of
    :func:`~seapilot.models.fourdof.fourdof_accelerations` after the matrices, and the
    speed), its force matrix and its inverse mass matrix, row by row."""
    k = plant.kernel_parameters()
    scalars = [float(v) for v in k[2:]] + [float(plant.speed_m_s)]
    return np.concatenate([_lane_row(con, plant, steering, dt_s, max_r), scalars,
                           k.force_matrix.reshape(-1), k.mass_inverse.reshape(-1)])


def environment_parameters(environment) -> lp.EnvironmentParameters:
    """The :class:`~seapilot.sim.loop.EnvironmentParameters` of a realised environment
    (None: no wind, no current), as the loops read them."""
    if environment is None:
        return lp.EnvironmentParameters(0, 0.0, 0.0, 0.0, 0.0, 0.0, lp.NO_WIND)
    wind, current = environment.wind, environment.current
    model, from_rad = (int(wind.model_code), float(wind.from_rad)) if wind is not None \
        else (0, 0.0)
    wp = (tuple(float(x) for x in wind.parameter_vector()) if wind is not None
          else lp.NO_WIND)
    speed, towards = ((float(current.speed_m_s), float(current.towards_rad))
                      if current is not None else (0.0, 0.0))
    return lp.EnvironmentParameters(model, from_rad, speed, towards,
                                    float(environment.current_north_m_s),
                                    float(environment.current_east_m_s), wp)


def _spec_functions(spec) -> tuple:
    """The spec's functions compiled (the loop is specialised on them)."""
    if isinstance(spec, kn.PlantKernel):
        return (kn.compiled(spec.derivative),)
    return tuple(kn.compiled(f) for f in (spec.command, spec.state_rate, spec.project,
                                          spec.update))


class _LoopCall(NamedTuple):
    """One call of a compiled loop and where it leaves its results (arrays in ``args``
    that the loop fills)."""

    loop: object
    args: tuple
    idx: np.ndarray
    """The batch's runs it integrates."""
    sums: np.ndarray
    """Their :data:`SUMS`, ``(len(idx), N_SUMS)``."""
    status: object
    """How they ended: the step of failure per run (lane loops), or a
    :class:`~seapilot.sim.loop.RunStatus` (the general loop)."""
    cross_track_m: np.ndarray | None = None
    """Their cross-track errors at every step, for a guided loop."""


class _Batch:
    """The arguments of every loop call of one :func:`integrate`, built once: what
    :func:`integrate` runs and what :func:`ready` asks the cache for."""

    def __init__(self, plants, steerings, controllers, table, rows, dt_s, n_steps, reference,
                 sampling, max_yaw_rate_rad_s, sensors, observer, keep, track, initial_state,
                 environment, guidance=None):
        self.plants, self.steerings, self.controllers = plants, steerings, controllers
        self.table = table
        self.rows = np.asarray(rows, dtype=np.int64)
        self.dt_s, self.n_steps, self.max_r = float(dt_s), int(n_steps), max_yaw_rate_rad_s
        self.sensors, self.observer, self.environment = sensors, observer, environment
        self.per_stage = sampling == "stage"
        n_runs = self.rows.size
        self.ref = lp.ReferenceSeries(*(np.ascontiguousarray(x, dtype=float) for x in
                                        (reference.heading_rad, reference.rate_rad_s,
                                         reference.acceleration_rad_s2)))
        self.slots = np.full(n_runs, -1, dtype=np.int64)
        self.slots[keep] = np.arange(keep.size)
        self.rec = np.full((keep.size, len(CATALOGUE), n_steps + 1), np.nan)
        self.acc = np.zeros((n_runs, N_SUMS))
        self.step = np.zeros(n_runs, np.int64)
        self.state = np.zeros(n_runs, np.int64)
        self.value = np.zeros(n_runs)
        specs = _by_id(controllers, kn.controller_kernel)
        sliding = np.array([specs[id(c)] is not None and specs[id(c)].command in _LANE_COMMANDS
                            for c in controllers], dtype=bool)
        plain = (sensors is None and observer is None and not track
                 and initial_state is None and environment is None and guidance is None)
        yaw = np.array([type(p) is ve.YawModel for p in plants], dtype=bool)
        # The 4-DOF lane loop has no rudder flow angle (its atan2 would keep the loop from
        # vectorising): such a plant takes the general loop.
        fourdof = np.array([type(p) is fd.FourDofModel and not p.rudder_flow_angle
                            for p in plants], dtype=bool)
        self.lane = yaw & sliding & plain
        self.lane4 = fourdof & sliding & plain & FOURDOF_LANES
        # A guided run of the lane controllers on the 1-DOF plant takes the guided lane
        # loop when nothing else of the general loop's is asked for (no sensors, no wave
        # filter, no wind: the current alone drifts the track).
        guided = (guidance is not None and sensors is None and observer is None
                  and (environment is None or environment.wind is None) and GUIDED_LANES)
        self.lane_guided = yaw & sliding & guided
        self.lane4_guided = fourdof & sliding & guided & FOURDOF_LANES
        self.in_lanes = self.lane | self.lane4 | self.lane_guided | self.lane4_guided
        self.opt = lp.LoopOptions(self.dt_s, self.n_steps, self.per_stage, bool(track),
                                  float(self.max_r), sensors is not None,
                                  observer is not None, environment is not None,
                                  guidance is not None)
        self.obs = lp.observer_matrices(observer)
        self.env = environment_parameters(environment)
        self.x0 = (None if initial_state is None
                   else np.ascontiguousarray(initial_state, dtype=float))
        self._plant_specs = _by_id(plants, kn.plant_kernel)
        self._con_specs = specs
        self._steer = _by_id(steerings, lambda m: m.kernel_parameters(self.dt_s))
        self.guidance = guidance
        self._guidance_spec = guidance.kernel_spec(self.dt_s) if guidance is not None else None
        self.xte = np.zeros((n_runs, n_steps + 1) if guidance is not None else (n_runs, 0))

    def guidance_args(self, idx) -> tuple:
        """``(law, g, gin)`` of the runs ``idx`` for :func:`seapilot.sim.loop.run` (a dummy
        law that is never called, without guidance); ``gin.cross_track_m`` is theirs, to
        copy back."""
        spec = self._guidance_spec
        if spec is None:
            return _NO_GUIDANCE
        state = np.tile(np.array(spec.initial_state, dtype=float), (len(idx), 1))
        gin = lp.GuidanceInputs(spec.route, state, float(spec.start_m[0]),
                                float(spec.start_m[1]), np.zeros((len(idx), self.n_steps + 1)))
        return kn.compiled(spec.law), spec.parameters, gin

    def lane_calls(self):
        """The :class:`_LoopCall` of each lane loop the batch uses."""
        for mask, loop, build in ((self.lane, _lane_all, _lane_row),
                                  (self.lane4, _lane4_all, _lane4_row),
                                  (self.lane_guided, _lane_guided_all, _lane_guided_row),
                                  (self.lane4_guided, _lane4_guided_all, _lane4_row)):
            if not mask.any():
                continue
            idx = np.flatnonzero(mask)
            params = np.stack([build(self.controllers[i], self.plants[i], self.steerings[i],
                                     self.dt_s, self.max_r) for i in idx])
            # Runs with equal parameters and controller share a block of lanes.
            _, groups = np.unique(params, axis=0, return_inverse=True)
            groups = groups.reshape(-1).astype(np.int64)
            sums, failed = np.zeros((idx.size, N_SUMS)), np.zeros(idx.size, dtype=np.int64)
            out = (self.slots[idx], self.rec, sums, failed, LANES)
            cross_track = None
            if loop in (_lane_guided_all, _lane4_guided_all):
                spec = self._guidance_spec
                lay = self._plant_specs[id(self.plants[idx[0]])].layout
                x0 = (self.x0 if self.x0 is not None
                      else np.array(self._plant_specs[id(self.plants[idx[0]])].initial_state,
                                    dtype=float))
                cross_track = np.zeros((idx.size, self.n_steps + 1))
                args = (groups, params, self.rows[idx], self.table, x0, lay,
                        kn.compiled(spec.law), spec.parameters, spec.route,
                        np.array(spec.initial_state, dtype=float),
                        tuple(float(v) for v in spec.start_m), self.env, self.opt, *out[:2],
                        cross_track, *out[2:])
            else:
                args = (groups, params, self.rows[idx], self.table, *self.ref, self.dt_s,
                        self.n_steps, self.per_stage, *out)
            yield _LoopCall(loop, args, idx, sums, failed, cross_track)

    def general_blocks(self, idx) -> list[np.ndarray]:
        """The runs ``idx`` in blocks of at most :data:`GENERAL_BLOCK` whose plant,
        controller and steering machine have equal kernel specs (kernels, parameters and
        initial states: :func:`seapilot.sim.loop.run` integrates a block together), in
        the order of ``idx`` within each."""
        groups: dict = {}
        keys: dict = {}  # the key of each distinct triple of components, made once
        for j in idx:
            ids = (id(self.plants[j]), id(self.controllers[j]), id(self.steerings[j]))
            key = keys.get(ids)
            if key is None:
                key = (self._plant_specs[ids[0]], self._con_specs[ids[1]],
                       self._steer[ids[2]])
                try:
                    hash(key)
                except TypeError:  # a user's parameters that cannot be hashed: by identity
                    key = ids
                keys[ids] = key
            groups.setdefault(key, []).append(j)
        return [np.array(runs[i:i + GENERAL_BLOCK], dtype=np.int64)
                for runs in groups.values() for i in range(0, len(runs), GENERAL_BLOCK)]

    def general_call(self, idx) -> _LoopCall:
        """The :class:`_LoopCall` of the block of runs ``idx`` on the general loop
        (:meth:`general_blocks`)."""
        j = idx[0]
        pk = self._plant_specs[id(self.plants[j])]
        ck = self._con_specs[id(self.controllers[j])]
        rows = self.rows[idx]
        n = len(idx)
        none = np.zeros((n, 0))
        sensors, environment = self.sensors, self.environment
        x0 = self.x0 if self.x0 is not None else np.array(pk.initial_state, dtype=float)
        inputs = lp.RunInputs(
            np.ascontiguousarray(self.table[rows]),
            np.ascontiguousarray(sensors.heading_rad[idx], dtype=float) if sensors else none,
            np.ascontiguousarray(sensors.yaw_rate_rad_s[idx], dtype=float) if sensors
            else none,
            np.ascontiguousarray(environment.wind_speed_m_s[rows], dtype=float)
            if environment is not None else none,
            np.tile(x0, (n, 1)), np.tile(np.array(ck.initial_state, dtype=float), (n, 1)),
            float(pk.speed_m_s))
        status = lp.RunStatus(np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros(n))
        sums = np.zeros((n, N_SUMS))
        law, g, gin = self.guidance_args(idx)
        args = (*_spec_functions(pk), pk.parameters, pk.layout, *_spec_functions(ck),
                ck.parameters, len(ck.initial_state), self._steer[id(self.steerings[j])],
                inputs, self.opt, self.ref, self.obs, self.env, self.slots[idx], self.rec,
                sums, status, law, g, gin)
        return _LoopCall(lp.run, args, idx, sums, status,
                         gin.cross_track_m if self.guidance is not None else None)

    def general_runs(self) -> np.ndarray:
        return np.flatnonzero(~self.in_lanes)


def _run_general(batch: _Batch, idx) -> None:
    """Runs ``idx`` on the general loop (:func:`seapilot.sim.loop.run`), a block at a
    time."""
    for block in batch.general_blocks(idx):
        call = batch.general_call(block)
        try:
            call.loop(*call.args)
        except Exception as exc:
            from numba.core.errors import NumbaError

            pk = batch._plant_specs[id(batch.plants[block[0]])]
            ck = batch._con_specs[id(batch.controllers[block[0]])]
            own = all(f.__module__.startswith("seapilot.") for f in
                      (pk.derivative, ck.command, ck.state_rate, ck.project, ck.update))
            if isinstance(exc, NumbaError) and not own:
                raise KernelCompileError(str(exc).splitlines()[0]) from exc
            raise
        batch.acc[block] = call.sums
        batch.step[block], batch.state[block], batch.value[block] = call.status
        if call.cross_track_m is not None:
            batch.xte[block] = call.cross_track_m


def ready(*args, environment=None, guidance=None) -> bool:
    """Whether every loop :func:`integrate` would call with these arguments is compiled,
    in this process or in the disk cache (nothing is compiled to find out).  The
    arguments are :func:`integrate`'s.
    """
    from ..jitcache import loadable

    batch = _Batch(*args, environment, guidance)
    calls = [(call.loop, call.args) for call in batch.lane_calls()]
    seen: set = set()
    for block in batch.general_blocks(batch.general_runs()):
        pk = batch._plant_specs[id(batch.plants[block[0]])]
        ck = batch._con_specs[id(batch.controllers[block[0]])]
        key = (id(pk.derivative), type(pk.parameters), id(ck.command), type(ck.parameters))
        if key not in seen:
            seen.add(key)
            call = batch.general_call(block)
            calls.append((call.loop, call.args))
    return all(loadable(loop, call) for loop, call in calls)


def integrate(plants, steerings, controllers, table, rows, dt_s, n_steps, reference,
              sampling, max_yaw_rate_rad_s, sensors, observer, keep, track, initial_state,
              environment=None, guidance=None):
    """Run the compiled loops (arguments as prepared by :func:`seapilot.sim.engine.simulate_batch`).

    ``environment`` is a :class:`~seapilot.sea.environment.RealisedEnvironment` with one
    realisation per row of ``table`` (or None); its runs take the general loop.

    Returns
    -------
    metrics : dict of str to ndarray, shape (n_runs,)
    status : dict
        ``step`` (0, or the step after which the run failed), ``state`` (index of the
        first non-finite state, or -1 for a runaway yaw rate) and ``value`` (``|r|``).
    signals : dict of str to ndarray, shape (len(keep), n_steps + 1)

    Raises
    ------
    KernelCompileError
        If a component's own kernel spec (not seapilot's) does not compile.
    """
    batch = _Batch(plants, steerings, controllers, table, rows, dt_s, n_steps, reference,
                   sampling, max_yaw_rate_rad_s, sensors, observer, keep, track,
                   initial_state, environment, guidance)
    acc, step, rec, slots = batch.acc, batch.step, batch.rec, batch.slots
    for call in batch.lane_calls():
        call.loop(*call.args)
        acc[call.idx] = call.sums
        step[call.idx] = call.status
        if call.cross_track_m is not None:
            batch.xte[call.idx] = call.cross_track_m
    in_lanes = batch.in_lanes
    # The lane loops only say when a run failed; the general loop names the state.  A lane
    # run redone here is recorded afresh: its series end at the failure (NaN after it, as
    # on the numpy path), not with the lane loop's values past it.
    redo = np.concatenate([batch.general_runs(),
                           np.flatnonzero(in_lanes)[step[in_lanes] > 0]]).astype(np.int64)
    if redo.size:
        kept = slots[redo]
        rec[kept[kept >= 0]] = np.nan
        acc[redo] = 0.0
        _run_general(batch, redo)
    layouts = [batch._plant_specs[id(p)].layout for p in plants]
    metrics = _metrics(acc, layouts, controllers, n_steps)
    signals = _signals(rec, plants, controllers, keep, sensors, observer, track)
    if environment is not None and keep.size:
        signals.update({sig.name: np.ascontiguousarray(rec[:, CATALOGUE.index(sig.name), :])
                        for sig in ENVIRONMENT_SIGNALS})
    if guidance is not None:
        metrics.update(track_metrics(batch.xte))
        if keep.size:
            signals.update({sig.name: np.ascontiguousarray(rec[:, CATALOGUE.index(sig.name), :])
                            for sig in GUIDANCE_SIGNALS})
    return metrics, {"step": step, "state": batch.state, "value": batch.value}, signals


def _metrics(acc, layouts, controllers, n_steps: int) -> dict[str, np.ndarray]:
    n = n_steps + 1
    col = {name: acc[:, i] for i, name in enumerate(SUMS)}
    estimates = np.array([any(s.name == "disturbance_estimate_Nm" for s in c.signals)
                          for c in controllers], dtype=bool)
    out = {
        "yaw_deg": np.degrees(np.sqrt(col["yaw"] / n)),
        "yaw_rate_deg_s": np.degrees(np.sqrt(col["yaw_rate"] / n)),
        "rudder_deg": np.degrees(np.sqrt(col["rudder"] / n)),
        "rudder_rate_deg_s": np.degrees(np.sqrt(col["rudder_rate"] / max(n_steps, 1))),
        "wave_moment_Nm": np.sqrt(col["wave_moment"] / n),
        "ndo_estimate_Nm": np.where(estimates, np.sqrt(col["ndo_estimate"] / n), np.nan),
    }
    rolls = np.array([lay.roll >= 0 for lay in layouts], dtype=bool)
    surges = np.array([lay.surge >= 0 for lay in layouts], dtype=bool)
    if rolls.any():
        out["roll_deg"] = np.where(rolls, np.degrees(np.sqrt(col["roll"] / n)), np.nan)
    if surges.any():
        out["speed_loss_kn"] = np.where(surges, col["speed_loss"] / n / KNOT_M_S, np.nan)
    out["max_heading_deviation_deg"] = np.degrees(col["max_heading_deviation"])
    out["rate_limit_fraction"] = col["at_rate_limit"] / max(n_steps, 1)
    return out


def _signals(rec, plants, controllers, keep, sensors, observer, track) -> dict[str, np.ndarray]:
    if not keep.size:
        return {}
    names = recorded_signal_names([plants[i] for i in keep], [controllers[i] for i in keep],
                                  sensors is not None or observer is not None, observer, track)
    return {name: np.ascontiguousarray(rec[:, CATALOGUE.index(name), :]) for name in names}
