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

COLOURS = {"smc_ndo": "#1b9e77", "asmc": "#d95f02", "smc": "#7570b3", "pid": "#e7298a",
           "lqr": "#66a61e"}
LABELS = {"smc_ndo": "SMCNDO", "asmc": "ASMC", "smc": "SMC", "pid": "PID", "lqr": "LQR"}


def _label(name: str) -> str:
    return LABELS.get(name, name)


def _colour(name: str) -> str | None:
    return COLOURS.get(name)


def figure_wave_disturbance(results, run: int = 0) -> Figure:
    """Fig. 3: wave elevation, wave yaw moment and the NDO estimate."""
    fig = Figure(figsize=(8, 5.5), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    first = next(iter(results.values()))
    t = first.time_s
    ax1.plot(t, first.wave_elevation_m[run], lw=0.8, color="#1f77b4")
    ax1.set_ylabel("wave elevation (m)")
    ax1.set_title("Wave disturbance")
    ax2.plot(t, first.wave_moment_Nm[run] / 1e6, lw=0.9, color="k", label="wave moment d")
    if "smc_ndo" in results:
        ax2.plot(t, results["smc_ndo"].disturbance_estimate_Nm[run] / 1e6, lw=0.8, ls="--",
                 color=COLOURS["smc_ndo"], label="NDO estimate")
    ax2.set_ylabel("yaw moment (MN m)")
    ax2.set_xlabel("time (s)")
    ax2.legend(loc="upper right")
    return fig


def _compare(results, run: int, values, ylabel: str, title: str) -> Figure:
    fig = Figure(figsize=(8, 4), layout="constrained")
    ax = fig.subplots()
    for name, batch in results.items():
        ax.plot(batch.time_s, values(batch)[run], lw=0.8, color=_colour(name), label=_label(name))
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)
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
        ax.plot(w, p, lw=1.0, color=_colour(name), label=_label(name))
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


def save_paper_figures(results, out_dir: str | Path, vessel, speed_m_s: float,
                       run: int = 0, dpi: int = 110) -> list[Path]:
    """Write Figures 3-8 as PNG files into ``out_dir``; returns the paths."""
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
        ax1.plot(batch.time_s, np.degrees(batch.yaw_rad[run]), lw=0.8, color=_colour(name),
                 label=_label(name))
        ax2.plot(batch.time_s, np.degrees(batch.rudder_rad[run]), lw=0.6, color=_colour(name),
                 label=_label(name))
    ax1.set_ylabel("heading (deg)")
    ax1.set_title("Course change")
    ax1.legend(loc="best", fontsize=8)
    ax1.grid(alpha=0.3)
    ax2.set_ylabel("rudder angle (deg)")
    ax2.set_xlabel("time (s)")
    ax2.grid(alpha=0.3)
    return fig
