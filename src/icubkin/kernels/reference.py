"""Numpy twins of the kernels: plain, slow and obvious, for tests only.

They read the same compiled arrays (see :mod:`icubkin.model.compiled`) but
build each segment's transform as explicit 4x4 matrices.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ..model.compiled import StepCode

_ABOUT_Z = (StepCode.REVOLUTE_Z, StepCode.DH)
_TURNING = (StepCode.REVOLUTE, StepCode.REVOLUTE_Z, StepCode.DH)


def segment_transform(jt: int, v: float, g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(T_parent_child, joint origin, joint axis) of one segment in the parent's frame."""
    origin, axis = g[0:3], g[3:6]
    if jt in _ABOUT_Z:  # about z through the origin; DH rows keep their parameters in g[0:6]
        origin, axis = np.zeros(3), np.array([0.0, 0.0, 1.0])
    post = np.eye(4)
    post[:3, :3] = g[6:15].reshape(3, 3)
    post[:3, 3] = g[15:18]
    pre = np.eye(4)
    motion = np.eye(4)
    if jt in _TURNING:
        pre[:3, 3] = origin
        motion[:3, :3] = Rotation.from_rotvec(axis * v).as_matrix()
    elif jt == StepCode.PRISMATIC:
        motion[:3, 3] = axis * v
    return pre @ motion @ post, origin, axis


def fk_path(ints, geo, q) -> np.ndarray:
    T = np.eye(4)
    for k in range(len(ints)):
        jt = int(ints[k, 1])
        T = T @ segment_transform(jt, q[ints[k, 2]] if jt else 0.0, geo[k])[0]
    return T


def fk_all(ints, geo, q) -> np.ndarray:
    out = np.empty((len(ints), 4, 4))
    for k in range(len(ints)):
        jt = int(ints[k, 1])
        parent = np.eye(4) if ints[k, 0] < 0 else out[ints[k, 0]]
        out[k] = parent @ segment_transform(jt, q[ints[k, 2]] if jt else 0.0, geo[k])[0]
    return out


def jacobian_path(ints, geo, q, ncols: int) -> np.ndarray:
    T = np.eye(4)
    cols = []
    for k in range(len(ints)):
        jt = int(ints[k, 1])
        M, origin, axis = segment_transform(jt, q[ints[k, 2]] if jt else 0.0, geo[k])
        if jt:
            cols.append((int(ints[k, 2]), jt, T[:3, :3] @ origin + T[:3, 3], T[:3, :3] @ axis))
        T = T @ M
    J = np.zeros((6, ncols))
    for c, jt, o, z in cols:
        if jt in _TURNING:
            J[:3, c] += np.cross(z, T[:3, 3] - o)
            J[3:, c] += z
        else:
            J[:3, c] += z
    return J


def solve_velocity(J, v, lam, Wq, Wx, method, eps, q=None, qp=None, wn=None, gain=1.0):
    """numpy's SVD twin of :mod:`icubkin.kernels.velocity` (the velocity IK before it was compiled).

    ``J`` (..., 6, n) and ``v`` (..., 6) of one batch shape, ``Wq`` (n, n), ``Wx`` (6, 6), ``method``
    "pinv", "wdls" or "dls"; with ``qp``: ``q``, ``qp``, ``wn`` (..., n) and ``gain``, KDL's
    pinv_nso. Returns ``(qdot (..., n), s (..., min(6, n)), sigma_min (...), lambda_scaled (...))``.
    """
    batch = J.shape[:-2]
    n = J.shape[-1]
    if n == 0:
        return np.zeros(batch + (0,)), np.zeros(batch + (0,)), np.zeros(batch), np.zeros(batch)
    Jw = Wx @ (J @ Wq)  # KDL: weight_ts * (jac * weight_js)
    U, s, Vt = np.linalg.svd(Jw, full_matrices=False)  # U (..., 6, k), s (..., k), Vt (..., k, n)
    b = np.einsum("...ji,...j->...i", Wx @ U, v)  # KDL: sum_j (weight_ts U)(j, i) v(j)
    zero = s <= (max(6, n) * np.finfo(np.float64).eps) * s[..., :1]  # rounding-level singular values
    sigma_min = s[..., 5] if n >= 6 else np.zeros(batch)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # lam**2 may overflow: then f = 0
        inv = np.where(zero, 0.0, 1.0 / np.where(zero, 1.0, s))
        if method == "pinv":
            ls = np.zeros(batch)
            f = np.where(s < eps, 0.0, inv)
        elif method == "wdls":
            ratio = sigma_min / eps
            ls = np.where(sigma_min < eps, np.sqrt(np.clip(1.0 - ratio * ratio, 0.0, None)) * lam, 0.0)
            l2 = (ls * ls)[..., None]
            den = s * s + l2
            damped = np.where(den > 0, s / np.where(den > 0, den, 1.0), 0.0)
            f = np.where(zero, 0.0, np.where(s < eps, damped, inv))
        else:  # dls
            ls = np.full(batch, lam)
            den = s * s + lam * lam
            f = np.where(zero | (den <= 0), 0.0, s / np.where(den > 0, den, 1.0))
    qdot = np.einsum("ij,...kj,...k->...i", Wq, Vt, f * b)  # KDL: (weight_js V) tmp
    if qp is not None:
        d = np.broadcast_to(q - qp, batch + (n,))
        w = np.broadcast_to(wn, batch + (n,))
        g = 0.5 * np.sum(w * d * d, axis=-1)
        A = np.sum(w * w * d * d, axis=-1)
        active = A > 1e-9  # KDL's pinv_nso: no null-space term when A <= 1e-9
        y = w * d / np.where(active, A, 1.0)[..., None]
        keep = (s >= eps).astype(np.float64)  # KDL: Sinv(i) * S(i) = 1 where 1/S(i) is kept
        Py = np.einsum("...kj,...k,...kl,...l->...j", Vt, keep, Vt, y)
        step = (-2.0 * gain * g)[..., None] * (y - Py)
        qdot = qdot + np.where(active[..., None], np.einsum("ij,...j->...i", Wq, step), 0.0)
    return qdot, s, np.asarray(sigma_min, float), np.asarray(ls, float)
