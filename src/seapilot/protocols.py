"""What each component of a closed loop is: the declared protocols, and a checker.

A simulation is a plant steered by a rudder through a steering machine, commanded by a
controller that sees the ship through sensors (and, optionally, an estimator such as a
wave filter), disturbed by the sea and asked to follow a reference.  Each of those is a
component with plain parameters and explicit state; the engine
(:func:`seapilot.engine.simulate`) owns every state array and asks the components for
derivatives and commands through the methods declared here, nothing else.

Every component declares

* ``state_names``: the names of its states (with units in the names), in the order of the
  rows of the state arrays the engine hands it;
* ``signals``: the signals it records, as :class:`Signal` (name, unit, meaning).  A
  controller records only the internal signals it really has (the SMC its sliding
  variable, the SMC+NDO also its disturbance estimate; a PID nothing);
* ``parameters()``: its parameters by name, in its own SI units.

The built-in components are also compiled (:mod:`seapilot.fastengine`); a component of
your own that follows these protocols runs on the engine's pure-Python path, slower but
the same loop.  :func:`check_component` tells whether a component conforms, the way
Gymnasium's ``check_env`` does for environments: run it on your own component before
simulating it.

Examples
--------
>>> from seapilot.scenario import load_scenario
>>> s = load_scenario("liu2019")
>>> isinstance(s.controller("smc"), Controller)
True
>>> [sig.name for sig in s.controller("smc_ndo").signals]
['sliding_variable', 'disturbance_estimate_Nm']
>>> check_component(s.controller("pid"), "controller").compiled
True
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np

__all__ = [
    "Signal",
    "Plant",
    "SteeringGear",
    "Controller",
    "SensorModel",
    "Estimator",
    "Disturbance",
    "ReferenceSource",
    "ConformanceError",
    "ConformanceReport",
    "check_component",
    "KINDS",
]


class Signal(NamedTuple):
    """A recorded signal: its name (unit in the name), unit and meaning."""

    name: str
    unit: str
    meaning: str


@runtime_checkable
class Plant(Protocol):
    """A ship model: state ``x`` of shape ``(n_states, n_runs)``.

    ``n_excitation`` is the number of rows of the wave excitation it takes: 1 (a yaw
    moment, N m) or 3 (sway force N, roll moment N m, yaw moment N m).
    """

    name: str
    state_names: tuple[str, ...]
    signals: tuple[Signal, ...]
    n_excitation: int

    def parameters(self) -> dict[str, Any]:
        """Parameters by name, SI units."""

    def initial_state(self, n_runs: int) -> np.ndarray:
        """State at ``t = 0``, shape ``(n_states, n_runs)``."""

    def derivative(self, x: np.ndarray, delta: np.ndarray, d: np.ndarray) -> np.ndarray:
        """``dx/dt`` for rudder ``delta`` (rad) and excitation ``d``."""

    def yaw_rate(self, x: np.ndarray) -> np.ndarray:
        """Yaw rate ``r`` (rad/s) from the state."""

    def heading(self, x: np.ndarray) -> np.ndarray:
        """Heading ``psi`` (rad) from the state."""

    def velocity(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Body velocities ``(u, v)`` (m/s) for the track."""

    def record(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """The values of ``signals`` at state ``x``."""


@runtime_checkable
class SteeringGear(Protocol):
    """A steering machine: the rudder angle is its one state (``rudder_rad``)."""

    state_names: tuple[str, ...]
    signals: tuple[Signal, ...]
    holds_rate_over_step: bool

    def parameters(self) -> dict[str, Any]:
        """Parameters by name, SI units."""

    def rate(self, delta: np.ndarray, delta_c: np.ndarray, dt_s: float) -> np.ndarray:
        """Rudder rate (rad/s) for command ``delta_c`` at angle ``delta``."""

    def stop(self, delta: np.ndarray) -> np.ndarray:
        """The rudder angle after the mechanical stop."""


@runtime_checkable
class Controller(Protocol):
    """A heading controller, sampled once per step (zero-order hold on its command).

    Its state (``state_names``, shape ``(n_states, n_runs)``) is updated at each sample by
    :meth:`update` (discrete logic, such as a zig-zag's rudder side), integrated by the
    engine's RK4 from :meth:`state_derivative`, then kept admissible by :meth:`project`.
    The heading and rate it is given are what it sees (measured or estimated);
    ``psi_d, r_d, a_d`` are the reference.
    """

    name: str
    label: str
    state_names: tuple[str, ...]
    signals: tuple[Signal, ...]

    def parameters(self) -> dict[str, Any]:
        """Gains by name, SI units."""

    def check_step(self, dt_s: float) -> None:
        """Raise ``ValueError`` if the controller cannot run at step ``dt_s``."""

    def initial_state(self, n_runs: int) -> np.ndarray:
        """State at ``t = 0``."""

    def update(self, state, r, psi, psi_d) -> np.ndarray:
        """Discrete update of the state at the sample instant, before :meth:`command`
        (the identity for a controller whose state is only integrated)."""

    def command(self, r, psi, delta, state, psi_d, r_d, a_d) -> tuple[np.ndarray, dict]:
        """Rudder command (rad) and the values of ``signals`` at the sample instant."""

    def state_derivative(self, r, psi, delta, state, psi_d, r_d) -> np.ndarray:
        """Derivative of the state (shape of ``state``)."""

    def project(self, state: np.ndarray) -> np.ndarray:
        """The state kept in its admissible set after a step."""


@runtime_checkable
class SensorModel(Protocol):
    """Compass and rate-gyro errors: realised per run from the run's ``"sensors"`` stream."""

    def parameters(self) -> dict[str, Any]:
        """Parameters by name, SI units."""

    def realise(self, seeds, n_steps: int):
        """Errors of each seed's run at the step times (``SensorErrors``)."""


@runtime_checkable
class Estimator(Protocol):
    """A state observer between the sensors and the controller (e.g. a wave filter)."""

    name: str
    state_names: tuple[str, ...]
    signals: tuple[Signal, ...]

    def parameters(self) -> dict[str, Any]:
        """Parameters by name, SI units."""

    def initial_state(self, n_runs: int) -> np.ndarray:
        """Estimate at ``t = 0``."""

    def predict(self, posterior: np.ndarray, delta) -> np.ndarray:
        """Time update over one step with the rudder ``delta`` held."""

    def correct(self, prior: np.ndarray, r_m, psi_m) -> np.ndarray:
        """Measurement update with the measured rate and heading."""

    def low_frequency(self, estimate: np.ndarray):
        """``(r, psi)`` handed to the controller."""

    def record(self, estimate: np.ndarray) -> dict[str, np.ndarray]:
        """The values of ``signals`` for an estimate."""


@runtime_checkable
class Disturbance(Protocol):
    """The sea's excitation of a run, sampled on ``t = k step`` from a seeded generator.

    ``n_excitation`` is 1 (a yaw moment) or 3 (sway force, roll moment, yaw moment, in
    the series' ``excitation``), as the plant it drives takes.
    """

    n_excitation: int

    def realise(self, step_s: float, n_samples: int, rng: np.random.Generator):
        """A :class:`~seapilot.waves.DisturbanceSeries` (``moment_Nm``, ``elevation_m``)."""


@runtime_checkable
class ReferenceSource(Protocol):
    """Desired heading, rate and acceleration at the step times (arrays of ``n_steps + 1``)."""

    heading_rad: np.ndarray
    rate_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray


KINDS: dict[str, type] = {
    "plant": Plant,
    "steering": SteeringGear,
    "controller": Controller,
    "sensors": SensorModel,
    "estimator": Estimator,
    "disturbance": Disturbance,
    "reference": ReferenceSource,
}
"""The component kinds :func:`check_component` knows, and their protocols."""


class ConformanceError(TypeError):
    """A component does not follow its protocol; the message lists every problem."""


@dataclass
class ConformanceReport:
    """What :func:`check_component` found.

    Attributes
    ----------
    kind : str
        The component kind checked.
    problems : list of str
        Every departure from the protocol (empty when the component conforms).
    compiled : bool
        True if the engine runs the component compiled (a built-in), False if it runs
        on the pure-Python path.
    """

    kind: str
    problems: list[str] = field(default_factory=list)
    compiled: bool = False

    @property
    def ok(self) -> bool:
        """True when there is no problem."""
        return not self.problems


def _declared(component, kind: str, problems: list[str]) -> None:
    protocol = KINDS[kind]
    missing = [name for name in _members(protocol) if not hasattr(component, name)]
    if missing:
        problems.append(f"missing {', '.join(missing)} (protocol {protocol.__name__})")
    for attr in ("state_names", "signals"):
        if attr in _members(protocol) and hasattr(component, attr):
            value = getattr(component, attr)
            if not isinstance(value, tuple):
                problems.append(f"{attr} must be a tuple, got {type(value).__name__}")
            elif attr == "signals" and not all(isinstance(s, Signal) for s in value):
                problems.append("signals must be Signal(name, unit, meaning) entries")
            elif attr == "state_names" and not all(isinstance(s, str) for s in value):
                problems.append("state_names must be strings")
    if hasattr(component, "parameters"):
        try:
            params = component.parameters()
        except Exception as exc:  # noqa: BLE001 - reported, not raised
            problems.append(f"parameters() raised {type(exc).__name__}: {exc}")
        else:
            if not isinstance(params, dict) or not all(isinstance(k, str) for k in params):
                problems.append("parameters() must return a dict keyed by name")


def _members(protocol: type) -> list[str]:
    names = []
    for klass in protocol.__mro__:
        if klass in (Protocol, object) or klass.__module__ == "typing":
            continue
        names += [n for n in (*vars(klass), *getattr(klass, "__annotations__", {}))
                  if not n.startswith("_")]
    return sorted(set(names))


def _finite(value, shape, what: str, problems: list[str]) -> bool:
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        problems.append(f"{what} has shape {arr.shape}, expected {shape}")
        return False
    if not np.isfinite(arr).all():
        problems.append(f"{what} is not finite at a benign state")
        return False
    return True


def _check_plant(p, problems: list[str]) -> None:
    n = 3
    x = np.asarray(p.initial_state(n), dtype=float)
    if x.shape != (len(p.state_names), n):
        problems.append(f"initial_state({n}) has shape {x.shape}, expected "
                        f"({len(p.state_names)}, {n})")
        return
    if p.n_excitation not in (1, 3):
        problems.append(f"n_excitation must be 1 or 3, got {p.n_excitation}")
        return
    delta = np.array([0.0, 0.05, -0.05])
    d = np.full((p.n_excitation, n), 1e5) if p.n_excitation > 1 else np.full(n, 1e5)
    if _finite(p.derivative(x, delta, d), x.shape, "derivative(x, delta, d)", problems):
        one = np.asarray(p.derivative(x[:, 1:2], delta[1:2], d[..., 1:2]), dtype=float)
        if not np.allclose(one[:, 0], np.asarray(p.derivative(x, delta, d))[:, 1],
                           rtol=1e-12, atol=0.0):
            problems.append("derivative of a batch differs from run-by-run (not vectorised "
                            "over runs)")
    _finite(p.yaw_rate(x), (n,), "yaw_rate(x)", problems)
    _finite(p.heading(x), (n,), "heading(x)", problems)
    u, v = p.velocity(x)
    _finite(u, (n,), "velocity(x)[0]", problems)
    _finite(v, (n,), "velocity(x)[1]", problems)
    _check_record(p.record(x), p.signals, n, "record(x)", problems)


def _check_record(values, signals, n, what, problems) -> None:
    names = {s.name for s in signals}
    if set(values) != names:
        problems.append(f"{what} gives {sorted(values)}, but signals declares {sorted(names)}")
        return
    for name, value in values.items():
        _finite(value, (n,), f"{what}[{name!r}]", problems)


def _check_controller(c, problems: list[str]) -> None:
    n = 3
    c.check_step(0.1)
    state = np.asarray(c.initial_state(n), dtype=float)
    if state.shape != (len(c.state_names), n):
        problems.append(f"initial_state({n}) has shape {state.shape}, expected "
                        f"({len(c.state_names)}, {n})")
        return
    r = np.array([0.0, 0.01, -0.02])
    psi = np.array([0.0, 0.05, -0.1])
    delta = np.zeros(n)
    zero = 0.0
    state = np.asarray(c.update(state, r, psi, zero), dtype=float)
    _finite(state, (len(c.state_names), n), "update(state, r, psi, psi_d)", problems)
    out = c.command(r, psi, delta, state, zero, zero, zero)
    if not (isinstance(out, tuple) and len(out) == 2 and isinstance(out[1], dict)):
        problems.append("command(...) must return (delta_c, {signal name: value})")
        return
    _finite(out[0], (n,), "command(...)[0]", problems)
    _check_record(out[1], c.signals, n, "command(...)[1]", problems)
    _finite(c.state_derivative(r, psi, delta, state, zero, zero), state.shape,
            "state_derivative(...)", problems)
    _finite(c.project(state), state.shape, "project(state)", problems)


def _check_steering(s, problems: list[str]) -> None:
    delta = np.array([0.0, 0.1, -0.1])
    command = np.array([10.0, 0.1, -10.0])  # far beyond any limit on purpose
    rate = np.asarray(s.rate(delta, command, 0.1), dtype=float)
    if _finite(rate, (3,), "rate(delta, delta_c, dt)", problems) and rate[1] != 0.0:
        problems.append("rate() must be 0 when the rudder is at its command")
    stopped = np.asarray(s.stop(np.array([10.0, -10.0, 0.0])), dtype=float)
    if _finite(stopped, (3,), "stop(delta)", problems) and not (
            stopped[0] < 10.0 and stopped[1] > -10.0 and stopped[2] == 0.0):
        problems.append("stop() must clip a rudder angle beyond the limit and keep 0")


def _check_estimator(e, problems: list[str]) -> None:
    n = 3
    x = np.asarray(e.initial_state(n), dtype=float)
    if x.shape != (len(e.state_names), n):
        problems.append(f"initial_state({n}) has shape {x.shape}")
        return
    post = e.correct(x, np.zeros(n), np.array([0.0, 0.01, -0.01]))
    if _finite(post, x.shape, "correct(...)", problems):
        _finite(e.predict(post, np.zeros(n)), x.shape, "predict(...)", problems)
        r, psi = e.low_frequency(post)
        _finite(r, (n,), "low_frequency(...)[0]", problems)
        _finite(psi, (n,), "low_frequency(...)[1]", problems)
        _check_record(e.record(post), e.signals, n, "record(estimate)", problems)


def _check_disturbance(d, problems: list[str]) -> None:
    from .seeding import generator

    a = d.realise(0.05, 41, generator(0, "waves"))
    b = d.realise(0.05, 41, generator(0, "waves"))
    moment = getattr(a, "moment_Nm", None)
    if moment is None:
        problems.append("realise(...) must return a series with moment_Nm")
        return
    if _finite(moment, (41,), "realise(...).moment_Nm", problems) and not np.array_equal(
            moment, b.moment_Nm):
        problems.append("realise(...) is not reproducible for the same generator seed")


def _check_sensors(s, problems: list[str]) -> None:
    a = s.realise((0, 1), 20)
    b = s.realise((0, 1), 20)
    for name in ("heading_rad", "yaw_rate_rad_s"):
        value = getattr(a, name, None)
        if value is None:
            problems.append(f"realise(...) must give {name}")
        elif _finite(value, (2, 21), f"realise(...).{name}", problems) and not np.array_equal(
                value, getattr(b, name)):
            problems.append(f"realise(...).{name} is not reproducible for the same seeds")


def _check_reference(ref, problems: list[str]) -> None:
    shapes = {np.shape(getattr(ref, n)) for n in ("heading_rad", "rate_rad_s",
                                                    "acceleration_rad_s2")}
    if len(shapes) != 1 or len(next(iter(shapes))) != 1:
        problems.append(f"heading, rate and acceleration must be 1-D of one length, got {shapes}")


_BEHAVIOUR = {
    "plant": _check_plant,
    "controller": _check_controller,
    "steering": _check_steering,
    "estimator": _check_estimator,
    "disturbance": _check_disturbance,
    "sensors": _check_sensors,
    "reference": _check_reference,
}


def check_component(component, kind: str, *, raise_on_error: bool = True) -> ConformanceReport:
    """Check that a component follows the protocol of its kind.

    The checks are declarative (every member of the protocol is there; state names,
    signals and parameters are declared) and behavioural, at benign states of a batch of
    three runs: shapes, finiteness, vectorisation over runs, recorded signals equal to the
    declared ones, reproducibility of random draws.

    Parameters
    ----------
    component : object
        The component.
    kind : {"plant", "steering", "controller", "sensors", "estimator", "disturbance", "reference"}
        What it claims to be.
    raise_on_error : bool
        Raise :class:`ConformanceError` listing every problem (default), or only report.

    Returns
    -------
    ConformanceReport

    Examples
    --------
    >>> from seapilot.steering import SteeringMachine
    >>> check_component(SteeringMachine(), "steering").ok
    True
    >>> check_component(object(), "controller", raise_on_error=False).problems[0][:22]
    'missing check_step, co'
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    problems: list[str] = []
    _declared(component, kind, problems)
    if not problems:
        try:
            _BEHAVIOUR[kind](component, problems)
        except Exception as exc:  # noqa: BLE001 - a conformance check reports, not crashes
            problems.append(f"raised {type(exc).__name__}: {exc}")
    from .fastengine import is_compiled

    report = ConformanceReport(kind, problems, compiled=not problems and is_compiled(component))
    if problems and raise_on_error:
        name = type(component).__name__
        raise ConformanceError(f"{name} is not a {kind}: " + "; ".join(problems))
    return report
