"""Forward kinematics kernels: the tip of a serial path, and every segment of a tree.

Kernels write into arrays they are given (numba boxes a returned array more
slowly than numpy allocates one). A serial path carries its running frame as
scalars (registers); batch kernels first compute every sin and cos of the
batch in one vectorised pass.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ._step import FIXED, PRISMATIC, step, store
from ._trig import LARGE, sincos, sincos_small


@njit(cache=True, inline="always")
def joint_trig(jt, v, S, C, j):
    """(sin, cos) of joint value ``v``: from the precomputed rows ``S``, ``C`` when given.

    Both ways use the same :func:`sincos`, so a batch gives bit-identical results
    to one configuration at a time.
    """
    if jt == FIXED or jt == PRISMATIC:
        return 0.0, 1.0
    if S.shape[0] > 0:
        return S[j], C[j]
    return sincos(v)


@njit(cache=True)
def finite(q):
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return False
    return True


@njit(cache=True, inline="always")
def row_trig(q):
    """(S, C): sin and cos of every q, computed up front in one branch-free loop.

    Measured: a 10-joint FK takes 248 ns when each step calls sin/cos itself and
    about half that when the independent trig runs first, since the CPU then
    overlaps it instead of stalling the chain of frame products on it.
    """
    n = q.shape[0]
    SC = np.empty((2, n))
    for j in range(n):
        SC[0, j], SC[1, j] = sincos_small(q[j])
    for j in range(n):
        if not (abs(q[j]) < LARGE):
            SC[0, j], SC[1, j] = math.sin(q[j]), math.cos(q[j])
    return SC[0], SC[1]


@njit(cache=True, parallel=True)
def batch_trig(Q, S, C):
    """S, C = sin(Q), cos(Q), (B, n); returns False if Q holds a non-finite value."""
    B, n = Q.shape
    bad = 0
    for b in prange(B):
        for j in range(n):  # branch-free: numba vectorises this loop
            S[b, j], C[b, j] = sincos_small(Q[b, j])
        for j in range(n):
            x = Q[b, j]
            if not (abs(x) < LARGE):
                if not math.isfinite(x):
                    bad += 1
                S[b, j], C[b, j] = math.sin(x), math.cos(x)
    return bad == 0


@njit(cache=True, inline="always")
def fk_path_into(ints, geo, q, S, C, out):
    """Tip of a serial path into ``out`` (4, 4); ``S``/``C`` hold sin/cos of ``q`` or are empty."""
    p00, p01, p02, p03 = 1.0, 0.0, 0.0, 0.0
    p10, p11, p12, p13 = 0.0, 1.0, 0.0, 0.0
    p20, p21, p22, p23 = 0.0, 0.0, 1.0, 0.0
    for k in range(ints.shape[0]):
        jt = ints[k, 1]
        j = ints[k, 2]
        v = q[j] if jt != FIXED else 0.0
        s, c = joint_trig(jt, v, S, C, j)
        (p00, p01, p02, p03, p10, p11, p12, p13, p20, p21, p22, p23, _, _, _, _, _, _) = step(
            p00, p01, p02, p03, p10, p11, p12, p13, p20, p21, p22, p23, jt, v, s, c, geo[k]
        )
    store(out, p00, p01, p02, p03, p10, p11, p12, p13, p20, p21, p22, p23)


@njit(cache=True)
def fk_path(ints, geo, q, out):
    """Tip frame of a serial path, in its base frame, into ``out`` (4, 4). False if ``q`` is not finite."""
    if not finite(q):
        return False
    S, C = row_trig(q)
    fk_path_into(ints, geo, q, S, C, out)
    return True


@njit(cache=True, parallel=True)
def fk_path_batch(ints, geo, Q, out):
    """:func:`fk_path` over ``Q`` (B, n) into ``out`` (B, 4, 4), in parallel. False if Q is not finite."""
    S = np.empty_like(Q)
    C = np.empty_like(Q)
    if not batch_trig(Q, S, C):
        return False
    for b in prange(Q.shape[0]):
        fk_path_into(ints, geo, Q[b], S[b], C[b], out[b])
    return True


@njit(cache=True, inline="always")
def fk_all_into(ints, geo, q, S, C, out):
    for k in range(ints.shape[0]):
        par = ints[k, 0]
        jt = ints[k, 1]
        j = ints[k, 2]
        v = q[j] if jt != FIXED else 0.0
        s, c = joint_trig(jt, v, S, C, j)
        if par < 0:
            f = step(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, jt, v, s, c, geo[k])
        else:
            P = out[par]
            f = step(
                P[0, 0],
                P[0, 1],
                P[0, 2],
                P[0, 3],
                P[1, 0],
                P[1, 1],
                P[1, 2],
                P[1, 3],
                P[2, 0],
                P[2, 1],
                P[2, 2],
                P[2, 3],
                jt,
                v,
                s,
                c,
                geo[k],
            )
        store(out[k], f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8], f[9], f[10], f[11])


@njit(cache=True)
def fk_all(ints, geo, q, out):
    """Every segment's tip frame into ``out`` (m, 4, 4), in the tree's base frame. False if ``q`` is not finite.

    Segments are in topological order; ``ints[k, 0]`` is the parent's index or -1 for the base.
    """
    if not finite(q):
        return False
    S, C = row_trig(q)
    fk_all_into(ints, geo, q, S, C, out)
    return True


@njit(cache=True, parallel=True)
def fk_all_batch(ints, geo, Q, out):
    """:func:`fk_all` over ``Q`` (B, n) into ``out`` (B, m, 4, 4), in parallel."""
    S = np.empty_like(Q)
    C = np.empty_like(Q)
    if not batch_trig(Q, S, C):
        return False
    for b in prange(Q.shape[0]):
        fk_all_into(ints, geo, Q[b], S[b], C[b], out[b])
    return True
