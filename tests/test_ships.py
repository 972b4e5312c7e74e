"""The ship library: plants, design models, closed loops, scenarios and turning circles.

The MSS comparison of the kernels themselves is in test_ships_mss.py; the turning circles
and zig-zags of the seapilot plants against MSS's own turncircle.m and zigzag.m
(tests/data/mss/) are in test_verdict.py, on the verdict's manoeuvres.
"""

import math
import warnings

import numpy as np
import pytest

from seapilot import check_component
from seapilot.cli.commands import main
from seapilot.control.controllers import CONTROLLERS
from seapilot.control.reference import ReferenceModel
from seapilot.errors import ConfigError
from seapilot.io.scenario import load_scenario, scenario_from_dict
from seapilot.models.fourdof import FourDofModel
from seapilot.models.vessel import YawModel
from seapilot.ships import mss
from seapilot.ships.design import design_model, steady_turn
from seapilot.ships.library import SHIP_NAMES, SHIPS, ship
from seapilot.ships.plant import TANKER_NOMINAL_SPEED_M_S, container_plant, tanker_plant
from seapilot.sim.engine import PurePythonWarning, simulate_batch

LIBRARY_SHIPS = ("mariner", "container", "tanker")


@pytest.mark.parametrize("name", SHIP_NAMES)
def test_every_library_plant_conforms_to_the_plant_protocol(name):
    report = check_component(ship(name).plant(), "plant")
    assert report.ok, report.problems


def test_plants_and_mss_functions_share_one_implementation():
    # The plant's derivative is the MSS function's, in the plant's state order and units.
    x = np.array([7.2, 0.3, 0.004, 0.1])
    xdot, _ = mss.mariner([x[0] - 7.7175, x[1], x[2], 0, 0, x[3], 0.05], 0.0)
    f = ship("mariner").plant().derivative(x[:, None], [0.05], 0.0)[:, 0]
    np.testing.assert_allclose(f, xdot[[0, 1, 2, 5]], rtol=1e-12)
    plant = container_plant(90.0)
    x = np.array([7.5, -0.2, 0.01, 0.003, 0.05, 0.2, 1.3])
    xdot, _ = mss.container([7.5, -0.2, 0.003, 0, 0, 0.2, 0.01, 0.05, -0.04, 78.0],
                            [0.0, 90.0])
    f = plant.derivative(x[:, None], [0.04], 0.0)[:, 0]  # the project's rudder sign
    np.testing.assert_allclose(f[:6], xdot[[0, 1, 6, 2, 7, 5]], rtol=1e-12)
    assert f[6] * 60 == pytest.approx(xdot[9], rel=1e-12)


def test_mariner_nomoto_model_equals_mss():
    # MSS mssExamples/exNomoto.m: T1 = 118, T2 = 7.8, T3 = 18.5 s, K = 0.185 1/s (MSS's
    # rudder sign); CRAFT/SHIP/SIMmariner.m: T = 107.3 s.
    d = ship("mariner").design()
    assert d.K_per_s == pytest.approx(-0.185, abs=5e-4)
    assert d.T1_s == pytest.approx(118, abs=0.5)
    assert d.T2_s == pytest.approx(7.8, abs=0.05)
    assert d.T3_s == pytest.approx(18.5, abs=0.05)
    assert d.T_s == pytest.approx(107.3, abs=0.1)
    # With sway and yaw the only dynamic states coupled to the rudder, the moment-matched
    # T is Nomoto's T1 + T2 - T3.
    assert d.T_s == pytest.approx(d.T1_s + d.T2_s - d.T3_s, rel=1e-9)


@pytest.mark.parametrize("plant", [YawModel(), YawModel(speed_m_s=4.0)],
                         ids=["15kn", "4m_s"])
def test_design_model_recovers_the_closed_form_of_eq_6(plant):
    c = plant.coefficients
    d = design_model(plant, math.radians(25.0))
    for name in ("a1", "a2", "a3", "a4"):
        assert getattr(d.coefficients, name) == pytest.approx(getattr(c, name), rel=1e-6)
    assert d.K_per_s == pytest.approx(-c.a3 / c.a1, rel=1e-6)


@pytest.mark.parametrize(("name", "tolerance"), [("mariner", 0.24), ("container", 0.13),
                                               ("tanker", 0.16)])
