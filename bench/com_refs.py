"""pinocchio as the reference for icubkin's centre of mass: the same URDF, joints mapped by name.

Used by ``bench/bench_com.py`` and ``tests/test_com.py``. Two conventions differ and are mapped here:

- **The root link's mass.** With a fixed base, pinocchio puts the root link's inertia on the
  universe (``model.inertias[0]``) and leaves it out of ``centerOfMass`` and ``computeTotalMass``;
  icubkin counts it (it is part of the robot: 33.06 kg for iCubGazeboV2_5, not 27.97). The
  reference adds it back: ``c = (M_p c_p + m_0 c_0) / M`` and ``J = (M_p / M) J_p``.
- **The floating base.** pinocchio's free-flyer has ``q = (x, y, z, quaternion)`` and ``v`` =
  (linear, angular) velocity of the base in the base's own frame; icubkin's floating base is six
  joints ``base_x, base_y, base_z, base_yaw, base_pitch, base_roll`` with the base pose
  ``Trans(x, y, z) Rz(yaw) Ry(pitch) Rx(roll)``. So ``J_icubkin[:, :3] = J_p[:, :3] R^T`` and
  ``J_icubkin[:, 3:6] = J_p[:, 3:6] R^T [e_z, Rz e_y, Rz Ry e_x]`` (the world angular velocity per
  unit rate of yaw, pitch, roll, brought into the base frame).

Continuous joints (pinocchio's ``q = (cos, sin)``) are mapped too.
"""

from __future__ import annotations

import importlib.metadata

import numpy as np

__all__ = ["erd_urdf", "PinCom", "max_errors", "random_q"]


def erd_urdf(relative: str) -> str:
    """The path of a URDF shipped by the ``example-robot-data`` wheel (e.g. ``ur_description/urdf/ur5_robot.urdf``)."""
    for f in importlib.metadata.files("example-robot-data") or []:
        if str(f).endswith(relative):
            return str(f.locate())
    raise FileNotFoundError(f"example-robot-data has no {relative}")


def _rpy(yaw: float, pitch: float, roll: float):
    cy, sy, cp, sp, cr, sr = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
    Rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return Rz, Ry, Rx


class PinCom:
    """pinocchio's CoM and CoM Jacobian of ``urdf``, in icubkin's joint order and conventions.

    Args:
        urdf: the file path.
        joint_names: icubkin's ``q`` order (``tree.joint_names``).
        floating_base: a free-flyer root (icubkin's ``floating_base=True``).
    """

    def __init__(self, urdf: str, joint_names, floating_base: bool = False):
        import pinocchio as pin

        self.pin = pin
        self.floating = floating_base
        self.model = (
            pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer()) if floating_base else pin.buildModelFromUrdf(urdf)
        )
        self.data = self.model.createData()
        cols = {n: i for i, n in enumerate(joint_names)}
        self.nq = len(joint_names)
        first = 2 if floating_base else 1
        self.joints = []  # (idx_q, pinocchio nq, idx_v, icubkin column)
        for jid in range(first, self.model.njoints):
            jm = self.model.joints[jid]
            self.joints.append((jm.idx_q, jm.nq, jm.idx_v, cols[self.model.names[jid]]))
        self.m_pin = float(pin.computeTotalMass(self.model))  # the bodies after the universe
        self.m0 = 0.0 if floating_base else float(self.model.inertias[0].mass)
        self.c0 = np.array(self.model.inertias[0].lever)
        self.mass = self.m_pin + self.m0

    def q(self, q: np.ndarray) -> np.ndarray:
        """pinocchio's configuration for icubkin's ``q`` (nq,)."""
        qp = self.pin.neutral(self.model)
        for iq, nq, _, k in self.joints:
            if nq == 1:
                qp[iq] = q[k]
            else:
                qp[iq], qp[iq + 1] = np.cos(q[k]), np.sin(q[k])
        if self.floating:
            Rz, Ry, Rx = _rpy(q[3], q[4], q[5])
            qp[:3] = q[:3]
            qp[3:7] = self.pin.Quaternion(Rz @ Ry @ Rx).coeffs()
        return qp

    def com(self, q: np.ndarray) -> np.ndarray:
        """(3,) the CoM of every body, the root link's included, in icubkin's base frame [m]."""
        c = self.pin.centerOfMass(self.model, self.data, self.q(q))
        return (self.m_pin * c + self.m0 * self.c0) / self.mass

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """(3, nq) d com / d q in icubkin's coordinates."""
        Jp = self.pin.jacobianCenterOfMass(self.model, self.data, self.q(q))
        J = np.zeros((3, self.nq))
        scale = self.m_pin / self.mass
        for _, _, iv, k in self.joints:
            J[:, k] = Jp[:, iv] * scale
        if self.floating:
            Rz, Ry, Rx = _rpy(q[3], q[4], q[5])
            R = Rz @ Ry @ Rx
            E = np.column_stack([[0.0, 0.0, 1.0], Rz[:, 1], (Rz @ Ry)[:, 0]])
            J[:, 0:3] = Jp[:, 0:3] @ R.T
            J[:, 3:6] = Jp[:, 3:6] @ R.T @ E
        return J


def random_q(tree, n: int, seed: int = 0) -> np.ndarray:
    """(n, nq) configurations within the joint limits (+-pi where unlimited); a floating base
    within +-1 m, yaw and roll in +-pi, pitch in +-pi/2."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(tree.lower), tree.lower, -np.pi)
    up = np.where(np.isfinite(tree.upper), tree.upper, np.pi)
    Q = rng.uniform(lo, up, size=(n, tree.nq))
    if tree.floating_base:
        Q[:, :3] = rng.uniform(-1.0, 1.0, (n, 3))
        Q[:, 3:6] = rng.uniform(-np.pi, np.pi, (n, 3))
        Q[:, 4] /= 2.0
    return Q


def max_errors(tree, ref: PinCom, Q: np.ndarray) -> tuple[float, float]:
    """(max |com - pinocchio's| [m], max |J - pinocchio's|) over the rows of ``Q``; icubkin batched."""
    C = tree.com(Q)
    J = tree.com_jacobian(Q)
    ec = max(float(np.abs(C[b] - ref.com(Q[b])).max()) for b in range(len(Q)))
    ej = max(float(np.abs(J[b] - ref.jacobian(Q[b])).max()) for b in range(len(Q)))
    return ec, ej
