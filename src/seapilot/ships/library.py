r"""The ship library: every ship seapilot knows, its particulars, source, steering and models.

``seapilot ships`` lists :data:`SHIPS`; a scenario selects one with ``[vessel] model``.
Each :class:`ShipEntry` gives the ship's particulars as its source gives them (``None``
where the source gives none), the source, the steering-machine limits of that source, a
plant factory and the autopilot design model:

* ``naval_vessel`` and ``naval_vessel_4dof``: the paper's 51.5 m naval vessel on the 1-DOF
  model of eq. (6) (:class:`~seapilot.models.vessel.YawModel`) and the 4-DOF model
  (:class:`~seapilot.models.fourdof.FourDofModel`), designed on the paper's eq. (6)
  coefficients, as before the library existed;
* ``mariner``, ``container``, ``tanker``: the MSS ships (:mod:`~seapilot.ships.plant`),
  designed on :func:`~seapilot.ships.design.design_model` of their own linearisation;
* ``kvlcc2``: the MMG standard model of KVLCC2 (:mod:`~seapilot.ships.kvlcc2`), full
  scale, its steering the paper's model tests' 35 deg and 2.34 deg/s (full scale).

The steering machines of the MSS ships are MSS's rudder: ``delta_dot = delta_c - delta``
(a 1 s servo) limited in rate, with the command limited in angle, no dead band.

Examples
--------
>>> ship("mariner").max_rudder_deg, ship("mariner").max_rudder_rate_deg_s
(40.0, 5.0)
>>> try:
...     ship("ferry")
... except ConfigError as error:
...     print(*str(error).split("; "), sep="\n")
vessel.model: unknown ship 'ferry'
known: naval_vessel, naval_vessel_4dof, mariner, container, tanker, kvlcc2
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache

from ..errors import ConfigError
from ..models.fourdof import NAVAL_VESSEL_4DOF, FourDofModel
from ..models.steering import SteeringMachine
from ..models.vessel import NAVAL_VESSEL, YawCoefficients, YawModel
from ..units import KNOT_M_S, knots_to_m_s
from .container import CONTAINER_LENGTH_M, CONTAINER_SERVICE_SPEED_M_S
from .design import DesignModel, design_model
from .kvlcc2 import (
    KVLCC2_BEAM_M,
    KVLCC2_DRAFT_M,
    KVLCC2_LENGTH_M,
    KVLCC2_SERVICE_SPEED_M_S,
    KVLCC2_VOLUME_M3,
)
from .mariner import MARINER_LENGTH_M, MARINER_NOMINAL_SPEED_M_S
from .plant import (
    container_plant,
    container_shaft_speed_for,
    kvlcc2_plant,
    mariner_plant,
    tanker_plant,
    tanker_shaft_speed_for,
)
from .tanker import TANKER_DRAFT_M, TANKER_LENGTH_M, TANKER_MASS_KG

__all__ = ["ShipEntry", "SHIPS", "SHIP_NAMES", "ship"]


@dataclass(frozen=True)
class ShipEntry:
    """One ship of the library.

    Attributes
    ----------
    name : str
        The name ``[vessel] model`` takes.
    title : str
        What it is.
    model : str
        Degrees of freedom of its plant.
    length_m, beam_m, draft_m : float or None
        Length between perpendiculars, beam and draft, m (None: not given by the source).
    mass_t : float or None
        Mass (displacement), tonnes.
    nominal_speed_m_s : float
        Speed of the plant's initial state and of the design model, m/s (the tanker: its
        speed at the nominal 80 rpm in deep water; tanker.m gives "design speed 8.23 m/s").
    source : str
        Where the model comes from.
    max_rudder_deg, max_rudder_rate_deg_s : float
        Steering-machine limits of the source.
    steering_time_constant_s, steering_dead_band_deg : float
        The servo's time constant and dead band.
    factory : callable
        ``factory(speed_m_s, depth_m)`` builds the plant (``depth_m = 0``: deep water).
    heading_bandwidth_rad_s : float or None
        Closed-loop heading bandwidth ``w_b`` of the default gains (:meth:`default_gains`);
        None: the controllers' own defaults (the paper's gains, for the naval vessel).
    shallow_water : bool
        True when the model has water-depth terms (the tanker).
    """

    name: str
    title: str
    model: str
    length_m: float | None
    beam_m: float | None
    draft_m: float | None
    mass_t: float | None
    nominal_speed_m_s: float
    source: str
    max_rudder_deg: float
    max_rudder_rate_deg_s: float
    steering_time_constant_s: float
    steering_dead_band_deg: float
    factory: Callable = field(repr=False)
    heading_bandwidth_rad_s: float | None = None
    shallow_water: bool = False

    def plant(self, speed_m_s: float | None = None, depth_m: float = 0.0):
        """A new plant of this ship at ``speed_m_s`` (default: nominal) and water depth.

        ``depth_m = 0`` is deep water; a depth is only accepted by a ship with
        shallow-water terms (``ConfigError`` otherwise).
        """
        if depth_m and not self.shallow_water:
            raise ConfigError("vessel.water_depth_m", f"the {self.name} model has no "
                                                      f"shallow-water terms; leave it at 0 (deep)")
        speed = self.nominal_speed_m_s if speed_m_s is None else float(speed_m_s)
        return self.factory(speed, depth_m)

    def steering_machine(self) -> SteeringMachine:
        """The steering machine with the source's limits."""
        return SteeringMachine.from_degrees(self.max_rudder_deg, self.max_rudder_rate_deg_s,
                                            self.steering_dead_band_deg,
                                            self.steering_time_constant_s)

    def design(self, speed_m_s: float | None = None, depth_m: float = 0.0) -> DesignModel:
        """The design model derived from the plant's linearisation and steady turns.

        For the naval vessel too (its plants' own ``coefficients``, which the controllers
        use, are the paper's eq. (6) values; docs/ships.md compares the two).
        """
        speed = self.nominal_speed_m_s if speed_m_s is None else float(speed_m_s)
        return _design(self.name, speed, depth_m)

    def coefficients(self, speed_m_s: float | None = None, depth_m: float = 0.0
                     ) -> YawCoefficients:
        """The eq. (6) coefficients the controllers are designed on (``plant.coefficients``)."""
        return self.plant(speed_m_s, depth_m).coefficients

    def default_gains(self, speed_m_s: float | None = None, depth_m: float = 0.0
                      ) -> dict[str, dict[str, float]]:
        """Default controller gains for this ship, by controller name.

        With a heading bandwidth ``w_b`` and the design coefficients ``a1``:
        SMC ``k = a1 + w_b, phi = 1, eta = 2 w_b`` (closed-loop heading poles ``-w_b`` and
        ``-2 w_b`` inside the boundary layer); ASMC the same ``k, phi``, ``eta0 = 2 w_b``,
        ``eta_min = w_b``, ``eta_max = 10 w_b``; SMC+NDO the same with ``ndo_gain = 10 w_b``;
        PID ``natural_frequency_rad_s = w_b``; LQR its own defaults.  Empty for the naval
        vessel (the paper's gains are the controllers' defaults).
        """
        w = self.heading_bandwidth_rad_s
        if w is None:
            return {}
        a1 = self.coefficients(speed_m_s, depth_m).a1
        sliding = {"k": a1 + w, "phi": 1.0}
        return {"smc": {**sliding, "eta": 2.0 * w},
                "asmc": {**sliding, "eta0": 2.0 * w, "eta_min": w, "eta_max": 10.0 * w},
                "smc_ndo": {**sliding, "eta0": 2.0 * w, "ndo_gain": 10.0 * w},
                "pid": {"natural_frequency_rad_s": w}, "lqr": {}}


