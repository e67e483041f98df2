"""The floating base's velocity and its integration.

A floating-base tree leads ``q`` with six coordinates ``base_x, base_y, base_z`` [m] and ``base_yaw,
base_pitch, base_roll`` [rad]: the root's pose in the world frame is ``Trans(x, y, z) Rz(yaw)
Ry(pitch) Rx(roll)``. The whole-body solver's velocity ``v`` (nv = nq) does not use the rates of
those angles, which are singular at pitch = +-pi/2; it uses the **mixed** representation (iDynTree's
default): ``v[0:3]`` is the root origin's linear velocity and ``v[3:6]`` the root's angular velocity,
both in the world frame, then the joint rates. With ``E(yaw, pitch)`` the map from angle rates to
the angular velocity (columns: world z, ``Rz(yaw) y``, ``Rz(yaw) Ry(pitch) x``), a Jacobian over
``q``'s coordinates becomes one over ``v`` by ``J[:, 3:6] @ inv(E)`` (:func:`to_velocity`).

:func:`integrate` is the exact flow of a constant ``v`` over ``dt``: the root's rotation becomes
``exp([w dt]) R`` (on SO(3), left-multiplied because ``w`` is in the world frame), its origin
``p + v dt``, and the angles are read back from the new rotation (yaw and roll kept within pi of
their previous values, so the coordinates stay continuous). The joints add ``v dt``.
"""

from __future__ import annotations

import numpy as np

from ._fast import integrate_floating, to_velocity_inplace

__all__ = [
    "BASE_JOINTS",
    "has_floating_base",
    "angle_rate_map",
    "to_velocity",
    "integrate",
    "rotation",
    "so3_exp",
    "inverse_rate_map",
]

BASE_JOINTS = ("base_x", "base_y", "base_z", "base_yaw", "base_pitch", "base_roll")


def has_floating_base(joint_names) -> bool:
    """Whether ``joint_names`` lead with the six floating-base coordinates."""
    return tuple(joint_names[:6]) == BASE_JOINTS


def rotation(yaw, pitch, roll) -> np.ndarray:
    """``Rz(yaw) Ry(pitch) Rx(roll)`` (..., 3, 3)."""
    cy, sy, cp, sp, cr, sr = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
    R = np.empty(np.shape(yaw) + (3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


def angle_rate_map(yaw: float, pitch: float) -> np.ndarray:
    """``E`` (3, 3): world angular velocity = ``E @ (d yaw, d pitch, d roll)``."""
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    return np.array([[0.0, -sy, cy * cp], [0.0, cy, sy * cp], [1.0, 0.0, -sp]])


def inverse_rate_map(yaw: float, pitch: float) -> np.ndarray:
    """``inv(E)``: angle rates = ``inv(E) @ w`` (singular at pitch = +-pi/2)."""
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    t = sp / cp
    return np.array([[cy * t, sy * t, 1.0], [-sy, cy, 0.0], [cy / cp, sy / cp, 0.0]])


def to_velocity(J: np.ndarray, q: np.ndarray) -> np.ndarray:
    """A Jacobian (k, nq) over ``q``'s coordinates as one over the mixed velocity ``v`` (in place, returned)."""
    if J.dtype == np.float64 and J.flags.c_contiguous and J.flags.writeable:
        to_velocity_inplace(J, float(q[3]), float(q[4]))
    else:
        J[:, 3:6] = J[:, 3:6] @ inverse_rate_map(q[3], q[4])
    return J


def so3_exp(w: np.ndarray) -> np.ndarray:
    """The rotation (3, 3) of the rotation vector ``w`` (3,) [rad] (Rodrigues)."""
    th = float(np.sqrt(w @ w))
    K = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if th < 1e-8:
        return np.eye(3) + K + 0.5 * K @ K
    return np.eye(3) + (np.sin(th) / th) * K + ((1.0 - np.cos(th)) / (th * th)) * K @ K


def _near(a: float, ref: float) -> float:
    return a + 2.0 * np.pi * np.round((ref - a) / (2.0 * np.pi))


def integrate(q, v, dt: float, floating_base: bool = True) -> np.ndarray:
    """``q`` (nq,) moved by the velocity ``v`` (nq,) held for ``dt`` [s] (see the module docstring).

    With ``floating_base`` (``q`` leads with ``base_x .. base_roll``) the root moves on SO(3) x R^3
    by ``v[0:6]`` = (linear, angular) velocity in the world frame; otherwise ``q + v dt``.
    """
    q = np.ascontiguousarray(q, dtype=float)
    v = np.ascontiguousarray(v, dtype=float)
    if not floating_base:
        return q + v * dt
    if q.ndim == 1 and v.shape == q.shape:
        out = np.empty_like(q)
        integrate_floating(q, v, float(dt), out)
        return out
    out = q + v * dt
    R = so3_exp(v[3:6] * dt) @ rotation(q[3], q[4], q[5])
    yaw = np.arctan2(R[1, 0], R[0, 0])
    pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    roll = np.arctan2(R[2, 1], R[2, 2])
    out[3] = _near(yaw, q[3])
    out[4] = pitch
    out[5] = _near(roll, q[5])
    return out
