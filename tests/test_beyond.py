"""Course changing, classical baselines, sensors with a wave filter, automatic tuning."""

import math
from dataclasses import dataclass, replace

import numpy as np
import pytest

from seapilot.cli import main
from seapilot.control.baselines import LQR, PID, nomoto_from_coefficients
from seapilot.control.controllers import heading_error
from seapilot.control.reference import ReferenceModel
from seapilot.control.sensors import SensorErrors, SensorModel
from seapilot.io.scenario import load_scenario, scenario_to_toml
from seapilot.models.vessel import YawModel
from seapilot.sim.engine import simulate_batch
from seapilot.studies.coursechange import course_change_metrics
from seapilot.studies.manoeuvres import nomoto_step_fit
from seapilot.studies.runner import realise_disturbance, simulate_scenario
from seapilot.studies.tuning import tune

DESIGN = YawModel().coefficients
ALL = ("smc_ndo", "asmc", "smc", "pid", "lqr")


# -- reference model -------------------------------------------------------------------

def test_reference_matches_triple_pole_step_response_when_unsaturated():
    wn, step = 0.2, math.radians(5.0)
    model = ReferenceModel(wn, 1.0, max_rate_rad_s=10.0, max_accel_rad_s2=10.0, substeps=50)
    ref = model.generate([step], [0.0], dt_s=0.1, n_steps=600)
    t = np.arange(601) * 0.1
    wt = wn * t
    exact = step * (1.0 - np.exp(-wt) * (1.0 + wt + 0.5 * wt**2))
    assert np.max(np.abs(ref.heading_rad - exact)) < 2e-3 * step
    # a_d is the derivative of r_d, r_d that of psi_d (central differences, O(dt^2))
    assert np.allclose(np.gradient(ref.heading_rad, 0.1), ref.rate_rad_s, atol=2e-3 * step)
    assert np.allclose(np.gradient(ref.rate_rad_s, 0.1), ref.acceleration_rad_s2,
                       atol=2e-3 * step)


@pytest.mark.parametrize("change_deg", [90.0, -45.0, 5.0])
def test_reference_respects_limits_reaches_target_without_overshoot(change_deg):
    r_max, a_max = math.radians(2.0), math.radians(0.5)
    model = ReferenceModel(0.15, 1.0, r_max, a_max)
    ref = model.generate([math.radians(change_deg)], [10.0], dt_s=0.1, n_steps=3000)
    assert np.max(np.abs(ref.rate_rad_s)) <= r_max * (1 + 1e-12)
    assert np.max(np.abs(ref.acceleration_rad_s2)) <= a_max * (1 + 1e-12)
    assert np.all(ref.heading_rad[:100] == 0.0)  # nothing before the order
    target = math.radians(change_deg)
    assert abs(ref.heading_rad[-1] - target) < math.radians(1e-3)
    assert np.max(np.sign(target) * (ref.heading_rad - target)) < math.radians(0.01)
    if abs(change_deg) >= 90:
        assert np.isclose(np.max(np.abs(ref.rate_rad_s)), r_max)  # the limit is used


def test_reference_model_rejects_bad_parameters():
    with pytest.raises(ValueError, match=r"^ReferenceModel\.damping: must be > 0"):
        ReferenceModel(0.1, 0.0)


# -- baselines ---------------------------------------------------------------------------

def test_nomoto_step_fit_agrees_with_linearisation_for_small_steps():
    k, t = nomoto_from_coefficients(DESIGN)
    assert (k, t) == pytest.approx((-DESIGN.a3 / DESIGN.a1, -1.0 / DESIGN.a1))
    k_fit, t_fit = nomoto_step_fit(YawModel(), math.radians(0.01))
    assert k_fit == pytest.approx(k, rel=1e-3) and t_fit == pytest.approx(t, rel=1e-3)
    k_big, _ = nomoto_step_fit(YawModel(), math.radians(10.0))
    assert abs(k_big) < 0.9 * abs(k)  # quadratic damping lowers the large-rudder gain


