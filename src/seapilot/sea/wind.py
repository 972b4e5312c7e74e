"""Wind: Isherwood (1972) and Blendermann (1994) wind loads, the relative wind, and gusts.

Three layers, each usable on its own:

* :func:`isherwood72` and :func:`blendermann94` have the signatures, argument order, units
  and outputs of the Marine Systems Simulator's ``LIBRARY/environment/isherwood72.m`` and
  ``blendermann94.m`` (T. I. Fossen, MIT licence), so that an MSS script ports line by
  line; ``tests/test_wind.py`` checks them against values produced by MSS itself in GNU
  Octave (``tests/data/mss_wind/make_reference.m``) to 1e-9 relative.
* Scalar kernels (:func:`isherwood_coefficients`, :func:`blendermann_coefficients`,
  :func:`relative_wind`, :func:`wind_force`, :func:`wind_loads`) written once, allocation
  free and compilable by numba (``register_jitable``, like :mod:`seapilot.models.vessel`):
  the engine evaluates them at every Runge-Kutta stage.
* :class:`FroyaSpectrum` (NORSOK N-003 / DNV-RP-C205, Andersen & Lovseth) for the gusts
  and :class:`WindField` (mean wind, gusts, the ship's wind particulars), whose
  :meth:`WindField.speed_series` is a seeded realisation of the wind speed over time.

Conventions (docs/environment.md)
---------------------------------
* The true wind is given by its speed and the direction it comes **from**, a compass
  angle in the North-East-Down frame (0 from north, 90 from east), the meteorological
  convention.  A ship on heading ``psi = 0`` (the initial course of every scenario) meets
  a wind from 0 deg head on and a wind from 90 deg on its starboard beam.
* The relative wind angle is MSS's (Fossen 2021, Ch. 10): ``gamma_r = -atan2(v_rw, u_rw)``
  with ``(u_rw, v_rw)`` the velocity of the ship relative to the air in body axes; 0 is a
  head wind, +90 deg a wind on the **port** beam (it pushes the ship to starboard,
  ``Y > 0``), -90 deg on the starboard beam.
* Forces ``X`` (surge, forward), ``Y`` (sway, starboard), ``K`` (roll, starboard down),
  ``N`` (yaw, bow to starboard), about the body origin (midships, on the waterline).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba.extending import register_jitable

from ..angles import atan2
from ..bounds import Range, check_ranges
from ..errors import ParameterError

__all__ = ["RHO_AIR_KG_M3", "ISHERWOOD_CX", "ISHERWOOD_CY", "ISHERWOOD_CN",
           "BLENDERMANN_DATA", "BLENDERMANN_VESSELS", "WIND_MODELS", "GUST_SPECTRA",
           "isherwood_coefficients", "blendermann_coefficients", "blendermann_scaled",
           "relative_wind_components", "relative_wind_components_at", "relative_wind",
           "wind_force", "wind_loads", "wind_loads_relative", "wind_loads_batch", "isherwood72",
           "blendermann94",
           "WIND_PARAMETERS", "WindParticulars", "NAVAL_VESSEL_WIND", "FroyaSpectrum",
           "WindField"]

RHO_AIR_KG_M3 = 1.224
"""Density of air, kg/m^3 (MSS's value, air at 20 C)."""

# Isherwood (1972), Table of the regression coefficients at 10 deg steps of the relative
# wind angle 0..180 deg, as tabulated in MSS isherwood72.m.  Columns A0..A6 (CX),
# B0..B6 (CY), C0..C5 (CN).
ISHERWOOD_CX = np.array([
    [2.152, -5.00, 0.243, -0.164, 0.0, 0.0, 0.0],
    [1.714, -3.33, 0.145, -0.121, 0.0, 0.0, 0.0],
    [1.818, -3.97, 0.211, -0.143, 0.0, 0.0, 0.033],
    [1.965, -4.81, 0.243, -0.154, 0.0, 0.0, 0.041],
    [2.333, -5.99, 0.247, -0.190, 0.0, 0.0, 0.042],
    [1.726, -6.54, 0.189, -0.173, 0.348, 0.0, 0.048],
    [0.913, -4.68, 0.0, -0.104, 0.482, 0.0, 0.052],
    [0.457, -2.88, 0.0, -0.068, 0.346, 0.0, 0.043],
    [0.341, -0.91, 0.0, -0.031, 0.0, 0.0, 0.032],
    [0.355, 0.0, 0.0, 0.0, -0.247, 0.0, 0.018],
    [0.601, 0.0, 0.0, 0.0, -0.372, 0.0, -0.020],
    [0.651, 1.29, 0.0, 0.0, -0.582, 0.0, -0.031],
    [0.564, 2.54, 0.0, 0.0, -0.748, 0.0, -0.024],
    [-0.142, 3.58, 0.0, 0.047, -0.700, 0.0, -0.028],
    [-0.677, 3.64, 0.0, 0.069, -0.529, 0.0, -0.032],
    [-0.723, 3.14, 0.0, 0.064, -0.475, 0.0, -0.032],
    [-2.148, 2.56, 0.0, 0.081, 0.0, 1.27, -0.027],
    [-2.707, 3.97, -0.175, 0.126, 0.0, 1.81, 0.0],
    [-2.529, 3.76, -0.174, 0.128, 0.0, 1.55, 0.0],
])
"""Isherwood's surge coefficients ``A0..A6`` at 0, 10, ..., 180 deg (rows)."""

ISHERWOOD_CY = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.096, 0.22, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.176, 0.71, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.225, 1.38, 0.0, 0.023, 0.0, -0.29, 0.0],
    [0.329, 1.82, 0.0, 0.043, 0.0, -0.59, 0.0],
    [1.164, 1.26, 0.121, 0.0, -0.242, -0.95, 0.0],
    [1.163, 0.96, 0.101, 0.0, -0.177, -0.88, 0.0],
    [0.916, 0.53, 0.069, 0.0, 0.0, -0.65, 0.0],
    [0.844, 0.55, 0.082, 0.0, 0.0, -0.54, 0.0],
    [0.889, 0.0, 0.138, 0.0, 0.0, -0.66, 0.0],
    [0.799, 0.0, 0.155, 0.0, 0.0, -0.55, 0.0],
    [0.797, 0.0, 0.151, 0.0, 0.0, -0.55, 0.0],
    [0.996, 0.0, 0.184, 0.0, -0.212, -0.66, 0.34],
    [1.014, 0.0, 0.191, 0.0, -0.280, -0.69, 0.44],
    [0.784, 0.0, 0.166, 0.0, -0.209, -0.53, 0.38],
    [0.536, 0.0, 0.176, -0.029, -0.163, 0.0, 0.27],
    [0.251, 0.0, 0.106, -0.022, 0.0, 0.0, 0.0],
    [0.125, 0.0, 0.046, -0.012, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
])
"""Isherwood's sway coefficients ``B0..B6`` at 0, 10, ..., 180 deg (rows)."""

