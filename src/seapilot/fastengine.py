"""Compiled batch engine for campaigns: thousands of runs, metrics without time series.

The same closed loop as :func:`seapilot.engine.simulate_batch` (zero-order-hold command at
the start of each step, classical RK4 over plant, rudder and controller state with the
wave moment at ``t``, ``t + dt/2``, ``t + dt``, then the rudder stop and the controller's
projection), compiled with numba for the 1-DOF yaw plant and the sliding-mode family
(SMC, ASMC, SMC+NDO).  The equations are not rewritten: the kernels of
:mod:`seapilot.vessel`, :mod:`seapilot.steering` and :mod:`seapilot.controllers` are
compiled as they are and called here.

Every run has its own parameters (plant coefficients, gains, steering machine) and its own
row of the wave-moment table, so a campaign of different speeds, sea states, controllers
and gains is one call.  Runs with identical parameters are integrated together in lanes
of :data:`LANES`: the command (``tanh``, the heading wrap) is evaluated lane by lane once
per step, then the four RK4 stages run as one loop over the lanes that the compiler
vectorises (SMC, SMC+NDO), with the parameter divisions hoisted out of it.

The Table 2 metrics are accumulated inside the loop (sums of squares), so memory stays
at the wave table however many runs there are; the recorded signals are optional.
Anything the compiled kernel does not cover (another plant or controller) goes through
:func:`seapilot.engine.simulate_batch` unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from . import controllers as ctl
from . import engine
from . import steering as st
from . import vessel as ve
from .errors import SimulationError
from .jitcache import inline_jit, kernel_jit
from .metrics import TABLE2_ROWS, table2_metrics

# One implementation of each equation: the library's own kernels, compiled.
# Cached on disk under a hash of every kernel module's source (a plain numba cache would
# go stale on an edit to vessel, steering or controllers, whose kernels are inlined here).
_jit = kernel_jit(error_model="numpy")
# Inlined into the loop at numba-IR level: a call per stage would cost more than its body.
_inline = inline_jit(error_model="numpy")
yaw_acceleration = _inline(ve.yaw_acceleration)
rudder_rate = _inline(st.rudder_rate)
rudder_stop = _inline(st.rudder_stop)
heading_error = _inline(ctl.heading_error)
sliding_variable = _inline(ctl.sliding_variable)
sliding_mode_command = _inline(ctl.sliding_mode_command)
adaptive_gain_rate = _inline(ctl.adaptive_gain_rate)
ndo_state_rate = _inline(ctl.ndo_state_rate)
ndo_estimate = _inline(ctl.ndo_estimate)

KINDS = {ctl.SMC: 0, ctl.ASMC: 1, ctl.SMCNDO: 2}
"""Controller classes the kernel integrates, and their codes."""

# Columns of the per-run parameter table.
(PA1, PA2, PA3, PA4, DA1, DA2, DA3, DA4, K, PHI, H1, H2, GAIN, ALPHA, ETA_MIN, ETA_MAX,
 NDO_GAIN, C0, MAX_ANGLE, MAX_RATE, DEAD_BAND, T_C, HOLD_RATE, MAX_R) = range(24)
N_PARAMS = 24

RECORDED = ("yaw_rad", "yaw_rate_rad_s", "rudder_rad", "rudder_command_rad", "wave_moment_Nm",
            "sliding_variable", "adaptive_gain", "disturbance_estimate_Nm")
"""Signals the kernel can record, in the order of its recording array."""

METRIC_KEYS = tuple(key for key, _, _ in TABLE2_ROWS)
LANES = 16
"""Runs integrated together, stage by stage (their arithmetic overlaps in the processor)."""


@_inline
def _command(kind, r, e, c, r_d, a_d, q):
    """Rudder command, sliding variable and NDO estimate for heading error ``e``."""
    s = sliding_variable(r - r_d, e, q[H1], q[H2])
    d_hat = math.nan
    d_bar = 0.0
    gain = q[GAIN]
    if kind == 1:
        gain = c
    elif kind == 2:
        d_hat = ndo_estimate(c, r, q[NDO_GAIN], q[DA4])
        d_bar = q[DA4] * d_hat
    dc = sliding_mode_command(r, r_d, a_d, s, d_bar, gain, q[K], q[PHI], q[H1], q[H2],
                              q[DA2], q[DA3])
    return dc, s, d_hat


@_inline
def _rhs(kind, per_stage, r, psi, delta, c, d, delta_c, rate, psi_d, r_d, a_d, q):
    """Derivatives of ``(r, psi, delta, controller state)`` of one run."""
    if per_stage:
        delta_c = _command(kind, r, heading_error(psi, psi_d), c, r_d, a_d, q)[0]
    if q[HOLD_RATE] > 0.0:
        ddelta = rate
    else:
        ddelta = rudder_rate(delta, delta_c, q[MAX_ANGLE], q[MAX_RATE], q[DEAD_BAND], q[T_C])
    dr = yaw_acceleration(r, delta, d, q[PA1], q[PA2], q[PA3], q[PA4])
    dc = 0.0
    if kind == 1:
        s = sliding_variable(r - r_d, heading_error(psi, psi_d), q[H1], q[H2])
        dc = adaptive_gain_rate(s, c, q[ALPHA], q[ETA_MAX])
    elif kind == 2:
        dc = ndo_state_rate(c, r, delta, q[NDO_GAIN], q[DA1], q[DA2], q[DA3], q[DA4])
    return dr, r, ddelta, dc


@_inline
def _rk4_lanes(kind, per_stage, q, r_, psi_, delta_, c_, rates_, bad_, d0_, dm_, d1_, dc_,
               rate_, n, k, psi_d, r_d, a_d, dt):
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
        a_r, a_p, a_d_, a_c = _rhs(kind, per_stage, r, psi, delta, c, d0, dcj, rate, psi_d,
                                   r_d, a_d, q)
        b_r, b_p, b_d, b_c = _rhs(kind, per_stage, r + half * a_r, psi + half * a_p,
                                  delta + half * a_d_, c + half * a_c, dm, dcj, rate, psi_d,
                                  r_d, a_d, q)
        c_r, c_p, c_d, c_c = _rhs(kind, per_stage, r + half * b_r, psi + half * b_p,
                                  delta + half * b_d, c + half * b_c, dm, dcj, rate, psi_d,
                                  r_d, a_d, q)
        e_r, e_p, e_d, e_c = _rhs(kind, per_stage, r + dt * c_r, psi + dt * c_p,
                                  delta + dt * c_d, c + dt * c_c, d1, dcj, rate, psi_d, r_d,
                                  a_d, q)
        # k1 + 2 k2 + 2 k3 + k4, summed in that order as the reference engine does.
        rn = r + sixth * (a_r + 2.0 * b_r + 2.0 * c_r + e_r)
        pn = psi + sixth * (a_p + 2.0 * b_p + 2.0 * c_p + e_p)
        dn = rudder_stop(delta + sixth * (a_d_ + 2.0 * b_d + 2.0 * c_d + e_d), q[MAX_ANGLE])
        cn = c + sixth * (a_c + 2.0 * b_c + 2.0 * c_c + e_c)
        if kind == 1:
            cn = min(max(cn, q[ETA_MIN]), q[ETA_MAX])
        rate_real = (dn - delta) / dt
        rates_[j] += rate_real * rate_real
        # NaN or inf anywhere makes this sum non-finite; so does a runaway yaw rate (the
        # reference engine's bound).  The first such step is kept.
        probe = rn + pn + dn + cn
        failed = (probe - probe != 0.0) | (abs(rn) > q[MAX_R])
        bad_[j] += (bad_[j] == 0.0) * failed * (k + 1.0)
        r_[j], psi_[j], delta_[j], c_[j] = rn, pn, dn, cn


@_jit
def _run_block(kind, q, runs, rows, moments, psi_ref, r_ref, a_ref, dt, n_steps,
               per_stage, record, rec, acc, status):
    """Integrate the runs ``runs`` (same parameters ``q``, controller ``kind``) together.

    ``q`` comes in as an argument, a tuple of scalars, so that the compiler knows it
    invariant and hoists the kernels' divisions by parameters out of the loops.
    """
    n = runs.shape[0]
    r_ = np.zeros(n)
    psi_ = np.zeros(n)
    delta_ = np.zeros(n)
    c_ = np.full(n, q[C0])
    rates_ = np.zeros(n)
    bad_ = np.zeros(n)
    d0_ = np.zeros(n)
    dm_ = np.zeros(n)
    d1_ = np.zeros(n)
    dc_ = np.zeros(n)
    rate_ = np.zeros(n)
    sums = np.zeros((6, n))
    for k in range(n_steps + 1):
        psi_d = psi_ref[k]
        r_d = r_ref[k]
        a_d = a_ref[k]
        for j in range(n):
            r, psi, delta, c = r_[j], psi_[j], delta_[j], c_[j]
            e = heading_error(psi, psi_d)
            dcj, s, d_hat = _command(kind, r, e, c, r_d, a_d, q)
            d0 = moments[rows[j], 2 * k]
            sums[0, j] += e * e
            sums[1, j] += r * r
            sums[2, j] += delta * delta
            sums[4, j] += d0 * d0
            if kind == 2:
                sums[5, j] += d_hat * d_hat
            if record:
                i = runs[j]
                rec[0, i, k] = psi
                rec[1, i, k] = r
                rec[2, i, k] = delta
                rec[3, i, k] = dcj
                rec[4, i, k] = d0
                rec[5, i, k] = s
                if kind == 1:
                    rec[6, i, k] = c
                elif kind == 2:
                    rec[7, i, k] = d_hat
            if k < n_steps:
                d0_[j] = d0
                dm_[j] = moments[rows[j], 2 * k + 1]
                d1_[j] = moments[rows[j], 2 * k + 2]
                dc_[j] = dcj
                if q[HOLD_RATE] > 0.0:
                    rate_[j] = rudder_rate(delta, dcj, q[MAX_ANGLE], q[MAX_RATE],
                                           q[DEAD_BAND], q[T_C])
        if k == n_steps:
            break
        # Constant kind and sampling in each branch: a specialised loop for each.
        if per_stage:
            _rk4_lanes(kind, True, q, r_, psi_, delta_, c_, rates_, bad_, d0_, dm_, d1_, dc_,
                       rate_, n, k, psi_d, r_d, a_d, dt)
        elif kind == 2:
            _rk4_lanes(2, False, q, r_, psi_, delta_, c_, rates_, bad_, d0_, dm_, d1_, dc_,
                       rate_, n, k, psi_d, r_d, a_d, dt)
        elif kind == 0:
            _rk4_lanes(0, False, q, r_, psi_, delta_, c_, rates_, bad_, d0_, dm_, d1_, dc_,
                       rate_, n, k, psi_d, r_d, a_d, dt)
        else:
            _rk4_lanes(kind, False, q, r_, psi_, delta_, c_, rates_, bad_, d0_, dm_, d1_, dc_,
                       rate_, n, k, psi_d, r_d, a_d, dt)
    for j in range(n):
        i = runs[j]
        status[i] = int(bad_[j])
        sums[3, j] = rates_[j]
        for m in range(6):
            acc[i, m] = sums[m, j]


@_jit
def _run_all(groups, kinds, params, rows, moments, psi_ref, r_ref, a_ref, dt, n_steps,
             per_stage, record, rec, acc, status, lanes):
    """Blocks of up to ``lanes`` runs with identical parameters (``groups``), in turn."""
    order = np.argsort(groups, kind="mergesort")
    n_runs = groups.shape[0]
    start = 0
    while start < n_runs:
        group = groups[order[start]]
        stop = start
        while stop < n_runs and stop - start < lanes and groups[order[stop]] == group:
            stop += 1
        runs = order[start:stop].copy()
        p = params[runs[0]]
        # A tuple of scalars: loop-invariant, no reference counting in the loops.
        q = (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11], p[12], p[13],
             p[14], p[15], p[16], p[17], p[18], p[19], p[20], p[21], p[22], p[23])
        _run_block(kinds[runs[0]], q, runs, rows[runs], moments, psi_ref, r_ref, a_ref, dt,
                   n_steps, per_stage, record, rec, acc, status)
        start = stop


def supports(plant, controller) -> bool:
    """True if the compiled kernel integrates this plant and controller exactly.

    Examples
    --------
    >>> from seapilot.scenario import load_scenario
    >>> s = load_scenario("liu2019")
    >>> supports(s.plant(), s.controller("smc_ndo"))
    True
    """
    return type(plant) is ve.YawModel and type(controller) in KINDS


def _per_run(value, n_runs: int, name: str) -> list:
    if isinstance(value, Sequence) and not isinstance(value, str):
        if len(value) != n_runs:
            raise ValueError(f"{name}: need one per run ({n_runs}), got {len(value)}")
        return list(value)
    return [value] * n_runs


def _parameter_row(plant, steering: st.SteeringMachine, controller, dt_s: float,
                   max_yaw_rate_rad_s: float = engine.MAX_YAW_RATE_RAD_S) -> np.ndarray:
    p = np.zeros(N_PARAMS)
    a = plant.coefficients
    d = controller.design
    p[[PA1, PA2, PA3, PA4]] = a.a1, a.a2, a.a3, a.a4
    p[[DA1, DA2, DA3, DA4]] = d.a1, d.a2, d.a3, d.a4
    p[[K, PHI, H1, H2]] = controller.k, controller.phi, controller.h1, controller.h2
    if isinstance(controller, ctl.SMC):
        p[GAIN] = controller.eta
    elif isinstance(controller, ctl.ASMC):
        p[[ALPHA, ETA_MIN, ETA_MAX]] = controller.alpha, controller.eta_min, controller.eta_max
    else:
        p[GAIN], p[NDO_GAIN] = controller.eta0, controller.ndo_gain
    p[C0] = controller.initial_state(1)[0, 0] if controller.state_names else 0.0
    p[[MAX_ANGLE, MAX_RATE, DEAD_BAND]] = (steering.max_angle_rad, steering.max_rate_rad_s,
                                           steering.dead_band_rad)
    p[T_C] = steering.effective_time_constant(dt_s)
    p[HOLD_RATE] = 1.0 if steering.holds_rate_over_step else 0.0
    p[MAX_R] = max_yaw_rate_rad_s
    return p


def _integrate(plants, steerings, controllers, moments, rows, dt_s, n_steps, reference,
               controller_sampling, record, lanes, max_yaw_rate_rad_s):
    n_runs = len(rows)
    if reference is None:
        reference = engine.Reference.constant(0.0, n_steps)
    if controller_sampling not in ("step", "stage"):
        raise ValueError("controller_sampling must be 'step' or 'stage', "
                         f"got {controller_sampling!r}")
    params = np.empty((n_runs, N_PARAMS))
    kinds = np.empty(n_runs, dtype=np.int64)
    cache: dict[tuple[int, int, int], np.ndarray] = {}
    for i, (plant, steer, con) in enumerate(zip(plants, steerings, controllers, strict=True)):
        key = (id(plant), id(steer), id(con))
        if key not in cache:
            if hasattr(con, "check_step"):
                con.check_step(dt_s)
            cache[key] = _parameter_row(plant, steer, con, dt_s, max_yaw_rate_rad_s)
        params[i] = cache[key]
        kinds[i] = KINDS[type(con)]
    acc = np.zeros((n_runs, len(METRIC_KEYS)))
    status = np.zeros(n_runs, dtype=np.int64)
    rec = (np.full((len(RECORDED), n_runs, n_steps + 1), np.nan) if record
           else np.empty((len(RECORDED), 0, 0)))
    ref = [np.ascontiguousarray(x, dtype=float) for x in
           (reference.heading_rad, reference.rate_rad_s, reference.acceleration_rad_s2)]
    # Runs with identical parameters are integrated together, lane by lane.
    _, groups = np.unique(np.column_stack([params, kinds]), axis=0, return_inverse=True)
    _run_all(groups.reshape(-1).astype(np.int64), kinds, params,
             np.asarray(rows, dtype=np.int64), moments, *ref, float(dt_s), int(n_steps),
             controller_sampling == "stage", record, rec, acc, status, lanes)
    return kinds, acc, status, rec


def _metrics_from_sums(kinds, acc, n_steps: int) -> dict[str, np.ndarray]:
    n = n_steps + 1
    out = {
        "yaw_deg": np.degrees(np.sqrt(acc[:, 0] / n)),
        "yaw_rate_deg_s": np.degrees(np.sqrt(acc[:, 1] / n)),
        "rudder_deg": np.degrees(np.sqrt(acc[:, 2] / n)),
        "rudder_rate_deg_s": np.degrees(np.sqrt(acc[:, 3] / max(n_steps, 1))),
        "wave_moment_Nm": np.sqrt(acc[:, 4] / n),
        "ndo_estimate_Nm": np.where(kinds == 2, np.sqrt(acc[:, 5] / n), np.nan),
    }
    return out


def _raise_diverged(status, dt_s: float) -> None:
    bad = np.flatnonzero(status)
    if bad.size:
        i = bad[np.argmin(status[bad])]
        raise SimulationError(f"simulation diverged at t = {status[i] * dt_s:.2f} s "
                              f"(run {i}): a state is not finite or the yaw rate ran away")


def simulate_metrics(
    plant,
    steering: st.SteeringMachine | Sequence[st.SteeringMachine],
    controller,
    moments_Nm: np.ndarray,
    dt_s: float,
    n_steps: int,
    *,
    wave_rows: np.ndarray | None = None,
    reference: engine.Reference | None = None,
    controller_sampling: str = "step",
    on_divergence: str = "raise",
    lanes: int = LANES,
    max_yaw_rate_rad_s: float = engine.MAX_YAW_RATE_RAD_S,
) -> dict[str, np.ndarray]:
    """Table 2 metrics of many closed-loop runs, without storing their time series.

    Parameters
    ----------
    plant, steering, controller : object or sequence of objects
        One for all runs, or one per run (runs may differ in speed, gains, controller).
    moments_Nm : ndarray, shape (n_rows, 2 n_steps + 1)
        Wave yaw moments sampled every ``dt/2``; run ``i`` uses row ``wave_rows[i]``.
    dt_s : float
        RK4 step.
    n_steps : int
        Number of steps.
    wave_rows : ndarray of int, optional
        Row of ``moments_Nm`` of each run (default: run ``i`` uses row ``i``).  Runs of
        different controllers in the same sea share a row (common random numbers).
    reference : Reference, optional
        Desired heading, shared by all runs (default course keeping at 0).
    controller_sampling : {"step", "stage"}
        As :func:`seapilot.engine.simulate_batch`.
    on_divergence : {"raise", "nan"}
        A run whose state stops being finite, or whose yaw rate exceeds
        ``max_yaw_rate_rad_s``, raises :class:`SimulationError`, or gets NaN metrics.
    lanes : int
        Runs interleaved in the compiled loop (a speed knob only; results do not change).

    Returns
    -------
    dict of str to ndarray, shape (n_runs,)
        The keys of :data:`seapilot.metrics.TABLE2_ROWS`, equal to
        ``metrics.table2_metrics(engine.simulate_batch(...))`` to rounding.

    Examples
    --------
    >>> from seapilot.scenario import load_scenario
    >>> from seapilot.runner import realise_disturbance
    >>> s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 20, "seeds": 3})
    >>> moments, _ = realise_disturbance(s, s.simulation.seed_list)
    >>> m = simulate_metrics(s.plant(), s.steering_machine(), s.controller("smc_ndo"),
    ...                      moments, s.simulation.dt_s, s.simulation.n_steps)
    >>> m["yaw_deg"].shape
    (3,)
    """
    moments = np.ascontiguousarray(np.atleast_2d(moments_Nm), dtype=float)
    if moments.ndim != 2 or moments.shape[1] < 2 * n_steps + 1:
        raise ValueError("moments_Nm must have shape (n_rows, >= 2 n_steps + 1)")
    rows = (np.arange(moments.shape[0]) if wave_rows is None
            else np.asarray(wave_rows, dtype=np.int64))
    if rows.size and (rows.min() < 0 or rows.max() >= moments.shape[0]):
        raise ValueError("wave_rows must index rows of moments_Nm")
    if on_divergence not in ("raise", "nan"):
        raise ValueError(f"on_divergence must be 'raise' or 'nan', got {on_divergence!r}")
    n_runs = rows.size
    plants = _per_run(plant, n_runs, "plant")
    steerings = _per_run(steering, n_runs, "steering")
    controllers = _per_run(controller, n_runs, "controller")
    fast = np.array([supports(p, c) for p, c in zip(plants, controllers, strict=True)], bool)
    out = {key: np.full(n_runs, np.nan) for key in METRIC_KEYS}
    idx = np.flatnonzero(fast)
    if idx.size:
        kinds, acc, status, _ = _integrate([plants[i] for i in idx], [steerings[i] for i in idx],
                                           [controllers[i] for i in idx], moments, rows[idx],
                                           dt_s, n_steps, reference, controller_sampling, False,
                                           lanes, max_yaw_rate_rad_s)
        if on_divergence == "raise":
            _raise_diverged(status, dt_s)
        values = _metrics_from_sums(kinds, acc, n_steps)
        for key in METRIC_KEYS:
            values[key][status > 0] = np.nan
            out[key][idx] = values[key]
    # Anything else: the reference engine, one batch per distinct set of components.
    groups: dict[tuple[int, int, int], list[int]] = {}
    for i in np.flatnonzero(~fast):
        groups.setdefault((id(plants[i]), id(steerings[i]), id(controllers[i])), []).append(i)
    for members in groups.values():
        i0 = members[0]
        try:
            batch = engine.simulate_batch(plants[i0], steerings[i0], controllers[i0],
                                          moments[rows[members]], dt_s, n_steps,
                                          reference=reference,
                                          controller_sampling=controller_sampling,
                                          max_yaw_rate_rad_s=max_yaw_rate_rad_s)
        except SimulationError:
            if on_divergence == "raise":
                raise
            continue
        for key, value in table2_metrics(batch).items():
            if key in out:
                out[key][members] = value
    return out


def simulate_batch(
    plant,
    steering: st.SteeringMachine,
    controller,
    moments_Nm: np.ndarray,
    dt_s: float,
    n_steps: int,
    *,
    elevations_m: np.ndarray | None = None,
    reference: engine.Reference | None = None,
    seeds: tuple[int, ...] | None = None,
    controller_sampling: str = "step",
    max_yaw_rate_rad_s: float = engine.MAX_YAW_RATE_RAD_S,
    sensors=None,
    observer=None,
) -> engine.BatchResult:
    """Compiled drop-in for :func:`seapilot.engine.simulate_batch` (time series recorded).

    Same arguments and result; the signals agree with the reference engine to rounding.
    Plants and controllers the kernel does not cover, sensor errors and observers are
    passed to the reference engine.

    Examples
    --------
    >>> from seapilot.scenario import load_scenario
    >>> from seapilot.runner import realise_disturbance
    >>> s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 10, "seeds": 2})
    >>> moments, _ = realise_disturbance(s, (0, 1))
    >>> b = simulate_batch(s.plant(), s.steering_machine(), s.controller("asmc"), moments,
    ...                    0.1, 100)
    >>> b.yaw_rad.shape
    (2, 101)
    """
    moments = np.atleast_2d(np.asarray(moments_Nm, dtype=float))
    if (not supports(plant, controller) or moments.ndim != 2 or sensors is not None
            or observer is not None):
        return engine.simulate_batch(plant, steering, controller, moments_Nm, dt_s, n_steps,
                                     elevations_m=elevations_m, reference=reference,
                                     seeds=seeds, controller_sampling=controller_sampling,
                                     max_yaw_rate_rad_s=max_yaw_rate_rad_s, sensors=sensors,
                                     observer=observer)
    if moments.shape[1] < 2 * n_steps + 1:
        raise ValueError("moments_Nm must hold 2 n_steps + 1 samples per run")
    moments = np.ascontiguousarray(moments)
    n_runs = moments.shape[0]
    if reference is None:
        reference = engine.Reference.constant(0.0, n_steps)
    _, _, status, rec = _integrate([plant] * n_runs, [steering] * n_runs,
                                   [controller] * n_runs, moments, np.arange(n_runs), dt_s,
                                   n_steps, reference, controller_sampling, True, LANES,
                                   max_yaw_rate_rad_s)
    _raise_diverged(status, dt_s)
    signals = {name: np.full((n_runs, n_steps + 1), np.nan) for name, _ in engine.SIGNALS}
    for j, name in enumerate(RECORDED):
        signals[name] = rec[j]
    signals["heading_reference_rad"] = np.tile(np.asarray(reference.heading_rad, float),
                                               (n_runs, 1))
    if elevations_m is not None:
        signals["wave_elevation_m"] = np.array(np.atleast_2d(elevations_m)[:, 0:2 * n_steps + 1:2])
    return engine.BatchResult(
        time_s=np.arange(n_steps + 1) * dt_s,
        seeds=tuple(seeds) if seeds is not None else tuple(range(n_runs)),
        controller=controller.name,
        signals=signals,
        dt_s=dt_s,
    )
