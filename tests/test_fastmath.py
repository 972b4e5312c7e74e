"""seapilot.fastmath: tanh (accuracy against mpmath and math.tanh, special values, SIMD);
sin, cos, atan, atan2 and exp against mpmath and libm."""

import math
import re
import runpy
from pathlib import Path

import numba
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from seapilot import fastmath
from seapilot.fastmath import TANH_MAX_ULP, TANH_SMALL, tanh, tanh_arithmetic

ROOT = Path(__file__).resolve().parents[1]


@numba.njit(error_model="numpy")
def _compiled_loop(x, out):
    for i in range(x.size):
        out[i] = tanh(x[i])


def compiled(x):
    x = np.ascontiguousarray(x, dtype=float)
    out = np.empty_like(x)
    _compiled_loop(x, out)
    return out


def ordered(x):
    """float64 -> int64 monotone in x (adjacent floats differ by 1; -0 and +0 both 0)."""
    i = np.asarray(x, dtype=float).view(np.int64)
    return np.where(i < 0, -(i & 0x7FFFFFFFFFFFFFFF), i)


def ulp_distance(a, b):
    return np.abs(ordered(a) - ordered(b))


def sample() -> np.ndarray:
    """Every branch and seam: uniform pieces, the branch switch, saturation, tiny values."""
    rng = np.random.default_rng(20261215)
    near = [np.nextafter(TANH_SMALL, 0.0), TANH_SMALL, np.nextafter(TANH_SMALL, 1.0)]
    x = np.concatenate([rng.uniform(-25.0, 25.0, 4000), rng.uniform(-1.0, 1.0, 4000),
                        rng.uniform(0.5, 1.2, 4000), rng.uniform(1.2, 5.0, 1000),
                        rng.uniform(18.5, 19.5, 1000), np.exp(rng.uniform(-740.0, 3.0, 2000)),
                        near])
    return np.concatenate([x, -x])


def mp_ulp_error(y, x, mp):
    """|y - tanh(x)| in ulps of the exact value (its binade's ulp)."""
    exact = mp.tanh(mp.mpf(float(x)))
    if exact == 0:
        return 0.0 if y == 0 else math.inf
    nearest = float(exact)
    ulp = math.ulp(nearest)
    if abs(mp.mpf(nearest)) > abs(exact) and math.frexp(nearest)[0] in (0.5, -0.5):
        ulp /= 2.0  # rounded up to a power of two: the exact value lies in the binade below
    return float(abs(mp.mpf(float(y)) - exact) / ulp)


def test_within_one_ulp_of_mpmath_on_every_branch():
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 40
    x = sample()
    y = tanh(x)
    errors = np.array([mp_ulp_error(v, u, mp) for v, u in zip(y, x, strict=True)])
    assert errors.max() < TANH_MAX_ULP, (errors.max(), x[errors.argmax()])


@settings(max_examples=300, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-30.0, max_value=30.0))
def test_property_within_one_ulp_of_mpmath(x):
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 40
    assert mp_ulp_error(float(tanh(x)), x, mp) < TANH_MAX_ULP


@settings(max_examples=500, deadline=None)
@given(st.floats(allow_nan=False))
def test_property_within_two_ulp_of_math_tanh_and_odd(x):
    y = tanh(x)
    assert ulp_distance(y, math.tanh(x)) <= 2
    assert float(tanh(-x)) == -float(y) and math.copysign(1.0, y) == math.copysign(1.0, x)


def test_within_two_ulp_of_math_tanh_on_the_sample():
    x = sample()
    assert ulp_distance(tanh(x), [math.tanh(v) for v in x]).max() <= 2


def test_special_values():
    x = np.array([0.0, -0.0, math.inf, -math.inf, math.nan, 5e-324, -5e-324, 2.2e-308,
                  1e-8, 19.1, -19.1, 1e300, -1e300])
    for y in (tanh(x), compiled(x), tanh_arithmetic(x)):
        assert y[0] == 0.0 and math.copysign(1.0, y[0]) == 1.0
        assert y[1] == 0.0 and math.copysign(1.0, y[1]) == -1.0
        assert y[2] == 1.0 and y[3] == -1.0 and math.isnan(y[4])
        np.testing.assert_array_equal(y[5:9], x[5:9])  # tanh(x) = x to double precision
        np.testing.assert_array_equal(y[9:], np.sign(x[9:]))
    assert math.isnan(tanh(math.nan)) and float(tanh(-0.0)) == 0.0


