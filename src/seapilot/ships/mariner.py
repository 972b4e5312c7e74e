"""The Mariner-class cargo ship (Chislett & Strom-Tejsen 1965), 3-DOF: surge, sway, yaw.

The planar-motion-mechanism model of the 160.93 m Mariner, as published with Fossen's
Marine Systems Simulator (MSS, ``CRAFT/SHIP/models/mariner.m``, MIT licence); the
equations are written here from the published coefficients.  Forces are non-dimensional
in the prime system (forces over ``rho/2 L^2 U^2``, moments over ``rho/2 L^3 U^2``,
velocities over ``U``, yaw rate over ``U/L``), surge perturbed about the nominal speed
``U0``, the hydrodynamic derivatives polynomials in ``u, v, r, delta``.

Kernel
------
``mariner_derivative(x, delta, tau, p, out) -> U``

x : float64[4]
    ``[u, v, r, psi]``: surge speed (m/s, the total speed, not MSS's perturbation), sway
    speed (m/s), yaw rate (rad/s), heading (rad).
delta : float
    Actual rudder angle, rad; positive gives a positive sway force and a negative yaw
    moment (the project's convention, as for the naval vessel; MSS's state ``delta`` is
    the same angle, its input ``ui`` the opposite sign).
tau : float64[4]
    External loads ``[X, Y, K, N]`` in N and N m (``K`` is ignored: no roll), zeros when
    none; made non-dimensional like the hull forces.
p : float64[:]
    :func:`mariner_parameters` (``[U0, L, rho, m', Iz', xG', ...]``, names in
    :data:`MARINER_PARAMETER_NAMES`).
out : float64[4]
    Written with ``[u_dot, v_dot, r_dot, psi_dot]``.

Returns the speed ``U = sqrt(u^2 + v^2)`` (m/s).  Pure scalar code: no allocation, no
Python objects; it compiles with numba (``register_jitable``) and runs as plain Python.
"""

from __future__ import annotations

import math

import numpy as np
from numba.extending import register_jitable

__all__ = ["MARINER_LENGTH_M", "MARINER_NOMINAL_SPEED_M_S", "MARINER_PARAMETER_NAMES",
           "mariner_parameters", "mariner_derivative"]

MARINER_LENGTH_M = 160.93
"""Length between perpendiculars, m."""

MARINER_NOMINAL_SPEED_M_S = 7.7175
"""Nominal speed ``U0`` of the model (15 kn), m/s."""

# Non-dimensional (prime-system) coefficients, times 1e-5 as the source tabulates them.
_COEFFICIENTS_E5 = (
    ("m", 798.0), ("Iz", 39.2), ("xG", -2300.0),
    ("Xudot", -42.0), ("Xu", -184.0), ("Xuu", -110.0), ("Xuuu", -215.0), ("Xvv", -899.0),
    ("Xrr", 18.0), ("Xdd", -95.0), ("Xudd", -190.0), ("Xrv", 798.0), ("Xvd", 93.0),
    ("Xuvd", 93.0),
    ("Yvdot", -748.0), ("Yrdot", -9.354), ("Yv", -1160.0), ("Yr", -499.0), ("Yvvv", -8078.0),
    ("Yvvr", 15356.0), ("Yvu", -1160.0), ("Yru", -499.0), ("Yd", 278.0), ("Yddd", -90.0),
    ("Yud", 556.0), ("Yuud", 278.0), ("Yvdd", -4.0), ("Yvvd", 1190.0), ("Y0", -4.0),
    ("Y0u", -8.0), ("Y0uu", -4.0),
    ("Nvdot", 4.646), ("Nrdot", -43.8), ("Nv", -264.0), ("Nr", -166.0), ("Nvvv", 1636.0),
    ("Nvvr", -5483.0), ("Nvu", -264.0), ("Nru", -166.0), ("Nd", -139.0), ("Nddd", 45.0),
    ("Nud", -278.0), ("Nuud", -139.0), ("Nvdd", 13.0), ("Nvvd", -489.0), ("N0", 3.0),
    ("N0u", 6.0), ("N0uu", 3.0),
)

MARINER_PARAMETER_NAMES = ("U0_m_s", "L_m", "rho_kg_m3") + tuple(n for n, _ in _COEFFICIENTS_E5)
"""Names of the entries of the kernel's parameter array, in order."""