def ship(name: str) -> ShipEntry:
    """The library entry ``name``; an unknown name raises ``ConfigError`` listing the known."""
    try:
        return SHIPS[name]
    except (KeyError, TypeError):
        raise ConfigError("vessel.model", f"unknown ship {name!r}; known: "
                                          f"{', '.join(SHIP_NAMES)}") from None


@cache
def _design(name: str, speed_m_s: float, depth_m: float) -> DesignModel:
    entry = SHIPS[name]
    return design_model(entry.plant(speed_m_s, depth_m), math.radians(entry.max_rudder_deg))


def _naval(speed_m_s, depth_m):
    return YawModel(NAVAL_VESSEL, speed_m_s)


def _naval_4dof(speed_m_s, depth_m):
    return FourDofModel(NAVAL_VESSEL, NAVAL_VESSEL_4DOF, speed_m_s)


def _mariner(speed_m_s, depth_m):
    return mariner_plant(speed_m_s, math.radians(40.0))


def _container(speed_m_s, depth_m):
    return container_plant(container_shaft_speed_for(speed_m_s), math.radians(10.0))


def _tanker(speed_m_s, depth_m):
    depth = depth_m if depth_m else 1e6
    try:
        shaft = tanker_shaft_speed_for(speed_m_s, depth)
    except ValueError:
        shaft = math.inf
    if not shaft <= 80.0:
        top = tanker_plant(80.0, depth).nominal_speed_m_s / KNOT_M_S
        raise ConfigError("vessel.speed_kn", f"the tanker makes at most {top:.2f} kn (80 rpm) "
                                             f"in this depth, got {speed_m_s / KNOT_M_S:.2f}")
    return tanker_plant(shaft, depth, math.radians(10.0))


