"""The simulation core: compiled and numpy paths agree for every combination of built-ins."""

import functools
import math
import warnings

import numpy as np
import pytest

from seapilot.control.controllers import OpenLoop
from seapilot.control.sensors import SensorModel
from seapilot.errors import SimulationError
from seapilot.io.scenario import load_scenario
from seapilot.sea.environment import RealisedEnvironment
from seapilot.sim import engine, fastengine
from seapilot.studies.runner import realise_disturbance, realise_environment

SEEDS = (0, 1, 2)
CONTROLLERS = ("smc", "asmc", "smc_ndo", "pid", "lqr", "open_loop")
TOLERANCE = 1e-12
"""Relative agreement of the two paths: signals relative to each signal's largest value,
metrics relative to each metric (the sums run in a different order)."""


def _scenario(plant: str, course_change: bool):
    s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 30.0, "seeds": 3},
                                                vessel={"plant": plant})
    if course_change:
        s = s.with_overrides(reference={"heading_changes_deg": [10.0, -5.0],
                                        "change_times_s": [2.0, 15.0]})
    return s


def _controller(s, name):
    if name == "open_loop":
        return OpenLoop((0.0, 7.05, 15.0), (0.0, math.radians(10), math.radians(-5)))
    return s.controller(name)


def _agree(a, b):
    assert sorted(a.signals) == sorted(b.signals)
    assert sorted(a.metrics) == sorted(b.metrics)
    for name, ref in b.signals.items():
        got = a.signals[name]
        assert np.array_equal(np.isnan(got), np.isnan(ref)), name
        scale = np.nanmax(np.abs(ref)) if np.isfinite(ref).any() else 0.0
        if scale > 0:
            assert np.nanmax(np.abs(got - ref)) <= TOLERANCE * scale, name
    for name, ref in b.metrics.items():
        assert np.array_equal(np.isnan(a.metrics[name]), np.isnan(ref)), name
        ok = np.isfinite(ref)
        assert np.all(np.abs(a.metrics[name][ok] - ref[ok]) <= TOLERANCE * np.abs(ref[ok])), name


@pytest.mark.parametrize("plant", ["yaw1dof", "fourdof"])
@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("variant", ["plain", "stage", "sensors", "wave_filter", "track",
                                     "course_change"])
def test_compiled_equals_reference(plant, controller, variant, monkeypatch):
    # The paper's cases take a lane loop (1-DOF or 4-DOF), the others the general loop:
    # count the lane loop's calls, so that the matrix is known to exercise both.
    lane_loop = "_lane_all" if plant == "yaw1dof" else "_lane4_all"
    calls = []
    inner = getattr(fastengine, lane_loop)
    monkeypatch.setattr(fastengine, lane_loop, lambda *a: calls.append(1) or inner(*a))
    s = _scenario(plant, variant == "course_change")
    sim = s.simulation
    moments, elevations = realise_disturbance(s, SEEDS)
    kwargs = {"elevations_m": elevations, "seeds": SEEDS, "reference": s.reference_signal()}
    if variant == "stage":
        kwargs["controller_sampling"] = "stage"
    if variant in ("sensors", "wave_filter"):
        model = SensorModel(math.radians(0.2), math.radians(0.5), math.radians(0.05), 0.0)
        kwargs["sensors"] = model.realise(SEEDS, sim.n_steps)
    if variant == "wave_filter":
        kwargs["observer"] = s.with_overrides(sensors={"observer": "wave_filter"}).observer()
    if variant == "track":
        kwargs["track"] = True
    args = (s.plant(), s.steering_machine(), _controller(s, controller), moments, sim.dt_s,
            sim.n_steps)
    compiled = engine.simulate_batch(*args, path="compiled", **kwargs)
    reference = engine.simulate_batch(*args, path="reference", **kwargs)
    _agree(compiled, reference)
    assert np.all(compiled.metrics["yaw_deg"] > 0)
    in_lanes = controller in ("smc", "asmc", "smc_ndo") and variant in ("plain", "stage",
                                                                        "course_change")
    assert len(calls) == in_lanes