def mariner_parameters(U0: float = MARINER_NOMINAL_SPEED_M_S, rho_kg_m3: float = 1025.0
                       ) -> np.ndarray:
    """The kernel's parameter array for nominal speed ``U0`` (m/s) and water density.

    ``rho`` only scales the external loads ``tau`` (the hull forces are non-dimensional);
    1025 kg/m^3 gives the 17,045 t of MSS's ``SIMmariner``.

    Examples
    --------
    >>> p = mariner_parameters()
    >>> float(p[0]), float(p[1]), round(p[3] * 0.5 * p[2] * p[1] ** 3 / 1e3)
    (7.7175, 160.93, 17045)
    """
    values = [U0, MARINER_LENGTH_M, rho_kg_m3] + [v * 1e-5 for _, v in _COEFFICIENTS_E5]
    return np.array(values, dtype=np.float64)


@register_jitable
def mariner_derivative(x, delta, tau, p, out):
    """``[u_dot, v_dot, r_dot, psi_dot]`` of the Mariner into ``out``; returns ``U`` (m/s)."""
    U0 = p[0]
    L = p[1]
    rho = p[2]
    m = p[3]
    Iz = p[4]
    xG = p[5]
    Xudot = p[6]
    Xu = p[7]
    Xuu = p[8]
    Xuuu = p[9]
    Xvv = p[10]
    Xrr = p[11]
    Xdd = p[12]
    Xudd = p[13]
    Xrv = p[14]
    Xvd = p[15]
    Xuvd = p[16]
    Yvdot = p[17]
    Yrdot = p[18]
    Yv = p[19]
    Yr = p[20]
    Yvvv = p[21]
    Yvvr = p[22]
    Yvu = p[23]
    Yru = p[24]
    Yd = p[25]
    Yddd = p[26]
    Yud = p[27]
    Yuud = p[28]
    Yvdd = p[29]
    Yvvd = p[30]
    Y0 = p[31]
    Y0u = p[32]
    Y0uu = p[33]
    Nvdot = p[34]
    Nrdot = p[35]
    Nv = p[36]
    Nr = p[37]
    Nvvv = p[38]
    Nvvr = p[39]
    Nvu = p[40]
    Nru = p[41]
    Nd = p[42]
    Nddd = p[43]
    Nud = p[44]
    Nuud = p[45]
    Nvdd = p[46]
    Nvvd = p[47]
    N0 = p[48]
    N0u = p[49]
    N0uu = p[50]

    U = math.sqrt(x[0] * x[0] + x[1] * x[1])
    # Prime-system states: the surge perturbation about U0, all over the current speed.
    u = (x[0] - U0) / U
    v = x[1] / U
    r = x[2] * L / U
    d = delta
    force_scale = 0.5 * rho * L * L * U * U

    X = (Xu * u + Xuu * u * u + Xuuu * u * u * u + Xvv * v * v + Xrr * r * r + Xrv * r * v
         + Xdd * d * d + Xudd * u * d * d + Xvd * v * d + Xuvd * u * v * d
         + tau[0] / force_scale)
    Y = (Yv * v + Yr * r + Yvvv * v * v * v + Yvvr * v * v * r + Yvu * v * u + Yru * r * u
         + Yd * d + Yddd * d * d * d + Yud * u * d + Yuud * u * u * d + Yvdd * v * d * d
         + Yvvd * v * v * d + (Y0 + Y0u * u + Y0uu * u * u) + tau[1] / force_scale)
    N = (Nv * v + Nr * r + Nvvv * v * v * v + Nvvr * v * v * r + Nvu * v * u + Nru * r * u
         + Nd * d + Nddd * d * d * d + Nud * u * d + Nuud * u * u * d + Nvdd * v * d * d
         + Nvvd * v * v * d + (N0 + N0u * u + N0uu * u * u) + tau[3] / (force_scale * L))

    m11 = m - Xudot
    m22 = m - Yvdot
    m23 = m * xG - Yrdot
    m32 = m * xG - Nvdot
    m33 = Iz - Nrdot
    det = m22 * m33 - m23 * m32
    out[0] = X * (U * U / L) / m11
    out[1] = -(-m33 * Y + m23 * N) * (U * U / L) / det
    out[2] = (-m32 * Y + m22 * N) * (U * U / (L * L)) / det
    out[3] = x[2]
    return U
