"""Verdicts: IMO manoeuvres, SOLAS steering gear, course keeping over seeds, the command.

Validation against hand-checkable answers (a steady turn's radius is U / r; a 1-DOF steady
turn rate from its quadratic; the steering gear's closed form; a constant-deceleration
stop; the midship-point offset), binomial intervals against published values, and the
command end to end, ``--strict`` and bad input.
"""

import csv
import json
import math
import warnings

import numpy as np
import pytest

from seapilot.cli import main
from seapilot.io.scenario import load_scenario
from seapilot.models.fourdof import FourDofModel
from seapilot.models.steering import SteeringMachine
from seapilot.models.vessel import YawModel
from seapilot.protocols import Signal
from seapilot.sim.engine import PurePythonWarning
from seapilot.studies.manoeuvres import turning_circle
from seapilot.studies.verdict import (
    CSV_COLUMNS,
    IMO_CRITERIA,
    SOLAS_CRITERION,
    CourseKeepingThresholds,
    ShipUnderTest,
    binomial_interval,
    course_keeping_verdict,
    imo_manoeuvres,
    overshoot_limits_deg,
    steering_gear_time,
    steering_gear_time_analytic,
    steering_gear_verdict,
    stopping_track_reach,
)


def _circle_radius(east, north):
    """Least-squares (Kasa) circle through points: the track's geometric radius."""
    a = np.column_stack([2 * east, 2 * north, np.ones_like(east)])
    (ce, cn, c), *_ = np.linalg.lstsq(a, east**2 + north**2, rcond=None)
    return math.sqrt(c + ce**2 + cn**2)


def test_naval_vessel_steady_turn_radius_is_speed_over_yaw_rate():
    # 4-DOF: after 400 s at 25 deg rudder the turn is steady (u, v, r constant); the track
    # is then a circle of radius U / |r|, U = sqrt(u^2 + v^2).  RK4 at 0.1 s on a circle
    # of 134 m: the radii agree to far better than the 1e-6 asked.
    circle = turning_circle(FourDofModel(), 25.0, duration_s=600.0)
    run = circle.run
    late = run.time_s >= 400.0
    radius = _circle_radius(run.east_m[late], run.north_m[late])
    assert radius == pytest.approx(circle.steady_speed_m_s / circle.steady_yaw_rate_rad_s,
                                   rel=1e-6)
    assert radius == pytest.approx(134.0, abs=0.5)  # 2.60 L

    # 1-DOF, by hand: r_dot = a1 r + a2 r|r| + a3 delta = 0 with delta > 0 gives r = -q,
    # |a2| q^2 + |a1| q - |a3| delta = 0; the track runs at U along the heading, so its
    # radius is U / q.  At 15 kn and 25 deg: q = 0.0636 rad/s, 121.4 m.
    plant = YawModel()
    c = plant.coefficients
    delta = math.radians(25.0)
    q = (-abs(c.a1) + math.sqrt(c.a1**2 + 4 * abs(c.a2) * abs(c.a3) * delta)) / (2 * abs(c.a2))
    one = turning_circle(plant, 25.0, duration_s=300.0, length_m=51.5)
    late = one.run.time_s >= 150.0
    assert one.steady_yaw_rate_rad_s == pytest.approx(q, rel=1e-6)
    assert _circle_radius(one.run.east_m[late], one.run.north_m[late]) == pytest.approx(
        plant.speed_m_s / q, rel=1e-6)
    assert plant.speed_m_s / q == pytest.approx(121.4, abs=0.1)


def test_midship_point_moves_the_advance_not_the_tactical_diameter():
    # The midship point x forward of the origin starts x further north; at 90 deg it is
    # beside the origin (advance - x), at 180 deg in line with it (tactical diameter
    # unchanged).  Interpolating cos/sin of the heading between samples costs < 1 mm.
    model = FourDofModel()
    base = turning_circle(model, 25.0)
    moved = turning_circle(model, 25.0, midship_x_m=2.0)
    assert moved.advance_m == pytest.approx(base.advance_m - 2.0, abs=1e-3)
    assert moved.tactical_diameter_m == pytest.approx(base.tactical_diameter_m, abs=1e-3)