def test_design_model_approximates_the_steady_turns_it_was_fitted_to(name, tolerance):
    # The steady yaw rate of eq. (6) with the design coefficients, against the ship's own at
    # 40-100 % of the rudder limit.  One quadratic term cannot follow the Mariner's steady
    # rate, which hardly grows beyond 20 deg of rudder: docs/ships.md gives these figures.
    d = ship(name).design()
    c = d.coefficients
    for delta, r_ship in zip(d.turn_rudder_rad, d.turn_rate_rad_s, strict=True):
        side = math.copysign(1.0, r_ship)
        # a1 r + a2 side r^2 + a3 delta = 0, the root on the ship's side
        a, b, k = c.a2 * side, c.a1, c.a3 * delta
        roots = np.roots([a, b, k])
        r_model = roots[np.isreal(roots) & (np.sign(roots.real) == side)].real
        assert r_model.size == 1
        assert abs(r_model[0] / r_ship - 1) < tolerance, (name, delta)


def test_design_model_of_the_4dof_naval_vessel_includes_its_sway():
    d = design_model(FourDofModel(), math.radians(25.0))
    # Sway slows the yaw response: a longer T than the 1-DOF model's 3.23 s.
    assert d.T_s > 5 * (-1 / YawModel().coefficients.a1)
    x = steady_turn(FourDofModel(), math.radians(10.0))
    assert x[3] < 0  # positive rudder turns to port


def test_step_response_follows_the_nomoto_model():
    # A small rudder step on the (symmetric) container ship: the yaw rate after 600 s is
    # within 3 % of K delta (1 - exp(-t/T)) of the design model.
    plant = ship("container").plant()
    d = plant.design
    delta, n, dt = math.radians(0.5), 1200, 0.5
    from seapilot.control.controllers import OpenLoop
    from seapilot.models.steering import SteeringMachine

    steering = SteeringMachine(max_angle_rad=0.1, max_rate_rad_s=1e3, dead_band_rad=0.0,
                               time_constant_s=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", PurePythonWarning)  # the ships run compiled
        b = simulate_batch(plant, steering, OpenLoop((0.0,), (delta,)), np.zeros((1, 2 * n + 1)),
                           dt, n)
    t = b.time_s
    nomoto = d.K_per_s * delta * (1 - np.exp(-t / d.T_s))
    r = b.yaw_rate_rad_s[0]
    assert abs(r[-1] - nomoto[-1]) < 0.03 * abs(nomoto[-1])
    assert np.max(np.abs(r - nomoto)) < 0.1 * abs(nomoto[-1])


@pytest.mark.parametrize("name", LIBRARY_SHIPS)
def test_every_controller_settles_a_heading_change_with_the_default_gains(name):
    entry = ship(name)
    plant, steering = entry.plant(), entry.steering_machine()
    design, gains = entry.coefficients(), entry.default_gains()
    dt, n = 1.0, 900 if name == "tanker" else 600
    w = entry.heading_bandwidth_rad_s
    ref = ReferenceModel(w, 1.0, math.radians(0.5), math.radians(0.05)).generate(
        [math.radians(10.0)], [10.0], dt, n)
    controllers = []
    for cname, cls in CONTROLLERS.items():
        kw = {"design": design, **gains[cname]}
        if "rudder_limit_rad" in cls.__dataclass_fields__:
            kw["rudder_limit_rad"] = math.radians(entry.max_rudder_deg)
        controllers.append(cls(**kw))
    final = {}
    for controller in controllers:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PurePythonWarning)
            b = simulate_batch(plant, steering, controller, np.zeros((1, 2 * n + 1)), dt, n,
                               reference=ref)
        final[controller.name] = math.degrees(b.yaw_rad[0, -1])
        assert np.all(np.abs(np.degrees(b.rudder_rad)) <= entry.max_rudder_deg + 1e-9)
    # SMC and ASMC have no integral action: the Mariner's asymmetric Y0, N0 terms and the
    # tanker's propeller side force leave them a steady offset of a few tenths of a degree.
    assert all(abs(v - 10.0) < 0.5 for v in final.values()), final


