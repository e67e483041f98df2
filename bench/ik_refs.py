"""Reference inverse-kinematics solvers for the IK benchmark, built from icubkin's own chains.

Each adapter is built programmatically from an icubkin :class:`Chain` so that
every library solves *the same* kinematic model (``bench_ik.py`` checks each
one's forward kinematics against icubkin's to 1e-12 before anything is timed):

- :class:`RtbLM`: roboticstoolbox-python's C++ Levenberg-Marquardt
  (``ETS.ik_LM``) on an ``ETS`` of constant ``SE3`` transforms and ``Rz``
  joints (each joint frame turned so that its axis is z);
- :class:`TracIk`: TRAC-IK (``pytracik``) on a URDF written from the chain
  (:func:`urdf_of_chain`) into a temporary folder;
- :class:`KdlNrJl`: KDL's ``ChainIkSolverPos_NR_JL`` with
  ``ChainIkSolverVel_pinv`` on the PyKDL chain of ``kinematics_refs.KdlChain``
  (Debian's python3-pykdl; only KDL types and Python floats cross into it);
- :class:`IkPy`: ikpy's ``Chain.inverse_kinematics_frame`` (scipy least
  squares) on ``URDFLink`` objects.

Every adapter has

- ``fk(q) -> (4, 4)``: the library's own forward kinematics (for the equivalence check);
- ``prepare(T) -> p``: the per-target conversion to the library's target type, done
  *outside* the timed call;
- ``call(p) -> raw``: the timed call, the library's solver and nothing else that can be
  done before or after it;
- ``result(raw) -> (q (n,) or None, claimed, info)``: read back after the timer stopped
  (right after the call, before the next one): the answer, the library's own success
  flag (None when it has none) and what else it says. A ``None`` q means the library
  gave no answer. The benchmark verifies every answer with icubkin's FK and never
  trusts ``claimed``.

Conventions (icubkin's): metres, radians, 4x4 homogeneous poses, q in
icubkin's joint order. A segment's pose is ``Trans(o) Rot(a, q + offset)
Trans(-o) f_tip = Trans(o) Rot(a, q) Post`` (see ``kinematics_refs.post_frame``).
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from icubkin import JointType

import kinematics_refs as krefs
from kinematics_refs import joint_point, post_frame, trans, z_to_axis


# --------------------------------------------------------------------------------------------
# the chain as a list of (constant frame, joint) steps
# --------------------------------------------------------------------------------------------
def joint_steps(chain) -> tuple[list[tuple[np.ndarray, np.ndarray, float, float]], np.ndarray]:
    """The chain as ``M_1 R_1(q_1) M_2 R_2(q_2) ... M_n R_n(q_n) M_end``.

    Returns ``([(M_k (4, 4), axis_k (3,), lower_k, upper_k), ...], M_end (4, 4))``; fixed
    segments are folded into the constant frames. Revolute and fixed joints only.
    """
    steps = []
    acc = np.eye(4)
    for seg in chain.segments:
        j = seg.joint
        if j.type == JointType.PRISMATIC:
            raise NotImplementedError("the IK references handle revolute and fixed joints")
        if j.type == JointType.REVOLUTE:
            steps.append(
                (acc @ trans(joint_point(seg)), np.asarray(j.axis, dtype=float), float(j.lower), float(j.upper))
            )
            acc = post_frame(seg)
        else:
            acc = acc @ seg.f_tip
    return steps, acc


def rpy_of(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw (``R = Rz(yaw) Ry(pitch) Rx(roll)``) of a rotation (3, 3); yaw = 0 at gimbal lock."""
    cp = math.hypot(R[0, 0], R[1, 0])
    if cp > 1e-9:
        return math.atan2(R[2, 1], R[2, 2]), math.atan2(-R[2, 0], cp), math.atan2(R[1, 0], R[0, 0])
    # cos(pitch) = 0: with yaw = 0, R = Ry(p) Rx(r), so R[1, 1] = cos r and R[1, 2] = -sin r
    return math.atan2(-R[1, 2], R[1, 1]), math.atan2(-R[2, 0], cp), 0.0


