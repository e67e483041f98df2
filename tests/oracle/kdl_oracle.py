#!/usr/bin/env python3
"""The Orocos KDL oracle for icubkin's iCub: KDL's own answers, from the printed tables.

Runs under Debian's Python (``/usr/bin/python3``, ``python3-pykdl``, numpy 1.24),
never under icubkin's virtual environment, and imports nothing from icubkin: the
KDL tree is built straight from the seed's tables (``tables.py``, loaded by file
path; it imports nothing), the way the seed's section 5.1 code builds it:

- the torso: a fixed segment ``torso_base`` carrying ``T_Ro0`` turned into the
  requested frame (for Webots this is the seed's printed
  ``Rotation(0,0,-1, 1,0,0, 0,-1,0)``), then one
  ``Segment(Joint(RotZ), Frame::DH(a, alpha, d, theta))`` per table row, torso
  yaw being a ``RotZ`` joint with no frame;
- each arm hung on ``torso_yaw``: a fixed segment ``<side>_arm_base`` with that
  arm table's yaw-row DH frame, then one segment per remaining row, then a fixed
  ``<side>_hand`` (identity);
- each leg hung on the root: a fixed ``<side>_leg_base`` with the leg's ``T_Ro0``
  turned into the requested frame, the leg rows, a fixed ``<side>_foot``;
- the head (Appendix B) hung on ``torso_yaw``: ``RotAxis`` joints through the
  "Matlab coord" points, axes from the "Webots rotation" column mapped into the
  seed frame (``p_seed = W^T p_webots``) after ``HEAD_AXIS_CORRECTIONS``; every
  head frame sits at its joint with the axes of the iCub root frame at q = 0;
  ``head`` (fixed) at the eyes-tilt point, ``r_eye``/``l_eye`` (fixed) at the eye
  centres.

Frames: ``p_root = Rz(-90 deg) p_seed``, ``p_webots = W p_seed`` with
``W = [[-1,0,0],[0,0,1],[0,1,0]]``.

Only KDL types and Python floats/lists go into KDL; numpy is used for file I/O.

Usage::

    /usr/bin/python3 kdl_oracle.py REQUEST.json OUT.npz OUT_META.json

REQUEST.json::

    {"tables": "path/to/tables.py" (optional),
     "joint_names": [...],                  # the column order of every q file
     "tips": ["r_hand", ...],               # chains from the root, built segment by segment
     "based_chains": [["torso_yaw", "r_hand"], ...],   # (base, tip) for Tree.getChain
     "cases": [{"name": "root_random", "frame": "root", "q": "path.npy"}, ...]}

OUT.npz keys (``|``-separated), per case ``C``:

- ``C|tree_fk|S`` (N, 4, 4): every KDL segment S in the root frame
  (``TreeFkSolverPos_recursive`` when PyKDL has it, else
  ``ChainFkSolverPos_recursive`` on ``Tree.getChain("root", S)``);
- ``C|chain_fk|T`` (N, 4, 4), ``C|chain_jac|T`` (N, 6, n): the seed-style chain
  root -> T (built by ``Chain.addSegment``), ``ChainFkSolverPos_recursive`` and
  ``ChainJntToJacSolver``; columns in that chain's joint order (in the meta);
- ``C|tree_jac|T`` (N, 6, nq): the tree Jacobian of T, columns in the request's
  ``joint_names`` order, zero off the path (``TreeJntToJacSolver`` when present,
  else ``ChainJntToJacSolver`` on ``Tree.getChain("root", T)``);
- ``C|based_fk|B>T`` (N, 4, 4), ``C|based_fk_all|B>T`` (N, m, 4, 4),
  ``C|based_jac|B>T`` (N, 6, n): ``Tree.getChain(B, T)``.
"""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import PyKDL as KDL

HERE = Path(__file__).resolve().parent
DEFAULT_TABLES = HERE.parents[1] / "src" / "icubkin" / "robots" / "icub" / "tables.py"
ROOT = "root"

