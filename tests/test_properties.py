"""Physics properties under hypothesis: mirror symmetry, linearity of the wave moment in
the wave amplitude, the steering machine's invariants, the observer's analytic decay.

Example counts are kept small (the suite must stay fast); each property is exact or has
its tolerance stated beside it.
"""

import math
import os
from dataclasses import replace
from functools import partial

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from seapilot.control.controllers import OpenLoop
from seapilot.io.scenario import load_scenario
from seapilot.models.steering import SteeringMachine
from seapilot.models.vessel import YawModel
from seapilot.sim import engine
from seapilot.studies.runner import realise_disturbance, simulate_scenario

BASE = load_scenario("liu2019").with_overrides(simulation={"duration_s": 20.0, "seeds": 1})
# CI replays a fixed set of examples (as tests/test_fuzz.py); local runs explore anew.
DERANDOMIZE = os.environ.get("CI") == "true"
FEW = settings(max_examples=12, deadline=None, derandomize=DERANDOMIZE,
               suppress_health_check=[HealthCheck.too_slow])

seeds = st.integers(0, 2**31 - 1)
# Away from head and following seas, where the yaw moment of a symmetric hull vanishes.
headings = st.one_of(st.floats(20.0, 160.0), st.floats(200.0, 340.0), st.floats(-160.0, -20.0))


@FEW
@given(seed=seeds, heading=headings, hs=st.floats(0.5, 6.0),
       controller=st.sampled_from(["smc_ndo", "asmc", "smc"]),
       dead_band=st.sampled_from([0.0, 0.5]), sampling=st.sampled_from(["step", "stage"]))
def test_mirrored_sea_gives_the_mirrored_response(seed, heading, hs, controller, dead_band,
                                                  sampling):
    # Every part of the closed loop is odd (r|r|, tanh, the heading wrap, the dead band,
    # the saturations, the observer) and IEEE rounding is sign-symmetric, so the negated
    # wave moment gives exactly the negated yaw, rate, rudder and estimate: tolerance 0.
    s = BASE.with_overrides(sea={"heading_deg": heading, "hs_m": hs},
                            steering={"dead_band_deg": dead_band},
                            simulation={"controller_sampling": sampling})
    moments, _ = realise_disturbance(s, [seed])
    pair = np.vstack([moments, -moments])
    sim, con = s.simulation, s.controller(controller)
    odd = ("yaw_rad", "yaw_rate_rad_s", "rudder_rad", "rudder_command_rad",
           "sliding_variable", "disturbance_estimate_Nm")
    for simulate in (partial(engine.simulate_batch, path="reference"),
                     partial(engine.simulate_batch, path="compiled")):
        b = simulate(s.plant(), s.steering_machine(), con, pair, sim.dt_s, sim.n_steps,
                     controller_sampling=sampling)
        for name in odd:
            if name in b.signals:  # the controller's own signals: only those it has
                np.testing.assert_array_equal(b.signals[name][1], -b.signals[name][0], name)
        if "adaptive_gain" in b.signals:
            # The adaptive gain grows with |s|: the same in both seas.
            np.testing.assert_array_equal(b.adaptive_gain[1], b.adaptive_gain[0])
        assert np.abs(b.rudder_rad[0]).max() > 0  # the rudder did work


@FEW
@given(seed=seeds, heading=headings, hs=st.floats(0.2, 4.0), factor=st.floats(0.1, 4.0),
       moment=st.sampled_from(["rao", "froude_krylov"]),
       spectrum=st.sampled_from(["ittc_t1", "jonswap"]))
def test_wave_moment_is_linear_in_the_wave_amplitude(seed, heading, hs, factor, moment,
                                                     spectrum):
    # S(w) scales with Hs^2, so every component amplitude sqrt(2 S dw), hence the moment
    # and the elevation, scale with Hs for the same seed (same frequencies and phases).
    # Relative tolerance 1e-12 of the peak: the rounding of a sum of 200 terms.
    sea = {"heading_deg": heading, "moment": moment, "spectrum": spectrum}
    a = BASE.with_overrides(sea={**sea, "hs_m": hs})
    b = BASE.with_overrides(sea={**sea, "hs_m": hs * factor})
    (ma, ea), (mb, eb) = realise_disturbance(a, [seed]), realise_disturbance(b, [seed])
    for x, y in ((ma, mb), (ea, eb)):
        np.testing.assert_allclose(y, factor * x, rtol=0, atol=1e-12 * np.abs(y).max())
    assert np.abs(ma).max() > 0


