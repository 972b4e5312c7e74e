"""The compiled path of the engine: every built-in component, metrics inside the loop.

The same closed loop as the numpy path of :mod:`seapilot.sim.engine` (zero-order-hold command
at the start of each step, classical RK4 over plant, rudder, controller state and track
with the wave excitation at ``t``, ``t + dt/2``, ``t + dt``, then the rudder stop and the
controller's projection), compiled with numba.  The equations are not rewritten: the
kernels of :mod:`seapilot.models.vessel`, :mod:`seapilot.models.fourdof`,
:mod:`seapilot.models.steering`, :mod:`seapilot.control.controllers`,
:mod:`seapilot.control.baselines` and :mod:`seapilot.control.sensors` are compiled
as they are and called here.

Three loops share those kernels:

* the *lane* loop, for the paper's case (1-DOF plant, SMC/ASMC/SMC+NDO, perfect sensors):
  runs with identical parameters are integrated together in lanes of :data:`LANES`, the
  four RK4 stages as one loop over the lanes that the compiler vectorises;
* the *4-DOF lane* loop, the same for the 4-DOF plant (sway, roll and yaw excitation;
  without the rudder flow angle): :func:`_lane4_all`;
* the *general* loop, for everything else (the library ships, PID, LQR, open loop,
  sensors, the wave filter, the track, an initial state, wind and current), one run at a
  time.  A lane run that fails is run again here, which names the failing state.

Every run has its own parameters (plant, gains, steering machine) and its own row of the
excitation table.  The Table 2 metrics (and roll and speed loss) are accumulated inside the
loop, so memory stays at the excitation table however many runs there are; time series
are written only for the runs asked for.  :func:`integrate` is called by
:func:`seapilot.sim.engine.simulate_batch` alone, which decides when it applies.
"""

from __future__ import annotations

import math

import numpy as np

from .. import angles as an
from ..control import baselines as bl
from ..control import controllers as ctl
from ..control import sensors as se
from ..jitcache import inline_jit, kernel_jit
from ..models import fourdof as fd
from ..models import steering as st
from ..models import vessel as ve
from ..sea import current as cu
from ..sea import wind as wi
from ..sea.current import UniformCurrent
from ..sea.environment import RealisedEnvironment
from ..sea.wind import WindField
from ..ships import container as sc
from ..ships import kvlcc2 as sv
from ..ships import mariner as sm
from ..ships import tanker as sk
from ..ships.plant import ShipPlant
from ..units import KNOT_M_S
from .metrics import RATE_LIMIT_TOLERANCE
from .results import ENVIRONMENT_SIGNALS, recorded_signal_names

__all__ = ["LANES", "FOURDOF_LANES", "CATALOGUE", "is_compiled", "integrate"]

# One implementation of each equation: the library's own kernels, compiled.  Cached on
# disk under a hash of every kernel module's source (a plain numba cache would go stale on
# an edit to a module whose kernels are inlined here).  nogil: chunks of runs may be
# integrated on several threads by a caller of simulate_batch.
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
fourdof_accelerations = _inline(fd.fourdof_accelerations)
rudder_rate = _inline(st.rudder_rate)
rudder_stop = _inline(st.rudder_stop)
heading_error = _inline(an.heading_error)
sliding_variable = _inline(ctl.sliding_variable)
sliding_mode_command = _inline(ctl.sliding_mode_command)
adaptive_gain_rate = _inline(ctl.adaptive_gain_rate)
ndo_state_rate = _inline(ctl.ndo_state_rate)
ndo_estimate = _inline(ctl.ndo_estimate)
schedule_index = _inline(ctl.schedule_index)
zigzag_side = _inline(ctl.zigzag_side)
integral_autopilot_command = _inline(bl.integral_autopilot_command)
integral_state_rate = _inline(bl.integral_state_rate)
wave_filter_correct = _inline(se.wave_filter_correct)
wave_filter_predict = _inline(se.wave_filter_predict)

mariner_derivative = _inline(sm.mariner_derivative)
container_derivative = _inline(sc.container_derivative)
tanker_derivative = _inline(sk.tanker_derivative)
kvlcc2_derivative = _inline(sv.kvlcc2_derivative)
wind_loads = _inline(wi.wind_loads)
current_body = _inline(cu.current_body)

# Plant kinds and controller kinds of the parameter tables.
YAW1DOF, FOURDOF, MARINER, CONTAINER, TANKER = 0, 1, 2, 3, 4
KVLCC2 = 5
_SHIP_KERNELS = {sm.mariner_derivative: MARINER, sc.container_derivative: CONTAINER,
                 sk.tanker_derivative: TANKER, sv.kvlcc2_derivative: KVLCC2}
# Columns of a plant's layout row: number of states, rows of r, psi, u, v, p, phi and the
# shaft speed (-1: none), and whether the track uses v cos(phi) (MSS's kinematics).
NX, IR, IPSI, IU, IV, IP, IPHI, ISHAFT, VCOS = range(9)
MAX_STATES = 8
SMC, ASMC, SMCNDO, INTEGRAL, OPEN_LOOP, ZIGZAG = 0, 1, 2, 3, 4, 5
_PLANTS = {ve.YawModel: YAW1DOF, fd.FourDofModel: FOURDOF}
_CONTROLLERS = {ctl.SMC: SMC, ctl.ASMC: ASMC, ctl.SMCNDO: SMCNDO, bl.PID: INTEGRAL,
                bl.LQR: INTEGRAL, ctl.OpenLoop: OPEN_LOOP, ctl.ZigZag: ZIGZAG}
_OTHERS = (st.SteeringMachine, se.WaveFilter)

# Columns of a sliding-mode controller row (the lane loop's parameter tuple appends the
# plant and the steering machine: PA1..MAX_R).
(K, PHI, H1, H2, GAIN, ALPHA, ETA_MIN, ETA_MAX, NDO_GAIN, DA1, DA2, DA3, DA4, C0) = range(14)
(PA1, PA2, PA3, PA4, MAX_ANGLE, MAX_RATE, DEAD_BAND, T_C, HOLD_RATE, MAX_R) = range(14, 24)
N_LANE_PARAMS = 24
# Columns of an integral-autopilot row.
KP, KD, KI, NOMOTO_K, NOMOTO_T, LIMIT = range(6)

CATALOGUE = ("yaw_rad", "yaw_rate_rad_s", "rudder_rad", "rudder_command_rad", "wave_moment_Nm",
             "heading_reference_rad", "sliding_variable", "adaptive_gain",
             "disturbance_estimate_Nm", "surge_speed_m_s", "sway_speed_m_s", "roll_rate_rad_s",
             "roll_rad", "measured_yaw_rad", "measured_yaw_rate_rad_s", "controller_yaw_rad",
             "controller_yaw_rate_rad_s", "wave_heading_estimate_rad", "north_m", "east_m",
             "shaft_speed_rps", "wind_sway_force_N", "wind_roll_moment_Nm",
             "wind_yaw_moment_Nm")
"""Signals the compiled loops can record, in the order of their recording array."""

# The environment (wind and current) of the general loop: a row of scalars, the wind's
# parameter vector (sea.wind.WIND_PARAMETERS) and each table row's wind speed series.
ENV_MODEL, ENV_FROM, ENV_C_SPEED, ENV_C_TOWARDS, ENV_C_NORTH, ENV_C_EAST = range(6)
REC_WIND = CATALOGUE.index("wind_sway_force_N")

N_SUMS = 10
"""Accumulated per run: e^2, r^2, delta^2, rate^2, d^2, d_hat^2, phi^2, u0 - u, max |e|
and the count of steps at the rate limit."""

