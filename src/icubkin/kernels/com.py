"""Centre-of-mass kernels: the CoM of a tree's bodies and its Jacobian, one configuration or a batch.

Inputs are a model's ``ints``/``geo`` (see :mod:`icubkin.model.compiled`) and ``inertia``
(m + 1, 4): per segment (mass [kg], centre of mass in the segment's tip frame [m]), then the base
body's (mass, centre of mass in the base frame). The caller guarantees a positive total mass.

One forward pass (the FK of every segment, as :func:`icubkin.kernels.fk.fk_all_into`) puts each
body's first moment ``m_i c_i`` in the base frame; the CoM is their sum over the total mass. For
the Jacobian a backward pass sums, per segment ``k``, the mass ``M_k`` and first moment ``h_k`` of
the subtree it moves; column ``j`` of the joint of segment ``k`` is then
``z_k x (h_k - M_k o_k) / M`` for a revolute joint (axis ``z_k`` through ``o_k``, base frame) and
``z_k M_k / M`` for a prismatic one: O(m) per configuration, as pinocchio's
``jacobianCenterOfMass``. Columns of joints the model does not move stay zero.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ._step import FIXED, PRISMATIC, step
from .fk import batch_trig, finite, joint_trig, row_trig

# scratch per segment: frame (12: three rows of the 4x4), subtree mass, first moment (3), joint origin (3), axis (3)
_NS = 22


@njit(cache=True, inline="always")
def com_into(ints, geo, inertia, q, S, C, W, c, J):
    """CoM into ``c`` (3,) and, when ``J`` has columns, its Jacobian into ``J`` (3, ncols).

    ``W`` (m, 22) is scratch; ``S``/``C`` hold sin/cos of ``q`` or are empty.
    """
    m = ints.shape[0]
    total = inertia[m, 0]
    hx = total * inertia[m, 1]
    hy = total * inertia[m, 2]
    hz = total * inertia[m, 3]
    for k in range(m):
        total += inertia[k, 0]
    for k in range(m):
        par = ints[k, 0]
        jt = ints[k, 1]
        j = ints[k, 2]
        v = q[j] if jt != FIXED else 0.0
        s, co = joint_trig(jt, v, S, C, j)
        if par < 0:
            f = step(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, jt, v, s, co, geo[k])
        else:
            P = W[par]
            f = step(P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], P[8], P[9], P[10], P[11], jt, v, s, co, geo[k])
        w = W[k]
        w[0], w[1], w[2], w[3], w[4], w[5] = f[0], f[1], f[2], f[3], f[4], f[5]
        w[6], w[7], w[8], w[9], w[10], w[11] = f[6], f[7], f[8], f[9], f[10], f[11]
        mk = inertia[k, 0]
        bx, by, bz = inertia[k, 1], inertia[k, 2], inertia[k, 3]
        px = mk * (f[0] * bx + f[1] * by + f[2] * bz + f[3])
        py = mk * (f[4] * bx + f[5] * by + f[6] * bz + f[7])
        pz = mk * (f[8] * bx + f[9] * by + f[10] * bz + f[11])
        hx += px
        hy += py
        hz += pz
        w[12], w[13], w[14], w[15] = mk, px, py, pz
        w[16], w[17], w[18], w[19], w[20], w[21] = f[12], f[13], f[14], f[15], f[16], f[17]
    inv = 1.0 / total
    c[0], c[1], c[2] = hx * inv, hy * inv, hz * inv
    n = J.shape[1]
    if n == 0:
        return
    moving = 0
    for k in range(m):
        moving += ints[k, 1] != FIXED
    if moving != n:  # columns of joints this model does not move stay zero
        J[:, :] = 0.0
    for k in range(m - 1, -1, -1):  # children come after parents: each subtree is complete when reached
        par = ints[k, 0]
        w = W[k]
        if par >= 0:
            p = W[par]
            p[12] += w[12]
            p[13] += w[13]
            p[14] += w[14]
            p[15] += w[15]
        jt = ints[k, 1]
        if jt == FIXED:
            continue
        j = ints[k, 2]
        zx, zy, zz = w[19], w[20], w[21]
        if jt == PRISMATIC:
            M = w[12] * inv
            J[0, j], J[1, j], J[2, j] = zx * M, zy * M, zz * M
        else:
            dx = (w[13] - w[12] * w[16]) * inv
            dy = (w[14] - w[12] * w[17]) * inv
            dz = (w[15] - w[12] * w[18]) * inv
            J[0, j] = zy * dz - zz * dy
            J[1, j] = zz * dx - zx * dz
            J[2, j] = zx * dy - zy * dx


@njit(cache=True)
def com(ints, geo, inertia, q, c):
    """CoM (3,) of one configuration into ``c``, in the base frame. False if ``q`` is not finite."""
    if not finite(q):
        return False
    S, C = row_trig(q)
    W = np.empty((ints.shape[0], _NS))
    com_into(ints, geo, inertia, q, S, C, W, c, np.empty((3, 0)))
    return True


@njit(cache=True)
def com_jacobian(ints, geo, inertia, q, c, J):
    """CoM into ``c`` (3,) and its Jacobian into ``J`` (3, ncols), base frame. False if ``q`` is not finite."""
    if not finite(q):
        return False
    S, C = row_trig(q)
    W = np.empty((ints.shape[0], _NS))
    com_into(ints, geo, inertia, q, S, C, W, c, J)
    return True


@njit(cache=True)
def com_jacobian_only(ints, geo, inertia, q, J):
    """The CoM Jacobian into ``J`` (3, ncols) without returning the CoM (one argument fewer to unbox)."""
    if not finite(q):
        return False
    S, C = row_trig(q)
    W = np.empty((ints.shape[0], _NS))
    com_into(ints, geo, inertia, q, S, C, W, np.empty(3), J)
    return True


@njit(cache=True, parallel=True)
def com_batch(ints, geo, inertia, Q, c, J):
    """:func:`com_jacobian` over ``Q`` (B, n) into ``c`` (B, 3) and ``J`` (B, 3, ncols), in parallel.

    ``J`` of shape (B, 3, 0) computes the CoM only. False if ``Q`` is not finite.
    """
    S = np.empty_like(Q)
    C = np.empty_like(Q)
    if not batch_trig(Q, S, C):
        return False
    m = ints.shape[0]
    for b in prange(Q.shape[0]):
        W = np.empty((m, _NS))
        com_into(ints, geo, inertia, Q[b], S[b], C[b], W, c[b], J[b])
    return True
