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
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cache
from types import MappingProxyType
from typing import Any

from .. import registry
from ..errors import ConfigError
from ..models.fourdof import NAVAL_VESSEL_4DOF, FourDofModel, FourDofWaveForces
from ..models.steering import SteeringMachine
from ..models.vessel import NAVAL_VESSEL, YawCoefficients, YawModel
from ..sea.hydro import read_rao_table
from ..sea.moments import SPEED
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
    TANKER_NOMINAL_SPEED_M_S,
    container_plant,
    container_shaft_speed_for,
    kvlcc2_plant,
    mariner_plant,
    tanker_plant,
    tanker_shaft_speed_for,
)
from .tanker import TANKER_DRAFT_M, TANKER_LENGTH_M, TANKER_MASS_KG

__all__ = ["ShipEntry", "PlantKind", "PLANT_KINDS", "REGISTRY_ENTRIES", "SHIPS", "SHIP_NAMES",
           "ship", "scenario_plant"]


@dataclass(frozen=True, kw_only=True)
class ShipEntry:
    """One ship a scenario can name in ``[vessel] model``: a registry entry.

    Built-in ships are the :data:`SHIPS` of this module; a user's ship is a ``ShipEntry``
    given to :func:`seapilot.register` (docs/architecture.md).  All fields are keywords.

    Attributes
    ----------
    name : str
        The name ``[vessel] model`` takes.
    title : str
        What it is.
    factory : callable
        ``factory(speed_m_s, depth_m)`` builds the plant (``depth_m = 0``: deep water).
    length_m : float
        Length between perpendiculars (the IMO criteria are in ship lengths).
    nominal_speed_m_s : float
        Speed of the plant's initial state and of the design model, m/s (the tanker: its
        speed at the nominal 80 rpm in deep water; tanker.m gives "design speed 8.23 m/s").
    max_rudder_deg, max_rudder_rate_deg_s : float
        Steering-machine limits of the source.
    plant_kind : {"own", "yaw1dof", "fourdof"}
        Which plant model it is: ``own`` (its own plant, design and default gains: the MSS
        ships, KVLCC2, a user's ship), or the naval vessel's ``yaw1dof`` or ``fourdof``
        model (the paper's coefficients and gains, ``vessel.plant`` and ``[particulars]``).
        :attr:`~seapilot.io.scenario.VesselConfig.plant_kind` is the one predicate of
        which plant a scenario runs.
    model : str
        Degrees of freedom of its plant, in words.
    beam_m, draft_m : float or None
        Beam and draft, m (None: not given by the source).
    mass_t : float or None
        Mass (displacement), tonnes.
    source : str
        Where the model comes from.
    steering_time_constant_s, steering_dead_band_deg : float
        The servo's time constant and dead band.
    heading_bandwidth_rad_s : float or None
        Closed-loop heading bandwidth ``w_b`` of the default gains (:meth:`default_gains`);
        None: the controllers' own defaults (the paper's gains, for the naval vessel).
    shallow_water : bool
        True when the model has water-depth terms (the tanker).
    origin : str
        Who declared it (``seapilot``, a module or a distribution).

    Examples
    --------
    >>> e = SHIPS["mariner"]
    >>> e.plant_kind, e.length_m, round(e.nominal_speed_m_s, 3)
    ('own', 160.93, 7.718)
    >>> sorted(e.default_gains()["smc"])
    ['eta', 'k', 'phi']
    """

    kind = "ship"

    name: str
    title: str
    factory: Callable = field(repr=False)
    length_m: float
    nominal_speed_m_s: float
    max_rudder_deg: float
    max_rudder_rate_deg_s: float
    plant_kind: str = "own"
    model: str = ""
    beam_m: float | None = None
    draft_m: float | None = None
    mass_t: float | None = None
    source: str = ""
    steering_time_constant_s: float = 1.0
    steering_dead_band_deg: float = 0.0
    heading_bandwidth_rad_s: float | None = None
    shallow_water: bool = False
    origin: str = "seapilot"

    def __post_init__(self) -> None:
        if self.plant_kind not in PLANT_KINDS:
            raise ConfigError("vessel.model", f"ship {self.name!r}: plant_kind must be one of "
                                              f"{', '.join(PLANT_KINDS)}, got {self.plant_kind!r}")

    def plant(self, speed_m_s: float | None = None, depth_m: float = 0.0):
        """A new plant of this ship at ``speed_m_s`` (default: nominal) and water depth.

        ``depth_m = 0`` is deep water; a depth is only accepted by a ship with
        shallow-water terms (``ConfigError`` otherwise).

        Parameters
        ----------
        speed_m_s : float, optional
            Speed, m/s (default: the nominal speed).
        depth_m : float
            Water depth, m (0: deep water).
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

        Parameters
        ----------
        speed_m_s : float, optional
            Speed, m/s (default: the nominal speed).
        depth_m : float
            Water depth, m (0: deep water).
        """
        speed = self.nominal_speed_m_s if speed_m_s is None else float(speed_m_s)
        return _design(self, speed, depth_m)

    def coefficients(self, speed_m_s: float | None = None, depth_m: float = 0.0
                     ) -> YawCoefficients:
        """The eq. (6) coefficients the controllers are designed on (``plant.coefficients``).

        Parameters
        ----------
        speed_m_s : float, optional
            Speed, m/s (default: the nominal speed).
        depth_m : float
            Water depth, m (0: deep water).
        """
        return self.plant(speed_m_s, depth_m).coefficients

    def default_gains(self, speed_m_s: float | None = None, depth_m: float = 0.0
                      ) -> dict[str, dict[str, float]]:
        """Default controller gains for this ship, by controller name.

        Each controller entry of the registry (:class:`seapilot.registry.ControllerEntry`)
        declares its own rule ``ship_gains(w_b, design)`` for a heading bandwidth ``w_b``
        (docs/ships.md gives the built-ins' rules); a controller without a rule keeps its
        defaults.  Empty for a ship without a bandwidth (the naval vessel: the paper's
        gains are the controllers' defaults).

        Parameters
        ----------
        speed_m_s : float, optional
            Speed, m/s (default: the nominal speed).
        depth_m : float
            Water depth, m (0: deep water).
        """
        w = self.heading_bandwidth_rad_s
        if w is None:
            return {}
        design = self.coefficients(speed_m_s, depth_m)
        return {e.name: e.ship_gains(w, design) for e in registry.entries("controller")}


