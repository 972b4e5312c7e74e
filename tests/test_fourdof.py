"""Validation of the 4-DOF model, its wave excitation and the standard manoeuvres."""

from __future__ import annotations

import csv
import math
from dataclasses import replace
from importlib import resources

import numpy as np
import pytest

from seapilot.control.controllers import SMCNDO
from seapilot.errors import ConfigError
from seapilot.models.fourdof import (
    FORCE_PATTERN,
    N_BAUV_READINGS,
    FourDofCoefficients,
    FourDofModel,
    FourDofWaveForces,
    fourdof_accelerations,
    generalised_forces,
    hull_regressors,
    naval_vessel_force_rao,
    rudder_lift_drag,
)
from seapilot.models.steering import SteeringMachine
from seapilot.models.vessel import NAVAL_VESSEL, YawModel, yaw_coefficients
from seapilot.sea.waves import RaoWaveMoment, WaveSpectrum, naval_vessel_yaw_rao
from seapilot.seeding import generator
from seapilot.sim.engine import simulate_batch
from seapilot.studies.manoeuvres import (
    simulate_open_loop,
    turning_circle,
    write_manoeuvre_report,
    zigzag,
)
from seapilot.units import knots_to_m_s

MODEL = FourDofModel()
U0 = knots_to_m_s(15.0)


def _peaks(time_s, signal, dt_s):
    """Positive local maxima, refined by a parabola through the three samples."""
    i = np.flatnonzero((signal[1:-1] > signal[:-2]) & (signal[1:-1] >= signal[2:])
                       & (signal[1:-1] > 0)) + 1
    y0, y1, y2 = signal[i - 1], signal[i], signal[i + 1]
    offset = 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2)
    return time_s[i] + offset * dt_s, y1 - 0.25 * (y0 - y2) * offset


# -- structure and coefficients -------------------------------------------------------------

def test_state_layout_and_initial_state():
    x = MODEL.initial_state(3)
    assert x.shape == (6, 3)
    assert MODEL.state_names[0].startswith("surge") and MODEL.state_names[5] == "yaw_rad"
    np.testing.assert_array_equal(x[0], U0)
    np.testing.assert_array_equal(x[1:], 0.0)
    assert MODEL.name == "fourdof"


def test_shared_particulars_are_reused():
    assert MODEL.mass_kg == NAVAL_VESSEL.mass_kg == pytest.approx(365925.0)
    assert MODEL.zg_m == pytest.approx(-1.06)
    m_matrix = MODEL.mass_matrix
    assert m_matrix[3, 3] == pytest.approx(NAVAL_VESSEL.izz_kg_m2 - NAVAL_VESSEL.n_rdot_kg_m2)
    heavier = FourDofModel(vessel=replace(NAVAL_VESSEL, izz_kg_m2=50e6))
    assert heavier.mass_matrix[3, 3] == pytest.approx(50e6 + 38.7e6)
    np.testing.assert_allclose(MODEL.mass_inverse @ m_matrix, np.eye(4), atol=1e-12)
    c, ref = MODEL.coefficients, yaw_coefficients(NAVAL_VESSEL, U0)
    assert (c.a1, c.a2, c.a3, c.a4) == (ref.a1, ref.a2, ref.a3, ref.a4)


def test_thrust_holds_the_design_speed():
    # Hull resistance -X_uau u0^2 is about 117 kN; the rudders' zero-lift drag adds 0.6 kN.
    hull = -MODEL.hydro.x_uau_kg_m * U0**2
    assert hull == pytest.approx(116.7e3, rel=1e-3)
    zero_lift_drag = -MODEL.rudder_forces(MODEL.initial_state(1), np.zeros(1)).x_N[0]
    assert MODEL.thrust_N - hull == pytest.approx(zero_lift_drag, rel=1e-9)
    assert 117.0e3 < MODEL.thrust_N < 117.6e3


def test_derivative_is_vectorised_over_runs():
    rng = np.random.default_rng(1)
    x = MODEL.initial_state(7) + rng.normal(scale=[[0.5], [0.5], [0.05], [0.02], [0.1], [1.0]],
                                            size=(6, 7))
    delta = rng.uniform(-0.4, 0.4, 7)
    d = rng.normal(scale=[[1e5], [1e5], [1e6]], size=(3, 7))
    batch = MODEL.derivative(x, delta, d)
    for j in range(7):
        one = MODEL.derivative(x[:, j:j + 1], delta[j:j + 1], d[:, j:j + 1])
        np.testing.assert_allclose(batch[:, j], one[:, 0], rtol=1e-13, atol=1e-15)
    # A yaw-only excitation is the stacked one with zero sway force and roll moment.
    yaw_only = MODEL.derivative(x, delta, d[2])
    stacked = MODEL.derivative(x, delta, np.vstack([np.zeros((2, 7)), d[2]]))
    np.testing.assert_allclose(yaw_only, stacked, rtol=1e-14, atol=1e-15)