def open_loop(commands_deg, steering, hold, dt=0.1):
    times = tuple(i * hold * dt for i in range(len(commands_deg)))
    con = OpenLoop(times, tuple(math.radians(c) for c in commands_deg))
    n = len(commands_deg) * hold
    return engine.simulate_batch(YawModel(), steering, con, np.zeros((1, 2 * n + 1)), dt, n)


@settings(max_examples=40, deadline=None, derandomize=DERANDOMIZE)
@given(commands=st.lists(st.floats(-120.0, 120.0), min_size=1, max_size=25),
       max_angle=st.floats(2.0, 40.0), max_rate=st.floats(0.5, 30.0),
       dead_band=st.floats(0.0, 2.0),
       time_constant=st.sampled_from([0.0, 0.005, 0.05, 0.3, 0.8, 2.0]),
       hold=st.integers(1, 6))
def test_steering_machine_invariants_under_any_commands(commands, max_angle, max_rate,
                                                        dead_band, time_constant, hold):
    sm = SteeringMachine.from_degrees(max_angle, max_rate, dead_band, time_constant)
    res = open_loop(commands, sm, hold)
    delta, command = res.rudder_rad[0], res.rudder_command_rad[0]
    step = np.diff(delta)
    # Angle and rate limits (relative 1e-12 / 1e-9: rounding of the RK4 sum).
    assert np.all(np.abs(delta) <= sm.max_angle_rad * (1 + 1e-12))
    assert np.all(np.abs(step) <= sm.max_rate_rad_s * 0.1 * (1 + 1e-9) + 1e-15)
    # Dead band: an error inside it at the start of a step holds the rudder still for the
    # whole step, exactly (every RK4 stage sees the same rudder and a zero rate).
    error = np.clip(command, -sm.max_angle_rad, sm.max_angle_rad) - delta
    inside = np.abs(error[:-1]) < sm.dead_band_rad
    assert np.all(step[inside] == 0.0)
    # A command beyond the limit acts exactly as the limit.
    limited = open_loop([max(-max_angle, min(max_angle, c)) for c in commands], sm, hold)
    np.testing.assert_array_equal(limited.rudder_rad, res.rudder_rad)


def rk4_factor(z):
    return 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24


@FEW
@given(d=st.floats(-1.5e6, 1.5e6).filter(lambda v: abs(v) > 1e3),
       gain=st.floats(0.5, 26.0), dt=st.sampled_from([0.1, 0.05, 0.01]),
       phi=st.floats(0.2, 3.0))
def test_ndo_error_decays_at_its_analytic_rate_for_any_constant_moment(d, gain, dt, phi):
    # d_hat' = a (d - d_hat) whatever the ship and rudder do, so RK4 gives exactly
    # d - d_hat_k = d R(-a dt)^k (R the RK4 stability polynomial), which tends to
    # d exp(-a t); atol 1e-7 |d| is the rounding of z + a r / a4 (two large terms).
    s = BASE.with_overrides(sea={"disturbance": "constant", "moment_Nm": d},
                            simulation={"dt_s": dt, "duration_s": max(30 * dt, 1.0)})
    s = replace(s, controllers={"smc_ndo": {"ndo_gain": gain, "phi": phi}})
    b = simulate_scenario(s, ["smc_ndo"])["smc_ndo"]
    error = d - b.disturbance_estimate_Nm[0]
    k = np.arange(error.size)
    np.testing.assert_allclose(error, d * rk4_factor(-gain * dt) ** k, rtol=1e-9,
                               atol=1e-7 * abs(d))
    # Against exp(-a t) itself where it is above 1e-3 of d, for steps with a dt <= 0.5:
    # |R(z) - e^z| <= |z|^5 e^|z| / 120, so (R e^-z)^k is within (1 + eps)^k - 1 of 1,
    # eps = |z|^5 e^(2|z|) / 120 (7e-4 at a dt = 0.5); 1e-4 more for the rounding floor.
    z = gain * dt
    if z <= 0.5:
        t = b.time_s
        live = np.exp(-gain * t) > 1e-3
        eps = z**5 * math.exp(2 * z) / 120
        bound = np.expm1(k[live] * math.log1p(eps)) + 1e-4
        ratio = error[live] / (d * np.exp(-gain * t[live]))
        assert np.all(np.abs(ratio - 1) <= bound)