def test_pid_places_the_poles():
    wn, zeta, ratio = 0.25, 0.8, 0.1
    pid = PID(DESIGN, natural_frequency_rad_s=wn, damping=zeta, integral_ratio=ratio)
    want = np.roots(np.polymul([1, 2 * zeta * wn, wn**2], [1, ratio * wn]))
    assert np.allclose(np.sort_complex(pid.closed_loop_poles()), np.sort_complex(want),
                       atol=1e-10)


def test_lqr_is_stabilising_and_a_dearer_rudder_lowers_the_gains():
    cheap, dear = LQR(DESIGN, rudder_weight=0.3), LQR(DESIGN, rudder_weight=30.0)
    for ctl in (cheap, dear):
        assert np.all(ctl.closed_loop_poles().real < 0)
    assert all(abs(d) < abs(c) for c, d in zip(cheap.gains, dear.gains, strict=True))


def calm_course_change(change_deg=30.0, duration=150.0, **steering):
    return load_scenario("course_change").with_overrides(
        simulation={"seeds": 1, "duration_s": duration}, sea={"disturbance": "none"},
        steering=steering, reference={"heading_changes_deg": [change_deg],
                                      "change_times_s": [5.0]})


def test_every_controller_completes_a_course_change():
    """30 deg change in calm water: overshoot < 5 %, settled within 0.5 deg in < 100 s."""
    scenario = calm_course_change()
    results = simulate_scenario(scenario)
    assert list(results) == list(ALL)
    for name, batch in results.items():
        m = course_change_metrics(batch, [30.0], [5.0], band_deg=0.5)[0]
        assert m["overshoot_pct"][0] < 5.0, name
        assert m["settling_time_s"][0] < 100.0, name
        assert abs(math.degrees(batch.yaw_rad[0, -1]) - 30.0) < 0.5, name
        assert m["rudder_max_deg"][0] < 25.0, name


def test_anti_windup_limits_overshoot_under_rudder_saturation():
    scenario = calm_course_change(60.0, 200.0, max_angle_deg=10.0).with_overrides(
        reference={"max_rate_deg_s": 3.0})
    pid = scenario.controller("pid")

    @dataclass(frozen=True)
    class Windup(type(pid)):
        def state_derivative(self, r, psi, delta, state, psi_d, r_d):
            return heading_error(psi, psi_d)[None, :]

        def project(self, state):
            return state

    plain = Windup(**{f: getattr(pid, f) for f in ("design", "rudder_limit_rad",
                                                    "natural_frequency_rad_s", "damping",
                                                    "integral_ratio")})
    sim = scenario.simulation
    moments, _ = realise_disturbance(scenario, (0,))
    ref = scenario.reference_signal()
    overshoot = {}
    for label, ctl in (("anti-windup", pid), ("windup", plain)):
        b = simulate_batch(scenario.plant(), scenario.steering_machine(), ctl, moments,
                           sim.dt_s, sim.n_steps, reference=ref)
        overshoot[label] = course_change_metrics(b, [60.0], [5.0])[0]["overshoot_pct"][0]
    assert overshoot["anti-windup"] < 3.0 < overshoot["windup"]


# -- sensors and the wave filter -------------------------------------------------------

def test_sensor_noise_is_seeded_and_independent_of_the_waves():
    model = SensorModel(math.radians(0.2), math.radians(1.0), math.radians(0.1), 0.0)
    a, b = model.realise((3, 4), 2000), model.realise((3, 4), 2000)
    assert np.array_equal(a.heading_rad, b.heading_rad)
    assert not np.allclose(a.heading_rad[0], a.heading_rad[1])
    assert np.mean(a.heading_rad) == pytest.approx(math.radians(1.0), abs=3e-4)
    assert np.std(a.yaw_rate_rad_s) == pytest.approx(math.radians(0.1), rel=0.05)


