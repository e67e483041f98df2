"""Geometric Jacobian kernels (KDL's ``ChainJntToJacSolver``).

Column j of ``J`` (6, ncols) is the twist of the tip per unit of ``q[j]``:
rows (vx, vy, vz, wx, wy, wz), reference point at the tip, expressed in the
path's base frame. Joints sharing a q index add up (coupled joints).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ._step import REVOLUTE, all_finite, set_identity, step


@njit(cache=True)
def jacobian_path(ints, geo, q, T, J):
    """Tip frame into ``T`` (4, 4) and Jacobian into ``J`` (6, ncols). False if ``q`` is not finite."""
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return False
    m = ints.shape[0]
    axes = np.empty((m, 6))
    set_identity(T)
    for k in range(m):
        jt = ints[k, 1]
        v = q[ints[k, 2]] if jt != 0 else 0.0
        ox, oy, oz, zx, zy, zz = step(T, T, jt, v, geo[k])
        axes[k, 0], axes[k, 1], axes[k, 2] = ox, oy, oz
        axes[k, 3], axes[k, 4], axes[k, 5] = zx, zy, zz
    J[:, :] = 0.0
    tx, ty, tz = T[0, 3], T[1, 3], T[2, 3]
    for k in range(m):
        jt = ints[k, 1]
        if jt == 0:
            continue
        c = ints[k, 2]
        zx, zy, zz = axes[k, 3], axes[k, 4], axes[k, 5]
        if jt == REVOLUTE:
            dx, dy, dz = tx - axes[k, 0], ty - axes[k, 1], tz - axes[k, 2]
            J[0, c] += zy * dz - zz * dy
            J[1, c] += zz * dx - zx * dz
            J[2, c] += zx * dy - zy * dx
            J[3, c] += zx
            J[4, c] += zy
            J[5, c] += zz
        else:
            J[0, c] += zx
            J[1, c] += zy
            J[2, c] += zz
    return True


@njit(cache=True, parallel=True)
def jacobian_path_batch(ints, geo, Q, T, J):
    """:func:`jacobian_path` over ``Q`` (B, n) into ``T`` (B, 4, 4) and ``J`` (B, 6, ncols)."""
    if not all_finite(Q):
        return False
    for b in prange(Q.shape[0]):
        jacobian_path(ints, geo, Q[b], T[b], J[b])
    return True