def test_monotone_across_the_branch_switch():
    x = TANH_SMALL + np.arange(-2000, 2001) * 2.0**-53
    y = tanh(x)
    assert np.all(np.diff(y) >= 0.0)


def test_compiled_and_numpy_give_the_same_bits():
    # tanh inlined in a numba loop, tanh on an array and on floats, and the arithmetic
    # evaluated by numpy's array functions: one set of bits.
    x = sample()
    bits = tanh(x).view(np.int64)
    np.testing.assert_array_equal(compiled(x).view(np.int64), bits)
    np.testing.assert_array_equal(np.asarray(tanh_arithmetic(x)).view(np.int64), bits)
    scalars = np.array([tanh(float(v)) for v in x[::50]])
    np.testing.assert_array_equal(scalars.view(np.int64), bits[::50])
    assert isinstance(tanh(0.5), float) and tanh(np.zeros((2, 3))).shape == (2, 3)


def test_the_compiled_loop_is_vectorised():
    # The point of the module: no libm call, SIMD arithmetic (4 or 8 doubles a vector).
    compiled(np.ones(8))
    ir = "\n".join(_compiled_loop.inspect_llvm().values())
    assert re.search(r"<(4|8) x double>", ir)
    assert not re.search(r"call [^\n]*@tanh\b", ir)


def test_coefficients_are_the_fits_of_the_script():
    pytest.importorskip("mpmath")
    fits = runpy.run_path(str(ROOT / "scripts" / "fit_tanh.py"))["fits"]()
    assert tuple(fits["P"][0]) == fastmath.TANH_POLY
    assert tuple(fits["Q"][0]) == fastmath.EXPM1_POLY
    assert fits["P"][1] < 1e-17 and fits["Q"][1] < 1e-17


@numba.njit(error_model="numpy")
def _compiled_ship_functions(x, out):
    for i in range(x.size):
        out[0, i] = fastmath.sin(x[i])
        out[1, i] = fastmath.cos(x[i])
        out[2, i] = fastmath.atan(x[i])


@settings(max_examples=300, deadline=None)
@given(st.floats(-fastmath.SINCOS_POLY_MAX, fastmath.SINCOS_POLY_MAX, allow_nan=False))
def test_sin_and_cos_are_within_1_ulp_of_libm_over_the_polynomial_range(x):
    for fast, libm in ((fastmath.sin, math.sin), (fastmath.cos, math.cos)):
        y, ref = fast(x), libm(x)
        assert abs(y - ref) <= math.ulp(ref), (fast.__name__, x, y, ref)


def test_sin_cos_and_atan_are_within_1_ulp_of_the_exact_value_and_compile_to_the_same_bits():
    mp = pytest.importorskip("mpmath")
    mp.mp.prec = 120
    rng = np.random.default_rng(20261225)
    edge = fastmath.SINCOS_POLY_MAX
    x = np.concatenate([rng.uniform(-edge, edge, 3000), np.exp(rng.uniform(-40.0, -0.25, 500)),
                        [0.0, -0.0, edge, np.nextafter(edge, 0.0), np.nextafter(edge, 1.0),
                         1.0, -3.0, 100.0]])
    out = np.empty((3, x.size))
    _compiled_ship_functions(x, out)
    for i, v in enumerate(x):
        for row, fast, exact in ((0, fastmath.sin, mp.sin), (1, fastmath.cos, mp.cos),
                                 (2, fastmath.atan, mp.atan)):
            y = fast(float(v))
            assert out[row, i] == y or (math.isnan(y) and math.isnan(out[row, i]))
            e = exact(mp.mpf(float(v)))
            assert abs(mp.mpf(y) - e) <= math.ulp(float(e)), (fast.__name__, v)
    # Beyond the polynomials, libm itself (the same bits); NaN in, NaN out; signs kept.
    assert fastmath.sin(2.0) == math.sin(2.0) and fastmath.cos(-3.0) == math.cos(-3.0)
    assert fastmath.atan(0.5) == math.atan(0.5)
    for f in (fastmath.sin, fastmath.cos, fastmath.atan):
        assert math.isnan(f(math.nan))
    for f in (fastmath.sin, fastmath.atan):
        assert math.copysign(1.0, f(-0.0)) == -1.0 and math.copysign(1.0, f(0.0)) == 1.0


