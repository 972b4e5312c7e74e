"""Metrics against values worked by hand on short synthetic signals.

Every expected number below is arithmetic on the few samples written next to it (square,
mean, root); tolerances are relative 1e-12 (rounding of a handful of operations) unless a
Student-t quantile from tables (four or five digits) enters.
"""

import math

import numpy as np
import pytest

from seapilot.sim.engine import BatchResult, SimulationResult
from seapilot.sim.metrics import (
    rms,
    roll_rmse_deg,
    rudder_rate,
    rudder_rate_rmse_deg_s,
    speed_loss_kn,
    summarise,
    table2_metrics,
    welch_density,
    yaw_rmse_deg,
)
from seapilot.units import KNOT_M_S

REL = 1e-12


def one_run(dt_s=0.5, **signals_deg_or_si):
    signals = {}
    for name, values in signals_deg_or_si.items():
        values = np.asarray(values, dtype=float)
        signals[name] = np.radians(values) if name.endswith(("_rad", "_rad_s")) else values
    n = len(next(iter(signals.values())))
    return SimulationResult(np.arange(n) * dt_s, 0, "smc", signals, dt_s)


def test_rms_by_hand():
    assert rms([3.0, -4.0]) == pytest.approx(math.sqrt(12.5), rel=REL)
    np.testing.assert_allclose(rms([[1.0, -1.0, 1.0, -1.0], [0.0, 0.0, 0.0, 2.0]]),
                               [1.0, 1.0], rtol=REL)
    assert math.isnan(rms([1.0, math.nan]))


def test_table2_metrics_of_one_run_by_hand():
    r = one_run(
        yaw_rad=[1.0, -2.0, 2.0, 0.0],  # deg: sqrt((1 + 4 + 4 + 0) / 4) = 1.5
        heading_reference_rad=[0.0, 0.0, 0.0, 0.0],
        yaw_rate_rad_s=[3.0, -4.0, 3.0, -4.0],  # deg/s: sqrt(12.5)
        rudder_rad=[0.0, 1.0, 3.0, 3.0],  # deg: sqrt(19 / 4); rate, dt 0.5: 2, 4, 0 deg/s
        wave_moment_Nm=[3e5, -4e5, 3e5, -4e5],
        disturbance_estimate_Nm=[5e5, -5e5, 5e5, -5e5],
    )
    m = table2_metrics(r)
    assert list(m) == ["yaw_deg", "yaw_rate_deg_s", "rudder_deg", "rudder_rate_deg_s",
                       "wave_moment_Nm", "ndo_estimate_Nm"]
    assert m["yaw_deg"][0] == pytest.approx(1.5, rel=REL)
    assert m["yaw_rate_deg_s"][0] == pytest.approx(math.sqrt(12.5), rel=REL)
    assert m["rudder_deg"][0] == pytest.approx(math.sqrt(19 / 4), rel=REL)
    # Three differences, not four samples: sqrt((4 + 16 + 0) / 3).
    assert m["rudder_rate_deg_s"][0] == pytest.approx(math.sqrt(20 / 3), rel=REL)
    assert m["wave_moment_Nm"][0] == pytest.approx(math.sqrt(12.5) * 1e5, rel=REL)
    assert m["ndo_estimate_Nm"][0] == pytest.approx(5e5, rel=REL)


def test_rudder_rate_is_difference_over_step():
    r = one_run(dt_s=0.2, rudder_rad=[0.0, 1.0, 3.0, 2.0])
    np.testing.assert_allclose(np.degrees(rudder_rate(r)), [5.0, 10.0, -5.0], rtol=REL)
    assert rudder_rate_rmse_deg_s(r) == pytest.approx(math.sqrt(150 / 3), rel=REL)


def test_yaw_error_is_wrapped_and_taken_about_the_reference():
    # 359 deg against 0 is 1 deg off; 10 and 14 against 12 are 2 deg off.
    r = one_run(yaw_rad=[359.0, 1.0], heading_reference_rad=[0.0, 0.0])
    assert yaw_rmse_deg(r) == pytest.approx(1.0, rel=1e-9)
    r = one_run(yaw_rad=[10.0, 14.0], heading_reference_rad=[12.0, 12.0])
    assert yaw_rmse_deg(r) == pytest.approx(2.0, rel=1e-12)


