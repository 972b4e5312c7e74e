"""Check that a component follows its protocol, as Gymnasium's ``check_env`` does.

Run :func:`check_component` on your own plant, controller, steering machine, estimator,
sensor model, disturbance or reference before you simulate it: it lists every departure
from the protocol of :mod:`seapilot.protocols` and says whether the engine will run the
component compiled (a built-in) or on its numpy path (your own).

Examples
--------
>>> from seapilot.io.scenario import load_scenario
>>> check_component(load_scenario("liu2019").controller("pid"), "controller").compiled
True
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..protocols import KINDS, Signal
from .fastengine import is_compiled

__all__ = ["ConformanceError", "ConformanceReport", "check_component"]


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
    from ..seeding import generator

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


def _check_environment(env, problems: list[str]) -> None:
    a = env.realise(0.05, 41, (0, 1, 2))
    b = env.realise(0.05, 41, (0, 1, 2))
    u, zero = np.full(3, 5.0), np.zeros(3)
    loads = a.loads(u, zero, zero, zero, 40)
    if not isinstance(loads, tuple) or len(loads) != 4:
        problems.append("realise(...).loads(...) must return (X, Y, K, N)")
        return
    for name, value in zip("XYKN", loads, strict=True):
        _finite(value, (3,), f"realise(...).loads(...) {name}", problems)
    again = b.loads(u, zero, zero, zero, 40)
    if not all(np.array_equal(x, y) for x, y in zip(loads, again, strict=True)):
        problems.append("realise(...) is not reproducible for the same seeds")
    part = a.take([2]).loads(u[:1], zero[:1], zero[:1], zero[:1], 40)
    if not all(np.array_equal(x, y[2:]) for x, y in zip(part, loads, strict=True)):
        problems.append("take(rows) must give the realisation of those runs")


_BEHAVIOUR = {
    "plant": _check_plant,
    "controller": _check_controller,
    "steering": _check_steering,
    "estimator": _check_estimator,
    "disturbance": _check_disturbance,
    "sensors": _check_sensors,
    "reference": _check_reference,
    "environment": _check_environment,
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
    kind : {"plant", "steering", "controller", "sensors", "estimator", "disturbance", \
"reference", "environment"}
        What it claims to be.
    raise_on_error : bool
        Raise :class:`ConformanceError` listing every problem (default), or only report.

    Returns
    -------
    ConformanceReport

    Examples
    --------
    >>> from seapilot.models.steering import SteeringMachine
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
    report = ConformanceReport(kind, problems, compiled=not problems and is_compiled(component))
    if problems and raise_on_error:
        name = type(component).__name__
        raise ConformanceError(f"{name} is not a {kind}: " + "; ".join(problems))
    return report
