"""The damped least-squares step of the IK kernel, solved in the smaller of the task and joint spaces.

With ``Js`` the weighted Jacobian ``J`` (m, n) times ``diag(s)`` restricted to the active columns
(the joints that may move this step, ``na`` of them), the Levenberg-Marquardt step is

    dz = (Js^T Js + lam I)^-1 Js^T e = Js^T (Js Js^T + lam I)^-1 e,    dq = s * dz

(the push-through identity). A 10-joint arm with one 6-D target (m = 6 < na = 10) factors the
6x6 matrix; a few joints against many rows factor the na x na one. Both are Cholesky
factorisations of symmetric positive definite matrices (lam > 0). The functions are inlined
into the solver and index preallocated buffers, so a step allocates nothing and touches no
reference count.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, inline="always")
def chol_solve(A, L, inv, b, x, d):
    """Solve ``A x = b`` for the leading d x d block of the SPD ``A`` (its lower triangle is read).

    ``L`` gets the Cholesky factor (lower triangle), ``inv`` the reciprocals of its diagonal.
    """
    for j in range(d):
        v = A[j, j]
        for p in range(j):
            v -= L[j, p] * L[j, p]
        v = math.sqrt(max(v, 1e-300))
        L[j, j] = v
        r = 1.0 / v
        inv[j] = r
        for i in range(j + 1, d):
            w = A[i, j]
            for p in range(j):
                w -= L[i, p] * L[j, p]
            L[i, j] = w * r
    for i in range(d):
        v = b[i]
        for p in range(i):
            v -= L[i, p] * x[p]
        x[i] = v * inv[i]
    for i in range(d - 1, -1, -1):
        v = x[i]
        for p in range(i + 1, d):
            v -= L[p, i] * x[p]
        x[i] = v * inv[i]


@njit(cache=True, inline="always")
def damped_step(J, e, s, act, na, lam, P, A, L, inv, b, x, dq):
    """The step ``dq`` (n,) for the active columns ``act[:na]`` (float-coded indices); 0 elsewhere.

    J (m, n) and e (m,) are the weighted Jacobian and residual, s (n,) the joint weights, lam > 0
    the damping. P (m, n) holds ``Js`` compactly; A, L (d, d), inv, b, x (d,) are scratch with
    d >= max(m, n). Returns the reduction of the linear model ``E - |e - Js dz|^2 / 2`` that the
    step predicts (for the gain ratio).
    """
    m = J.shape[0]
    for j in range(dq.shape[0]):
        dq[j] = 0.0
    for c in range(na):
        j = int(act[c])
        sj = s[j]
        for r in range(m):
            P[r, c] = sj * J[r, j]
    if m <= na:
        # task space: (Js Js^T + lam I) y = e, dz = Js^T y; the model's residual is then lam y
        for r in range(m):
            for r2 in range(r + 1):
                v = 0.0
                for c in range(na):
                    v += P[r, c] * P[r2, c]
                A[r, r2] = v
            A[r, r] += lam
        chol_solve(A, L, inv, e, x, m)
        ee = 0.0
        yy = 0.0
        for r in range(m):
            ee += e[r] * e[r]
            yy += x[r] * x[r]
        for c in range(na):
            v = 0.0
            for r in range(m):
                v += P[r, c] * x[r]
            j = int(act[c])
            dq[j] = s[j] * v
        return 0.5 * (ee - lam * lam * yy)
    # joint space: (Js^T Js + lam I) dz = Js^T e
    for c in range(na):
        for c2 in range(c + 1):
            v = 0.0
            for r in range(m):
                v += P[r, c] * P[r, c2]
            A[c, c2] = v
        A[c, c] += lam
        v = 0.0
        for r in range(m):
            v += P[r, c] * e[r]
        b[c] = v
    chol_solve(A, L, inv, b, x, na)
    pred = 0.0
    for c in range(na):
        pred += x[c] * (lam * x[c] + b[c])
        j = int(act[c])
        dq[j] = s[j] * x[c]
    return 0.5 * pred


@njit(cache=True, inline="always")
def damped_step6(J, e, s, act, na, lam, P, dq):
    """:func:`damped_step` for six rows (one tip), in scalars: the 6x6 matrix and its factor in registers.

    The same arithmetic as the task-space branch of :func:`damped_step` but written out; used when
    ``na >= 6``. Returns the predicted reduction.
    """
    for j in range(dq.shape[0]):
        dq[j] = 0.0
    a00 = a10 = a11 = a20 = a21 = a22 = 0.0
    a30 = a31 = a32 = a33 = a40 = a41 = a42 = a43 = a44 = 0.0
    a50 = a51 = a52 = a53 = a54 = a55 = 0.0
    for c in range(na):
        j = int(act[c])
        sj = s[j]
        p0, p1, p2 = sj * J[0, j], sj * J[1, j], sj * J[2, j]
        p3, p4, p5 = sj * J[3, j], sj * J[4, j], sj * J[5, j]
        P[0, c], P[1, c], P[2, c], P[3, c], P[4, c], P[5, c] = p0, p1, p2, p3, p4, p5
        a00 += p0 * p0
        a10 += p1 * p0
        a11 += p1 * p1
        a20 += p2 * p0
        a21 += p2 * p1
        a22 += p2 * p2
        a30 += p3 * p0
        a31 += p3 * p1
        a32 += p3 * p2
        a33 += p3 * p3
        a40 += p4 * p0
        a41 += p4 * p1
        a42 += p4 * p2
        a43 += p4 * p3
        a44 += p4 * p4
        a50 += p5 * p0
        a51 += p5 * p1
        a52 += p5 * p2
        a53 += p5 * p3
        a54 += p5 * p4
        a55 += p5 * p5
    # A + lam I = L D L^T (L unit lower triangular): one division per column and no square root, whose
    # latencies chain through the factorisation; u_ip = l_ip d_p
    d0 = max(a00 + lam, 1e-300)
    i0 = 1.0 / d0
    l10, l20, l30, l40, l50 = a10 * i0, a20 * i0, a30 * i0, a40 * i0, a50 * i0
    d1 = max(a11 + lam - l10 * a10, 1e-300)
    i1 = 1.0 / d1
    u21, u31, u41, u51 = a21 - l20 * a10, a31 - l30 * a10, a41 - l40 * a10, a51 - l50 * a10
    l21, l31, l41, l51 = u21 * i1, u31 * i1, u41 * i1, u51 * i1
    d2 = max(a22 + lam - l20 * a20 - l21 * u21, 1e-300)
    i2 = 1.0 / d2
    u32 = a32 - l30 * a20 - l31 * u21
    u42 = a42 - l40 * a20 - l41 * u21
    u52 = a52 - l50 * a20 - l51 * u21
    l32, l42, l52 = u32 * i2, u42 * i2, u52 * i2
    d3 = max(a33 + lam - l30 * a30 - l31 * u31 - l32 * u32, 1e-300)
    i3 = 1.0 / d3
    u43 = a43 - l40 * a30 - l41 * u31 - l42 * u32
    u53 = a53 - l50 * a30 - l51 * u31 - l52 * u32
    l43, l53 = u43 * i3, u53 * i3
    d4 = max(a44 + lam - l40 * a40 - l41 * u41 - l42 * u42 - l43 * u43, 1e-300)
    i4 = 1.0 / d4
    u54 = a54 - l50 * a40 - l51 * u41 - l52 * u42 - l53 * u43
    l54 = u54 * i4
    d5 = max(a55 + lam - l50 * a50 - l51 * u51 - l52 * u52 - l53 * u53 - l54 * u54, 1e-300)
    i5 = 1.0 / d5
    # L z = e, then L^T y = D^-1 z
    z0 = e[0]
    z1 = e[1] - l10 * z0
    z2 = e[2] - l20 * z0 - l21 * z1
    z3 = e[3] - l30 * z0 - l31 * z1 - l32 * z2
    z4 = e[4] - l40 * z0 - l41 * z1 - l42 * z2 - l43 * z3
    z5 = e[5] - l50 * z0 - l51 * z1 - l52 * z2 - l53 * z3 - l54 * z4
    y5 = z5 * i5
    y4 = z4 * i4 - l54 * y5
    y3 = z3 * i3 - l43 * y4 - l53 * y5
    y2 = z2 * i2 - l32 * y3 - l42 * y4 - l52 * y5
    y1 = z1 * i1 - l21 * y2 - l31 * y3 - l41 * y4 - l51 * y5
    y0 = z0 * i0 - l10 * y1 - l20 * y2 - l30 * y3 - l40 * y4 - l50 * y5
    for c in range(na):
        j = int(act[c])
        v = P[0, c] * y0 + P[1, c] * y1 + P[2, c] * y2 + P[3, c] * y3 + P[4, c] * y4 + P[5, c] * y5
        dq[j] = s[j] * v
    ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + e[3] * e[3] + e[4] * e[4] + e[5] * e[5]
    yy = y0 * y0 + y1 * y1 + y2 * y2 + y3 * y3 + y4 * y4 + y5 * y5
    return 0.5 * (ee - lam * lam * yy)


@njit(cache=True)
def solve(J, e, s, act, na, lam, P, A, L, inv, b, x, dq):
    """The damped step for the columns ``act[:na]``: in scalars for one tip, else by loops."""
    if J.shape[0] == 6:
        damped_step6(J, e, s, act, na, lam, P, dq)
    else:
        damped_step(J, e, s, act, na, lam, P, A, L, inv, b, x, dq)
