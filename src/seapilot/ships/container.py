"""The high-speed container ship of Son & Nomoto (1982), 4-DOF with roll and shaft speed.

The 175 m single-screw container ship whose coupled steering and rolling Son & Nomoto
identified, as published with Fossen's Marine Systems Simulator (MSS,
``CRAFT/SHIP/models/container.m``, MIT licence); the equations are written here from the
published coefficients.  Surge, sway, roll and yaw are non-dimensional in the prime system
(over ``rho/2 L^2 U^2`` and ``rho/2 L^3 U^2``); the propeller (``K_T = 0.527 - 0.455 J``)
and the rudder (normal force with flow straightening, wake and slipstream) are modelled,
and the shaft follows its command with the speed-dependent time constant of the source.

Kernel
------
``container_derivative(x, delta, tau, p, out) -> U``

x : float64[7]
    ``[u, v, p, r, phi, psi, n]``: surge and sway speed (m/s), roll and yaw rate (rad/s),
    roll and heading (rad) -- the order of :class:`~seapilot.models.fourdof.FourDofModel`
    -- and the shaft speed ``n`` in rev/s (MSS: rpm).
delta : float
    Actual rudder angle, rad, in the project's convention (positive: positive sway force,
    negative yaw moment).  Son & Nomoto's (and MSS's) rudder angle has the opposite sign;
    the kernel uses ``-delta`` in their equations.
tau : float64[4]
    External loads ``[X, Y, K, N]`` in N and N m, zeros when none.
p : float64[:]
    :func:`container_parameters`; entry 0 is the commanded shaft speed (rev/s), limited
    to ``n_max`` (160 rpm) inside the kernel as in the source.  Names in
    :data:`CONTAINER_PARAMETER_NAMES`.
out : float64[7]
    Written with the derivative of ``x`` (``n_dot`` in rev/s^2).

Returns the speed ``U = sqrt(u^2 + v^2)``.  ``u > 0`` and ``n > 0`` are required (the
model divides by both); the plant and the MSS wrapper check, the kernel does not.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

from .. import fastmath

__all__ = ["CONTAINER_LENGTH_M", "CONTAINER_SERVICE_SPEED_M_S", "CONTAINER_PARAMETER_NAMES",
           "container_parameters", "container_derivative"]

CONTAINER_LENGTH_M = 175.0
"""Length between perpendiculars, m."""

CONTAINER_SERVICE_SPEED_M_S = 7.0
"""Service speed given with MSS's ``SIMcontainer``, m/s."""

_COEFFICIENTS = (
    # Rigid body and added masses (prime system), main dimensions
    ("m", 0.00792), ("mx", 0.000238), ("my", 0.007049), ("Ix", 0.0000176),
    ("alphay", 0.05), ("lx", 0.0313), ("ly", 0.0313), ("Iz", 0.000456), ("Jx", 0.0000034),
    ("Jz", 0.000419), ("B", 25.40), ("dF", 8.00), ("g", 9.81), ("dA", 9.00), ("d", 8.50),
    ("nabla", 21222.0), ("KM", 10.39), ("KB", 4.6154), ("AR", 33.0376), ("Delta", 1.8219),
    ("D", 6.533), ("GM_m", 0.3), ("rho", 1025.0), ("t", 0.175), ("n_max_rpm", 160.0),
    # Surge
    ("Xuu", -0.0004226), ("Xvr", -0.00311), ("Xrr", 0.00020), ("Xphiphi", -0.00020),
    ("Xvv", -0.00386),
    # Roll
    ("Kv", 0.0003026), ("Kr", -0.000063), ("Kp", -0.0000075), ("Kphi", -0.000021),
    ("Kvvv", 0.002843), ("Krrr", -0.0000462), ("Kvvr", -0.000588), ("Kvrr", 0.0010565),
    ("Kvvphi", -0.0012012), ("Kvphiphi", -0.0000793), ("Krrphi", -0.000243),
    ("Krphiphi", 0.00003569),
    # Sway
    ("Yv", -0.0116), ("Yr", 0.00242), ("Yp", 0.0), ("Yphi", -0.000063), ("Yvvv", -0.109),
    ("Yrrr", 0.00177), ("Yvvr", 0.0214), ("Yvrr", -0.0405), ("Yvvphi", 0.04605),
    ("Yvphiphi", 0.00304), ("Yrrphi", 0.009325), ("Yrphiphi", -0.001368),
    # Yaw
    ("Nv", -0.0038545), ("Nr", -0.00222), ("Np", 0.000213), ("Nphi", -0.0001424),
    ("Nvvv", 0.001492), ("Nrrr", -0.00229), ("Nvvr", -0.0424), ("Nvrr", 0.00156),
    ("Nvvphi", -0.019058), ("Nvphiphi", -0.0053766), ("Nrrphi", -0.0038592),
    ("Nrphiphi", 0.0024195),
    # Propeller and rudder
    ("kk", 0.631), ("epsilon", 0.921), ("xR", -0.5), ("wp", 0.184), ("tau", 1.09),
    ("xp", -0.526), ("cpv", 0.0), ("cpr", 0.0), ("ga", 0.088), ("cRr", -0.156),
    ("cRrrr", -0.275), ("cRrrv", 1.96), ("cRX", 0.71), ("aH", 0.237), ("zR", 0.033),
    ("xH", -0.48),
)

