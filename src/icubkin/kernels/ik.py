"""The default inverse position kinematics kernel: box-constrained Levenberg-Marquardt with restarts.

One problem = one or several tips (serial paths into one q vector, stacked as
in the seed's section 4.2), each with a 4x4 target and six task weights, and
a joint weight ``s`` per joint (0 freezes a joint; see :mod:`icubkin.ik.weights`). Each iteration
minimises ``sum_t |W_t e_t|^2`` (``W_t`` the tip's six task weights) with ``e_t = (p*_t - p_t, log(R*_t R_t^T))`` (the
twist to the target, in the base frame), by the damped step

    (J^T W J + lambda I) dz = J^T W e,   dq = s * dz,   q <- clip(q + dq, lower, upper)

with ``lambda = mu (E + w_bar)`` (Sugihara's damping, E = half the weighted
squared error) and ``mu`` adapted by accepting or rejecting steps. Joints at
a limit whose step points outward are held for that step (an active set), so
the solver slides along the limits instead of stalling against them, which is
what KDL's NR_JL clamping does. When an attempt stops making progress, the
solver restarts from a random configuration within the limits (a seeded
splitmix64 stream per problem, so results do not depend on batching or threads).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .jacobian import jacobian_path

CONVERGED, MAX_ITERATIONS, STALLED = 0, 1, 2


@njit(cache=True, inline="always")
def _splitmix(state):
    state = (state + np.uint64(0x9E3779B97F4A7C15)) & np.uint64(0xFFFFFFFFFFFFFFFF)
    z = state
    z = ((z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)) & np.uint64(0xFFFFFFFFFFFFFFFF)
    z = ((z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)) & np.uint64(0xFFFFFFFFFFFFFFFF)
    z = z ^ (z >> np.uint64(31))
    return state, (z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def rotation_error(R, Rt, out):
    """Rotation vector of ``Rt @ R^T`` (base frame) into ``out[0:3]``; returns its angle [rad]."""
    e00 = Rt[0, 0] * R[0, 0] + Rt[0, 1] * R[0, 1] + Rt[0, 2] * R[0, 2]
    e01 = Rt[0, 0] * R[1, 0] + Rt[0, 1] * R[1, 1] + Rt[0, 2] * R[1, 2]
    e02 = Rt[0, 0] * R[2, 0] + Rt[0, 1] * R[2, 1] + Rt[0, 2] * R[2, 2]
    e10 = Rt[1, 0] * R[0, 0] + Rt[1, 1] * R[0, 1] + Rt[1, 2] * R[0, 2]
    e11 = Rt[1, 0] * R[1, 0] + Rt[1, 1] * R[1, 1] + Rt[1, 2] * R[1, 2]
    e12 = Rt[1, 0] * R[2, 0] + Rt[1, 1] * R[2, 1] + Rt[1, 2] * R[2, 2]
    e20 = Rt[2, 0] * R[0, 0] + Rt[2, 1] * R[0, 1] + Rt[2, 2] * R[0, 2]
    e21 = Rt[2, 0] * R[1, 0] + Rt[2, 1] * R[1, 1] + Rt[2, 2] * R[1, 2]
    e22 = Rt[2, 0] * R[2, 0] + Rt[2, 1] * R[2, 1] + Rt[2, 2] * R[2, 2]
    sx, sy, sz = e21 - e12, e02 - e20, e10 - e01
    c = 0.5 * (e00 + e11 + e22 - 1.0)
    c = min(1.0, max(-1.0, c))
    s = 0.5 * math.sqrt(sx * sx + sy * sy + sz * sz)
    angle = math.atan2(s, c)
    if angle < 1e-6:
        k = 0.5 * (1.0 + angle * angle / 6.0)
        out[0], out[1], out[2] = k * sx, k * sy, k * sz
    elif angle < math.pi - 1e-5:
        k = angle / (2.0 * s)
        out[0], out[1], out[2] = k * sx, k * sy, k * sz
    else:
        # near pi the skew part vanishes: the axis is the dominant column of (E + E^T)/2 - c I
        d0, d1, d2 = e00 - c, e11 - c, e22 - c
        if d0 >= d1 and d0 >= d2:
            ax, ay, az = d0, 0.5 * (e01 + e10), 0.5 * (e02 + e20)
        elif d1 >= d2:
            ax, ay, az = 0.5 * (e01 + e10), d1, 0.5 * (e12 + e21)
        else:
            ax, ay, az = 0.5 * (e02 + e20), 0.5 * (e12 + e21), d2
        n = math.sqrt(ax * ax + ay * ay + az * az)
        sign = 1.0 if ax * sx + ay * sy + az * sz >= 0.0 else -1.0
        out[0], out[1], out[2] = sign * angle * ax / n, sign * angle * ay / n, sign * angle * az / n
    return angle


@njit(cache=True)
def _evaluate(ints, geo, starts, targets, tw, q, T, Jt, J, e, errs):
    """Stacked weighted residual ``e`` (6k,) and Jacobian ``J`` (6k, n); per-tip errors into ``errs`` (k, 2).

    Returns half the weighted squared error.
    """
    k = starts.shape[0] - 1
    n = q.shape[0]
    E = 0.0
    for t in range(k):
        a, b = starts[t], starts[t + 1]
        jacobian_path(ints[a:b], geo[a:b], q, T, Jt)
        r = 6 * t
        dx = targets[t, 0, 3] - T[0, 3]
        dy = targets[t, 1, 3] - T[1, 3]
        dz = targets[t, 2, 3] - T[2, 3]
        e[r], e[r + 1], e[r + 2] = dx, dy, dz
        angle = rotation_error(T[:3, :3], targets[t, :3, :3], e[r + 3 : r + 6])
        # errors on the weighted axes only (a zero weight means "do not care")
        pe = 0.0
        re = 0.0
        for i in range(3):
            if tw[t, i] > 0.0:
                pe += e[r + i] * e[r + i]
            if tw[t, 3 + i] > 0.0:
                re += e[r + 3 + i] * e[r + 3 + i]
        errs[t, 0] = math.sqrt(pe)
        errs[t, 1] = math.sqrt(re)
        for i in range(6):
            w = tw[t, i]  # a task weight multiplies its error component (KDL's W_x)
            e[r + i] *= w
            E += 0.5 * e[r + i] * e[r + i]
            for j in range(n):
                J[r + i, j] = w * Jt[i, j]
        _ = angle
    return E


@njit(cache=True)
def _converged(errs, tol_p, tol_r):
    for t in range(errs.shape[0]):
        if errs[t, 0] > tol_p or errs[t, 1] > tol_r:
            return False
    return True


@njit(cache=True)
def _damped_step(J, e, s, held, lam, A, g, L, dz):
    """Solve (Js^T Js + lam I) dz = Js^T e, Js = J diag(s) without held columns; dz[held] = 0."""
    m, n = J.shape
    for i in range(n):
        for j in range(i + 1):
            v = 0.0
            if held[i] == 0.0 and held[j] == 0.0:
                for r in range(m):
                    v += J[r, i] * J[r, j]
                v *= s[i] * s[j]
            A[i, j] = v
        gi = 0.0
        if held[i] == 0.0:
            for r in range(m):
                gi += J[r, i] * e[r]
            gi *= s[i]
        g[i] = gi
    for i in range(n):
        A[i, i] += lam
    # Cholesky A = L L^T (A is SPD: lam > 0)
    for j in range(n):
        d = A[j, j]
        for p in range(j):
            d -= L[j, p] * L[j, p]
        d = math.sqrt(max(d, 1e-300))
        L[j, j] = d
        for i in range(j + 1, n):
            v = A[i, j]
            for p in range(j):
                v -= L[i, p] * L[j, p]
            L[i, j] = v / d
    for i in range(n):
        v = g[i]
        for p in range(i):
            v -= L[i, p] * dz[p]
        dz[i] = v / L[i, i]
    for i in range(n - 1, -1, -1):
        v = dz[i]
        for p in range(i + 1, n):
            v -= L[p, i] * dz[p]
        dz[i] = v / L[i, i]
    for i in range(n):
        dz[i] = 0.0 if held[i] != 0.0 else dz[i] * s[i]


@njit(cache=True)
def work_size(n, k):
    """Length of the float64 scratch vector :func:`solve_one` needs for n joints and k tips."""
    m = 6 * k
    return 16 + 6 * n + 2 * m * n + 2 * m + 4 * k + 2 * n * n + 5 * n


@njit(cache=True)
def solve_one(
    ints,
    geo,
    starts,
    targets,
    tw,
    s,
    lower,
    upper,
    q0,
    tol_p,
    tol_r,
    max_iter,
    attempt_iter,
    seed,
    q_out,
    errs_out,
    work,
):
    """Solve one problem; ``q_out`` (n,) gets the best q, ``errs_out`` (k, 2) its errors.

    Returns (status, iterations). ``max_iter`` bounds the total over restarts;
    ``attempt_iter`` bounds one attempt before a restart. ``work`` is a float64 scratch vector of
    at least :func:`work_size` entries (the caller's, so a loop allocates nothing per call).
    """
    k = starts.shape[0] - 1
    n = q0.shape[0]
    m = 6 * k
    o = 0
    T = work[o : o + 16].reshape((4, 4))
    o += 16
    Jt = work[o : o + 6 * n].reshape((6, n))
    o += 6 * n
    J = work[o : o + m * n].reshape((m, n))
    o += m * n
    J2 = work[o : o + m * n].reshape((m, n))
    o += m * n
    e = work[o : o + m]
    o += m
    e2 = work[o : o + m]
    o += m
    errs = work[o : o + 2 * k].reshape((k, 2))
    o += 2 * k
    errs2 = work[o : o + 2 * k].reshape((k, 2))
    o += 2 * k
    A = work[o : o + n * n].reshape((n, n))
    o += n * n
    L = work[o : o + n * n].reshape((n, n))  # only its lower triangle is read, each entry after it is written
    o += n * n
    g = work[o : o + n]
    o += n
    dz = work[o : o + n]
    o += n
    held = work[o : o + n]  # 1.0 = held this step (a float vector: one scratch array for everything)
    o += n
    q = work[o : o + n]
    o += n
    qn = work[o : o + n]
    q[:] = q0
    if max_iter <= 0:  # no iteration: the answer is q0, with its true errors
        _evaluate(ints, geo, starts, targets, tw, q, T, Jt, J, e, errs)
        q_out[:] = q
        errs_out[:, :] = errs
        return (CONVERGED if _converged(errs, tol_p, tol_r) else MAX_ITERATIONS), 0
    state = np.uint64(seed)
    best_E = np.inf
    total = 0
    w_bar = 1e-6
    while total < max_iter:
        E = _evaluate(ints, geo, starts, targets, tw, q, T, Jt, J, e, errs)
        mu = 1.0
        attempt_best = E
        since_progress = 0
        it = 0
        while True:
            if E < best_E:
                best_E = E
                q_out[:] = q
                errs_out[:, :] = errs
            if _converged(errs, tol_p, tol_r):
                q_out[:] = q
                errs_out[:, :] = errs
                return CONVERGED, total
            if total >= max_iter or it >= attempt_iter or since_progress >= 12:
                break
            total += 1
            it += 1
            # gradient direction for the active set: hold joints at a limit that the step pushes out
            for i in range(n):
                held[i] = 1.0 if s[i] == 0.0 else 0.0
            lam = mu * (E + w_bar)
            _damped_step(J, e, s, held, lam, A, g, L, dz)
            any_held = False
            for i in range(n):
                if (q[i] <= lower[i] and dz[i] < 0.0) or (q[i] >= upper[i] and dz[i] > 0.0):
                    held[i] = 1.0
                    any_held = True
            if any_held:
                _damped_step(J, e, s, held, lam, A, g, L, dz)
            for i in range(n):
                qn[i] = min(upper[i], max(lower[i], q[i] + dz[i]))
            E2 = _evaluate(ints, geo, starts, targets, tw, qn, T, Jt, J2, e2, errs2)
            if E2 < E:
                q[:] = qn
                J[:, :] = J2
                e[:] = e2
                errs[:, :] = errs2
                E = E2
                mu = max(mu * 0.3, 1e-5)
            else:
                mu = mu * 5.0
                if mu > 1e10:
                    break
            if E < attempt_best * (1.0 - 1e-3):
                attempt_best = E
                since_progress = 0
            else:
                since_progress += 1
        # restart from a random configuration within the limits (frozen and unbounded joints keep q0)
        for i in range(n):
            if s[i] != 0.0 and math.isfinite(lower[i]) and math.isfinite(upper[i]):
                state, u = _splitmix(state)
                q[i] = lower[i] + (upper[i] - lower[i]) * u
            else:
                q[i] = q0[i]
    return (MAX_ITERATIONS if total >= max_iter else STALLED), total


@njit(cache=True, parallel=True)
def solve_batch(
    ints,
    geo,
    starts,
    targets,
    tw,
    s,
    lower,
    upper,
    Q0,
    tol_p,
    tol_r,
    max_iter,
    attempt_iter,
    seeds,
    Q_out,
    errs_out,
    status,
    iters,
):
    """:func:`solve_one` over a batch: targets (B, k, 4, 4), Q0 (B, n), seeds (B,)."""
    size = work_size(Q0.shape[1], starts.shape[0] - 1)
    for b in prange(targets.shape[0]):
        work = np.empty(size)
        st, it = solve_one(
            ints,
            geo,
            starts,
            targets[b],
            tw,
            s,
            lower,
            upper,
            Q0[b],
            tol_p,
            tol_r,
            max_iter,
            attempt_iter,
            seeds[b],
            Q_out[b],
            errs_out[b],
            work,
        )
        status[b] = st
        iters[b] = it