ISHERWOOD_CN = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0596, 0.061, 0.0, 0.0, 0.0, -0.074],
    [0.1106, 0.204, 0.0, 0.0, 0.0, -0.170],
    [0.2258, 0.245, 0.0, 0.0, 0.0, -0.380],
    [0.2017, 0.457, 0.0, 0.0067, 0.0, -0.472],
    [0.1759, 0.573, 0.0, 0.0118, 0.0, -0.523],
    [0.1925, 0.480, 0.0, 0.0115, 0.0, -0.546],
    [0.2133, 0.315, 0.0, 0.0081, 0.0, -0.526],
    [0.1827, 0.254, 0.0, 0.0053, 0.0, -0.443],
    [0.2627, 0.0, 0.0, 0.0, 0.0, -0.508],
    [0.2102, 0.0, -0.0195, 0.0, 0.0335, -0.492],
    [0.1567, 0.0, -0.0258, 0.0, 0.0497, -0.457],
    [0.0801, 0.0, -0.0311, 0.0, 0.0740, -0.396],
    [-0.0189, 0.0, -0.0488, 0.0101, 0.1128, -0.420],
    [0.0256, 0.0, -0.0422, 0.0100, 0.0889, -0.463],
    [0.0552, 0.0, -0.0381, 0.0109, 0.0689, -0.476],
    [0.0881, 0.0, -0.0306, 0.0091, 0.0366, -0.415],
    [0.0851, 0.0, -0.0122, 0.0025, 0.0, -0.220],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
])
"""Isherwood's yaw coefficients ``C0..C5`` at 0, 10, ..., 180 deg (rows)."""

# Blendermann (1994) per vessel type, as in MSS blendermann94.m (Fossen 2021, Table 10.x):
# CD_t, CD_l_AF(0), CD_l_AF(pi), delta, kappa.
BLENDERMANN_DATA = np.array([
    [0.95, 0.55, 0.60, 0.80, 1.2],
    [0.85, 0.65, 0.55, 0.40, 1.7],
    [0.85, 0.55, 0.50, 0.40, 1.4],
    [0.90, 0.55, 0.55, 0.40, 1.4],
    [0.85, 0.60, 0.65, 0.65, 1.1],
    [0.90, 0.60, 0.80, 0.55, 1.7],
    [1.00, 0.5 * (0.70 + 1.00), 0.5 * (0.75 + 1.10), 0.10, 1.7],
    [0.90, 0.45, 0.50, 0.80, 1.1],
    [0.95, 0.70, 0.70, 0.40, 1.1],
    [0.70, 0.60, 0.65, 0.50, 1.1],
    [0.90, 0.55, 0.80, 0.55, 1.2],
    [0.90, 0.40, 0.40, 0.80, 1.2],
    [0.85, 0.55, 0.65, 0.60, 1.4],
    [0.90, 0.55, 0.60, 0.60, 1.1],
    [0.70, 0.90, 0.55, 0.40, 3.1],
    [0.70, 0.75, 0.55, 0.40, 2.2],
    [0.85, 0.55, 0.55, 0.65, 1.1],
])
"""Blendermann's ``CD_t, CD_lAF(0), CD_lAF(pi), delta, kappa`` of vessel types 1..17 (rows)."""

BLENDERMANN_VESSELS = (
    "car carrier", "cargo vessel, loaded", "cargo vessel, container on deck",
    "container ship, loaded", "destroyer", "diving support vessel", "drilling vessel",
    "ferry", "fishing vessel", "liquified natural gas tanker", "offshore supply vessel",
    "passenger liner", "research vessel", "speed boat", "tanker, loaded",
    "tanker, in ballast", "tender")
"""Blendermann's vessel types; ``vessel_no`` of :func:`blendermann94` is 1-based."""

WIND_MODELS = ("blendermann94", "isherwood72", "none")
"""Wind-load models: their codes in the kernels are 1, 2 and 0."""

GUST_SPECTRA = ("none", "norsok")
"""Gust models: a steady mean wind, or gusts of the NORSOK (Froya) spectrum."""


# ---------------------------------------------------------------------------------------
# Kernels (floats; compile with numba)
# ---------------------------------------------------------------------------------------