@settings(max_examples=300, deadline=None)
@given(st.floats(-fastmath.ATAN_POLY_MAX, fastmath.ATAN_POLY_MAX, allow_nan=False))
def test_atan_is_within_1_ulp_of_libm_below_7_16(x):
    y, ref = fastmath.atan(x), math.atan(x)
    assert abs(y - ref) <= math.ulp(ref)


SMALL_BRANCHES = {  # function, exact, its branch's edge, the ulps measured there
    "sin": (0, fastmath.sin, "sin", fastmath.SINCOS_SMALL, 0.71),
    "cos": (1, fastmath.cos, "cos", fastmath.SINCOS_SMALL, 0.51),
    "atan": (2, fastmath.atan, "atan", fastmath.ATAN_SMALL, 0.51),
}


@pytest.mark.parametrize("name", SMALL_BRANCHES)
def test_the_small_argument_branches_are_their_taylor_polynomials_and_monotone_at_the_seam(
        name):
    # A ship keeping its course stays in these branches: within their measured ulps of the
    # exact value, the same bits compiled, and no step back where the wider one takes over.
    mp = pytest.importorskip("mpmath")
    mp.mp.prec = 120
    row, fast, exact_name, edge, ulps = SMALL_BRANCHES[name]
    exact_of = getattr(mp, exact_name)
    rng = np.random.default_rng(20261227)
    seam = [edge, np.nextafter(edge, 0.0), np.nextafter(edge, 1.0)]
    x = np.concatenate([rng.uniform(-edge, edge, 3000), np.exp(rng.uniform(-30.0, -2.1, 500)),
                        seam, np.negative(seam), [0.0, -0.0]])
    out = np.empty((3, x.size))
    _compiled_ship_functions(x, out)
    for i, v in enumerate(x):
        y = fast(float(v))
        assert out[row, i] == y
        exact = exact_of(mp.mpf(float(v)))
        limit = ulps if abs(v) < edge else 1.0
        assert abs(mp.mpf(y) - exact) <= limit * math.ulp(float(exact)), v
    for side in (1.0, -1.0):
        values = [fast(side * float(v)) for v in sorted(seam)]
        assert values == sorted(values) or values == sorted(values, reverse=True)
    assert math.copysign(1.0, fast(-0.0)) == (1.0 if name == "cos" else -1.0)



@numba.njit(error_model="numpy")
def _compiled_atan2_and_exp(y, x, out):
    for i in range(x.size):
        out[0, i] = fastmath.atan2(y[i], x[i])
        out[1, i] = fastmath.exp(y[i])


def _atan2_and_exp_sample():
    rng = np.random.default_rng(20261226)
    x = np.exp(rng.uniform(-5.0, 5.0, 2000))
    t = np.concatenate([rng.uniform(-0.4375, 0.4375, 1500),
                        0.25 * (1.0 + rng.uniform(0.0, 0.02, 500))])  # the worst quotients
    y = t * x
    # exp's arguments: the branch without reduction and its seam, the reduced range, libm's.
    e = np.concatenate([rng.uniform(-0.34, 0.34, 800), rng.uniform(-708.0, 708.0, 1000),
                        [0.34, -0.34, np.nextafter(0.34, 0.0), 708.0, -708.0, -0.0, 0.0,
                         -710.0, -745.0, 1e-300, -1e-300]])
    return y, x, e


def test_atan2_and_exp_are_within_their_ulps_of_the_exact_value_and_compile_to_the_same_bits():
    mp = pytest.importorskip("mpmath")
    mp.mp.prec = 120
    y, x, e = _atan2_and_exp_sample()
    out = np.empty((2, x.size))
    _compiled_atan2_and_exp(y, x, out)
    compiled_exp = np.empty((2, e.size))
    _compiled_atan2_and_exp(e, np.ones_like(e), compiled_exp)
    for i in range(x.size):
        a = fastmath.atan2(float(y[i]), float(x[i]))
        assert out[0, i] == a
        exact = mp.atan2(mp.mpf(float(y[i])), mp.mpf(float(x[i])))
        assert abs(mp.mpf(a) - exact) <= fastmath.ATAN2_MAX_ULP * math.ulp(float(exact))
    for i in range(e.size):
        v = fastmath.exp(float(e[i]))
        assert compiled_exp[1, i] == v
        exact = mp.exp(mp.mpf(float(e[i])))
        assert abs(mp.mpf(v) - exact) <= math.ulp(float(exact)), e[i]


