"""Numba kernels for the per-step work of the whole-body solver (each a few microseconds of Python saved).

- :func:`to_velocity_inplace`: a Jacobian over ``q``'s coordinates -> over the mixed velocity
  (columns 3:6 times ``inv(E(yaw, pitch))``, see :mod:`.base`).
- :func:`frame_residual`: a frame task's residual ``(p - p*, log(R R*^T))`` and its Jacobian
  (rotation rows times the inverse left Jacobian of SO(3)).
- :func:`accumulate`, :func:`accumulate_diagonal`: ``H += J^T W J``, ``f += J^T W (k r)`` for the
  QP of one step (only the lower triangle is summed, then mirrored by :func:`symmetrize`).
- :func:`integrate_floating`: :func:`.base.integrate` for a floating base.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def to_velocity_inplace(J, yaw, pitch):
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    t = sp / cp
    M = np.array([[cy * t, sy * t, 1.0], [-sy, cy, 0.0], [cy / cp, sy / cp, 0.0]])
    for i in range(J.shape[0]):
        a, b, c = J[i, 3], J[i, 4], J[i, 5]
        J[i, 3] = a * M[0, 0] + b * M[1, 0] + c * M[2, 0]
        J[i, 4] = a * M[0, 1] + b * M[1, 1] + c * M[2, 1]
        J[i, 5] = a * M[0, 2] + b * M[1, 2] + c * M[2, 2]


@njit(cache=True)
def _log(R, out):
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    th = math.acos(min(1.0, max(-1.0, c)))
    w0, w1, w2 = R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]
    if th < 1e-6:
        out[0], out[1], out[2] = 0.5 * w0, 0.5 * w1, 0.5 * w2
        return False
    if th > math.pi - 1e-6:
        return True  # near pi: the caller takes the careful path
    s = th / (2.0 * math.sin(th))
    out[0], out[1], out[2] = s * w0, s * w1, s * w2
    return False


@njit(cache=True)
def frame_residual(J, T, target, Jout, rout):
    """``Jout`` (6, n), ``rout`` (6,) of a frame task; False when the rotation error is near pi."""
    R = np.empty((3, 3))
    for i in range(3):
        rout[i] = T[i, 3] - target[i, 3]
        for j in range(3):
            R[i, j] = T[i, 0] * target[j, 0] + T[i, 1] * target[j, 1] + T[i, 2] * target[j, 2]
    phi = rout[3:]
    if _log(R, phi):
        return False
    x, y, z = phi[0], phi[1], phi[2]
    th2 = x * x + y * y + z * z
    if th2 < 1e-12:
        a = 1.0 / 12.0
    else:
        th = math.sqrt(th2)
        a = 1.0 / th2 - (1.0 + math.cos(th)) / (2.0 * th * math.sin(th))
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    L = a * (K @ K) - 0.5 * K
    for i in range(3):
        L[i, i] += 1.0
    n = J.shape[1]
    for k in range(n):
        Jout[0, k], Jout[1, k], Jout[2, k] = J[0, k], J[1, k], J[2, k]
        a0, a1, a2 = J[3, k], J[4, k], J[5, k]
        for i in range(3):
            Jout[3 + i, k] = L[i, 0] * a0 + L[i, 1] * a1 + L[i, 2] * a2
    return True


@njit(cache=True)
def accumulate(H, f, J, r, w, k):
    """``H[lower] += J^T diag(w) J``, ``f += J^T diag(w) (k r)``; rows with w == 0 skipped."""
    m, n = J.shape
    for i in range(m):
        wi = w[i]
        if wi == 0.0:
            continue
        kr = wi * k * r[i]
        for a in range(n):
            ja = J[i, a]
            if ja == 0.0:
                continue
            f[a] += ja * kr
            wj = wi * ja
            for b in range(a + 1):
                H[a, b] += wj * J[i, b]


@njit(cache=True)
def accumulate_diagonal(H, f, cols, r, w, k):
    """The same for rows that each select one column ``cols[i]`` (posture, joint targets)."""
    for i in range(len(cols)):
        c = cols[i]
        H[c, c] += w[i]
        f[c] += w[i] * k * r[i]


@njit(cache=True)
def symmetrize(H, damping):
    n = H.shape[0]
    for a in range(n):
        H[a, a] += damping
        for b in range(a):
            H[b, a] = H[a, b]


@njit(cache=True)
def integrate_floating(q, v, dt, out):
    for i in range(len(q)):
        out[i] = q[i] + v[i] * dt
    wx, wy, wz = v[3] * dt, v[4] * dt, v[5] * dt
    th = math.sqrt(wx * wx + wy * wy + wz * wz)
    K = np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])
    if th < 1e-8:
        E = np.eye(3) + K + 0.5 * (K @ K)
    else:
        E = np.eye(3) + (math.sin(th) / th) * K + ((1.0 - math.cos(th)) / (th * th)) * (K @ K)
    yaw, pitch, roll = q[3], q[4], q[5]
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    R0 = np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )
    R = E @ R0
    ny = math.atan2(R[1, 0], R[0, 0])
    npitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    nr = math.atan2(R[2, 1], R[2, 2])
    two_pi = 2.0 * math.pi
    out[3] = ny + two_pi * round((yaw - ny) / two_pi)
    out[4] = npitch
    out[5] = nr + two_pi * round((roll - nr) / two_pi)


@njit(cache=True)
def _clamp01(x):
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


@njit(cache=True)
def capsule_distances(P1, Q1, r1, P2, Q2, r2, d, X1, X2, U):
    """Per pair k: segments P1[k]-Q1[k] and P2[k]-Q2[k] (world), radii; writes the surface distance ``d[k]``,
    the surface points ``X1[k]``, ``X2[k]`` and the unit vector ``U[k]`` between the axes (Ericson's algorithm)."""
    eps = 1e-14
    for k in range(P1.shape[0]):
        d1 = Q1[k] - P1[k]
        d2 = Q2[k] - P2[k]
        rr = P1[k] - P2[k]
        a = d1 @ d1
        e = d2 @ d2
        f = d2 @ rr
        if a <= eps and e <= eps:
            s = 0.0
            t = 0.0
        elif a <= eps:
            s = 0.0
            t = _clamp01(f / e)
        else:
            c = d1 @ rr
            if e <= eps:
                t = 0.0
                s = _clamp01(-c / a)
            else:
                b = d1 @ d2
                den = a * e - b * b
                s = _clamp01((b * f - c * e) / den) if den > eps else 0.0
                t = (b * s + f) / e
                if t < 0.0:
                    t = 0.0
                    s = _clamp01(-c / a)
                elif t > 1.0:
                    t = 1.0
                    s = _clamp01((b - c) / a)
        c1 = P1[k] + s * d1
        c2 = P2[k] + t * d2
        w = c2 - c1
        dist = math.sqrt(w @ w)
        if dist > 1e-12:
            u = w / dist
        else:
            u = np.array([0.0, 0.0, 1.0])
        d[k] = dist - r1[k] - r2[k]
        X1[k] = c1 + r1[k] * u
        X2[k] = c2 - r2[k] * u
        U[k] = u


@njit(cache=True)
def hull_indices(P):
    """Andrew's monotone chain over ``P`` (n, 2) sorted by x then y: the hull's indices, counter-clockwise."""
    n = P.shape[0]
    out = np.empty(2 * n, dtype=np.int64)
    k = 0
    for i in range(n):
        while k >= 2:
            o, a = out[k - 2], out[k - 1]
            cr = (P[a, 0] - P[o, 0]) * (P[i, 1] - P[o, 1]) - (P[a, 1] - P[o, 1]) * (P[i, 0] - P[o, 0])
            if cr > 1e-15:
                break
            k -= 1
        out[k] = i
        k += 1
    lower = k + 1
    for i in range(n - 2, -1, -1):
        while k >= lower:
            o, a = out[k - 2], out[k - 1]
            cr = (P[a, 0] - P[o, 0]) * (P[i, 1] - P[o, 1]) - (P[a, 1] - P[o, 1]) * (P[i, 0] - P[o, 0])
            if cr > 1e-15:
                break
            k -= 1
        out[k] = i
        k += 1
    return out[: k - 1]
