"""A library ship as a :class:`~seapilot.protocols.Plant`: one kernel, called per run.

:class:`ShipPlant` wraps a ship kernel ``<ship>_derivative(x, delta, tau, p, out)`` (see
:mod:`~seapilot.ships.mariner`, :mod:`~seapilot.ships.container`,
:mod:`~seapilot.ships.tanker`) as the plant the engine integrates: its ``derivative`` is
the kernel called once per run, with the wave excitation as the external loads
``tau = [0, Y, K, N]``.  The rudder is the engine's steering machine (the library gives
each ship its source's limits, :mod:`~seapilot.ships.library`), not the kernel.

The kernels are pure scalar code: the compiled engine (:mod:`seapilot.sim.fastengine`)
calls them compiled, and :meth:`ShipPlant.derivative` (the engine's numpy path, the test
oracle) calls them per run as plain Python.

Examples
--------
>>> plant = mariner_plant()
>>> plant.state_names
('surge_speed_m_s', 'sway_speed_m_s', 'yaw_rate_rad_s', 'yaw_rad')
>>> x = plant.initial_state(2)
>>> [f"{v:.2e}" for v in plant.derivative(x, [0.0, 0.1], 0.0)[2]]  # r_dot, 1/s^2
['8.16e-05', '-2.91e-04']
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..errors import ParameterError
from ..kernels import PlantKernel, StateLayout
from ..models.vessel import YawCoefficients
from ..protocols import Signal
from .container import (
    CONTAINER_SERVICE_SPEED_M_S,
    container_derivative,
    container_parameters,
)
from .design import DesignModel, design_model
from .kvlcc2 import KVLCC2_SERVICE_SPEED_M_S, kvlcc2_derivative, kvlcc2_parameters
from .mariner import MARINER_NOMINAL_SPEED_M_S, mariner_derivative, mariner_parameters
from .tanker import TANKER_MIN_DEPTH_M, tanker_derivative, tanker_parameters

__all__ = ["ShipPlant", "mariner_plant", "container_plant", "tanker_plant",
           "container_shaft_speed_for", "tanker_shaft_speed_for", "kvlcc2_plant",
           "kvlcc2_propeller_speed_for", "TANKER_NOMINAL_SPEED_M_S"]

_SURGE = Signal("surge_speed_m_s", "m/s", "surge speed u")
_SWAY = Signal("sway_speed_m_s", "m/s", "sway speed v")
_ROLL_RATE = Signal("roll_rate_rad_s", "rad/s", "roll rate p")
_ROLL = Signal("roll_rad", "rad", "roll angle phi")
_SHAFT = Signal("shaft_speed_rps", "rev/s", "shaft speed n")


@dataclass(frozen=True, eq=False)
class ShipPlant:
    """A library ship's manoeuvring model as a plant of ``engine.simulate_batch``.

    Parameters
    ----------
    name : str
        Plant name (the library's ship name).
    kernel : callable
        ``kernel(x, delta, tau, p, out) -> U``, the ship's one implementation.
    kernel_parameters : ndarray
        Its parameter array ``p``.
    state_names : tuple of str
        Names of the states, in the kernel's order (``yaw_rate_rad_s`` and ``yaw_rad``
        among them).
    equilibrium : tuple of float
        Initial state: straight ahead at the nominal condition.
    signals : tuple of Signal
        States recorded besides yaw and yaw rate (each named like its state).
    roll_row : int or None
        Row of the roll angle, if the model has roll (the track then uses ``v cos(phi)``,
        as MSS's kinematics do).
    design_rudder_rad : float
        Largest rudder angle of the steady-turn fit of the design model (the steering
        machine's limit).

    Notes
    -----
    ``n_excitation`` is 3: sway force, roll moment and yaw moment, N and N m (a 3-DOF
    ship ignores the roll moment).  A yaw moment alone (shape ``(n_runs,)``) is accepted
    too.  A state where the kernel divides by zero or leaves its domain (speed or shaft
    speed at zero) gives NaN, which the engine reports as a divergence.
    """

    name: str
    kernel: Callable = field(repr=False)
    kernel_parameters: np.ndarray = field(repr=False)
    state_names: tuple[str, ...]
    equilibrium: tuple[float, ...]
    signals: tuple[Signal, ...]
    roll_row: int | None = None
    design_rudder_rad: float = math.radians(35.0)

    n_excitation = 3
    excitation_names = ("sway_force_N", "roll_moment_Nm", "yaw_moment_Nm")

    def __post_init__(self) -> None:
        if len(self.equilibrium) != len(self.state_names):
            raise ParameterError("ShipPlant", "equilibrium",
                                 f"must have {len(self.state_names)} entries, got "
                                 f"{len(self.equilibrium)}", "one per state")
        # Plain floats: the kernel runs as Python here, and Python floats are its fast path.
        object.__setattr__(self, "_p", [float(v) for v in self.kernel_parameters])
        object.__setattr__(self, "_rows", {n: i for i, n in enumerate(self.state_names)})
        object.__setattr__(self, "_signal_rows",
                           {s.name: self.state_names.index(s.name) for s in self.signals})

    # -- rows ----------------------------------------------------------------------------

    def row(self, state_name: str) -> int:
        """Row of a state by name (``ValueError`` if the ship has no such state)."""
        try:
            return self._rows[state_name]
        except KeyError:
            raise ValueError(f"{self.name} has no state {state_name!r}; it has "
                             f"{', '.join(self.state_names)}") from None

    @cached_property
    def nominal_speed_m_s(self) -> float:
        """Surge speed of the initial (nominal) state, m/s."""
        return float(self.equilibrium[self.row("surge_speed_m_s")])

    @cached_property
    def design(self) -> DesignModel:
        """The autopilot design model (:func:`~seapilot.ships.design.design_model`)."""
        return design_model(self, self.design_rudder_rad)

    @property
    def coefficients(self) -> YawCoefficients:
        """The eq. (6) coefficients the controllers are designed on (from :attr:`design`)."""
        return self.design.coefficients

    # -- plant interface -----------------------------------------------------------------

    def parameters(self) -> dict:
        """The kernel's parameter array and the nominal state."""
        return {"kernel": self.kernel.__name__, "kernel_parameters": np.array(self._p),
                "equilibrium": self.equilibrium}

    def kernel_spec(self) -> PlantKernel:
        """The compiled form (:mod:`seapilot.kernels`): the ship's kernel itself, its
        parameters and its rows by name.

        The parameters are the source's vector as a tuple of floats: the loop then holds
        them as constants, where an array argument costs reference counting and its loads
        cannot be hoisted past the stores to the state arrays.  Made once per plant (the
        engine asks for it per run).
        """
        return self._kernel_spec

    @cached_property
    def _kernel_spec(self) -> PlantKernel:
        rows = self._rows
        layout = StateLayout(
            n_states=len(self.state_names), yaw_rate=rows["yaw_rate_rad_s"],
            yaw=rows["yaw_rad"], surge=rows.get("surge_speed_m_s", -1),
            sway=rows.get("sway_speed_m_s", -1), roll_rate=rows.get("roll_rate_rad_s", -1),
            roll=rows.get("roll_rad", -1), shaft=rows.get("shaft_speed_rps", -1),
            sway_cos_roll=self.roll_row is not None)
        return PlantKernel(self.kernel, tuple(float(v) for v in self._p), layout,
                           tuple(float(v) for v in self.equilibrium),
                           float(self.equilibrium[rows["surge_speed_m_s"]]))

    def initial_state(self, n_runs: int) -> np.ndarray:
        """The nominal straight-ahead state, shape ``(n_states, n_runs)``."""
        return np.repeat(np.asarray(self.equilibrium, dtype=float)[:, None], n_runs, axis=1)

    def derivative(self, x, delta, d) -> np.ndarray:
        """``dx/dt`` per run from the kernel, shape of ``x``.

        Parameters
        ----------
        x : ndarray, shape (n_states, n_runs)
        delta : array_like, shape (n_runs,)
            Rudder angle, rad.
        d : array_like
            Excitation: a yaw moment (scalar or ``(n_runs,)``, N m), or sway force, roll
            moment and yaw moment stacked, shape ``(3, n_runs)``.
        """
        x = np.asarray(x, dtype=float)
        n_states, n_runs = x.shape
        delta = np.broadcast_to(np.asarray(delta, dtype=float), (n_runs,)).tolist()
        d = np.asarray(d, dtype=float)
        if d.ndim == 2 and d.shape[0] == 1:
            d = d[0]  # a yaw moment alone, as a one-row table
        if d.ndim == 2:
            if d.shape[0] != 3:
                raise ValueError(f"a stacked excitation must have 3 rows (Y, K, N), got {d.shape}")
            sway, roll, yaw = d[0].tolist(), d[1].tolist(), d[2].tolist()
        else:
            sway = roll = [0.0] * n_runs
            yaw = np.broadcast_to(d, (n_runs,)).tolist()
        columns = x.T.tolist()
        out = np.empty((n_runs, n_states))
        col = [0.0] * n_states
        kernel, p = self.kernel, self._p
        for j in range(n_runs):
            try:
                kernel(columns[j], delta[j], (0.0, sway[j], roll[j], yaw[j]), p, col)
                out[j] = col
            except (ZeroDivisionError, ValueError, OverflowError):
                out[j] = math.nan
        return out.T

    def yaw_rate(self, x) -> np.ndarray:
        """Yaw rate ``r`` (rad/s)."""
        return x[self.row("yaw_rate_rad_s")]

    def heading(self, x) -> np.ndarray:
        """Heading ``psi`` (rad)."""
        return x[self.row("yaw_rad")]

    def velocity(self, x):
        """Body velocities ``(u, v)`` for the track (``v cos(phi)`` with roll, as MSS)."""
        u, v = x[self.row("surge_speed_m_s")], x[self.row("sway_speed_m_s")]
        if self.roll_row is not None:
            v = v * np.cos(x[self.roll_row])
        return u, v

    def record(self, x) -> dict[str, np.ndarray]:
        """The states named in ``signals``."""
        return {name: x[i] for name, i in self._signal_rows.items()}


def mariner_plant(U0: float = MARINER_NOMINAL_SPEED_M_S,
                  design_rudder_rad: float = math.radians(40.0)) -> ShipPlant:
    """The Mariner at nominal speed ``U0`` (m/s): state ``[u, v, r, psi]``.

    Parameters
    ----------
    U0 : float
        Nominal speed (the model's expansion point and the initial surge speed), m/s.
    """
    if not (math.isfinite(U0) and U0 > 0):
        raise ParameterError("mariner_plant", "U0", f"must be > 0 m/s, got {U0!r}", "> 0 m/s")
    return ShipPlant("mariner", mariner_derivative, mariner_parameters(U0),
                     ("surge_speed_m_s", "sway_speed_m_s", "yaw_rate_rad_s", "yaw_rad"),
                     (U0, 0.0, 0.0, 0.0), (_SURGE, _SWAY),
                     design_rudder_rad=design_rudder_rad)


def _root(f: Callable[[float], float], low: float, high: float, ship: str = "ship",
          speed_m_s: float | None = None) -> float:
    """The root of ``f`` in ``[low, high]`` to 1e-12 (Brent's method).

    ``scipy.optimize`` is imported here rather than with the module: it costs a tenth of a
    second, and only the ships whose trim is solved for need it.  No root in the bracket
    (a speed the ship cannot hold with its engine's range) is a
    :class:`~seapilot.errors.ParameterError` on ``speed_m_s``, not scipy's message.
    """
    from scipy.optimize import brentq

    try:
        return brentq(f, low, high, xtol=1e-12)
    except ValueError:
        speed = "the speed" if speed_m_s is None else f"{speed_m_s:g} m/s"
        raise ParameterError(ship, "speed_m_s",
                             f"the {ship} cannot hold {speed} straight ahead within its "
                             f"engine's range", "a speed the ship can hold") from None


def _surge_acceleration(kernel, p, x) -> float:
    out = [0.0] * len(x)
    kernel(x, 0.0, (0.0, 0.0, 0.0, 0.0), p, out)
    return out[0]


def container_shaft_speed_for(speed_m_s: float) -> float:
    """Shaft speed (rpm) at which the container ship holds ``speed_m_s`` straight ahead.

    Examples
    --------
    >>> round(container_shaft_speed_for(7.0), 2)
    66.85
    """
    p = container_parameters(0.0).tolist()

    def surge(n_rps):
        return _surge_acceleration(container_derivative, p,
                                   [speed_m_s, 0.0, 0.0, 0.0, 0.0, 0.0, n_rps])

    return 60.0 * _root(surge, 0.31, 160.0 / 60.0, "container ship", speed_m_s)


def container_plant(shaft_speed_rpm: float | None = None,
                    design_rudder_rad: float = math.radians(10.0)) -> ShipPlant:
    """The container ship at a commanded shaft speed: state ``[u, v, p, r, phi, psi, n]``.

    Parameters
    ----------
    shaft_speed_rpm : float, optional
        Commanded (and initial) shaft speed, rpm, in ``(18, 160]``; default: the speed
        that holds the 7.0 m/s service speed (:func:`container_shaft_speed_for`).  The
        initial surge speed is the straight-ahead equilibrium at that shaft speed.
    """
    n_rpm = (container_shaft_speed_for(CONTAINER_SERVICE_SPEED_M_S) if shaft_speed_rpm is None
             else float(shaft_speed_rpm))
    if not 18.0 < n_rpm <= 160.0:
        raise ParameterError("container_plant", "shaft_speed_rpm",
                             f"must be in (18, 160] rpm, got {shaft_speed_rpm!r}", "(18, 160] rpm")
    p = container_parameters(n_rpm)
    n_rps = n_rpm / 60.0
    plist = p.tolist()
    u0 = _root(lambda u: _surge_acceleration(container_derivative, plist,
                                             [u, 0.0, 0.0, 0.0, 0.0, 0.0, n_rps]), 0.5, 20.0)
    names = ("surge_speed_m_s", "sway_speed_m_s", "roll_rate_rad_s", "yaw_rate_rad_s", "roll_rad",
             "yaw_rad", "shaft_speed_rps")
    return ShipPlant("container", container_derivative, p, names,
                     (u0, 0.0, 0.0, 0.0, 0.0, 0.0, n_rps),
                     (_SURGE, _SWAY, _ROLL_RATE, _ROLL, _SHAFT), roll_row=4,
                     design_rudder_rad=design_rudder_rad)


TANKER_NOMINAL_SPEED_M_S = 8.225749013527011
"""Straight-ahead speed of the tanker at the nominal 80 rpm in deep water, m/s: the root
that ``tanker_plant(80.0).nominal_speed_m_s`` solves for, written out so that importing
the ship registry solves nothing (``tests/test_ships.py`` checks it to the bit)."""


def tanker_plant(shaft_speed_rpm: float = 80.0, depth_m: float = 1e6,
                 design_rudder_rad: float = math.radians(10.0)) -> ShipPlant:
    """The tanker at a commanded shaft speed and water depth: state ``[u, v, r, psi, n]``.

    Parameters
    ----------
    shaft_speed_rpm : float
        Commanded (and initial) shaft speed, rpm, in ``(0, 80]`` (default: the nominal 80).
    depth_m : float
        Water depth, m, ``> 18.5`` (default 1000 km: deep water).
    """
    if not 0.0 < shaft_speed_rpm <= 80.0:
        raise ParameterError("tanker_plant", "shaft_speed_rpm",
                             f"must be in (0, 80] rpm, got {shaft_speed_rpm!r}", "(0, 80] rpm")
    if not (math.isfinite(depth_m) and depth_m > TANKER_MIN_DEPTH_M):
        raise ParameterError("tanker_plant", "depth_m",
                             f"must be > {TANKER_MIN_DEPTH_M} m (the draft is 18.46 m), got "
                             f"{depth_m!r}", f"> {TANKER_MIN_DEPTH_M} m")
    p = tanker_parameters(shaft_speed_rpm, depth_m)
    n_rps = shaft_speed_rpm / 60.0
    plist = p.tolist()
    u0 = _root(lambda u: _surge_acceleration(tanker_derivative, plist,
                                             [u, 0.0, 0.0, 0.0, n_rps]), 0.5, 20.0)
    names = ("surge_speed_m_s", "sway_speed_m_s", "yaw_rate_rad_s", "yaw_rad", "shaft_speed_rps")
    return ShipPlant("tanker", tanker_derivative, p, names, (u0, 0.0, 0.0, 0.0, n_rps),
                     (_SURGE, _SWAY, _SHAFT), design_rudder_rad=design_rudder_rad)


def tanker_shaft_speed_for(speed_m_s: float, depth_m: float = 1e6) -> float:
    """Shaft speed (rpm) at which the tanker holds ``speed_m_s`` straight ahead.

    :class:`~seapilot.errors.ParameterError` (a ``ValueError``) on ``speed_m_s`` if the
    speed needs more than the 80 rpm limit.

    Examples
    --------
    >>> round(tanker_shaft_speed_for(8.23), 2)
    80.04
    """
    p = tanker_parameters(0.0, depth_m).tolist()

    def surge(n_rps):
        return _surge_acceleration(tanker_derivative, p, [speed_m_s, 0.0, 0.0, 0.0, n_rps])

    return 60.0 * _root(surge, 0.05, 4.0, "tanker", speed_m_s)


def kvlcc2_propeller_speed_for(speed_m_s: float = KVLCC2_SERVICE_SPEED_M_S) -> float:
    """Propeller revolutions (rev/s) at which KVLCC2 holds ``speed_m_s`` straight ahead.

    Examples
    --------
    >>> round(kvlcc2_propeller_speed_for(), 4)  # at 15.5 kn
    1.7502
    """
    p = kvlcc2_parameters(1.0).tolist()

    def surge(n_rps):
        p[0] = n_rps
        return _surge_acceleration(kvlcc2_derivative, p, [speed_m_s, 0.0, 0.0, 0.0])

    return _root(surge, 0.05, 20.0, "KVLCC2", speed_m_s)


def kvlcc2_plant(speed_m_s: float = KVLCC2_SERVICE_SPEED_M_S,
                 design_rudder_rad: float = math.radians(35.0), *,
                 propeller_rps: float | None = None, wake_model: int = 0,
                 drift_point_m: float = 0.0, propeller_x_L: float | None = None) -> ShipPlant:
    """KVLCC2 (MMG standard, full scale) at ``speed_m_s``: state ``[u, v_m, r, psi]``.

    Parameters
    ----------
    speed_m_s : float
        Initial straight-ahead speed, m/s, in ``(0.5, 12]`` (default 15.5 kn, the paper's
        approach speed); the propeller revolutions are those that hold it
        (:func:`kvlcc2_propeller_speed_for`) unless ``propeller_rps`` is given.
    propeller_rps : float, optional
        Constant propeller revolutions, rev/s, instead.
    wake_model, drift_point_m, propeller_x_L
        The ``shipmmg`` variant, for the cross-check only
        (:func:`~seapilot.ships.kvlcc2.kvlcc2_parameters`); the defaults are the paper's.
    """
    if not (math.isfinite(speed_m_s) and 0.5 < speed_m_s <= 12.0):
        raise ParameterError("kvlcc2_plant", "speed_m_s", f"must be in (0.5, 12] m/s, got "
                                                          f"{speed_m_s!r}", "(0.5, 12] m/s")
    n = kvlcc2_propeller_speed_for(speed_m_s) if propeller_rps is None else float(propeller_rps)
    if not (math.isfinite(n) and n > 0):
        raise ParameterError("kvlcc2_plant", "propeller_rps", f"must be > 0, got {n!r}", "> 0")
    p = kvlcc2_parameters(n, wake_model=wake_model, drift_point_m=drift_point_m,
                          propeller_x_L=propeller_x_L)
    return ShipPlant("kvlcc2", kvlcc2_derivative, p,
                     ("surge_speed_m_s", "sway_speed_m_s", "yaw_rate_rad_s", "yaw_rad"),
                     (float(speed_m_s), 0.0, 0.0, 0.0), (_SURGE, _SWAY),
                     design_rudder_rad=design_rudder_rad)