@dataclass(frozen=True, kw_only=True)
class PlantKind:
    """What a plant kind builds from a scenario, with its rules.

    Attributes
    ----------
    name : str
        ``own``, ``yaw1dof`` or ``fourdof`` (:attr:`ShipEntry.plant_kind`).
    plant : callable
        ``plant(entry, scenario)``: the plant of ship ``entry`` on the scenario, after the
        kind's rules (which keys it leaves at their defaults); raises ``ConfigError``.
    waves : callable or None
        ``waves(scenario, spectrum, heading_rad)``: the kind's own excitation in an
        irregular sea (the 4-DOF plant's sway, roll and yaw from the RAOs); None: the
        ``[sea] moment`` entry's yaw moment.
    """

    name: str
    plant: Callable[[ShipEntry, Any], Any]
    waves: Callable[[Any, Any, float], Any] | None = None


_SHIP_PLANT = registry.Recipe(
    section="vessel", factory=lambda entry, speed_m_s, depth_m: entry.plant(speed_m_s, depth_m),
    parameters={"speed_m_s": SPEED, "depth_m": registry.from_key("vessel.water_depth_m")})


def _own_plant(entry: ShipEntry, scenario):
    """A ship with its own plant and hull: ``vessel.plant`` and ``[particulars]`` do not act."""
    if scenario.vessel.plant_given or scenario.particulars.changed:
        raise ConfigError("vessel.model", f"{entry.name} has its own plant and hull: leave "
                                          "vessel.plant and [particulars] at their defaults")
    return _SHIP_PLANT.build(scenario, entry=entry)


def _deep_water(scenario) -> None:
    if scenario.vessel.water_depth_m:
        raise ConfigError("vessel.water_depth_m", "only the tanker has shallow-water terms; "
                                                  "leave it at 0 (deep water)")


_YAW1DOF = registry.Recipe(section="particulars", factory=YawModel, parameters={
    "vessel": registry.Source("particulars", lambda scenario: scenario.particulars.vessel()),
    "speed_m_s": SPEED})


