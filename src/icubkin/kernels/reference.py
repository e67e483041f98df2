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
