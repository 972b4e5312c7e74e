"""KVLCC2, the MMG standard method (Yasukawa & Yoshimura 2015), 3-DOF: surge, sway, yaw.

The MMG standard model of the KVLCC2 tanker as Yasukawa & Yoshimura give it in
"Introduction of MMG standard method for ship maneuvering predictions" (J. Mar. Sci.
Technol. 20:37-52, 2015): the motion equations about midship (their eq. (4)), the hull
forces as polynomials in ``v'_m`` and ``r'`` non-dimensional on ``rho/2 L d U^2`` (their
eq. (8)), the propeller thrust from ``K_T(J_P)`` with the wake changing with the
propeller's drift angle ``beta_P = beta - x'_P r'`` (their eqs. (10)-(16)), and the rudder
normal force with the flow-straightening ``gamma_R`` and the propeller race factor ``kappa``
(their eqs. (17)-(31)).  The coefficients are their Tables 1-3 (the L = 7 m model tested at
Osaka University / NMRI), used here at **full scale, L = 320 m**: the non-dimensional model
is the model test's, Froude-scaled (no scale-effect correction of the resistance or the
wake), so full-scale manoeuvres in ship lengths are the model-scale ones.

Kernel
------
``kvlcc2_derivative(x, delta, tau, p, out) -> U``

x : float64[4]
    ``[u, v_m, r, psi]``: surge speed (m/s), sway speed *at midship* (m/s; the MMG
    standard's ``v_m``, whose origin is midship, not the centre of gravity, which lies
    ``x_G = 11.2 m`` ahead), yaw rate (rad/s), heading (rad).
delta : float
    Actual rudder angle, rad, in the project's convention (positive: positive sway force,
    negative yaw moment, as for the naval vessel).  The paper's ``delta`` (positive to
    starboard, turning the ship to starboard) is its negative.
tau : float64[4]
    External loads ``[X, Y, K, N]`` in N and N m about midship (``K`` ignored).
p : float64[:]
    :func:`kvlcc2_parameters`, names in :data:`KVLCC2_PARAMETER_NAMES`.  The propeller
    revolutions ``n_P`` are a parameter (``p[0]``, rev/s), held constant through a
    manoeuvre as in the paper's free-running tests, not a state.
out : float64[4]
    Written with ``[u_dot, v_m_dot, r_dot, psi_dot]``.

Returns the speed ``U = sqrt(u^2 + v_m^2)`` (m/s).  Pure scalar code; it compiles with numba
(``register_jitable``) and runs as plain Python.

Port and starboard differ through two terms of the standard, both the propeller's
rotation: the flow straightening ``gamma_R`` (:func:`mmg_flow_straightening`, 0.395 for
``beta_R < 0``, 0.640 above) and the wake's ``C_2`` (:func:`mmg_wake_factor`, 1.6 for
``beta_P > 0``, 1.1 below).  In a turn to starboard (``r > 0``, ``beta_R > 0``,
``beta_P > 0``) the first weakens the rudder and the second strengthens it (more inflow
to the propeller and its race); at 35 deg the two nearly cancel (docs/ships.md).

Three switches reproduce the variant the ``shipmmg`` package (0.0.11) integrates, for the
cross-check only (docs/ships.md): ``wake_model = 1`` takes the wake as
``w_P0 exp(-4 beta_P^2)`` (the older Kijima-type form, the same on both sides) instead of
the standard's ``C_1, C_2`` form; ``drift_point_m`` evaluates ``U`` and ``beta`` with the
sway speed at ``x = -drift_point_m`` (``shipmmg``: ``v - x_G r``) instead of at midship;
``propeller_x_L`` replaces the propeller position ``x'_P = -0.48`` of ``beta_P`` (shipmmg's
KVLCC2 test case: -0.69).  The standard model uses none of them.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

from .. import fastmath
from ..errors import ParameterError

__all__ = ["KVLCC2_LENGTH_M", "KVLCC2_BEAM_M", "KVLCC2_DRAFT_M", "KVLCC2_VOLUME_M3",
           "KVLCC2_SERVICE_SPEED_M_S", "KVLCC2_MODEL_LENGTH_M", "KVLCC2_PARAMETER_NAMES",
           "kvlcc2_parameters", "kvlcc2_froude_scaled", "mmg_wake_factor",
           "mmg_flow_straightening", "kvlcc2_derivative"]

KVLCC2_LENGTH_M = 320.0
"""Length between perpendiculars (full scale), m."""

KVLCC2_BEAM_M = 58.0
"""Breadth, m."""

KVLCC2_DRAFT_M = 20.8
"""Draft, m."""

KVLCC2_VOLUME_M3 = 312_600.0
"""Displacement volume, m^3."""

KVLCC2_SERVICE_SPEED_M_S = 15.5 * 1852.0 / 3600.0
"""The approach speed of the paper's free-running tests, 15.5 kn full scale, m/s."""