@register_jitable
def isherwood_coefficients(gamma_r, loa, beam, alw, afw, a_ss, s, c, m):
    """Isherwood's ``(CX, CY, CN)`` at relative wind angle ``gamma_r`` (rad), as MSS.

    The angle is folded into 0..180 deg as MSS does (``mod 360``, then ``360 - g`` beyond
    180) and the tables are interpolated linearly; the signs of ``Y`` and ``N`` are not in
    the coefficients (MSS multiplies the forces by ``sign(gamma_r)``).  Floats; compiles.
    """
    g = gamma_r * (180.0 / math.pi)
    g = g - 360.0 * math.floor(g / 360.0)
    if g > 180.0:
        g = 360.0 - g
    if not (g >= 0.0 and g <= 180.0):
        return math.nan, math.nan, math.nan
    i = int(g / 10.0)
    if i > 17:
        i = 17
    t = (g - 10.0 * i) / 10.0
    lat = 2.0 * alw / (loa * loa)
    front = 2.0 * afw / (beam * beam)
    slender = loa / beam
    perimeter = s / loa
    centroid = c / loa
    # Accumulated left to right, as MSS writes the sums; tuples, not lists: no allocation.
    fx = (1.0, lat, front, slender, perimeter, centroid, 1.0 * m)
    fy = (1.0, lat, front, slender, perimeter, centroid, a_ss / alw)
    x, y, n = ISHERWOOD_CX, ISHERWOOD_CY, ISHERWOOD_CN
    cx = 0.0
    cy = 0.0
    cn = 0.0
    for j in range(7):
        cx += (x[i, j] + t * (x[i + 1, j] - x[i, j])) * fx[j]
        cy += (y[i, j] + t * (y[i + 1, j] - y[i, j])) * fy[j]
        if j < 6:
            cn += (n[i, j] + t * (n[i + 1, j] - n[i, j])) * fx[j]
    return -cx, cy, cn


@register_jitable
def blendermann_coefficients(gamma_r, afw, alw, sh, sl, loa, cdt, cdl_bow, cdl_stern, delta,
                             kappa):
    """Blendermann's ``(CX, CY, CK, CN)`` at ``gamma_r`` (rad), taken as given (as MSS).

    ``cdt, cdl_bow, cdl_stern, delta, kappa`` are a row of :data:`BLENDERMANN_DATA`; the
    bow value of ``CD_lAF`` applies for ``|gamma_r| <= pi/2``: :func:`blendermann_scaled`
    of the unit vector.  Floats; compiles.
    """
    return blendermann_scaled(gamma_r, math.cos(gamma_r), math.sin(gamma_r), afw, alw, sh,
                              sl, loa, cdt, cdl_bow, cdl_stern, delta, kappa)


@register_jitable
def blendermann_scaled(gamma_r, x, y, afw, alw, sh, sl, loa, cdt, cdl_bow, cdl_stern, delta,
                       kappa):
    """Blendermann's ``(CX, CY, CK, CN)`` at ``gamma_r`` times ``V^2 = x^2 + y^2``, given
    ``(x, y) = V (cos gamma_r, sin gamma_r)`` (floats; compiles).

    MSS's ``CX = -CD_lAF cos / D``, ``CY = CD_t sin / D`` with ``D = 1 - delta/2
    (1 - CD_l / CD_t) sin^2(2 gamma_r)`` are written in the components: ``sin(2 gamma_r)^2
    = 4 x^2 y^2 / V^4``, so ``V^2 CY = CD_t y V V^4 / (V^4 - 2 delta (1 - CD_l/CD_t) x^2
    y^2)``, one square root and one division, in parallel, where the angle's cosine and
    sine would take a root and then three divisions one after the other (the compiled
    loop's wind at every Runge-Kutta stage: ``(x, y)`` is the relative wind).  The bow's
    ``CD_lAF`` applies where ``x >= 0`` (``|gamma_r| <= pi/2``), and the factor of
    ``x^2 y^2`` is written without a division, as ``D V^4 CD_t A_L``.  The angle itself is
    only in ``CN``'s lever ``sl / loa - 0.18 (gamma_r - pi/2)``.  Zero when ``V`` is.
    """
    v2 = x * x + y * y
    if not v2 > 0.0:
        return 0.0, 0.0, 0.0, 0.0
    cdl_af = cdl_bow if x >= 0.0 else cdl_stern
    # D V^4 times CD_t A_L, in which 1 - CD_l / CD_t = (CD_t A_L - CD_lAF A_F) / (CD_t A_L)
    # takes no division (a division of the chosen end's CD_lAF is two per stage).
    drag_l = cdt * alw
    d_v4 = v2 * v2 * drag_l - 2.0 * delta * (drag_l - cdl_af * afw) * (x * x) * (y * y)
    scale = math.sqrt(v2) * (v2 * v2 * drag_l / d_v4)  # the root and the division in parallel
    hm = alw / loa
    cx = -cdl_af * x * scale
    cy = cdt * y * scale
    ck = kappa * (sh / hm) * cy
    cn = ((sl / loa + 0.09 * math.pi) - 0.18 * gamma_r) * cy  # the angle's chain one shorter
    return cx, cy, ck, cn


@register_jitable
def relative_wind_components(u, v, psi, speed_m_s, from_rad):
    """The ship's velocity relative to the air ``(u_rw, v_rw)`` in body axes (m/s).

    ``(u, v) - wind`` with the wind ``-V (cos(beta - psi), sin(beta - psi))`` in body axes,
    expanded in ``cos psi`` and ``sin psi`` as :func:`seapilot.sea.current.current_body`
    is (shared with it in a compiled stage).  Floats or arrays; compiles.
    """
    return relative_wind_components_at(u, v, np.cos(psi), np.sin(psi), speed_m_s, from_rad)


