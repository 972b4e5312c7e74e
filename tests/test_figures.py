"""Figures a reader can use: titles name the sea and the seed, nothing hides anything.

Tiny runs on the Agg backend; each test checks what the figure draws, not its pixels.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from seapilot.control.controllers import heading_error
from seapilot.io.plotting import (
    controller_label,
    figure_course_change,
    figure_wave_disturbance,
    figure_yaw,
    scenario_caption,
)
from seapilot.io.scenario import load_scenario
from seapilot.studies.runner import simulate_scenario


@pytest.fixture(scope="module")
def course_change():
    scenario = load_scenario("course_change").with_overrides(
        simulation={"seeds": 2, "first_seed": 3, "duration_s": 40.0},
        reference={"change_times_s": [5.0, 20.0, 30.0]})
    return scenario, simulate_scenario(scenario)


def test_caption_names_the_sea_state_in_physical_units():
    base = load_scenario("liu2019")
    assert scenario_caption(base) == ("ITTC (T1) Hs 1.5 m, T1 7.5 s, wave heading 135 deg, "
                                      "rao moment, 15 kn")
    jonswap = base.with_overrides(sea={"spectrum": "jonswap", "hs_m": 3.0, "period_s": 9.0})
    assert scenario_caption(jonswap).startswith("JONSWAP (gamma 3.3) Hs 3 m, Tp 9 s")
    assert scenario_caption(base.with_overrides(vessel={"plant": "fourdof"})).endswith(
        "15 kn, fourdof plant")
    calm = base.with_overrides(sea={"disturbance": "none"})
    assert scenario_caption(calm) == "calm water, 15 kn"
    constant = base.with_overrides(sea={"disturbance": "constant", "moment_Nm": 2e5})
    assert scenario_caption(constant) == "constant moment 200000 N m, 15 kn"


def test_titles_carry_the_caption_and_the_seed_of_the_run(course_change):
    scenario, results = course_change
    caption = scenario_caption(scenario)
    fig = figure_yaw(results, run=1, caption=caption)
    title = fig.axes[0].get_title()
    assert caption in title and "seed 4" in title  # run 1 of first_seed 3


def test_fig3_draws_the_estimation_error_not_the_estimate(course_change):
    _, results = course_change
    fig = figure_wave_disturbance(results, run=0)
    lines = {ln.get_label(): ln for ln in fig.axes[1].get_lines()}
    d = results["smc_ndo"].wave_moment_Nm[0] / 1e6
    error = d - results["smc_ndo"].disturbance_estimate_Nm[0] / 1e6
    assert set(lines) == {"wave moment d", "NDO estimation error d - d_hat"}
    np.testing.assert_allclose(lines["NDO estimation error d - d_hat"].get_ydata(), error)
    np.testing.assert_allclose(lines["wave moment d"].get_ydata(), d)


def test_course_change_has_a_tracking_error_panel_per_controller_group(course_change):
    _, results = course_change
    fig = figure_course_change(results, run=0)
    assert len(fig.axes) == 6  # heading, tracking error, rudder x (sliding mode, others)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    sliding, other = ["smc_ndo", "asmc", "smc"], ["pid", "lqr"]
    assert titles == [f"sliding-mode controllers: {', '.join(map(controller_label, sliding))}",
                      f"other controllers: {', '.join(map(controller_label, other))}"]
    error_axes = [ax for ax in fig.axes if "tracking error" in ax.get_ylabel()]
    assert len(error_axes) == 2
    psi_d = results["pid"].heading_reference_rad[0]
    pid = next(ln for ax in error_axes for ln in ax.get_lines()
               if ln.get_label() == controller_label("pid"))
    np.testing.assert_allclose(pid.get_ydata(),
                               np.degrees(heading_error(results["pid"].yaw_rad[0], psi_d)))
    # PID and LQR are drawn apart from the chattering sliding-mode rudders.
    rudder_axes = [ax for ax in fig.axes if "rudder" in ax.get_ylabel()]
    labels = [{ln.get_label() for ln in ax.get_lines()} for ax in rudder_axes]
    assert labels == [set(map(controller_label, sliding)), set(map(controller_label, other))]
    only_smc = figure_course_change({"smc": results["smc"]})
    assert len(only_smc.axes) == 3


def test_polar_plots_are_bow_up_with_physical_names(tmp_path):
    import matplotlib.image

    from seapilot.studies.campaign import assemble, run_chunk, save_polar_plots, sweep_from_text

    sweep = sweep_from_text('[sweep]\nbase = "liu2019"\nduration_s = 5\n[axes]\n'
                            'heading_deg = [0, 90, 180, 270]\nhs_m = [1.5]\nseeds = 2\n')
    data = assemble(sweep, sweep.chunks(), {c.index: run_chunk(c) for c in sweep.chunks()})
    captured = {}

    def keep(self, path, **kwargs):
        captured[Path(path).name] = self

    original = Figure.savefig
    Figure.savefig = keep
    try:
        names = save_polar_plots(data, tmp_path, sweep)
    finally:
        Figure.savefig = original
    assert names == ["polar_hs_m-1.5.png"]
    fig = captured[names[0]]
    title = fig.get_suptitle()
    assert "Hs 1.5 m" in title and "hs_m" not in title and "head seas at the top" in title
    assert "2 seeds (0-1)" in title.replace("mean over ", "")
    for ax in fig.axes[:2]:
        # 180 deg (head seas) at the top, 90 deg (from port) on the left.
        assert ax.get_theta_direction() == -1
        assert math.isclose(ax.get_theta_offset() % (2 * math.pi), 3 * math.pi / 2)
        labels = [t.get_text() for t in ax.get_xticklabels()]
        assert "180 head" in labels and "0\nfollowing" in labels
    # and the real file is a PNG
    save_polar_plots(data, tmp_path, sweep)
    assert matplotlib.image.imread(tmp_path / names[0]).ndim == 3


def test_turning_circle_marks_advance_transfer_and_tactical_diameter():
    from seapilot.models.fourdof import FourDofModel
    from seapilot.studies.manoeuvres import _draw_turning_circle, turning_circle

    model = FourDofModel()
    circle = turning_circle(model, 25.0, duration_s=120.0)
    fig = Figure()
    ax = fig.subplots()
    _draw_turning_circle(ax, circle, model.vessel.lpp_m)
    texts = " ".join(t.get_text() for t in ax.texts)
    lpp = model.vessel.lpp_m
    assert f"advance\n{circle.advance_m / lpp:.2f} L" in texts
    assert f"transfer {circle.transfer_m / lpp:.2f} L" in texts
    assert f"tactical diameter {circle.tactical_diameter_m / lpp:.2f} L" in texts
    # The dimension arrows end on the measured distances.
    ends = [np.asarray(a.xy) for a in ax.texts if hasattr(a, "xyann")]
    starts = [np.asarray(a.xyann) for a in ax.texts if hasattr(a, "xyann")]
    spans = sorted(float(np.hypot(*(e - s))) for e, s in zip(ends, starts, strict=True))
    expected = sorted(x / lpp for x in (circle.advance_m, circle.transfer_m,
                                        circle.tactical_diameter_m))
    np.testing.assert_allclose(spans, expected, rtol=1e-9)
