"""The singular value decomposition of a small matrix by one-sided Jacobi rotations (Hestenes).

Why by hand: the velocity IK decomposes one 6 x n weighted Jacobian per call (n = 7 or 10 on the
iCub's arms), and at that size the SVD is the whole cost. Measured on the 6 x 10 arm (this
machine, in a numba loop): numba's ``np.linalg.svd`` (LAPACK ``gesdd`` through scipy, with its
workspace queries, allocations and a bidiagonalisation sized for large matrices) takes 6.6 us;
Hestenes' rotations on the six rows in the textbook cyclic order 2.9 us; in the schedule below
1.2 us; on the 6 x 6 triangular factor of :func:`lq_rows` (rows sorted by length first: about 10%
fewer sweeps, and rows of 6 numbers) 0.9 us, the LQ included. One-sided Jacobi is also the more
accurate method: it finds small singular values to high *relative* accuracy (Demmel and Veselic,
SIAM J. Matrix Anal. Appl. 13, 1992); KDL's own ``svd_eigen_HH`` is a Householder bidiagonalisation.
The answers agree with numpy's to rounding (tests/test_velocity_kernels.py).

The method: rows ``a_p`` and ``a_r`` of ``A`` (k, m) are rotated in their own plane until every
pair is orthogonal to ``tol`` relative to their lengths; the rotations are accumulated in ``G``
(k, k), so that at the end ``A_final = G A``, i.e. ``A = G^T A_final = sum_p g_p |a_p| (a_p/|a_p|)^T``
with ``g_p`` the row p of ``G``: the row lengths are the singular values, the rows of ``G`` the left
singular vectors and the normalised rows of ``A_final`` the right ones (unsorted).

Why this schedule: a rotation is a chain of dependent operations (three dot products, two square
roots, a division, the update), about 100 cycles of latency, and in the cyclic order each rotation
waits for the previous one (they share a row). For six rows the 15 pairs form 5 rounds of 3
disjoint pairs (a round-robin tournament); the 3 rotations of a round are computed side by side in
the same loops, so the processor overlaps their latencies. The angle is Rutishauser's
``t = sign(zeta) / (|zeta| + sqrt(1 + zeta^2))``, ``zeta = (beta - alpha) / (2 gamma)``, written with
two square roots and two side-by-side divisions (``c = D / sqrt(2 r D)``, ``s = sign(d) 2 gamma /
sqrt(2 r D)`` with ``d = beta - alpha``, ``r = sqrt(d^2 + 4 gamma^2)``, ``D = |d| + r``: the same t, fewer
dependent steps). The squared row lengths are updated by each rotation (``alpha - t gamma``,
``beta + t gamma``) and recomputed once per sweep, and each dot product runs as two half sums.
A converged pair gets ``c = 1, s = 0``: the shared update leaves it bit for bit unchanged.
The rows must be scaled so that squares neither overflow nor underflow (the caller scales by a
power of two, which is exact). Flat arrays with offsets, so one scratch buffer holds everything.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

MAX_SWEEPS = 40  # quadratic convergence: 5-7 sweeps for the 6 x 10 arm; the cap bounds a pathological input
_F64_EPS = 2.220446049250313e-16
# fused multiply-adds allowed (one rounding instead of two; nothing else of fastmath: NaN and
# infinity keep their meaning, and no sum is reordered, so every caller gets the same bits)
_CONTRACT = {"contract"}
# the round-robin schedule of six rows: 5 rounds of 3 disjoint pairs, every pair once (a tuple, not an
# array: numba freezes a global tuple into the code, while a global array keeps parallel callers uncached)
ROUNDS = (0, 1, 2, 5, 3, 4, 0, 2, 1, 3, 4, 5, 0, 3, 2, 4, 1, 5, 0, 4, 3, 5, 1, 2, 0, 5, 1, 4, 2, 3)


@njit(cache=True, inline="always", fastmath=_CONTRACT)
def _angle(alpha, beta, gamma, tol2):
    """(c, s, rotated) of the rotation that makes two rows of squared lengths alpha, beta and dot gamma orthogonal."""
    if gamma * gamma <= tol2 * alpha * beta:  # orthogonal enough, or a zero row
        return 1.0, 0.0, False
    d = beta - alpha
    r = math.sqrt(d * d + 4.0 * gamma * gamma)
    D = abs(d) + r
    h = math.sqrt(2.0 * r * D)
    s = 2.0 * gamma / h  # the two divisions run side by side
    return D / h, (s if d >= 0.0 else -s), True


@njit(cache=True, inline="always", fastmath=_CONTRACT)
def _rotate(A, op, orr, m, c, s):
    for i in range(m):
        x = A[op + i]
        y = A[orr + i]
        A[op + i] = c * x - s * y
        A[orr + i] = s * x + c * y


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT)
def jacobi_rows(A, a0, k, m, G, g0):
    """Orthogonalise the k rows of ``A[a0 : a0 + k*m]`` (row-major k x m) in place; ``G[g0 : g0 + k*k]`` := rotations.

    Two rows count as orthogonal when ``|a_p . a_r| <= sqrt(m) eps |a_p| |a_r|`` (LAPACK ``dgesvj``'s
    threshold); a zero row stays zero. Returns the number of sweeps.
    """
    for i in range(k):
        for j in range(k):
            G[g0 + i * k + j] = 1.0 if i == j else 0.0
    tol = math.sqrt(m) * _F64_EPS
    tol2 = tol * tol
    if k == 6:
        if m == 6:  # the velocity IK's case: the row length as a constant (LLVM unrolls the loops)
            return _six_rows(A, a0, 6, G, g0, tol2)
        return _six_rows(A, a0, m, G, g0, tol2)
    for sweep in range(MAX_SWEEPS):  # fewer rows (a chain of fewer than six joints): the cyclic order
        rotated = False
        for p in range(k - 1):
            op = a0 + p * m
            for r in range(p + 1, k):
                orr = a0 + r * m
                alpha, beta, gamma = 0.0, 0.0, 0.0
                for i in range(m):
                    x = A[op + i]
                    y = A[orr + i]
                    alpha += x * x
                    beta += y * y
                    gamma += x * y
                c, s, turned = _angle(alpha, beta, gamma, tol2)
                if turned:
                    rotated = True
                    _rotate(A, op, orr, m, c, s)
                    _rotate(G, g0 + p * k, g0 + r * k, k, c, s)
        if not rotated:
            return sweep + 1
    return MAX_SWEEPS


@njit(cache=True, inline="always", fastmath=_CONTRACT)
def _six_rows(A, a0, m, G, g0, tol2):
    N = np.empty(6)  # squared row lengths: recomputed each sweep, updated by each rotation (Rutishauser)
    half = m // 2
    for sweep in range(MAX_SWEEPS):
        rotated = False
        for p in range(6):
            acc = 0.0
            for i in range(m):
                acc += A[a0 + p * m + i] * A[a0 + p * m + i]
            N[p] = acc
        for rnd in range(5):
            p1 = ROUNDS[6 * rnd + 0]
            r1 = ROUNDS[6 * rnd + 1]
            p2 = ROUNDS[6 * rnd + 2]
            r2 = ROUNDS[6 * rnd + 3]
            p3 = ROUNDS[6 * rnd + 4]
            r3 = ROUNDS[6 * rnd + 5]
            o1, q1 = a0 + p1 * m, a0 + r1 * m
            o2, q2 = a0 + p2 * m, a0 + r2 * m
            o3, q3 = a0 + p3 * m, a0 + r3 * m
            # three dot products, each in two halves: six independent chains of additions
            g1 = g2 = g3 = h1 = h2 = h3 = 0.0
            for i in range(half):
                g1 += A[o1 + i] * A[q1 + i]
                g2 += A[o2 + i] * A[q2 + i]
                g3 += A[o3 + i] * A[q3 + i]
                h1 += A[o1 + half + i] * A[q1 + half + i]
                h2 += A[o2 + half + i] * A[q2 + half + i]
                h3 += A[o3 + half + i] * A[q3 + half + i]
            if m & 1:
                g1 += A[o1 + m - 1] * A[q1 + m - 1]
                g2 += A[o2 + m - 1] * A[q2 + m - 1]
                g3 += A[o3 + m - 1] * A[q3 + m - 1]
            g1 += h1
            g2 += h2
            g3 += h3
            a1, b1, a2, b2, a3, b3 = N[p1], N[r1], N[p2], N[r2], N[p3], N[r3]
            c1, s1, t1 = _angle(a1, b1, g1, tol2)
            c2, s2, t2 = _angle(a2, b2, g2, tol2)
            c3, s3, t3 = _angle(a3, b3, g3, tol2)
            if not (t1 or t2 or t3):
                continue
            rotated = True
            if t1:  # |a_p|^2 - t gamma, |a_r|^2 + t gamma, t = s / c
                N[p1] = a1 - s1 / c1 * g1
                N[r1] = b1 + s1 / c1 * g1
            if t2:
                N[p2] = a2 - s2 / c2 * g2
                N[r2] = b2 + s2 / c2 * g2
            if t3:
                N[p3] = a3 - s3 / c3 * g3
                N[r3] = b3 + s3 / c3 * g3
            for i in range(m):
                x1 = A[o1 + i]
                y1 = A[q1 + i]
                x2 = A[o2 + i]
                y2 = A[q2 + i]
                x3 = A[o3 + i]
                y3 = A[q3 + i]
                A[o1 + i] = c1 * x1 - s1 * y1
                A[q1 + i] = s1 * x1 + c1 * y1
                A[o2 + i] = c2 * x2 - s2 * y2
                A[q2 + i] = s2 * x2 + c2 * y2
                A[o3 + i] = c3 * x3 - s3 * y3
                A[q3 + i] = s3 * x3 + c3 * y3
            _rotate(G, g0 + p1 * 6, g0 + r1 * 6, 6, c1, s1)
            _rotate(G, g0 + p2 * 6, g0 + r2 * 6, 6, c2, s2)
            _rotate(G, g0 + p3 * 6, g0 + r3 * 6, 6, c3, s3)
        if not rotated:
            return sweep + 1
    return MAX_SWEEPS


@njit(cache=True, inline="always", fastmath=_CONTRACT)
def lq_rows(A, a0, n, H, h0, beta, b0):
    """Householder LQ of the six rows ``A[a0 : a0 + 6n]`` (6 x n, n >= 6, row-major), in place.

    Afterwards ``A = [L 0]`` with ``L`` (6, 6) lower triangular, and the input was ``L Q^T`` with
    ``Q = H_0 H_1 ... H_5``, ``H_i = I - beta_i h_i h_i^T``: ``h_i`` is row i of ``H[h0 : h0 + 6n]``
    (read from column i on), ``beta_i = beta[b0 + i]`` (0: no reflection, ``H_i = I``).
    """
    for i in range(6):
        o = a0 + i * n
        hi = h0 + i * n
        ss = 0.0
        for j in range(i + 1, n):
            ss += A[o + j] * A[o + j]
        if ss == 0.0:  # the row is already zero beyond its diagonal
            beta[b0 + i] = 0.0
            continue
        x0 = A[o + i]
        norm = math.sqrt(x0 * x0 + ss)
        alpha = -norm if x0 >= 0.0 else norm
        v0 = x0 - alpha  # |x0| + norm: no cancellation
        H[hi + i] = v0
        for j in range(i + 1, n):
            H[hi + j] = A[o + j]
            A[o + j] = 0.0
        A[o + i] = alpha
        bt = 2.0 / (v0 * v0 + ss)
        beta[b0 + i] = bt
        for r in range(i + 1, 6):
            orow = a0 + r * n
            d = 0.0
            for j in range(i, n):
                d += A[orow + j] * H[hi + j]
            d *= bt
            for j in range(i, n):
                A[orow + j] -= d * H[hi + j]


@njit(cache=True, inline="always", fastmath=_CONTRACT)
def apply_q(H, h0, beta, b0, n, y, y0, transpose):
    """``y[y0 : y0 + n] := Q y`` (``transpose``: ``Q^T y``) for the ``Q`` of :func:`lq_rows`."""
    for step in range(6):
        i = step if transpose else 5 - step  # Q y = H_0 (H_1 (... H_5 y)); Q^T y = H_5 (... H_0 y)
        bt = beta[b0 + i]
        if bt == 0.0:
            continue
        hi = h0 + i * n
        d = 0.0
        for j in range(i, n):
            d += H[hi + j] * y[y0 + j]
        d *= bt
        for j in range(i, n):
            y[y0 + j] -= d * H[hi + j]