@settings(max_examples=300, deadline=None)
@given(st.floats(1e-3, 1e3), st.floats(-0.4374, 0.4374))
def test_atan2_is_within_its_ulps_of_mpmath_and_of_libm(x, t):
    mp = pytest.importorskip("mpmath")
    mp.mp.prec = 120
    y = t * x
    a = fastmath.atan2(y, x)
    exact = mp.atan2(mp.mpf(y), mp.mpf(x))
    assert abs(mp.mpf(a) - exact) <= fastmath.ATAN2_MAX_ULP * math.ulp(float(exact))
    assert ulp_distance(a, math.atan2(y, x)) <= 2


@settings(max_examples=300, deadline=None)
@given(st.floats(-fastmath.EXP_POLY_MAX, fastmath.EXP_POLY_MAX))
def test_exp_is_within_1_ulp_of_mpmath_and_of_libm(x):
    mp = pytest.importorskip("mpmath")
    mp.mp.prec = 120
    v = fastmath.exp(x)
    exact = mp.exp(mp.mpf(x))
    assert abs(mp.mpf(v) - exact) <= math.ulp(float(exact))
    assert ulp_distance(v, math.exp(x)) <= 1


def test_exp_without_reduction_is_the_reductions_result():
    # Below 0.34 exp skips the reduction because it would give k = 0 and r = x exactly.
    for x in np.linspace(-0.34, 0.34, 1001):
        scale, r = fastmath._exp_reduction(float(x))
        assert float(scale) == 1.0 and r == x


def test_atan2_and_exp_special_values_and_libm_beyond_the_polynomials():
    for y, x in ((1.0, -1.0), (-0.3, -2.0), (0.5, 1.0), (1.0, 0.0), (-1.0, 0.0), (0.0, -1.0),
                 (math.inf, math.inf), (1.0, math.inf), (-1.0, math.inf)):
        assert fastmath.atan2(y, x) == math.atan2(y, x), (y, x)
    assert math.copysign(1.0, fastmath.atan2(-0.0, 1.0)) == -1.0
    assert math.copysign(1.0, fastmath.atan2(0.0, 1.0)) == 1.0
    assert math.isnan(fastmath.atan2(math.nan, 1.0)) and math.isnan(fastmath.atan2(1.0, math.nan))
    assert fastmath.exp(0.0) == fastmath.exp(-0.0) == 1.0
    assert fastmath.exp(-math.inf) == 0.0 and fastmath.exp(math.inf) == math.inf
    assert math.isnan(fastmath.exp(math.nan))
    assert fastmath.exp(-745.0) == math.exp(-745.0) and fastmath.exp(-800.0) == 0.0
    assert isinstance(fastmath.exp(0.1), float) and isinstance(fastmath.exp(1.0), float)
    out = np.empty((2, 3))
    _compiled_atan2_and_exp(np.array([1000.0, -1000.0, math.nan]), np.ones(3), out)
    assert out[1, 0] == math.inf and out[1, 1] == 0.0 and math.isnan(out[1, 2])


@numba.njit
def _clip_compiled(x, low, high):
    return fastmath.clip(x, low, high)


@settings(max_examples=300, deadline=None)
@given(st.floats(allow_infinity=True), st.floats(-1e3, 0.0), st.floats(0.0, 1e3))
@example(-0.0, 0.0, 0.0)  # a signed zero against a bound of the other sign: the bound's
@example(0.0, -0.0, -0.0)
def test_clip_compiled_is_numpys_clip_to_the_bit(x, low, high):
    # Two comparisons compiled, numpy's NaN-propagating maximum and minimum on arrays:
    # the same value (NaN in NaN out, a signed zero inside the bounds kept).
    want = np.minimum(np.maximum(np.float64(x), low), high)
    got = _clip_compiled(x, low, high)
    assert np.float64(got).tobytes() == np.float64(want).tobytes() or (
        math.isnan(got) and math.isnan(want))
    assert np.array_equal(fastmath.clip(np.array([x]), low, high), [want], equal_nan=True)


def test_clip_compiled_has_no_nan_test():
    # What it is for: no NaN-propagating select in the compiled clip (ucomisd/cmpunord).
    _clip_compiled(0.0, -1.0, 1.0)
    asm = _clip_compiled.inspect_asm(_clip_compiled.signatures[0])
    assert "cmpunord" not in asm and "cmpord" not in asm