def test_perfect_sensors_change_nothing_for_a_stateless_controller():
    s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 30.0, "seeds": 2})
    moments, _ = realise_disturbance(s, (0, 1))
    sim, ctl = s.simulation, s.controller("smc")
    plain = simulate_batch(s.plant(), s.steering_machine(), ctl, moments, sim.dt_s,
                           sim.n_steps)
    sensed = simulate_batch(s.plant(), s.steering_machine(), ctl, moments, sim.dt_s,
                            sim.n_steps, sensors=SensorErrors.perfect(2, sim.n_steps))
    assert np.array_equal(plain.yaw_rad, sensed.yaw_rad)
    assert np.array_equal(sensed.measured_yaw_rad, sensed.yaw_rad)


def test_wave_filter_estimate_beats_the_raw_measurements():
    s = load_scenario("liu2019").with_overrides(
        simulation={"duration_s": 200.0, "seeds": 2},
        sensors={"heading_noise_deg": 0.3, "yaw_rate_noise_deg_s": 0.2,
                 "observer": "wave_filter"})
    s = replace(s, controllers={"pid": {}})
    b = simulate_scenario(s)["pid"]
    steady = slice(200, None)  # after the filter's transient (20 s)

    def rms(x):
        return float(np.sqrt(np.mean(x[:, steady] ** 2)))

    raw = rms(heading_error(b.measured_yaw_rad, b.yaw_rad))
    total = b.controller_yaw_rad + b.wave_heading_estimate_rad
    est = rms(heading_error(total, b.yaw_rad))
    assert raw == pytest.approx(math.radians(0.3), rel=0.05)
    assert est < 0.7 * raw
    # Calm water, a course change: all motion is low-frequency, the estimate is far better.
    calm = calm_course_change().with_overrides(
        sensors={"heading_noise_deg": 0.3, "yaw_rate_noise_deg_s": 0.2,
                 "observer": "wave_filter", "wave_frequency_rad_s": 0.8})
    c = simulate_scenario(replace(calm, controllers={"lqr": {}}))["lqr"]
    raw = rms(heading_error(c.measured_yaw_rad, c.yaw_rad))
    assert rms(heading_error(c.controller_yaw_rad, c.yaw_rad)) < 0.5 * raw
    assert rms(c.controller_yaw_rate_rad_s - c.yaw_rate_rad_s) < 0.5 * rms(
        c.measured_yaw_rate_rad_s - c.yaw_rate_rad_s)


def test_wave_filter_lowers_rudder_rate_of_a_noisy_smc():
    base = load_scenario("liu2019").with_overrides(
        simulation={"duration_s": 150.0, "seeds": 2},
        sensors={"heading_noise_deg": 0.2, "yaw_rate_noise_deg_s": 0.1})
    base = replace(base, controllers={"smc": {}})
    filtered = base.with_overrides(sensors={"observer": "wave_filter"})
    from seapilot.sim.metrics import rudder_rate_rmse_deg_s

    noisy = np.mean(rudder_rate_rmse_deg_s(simulate_scenario(base)["smc"]))
    calm = np.mean(rudder_rate_rmse_deg_s(simulate_scenario(filtered)["smc"]))
    assert calm < 0.9 * noisy


# -- tuning ------------------------------------------------------------------------------

def test_tuning_improves_the_cost_within_budget():
    s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 40.0})
    res = tune(s, "smc", budget=12, seeds=1, seed=3)
    assert res.evaluations <= 12 and len(res.history) == res.evaluations
    costs = [c for c, _ in res.history]
    start = res.table.query("set == 'tuning' and sea_state == 'all'")
    assert start["cost_after"].iloc[0] < start["cost_before"].iloc[0]
    assert start["cost_after"].iloc[0] == pytest.approx(min(costs))
    assert res.scenario.controllers["smc"]["k"] == pytest.approx(res.after["k"])