@register_jitable
def relative_wind_components_at(u, v, cos_psi, sin_psi, speed_m_s, from_rad):
    """:func:`relative_wind_components` given the heading's cosine and sine (floats or
    arrays; compiles)."""
    cb = math.cos(from_rad)
    sb = math.sin(from_rad)
    return (u + speed_m_s * (cb * cos_psi + sb * sin_psi),
            v + speed_m_s * (sb * cos_psi - cb * sin_psi))


@register_jitable
def relative_wind(u, v, psi, speed_m_s, from_rad):
    """Relative wind speed (m/s) and angle ``gamma_r`` (rad, MSS's sign) seen by the ship.

    ``u, v`` are the ship's velocities over ground in body axes, ``psi`` its heading;
    ``speed_m_s`` and ``from_rad`` the true wind speed and the compass direction it comes
    from.  The wind velocity in body axes is ``-V (cos(beta - psi), sin(beta - psi))``;
    ``gamma_r = -atan2(v_rw, u_rw)`` with ``(u_rw, v_rw)`` from
    :func:`relative_wind_components`.  Floats or arrays; compiles.
    """
    u_rw, v_rw = relative_wind_components(u, v, psi, speed_m_s, from_rad)
    return np.sqrt(u_rw * u_rw + v_rw * v_rw), -np.arctan2(v_rw, u_rw)


WIND_PARAMETERS = ("loa_m", "beam_m", "lateral_area_m2", "frontal_area_m2",
                   "superstructure_area_m2", "perimeter_m", "centroid_from_bow_m",
                   "mast_groups", "centroid_height_m", "cd_t", "cd_l_bow", "cd_l_stern",
                   "delta", "kappa", "rho_air_kg_m3")
"""Layout of the parameter vector of :func:`wind_force` (:meth:`WindParticulars.vector`)."""


@register_jitable
def wind_force(gamma_r, speed_r, model, p):
    """Wind loads ``(X, Y, K, N)`` for relative wind ``speed_r`` (m/s) at angle ``gamma_r``.

    ``model`` is 1 (Blendermann 1994), 2 (Isherwood 1972) or 0 (none: zeros); ``p`` is the
    :data:`WIND_PARAMETERS` vector.  The angle is wrapped to (-pi, pi] and both models are
    evaluated at ``|gamma_r|`` with ``Y, K, N`` odd and ``X`` even in the angle, i.e. mirror
    symmetry of the ship about its centre plane (MSS's ``isherwood72`` does the same by its
    fold and ``sign``; ``blendermann94``'s formulas hold for 0..pi).  Roll: Blendermann's
    ``K = q CK A_L H_M = kappa s_H Y``; Isherwood has no roll coefficient and ``K = s_H Y``
    (the lateral force at the centroid height) is used.  Floats; compiles; no allocation.
    """
    g = math.pi - (math.pi - gamma_r) % (2.0 * math.pi)
    return _wind_force_at(g, speed_r * math.cos(g), speed_r * math.sin(g), speed_r * speed_r,
                          model, p)


@register_jitable
def _wind_force_at(g, x, y, v2, model, p):
    """:func:`wind_force` at the wrapped angle ``g`` in (-pi, pi] with ``(x, y) = V (cos g,
    sin g)`` and ``v2 = V^2``."""
    if model == 0:
        return 0.0, 0.0, 0.0, 0.0
    a = abs(g)
    loa, alw, afw, sh = p[0], p[2], p[3], p[8]
    q0 = 0.5 * p[14]
    if model == 1:
        sl = 0.5 * loa - p[6]
        # The coefficients times V^2 (q = q0 V^2 is in them), at |g| and the signed y: CY,
        # CK and CN are odd in y, the sign of g; the forces' factors are loop invariants.
        cx, cy, ck, cn = blendermann_scaled(a, x, y, afw, alw, sh, sl, loa, p[9], p[10],
                                            p[11], p[12], p[13])
        return ((q0 * afw) * cx, (q0 * alw) * cy, (q0 * alw * (alw / loa)) * ck,
                (q0 * alw * loa) * cn)
    side = 1.0 if g >= 0.0 else -1.0
    q = q0 * v2
    cx, cy, cn = isherwood_coefficients(a, loa, p[1], alw, afw, p[4], p[5], p[6], p[7])
    f_y = q * cy * alw
    return q * cx * afw, side * f_y, side * sh * f_y, side * q * cn * alw * loa


@register_jitable
def wind_loads(u, v, psi, speed_m_s, from_rad, model, p):
    """Wind loads ``(X, Y, K, N)`` on a ship moving at ``(u, v)`` over ground, heading
    ``psi``, in a true wind ``speed_m_s`` from ``from_rad``: :func:`relative_wind` then
    :func:`wind_force`.  Floats; compiles; no allocation (the engine's per-stage kernel).

    The angle's cosine and sine are the relative wind's components over its speed, and
    its wrap to (-pi, pi] is a comparison (``atan2`` is in [-pi, pi]): two libm calls and
    a modulo fewer per stage than :func:`wind_force` of the angle, which is
    :func:`seapilot.angles.atan2` (libm-free, as the compiled loop's).
    """
    u_rw, v_rw = relative_wind_components(u, v, psi, speed_m_s, from_rad)
    return wind_loads_relative(u_rw, v_rw, atan2(v_rw, u_rw), model, p)


