"""Reference implementations for the kinematics benchmark, built from icubkin's own segments.

Three references, each built programmatically from an icubkin description so
that every library computes *the same* model:

- :class:`PinModel`: a ``pinocchio.Model`` with one ``JointModelRZ`` per moving
  segment (the joint frame is turned so that the joint's axis is its z axis,
  which is pinocchio's fastest revolute joint) and one operational frame per
  segment tip;
- :class:`KdlChain`: a ``PyKDL.Chain`` of ``RotAxis`` joints (Debian's
  python3-pykdl, which is built against numpy 1.x: only KDL types and Python
  floats cross its boundary, never a numpy array);
- :class:`NumpyChain`: plain vectorised numpy over a batch, one batched 4x4
  product per joint.

Conventions (those of icubkin): metres and radians; a pose is a 4x4
homogeneous matrix; a Jacobian is (6, n) with rows (vx, vy, vz, wx, wy, wz),
reference point at the tip, expressed in the base frame.

A segment's pose in its root frame is
``Trans(o) Rot(a, q + offset) Trans(-o) f_tip``; since rotations about one axis
commute this is ``Trans(o) Rot(a, q) Post`` with
``Post = Rot(a, offset) Trans(-o) f_tip``, which is how every reference
folds icubkin's joint offset into constant frames.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

import numpy as np

from icubkin import JointType, spatial

KDL_PATH = "/usr/lib/python3/dist-packages"


# --------------------------------------------------------------------------------------------
# constant frames of one segment
# --------------------------------------------------------------------------------------------
def trans(p) -> np.ndarray:
    """4x4 pure translation by ``p`` (3,) [m]."""
    T = np.eye(4)
    T[:3, 3] = p
    return T


def post_frame(seg) -> np.ndarray:
    """The constant 4x4 ``Post`` of a segment: its pose is ``Trans(o) Motion(axis, q) Post``.

    Revolute: ``Rot(a, offset) Trans(-o) f_tip``; prismatic: ``Trans(a offset) f_tip``;
    fixed: ``f_tip``.
    """
    j = seg.joint
    if j.type == JointType.REVOLUTE:
        return spatial.rot_axis(j.axis, j.offset) @ trans(-np.asarray(j.origin)) @ seg.f_tip
    if j.type == JointType.PRISMATIC:
        return trans(np.asarray(j.axis) * j.offset) @ seg.f_tip
    return np.array(seg.f_tip)


def joint_point(seg) -> np.ndarray:
    """A point (3,) [m] on the joint's axis in the segment's root frame (zero unless revolute)."""
    j = seg.joint
    return np.asarray(j.origin, dtype=float) if j.type == JointType.REVOLUTE else np.zeros(3)


def z_to_axis(axis) -> np.ndarray:
    """A 4x4 rotation whose z column is the unit ``axis`` (3,); identity when ``axis`` is z."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    R = np.eye(4)
    if np.allclose(a, (0.0, 0.0, 1.0), atol=0.0, rtol=0.0):
        return R
    helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, a)
    x /= np.linalg.norm(x)
    R[:3, 0], R[:3, 1], R[:3, 2] = x, np.cross(a, x), a
    return R


