"""The compiled path against the numpy path: lanes, mixed runs, failures, no series."""

import math
from dataclasses import replace

import numpy as np
import pytest

from seapilot.control.controllers import ASMC, SMC, SMCNDO, OpenLoop
from seapilot.errors import SimulationError
from seapilot.io.scenario import load_scenario
from seapilot.models.steering import SteeringMachine
from seapilot.models.vessel import NAVAL_VESSEL, YawModel
from seapilot.sim import engine
from seapilot.sim.metrics import table2_metrics
from seapilot.studies.runner import realise_disturbance
from seapilot.units import knots_to_m_s

RTOL = 1e-12


def compiled(*args, **kwargs):
    return engine.simulate_batch(*args, path="compiled", **kwargs)


def reference(*args, **kwargs):
    return engine.simulate_batch(*args, path="reference", **kwargs)
SCEN = load_scenario("liu2019").with_overrides(simulation={"duration_s": 60.0, "seeds": 3})
SIM = SCEN.simulation
MOMENTS, ELEVATIONS = realise_disturbance(SCEN, SIM.seed_list)


def assert_signals_close(a, b):
    for name in a.signals:
        x, y = a.signals[name], b.signals[name]
        assert np.array_equal(np.isnan(x), np.isnan(y)), name
        finite = ~np.isnan(x)
        if finite.any():
            scale = np.max(np.abs(x[finite])) or 1.0
            assert np.max(np.abs(x[finite] - y[finite])) <= RTOL * scale, name


def assert_metrics_close(a, b):
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(np.isnan(a[key]), np.isnan(b[key]), err_msg=key)
        ok = ~np.isnan(a[key])
        np.testing.assert_allclose(b[key][ok], a[key][ok], rtol=RTOL, atol=0, err_msg=key)


@pytest.mark.parametrize("name", ["smc_ndo", "asmc", "smc"])
@pytest.mark.parametrize("sampling", ["step", "stage"])
def test_batch_reproduces_reference_engine(name, sampling):
    plant, steering, con = SCEN.plant(), SCEN.steering_machine(), SCEN.controller(name)
    ref = reference(plant, steering, con, MOMENTS, SIM.dt_s, SIM.n_steps,
                    elevations_m=ELEVATIONS, controller_sampling=sampling)
    fast = compiled(plant, steering, con, MOMENTS, SIM.dt_s, SIM.n_steps,
                    elevations_m=ELEVATIONS, controller_sampling=sampling)
    assert_signals_close(ref, fast)
    metrics = compiled(plant, steering, con, MOMENTS, SIM.dt_s, SIM.n_steps,
                       controller_sampling=sampling, record="none").metrics
    assert_metrics_close(table2_metrics(ref), metrics)
    # The controller really acted: the runs are not trivially zero.
    assert np.all(metrics["rudder_deg"] > 0.1)


def test_ideal_servo_and_a_turning_reference():
    steering = SteeringMachine.from_degrees(time_constant_s=0.0)  # rate held over the step
    n = SIM.n_steps
    t = np.arange(n + 1) * SIM.dt_s
    ref = engine.Reference(0.2 * np.sin(0.05 * t), 0.01 * np.cos(0.05 * t),
                           -0.0005 * np.sin(0.05 * t))
    for name in ("smc_ndo", "asmc", "smc"):
        con = SCEN.controller(name)
        a = reference(SCEN.plant(), steering, con, MOMENTS, SIM.dt_s, n, reference=ref)
        b = compiled(SCEN.plant(), steering, con, MOMENTS, SIM.dt_s, n, reference=ref)
        assert_signals_close(a, b)


