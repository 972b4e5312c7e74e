"""Wind and current: MSS's own numbers, the kernels, the gusts' spectrum, the engine's
hand-checkable balances, the scenario keys and the sweep axes."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from seapilot.control.controllers import OpenLoop
from seapilot.errors import ConfigError
from seapilot.io.scenario import load_scenario, scenario_from_dict, scenario_to_toml
from seapilot.models.fourdof import FourDofModel
from seapilot.models.steering import SteeringMachine
from seapilot.models.vessel import YawModel
from seapilot.sea import wind as w
from seapilot.sea.current import UniformCurrent, relative_velocity
from seapilot.sea.environment import Environment, RealisedEnvironment
from seapilot.seeding import generator
from seapilot.sim.conformance import check_component
from seapilot.sim.engine import PurePythonWarning, engine_path, simulate_batch

DATA = Path(__file__).parent / "data" / "mss_wind"


def rows(name):
    with open(DATA / name, newline="") as fh:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(fh)]


def close(got, expected, scale):
    """1e-9 relative; where MSS's value is a rounding residue of zero (exactly 180 deg:
    MSS's interpolation leaves ~1e-17 of a coefficient), 1e-12 of the quantity's scale."""
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12 * scale)


# -- MSS reference values (tests/data/mss_wind/make_reference.m, GNU Octave 7.3) -----

def test_isherwood72_equals_mss():
    table = rows("isherwood72.csv")
    assert len(table) == 25
    for r in table:
        tau, cx, cy, cn = w.isherwood72(r["gamma_r"], r["V_r"], r["Loa"], r["B"], r["ALw"],
                                        r["AFw"], r["A_SS"], r["S"], r["C"], r["M"])
        q = 0.5 * w.RHO_AIR_KG_M3 * r["V_r"] ** 2
        close(tau, [r["tauX"], r["tauY"], r["tauN"]], q * r["ALw"] * r["Loa"])
        close([cx, cy, cn], [r["CX"], r["CY"], r["CN"]], 1.0)


def test_blendermann94_equals_mss():
    table = rows("blendermann94.csv")
    assert {int(r["vessel_no"]) for r in table} == set(range(1, 18))
    for r in table:
        tau, *coefficients = w.blendermann94(r["gamma_r"], r["V_r"], r["AFw"], r["ALw"],
                                             r["sH"], r["sL"], r["Loa"], int(r["vessel_no"]))
        q = 0.5 * w.RHO_AIR_KG_M3 * r["V_r"] ** 2
        close(tau, [r["tauX"], r["tauY"], r["tauN"]], q * r["ALw"] * r["Loa"])
        close(coefficients, [r["CX"], r["CY"], r["CK"], r["CN"]], 1.0)


def test_vector_calls_equal_mss():
    table = rows("vector_calls.csv")
    gam = np.array([r["gamma_r"] for r in table])
    tau, cx, cy, ck, cn = w.blendermann94(gam, 20, 160.7, 434.8, 5.1, 1.48, 55.0, 13)
    assert tau.shape == (3, gam.size)
    scale = 0.5 * w.RHO_AIR_KG_M3 * 400 * 434.8 * 55
    close(tau, [[r[f"b_tau{c}"] for r in table] for c in "XYN"], scale)
    close([cx, cy, ck, cn], [[r[f"b_C{c}"] for r in table] for c in "XYKN"], 1.0)
    tau, cx, cy, cn = w.isherwood72(gam, 20, 100, 30, 900, 300, 100, 100, 50, 2)
    scale = 0.5 * w.RHO_AIR_KG_M3 * 400 * 900 * 100
    close(tau, [[r[f"i_tau{c}"] for r in table] for c in "XYN"], scale)
    close([cx, cy, cn], [[r[f"i_C{c}"] for r in table] for c in "XYN"], 1.0)


def test_blendermann94_refuses_an_unknown_vessel():
    with pytest.raises(ValueError, match="vessel_no must be an integer 1..17"):
        w.blendermann94(0.3, 10, 100, 300, 3, 1, 50, 18)


# -- kernels -------------------------------------------------------------------------

P = w.NAVAL_VESSEL_WIND.vector(8.6)


@pytest.mark.parametrize("model", [1, 2])
def test_compiled_batch_equals_python_kernels(model):
    rng = np.random.default_rng(5)
    u, v, psi = rng.uniform(-2, 9, 30), rng.uniform(-2, 2, 30), rng.uniform(-7, 7, 30)
    speed = rng.uniform(0, 30, 30)
    out = w.wind_loads_batch(u, v, psi, speed, 1.3, model, P)
    expected = np.array([w.wind_loads(*a, 1.3, model, P) for a in zip(u, v, psi, speed,
                                                                        strict=True)]).T
    np.testing.assert_allclose(out, expected, rtol=1e-13, atol=1e-9)


@pytest.mark.parametrize("model", [1, 2])
def test_loads_are_mirror_symmetric(model):
    for gamma in np.linspace(0.05, 3.1, 12):
        x, y, k, n = w.wind_force(gamma, 12.0, model, P)
        xm, ym, km, nm = w.wind_force(-gamma, 12.0, model, P)
        assert (xm, ym, km, nm) == pytest.approx((x, -y, -k, -n), rel=1e-12)
        # The engine's wrapping: the same angle a turn further gives the same loads.
        assert w.wind_force(gamma + 2 * math.pi, 12.0, model, P) == pytest.approx(
            (x, y, k, n), rel=1e-9)


def test_relative_wind_conventions():
    # A ship at rest heading north; wind from the east (starboard): gamma = -90 deg.
    speed, gamma = w.relative_wind(0.0, 0.0, 0.0, 10.0, math.radians(90.0))
    assert speed == pytest.approx(10.0) and gamma == pytest.approx(-math.pi / 2)
    # Heading east into that wind: a head wind.  Moving in still air: a head wind at U.
    assert w.relative_wind(0.0, 0.0, math.radians(90.0), 10.0, math.radians(90.0)) == \
        pytest.approx((10.0, 0.0), abs=1e-12)
    assert w.relative_wind(7.0, 0.0, 1.0, 0.0, 0.0) == pytest.approx((7.0, 0.0))
    # A following wind as fast as the ship: no relative wind.
    assert w.relative_wind(5.0, 0.0, 0.0, 5.0, math.pi)[0] == pytest.approx(0.0, abs=1e-12)


def test_beam_wind_levers_by_hand():
    # Blendermann at 90 deg: den = 1, CY = CD_t, so Y = q CD_t A_L, K = kappa s_H Y and
    # N = s_L Y with s_L = L/2 - C; wind from port (gamma = +90 deg) pushes to starboard.
    a = w.NAVAL_VESSEL_WIND
    cdt, _, _, _, kappa = w.BLENDERMANN_DATA[a.blendermann_vessel - 1]
    q = 0.5 * w.RHO_AIR_KG_M3 * 15.0**2
    x, y, k, n = w.wind_force(math.pi / 2, 15.0, 1, P)
    assert y == pytest.approx(q * cdt * a.lateral_area_m2, rel=1e-12) and y > 0
    assert k == pytest.approx(kappa * a.centroid_height_m * y, rel=1e-12)
    assert n == pytest.approx((a.loa_m / 2 - a.centroid_from_bow_m) * y, rel=1e-12)
    # Isherwood has no roll coefficient: the lateral force at the centroid height.
    _, y2, k2, _ = w.wind_force(-math.pi / 2, 15.0, 2, P)
    assert y2 < 0 and k2 == pytest.approx(a.centroid_height_m * y2, rel=1e-12)


def test_head_wind_has_no_side_load():
    for model in (1, 2):
        x, y, k, n = w.wind_loads(7.7, 0.0, 0.4, 20.0, 0.4, model, P)
        assert x < 0 and (y, k, n) == (0.0, 0.0, 0.0)


# -- gusts ---------------------------------------------------------------------------

def test_froya_variance_closed_form_and_quadrature_agree():
    s = w.FroyaSpectrum(18.0)
    assert s.variance(0.0, 1e7) == pytest.approx(s.variance(), rel=1e-4)
    assert w.FroyaSpectrum(0.0).variance() == 0.0


def test_gusts_have_the_mean_and_the_band_variance():
    # Ensemble over 160 seeds x 1200 s: the expected time-averaged square deviation from
    # the mean wind is exactly the band integral (random phases).  Measured: mean 19.971
    # m/s (standard error 0.023), variance 0.991 of the integral (standard error 0.008);
    # with 2000 seeds 20.007 m/s and 0.9998.  Tolerances are about four standard errors.
    field = w.WindField(20.0, 0.0, gusts="norsok", n_components=120)
    target = field.gust_variance()
    assert target == pytest.approx(w.FroyaSpectrum(20.0).variance(1 / 3600, 1.0), rel=1e-9)
    series = np.stack([field.speed_series(0.5, 2401, generator(s, "wind"))
                       for s in range(160)])
    assert abs(series.mean() - 20.0) < 0.1
    per_seed = ((series - 20.0) ** 2).mean(axis=1)
    assert per_seed.mean() == pytest.approx(target, rel=0.035)
    assert np.array_equal(series[3], field.speed_series(0.5, 2401, generator(3, "wind")))


def test_steady_wind_draws_nothing():
    rng = generator(0, "wind")
    state = rng.bit_generator.state
    assert np.all(w.WindField(12.0, 0.0).speed_series(0.05, 11, rng) == 12.0)
    assert rng.bit_generator.state == state


# -- the engine ----------------------------------------------------------------------

def run(plant, env, n_steps, dt=0.1, controller=None, track=False, seeds=(0,)):
    n = len(seeds)
    real = env.realise(dt / 2, 2 * n_steps + 1, seeds)
    return simulate_batch(plant, SteeringMachine(), controller or OpenLoop(), np.zeros(
        (n, 2 * n_steps + 1)), dt, n_steps, environment=real, track=track, seeds=seeds)


def test_beam_wind_on_the_fourdof_plant_by_hand():
    # Wind from the west on a ship heading north: on the port beam, no controller.  After
    # one short step M nu_dot equals the hand-computed loads (Y, K, N); X is not applied.
    plant = FourDofModel()
    u0 = plant.speed_m_s
    env = Environment(w.WindField(20.0, math.radians(270.0)))
    dt = 1e-3
    res = run(plant, env, 1, dt=dt)
    nu_dot = np.array([(res.signals[n][0, 1] - res.signals[n][0, 0]) / dt for n in
                       ("surge_speed_m_s", "sway_speed_m_s", "roll_rate_rad_s",
                        "yaw_rate_rad_s")])
    v_r = math.hypot(u0, 20.0)
    gamma = math.atan2(20.0, u0)                       # from port, forward of the beam
    tau, cx, cy, ck, cn = w.blendermann94(gamma, v_r, 50.0, 230.0, 2.6, 2.0, 54.0, 5)
    q = 0.5 * w.RHO_AIR_KG_M3 * v_r**2
    hand = np.array([0.0, tau[1], q * ck * 230.0 * (230.0 / 54.0), tau[2]])
    np.testing.assert_allclose(plant.mass_matrix @ nu_dot, hand, rtol=2e-3,
                               atol=2e-3 * abs(tau[2]))
    recorded = [res.signals[f"wind_{n}"][0, 0] for n in ("sway_force_N", "roll_moment_Nm",
                                                         "yaw_moment_Nm")]
    np.testing.assert_allclose(recorded, hand[1:], rtol=1e-12)
    assert tau[1] > 0 and hand[2] > 0                  # pushed and heeled to starboard


def test_steady_beam_wind_rudder_balances_the_wind_moment():
    # 1-DOF plant, SMC+NDO, steady wind from starboard, a servo without dead band: at the
    # steady state r = 0, so the rudder moment balances the wind's, delta = -N_wind /
    # N_delta, with N_wind from MSS's blendermann94 at the relative wind of the final
    # heading, mirrored (MSS's formula is for 0..180 deg; from starboard gamma < 0).
    s = load_scenario("liu2019")
    plant = s.plant()
    n_steps = 1500
    real = Environment(w.WindField(15.0, math.radians(90.0))).realise(0.05, 2 * n_steps + 1,
                                                                      [0])
    res = simulate_batch(plant, SteeringMachine(dead_band_rad=0.0), s.controller("smc_ndo"),
                         np.zeros((1, 2 * n_steps + 1)), 0.1, n_steps, environment=real)
    psi, delta = res.signals["yaw_rad"][0, -1], res.signals["rudder_rad"][0, -1]
    assert abs(res.signals["yaw_rate_rad_s"][0, -1]) < 1e-12
    speed, gamma = w.relative_wind(plant.speed_m_s, 0.0, psi, 15.0, math.radians(90.0))
    assert gamma < 0
    n_wind = -w.blendermann94(-gamma, speed, 50.0, 230.0, 2.6, 2.0, 54.0, 5)[0][2]
    assert n_wind < 0                                  # bow pushed to port
    n_delta = plant.vessel.rudder_derivative(plant.speed_m_s)
    assert delta == pytest.approx(-n_wind / n_delta, rel=1e-9)
    assert res.signals["disturbance_estimate_Nm"][0, -1] == pytest.approx(n_wind, rel=1e-6)


@pytest.mark.parametrize("plant", [YawModel(), FourDofModel()], ids=["yaw1dof", "fourdof"])
def test_head_wind_gives_no_yaw(plant):
    env = Environment(w.WindField(25.0, 0.0, gusts="norsok"))
    res = run(plant, env, 200)
    assert np.all(res.signals["yaw_rad"] == 0.0)
    assert np.all(res.signals["yaw_rate_rad_s"] == 0.0)
    assert np.all(res.signals["wind_yaw_moment_Nm"] == 0.0)


@pytest.mark.parametrize("plant", [YawModel(), FourDofModel()], ids=["yaw1dof", "fourdof"])
def test_current_shifts_the_track_by_its_vector(plant):
    n, dt = 300, 0.1
    current = UniformCurrent(1.2, math.radians(120.0))
    still = run(plant, Environment(), n, track=True)
    moving = run(plant, Environment(current=current), n, track=True)
    t = still.time_s
    np.testing.assert_allclose(moving.signals["north_m"][0] - still.signals["north_m"][0],
                               current.north_m_s * t, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(moving.signals["east_m"][0] - still.signals["east_m"][0],
                               current.east_m_s * t, rtol=1e-12, atol=1e-9)
    assert np.array_equal(moving.signals["yaw_rad"], still.signals["yaw_rad"])
    assert still.signals["north_m"][0, -1] == pytest.approx(plant.speed_m_s * n * dt)


def test_current_changes_the_relative_wind():
    # A current setting the ship along at the wind's own speed and direction: calm air.
    env = Environment(w.WindField(1.5, math.pi), UniformCurrent(1.5, 0.0)).realise(
        0.05, 3, [0])
    x, y, k, n = env.loads(np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), 1)
    assert max(abs(x[0]), abs(y[0]), abs(k[0]), abs(n[0])) < 1e-20   # rounding residues
    u_r, v_r = relative_velocity(1.0, 0.0, 0.0, 1.0, 0.0)
    assert (u_r, v_r) == (0.0, 0.0)


def test_environment_conforms_and_path_rules():
    env = Environment(w.WindField(10.0, 1.0, gusts="norsok"), UniformCurrent(0.3, 2.0))
    assert check_component(env, "environment").ok
    real = env.realise(0.05, 5, [0, 1])
    plant = YawModel()
    # The built-in wind and current are compiled; an EnvironmentLoad of one's own is not.
    assert engine_path([plant], [SteeringMachine()], [OpenLoop()], None, real) == "compiled"

    class MyEnvironment(RealisedEnvironment):
        pass

    mine = MyEnvironment(real.wind, real.current, real.wind_speed_m_s, real.step_s)
    assert engine_path([plant], [SteeringMachine()], [OpenLoop()], None, mine) == "reference"
    with pytest.raises(ValueError, match="takes a RealisedEnvironment of the built-in"):
        simulate_batch(plant, SteeringMachine(), OpenLoop(), np.zeros((2, 5)), 0.1, 2,
                       environment=mine, path="compiled")
    with pytest.warns(PurePythonWarning, match="MyEnvironment has no compiled form"):
        slow = simulate_batch(plant, SteeringMachine(), OpenLoop(), np.zeros((2, 5)), 0.1, 2,
                              environment=mine)
    fast = simulate_batch(plant, SteeringMachine(), OpenLoop(), np.zeros((2, 5)), 0.1, 2,
                          environment=real, path="compiled")
    np.testing.assert_allclose(fast.signals["wind_yaw_moment_Nm"],
                               slow.signals["wind_yaw_moment_Nm"], rtol=1e-12)
    with pytest.raises(ValueError, match="2 n_steps \\+ 1 samples"):
        simulate_batch(plant, SteeringMachine(), OpenLoop(), np.zeros((2, 7)), 0.1, 3,
                       environment=real)
    with pytest.raises(ValueError, match="one realisation per row"):
        simulate_batch(plant, SteeringMachine(), OpenLoop(), np.zeros((3, 5)), 0.1, 2,
                       environment=real)


# -- scenarios, runner, sweeps -------------------------------------------------------

def test_scenario_keys_round_trip_and_default_is_unchanged():
    base = load_scenario("liu2019")
    assert "[wind]" not in scenario_to_toml(base) and base.environment() is None
    s = base.with_overrides(wind={"speed_m_s": 12.0, "direction_deg": 45.0,
                                  "model": "isherwood72", "gusts": "norsok"},
                            current={"speed_m_s": 0.8, "direction_deg": 200.0})
    import tomllib

    again = scenario_from_dict(tomllib.loads(scenario_to_toml(s)))
    assert again.wind == s.wind and again.current == s.current
    env = s.environment()
    assert env.wind.model == "isherwood72" and env.wind.beam_m == s.particulars.beam_m
    assert env.current.towards_rad == pytest.approx(math.radians(200.0))


@pytest.mark.parametrize(("section", "values", "message"), [
    ("wind", {"speed_m_s": 60.0}, "wind.speed_m_s: must be >= 0 and <= 50, got 60.0"),
    ("wind", {"direction_deg": 400.0}, "wind.direction_deg: must be >= -360 and <= 360"),
    ("wind", {"model": "fujiwara"}, "wind.model: must be one of blendermann94, isherwood72"),
    ("wind", {"gusts": "kaimal"}, "wind.gusts: must be one of none, norsok, got 'kaimal'"),
    ("wind", {"speed_m_s": 5.0, "centroid_from_bow_m": 80.0},
     "wind.centroid_from_bow_m: must be <= loa_m (54), got 80"),
    ("wind", {"blendermann_vessel": 18}, "wind.blendermann_vessel: must be >= 1 and <= 17"),
    ("current", {"speed_m_s": -0.5}, "current.speed_m_s: must be >= 0 and <= 5, got -0.5"),
    ("current", {"direction_deg": "north"}, "current.direction_deg: must be a number"),
])
def test_bad_wind_and_current_name_the_key(section, values, message):
    with pytest.raises(ConfigError) as info:
        load_scenario("liu2019").with_overrides(**{section: values})
    assert str(info.value).startswith(message)
    assert "\n" not in str(info.value)


def test_runner_passes_wind_and_current(tmp_path):
    from seapilot.studies.runner import simulate

    s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 60.0})
    calm = simulate(s, "smc", seed=0, track=True)
    windy = simulate(s.with_overrides(wind={"speed_m_s": 18.0, "direction_deg": 90.0},
                                      current={"speed_m_s": 1.0, "direction_deg": 90.0}),
                     "smc", seed=0, track=True)
    assert not np.allclose(calm.yaw_rad, windy.yaw_rad)
    assert windy.east_m[-1] - calm.east_m[-1] > 50.0    # 1 m/s east for 60 s, and drift


def test_sweep_takes_wind_and_current_axes():
    from seapilot.studies.campaign import ALLOWED_AXES, run_chunk, sweep_from_text

    text = ('[sweep]\nbase = "liu2019"\nduration_s = 10\n[axes]\ncontroller = ["smc"]\n'
            '"wind.direction_deg" = [0.0, 90.0]\n[axes.wind]\nspeed_m_s = [20.0]\n'
            '[axes.current]\nspeed_m_s = [0.0, 1.0]\ndirection_deg = [90.0]\n')
    sw = sweep_from_text(text)
    names = [n for n, _ in sw.axes]
    assert names == ["controller", "wind.direction_deg", "wind.speed_m_s",
                     "current.speed_m_s", "current.direction_deg"]
    assert "wind.speed_m_s" in ALLOWED_AXES
    chunks = sw.chunks()
    assert len(chunks) == 4 and chunks[1].scenario.wind.direction_deg == 0.0
    head, beam = run_chunk(chunks[0]), run_chunk(chunks[2])
    assert beam[0, :, 0].mean() != head[0, :, 0].mean()
    with pytest.raises(ConfigError, match="axes.wind.speed_m_s: value 99.0"):
        sweep_from_text('[sweep]\nbase = "liu2019"\n[axes]\n"wind.speed_m_s" = [99.0]\n')


def test_cli_bad_wind_is_one_line_and_writes_nothing(tmp_path, capsys):
    from seapilot.cli import main

    text = scenario_to_toml(load_scenario("liu2019")) + "\n[current]\nspeed_m_s = 7.5\n"
    path = tmp_path / "windy.toml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "never")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "current.speed_m_s: must be >= 0 and <= 5, got 7.5" in err[0]
    assert not (tmp_path / "never").exists()