def test_scenario_selects_a_library_ship():
    # A scenario without [controllers.*] gains: the ship's defaults apply (the packaged
    # scenarios carry the naval vessel's gains, which override them).
    s = scenario_from_dict({"vessel": {"model": "mariner"}, "sea": {"moment": "wave_shaped"}})
    assert s.plant().name == "mariner"
    st = s.steering_machine()
    assert math.degrees(st.max_angle_rad) == pytest.approx(40.0)
    assert math.degrees(st.max_rate_rad_s) == pytest.approx(5.0)
    assert s.controller("pid").natural_frequency_rad_s == pytest.approx(0.05)
    assert s.controller("smc").design == s.plant().coefficients
    assert s.controller("smc").eta == pytest.approx(0.1)
    paper = load_scenario("liu2019").with_overrides(vessel={"model": "mariner"},
                                                    sea={"moment": "wave_shaped"})
    assert paper.controller("smc").eta == 2.0
    # An explicit [steering] is the user's, not the ship's.
    own = s.with_overrides(steering={"max_angle_deg": 30.0})
    assert math.degrees(own.steering_machine().max_angle_rad) == pytest.approx(30.0)
    tanker = s.with_overrides(vessel={"model": "tanker", "speed_kn": 12.0,
                                      "water_depth_m": 30.0})
    assert tanker.plant().nominal_speed_m_s == pytest.approx(12.0 * 1852 / 3600, rel=1e-9)


@pytest.mark.parametrize(("overrides", "message"), [
    ({"vessel": {"model": "ferry"}}, "naval_vessel, naval_vessel_4dof, mariner, container, "
                                     "tanker"),
    ({"vessel": {"model": "container", "water_depth_m": 30.0}}, "no shallow-water terms"),
    ({"vessel": {"model": "tanker", "speed_kn": 17.0}}, "at most 15.99 kn"),
    ({"vessel": {"model": "tanker", "water_depth_m": 18.0}}, "> 18.5 m"),
    ({"vessel": {"model": "mariner", "plant": "fourdof"}}, "own plant"),
])
def test_bad_ship_settings_get_one_clear_line(overrides, message):
    with pytest.raises(ConfigError, match=message):
        load_scenario("template").with_overrides(sea={"moment": "wave_shaped"},
                                                 **overrides).plant()


def test_cli_lists_the_ships_and_rejects_an_unknown_one(tmp_path, capsys):
    assert main(["ships"]) == 0
    out = capsys.readouterr().out
    for name in SHIPS:
        assert f"{name}:" in out
    assert "Chislett & Strom-Tejsen (1965)" in out and "Son & Nomoto (1982)" in out
    bad = tmp_path / "bad.toml"
    bad.write_text('[vessel]\nmodel = "ferry"\n')
    assert main(["run", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "mariner, container, tanker" in err
    assert not (tmp_path / "out").exists()


def test_seapilot_run_on_a_library_ship_leaves_out_the_naval_vessels_moment_figures(
        tmp_path, capsys):
    scenario = tmp_path / "tanker.toml"
    scenario.write_text('name = "tanker_demo"\n[simulation]\ndt_s = 1.0\nduration_s = 10.0\n'
                        'seeds = 1\n[vessel]\nmodel = "tanker"\nwater_depth_m = 40.0\n'
                        '[sea]\nmoment = "wave_shaped"\n')
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PurePythonWarning)
        assert main(["run", str(scenario), "--out", str(tmp_path / "out")]) == 0
    names = {p.name for p in (tmp_path / "out").iterdir()}
    assert {"fig4_yaw.png", "metrics.csv", "report.html"} <= names
    assert not names & {"fig7_rudder_moment.png", "fig8_hydrodynamic_moment.png"}
    assert "tanker_demo" in capsys.readouterr().out


def test_the_tanker_s_written_out_nominal_speed_is_the_root_the_plant_solves_for():
    assert TANKER_NOMINAL_SPEED_M_S == tanker_plant(80.0).nominal_speed_m_s
    assert SHIPS["tanker"].nominal_speed_m_s == TANKER_NOMINAL_SPEED_M_S


@pytest.mark.parametrize(("model", "speed_kn", "top"), [("container", 40.0, "160 rpm"),
                                                         ("tanker", 30.0, "80 rpm")])
def test_a_speed_the_ship_cannot_make_is_one_line_on_the_speed(tmp_path, capsys, model,
                                                                speed_kn, top):
    (tmp_path / "s.toml").write_text(f'[vessel]\nmodel = "{model}"\nspeed_kn = {speed_kn}\n'
                                     '[sea]\nmoment = "wave_shaped"\n')
    assert main(["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("seapilot: error: vessel.speed_kn: "), err
    assert top in err[0] and "Traceback" not in err[0]
    assert not (tmp_path / "o").exists()
