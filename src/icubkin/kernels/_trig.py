"""sin and cos of one angle at once, for the kernels.

A Cody-Waite reduction by pi/2 and fdlibm's minimax polynomials on
[-pi/4, pi/4] (k_sin.c, k_cos.c): for |x| < 1e5, within 2 ulps of libm's sin and cos,
except near the zeros k pi/2 (k != 0), where the absolute error stays below 1e-21 (measured 6.5e-22;
tests/test_kernels_trig.py; the reduction's error is absolute, not relative), about twice as fast as
calling both, and branch-free so that numba vectorises it over a batch. Larger angles fall back to libm.
"""

from __future__ import annotations

import math

from numba import njit

_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
_TWO_OVER_PI = 0.6366197723675814
_PIO2_HI = 1.57079632673412561417  # 33 bits: k * _PIO2_HI is exact for |k| < 2^20
_PIO2_LO = 6.07710050650619224932e-11
LARGE = 1e5


@njit(cache=True, inline="always")
def sincos_small(x):
    """(sin x, cos x) for |x| < 1e5, without branches."""
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = (x - k * _PIO2_HI) - k * _PIO2_LO
    z = r * r
    s = r + r * z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    c = 1.0 - 0.5 * z + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    quadrant = int(k) & 3
    swap = (quadrant & 1) == 1
    sin_x = c if swap else s
    cos_x = s if swap else c
    sin_x = -sin_x if quadrant >= 2 else sin_x
    cos_x = -cos_x if (quadrant == 1 or quadrant == 2) else cos_x
    return sin_x, cos_x


@njit(cache=True, inline="always")
def sincos(x):
    """(sin x, cos x) for any finite x."""
    if abs(x) < LARGE:
        return sincos_small(x)
    return math.sin(x), math.cos(x)
