"""Steering machine: limits are never exceeded, the dead band holds still."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seapilot.control.controllers import OpenLoop
from seapilot.models.steering import SteeringMachine, rudder_rate
from seapilot.models.vessel import YawModel
from seapilot.sim.engine import simulate_batch

DT = 0.1


def run_schedule(commands_deg, steering, dt=DT, steps_per_command=3, path="auto"):
    times = tuple(i * steps_per_command * dt for i in range(len(commands_deg)))
    ctl = OpenLoop(times, tuple(math.radians(c) for c in commands_deg))
    n = len(commands_deg) * steps_per_command
    zeros = np.zeros((1, 2 * n + 1))
    return simulate_batch(YawModel(), steering, ctl, zeros, dt, n, path=path)


@settings(max_examples=60, deadline=None)
@given(
    commands=st.lists(st.floats(-200.0, 200.0), min_size=1, max_size=40),
    max_angle=st.floats(1.0, 40.0),
    max_rate=st.floats(0.5, 30.0),
    dead_band=st.floats(0.0, 2.0),
    time_constant=st.sampled_from([0.0, 0.05, 0.3, 0.8, 2.0]),
    hold=st.integers(1, 5),
)
def test_rudder_never_exceeds_angle_or_rate_limit(commands, max_angle, max_rate, dead_band,
                                                  time_constant, hold):
    sm = SteeringMachine.from_degrees(max_angle, max_rate, dead_band, time_constant)
    res = run_schedule(commands, sm, steps_per_command=hold)
    delta = res.rudder_rad[0]
    assert np.all(np.abs(delta) <= sm.max_angle_rad * (1 + 1e-12))
    assert np.all(np.abs(np.diff(delta)) <= sm.max_rate_rad_s * DT * (1 + 1e-9) + 1e-15)


def test_rudder_holds_still_inside_the_dead_band():
    sm = SteeringMachine.from_degrees(25.0, 15.0, dead_band_deg=0.5, time_constant_s=0.8)
    res = run_schedule([5.0] * 60, sm, steps_per_command=20)
    settled = float(np.degrees(res.rudder_rad[0][-1]))
    # the servo stops as soon as the error is inside the dead band
    assert 4.5 <= settled < 5.0
    wiggle = [settled + x for x in (0.45, -0.3, 0.2, -0.45, 0.0, 0.44)]
    res = run_schedule([5.0] * 60 + wiggle, sm, steps_per_command=20)
    tail = np.degrees(res.rudder_rad[0][60 * 20:])
    assert np.ptp(tail) == 0.0
    # a command just beyond the dead band does move the rudder
    res = run_schedule([5.0] * 60 + [settled + 0.6], sm, steps_per_command=20)
    assert np.degrees(res.rudder_rad[0][-1]) > settled + 0.05


def test_servo_time_constant_gives_first_order_response():
    # small step, no rate limit active: delta(t) = c (1 - exp(-t / t_c)) to RK4 accuracy
    sm = SteeringMachine.from_degrees(25.0, 100.0, 0.0, 0.8)
    res = run_schedule([2.0] * 100, sm, steps_per_command=1)
    t = res.time_s
    expected = 2.0 * (1 - np.exp(-t / 0.8))
    np.testing.assert_allclose(np.degrees(res.rudder_rad[0]), expected, atol=1e-4)


def test_rate_limit_gives_a_ramp():
    sm = SteeringMachine.from_degrees(25.0, 15.0, 0.0, 0.0)
    res = run_schedule([20.0] * 30, sm, steps_per_command=1)
    delta = np.degrees(res.rudder_rad[0])
    np.testing.assert_allclose(np.diff(delta[:12]), 1.5, atol=1e-9)  # 15 deg/s * 0.1 s
    assert delta[-1] == 20.0 or abs(delta[-1] - 20.0) < 1e-9


# (rudder deg, command deg, expected rate deg/s) for 25 deg, 15 deg/s, dead band 0.5 deg,
# t_c = 0.8 s, worked by hand: rate = clip(db(clip(command, +-25) - rudder) / 0.8, +-15).
HAND_RATES = [
    (0.0, 0.3, 0.0),  # inside the dead band
    (-5.0, -5.4, 0.0),  # inside the dead band, away from zero
    (0.0, -0.5, -0.625),  # on the dead band's edge: moves
    (0.0, 5.0, 6.25),  # linear servo
    (0.0, 20.0, 15.0),  # rate limit
    (22.0, 40.0, 3.75),  # command saturated to 25 first: 3 deg / 0.8 s, not the rate limit
    (-24.0, -60.0, -1.25),
    (25.0, 90.0, 0.0),  # at the stop, command beyond it: no push past the limit
]


def test_rudder_rate_against_hand_values_scalar_and_array():
    args = (math.radians(25), math.radians(15), math.radians(0.5), 0.8)
    rudder, command, want = (np.radians(col) for col in zip(*HAND_RATES, strict=True))
    np.testing.assert_allclose(rudder_rate(rudder, command, *args), want, rtol=1e-12, atol=0)
    for d, c, w in zip(rudder, command, want, strict=True):
        assert float(rudder_rate(float(d), float(c), *args)) == pytest.approx(w, rel=1e-12)


@pytest.mark.parametrize("time_constant", [0.8, 0.3, 0.0])
def test_command_beyond_the_limit_acts_exactly_as_the_limit(time_constant):
    # Tolerance 0: the command is saturated before anything else, so the rudder's path
    # is bit for bit that of the limit itself (the stop alone would not do this: the
    # servo would ramp into it at a rate set by the unsaturated error).
    sm = SteeringMachine.from_degrees(25.0, 15.0, 0.5, time_constant)
    beyond = run_schedule([40.0, -90.0, 30.0, -25.5, 3.0], sm, steps_per_command=45)
    limit = run_schedule([25.0, -25.0, 25.0, -25.0, 3.0], sm, steps_per_command=45)
    np.testing.assert_array_equal(beyond.rudder_rad, limit.rudder_rad)
    # It does reach the limit, to within the dead band that stops the servo.
    assert 24.5 - 1e-9 <= np.degrees(np.max(np.abs(limit.rudder_rad))) <= 25.0 + 1e-12
    args = (sm.max_angle_rad, sm.max_rate_rad_s, sm.dead_band_rad,
            sm.effective_time_constant(DT))
    delta = np.radians(np.linspace(-25.0, 25.0, 101))
    for big in (26.0, 40.0, 1e3):
        for sign in (1.0, -1.0):
            np.testing.assert_array_equal(
                rudder_rate(delta, np.full(101, math.radians(sign * big)), *args),
                rudder_rate(delta, np.full(101, math.radians(sign * 25.0)), *args))


@pytest.mark.parametrize("path", ["compiled", "reference"])
def test_stop_holds_where_the_integration_would_overshoot(path):
    # A servo much faster than the step (t_c = 5 ms at dt = 0.1 s): RK4's last stage
    # overshoots the saturated command, and without the mechanical stop the rudder would
    # end the step at 25.096 deg.  With it: never beyond 25 deg, and at 25 deg.
    sm = SteeringMachine.from_degrees(25.0, 15.0, 0.0, 0.005)
    res = run_schedule([0.1] * 4 + [40.0] * 10, sm, steps_per_command=3, path=path)
    delta = np.degrees(res.rudder_rad[0])
    assert np.all(np.abs(delta) <= 25.0 * (1 + 1e-12))
    assert delta.max() == pytest.approx(25.0, abs=1e-9)
