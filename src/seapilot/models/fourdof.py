"""The 4-DOF (surge, sway, roll, yaw) nonlinear manoeuvring model of the naval vessel.

This is the model of Blanke & Christensen (1993) as adapted by Perez & Blanke (2002) for the
51.5 m naval patrol vessel and published with Fossen's Marine Systems Simulator (MSS,
``navalvessel``); the paper's 1-DOF yaw model (:class:`~seapilot.models.vessel.YawModel`) is its
reduction to yaw alone.  docs/model.md section 9 gives the equations and the coefficients; all
coefficients live in :class:`FourDofCoefficients`, and the yaw values shared with the 1-DOF
model (mass, ``x_G``, ``I_zz``, ``N_rdot``, ``N_|u|r``, ``N_r|r|``) and the rudder particulars
are taken from :class:`~seapilot.models.vessel.VesselParticulars`, so there is one source for each.

State ``x = [u, v, p, r, phi, psi]`` (m/s, m/s, rad/s, rad/s, rad, rad), shape
``(6, n_runs)``; generalised forces ``tau = [X, Y, K, N]``::

    M nu_dot = tau_hydro + tau_rigid_body + tau_rudders + tau_thrust + tau_waves
    phi_dot = p,  psi_dot = r            (roll-yaw kinematic coupling neglected)

Readings and decisions (see also ``docs/fourdof.md``):

* **N_bauv.**  The coefficient's name says ``b|u v|`` (as the ``Y_bauv`` and ``K_bauv`` terms
  of the same model), the published MSS code writes ``b|u b|``.  The name is used by default
  (``n_bauv_reading="b|uv|"``): the naming scheme of the model is systematic, the sway and
  roll rows carry the same ``b|uv|`` term with the same subscript, whereas ``b|u b|`` would be
  a yaw moment quadratic in heel without any sway, a pattern no other term of the model has.
  ``n_bauv_reading="b|ub|"`` reproduces the published code (the difference is small: 13 kN m
  at 15 kn and 5 deg heel).
* **Rudder inflow.**  The inflow speed of both rudders is the surge speed ``u`` (no wake, no
  propeller slipstream).  The effective angle of attack is by default the rudder angle
  itself, as in the 1-DOF model's ``N_delta delta``: the hull derivatives were identified on
  the ship with its rudders, so adding the rudders' own flow-angle damping would count it
  twice.  ``rudder_flow_angle=True`` subtracts the local flow angle
  ``atan2(v - LCG r - z_R p, u)`` for studies that want it.  The stall limit always applies
  to the effective angle.
* **Thrust.**  A constant thrust equal to the resistance at the design speed on a straight
  course, ``T = -X_|u|u u0|u0| + D_rudders(0, u0)`` (116.7 kN hull + 0.6 kN rudder drag), so
  the ship holds 15 kn exactly on a straight course and loses speed in turns and waves.
* **Wave excitation.**  ``d`` is either the yaw moment alone (shape ``(n_runs,)``, as the
  1-DOF disturbances produce) or the sway force, roll moment and yaw moment stacked as
  ``(3, n_runs)`` (as :class:`FourDofWaveForces` produces).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import NamedTuple

import numpy as np
from numba.extending import register_jitable

from ..errors import ConfigError, ParameterError
from ..fastmath import clip
from ..kernels import PlantKernel, StateLayout
from ..protocols import Signal
from ..sea.waves import (
    GRAVITY_M_S2,
    RaoTable,
    WaveSpectrum,
    check_wave_parameters,
    wave_loads,
)
from ..units import knots_to_m_s
from .vessel import (
    NAVAL_VESSEL,
    VesselParticulars,
    YawCoefficients,
    yaw_coefficients,
)

__all__ = ["N_BAUV_READINGS", "REGRESSORS", "FORCE_PATTERN", "hull_regressors", "rudder_lift_drag",
           "generalised_forces", "fourdof_accelerations", "FourDofCoefficients",
           "NAVAL_VESSEL_4DOF", "RudderForces", "FourDofModel", "FORCE_RAO_DOFS",
           "naval_vessel_force_rao", "FourDofWaveSeries", "FourDofWaveForces"]

N_BAUV_READINGS = ("b|uv|", "b|ub|")
"""Readings of the ``N_bauv`` term: the coefficient's name, or the published MSS code."""

REGRESSORS = ("u|u|", "vr", "rr", "pr", "|u|v", "ur", "v|v|", "v|r|", "r|v|", "b|uv|", "b|ur|",
              "buu", "|u|p", "p|p|", "p", "bbb", "b", "|u|r", "r|r|", "bu|r|", "bu|u|", "b|u||b|")
"""Products of the state the hull forces are linear in (``b`` is the roll angle ``phi``).

:attr:`FourDofModel.force_matrix` holds the coefficient of each in X, Y, K and N; the
forces are one matrix product, which is what makes the model fast on batches of runs.
"""

FORCE_PATTERN = ((0, 1, 2, 3),
                 (4, 5, 6, 7, 8, 9, 10, 11),
                 (4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16),
                 (4, 5, 8, 9, 17, 18, 19, 20, 21))
"""Columns of :data:`REGRESSORS` that may be non-zero in each row (X, Y, K, N) of the force
matrix: 34 of the 88 entries (the N row holds one of ``b|uv|`` and ``b|u||b|``, after
``n_bauv_reading``).  :func:`generalised_forces` sums these and only these, in increasing
column order, which is the dense product's sum less its exact zeros (the same bits for a
finite state); :meth:`FourDofModel._build_force_matrix` refuses a coefficient outside it.
"""


