"""Froude-Krylov yaw moment of a wall-sided box: a wave moment for any vessel.

A vessel without a strip-theory RAO table still needs a first-order wave yaw moment.  The
Froude-Krylov moment integrates the undisturbed incident-wave pressure over the hull; for
a wall-sided box ``L x B x T`` in deep water it has a closed form, derived here and checked
against numerical pressure integration in the tests.

Incident wave of amplitude ``zeta_a`` and frequency ``w`` (``k = w^2 / g``) from heading
``chi`` (0 following seas, 180 head seas), ship axes x forward, y starboard, z up,
free surface at z = 0:  ``p = rho g zeta_a e^{kz} cos(w t - k x cos chi - k y sin chi)``.
The pressure on the side walls gives a sway force per unit length whose first moment, and
the pressure on the end walls gives a surge force per unit breadth whose first moment,
add to::

    N(t) = 2 rho g zeta_a (1 - e^{-kT}) / k * [ sin(a) I(b, L) - sin(c) I(d, B) ] cos(w t)

    a = k (B/2) sin chi,  b = k cos chi,  c = k (L/2) cos chi,  d = k sin chi,
    I(q, l) = 2 [ sin(q l/2) / q^2 - (l/2) cos(q l/2) / q ]      (I -> 0 as q -> 0)

The RAO is real (in phase or in anti-phase with the elevation at amidships).  It vanishes
in head, following and beam seas, as the symmetry of the box requires.  A real hull is
finer than its box: :class:`FroudeKrylovRao` scales the moment by the block coefficient
``C_b = displacement / (L B T)`` as a first correction (diffraction is neglected).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from .waves import GRAVITY_M_S2

__all__ = ["box_yaw_moment_rao", "FroudeKrylovRao"]


def _first_moment_integral(q, length):
    """``I(q, l) = integral_{-l/2}^{l/2} x sin(q x) dx``, with its small-q limit."""
    q = np.asarray(q, dtype=float)
    half = 0.5 * length
    with np.errstate(divide="ignore", invalid="ignore"):
        exact = 2.0 * (np.sin(q * half) / q**2 - half * np.cos(q * half) / q)
    series = 2.0 * q * half**3 / 3.0 - q**3 * half**5 / 15.0  # Taylor, for |q l| << 1
    return np.where(np.abs(q * half) < 1e-3, series, exact)


def box_yaw_moment_rao(omega, length_m: float, beam_m: float, draft_m: float,
                       heading_rad: float, rho_kg_m3: float = 1025.0,
                       gravity_m_s2: float = GRAVITY_M_S2):
    """Froude-Krylov yaw-moment RAO of a wall-sided box, N m per metre of wave amplitude.

    Parameters
    ----------
    omega : array_like
        Wave frequencies, rad/s (deep water: ``k = w^2 / g``).
    length_m, beam_m, draft_m : float
        Box dimensions.
    heading_rad : float
        Wave heading (0 following, pi head seas).
    rho_kg_m3, gravity_m_s2 : float
        Water density and gravity.

    Returns
    -------
    ndarray
        Signed real RAO (the moment is ``RAO * zeta_a * cos(w t)`` for an elevation
        ``zeta_a cos(w t)`` at amidships).

    Examples
    --------
    >>> import math
    >>> abs(float(box_yaw_moment_rao(0.8, 51.5, 8.6, 2.3, math.pi))) < 1e-6  # head seas
    True
    """
    w = np.asarray(omega, dtype=float)
    k = w**2 / gravity_m_s2
    s, c = math.sin(heading_rad), math.cos(heading_rad)
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = np.where(k > 0, (1.0 - np.exp(-k * draft_m)) / k, draft_m)
    side = np.sin(k * 0.5 * beam_m * s) * _first_moment_integral(k * c, length_m)
    ends = np.sin(k * 0.5 * length_m * c) * _first_moment_integral(k * s, beam_m)
    return 2.0 * rho_kg_m3 * gravity_m_s2 * depth * (side - ends)


@dataclass(frozen=True)
class FroudeKrylovRao:
    """A yaw-moment RAO callable like :class:`~seapilot.sea.waves.RaoTable`, from a box.

    Parameters
    ----------
    length_m, beam_m, draft_m : float
        Hull dimensions (L_pp, beam, draft).
    block_coefficient : float
        ``C_b`` scaling the box moment (``displacement / (L B T)``).
    rho_kg_m3 : float
        Water density.
    """

    length_m: float
    beam_m: float
    draft_m: float
    block_coefficient: float = 1.0
    rho_kg_m3: float = 1025.0

    def __post_init__(self) -> None:
        units = {"length_m": "m", "beam_m": "m", "draft_m": "m", "rho_kg_m3": "kg/m^3"}
        for name, unit in units.items():
            value = getattr(self, name)
            if not (value > 0 and math.isfinite(value)):
                raise ParameterError("FroudeKrylovRao", name,
                                     f"must be > 0 {unit} and finite, got {value!r}", f"> 0 {unit}")
        if not 0 < self.block_coefficient <= 1:
            raise ParameterError("FroudeKrylovRao", "block_coefficient",
                                 f"must be in (0, 1], got {self.block_coefficient!r}", "(0, 1]")

    @classmethod
    def for_vessel(cls, vessel) -> FroudeKrylovRao:
        """The box of a :class:`~seapilot.models.vessel.VesselParticulars`, scaled by its C_b."""
        cb = vessel.displacement_m3 / (vessel.lpp_m * vessel.beam_m * vessel.draft_m)
        return cls(vessel.lpp_m, vessel.beam_m, vessel.draft_m, min(cb, 1.0), vessel.rho_kg_m3)

    def __call__(self, omega, speed_m_s: float, heading_rad: float) -> np.ndarray:
        """Complex RAO at wave frequencies (speed enters only through the encounter
        frequency of the realisation, as in the Froude-Krylov approximation)."""
        rao = box_yaw_moment_rao(omega, self.length_m, self.beam_m, self.draft_m, heading_rad,
                                 self.rho_kg_m3)
        return self.block_coefficient * rao.astype(complex)