def test_tune_cli_writes_a_ready_scenario(tmp_path, capsys):
    out = tmp_path / "t"
    status = main(["tune", "liu2019", "--controller", "pid", "--budget", "12", "--seeds", "1",
                   "--duration", "20", "--out", str(out)])
    _, err = capsys.readouterr()
    assert status == 0, err
    tuned = load_scenario(out / "tuned.toml")
    # tuned on 20 s runs, but the scenario written keeps the scenario's own duration
    assert "pid" in tuned.controllers and tuned.simulation.duration_s == 600.0
    assert (out / "report.html").is_file() and "tuned.toml" in (out / "report.html").read_text()
    assert (out / "before_after.csv").read_text().startswith("set,sea_state,")
    assert len((out / "history.csv").read_text().splitlines()) == 1 + 12


# -- scenarios and bad input ----------------------------------------------------------------

def test_course_change_scenario_round_trips_and_paper_scenario_is_unchanged(tmp_path):
    s = load_scenario("course_change")
    path = tmp_path / "c.toml"
    path.write_text(scenario_to_toml(s))
    again = load_scenario(path)
    # the written file states every gain, defaults included; the controllers are the same
    assert replace(again, controllers=s.controllers) == replace(s, source=str(path))
    assert all(again.controller(n) == s.controller(n) for n in s.controllers)
    text = scenario_to_toml(load_scenario("liu2019"))
    assert "[reference]" not in text and "[sensors]" not in text
    assert list(load_scenario("liu2019").controllers) == ["smc_ndo", "asmc", "smc"]


BAD = {
    "lengths": ("[reference]\nheading_changes_deg = [10.0]\nchange_times_s = []\n",
                "reference.change_times_s"),
    "order": ("[reference]\nheading_changes_deg = [10.0, 5.0]\nchange_times_s = [5.0, 1.0]\n",
              "reference.change_times_s"),
    "late": ("[reference]\nheading_changes_deg = [10.0]\nchange_times_s = [99.0]\n",
             "reference.change_times_s"),
    "not a list": ("[reference]\nheading_changes_deg = 10.0\nchange_times_s = [1.0]\n",
                   "reference.heading_changes_deg"),
    "text in list": ('[reference]\nheading_changes_deg = ["a"]\nchange_times_s = [1.0]\n',
                     "reference.heading_changes_deg[0]"),
    "rate": ("[reference]\nmax_rate_deg_s = 0.0\n", "reference.max_rate_deg_s"),
    "noise": ("[sensors]\nheading_noise_deg = -1.0\n", "sensors.heading_noise_deg"),
    "observer": ('[sensors]\nobserver = "magic"\n', "sensors.observer"),
    "unknown": ("[sensors]\ncompass = 1.0\n", "sensors.compass"),
    "no waves": ('[sensors]\nobserver = "wave_filter"\n', "sensors.wave_frequency_rad_s"),
    "pid gain": ("[controllers.pid]\ndamping = -1.0\n", "controllers.pid.damping"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_new_sections_one_line_exit_2(case, tmp_path, capsys):
    extra, field = BAD[case]
    base = load_scenario("liu2019").with_overrides(simulation={"duration_s": 50.0, "seeds": 1})
    if case == "no waves":
        base = base.with_overrides(sea={"disturbance": "none"})
    path = tmp_path / "bad.toml"
    path.write_text(scenario_to_toml(base) + "\n" + extra)
    out = tmp_path / "never"
    status = main(["run", str(path), "--out", str(out)])
    _, err = capsys.readouterr()
    assert status == 2 and len(err.strip().splitlines()) == 1 and field in err, err
    assert not out.exists()


@pytest.mark.parametrize(("args", "needle"), [
    (["--budget", "3"], "--budget"),
    (["--budget", "x"], "--budget"),
    (["--controller", "fuzzy"], "--controller"),
    (["--hs-m", "-1"], "--hs-m"),
    (["--hs-m", "a,b"], "--hs-m"),
    (["--rate-weight", "-1"], "--rate-weight"),
    (["--seeds", "0"], "--seeds"),
])
def test_bad_tune_options_one_line_exit_2(args, needle, tmp_path, capsys):
    out = tmp_path / "never"
    status = main(["tune", "liu2019", "--duration", "10", "--out", str(out), *args])
    _, err = capsys.readouterr()
    assert status == 2 and len(err.strip().splitlines()) == 1 and needle in err, err
    assert not out.exists()
