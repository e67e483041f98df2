"""The velocity IK's solves in the LQ-reduced space, where no SVD is needed (:mod:`icubkin.kernels.velocity`).

After the LQ factorisation ``P Jw = L Q1^T`` (``L`` 6 x 6 lower triangular, :func:`icubkin.kernels._svd.lq_rows`),
``Jw^+ c = Q1 L^-1 P c`` and dls's ``Jw^T (Jw Jw^T + lam^2 I)^-1 c = Q1 argmin_y |L y - P c|^2 + lam^2 |y|^2``.
These equal the SVD formulas of :mod:`icubkin.ik.velocity` whenever no singular value falls under a
threshold the formula treats apart (eps for pinv's truncation and wdls's damping, the zero rule for
all), which :func:`certified_inverse` proves before they are used. Measured on the 10-joint arm:
0.9 us less per call than the Jacobi SVD (the remaining solve takes about 0.1 us).
"""

from __future__ import annotations

import math

from numba import njit

_F64_EPS = 2.220446049250313e-16


@njit(cache=True, inline="always")
def certified_inverse(W, o_l, n, o_x, scale, floor):
    """``W[o_x : o_x + 36] := L^-1`` (6 x 6 lower triangular, L = ``W[o_l + i n + j]``, j <= i) and whether
    every singular value of ``L / scale`` is certified ``>= 1.001 max(floor, the zero rule's threshold)``.

    The certificate: ``sigma_min(L) >= 1 / |L^-1|_F`` (the Frobenius norm bounds the 2-norm), with a
    0.1% margin over the rounding of L^-1, which is kept small by refusing a condition bound
    ``|L|_F |L^-1|_F`` over 1e10 (the SVD path takes those). At most sqrt(6) pessimistic: a
    singular value within [floor, 2.5 floor] may take the SVD path, never the other way.
    """
    for i in range(6):
        if W[o_l + i * n + i] == 0.0:
            return False
    inv_norm2 = 0.0
    for j in range(6):
        for i in range(6):
            if i < j:
                v = 0.0
            elif i == j:
                v = 1.0 / W[o_l + i * n + i]
            else:
                acc = 0.0
                for m in range(j, i):
                    acc += W[o_l + i * n + m] * W[o_x + m * 6 + j]
                v = -acc / W[o_l + i * n + i]
            W[o_x + i * 6 + j] = v
            inv_norm2 += v * v
    norm2 = 0.0
    for i in range(6):
        for j in range(i + 1):
            norm2 += W[o_l + i * n + j] * W[o_l + i * n + j]
    if not (inv_norm2 < math.inf) or norm2 * inv_norm2 > 1e20:
        return False
    lower = 1.0 / (math.sqrt(inv_norm2) * scale)
    tiny = max(6, n) * _F64_EPS * math.sqrt(norm2) / scale  # >= the zero rule's max(6, n) eps s_max
    return lower >= 1.001 * max(floor, tiny)


@njit(cache=True, inline="always")
def damped(W, o_l, n, o_k, lam_s, o_c, o_perm, scale, o_y):
    """``W[o_y : o_y + 6] := argmin |L y - P c|^2 + lam^2 |y|^2`` by Householder QR of ``[L_s; lam_s I]`` (12 x 6).

    ``L = L_s / scale`` (``L_s`` at ``o_l``, row stride n), ``lam_s = lam scale``; in scaled units the
    problem is ``|L_s y - scale P c|^2 + lam_s^2 |y|^2``. The augmented QR is the stable way (numerical
    recipes' and LAPACK's ridge): the normal equations would square the condition number.
    """
    o_r = o_k + 72
    for i in range(12):
        for j in range(6):
            if i < 6:
                W[o_k + i * 6 + j] = W[o_l + i * n + j] if j <= i else 0.0
            else:
                W[o_k + i * 6 + j] = lam_s if j == i - 6 else 0.0
        W[o_r + i] = scale * W[o_c + int(W[o_perm + i])] if i < 6 else 0.0
    for j in range(6):
        norm2 = 0.0
        for i in range(j, 12):
            norm2 += W[o_k + i * 6 + j] * W[o_k + i * 6 + j]
        x0 = W[o_k + j * 6 + j]
        alpha = -math.sqrt(norm2) if x0 >= 0.0 else math.sqrt(norm2)
        v0 = x0 - alpha
        vtv = norm2 - x0 * x0 + v0 * v0
        if vtv == 0.0:
            continue
        beta = 2.0 / vtv
        W[o_k + j * 6 + j] = v0  # the reflector's vector in column j, rows j..11, for the updates below
        for c in range(j + 1, 6):
            d = 0.0
            for i in range(j, 12):
                d += W[o_k + i * 6 + j] * W[o_k + i * 6 + c]
            d *= beta
            for i in range(j, 12):
                W[o_k + i * 6 + c] -= d * W[o_k + i * 6 + j]
        d = 0.0
        for i in range(j, 12):
            d += W[o_k + i * 6 + j] * W[o_r + i]
        d *= beta
        for i in range(j, 12):
            W[o_r + i] -= d * W[o_k + i * 6 + j]
        W[o_k + j * 6 + j] = alpha
    for j in range(5, -1, -1):  # R y = (Q^T rhs)[:6]
        v = W[o_r + j]
        for c in range(j + 1, 6):
            v -= W[o_k + j * 6 + c] * W[o_y + c]
        W[o_y + j] = v / W[o_k + j * 6 + j]
