"""The 4-DOF plant's lane loop: its runs, the general loop's bits, grouping, failures."""

import math

import numpy as np
import pytest

from seapilot.control.controllers import SMCNDO
from seapilot.errors import SimulationError
from seapilot.io.scenario import load_scenario
from seapilot.models.fourdof import FourDofModel
from seapilot.models.steering import SteeringMachine
from seapilot.sim import engine, fastengine
from seapilot.studies.runner import realise_disturbance

SCEN = load_scenario("liu2019").with_overrides(simulation={"duration_s": 30.0, "seeds": 3},
                                               vessel={"plant": "fourdof"})
SIM = SCEN.simulation
FORCES, _ = realise_disturbance(SCEN, SIM.seed_list, elevation=False)


def _same(a, b):
    """Bit-for-bit equal metrics and series (NaN where NaN)."""
    assert a.metrics.keys() == b.metrics.keys() and a.signals.keys() == b.signals.keys()
    for key in a.metrics:
        assert np.array_equal(a.metrics[key], b.metrics[key], equal_nan=True), key
    for key in a.signals:
        assert np.array_equal(a.signals[key], b.signals[key], equal_nan=True), key


@pytest.fixture
def lane_calls(monkeypatch):
    """Counts the calls of the 4-DOF lane loop (so that a test knows it ran)."""
    calls = []
    inner = fastengine._lane4_all

    def counted(*args):
        calls.append(args[0].size)
        return inner(*args)

    monkeypatch.setattr(fastengine, "_lane4_all", counted)
    return calls


@pytest.mark.parametrize("name", ["smc", "asmc", "smc_ndo"])
@pytest.mark.parametrize("sampling", ["step", "stage"])
def test_lane_loop_gives_the_general_loop_s_bits(name, sampling, lane_calls, monkeypatch):
    # Same kernels, same order of operations: the lanes change where the numbers are
    # computed, not which.  The ideal servo (rate held over the step) for one of them.
    steering = (SteeringMachine(time_constant_s=0.0) if name == "asmc"
                else SCEN.steering_machine())
    args = (SCEN.plant(), steering, SCEN.controller(name), FORCES, SIM.dt_s, SIM.n_steps)
    kwargs = {"controller_sampling": sampling, "record": [0, 2], "seeds": SIM.seed_list}
    lanes = engine.simulate_batch(*args, **kwargs)
    assert lane_calls == [3]
    monkeypatch.setattr(fastengine, "FOURDOF_LANES", False)
    general = engine.simulate_batch(*args, **kwargs)
    assert lane_calls == [3]
    _same(lanes, general)
    assert np.all(lanes.metrics["roll_deg"] > 0) and np.all(lanes.metrics["speed_loss_kn"] > 0)
    assert set(lanes.signals) >= {"roll_rad", "sway_speed_m_s", "surge_speed_m_s"}


def test_a_run_s_bits_do_not_depend_on_its_lane_block(lane_calls):
    # 3 runs alone (one block, 13 idle lanes) against the same runs among 21 runs of
    # two controllers (blocks of 16 and 2 for one, 3 for the other), in another order.
    plant, steering = SCEN.plant(), SCEN.steering_machine()
    con = SCEN.controller("smc_ndo")
    other = SMCNDO(design=plant.coefficients, eta0=1.5, ndo_gain=5.0)
    alone = engine.simulate_batch(plant, steering, con, FORCES, SIM.dt_s, SIM.n_steps)
    rows = np.array([2, 0, 1, 1, 2, 0, 0, 0, 2, 1, 2, 2, 1, 0, 1, 0, 2, 1, 0, 1, 2])
    cons = [con] * 18 + [other] * 3
    mixed = engine.simulate_batch(plant, steering, cons, FORCES, SIM.dt_s, SIM.n_steps,
                                  wave_rows=rows, record=[15, 16, 17])
    assert lane_calls == [3, 21]
    for i in range(18):
        for key, value in alone.metrics.items():
            assert np.array_equal(mixed.metrics[key][i], value[rows[i]], equal_nan=True), key
    for i in (15, 16, 17):
        for key, value in mixed.run(i).signals.items():
            assert np.array_equal(value, alone.run(int(rows[i])).signals[key],
                                  equal_nan=True), key
    assert not np.array_equal(mixed.metrics["yaw_deg"][18:], alone.metrics["yaw_deg"])