def test_sparse_forces_are_the_dense_product_bit_for_bit():
    # generalised_forces sums FORCE_PATTERN's columns only: the dense sum over all 22
    # columns (in column order, from zero) gives the same bits for both N_bauv readings,
    # and the inverse mass matrix's surge zeros are exact.
    rng = np.random.default_rng(7)
    x = MODEL.initial_state(9) + rng.normal(scale=[[3.0], [1.0], [0.1], [0.05], [0.3], [1.0]],
                                            size=(6, 9))
    x[0, :3] *= -1.0  # negative surge too
    delta = rng.uniform(-0.5, 0.5, 9)
    for reading in N_BAUV_READINGS:
        model = FourDofModel(hydro=FourDofCoefficients(n_bauv_reading=reading))
        f, m_inv, *rest = model.kernel_parameters()
        assert np.count_nonzero(f) == 33
        assert np.all(np.isin(np.flatnonzero(f[3]), FORCE_PATTERN[3]))
        got = generalised_forces(*x[:5], delta, 1e5, 2e5, 3e5, f, *rest)
        q = hull_regressors(*x[:5])
        lift, drag, _ = rudder_lift_drag(*x[:4], delta, rest[1], *rest[2:])
        dense = [np.zeros(9) for _ in range(4)]
        for i in range(4):
            for j in range(22):
                dense[i] = dense[i] + f[i, j] * q[j]
        want = (dense[0] + (rest[0] - drag), dense[1] + lift + 1e5,
                dense[2] - rest[3] * lift + 2e5, dense[3] - rest[2] * lift + 3e5)
        for a, b in zip(got, want, strict=True):
            assert np.array_equal(a, b)
        assert not m_inv[0, 1:].any() and not m_inv[1:, 0].any()
        acc = fourdof_accelerations(*x[:5], delta, 1e5, 2e5, 3e5, f, m_inv, *rest)
        for i in range(4):
            want_i = m_inv[i, 0] * got[0] + m_inv[i, 1] * got[1] + m_inv[i, 2] * got[2] \
                + m_inv[i, 3] * got[3]
            assert np.array_equal(acc[i], want_i)


def test_rudder_forces_signs_levers_and_stall():
    x = MODEL.initial_state(1)
    small = MODEL.rudder_forces(x, np.array([math.radians(2.0)]))
    assert small.y_N[0] > 0 and small.n_Nm[0] < 0 and small.k_Nm[0] < 0 and small.x_N[0] < 0
    assert small.n_Nm[0] / small.y_N[0] == pytest.approx(-NAVAL_VESSEL.rudder_lever_m)
    assert small.k_Nm[0] / small.y_N[0] == pytest.approx(-(3.36 - 0.75))
    # The linear yaw moment is the 1-DOF model's N_delta delta (eq. 4/5, two rudders).
    assert small.n_Nm[0] == pytest.approx(NAVAL_VESSEL.rudder_derivative(U0)
                                          * math.radians(2.0), rel=1e-12)
    at_stall = MODEL.rudder_forces(x, np.array([math.radians(25.0)]))
    beyond = MODEL.rudder_forces(x, np.array([math.radians(35.0)]))
    assert beyond.y_N[0] == at_stall.y_N[0]
    assert beyond.angle_of_attack_rad[0] == pytest.approx(math.radians(25.0))


def test_n_bauv_readings():
    x = MODEL.initial_state(1)
    x[1], x[4] = 0.0, 0.1  # heel without sway: only the b|ub| reading gives N_bauv a moment
    name_reading = MODEL.forces(x, np.zeros(1))[3, 0]
    code_model = FourDofModel(hydro=FourDofCoefficients(n_bauv_reading="b|ub|"))
    code_reading = code_model.forces(x, np.zeros(1))[3, 0]
    assert code_reading - name_reading == pytest.approx(-214000.0 * 0.1 * U0 * 0.1)
    with pytest.raises(ConfigError, match="n_bauv_reading"):
        FourDofCoefficients(n_bauv_reading="b|vv|")


# -- validation against physics and the 1-DOF model -----------------------------------------