KVLCC2_MODEL_LENGTH_M = 7.0
"""Length of the L7 model whose captive tests gave the coefficients, m."""

# Yasukawa & Yoshimura (2015) Tables 1-3, KVLCC2.  Lengths in L, as tabulated.
_PARTICULARS = (
    ("xG_L", 11.2 / 320.0), ("DP_m", 9.86), ("HR_m", 15.80), ("AR_m2", 112.5),
    ("mx", 0.022), ("my", 0.223), ("Jz", 0.011), ("kzz_L", 0.25),
)
_PROPELLER_RUDDER = (
    ("tP", 0.220), ("wP0", 0.40), ("xP_L", -0.48), ("k0", 0.2931), ("k1", -0.2753),
    ("k2", -0.1385), ("C1", 2.0), ("C2_plus", 1.6), ("C2_minus", 1.1),
    ("tR", 0.387), ("aH", 0.312), ("xH_L", -0.464), ("xR_L", -0.5),
    ("gammaR_minus", 0.395), ("gammaR_plus", 0.640), ("lR_L", -0.710), ("epsilon", 1.09),
    ("kappa", 0.50), ("f_alpha", 2.747),
)
_HULL = (
    ("R0", 0.022), ("Xvv", -0.040), ("Xvr", 0.002), ("Xrr", 0.011), ("Xvvvv", 0.771),
    ("Yv", -0.315), ("Yr", 0.083), ("Yvvv", -1.607), ("Yvvr", 0.379), ("Yvrr", -0.391),
    ("Yrrr", 0.008),
    ("Nv", -0.137), ("Nr", -0.049), ("Nvvv", -0.030), ("Nvvr", -0.294), ("Nvrr", 0.055),
    ("Nrrr", -0.013),
)

KVLCC2_PARAMETER_NAMES = (
    ("nP_rps", "L_m", "d_m", "rho_kg_m3", "mass_kg", "wake_model", "drift_point_m")
    + tuple(n for n, _ in _PARTICULARS + _PROPELLER_RUDDER + _HULL))
"""Names of the entries of the kernel's parameter array, in order."""