def _yaw1dof_plant(entry: ShipEntry, scenario) -> YawModel:
    """The 1-DOF plant of eq. (6) on the scenario's particulars."""
    _deep_water(scenario)
    return _YAW1DOF.build(scenario)


_FOURDOF = registry.Recipe(section="vessel", factory=lambda speed_m_s: FourDofModel(
    NAVAL_VESSEL, NAVAL_VESSEL_4DOF, speed_m_s), parameters={"speed_m_s": SPEED})


def _fourdof_plant(entry: ShipEntry, scenario) -> FourDofModel:
    """The naval vessel's 4-DOF plant: its sway and roll coefficients are that hull's alone."""
    _deep_water(scenario)
    if scenario.particulars.changed:
        raise ConfigError("particulars", "must be the naval vessel's with "
                                         "vessel.plant = fourdof")
    return _FOURDOF.build(scenario)


_FOURDOF_WAVES = registry.Recipe(section="sea", factory=FourDofWaveForces, parameters={
    "speed_m_s": SPEED, "n_components": registry.from_key("sea.n_components"),
    "synthesis": registry.from_key("sea.synthesis")})


def _fourdof_waves(scenario, spectrum, heading_rad: float) -> FourDofWaveForces:
    """Sway force, roll and yaw moments from the RAOs (``sea.rao_file``'s, else the naval
    vessel's), drawn from the same seeded waves as the 1-DOF yaw moment."""
    rao_file = scenario.sea.rao_file
    raos = ({f"{dof}_rao": read_rao_table(rao_file, dof) for dof in ("sway", "roll", "yaw")}
            if rao_file else {})
    return _FOURDOF_WAVES.build(scenario, spectrum=spectrum, heading_rad=heading_rad, **raos)


PLANT_KINDS: Mapping[str, PlantKind] = MappingProxyType({k.name: k for k in (
    PlantKind(name="own", plant=_own_plant),
    PlantKind(name="yaw1dof", plant=_yaw1dof_plant),
    PlantKind(name="fourdof", plant=_fourdof_plant, waves=_fourdof_waves),
)})
"""What :attr:`ShipEntry.plant_kind` takes, and what each kind builds."""


def scenario_plant(scenario):
    """The plant of a validated scenario (``vessel.model``, ``vessel.plant``, its speed).

    Parameters
    ----------
    scenario : Scenario
        The scenario (:class:`~seapilot.io.scenario.Scenario`).

    Raises
    ------
    ConfigError
        For a key its plant kind does not take, or a value its plant refuses.
    ParameterError
        A component's own, with its scenario key (:class:`seapilot.registry.Recipe`).
    """
    vessel = scenario.vessel
    return PLANT_KINDS[vessel.plant_kind].plant(ship(vessel.model), scenario)


def ship(name: str, field: str = "vessel.model") -> ShipEntry:
    """The ship ``name`` of the registry; an unknown name raises ``ConfigError`` listing the
    known (an accepted other spelling, ``Mariner``, gives a notice)."""
    return registry.lookup("ship", name, field)


@cache
def _design(entry: ShipEntry, speed_m_s: float, depth_m: float) -> DesignModel:
    return design_model(entry.plant(speed_m_s, depth_m), math.radians(entry.max_rudder_deg))


def _naval(speed_m_s, depth_m):
    return YawModel(NAVAL_VESSEL, speed_m_s)


def _naval_4dof(speed_m_s, depth_m):
    return FourDofModel(NAVAL_VESSEL, NAVAL_VESSEL_4DOF, speed_m_s)


def _mariner(speed_m_s, depth_m):
    return mariner_plant(speed_m_s, math.radians(40.0))


def _container(speed_m_s, depth_m):
    try:
        shaft = container_shaft_speed_for(speed_m_s)
    except ValueError:  # beyond the engine's 160 rpm (or below its idle)
        top = container_plant(160.0).nominal_speed_m_s / KNOT_M_S
        raise ConfigError("vessel.speed_kn", f"the container ship makes at most {top:.2f} kn "
                                             f"(160 rpm), got {speed_m_s / KNOT_M_S:.2f}"
                          ) from None
    return container_plant(shaft, math.radians(10.0))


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

