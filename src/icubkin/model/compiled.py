"""The compiled model: a chain or tree as frozen flat arrays (pinocchio's *Model*).

``icubkin.compile(chain_or_tree)`` returns a :class:`Model`; it is cached on the immutable
description, so compiling twice costs nothing and a model can never go stale. Segments are in
topological order. The kernels read two arrays:

- ``ints`` (m, 3) int64: parent index (-1 for the base), :class:`StepCode`, column of ``q``
  (-1 for a fixed joint);
- ``geo`` (m, 18) float64: the joint's origin (3) and unit axis (3) in the segment's root frame,
  then the *post* frame (rotation 3x3 row-major, translation 3) such that the tip is
  ``Trans(origin) Motion(axis, q) Post``. For ``StepCode.DH`` the first six numbers are
  ``(cos offset, sin offset, a, d, cos alpha, sin alpha)`` instead.

Two arrays, not seven, because numba pays per argument when it unboxes a call. The joint offset
is folded into ``Post`` (rotations about one axis commute), so kernels never see it. Named,
read-only views of the same numbers (``parents``, ``step_codes``, ``q_columns``, ``axes``,
``origins``, ``post``) are properties.

Frames: every pose a model's functions return is in its base frame ``base_name`` (a chain's
base, a tree's root, or ``world`` for a floating base). Units: metres and radians.

Masses: ``kernel_inertia`` (m + 1, 4) float64 holds each segment's mass [kg] and centre of mass
in its tip frame [m] (zeros for a segment without an inertia), then one row for the *base body*:
the mass fixed to the base frame (a fixed-base tree's root link) and its centre of mass in the
base frame. :meth:`Model.mass_model` folds fixed segments into their moving ancestors for the
centre-of-mass kernels (:mod:`icubkin.kernels.com`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum, IntEnum
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import spatial
from ..errors import ArgumentTypeError, ShapeError, UnknownNameError
from ._names import columns_of, q_array
from .inertia import Inertia
from .joint import JointType
from .segment import Segment

if TYPE_CHECKING:
    from .chain import Chain
    from .tree import Tree

__all__ = ["StepCode", "ModelKind", "Model", "compile", "compile_segments", "fold_fixed", "post_frame"]


class StepCode(IntEnum):
    """How a kernel steps over one segment: the joint types, and two cheaper forms of a revolute joint.

    ``FIXED``, ``REVOLUTE``, ``PRISMATIC`` equal :class:`JointType`'s values. ``REVOLUTE_Z`` is a
    revolute joint about z through the origin (a quarter of the general rotation's arithmetic);
    ``DH`` is moreover a standard DH row ``Rz(q + offset) Tz(d) Tx(a) Rx(alpha)`` (half again).
    This enum is the only definition of the codes; the kernels read its values.
    """

    FIXED = int(JointType.FIXED)
    REVOLUTE = int(JointType.REVOLUTE)
    PRISMATIC = int(JointType.PRISMATIC)
    REVOLUTE_Z = 3
    DH = 4


class ModelKind(str, Enum):
    """A chain's model (one serial path, ``tip_name`` set) or a tree's (tips are named per call)."""

    CHAIN = "chain"
    TREE = "tree"


def _readonly(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.setflags(write=False)
    return v


@dataclass(frozen=True, eq=False)
class Model:
    """A compiled chain or tree (see the module docstring).

    Attributes:
        kind: :class:`ModelKind`.
        base_name: the frame every pose is expressed in.
        segment_names: (m,) names, in the order of the arrays.
        joint_names: (nq,) the moving joints in ``q`` order.
        lower, upper: (nq,) joint limits [rad or m], read-only.
        tip_name: a chain's tip segment (its base frame when it has no segment); None for a tree.
        floating_base: a tree whose root joins ``world`` by six joints (``base_x .. base_roll``).
        kernel_ints, kernel_geo: the arrays as the kernels receive them (writable flags, because numba
            dispatches read-only arrays measurably slower; never written). Use ``ints``/``geo`` to read.
        segments: the (possibly folded) segments the arrays were compiled from.
        base_inertia: the body fixed to the base frame (a fixed-base tree's root link), expressed in
            the base frame, or None.
        kernel_inertia: (m + 1, 4) per segment (mass [kg], centre of mass in its tip frame [m]), and
            last the base body's (mass, centre of mass in the base frame); see the module docstring.
    """

    kind: ModelKind
    base_name: str
    segment_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    kernel_ints: np.ndarray = field(repr=False)
    kernel_geo: np.ndarray = field(repr=False)
    segments: tuple[Segment, ...] = field(repr=False)
    tip_name: str | None = None
    floating_base: bool = False
    base_inertia: Inertia | None = field(default=None, repr=False)
    kernel_inertia: np.ndarray = field(default_factory=lambda: np.zeros((1, 4)), repr=False)
    #: per-model caches of the layers above (tip paths, bound kernels, stacked IK paths, reach
    #: bounds), keyed by a name each layer owns; filled on first use, dropped when pickled.
    cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def __getstate__(self):
        state = dict(self.__dict__)
        state["cache"] = {}
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)

    # --- sizes and named views --------------------------------------------------------------------
    @property
    def nq(self) -> int:
        """Length of ``q`` (the moving joints)."""
        return len(self.joint_names)

    @property
    def nsegments(self) -> int:
        return len(self.segment_names)

    @property
    def ints(self) -> np.ndarray:
        """(m, 3) int64 read-only: parent, :class:`StepCode`, q column."""
        return _readonly(self.kernel_ints)

    @property
    def geo(self) -> np.ndarray:
        """(m, 18) float64 read-only: origin, axis, post rotation (row-major), post translation."""
        return _readonly(self.kernel_geo)

    @property
    def parents(self) -> np.ndarray:
        """(m,) parent segment index, -1 for a segment hung on the base frame."""
        return self.ints[:, 0]

    @property
    def step_codes(self) -> np.ndarray:
        """(m,) :class:`StepCode` values."""
        return self.ints[:, 1]

    @property
    def joint_types(self) -> tuple[JointType, ...]:
        """(m,) the :class:`JointType` of each segment's joint."""
        return tuple(s.joint.type for s in self.segments)

    @property
    def q_columns(self) -> np.ndarray:
        """(m,) the column of ``q`` that moves each segment, -1 for a fixed joint."""
        return self.ints[:, 2]

    @property
    def origins(self) -> np.ndarray:
        """(m, 3) a point on each joint's axis in its segment's root frame [m]."""
        return np.array([s.joint.origin for s in self.segments]).reshape(-1, 3)

    @property
    def axes(self) -> np.ndarray:
        """(m, 3) each joint's unit axis in its segment's root frame."""
        return np.array([s.joint.axis for s in self.segments]).reshape(-1, 3)

    @property
    def post(self) -> np.ndarray:
        """(m, 4, 4) the fixed frame after each joint's motion (offset folded in)."""
        out = np.zeros((self.nsegments, 4, 4))
        out[:, :3, :3] = self.geo[:, 6:15].reshape(-1, 3, 3)
        out[:, :3, 3] = self.geo[:, 15:18]
        out[:, 3, 3] = 1.0
        return out

    # --- masses ------------------------------------------------------------------------------------
    @property
    def masses(self) -> np.ndarray:
        """(m,) each segment's mass [kg] (0 for a segment without an inertia), read-only."""
        return _readonly(self.kernel_inertia[:-1, 0])

    @property
    def total_mass(self) -> float:
        """The mass of every segment and of the base body [kg]."""
        return float(self.kernel_inertia[:, 0].sum())

    @property
    def has_inertia(self) -> bool:
        """Whether any segment (or the base body) carries an inertia."""
        return self.base_inertia is not None or any(s.inertia is not None for s in self.segments)

    def mass_model(self) -> Model:
        """This model for the centre-of-mass kernels (:func:`icubkin.model.massmodel.mass_model`): its
        moving segments only, each carrying the bodies of the fixed segments below it, in body frames
        chosen for the cheapest kernel step. Same ``q`` columns, base frame, bodies and joint axes.
        Built once and cached.
        """
        hit = self.cache.get("mass_model")
        if hit is None:
            from .massmodel import mass_model  # it builds on compile_segments below

            hit = self.cache["mass_model"] = mass_model(self)
        return hit

    # --- configurations -----------------------------------------------------------------------------
    def neutral(self) -> np.ndarray:
        """(nq,) every joint at 0 (which may lie outside a joint's limits)."""
        return np.zeros(self.nq)

    def clip(self, q) -> np.ndarray:
        """``q`` (..., nq) clipped into the limits; ``clip(neutral())`` is IK's default start."""
        return np.minimum(np.maximum(q_array(q, self.nq), self.lower), self.upper)

    def columns(self, names: Sequence[str]) -> np.ndarray:
        """(k,) the columns of ``q`` holding the joints ``names``."""
        index = self.cache.get("q_index")
        if index is None:
            index = self.cache["q_index"] = {n: i for i, n in enumerate(self.joint_names)}
        return columns_of(names, index, self.joint_names)

    # --- tips -----------------------------------------------------------------------------------------
    def segment_index(self, name: str) -> int:
        """Index of segment ``name`` in the arrays."""
        index = self.cache.get("segment_index")
        if index is None:
            index = self.cache["segment_index"] = {n: i for i, n in enumerate(self.segment_names)}
        if name not in index:
            raise UnknownNameError(name, (self.base_name,) + self.segment_names, "segment")
        return index[name]

    def path(self, tip: str | None = None) -> Model:
        """The serial path from the base to ``tip`` as a chain model over this model's ``q``.

        Its fixed segments are folded into their moving neighbours (:func:`fold_fixed`): the same
        tip pose and Jacobian in fewer kernel steps. Its q columns point into this model's ``q``, so
        the path of a tree's tip is evaluated with the tree's ``q``. ``tip=None`` is a chain's tip.
        Built once per tip and cached.
        """
        if tip is None:
            if self.tip_name is None:
                raise UnknownNameError("None", self.segment_names, "tip segment (a tree needs one)")
            tip = self.tip_name
        paths = self.cache.setdefault("paths", {})
        try:
            hit = paths.get(tip)
        except TypeError:  # unhashable: a list of names, say
            hit = None
        if hit is not None:
            return hit
        if not isinstance(tip, str):  # checked on a miss only: the hit is the control loop's path
            raise ArgumentTypeError(f"tip must be a segment name (a string), got {tip!r} ({type(tip).__name__})")
        if tip == self.base_name:
            chain_idx: list[int] = []
        else:
            k = self.segment_index(tip)
            chain_idx = []
            parents = self.kernel_ints[:, 0]
            while k >= 0:
                chain_idx.append(k)
                k = int(parents[k])
            chain_idx.reverse()
        segs = fold_fixed([self.segments[k] for k in chain_idx]) if chain_idx else []
        cols = [int(self.columns([s.joint.name])[0]) if s.joint.is_moving else -1 for s in segs]
        path = compile_segments(
            segs,
            list(range(-1, len(segs) - 1)),
            cols,
            self.joint_names,
            self.lower,
            self.upper,
            self.base_name,
            ModelKind.CHAIN,
            tip_name=tip,
            floating_base=self.floating_base,
        )
        paths[tip] = path
        return path

    def reach_bound(self, tip: str | None = None) -> tuple[np.ndarray, float]:
        """(first joint's origin (3,) [m], an upper bound [m] on ``tip``'s distance from it).

        Consecutive joint origins on the path are rigidly connected, so the tip cannot be farther
        from the first joint's origin than the sum of those links (infinite with a prismatic joint).
        In the base frame; computed once per tip.
        """
        path = self.path(tip)
        hit = path.cache.get("reach_bound")
        if hit is not None:
            return hit
        T = np.eye(4)
        points, travel = [], 0.0
        for seg in path.segments:
            if seg.joint.is_moving:
                points.append(T[:3, :3] @ np.asarray(seg.joint.origin) + T[:3, 3])
                if seg.joint.type == JointType.PRISMATIC:
                    travel = np.inf
            T = T @ seg.pose(0.0)
        if not points:
            answer: tuple[np.ndarray, float] = (T[:3, 3], 0.0)
        else:
            points.append(T[:3, 3])
            pts = np.array(points)
            answer = (pts[0], float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum() + travel))
        path.cache["reach_bound"] = answer
        return answer

    def __repr__(self) -> str:
        tip = f" -> {self.tip_name!r}" if self.tip_name is not None else ""
        return f"Model({self.kind.value}, base {self.base_name!r}{tip}, {self.nsegments} segments, {self.nq} joints)"


def post_frame(seg: Segment) -> np.ndarray:
    """(4, 4) the *post* frame of ``seg``: its tip is ``Trans(origin) Motion(axis, q) Post`` (offset folded in)."""
    return _post(seg)


def _post(seg: Segment) -> np.ndarray:
    j = seg.joint
    if j.type == JointType.REVOLUTE:
        o = np.asarray(j.origin)
        return spatial.rot_axis(j.axis, j.offset) @ spatial.frame(position=-o) @ seg.f_tip
    if j.type == JointType.PRISMATIC:
        return spatial.frame(position=np.asarray(j.axis) * j.offset) @ seg.f_tip
    return seg.f_tip


def _dh_form(F: np.ndarray) -> tuple[float, float, float, float] | None:
    """(a, d, cos alpha, sin alpha) when ``F = Tz(d) Tx(a) Rx(alpha)`` exactly, else None."""
    R, p = F[:3, :3], F[:3, 3]
    if R[0, 0] != 1.0 or R[0, 1] != 0.0 or R[0, 2] != 0.0 or R[1, 0] != 0.0 or R[2, 0] != 0.0 or p[1] != 0.0:
        return None
    if R[1, 1] != R[2, 2] or R[2, 1] != -R[1, 2]:
        return None
    return float(p[0]), float(p[2]), float(R[1, 1]), float(R[2, 1])


def compile_segments(
    segments: Sequence[Segment],
    parents: Sequence[int],
    qcols: Sequence[int],
    joint_names: Sequence[str],
    lower: np.ndarray,
    upper: np.ndarray,
    base_name: str,
    kind: ModelKind,
    tip_name: str | None = None,
    floating_base: bool = False,
    base_inertia: Inertia | None = None,
) -> Model:
    """A :class:`Model` from segments in topological order, their parent indices and q columns.

    ``base_inertia``: a body fixed to the base frame, expressed in it (a fixed-base tree's root link).
    """
    m = len(segments)
    ints = np.empty((m, 3), dtype=np.int64)
    geo = np.zeros((m, 18), dtype=np.float64)
    for k, (seg, par, col) in enumerate(zip(segments, parents, qcols)):
        j = seg.joint
        code = StepCode(int(j.type))
        if j.type == JointType.REVOLUTE and j.axis == (0.0, 0.0, 1.0) and j.origin == (0.0, 0.0, 0.0):
            code = StepCode.REVOLUTE_Z
        dh = _dh_form(seg.f_tip) if code == StepCode.REVOLUTE_Z else None
        ints[k] = (par, StepCode.DH if dh else code, col if j.is_moving else -1)
        if j.type == JointType.REVOLUTE:
            geo[k, 0:3] = j.origin
        geo[k, 3:6] = j.axis
        if dh:
            a, d, ca, sa = dh
            geo[k, 0:6] = (np.cos(j.offset), np.sin(j.offset), a, d, ca, sa)
        post = _post(seg)
        geo[k, 6:15] = post[:3, :3].ravel()
        geo[k, 15:18] = post[:3, 3]
    lo, up = np.array(lower, dtype=np.float64), np.array(upper, dtype=np.float64)
    if lo.shape != (len(joint_names),) or up.shape != lo.shape:
        raise ShapeError(f"limits must have {len(joint_names)} values, got {lo.shape} and {up.shape}")
    lo.setflags(write=False)
    up.setflags(write=False)
    inertia = np.zeros((m + 1, 4), dtype=np.float64)
    for k, seg in enumerate(segments):
        if seg.inertia is not None:
            inertia[k, 0] = seg.inertia.mass
            inertia[k, 1:] = seg.inertia.com
    if base_inertia is not None:
        inertia[m, 0] = base_inertia.mass
        inertia[m, 1:] = base_inertia.com
    return Model(
        kind,
        str(base_name),
        tuple(s.name for s in segments),
        tuple(joint_names),
        lo,
        up,
        ints,
        geo,
        tuple(segments),
        tip_name,
        floating_base,
        base_inertia,
        inertia,
    )


def fold_fixed(segments: Sequence[Segment]) -> list[Segment]:
    """A serial path with its fixed segments folded into their moving neighbours.

    Same tip pose and Jacobian, fewer kernel steps: a fixed frame after a moving
    segment joins that segment's ``f_tip``; fixed frames before the first moving
    joint turn the first moving segment (:meth:`Segment.transformed`). The folded
    segments keep the moving segments' names; use it only where intermediate
    frames are not returned (tip FK, Jacobians, IK). A fixed segment's body joins the moving
    segment it folds into; bodies of fixed segments before the first moving joint are dropped
    (paths serve tip kinematics; the centre of mass uses :meth:`Model.mass_model`).
    """
    out: list[Segment] = []
    lead = None
    for seg in segments:
        if seg.joint.is_moving:
            out.append(seg if lead is None else seg.transformed(lead))
            lead = None
        elif out:
            last = out[-1]
            # the tip frame moves to the fixed child's: both bodies are re-expressed there
            F = spatial.inverse(seg.f_tip)
            bodies = [b for b in (None if last.inertia is None else last.inertia.transformed(F), seg.inertia) if b]
            body = bodies[0] + bodies[1] if len(bodies) == 2 else (bodies[0] if bodies else None)
            out[-1] = Segment(last.name, last.joint, last.f_tip @ seg.f_tip, body)
        else:
            lead = seg.f_tip if lead is None else lead @ seg.f_tip
    if lead is not None:  # no moving joint after them: one fixed segment carries the lot
        out.append(Segment(segments[-1].name, None, lead))
    return out


def compile(description: Chain | Tree) -> Model:  # noqa: A001 (the name the issue and pinocchio use)
    """The :class:`Model` of a chain or tree (cached on the immutable description)."""
    model = getattr(description, "model", None)
    if not isinstance(model, Model):
        raise ArgumentTypeError(f"compile takes a Chain or a Tree, got {type(description).__name__}")
    return model
