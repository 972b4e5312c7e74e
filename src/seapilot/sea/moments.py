"""The sea's components as a scenario builds them: the wave-moment entries, the kinds of
``[sea] disturbance``, the wave spectrum, wind and current.

Each wave-moment model is a registry entry (:class:`seapilot.registry.ComponentEntry`, kind
``sea.moment``, ``[sea] moment``): it builds the yaw moment of an irregular sea from the
validated scenario, the sea's wave spectrum and the wave heading, says which keys of
``[sea]`` it reads and which plant kinds it fits (its physics rule: the RAO and the
Froude-Krylov box are the naval vessel's hull, not a library ship's).  The 4-DOF plant's
sway, roll and yaw excitation comes from the RAOs too; the 4-DOF plant kind builds it
(:data:`seapilot.ships.library.PLANT_KINDS`).

The other components of ``[sea]``, ``[wind]`` and ``[current]`` are
:class:`~seapilot.registry.Recipe` declarations: where each parameter comes from, so that
a component's own error names the scenario key.

Examples
--------
>>> [e.name for e in REGISTRY_ENTRIES]
['rao', 'wave_shaped', 'froude_krylov']
>>> list(DISTURBANCES), DISTURBANCES["sinusoidal"].reads
(['irregular', 'constant', 'sinusoidal', 'none'], ('moment_Nm', 'frequency_rad_s'))
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

from .. import registry
from ..errors import ConfigError
from ..registry import ComponentEntry, Recipe, Source, from_key
from ..units import knots_to_m_s
from .current import UniformCurrent
from .froudekrylov import FroudeKrylovRao
from .hydro import read_rao_table
from .waves import (
    ConstantMoment,
    NoDisturbance,
    RaoWaveMoment,
    SinusoidalMoment,
    WaveShapedMoment,
    WaveSpectrum,
    encounter_frequency,
    naval_vessel_yaw_rao,
)
from .wind import WindField, WindParticulars

__all__ = ["REGISTRY_ENTRIES", "SeaDisturbance", "DISTURBANCES", "SPEED", "SPECTRUM", "WIND",
           "CURRENT", "check_fits"]

SPEED = from_key("vessel.speed_kn", knots_to_m_s, names=("shaft_speed_rpm", "U0"))
"""The ship's speed, m/s, from ``vessel.speed_kn`` (a ship's plant may take it as its shaft
speed or its ``U0``)."""

SPECTRUM = Recipe(section="sea", factory=WaveSpectrum, parameters={
    "kind": from_key("sea.spectrum", names=("period",)), "hs_m": from_key("sea.hs_m"),
    "period_s": from_key("sea.period_s"), "gamma": from_key("sea.gamma")})
"""The wave spectrum of ``[sea]`` (its kind says which period ``period_s`` is)."""

_REALISED = {"speed_m_s": SPEED, "n_components": from_key("sea.n_components"),
             "synthesis": from_key("sea.synthesis")}
# What every irregular sea's realisation reads besides its spectrum and heading.

_RAO_MOMENT = Recipe(section="sea", factory=RaoWaveMoment, parameters=_REALISED)
_WAVE_SHAPED = Recipe(section="sea", factory=WaveShapedMoment, parameters={
    **_REALISED, "rms_moment_Nm": from_key("sea.rms_moment_Nm")})


def _box(**particulars) -> FroudeKrylovRao:
    """The particulars' box, scaled by its C_b (:meth:`FroudeKrylovRao.for_vessel`)."""
    return FroudeKrylovRao.for_vessel(SimpleNamespace(**particulars))


_FROUDE_KRYLOV_BOX = Recipe(section="particulars", factory=_box, parameters={
    "lpp_m": from_key("particulars.lpp_m", names=("length_m",)),
    "beam_m": from_key("particulars.beam_m"), "draft_m": from_key("particulars.draft_m"),
    "displacement_m3": from_key("particulars.displacement_m3", names=("block_coefficient",)),
    "rho_kg_m3": from_key("particulars.rho_kg_m3")})