@register_jitable
def wind_loads_relative(u_rw, v_rw, theta, model, p):
    """:func:`wind_loads` of the ship's velocity ``(u_rw, v_rw)`` relative to the air in
    body axes, given ``theta = atan2(v_rw, u_rw)`` in (-pi, pi] (the compiled loop's
    Runge-Kutta stages have it from :func:`seapilot.angles.atan2_near`).  Floats;
    compiles; no allocation.

    ``V (cos gamma_r, sin gamma_r)`` is ``(u_rw, -v_rw)``: no division, and Blendermann's
    coefficients come in them (:func:`blendermann_scaled`).
    """
    g = -theta
    if g <= -math.pi:
        g = math.pi
    # 0 - v_rw, not -v_rw: a head wind's Y, K and N are +0.0, as those of wind_force.
    return _wind_force_at(g, u_rw, 0.0 - v_rw, u_rw * u_rw + v_rw * v_rw, model, p)


def _batch(u, v, psi, speed, from_rad, model, p, out):
    for j in range(u.shape[0]):
        x, y, k, n = wind_loads(u[j], v[j], psi[j], speed[j], from_rad, model, p)
        out[0, j] = x
        out[1, j] = y
        out[2, j] = k
        out[3, j] = n
    return out


_BATCH = None


def wind_loads_batch(u, v, psi, speed_m_s, from_rad: float, model: int,
                     p: np.ndarray) -> np.ndarray:
    """:func:`wind_loads` over runs (1-D arrays), compiled: shape ``(4, n_runs)``.

    The engine's numpy path calls this once per Runge-Kutta stage.

    Examples
    --------
    >>> p = NAVAL_VESSEL_WIND.vector(8.6)
    >>> out = wind_loads_batch(np.array([0.0]), np.array([0.0]), np.array([0.0]),
    ...                        np.array([10.0]), 0.0, 1, p)
    >>> out.shape, bool(out[0, 0] < 0), float(out[3, 0])
    ((4, 1), True, 0.0)
    """
    global _BATCH
    if _BATCH is None:
        from ..jitcache import kernel_jit

        _BATCH = kernel_jit(error_model="numpy")(_batch)
    u = np.ascontiguousarray(u, dtype=float)
    out = np.empty((4, u.shape[0]))
    return _BATCH(u, np.ascontiguousarray(v, dtype=float),
                  np.ascontiguousarray(psi, dtype=float),
                  np.ascontiguousarray(speed_m_s, dtype=float), float(from_rad), int(model),
                  np.ascontiguousarray(p, dtype=float), out)


# ---------------------------------------------------------------------------------------
# MSS-compatible functions
# ---------------------------------------------------------------------------------------

def _scalar_or_array(values: list[float], shape: tuple[int, ...]):
    return float(values[0]) if shape == () else np.asarray(values, dtype=float).reshape(shape)


def isherwood72(gamma_r, V_r, Loa, B, ALw, AFw, A_SS, S, C, M):  # noqa: N803 - MSS names
    """Isherwood (1972) wind loads of a merchant ship, as MSS ``isherwood72.m``.

    Parameters
    ----------
    gamma_r : float or array_like
        Relative wind angle, rad (MSS's sign: ``-atan2(v_rw, u_rw)``, 0 head wind).
    V_r : float
        Relative wind speed, m/s.
    Loa, B : float
        Length overall and beam, m.
    ALw, AFw, A_SS : float
        Lateral, frontal and lateral superstructure projected areas, m^2.
    S : float
        Length of the perimeter of the lateral projection, excluding the waterline and
        slender bodies such as masts, m.
    C : float
        Distance from the bow of the centroid of the lateral projected area, m.
    M : float
        Number of distinct groups of masts or king posts seen in lateral projection.

    Returns
    -------
    tau_w : ndarray, shape (3,) or (3, n)
        ``[tauX, tauY, tauN]`` (N, N, N m), with air density 1.224 kg/m^3.
    CX, CY, CN : float or ndarray
        The wind coefficients (``CY``, ``CN`` without the ``sign(gamma_r)`` of the forces).

    Notes
    -----
    A 1:1 port: same argument order, units and outputs; ``tau_w`` is MSS's column as a
    1-D array.  For an array of angles each one is folded into 0..180 deg on its own;
    MSS folds a vector only when all its angles exceed 180 deg (else NaN beyond 180).

    Examples
    --------
    >>> tau, cx, cy, cn = isherwood72(math.radians(30), 20, 100, 30, 900, 300, 100, 100,
    ...                               50, 2)
    >>> [round(float(t)) for t in tau], round(cx, 4)   # MSS in Octave: the same
    ([-60945, 89244, 1760357], -0.8299)
    """
    angles = np.asarray(gamma_r, dtype=float)
    tau, cx, cy, cn = [], [], [], []
    for g in angles.reshape(-1):
        x, y, n = isherwood_coefficients(float(g), Loa, B, ALw, AFw, A_SS, S, C, M)
        q = 0.5 * RHO_AIR_KG_M3 * V_r**2
        sign = float(np.sign(g))
        tau.append((q * x * AFw, q * y * ALw * sign, q * n * ALw * Loa * sign))
        cx.append(x)
        cy.append(y)
        cn.append(n)
    tau_w = np.asarray(tau, dtype=float).T
    if angles.shape == ():
        tau_w = tau_w[:, 0]
    return (tau_w, _scalar_or_array(cx, angles.shape), _scalar_or_array(cy, angles.shape),
            _scalar_or_array(cn, angles.shape))


