"""Vessel particulars and the eq. (6) coefficients against docs/model.md section 1."""

import math

import pytest

from seapilot.vessel import NAVAL_VESSEL, knots_to_m_s, yaw_coefficients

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
