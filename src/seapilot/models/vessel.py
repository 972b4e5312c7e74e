"""The vessel: particulars and the nonlinear 1-DOF yaw model, paper eqs. (1)-(6).

The default vessel is the 51.5 m naval patrol vessel of Blanke & Christensen (1993) as
modelled by Perez & Blanke (2002), with the hydrodynamic derivatives published with Fossen's
Marine Systems Simulator.  The coefficients ``a1..a4`` of eq. (6) are derived from the
particulars for any speed by :func:`yaw_coefficients`; nothing downstream hard-codes them.

Sign convention: a positive rudder angle gives a negative yaw moment (``a3 < 0``), eq. (4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..bounds import Range, check_ranges
from ..errors import ParameterError
from ..kernels import PlantKernel, StateLayout
from ..units import knots_to_m_s

__all__ = ["VesselParticulars", "NAVAL_VESSEL", "YawCoefficients",
           "yaw_coefficients", "yaw_acceleration", "rudder_moment", "hydrodynamic_moment",
           "YawModel"]

_POSITIVE = dict(low=0.0, low_open=True)
PARTICULARS_RANGES = {
    "lpp_m": Range(**_POSITIVE, unit="m"),
    "beam_m": Range(**_POSITIVE, unit="m"),
    "draft_m": Range(**_POSITIVE, unit="m"),
    "displacement_m3": Range(**_POSITIVE, unit="m^3"),
    "rho_kg_m3": Range(**_POSITIVE, unit="kg/m^3"),
    "izz_kg_m2": Range(**_POSITIVE, unit="kg m^2"),
    "xg_m": Range(unit="m"),
    "n_rdot_kg_m2": Range(high=0.0, unit="kg m^2"),
    "n_ur_kg_m2_s": Range(high=0.0, high_open=True, unit="kg m^2/s"),
    "n_rr_kg_m2": Range(high=0.0, unit="kg m^2"),
    "rudder_lever_m": Range(**_POSITIVE, unit="m"),
    "rudder_area_m2": Range(**_POSITIVE, unit="m^2"),
    "rudder_count": Range(1.0, 64.0),
    "lift_slope_per_deg": Range(**_POSITIVE, unit="1/deg"),
}
"""Physical ranges of the :class:`VesselParticulars` fields, in their units."""


@dataclass(frozen=True)
class VesselParticulars:
    """Particulars and yaw hydrodynamic derivatives of a vessel (SI units).

    Parameters
    ----------
    lpp_m, beam_m, draft_m : float
        Length between perpendiculars, beam and draft.
    displacement_m3 : float
        Displaced volume; the mass is ``rho * displacement_m3``.
    rho_kg_m3 : float
        Water density.
    izz_kg_m2 : float
        Rigid-body yaw moment of inertia.
    xg_m : float
        Longitudinal position of the centre of gravity in body axes (positive forward).
    n_rdot_kg_m2 : float
        Added yaw inertia derivative ``N_rdot`` (negative).
    n_ur_kg_m2_s : float
        Linear yaw damping ``N_|U|r`` multiplying ``|U| r``.
    n_rr_kg_m2 : float
        Quadratic yaw damping ``N_r|r|`` multiplying ``r |r|``.
    rudder_lever_m : float
        Distance from the centre of gravity to the rudder stock (the paper's LCG).
    rudder_area_m2 : float
        Area of one rudder.
    rudder_count : int
        Number of rudders acting together.
    lift_slope_per_deg : float
        ``dC_L/d delta`` at zero angle, per degree of rudder angle.

    Each value must be finite and physical (:data:`PARTICULARS_RANGES`): lengths, areas,
    volume, density, inertia and lift slope > 0, the damping derivatives and the added
    inertia <= 0 (``N_|U|r`` < 0), at least one rudder; otherwise
    :class:`~seapilot.errors.ParameterError` names the parameter.  A scenario's
    ``[particulars]`` section is stricter (``docs/scenarios.md``).
    """

    lpp_m: float = 51.5
    beam_m: float = 8.6
    draft_m: float = 2.3
    displacement_m3: float = 357.0
    rho_kg_m3: float = 1025.0
    izz_kg_m2: float = 47.934e6
    xg_m: float = -3.38
    n_rdot_kg_m2: float = -38.7e6
    n_ur_kg_m2_s: float = -4.71e6
    n_rr_kg_m2: float = -202e6
    rudder_lever_m: float = 20.4
    rudder_area_m2: float = 1.5
    rudder_count: int = 2
    lift_slope_per_deg: float = 0.054

    def __post_init__(self) -> None:
        check_ranges(self, PARTICULARS_RANGES)
        if isinstance(self.rudder_count, bool) or not isinstance(self.rudder_count, int):
            raise ParameterError("VesselParticulars", "rudder_count",
                                 f"must be an integer >= 1, got {self.rudder_count!r}", ">= 1")

    @property
    def mass_kg(self) -> float:
        """Displacement mass ``rho * volume``."""
        return self.rho_kg_m3 * self.displacement_m3

    @property
    def lift_slope_per_rad(self) -> float:
        """``dC_L/d delta`` per radian."""
        return self.lift_slope_per_deg * 180.0 / math.pi

    def rudder_derivative(self, speed_m_s: float) -> float:
        """``N_delta`` of eq. (5) for all rudders together, N m per radian (negative)."""
        return (
            -0.5
            * self.rudder_lever_m
            * self.rho_kg_m3
            * self.rudder_area_m2
            * speed_m_s**2
            * self.lift_slope_per_rad
            * self.rudder_count
        )


NAVAL_VESSEL = VesselParticulars()
"""The paper's vessel (Table 1 and docs/model.md section 1)."""


@dataclass(frozen=True)
class YawCoefficients:
    """Coefficients of the yaw model ``r_dot = a1 r + a2 r|r| + a3 delta + a4 d``, eq. (6).

    Attributes
    ----------
    a1 : float
        Linear damping, 1/s.
    a2 : float
        Quadratic damping, 1/rad.
    a3 : float
        Rudder effectiveness, 1/s^2 per rad of rudder (negative).
    a4 : float
        Inverse total yaw inertia, 1/(kg m^2).
    """

    a1: float
    a2: float
    a3: float
    a4: float


def yaw_coefficients(vessel: VesselParticulars, speed_m_s: float) -> YawCoefficients:
    """Derive the eq. (6) coefficients from the particulars at a forward speed.

    The paper prints ``a1`` with a stray factor ``r``; the dimensionally right form
    ``a1 = (N_|U|r |U| - m x_G U) / (I_zz - N_rdot)`` is used.

    Parameters
    ----------
    vessel : VesselParticulars
        The vessel.
    speed_m_s : float
        Forward speed ``U`` in m/s.

    Returns
    -------
    YawCoefficients

    Examples
    --------
    >>> c = yaw_coefficients(NAVAL_VESSEL, knots_to_m_s(15.0))
    >>> round(c.a1, 4), round(c.a3, 5)
    (-0.3094, -0.0667)
    """
    inertia = vessel.izz_kg_m2 - vessel.n_rdot_kg_m2
    a1 = (vessel.n_ur_kg_m2_s * abs(speed_m_s) - vessel.mass_kg * vessel.xg_m * speed_m_s) / inertia
    a2 = vessel.n_rr_kg_m2 / inertia
    a3 = vessel.rudder_derivative(speed_m_s) / inertia
    a4 = 1.0 / inertia
    return YawCoefficients(a1=a1, a2=a2, a3=a3, a4=a4)


def yaw_acceleration(r, delta, d, a1, a2, a3, a4):
    """Yaw acceleration of eq. (6): ``a1 r + a2 r|r| + a3 delta + a4 d``.

    Works on floats and on NumPy arrays (one entry per run), and compiles unchanged with
    numba; the single-run and batch engines both call it.
    """
    return a1 * r + a2 * r * np.abs(r) + a3 * delta + a4 * d


def rudder_moment(delta, n_delta):
    """Rudder yaw moment ``N_delta * delta`` (eq. 4 for all rudders), N m."""
    return n_delta * delta


def hydrodynamic_moment(r, speed_m_s, vessel: VesselParticulars):
    """Damping part of eq. (3), ``N_|U|r |U| r + N_r|r| r|r|``, N m (paper Fig. 8).

    The added-inertia term ``N_rdot r_dot`` of eq. (3) is left out: the paper says the
    hydrodynamic moment of Fig. 8 "is determined by the yaw rate".
    """
    return vessel.n_ur_kg_m2_s * abs(speed_m_s) * r + vessel.n_rr_kg_m2 * r * np.abs(r)


class YawParameters(NamedTuple):
    """The eq. (6) coefficients as :func:`yaw_plant_derivative` reads them."""

    a1: float
    a2: float
    a3: float
    a4: float


def yaw_plant_derivative(x, delta, loads, p, out):
    """``[r_dot, psi_dot]`` of :class:`YawModel` into ``out`` (its kernel; loads ``[X, Y, K,
    N]``, of which the yaw moment ``N`` acts)."""
    out[0] = yaw_acceleration(x[0], delta, loads[3], p.a1, p.a2, p.a3, p.a4)
    out[1] = x[0]


YAW_LAYOUT = StateLayout(n_states=2, yaw_rate=0, yaw=1)
"""State rows of :class:`YawModel`: ``[r, psi]``."""


@dataclass(frozen=True)
class YawModel:
    """The 1-DOF nonlinear yaw plant of eq. (6) at a constant forward speed.

    State ``x = [r, psi]`` (rad/s, rad).  This is the plant the engine integrates; the
    controllers use the same :class:`YawCoefficients` as their design model.

    Parameters
    ----------
    vessel : VesselParticulars
        The vessel.
    speed_m_s : float
        Forward speed ``U``.
    """

    vessel: VesselParticulars = NAVAL_VESSEL
    speed_m_s: float = knots_to_m_s(15.0)

    name = "yaw1dof"
    state_names = ("yaw_rate_rad_s", "yaw_rad")
    signals = ()
    n_excitation = 1

    def __post_init__(self) -> None:
        # Derived once: the engine calls derivative() four times a step.
        object.__setattr__(self, "_coefficients", yaw_coefficients(self.vessel, self.speed_m_s))

    @property
    def coefficients(self) -> YawCoefficients:
        """The eq. (6) coefficients at this speed (also the controllers' design model)."""
        return self._coefficients

    def initial_state(self, n_runs: int) -> np.ndarray:
        """``x(0) = 0``, shape ``(2, n_runs)``."""
        return np.zeros((2, n_runs))

    def derivative(self, x, delta, d):
        """``[r_dot, psi_dot]`` for rudder ``delta`` and wave moment ``d``."""
        c = self._coefficients
        r = x[0]
        return np.stack([yaw_acceleration(r, delta, d, c.a1, c.a2, c.a3, c.a4), r])

    def kernel_spec(self) -> PlantKernel:
        """The compiled form (:mod:`seapilot.kernels`)."""
        c = self._coefficients
        return PlantKernel(yaw_plant_derivative, YawParameters(c.a1, c.a2, c.a3, c.a4),
                           YAW_LAYOUT, (0.0, 0.0), float(self.speed_m_s))

    def parameters(self) -> dict[str, float]:
        """Speed and the eq. (6) coefficients."""
        c = self._coefficients
        return {"speed_m_s": self.speed_m_s, "a1": c.a1, "a2": c.a2, "a3": c.a3, "a4": c.a4}

    def record(self, x) -> dict:
        """No signal beyond the yaw rate and heading every run records."""
        return {}

    def velocity(self, x):
        """Body velocities ``(u, v)``: the constant speed ahead, no sway."""
        return np.full(np.shape(x[0]), float(self.speed_m_s)), np.zeros(np.shape(x[0]))

    @staticmethod
    def yaw_rate(x):
        """Yaw rate ``r`` from the state."""
        return x[0]

    @staticmethod
    def heading(x):
        """Heading ``psi`` from the state."""
        return x[1]