def kvlcc2_parameters(propeller_rps: float, rho_kg_m3: float = 1025.0, *,
                      wake_model: int = 0, drift_point_m: float = 0.0,
                      propeller_x_L: float | None = None) -> np.ndarray:
    """The kernel's parameter array at propeller revolutions ``propeller_rps`` (rev/s).

    The mass is ``rho`` times the displacement volume (312,600 m^3: 320,415 t at 1025
    kg/m^3); the hull, propeller and rudder forces scale with ``rho`` too, so ``rho``
    changes nothing but the response to the external loads.  ``wake_model``,
    ``drift_point_m`` and ``propeller_x_L`` (``x'_P``, in ship lengths) select the
    ``shipmmg`` variant (module docstring); leave them at their defaults.

    Examples
    --------
    >>> p = kvlcc2_parameters(1.5)
    >>> float(p[0]), float(p[1]), round(float(p[4]) / 1e3)
    (1.5, 320.0, 320415)
    """
    if wake_model not in (0, 1):
        raise ParameterError("kvlcc2_parameters", "wake_model",
                             f"must be 0 (the paper's) or 1 (shipmmg's), got {wake_model!r}",
                             "0 or 1")
    if not (math.isfinite(drift_point_m) and abs(drift_point_m) <= KVLCC2_LENGTH_M / 2):
        raise ParameterError("kvlcc2_parameters", "drift_point_m",
                             f"must be within +-160 m of midship, got {drift_point_m!r}",
                             "[-160, 160] m")
    if propeller_x_L is not None and not (math.isfinite(propeller_x_L)
                                          and -1.0 <= propeller_x_L <= 0.0):
        raise ParameterError("kvlcc2_parameters", "propeller_x_L",
                             f"must be in [-1, 0] ship lengths, got {propeller_x_L!r}",
                             "[-1, 0] L")
    values = [propeller_rps, KVLCC2_LENGTH_M, KVLCC2_DRAFT_M, rho_kg_m3,
              rho_kg_m3 * KVLCC2_VOLUME_M3, float(wake_model), drift_point_m]
    values += [v for _, v in _PARTICULARS + _PROPELLER_RUDDER + _HULL]
    if propeller_x_L is not None:
        values[KVLCC2_PARAMETER_NAMES.index("xP_L")] = float(propeller_x_L)
    return np.array(values, dtype=np.float64)


def kvlcc2_froude_scaled(model_speed_m_s: float, model_propeller_rps: float,
                         model_length_m: float = KVLCC2_MODEL_LENGTH_M) -> tuple[float, float]:
    """Full-scale speed (m/s) and propeller revolutions (rev/s) of a model-scale condition.

    Froude scaling with ``lambda = L / L_model``: speeds times ``sqrt(lambda)``, revolutions
    divided by it, so ``J_P`` and the manoeuvre in ship lengths are the model's (the
    non-dimensional model is the model test's, :func:`kvlcc2_parameters`).

    Examples
    --------
    >>> v, n = kvlcc2_froude_scaled(1.17248, 17.95)  # shipmmg's KVLCC2 test case
    >>> round(v, 4), round(n, 4)
    (7.9274, 2.6548)
    """
    scale = math.sqrt(KVLCC2_LENGTH_M / model_length_m)
    return model_speed_m_s * scale, model_propeller_rps / scale


@register_jitable
def mmg_wake_factor(beta_P, w_P0, C1, C2_plus, C2_minus):
    """``1 - w_P`` at the propeller's drift angle ``beta_P`` (rad), the MMG standard's form.

    ``1 - w_P = (1 - w_P0)(1 + (1 - exp(-C1 |beta_P|))(C2 - 1))``, ``C2 = C2_plus`` for
    ``beta_P > 0`` and ``C2_minus`` otherwise (Yasukawa & Yoshimura 2015; KVLCC2:
    ``C1 = 2.0``, ``C2 = 1.6`` and 1.1): the wake falls off as the propeller meets the
    flow obliquely, by more on one side than the other (the propeller's rotation).

    Examples
    --------
    >>> round(mmg_wake_factor(0.2, 0.40, 2.0, 1.6, 1.1), 6)
    0.718685
    >>> round(mmg_wake_factor(-0.2, 0.40, 2.0, 1.6, 1.1), 6)
    0.619781
    """
    C2 = C2_plus if beta_P > 0.0 else C2_minus
    # Written (1 - w_P0) C2 - (1 - w_P0)(C2 - 1) exp(...): the products are parameters', so
    # the exponential, on the kernel's longest chain, is two operations from the result.
    # fastmath.exp: no libm call.
    return (1.0 - w_P0) * C2 - ((1.0 - w_P0) * (C2 - 1.0)) * fastmath.exp(-C1 * abs(beta_P))


@register_jitable
def mmg_flow_straightening(beta_R, gamma_minus, gamma_plus):
    """The flow-straightening coefficient ``gamma_R`` at the rudder's drift angle ``beta_R``.

    ``gamma_minus`` for ``beta_R < 0``, ``gamma_plus`` otherwise (Yasukawa & Yoshimura
    2015; KVLCC2: 0.395 and 0.640): the propeller race turns the
    flow at the rudder by a different amount in a turn to port than to starboard.

    Examples
    --------
    >>> mmg_flow_straightening(-0.1, 0.395, 0.640), mmg_flow_straightening(0.1, 0.395, 0.640)
    (0.395, 0.64)
    """
    return gamma_minus if beta_R < 0.0 else gamma_plus