# --------------------------------------------------------------------------------------------
# pinocchio
# --------------------------------------------------------------------------------------------
class PinModel:
    """A pinocchio model of icubkin segments (a chain or a whole tree).

    Args:
        segments: icubkin segments in topological order.
        parents: index of each segment's parent segment, -1 for the base.

    Attributes:
        model, data: the ``pin.Model`` and a ``pin.Data``; ``q`` order is icubkin's
            (joints are added in segment order).
        frame_ids: the pinocchio frame id of each segment's tip, in segment order.
    """

    def __init__(self, segments: Sequence, parents: Sequence[int]):
        import pinocchio as pin

        self.pin = pin
        model = pin.Model()
        joint_of: list[int] = []
        carry: list[np.ndarray] = []  # tip of segment k in the frame of joint joint_of[k]
        self.frame_ids: list[int] = []
        for seg, p in zip(segments, parents):
            pj = 0 if p < 0 else joint_of[p]
            pc = np.eye(4) if p < 0 else carry[p]
            j = seg.joint
            if j.is_moving:
                R = z_to_axis(j.axis)
                jm = pin.JointModelRZ() if j.type == JointType.REVOLUTE else pin.JointModelPZ()
                placement = pc @ trans(joint_point(seg)) @ R
                jid = model.addJoint(pj, jm, pin.SE3(placement), j.name)
                tip = R.T @ post_frame(seg)
            else:
                jid, tip = pj, pc @ seg.f_tip
            joint_of.append(jid)
            carry.append(tip)
            self.frame_ids.append(model.addFrame(pin.Frame(seg.name, jid, pin.SE3(tip), pin.FrameType.OP_FRAME)))
        self.model = model
        self.data = model.createData()

    @classmethod
    def of_chain(cls, chain) -> PinModel:
        """The model of an icubkin :class:`Chain`; its tip is ``frame_ids[-1]``."""
        return cls(chain.segments, list(range(-1, len(chain.segments) - 1)))

    @classmethod
    def of_tree(cls, tree) -> PinModel:
        """The model of a whole icubkin :class:`Tree` (fixed base)."""
        if tree.floating_base:
            raise ValueError("only fixed-base trees")
        names = tree.segment_names
        index = {n: k for k, n in enumerate(names)}
        parents = [index.get(tree.parent_of(n), -1) for n in names]
        return cls(tree.segments, parents)

    def fk(self, q: np.ndarray, frame_id: int) -> np.ndarray:
        """Pose (4, 4) of ``frame_id`` at ``q`` (nq,): forwardKinematics + updateFramePlacement."""
        pin = self.pin
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacement(self.model, self.data, frame_id)
        return self.data.oMf[frame_id].homogeneous

    def jacobian(self, q: np.ndarray, frame_id: int) -> np.ndarray:
        """(6, nq) ``computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)``: rows v then w, at the frame."""
        pin = self.pin
        return pin.computeFrameJacobian(self.model, self.data, q, frame_id, pin.LOCAL_WORLD_ALIGNED)

    def fk_all(self, q: np.ndarray) -> np.ndarray:
        """Every segment's pose (m, 4, 4): forwardKinematics + updateFramePlacements."""
        pin = self.pin
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        oMf = self.data.oMf
        return np.array([oMf[f].homogeneous for f in self.frame_ids])


# --------------------------------------------------------------------------------------------
# PyKDL
# --------------------------------------------------------------------------------------------
def import_kdl():
    """PyKDL from Debian's dist-packages (appended *after* the venv's site-packages), or None.

    The path is removed again afterwards so that nothing else resolves there.
    """
    added = KDL_PATH not in sys.path
    if added:
        sys.path.append(KDL_PATH)
    try:
        import PyKDL
    except ImportError:
        return None
    finally:
        if added:
            sys.path.remove(KDL_PATH)
    return PyKDL


def kdl_frame(K, T: np.ndarray):
    """A ``KDL.Frame`` from a numpy 4x4, element by element (no numpy crosses into KDL)."""
    r = [float(v) for v in T[:3, :3].ravel()]
    return K.Frame(K.Rotation(*r), K.Vector(float(T[0, 3]), float(T[1, 3]), float(T[2, 3])))