@register_jitable
def hull_regressors(u, v, p, r, b):
    """The :data:`REGRESSORS` of a state, a tuple of 22 (floats or arrays; compiles)."""
    au, av, ar = np.abs(u), np.abs(v), np.abs(r)
    bu, bau = b * u, b * au
    return (u * au, v * r, r * r, p * r, au * v, u * r, v * av, v * ar, r * av, bau * av,
            bau * ar, bu * u, au * p, p * np.abs(p), p, b * b * b, b, au * r, r * ar, bu * ar,
            bu * au, bau * np.abs(b))


@register_jitable
def rudder_lift_drag(u, v, p, r, delta, flow_angle, lever_m, depth_m, stall_rad,
                     pressure_area_per_u2, lift_slope_per_rad, cd0, induced_drag_factor):
    """Lift, drag and effective angle of attack of all rudders together (compiles)."""
    alpha = delta
    if flow_angle:
        alpha = alpha - np.arctan2(v - lever_m * r - depth_m * p, u)
    alpha = clip(alpha, -stall_rad, stall_rad)
    pressure_area = pressure_area_per_u2 * u * u
    lift_coefficient = lift_slope_per_rad * alpha
    lift = pressure_area * lift_coefficient
    drag = pressure_area * (cd0 + induced_drag_factor * lift_coefficient * lift_coefficient)
    return lift, drag, alpha


@register_jitable
def generalised_forces(u, v, p, r, b, delta, d_y, d_k, d_n, force_matrix, thrust_n, flow_angle,
                       lever_m, depth_m, stall_rad, pressure_area_per_u2, lift_slope_per_rad,
                       cd0, induced_drag_factor):
    """``[X, Y, K, N]`` on the hull: hydrodynamics, rigid body, rudders, thrust, waves.

    One implementation for the numpy reference path (arrays, one entry per run) and the
    compiled engine (floats): the hull forces are linear in :func:`hull_regressors`, with
    the coefficients of :data:`FORCE_PATTERN` only (a dense product would add 54 exact
    zeros).  ``force_matrix`` is read as ``force_matrix[i][j]``: a (4, 22) array or a tuple
    of four tuples of 22 (the compiled lane loop passes it so, as loop-invariant scalars).
    """
    q = hull_regressors(u, v, p, r, b)
    f0, f1, f2, f3 = force_matrix[0], force_matrix[1], force_matrix[2], force_matrix[3]
    # FORCE_PATTERN, written out: the compiler sees every index as a constant.
    x = f0[0] * q[0] + f0[1] * q[1] + f0[2] * q[2] + f0[3] * q[3]
    y = (f1[4] * q[4] + f1[5] * q[5] + f1[6] * q[6] + f1[7] * q[7] + f1[8] * q[8]
         + f1[9] * q[9] + f1[10] * q[10] + f1[11] * q[11])
    k = (f2[4] * q[4] + f2[5] * q[5] + f2[6] * q[6] + f2[7] * q[7] + f2[8] * q[8]
         + f2[9] * q[9] + f2[10] * q[10] + f2[11] * q[11] + f2[12] * q[12] + f2[13] * q[13]
         + f2[14] * q[14] + f2[15] * q[15] + f2[16] * q[16])
    n = (f3[4] * q[4] + f3[5] * q[5] + f3[8] * q[8] + f3[9] * q[9] + f3[17] * q[17]
         + f3[18] * q[18] + f3[19] * q[19] + f3[20] * q[20] + f3[21] * q[21])
    lift, drag, _ = rudder_lift_drag(u, v, p, r, delta, flow_angle, lever_m, depth_m,
                                     stall_rad, pressure_area_per_u2, lift_slope_per_rad, cd0,
                                     induced_drag_factor)
    return (x + (thrust_n - drag), y + lift + d_y, k - depth_m * lift + d_k,
            n - lever_m * lift + d_n)


def fourdof_accelerations(u, v, p, r, b, delta, d_y, d_k, d_n, force_matrix, mass_inverse,
                          thrust_n, flow_angle, lever_m, depth_m, stall_rad,
                          pressure_area_per_u2, lift_slope_per_rad, cd0, induced_drag_factor):
    """``(u_dot, v_dot, p_dot, r_dot)`` from ``M nu_dot = tau`` (floats or arrays; compiles).

    Surge is decoupled in the mass matrix (its first row and column are zero off the
    diagonal, so are the inverse's: :meth:`FourDofModel.__post_init__` checks it), so
    ``u_dot`` is ``x / m_11`` and the others the 3 x 3 block times ``(y, k, n)``.
    ``mass_inverse`` is read as ``mass_inverse[i][j]`` (an array or nested tuples).
    """
    x, y, k, n = generalised_forces(u, v, p, r, b, delta, d_y, d_k, d_n, force_matrix, thrust_n,
                                    flow_angle, lever_m, depth_m, stall_rad,
                                    pressure_area_per_u2, lift_slope_per_rad, cd0,
                                    induced_drag_factor)
    m0, m1, m2, m3 = mass_inverse[0], mass_inverse[1], mass_inverse[2], mass_inverse[3]
    return (m0[0] * x,
            m1[1] * y + m1[2] * k + m1[3] * n,
            m2[1] * y + m2[2] * k + m2[3] * n,
            m3[1] * y + m3[2] * k + m3[3] * n)


