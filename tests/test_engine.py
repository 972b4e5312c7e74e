"""RK4 engine: fourth-order convergence, determinism, result objects."""

import math
from dataclasses import replace

import numpy as np
import pytest

from seapilot.control.controllers import OpenLoop
from seapilot.io.scenario import load_scenario
from seapilot.models.steering import SteeringMachine
from seapilot.models.vessel import NAVAL_VESSEL, YawModel
from seapilot.sea.waves import SinusoidalMoment
from seapilot.sim.engine import simulate_batch
from seapilot.studies import runner

AMPLITUDE, W = 5e5, 0.7


def exact_linear(t, a1, a4):
    """r and psi of r' = a1 r + a4 A sin(w t), r(0) = psi(0) = 0."""
    b = a4 * AMPLITUDE
    q = -b * W / (W**2 + a1**2)
    p = -a1 * b / (W**2 + a1**2)
    c = -q
    r = p * np.sin(W * t) + q * np.cos(W * t) + c * np.exp(a1 * t)
    psi = -p / W * (np.cos(W * t) - 1) + q / W * np.sin(W * t) + c / a1 * (np.exp(a1 * t) - 1)
    return r, psi


def linear_run(dt, duration=20.0):
    plant = YawModel(replace(NAVAL_VESSEL, n_rr_kg_m2=0.0))  # a2 = 0: linear plant
    n = int(round(duration / dt))
    d = SinusoidalMoment(AMPLITUDE, W).realise(dt / 2, 2 * n + 1, None).moment_Nm
    res = simulate_batch(plant, SteeringMachine(), OpenLoop(), d[None, :], dt, n)
    return res, plant.coefficients


def test_rk4_is_fourth_order_against_exact_linear_solution():
    errors = []
    for dt in (0.4, 0.2, 0.1, 0.05):
        res, c = linear_run(dt)
        r, psi = exact_linear(res.time_s, c.a1, c.a4)
        assert np.all(res.rudder_rad == 0.0)
        errors.append(max(np.max(np.abs(res.yaw_rate_rad_s[0] - r)) / np.max(np.abs(r)),
                          np.max(np.abs(res.yaw_rad[0] - psi)) / np.max(np.abs(psi))))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 3.7), orders
    assert np.all(orders < 4.3), orders
    assert errors[2] < 1e-5  # dt = 0.1 s


def test_same_seed_same_bits_different_seed_different():
    s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 60.0})
    a = runner.simulate(s, "smc_ndo", seed=5)
    b = runner.simulate(s, "smc_ndo", seed=5)
    c = runner.simulate(s, "smc_ndo", seed=6)
    for name, values in a.signals.items():
        assert np.array_equal(values, b.signals[name], equal_nan=True), name
    assert not np.allclose(a.yaw_rad, c.yaw_rad)


def test_single_run_equals_its_row_in_a_batch():
    s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 60.0, "seeds": 4})
    batch = runner.simulate_scenario(s, ["asmc"])["asmc"]
    single = runner.simulate(s, "asmc", seed=2)
    np.testing.assert_allclose(single.yaw_rad, batch.yaw_rad[2], rtol=1e-12, atol=1e-15)


def test_result_to_pandas_has_units_in_column_names():
    s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 10.0, "seeds": 2})
    batch = runner.simulate_scenario(s, ["smc"])["smc"]
    frame = batch.run(0).to_pandas(degrees=True)
    assert {"time_s", "yaw_deg", "yaw_rate_deg_s", "rudder_deg", "wave_moment_Nm"} <= set(frame)
    assert len(frame) == 101
    long = batch.to_pandas()
    assert len(long) == 202 and set(long["seed"]) == {0, 1}
    np.testing.assert_allclose(frame["yaw_deg"], np.degrees(batch.yaw_rad[0]))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_divergence_is_reported_with_time_and_state():
    from seapilot.errors import SimulationError

    n = 50
    d = np.full((1, 2 * n + 1), np.inf)
    with pytest.raises(SimulationError, match=r"t = 0.10 s \(seed 0\): state yaw_rate_rad_s"):
        simulate_batch(YawModel(), SteeringMachine(), OpenLoop(), d, 0.1, n)


def test_sampling_is_zero_order_hold():
    # the command recorded at step k is what the servo tracked over [t_k, t_k+1]
    sm = SteeringMachine.from_degrees(25.0, 1000.0, 0.0, 0.5)
    ctl = OpenLoop((0.0, 1.0), (0.0, math.radians(3.0)))
    res = simulate_batch(YawModel(), sm, ctl, np.zeros((1, 41)), 0.1, 20)
    dc = np.degrees(res.rudder_command_rad[0])
    assert dc[9] == 0.0 and dc[10] == pytest.approx(3.0)
    assert res.rudder_rad[0][10] == 0.0 and res.rudder_rad[0][11] > 0.0