def blendermann94(gamma_r, V_r, AFw, ALw, sH, sL, Loa, vessel_no):  # noqa: N803 - MSS names
    """Blendermann (1994) wind loads of a ship type, as MSS ``blendermann94.m``.

    Parameters
    ----------
    gamma_r : float or array_like
        Relative wind angle, rad (MSS's sign; taken as given, not wrapped).
    V_r : float
        Relative wind speed, m/s.
    AFw, ALw : float
        Frontal and lateral projected areas, m^2 (this order, as MSS).
    sH : float
        Height of the centroid of ``ALw`` above the waterline, m (MSS's help text swaps the
        words "horizontal" and "vertical"; its formula ``CK = kappa sH / H_M CY`` uses the
        height).
    sL : float
        Longitudinal distance of the centroid of ``ALw`` from the main (midship) section,
        positive forward, m.
    Loa : float
        Length overall, m.
    vessel_no : int
        Vessel type 1..17 (:data:`BLENDERMANN_VESSELS`).

    Returns
    -------
    tau_w : ndarray, shape (3,) or (3, n)
        ``[tauX, tauY, tauN]`` (N, N, N m), air density 1.224 kg/m^3.
    CX, CY, CK, CN : float or ndarray
        The wind coefficients (``CK`` is returned, as by MSS, but has no force in
        ``tau_w``).

    Examples
    --------
    >>> tau, cx, cy, ck, cn = blendermann94(math.radians(90), 20, 160.7, 434.8, 5.1, 1.48,
    ...                                     55.0, 13)
    >>> round(float(tau[1])), round(cy, 3)             # MSS in Octave: the same
    (90473, 0.85)
    """
    no = int(vessel_no)
    if not (1 <= no <= BLENDERMANN_DATA.shape[0]) or no != vessel_no:
        raise ValueError(f"vessel_no must be an integer 1..{BLENDERMANN_DATA.shape[0]}, "
                         f"got {vessel_no!r}")
    row = BLENDERMANN_DATA[no - 1]
    angles = np.asarray(gamma_r, dtype=float)
    tau, cx, cy, ck, cn = [], [], [], [], []
    for g in angles.reshape(-1):
        x, y, k, n = blendermann_coefficients(float(g), AFw, ALw, sH, sL, Loa, *row)
        q = 0.5 * RHO_AIR_KG_M3 * V_r**2
        tau.append((q * x * AFw, q * y * ALw, q * n * ALw * Loa))
        cx.append(x)
        cy.append(y)
        ck.append(k)
        cn.append(n)
    tau_w = np.asarray(tau, dtype=float).T
    if angles.shape == ():
        tau_w = tau_w[:, 0]
    return (tau_w, *(_scalar_or_array(c, angles.shape) for c in (cx, cy, ck, cn)))


# ---------------------------------------------------------------------------------------
# The ship's wind particulars, the gust spectrum and the wind field
# ---------------------------------------------------------------------------------------

_POSITIVE = dict(low=0.0, low_open=True)
WIND_PARTICULARS_RANGES = {
    "loa_m": Range(**_POSITIVE, unit="m"),
    "lateral_area_m2": Range(**_POSITIVE, unit="m^2"),
    "frontal_area_m2": Range(**_POSITIVE, unit="m^2"),
    "superstructure_area_m2": Range(low=0.0, unit="m^2"),
    "perimeter_m": Range(**_POSITIVE, unit="m"),
    "centroid_from_bow_m": Range(low=0.0, unit="m"),
    "mast_groups": Range(0.0, 20.0),
    "centroid_height_m": Range(low=0.0, unit="m"),
    "blendermann_vessel": Range(1.0, 17.0),
}


@dataclass(frozen=True)
class WindParticulars:
    """A ship's wind particulars (above-water geometry), SI units.

    Parameters
    ----------
    loa_m : float
        Length overall.
    lateral_area_m2, frontal_area_m2 : float
        Lateral and frontal projected areas above the waterline (``A_Lw``, ``A_Fw``).
    superstructure_area_m2 : float
        Lateral projected area of the superstructure (Isherwood's ``A_SS``).
    perimeter_m : float
        Perimeter of the lateral projection without the waterline and slender bodies
        (Isherwood's ``S``).
    centroid_from_bow_m : float
        Distance of the centroid of ``A_Lw`` from the bow (Isherwood's ``C``); Blendermann's
        ``s_L = L_oa / 2 - C`` (from midships, positive forward).
    mast_groups : int
        Distinct groups of masts or king posts (Isherwood's ``M``).
    centroid_height_m : float
        Height of the centroid of ``A_Lw`` above the waterline (Blendermann's ``s_H``).
    blendermann_vessel : int
        Blendermann vessel type 1..17 (:data:`BLENDERMANN_VESSELS`).
    """

    loa_m: float
    lateral_area_m2: float
    frontal_area_m2: float
    superstructure_area_m2: float
    perimeter_m: float
    centroid_from_bow_m: float
    mast_groups: int
    centroid_height_m: float
    blendermann_vessel: int

    def __post_init__(self) -> None:
        check_ranges(self, WIND_PARTICULARS_RANGES)
        for name in ("mast_groups", "blendermann_vessel"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer):
                raise ParameterError("WindParticulars", name,
                                     f"must be an integer, got {value!r}", "an integer")
        if self.superstructure_area_m2 > self.lateral_area_m2:
            raise ParameterError("WindParticulars", "superstructure_area_m2",
                                 f"must be <= lateral_area_m2 ({self.lateral_area_m2:g}), "
                                 f"got {self.superstructure_area_m2:g}",
                                 "<= lateral_area_m2")
        if self.centroid_from_bow_m > self.loa_m:
            raise ParameterError("WindParticulars", "centroid_from_bow_m",
                                 f"must be <= loa_m ({self.loa_m:g}), got "
                                 f"{self.centroid_from_bow_m:g}", "<= loa_m")

    def vector(self, beam_m: float, rho_air_kg_m3: float = RHO_AIR_KG_M3) -> np.ndarray:
        """The :data:`WIND_PARAMETERS` vector of :func:`wind_force` (the beam is the hull's)."""
        row = BLENDERMANN_DATA[self.blendermann_vessel - 1]
        return np.array([self.loa_m, beam_m, self.lateral_area_m2, self.frontal_area_m2,
                         self.superstructure_area_m2, self.perimeter_m,
                         self.centroid_from_bow_m, float(self.mast_groups),
                         self.centroid_height_m, *row, rho_air_kg_m3])