def test_straight_course_without_forcing_keeps_the_initial_state():
    x0 = MODEL.initial_state(1)
    np.testing.assert_allclose(MODEL.derivative(x0, np.zeros(1), 0.0), 0.0, atol=1e-15)
    run = simulate_open_loop(MODEL, 0.0, 1000.0, dt_s=0.1)
    np.testing.assert_allclose(run.states, np.repeat(x0, run.time_s.size, axis=1),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(run.east_m, 0.0, atol=1e-9)
    assert run.north_m[-1] == pytest.approx(U0 * 1000.0, rel=1e-12)


@pytest.fixture(scope="module")
def step_responses():
    delta = math.radians(3.0)
    four = simulate_open_loop(MODEL, delta, 200.0)
    one = simulate_open_loop(YawModel(), delta, 200.0)
    return four, one


def test_rudder_step_yaw_rate_agrees_with_the_1dof_model(step_responses):
    four, one = step_responses
    r4, r1 = four.states[3], one.states[0]
    # Positive rudder: negative yaw moment, a turn to port, in both models.
    assert r4[-1] < 0 and r1[-1] < 0
    # Steady: the last 50 s change by less than 0.1 %.
    assert abs(r4[-1] - r4[-500]) < 1e-3 * abs(r4[-1])
    ratio = r4[-1] / r1[-1]
    # Sway coupling (the destabilising N_|u|v |u| v of the drift) makes the 4-DOF ship
    # turn faster; docs/fourdof.md explains the measured ratio 1.66.
    assert 1.4 < ratio < 1.9
    assert four.states[0, -1] < U0  # speed loss in the turn


def test_roll_free_decay_matches_the_linearised_roll_equation():
    dt = 0.05
    x0 = MODEL.initial_state(1)[:, 0]
    x0[4] = math.radians(2.0)
    run = simulate_open_loop(MODEL, 0.0, 30.0, dt_s=dt, initial_state=x0)
    t_peak, phi_peak = _peaks(run.time_s, run.states[4], dt)
    assert phi_peak.size >= 4
    log_dec = np.log(phi_peak[:-1] / phi_peak[1:])
    zeta = log_dec / np.sqrt(4.0 * math.pi**2 + log_dec**2)
    omega_n = 2.0 * math.pi / np.diff(t_peak) / np.sqrt(1.0 - zeta**2)
    coupled_wn, coupled_zeta = MODEL.roll_mode()
    # The coupled linearisation (all four DOF) predicts the nonlinear decay closely; the
    # small excess damping is the quadratic K_pap p|p| at 2 deg.
    np.testing.assert_allclose(omega_n, coupled_wn, rtol=5e-3)
    np.testing.assert_allclose(zeta, coupled_zeta, rtol=3e-2)
    # Roll alone (sway and yaw held): within 3 % in frequency, 10 % in damping.
    alone_wn, alone_zeta = MODEL.uncoupled_roll()
    assert alone_wn == pytest.approx(1.1295, abs=1e-4)
    np.testing.assert_allclose(omega_n, alone_wn, rtol=3e-2)
    np.testing.assert_allclose(zeta, alone_zeta, rtol=1e-1)


def test_no_drift_after_a_roll_disturbance():
    x0 = MODEL.initial_state(1)[:, 0]
    x0[4] = math.radians(5.0)
    run = simulate_open_loop(MODEL, 0.0, 400.0, dt_s=0.1, initial_state=x0)
    final = run.states[:, -1]
    assert final[0] == pytest.approx(U0, rel=1e-6)
    np.testing.assert_allclose(final[1:5], 0.0, atol=1e-7)  # v, p, r, phi back to rest
    # The heading settles to a small constant offset: no heel, no drift, no creeping turn.
    assert abs(final[5]) < math.radians(0.1)
    assert abs(run.states[5, -1] - run.states[5, -100]) < 1e-8


def test_linearised_model_is_stable():
    eigenvalues = np.linalg.eigvals(MODEL.jacobian())
    assert np.sum(np.abs(eigenvalues) < 1e-9) == 1  # heading: an integrator
    assert (eigenvalues.real[np.abs(eigenvalues) > 1e-9] < 0).all()


# -- waves ---------------------------------------------------------------------------------

def test_force_file_yaw_rao_is_the_yaw_file():
    four, one = naval_vessel_force_rao("yaw"), naval_vessel_yaw_rao()
    for axis in ("speeds_m_s", "headings_deg", "omegas_rad_s"):
        np.testing.assert_array_equal(getattr(four, axis), getattr(one, axis))
    np.testing.assert_array_equal(four.values, one.values)
    text = resources.files("seapilot").joinpath("data/naval_vessel_force_rao.csv").read_text(
        encoding="utf-8")
    assert text.startswith("# First-order wave excitation")


@pytest.mark.parametrize("seed", [0, 7])
def test_wave_yaw_moment_is_the_1dof_moment(seed):
    sea, chi = WaveSpectrum(), math.radians(135.0)
    four = FourDofWaveForces(sea, chi, U0).realise(0.05, 6001, generator(seed))
    one = RaoWaveMoment(sea, chi, U0, naval_vessel_yaw_rao()).realise(0.05, 6001,
                                                                      generator(seed))
    np.testing.assert_allclose(four.yaw_moment_Nm, one.moment_Nm, rtol=0, atol=1e-6)
    np.testing.assert_allclose(four.elevation_m, one.elevation_m, rtol=0, atol=1e-12)
    assert four.moment_Nm is four.yaw_moment_Nm
    assert four.excitation.shape == (3, 6001)
    # Sway and roll are excited too, by the same waves.
    assert np.std(four.sway_force_N) > 1e4 and np.std(four.roll_moment_Nm) > 1e4


def test_engine_runs_the_4dof_plant_with_stacked_excitation():
    n_steps, dt = 200, 0.1
    waves = FourDofWaveForces(WaveSpectrum(), math.radians(135.0), U0)
    excitation = waves.batch(dt / 2, 2 * n_steps + 1, [generator(s) for s in range(2)])
    controller = SMCNDO(MODEL.coefficients)
    res = simulate_batch(MODEL, SteeringMachine(), controller, excitation, dt, n_steps)
    np.testing.assert_array_equal(res.wave_moment_Nm, excitation[:, 2, ::2])
    assert res.roll_rad.shape == (2, n_steps + 1) and np.isfinite(res.roll_rad).all()
    assert np.abs(res.roll_rad).max() > 0 and (res.surge_speed_m_s < U0 + 0.1).all()
    # A yaw-only series drives the same plant; the 1-DOF result keeps its signals.
    res_yaw = simulate_batch(MODEL, SteeringMachine(), controller, excitation[:, 2], dt, n_steps)
    assert np.isfinite(res_yaw.yaw_rad).all()
    res_1dof = simulate_batch(YawModel(), SteeringMachine(), controller, excitation[:, 2], dt,
                              n_steps)
    assert "roll_rad" not in res_1dof.signals


# -- manoeuvres ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def circle():
    return turning_circle(MODEL, 25.0)


def test_turning_circle_is_plausible(circle):
    lpp = MODEL.vessel.lpp_m
    assert 3.0 < circle.tactical_diameter_m / lpp < 8.0
    assert 2.5 < circle.advance_m / lpp < 5.0
    assert 1.0 < circle.transfer_m / lpp < circle.tactical_diameter_m / lpp
    assert circle.steady_diameter_m == pytest.approx(circle.tactical_diameter_m, rel=0.1)
    assert 0.05 < circle.speed_loss < 0.4
    assert circle.run.states[5, -1] < 0  # positive rudder: a turn to port
    assert circle.steady_heel_rad > 0  # heel outwards (to starboard)


def test_stall_caps_a_35_deg_turn(circle):
    wide = turning_circle(MODEL, 35.0, duration_s=200.0)
    assert wide.tactical_diameter_m == pytest.approx(circle.tactical_diameter_m, rel=0.01)
    with pytest.raises(ConfigError, match="rudder_deg"):
        turning_circle(MODEL, 35.0, steering=SteeringMachine())


def test_zigzag_overshoots_are_plausible():
    zz = zigzag(MODEL, 10, 10)
    assert 1.0 < math.degrees(zz.first_overshoot_rad) < 10.0
    assert 1.0 < math.degrees(zz.second_overshoot_rad) < 12.0
    assert len(zz.reversal_times_s) >= 3
    assert np.abs(zz.run.rudder_rad).max() <= math.radians(10.0) + 1e-12


def test_report_writes_figure_and_table(tmp_path):
    paths = write_manoeuvre_report(MODEL, tmp_path / "out")
    assert paths["figure"].stat().st_size > 10_000
    assert paths["figure"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with open(paths["table"], encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    by_name = {(r["quantity"], r["unit"]): float(r["value"]) for r in rows}
    diameter = by_name[("turning circle 25 deg rudder: tactical diameter", "Lpp")]
    assert 3.0 < diameter < 8.0
    assert by_name[("zig-zag 10/10: first overshoot", "deg")] > 0
