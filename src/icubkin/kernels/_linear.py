"""Projection onto the joint box intersected with linear inequalities, for the default IK kernel.

The feasible set is ``{q : lower <= q <= upper} ∩ {q : cl_i <= A_i q <= cu_i, i < c}`` with only the
free joints (``s != 0``) allowed to move: frozen joints keep their value, so each row acts through
its free columns ``A_i,f``. :func:`project` computes the Euclidean projection of q onto that set
by Dykstra's alternating projections (Boyle and Dykstra 1986): the sets are the c slabs and the
box, each slab's projection moves q along ``A_i,f`` (so its Dykstra correction is one scalar per
row) and the box's is a clip (its correction is a vector). The box is projected last in each sweep,
so the answer is always within the limits; the sweeps stop when every row holds to ``_TOL`` or
after ``_SWEEPS`` sweeps (convergence is linear; iKin's seven rows over five joints need a few).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["project", "violation", "scratch_size"]

_SWEEPS = 200
_TOL = 1e-12  # [rad]: the rows' residual violation at which the sweeps stop (success asks 1e-9)


@njit(cache=True)
def scratch_size(n, c):
    """Floats :func:`project` needs for n joints and c rows (0 without rows: nothing to project)."""
    return 0 if c == 0 else c + 2 * n


@njit(cache=True, inline="always")
def violation(CA, cl, cu, q):
    """The largest violation of ``cl <= CA q <= cu`` at q (0 when all rows hold; in the rows' units)."""
    worst = 0.0
    for i in range(CA.shape[0]):
        v = 0.0
        for j in range(q.shape[0]):
            v += CA[i, j] * q[j]
        worst = max(worst, cl[i] - v, v - cu[i])
    return worst


@njit(cache=True)
def project(CA, cl, cu, s, lower, upper, q, scratch):
    """Move q (n,) in place to (nearly) the nearest point of the feasible set; returns the residual violation.

    ``CA`` (c, n), ``cl``/``cu`` (c,) the rows and their bounds (``±inf`` for a one-sided row),
    ``s`` (n,) the joint weights (0 = frozen: not moved), ``lower``/``upper`` (n,) the limits.
    ``scratch``: at least :func:`scratch_size` floats. A row with no free column cannot be
    repaired and is left as it is (the residual says so).
    """
    c = CA.shape[0]
    n = q.shape[0]
    if c == 0:
        return 0.0
    t = scratch[0:c]  # each slab's Dykstra correction, as a multiple of its free row
    pb = scratch[c : c + n]  # the box's correction
    y = scratch[c + n : c + 2 * n]
    for i in range(c):
        t[i] = 0.0
    for j in range(n):
        pb[j] = 0.0
    worst = violation(CA, cl, cu, q)
    inside = True
    for j in range(n):
        if s[j] != 0.0 and (q[j] < lower[j] or q[j] > upper[j]):
            inside = False
    if worst <= _TOL and inside:
        return worst
    for _ in range(_SWEEPS):
        for i in range(c):
            # y = q + t_i a_f; q <- P_slab(y); t_i <- (y - q) / a_f
            v = 0.0
            nn = 0.0
            for j in range(n):
                if s[j] != 0.0:
                    a = CA[i, j]
                    q[j] += t[i] * a
                    nn += a * a
                v += CA[i, j] * q[j]
            if nn == 0.0:
                t[i] = 0.0
                continue
            shift = 0.0
            if v > cu[i]:
                shift = (v - cu[i]) / nn
            elif v < cl[i]:
                shift = (v - cl[i]) / nn
            for j in range(n):
                if s[j] != 0.0:
                    q[j] -= shift * CA[i, j]
            t[i] = shift
        for j in range(n):
            if s[j] != 0.0:
                y[j] = q[j] + pb[j]
                q[j] = min(upper[j], max(lower[j], y[j]))
                pb[j] = y[j] - q[j]
        worst = violation(CA, cl, cu, q)
        if worst <= _TOL:
            break
    return worst if math.isfinite(worst) else np.inf
