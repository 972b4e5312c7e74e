"""``seapilot ships [--design]``: the ship library, its particulars, sources and design models."""

from __future__ import annotations

import argparse

from ..ships.library import SHIPS
from ..units import KNOT_M_S

__all__ = ["add_ships_arguments", "ships_table", "cmd_ships"]


def add_ships_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``seapilot ships``."""
    parser.add_argument("--design", action="store_true",
                        help="also derive each ship's design model (Nomoto K, T, eq. (6) "
                             "a1..a4) at its nominal speed (default: particulars only)")


def _value(v, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def ships_table(design: bool = False) -> str:
    """The library as text: one block per ship.

    Examples
    --------
    >>> print(ships_table().splitlines()[0])
    naval_vessel: 51.5 m naval patrol vessel, the paper's (1-DOF yaw (eq. 6))
    """
    lines = []
    for e in SHIPS.values():
        lines.append(f"{e.name}: {e.title} ({e.model})")
        lines.append(f"    L {_value(e.length_m, '.2f')} m, B {_value(e.beam_m, '.2f')} m, "
                     f"T {_value(e.draft_m, '.2f')} m, mass {_value(e.mass_t, ',.0f')} t, "
                     f"nominal {e.nominal_speed_m_s:.3f} m/s "
                     f"({e.nominal_speed_m_s / KNOT_M_S:.2f} kn)")
        lines.append(f"    steering: {e.max_rudder_deg:g} deg, {e.max_rudder_rate_deg_s:g} deg/s, "
                     f"servo {e.steering_time_constant_s:g} s, dead band "
                     f"{e.steering_dead_band_deg:g} deg")
        lines.append(f"    source: {e.source}")
        if design:
            d = e.design()
            c = e.coefficients()
            lines.append(f"    design (linearisation): K {d.K_per_s:.4g} 1/s, T {d.T_s:.4g} s "
                         f"(T1 {d.T1_s:.4g}, T2 {d.T2_s:.4g}, T3 {d.T3_s:.4g} s)")
            lines.append(f"    controllers use: a1 {c.a1:.4g} 1/s, a2 {c.a2:.4g} 1/rad, "
                         f"a3 {c.a3:.4g} 1/s^2, a4 {c.a4:.4g} 1/(kg m^2)")
    return "\n".join(lines)


def cmd_ships(args) -> int:
    """Print the library; exit status 0."""
    print(ships_table(design=args.design))
    return 0
