"""What each component of a closed loop is: the declared protocols, and a checker.

A simulation is a plant steered by a rudder through a steering machine, commanded by a
controller that sees the ship through sensors (and, optionally, an estimator such as a
wave filter), disturbed by the sea and asked to follow a reference.  Each of those is a
component with plain parameters and explicit state; the engine
(:func:`seapilot.sim.engine.simulate`) owns every state array and asks the components for
derivatives and commands through the methods declared here, nothing else.

Every component declares

* ``state_names``: the names of its states (with units in the names), in the order of the
  rows of the state arrays the engine hands it;
* ``signals``: the signals it records, as :class:`Signal` (name, unit, meaning).  A
  controller records only the internal signals it really has (the SMC its sliding
  variable, the SMC+NDO also its disturbance estimate; a PID nothing);
* ``parameters()``: its parameters by name, in its own SI units.

The built-in components are also compiled (:mod:`seapilot.sim.fastengine`); a component of
your own that follows these protocols runs on the engine's numpy path, slower but the
same loop.  :func:`seapilot.sim.conformance.check_component` tells whether a component
conforms, the way Gymnasium's ``check_env`` does for environments: run it on your own
component before simulating it.

Examples
--------
>>> from seapilot.io.scenario import load_scenario
>>> s = load_scenario("liu2019")
>>> isinstance(s.controller("smc"), Controller)
True
>>> [sig.name for sig in s.controller("smc_ndo").signals]
['sliding_variable', 'disturbance_estimate_Nm']
"""

from __future__ import annotations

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
    "EnvironmentLoad",
    "Environment",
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
        """A :class:`~seapilot.sea.waves.DisturbanceSeries` (``moment_Nm``, ``elevation_m``)."""


@runtime_checkable
class ReferenceSource(Protocol):
    """Desired heading, rate and acceleration at the step times (arrays of ``n_steps + 1``)."""

    heading_rad: np.ndarray
    rate_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray


@runtime_checkable
class EnvironmentLoad(Protocol):
    """Loads that depend on the ship's state (wind) and the water's drift (current),
    realised for a batch of runs.

    The engine calls :meth:`loads` at every Runge-Kutta stage with the state of every run
    and adds the loads to the plant's excitation: ``N`` for a 1-DOF plant, ``(Y, K, N)``
    for one excited in sway, roll and yaw (``X`` is not applied: neither plant takes an
    external surge force).  The plant's velocities are read as velocities through the
    water; the current moves the water, so the track drifts by
    ``(current_north_m_s, current_east_m_s)`` (see :mod:`seapilot.sea.current`).
    """

    n_runs: int
    current_north_m_s: float
    current_east_m_s: float

    def loads(self, u, v, r, psi, k: int) -> tuple:
        """``(X, Y, K, N)``, arrays over runs (N, N, N m, N m), for body velocities through
        the water ``u, v`` (m/s), yaw rate ``r``, heading ``psi`` (rad) at sample ``k``
        (``t = k dt/2``)."""

    def take(self, rows) -> EnvironmentLoad:
        """The realisation of the runs ``rows``."""

    def parameters(self) -> dict[str, Any]:
        """Parameters by name, SI units."""


@runtime_checkable
class Environment(Protocol):
    """Wind and current of a scenario: realised once per run, like the waves."""

    def realise(self, step_s: float, n_samples: int, seeds) -> EnvironmentLoad:
        """Each seed's realisation (its random draws from ``generator(seed, "wind")``),
        sampled on ``t = k step_s``."""

    def parameters(self) -> dict[str, Any]:
        """Parameters by name, SI units."""


KINDS: dict[str, type] = {
    "plant": Plant,
    "steering": SteeringGear,
    "controller": Controller,
    "sensors": SensorModel,
    "estimator": Estimator,
    "disturbance": Disturbance,
    "reference": ReferenceSource,
    "environment": Environment,
}
"""The component kinds :func:`check_component` knows, and their protocols."""