def quat_of(R: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of a rotation (3, 3), Shepperd's method (precise to ~1e-16)."""
    t = R[0, 0] + R[1, 1] + R[2, 2]
    if t > 0.0:
        s = 2.0 * math.sqrt(t + 1.0)
        return (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, 0.25 * s
    i = int(np.argmax([R[0, 0], R[1, 1], R[2, 2]]))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2.0 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
    q = [0.0, 0.0, 0.0]
    q[i] = 0.25 * s
    q[j] = (R[j, i] + R[i, j]) / s
    q[k] = (R[k, i] + R[i, k]) / s
    w = (R[k, j] - R[j, k]) / s
    return q[0], q[1], q[2], w


# --------------------------------------------------------------------------------------------
# URDF
# --------------------------------------------------------------------------------------------
BASE_LINK = "ik_base"


def _f(x: float) -> str:
    return repr(float(x))


def _origin(T: np.ndarray) -> str:
    r, p, y = rpy_of(T[:3, :3])
    return f'<origin xyz="{_f(T[0, 3])} {_f(T[1, 3])} {_f(T[2, 3])}" rpy="{_f(r)} {_f(p)} {_f(y)}"/>'


def urdf_of_chain(chain, name: str = "icubkin_chain") -> tuple[str, str, str]:
    """A URDF (text) of a chain of revolute and fixed joints; returns ``(urdf, base link, tip link)``.

    Joint k's origin is ``M_k`` of :func:`joint_steps`, its axis icubkin's; a last fixed
    joint carries ``M_end`` to the tip link (named after the chain's tip segment).
    Floats are written with ``repr`` (round-trip exact).
    """
    steps, end = joint_steps(chain)
    out = ['<?xml version="1.0"?>', f'<robot name="{name}">', f'  <link name="{BASE_LINK}"/>']
    parent = BASE_LINK
    names = chain.joint_names
    for (M, a, lo, up), jn in zip(steps, names):
        child = f"{jn}__link"
        out += [
            f'  <link name="{child}"/>',
            f'  <joint name="{jn}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{child}"/>',
            f"    {_origin(M)}",
            f'    <axis xyz="{_f(a[0])} {_f(a[1])} {_f(a[2])}"/>',
            f'    <limit lower="{_f(lo)}" upper="{_f(up)}" effort="100.0" velocity="10.0"/>',
            "  </joint>",
        ]
        parent = child
    tip = chain.tip_name or "tip"
    out += [
        f'  <link name="{tip}"/>',
        f'  <joint name="{tip}__fixed" type="fixed">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{tip}"/>',
        f"    {_origin(end)}",
        "  </joint>",
        "</robot>",
    ]
    return "\n".join(out) + "\n", BASE_LINK, tip


# --------------------------------------------------------------------------------------------
# roboticstoolbox-python: ETS.ik_LM (C++)
# --------------------------------------------------------------------------------------------
class RtbLM:
    """roboticstoolbox-python ``ETS.ik_LM`` on an ETS equivalent to an icubkin chain.

    The ETS is ``SE3(M_1 Z_1) Rz(q_1) SE3(Z_1^T M_2 Z_2) Rz(q_2) ... SE3(Z_n^T M_end)`` with
    ``Z_k`` a rotation whose z axis is joint k's axis (:func:`kinematics_refs.z_to_axis`);
    the joint limits are the ``qlim`` of the ``Rz`` (used by ``ik_LM`` for its random restarts
    and its joint-limit check).

    Args:
        q0: (n,) initial q of the first search.
        ilimit, slimit, tol, k, method: ``ik_LM``'s (iterations per search, searches,
            threshold on ``E = 0.5 e^T e``, damping gain, damping method).
    """

    def __init__(
        self,
        chain,
        q0,
        *,
        ilimit: int = 30,
        slimit: int = 100,
        tol: float = 1e-12,
        k: float = 1.0,
        method: str = "chan",
    ):
        import roboticstoolbox as rtb
        from spatialmath import SE3

        self.rtb = rtb
        steps, end = joint_steps(chain)
        ets = []
        carry = np.eye(4)
        for jk, (M, a, lo, up) in enumerate(steps):
            Z = z_to_axis(a)
            ets.append(rtb.ET.SE3(SE3(carry @ M @ Z, check=False)))
            ets.append(rtb.ET.Rz(jindex=jk, qlim=np.array([lo, up])))
            carry = Z.T
        ets.append(rtb.ET.SE3(SE3(carry @ end, check=False)))
        self.ets = rtb.ETS(ets)
        if self.ets.n != chain.nq:
            raise AssertionError(f"ETS has {self.ets.n} joints, icubkin {chain.nq}")
        self.q0 = np.ascontiguousarray(q0, dtype=np.float64)
        self.opts = dict(ilimit=ilimit, slimit=slimit, tol=tol, joint_limits=True, k=k, method=method)
        self.n = chain.nq

    def fk(self, q: np.ndarray) -> np.ndarray:
        return self.ets.fkine(q).A

    def prepare(self, T: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(T, dtype=np.float64)

    def call(self, T: np.ndarray):
        return self.ets.ik_LM(T, q0=self.q0, **self.opts)

    @staticmethod
    def result(sol):
        info = {"iterations": int(sol.iterations), "searches": int(sol.searches), "residual": float(sol.residual)}
        return np.asarray(sol.q, dtype=float), bool(sol.success), info

    def raw_entry(self):
        """``(call, result)`` for the C++ entry point ``fknm.IK_LM_c`` without ``ETS.ik_LM``'s Python
        wrapper (argument checks, building the ``IKSolution``): what the wrapper costs."""
        try:
            from roboticstoolbox.ets.fknm import IK_LM_c  # 1.5
        except ImportError:
            from roboticstoolbox.fknm import IK_LM_c  # 1.1

        o, fknm, q0 = self.opts, self.ets._fknm, self.q0
        args = (o["ilimit"], o["slimit"], o["tol"], o["joint_limits"], None, o["k"], o["method"])

        def call(T):
            return IK_LM_c(fknm, T, q0, *args)

        def result(raw):
            q, ok, it, searches, residual = raw
            return (
                np.asarray(q, dtype=float),
                bool(ok),
                {"iterations": int(it), "searches": int(searches), "residual": float(residual)},
            )

        return call, result

    @property
    def version(self) -> str:
        return self.rtb.__version__


# --------------------------------------------------------------------------------------------
# TRAC-IK (pytracik)
# --------------------------------------------------------------------------------------------
class TracIk:
    """TRAC-IK (``pytracik.TRAC_IK``) on a URDF written from an icubkin chain.

    Args:
        q0: (n,) seed.
        timeout [s], epsilon, solve_type: TRAC-IK's (``"Speed"``, ``"Distance"``, ``"Manip1"``,
            ``"Manip2"``). ``epsilon`` bounds each component of the twist error.
    """

    def __init__(self, chain, q0, *, timeout: float = 0.005, epsilon: float = 1e-6, solve_type: str = "Speed"):
        import pytracik

        self.pt = pytracik
        self.urdf, base, tip = urdf_of_chain(chain)
        with tempfile.TemporaryDirectory() as d:  # written to a file, as a user would; pytracik reads the text
            path = Path(d) / "chain.urdf"
            path.write_text(self.urdf)
            text = path.read_text()
        self.solver = pytracik.TRAC_IK(
            base, tip, text, float(timeout), float(epsilon), getattr(pytracik.SolveType, solve_type)
        )
        self.n = pytracik.get_num_joints(self.solver)
        if self.n != chain.nq:
            raise AssertionError(f"TRAC-IK chain has {self.n} joints, icubkin {chain.nq}")
        # the URDF path stores the limits rounded to float32 (off by up to 4e-8 rad): set them exactly
        pytracik.set_joint_limits(self.solver, [float(v) for v in chain.lower], [float(v) for v in chain.upper])
        lo = np.array(pytracik.get_joint_lower_bounds(self.solver))
        up = np.array(pytracik.get_joint_upper_bounds(self.solver))
        if np.max(np.abs(lo - chain.lower)) > 1e-12 or np.max(np.abs(up - chain.upper)) > 1e-12:
            raise AssertionError("TRAC-IK joint limits differ from icubkin's")
        self.q0 = np.ascontiguousarray(q0, dtype=np.float64)
        self.timeout, self.epsilon, self.solve_type = timeout, epsilon, solve_type

    def fk(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(self.pt.fk(self.solver, np.ascontiguousarray(q, dtype=np.float64)))

    def prepare(self, T: np.ndarray) -> tuple[float, ...]:
        """(x, y, z, qx, qy, qz, qw) floats: the quaternion is computed outside the timed call."""
        return (float(T[0, 3]), float(T[1, 3]), float(T[2, 3]), *quat_of(T[:3, :3]))

    def call(self, p: tuple[float, ...]):
        return self.pt.ik(self.solver, self.q0, *p)

    @staticmethod
    def result(r):
        """TRAC-IK's return code ``r[0]`` (< 0: no solution found in time; its q is then no answer)."""
        code = int(r[0])
        return (None if code < 0 else np.asarray(r[1:], dtype=float)), code >= 0, {"code": code}


# --------------------------------------------------------------------------------------------
# KDL: ChainIkSolverPos_NR_JL
# --------------------------------------------------------------------------------------------
class KdlNrJl:
    """KDL's ``ChainIkSolverPos_NR_JL(chain, q_min, q_max, fk, ChainIkSolverVel_pinv, maxiter, eps)``.

    The chain is :class:`kinematics_refs.KdlChain`'s (icubkin's offset folded into the segment
    frame, since a KDL joint offset cancels). The target ``Frame`` is built outside the timed
    call; the timed call is ``CartToJnt(q_init, frame, q_out)`` alone (q_out is read back after).
    """

    def __init__(self, K, chain, q0, *, maxiter: int = 500, eps: float = 1e-6):
        self.K = K
        self.kc = krefs.KdlChain(K, chain)
        n = self.n = self.kc.n
        self.qmin, self.qmax, self.qinit, self.qout = (K.JntArray(n) for _ in range(4))
        for i in range(n):
            self.qmin[i], self.qmax[i] = float(chain.lower[i]), float(chain.upper[i])
            self.qinit[i] = float(q0[i])
        self.vel = K.ChainIkSolverVel_pinv(self.kc.chain)
        self.solver = K.ChainIkSolverPos_NR_JL(
            self.kc.chain, self.qmin, self.qmax, self.kc.fk_solver, self.vel, int(maxiter), float(eps)
        )
        self.maxiter, self.eps = maxiter, eps

    def fk(self, q: np.ndarray) -> np.ndarray:
        return self.kc.fk(q)

    def prepare(self, T: np.ndarray):
        return krefs.kdl_frame(self.K, T)

    def call(self, F) -> int:
        return self.solver.CartToJnt(self.qinit, F, self.qout)

    def result(self, code: int):
        """``q_out`` (KDL's last iterate, also after a failure: verified like any answer) and the code
        (0: converged, -5: E_MAX_ITERATIONS_EXCEEDED, ...)."""
        qo = self.qout
        return np.array([qo[i] for i in range(self.n)]), code >= 0, {"code": int(code)}


# --------------------------------------------------------------------------------------------
# ikpy
# --------------------------------------------------------------------------------------------
class IkPy:
    """ikpy ``Chain.inverse_kinematics_frame(T, initial_position, orientation_mode="all")``.

    Links: an ``OriginLink``, one revolute ``URDFLink`` per joint (origin = ``M_k`` as
    translation + rpy, rotation axis, bounds) and a fixed ``URDFLink`` with ``M_end``.
    """

    def __init__(self, chain, q0, **ik_kwargs):
        import ikpy
        from ikpy.chain import Chain
        from ikpy.link import OriginLink, URDFLink

        self.ikpy = ikpy
        steps, end = joint_steps(chain)
        links = [OriginLink()]
        for (M, a, lo, up), jn in zip(steps, chain.joint_names):
            links.append(URDFLink(jn, M[:3, 3].copy(), np.array(rpy_of(M[:3, :3])), rotation=a.copy(), bounds=(lo, up)))
        links.append(URDFLink("tip", end[:3, 3].copy(), np.array(rpy_of(end[:3, :3])), joint_type="fixed"))
        mask = [False] + [True] * len(steps) + [False]
        self.chain = Chain(links, active_links_mask=mask, name="icubkin_chain")
        self.n = len(steps)
        self.q0_full = np.concatenate([[0.0], np.asarray(q0, dtype=float), [0.0]])
        self.kwargs = {"orientation_mode": "all", **ik_kwargs}

    def fk(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(self.chain.forward_kinematics(np.concatenate([[0.0], q, [0.0]])))

    def prepare(self, T: np.ndarray) -> np.ndarray:
        return np.array(T, dtype=float)

    def call(self, T: np.ndarray):
        return self.chain.inverse_kinematics_frame(T, initial_position=self.q0_full, **self.kwargs)

    @staticmethod
    def result(full):
        """ikpy returns the configuration of every link (origin and tip included) and no success flag."""
        return np.asarray(full[1:-1], dtype=float), None, None

    @property
    def version(self) -> str:
        return self.ikpy.__version__


import_kdl = krefs.import_kdl