def _rao(scenario, spectrum: WaveSpectrum, heading_rad: float) -> RaoWaveMoment:
    """The yaw RAO of ``sea.rao_file``, else the naval vessel's, at encounter frequency."""
    sea = scenario.sea
    if sea.rao_file:
        rao = read_rao_table(sea.rao_file, "yaw")
    elif scenario.particulars.hull_changed():
        raise ConfigError("sea.moment", "rao is the naval vessel's hull; with other "
                                        "particulars give sea.rao_file (seapilot hydro) "
                                        "or use froude_krylov or wave_shaped")
    else:
        rao = naval_vessel_yaw_rao()
    return _RAO_MOMENT.build(scenario, spectrum=spectrum, heading_rad=heading_rad, rao=rao)


def _wave_shaped(scenario, spectrum: WaveSpectrum, heading_rad: float) -> WaveShapedMoment:
    """The spectrum's shape scaled to ``sea.rms_moment_Nm``."""
    return _WAVE_SHAPED.build(scenario, spectrum=spectrum, heading_rad=heading_rad)


def _froude_krylov(scenario, spectrum: WaveSpectrum, heading_rad: float) -> RaoWaveMoment:
    """The incident-wave pressure on the particulars' box, scaled by its C_b."""
    return _RAO_MOMENT.build(scenario, spectrum=spectrum, heading_rad=heading_rad,
                             rao=_FROUDE_KRYLOV_BOX.build(scenario))


REGISTRY_ENTRIES = (
    ComponentEntry(kind="sea.moment", name="rao", factory=_rao, reads=("rao_file",),
                   plants=("yaw1dof", "fourdof")),
    ComponentEntry(kind="sea.moment", name="wave_shaped", factory=_wave_shaped,
                   reads=("rms_moment_Nm",), plants=("yaw1dof", "own")),
    ComponentEntry(kind="sea.moment", name="froude_krylov", factory=_froude_krylov),
)
"""The built-in wave-moment models: ``rao`` fits the naval vessel's 1-DOF and 4-DOF plants
(any hull with ``sea.rao_file``), ``wave_shaped`` any ship, ``froude_krylov`` the 1-DOF
plant on any particulars."""


def check_fits(moment: ComponentEntry, plant_kind: str, model: str) -> None:
    """Refuse a wave moment that does not fit the plant (:attr:`ComponentEntry.plants`).

    Parameters
    ----------
    moment : ComponentEntry
        The ``sea.moment`` entry.
    plant_kind : str
        The scenario's plant kind (``own``, ``yaw1dof``, ``fourdof``).
    model : str
        ``vessel.model``, for the message.

    Raises
    ------
    ConfigError
        On ``sea.moment``, naming the moments that fit.
    """
    if plant_kind in moment.plants:
        return
    built_in = registry.entries("sea.moment")
    fits = " or ".join(e.name for e in built_in if plant_kind in e.plants)
    if plant_kind == "fourdof":
        # A wave-shaped moment has no sway or roll counterpart; waves without roll
        # excitation on a rolling ship would be a silently different sea.
        raise ConfigError("sea.moment", f"must be {fits} with vessel.plant = fourdof (sway, "
                                        f"roll and yaw from the RAOs), got {moment.name!r}")
    hulls = " and ".join(e.name for e in built_in
                         if plant_kind not in e.plants and e.origin == "seapilot")
    raise ConfigError("sea.moment", f"must be {fits} with vessel.model = {model} (the "
                                    f"{hulls} moments are the naval vessel's hull), got "
                                    f"{moment.name!r}")


@dataclass(frozen=True, kw_only=True)
class SeaDisturbance:
    """One kind of ``[sea] disturbance``: what it builds and which ``[sea]`` keys it reads.

    Attributes
    ----------
    name : str
        The value of ``sea.disturbance``.
    build : callable
        ``build(scenario, waves)`` gives the disturbance; ``waves`` is the plant kind's
        own irregular-sea excitation ``waves(scenario, spectrum, heading_rad)`` (the 4-DOF
        plant's), or None for the wave-moment entry's.
    reads : tuple of str
        The ``[sea]`` keys that act with it (besides ``disturbance``; the wave-moment
        entry's own keys act too, :attr:`ComponentEntry.reads`).
    wave_frequency : callable or None
        ``wave_frequency(scenario)``: its dominant frequency, rad/s, for the wave filter;
        None for a sea without waves.
    """

    name: str
    build: Callable[[Any, Any], Any]
    reads: tuple[str, ...] = ()
    wave_frequency: Callable[[Any], float] | None = None


