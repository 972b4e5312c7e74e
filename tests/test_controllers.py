"""Controllers against analytic results under constant disturbances."""

import math

import numpy as np
import pytest

from seapilot.controllers import ASMC, SMC, SMCNDO, heading_error
from seapilot.engine import simulate_batch
from seapilot.errors import ParameterError
from seapilot.runner import simulate
from seapilot.scenario import load_scenario
from seapilot.steering import SteeringMachine
from seapilot.vessel import YawModel

PLANT = YawModel()
C = PLANT.coefficients
NO_DEAD_BAND = SteeringMachine.from_degrees(25.0, 15.0, 0.0, 0.8)


def constant_run(controller, d_Nm, duration=300.0, dt=0.1, steering=NO_DEAD_BAND):
    n = int(round(duration / dt))
    d = np.full((1, 2 * n + 1), d_Nm)
    return simulate_batch(PLANT, steering, controller, d, dt, n)


def test_h_from_ac_transpose_h_zero():
    smc = SMC(design=C, k=0.1)
    a_c = np.array([[C.a1 - 0.1, 0.0], [1.0, 0.0]])  # A - B k^T
    h = np.array([smc.h1, smc.h2])
    np.testing.assert_allclose(a_c.T @ h, 0.0, atol=1e-15)
    assert smc.h2 == pytest.approx(0.4094, abs=1e-4)


@pytest.mark.parametrize(("d_Nm", "h1"), [(1e5, 1.0), (-2.5e5, 1.0), (4e5, 1.0),
                                         (2e5, 0.5), (-2e5, 2.0)])
def test_smc_settles_at_analytic_heading_error(d_Nm, h1):
    # Steady state of eq. (18): r = 0 and a3 delta = -a4 d, so (eta/h1) tanh(s/phi) = a4 d
    # with s = h2 e: e = phi atanh(h1 a4 d / eta) / h2, h2 = (k - a1) h1.
    smc = SMC(design=C, k=0.1, phi=1.0, eta=2.0, h1=h1)
    res = constant_run(smc, d_Nm)
    expected = smc.phi * math.atanh(h1 * C.a4 * d_Nm / smc.eta) / smc.h2
    assert res.yaw_rad[0, -1] == pytest.approx(expected, rel=1e-4)
    assert abs(res.yaw_rate_rad_s[0, -1]) < 1e-9


@pytest.mark.parametrize("d_Nm", [1e5, -4e5])
def test_smc_ndo_drives_heading_error_to_zero(d_Nm):
    res = constant_run(SMCNDO(design=C), d_Nm)
    smc = constant_run(SMC(design=C), d_Nm)
    assert abs(res.yaw_rad[0, -1]) < 1e-8
    assert abs(smc.yaw_rad[0, -1]) > 1e-4  # the plain SMC keeps an offset
    assert res.disturbance_estimate_Nm[0, -1] == pytest.approx(d_Nm, rel=1e-9)


def rk4_factor(z):
    return 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24


@pytest.mark.parametrize("dt", [0.1, 0.01])
def test_ndo_estimate_converges_at_rate_a(dt):
    # d_hat' = a (d - d_hat) holds exactly whatever the plant does, so RK4 gives
    # d - d_hat_k = d R(-a dt)^k; for small steps R^k -> exp(-a t).
    d = 3e5
    ndo = SMCNDO(design=C, ndo_gain=23.0)
    res = constant_run(ndo, d, duration=1.0, dt=dt)
    err = d - res.disturbance_estimate_Nm[0]
    k = np.arange(err.size)
    np.testing.assert_allclose(err[:8], d * rk4_factor(-23.0 * dt) ** k[:8], rtol=1e-7)
    if dt == 0.01:
        rate = -np.polyfit(res.time_s[:60], np.log(err[:60]), 1)[0]
        assert rate == pytest.approx(23.0, rel=1e-3)


def test_ndo_gain_unstable_for_rk4_is_rejected():
    with pytest.raises(ParameterError, match="SMCNDO.ndo_gain"):
        SMCNDO(design=C, ndo_gain=28.0).check_step(0.1)
    SMCNDO(design=C, ndo_gain=27.8).check_step(0.1)


def test_asmc_gain_stays_in_bounds_and_grows_while_s_nonzero():
    s = load_scenario("liu2019").with_overrides(simulation={"duration_s": 300.0})
    res = simulate(s, "asmc", seed=0)
    g = res.adaptive_gain
    assert np.all(g >= 1.0) and np.all(g <= 10.0)
    steps = np.diff(g)
    assert np.all(steps >= 0.0)
    active = (np.abs(res.sliding_variable[:-1]) > 1e-6) & (g[:-1] < 10.0)
    assert np.all(steps[active] > 0.0)


def test_asmc_gain_is_clipped_at_upper_bound():
    asmc = ASMC(design=C, alpha=1e-3, eta_max=3.0)
    res = constant_run(asmc, 2e5, duration=60.0)
    assert res.adaptive_gain[0].max() == pytest.approx(3.0)
    assert np.all(res.adaptive_gain[0] <= 3.0)


def test_heading_error_wraps():
    assert heading_error(math.radians(350), 0.0) == pytest.approx(math.radians(-10))
    assert heading_error(-math.pi, 0.0) == pytest.approx(math.pi)
    assert heading_error(math.radians(10), math.radians(350)) == pytest.approx(math.radians(20))


def test_controller_parameter_errors_name_the_field():
    with pytest.raises(ParameterError, match=r"^SMC\.phi: must be >= 1e-06 .* rad/s"):
        SMC(design=C, phi=0.0)
    with pytest.raises(ParameterError, match=r"^ASMC\.alpha: .* s\^2"):
        ASMC(design=C, alpha=-1.0)
    with pytest.raises(ParameterError, match=r"^SMCNDO\.k: must exceed a1"):
        SMCNDO(design=C, k=-1.0)


@pytest.mark.parametrize(
    ("cls", "kwargs", "field"),
    [
        (ASMC, {"alpha": 5e-324}, "ASMC.alpha"),  # |s|/alpha overflows
        (SMC, {"h1": 5e-324}, "SMC.h1"),  # eta/h1 overflows
        (SMC, {"eta": 1e300}, "SMC.eta"),
        (SMCNDO, {"eta0": float("inf")}, "SMCNDO.eta0"),
    ],
)
def test_gains_that_overflow_the_control_law_are_refused(cls, kwargs, field):
    with pytest.raises(ParameterError, match=field):
        cls(design=C, **kwargs)


def test_lqr_and_pid_refuse_gains_that_have_no_finite_design():
    from seapilot.baselines import LQR, PID

    with pytest.raises(ParameterError, match="PID.natural_frequency_rad_s"):
        PID(design=C, rudder_limit_rad=0.436, natural_frequency_rad_s=1e300)
    with pytest.raises(ParameterError, match="LQR.heading_weight"):
        LQR(design=C, rudder_limit_rad=0.436, heading_weight=1e300)
