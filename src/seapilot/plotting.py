"""Figures: the paper's Figures 3-8 and general time-series plots.

Built on :class:`matplotlib.figure.Figure` directly (no pyplot state), so plotting works
under any backend, in threads, and in headless CI.  Every axis is labelled with its unit;
angles are shown in degrees, moments in MN m.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .metrics import rudder_psd
from .vessel import hydrodynamic_moment, rudder_moment

__all__ = ["COLOURS", "LABELS", "controller_label", "controller_colour", "ZOOM_S",
           "figure_wave_disturbance", "figure_yaw", "figure_rudder", "figure_rudder_spectrum",
           "figure_rudder_moment", "figure_hydrodynamic_moment", "figure_roll",
           "save_paper_figures", "figure_course_change"]

COLOURS = {"smc_ndo": "#1b9e77", "asmc": "#d95f02", "smc": "#7570b3", "pid": "#e7298a",
           "lqr": "#66a61e"}
LABELS = {"smc_ndo": "SMCNDO", "asmc": "ASMC", "smc": "SMC", "pid": "PID", "lqr": "LQR"}


def controller_label(name: str) -> str:
    """Display label of a controller (``"smc_ndo"`` -> ``"SMCNDO"``)."""
    return LABELS.get(name, name)


def controller_colour(name: str) -> str | None:
    """Plot colour of a controller (None: matplotlib's next colour)."""
    return COLOURS.get(name)


ZOOM_S = 100.0
"""Length of the zoomed window under each full-run time series."""


def _zoom_window(t) -> tuple[float, float]:
    end = float(t[-1])
    return (max(0.0, end - ZOOM_S), end)


def figure_wave_disturbance(results, run: int = 0) -> Figure:
    """Fig. 3: wave elevation, wave yaw moment and the NDO estimate (last 100 s zoomed)."""
    fig = Figure(figsize=(8, 6.5), layout="constrained")
    ax1, ax2, ax3 = fig.subplots(3, 1)
    first = next(iter(results.values()))
    t = first.time_s
    ax1.plot(t, first.wave_elevation_m[run], lw=0.6, color="#1f77b4")
    ax1.set_ylabel("wave elevation (m)")
    ax1.set_title("Wave disturbance")
    for ax, lw in ((ax2, 0.5), (ax3, 1.1)):
        ax.plot(t, first.wave_moment_Nm[run] / 1e6, lw=lw, color="k", label="wave moment d")
        if "smc_ndo" in results:
            ax.plot(t, results["smc_ndo"].disturbance_estimate_Nm[run] / 1e6, lw=lw, ls="--",
                    color=COLOURS["smc_ndo"], label="NDO estimate")
        ax.set_ylabel("yaw moment (MN m)")
    window = _zoom_window(t)
    ax3.set_xlim(*window)
    ax3.set_title(f"last {window[1] - window[0]:g} s", fontsize="medium")
    for ax in (ax1, ax2, ax3):
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
    ax2.legend(loc="upper right", ncols=2)
    return fig


def _compare(results, run: int, values, ylabel: str, title: str) -> Figure:
    """Full run on top, the last ``ZOOM_S`` seconds below (a 600 s trace is unreadable)."""
    fig = Figure(figsize=(8, 5.5), layout="constrained")
    full, zoom = fig.subplots(2, 1)
    window = None
    for name, batch in results.items():
        y = values(batch)[run]
        for ax, lw in ((full, 0.5), (zoom, 1.1)):
            ax.plot(batch.time_s, y, lw=lw, color=controller_colour(name),
                    label=controller_label(name))
        window = _zoom_window(batch.time_s)
    full.set_title(title)
    zoom.set_xlim(*window)
    zoom.set_title(f"last {window[1] - window[0]:g} s", fontsize="medium")
    for ax in (full, zoom):
        ax.set_xlabel("time (s)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    full.legend(loc="upper right", ncols=len(results))
    return fig


def figure_yaw(results, run: int = 0) -> Figure:
    """Fig. 4: heading responses."""
    return _compare(results, run, lambda b: np.degrees(b.yaw_rad), "yaw angle (deg)",
                    "Comparison of yaw angle responses")


def figure_rudder(results, run: int = 0) -> Figure:
    """Fig. 5: rudder angle responses."""
    return _compare(results, run, lambda b: np.degrees(b.rudder_rad), "rudder angle (deg)",
                    "Comparison of rudder angle responses")


def figure_rudder_spectrum(results) -> Figure:
    """Fig. 6: rudder angle power spectral density (Welch, averaged over the runs)."""
    fig = Figure(figsize=(8, 4), layout="constrained")
    ax = fig.subplots()
    for name, batch in results.items():
        w, p = rudder_psd(batch)
        ax.plot(w, p, lw=1.0, color=controller_colour(name), label=controller_label(name))
    ax.set_xlim(0, 4)
    ax.set_xlabel("frequency (rad/s)")
    ax.set_ylabel("rudder PSD (deg$^2$ s/rad)")
    ax.set_title("Comparison of rudder angle spectrum")
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)
    return fig


def figure_rudder_moment(results, n_delta: float, run: int = 0) -> Figure:
    """Fig. 7: rudder yaw moment ``N_delta delta``."""
    return _compare(results, run, lambda b: rudder_moment(b.rudder_rad, n_delta) / 1e6,
                    "rudder moment (MN m)", "Comparison of rudder moment")


def figure_hydrodynamic_moment(results, vessel, speed_m_s: float, run: int = 0) -> Figure:
    """Fig. 8: hydrodynamic (damping) yaw moment of eq. (3)."""
    return _compare(
        results, run, lambda b: hydrodynamic_moment(b.yaw_rate_rad_s, speed_m_s, vessel) / 1e6,
        "hydrodynamic yaw moment (MN m)", "Comparison of hydrodynamic yaw moment")


def figure_roll(results, run: int = 0) -> Figure:
    """Roll angle responses (4-DOF plant; not in the paper)."""
    return _compare(results, run, lambda b: np.degrees(b.roll_rad), "roll angle (deg)",
                    "Comparison of roll angle responses (4-DOF plant)")


def save_paper_figures(results, out_dir: str | Path, vessel, speed_m_s: float,
                       run: int = 0, dpi: int = 110) -> list[Path]:
    """Write Figures 3-8 as PNG files into ``out_dir``; returns the paths.

    Parameters
    ----------
    results : dict of str to BatchResult
        One batch per controller (:func:`seapilot.runner.simulate_scenario`).
    out_dir : str or Path
        Existing folder to write into.
    vessel : VesselParticulars
        Vessel, for the rudder and hydrodynamic moments.
    speed_m_s : float
        Forward speed, m/s.
    run : int
        Index of the run shown in the time-series figures.
    dpi : int
        Resolution of the PNG files.

    Returns
    -------
    list of Path

    Examples
    --------
    >>> import tempfile
    >>> from seapilot import load_scenario, simulate_scenario
    >>> from seapilot.vessel import NAVAL_VESSEL
    >>> s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 10, "seeds": 1})
    >>> paths = save_paper_figures(simulate_scenario(s), tempfile.mkdtemp(), NAVAL_VESSEL,
    ...                            s.vessel.speed_m_s, dpi=40)
    >>> [p.name for p in paths][:2]
    ['fig3_wave_disturbance.png', 'fig4_yaw.png']
    """
    out_dir = Path(out_dir)
    n_delta = vessel.rudder_derivative(speed_m_s)
    figures = {
        "fig3_wave_disturbance.png": figure_wave_disturbance(results, run),
        "fig4_yaw.png": figure_yaw(results, run),
        "fig5_rudder.png": figure_rudder(results, run),
        "fig6_rudder_spectrum.png": figure_rudder_spectrum(results),
        "fig7_rudder_moment.png": figure_rudder_moment(results, n_delta, run),
        "fig8_hydrodynamic_moment.png": figure_hydrodynamic_moment(results, vessel, speed_m_s, run),
    }
    paths = []
    for name, fig in figures.items():
        path = out_dir / name
        fig.savefig(path, dpi=dpi)
        paths.append(path)
    return paths


def figure_course_change(results, run: int = 0) -> Figure:
    """Course change: heading (with the reference ``psi_d``) and rudder of every controller."""
    fig = Figure(figsize=(8, 6), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    first = next(iter(results.values()))
    ax1.plot(first.time_s, np.degrees(first.heading_reference_rad[run]), lw=1.6, color="k",
             ls="--", label="reference psi_d")
    for name, batch in results.items():
        colour, label = controller_colour(name), controller_label(name)
        ax1.plot(batch.time_s, np.degrees(batch.yaw_rad[run]), lw=0.8, color=colour,
                 label=label)
        ax2.plot(batch.time_s, np.degrees(batch.rudder_rad[run]), lw=0.6, color=colour,
                 label=label)
    ax1.set_ylabel("heading (deg)")
    ax1.set_title("Course change")
    ax1.legend(loc="best", fontsize=8)
    ax1.grid(alpha=0.3)
    ax2.set_ylabel("rudder angle (deg)")
    ax2.set_xlabel("time (s)")
    ax2.grid(alpha=0.3)
    return fig