def frame_to_numpy(F) -> np.ndarray:
    """A numpy 4x4 from a ``KDL.Frame``, element by element."""
    M, p = F.M, F.p
    return np.array(
        [
            [M[0, 0], M[0, 1], M[0, 2], p[0]],
            [M[1, 0], M[1, 1], M[1, 2], p[1]],
            [M[2, 0], M[2, 1], M[2, 2], p[2]],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def jacobian_to_numpy(J, n: int) -> np.ndarray:
    """A numpy (6, n) from a ``KDL.Jacobian``, element by element."""
    return np.array([[J[i, k] for k in range(n)] for i in range(6)])


class KdlChain:
    """A PyKDL chain of icubkin chain segments, with its FK and Jacobian solvers.

    Revolute joints are ``KDL.Joint(name, origin, axis, RotAxis)`` with no offset.
    KDL's ``Segment`` stores ``joint.pose(0)^-1 f_tip`` and its pose is
    ``joint.pose(q) joint.pose(0)^-1 f_tip = Trans(o) Rot(a, q) Trans(-o) f_tip``: a KDL
    joint offset would cancel, so icubkin's offset is folded into the frame passed
    (``Trans(o) Rot(a, offset) Trans(-o) f_tip``).

    Attributes:
        K: the PyKDL module; chain, fk_solver, jac_solver; n: number of joints.
        jnt (JntArray), frame (Frame), jac (Jacobian): preallocated buffers.
    """

    def __init__(self, K, chain):
        self.K = K
        self.chain = K.Chain()
        for seg in chain.segments:
            self.chain.addSegment(self._segment(seg))
        self.n = self.chain.getNrOfJoints()
        if self.n != chain.nq:
            raise AssertionError(f"KDL chain has {self.n} joints, icubkin {chain.nq}")
        self.fk_solver = K.ChainFkSolverPos_recursive(self.chain)
        self.jac_solver = K.ChainJntToJacSolver(self.chain)
        self.jnt = K.JntArray(self.n)
        self.frame = K.Frame()
        self.jac = K.Jacobian(self.n)

    def _segment(self, seg):
        K, j = self.K, seg.joint
        if j.type == JointType.REVOLUTE:
            o = joint_point(seg)
            joint = K.Joint(j.name, K.Vector(*map(float, o)), K.Vector(*map(float, j.axis)), K.Joint.RotAxis)
            f = trans(o) @ post_frame(seg)
        elif j.type == JointType.PRISMATIC:
            joint = K.Joint(j.name, K.Vector(0.0, 0.0, 0.0), K.Vector(*map(float, j.axis)), K.Joint.TransAxis)
            f = post_frame(seg)
        else:
            joint, f = K.Joint(seg.name, K.Joint.Fixed), seg.f_tip
        return K.Segment(seg.name, joint, kdl_frame(K, f))

    def set_q(self, q: np.ndarray) -> None:
        """Copy numpy ``q`` (n,) into ``self.jnt`` element by element."""
        jnt = self.jnt
        for i, v in enumerate(q.tolist()):
            jnt[i] = v

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Tip pose (4, 4) at numpy ``q`` (n,), with both conversions."""
        self.set_q(q)
        self.fk_solver.JntToCart(self.jnt, self.frame)
        return frame_to_numpy(self.frame)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """(6, n) Jacobian at numpy ``q`` (n,), with both conversions."""
        self.set_q(q)
        self.jac_solver.JntToJac(self.jnt, self.jac)
        return jacobian_to_numpy(self.jac, self.n)


# --------------------------------------------------------------------------------------------
# plain numpy, vectorised over a batch
# --------------------------------------------------------------------------------------------
class NumpyChain:
    """Batched FK and Jacobian of an icubkin chain of revolute and fixed joints, in plain numpy.

    The tip pose is ``M_1 R_1(q_1) M_2 R_2(q_2) ... M_n R_n(q_n) M_end`` with constant
    4x4 ``M_k = Post_{k-1} Trans(o_k)`` (fixed segments folded in) and ``R_k`` the
    rotation about joint k's axis: two batched 4x4 products (``@``) per joint.
    """

    def __init__(self, chain):
        self.axes: list[np.ndarray] = []  # unit axis (3,) of each joint, in its M frame
        self.pre: list[np.ndarray] = []  # M_k (4, 4)
        acc = np.eye(4)
        for seg in chain.segments:
            j = seg.joint
            if j.type == JointType.PRISMATIC:
                raise NotImplementedError("the numpy reference handles revolute and fixed joints")
            if j.type == JointType.REVOLUTE:
                self.pre.append(acc @ trans(joint_point(seg)))
                self.axes.append(np.asarray(j.axis, dtype=float))
                acc = post_frame(seg)
            else:
                acc = acc @ seg.f_tip
        self.end = acc
        self.n = len(self.axes)

    def _rotations(self, q: np.ndarray, a: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Rodrigues: rotations (B, 4, 4) about unit ``a`` (3,) by ``q`` (B,) [rad], into ``out``."""
        c, s = np.cos(q), np.sin(q)
        k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
        out[:, :3, :3] = c[:, None, None] * np.eye(3) + s[:, None, None] * k + (1.0 - c)[:, None, None] * np.outer(a, a)
        return out

    def _walk(self, Q: np.ndarray, with_axes: bool):
        B = Q.shape[0]
        Rq = np.zeros((B, 4, 4))
        Rq[:, 3, 3] = 1.0
        T = np.broadcast_to(np.eye(4), (B, 4, 4))
        points, axes = [], []
        for k in range(self.n):
            T = T @ self.pre[k]
            if with_axes:
                points.append(T[:, :3, 3].copy())
                axes.append(T[:, :3, :3] @ self.axes[k])
            T = T @ self._rotations(Q[:, k], self.axes[k], Rq)
        return T @ self.end, points, axes

    def fk(self, Q: np.ndarray) -> np.ndarray:
        """Tip poses (B, 4, 4) for ``Q`` (B, n) [rad]."""
        return self._walk(Q, False)[0]

    def jacobian(self, Q: np.ndarray) -> np.ndarray:
        """Jacobians (B, 6, n) for ``Q`` (B, n): column k is (z_k x (p_tip - p_k), z_k)."""
        T, points, axes = self._walk(Q, True)
        tip = T[:, :3, 3]
        J = np.empty((Q.shape[0], 6, self.n))
        for k in range(self.n):
            J[:, :3, k] = np.cross(axes[k], tip - points[k])
            J[:, 3:, k] = axes[k]
        return J
