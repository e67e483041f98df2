"""One segment of forward kinematics, written with scalars so numba keeps it in registers.

Layout of one segment (see :mod:`icubkin.model.compiled`):
``ints[k] = (parent, joint type, q index)`` and
``geo[k] = (origin[3], axis[3], post rotation[9] row-major, post translation[3])``.
The child frame is ``P @ Trans(origin) @ Motion(axis, v) @ Post``.
"""

from __future__ import annotations

import math

from numba import njit

FIXED, REVOLUTE, PRISMATIC = 0, 1, 2


@njit(cache=True, inline="always")
def step(P, out, jt, v, g):
    """Write the child frame of parent ``P`` (4x4) into ``out`` (4x4, may alias ``P``).

    Returns the joint's origin and unit axis in ``P``'s base frame,
    ``(ox, oy, oz, zx, zy, zz)``, which the Jacobian needs.
    """
    p00, p01, p02, p03 = P[0, 0], P[0, 1], P[0, 2], P[0, 3]
    p10, p11, p12, p13 = P[1, 0], P[1, 1], P[1, 2], P[1, 3]
    p20, p21, p22, p23 = P[2, 0], P[2, 1], P[2, 2], P[2, 3]
    ax, ay, az = g[3], g[4], g[5]
    zx = p00 * ax + p01 * ay + p02 * az
    zy = p10 * ax + p11 * ay + p12 * az
    zz = p20 * ax + p21 * ay + p22 * az
    if jt == REVOLUTE:
        gx, gy, gz = g[0], g[1], g[2]
        ox = p03 + p00 * gx + p01 * gy + p02 * gz
        oy = p13 + p10 * gx + p11 * gy + p12 * gz
        oz = p23 + p20 * gx + p21 * gy + p22 * gz
        c = math.cos(v)
        s = math.sin(v)
        t = 1.0 - c
        r00 = c + t * ax * ax
        r01 = t * ax * ay - s * az
        r02 = t * ax * az + s * ay
        r10 = t * ax * ay + s * az
        r11 = c + t * ay * ay
        r12 = t * ay * az - s * ax
        r20 = t * ax * az - s * ay
        r21 = t * ay * az + s * ax
        r22 = c + t * az * az
        m00 = p00 * r00 + p01 * r10 + p02 * r20
        m01 = p00 * r01 + p01 * r11 + p02 * r21
        m02 = p00 * r02 + p01 * r12 + p02 * r22
        m10 = p10 * r00 + p11 * r10 + p12 * r20
        m11 = p10 * r01 + p11 * r11 + p12 * r21
        m12 = p10 * r02 + p11 * r12 + p12 * r22
        m20 = p20 * r00 + p21 * r10 + p22 * r20
        m21 = p20 * r01 + p21 * r11 + p22 * r21
        m22 = p20 * r02 + p21 * r12 + p22 * r22
    else:
        m00, m01, m02 = p00, p01, p02
        m10, m11, m12 = p10, p11, p12
        m20, m21, m22 = p20, p21, p22
        if jt == PRISMATIC:
            ox = p03 + zx * v
            oy = p13 + zy * v
            oz = p23 + zz * v
        else:
            ox, oy, oz = p03, p13, p23
    b00, b01, b02, b10, b11, b12, b20, b21, b22 = g[6], g[7], g[8], g[9], g[10], g[11], g[12], g[13], g[14]
    bx, by, bz = g[15], g[16], g[17]
    out[0, 0] = m00 * b00 + m01 * b10 + m02 * b20
    out[0, 1] = m00 * b01 + m01 * b11 + m02 * b21
    out[0, 2] = m00 * b02 + m01 * b12 + m02 * b22
    out[1, 0] = m10 * b00 + m11 * b10 + m12 * b20
    out[1, 1] = m10 * b01 + m11 * b11 + m12 * b21
    out[1, 2] = m10 * b02 + m11 * b12 + m12 * b22
    out[2, 0] = m20 * b00 + m21 * b10 + m22 * b20
    out[2, 1] = m20 * b01 + m21 * b11 + m22 * b21
    out[2, 2] = m20 * b02 + m21 * b12 + m22 * b22
    out[0, 3] = ox + m00 * bx + m01 * by + m02 * bz
    out[1, 3] = oy + m10 * bx + m11 * by + m12 * bz
    out[2, 3] = oz + m20 * bx + m21 * by + m22 * bz
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0
    return ox, oy, oz, zx, zy, zz


@njit(cache=True, inline="always")
def set_identity(T):
    for i in range(4):
        for j in range(4):
            T[i, j] = 1.0 if i == j else 0.0


@njit(cache=True)
def all_finite(x):
    """True when every element of the C-contiguous array ``x`` is finite."""
    flat = x.ravel()
    for i in range(flat.shape[0]):
        if not math.isfinite(flat[i]):
            return False
    return True