AT_LIMIT = 1.0 - RATE_LIMIT_TOLERANCE
"""A step is at the rate limit when its realised rate reaches this fraction of it."""

LANES = 32
"""Runs integrated together, stage by stage (their arithmetic overlaps in the processor)."""

FOURDOF_LANES = True
"""Whether the 4-DOF plant with a sliding-mode controller and perfect sensors takes its
lane loop (False: the general loop, as before it existed; for A/B timing and tests)."""


def is_compiled(component) -> bool:
    """True if the engine runs this component compiled (its type is a built-in).

    Exact types only: a subclass may change the equations, so it runs on the numpy path.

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
    if kind is ShipPlant:
        return component.kernel in _SHIP_KERNELS
    return kind in _PLANTS or kind in _CONTROLLERS or kind in _OTHERS


# ---------------------------------------------------------------------------------------
# The lane loop: 1-DOF plant, sliding-mode family, perfect sensors
# ---------------------------------------------------------------------------------------

@_inline
def _record(rec, slot, k, psi, r, delta, dc, d_yaw, psi_d, s, gain, d_hat):
    """The signals every run records, at step ``k``, in the rows of :data:`CATALOGUE`."""
    rec[slot, 0, k] = psi
    rec[slot, 1, k] = r
    rec[slot, 2, k] = delta
    rec[slot, 3, k] = dc
    rec[slot, 4, k] = d_yaw
    rec[slot, 5, k] = psi_d
    rec[slot, 6, k] = s
    rec[slot, 7, k] = gain
    rec[slot, 8, k] = d_hat


@_inline
def _sm_command(kind, r, e, c, r_d, a_d, q):
    """Sliding-mode command, sliding variable and NDO estimate for heading error ``e``."""
    s = sliding_variable(r - r_d, e, q[H1], q[H2])
    d_hat = math.nan
    d_bar = 0.0
    gain = q[GAIN]
    if kind == ASMC:
        gain = c
    elif kind == SMCNDO:
        d_hat = ndo_estimate(c, r, q[NDO_GAIN], q[DA4])
        d_bar = q[DA4] * d_hat
    dc = sliding_mode_command(r, r_d, a_d, s, d_bar, gain, q[K], q[PHI], q[H1], q[H2],
                              q[DA2], q[DA3])
    return dc, s, d_hat


@_inline
def _lane_commands(kind, q, n, r_, psi_, delta_, c_, d0_, dc_, rate_, sums, worst_, psi_d, r_d,
                   a_d):
    """Every lane's command (and held rudder rate) at the start of a step, and the sums.

    Straight-line arithmetic per lane (the heading wrap's ``floor`` and
    :func:`seapilot.fastmath.tanh` included), so that the loop vectorises across lanes.
    """
    for j in range(n):
        r, psi, delta, c = r_[j], psi_[j], delta_[j], c_[j]
        e = heading_error(psi, psi_d)
        dcj, _, d_hat = _sm_command(kind, r, e, c, r_d, a_d, q)
        d0 = d0_[j]
        sums[0, j] += e * e
        worst_[j] = max(worst_[j], abs(e))
        sums[1, j] += r * r
        sums[2, j] += delta * delta
        sums[4, j] += d0 * d0
        if kind == SMCNDO:
            sums[5, j] += d_hat * d_hat
        dc_[j] = dcj
        if q[HOLD_RATE] > 0.0:
            rate_[j] = rudder_rate(delta, dcj, q[MAX_ANGLE], q[MAX_RATE], q[DEAD_BAND], q[T_C])


@_inline
def _lane_rhs(kind, per_stage, r, psi, delta, c, d, delta_c, rate, psi_d, r_d, a_d, q):
    """Derivatives of ``(r, psi, delta, controller state)`` of one run."""
    if per_stage:
        delta_c = _sm_command(kind, r, heading_error(psi, psi_d), c, r_d, a_d, q)[0]
    if q[HOLD_RATE] > 0.0:
        ddelta = rate
    else:
        ddelta = rudder_rate(delta, delta_c, q[MAX_ANGLE], q[MAX_RATE], q[DEAD_BAND], q[T_C])
    dr = yaw_acceleration(r, delta, d, q[PA1], q[PA2], q[PA3], q[PA4])
    return dr, r, ddelta, _control_rate(kind, q, r, psi, delta, c, psi_d, r_d)


@_inline
def _rk4_lanes(kind, per_stage, q, r_, psi_, delta_, c_, rates_, limit_, bad_, d0_, dm_, d1_,
               dc_, rate_, n, k, psi_d, r_d, a_d, dt):
    """One RK4 step of every lane, then the rudder stop and the controller's bounds.

    All lanes share the parameters ``q``, so the divisions of the kernels by parameters
    are loop-invariant; the per-lane state and inputs are 1-D arrays, and ``kind`` and
    ``per_stage`` are constants here, so that the compiler can vectorise across lanes.
    """
    half = 0.5 * dt
    sixth = dt / 6.0
    for j in range(n):
        r, psi, delta, c = r_[j], psi_[j], delta_[j], c_[j]
        d0, dm, d1, dcj, rate = d0_[j], dm_[j], d1_[j], dc_[j], rate_[j]
        a_r, a_p, a_d_, a_c = _lane_rhs(kind, per_stage, r, psi, delta, c, d0, dcj, rate,
                                        psi_d, r_d, a_d, q)
        b_r, b_p, b_d, b_c = _lane_rhs(kind, per_stage, r + half * a_r, psi + half * a_p,
                                       delta + half * a_d_, c + half * a_c, dm, dcj, rate,
                                       psi_d, r_d, a_d, q)
        c_r, c_p, c_d, c_c = _lane_rhs(kind, per_stage, r + half * b_r, psi + half * b_p,
                                       delta + half * b_d, c + half * b_c, dm, dcj, rate,
                                       psi_d, r_d, a_d, q)
        e_r, e_p, e_d, e_c = _lane_rhs(kind, per_stage, r + dt * c_r, psi + dt * c_p,
                                       delta + dt * c_d, c + dt * c_c, d1, dcj, rate, psi_d,
                                       r_d, a_d, q)
        # k1 + 2 k2 + 2 k3 + k4, summed in that order as the numpy path does.
        rn = r + sixth * (a_r + 2.0 * b_r + 2.0 * c_r + e_r)
        pn = psi + sixth * (a_p + 2.0 * b_p + 2.0 * c_p + e_p)
        dn = rudder_stop(delta + sixth * (a_d_ + 2.0 * b_d + 2.0 * c_d + e_d), q[MAX_ANGLE])
        cn = c + sixth * (a_c + 2.0 * b_c + 2.0 * c_c + e_c)
        if kind == ASMC:
            cn = min(max(cn, q[ETA_MIN]), q[ETA_MAX])
        rate_real = (dn - delta) / dt
        rates_[j] += rate_real * rate_real
        limit_[j] += abs(rate_real) >= AT_LIMIT * q[MAX_RATE]
        # NaN or inf anywhere makes this sum non-finite; so does a runaway yaw rate.  The
        # first such step is kept (the general loop names the state when it matters).
        probe = rn + pn + dn + cn
        failed = (probe - probe != 0.0) | (abs(rn) > q[MAX_R])
        bad_[j] += (bad_[j] == 0.0) * failed * (k + 1.0)
        r_[j], psi_[j], delta_[j], c_[j] = rn, pn, dn, cn


@_jit
def _lane_block(kind, q, runs, rows, exc, psi_ref, r_ref, a_ref, dt, n_steps, per_stage,
                slots, rec, acc, status):
    """Integrate the runs ``runs`` (same parameters ``q``, controller ``kind``) together.

    ``q`` comes in as an argument, a tuple of scalars, so that the compiler knows it
    invariant and hoists the kernels' divisions by parameters out of the loops.
    """
    n = runs.shape[0]
    yaw = exc.shape[1] - 1
    r_ = np.zeros(n)
    psi_ = np.zeros(n)
    delta_ = np.zeros(n)
    c_ = np.full(n, q[C0])
    rates_ = np.zeros(n)
    limit_ = np.zeros(n)
    worst_ = np.zeros(n)
    bad_ = np.zeros(n)
    d0_ = np.zeros(n)
    dm_ = np.zeros(n)
    d1_ = np.zeros(n)
    dc_ = np.zeros(n)
    rate_ = np.zeros(n)
    sums = np.zeros((6, n))
    lane_slots = slots[runs]
    records = (lane_slots >= 0).any()
    for k in range(n_steps + 1):
        psi_d = psi_ref[k]
        r_d = r_ref[k]
        a_d = a_ref[k]
        # The excitation of each lane (gathers from its row), apart from the arithmetic
        # so that the loop below is unit-stride.
        for j in range(n):
            d0_[j] = exc[rows[j], yaw, 2 * k]
        if k < n_steps:
            for j in range(n):
                dm_[j] = exc[rows[j], yaw, 2 * k + 1]
                d1_[j] = exc[rows[j], yaw, 2 * k + 2]
        # The commands and the metric sums: one loop over the lanes without branches,
        # which the compiler vectorises (the kind a constant in each call).
        if kind == SMCNDO:
            _lane_commands(SMCNDO, q, n, r_, psi_, delta_, c_, d0_, dc_, rate_, sums, worst_,
                           psi_d, r_d, a_d)
        elif kind == SMC:
            _lane_commands(SMC, q, n, r_, psi_, delta_, c_, d0_, dc_, rate_, sums, worst_,
                           psi_d, r_d, a_d)
        else:
            _lane_commands(ASMC, q, n, r_, psi_, delta_, c_, d0_, dc_, rate_, sums, worst_,
                           psi_d, r_d, a_d)
        if records:
            for j in range(n):
                slot = lane_slots[j]
                if slot >= 0:
                    rj, pj, cj = r_[j], psi_[j], c_[j]
                    ej = heading_error(pj, psi_d)
                    # Recomputed (the same bits) rather than stored by the loop above.
                    _, sj, hj = _sm_command(kind, rj, ej, cj, r_d, a_d, q)
                    # Plain locals as arguments: with the array reads and the conditional
                    # written into the call, the inlined _record's writes were lost (numba
                    # 0.68, caught by tests/test_core.py).
                    dj, uj, wj = delta_[j], dc_[j], d0_[j]
                    gj = cj if kind == ASMC else math.nan
                    _record(rec, slot, k, pj, rj, dj, uj, wj, psi_d, sj, gj, hj)
        if k == n_steps:
            break
        # Constant kind and sampling in each branch: a specialised loop for each.
        if per_stage:
            _rk4_lanes(kind, True, q, r_, psi_, delta_, c_, rates_, limit_, bad_, d0_, dm_, d1_,
                       dc_, rate_, n, k, psi_d, r_d, a_d, dt)
        elif kind == SMCNDO:
            _rk4_lanes(SMCNDO, False, q, r_, psi_, delta_, c_, rates_, limit_, bad_, d0_, dm_,
                       d1_, dc_, rate_, n, k, psi_d, r_d, a_d, dt)
        elif kind == SMC:
            _rk4_lanes(SMC, False, q, r_, psi_, delta_, c_, rates_, limit_, bad_, d0_, dm_, d1_,
                       dc_, rate_, n, k, psi_d, r_d, a_d, dt)
        else:
            _rk4_lanes(kind, False, q, r_, psi_, delta_, c_, rates_, limit_, bad_, d0_, dm_, d1_,
                       dc_, rate_, n, k, psi_d, r_d, a_d, dt)
    for j in range(n):
        i = runs[j]
        status[i] = int(bad_[j])
        sums[3, j] = rates_[j]
        for m in range(6):
            acc[i, m] = sums[m, j]
        acc[i, 8] = worst_[j]
        acc[i, 9] = limit_[j]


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
def _lane_params(p):
    """The first :data:`N_LANE_PARAMS` entries of a parameter row as a tuple of scalars:
    loop-invariant, no reference counting in the loops (both lane loops)."""
    return (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11], p[12],
            p[13], p[14], p[15], p[16], p[17], p[18], p[19], p[20], p[21], p[22], p[23])


@_jit
def _lane_all(groups, kinds, params, rows, exc, psi_ref, r_ref, a_ref, dt, n_steps, per_stage,
              slots, rec, acc, status, lanes):
    """Blocks of up to ``lanes`` runs with identical parameters (``groups``), in turn."""
    order, bounds = _blocks(groups, lanes)
    for b in range(bounds.shape[0]):
        runs = order[bounds[b, 0]:bounds[b, 1]].copy()
        q = _lane_params(params[runs[0]])
        _lane_block(kinds[runs[0]], q, runs, rows[runs], exc, psi_ref, r_ref, a_ref, dt,
                    n_steps, per_stage, slots, rec, acc, status)


# ---------------------------------------------------------------------------------------
# The 4-DOF lane loop: FourDofModel, sliding-mode family, perfect sensors
# ---------------------------------------------------------------------------------------

# Columns of the 4-DOF lane loop's parameter row after the N_LANE_PARAMS of the 1-DOF one
# (whose PA1..PA4 are unused here): the plant's scalars (as _plant_row's p), then its force
# matrix and inverse mass matrix, row by row.
P4_SCALARS = N_LANE_PARAMS
P4_FORCE = P4_SCALARS + 10
P4_MASS = P4_FORCE + 88
N_LANE4_PARAMS = P4_MASS + 16


@_inline
def _row22(a, o):
    """``a[o:o + 22]`` as a tuple of scalars (a force-matrix row, loop-invariant)."""
    return (a[o], a[o + 1], a[o + 2], a[o + 3], a[o + 4], a[o + 5], a[o + 6], a[o + 7],
            a[o + 8], a[o + 9], a[o + 10], a[o + 11], a[o + 12], a[o + 13], a[o + 14],
            a[o + 15], a[o + 16], a[o + 17], a[o + 18], a[o + 19], a[o + 20], a[o + 21])


@_llvm_inline
def _lane4_rhs(kind, per_stage, u, v, p, r, b, psi, delta, c, dy, dk, dn, delta_c, rate,
               psi_d, r_d, a_d, q, w, f, mi):
    """Derivatives of ``(u, v, p, r, phi, psi, delta, controller state)`` of one run.

    The terms of :func:`_derivative` for the 4-DOF plant, in its order; ``w`` is the
    plant's scalars, ``f`` and ``mi`` its force and inverse mass matrices as tuples.
    """
    if per_stage:
        delta_c = _sm_command(kind, r, heading_error(psi, psi_d), c, r_d, a_d, q)[0]
    if q[HOLD_RATE] > 0.0:
        ddelta = rate
    else:
        ddelta = rudder_rate(delta, delta_c, q[MAX_ANGLE], q[MAX_RATE], q[DEAD_BAND], q[T_C])
    # No rudder flow angle (its atan2 would keep the loop from vectorising): a plant with
    # it takes the general loop.
    au, av, ap, ar = _fourdof_called(u, v, p, r, b, delta, dy, dk, dn, f, mi, w[0],
                                     False, w[2], w[3], w[4], w[5], w[6], w[7], w[8])
    return (au, av, ap, ar, p, r, ddelta,
            _control_rate(kind, q, r, psi, delta, c, psi_d, r_d))


# Rows of the 4-DOF lane loop's work array (each row LANES wide): the eight states, the
# sums the RK4 step accumulates, the excitation at t, t + dt/2, t + dt and the command.
Z_U, Z_V, Z_P, Z_R, Z_PHI, Z_PSI, Z_DELTA, Z_C = range(8)
Z_RATES, Z_LIMIT, Z_BAD, Z_EX, Z_DC, Z_RATE = 8, 9, 10, 11, 20, 21
Z_S, Z_DHAT, Z_SUM = 22, 23, 24
"""Rows of the sliding variable, the NDO estimate and the N_SUMS accumulators."""
N_Z = Z_SUM + N_SUMS


@_inline
def _rk4_lanes4(kind, per_stage, q, w, f, mi, z, k, psi_d, r_d, a_d, dt):
    """One RK4 step of all :data:`LANES` lanes of the 4-DOF plant, rudder stop and bounds.

    ``z`` is the work array, row ``i`` of lane ``j`` at ``z[i * LANES + j]``: one array
    and a constant trip count, so that the compiler can prove the rows apart and
    vectorise across lanes without run-time alias checks (with a row per array there are
    too many).  As :func:`_rk4_lanes`: shared parameters, constant ``kind``.
    """
    half = 0.5 * dt
    sixth = dt / 6.0
    n = LANES
    for j in range(LANES):
        u, v, p, r = z[Z_U * n + j], z[Z_V * n + j], z[Z_P * n + j], z[Z_R * n + j]
        b, psi, delta, c = (z[Z_PHI * n + j], z[Z_PSI * n + j], z[Z_DELTA * n + j],
                            z[Z_C * n + j])
        dcj, rate = z[Z_DC * n + j], z[Z_RATE * n + j]
        e0 = Z_EX * n + j
        k1 = _lane4_rhs(kind, per_stage, u, v, p, r, b, psi, delta, c, z[e0], z[e0 + n],
                        z[e0 + 2 * n], dcj, rate, psi_d, r_d, a_d, q, w, f, mi)
        k2 = _lane4_rhs(kind, per_stage, u + half * k1[0], v + half * k1[1], p + half * k1[2],
                        r + half * k1[3], b + half * k1[4], psi + half * k1[5],
                        delta + half * k1[6], c + half * k1[7], z[e0 + 3 * n], z[e0 + 4 * n],
                        z[e0 + 5 * n], dcj, rate, psi_d, r_d, a_d, q, w, f, mi)
        k3 = _lane4_rhs(kind, per_stage, u + half * k2[0], v + half * k2[1], p + half * k2[2],
                        r + half * k2[3], b + half * k2[4], psi + half * k2[5],
                        delta + half * k2[6], c + half * k2[7], z[e0 + 3 * n], z[e0 + 4 * n],
                        z[e0 + 5 * n], dcj, rate, psi_d, r_d, a_d, q, w, f, mi)
        k4 = _lane4_rhs(kind, per_stage, u + dt * k3[0], v + dt * k3[1], p + dt * k3[2],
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
                         q[MAX_ANGLE])
        cn = c + sixth * (k1[7] + 2.0 * k2[7] + 2.0 * k3[7] + k4[7])
        if kind == ASMC:
            cn = min(max(cn, q[ETA_MIN]), q[ETA_MAX])
        rate_real = (dn - delta) / dt
        z[Z_RATES * n + j] += rate_real * rate_real
        z[Z_LIMIT * n + j] += abs(rate_real) >= AT_LIMIT * q[MAX_RATE]
        # As _rk4_lanes: the first non-finite or runaway step is kept, the general loop
        # names the state.
        probe = un + vn + pn + rn + bn + psin + dn + cn
        failed = (probe - probe != 0.0) | (abs(rn) > q[MAX_R])
        bad = z[Z_BAD * n + j]
        z[Z_BAD * n + j] = bad + (bad == 0.0) * failed * (k + 1.0)
        z[Z_U * n + j], z[Z_V * n + j], z[Z_P * n + j], z[Z_R * n + j] = un, vn, pn, rn
        z[Z_PHI * n + j], z[Z_PSI * n + j], z[Z_DELTA * n + j], z[Z_C * n + j] = (bn, psin,
                                                                                  dn, cn)


@_inline
def _lane4_command(kind, q, z, psi_d, r_d, a_d, u0):
    """The command of every lane at the step's start, and the sums of the state there.

    A loop over all :data:`LANES` lanes with a constant trip count and no branch that
    depends on a lane (the kind is the same in all), so that it vectorises as far as its
    kernels do (``tanh`` is the one call).  Sums in the order of the general loop.
    """
    n = LANES
    for j in range(LANES):
        u, r, b = z[Z_U * n + j], z[Z_R * n + j], z[Z_PHI * n + j]
        psi, delta, c = z[Z_PSI * n + j], z[Z_DELTA * n + j], z[Z_C * n + j]
        e = heading_error(psi, psi_d)
        dcj, s, d_hat = _sm_command(kind, r, e, c, r_d, a_d, q)
        d0 = z[(Z_EX + 2) * n + j]
        z[Z_SUM * n + j] += e * e
        z[(Z_SUM + 8) * n + j] = max(z[(Z_SUM + 8) * n + j], abs(e))
        z[(Z_SUM + 1) * n + j] += r * r
        z[(Z_SUM + 2) * n + j] += delta * delta
        z[(Z_SUM + 4) * n + j] += d0 * d0
        z[(Z_SUM + 5) * n + j] += d_hat * d_hat if kind == SMCNDO else 0.0
        z[(Z_SUM + 6) * n + j] += b * b
        z[(Z_SUM + 7) * n + j] += u0 - u
        z[Z_DC * n + j] = dcj
        z[Z_S * n + j] = s
        z[Z_DHAT * n + j] = d_hat
        hold = rudder_rate(delta, dcj, q[MAX_ANGLE], q[MAX_RATE], q[DEAD_BAND], q[T_C])
        z[Z_RATE * n + j] = hold if q[HOLD_RATE] > 0.0 else 0.0


@_jit
def _lane4_block(kind, q, w, f, mi, runs, rows, exc, psi_ref, r_ref, a_ref, dt, n_steps,
                 per_stage, slots, rec, acc, status):
    """Integrate the 4-DOF runs ``runs`` (at most :data:`LANES`; same parameters,
    controller ``kind``) together.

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
    n_exc = exc.shape[1]
    z = np.zeros(N_Z * L)
    z[Z_U * L:(Z_U + 1) * L] = w[9]
    z[Z_C * L:(Z_C + 1) * L] = q[C0]
    u0 = w[9]
    recorded = False
    for j in range(n):
        recorded = recorded or slots[runs[j]] >= 0
    for k in range(n_steps + 1):
        psi_d = psi_ref[k]
        r_d = r_ref[k]
        a_d = a_ref[k]
        samples = 3 if k < n_steps else 1
        for j in range(n):
            row = rows[j]
            for i in range(samples):
                at = (Z_EX + 3 * i) * L + j
                if n_exc == 3:
                    z[at] = exc[row, 0, 2 * k + i]
                    z[at + L] = exc[row, 1, 2 * k + i]
                z[at + 2 * L] = exc[row, n_exc - 1, 2 * k + i]
        _lane4_command(kind, q, z, psi_d, r_d, a_d, u0)
        if recorded:
            for j in range(n):
                slot = slots[runs[j]]
                if slot >= 0:
                    c = z[Z_C * L + j]
                    _record(rec, slot, k, z[Z_PSI * L + j], z[Z_R * L + j],
                            z[Z_DELTA * L + j], z[Z_DC * L + j], z[(Z_EX + 2) * L + j], psi_d,
                            z[Z_S * L + j], c if kind == ASMC else math.nan,
                            z[Z_DHAT * L + j])
                    rec[slot, 9, k] = z[Z_U * L + j]
                    rec[slot, 10, k] = z[Z_V * L + j]
                    rec[slot, 11, k] = z[Z_P * L + j]
                    rec[slot, 12, k] = z[Z_PHI * L + j]
        if k == n_steps:
            break
        # Constant sampling in each branch (the per-stage command's tanh is a call); the
        # kind, the same in every lane, is left to the compiler.
        if per_stage:
            _rk4_lanes4(kind, True, q, w, f, mi, z, k, psi_d, r_d, a_d, dt)
        else:
            _rk4_lanes4(kind, False, q, w, f, mi, z, k, psi_d, r_d, a_d, dt)
    for j in range(n):
        i = runs[j]
        status[i] = int(z[Z_BAD * L + j])
        for m in range(N_SUMS):
            acc[i, m] = z[(Z_SUM + m) * L + j]
        acc[i, 3] = z[Z_RATES * L + j]
        acc[i, 9] = z[Z_LIMIT * L + j]