NAVAL_VESSEL_WIND = WindParticulars(
    loa_m=54.0, lateral_area_m2=230.0, frontal_area_m2=50.0, superstructure_area_m2=90.0,
    perimeter_m=106.0, centroid_from_bow_m=25.0, mast_groups=1, centroid_height_m=2.6,
    blendermann_vessel=5)
"""Wind particulars of the naval vessel: an explicit estimate, not published data.

Neither the paper nor the MSS data set gives the above-water geometry.  The estimate is a
Flyvefisken-class (Standard Flex 300) patrol vessel, the class of Blanke & Christensen's
ship: 54 m overall (51.5 m between perpendiculars), a mean hull freeboard of 2.6 m
(140 m^2 lateral, 22 m^2 frontal over the 8.6 m beam), a 24 m x 3.2 m deckhouse (77 m^2
lateral, 22 m^2 frontal) and a mast and funnel (15 m^2 lateral): ``A_Lw`` 230 m^2,
``A_Fw`` 50 m^2, ``A_SS`` 90 m^2; centroid 2.6 m above the waterline (the area-weighted
heights 1.3, 4.2 and 7 m) and 25 m from the bow (2 m forward of midships: the deckhouse
is forward); perimeter 106 m; one mast group; Blendermann type 5 (destroyer), the nearest
of his types.  docs/environment.md states the same.
"""


@dataclass(frozen=True)
class FroyaSpectrum:
    """The NORSOK N-003 (Froya, Andersen & Lovseth) spectrum of the longitudinal gusts.

    ``S(f) = 320 (U0/10)^2 (z/10)^0.45 / (1 + f~^n)^(5/(3n))``,
    ``f~ = 172 f (z/10)^(2/3) (U0/10)^(-3/4)``, ``n = 0.468``, with ``U0`` the one-hour
    mean wind speed at 10 m (m/s), ``f`` in Hz and ``S`` in (m/s)^2/Hz (NORSOK N-003,
    DNV-RP-C205 section 2.3).  It was fitted to wind over the sea, has the energy of the
    slow gusts that drive a ship's yaw (a flat low-frequency end, where Davenport's and
    Harris's spectra, fitted over land, go to zero or peak too high), and is the spectrum
    the offshore standards prescribe: hence seapilot's choice.

    Parameters
    ----------
    mean_speed_m_s : float
        ``U0``, the one-hour mean at 10 m, m/s (>= 0).
    height_m : float
        Height ``z`` of the point, m (10: the reference height of the wind coefficients).

    Examples
    --------
    >>> s = FroyaSpectrum(20.0)
    >>> round(float(s.density(0.0)), 1), round(s.variance() ** 0.5 / 20.0, 3)
    (1280.0, 0.133)
    """

    mean_speed_m_s: float
    height_m: float = 10.0
    n: float = 0.468

    def __post_init__(self) -> None:
        check_ranges(self, {"mean_speed_m_s": Range(0.0, 100.0, unit="m/s"),
                            "height_m": Range(low=0.0, low_open=True, high=500.0, unit="m")})

    def density(self, f_hz):
        """``S(f)``, (m/s)^2/Hz, at frequencies ``f_hz`` (Hz, >= 0)."""
        u0, z, n = self.mean_speed_m_s, self.height_m, self.n
        f = np.asarray(f_hz, dtype=float)
        if u0 == 0.0:
            return np.zeros_like(f)
        ft = 172.0 * f * (z / 10.0) ** (2.0 / 3.0) * (u0 / 10.0) ** -0.75
        return 320.0 * (u0 / 10.0) ** 2 * (z / 10.0) ** 0.45 / (1.0 + ft**n) ** (5.0 / (3.0 * n))

    def variance(self, f_low_hz: float = 0.0, f_high_hz: float = math.inf) -> float:
        """``int S df`` over ``[f_low, f_high]``, (m/s)^2; closed form over all frequencies.

        Over ``[0, inf)`` ``S(0) / a * Gamma(1 + 1/n) Gamma(2/(3n)) / Gamma(5/(3n))`` with
        ``a`` the factor of ``f`` in ``f~``; over a band, Gauss-Legendre quadrature on
        logarithmic panels.
        """
        u0, z, n = self.mean_speed_m_s, self.height_m, self.n
        if u0 == 0.0:
            return 0.0
        if f_low_hz == 0.0 and math.isinf(f_high_hz):
            a = 172.0 * (z / 10.0) ** (2.0 / 3.0) * (u0 / 10.0) ** -0.75
            return float(self.density(0.0) / a * math.gamma(1.0 + 1.0 / n)
                         * math.gamma(2.0 / (3.0 * n)) / math.gamma(5.0 / (3.0 * n)))
        low = max(f_low_hz, 1e-9)
        edges = np.geomspace(low, f_high_hz, 400)
        total = self.band_integrals(edges).sum()
        if f_low_hz == 0.0:
            total += self.band_integrals(np.array([0.0, low]))[0]
        return float(total)

    def band_integrals(self, edges_hz: np.ndarray) -> np.ndarray:
        """``int S df`` over each band between consecutive ``edges_hz`` (16-point Gauss)."""
        x, w = np.polynomial.legendre.leggauss(16)
        lo, hi = edges_hz[:-1, None], edges_hz[1:, None]
        f = 0.5 * (hi - lo) * x[None, :] + 0.5 * (hi + lo)
        return (0.5 * (hi - lo)[:, 0]) * (self.density(f) @ w)


