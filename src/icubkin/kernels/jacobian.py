"""Geometric Jacobian kernels (KDL's ``ChainJntToJacSolver``).

Column j of ``J`` (6, ncols) is the twist of the tip per unit of ``q[j]``:
rows (vx, vy, vz, wx, wy, wz), reference point at the tip, expressed in the
path's base frame; zero for joints off the path. A q column appears at most
once on a path (joint names are unique), so the forward pass parks each
joint's origin in its column and the backward pass turns it into the lever arm.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ._step import FIXED, PRISMATIC, step, store
from .fk import batch_trig, finite, joint_trig, row_trig


@njit(cache=True, inline="always")
def jacobian_path_into(ints, geo, q, S, C, T, J):
    moving = 0
    for k in range(ints.shape[0]):
        moving += ints[k, 1] != FIXED
    if moving != J.shape[1]:  # some columns are off the path (a tree's tip): they stay zero
        J[:, :] = 0.0
    p00, p01, p02, p03 = 1.0, 0.0, 0.0, 0.0
    p10, p11, p12, p13 = 0.0, 1.0, 0.0, 0.0
    p20, p21, p22, p23 = 0.0, 0.0, 1.0, 0.0
    for k in range(ints.shape[0]):
        jt = ints[k, 1]
        j = ints[k, 2]
        v = q[j] if jt != FIXED else 0.0
        s, c = joint_trig(jt, v, S, C, j)
        (p00, p01, p02, p03, p10, p11, p12, p13, p20, p21, p22, p23, ox, oy, oz, zx, zy, zz) = step(
            p00, p01, p02, p03, p10, p11, p12, p13, p20, p21, p22, p23, jt, v, s, c, geo[k]
        )
        if jt != FIXED:
            J[0, j], J[1, j], J[2, j] = ox, oy, oz
            J[3, j], J[4, j], J[5, j] = zx, zy, zz
    for k in range(ints.shape[0]):
        jt = ints[k, 1]
        if jt == FIXED:
            continue
        j = ints[k, 2]
        zx, zy, zz = J[3, j], J[4, j], J[5, j]
        if jt == PRISMATIC:
            J[0, j], J[1, j], J[2, j] = zx, zy, zz
            J[3, j], J[4, j], J[5, j] = 0.0, 0.0, 0.0
        else:
            dx, dy, dz = p03 - J[0, j], p13 - J[1, j], p23 - J[2, j]
            J[0, j] = zy * dz - zz * dy
            J[1, j] = zz * dx - zx * dz
            J[2, j] = zx * dy - zy * dx
    if T.shape[0] == 4:
        store(T, p00, p01, p02, p03, p10, p11, p12, p13, p20, p21, p22, p23)


@njit(cache=True)
def jacobian_path(ints, geo, q, T, J):
    """Tip frame into ``T`` (4, 4) and Jacobian into ``J`` (6, ncols). False if ``q`` is not finite."""
    if not finite(q):
        return False
    S, C = row_trig(q)
    jacobian_path_into(ints, geo, q, S, C, T, J)
    return True


@njit(cache=True)
def jacobian_only(ints, geo, q, J):
    """Jacobian into ``J`` (6, ncols), without the tip frame. False if ``q`` is not finite."""
    if not finite(q):
        return False
    S, C = row_trig(q)
    jacobian_path_into(ints, geo, q, S, C, J[:0, :0], J)
    return True


@njit(cache=True, parallel=True)
def jacobian_path_batch(ints, geo, Q, T, J):
    """:func:`jacobian_path` over ``Q`` (B, n) into ``T`` (B, 4, 4) and ``J`` (B, 6, ncols)."""
    S = np.empty_like(Q)
    C = np.empty_like(Q)
    if not batch_trig(Q, S, C):
        return False
    for b in prange(Q.shape[0]):
        jacobian_path_into(ints, geo, Q[b], S[b], C[b], T[b], J[b])
    return True