@_jit
def _lane4_all(groups, kinds, params, rows, exc, psi_ref, r_ref, a_ref, dt, n_steps, per_stage,
               slots, rec, acc, status, lanes):
    """Blocks of up to ``lanes`` 4-DOF runs with identical parameters (``groups``), in turn."""
    order, bounds = _blocks(groups, lanes)
    for b in range(bounds.shape[0]):
        runs = order[bounds[b, 0]:bounds[b, 1]].copy()
        a = params[runs[0]]
        q = _lane_params(a)
        o = P4_SCALARS
        w = (a[o], a[o + 1], a[o + 2], a[o + 3], a[o + 4], a[o + 5], a[o + 6], a[o + 7],
             a[o + 8], a[o + 9])
        o = P4_FORCE
        f = (_row22(a, o), _row22(a, o + 22), _row22(a, o + 44), _row22(a, o + 66))
        o = P4_MASS
        mi = ((a[o], a[o + 1], a[o + 2], a[o + 3]), (a[o + 4], a[o + 5], a[o + 6], a[o + 7]),
              (a[o + 8], a[o + 9], a[o + 10], a[o + 11]),
              (a[o + 12], a[o + 13], a[o + 14], a[o + 15]))
        _lane4_block(kinds[runs[0]], q, w, f, mi, runs, rows[runs], exc, psi_ref, r_ref, a_ref,
                     dt, n_steps, per_stage, slots, rec, acc, status)


