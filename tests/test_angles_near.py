"""angles.cos_sin_near, atan2 and atan2_near (the compiled loop's Runge-Kutta stages) against
libm, and Blendermann's coefficients in the relative wind's components against the angle's."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from seapilot.angles import NEAR_MAX, atan2, atan2_near, cos_sin_near
from seapilot.sea import wind as w

ULP_1 = 2.0 ** -52
"""An ulp of 1."""

headings = st.floats(-50.0, 50.0)
changes = st.floats(-NEAR_MAX, NEAR_MAX)


@settings(max_examples=500, deadline=None)
@given(headings, changes)
def test_cos_sin_near_is_within_two_ulp_of_libm(psi0, d):
    psi = psi0 + d
    c, s = cos_sin_near(psi, psi0, math.cos(psi0), math.sin(psi0))
    assert abs(c - math.cos(psi)) <= 2 * ULP_1
    assert abs(s - math.sin(psi)) <= 2 * ULP_1


@given(headings, st.floats(NEAR_MAX * 1.0001, 10.0), st.sampled_from((-1.0, 1.0)))
def test_cos_sin_near_takes_libm_beyond_its_range_or_without_a_reference(psi0, d, sign):
    psi = psi0 + sign * d
    assert cos_sin_near(psi, psi0, 0.0, 0.0) == (math.cos(psi), math.sin(psi))
    assert cos_sin_near(psi, math.nan, 0.0, 0.0) == (math.cos(psi), math.sin(psi))


def test_cos_sin_near_of_its_own_reference_is_the_reference():
    c0, s0 = math.cos(0.3), math.sin(0.3)
    assert cos_sin_near(0.3, 0.3, c0, s0) == (c0, s0)


@settings(max_examples=500, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(1e-3, 1e3), changes, st.floats(0.5, 2.0))
def test_atan2_near_is_within_a_few_ulp_of_libm_off_the_branch_cut(theta0, r0, d, scale):
    x0, y0 = r0 * math.cos(theta0), r0 * math.sin(theta0)
    t0 = math.atan2(y0, x0)
    x, y = scale * r0 * math.cos(theta0 + d), scale * r0 * math.sin(theta0 + d)
    got, want = atan2_near(y, x, y0, x0, t0), math.atan2(y, x)
    assert -math.pi < got <= math.pi
    diff = abs(got - want)
    assert min(diff, abs(diff - 2 * math.pi)) <= 4 * ULP_1 * max(1.0, abs(want))


@settings(max_examples=1000, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(1e-300, 1e300))
def test_atan2_is_within_two_ulp_of_libm(theta, r):
    x, y = r * math.cos(theta), r * math.sin(theta)
    want = math.atan2(y, x)
    assert abs(atan2(y, x) - want) <= 2 * math.ulp(want)


@given(st.floats(allow_nan=False, allow_infinity=False),
       st.floats(allow_nan=False, allow_infinity=False))
def test_atan2_of_any_finite_pair_is_within_two_ulp_of_libm(y, x):
    want = math.atan2(y, x)
    assert abs(atan2(y, x) - want) <= 2 * math.ulp(want)


def test_atan2_keeps_libms_signs_of_zero_and_its_special_cases():
    for y, x in ((0.0, 1.0), (-0.0, 1.0), (0.0, -1.0), (-0.0, -1.0), (1.0, 0.0),
                 (1.0, -0.0), (-1.0, 0.0), (0.0, 0.0), (-0.0, -0.0), (math.inf, 1.0),
                 (1.0, -math.inf), (math.inf, math.inf)):
        assert math.copysign(1.0, atan2(y, x)) == math.copysign(1.0, math.atan2(y, x))
        assert atan2(y, x) == math.atan2(y, x)
    assert math.isnan(atan2(math.nan, 1.0)) and math.isnan(atan2(1.0, math.nan))


def test_atan2_compiled_gives_the_bits_of_plain_python():
    from numba import njit

    compiled = njit(lambda y, x: atan2(y, x))
    rng = np.random.default_rng(21)
    for y, x in rng.normal(0.0, 10.0, (2000, 2)):
        assert compiled(y, x) == atan2(y, x)


def test_atan2_near_takes_libm_for_a_zero_reference_or_a_large_turn():
    assert atan2_near(0.3, -2.0, 0.0, 0.0, 0.0) == math.atan2(0.3, -2.0)
    t0 = math.atan2(1.0, 1.0)
    assert atan2_near(1.0, -1.0, 1.0, 1.0, t0) == math.atan2(1.0, -1.0)


@given(st.floats(-math.pi, math.pi, allow_subnormal=False), st.floats(0.1, 60.0))
def test_blendermann_scaled_is_speed_squared_times_the_coefficients(gamma, speed):
    args = (160.7, 434.8, 5.1, 1.48, 55.0, *w.BLENDERMANN_DATA[12])
    scaled = w.blendermann_scaled(gamma, speed * math.cos(gamma), speed * math.sin(gamma),
                                  *args)
    unit = w.blendermann_coefficients(gamma, *args)
    assert np.allclose(scaled, np.multiply(unit, speed * speed), rtol=1e-13, atol=0.0)
    assert w.blendermann_scaled(gamma, 0.0, 0.0, *args) == (0.0, 0.0, 0.0, 0.0)
