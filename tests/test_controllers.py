"""Controllers against analytic results under constant disturbances."""

import math

import numpy as np
import pytest

from seapilot.control.controllers import ASMC, SMC, SMCNDO, heading_error
from seapilot.errors import ParameterError
from seapilot.io.scenario import load_scenario
from seapilot.models.steering import SteeringMachine
from seapilot.models.vessel import YawCoefficients, YawModel
from seapilot.sim.engine import simulate_batch
from seapilot.studies.runner import simulate

PLANT = YawModel()
C = PLANT.coefficients
NO_DEAD_BAND = SteeringMachine.from_degrees(25.0, 15.0, 0.0, 0.8)


def constant_run(controller, d_Nm, duration=300.0, dt=0.1, steering=NO_DEAD_BAND,
                 path="auto"):
    n = int(round(duration / dt))
    d = np.full((1, 2 * n + 1), d_Nm)
    return simulate_batch(PLANT, steering, controller, d, dt, n, path=path)


def test_h_from_ac_transpose_h_zero():
    smc = SMC(design=C, k=0.1)
    a_c = np.array([[C.a1 - 0.1, 0.0], [1.0, 0.0]])  # A - B k^T
    h = np.array([smc.h1, smc.h2])
    np.testing.assert_allclose(a_c.T @ h, 0.0, atol=1e-15)
    assert smc.h2 == pytest.approx(0.4094, abs=1e-4)


def analytic_smc_offset(smc, d_Nm):
    """Steady heading error of eq. (18) under a constant moment ``d``.

    At rest ``r = 0`` and ``r_dot = 0``, so the rudder balances the moment,
    ``a3 delta = -a4 d``, and the rudder sits at its command (no dead band),
    ``a3 delta = -(eta / h1) tanh(s / phi)``; with ``s = h2 e`` this gives
    ``e = phi atanh(h1 a4 d / eta) / h2``, ``h2 = (k - a1) h1``.
    """
    return smc.phi * math.atanh(smc.h1 * C.a4 * d_Nm / smc.eta) / smc.h2


@pytest.mark.parametrize(("d_Nm", "phi", "h1", "eta", "k"), [
    (1e5, 1.0, 1.0, 2.0, 0.1), (-2.5e5, 1.0, 1.0, 2.0, 0.1), (4e5, 1.0, 1.0, 2.0, 0.1),
    # phi other than 1 (tanh(s/phi) against tanh(s*phi): a factor phi^2 apart), and h1,
    # eta and k other than the paper's, each entering the offset differently.
    (3e5, 0.3, 1.0, 2.0, 0.1), (-3e5, 2.5, 1.0, 2.0, 0.1), (2e5, 0.5, 2.0, 1.5, 0.25),
    (2e5, 1.0, 0.5, 2.0, 0.1), (-2e5, 1.0, 2.0, 2.0, 0.1),
])
def test_smc_settles_at_analytic_heading_error(d_Nm, phi, h1, eta, k):
    smc = SMC(design=C, k=k, phi=phi, h1=h1, eta=eta)
    res = constant_run(smc, d_Nm)
    # rel 1e-4: 300 s is ~120 time constants of the slowest mode (h2 / h1 ~ 0.41 1/s).
    assert res.yaw_rad[0, -1] == pytest.approx(analytic_smc_offset(smc, d_Nm), rel=1e-4)
    assert abs(res.yaw_rate_rad_s[0, -1]) < 1e-9


@pytest.mark.parametrize("phi", [0.3, 2.5])
def test_smc_offset_at_phi_other_than_one_through_both_engines(phi):
    # The scenario API (validation, the runner) and the compiled engine (sweeps).
    from dataclasses import replace

    from seapilot.sim import engine

    d = 3e5
    s = load_scenario("liu2019").with_overrides(
        simulation={"duration_s": 300.0, "seeds": 1},
        sea={"disturbance": "constant", "moment_Nm": d}, steering={"dead_band_deg": 0.0})
    s = replace(s, controllers={"smc": {"k": 0.1, "phi": phi, "eta": 2.0}})
    want = analytic_smc_offset(s.controller("smc"), d)
    assert simulate(s, "smc").yaw_rad[-1] == pytest.approx(want, rel=1e-4)
    sim = s.simulation
    fast = engine.simulate_batch(s.plant(), s.steering_machine(), s.controller("smc"),
                                 np.full((1, 2 * sim.n_steps + 1), d), sim.dt_s,
                                 sim.n_steps, path="compiled")
    assert fast.yaw_rad[0, -1] == pytest.approx(want, rel=1e-4)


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
    from seapilot.control.controllers import RK4_REAL_STABILITY

    with pytest.raises(ParameterError, match="SMCNDO.ndo_gain"):
        SMCNDO(design=C, ndo_gain=28.0).check_step(0.1)
    SMCNDO(design=C, ndo_gain=27.8).check_step(0.1)
    # At the limit itself |R(-a dt)| = 1: the observer error would never decay.
    assert abs(rk4_factor(-RK4_REAL_STABILITY)) == pytest.approx(1.0, abs=1e-12)
    with pytest.raises(ParameterError, match="ndo_gain"):
        SMCNDO(design=C, ndo_gain=RK4_REAL_STABILITY).check_step(1.0)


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
    from seapilot.sim import engine
    asmc = ASMC(design=C, alpha=1e-3, eta_max=3.0)
    # The numpy path (the controller's own project()) against the compiled one below.
    res = constant_run(asmc, 2e5, duration=60.0, path="reference")
    assert res.adaptive_gain[0].max() == pytest.approx(3.0)
    assert np.all(res.adaptive_gain[0] <= 3.0)
    # The compiled engine clips the same way (the last step before the bound overshoots).
    n = 600
    fast = engine.simulate_batch(PLANT, NO_DEAD_BAND, asmc, np.full((1, 2 * n + 1), 2e5),
                                 0.1, n, path="compiled")
    np.testing.assert_allclose(fast.adaptive_gain, res.adaptive_gain, rtol=1e-12, atol=0)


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
    from seapilot.control.baselines import LQR, PID

    with pytest.raises(ParameterError, match="PID.natural_frequency_rad_s"):
        PID(design=C, rudder_limit_rad=0.436, natural_frequency_rad_s=1e300)
    with pytest.raises(ParameterError, match="LQR.heading_weight"):
        LQR(design=C, rudder_limit_rad=0.436, heading_weight=1e300)