# ---------------------------------------------------------------------------------------
# The general loop: any built-in plant, controller, sensors, estimator, track
# ---------------------------------------------------------------------------------------

@_inline
def _control(ckind, q, r, psi, delta, c, psi_d, r_d, a_d):
    """Command, sliding variable, adaptive gain and NDO estimate of any built-in."""
    e = heading_error(psi, psi_d)
    if ckind <= SMCNDO:
        dc, s, d_hat = _sm_command(ckind, r, e, c, r_d, a_d, q)
        return dc, s, c if ckind == ASMC else q[GAIN], d_hat
    if ckind == INTEGRAL:
        dc = integral_autopilot_command(e, r, r_d, a_d, c, q[KP], q[KD], q[KI], q[NOMOTO_K],
                                        q[NOMOTO_T])
        return dc, math.nan, math.nan, math.nan
    if ckind == ZIGZAG:
        return c * q[0], math.nan, math.nan, math.nan
    n = int(q[0])
    i = schedule_index(c, q[1:1 + n])
    return q[1 + n + max(i, 0)], math.nan, math.nan, math.nan


@_inline
def _control_rate(ckind, q, r, psi, delta, c, psi_d, r_d):
    """Derivative of the controller's state."""
    if ckind == ASMC:
        s = sliding_variable(r - r_d, heading_error(psi, psi_d), q[H1], q[H2])
        return adaptive_gain_rate(s, c, q[ALPHA], q[ETA_MAX])
    if ckind == SMCNDO:
        return ndo_state_rate(c, r, delta, q[NDO_GAIN], q[DA1], q[DA2], q[DA3], q[DA4])
    if ckind == INTEGRAL:
        return integral_state_rate(heading_error(psi, psi_d), delta, q[KI], q[LIMIT])
    if ckind == OPEN_LOOP:
        return 1.0
    return 0.0