class FourDofParameters(NamedTuple):
    """The arguments of :func:`fourdof_accelerations` after the excitation, by name
    (:meth:`FourDofModel.kernel_parameters`)."""

    force_matrix: np.ndarray
    mass_inverse: np.ndarray
    thrust_n: float
    flow_angle: bool
    lever_m: float
    depth_m: float
    stall_rad: float
    pressure_area_per_u2: float
    lift_slope_per_rad: float
    cd0: float
    induced_drag_factor: float


def fourdof_derivative(x, delta, loads, p, out):
    """``[u_dot, v_dot, p_dot, r_dot, phi_dot, psi_dot]`` of :class:`FourDofModel` into
    ``out`` (its kernel; loads ``[X, Y, K, N]``, of which ``Y, K, N`` act)."""
    a0, a1, a2, a3 = fourdof_accelerations(x[0], x[1], x[2], x[3], x[4], delta, loads[1],
                                           loads[2], loads[3], p.force_matrix, p.mass_inverse,
                                           p.thrust_n, p.flow_angle, p.lever_m, p.depth_m,
                                           p.stall_rad, p.pressure_area_per_u2,
                                           p.lift_slope_per_rad, p.cd0, p.induced_drag_factor)
    out[0] = a0
    out[1] = a1
    out[2] = a2
    out[3] = a3
    out[4] = x[2]
    out[5] = x[3]


FOURDOF_LAYOUT = StateLayout(n_states=6, yaw_rate=3, yaw=5, surge=0, sway=1, roll_rate=2,
                             roll=4)
"""State rows of :class:`FourDofModel`: ``[u, v, p, r, phi, psi]``."""