HAND = YawCoefficients(a1=-0.3, a2=-2.0, a3=-0.05, a4=1e-8)  # round numbers to work with


@pytest.mark.parametrize(("r", "psi", "psi_d", "r_d", "a_d", "expected"), [
    # k = 0.1, phi = 0.5, h1 = 2, eta = 1.5, so h2 = (0.1 + 0.3) 2 = 0.8;
    # s = 2 (r - r_d) + 0.8 e; eq. (18) with feed-forward a_d + (h2 / h1) r_d:
    # delta_c = (-0.1 r + a_d + 0.4 r_d - 0.75 tanh(s / 0.5) + 2 r|r|) / -0.05.
    (0.01, 0.05, 0.0, 0.0, 0.0, (-0.001 - 0.75 * math.tanh(0.12) + 0.0002) / -0.05),
    (-0.01, 0.05, 0.0, 0.0, 0.0, (0.001 - 0.75 * math.tanh(0.04) - 0.0002) / -0.05),
    (0.01, 0.05, 0.03, 0.004, 0.001,
     (-0.001 + 0.001 + 0.0016 - 0.75 * math.tanh(0.056) + 0.0002) / -0.05),
])
def test_smc_law_by_hand(r, psi, psi_d, r_d, a_d, expected):
    smc = SMC(design=HAND, k=0.1, phi=0.5, h1=2.0, eta=1.5)
    assert smc.h2 == pytest.approx(0.8, rel=1e-12)
    one = np.array([1.0])
    dc, internals = smc.command(r * one, psi * one, 0 * one, np.zeros((0, 1)), psi_d, r_d, a_d)
    assert dc[0] == pytest.approx(expected, rel=1e-12)
    s = 2 * (r - r_d) + 0.8 * (psi - psi_d)
    assert internals["sliding_variable"][0] == pytest.approx(s, rel=1e-12)


def test_asmc_and_ndo_laws_by_hand():
    one = np.array([1.0])
    asmc = ASMC(design=HAND, k=0.1, phi=0.5, h1=2.0, alpha=4.0, eta0=3.0, eta_max=10.0)
    # Gain from the state (eta_hat = 3): s = 0.06, delta_c = (-0.001 - 1.5 tanh(0.12)
    # + 0.0002) / -0.05; eta_hat' = |s| / alpha = 0.015 below eta_max, 0 at it.
    state = np.array([[3.0]])
    dc, _ = asmc.command(0.01 * one, 0.05 * one, 0 * one, state, 0.0, 0.0, 0.0)
    assert dc[0] == pytest.approx((-0.001 - 1.5 * math.tanh(0.12) + 0.0002) / -0.05, rel=1e-12)
    rate = asmc.state_derivative(-0.01 * one, -0.05 * one, 0 * one, state, 0.0, 0.0)
    assert rate[0, 0] == pytest.approx(0.015, rel=1e-12)
    assert asmc.state_derivative(0.01 * one, 0.05 * one, 0 * one, np.array([[10.0]]), 0.0,
                                 0.0)[0, 0] == 0.0
    # NDO, a = 10: d_hat = z + a r / a4 = 2e5 + 10 * 1e-4 / 1e-8 = 3e5 N m; the command
    # subtracts a4 d_hat = 3e-3; z' = -a z + a (-(a1 + a) r / a4 - a2 r|r| / a4 - a3 delta
    # / a4) = -2e6 + 10 (-97 000 + 2 + 100 000) = -1 969 980 at delta = 0.02.
    ndo = SMCNDO(design=HAND, k=0.1, phi=0.5, h1=2.0, eta0=1.5, ndo_gain=10.0)
    z = np.array([[2e5]])
    r = 1e-4 * one
    assert ndo.estimate(r, z)[0] == pytest.approx(3e5, rel=1e-12)
    dc, internals = ndo.command(r, 0.05 * one, 0 * one, z, 0.0, 0.0, 0.0)
    s = 2e-4 + 0.04
    u = -1e-5 - 3e-3 - 0.75 * math.tanh(s / 0.5)
    assert dc[0] == pytest.approx((u + 2.0 * 1e-8) / -0.05, rel=1e-12)
    assert internals["disturbance_estimate_Nm"][0] == pytest.approx(3e5, rel=1e-12)
    zdot = ndo.state_derivative(r, 0.05 * one, 0.02 * one, z, 0.0, 0.0)
    assert zdot[0, 0] == pytest.approx(-1969980.0, rel=1e-9)