@_inline
def _project(ckind, q, c):
    """The controller state kept admissible after a step."""
    if ckind == ASMC:
        return min(max(c, q[ETA_MIN]), q[ETA_MAX])
    if ckind == INTEGRAL and q[KI] != 0.0:
        bound = q[LIMIT] / abs(q[KI])
        return min(max(c, -bound), bound)
    return c


@_inline
def _body_velocity(lay, p, y):
    """The plant's ``(u, v)`` as its ``velocity`` gives them (through the water)."""
    if lay[IU] < 0:
        return p[4], 0.0
    v = y[lay[IV]]
    if lay[VCOS]:
        v = v * math.cos(y[lay[IPHI]])
    return y[lay[IU]], v


@_inline
def _environment_loads(lay, p, y, env, wp, wind_speed):
    """Wind loads ``(X, Y, K, N)`` at the state ``y`` (RealisedEnvironment.loads).

    The plant's velocities are through the water; the relative wind sees them over
    ground, i.e. plus the current's velocity in body axes.
    """
    if env[ENV_MODEL] == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    u, v = _body_velocity(lay, p, y)
    psi = y[lay[IPSI]]
    u_c, v_c = current_body(psi, env[ENV_C_SPEED], env[ENV_C_TOWARDS])
    return wind_loads(u + u_c, v + v_c, psi, wind_speed, env[ENV_FROM], int(env[ENV_MODEL]),
                      wp)


@_jit
def _derivative(pkind, p, f, m, lay, tau, ckind, q, s, y, nx, nc, track, d_y, d_k, d_n, dc,
                rate, sensing, seen_r, seen_psi, psi_d, r_d, a_d, per_stage, out, has_env, env,
                wp, wind_speed):
    """Derivative of the whole state ``y`` (plant, rudder, controller, track) into ``out``.

    With an environment (``has_env``) its wind loads at ``y`` are added to the wave
    excitation ``d_y, d_k, d_n`` (the surge force is not applied, as on the numpy path)
    and the current's drift to the track.
    """
    ir = lay[IR]
    ip = lay[IPSI]
    if has_env:
        _, w_y, w_k, w_n = _environment_loads(lay, p, y, env, wp, wind_speed)
        d_y = d_y + w_y
        d_k = d_k + w_k
        d_n = d_n + w_n
    delta = y[nx]
    c = y[nx + 1] if nc else 0.0
    if per_stage:
        dc = _control(ckind, q, y[ir], y[ip], delta, c, psi_d, r_d, a_d)[0]
    if s[4] > 0.0:
        out[nx] = rate
    else:
        out[nx] = rudder_rate(delta, dc, s[0], s[1], s[2], s[3])
    if pkind == YAW1DOF:
        out[0] = yaw_acceleration(y[0], delta, d_n, p[0], p[1], p[2], p[3])
        out[1] = y[0]
    elif pkind >= MARINER:
        tau[0] = 0.0
        tau[1] = d_y
        tau[2] = d_k
        tau[3] = d_n
        if pkind == MARINER:
            mariner_derivative(y[:nx], delta, tau, p, out[:nx])
        elif pkind == CONTAINER:
            container_derivative(y[:nx], delta, tau, p, out[:nx])
        elif pkind == KVLCC2:
            kvlcc2_derivative(y[:nx], delta, tau, p, out[:nx])
        else:
            tanker_derivative(y[:nx], delta, tau, p, out[:nx])
    else:
        a0, a1, a2, a3 = fourdof_accelerations(y[0], y[1], y[2], y[3], y[4], delta, d_y, d_k,
                                               d_n, f, m, p[0], p[1] > 0.5, p[2], p[3], p[4],
                                               p[5], p[6], p[7], p[8])
        out[0], out[1], out[2], out[3] = a0, a1, a2, a3
        out[4] = y[2]
        out[5] = y[3]
    if nc:
        if sensing:
            out[nx + 1] = _control_rate(ckind, q, seen_r, seen_psi, delta, c, psi_d, r_d)
        else:
            out[nx + 1] = _control_rate(ckind, q, y[ir], y[ip], delta, c, psi_d, r_d)
    if track:
        if lay[IU] < 0:
            u = p[4]
            v = 0.0
        else:
            u = y[lay[IU]]
            v = y[lay[IV]]
            if lay[VCOS]:
                v = v * math.cos(y[lay[IPHI]])
        cos = math.cos(y[ip])
        sin = math.sin(y[ip])
        out[nx + 1 + nc] = u * cos - v * sin
        out[nx + 2 + nc] = u * sin + v * cos
        if has_env:
            out[nx + 1 + nc] += env[ENV_C_NORTH]
            out[nx + 2 + nc] += env[ENV_C_EAST]