def test_yaw_only_excitation_and_the_flow_angle_plant(lane_calls, monkeypatch):
    # A yaw moment alone (no sway force, no roll moment) takes the lanes, with the general
    # loop's bits; a plant with the rudder flow angle takes the general loop, and agrees
    # with the numpy path.
    yaw_only = np.ascontiguousarray(FORCES[:, 2])
    plant, steering, con = SCEN.plant(), SCEN.steering_machine(), SCEN.controller("smc")
    lanes = engine.simulate_batch(plant, steering, con, yaw_only, SIM.dt_s, SIM.n_steps)
    flow = FourDofModel(rudder_flow_angle=True)
    fast = engine.simulate_batch(flow, steering, con, FORCES, SIM.dt_s, SIM.n_steps)
    assert lane_calls == [3]
    monkeypatch.setattr(fastengine, "FOURDOF_LANES", False)
    _same(lanes, engine.simulate_batch(plant, steering, con, yaw_only, SIM.dt_s, SIM.n_steps))
    slow = engine.simulate_batch(flow, steering, con, FORCES, SIM.dt_s, SIM.n_steps,
                                 path="reference")
    for key, value in slow.metrics.items():
        np.testing.assert_allclose(fast.metrics[key], value, rtol=1e-12, atol=0, err_msg=key)


def test_a_failing_lane_run_is_named_by_the_general_loop(lane_calls):
    forces = FORCES.copy()
    forces[1, 2, 101] = math.inf  # the yaw moment of seed 1 at t = 5.05 s
    args = (SCEN.plant(), SCEN.steering_machine(), SCEN.controller("smc_ndo"), forces,
            SIM.dt_s, SIM.n_steps)
    with pytest.raises(SimulationError, match=r"diverged at t = 5.10 s \(seed 1\): state "
                                              r"surge_speed_m_s is not finite"):
        engine.simulate_batch(*args, seeds=SIM.seed_list)
    got = engine.simulate_batch(*args, seeds=SIM.seed_list, on_divergence="nan").metrics
    assert np.isnan(got["yaw_deg"][1]) and np.isfinite(got["yaw_deg"][[0, 2]]).all()
    with pytest.raises(SimulationError, match="ran away"):
        engine.simulate_batch(*args[:3], FORCES, SIM.dt_s, SIM.n_steps,
                              max_yaw_rate_rad_s=1e-4)
    assert lane_calls == [3, 3, 3]


@pytest.mark.parametrize("plant", ["yaw1dof", "fourdof"])
def test_a_run_away_lane_run_s_series_end_at_its_failure(plant):
    # The run is redone on the general loop, which stops at the failure: NaN after it, as
    # on the numpy path (not the lane loop's values past it).
    s = SCEN.with_overrides(vessel={"plant": plant})
    d, _ = realise_disturbance(s, SIM.seed_list, elevation=False)
    d[1] *= 200.0
    args = (s.plant(), s.steering_machine(), s.controller("smc"), d, SIM.dt_s, SIM.n_steps)
    fast = engine.simulate_batch(*args, on_divergence="nan")
    slow = engine.simulate_batch(*args, on_divergence="nan", path="reference")
    for key, value in slow.signals.items():
        assert np.array_equal(np.isnan(fast.signals[key]), np.isnan(value)), key
    yaw = fast.signals["yaw_rad"]
    assert np.isnan(yaw[1, -1]) and not np.isnan(yaw[0]).any()


def test_asmc_gain_is_clipped_at_eta_max_in_the_lanes(lane_calls):
    # A quickly adapting gain with a low bound: within a step the RK4 update overshoots
    # eta_max and only the clip after the step brings it back (recorded every step).
    from dataclasses import replace

    con = replace(SCEN.controller("asmc"), alpha=0.002, eta_max=1.05)
    out = engine.simulate_batch(SCEN.plant(), SCEN.steering_machine(), con, FORCES, SIM.dt_s,
                                SIM.n_steps, record=[0, 1, 2], seeds=SIM.seed_list)
    assert lane_calls == [3]
    gain = out.signals["adaptive_gain"]
    assert np.nanmax(gain) == 1.05  # reached, and never passed
    assert np.all(gain[:, 0] == con.eta0)
