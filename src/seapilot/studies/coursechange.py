"""Course-change metrics: overshoot, settling time and rudder usage of each heading order.

A scenario's ``[reference]`` orders heading changes ``Delta_i`` at times ``t_i``; change
``i`` is judged over its segment ``[t_i, t_{i+1})`` (the last one to the end of the run)
against its target ``psi_i = psi_0 + Delta_1 + ... + Delta_i``:

* **overshoot**: ``max sign(Delta_i) (psi - psi_i)`` over the segment, clipped at 0, in
  degrees and in per cent of ``|Delta_i|``;
* **settling time**: from ``t_i`` until ``|psi - psi_i|`` stays within ``band_deg`` for
  the rest of the segment (NaN if it has not settled when the segment ends).  It includes
  the reference model's own lag, as a navigator would time it;
* **rudder usage**: RMS and largest rudder angle, RMS realised rudder rate, and the rudder
  travel ``sum |delta_{k+1} - delta_k|`` over the segment;
* **tracking RMSE**: RMS of ``psi - psi_d`` (the reference, not the order).

Every metric has one value per run.
"""

from __future__ import annotations

import math

import numpy as np

from ..angles import heading_error

__all__ = ["CHANGE_METRICS", "course_change_metrics", "course_change_table"]

CHANGE_METRICS = (
    ("overshoot_deg", "overshoot beyond the ordered heading, deg"),
    ("overshoot_pct", "overshoot in per cent of the change"),
    ("settling_time_s", "time from the order until the heading stays within the band, s"),
    ("tracking_rmse_deg", "RMS of psi - psi_d over the segment, deg"),
    ("rudder_rms_deg", "RMS rudder angle over the segment, deg"),
    ("rudder_max_deg", "largest rudder angle over the segment, deg"),
    ("rudder_rate_rms_deg_s", "RMS realised rudder rate over the segment, deg/s"),
    ("rudder_travel_deg", "total rudder travel over the segment, deg"),
)
"""Course-change metrics: key and meaning."""


def course_change_metrics(result, changes_deg, change_times_s, initial_deg: float = 0.0,
                          band_deg: float = 2.0) -> list[dict[str, np.ndarray]]:
    """Metrics of each ordered heading change (see the module docstring).

    Parameters
    ----------
    result : BatchResult or SimulationResult
        A run or a batch.
    changes_deg, change_times_s : sequence of float
        The scenario's ``[reference]`` orders.
    initial_deg : float
        Initial heading order.
    band_deg : float
        Settling band, deg.

    Returns
    -------
    list of dict
        One dictionary per change, each metric an array with one value per run.

    Examples
    --------
    >>> from seapilot.studies.runner import simulate_scenario
    >>> from seapilot.io.scenario import load_scenario
    >>> s = load_scenario("course_change").with_overrides(
    ...     simulation={"seeds": 1, "duration_s": 120}, sea={"disturbance": "none"},
    ...     reference={"heading_changes_deg": [20.0], "change_times_s": [0.0]})
    >>> m = course_change_metrics(simulate_scenario(s, ["pid"])["pid"], [20.0], [0.0])
    >>> bool(m[0]["overshoot_pct"][0] < 10 and m[0]["settling_time_s"][0] < 60)
    True
    """
    t = np.asarray(result.time_s)
    dt = float(result.dt_s)
    psi = np.atleast_2d(result.yaw_rad)
    psi_d = np.atleast_2d(result.heading_reference_rad)
    delta = np.atleast_2d(result.rudder_rad)
    target = math.radians(initial_deg)
    out = []
    times = list(change_times_s)
    for i, (change, start) in enumerate(zip(changes_deg, times, strict=True)):
        target += math.radians(change)
        end = times[i + 1] if i + 1 < len(times) else t[-1] + dt
        seg = (t + 5e-7 >= start) & (t + 5e-7 < end)
        idx = np.flatnonzero(seg)
        err = heading_error(psi[:, idx], target)
        sign = 1.0 if change >= 0 else -1.0
        overshoot = np.degrees(np.maximum(np.max(sign * err, axis=1), 0.0))
        outside = np.abs(np.degrees(err)) > band_deg
        settling = np.full(psi.shape[0], np.nan)
        for run in range(psi.shape[0]):
            out_idx = np.flatnonzero(outside[run])
            if out_idx.size == 0:
                settling[run] = 0.0
            elif out_idx[-1] < idx.size - 1:
                settling[run] = t[idx[out_idx[-1] + 1]] - start
        d_seg = delta[:, idx]
        rate = np.diff(d_seg, axis=1) / dt
        track = heading_error(psi[:, idx], psi_d[:, idx])
        out.append({
            "overshoot_deg": overshoot,
            "overshoot_pct": 100.0 * overshoot / max(abs(change), 1e-12),
            "settling_time_s": settling,
            "tracking_rmse_deg": np.degrees(np.sqrt(np.mean(track**2, axis=1))),
            "rudder_rms_deg": np.degrees(np.sqrt(np.mean(d_seg**2, axis=1))),
            "rudder_max_deg": np.degrees(np.max(np.abs(d_seg), axis=1)),
            "rudder_rate_rms_deg_s": np.degrees(np.sqrt(np.mean(rate**2, axis=1))),
            "rudder_travel_deg": np.degrees(np.sum(np.abs(np.diff(d_seg, axis=1)), axis=1)),
        })
    return out


def course_change_table(results, reference, band_deg: float = 2.0):
    """Seed means of the course-change metrics, one row per controller and change.

    Parameters
    ----------
    results : dict of str to BatchResult
        From :func:`seapilot.studies.runner.simulate_scenario`.
    reference : ReferenceConfig
        The scenario's ``[reference]`` section.
    band_deg : float
        Settling band, deg.

    Returns
    -------
    pandas.DataFrame
        Columns ``controller, change, change_deg, time_s``, the metrics (means over seeds;
        settling time over the runs that settled) and ``settled`` (fraction of runs).
    """
    import pandas as pd

    rows = []
    for name, batch in results.items():
        per_change = course_change_metrics(batch, reference.heading_changes_deg,
                                           reference.change_times_s,
                                           reference.initial_heading_deg, band_deg)
        for i, metrics in enumerate(per_change):
            row = {"controller": name, "change": i + 1,
                   "change_deg": reference.heading_changes_deg[i],
                   "time_s": reference.change_times_s[i]}
            for key, _ in CHANGE_METRICS:
                values = metrics[key]
                row[key] = float(np.nanmean(values)) if np.isfinite(values).any() else math.nan
            row["settled"] = float(np.mean(np.isfinite(metrics["settling_time_s"])))
            rows.append(row)
    return pd.DataFrame(rows)