def test_batch_metrics_are_per_run_along_time():
    signals = {
        "yaw_rad": np.radians([[1.0, 1.0, 1.0], [3.0, 0.0, 0.0]]),
        "heading_reference_rad": np.zeros((2, 3)),
        "yaw_rate_rad_s": np.zeros((2, 3)),
        "rudder_rad": np.radians([[0.0, 2.0, 2.0], [0.0, 0.0, 6.0]]),
        "wave_moment_Nm": np.array([[1.0, -1.0, 1.0], [0.0, 0.0, 3.0]]),
        "disturbance_estimate_Nm": np.full((2, 3), np.nan),
    }
    b = BatchResult(np.arange(3) * 1.0, (4, 9), "smc", signals, 1.0)
    m = table2_metrics(b)
    np.testing.assert_allclose(m["yaw_deg"], [1.0, math.sqrt(3.0)], rtol=REL)
    np.testing.assert_allclose(m["rudder_deg"], [math.sqrt(8 / 3), math.sqrt(12.0)], rtol=REL)
    np.testing.assert_allclose(m["rudder_rate_deg_s"], [math.sqrt(2.0), math.sqrt(18.0)],
                               rtol=REL)
    np.testing.assert_allclose(m["wave_moment_Nm"], [1.0, math.sqrt(3.0)], rtol=REL)
    assert np.isnan(m["ndo_estimate_Nm"]).all()  # no NDO: NaN, not zero


def test_plant_rows_by_hand():
    r = one_run(roll_rad=[3.0, -4.0])
    assert roll_rmse_deg(r) == pytest.approx(math.sqrt(12.5), rel=REL)
    u = SimulationResult(np.arange(4), 0, "smc",
                         {"surge_speed_m_s": np.array([10.0, 9.0, 8.0, 9.0]) * KNOT_M_S}, 1.0)
    assert speed_loss_kn(u) == pytest.approx(1.0, rel=REL)  # (0 + 1 + 2 + 1) / 4


def test_summarise_by_hand():
    # 1, 2, 3, 4: mean 2.5, sample std sqrt(5/3); t(0.975, 3 dof) = 3.1824 (tables), so the
    # half-width is 3.1824 * 1.29099 / 2 = 2.0543.
    s = summarise([1.0, 2.0, 3.0, 4.0, np.nan])
    assert s["n"] == 4 and s["mean"] == 2.5
    assert s["std"] == pytest.approx(math.sqrt(5 / 3), rel=REL)
    assert s["ci95_high"] - s["mean"] == pytest.approx(2.0543, rel=1e-4)
    assert s["mean"] - s["ci95_low"] == pytest.approx(2.0543, rel=1e-4)
    one = summarise([7.0])
    assert (one["mean"], one["std"], one["ci95_low"], one["ci95_high"], one["n"]) == (
        7.0, 0.0, 7.0, 7.0, 1)
    empty = summarise([np.nan])
    assert empty["n"] == 0 and math.isnan(empty["mean"])


@pytest.mark.parametrize("n, nperseg, fs", [(6001, 1024, 10.0), (5000, 1024, 20.0),
                                            (300, 300, 10.0), (1001, 255, 7.3), (9, 2, 1.0),
                                            (5, 1, 1.0), (1, 1, 10.0)])
def test_welch_density_is_scipy_s_welch_to_the_bit(n, nperseg, fs):
    # Written out to spare the import of scipy.signal; the figures' bytes depend on it.
    from scipy.signal import welch

    x = np.random.default_rng(n).standard_normal((3, n)) * 4.0 + 1.5
    f, p = welch_density(x, fs, nperseg)
    f_ref, p_ref = welch(x, fs=fs, nperseg=nperseg, axis=-1)
    assert f.dtype == f_ref.dtype and p.dtype == p_ref.dtype
    assert np.array_equal(f, f_ref) and np.array_equal(p, p_ref)


def test_summarise_interval_is_scipy_s_student_t_to_the_bit():
    from scipy.stats import t as student_t

    for n in (2, 3, 10, 40, 1000):
        v = np.random.default_rng(n).standard_normal(n)
        s = summarise(v)
        half = float(student_t.ppf(0.975, n - 1) * s["std"] / math.sqrt(n))
        assert (s["ci95_low"], s["ci95_high"]) == (s["mean"] - half, s["mean"] + half)
