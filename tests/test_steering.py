"""Steering machine: limits are never exceeded, the dead band holds still."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from seapilot.controllers import OpenLoop
from seapilot.engine import simulate_batch
from seapilot.steering import SteeringMachine, rudder_rate
from seapilot.vessel import YawModel

DT = 0.1


def run_schedule(commands_deg, steering, dt=DT, steps_per_command=3):
    times = tuple(i * steps_per_command * dt for i in range(len(commands_deg)))
    ctl = OpenLoop(times, tuple(math.radians(c) for c in commands_deg))
    n = len(commands_deg) * steps_per_command
    zeros = np.zeros((1, 2 * n + 1))
    return simulate_batch(YawModel(), steering, ctl, zeros, dt, n)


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


def test_rudder_rate_function_scalar_and_array_agree():
    args = (math.radians(25), math.radians(15), math.radians(0.5), 0.8)
    d = np.linspace(-0.5, 0.5, 11)
    dc = np.linspace(0.6, -0.6, 11)
    vec = rudder_rate(d, dc, *args)
    assert np.allclose(vec, [rudder_rate(a, b, *args) for a, b in zip(d, dc, strict=True)])