def test_overshoot_limits_follow_the_bands_and_are_continuous():
    assert overshoot_limits_deg(9.99) == (10.0, 25.0)
    assert overshoot_limits_deg(10.0) == (10.0, 25.0)
    assert overshoot_limits_deg(20.0) == (15.0, 32.5)
    assert overshoot_limits_deg(29.999) == pytest.approx((20.0, 40.0), abs=1e-3)
    assert overshoot_limits_deg(30.0) == (20.0, 40.0)
    assert overshoot_limits_deg(100.0) == (20.0, 40.0)
    with pytest.raises(ValueError):
        overshoot_limits_deg(0.0)


@pytest.mark.parametrize(("k", "n", "exact", "wilson"), [
    # Newcombe (1998), Statistics in Medicine 17:857-872, Table II: method 5 (exact,
    # Clopper-Pearson) and method 3 (score, Wilson), to the 4 decimals published.
    (81, 263, (0.2527, 0.3676), (0.2553, 0.3662)),
    (15, 148, (0.0578, 0.1617), (0.0624, 0.1605)),
    (0, 20, (0.0, 0.1684), (0.0, 0.1611)),
    (1, 29, (0.0009, 0.1776), (0.0061, 0.1718)),
])
def test_binomial_intervals_match_published_values(k, n, exact, wilson):
    assert binomial_interval(k, n) == pytest.approx(exact, abs=6e-5)
    assert binomial_interval(k, n, method="wilson") == pytest.approx(wilson, abs=6e-5)


@pytest.mark.parametrize("n", [1, 10, 40, 59])
def test_clopper_pearson_closed_forms_at_zero_and_all(n):
    # 0 of n: upper = 1 - (alpha/2)^(1/n); n of n: lower = (alpha/2)^(1/n).  Wilson's
    # upper at 0 of n is z^2 / (n + z^2).
    assert binomial_interval(0, n) == pytest.approx((0.0, 1 - 0.025 ** (1 / n)), rel=1e-9)
    assert binomial_interval(n, n) == pytest.approx((0.025 ** (1 / n), 1.0), rel=1e-9)
    z = 1.959963984540054
    assert binomial_interval(0, n, method="wilson")[1] == pytest.approx(z**2 / (n + z**2))
    with pytest.raises(ValueError):
        binomial_interval(n + 1, n)


@pytest.mark.parametrize(("rate", "tc", "dead_band"), [
    (15.0, 1.0, 0.0), (15.0, 0.8, 0.5), (2.5, 1.0, 0.0), (4.0, 3.0, 1.0), (5.0, 0.0, 0.0)])
def test_steering_gear_time_matches_its_closed_form(rate, tc, dead_band):
    sm = SteeringMachine.from_degrees(35.0, rate, dead_band, tc)
    # RK4 at 0.01 s on a rate law with one kink; the ideal servo moves in whole steps.
    assert steering_gear_time(sm) == pytest.approx(steering_gear_time_analytic(rate, tc,
                                                                               dead_band),
                                                   abs=2e-3 if tc else 1e-2)


def test_steering_gear_verdict_of_the_naval_vessel_and_of_a_slow_gear():
    row = steering_gear_verdict(SteeringMachine())  # 25 deg limit, 15 deg/s, t_c 0.8 s
    assert row.criterion == SOLAS_CRITERION and row.passed
    assert row.value == pytest.approx(58 / 15 + 0.8 * math.log(12 / 5), abs=2e-3)
    assert "25 deg < 35 deg" in row.note
    slow = steering_gear_verdict(SteeringMachine.from_degrees(35.0, 2.2, 0.0, 1.0))
    assert slow.passed is False and slow.value > 28.0 and slow.margin < 0
    stuck = steering_gear_verdict(SteeringMachine.from_degrees(35.0, 15.0, 6.0, 1.0))
    assert stuck.passed is False and stuck.value is None
    assert steering_gear_time_analytic(15.0, 1.0, 6.0) == math.inf


class Decelerating:
    """A ship with full astern: constant deceleration on a straight course, no yaw."""

    name = "decelerating"
    state_names = ("surge_speed_m_s", "yaw_rate_rad_s", "yaw_rad")
    signals = (Signal("surge_speed_m_s", "m/s", "surge speed u"),)
    n_excitation = 1

    def __init__(self, u0, decel):
        self.u0, self.decel = u0, decel

    def parameters(self):
        return {"u0_m_s": self.u0, "deceleration_m_s2": self.decel}

    def initial_state(self, n_runs):
        return np.vstack([np.full(n_runs, self.u0), np.zeros(n_runs), np.zeros(n_runs)])

    def derivative(self, x, delta, d):
        return np.vstack([np.full_like(x[0], -self.decel), np.zeros_like(x[0]),
                          x[1]])

    def yaw_rate(self, x):
        return x[1]

    def heading(self, x):
        return x[2]

    def velocity(self, x):
        return x[0], np.zeros_like(x[0])

    def record(self, x):
        return {"surge_speed_m_s": x[0]}