@_jit
def _general(pkinds, pp, ff, mm, pl, pe, pidx, ckinds, cp, cidx, sp, sidx, rows, exc, sens_h,
             sens_r,
             has_sensors, ophi, ogamma, oh, ogain, has_observer, psi_ref, r_ref, a_ref, dt,
             n_steps, per_stage, track, max_r, x0, slots, rec, acc, st_step, st_state,
             st_value, has_env, env, wp, wind):
    """Integrate every run in turn; failures stop their own run only.

    ``wind`` is the wind speed of each row of ``exc`` on the same grid (used when
    ``has_env``).
    """
    n_runs = rows.shape[0]
    n_exc = exc.shape[1]
    y = np.zeros(MAX_STATES + 4)
    tmp = np.zeros(MAX_STATES + 4)
    k1 = np.zeros(MAX_STATES + 4)
    k2 = np.zeros(MAX_STATES + 4)
    k3 = np.zeros(MAX_STATES + 4)
    k4 = np.zeros(MAX_STATES + 4)
    est = np.zeros(5)
    est2 = np.zeros(5)
    tau = np.zeros(4)
    sensing = has_sensors or has_observer
    half = 0.5 * dt
    sixth = dt / 6.0
    for j in range(n_runs):
        pkind = pkinds[j]
        p = pp[pidx[j]]
        f = ff[pidx[j]]
        m = mm[pidx[j]]
        ckind = ckinds[j]
        q = cp[cidx[j]]
        s = sp[sidx[j]]
        row = rows[j]
        slot = slots[j]
        lay = pl[pidx[j]]
        nx = lay[NX]
        ir = lay[IR]
        ip = lay[IPSI]
        iu = lay[IU]
        nc = 0 if ckind == SMC else 1
        ny = nx + 1 + nc + (2 if track else 0)
        y[:] = 0.0
        if x0.shape[0] == nx:
            y[:nx] = x0
        else:
            y[:nx] = pe[pidx[j], :nx]
        if nc:
            if ckind <= SMCNDO:
                y[nx + 1] = q[C0]
            elif ckind == ZIGZAG:
                y[nx + 1] = 1.0
        u0 = y[iu] if iu >= 0 else 0.0
        est[:] = 0.0
        previous_delta = 0.0
        for k in range(n_steps + 1):
            r = y[ir]
            psi = y[ip]
            delta = y[nx]
            c = y[nx + 1] if nc else 0.0
            psi_d = psi_ref[k]
            r_d = r_ref[k]
            a_d = a_ref[k]
            r_m = r
            psi_m = psi
            if has_sensors:
                r_m = r + sens_r[j, k]
                psi_m = psi + sens_h[j, k]
            r_c = r_m
            psi_c = psi_m
            if has_observer:
                if k > 0:
                    wave_filter_predict(est, 0.5 * (previous_delta + delta), ophi, ogamma, est2)
                    est[:] = est2
                wave_filter_correct(est, r_m, psi_m, oh, ogain, est2)
                est[:] = est2
                r_c = est[3]
                psi_c = est[2]
            previous_delta = delta
            if ckind == ZIGZAG:
                c = zigzag_side(c, psi_c, q[1])
                y[nx + 1] = c
            dc, sv, gain, d_hat = _control(ckind, q, r_c, psi_c, delta, c, psi_d, r_d, a_d)
            e = heading_error(psi, psi_d)
            d_yaw = exc[row, n_exc - 1, 2 * k]
            acc[j, 0] += e * e
            acc[j, 8] = max(acc[j, 8], abs(e))
            acc[j, 1] += r * r
            acc[j, 2] += delta * delta
            acc[j, 4] += d_yaw * d_yaw
            if ckind == SMCNDO:
                acc[j, 5] += d_hat * d_hat
            if lay[IPHI] >= 0:
                acc[j, 6] += y[lay[IPHI]] * y[lay[IPHI]]
            if iu >= 0:
                acc[j, 7] += u0 - y[iu]
            if slot >= 0:
                _record(rec, slot, k, psi, r, delta, dc, d_yaw, psi_d, sv, gain, d_hat)
                if iu >= 0:
                    rec[slot, 9, k] = y[iu]
                    rec[slot, 10, k] = y[lay[IV]]
                if lay[IPHI] >= 0:
                    rec[slot, 11, k] = y[lay[IP]]
                    rec[slot, 12, k] = y[lay[IPHI]]
                if lay[ISHAFT] >= 0:
                    rec[slot, 20, k] = y[lay[ISHAFT]]
                rec[slot, 13, k] = psi_m
                rec[slot, 14, k] = r_m
                rec[slot, 15, k] = psi_c
                rec[slot, 16, k] = r_c
                rec[slot, 17, k] = est[1]
                if track:
                    rec[slot, 18, k] = y[nx + 1 + nc]
                    rec[slot, 19, k] = y[nx + 2 + nc]
                if has_env:
                    _, w_y, w_k, w_n = _environment_loads(lay, p, y, env, wp, wind[row, 2 * k])
                    rec[slot, REC_WIND, k] = w_y
                    rec[slot, REC_WIND + 1, k] = w_k
                    rec[slot, REC_WIND + 2, k] = w_n
            if k == n_steps:
                break
            rate = 0.0
            if s[4] > 0.0:
                rate = rudder_rate(delta, dc, s[0], s[1], s[2], s[3])
            i0 = 2 * k
            if n_exc == 3:
                y0, kk0, n0 = exc[row, 0, i0], exc[row, 1, i0], exc[row, 2, i0]
                y1, kk1, n1 = exc[row, 0, i0 + 1], exc[row, 1, i0 + 1], exc[row, 2, i0 + 1]
                y2, kk2, n2 = exc[row, 0, i0 + 2], exc[row, 1, i0 + 2], exc[row, 2, i0 + 2]
            else:
                y0, kk0, n0 = 0.0, 0.0, exc[row, 0, i0]
                y1, kk1, n1 = 0.0, 0.0, exc[row, 0, i0 + 1]
                y2, kk2, n2 = 0.0, 0.0, exc[row, 0, i0 + 2]
            w0 = w1 = w2 = 0.0
            if has_env:
                w0, w1, w2 = wind[row, i0], wind[row, i0 + 1], wind[row, i0 + 2]
            _derivative(pkind, p, f, m, lay, tau, ckind, q, s, y, nx, nc, track, y0, kk0, n0,
                        dc, rate, sensing, r_c, psi_c, psi_d, r_d, a_d, per_stage, k1,
                        has_env, env, wp, w0)
            for i in range(ny):
                tmp[i] = y[i] + half * k1[i]
            _derivative(pkind, p, f, m, lay, tau, ckind, q, s, tmp, nx, nc, track, y1, kk1, n1, dc,
                        rate, sensing, r_c, psi_c, psi_d, r_d, a_d, per_stage, k2,
                        has_env, env, wp, w1)
            for i in range(ny):
                tmp[i] = y[i] + half * k2[i]
            _derivative(pkind, p, f, m, lay, tau, ckind, q, s, tmp, nx, nc, track, y1, kk1, n1, dc,
                        rate, sensing, r_c, psi_c, psi_d, r_d, a_d, per_stage, k3,
                        has_env, env, wp, w1)
            for i in range(ny):
                tmp[i] = y[i] + dt * k3[i]
            _derivative(pkind, p, f, m, lay, tau, ckind, q, s, tmp, nx, nc, track, y2, kk2, n2, dc,
                        rate, sensing, r_c, psi_c, psi_d, r_d, a_d, per_stage, k4,
                        has_env, env, wp, w2)
            for i in range(ny):
                y[i] = y[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            y[nx] = rudder_stop(y[nx], s[0])
            if nc:
                y[nx + 1] = _project(ckind, q, y[nx + 1])
            rate_real = (y[nx] - delta) / dt
            acc[j, 3] += rate_real * rate_real
            acc[j, 9] += abs(rate_real) >= AT_LIMIT * s[1]
            bad = -1
            for i in range(ny):
                if not math.isfinite(y[i]):
                    bad = i
                    break
            if bad >= 0 or abs(y[ir]) > max_r:
                st_step[j] = k + 1
                st_state[j] = bad
                st_value[j] = abs(y[ir])
                break


# ---------------------------------------------------------------------------------------
# Parameter tables
# ---------------------------------------------------------------------------------------

def _plant_row(plant):
    """Kind, parameters, force and inverse mass matrices, layout and initial state."""
    f = np.zeros((4, 22))
    m = np.zeros((4, 4))
    p = np.zeros(10)
    x0 = np.zeros(MAX_STATES)
    if type(plant) is ve.YawModel:
        c = plant.coefficients
        p[:5] = c.a1, c.a2, c.a3, c.a4, plant.speed_m_s
        return YAW1DOF, p, f, m, np.array([2, 0, 1, -1, -1, -1, -1, -1, 0]), x0
    if type(plant) is ShipPlant:
        names = plant.state_names

        def row(name):
            return names.index(name) if name in names else -1

        layout = np.array([len(names), row("yaw_rate_rad_s"), row("yaw_rad"),
                           row("surge_speed_m_s"), row("sway_speed_m_s"), row("roll_rate_rad_s"),
                           row("roll_rad"), row("shaft_speed_rps"),
                           1 if plant.roll_row is not None else 0])
        x0[:len(names)] = plant.equilibrium
        return (_SHIP_KERNELS[plant.kernel], np.asarray(plant.kernel_parameters, dtype=float),
                f, m, layout, x0)
    force, mass_inv, *rest = plant.kernel_parameters()
    f[:], m[:] = force, mass_inv
    p[:9] = [float(v) for v in rest]
    p[9] = plant.speed_m_s
    x0[0] = plant.speed_m_s
    return FOURDOF, p, f, m, np.array([6, 3, 5, 0, 1, 2, 4, -1, 0]), x0


def _controller_row(con) -> tuple[int, np.ndarray]:
    kind = _CONTROLLERS[type(con)]
    if kind <= SMCNDO:
        q = np.zeros(14)
        d = con.design
        q[[K, PHI, H1, H2]] = con.k, con.phi, con.h1, con.h2
        q[[DA1, DA2, DA3, DA4]] = d.a1, d.a2, d.a3, d.a4
        if kind == SMC:
            q[GAIN] = con.eta
        elif kind == ASMC:
            q[[ALPHA, ETA_MIN, ETA_MAX]] = con.alpha, con.eta_min, con.eta_max
            q[C0] = con.initial_state(1)[0, 0]
        else:
            q[GAIN], q[NDO_GAIN] = con.eta0, con.ndo_gain
            q[C0] = con.initial_state(1)[0, 0]
        return kind, q
    if kind == ZIGZAG:
        return kind, np.array([con.rudder_rad, con.heading_rad])
    if kind == INTEGRAL:
        kp, kd, ki = con.gains
        gain_k, t_s = con.nomoto
        return kind, np.array([kp, kd, ki, gain_k, t_s, con.rudder_limit_rad])
    times = np.asarray(con.times_s, dtype=float)
    commands = np.asarray(con.commands_rad, dtype=float)
    return kind, np.concatenate([[times.size], times, commands])


def _steering_row(steering, dt_s: float) -> np.ndarray:
    return np.array([steering.max_angle_rad, steering.max_rate_rad_s, steering.dead_band_rad,
                     steering.effective_time_constant(dt_s),
                     1.0 if steering.holds_rate_over_step else 0.0])


def _table(components, build):
    """Distinct components' rows, and each run's row index (components compared by id)."""
    index: dict[int, int] = {}
    rows, which = [], np.empty(len(components), dtype=np.int64)
    for i, comp in enumerate(components):
        key = id(comp)
        if key not in index:
            index[key] = len(rows)
            rows.append(build(comp))
        which[i] = index[key]
    return rows, which


def _stack(rows: list[np.ndarray]) -> np.ndarray:
    width = max(r.size for r in rows)
    out = np.zeros((len(rows), width))
    for i, r in enumerate(rows):
        out[i, :r.size] = r
    return out


def _environment_arrays(environment):
    """``has_env``, the scalars row, the wind parameters and the wind speed table."""
    if environment is None:
        return False, np.zeros(6), np.zeros(len(wi.WIND_PARAMETERS)), np.zeros((0, 0))
    env = np.zeros(6)
    wind, current = environment.wind, environment.current
    if wind is not None:
        env[ENV_MODEL], env[ENV_FROM] = wind.model_code, wind.from_rad
        wp = np.ascontiguousarray(wind.parameter_vector(), dtype=float)
    else:
        wp = np.zeros(len(wi.WIND_PARAMETERS))
    if current is not None:
        env[ENV_C_SPEED], env[ENV_C_TOWARDS] = current.speed_m_s, current.towards_rad
    env[ENV_C_NORTH], env[ENV_C_EAST] = (environment.current_north_m_s,
                                         environment.current_east_m_s)
    return (True, env, wp,
            np.ascontiguousarray(environment.wind_speed_m_s, dtype=float))


def integrate(plants, steerings, controllers, table, rows, dt_s, n_steps, reference,
              sampling, max_yaw_rate_rad_s, sensors, observer, keep, track, initial_state,
              environment=None):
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
    """
    n_runs = rows.size
    per_stage = sampling == "stage"
    ref = [np.ascontiguousarray(x, dtype=float) for x in
           (reference.heading_rad, reference.rate_rad_s, reference.acceleration_rad_s2)]
    slots = np.full(n_runs, -1, dtype=np.int64)
    slots[keep] = np.arange(keep.size)
    rec = np.full((keep.size, len(CATALOGUE), n_steps + 1), np.nan)
    acc = np.zeros((n_runs, N_SUMS))
    step = np.zeros(n_runs, np.int64)
    state = np.zeros(n_runs, np.int64)
    value = np.zeros(n_runs)
    plant_rows, pidx = _table(plants, _plant_row)
    con_rows, cidx = _table(controllers, _controller_row)
    steer_rows, sidx = _table(steerings, lambda s: _steering_row(s, dt_s))
    pkinds = np.array([plant_rows[i][0] for i in pidx], dtype=np.int64)
    ckinds = np.array([con_rows[i][0] for i in cidx], dtype=np.int64)
    rows = np.asarray(rows, dtype=np.int64)
    lane = ((pkinds == YAW1DOF) & (ckinds <= SMCNDO) & (sensors is None)
            & (observer is None) & (not track) & (initial_state is None)
            & (environment is None))
    def run_lanes(loop, idx, params):
        """Runs ``idx`` through a lane loop, grouped by equal parameters and controller."""
        _, groups = np.unique(np.column_stack([params, ckinds[idx]]), axis=0,
                              return_inverse=True)
        sub_acc = np.zeros((idx.size, N_SUMS))
        sub_status = np.zeros(idx.size, dtype=np.int64)
        loop(groups.reshape(-1).astype(np.int64), ckinds[idx], params, rows[idx], table, *ref,
             float(dt_s), int(n_steps), per_stage, slots[idx], rec, sub_acc, sub_status, LANES)
        acc[idx] = sub_acc
        step[idx] = sub_status

    if lane.any():
        idx = np.flatnonzero(lane)
        params = np.empty((idx.size, N_LANE_PARAMS))
        for n, i in enumerate(idx):
            params[n, :14] = con_rows[cidx[i]][1]
            params[n, PA1:PA4 + 1] = plant_rows[pidx[i]][1][:4]
            params[n, MAX_ANGLE:HOLD_RATE + 1] = steer_rows[sidx[i]]
            params[n, MAX_R] = max_yaw_rate_rad_s
        run_lanes(_lane_all, idx, params)
    # The same conditions for the 4-DOF plant's lane loop.
    flow = np.array([r[0] == FOURDOF and r[1][1] > 0.5 for r in plant_rows], dtype=bool)[pidx]
    lane4 = ((pkinds == FOURDOF) & ~flow & (ckinds <= SMCNDO) & (sensors is None)
             & (observer is None) & (not track) & (initial_state is None)
             & (environment is None) & FOURDOF_LANES)
    if lane4.any():
        idx = np.flatnonzero(lane4)
        params = np.zeros((idx.size, N_LANE4_PARAMS))
        for n, i in enumerate(idx):
            _, p, f, m, _, _ = plant_rows[pidx[i]]
            params[n, :14] = con_rows[cidx[i]][1]
            params[n, MAX_ANGLE:HOLD_RATE + 1] = steer_rows[sidx[i]]
            params[n, MAX_R] = max_yaw_rate_rad_s
            params[n, P4_SCALARS:P4_FORCE] = p
            params[n, P4_FORCE:P4_MASS] = f.reshape(-1)
            params[n, P4_MASS:] = m.reshape(-1)
        run_lanes(_lane4_all, idx, params)
        lane = lane | lane4
    general = np.flatnonzero(~lane)
    # The lane loop only says when a run failed; the general loop names the state.
    redo = np.concatenate([general, np.flatnonzero(lane)[step[lane] > 0]]).astype(np.int64)
    if redo.size:
        # A lane run redone here is recorded afresh: its series end at the failure (NaN
        # after it, as on the numpy path), not with the lane loop's values past it.
        kept = slots[redo]
        rec[kept[kept >= 0]] = np.nan
        has_sensors = sensors is not None
        sens_h = (np.ascontiguousarray(sensors.heading_rad[redo], dtype=float) if has_sensors
                  else np.zeros((0, 0)))
        sens_r = (np.ascontiguousarray(sensors.yaw_rate_rad_s[redo], dtype=float)
                  if has_sensors else np.zeros((0, 0)))
        if observer is not None:
            ophi, ogamma, oh, ogain = (np.ascontiguousarray(a, dtype=float)
                                       for a in observer.matrices())
        else:
            ophi, ogamma, oh, ogain = np.zeros((5, 5)), np.zeros(5), np.zeros((2, 5)), \
                np.zeros((5, 2))
        pp = _stack([r[1] for r in plant_rows])
        ff = np.ascontiguousarray(np.stack([r[2] for r in plant_rows]))
        mm = np.ascontiguousarray(np.stack([r[3] for r in plant_rows]))
        pl = np.ascontiguousarray(np.stack([r[4] for r in plant_rows]), dtype=np.int64)
        pe = np.ascontiguousarray(np.stack([r[5] for r in plant_rows]))
        cp = _stack([r[1] for r in con_rows])
        sp = np.stack(steer_rows)
        sub_acc = np.zeros((redo.size, N_SUMS))
        sub_step = np.zeros(redo.size, np.int64)
        sub_state = np.zeros(redo.size, np.int64)
        sub_value = np.zeros(redo.size)
        _general(pkinds[redo], pp, ff, mm, pl, pe, pidx[redo], ckinds[redo], cp, cidx[redo], sp,
                 sidx[redo], rows[redo], table, sens_h, sens_r, has_sensors, ophi, ogamma, oh,
                 ogain, observer is not None, *ref, float(dt_s), int(n_steps), per_stage,
                 bool(track), float(max_yaw_rate_rad_s),
                 np.zeros(0) if initial_state is None else initial_state, slots[redo], rec,
                 sub_acc, sub_step, sub_state, sub_value, *_environment_arrays(environment))
        acc[redo] = sub_acc
        step[redo], state[redo], value[redo] = sub_step, sub_state, sub_value
    layouts = np.array([plant_rows[i][4] for i in pidx], dtype=np.int64)
    metrics = _metrics(acc, layouts, ckinds, n_steps)
    signals = _signals(rec, plants, controllers, keep, sensors, observer, track)
    if environment is not None and keep.size:
        signals.update({sig.name: np.ascontiguousarray(rec[:, CATALOGUE.index(sig.name), :])
                        for sig in ENVIRONMENT_SIGNALS})
    return metrics, {"step": step, "state": state, "value": value}, signals


def _metrics(acc, layouts, ckinds, n_steps: int) -> dict[str, np.ndarray]:
    n = n_steps + 1
    out = {
        "yaw_deg": np.degrees(np.sqrt(acc[:, 0] / n)),
        "yaw_rate_deg_s": np.degrees(np.sqrt(acc[:, 1] / n)),
        "rudder_deg": np.degrees(np.sqrt(acc[:, 2] / n)),
        "rudder_rate_deg_s": np.degrees(np.sqrt(acc[:, 3] / max(n_steps, 1))),
        "wave_moment_Nm": np.sqrt(acc[:, 4] / n),
        "ndo_estimate_Nm": np.where(ckinds == SMCNDO, np.sqrt(acc[:, 5] / n), np.nan),
    }
    rolls, surges = layouts[:, IPHI] >= 0, layouts[:, IU] >= 0
    if rolls.any():
        out["roll_deg"] = np.where(rolls, np.degrees(np.sqrt(acc[:, 6] / n)), np.nan)
    if surges.any():
        out["speed_loss_kn"] = np.where(surges, acc[:, 7] / n / KNOT_M_S, np.nan)
    out["max_heading_deviation_deg"] = np.degrees(acc[:, 8])
    out["rate_limit_fraction"] = acc[:, 9] / max(n_steps, 1)
    return out


def _signals(rec, plants, controllers, keep, sensors, observer, track) -> dict[str, np.ndarray]:
    if not keep.size:
        return {}
    names = recorded_signal_names([plants[i] for i in keep], [controllers[i] for i in keep],
                                  sensors is not None or observer is not None, observer, track)
    return {name: np.ascontiguousarray(rec[:, CATALOGUE.index(name), :]) for name in names}