@pytest.mark.parametrize("ship", ["mariner", "container", "tanker", "kvlcc2"])
@pytest.mark.parametrize("controller", ["smc", "smc_ndo", "pid", "lqr"])
@pytest.mark.parametrize("variant", ["plain", "track", "course_change"])
def test_library_ships_compiled_equal_reference(ship, controller, variant):
    # The ship library's kernels in the compiled loop (fastengine's plant switch) against
    # the same kernels run per run as Python on the numpy path.
    s = load_scenario("liu2019").with_overrides(
        simulation={"duration_s": 30.0, "seeds": 3}, vessel={"model": ship},
        sea={"moment": "wave_shaped"})
    if variant == "course_change":
        s = s.with_overrides(reference={"heading_changes_deg": [10.0],
                                        "change_times_s": [2.0]})
    sim = s.simulation
    moments, _ = realise_disturbance(s, SEEDS)
    kwargs = {"seeds": SEEDS, "reference": s.reference_signal(), "track": variant == "track",
              "record": "all"}
    args = (s.plant(), s.steering_machine(), s.controller(controller), moments, sim.dt_s,
            sim.n_steps)
    compiled = engine.simulate_batch(*args, path="compiled", **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reference = engine.simulate_batch(*args, path="reference", **kwargs)
    assert engine.engine_path([s.plant()], [s.steering_machine()], [s.controller(controller)],
                              None) == "compiled"
    _agree(compiled, reference)
    assert np.all(compiled.metrics["speed_loss_kn"] != 0)


ENVIRONMENTS = {
    "wind": {"wind": {"speed_m_s": 15.0, "direction_deg": 60.0}},
    "gusts": {"wind": {"speed_m_s": 15.0, "direction_deg": 60.0, "gusts": "norsok"}},
    "current": {"current": {"speed_m_s": 1.0, "direction_deg": 120.0}},
    "wind_current": {"wind": {"speed_m_s": 20.0, "direction_deg": 300.0, "gusts": "norsok",
                              "model": "isherwood72"},
                     "current": {"speed_m_s": 1.5, "direction_deg": 45.0}},
}


@functools.cache
def _environment_case(plant, environment):
    vessel = {"plant": plant} if plant in ("yaw1dof", "fourdof") else {"model": plant}
    sea = {} if "plant" in vessel else {"sea": {"moment": "wave_shaped"}}
    s = load_scenario("liu2019").with_overrides(
        simulation={"duration_s": 30.0, "seeds": 2}, vessel=vessel, **sea,
        **ENVIRONMENTS[environment])
    return s, realise_disturbance(s, SEEDS[:2])[0], realise_environment(s, SEEDS[:2])


@pytest.mark.parametrize("plant", ["yaw1dof", "fourdof", "mariner", "container"])
@pytest.mark.parametrize("environment", list(ENVIRONMENTS))
@pytest.mark.parametrize("controller", ["smc_ndo", "pid"])
def test_wind_and_current_compiled_equal_reference(plant, environment, controller):
    # The wind kernels and the current's drift in the compiled general loop against the
    # numpy path's RealisedEnvironment.loads at every stage, the track on.
    _check_environment_case(plant, environment, controller)


def test_tanker_in_wind_and_current_compiled_equals_reference():
    _check_environment_case("tanker", "wind_current", "smc_ndo")


def _check_environment_case(plant, environment, controller):
    s, moments, env = _environment_case(plant, environment)
    sim = s.simulation
    args = (s.plant(), s.steering_machine(), s.controller(controller), moments, sim.dt_s,
            sim.n_steps)
    kwargs = {"seeds": SEEDS[:2], "track": True, "environment": env}
    assert engine.engine_path([args[0]], [args[1]], [args[2]], None, env) == "compiled"
    compiled = engine.simulate_batch(*args, path="compiled", **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reference = engine.simulate_batch(*args, path="reference", **kwargs)
    _agree(compiled, reference)
    wind = "wind" in ENVIRONMENTS[environment]
    assert np.any(compiled.signals["wind_yaw_moment_Nm"] != 0) == wind
    if "current" in ENVIRONMENTS[environment]:
        # The drift is in the track: the same run without the current ends elsewhere.
        still = engine.simulate_batch(*args, path="compiled", seeds=SEEDS[:2], track=True,
                                      environment=RealisedEnvironment(
                                          env.wind, None, env.wind_speed_m_s, env.step_s))
        assert np.all(np.abs(still.signals["east_m"][:, -1]
                             - compiled.signals["east_m"][:, -1]) > 1.0)


def test_auto_path_is_compiled_for_built_ins_and_numpy_with_a_notice_otherwise():
    s = _scenario("yaw1dof", False)
    sim = s.simulation
    moments, _ = realise_disturbance(s, SEEDS)
    plant, steering = s.plant(), s.steering_machine()
    assert engine.engine_path([plant], [steering], [s.controller("smc")]) == "compiled"

    class MySMC(type(s.controller("smc"))):
        pass

    mine = MySMC(plant.coefficients)
    assert engine.engine_path([plant], [steering], [mine]) == "reference"
    with pytest.warns(engine.PurePythonWarning, match="MySMC has no compiled form"):
        slow = engine.simulate_batch(plant, steering, mine, moments, sim.dt_s, sim.n_steps)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fast = engine.simulate_batch(plant, steering, s.controller("smc"), moments, sim.dt_s,
                                     sim.n_steps)
    _agree(fast, slow)


def test_record_keeps_the_series_asked_for_and_every_run_s_metrics():
    s = _scenario("yaw1dof", False)
    sim = s.simulation
    moments, _ = realise_disturbance(s, SEEDS)
    args = (s.plant(), s.steering_machine(), s.controller("smc_ndo"), moments, sim.dt_s,
            sim.n_steps)
    full = engine.simulate_batch(*args, seeds=SEEDS)
    some = engine.simulate_batch(*args, seeds=SEEDS, record=[2])
    none = engine.simulate_batch(*args, seeds=SEEDS, record="none")
    assert some.recorded == (2,) and some.yaw_rad.shape == (1, sim.n_steps + 1)
    assert np.array_equal(some.run(2).yaw_rad, full.run(2).yaw_rad)
    with pytest.raises(IndexError, match="run 0 was not recorded"):
        some.run(0)
    assert none.signals == {}
    for key in full.metrics:
        assert np.array_equal(none.metrics[key], full.metrics[key], equal_nan=True)


@pytest.mark.parametrize("path", ["compiled", "reference"])
def test_a_failing_run_is_named_or_left_nan(path):
    s = _scenario("yaw1dof", False)
    sim = s.simulation
    moments, _ = realise_disturbance(s, SEEDS)
    moments[1] *= 200.0  # only seed 1 is driven beyond the runaway bound
    args = (s.plant(), s.steering_machine(), s.controller("smc"), moments, sim.dt_s,
            sim.n_steps)
    with pytest.raises(SimulationError, match=r"ran away at t = .* s \(seed 1\): state "
                                              r"yaw_rate_rad_s"):
        engine.simulate_batch(*args, seeds=SEEDS, path=path)
    got = engine.simulate_batch(*args, seeds=SEEDS, path=path, on_divergence="nan")
    assert np.isnan(got.metrics["yaw_deg"][1])
    assert np.isfinite(got.metrics["yaw_deg"][[0, 2]]).all()


def test_workers_give_the_same_bits_as_one_process():
    from seapilot.studies.runner import simulate_scenario

    s = _scenario("yaw1dof", True).with_overrides(simulation={"seeds": 7})
    one = simulate_scenario(s, ["smc_ndo", "asmc"], record=[0, 5], chunk_seeds=3)
    two = simulate_scenario(s, ["smc_ndo", "asmc"], record=[0, 5], chunk_seeds=3, workers=2)
    for name in one:
        assert one[name].recorded == two[name].recorded == (0, 5)
        for key, value in one[name].metrics.items():
            assert np.array_equal(value, two[name].metrics[key], equal_nan=True), key
        for key, value in one[name].signals.items():
            assert np.array_equal(value, two[name].signals[key], equal_nan=True), key