CONTAINER_PARAMETER_NAMES = ("n_c_rps", "L_m") + tuple(n for n, _ in _COEFFICIENTS)
"""Names of the entries of the kernel's parameter array, in order."""

_INDEX = {name: i for i, name in enumerate(CONTAINER_PARAMETER_NAMES)}


def container_parameters(shaft_speed_rpm: float = 80.0) -> np.ndarray:
    """The kernel's parameter array for a commanded shaft speed (rpm).

    Examples
    --------
    >>> p = container_parameters(80.0)
    >>> float(round(p[0] * 60.0, 9)), float(p[1])
    (80.0, 175.0)
    """
    values = [shaft_speed_rpm / 60.0, CONTAINER_LENGTH_M] + [v for _, v in _COEFFICIENTS]
    return np.array(values, dtype=np.float64)


@register_jitable
def container_derivative(x, delta, tau, p, out):
    """Derivative of ``[u, v, p, r, phi, psi, n]`` of the container ship into ``out``."""
    n_c = p[0]
    L = p[1]
    m = p[2]
    mx = p[3]
    my = p[4]
    Ix = p[5]
    alphay = p[6]
    lx = p[7]
    ly = p[8]
    Iz = p[9]
    Jx = p[10]
    Jz = p[11]
    g = p[14]
    nabla = p[17]
    AR = p[20]
    Delta = p[21]
    D = p[22]
    GM = p[23] / L
    rho = p[24]
    t = p[25]
    n_max = p[26] / 60.0
    Xuu = p[27]
    Xvr = p[28]
    Xrr = p[29]
    Xphiphi = p[30]
    Xvv = p[31]
    Kv = p[32]
    Kr = p[33]
    Kp = p[34]
    Kphi = p[35]
    Kvvv = p[36]
    Krrr = p[37]
    Kvvr = p[38]
    Kvrr = p[39]
    Kvvphi = p[40]
    Kvphiphi = p[41]
    Krrphi = p[42]
    Krphiphi = p[43]
    Yv = p[44]
    Yr = p[45]
    Yp = p[46]
    Yphi = p[47]
    Yvvv = p[48]
    Yrrr = p[49]
    Yvvr = p[50]
    Yvrr = p[51]
    Yvvphi = p[52]
    Yvphiphi = p[53]
    Yrrphi = p[54]
    Yrphiphi = p[55]
    Nv = p[56]
    Nr = p[57]
    Np = p[58]
    Nphi = p[59]
    Nvvv = p[60]
    Nrrr = p[61]
    Nvvr = p[62]
    Nvrr = p[63]
    Nvvphi = p[64]
    Nvphiphi = p[65]
    Nrrphi = p[66]
    Nrphiphi = p[67]
    kk = p[68]
    epsilon = p[69]
    xR = p[70]
    wp = p[71]
    tau_p = p[72]
    xp = p[73]
    cpv = p[74]
    cpr = p[75]
    ga = p[76]
    cRr = p[77]
    cRrrr = p[78]
    cRrrv = p[79]
    cRX = p[80]
    aH = p[81]
    zR = p[82]
    xH = p[83]

    # RK4's stages are dependent, so the latency of this kernel's longest chain bounds the
    # loop: the reciprocals of U and of the shaft speed are taken once, the rudder's normal
    # force (the end of the chain) is added to each sum last, and the divisions by
    # parameters are multiplications by their reciprocals (constants of the loop).
    s = x[0] * x[0] + x[1] * x[1]
    U = math.sqrt(s)
    inv_U = U * (1.0 / s)  # 1/U with the division beside the square root, not after it
    u = x[0] * inv_U
    v = x[1] * inv_U
    pp = (x[2] * L) * inv_U
    r = (x[3] * L) * inv_U
    phi = x[4]
    n = x[6]                      # rev/s: the source's n after its "n = n U / L"
    dr = -delta                   # Son & Nomoto's rudder angle
    inv_s = 1.0 / s
    W = (2.0 * g * nabla / (L * L)) * inv_s  # rho g nabla / (rho/2 L^2 U^2)

    if abs(n_c) >= n_max:
        n_c = math.copysign(n_max, n_c)
    n_dot = (n * (1.0 / 5.65) if n > 0.3 else 1.0 / 18.83) * (n_c - n)  # (n_c - n) / Tm

    vR = (ga * v + cRr * r) + r * r * (cRrrr * r + cRrrv * v)
    # The source's uP = u ((1 - wp) + tau ((v + xp r)^2 + cpv v + cpr r)) in the prime
    # system; (v + xp r)^2 is (v_s + xp L r_s)^2 / U^2 of the state's dimensional speeds, a
    # square taken beside U's square root and multiplied by 1/U^2, not after 1/U.
    vxr = x[1] + (xp * L) * x[3]
    uP = u * ((1.0 - wp) + tau_p * ((vxr * vxr) * inv_s + (cpv * x[1] + (cpr * L) * x[3]) * inv_U))
    nD = n * D
    J = uP * (U * (1.0 / nD))  # 1/(n D) beside the chain of uP, not after it
    KT = 0.527 - 0.455 * J
    # The source's uR = uP eps sqrt(1 + 8 kk KT / (pi J^2)) with J = uP U / (n D) is
    # eps sign(uP) sqrt(w), w = uP^2 + (8 kk / pi) KT (n D / U)^2: no division by J; with
    # KT's line in J, w = (uP - (8 kk / pi) 0.455 nDU) uP + (8 kk / pi) 0.527 nDU^2, nDU =
    # n D / U known before uP (three operations after uP, not six).
    nDU = nD * inv_U
    w = (uP - ((8.0 * kk / math.pi) * 0.455) * nDU) * uP \
        + ((8.0 * kk / math.pi) * 0.527) * (nDU * nDU)
    sqrt_w = math.sqrt(w)  # |uR| / eps
    # The source's (uR^2 + vR^2) sin(dr + atan(vR / uR)), with rho^2 = uR^2 + vR^2, is
    # rho (|uR| sin(dr) + sign(uR) vR cos(dr)) (cos(atan t) = 1/sqrt(1 + t^2) > 0): one
    # square root in place of a division, an atan and a sin in series; sign(uR) is
    # sign(uP), so each product's constant factor is known before the square root.  FN is
    # FN_unit times a constant, which goes into the coefficients of FN below.
    rho_R = math.sqrt((epsilon * epsilon) * w + vR * vR)
    sin_dr = fastmath.sin(dr)  # no libm call for a rudder angle (fastmath)
    cos_dr = fastmath.cos(dr)
    FN_unit = rho_R * (sqrt_w * (epsilon * sin_dr) + (math.copysign(1.0, uP) * cos_dr) * vR)
    cF = -((6.13 * Delta) / (Delta + 2.25)) * (AR / (L * L))
    T = (2.0 * D ** 4 / (L * L)) * inv_s * KT * n * abs(n)

    # The sums of the source without the rudder's force, in pairs (a shorter chain of
    # additions than left to right), then the rudder's force: each acceleration is
    # A + B FN, B a constant times the rudder angle's cosine or sine.
    # The third-order monomials once for the three sums (fewer products).
    vv = v * v
    rr = r * r
    phph = phi * phi
    vr = v * r
    ur = u * r
    vvv = vv * v
    rrr = rr * r
    vvr = vv * r
    vrr = v * rr
    vvphi = vv * phi
    vphph = v * phph
    rrphi = rr * phi
    rphph = r * phph
    X = ((Xuu * (u * u) + (1.0 - t) * T) + (Xvr * vr + Xvv * vv))
    X = X + ((Xrr * rr + Xphiphi * phph) + (m + my) * vr)
    Y = ((Yv * v + Yr * r) + (Yp * pp + Yphi * phi)) \
        + ((Yvvv * vvv + Yrrr * rrr) + (Yvvr * vvr + Yvrr * vrr)) \
        + ((Yvvphi * vvphi + Yvphiphi * vphph) + (Yrrphi * rrphi + Yrphiphi * rphph)) \
        - (m + mx) * ur
    K = ((Kv * v + Kr * r) + (Kp * pp + Kphi * phi)) \
        + ((Kvvv * vvv + Krrr * rrr) + (Kvvr * vvr + Kvrr * vrr)) \
        + ((Kvvphi * vvphi + Kvphiphi * vphph) + (Krrphi * rrphi + Krphiphi * rphph)) \
        + ((mx * lx) * ur - W * GM * phi)
    N = ((Nv * v + Nr * r) + (Np * pp + Nphi * phi)) \
        + ((Nvvv * vvv + Nrrr * rrr) + (Nvvr * vvr + Nvrr * vrr)) \
        + ((Nvvphi * vvphi + Nvphiphi * vphph) + (Nrrphi * rrphi + Nrphiphi * rphph))
    fY = (1.0 + aH) * cF * cos_dr       # the rudder's force in each sum, per unit FN_unit
    fK = -(1.0 + aH) * zR * cF * cos_dr
    fN = (xR + aH * xH) * cF * cos_dr
    fX = cRX * cF * sin_dr

    m11 = m + mx
    m22 = m + my
    m32 = -my * ly
    m42 = my * alphay
    m33 = Ix + Jx
    m44 = Iz + Jz
    det = m22 * m33 * m44 - m32 * m32 * m44 - m42 * m42 * m33
    # The inverse mass matrix's rows over L (sway) and L^2 (roll, yaw), times U^2 = s.
    cY1 = m33 * m44 / (det * L)
    cK1 = -m32 * m44 / (det * L)
    cN1 = -m42 * m33 / (det * L)
    cY2 = -m32 * m44 / (det * L * L)
    cK2 = (m22 * m44 - m42 * m42) / (det * L * L)
    cN2 = m32 * m42 / (det * L * L)
    cY3 = -m42 * m33 / (det * L * L)
    cK3 = m32 * m42 / (det * L * L)
    cN3 = (m22 * m33 - m32 * m32) / (det * L * L)
    # The loads, non-dimensional on 0.5 rho L^2 U^2 (L^3 for moments), times U^2.
    lf = 1.0 / (0.5 * rho * L * L)
    lm = lf / L
    tX = tau[0] * lf
    tY = tau[1] * lf
    tK = tau[2] * lm
    tN = tau[3] * lm
    sL = s * (1.0 / (L * m11))
    out[0] = (sL * X + (1.0 / (L * m11)) * tX) + (sL * fX) * FN_unit
    out[1] = (s * (cY1 * Y + cK1 * K + cN1 * N) + (cY1 * tY + cK1 * tK + cN1 * tN)) \
        + (s * (cY1 * fY + cK1 * fK + cN1 * fN)) * FN_unit
    out[2] = (s * (cY2 * Y + cK2 * K + cN2 * N) + (cY2 * tY + cK2 * tK + cN2 * tN)) \
        + (s * (cY2 * fY + cK2 * fK + cN2 * fN)) * FN_unit
    out[3] = (s * (cY3 * Y + cK3 * K + cN3 * N) + (cY3 * tY + cK3 * tK + cN3 * tN)) \
        + (s * (cY3 * fY + cK3 * fK + cN3 * fN)) * FN_unit
    out[4] = x[2]
    out[5] = fastmath.cos(phi) * x[3]
    out[6] = n_dot
    return U
