"""Paired per-seed differences (metrics.paired_difference) and the yaw-ordering study."""

import runpy
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from seapilot.sim.metrics import paired_difference, summarise

values = st.lists(st.floats(-10.0, 10.0, allow_nan=False), min_size=2, max_size=30)


@settings(max_examples=60, deadline=None)
@given(values, st.floats(-1.0, 1.0), st.integers(0, 2**31 - 1))
def test_paired_difference_is_the_t_interval_of_the_differences(a, shift, seed):
    a = np.array(a)
    b = a - shift + np.random.default_rng(seed).normal(0.0, 0.01, a.size)
    d = paired_difference(a, b)
    assert d["n"] == a.size
    assert d["mean"] == pytest.approx(np.mean(a) - np.mean(b), abs=1e-12)
    assert {k: d[k] for k in ("ci95_low", "ci95_high")} == {
        k: summarise(a - b)[k] for k in ("ci95_low", "ci95_high")}
    # scipy's one-sample t-test on the differences agrees on significance at 5 %
    p = stats.ttest_1samp(a - b, 0.0).pvalue
    if np.isfinite(p) and abs(p - 0.05) > 1e-6:
        assert d["significant"] == (p < 0.05)


def test_paired_difference_drops_nan_pairs_and_checks_shapes():
    d = paired_difference([1.0, np.nan, 3.0, 4.0], [0.0, 1.0, np.nan, 3.0])
    assert d["n"] == 2 and d["mean"] == 1.0 and d["std"] == 0.0 and d["significant"]
    with pytest.raises(ValueError, match="same shape"):
        paired_difference([1.0, 2.0], [1.0])


def test_yaw_ordering_study_runs(capsys):
    script = Path(__file__).resolve().parents[1] / "studies" / "yaw_ordering.py"
    module = runpy.run_path(str(script))
    rows = module["ordering"]("rao", seeds=3, duration_s=20.0)
    assert [r["pair"] for r in rows] == ["ASMC - SMCNDO", "SMC - ASMC", "SMC - SMCNDO"]
    # the third difference is the sum of the first two, seed by seed
    assert rows[2]["mean"] == pytest.approx(rows[0]["mean"] + rows[1]["mean"], abs=1e-12)
    assert module["main"](["--reading", "rao", "--seeds", "3", "--duration", "20"]) == 0
    out = capsys.readouterr().out
    assert "| ASMC - SMCNDO |" in out and "paired over 3 seeds" in out
