"""Fidelity of the reproduction against the paper's Table 2 (published figures).

Each reading runs the packaged scenario as shipped (40 seeds x 600 s); the thresholds are
the issue's: MARE over the 14 entries <= 20 % (rao) and <= 10 % (wave-shaped), SMCNDO yaw
below SMC, SMC/SMCNDO rudder-rate ratio in 0.9-1.1 (paper 1.00), and for the rao reading
the wave moment and NDO estimate within 8 % of the paper.
"""

import math

import numpy as np
import pytest

from seapilot.sim.results import BatchResult
from seapilot.studies.reproduce import reproduce, timeseries_csv


@pytest.fixture(scope="module", params=["rao", "wave_shaped"])
def reproduction(request):
    return reproduce(request.param, out_dir=None, figures=False)


def test_mare_within_bound(reproduction):
    # Seeds 0-39 as shipped: 18.6 % and 7.4 %. The expectations (seeds 0-1999) are 18.6 %
    # and 8.1 %; blocks of 40 seeds range over 18.3-19.0 % and 7.1-10.7 % (3 of 50
    # wave_shaped blocks exceed 10 %): docs/reproduction.md, studies/headline_seeds.py.
    bound = {"rao": 0.20, "wave_shaped": 0.10}[reproduction.reading]
    assert len(reproduction.table.comparison()) == 14
    assert reproduction.table.mare() <= bound


def test_ndo_beats_smc_in_yaw(reproduction):
    t = reproduction.table
    assert t.mean("SMCNDO", "yaw_deg") < t.mean("SMC", "yaw_deg")


def test_rudder_rate_ratio_like_paper(reproduction):
    t = reproduction.table
    ratio = t.mean("SMC", "rudder_rate_deg_s") / t.mean("SMCNDO", "rudder_rate_deg_s")
    assert 0.9 <= ratio <= 1.1


def test_wave_moment_and_ndo_estimate_near_paper(reproduction):
    # rao: a physical result (+-8 %); wave-shaped: the moment is scaled to the paper's RMS,
    # so only the realisation scatter of 40 seeds x 600 s separates them: a run's RMS
    # scatters by 5.5 % (Gaussian amplitudes, 391 components), the mean of 40 by 0.9 %;
    # +-4 % is 4.5 standard errors (seeds 0-39 give -3.1 %, the lowest of the 50 blocks
    # of 40 seeds in 0-1999, whose means scatter by 0.85 %; seeds 0-1999 give -0.3 %:
    # python studies/headline_seeds.py).
    tol = {"rao": 0.08, "wave_shaped": 0.04}[reproduction.reading]
    t = reproduction.table
    assert t.mean("SMCNDO", "wave_moment_Nm") == pytest.approx(713313.61, rel=tol)
    assert t.mean("SMCNDO", "ndo_estimate_Nm") == pytest.approx(699968.28, rel=0.08)


def test_seed_spread_is_reported(reproduction):
    values = np.asarray(reproduction.table.per_run["SMC"]["yaw_deg"])
    s = reproduction.table.stats["SMC"]["yaw_deg"]
    assert s["n"] == 40 == values.size
    assert s["mean"] == pytest.approx(values.mean(), rel=1e-12)
    assert s["std"] == pytest.approx(values.std(ddof=1), rel=1e-12) and s["std"] > 0
    # Student-t interval of the mean: t(0.975, 39 dof) = 2.0227 (tables, 5 digits).
    half = 2.0227 * s["std"] / math.sqrt(40)
    assert s["ci95_high"] - s["mean"] == pytest.approx(half, rel=1e-4)
    assert s["mean"] - s["ci95_low"] == pytest.approx(half, rel=1e-4)


def test_timeseries_csv_is_the_text_pandas_writes():
    # Written with the csv module to spare the import of pandas: the same bytes, with a
    # column one controller lacks, NaN, infinities, -0 and numbers of every size.
    import pandas as pd

    t = np.arange(6) * 0.1
    rng = np.random.default_rng(3)
    wild = np.array([np.nan, np.inf, -np.inf, -0.0, 1.23456789e-300, 9.87654321e250])
    results = {
        "smc_ndo": BatchResult(t, (4, 5), "smc_ndo", {
            "yaw_rad": rng.standard_normal((2, 6)), "wave_moment_Nm": 1e6 * rng.random((2, 6)),
            "disturbance_estimate_Nm": np.vstack([wild, wild[::-1]])}, 0.1),
        "asmc": BatchResult(t, (4, 5), "asmc", {
            "yaw_rad": rng.standard_normal((2, 6)), "adaptive_gain": rng.random((2, 6)),
            "wave_moment_Nm": 1e6 * rng.random((2, 6))}, 0.1),
    }
    for run in (0, 1):
        frames = [batch.run(run).to_pandas(degrees=True) for batch in results.values()]
        expected = pd.concat(frames, ignore_index=True).to_csv(index=False, float_format="%.8g")
        assert timeseries_csv(results, run) == expected