@dataclass(frozen=True)
class WindField:
    """The true wind at a ship: a mean speed and direction, optional gusts, the load model.

    Parameters
    ----------
    speed_m_s : float
        Mean wind speed ``U0`` (one-hour mean at 10 m), m/s.
    from_rad : float
        Compass direction the wind comes from (NED), rad.
    model : {"blendermann94", "isherwood72", "none"}
        Wind-load coefficients.
    gusts : {"none", "norsok"}
        Steady wind, or longitudinal gusts of the :class:`FroyaSpectrum` (the direction
        stays the mean one).
    particulars : WindParticulars
        The ship's above-water geometry.
    beam_m : float
        The hull's beam (Isherwood's ``B``).
    n_components : int
        Gust components (random-in-bin frequencies on logarithmic bins).
    f_low_hz, f_high_hz : float
        Band of the gusts: from the one-hour averaging period of ``U0`` (1/3600 Hz) to
        1 Hz (a ship does not yaw to faster gusts; the band's variance is what the
        realisation has).

    Examples
    --------
    >>> from seapilot.seeding import generator
    >>> w = WindField(15.0, 0.0, gusts="norsok")
    >>> v = w.speed_series(0.5, 1201, generator(0, "wind"))
    >>> v.shape, bool(abs(v.mean() - 15.0) < 5.0)
    ((1201,), True)
    """

    speed_m_s: float
    from_rad: float
    model: str = "blendermann94"
    gusts: str = "none"
    particulars: WindParticulars = NAVAL_VESSEL_WIND
    beam_m: float = 8.6
    n_components: int = 200
    f_low_hz: float = 1.0 / 3600.0
    f_high_hz: float = 1.0

    def __post_init__(self) -> None:
        check_ranges(self, {"speed_m_s": Range(0.0, 100.0, unit="m/s"),
                            "from_rad": Range(unit="rad"),
                            "beam_m": Range(low=0.0, low_open=True, unit="m"),
                            "n_components": Range(10.0, 5000.0),
                            "f_low_hz": Range(low=0.0, low_open=True, unit="Hz")})
        if self.model not in WIND_MODELS:
            raise ParameterError("WindField", "model", f"must be one of "
                                 f"{', '.join(WIND_MODELS)}, got {self.model!r}",
                                 ", ".join(WIND_MODELS))
        if self.gusts not in GUST_SPECTRA:
            raise ParameterError("WindField", "gusts", f"must be one of "
                                 f"{', '.join(GUST_SPECTRA)}, got {self.gusts!r}",
                                 ", ".join(GUST_SPECTRA))
        if not self.f_high_hz > self.f_low_hz:
            raise ParameterError("WindField", "f_high_hz", f"must be > f_low_hz "
                                 f"({self.f_low_hz:g}), got {self.f_high_hz!r}", "> f_low_hz")

    @property
    def model_code(self) -> int:
        """The model's code in :func:`wind_force` (0 none, 1 Blendermann, 2 Isherwood)."""
        return {"none": 0, "blendermann94": 1, "isherwood72": 2}[self.model]

    def parameter_vector(self) -> np.ndarray:
        """The :data:`WIND_PARAMETERS` vector of the ship."""
        return self.particulars.vector(self.beam_m)

    @property
    def spectrum(self) -> FroyaSpectrum:
        """The gust spectrum at the mean speed."""
        return FroyaSpectrum(self.speed_m_s)

    def gust_variance(self) -> float:
        """Variance of the realised gusts, (m/s)^2: the spectrum's integral over the band
        (0 without gusts)."""
        if self.gusts == "none":
            return 0.0
        return self.spectrum.variance(self.f_low_hz, self.f_high_hz)

    def gust_components(self, rng: np.random.Generator):
        """Frequencies (rad/s), amplitudes (m/s) and phases (rad) of the gust components.

        Logarithmic bins over the band, one component per bin at a uniformly random
        frequency within it, with the amplitude ``sqrt(2 int_bin S df)`` and a uniformly
        random phase: every realisation's ensemble variance is the band integral.
        """
        edges = np.geomspace(self.f_low_hz, self.f_high_hz, self.n_components + 1)
        f = edges[:-1] + rng.random(self.n_components) * np.diff(edges)
        phase = rng.uniform(0.0, 2.0 * math.pi, self.n_components)
        amplitude = np.sqrt(2.0 * self.spectrum.band_integrals(edges))
        return 2.0 * math.pi * f, amplitude, phase

    def speed_series(self, step_s: float, n_samples: int,
                     rng: np.random.Generator) -> np.ndarray:
        """The wind speed at ``t = k step_s``, ``k < n_samples``: mean plus gusts, m/s.

        Without gusts the mean alone (no draw from ``rng``).
        """
        if self.gusts == "none" or self.speed_m_s == 0.0:
            return np.full(n_samples, float(self.speed_m_s))
        from .waves import synthesise

        omega, amplitude, phase = self.gust_components(rng)
        gust = synthesise(omega, (amplitude * np.exp(1j * phase))[None, :], step_s, n_samples)
        return self.speed_m_s + gust[0]