@dataclass(frozen=True)
class FourDofCoefficients:
    """Coefficients of the 4-DOF model that the 1-DOF particulars do not hold (SI units).

    Defaults are the naval vessel of docs/model.md section 9.  Names follow the model:
    ``a`` stands for an absolute value (``y_auv`` multiplies ``|u| v``), ``b`` for the roll
    angle ``phi`` (``k_bbb`` multiplies ``phi^3``).  Mass, ``x_G``, ``I_zz``, ``N_rdot``,
    ``N_|u|r``, ``N_r|r|``, the water density and the rudder area, count, lever and lift slope
    come from :class:`~seapilot.models.vessel.VesselParticulars`.

    Attributes
    ----------
    ixx_kg_m2 : float
        Rigid-body roll inertia ``I_xx``, kg m^2.
    gm_m : float
        Transverse metacentric height ``GM``, m.
    vcg_m : float
        Height of the centre of gravity above the base line, m; ``z_G = -(VCG - T)``.
    x_udot_kg : float
        Surge added mass ``X_udot``, kg.
    x_uau_kg_m : float
        Surge resistance ``X_|u|u`` multiplying ``u|u|``, kg/m.
    x_vr_per_mass : float
        ``X_vr`` as a fraction of the ship's mass (the table's "0.33 m"); ``X_vr`` in kg.
    y_vdot_kg, y_pdot_kg_m, y_rdot_kg_m : float
        Sway added mass and couplings ``Y_vdot`` (kg), ``Y_pdot``, ``Y_rdot`` (kg m).
    y_auv_kg_s, y_ur_kg, y_vav_kg_m, y_var_kg, y_rav_kg, y_bauv_kg_m_rad, y_baur_kg_rad,\
y_buu_kg_m_rad : float
        Sway force derivatives multiplying ``|u| v`` (kg/s), ``u r`` (kg), ``v|v|`` (kg/m),
        ``v|r|`` (kg), ``r|v|`` (kg), ``phi|u v|`` (kg/m), ``phi|u r|`` (kg) and ``phi u^2``
        (kg/m); angles in rad.
    k_vdot_kg_m, k_pdot_kg_m2, k_rdot_kg_m2 : float
        Roll added inertia and couplings ``K_vdot`` (kg m), ``K_pdot``, ``K_rdot`` (kg m^2).
    k_auv_kg_m_s, k_ur_kg_m, k_vav_kg, k_var_kg_m, k_rav_kg_m, k_bauv_kg_rad, k_baur_kg_m_rad,\
k_buu_kg_rad : float
        Roll moment derivatives on the same products as the sway ones (units times m).
    k_aup_kg_m2_s, k_pap_kg_m2, k_p_kg_m2_s : float
        Roll damping on ``|u| p`` (kg m), ``p|p|`` (kg m^2) and ``p`` (kg m^2/s).
    k_bbb_per_weight : float
        ``K_bbb`` as a fraction of the ship's weight ``m g`` (the table's "-0.325 m g"); the
        term ``K_bbb phi^3`` is in N m with a lever of 1 m implied, as in the data set.
    n_vdot_kg_m, n_pdot_kg_m2 : float
        Yaw couplings ``N_vdot`` (kg m) and ``N_pdot`` (kg m^2).
    n_auv_kg_m_s, n_rav_kg_m, n_bauv_kg_rad, n_buar_kg_m_rad, n_buau_kg_rad : float
        Yaw moment derivatives on ``|u| v``, ``r|v|``, the ``N_bauv`` term (see
        ``n_bauv_reading``), ``phi u|r|`` and ``phi u|u|``.
    n_bauv_reading : {"b|uv|", "b|ub|"}
        Product multiplying ``N_bauv``: ``phi |u v|`` (the coefficient's name, default) or
        ``phi |u phi|`` (the published MSS code).
    rudder_span_m : float
        Span of one rudder, m; the roll lever of the rudder force is ``VCG - span/2``.
    rudder_aspect_ratio : float
        Effective aspect ratio of one rudder in the induced-drag term (3: twice the
        geometric ``span^2 / A_R = 1.5`` by the mirror effect of the hull).
    rudder_cd0 : float
        Zero-lift drag coefficient ``C_D0``.
    rudder_span_efficiency : float
        Span efficiency in ``C_L^2 / (e pi AR)`` (0.9).
    rudder_stall_rad : float
        Stall limit on the effective angle of attack, rad (25 deg).
    """

    ixx_kg_m2: float = 2.3763e6
    gm_m: float = 1.1
    vcg_m: float = 3.36
    x_udot_kg: float = -17400.0
    x_uau_kg_m: float = -1960.0
    x_vr_per_mass: float = 0.33
    y_vdot_kg: float = -393000.0
    y_pdot_kg_m: float = -296000.0
    y_rdot_kg_m: float = -1.4e6
    y_auv_kg_s: float = -11800.0
    y_ur_kg: float = 131000.0
    y_vav_kg_m: float = -3700.0
    y_var_kg: float = -794000.0
    y_rav_kg: float = -182000.0
    y_bauv_kg_m_rad: float = 10800.0
    y_baur_kg_rad: float = 251000.0
    y_buu_kg_m_rad: float = -74.0
    k_vdot_kg_m: float = 296000.0
    k_pdot_kg_m2: float = -774000.0
    k_rdot_kg_m2: float = 0.0
    k_auv_kg_m_s: float = 9260.0
    k_ur_kg_m: float = -102000.0
    k_vav_kg: float = 29300.0
    k_var_kg_m: float = 621000.0
    k_rav_kg_m: float = 142000.0
    k_bauv_kg_rad: float = -8400.0
    k_baur_kg_m_rad: float = -196000.0
    k_buu_kg_rad: float = -1180.0
    k_aup_kg_m2_s: float = -15500.0
    k_pap_kg_m2: float = -416000.0
    k_p_kg_m2_s: float = -500000.0
    k_bbb_per_weight: float = -0.325
    n_vdot_kg_m: float = 538000.0
    n_pdot_kg_m2: float = 0.0
    n_auv_kg_m_s: float = -92000.0
    n_rav_kg_m: float = -15.6e6
    n_bauv_kg_rad: float = -214000.0
    n_buar_kg_m_rad: float = -4.98e6
    n_buau_kg_rad: float = -8000.0
    n_bauv_reading: str = "b|uv|"
    rudder_span_m: float = 1.5
    rudder_aspect_ratio: float = 3.0
    rudder_cd0: float = 0.0065
    rudder_span_efficiency: float = 0.9
    rudder_stall_rad: float = math.radians(25.0)

    def __post_init__(self) -> None:
        if self.n_bauv_reading not in N_BAUV_READINGS:
            raise ConfigError(
                "vessel.n_bauv_reading",
                f"must be one of {', '.join(N_BAUV_READINGS)}, got {self.n_bauv_reading!r}",
            )
        positive = ("ixx_kg_m2", "gm_m", "rudder_span_m", "rudder_aspect_ratio",
                    "rudder_span_efficiency", "rudder_stall_rad")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ParameterError("FourDofCoefficients", name,
                                     f"must be > 0, got {getattr(self, name)!r}", "> 0")


NAVAL_VESSEL_4DOF = FourDofCoefficients()
"""The 4-DOF coefficients of the paper's vessel (docs/model.md section 9)."""


@dataclass(frozen=True)
class RudderForces:
    """Forces of all rudders on the hull, each shaped like the rudder angle.

    Attributes
    ----------
    x_N, y_N, k_Nm, n_Nm : ndarray
        Surge force ``-D``, sway force ``L``, roll moment ``-z_R L`` and yaw moment
        ``-LCG L`` of all rudders together.
    angle_of_attack_rad : ndarray
        Effective angle of attack after the stall limit.
    """

    x_N: np.ndarray
    y_N: np.ndarray
    k_Nm: np.ndarray
    n_Nm: np.ndarray
    angle_of_attack_rad: np.ndarray