# Rotations mapping seed-frame coordinates into each frame, p_frame = R p_seed (rows).
FRAME_ROWS = {
    "root": ((0.0, 1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),  # Rz(-90 deg)
    "seed": ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    "webots": ((-1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),  # W
}
BASE_SEGMENTS = ("torso_base", "r_arm_base", "l_arm_base", "r_leg_base", "l_leg_base")


# --- small conversions (KDL <-> Python lists) ---------------------------------------------
def rotation(rows) -> KDL.Rotation:
    """A KDL rotation from its three rows (KDL's 9-number constructor is row-major)."""
    (a, b, c), (d, e, f), (g, h, i) = rows
    return KDL.Rotation(float(a), float(b), float(c), float(d), float(e), float(f), float(g), float(h), float(i))


def vector(v) -> KDL.Vector:
    return KDL.Vector(float(v[0]), float(v[1]), float(v[2]))


def frame_rows(f: KDL.Frame) -> list:
    M, p = f.M, f.p
    return [[M[i, 0], M[i, 1], M[i, 2], p[i]] for i in range(3)] + [[0.0, 0.0, 0.0, 1.0]]


def jac_rows(J: KDL.Jacobian) -> list:
    return [[J[r, c] for c in range(J.columns())] for r in range(6)]


def is_moving(joint: KDL.Joint) -> bool:
    return joint.getType() != KDL.Joint.Fixed


def chain_joint_names(chain: KDL.Chain) -> list:
    return [
        chain.getSegment(i).getJoint().getName()
        for i in range(chain.getNrOfSegments())
        if is_moving(chain.getSegment(i).getJoint())
    ]


def chain_segment_names(chain: KDL.Chain) -> list:
    return [chain.getSegment(i).getName() for i in range(chain.getNrOfSegments())]


def load_tables(path):
    spec = importlib.util.spec_from_file_location("_icub_tables_for_kdl_oracle", str(path))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# --- the model, straight from the tables ---------------------------------------------------
def t_ro0(m) -> KDL.Frame:
    """The printed T_Ro0 (translation in mm) as a KDL frame in metres."""
    return KDL.Frame(rotation([row[:3] for row in m[:3]]), vector([m[k][3] / 1000.0 for k in range(3)]))


def dh_segment(row, fixed=False) -> KDL.Segment:
    """One table row: ``Segment(Joint(RotZ), Frame::DH(a, alpha, d, theta_offset))`` (SI units)."""
    name, a, d, alpha, theta, _lo, _up = row
    f = KDL.Frame.DH(a / 1000.0, alpha * math.pi, d / 1000.0, theta * math.pi / 180.0)
    joint = KDL.Joint(name + "_fixed", KDL.Joint.Fixed) if fixed else KDL.Joint(name, KDL.Joint.RotZ)
    return KDL.Segment(name, joint, f)


class Model:
    """The KDL tree of the iCub in one frame, plus its description (name -> parent, segment)."""

    def __init__(self, tables, frame: str):
        self.tables = tables
        self.frame = frame
        self.R = rotation(FRAME_ROWS[frame])
        self.tree = KDL.Tree(ROOT)
        self.parent: dict = {}
        self.segments: dict = {}
        self.order: list = []
        self.limits: dict = {}
        self._build()

    def add(self, seg: KDL.Segment, parent: str):
        name = seg.getName()
        if name in self.segments:
            raise RuntimeError(f"duplicate segment {name!r}")
        if not self.tree.addSegment(seg, parent):
            raise RuntimeError(f"KDL refused segment {name!r} on {parent!r}")
        self.parent[name] = parent
        self.segments[name] = seg
        self.order.append(name)

    def path(self, tip: str) -> list:
        """Segment names from the root to ``tip`` (root excluded)."""
        out = []
        while tip != ROOT:
            out.append(tip)
            tip = self.parent[tip]
        return out[::-1]

    def chain_from_root(self, tip: str) -> KDL.Chain:
        """The seed-style chain root -> tip, segment by segment with ``Chain.addSegment``."""
        chain = KDL.Chain()
        for name in self.path(tip):
            chain.addSegment(self.segments[name])
        return chain

    def _row_limits(self, table):
        d2r = math.pi / 180.0
        for name, _a, _d, _alpha, _th, lo, up in table:
            self.limits.setdefault(name, (min(lo, up) * d2r, max(lo, up) * d2r))

    def _build(self):
        t = self.tables
        R = self.R
        # torso: fixed base (T_Ro0 turned into the frame), pitch, roll, yaw without a frame
        self.add(
            KDL.Segment(
                "torso_base", KDL.Joint("torso_base_fixed", KDL.Joint.Fixed), KDL.Frame(R) * t_ro0(t.T_RO0_ARMS)
            ),
            ROOT,
        )
        parent = "torso_base"
        for row in t.TORSO:
            self.add(dh_segment(row), parent)
            parent = row[0]
        self.add(KDL.Segment("torso_yaw", KDL.Joint("torso_yaw", KDL.Joint.RotZ), KDL.Frame.Identity()), parent)
        self._row_limits(t.TORSO)
        self._row_limits(t.RIGHT_ARM)
        # arms: the yaw row's frame on a fixed segment, then the arm rows, then the hand
        for side, table in (("r", t.RIGHT_ARM), ("l", t.LEFT_ARM)):
            yaw, *rows = table
            if yaw[0] != "torso_yaw":
                raise RuntimeError(f"the first row of the {side} arm table is {yaw[0]!r}, not torso_yaw")
            base = dh_segment(yaw, fixed=True)
            self.add(KDL.Segment(f"{side}_arm_base", base.getJoint(), base.getFrameToTip()), "torso_yaw")
            parent = f"{side}_arm_base"
            for row in rows:
                self.add(dh_segment(row), parent)
                parent = row[0]
            self.add(KDL.Segment(f"{side}_hand"), parent)
            self._row_limits(rows)
        # legs on the root
        for side, table, T in (("r", t.RIGHT_LEG, t.T_RO0_RIGHT_LEG), ("l", t.LEFT_LEG, t.T_RO0_LEFT_LEG)):
            self.add(
                KDL.Segment(
                    f"{side}_leg_base", KDL.Joint(f"{side}_leg_base_fixed", KDL.Joint.Fixed), KDL.Frame(R) * t_ro0(T)
                ),
                ROOT,
            )
            parent = f"{side}_leg_base"
            for row in table:
                self.add(dh_segment(row), parent)
                parent = row[0]
            self.add(KDL.Segment(f"{side}_foot"), parent)
            self._row_limits(table)
        self._head()

    def _head(self):
        t = self.tables
        R = self.R
        W = rotation(FRAME_ROWS["webots"])
        C = rotation(FRAME_ROWS["root"])
        # torso yaw's pose at q = 0, from KDL itself
        chain = self.chain_from_root("torso_yaw")
        f_ty = KDL.Frame()
        if KDL.ChainFkSolverPos_recursive(chain).JntToCart(KDL.JntArray(chain.getNrOfJoints()), f_ty) != 0:
            raise RuntimeError("KDL FK of torso_yaw failed")
        absolute = {"torso_yaw": f_ty}  # q = 0 poses in the requested frame
        rows = {}
        for name, pos, _trans, axis in t.APPENDIX_B["head"]:
            axis = t.HEAD_AXIS_CORRECTIONS.get(name, axis)
            # seed frame -> requested frame; Webots axes -> seed frame: p_seed = W^T p_webots
            rows[name] = (R * vector(pos), R * (W.Inverse() * vector(axis)))
        frame_rot = R * C.Inverse()  # axes of the iCub root frame, seen in the requested frame

        def hang(name, parent, joint_row=None, at=None):
            p_abs, axis_abs = rows[joint_row if joint_row else at]
            Fp = absolute[parent]
            Fc = KDL.Frame(frame_rot, p_abs)
            absolute[name] = Fc
            Fp_inv = Fp.Inverse()
            f_tip = Fp_inv * Fc
            if joint_row is None:
                seg = KDL.Segment(name, KDL.Joint(name + "_fixed", KDL.Joint.Fixed), f_tip)
            else:
                joint = KDL.Joint(name, Fp_inv * p_abs, Fp_inv.M * axis_abs, KDL.Joint.RotAxis)
                seg = KDL.Segment(name, joint, f_tip)
                lo, up = t.HEAD_LIMITS[name]
                self.limits[name] = (min(lo, up) * math.pi / 180.0, max(lo, up) * math.pi / 180.0)
            self.add(seg, parent)

        hang("neck_pitch", "torso_yaw", "neck_pitch")
        hang("neck_roll", "neck_pitch", "neck_roll")
        hang("neck_yaw", "neck_roll", "neck_yaw")
        hang("head", "neck_yaw", at="eyes_tilt")
        hang("eyes_tilt", "head", "eyes_tilt")
        for eye in ("r", "l"):
            hang(f"{eye}_eye_version", "eyes_tilt", f"{eye}_eye_version")
            hang(f"{eye}_eye_vergence", f"{eye}_eye_version", f"{eye}_eye_vergence")
            hang(f"{eye}_eye", f"{eye}_eye_vergence", at=f"{eye}_eye_vergence")

    @property
    def joint_names(self) -> list:
        return [n for n in self.order if is_moving(self.segments[n].getJoint())]


# --- evaluation ----------------------------------------------------------------------------
class ChainEval:
    """FK and Jacobian solvers of one KDL chain, fed from rows of q in the request's order."""

    def __init__(self, chain: KDL.Chain, col: dict):
        self.chain = chain
        self.joints = chain_joint_names(chain)
        self.segments = chain_segment_names(chain)
        missing = [j for j in self.joints if j not in col]
        if missing:
            raise RuntimeError(f"KDL joints {missing} are not in the request's joint_names")
        self.cols = [col[j] for j in self.joints]
        self.fk = KDL.ChainFkSolverPos_recursive(chain)
        self.jac = KDL.ChainJntToJacSolver(chain)

    def q(self, row: list) -> KDL.JntArray:
        q = KDL.JntArray(len(self.cols))
        for k, c in enumerate(self.cols):
            q[k] = row[c]
        return q

    def pose(self, q: KDL.JntArray, segment_nr: int = -1) -> list:
        f = KDL.Frame()
        rc = self.fk.JntToCart(q, f, segment_nr)
        if rc != 0:
            raise RuntimeError(f"ChainFkSolverPos_recursive returned {rc}")
        return frame_rows(f)

    def jacobian(self, q: KDL.JntArray) -> list:
        J = KDL.Jacobian(len(self.cols))
        rc = self.jac.JntToJac(q, J)
        if rc != 0:
            raise RuntimeError(f"ChainJntToJacSolver returned {rc}")
        return jac_rows(J)


def tree_index_by_probing(model: Model, solver_pose) -> dict:
    """Tree q index -> joint name, for KDL's tree solvers (their q follows KDL's internal index).

    Each index is moved alone; the moving segment nearest the root is the one of that joint.
    """
    n = model.tree.getNrOfJoints()
    zero = {s: solver_pose(KDL.JntArray(n), s) for s in model.order}
    out = {}
    for k in range(n):
        q = KDL.JntArray(n)
        q[k] = 0.7
        moved = {
            s
            for s in model.order
            if max(abs(a - b) for ra, rb in zip(solver_pose(q, s), zero[s]) for a, b in zip(ra, rb)) > 1e-9
        }
        top = [s for s in moved if model.parent[s] not in moved]
        if len(top) != 1 or not is_moving(model.segments[top[0]].getJoint()):
            raise RuntimeError(f"cannot tell which joint KDL's tree index {k} is: {sorted(top)}")
        out[k] = model.segments[top[0]].getJoint().getName()
    return out


def run(request: dict):
    tables = load_tables(request.get("tables") or DEFAULT_TABLES)
    joint_names = list(request["joint_names"])
    col = {n: i for i, n in enumerate(joint_names)}
    tips = list(request["tips"])
    based = [tuple(b) for b in request.get("based_chains", [])]
    out: dict = {}
    meta: dict = {
        "kdl": {
            "TreeFkSolverPos_recursive": hasattr(KDL, "TreeFkSolverPos_recursive"),
            "TreeJntToJacSolver": hasattr(KDL, "TreeJntToJacSolver"),
        },
        "numpy": np.__version__,
        "python": sys.version.split()[0],
        "frames": {},
    }
    models = {}
    for case in request["cases"]:
        frame = case["frame"]
        if frame not in models:
            m = Model(tables, frame)
            ev = {
                "tree": {s: ChainEval(m.tree.getChain(ROOT, s), col) for s in m.order},
                "chain": {t: ChainEval(m.chain_from_root(t), col) for t in tips},
                "based": {},
            }
            for b, t in based:
                ch = m.tree.getChain(b, t)
                if ch.getNrOfSegments() == 0:
                    raise RuntimeError(f"Tree.getChain({b!r}, {t!r}) is empty")
                ev["based"][f"{b}>{t}"] = ChainEval(ch, col)
            tree_fk = tree_jac = None
            if meta["kdl"]["TreeFkSolverPos_recursive"]:
                tree_fk = KDL.TreeFkSolverPos_recursive(m.tree)

                def tree_pose(q, s, _fk=tree_fk):
                    f = KDL.Frame()
                    if _fk.JntToCart(q, f, s) < 0:
                        raise RuntimeError(f"TreeFkSolverPos_recursive failed on {s!r}")
                    return frame_rows(f)

                tree_index = tree_index_by_probing(m, tree_pose)
                ev["tree_cols"] = [col[tree_index[k]] for k in range(m.tree.getNrOfJoints())]
                ev["tree_pose"] = tree_pose
                if meta["kdl"]["TreeJntToJacSolver"]:
                    tree_jac = KDL.TreeJntToJacSolver(m.tree)
                    ev["tree_jac"] = tree_jac
                    ev["tree_index"] = tree_index
            models[frame] = (m, ev)
            chain_info = {t: {"joints": e.joints, "segments": e.segments} for t, e in ev["chain"].items()}
            based_info = {k: {"joints": e.joints, "segments": e.segments} for k, e in ev["based"].items()}
            meta["frames"][frame] = {
                "segments": m.order,
                "parents": m.parent,
                "joint_names": m.joint_names,
                "base_segments": list(BASE_SEGMENTS),
                "limits": m.limits,
                "tree_nr_of_joints": m.tree.getNrOfJoints(),
                "tree_nr_of_segments": m.tree.getNrOfSegments(),
                "chains": chain_info,
                "based": based_info,
                "tree_fk_method": (
                    "TreeFkSolverPos_recursive" if tree_fk else "getChain(root, S) + ChainFkSolverPos_recursive"
                ),
                "tree_jac_method": "TreeJntToJacSolver" if tree_jac else "getChain(root, T) + ChainJntToJacSolver",
            }
        m, ev = models[frame]
        Q = np.load(case["q"])
        if Q.ndim != 2 or Q.shape[1] != len(joint_names):
            raise RuntimeError(f"q of case {case['name']!r} has shape {Q.shape}, expected (N, {len(joint_names)})")
        rows = Q.tolist()
        name = case["name"]
        nq = len(joint_names)

        # tree FK of every segment
        for s in m.order:
            e = ev["tree"][s]
            if "tree_pose" in ev:
                cols = ev["tree_cols"]
                poses = []
                for r in rows:
                    q = KDL.JntArray(len(cols))
                    for k, c in enumerate(cols):
                        q[k] = r[c]
                    poses.append(ev["tree_pose"](q, s))
            else:
                poses = [e.pose(e.q(r)) for r in rows]
            out[f"{name}|tree_fk|{s}"] = np.array(poses, dtype=np.float64)

        # seed-style chains root -> tip
        for t in tips:
            e = ev["chain"][t]
            fks, jacs = [], []
            for r in rows:
                q = e.q(r)
                fks.append(e.pose(q))
                jacs.append(e.jacobian(q))
            out[f"{name}|chain_fk|{t}"] = np.array(fks, dtype=np.float64)
            out[f"{name}|chain_jac|{t}"] = np.array(jacs, dtype=np.float64).reshape(len(rows), 6, len(e.cols))

        # tree Jacobians of the tips, columns in the request's order
        for t in tips:
            J = np.zeros((len(rows), 6, nq))
            if "tree_jac" in ev:
                cols = ev["tree_cols"]
                for i, r in enumerate(rows):
                    q = KDL.JntArray(len(cols))
                    for k, c in enumerate(cols):
                        q[k] = r[c]
                    Jk = KDL.Jacobian(len(cols))
                    if ev["tree_jac"].JntToJac(q, Jk, t) < 0:
                        raise RuntimeError(f"TreeJntToJacSolver failed on {t!r}")
                    J[i][:, cols] = np.array(jac_rows(Jk))
            else:
                e = ev["tree"][t]
                for i, r in enumerate(rows):
                    J[i][:, e.cols] = np.array(e.jacobian(e.q(r))).reshape(6, len(e.cols))
            out[f"{name}|tree_jac|{t}"] = J

        # chains from Tree.getChain(base, tip)
        for key, e in ev["based"].items():
            fks, alls, jacs = [], [], []
            nseg = len(e.segments)
            for r in rows:
                q = e.q(r)
                fks.append(e.pose(q))
                alls.append([e.pose(q, k + 1) for k in range(nseg)])
                jacs.append(e.jacobian(q))
            out[f"{name}|based_fk|{key}"] = np.array(fks, dtype=np.float64)
            out[f"{name}|based_fk_all|{key}"] = np.array(alls, dtype=np.float64)
            out[f"{name}|based_jac|{key}"] = np.array(jacs, dtype=np.float64).reshape(len(rows), 6, len(e.cols))
    return out, meta


def main(argv):
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    with open(argv[1]) as fh:
        request = json.load(fh)
    out, meta = run(request)
    np.savez(argv[2], **out)
    with open(argv[3], "w") as fh:
        json.dump(meta, fh)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