def _irregular(scenario, waves=None):
    """The irregular sea: the wave-moment entry's (or the plant's own) excitation."""
    sea = scenario.sea
    moment = registry.lookup("sea.moment", sea.moment)
    check_fits(moment, scenario.vessel.plant_kind, scenario.vessel.model)
    if sea.rao_file and "rao_file" not in moment.reads:
        readers = " or ".join(e.name for e in registry.entries("sea.moment")
                              if "rao_file" in e.reads)
        raise ConfigError("sea.rao_file", f"applies with moment = {readers} only (the table "
                                          f"is the hull's RAO), got moment = {sea.moment!r}")
    heading = math.radians(sea.heading_deg)
    return (waves or moment.factory)(scenario, SPECTRUM.build(scenario), heading)


def _peak_encounter_frequency(scenario) -> float:
    """The encounter frequency of the spectral peak, rad/s (too low: an error)."""
    sea = scenario.sea
    w0 = SPECTRUM.build(scenario).peak_frequency_rad_s
    we = abs(float(encounter_frequency(w0, scenario.vessel.speed_m_s,
                                       math.radians(sea.heading_deg))))
    if we < 0.05:
        raise ConfigError("sensors.wave_frequency_rad_s",
                          f"must be given (> 0): the encounter frequency of the "
                          f"spectral peak is {we:.3f} rad/s, too low for a wave filter")
    return we


_CONSTANT = Recipe(section="sea", factory=ConstantMoment,
                   parameters={"moment_Nm": from_key("sea.moment_Nm")})
_SINUSOIDAL = Recipe(section="sea", factory=SinusoidalMoment, parameters={
    "amplitude_Nm": from_key("sea.moment_Nm"),
    "frequency_rad_s": from_key("sea.frequency_rad_s")})

DISTURBANCES = {d.name: d for d in (
    SeaDisturbance(name="irregular", build=_irregular,
                   reads=("moment", "spectrum", "hs_m", "period_s", "gamma", "heading_deg",
                          "n_components", "synthesis"),
                   wave_frequency=_peak_encounter_frequency),
    SeaDisturbance(name="constant", build=lambda scenario, waves=None: _CONSTANT.build(scenario),
                   reads=("moment_Nm",)),
    SeaDisturbance(name="sinusoidal",
                   build=lambda scenario, waves=None: _SINUSOIDAL.build(scenario),
                   reads=("moment_Nm", "frequency_rad_s"),
                   wave_frequency=lambda scenario: scenario.sea.frequency_rad_s),
    SeaDisturbance(name="none", build=lambda scenario, waves=None: NoDisturbance()),
)}
"""The kinds of ``[sea] disturbance``, by name, in the order the schema lists them.
Constant and sinusoidal moments act in yaw only on either plant."""

CURRENT = Recipe(section="current", factory=UniformCurrent, parameters={
    "speed_m_s": from_key("current.speed_m_s"),
    "towards_rad": from_key("current.direction_deg", math.radians)})
"""The uniform current of ``[current]``."""


def _wind_particulars(scenario) -> WindParticulars:
    w = scenario.wind
    return WindParticulars(**{k: getattr(w, k) for k in w.PARTICULARS})


WIND = Recipe(section="wind", factory=WindField, parameters={
    "speed_m_s": from_key("wind.speed_m_s"),
    "from_rad": from_key("wind.direction_deg", math.radians),
    "model": from_key("wind.model"), "gusts": from_key("wind.gusts"),
    "particulars": Source("wind", _wind_particulars),
    "beam_m": from_key("particulars.beam_m"), "n_components": from_key("wind.n_components")})
"""The wind field of ``[wind]``; its beam is the particulars' (``particulars.beam_m``).
An error in one of the wind particulars is on its ``[wind]`` key of the same name."""
