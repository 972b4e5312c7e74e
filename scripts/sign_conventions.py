"""Draw seapilot's sign conventions: rudder and turn, heading orders, wave heading.

The figure of ``docs/first-scenario.md`` (conventions in ``docs/model.md`` section 11)::

    python scripts/sign_conventions.py --out docs/fig_sign_conventions.png

Everything drawn is read off the code, not typed in: the turn direction of a positive
rudder is the sign of ``a3`` (``seapilot.models.vessel.YawModel``), and the wave arrows use the
propagation direction ``(cos chi, sin chi)`` in ship axes (x forward, y starboard) of the
incident-wave pressure in ``seapilot.sea.froudekrylov``.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import FancyArrowPatch, Polygon

from seapilot.models.vessel import YawModel

# Hull outline in ship axes (x forward, y starboard), metres of a 51.5 m, 8.6 m ship.
_HULL_X = np.array([25.75, 20.0, 8.0, -22.0, -25.75, -25.75, -22.0, 8.0, 20.0])
_HULL_Y = np.array([0.0, 3.2, 4.3, 4.3, 3.6, -3.6, -4.3, -4.3, -3.2])


def _to_plot(x, y, psi: float = 0.0):
    """Ship axes (x forward, y starboard) at heading psi -> plot (east right, north up)."""
    north = x * math.cos(psi) - y * math.sin(psi)
    east = x * math.sin(psi) + y * math.cos(psi)
    return east, north


def _hull(ax, psi: float = 0.0, **style) -> None:
    east, north = _to_plot(_HULL_X, _HULL_Y, psi)
    ax.add_patch(Polygon(np.column_stack([east, north]), closed=True,
                         **({"fc": "#dfe7ef", "ec": "#34495e", "lw": 1.2} | style)))


def _arrow(ax, start, end, colour="k", rad=0.0, lw=1.6, **kw) -> None:
    ax.add_patch(FancyArrowPatch(start, end, arrowstyle="-|>", mutation_scale=14, lw=lw,
                                 color=colour, connectionstyle=f"arc3,rad={rad}", **kw))


def _frame(ax, title: str) -> None:
    ax.set_aspect("equal")
    ax.set_xlim(-45, 45)
    ax.set_ylim(-45, 48)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=11)


def figure() -> Figure:
    """The three-panel figure of the sign conventions."""
    a3 = YawModel().coefficients.a3
    turn = "port" if a3 < 0 else "starboard"  # sign of r for a positive rudder
    fig = Figure(figsize=(12, 4.6), layout="constrained")
    ax_rud, ax_psi, ax_wave = fig.subplots(1, 3)

    # (a) rudder and turn
    _frame(ax_rud, "rudder: positive delta turns to " + turn)
    _hull(ax_rud)
    _arrow(ax_rud, (0, 0), (0, 14), lw=1.0)
    ax_rud.text(1.5, 12, "x (forward)", fontsize=8)
    _arrow(ax_rud, (0, 0), (12, 0), lw=1.0)
    ax_rud.text(6, -3.5, "y (starboard)", fontsize=8)
    # Rudder blade at the stern, trailing edge deflected to port by delta > 0.
    delta = math.radians(25.0)
    stock = np.array([-25.75, 0.0])
    tail = stock + 7.0 * np.array([-math.cos(delta), -math.sin(delta)])
    e0, n0 = _to_plot(*stock)
    e1, n1 = _to_plot(*tail)
    ax_rud.plot([e0, e1], [n0, n1], color="#c0392b", lw=4, solid_capstyle="round")
    ax_rud.text(e1 - 16, n1 - 5, "delta > 0:\ntrailing edge\nto port", fontsize=8,
                color="#c0392b")
    side = -1.0 if a3 < 0 else 1.0  # bow swings to port for a3 < 0
    _arrow(ax_rud, _to_plot(-25.75, 0.0)[::1], (-side * 12.0, -30.0), colour="#c0392b", lw=1.2)
    ax_rud.text(-side * 12.0 + 1, -36, "force on\nthe stern", fontsize=8, color="#c0392b")
    _arrow(ax_rud, (0, 33), (side * 22, 27), colour="#2471a3", rad=0.25)
    ax_rud.text(side * 22, 36, f"r < 0 (a3 = {a3:.4f} < 0)" if a3 < 0 else "r > 0",
                fontsize=8, color="#2471a3", ha="center")

    # (b) heading and orders
    _frame(ax_psi, "heading: psi clockwise from north")
    psi = math.radians(30.0)
    _hull(ax_psi, 0.0, fc="none", ls="--", ec="#95a5a6")
    _hull(ax_psi, psi)
    ax_psi.plot([0, 0], [0, 40], color="k", lw=0.8)
    ax_psi.text(-1, 42, "north (psi = 0)", fontsize=8, ha="right")
    bow = _to_plot(38.0, 0.0, psi)
    ax_psi.plot([0, bow[0]], [0, bow[1]], color="#2471a3", lw=0.8)
    _arrow(ax_psi, (0, 32), _to_plot(32.0, 0.0, psi), colour="#2471a3", rad=-0.2)
    ax_psi.text(22, 30, "psi > 0, r > 0:\nto starboard", fontsize=8, color="#2471a3")
    ax_psi.text(-43, -40, "[reference] heading_changes_deg = [30.0]\norders 30 deg to "
                "starboard;\nheading error = psi - psi_d", fontsize=8)

    # (c) wave heading
    _frame(ax_wave, "wave heading chi (direction the waves travel)")
    _hull(ax_wave)
    for chi_deg, label in ((0, "0: following"), (90, "90: beam,\nfrom port"),
                           (135, "135: from the port bow\n(the paper)"), (180, "180: head")):
        chi = math.radians(chi_deg)
        travel = np.array([math.cos(chi), math.sin(chi)])  # ship axes, froudekrylov
        start = -34.0 * travel
        end = -14.0 * travel
        s_e, s_n = _to_plot(*start)
        e_e, e_n = _to_plot(*end)
        colour = "#c0392b" if chi_deg == 135 else "#2471a3"
        _arrow(ax_wave, (s_e, s_n), (e_e, e_n), colour=colour, lw=2.0)
        offset = {0: (0, -6), 90: (-2, 3), 135: (-2, 3), 180: (0, 2)}[chi_deg]
        ax_wave.text(s_e + offset[0], s_n + offset[1], label, fontsize=8, color=colour,
                     ha="center", va="bottom" if offset[1] > 0 else "top")
    return fig


def main(argv: list[str] | None = None) -> int:
    """Write the figure to ``--out``.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments.

    Returns
    -------
    int
        Exit status.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="fig_sign_conventions.png",
                        help="PNG file to write (default fig_sign_conventions.png in the "
                             "current folder)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure().savefig(out, dpi=100)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
