"""Standard open-loop manoeuvres of the 4-DOF model: turning circle and zig-zag.

The rudder is commanded open loop through the steering machine
(:func:`seapilot.steering.rudder_rate`), and the plant, the rudder angle and the horizontal
position are advanced together by a fixed-step classical RK4 with the command held over
each step (as in :mod:`seapilot.engine`).  Calm water.

Conventions: the ship starts at the origin on course ``psi = 0`` (north) at the design
speed; ``north_m`` is along and ``east_m`` across the initial course.  A positive rudder
angle gives a negative yaw moment, so a positive-rudder turn is a turn to port.  The
figures are reported as positive distances and angles whatever the side.

* Turning circle: advance and transfer at 90 deg heading change, tactical diameter at
  180 deg (the lateral displacement there), steady turning diameter ``2 U / |r|`` and the
  steady speed loss ``1 - U / u0`` (``U = sqrt(u^2 + v^2)``) at the end of the run.
* Zig-zag ``rudder / heading``: the rudder is put over to ``+rudder``; each time the heading
  change reaches ``heading`` on the side the rudder drives it, the rudder is reversed.  The
  n-th overshoot is the largest heading change beyond ``heading`` after the n-th reversal,
  before the heading comes back through ``heading`` on that side.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ConfigError
from .fourdof import FourDofModel
from .outputs import staged_output
from .steering import SteeringMachine, rudder_rate, rudder_stop
from .vessel import KNOT_M_S


@dataclass(frozen=True)
class OpenLoopRun:
    """Time series of an open-loop manoeuvre.

    Attributes
    ----------
    time_s : ndarray, shape (n,)
        Sample times.
    states : ndarray, shape (n_states, n)
        Plant state at each sample (rows as ``model.state_names``).
    rudder_rad, rudder_command_rad : ndarray, shape (n,)
        Rudder angle and command.
    north_m, east_m : ndarray, shape (n,)
        Position (zeros for plants without surge and sway states).
    """

    time_s: np.ndarray
    states: np.ndarray
    rudder_rad: np.ndarray
    rudder_command_rad: np.ndarray
    north_m: np.ndarray
    east_m: np.ndarray


def simulate_open_loop(
    model,
    command: Callable[[float, np.ndarray], float],
    duration_s: float,
    *,
    steering: SteeringMachine | None = None,
    dt_s: float = 0.1,
    initial_state: np.ndarray | None = None,
) -> OpenLoopRun:
    """Integrate one run with an open-loop rudder command (fixed-step RK4, calm water).

    Parameters
    ----------
    model : object
        A plant of :mod:`seapilot.engine` (``initial_state``, ``derivative``,
        ``heading``); positions are integrated for plants with surge and sway states
        (:class:`~seapilot.fourdof.FourDofModel`), else left at zero.
    command : callable
        ``command(t, x) -> delta_c`` in rad, evaluated at the start of each step and held.
    duration_s : float
        Length of the run.
    steering : SteeringMachine, optional
        Default: 25 deg, 15 deg/s, ``t_c`` = 1 s and no dead band (a trial puts the
        rudder hard over, it does not hover in a dead band).
    dt_s : float
        RK4 step.
    initial_state : ndarray, shape (n_states,), optional
        Plant state at ``t = 0`` (e.g. an initial heel for a roll decay); default
        ``model.initial_state``.

    Returns
    -------
    OpenLoopRun
    """
    # Trials keep Fossen's unit-gain servo (t_c = 1 s), not the scenario default 0.8 s.
    steering = steering or SteeringMachine(dead_band_rad=0.0, time_constant_s=1.0)
    max_angle, max_rate = steering.max_angle_rad, steering.max_rate_rad_s
    dead_band, t_c = steering.dead_band_rad, steering.effective_time_constant(dt_s)
    tracked = isinstance(model, FourDofModel)
    n_steps = int(round(duration_s / dt_s))
    x0 = model.initial_state(1)
    if initial_state is not None:
        x0 = np.asarray(initial_state, dtype=float).reshape(x0.shape)
    nx = x0.shape[0]
    y = np.vstack([x0, np.zeros((3, 1))])  # plant, rudder, north, east

    def rhs(y, delta_c, rate):
        x, delta = y[:nx], y[nx]
        ddelta = rate if rate is not None else rudder_rate(delta, delta_c, max_angle,
                                                           max_rate, dead_band, t_c)
        parts = [model.derivative(x, delta, 0.0), np.atleast_1d(ddelta)[None, :]]
        if tracked:
            u, v, psi = x[0], x[1], model.heading(x)
            c, s = np.cos(psi), np.sin(psi)
            parts.append(np.stack([u * c - v * s, u * s + v * c]))
        else:
            parts.append(np.zeros((2, 1)))
        return np.concatenate(parts)

    out = np.empty((nx + 3, n_steps + 1))
    commands = np.empty(n_steps + 1)
    half = 0.5 * dt_s
    for k in range(n_steps + 1):
        t = k * dt_s
        out[:, k] = y[:, 0]
        delta_c = float(command(t, y[:nx, 0]))
        commands[k] = delta_c
        if k == n_steps:
            break
        # The ideal servo holds one rate over the step; a servo with t_c follows the error.
        rate = (rudder_rate(y[nx], delta_c, max_angle, max_rate, dead_band, t_c)
                if steering.holds_rate_over_step else None)
        k1 = rhs(y, delta_c, rate)
        k2 = rhs(y + half * k1, delta_c, rate)
        k3 = rhs(y + half * k2, delta_c, rate)
        k4 = rhs(y + dt_s * k3, delta_c, rate)
        y = y + (dt_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        y[nx] = rudder_stop(y[nx], max_angle)
    return OpenLoopRun(
        time_s=np.arange(n_steps + 1) * dt_s,
        states=out[:nx].copy(),
        rudder_rad=out[nx].copy(),
        rudder_command_rad=commands,
        north_m=out[nx + 1].copy(),
        east_m=out[nx + 2].copy(),
    )


def _steering_for(rudder_rad: float, steering: SteeringMachine | None) -> SteeringMachine:
    if steering is None:
        return SteeringMachine(max_angle_rad=max(math.radians(25.0), abs(rudder_rad)),
                               dead_band_rad=0.0, time_constant_s=1.0)
    if abs(rudder_rad) > steering.max_angle_rad + 1e-12:
        raise ConfigError(
            "manoeuvre.rudder_deg",
            f"must not exceed the steering machine's limit "
            f"{math.degrees(steering.max_angle_rad):.1f} deg, got {math.degrees(rudder_rad):.1f}",
        )
    return steering


def _crossing(time_s: np.ndarray, signal: np.ndarray, level: float) -> float:
    """First time ``signal`` reaches ``level`` (linear interpolation), NaN if never."""
    above = np.flatnonzero(signal >= level)
    if above.size == 0:
        return math.nan
    i = int(above[0])
    if i == 0:
        return float(time_s[0])
    frac = (level - signal[i - 1]) / (signal[i] - signal[i - 1])
    return float(time_s[i - 1] + frac * (time_s[i] - time_s[i - 1]))


@dataclass(frozen=True)
class TurningCircle:
    """Result of :func:`turning_circle` (SI units; distances positive).

    Attributes
    ----------
    rudder_rad : float
        Commanded rudder angle.
    advance_m, transfer_m : float
        Displacement along and across the initial course at 90 deg heading change.
    tactical_diameter_m : float
        Displacement across the initial course at 180 deg heading change.
    steady_diameter_m : float
        Steady turning diameter ``2 U / |r|`` at the end of the run.
    steady_speed_m_s : float
        Steady speed ``U = sqrt(u^2 + v^2)`` at the end of the run.
    speed_loss : float
        ``1 - U / u0`` (fraction).
    steady_yaw_rate_rad_s, steady_heel_rad, steady_drift_rad : float
        Steady ``|r|``, roll angle (signed: positive to starboard) and drift angle
        ``atan2(v, u)`` (signed).
    lpp_m : float
        Ship length, for expressing the distances in ship lengths.
    run : OpenLoopRun
        The time series.
    """

    rudder_rad: float
    advance_m: float
    transfer_m: float
    tactical_diameter_m: float
    steady_diameter_m: float
    steady_speed_m_s: float
    speed_loss: float
    steady_yaw_rate_rad_s: float
    steady_heel_rad: float
    steady_drift_rad: float
    lpp_m: float
    run: OpenLoopRun


def turning_circle(
    model: FourDofModel,
    rudder_deg: float = 25.0,
    *,
    duration_s: float = 300.0,
    dt_s: float = 0.1,
    steering: SteeringMachine | None = None,
) -> TurningCircle:
    """Turning circle from a straight course at the design speed.

    Parameters
    ----------
    model : FourDofModel
        The plant.
    rudder_deg : float
        Rudder angle, deg (the naval vessel's limit and stall angle is 25 deg; a 35 deg
        command is accepted, and its effective angle is held at stall).
    duration_s : float
        Length of the run; must reach 180 deg of heading change and a steady turn.
    dt_s : float
        RK4 step.
    steering : SteeringMachine, optional
        Default: limit ``max(25 deg, rudder)``, 15 deg/s, ``t_c`` = 1 s, no dead band.

    Returns
    -------
    TurningCircle
    """
    rudder = math.radians(rudder_deg)
    steering = _steering_for(rudder, steering)
    run = simulate_open_loop(model, lambda t, x: rudder, duration_s, steering=steering,
                             dt_s=dt_s)
    side = -math.copysign(1.0, rudder)  # positive rudder turns to port
    turned = side * model.heading(run.states)
    t90, t180 = _crossing(run.time_s, turned, math.pi / 2), _crossing(run.time_s, turned, math.pi)
    if math.isnan(t180):
        raise ConfigError("manoeuvre.duration_s",
                          f"the run of {duration_s} s does not reach 180 deg of heading change")
    def at(t, values):
        return float(np.interp(t, run.time_s, values))

    u, v, r, phi = run.states[0, -1], run.states[1, -1], run.states[3, -1], run.states[4, -1]
    speed = math.hypot(u, v)
    return TurningCircle(
        rudder_rad=rudder,
        advance_m=abs(at(t90, run.north_m)),
        transfer_m=abs(at(t90, run.east_m)),
        tactical_diameter_m=abs(at(t180, run.east_m)),
        steady_diameter_m=float(2.0 * speed / abs(r)),
        steady_speed_m_s=speed,
        speed_loss=1.0 - speed / model.speed_m_s,
        steady_yaw_rate_rad_s=abs(r),
        steady_heel_rad=phi,
        steady_drift_rad=math.atan2(v, u),
        lpp_m=model.vessel.lpp_m,
        run=run,
    )


class _ZigzagCommand:
    """Rudder reversal logic of a zig-zag; keeps which side the rudder is on."""

    def __init__(self, rudder_rad: float, heading_rad: float, heading_of) -> None:
        self.heading_of = heading_of
        self.rudder = rudder_rad
        self.heading = heading_rad
        self.sign = 1.0

    def __call__(self, t: float, x: np.ndarray) -> float:
        # Positive rudder drives the heading negative, so reverse when -sign * psi passes it.
        if -self.sign * self.heading_of(x) >= self.heading:
            self.sign = -self.sign
        return self.sign * self.rudder


@dataclass(frozen=True)
class Zigzag:
    """Result of :func:`zigzag` (radians).

    Attributes
    ----------
    rudder_rad, heading_rad : float
        The manoeuvre (e.g. 10/10 deg).
    first_overshoot_rad, second_overshoot_rad : float
        Overshoot after the first and the second rudder reversal (positive).
    reversal_times_s : tuple of float
        Times of the rudder reversals (when the command changed sign).
    run : OpenLoopRun
        The time series (heading ``run.states[5]``, rudder ``run.rudder_rad``).
    """

    rudder_rad: float
    heading_rad: float
    first_overshoot_rad: float
    second_overshoot_rad: float
    reversal_times_s: tuple[float, ...]
    run: OpenLoopRun


def zigzag(
    model: FourDofModel,
    rudder_deg: float = 10.0,
    heading_deg: float = 10.0,
    *,
    duration_s: float = 150.0,
    dt_s: float = 0.1,
    steering: SteeringMachine | None = None,
) -> Zigzag:
    """Zig-zag manoeuvre ``rudder_deg / heading_deg`` from a straight course.

    Parameters
    ----------
    model : FourDofModel
        The plant (any plant of :mod:`seapilot.engine` works).
    rudder_deg, heading_deg : float
        Rudder angle and heading change that triggers each reversal, deg.
    duration_s : float
        Length of the run; must include three reversals.
    dt_s : float
        RK4 step (the reversal is decided once per step).
    steering : SteeringMachine, optional
        As :func:`turning_circle`.

    Returns
    -------
    Zigzag
    """
    rudder, heading = math.radians(rudder_deg), math.radians(heading_deg)
    steering = _steering_for(rudder, steering)
    run = simulate_open_loop(model, _ZigzagCommand(rudder, heading, model.heading), duration_s,
                             steering=steering, dt_s=dt_s)
    flips = np.flatnonzero(np.diff(np.sign(run.rudder_command_rad)) != 0) + 1
    if flips.size < 3:
        raise ConfigError("manoeuvre.duration_s",
                          f"the run of {duration_s} s holds fewer than 3 rudder reversals")
    psi = model.heading(run.states)
    overshoots = []
    for n in range(2):
        # After reversal n the heading still moves on the side of the previous rudder.
        side = -math.copysign(1.0, run.rudder_command_rad[flips[n] - 1])
        segment = side * psi[flips[n]:flips[n + 1]]
        overshoots.append(float(segment.max() - heading))
    return Zigzag(
        rudder_rad=rudder,
        heading_rad=heading,
        first_overshoot_rad=overshoots[0],
        second_overshoot_rad=overshoots[1],
        reversal_times_s=tuple(float(run.time_s[i]) for i in flips),
        run=run,
    )


def manoeuvre_table(circle: TurningCircle, zz: Zigzag) -> list[tuple[str, float, str]]:
    """The measured figures as (quantity, value, unit) rows, in display units."""
    lpp = circle.lpp_m
    rudder = f"{math.degrees(circle.rudder_rad):g} deg rudder"
    name = f"zig-zag {math.degrees(zz.rudder_rad):g}/{math.degrees(zz.heading_rad):g}"
    return [
        (f"turning circle {rudder}: advance", circle.advance_m, "m"),
        (f"turning circle {rudder}: advance", circle.advance_m / lpp, "Lpp"),
        (f"turning circle {rudder}: transfer", circle.transfer_m, "m"),
        (f"turning circle {rudder}: transfer", circle.transfer_m / lpp, "Lpp"),
        (f"turning circle {rudder}: tactical diameter", circle.tactical_diameter_m, "m"),
        (f"turning circle {rudder}: tactical diameter", circle.tactical_diameter_m / lpp, "Lpp"),
        (f"turning circle {rudder}: steady diameter", circle.steady_diameter_m, "m"),
        (f"turning circle {rudder}: steady speed", circle.steady_speed_m_s / KNOT_M_S, "kn"),
        (f"turning circle {rudder}: steady speed loss", 100.0 * circle.speed_loss, "%"),
        (f"turning circle {rudder}: steady yaw rate",
         math.degrees(circle.steady_yaw_rate_rad_s), "deg/s"),
        (f"turning circle {rudder}: steady heel", math.degrees(circle.steady_heel_rad), "deg"),
        (f"turning circle {rudder}: steady drift angle",
         math.degrees(circle.steady_drift_rad), "deg"),
        (f"{name}: first overshoot", math.degrees(zz.first_overshoot_rad), "deg"),
        (f"{name}: second overshoot", math.degrees(zz.second_overshoot_rad), "deg"),
    ]


def write_manoeuvre_report(
    model: FourDofModel,
    out_dir: str | Path,
    *,
    rudder_deg: float = 25.0,
    zigzag_deg: tuple[float, float] = (10.0, 10.0),
    duration_s: float | None = None,
    report: bool = False,
) -> dict[str, Path]:
    """Run the turning circle and the zig-zag and write a figure and a CSV table.

    The files appear together or not at all (:func:`seapilot.outputs.staged_output`).

    Parameters
    ----------
    model : FourDofModel
        The plant.
    out_dir : str or Path
        Output folder (created if missing).
    rudder_deg : float
        Rudder angle of the turning circle, deg.
    zigzag_deg : (float, float)
        Rudder angle and switching heading of the zig-zag, deg.
    duration_s : float, optional
        Length of both runs (default: 300 s turning circle, 150 s zig-zag).
    report : bool
        Also write ``report.html`` (:func:`seapilot.report.write_report`) over them.

    Returns
    -------
    dict
        Paths of the ``"figure"`` (PNG) and the ``"table"`` (CSV), and of the
        ``"report"`` with ``report``.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     paths = write_manoeuvre_report(FourDofModel(), tmp)
    ...     sorted(p.name for p in paths.values())
    ['fourdof_manoeuvres.csv', 'fourdof_manoeuvres.png']
    """
    out = Path(out_dir)
    run_length = {} if duration_s is None else {"duration_s": duration_s}
    with staged_output(out) as stage:
        circle = turning_circle(model, rudder_deg, **run_length)
        zz = zigzag(model, *zigzag_deg, **run_length)
        _write_report_files(model, circle, zz, stage)
        if report:
            from .report import write_report

            write_report(stage, "seapilot manoeuvres: turning circle and zig-zag (4-DOF)",
                         label=str(out))
    paths = {"figure": out / "fourdof_manoeuvres.png", "table": out / "fourdof_manoeuvres.csv"}
    if report:
        paths["report"] = out / "report.html"
    return paths


def _write_report_files(model, circle: TurningCircle, zz: Zigzag, out: Path) -> None:
    # The object-oriented Agg canvas leaves pyplot's global backend and figures alone.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rudder_deg = math.degrees(circle.rudder_rad)
    zigzag_deg = (math.degrees(zz.rudder_rad), math.degrees(zz.heading_rad))

    fig = Figure(figsize=(11, 4.5), constrained_layout=True)
    FigureCanvasAgg(fig)
    ax_tc, ax_zz = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1.6]})
    lpp = model.vessel.lpp_m
    ax_tc.plot(circle.run.east_m / lpp, circle.run.north_m / lpp)
    ax_tc.plot([0], [0], "ko")
    ax_tc.set_aspect("equal")
    ax_tc.set_xlabel("east / Lpp")
    ax_tc.set_ylabel("north / Lpp")
    ax_tc.set_title(f"turning circle, {rudder_deg:g} deg rudder: "
                    f"D_T = {circle.tactical_diameter_m / lpp:.2f} Lpp")
    ax_tc.grid(True, alpha=0.3)
    ax_zz.plot(zz.run.time_s, np.degrees(zz.run.states[5]), label="heading psi")
    ax_zz.plot(zz.run.time_s, np.degrees(zz.run.rudder_rad), label="rudder delta")
    ax_zz.axhline(zigzag_deg[1], color="0.6", lw=0.8, ls="--")
    ax_zz.axhline(-zigzag_deg[1], color="0.6", lw=0.8, ls="--")
    ax_zz.set_xlabel("time (s)")
    ax_zz.set_ylabel("deg")
    ax_zz.set_title(f"zig-zag {zigzag_deg[0]:g}/{zigzag_deg[1]:g}: overshoots "
                    f"{math.degrees(zz.first_overshoot_rad):.1f}, "
                    f"{math.degrees(zz.second_overshoot_rad):.1f} deg")
    ax_zz.legend(loc="upper right")
    ax_zz.grid(True, alpha=0.3)
    figure_path = out / "fourdof_manoeuvres.png"
    fig.savefig(figure_path, dpi=120)

    with open(out / "fourdof_manoeuvres.csv", "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(["quantity", "value", "unit"])
        for quantity, value, unit in manoeuvre_table(circle, zz):
            writer.writerow([quantity, f"{value:.4g}", unit])


def _angle_option(option: str, text: str, upper_deg: float) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0.0 < value <= upper_deg:
        raise ConfigError(option, f"must be an angle in (0, {upper_deg:g}] deg, got {text!r}")
    return value


def manoeuvres_command(out_dir: str | Path = "results/fourdof", rudder: str = "25",
                       zigzag_spec: str = "10/10", duration_s: float | None = None,
                       report: bool = True) -> tuple[str, dict[str, Path]]:
    """``seapilot manoeuvres``: turning circle and zig-zag of the 4-DOF model, to files.

    Parameters
    ----------
    out_dir : str or Path
        Output folder (``--out``).
    rudder : str
        Turning-circle rudder angle, deg (``--rudder``, in (0, 35]; the stall angle is 25).
    zigzag_spec : str
        Zig-zag ``"rudder/heading"`` in deg (``--zigzag``), each in (0, 35] and (0, 90].
    duration_s : float, optional
        Length of both runs, s (``--duration``).
    report : bool
        Write ``report.html`` too (``--no-report``: not).

    Returns
    -------
    table : str
        The measured figures, printable.
    paths : dict
        As :func:`write_manoeuvre_report`.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     text, _ = manoeuvres_command(tmp, "20", "5/5")
    >>> "zig-zag 5/5: first overshoot" in text
    True
    """
    rudder_deg = _angle_option("--rudder", rudder, 35.0)
    parts = str(zigzag_spec).split("/")
    if len(parts) != 2:
        raise ConfigError("--zigzag", f"must be RUDDER/HEADING in deg, e.g. 10/10, got "
                                      f"{zigzag_spec!r}")
    zz_deg = (_angle_option("--zigzag", parts[0], 35.0), _angle_option("--zigzag", parts[1], 90.0))
    try:
        paths = write_manoeuvre_report(FourDofModel(), out_dir, rudder_deg=rudder_deg,
                                       zigzag_deg=zz_deg, duration_s=duration_s,
                                       report=report)
    except ConfigError as exc:
        if exc.field != "manoeuvre.duration_s":
            raise
        raise ConfigError("--duration", f"{exc.message}; give a longer --duration") from None
    with open(paths["table"], encoding="utf-8") as fh:
        rows = list(csv.reader(fh))[1:]
    width = max(len(q) for q, _, _ in rows)
    text = "\n".join(f"{q:<{width}}  {v:>9} {u}" for q, v, u in rows)
    return text, paths