def test_stopping_track_reach_of_a_constant_deceleration():
    # u0^2 / (2 a) = 25 m after 10 s; RK4 and the polyline are exact on a straight line.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PurePythonWarning)
        reach, _ = stopping_track_reach(Decelerating(5.0, 0.5), duration_s=20.0)
        assert reach == pytest.approx(25.0, rel=1e-9)
        ship = ShipUnderTest("naval_stopping", FourDofModel(), SteeringMachine(), 51.5,
                             FourDofModel().speed_m_s,
                             astern_plant=Decelerating(FourDofModel().speed_m_s, 0.05))
        rows = {r.criterion: r for r in imo_manoeuvres(ship).rows}
    stop = rows["stopping_track_reach_L"]
    # 7.7167^2 / 0.1 = 595.5 m = 11.56 L: passes 15 L.
    assert stop.value == pytest.approx(FourDofModel().speed_m_s**2 / 0.1 / 51.5, rel=1e-6)
    assert stop.passed and [r for r in rows] == list(IMO_CRITERIA)


def test_course_keeping_probabilities_count_the_seeds():
    s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 40})
    loose = CourseKeepingThresholds(yaw_rmse_deg=50.0, rudder_rate_rms_deg_s=0.0,
                                    required_probability=0.5)
    ck = course_keeping_verdict(s, "smc", seeds=range(5), thresholds=loose, chunk_seeds=2)
    rows = {r.extra["measure"]: r for r in ck.rows}
    assert rows["yaw_rmse_deg"].value == 1.0 and rows["yaw_rmse_deg"].passed
    assert rows["rudder_rate_rms_deg_s"].value == 0.0 and not rows["rudder_rate_rms_deg_s"].passed
    assert (rows["yaw_rmse_deg"].extra["ci_low"], rows["yaw_rmse_deg"].extra["ci_high"]) == \
        pytest.approx(binomial_interval(5, 5))
    # The per-seed values are those of the runner's accumulated metrics and series.
    from seapilot.studies.runner import simulate

    batch = simulate(s, "smc", seeds=range(5), record="all")
    assert ck.per_seed["yaw_rmse_deg"] == pytest.approx(batch.metrics["yaw_deg"])
    rate = np.abs(np.diff(batch.signals["rudder_rad"], axis=1)) / s.simulation.dt_s
    assert ck.per_seed["rate_limit_fraction"] == pytest.approx(
        np.mean(rate >= 0.99 * math.radians(15.0), axis=1))
    assert 0.0 < ck.per_seed["rate_limit_fraction"].min() < 1.0


def run_cli(args, capsys):
    status = main(args)
    out, err = capsys.readouterr()
    return status, out, err


