"""Vessel particulars and the eq. (6) coefficients against docs/model.md section 1."""

import math

import pytest

from seapilot.models.vessel import (
    NAVAL_VESSEL,
    hydrodynamic_moment,
    knots_to_m_s,
    rudder_moment,
    yaw_coefficients,
)

U = knots_to_m_s(15.0)


def test_speed_conversion():
    assert U == pytest.approx(7.7167, abs=1e-4)


@pytest.mark.parametrize(
    ("name", "expected"),
    [("a1", -0.3094), ("a2", -2.3317), ("a3", -0.06670), ("a4", 1.1543e-8)],
)
def test_coefficients_match_design_table(name, expected):
    c = yaw_coefficients(NAVAL_VESSEL, U)
    assert getattr(c, name) == pytest.approx(expected, rel=5e-4)


def test_total_inertia_and_rudder_derivative():
    assert NAVAL_VESSEL.izz_kg_m2 - NAVAL_VESSEL.n_rdot_kg_m2 == pytest.approx(86.634e6)
    assert NAVAL_VESSEL.mass_kg == pytest.approx(365925.0)
    assert NAVAL_VESSEL.rudder_derivative(U) == pytest.approx(-5.779e6, rel=5e-4)


def test_coefficients_scale_with_speed():
    # a3 ~ U^2 (rudder lift), a1 ~ U (both damping terms are linear in U), a2, a4 constant.
    c1, c2 = yaw_coefficients(NAVAL_VESSEL, 4.0), yaw_coefficients(NAVAL_VESSEL, 8.0)
    assert c2.a3 / c1.a3 == pytest.approx(4.0)
    assert c2.a1 / c1.a1 == pytest.approx(2.0)
    assert c2.a2 == c1.a2 and c2.a4 == c1.a4
    assert c1.a3 < 0  # positive rudder, negative yaw moment (eq. 4)


def test_open_loop_time_constant():
    c = yaw_coefficients(NAVAL_VESSEL, U)
    assert -1.0 / c.a1 == pytest.approx(3.23, abs=0.01)
    assert math.isclose(NAVAL_VESSEL.lift_slope_per_rad, 3.094, rel_tol=1e-3)


def test_hydrodynamic_and_rudder_moments_by_hand():
    # N_|U|r |U| r + N_r|r| r|r| at U = 7 m/s, r = 0.02 rad/s:
    # -4.71e6 * 7 * 0.02 - 202e6 * 0.02 * 0.02 = -659 400 - 80 800 = -740 200 N m; odd in r.
    assert hydrodynamic_moment(0.02, 7.0, NAVAL_VESSEL) == pytest.approx(-740200.0, rel=1e-12)
    assert hydrodynamic_moment(-0.02, -7.0, NAVAL_VESSEL) == pytest.approx(740200.0, rel=1e-12)
    assert rudder_moment(0.1, -5.779e6) == pytest.approx(-5.779e5, rel=1e-12)
