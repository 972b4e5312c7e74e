"""The ship library: every ship seapilot knows, its particulars, source, steering and models.

``seapilot ships`` lists :data:`SHIPS`; a scenario selects one with ``[vessel] model``.
Each :class:`ShipEntry` gives the ship's particulars as its source gives them (``None``
where the source gives none), the source, the steering-machine limits of that source, a
plant factory and the autopilot design model:

* ``naval_vessel`` and ``naval_vessel_4dof``: the paper's 51.5 m naval vessel on the 1-DOF
  model of eq. (6) (:class:`~seapilot.models.vessel.YawModel`) and the 4-DOF model
  (:class:`~seapilot.models.fourdof.FourDofModel`), designed on the paper's eq. (6)
  coefficients, as before the library existed;
* ``mariner``, ``container``, ``tanker``: the MSS ships (:mod:`~seapilot.ships.plant`),
  designed on :func:`~seapilot.ships.design.design_model` of their own linearisation.

The steering machines of the MSS ships are MSS's rudder: ``delta_dot = delta_c - delta``
(a 1 s servo) limited in rate, with the command limited in angle, no dead band.

Examples
--------
>>> ship("mariner").max_rudder_deg, ship("mariner").max_rudder_rate_deg_s
(40.0, 5.0)
>>> ship("ferry")
Traceback (most recent call last):
...
seapilot.errors.ConfigError: vessel.model: unknown ship 'ferry'; known: naval_vessel, naval_vessel_4dof, mariner, container, tanker
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache

from ..errors import ConfigError
from ..models.fourdof import FourDofModel
from ..models.steering import SteeringMachine
from ..models.vessel import NAVAL_VESSEL, YawCoefficients, YawModel
from ..units import knots_to_m_s
from .container import CONTAINER_LENGTH_M, CONTAINER_SERVICE_SPEED_M_S
from .design import DesignModel, design_model
from .mariner import MARINER_LENGTH_M, MARINER_NOMINAL_SPEED_M_S
from .plant import container_plant, mariner_plant, tanker_plant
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
        Speed of the plant's initial state and of the design model, m/s.
    source : str
        Where the model comes from.
    max_rudder_deg, max_rudder_rate_deg_s : float
        Steering-machine limits of the source.
    steering_time_constant_s, steering_dead_band_deg : float
        The servo's time constant and dead band.
    factory : callable
        Builds the plant.
    own_coefficients : bool
        True when the plant carries its own eq. (6) design coefficients (the naval vessel:
        the paper's); False when they are derived from the linearisation.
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
    own_coefficients: bool = False

    def plant(self):
        """A new plant of this ship at its nominal condition."""
        return self.factory()

    def steering_machine(self) -> SteeringMachine:
        """The steering machine with the source's limits."""
        return SteeringMachine.from_degrees(self.max_rudder_deg, self.max_rudder_rate_deg_s,
                                            self.steering_dead_band_deg,
                                            self.steering_time_constant_s)

    def design(self) -> DesignModel:
        """The design model derived from the plant's linearisation and steady turns."""
        return _design(self.name)

    def coefficients(self) -> YawCoefficients:
        """The eq. (6) coefficients the controllers are designed on."""
        if self.own_coefficients:
            return self.plant().coefficients
        return self.design().coefficients


_KN15 = knots_to_m_s(15.0)
_NAVAL = ("Perez & Blanke (2002), Blanke & Christensen (1993); Liu (2019); MSS navalvessel.m")

SHIPS: dict[str, ShipEntry] = {e.name: e for e in (
    ShipEntry("naval_vessel", "51.5 m naval patrol vessel, the paper's", "1-DOF yaw (eq. 6)",
              NAVAL_VESSEL.lpp_m, NAVAL_VESSEL.beam_m, NAVAL_VESSEL.draft_m,
              NAVAL_VESSEL.mass_kg / 1e3, _KN15, _NAVAL, 25.0, 15.0, 0.8, 0.5,
              YawModel, own_coefficients=True),
    ShipEntry("naval_vessel_4dof", "51.5 m naval patrol vessel, the paper's",
              "4-DOF surge-sway-roll-yaw", NAVAL_VESSEL.lpp_m, NAVAL_VESSEL.beam_m,
              NAVAL_VESSEL.draft_m, NAVAL_VESSEL.mass_kg / 1e3, _KN15, _NAVAL, 25.0, 15.0, 0.8,
              0.5, FourDofModel, own_coefficients=True),
    ShipEntry("mariner", "Mariner-class cargo ship", "3-DOF surge-sway-yaw",
              MARINER_LENGTH_M, None, None, 17045.0, MARINER_NOMINAL_SPEED_M_S,
              "Chislett & Strom-Tejsen (1965); MSS CRAFT/SHIP/models/mariner.m",
              40.0, 5.0, 1.0, 0.0, mariner_plant),
    ShipEntry("container", "Son & Nomoto high-speed container ship",
              "4-DOF surge-sway-roll-yaw + shaft", CONTAINER_LENGTH_M, 25.4, 8.5, 21750.0,
              CONTAINER_SERVICE_SPEED_M_S,
              "Son & Nomoto (1982); MSS CRAFT/SHIP/models/container.m", 10.0, 5.0, 1.0, 0.0,
              container_plant),
    ShipEntry("tanker", "Esso Bernicia 190,000 dwt tanker (MSS: 'Esso Osaka')",
              "3-DOF surge-sway-yaw + shaft, water depth", TANKER_LENGTH_M, 47.17,
              TANKER_DRAFT_M, TANKER_MASS_KG / 1e3, 8.23,
              "Van Berlekom & Goddard (1972); MSS CRAFT/SHIP/models/tanker.m", 10.0, 2.33, 1.0,
              0.0, tanker_plant),
)}
"""Every ship, by name."""

SHIP_NAMES = tuple(SHIPS)
"""The names ``[vessel] model`` accepts."""


def ship(name: str) -> ShipEntry:
    """The library entry ``name``; an unknown name raises ``ConfigError`` listing the known."""
    try:
        return SHIPS[name]
    except (KeyError, TypeError):
        raise ConfigError("vessel.model", f"unknown ship {name!r}; known: "
                                          f"{', '.join(SHIP_NAMES)}") from None


@cache
def _design(name: str) -> DesignModel:
    entry = SHIPS[name]
    return design_model(entry.plant(), math.radians(entry.max_rudder_deg))