def test_verdict_command_end_to_end(tmp_path, capsys):
    out_dir = tmp_path / "v"
    status, out, err = run_cli(["verdict", "naval_vessel_4dof", "--out", str(out_dir), "--seeds",
                                "3", "--duration", "30"], capsys)
    assert status == 0, err  # computed; the tactical diameter fails, but not --strict
    assert "turning_tactical_diameter_L" in out and "fail" in out
    with open(out_dir / "verdict.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == CSV_COLUMNS
    names = [r[0] for r in rows[1:]]
    assert names[:8] == [*IMO_CRITERIA[:6], "stopping_track_reach_L", SOLAS_CRITERION]
    assert names[8] == "P(yaw_rmse_deg<=1)" and len(names) == 13
    by_name = {r[0]: r for r in rows[1:]}
    assert by_name["stopping_track_reach_L"][1:] == ["", "15", "L", "n/a", ""]
    assert by_name["turning_tactical_diameter_L"][4] == "false"
    assert float(by_name["turning_tactical_diameter_L"][1]) == pytest.approx(5.19, abs=0.05)
    data = json.loads((out_dir / "verdict.json").read_text())
    assert data["subject"]["turning_rudder_deg"] == 25.0
    assert data["rows"][6]["status"] == "n/a" and data["rows"][6]["value"] is None
    assert len(data["course_keeping"]["per_seed"]["yaw_rmse_deg"]) == 3
    page = (out_dir / "report.html").read_text()
    assert 'id="verdict"' in page and 'class="poor">fail' in page and 'class="good">pass' in page
    for name in ("verdict_turning.png", "verdict_zigzag.png"):
        assert (out_dir / name).stat().st_size > 10_000


def test_verdict_strict_exit_status(tmp_path, capsys):
    # The 1-DOF scenario meets every IMO and SOLAS limit; loose thresholds pass the rest.
    args = ["verdict", "liu2019", "--seeds", "2", "--duration", "20", "--no-figures",
            "--no-report", "--controller", "lqr"]
    loose = ["--threshold", "rudder_rate_rms_deg_s=50", "--threshold", "rate_limit_fraction=1",
             "--threshold", "max_heading_deviation_deg=90", "--threshold", "yaw_rmse_deg=90",
             "--threshold", "rudder_rms_deg=90"]
    status, out, err = run_cli([*args, "--out", str(tmp_path / "a"), "--strict", *loose],
                               capsys)
    assert status == 0, err + out
    assert "0 of 12 criteria fail" in out and "lqr" in out
    status, out, _ = run_cli([*args, "--out", str(tmp_path / "b"), "--strict",
                              "--threshold", "yaw_rmse_deg=0"], capsys)
    assert status == 3
    assert (tmp_path / "b" / "verdict.csv").is_file()  # the verdict is written all the same


@pytest.mark.parametrize(("extra", "field"), [
    (["nosuch_ship"], "SCENARIO|SHIP"),
    (["naval_vessel", "--speed-kn", "80"], "--speed-kn"),
    (["naval_vessel", "--speed-kn", "-3"], "--speed-kn"),
    (["naval_vessel", "--controller", "autopilot9"], "--controller"),
    (["naval_vessel", "--threshold", "yaw=1"], "--threshold"),
    (["naval_vessel", "--threshold", "yaw_rmse_deg=-1"], "--threshold"),
    (["naval_vessel", "--threshold", "required_probability=2"], "--threshold"),
    (["naval_vessel", "--seeds", "0"], "--seeds"),
])
def test_verdict_bad_input_one_line_exit_2_nothing_written(extra, field, tmp_path, capsys):
    out_dir = tmp_path / "out"
    status, out, err = run_cli(["verdict", *extra, "--out", str(out_dir)], capsys)
    assert status == 2
    assert err.count("\n") == 1 and err.startswith("seapilot: error:"), err
    assert field in err, err
    assert not out_dir.exists() and list(tmp_path.iterdir()) == []


def test_figures_draw_the_limits_and_mark_the_overshoots():
    from matplotlib.figure import Figure

    from seapilot.studies.manoeuvres import draw_turning_circle, draw_zigzag, zigzag

    model = FourDofModel()
    circle = turning_circle(model, 25.0, duration_s=120.0)
    ax = Figure().subplots()
    draw_turning_circle(ax, circle, limits={"advance": 4.5, "tactical_diameter": 5.0})
    dashed = [line for line in ax.get_lines() if line.get_linestyle() == "--"]
    levels = sorted(float(np.unique(line.get_ydata())[0]) if np.ptp(line.get_ydata()) == 0
                    else abs(float(np.unique(line.get_xdata())[0])) for line in dashed)
    assert levels == [4.5, 5.0]
    zz = zigzag(model, 10.0, 10.0)
    ax = Figure().subplots()
    draw_zigzag(ax, zz, limits=(10.0, 25.0))
    texts = " ".join(t.get_text() for t in ax.texts)
    assert f"first overshoot {math.degrees(zz.first_overshoot_rad):.1f} deg" in texts
    assert f"second overshoot {math.degrees(zz.second_overshoot_rad):.1f} deg" in texts
    # The limit lines sit at heading + limit on the side of each overshoot.
    limit_lines = [line for line in ax.get_lines() if line.get_linestyle() == "--"
                   and line.get_color() == "#d62728"]
    assert sorted(abs(float(line.get_ydata()[0])) for line in limit_lines) == [20.0, 35.0]
