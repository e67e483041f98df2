"""Whole-body tasks: each a weighted residual ``r(q)`` the solver drives to zero.

A task returns ``(J, r, w)`` at a :class:`~.state.State`: the residual ``r`` (k,), its Jacobian
``J`` (k, nv) over the solver's velocity (``dr/dt = J v``), and per-row weights ``w`` (k,) >= 0.
The step asks for ``J v = -gain * r / dt`` in the least-squares sense, with cost
``sum(w * (J v + gain r / dt)**2)``. All frames are the world frame (the tree's base frame).

- :class:`FrameTask`: a segment's pose. ``r = (p - p*, log(R R*^T))`` [m, rad] (position and the
  rotation vector of the orientation error, world frame); the rotation rows of ``J`` carry the
  inverse left Jacobian of SO(3), so ``J`` is the exact derivative. Weights per row pick the parts
  (``weights=(1, 1, 1, 0, 0, 0)``: the position alone).
- :class:`ComTask`: the CoM, ``r = c - c*`` [m].
- :class:`PostureTask`: every joint (the floating base excluded), ``r = q - q_ref`` [rad, m].
- :class:`JointTask`: named joints to targets, ``r = q_j - target_j``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ._fast import accumulate, accumulate_diagonal, frame_residual
from .state import State

__all__ = ["Task", "FrameTask", "ComTask", "PostureTask", "JointTask", "so3_log", "left_jacobian_inverse"]


def so3_log(R: np.ndarray) -> np.ndarray:
    """The rotation vector (3,) [rad] of ``R`` (3, 3), angle in [0, pi]."""
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    th = math.acos(min(1.0, max(-1.0, c)))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-6:
        return 0.5 * w
    if th > math.pi - 1e-6:  # near pi: the axis from the symmetric part
        A = 0.5 * (R + np.eye(3))
        k = int(np.argmax(np.diag(A)))
        axis = A[:, k] / math.sqrt(max(A[k, k], 1e-300))
        if axis @ w < 0.0:
            axis = -axis
        return th * axis / np.linalg.norm(axis)
    return (th / (2.0 * math.sin(th))) * w


def left_jacobian_inverse(phi: np.ndarray) -> np.ndarray:
    """``inv(J_l(phi))`` (3, 3): d log(exp([w dt]) exp(phi)) / d(w dt) at dt = 0."""
    x, y, z = float(phi[0]), float(phi[1]), float(phi[2])
    th2 = x * x + y * y + z * z
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    if th2 < 1e-12:
        a = 1.0 / 12.0
    else:
        th = math.sqrt(th2)
        a = 1.0 / th2 - (1.0 + math.cos(th)) / (2.0 * th * math.sin(th))
    out = K @ K
    out *= a
    out -= 0.5 * K
    out[0, 0] += 1.0
    out[1, 1] += 1.0
    out[2, 2] += 1.0
    return out


class Task:
    """Base class: ``compute(state) -> (J (k, nv), r (k,), w (k,))``; ``gain`` in (0, 1]."""

    gain: float = 1.0

    def compute(self, state: State) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def add_to(self, state: State, H: np.ndarray, f: np.ndarray, dt: float) -> None:
        """Add the task's cost to the QP's ``H`` (lower triangle) and ``f``: ``J^T W J``, ``J^T W (gain r / dt)``."""
        J, r, w = self.compute(state)
        accumulate(H, f, np.ascontiguousarray(J), np.ascontiguousarray(r), np.ascontiguousarray(w), self.gain / dt)

    def error(self, state: State) -> np.ndarray:
        """The weighted residual ``sqrt(w) * r`` (k,) at ``state``."""
        _, r, w = self.compute(state)
        return np.sqrt(w) * r


class FrameTask(Task):
    """Segment ``frame`` at ``target`` (4, 4), world frame; weights per row (vx vy vz wx wy wz)."""

    def __init__(
        self,
        frame: str,
        target,
        position_cost: float = 1.0,
        orientation_cost: float = 1.0,
        weights=None,
        gain: float = 1.0,
    ):
        self.frame = frame
        self.target = np.array(target, dtype=float)
        w = np.r_[np.full(3, position_cost), np.full(3, orientation_cost)] if weights is None else weights
        self.weights = np.array(w, dtype=float).reshape(6)
        self.gain = gain

    def add_to(self, state, H, f, dt):
        J, T = state.frame(self.frame)
        Jt, r = np.empty_like(J), np.empty(6)
        if frame_residual(J, T, self.target, Jt, r):
            accumulate(H, f, Jt, r, self.weights, self.gain / dt)
        else:
            super().add_to(state, H, f, dt)

    def compute(self, state):
        J, T = state.frame(self.frame)
        phi = so3_log(T[:3, :3] @ self.target[:3, :3].T)
        r = np.empty(6)
        r[:3] = T[:3, 3] - self.target[:3, 3]
        r[3:] = phi
        Jt = np.empty_like(J)
        Jt[:3] = J[:3]
        np.matmul(left_jacobian_inverse(phi), J[3:], out=Jt[3:])
        return Jt, r, self.weights


class ComTask(Task):
    """The centre of mass at ``target`` (3,) [m], world frame; ``weights`` per axis (3,) or a scalar."""

    def __init__(self, target, cost=1.0, gain: float = 1.0):
        self.target = np.array(target, dtype=float).reshape(3)
        self.weights = np.broadcast_to(np.asarray(cost, dtype=float), (3,)).copy()
        self.gain = gain

    def compute(self, state):
        J, c = state.com()
        return J, c - self.target, self.weights


class JointTask(Task):
    """Named joints at ``targets`` ({name: value} [rad or m]), each weighted ``cost``."""

    def __init__(self, targets: Mapping[str, float], cost=1.0, gain: float = 1.0):
        self.targets = dict(targets)
        self.cost = cost
        self.gain = gain
        self._robot = None

    def _bind(self, robot):
        if self._robot is not robot:
            self._cols = robot.columns(list(self.targets))
            self._values = np.array(list(self.targets.values()), dtype=float)
            self._w = np.broadcast_to(np.asarray(self.cost, dtype=float), (len(self._cols),)).copy()
            self._robot = robot

    def compute(self, state):
        self._bind(state.robot)
        n = len(state.q)
        J = np.zeros((len(self._cols), n))
        J[np.arange(len(self._cols)), self._cols] = 1.0
        return J, state.q[self._cols] - self._values, self._w

    def add_to(self, state, H, f, dt):
        self._bind(state.robot)
        accumulate_diagonal(H, f, self._cols, state.q[self._cols] - self._values, self._w, self.gain / dt)


class PostureTask(Task):
    """Every joint but the floating base at ``q_ref`` (nq,); ``cost`` a scalar or (nq,) per joint."""

    def __init__(self, q_ref, cost=1.0, gain: float = 1.0):
        self.q_ref = np.array(q_ref, dtype=float)
        self.cost = np.broadcast_to(np.asarray(cost, dtype=float), self.q_ref.shape).copy()
        self.gain = gain
        self._key: tuple | None = None

    def compute(self, state):
        n = len(state.q)
        key = (n, state.floating)
        if self._key != key:
            first = 6 if state.floating else 0
            self._rows = np.arange(first, n)
            J = np.zeros((n - first, n))
            J[np.arange(n - first), self._rows] = 1.0
            self._J, self._key = J, key
        # the reference and the costs are read at every call (a caller may move ``q_ref`` between steps)
        return self._J, state.q[self._rows] - self.q_ref[self._rows], self.cost[self._rows]

    def add_to(self, state, H, f, dt):
        _, r, w = self.compute(state)
        accumulate_diagonal(H, f, self._rows, r, w, self.gain / dt)
