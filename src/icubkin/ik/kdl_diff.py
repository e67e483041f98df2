"""KDL 1.5's pose error ``diff(F1, F2)``, operation by operation, with its own ``Rotation::GetRot``.

The translation difference [m] and the rotation vector [rad] of ``R1^T R2`` rotated into the base
frame; KDL's ``GetRot`` reads an angle below about 5e-7 rad as exactly zero and takes the axis of
a rotation by about pi from the symmetric part. The KDL position solvers (:mod:`icubkin.ik.kdl`,
:mod:`icubkin.ik.kdl_tree`) step on this error, so it is reproduced to the rounding.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ShapeError

__all__ = ["KDL_EPSILON", "kdl_diff", "kdl_rot", "diff_rows"]

KDL_EPSILON = 1e-6  #: KDL::epsilon, the margin of Rotation::GetRot


def _norm3(x: float, y: float, z: float) -> float:
    """KDL's ``Vector::Norm`` (scaled by the largest component)."""
    a, b, c = abs(x), abs(y), abs(z)
    if a >= b:
        if a >= c:
            if a == 0:
                return 0.0
            return a * math.sqrt(1 + (y / x) ** 2 + (z / x) ** 2)
        return c * math.sqrt(1 + (x / z) ** 2 + (y / z) ** 2)
    if b > c:
        return b * math.sqrt(1 + (x / y) ** 2 + (z / y) ** 2)
    return c * math.sqrt(1 + (x / z) ** 2 + (y / z) ** 2)


def _getrot(d, eps: float = KDL_EPSILON) -> tuple[float, float, float]:
    """KDL 1.5's ``Rotation::GetRot`` on the row-major 9 entries ``d``: axis times angle [rad]."""
    e2 = eps * 10
    if abs(d[1] - d[3]) < eps and abs(d[2] - d[6]) < eps and abs(d[5] - d[7]) < eps:
        if (
            abs(d[1] + d[3]) < e2
            and abs(d[2] + d[6]) < e2
            and abs(d[5] + d[7]) < e2
            and abs(d[0] + d[4] + d[8] - 3) < e2
        ):
            return (0.0, 0.0, 0.0)  # KDL: identity, angle 0 (axis z, times 0)
        xx, yy, zz = (d[0] + 1) / 2, (d[4] + 1) / 2, (d[8] + 1) / 2
        xy, xz, yz = (d[1] + d[3]) / 4, (d[2] + d[6]) / 4, (d[5] + d[7]) / 4
        if xx > yy and xx > zz:
            x = math.sqrt(xx)
            y, z = xy / x, xz / x
        elif yy > zz:
            y = math.sqrt(yy)
            x, z = xy / y, yz / y
        else:
            z = math.sqrt(zz)
            x, y = xz / z, yz / z
        return (x * math.pi, y * math.pi, z * math.pi)
    f = (d[0] + d[4] + d[8] - 1) / 2
    x, y, z = d[7] - d[5], d[2] - d[6], d[3] - d[1]
    nrm = _norm3(x, y, z)
    angle = math.atan2(nrm / 2, f)
    if nrm < eps:  # KDL's Vector::Normalize: (1, 0, 0) below eps (unreachable after the test above)
        return (angle, 0.0, 0.0)
    return (x / nrm * angle, y / nrm * angle, z / nrm * angle)


def diff_rows(A, B) -> list[float]:
    """KDL's ``diff(F1, F2)`` on two frames given as nested lists (rows)."""
    a = [A[0][0], A[0][1], A[0][2], A[1][0], A[1][1], A[1][2], A[2][0], A[2][1], A[2][2]]
    b = [B[0][0], B[0][1], B[0][2], B[1][0], B[1][1], B[1][2], B[2][0], B[2][1], B[2][2]]
    # R_b1_b2 = R1.Inverse() * R2, KDL's operator* on the transposed R1
    r = [
        a[0] * b[0] + a[3] * b[3] + a[6] * b[6],
        a[0] * b[1] + a[3] * b[4] + a[6] * b[7],
        a[0] * b[2] + a[3] * b[5] + a[6] * b[8],
        a[1] * b[0] + a[4] * b[3] + a[7] * b[6],
        a[1] * b[1] + a[4] * b[4] + a[7] * b[7],
        a[1] * b[2] + a[4] * b[5] + a[7] * b[8],
        a[2] * b[0] + a[5] * b[3] + a[8] * b[6],
        a[2] * b[1] + a[5] * b[4] + a[8] * b[7],
        a[2] * b[2] + a[5] * b[5] + a[8] * b[8],
    ]
    w = _getrot(r)
    return [
        B[0][3] - A[0][3],
        B[1][3] - A[1][3],
        B[2][3] - A[2][3],
        a[0] * w[0] + a[1] * w[1] + a[2] * w[2],
        a[3] * w[0] + a[4] * w[1] + a[5] * w[2],
        a[6] * w[0] + a[7] * w[1] + a[8] * w[2],
    ]


def kdl_rot(R) -> np.ndarray:
    """KDL 1.5's ``Rotation::GetRot``: rotation vectors (..., 3) [rad] of rotations (..., 3, 3).

    Differs from :func:`icubkin.spatial.to_axis_angle` where KDL is coarse:
    a rotation whose off-diagonal asymmetry is below ``KDL_EPSILON`` (an
    angle below about 5e-7 rad) reads as exactly zero, and near pi KDL
    takes the axis from the symmetric part, with its own choice of sign.
    """
    R = np.asarray(R, dtype=np.float64)
    if R.shape[-2:] != (3, 3):
        raise ShapeError(f"R must have shape (..., 3, 3), got {R.shape}")
    flat = R.reshape(-1, 9).tolist()
    return np.array([_getrot(d) for d in flat], dtype=np.float64).reshape(R.shape[:-2] + (3,))


def kdl_diff(T1, T2) -> np.ndarray:
    """KDL 1.5's ``diff(F1, F2)``: twists (..., 6) = (p2 - p1, R1 GetRot(R1^T R2)) [m, rad].

    Frames (..., 4, 4) in one common frame; the twist is in that frame, its
    reference point at the origin of ``T1``. Equal to
    :func:`icubkin.spatial.diff` except where :func:`kdl_rot` says.
    """
    T1 = np.asarray(T1, dtype=np.float64)
    T2 = np.asarray(T2, dtype=np.float64)
    if T1.shape[-2:] != (4, 4) or T2.shape[-2:] != (4, 4):
        raise ShapeError(f"frames must have shape (..., 4, 4), got {T1.shape} and {T2.shape}")
    batch = np.broadcast_shapes(T1.shape[:-2], T2.shape[:-2])
    A = np.broadcast_to(T1, batch + (4, 4)).reshape(-1, 4, 4).tolist()
    B = np.broadcast_to(T2, batch + (4, 4)).reshape(-1, 4, 4).tolist()
    return np.array([diff_rows(a, b) for a, b in zip(A, B)], dtype=np.float64).reshape(batch + (6,))