@register_jitable
def kvlcc2_derivative(x, delta, tau, p, out):
    """``[u_dot, v_m_dot, r_dot, psi_dot]`` of KVLCC2 into ``out``; returns ``U`` (m/s)."""
    nP = p[0]
    L = p[1]
    d = p[2]
    rho = p[3]
    m = p[4]
    wake_model = p[5]
    drift_point = p[6]
    xG = p[7] * L
    DP = p[8]
    HR = p[9]
    AR = p[10]
    half_rho_Ld = 0.5 * rho * L * d
    mx = p[11] * half_rho_Ld * L
    my = p[12] * half_rho_Ld * L
    Jz = p[13] * half_rho_Ld * L * L * L
    IzG = m * (p[14] * L) ** 2
    tP = p[15]
    wP0 = p[16]
    xP = p[17]
    k0 = p[18]
    k1 = p[19]
    k2 = p[20]
    C1 = p[21]
    C2_plus = p[22]
    C2_minus = p[23]
    tR = p[24]
    aH = p[25]
    xH = p[26] * L
    xR = p[27] * L
    gammaR_minus = p[28]
    gammaR_plus = p[29]
    lR = p[30]
    epsilon = p[31]
    kappa = p[32]
    f_alpha = p[33]
    R0 = p[34]
    Xvv = p[35]
    Xvr = p[36]
    Xrr = p[37]
    Xvvvv = p[38]
    Yv = p[39]
    Yr = p[40]
    Yvvv = p[41]
    Yvvr = p[42]
    Yvrr = p[43]
    Yrrr = p[44]
    Nv = p[45]
    Nr = p[46]
    Nvvv = p[47]
    Nvvr = p[48]
    Nvrr = p[49]
    Nrrr = p[50]

    # RK4's stages are dependent, so the latency of this kernel's longest chain bounds the
    # loop (drift angle -> wake -> propeller race -> rudder inflow -> rudder force): the
    # equations below are the paper's, rearranged so that no division, atan2 or sin is on
    # that chain that the algebra can take off it (each step is said where it is made).
    u = x[0]
    vm = x[1]
    r = x[2]
    dl = -delta  # the paper's rudder angle: positive to starboard
    v_drift = vm - drift_point * r
    s = u * u + v_drift * v_drift
    U = math.sqrt(s)
    inv_U = U * (1.0 / s)  # 1/U with the division beside the square root, not after it
    beta = fastmath.atan2(-v_drift, u)  # no libm call for a drift angle (fastmath)
    v = vm * inv_U
    rr = (r * L) * inv_U

    # Hull forces (eq. 8); the monomials once for the three polynomials (fewer products).
    q = half_rho_Ld * s
    vv = v * v
    rr2 = rr * rr
    vvv = vv * v
    vvr = vv * rr
    vrr = v * rr2
    rrr = rr2 * rr
    XH = q * ((-R0 + Xvv * vv) + (Xvr * (v * rr) + Xrr * rr2) + Xvvvv * (vv * vv))
    YH = q * ((Yv * v + Yr * rr) + (Yvvv * vvv + Yvvr * vvr) + (Yvrr * vrr + Yrrr * rrr))
    NH = (q * L) * ((Nv * v + Nr * rr) + (Nvvv * vvv + Nvvr * vvr) + (Nvrr * vrr + Nrrr * rrr))

    # Propeller (eqs. 10-16): the wake at the propeller's own drift angle.
    betaP = beta - xP * rr
    if wake_model == 0.0:
        one_minus_wP = mmg_wake_factor(betaP, wP0, C1, C2_plus, C2_minus)
    else:
        one_minus_wP = 1.0 - wP0 * fastmath.exp(-4.0 * betaP * betaP)
    uw = u * one_minus_wP  # the propeller's inflow u (1 - w_P)
    nDP = nP * DP
    JP = uw * (1.0 / nDP)
    KT = k0 + k1 * JP + k2 * JP * JP
    XP = ((1.0 - tP) * rho * nDP * nDP * DP * DP) * KT

    # Rudder (eqs. 17-31).  The paper's race factor 1 + kappa (sqrt(1 + 8 KT / (pi JP^2))
    # - 1) times u (1 - w_P) is sign(uw) ((1 - kappa) |uw| + kappa S) with S^2 = uw^2 +
    # 8 KT (nP DP)^2 / pi (JP = uw / (nP DP)), and u_R = eps uw sqrt(eta race^2 + 1 - eta)
    # is eps sign(uw) sqrt(A), A = eta (uw race)^2 + (1 - eta) uw^2: no division by JP.
    # With KT's polynomial in JP, S^2 is a quadratic in uw with parameters' coefficients
    # (three operations after uw, not seven through JP and KT), and A, expanded, is
    # P + Q S with P = (eta (1 - kappa)^2 + 1 - eta) uw^2 + eta kappa^2 S^2 and
    # Q = 2 eta kappa (1 - kappa) |uw| ready before the square root S is (all terms >= 0).
    eta = DP / HR
    c8 = 8.0 / math.pi
    S2 = ((1.0 + c8 * k2) * uw + c8 * k1 * nDP) * uw + c8 * k0 * nDP * nDP
    uu = uw * uw
    A = (((eta * (1.0 - kappa) * (1.0 - kappa) + (1.0 - eta)) * uu
          + (eta * kappa * kappa) * S2)
         + ((2.0 * eta * kappa * (1.0 - kappa)) * abs(uw)) * math.sqrt(S2))
    uR2 = (epsilon * epsilon) * A
    uR = epsilon * math.copysign(math.sqrt(A), uw)
    betaR = beta - lR * rr
    vR = U * mmg_flow_straightening(betaR, gammaR_minus, gammaR_plus) * betaR
    # The paper's (uR^2 + vR^2) sin(delta - atan2(vR, uR)) is rho (uR sin(delta) - vR
    # cos(delta)) with rho = sqrt(uR^2 + vR^2): one square root beside the other in place
    # of an atan2 and a sin in series.  FN = (rho/2 A_R f_alpha) FN_unit; the constant goes
    # into the coefficients of FN below, off the chain.
    sin_dl = fastmath.sin(dl)  # no libm call for a rudder angle (fastmath)
    cos_dl = fastmath.cos(dl)
    FN_unit = math.sqrt(uR2 + vR * vR) * (uR * sin_dl - vR * cos_dl)
    # The rudder's forces per unit FN_unit (XR = fX FN_unit, ...), known before it is.
    cF = 0.5 * rho * AR * f_alpha
    fX = -(1.0 - tR) * cF * sin_dl
    fY = -(1.0 + aH) * cF * cos_dl
    fN = -(xR + aH * xH) * cF * cos_dl

    # Motion about midship (eq. 4), solved for the accelerations: the inverse of the mass
    # matrix is made of parameters, and the rudder's force, the end of the chain, comes in
    # last.
    Iz = IzG + xG * xG * m + Jz
    det = (m + my) * Iz - xG * xG * m * m
    inv_mx = 1.0 / (m + mx)
    cyy = Iz / det
    cyn = -xG * m / det
    cny = -xG * m / det
    cnn = (m + my) / det
    ay = (YH + tau[1]) - (m + mx) * u * r
    an = (NH + tau[3]) - xG * m * u * r
    out[0] = ((XH + XP + tau[0]) + (m + my) * vm * r + xG * m * r * r) * inv_mx \
        + (fX * inv_mx) * FN_unit
    out[1] = (cyy * ay + cyn * an) + (cyy * fY + cyn * fN) * FN_unit
    out[2] = (cny * ay + cnn * an) + (cny * fY + cnn * fN) * FN_unit
    out[3] = r
    return U
