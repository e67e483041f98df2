"""One segment of forward kinematics, written with scalars so numba keeps it in registers.

Layout of one segment (see :mod:`icubkin.model.compiled`):
``ints[k] = (parent, joint type, q index)`` and
``geo[k] = (origin[3], axis[3], post rotation[9] row-major, post translation[3])``.
The child frame is ``P @ Trans(origin) @ Motion(axis, v) @ Post``.
``REVOLUTE_Z`` is a revolute joint about z through the origin, which takes a
quarter of the general rotation's arithmetic. ``DH`` is the standard DH row
itself, ``Rz(q + offset) Tz(d) Tx(a) Rx(alpha)``, with
``geo[k, 0:6] = (cos offset, sin offset, a, d, cos alpha, sin alpha)`` (its
``Post`` is still stored, for the numpy twins): half the arithmetic again.
"""

from __future__ import annotations

import math

from numba import njit

from ..model.compiled import StepCode

# module-level ints, which numba folds into the compiled code as constants; their one definition is StepCode
FIXED, REVOLUTE, PRISMATIC = int(StepCode.FIXED), int(StepCode.REVOLUTE), int(StepCode.PRISMATIC)
REVOLUTE_Z, DH = int(StepCode.REVOLUTE_Z), int(StepCode.DH)


@njit(cache=True, inline="always")
def step(p00, p01, p02, p03, p10, p11, p12, p13, p20, p21, p22, p23, jt, v, s, c, g):
    """The child frame of the parent frame ``P`` given by its first three rows (12 scalars).

    ``v`` is the joint value and ``(s, c) = (sin v, cos v)`` for revolute joints.
    Returns the child's 12 scalars (row-major first three rows), then the joint's
    origin and unit axis in ``P``'s base frame ``(ox, oy, oz, zx, zy, zz)``, which the
    Jacobian needs. Scalars, not arrays, so that numba keeps a serial chain's running
    frame in registers.
    """
    if jt == DH:
        co, so, a, d, ca, sa = g[0], g[1], g[2], g[3], g[4], g[5]
        st = s * co + c * so  # sin, cos of q + offset
        ct = c * co - s * so
        m00 = ct * p00 + st * p01
        m10 = ct * p10 + st * p11
        m20 = ct * p20 + st * p21
        m01 = ct * p01 - st * p00
        m11 = ct * p11 - st * p10
        m21 = ct * p21 - st * p20
        return (
            m00,
            ca * m01 + sa * p02,
            ca * p02 - sa * m01,
            p03 + a * m00 + d * p02,
            m10,
            ca * m11 + sa * p12,
            ca * p12 - sa * m11,
            p13 + a * m10 + d * p12,
            m20,
            ca * m21 + sa * p22,
            ca * p22 - sa * m21,
            p23 + a * m20 + d * p22,
            p03,
            p13,
            p23,
            p02,
            p12,
            p22,
        )
    if jt == REVOLUTE_Z:
        zx, zy, zz = p02, p12, p22
        ox, oy, oz = p03, p13, p23
        m00 = c * p00 + s * p01
        m01 = c * p01 - s * p00
        m10 = c * p10 + s * p11
        m11 = c * p11 - s * p10
        m20 = c * p20 + s * p21
        m21 = c * p21 - s * p20
        m02, m12, m22 = p02, p12, p22
    else:
        ax, ay, az = g[3], g[4], g[5]
        zx = p00 * ax + p01 * ay + p02 * az
        zy = p10 * ax + p11 * ay + p12 * az
        zz = p20 * ax + p21 * ay + p22 * az
        if jt == REVOLUTE:
            gx, gy, gz = g[0], g[1], g[2]
            ox = p03 + p00 * gx + p01 * gy + p02 * gz
            oy = p13 + p10 * gx + p11 * gy + p12 * gz
            oz = p23 + p20 * gx + p21 * gy + p22 * gz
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
    return (
        m00 * b00 + m01 * b10 + m02 * b20,
        m00 * b01 + m01 * b11 + m02 * b21,
        m00 * b02 + m01 * b12 + m02 * b22,
        ox + m00 * bx + m01 * by + m02 * bz,
        m10 * b00 + m11 * b10 + m12 * b20,
        m10 * b01 + m11 * b11 + m12 * b21,
        m10 * b02 + m11 * b12 + m12 * b22,
        oy + m10 * bx + m11 * by + m12 * bz,
        m20 * b00 + m21 * b10 + m22 * b20,
        m20 * b01 + m21 * b11 + m22 * b21,
        m20 * b02 + m21 * b12 + m22 * b22,
        oz + m20 * bx + m21 * by + m22 * bz,
        ox,
        oy,
        oz,
        zx,
        zy,
        zz,
    )


@njit(cache=True, inline="always")
def store(T, p00, p01, p02, p03, p10, p11, p12, p13, p20, p21, p22, p23):
    """Write a frame's 12 scalars and the row (0, 0, 0, 1) into ``T`` (4, 4)."""
    T[0, 0], T[0, 1], T[0, 2], T[0, 3] = p00, p01, p02, p03
    T[1, 0], T[1, 1], T[1, 2], T[1, 3] = p10, p11, p12, p13
    T[2, 0], T[2, 1], T[2, 2], T[2, 3] = p20, p21, p22, p23
    T[3, 0], T[3, 1], T[3, 2], T[3, 3] = 0.0, 0.0, 0.0, 1.0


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