@dataclass(frozen=True)
class FourDofModel:
    """The 4-DOF nonlinear plant of the naval vessel, a component of ``engine.simulate_batch``.

    Parameters
    ----------
    vessel : VesselParticulars
        Mass, yaw derivatives and rudder particulars (shared with the 1-DOF model).
    hydro : FourDofCoefficients
        The other coefficients of docs/model.md section 9.
    speed_m_s : float
        Design speed ``u0``: initial surge speed, the speed the thrust holds on a straight
        course, and the speed of the 1-DOF design coefficients.
    rudder_flow_angle : bool
        Subtract the local flow angle at the rudders from the rudder angle (default False,
        see the module docstring).

    Notes
    -----
    The mass matrix is constant; its inverse is computed once.  The hull forces are linear
    in 22 products of the state (:data:`REGRESSORS`), so :meth:`forces` is one product of
    the constant :attr:`force_matrix` with those products, plus rudders, thrust and waves;
    ``derivative`` is vectorised over runs (the last axis): the engine calls it four times
    a step on batches of seeds.
    """

    vessel: VesselParticulars = NAVAL_VESSEL
    hydro: FourDofCoefficients = NAVAL_VESSEL_4DOF
    speed_m_s: float = knots_to_m_s(15.0)
    rudder_flow_angle: bool = False

    name = "fourdof"
    state_names = ("surge_speed_m_s", "sway_speed_m_s", "roll_rate_rad_s", "yaw_rate_rad_s",
                   "roll_rad", "yaw_rad")
    excitation_names = ("sway_force_N", "roll_moment_Nm", "yaw_moment_Nm")
    n_excitation = 3
    signals = (Signal("surge_speed_m_s", "m/s", "surge speed u"),
               Signal("sway_speed_m_s", "m/s", "sway speed v"),
               Signal("roll_rate_rad_s", "rad/s", "roll rate p"),
               Signal("roll_rad", "rad", "roll angle phi"))
    """Plant states recorded besides yaw and yaw rate."""

    def __post_init__(self) -> None:
        if not (self.speed_m_s > 0 and math.isfinite(self.speed_m_s)):
            raise ParameterError("FourDofModel", "speed_m_s",
                                 f"must be > 0 m/s and finite, got {self.speed_m_s!r}", "> 0 m/s")
        # Everything constant is derived once: the engine calls derivative() 4 times a step.
        set_ = object.__setattr__
        set_(self, "_coefficients", yaw_coefficients(self.vessel, self.speed_m_s))
        mass_matrix = self.mass_matrix
        mass_inverse = np.linalg.inv(mass_matrix)
        # fourdof_accelerations skips the surge row's and column's zeros: they must be zeros.
        if np.any(mass_inverse[0, 1:] != 0.0) or np.any(mass_inverse[1:, 0] != 0.0):
            raise ValueError("FourDofModel: the mass matrix couples surge with sway, roll or "
                             "yaw, which fourdof_accelerations does not carry")
        set_(self, "_mass_inverse", mass_inverse)
        set_(self, "_force_matrix", self._build_force_matrix())
        vessel, h = self.vessel, self.hydro
        set_(self, "_pressure_area_per_u2",
             0.5 * vessel.rho_kg_m3 * vessel.rudder_area_m2 * vessel.rudder_count)
        set_(self, "_induced_drag_factor",
             1.0 / (h.rudder_span_efficiency * math.pi * h.rudder_aspect_ratio))
        u0 = self.speed_m_s
        zero_drag = -self.rudder_forces(np.array([[u0], [0.0], [0.0], [0.0]]), np.zeros(1)).x_N
        set_(self, "_thrust", float(-self.hydro.x_uau_kg_m * u0 * abs(u0) + zero_drag[0]))

    # -- derived particulars ------------------------------------------------------------

    @property
    def mass_kg(self) -> float:
        """Ship mass, kg (from the particulars)."""
        return self.vessel.mass_kg

    @property
    def zg_m(self) -> float:
        """Vertical position of the CG in body axes (z down, origin at the waterline), m."""
        return -(self.hydro.vcg_m - self.vessel.draft_m)

    @property
    def rudder_depth_m(self) -> float:
        """Depth of the rudders' centre of pressure below the CG, ``VCG - span/2``, m."""
        return self.hydro.vcg_m - 0.5 * self.hydro.rudder_span_m

    @property
    def restoring_Nm_rad(self) -> float:
        """Linear roll restoring coefficient ``rho g GM displacement``, N m/rad."""
        v = self.vessel
        return v.rho_kg_m3 * GRAVITY_M_S2 * self.hydro.gm_m * v.displacement_m3

    @property
    def mass_matrix(self) -> np.ndarray:
        """Rigid-body plus added mass matrix (rows surge, sway, roll, yaw), shape (4, 4)."""
        h, v = self.hydro, self.vessel
        m, xg, zg = v.mass_kg, v.xg_m, self.zg_m
        return np.array([
            [m - h.x_udot_kg, 0.0, 0.0, 0.0],
            [0.0, m - h.y_vdot_kg, -(m * zg + h.y_pdot_kg_m), m * xg - h.y_rdot_kg_m],
            [0.0, -(m * zg + h.k_vdot_kg_m), h.ixx_kg_m2 - h.k_pdot_kg_m2, -h.k_rdot_kg_m2],
            [0.0, m * xg - h.n_vdot_kg_m, -h.n_pdot_kg_m2, v.izz_kg_m2 - v.n_rdot_kg_m2],
        ])

    def _build_force_matrix(self) -> np.ndarray:
        h, v = self.hydro, self.vessel
        m, xg, zg = v.mass_kg, v.xg_m, self.zg_m
        rows = {
            # Surge: resistance, the X_vr cross-flow term and the rigid-body Coriolis terms.
            0: {"u|u|": h.x_uau_kg_m, "vr": h.x_vr_per_mass * m + m, "rr": m * xg,
                "pr": -m * zg},
            # Sway: hydrodynamics, then the rigid-body -m u r in the "ur" entry.
            1: {"|u|v": h.y_auv_kg_s, "ur": h.y_ur_kg - m, "v|v|": h.y_vav_kg_m,
                "v|r|": h.y_var_kg, "r|v|": h.y_rav_kg, "b|uv|": h.y_bauv_kg_m_rad,
                "b|ur|": h.y_baur_kg_rad, "buu": h.y_buu_kg_m_rad},
            # Roll: as sway, plus damping, restoring (linear and cubic) and m z_G u r.
            2: {"|u|v": h.k_auv_kg_m_s, "ur": h.k_ur_kg_m + m * zg, "v|v|": h.k_vav_kg,
                "v|r|": h.k_var_kg_m, "r|v|": h.k_rav_kg_m, "b|uv|": h.k_bauv_kg_rad,
                "b|ur|": h.k_baur_kg_m_rad, "buu": h.k_buu_kg_rad, "|u|p": h.k_aup_kg_m2_s,
                "p|p|": h.k_pap_kg_m2, "p": h.k_p_kg_m2_s,
                "bbb": h.k_bbb_per_weight * m * GRAVITY_M_S2, "b": -self.restoring_Nm_rad},
            # Yaw: the 1-DOF derivatives N_|u|r, N_r|r| plus the sway and roll couplings.
            3: {"|u|v": h.n_auv_kg_m_s, "|u|r": v.n_ur_kg_m2_s, "r|r|": v.n_rr_kg_m2,
                "r|v|": h.n_rav_kg_m,
                ("b|uv|" if h.n_bauv_reading == "b|uv|" else "b|u||b|"): h.n_bauv_kg_rad,
                "bu|r|": h.n_buar_kg_m_rad, "bu|u|": h.n_buau_kg_rad, "ur": -m * xg},
        }
        matrix = np.zeros((4, len(REGRESSORS)))
        for row, terms in rows.items():
            for name, value in terms.items():
                column = REGRESSORS.index(name)
                # generalised_forces sums FORCE_PATTERN's columns only.
                if column not in FORCE_PATTERN[row]:
                    raise ValueError(f"FourDofModel: a force term {name!r} in row {row} is "
                                     "outside FORCE_PATTERN (generalised_forces would drop it)")
                matrix[row, column] = value
        return matrix

    @property
    def force_matrix(self) -> np.ndarray:
        """Coefficients of the :data:`REGRESSORS` in the hull forces ``[X, Y, K, N]``, (4, 22).

        Hydrodynamic and rigid-body Coriolis terms of docs/model.md section 9 together; the
        rudders, the thrust and the waves are added in :meth:`forces`.
        """
        return self._force_matrix.copy()

    @property
    def mass_inverse(self) -> np.ndarray:
        """Inverse of :attr:`mass_matrix` (computed once)."""
        return self._mass_inverse.copy()

    @property
    def thrust_N(self) -> float:
        """Constant propeller thrust that holds the design speed on a straight course, N."""
        return self._thrust

    @property
    def coefficients(self) -> YawCoefficients:
        """1-DOF eq. (6) coefficients at the design speed (the controllers' design model)."""
        return self._coefficients

    # -- plant interface ----------------------------------------------------------------

    def initial_state(self, n_runs: int) -> np.ndarray:
        """Straight course at the design speed: ``u = u0``, all else 0; shape (6, n_runs)."""
        x = np.zeros((6, n_runs))
        x[0] = self.speed_m_s
        return x

    def rudder_forces(self, x: np.ndarray, delta) -> RudderForces:
        """Lift and drag of all rudders and their forces on the hull (docs/model.md section 9).

        Parameters
        ----------
        x : ndarray, shape (>= 4, n_runs)
            State (only ``u, v, p, r`` are used).
        delta : array_like, shape (n_runs,)
            Rudder angle, rad; positive gives a positive sway force and a negative yaw
            moment.

        Returns
        -------
        RudderForces
        """
        lift, drag, alpha = self._lift_drag(x, delta)
        depth, lever = self.rudder_depth_m, self.vessel.rudder_lever_m
        return RudderForces(-drag, lift, -depth * lift, -lever * lift, alpha)

    def _lift_drag(self, x: np.ndarray, delta):
        """Lift, drag and effective angle of attack of all rudders together."""
        h = self.hydro
        return rudder_lift_drag(x[0], x[1], x[2], x[3], np.asarray(delta, dtype=float),
                                self.rudder_flow_angle, self.vessel.rudder_lever_m,
                                self.rudder_depth_m, h.rudder_stall_rad,
                                self._pressure_area_per_u2, self.vessel.lift_slope_per_rad,
                                h.rudder_cd0, self._induced_drag_factor)

    def kernel_parameters(self) -> FourDofParameters:
        """Arguments after the excitation of :func:`fourdof_accelerations`, by name."""
        h = self.hydro
        return FourDofParameters(
            np.ascontiguousarray(self._force_matrix, dtype=float),
            np.ascontiguousarray(self._mass_inverse, dtype=float), float(self._thrust),
            bool(self.rudder_flow_angle), float(self.vessel.rudder_lever_m),
            float(self.rudder_depth_m), float(h.rudder_stall_rad),
            float(self._pressure_area_per_u2), float(self.vessel.lift_slope_per_rad),
            float(h.rudder_cd0), float(self._induced_drag_factor))

    def kernel_spec(self) -> PlantKernel:
        """The compiled form (:mod:`seapilot.kernels`)."""
        x0 = (float(self.speed_m_s), 0.0, 0.0, 0.0, 0.0, 0.0)
        return PlantKernel(fourdof_derivative, self.kernel_parameters(), FOURDOF_LAYOUT, x0,
                           float(self.speed_m_s))

    @staticmethod
    def _excitation(d, n_runs):
        d = np.asarray(d, dtype=float)
        if d.ndim == 2:
            if d.shape[0] != 3:
                raise ValueError("a stacked wave excitation must have 3 rows (Y, K, N), "
                                 f"got {d.shape}")
            return d[0], d[1], d[2]
        zero = np.zeros(n_runs)
        return zero, zero, np.broadcast_to(d, (n_runs,))

    def forces(self, x: np.ndarray, delta, d=0.0) -> np.ndarray:
        """Total generalised force ``[X, Y, K, N]`` on the hull, shape (4, n_runs).

        Parameters
        ----------
        x : ndarray, shape (6, n_runs)
            State.
        delta : array_like, shape (n_runs,)
            Rudder angle, rad.
        d : array_like
            Wave excitation: a yaw moment (scalar or shape (n_runs,), N m), or sway force,
            roll moment and yaw moment stacked, shape (3, n_runs).
        """
        d_y, d_k, d_n = self._excitation(d, x.shape[1])
        force_matrix, _, *rest = self.kernel_parameters()
        return np.stack(generalised_forces(x[0], x[1], x[2], x[3], x[4],
                                           np.asarray(delta, dtype=float), d_y, d_k, d_n,
                                           force_matrix, *rest))

    def derivative(self, x: np.ndarray, delta, d) -> np.ndarray:
        """``[u_dot, v_dot, p_dot, r_dot, phi_dot, psi_dot]``, shape (6, n_runs).

        Parameters
        ----------
        x : ndarray, shape (6, n_runs)
            State.
        delta : array_like, shape (n_runs,)
            Rudder angle, rad.
        d : array_like
            Wave excitation, see :meth:`forces`.
        """
        d_y, d_k, d_n = self._excitation(d, x.shape[1])
        acc = fourdof_accelerations(x[0], x[1], x[2], x[3], x[4], np.asarray(delta, dtype=float),
                                    d_y, d_k, d_n, *self.kernel_parameters())
        return np.stack([*acc, x[2], x[3]])

    def parameters(self) -> dict:
        """Design speed, thrust and the coefficient sets."""
        return {"speed_m_s": self.speed_m_s, "thrust_N": self._thrust,
                "rudder_flow_angle": self.rudder_flow_angle, "vessel": self.vessel,
                "hydro": self.hydro}

    def record(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Surge, sway, roll rate and roll."""
        return {"surge_speed_m_s": x[0], "sway_speed_m_s": x[1], "roll_rate_rad_s": x[2],
                "roll_rad": x[4]}

    @staticmethod
    def velocity(x: np.ndarray):
        """Body velocities ``(u, v)``."""
        return x[0], x[1]

    @staticmethod
    def yaw_rate(x: np.ndarray) -> np.ndarray:
        """Yaw rate ``r`` from the state."""
        return x[3]

    @staticmethod
    def heading(x: np.ndarray) -> np.ndarray:
        """Heading ``psi`` from the state."""
        return x[5]

    # -- linear analysis ----------------------------------------------------------------

    def jacobian(self, x: np.ndarray | None = None, delta: float = 0.0,
                 step: float = 1e-6) -> np.ndarray:
        """State Jacobian ``d x_dot / d x`` at ``x`` (default: straight course), (6, 6).

        Central differences; the ``|.|`` terms have zero slope at the straight course, and
        the symmetric difference returns exactly that.
        """
        x0 = self.initial_state(1)[:, 0] if x is None else np.asarray(x, dtype=float)
        columns = np.eye(6) * step
        plus = self.derivative(x0[:, None] + columns, np.full(6, delta), 0.0)
        minus = self.derivative(x0[:, None] - columns, np.full(6, delta), 0.0)
        return (plus - minus) / (2.0 * step)

    def roll_mode(self) -> tuple[float, float]:
        """Natural frequency (rad/s) and damping ratio of the coupled linear roll mode.

        The oscillatory eigenvalue pair of :meth:`jacobian` at the straight course.
        """
        eigenvalues = np.linalg.eigvals(self.jacobian())
        oscillatory = eigenvalues[np.abs(eigenvalues.imag) > 1e-6]
        if oscillatory.size == 0:
            raise ValueError("the linearised model has no oscillatory (roll) mode")
        lam = oscillatory[np.argmax(np.abs(oscillatory.imag))]
        omega_n = abs(lam)
        return float(omega_n), float(-lam.real / omega_n)

    def uncoupled_roll(self) -> tuple[float, float]:
        """Natural frequency (rad/s) and damping ratio of the roll equation alone.

        ``(I_xx - K_pdot) p_dot = (K_p + K_|u|p u0) p - (rho g GM disp - K_buu u0^2) phi``,
        i.e. sway and yaw held at zero.
        """
        h, u0 = self.hydro, self.speed_m_s
        inertia = h.ixx_kg_m2 - h.k_pdot_kg_m2
        stiffness = self.restoring_Nm_rad - h.k_buu_kg_rad * u0 * u0
        damping = -(h.k_p_kg_m2_s + h.k_aup_kg_m2_s * u0)
        omega_n = math.sqrt(stiffness / inertia)
        return omega_n, damping / (2.0 * math.sqrt(stiffness * inertia))


# ---------------------------------------------------------------------------------------
# Wave excitation in sway, roll and yaw
# ---------------------------------------------------------------------------------------

FORCE_RAO_DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")
"""Degrees of freedom in ``data/naval_vessel_force_rao.csv``."""


@cache
def naval_vessel_force_rao(dof: str) -> RaoTable:
    """First-order wave excitation RAO of the naval vessel in one degree of freedom.

    Strip-theory figures of Perez & Blanke published with MSS (``forceRAO_navalvessel``),
    shipped as package data (see ``seapilot/data/ATTRIBUTION.md``): N per metre of wave
    amplitude for surge, sway and heave, N m per metre for roll, pitch and yaw.

    Parameters
    ----------
    dof : {"surge", "sway", "heave", "roll", "pitch", "yaw"}
        Degree of freedom.
    """
    if dof not in FORCE_RAO_DOFS:
        raise ConfigError("rao.dof", f"must be one of {', '.join(FORCE_RAO_DOFS)}, got {dof!r}")
    text = resources.files("seapilot").joinpath("data/naval_vessel_force_rao.csv").read_text(
        encoding="utf-8"
    )
    return RaoTable.from_csv(text, amplitude_column="amplitude", dof=dof)


@dataclass(frozen=True)
class FourDofWaveSeries:
    """Wave excitation of one run sampled on ``t = k step``.

    Attributes
    ----------
    sway_force_N, roll_moment_Nm, yaw_moment_Nm : ndarray, shape (n_samples,)
        Excitation in sway, roll and yaw.
    elevation_m : ndarray, shape (n_samples,)
        Wave elevation at the ship.
    """

    sway_force_N: np.ndarray
    roll_moment_Nm: np.ndarray
    yaw_moment_Nm: np.ndarray
    elevation_m: np.ndarray

    @property
    def moment_Nm(self) -> np.ndarray:
        """The yaw moment (the field 1-DOF consumers of a disturbance read)."""
        return self.yaw_moment_Nm

    @property
    def excitation(self) -> np.ndarray:
        """Sway force, roll moment and yaw moment stacked, shape (3, n_samples)."""
        return np.stack([self.sway_force_N, self.roll_moment_Nm, self.yaw_moment_Nm])


@dataclass(frozen=True)
class FourDofWaveForces:
    """Wave sway force, roll moment and yaw moment from the vessel's RAOs.

    The same superposition as :class:`~seapilot.sea.waves.RaoWaveMoment`, from the same seeded
    draw of wave components (frequencies, amplitudes, phases): for one generator its yaw
    moment is the 1-DOF yaw moment, and sway and roll are the same waves seen through their
    own RAOs.  Speed and heading are those of the design condition for the whole run.

    Parameters
    ----------
    spectrum : WaveSpectrum
        Sea state.
    heading_rad : float
        Wave heading relative to the ship (0 following, pi head seas).
    speed_m_s : float
        Ship speed for the encounter frequency and the RAO.
    n_components : int
        As for :class:`~seapilot.sea.waves.RaoWaveMoment`.
    sway_rao, roll_rao, yaw_rao : RaoTable, optional
        RAOs; default the naval vessel's (:func:`naval_vessel_force_rao`).
    synthesis : {"fft_grid", "random_in_bin"}
        How the sea is realised (:func:`~seapilot.sea.waves.wave_loads`).
    """

    spectrum: WaveSpectrum
    heading_rad: float
    speed_m_s: float
    n_components: int = 200
    sway_rao: RaoTable | None = None
    roll_rao: RaoTable | None = None
    yaw_rao: RaoTable | None = None
    synthesis: str = "fft_grid"
    n_excitation = 3

    def __post_init__(self) -> None:
        check_wave_parameters("FourDofWaveForces", self.n_components, self.synthesis)
        for dof in ("sway", "roll", "yaw"):
            if getattr(self, f"{dof}_rao") is None:
                object.__setattr__(self, f"{dof}_rao", naval_vessel_force_rao(dof))
        self.yaw_rao(np.array([1.0]), self.speed_m_s, self.heading_rad)  # validates the speed

    def realise(self, step_s: float, n_samples: int,
                rng: np.random.Generator) -> FourDofWaveSeries:
        """Sample the excitation on ``t = k step_s`` for ``k < n_samples``."""
        excitation, elevation = self.realise_many(step_s, n_samples, [rng])
        return FourDofWaveSeries(*excitation[0], elevation[0])

    def realise_many(self, step_s: float, n_samples: int, rngs, elevation: bool = True):
        """Excitation and elevation of several runs: shapes ``(n_runs, 3, n_samples)`` and
        ``(n_runs, n_samples)`` (None with ``elevation=False``, which skips its synthesis).

        The sea's components and the interpolation of the RAO tables in speed and heading
        are done once for all runs; run ``i`` equals ``realise(step_s, n_samples,
        rngs[i])`` bit for bit.
        """
        raos = [rao.at(self.speed_m_s, self.heading_rad)
                for rao in (self.sway_rao, self.roll_rao, self.yaw_rao)]
        return wave_loads(self.spectrum, self.speed_m_s, self.heading_rad, raos,
                          self.n_components, self.synthesis, step_s, n_samples, rngs, elevation)

    def batch(self, step_s: float, n_samples: int,
              rngs: list[np.random.Generator]) -> np.ndarray:
        """Excitation of several runs for the engine, shape (n_runs, 3, n_samples)."""
        return self.realise_many(step_s, n_samples, rngs, elevation=False)[0]
