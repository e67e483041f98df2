"""The kernels' ``sincos`` (icubkin/kernels/_trig.py) against libm, measured in ulps.

The docstring claims "within 1 ulp of libm's sin and cos for |x| < 1e5". Measured here (2026-12-15, glibc's
libm through Python's ``math``, numba 0.68.1) that holds for most arguments but not all:

* generic arguments: up to 2 ulps from libm (1.53 ulps from the true value, where libm is within 0.52), e.g.
  ``sin(2.3444967923484166)``: 0.715329735689278 vs libm's 0.7153297356892778;
* near the zeros of sin and cos (x close to k pi/2, k != 0) the result is tiny and the Cody-Waite reduction's
  absolute error (at most 6.5e-22 for |x| < 1e5) is many of its ulps: sin(pi) is 285703 ulps from libm's.

For kinematics the absolute error is what matters (poses are compared entry by entry, in metres and
unitless), so the tests below bound what holds, about 100x the measured worst where there is room, and
assert what _trig.py's docstring now claims (it once said 1 ulp, which these measurements disproved).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from icubkin.kernels._trig import LARGE, sincos, sincos_small

EPS = np.finfo(np.float64).eps


@njit(cache=False)
def _sincos_many(x):
    s = np.empty_like(x)
    c = np.empty_like(x)
    for i in range(x.size):
        s[i], c[i] = sincos(x[i])
    return s, c


@njit(cache=False)
def _sincos_small_many(x):
    s = np.empty_like(x)
    c = np.empty_like(x)
    for i in range(x.size):
        s[i], c[i] = sincos_small(x[i])
    return s, c


def _libm(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """libm's sin and cos, through Python's math module (the docstring's reference)."""
    return np.array([math.sin(v) for v in x]), np.array([math.cos(v) for v in x])


def _ulps(got: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """|got - ref| in units of the last place of ref."""
    return np.abs(got - ref) / np.spacing(np.abs(ref))


def _generic_points() -> np.ndarray:
    """Random and edge arguments, |x| < LARGE: uniform, log-spaced magnitudes of both signs, the range bound."""
    rng = np.random.default_rng(20261215)
    n = 100_000
    below = np.nextafter(LARGE, 0.0)
    edges = np.array(
        [
            0.0,
            -0.0,
            5e-324,
            -5e-324,
            1e-300,
            1e-20,
            -1e-9,
            1e-5,
            0.5,
            -0.5,
            1.0,
            -1.0,
            below,
            -below,
            below - 1.0,
            -(below - 1.0),
            0.999 * LARGE,
            -0.999 * LARGE,
        ]
    )
    quarter = np.pi / 4  # where the reduction switches quadrant: k * pi/2 +- pi/4
    k = np.arange(-127_000, 127_000, 997)
    switches = (2 * k + 1) * quarter
    switches = switches[np.abs(switches) < below]
    return np.concatenate(
        [
            edges,
            rng.uniform(-2 * np.pi, 2 * np.pi, n),
            rng.uniform(-LARGE, LARGE, n),
            rng.choice([-1.0, 1.0], n) * np.exp(rng.uniform(math.log(1e-300), math.log(below), n)),
            switches,
            np.nextafter(switches, np.inf),
            np.nextafter(switches, -np.inf),
        ]
    )


def _near_zeros() -> np.ndarray:
    """Arguments next to k pi/2 (k != 0) for every k with |k pi/2| < LARGE: where sin or cos is tiny."""
    k = np.arange(-63_661, 63_662)
    k = k[k != 0]
    m = k * (np.pi / 2)
    m = m[np.abs(m) < LARGE]
    return np.concatenate([m, np.nextafter(m, np.inf), np.nextafter(m, -np.inf)])


@pytest.fixture(scope="module")
def generic():
    x = _generic_points()
    return x, _sincos_many(x), _libm(x)


@pytest.fixture(scope="module")
def near_zeros():
    x = _near_zeros()
    return x, _sincos_many(x), _libm(x)


def test_the_points_cover_the_claimed_range(generic):
    x = generic[0]
    assert np.all(np.abs(x) < LARGE) and LARGE == 1e5
    assert np.abs(x).max() > 0.999 * LARGE and x.min() < -0.999 * LARGE
    assert np.sum(np.abs(x) < 1e-100) > 1000 and np.sum(np.abs(x) > 1e4) > 50_000


def test_small_arguments_are_exact(generic):
    """sin x = x and cos x = 1 for |x| < 1e-9 (as libm, bit for bit); sincos(0) = (0, 1)."""
    x, (s, c), (S, C) = generic
    tiny = np.abs(x) < 1e-9
    assert tiny.sum() > 1000
    np.testing.assert_array_equal(s[tiny], S[tiny])
    np.testing.assert_array_equal(s[tiny], x[tiny])
    np.testing.assert_array_equal(c[tiny], C[tiny])
    assert sincos(0.0) == (0.0, 1.0)


def test_within_2_ulps_of_libm_at_generic_arguments(generic):
    """Measured worst 1 ulp for sin, 2 for cos, over 300k random arguments and the quadrant switches (an ulp
    count is whole within a binade, so the bound is the measured worst: a regression shows as many ulps)."""
    x, (s, c), (S, C) = generic
    for name, got, ref in (("sin", s, S), ("cos", c, C)):
        u = _ulps(got, ref)
        i = int(np.argmax(u))
        assert u[i] <= 2.0, f"{name}({x[i]!r}): {got[i]!r} vs libm {ref[i]!r}, {u[i]:.0f} ulps"


def test_absolute_error_is_below_one_ulp_of_one(generic, near_zeros):
    """|sincos - libm| <= eps (2.2e-16) everywhere in |x| < 1e5: measured 2.2e-16 at generic arguments."""
    for _x, (s, c), (S, C) in (generic, near_zeros):
        assert np.abs(s - S).max() <= EPS and np.abs(c - C).max() <= EPS


def test_absolute_error_near_the_zeros_of_sin_and_cos(near_zeros):
    """Next to k pi/2 the reduction's absolute error: measured at most 6.5e-22 (|x| about 9e4), bound 1e-19;
    3.1e-26 for |x| < 10, bound 3e-24."""
    x, (s, c), (S, C) = near_zeros
    err = np.maximum(np.abs(s - S), np.abs(c - C))
    assert err.max() <= 1e-19, f"at x = {x[int(np.argmax(err))]!r}: {err.max():.2e}"
    # and it grows with |x| like the reduction's error k * (pi/2 - _PIO2_HI - _PIO2_LO), not faster
    near = np.abs(x) < 10.0
    assert err[near].max() <= 3e-24, f"{err[near].max():.2e}"


def test_large_arguments_are_libm(generic):
    """|x| >= 1e5 falls back to libm, bit for bit; below it sincos is sincos_small."""
    x = np.array([LARGE, -LARGE, np.nextafter(LARGE, np.inf), 1.5e5, -3.7e7, 1e300, -1e300, 2.0**60])
    s, c = _sincos_many(x)
    S, C = _libm(x)
    np.testing.assert_array_equal(s, S)
    np.testing.assert_array_equal(c, C)
    xs, (s, c), _ = generic
    s2, c2 = _sincos_small_many(xs)
    np.testing.assert_array_equal(s2, s)
    np.testing.assert_array_equal(c2, c)


def test_sin_squared_plus_cos_squared(generic):
    _, (s, c), _ = generic
    assert np.abs(s * s + c * c - 1.0).max() <= 4 * EPS
