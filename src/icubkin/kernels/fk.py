"""Forward kinematics kernels: the tip of a serial path, and every segment of a tree."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ._step import all_finite, set_identity, step


@njit(cache=True)
def fk_path(ints, geo, q, out):
    """Tip frame of a serial path, in the path's base frame, into ``out`` (4, 4).

    ``q`` (n,) is indexed by ``ints[:, 2]``. Returns False (out untouched) if ``q``
    holds a non-finite value.
    """
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return False
    set_identity(out)
    for k in range(ints.shape[0]):
        jt = ints[k, 1]
        v = q[ints[k, 2]] if jt != 0 else 0.0
        step(out, out, jt, v, geo[k])
    return True


@njit(cache=True, parallel=True)
def fk_path_batch(ints, geo, Q, out):
    """:func:`fk_path` over ``Q`` (B, n) into ``out`` (B, 4, 4), in parallel."""
    if not all_finite(Q):
        return False
    for b in prange(Q.shape[0]):
        fk_path(ints, geo, Q[b], out[b])
    return True


@njit(cache=True)
def fk_all(ints, geo, q, out):
    """Every segment's tip frame, in the tree's base frame, into ``out`` (m, 4, 4).

    Segments are in topological order; ``ints[k, 0]`` is the parent's index or -1
    for the base. Returns False if ``q`` holds a non-finite value.
    """
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return False
    base = np.empty((4, 4))
    set_identity(base)
    for k in range(ints.shape[0]):
        par = ints[k, 0]
        jt = ints[k, 1]
        v = q[ints[k, 2]] if jt != 0 else 0.0
        if par < 0:
            step(base, out[k], jt, v, geo[k])
        else:
            step(out[par], out[k], jt, v, geo[k])
    return True


@njit(cache=True, parallel=True)
def fk_all_batch(ints, geo, Q, out):
    """:func:`fk_all` over ``Q`` (B, n) into ``out`` (B, m, 4, 4), in parallel."""
    if not all_finite(Q):
        return False
    for b in prange(Q.shape[0]):
        fk_all(ints, geo, Q[b], out[b])
    return True