def test_mixed_runs_in_one_call_equal_separate_batches():
    # Different speeds, controllers and gains, sharing wave rows, in one call.
    plants = [YawModel(NAVAL_VESSEL, knots_to_m_s(v)) for v in (10.0, 15.0)]
    cases = []
    for plant in plants:
        d = plant.coefficients
        cases += [SMCNDO(design=d, eta0=1.0, ndo_gain=10.0), ASMC(design=d, alpha=2.25),
                  SMC(design=d, eta=3.0), SMC(design=d, k=0.2)]
    steering = SCEN.steering_machine()
    plant_list, con_list, rows = [], [], []
    for c_index, con in enumerate(cases):
        plant = plants[c_index // 4]
        for row in (2, 0):
            plant_list.append(plant)
            con_list.append(con)
            rows.append(row)
    got = compiled(plant_list, steering, con_list, MOMENTS, SIM.dt_s, SIM.n_steps,
                   wave_rows=np.array(rows), record="none").metrics
    for i, (plant, con, row) in enumerate(zip(plant_list, con_list, rows, strict=True)):
        ref = table2_metrics(reference(plant, steering, con, MOMENTS[[row]], SIM.dt_s,
                                       SIM.n_steps))
        assert_metrics_close(ref, {k: v[[i]] for k, v in got.items()})


def test_open_loop_and_a_changed_hull_run_compiled():
    con = OpenLoop(times_s=(0.0, 10.0), commands_rad=(0.1, -0.1))
    plant = YawModel(replace(NAVAL_VESSEL, n_rr_kg_m2=-150e6))
    got = compiled(plant, SCEN.steering_machine(), con, MOMENTS, SIM.dt_s, SIM.n_steps).metrics
    ref = table2_metrics(reference(plant, SCEN.steering_machine(), con, MOMENTS, SIM.dt_s,
                                   SIM.n_steps))
    assert engine.engine_path([plant], [SCEN.steering_machine()], [con]) == "compiled"
    assert_metrics_close(ref, got)


def test_divergence_raises_or_gives_nan():
    moments = MOMENTS.copy()
    moments[1, 101] = math.inf
    con = SCEN.controller("smc_ndo")
    with pytest.raises(SimulationError, match=r"diverged at t = 5.10 s \(seed 1\): state "
                                              r"yaw_rate_rad_s is not finite"):
        compiled(SCEN.plant(), SCEN.steering_machine(), con, moments, SIM.dt_s, SIM.n_steps)
    got = compiled(SCEN.plant(), SCEN.steering_machine(), con, moments, SIM.dt_s, SIM.n_steps,
                   on_divergence="nan").metrics
    assert np.isnan(got["yaw_deg"][1]) and np.isfinite(got["yaw_deg"][[0, 2]]).all()


def test_metrics_need_no_time_series():
    # 200 runs of 60 s: the result is six numbers per run, nothing of length n_steps.
    con = SCEN.controller("smc")
    rows = np.arange(200) % 3
    batch = compiled(SCEN.plant(), SCEN.steering_machine(), con, MOMENTS, SIM.dt_s,
                     SIM.n_steps, wave_rows=rows, record="none")
    got = batch.metrics
    assert batch.signals == {} and batch.n_runs == 200
    assert all(v.shape == (200,) for v in got.values())
    np.testing.assert_array_equal(got["yaw_deg"][rows == 1], got["yaw_deg"][1])


def test_runaway_bound_as_in_the_reference_engine():
    con = SCEN.controller("smc")
    args = (SCEN.plant(), SCEN.steering_machine(), con, MOMENTS, SIM.dt_s, SIM.n_steps)
    with pytest.raises(SimulationError, match="ran away"):
        reference(*args, max_yaw_rate_rad_s=1e-4)
    with pytest.raises(SimulationError, match="ran away"):
        compiled(*args, max_yaw_rate_rad_s=1e-4)
    got = compiled(*args, max_yaw_rate_rad_s=1e-4, on_divergence="nan").metrics
    assert np.isnan(got["yaw_deg"]).all()
    fine = compiled(*args, max_yaw_rate_rad_s=1.0, on_divergence="nan").metrics
    assert np.isfinite(fine["yaw_deg"]).all()


def test_a_runs_bits_do_not_depend_on_its_lane_grouping():
    # 19 runs of one controller: lanes in vector registers and lanes in the scalar
    # remainder of the vectorised loops, recorded or not; each run again alone.
    rows = np.arange(19) % 3
    for name in ("smc_ndo", "asmc", "smc"):
        args = (SCEN.plant(), SCEN.steering_machine(), SCEN.controller(name))
        batch = compiled(*args, MOMENTS, SIM.dt_s, SIM.n_steps, wave_rows=rows, record=[1, 18])
        for i in (0, 1, 17, 18):
            alone = compiled(*args, MOMENTS[[rows[i]]], SIM.dt_s, SIM.n_steps)
            for key, value in alone.metrics.items():
                np.testing.assert_array_equal(batch.metrics[key][[i]], value, err_msg=key)
            if i in (1, 18):
                slot = 0 if i == 1 else 1
                for key, value in alone.signals.items():
                    np.testing.assert_array_equal(batch.signals[key][[slot]], value,
                                                  err_msg=key)