def _kvlcc2(speed_m_s, depth_m):
    return kvlcc2_plant(speed_m_s, math.radians(35.0))


_KN15 = knots_to_m_s(15.0)
_NAVAL = ("Perez & Blanke (2002), Blanke & Christensen (1993); Liu (2019); MSS navalvessel.m")

SHIPS: dict[str, ShipEntry] = {e.name: e for e in (
    ShipEntry("naval_vessel", "51.5 m naval patrol vessel, the paper's", "1-DOF yaw (eq. 6)",
              NAVAL_VESSEL.lpp_m, NAVAL_VESSEL.beam_m, NAVAL_VESSEL.draft_m,
              NAVAL_VESSEL.mass_kg / 1e3, _KN15, _NAVAL, 25.0, 15.0, 0.8, 0.5,
              _naval),
    ShipEntry("naval_vessel_4dof", "51.5 m naval patrol vessel, the paper's",
              "4-DOF surge-sway-roll-yaw", NAVAL_VESSEL.lpp_m, NAVAL_VESSEL.beam_m,
              NAVAL_VESSEL.draft_m, NAVAL_VESSEL.mass_kg / 1e3, _KN15, _NAVAL, 25.0, 15.0, 0.8,
              0.5, _naval_4dof),
    ShipEntry("mariner", "Mariner-class cargo ship", "3-DOF surge-sway-yaw",
              MARINER_LENGTH_M, None, None, 17045.0, MARINER_NOMINAL_SPEED_M_S,
              "Chislett & Strom-Tejsen (1965); MSS CRAFT/SHIP/models/mariner.m",
              40.0, 5.0, 1.0, 0.0, _mariner, 0.05),
    ShipEntry("container", "Son & Nomoto high-speed container ship",
              "4-DOF surge-sway-roll-yaw + shaft", CONTAINER_LENGTH_M, 25.4, 8.5, 21750.0,
              CONTAINER_SERVICE_SPEED_M_S,
              "Son & Nomoto (1982); MSS CRAFT/SHIP/models/container.m", 10.0, 5.0, 1.0, 0.0,
              _container, 0.05),
    ShipEntry("tanker", "Esso Bernicia 190,000 dwt tanker (MSS: 'Esso Osaka')",
              "3-DOF surge-sway-yaw + shaft, water depth", TANKER_LENGTH_M, 47.17,
              TANKER_DRAFT_M, TANKER_MASS_KG / 1e3, tanker_plant(80.0).nominal_speed_m_s,
              "Van Berlekom & Goddard (1972); MSS CRAFT/SHIP/models/tanker.m", 10.0, 2.33, 1.0,
              0.0, _tanker, 0.03, shallow_water=True),
    ShipEntry("kvlcc2", "KVLCC2 very large crude carrier (MMG standard method)",
              "3-DOF surge-sway-yaw (MMG), constant propeller revolutions", KVLCC2_LENGTH_M,
              KVLCC2_BEAM_M, KVLCC2_DRAFT_M, 1.025 * KVLCC2_VOLUME_M3,
              KVLCC2_SERVICE_SPEED_M_S,
              "Yasukawa & Yoshimura (2015), J. Mar. Sci. Technol. 20:37-52, Tables 1-3",
              35.0, 2.34, 1.0, 0.0, _kvlcc2, 0.02),
)}
"""Every ship, by name."""

SHIP_NAMES = tuple(SHIPS)
"""The names ``[vessel] model`` accepts."""