_NAVAL_PARTICULARS = dict(length_m=NAVAL_VESSEL.lpp_m, beam_m=NAVAL_VESSEL.beam_m,
                          draft_m=NAVAL_VESSEL.draft_m, mass_t=NAVAL_VESSEL.mass_kg / 1e3,
                          nominal_speed_m_s=_KN15, source=_NAVAL, max_rudder_deg=25.0,
                          max_rudder_rate_deg_s=15.0, steering_time_constant_s=0.8,
                          steering_dead_band_deg=0.5)

REGISTRY_ENTRIES = (
    ShipEntry(name="naval_vessel", title="51.5 m naval patrol vessel, the paper's",
              model="1-DOF yaw (eq. 6)", plant_kind="yaw1dof", factory=_naval,
              **_NAVAL_PARTICULARS),
    ShipEntry(name="naval_vessel_4dof", title="51.5 m naval patrol vessel, the paper's",
              model="4-DOF surge-sway-roll-yaw", plant_kind="fourdof", factory=_naval_4dof,
              **_NAVAL_PARTICULARS),
    ShipEntry(name="mariner", title="Mariner-class cargo ship", model="3-DOF surge-sway-yaw",
              length_m=MARINER_LENGTH_M, mass_t=17045.0,
              nominal_speed_m_s=MARINER_NOMINAL_SPEED_M_S,
              source="Chislett & Strom-Tejsen (1965); MSS CRAFT/SHIP/models/mariner.m",
              max_rudder_deg=40.0, max_rudder_rate_deg_s=5.0, factory=_mariner,
              heading_bandwidth_rad_s=0.05),
    ShipEntry(name="container", title="Son & Nomoto high-speed container ship",
              model="4-DOF surge-sway-roll-yaw + shaft", length_m=CONTAINER_LENGTH_M,
              beam_m=25.4, draft_m=8.5, mass_t=21750.0,
              nominal_speed_m_s=CONTAINER_SERVICE_SPEED_M_S,
              source="Son & Nomoto (1982); MSS CRAFT/SHIP/models/container.m",
              max_rudder_deg=10.0, max_rudder_rate_deg_s=5.0, factory=_container,
              heading_bandwidth_rad_s=0.05),
    ShipEntry(name="tanker", title="Esso Bernicia 190,000 dwt tanker (MSS: 'Esso Osaka')",
              model="3-DOF surge-sway-yaw + shaft, water depth", length_m=TANKER_LENGTH_M,
              beam_m=47.17, draft_m=TANKER_DRAFT_M, mass_t=TANKER_MASS_KG / 1e3,
              nominal_speed_m_s=TANKER_NOMINAL_SPEED_M_S,
              source="Van Berlekom & Goddard (1972); MSS CRAFT/SHIP/models/tanker.m",
              max_rudder_deg=10.0, max_rudder_rate_deg_s=2.33, factory=_tanker,
              heading_bandwidth_rad_s=0.03, shallow_water=True),
    ShipEntry(name="kvlcc2", title="KVLCC2 very large crude carrier (MMG standard method)",
              model="3-DOF surge-sway-yaw (MMG), constant propeller revolutions",
              length_m=KVLCC2_LENGTH_M, beam_m=KVLCC2_BEAM_M, draft_m=KVLCC2_DRAFT_M,
              mass_t=1.025 * KVLCC2_VOLUME_M3, nominal_speed_m_s=KVLCC2_SERVICE_SPEED_M_S,
              source="Yasukawa & Yoshimura (2015), J. Mar. Sci. Technol. 20:37-52, Tables 1-3",
              max_rudder_deg=35.0, max_rudder_rate_deg_s=2.34, factory=_kvlcc2,
              heading_bandwidth_rad_s=0.02),
)
"""The built-in ships of the registry, in the order ``seapilot ships`` lists them."""

SHIPS: dict[str, ShipEntry] = {e.name: e for e in REGISTRY_ENTRIES}
"""The built-in ships, by name (every ship, a user's too: :func:`seapilot.registry.entries`)."""

SHIP_NAMES = tuple(SHIPS)
"""The built-in ship names (every name ``[vessel] model`` accepts:
``seapilot.registry.names("ship")``)."""
