"""The model the centre-of-mass kernels run on: one step per moving joint, in the cheapest frames.

:func:`mass_model` turns a compiled :class:`~icubkin.model.compiled.Model` into another over the
same ``q`` and base frame, with the same bodies (mass and centre of mass at every ``q``) and the
same joint axes in the base frame, in two exact rewrites:

1. **Fixed segments fold into their nearest moving ancestor** (as pinocchio's URDF reader merges
   fixed links): a fixed segment's body, expressed in that ancestor's tip frame through the fixed
   frames between them, is added to the ancestor's (parallel-axis theorem); a moving segment below
   fixed ones is re-rooted on the ancestor (:meth:`Segment.transformed`). Fixed segments hung on
   the base join the base body.
2. **Body frames are re-chosen** so that most steps are a rotation about z (``StepCode.REVOLUTE_Z``,
   half the arithmetic of a general axis): a revolute segment's body frame becomes its joint frame
   (z along the axis, origin on it) times a constant ``N``; ``N`` is the frame of its first revolute
   child's joint, so that child steps about its parent frame's z. Other children (second branches,
   children of prismatic joints or of the base) keep a general step. Each body is re-expressed in
   its new frame. Frames of this model are internal: only the CoM and the joint axes leave it.
"""

from __future__ import annotations

import numpy as np

from .. import spatial
from .compiled import Model, ModelKind, compile_segments, post_frame
from .inertia import Inertia
from .joint import Joint, JointType
from .segment import Segment

__all__ = ["mass_model", "fold_fixed_tree"]


def _added(a: Inertia | None, b: Inertia | None) -> Inertia | None:
    if a is None:
        return b
    if b is None:
        return a
    return a + b


def fold_fixed_tree(model: Model) -> tuple[list[Segment], list[int], Inertia | None]:
    """Rewrite 1 of the module docstring: (moving segments, parent indices among them, base body)."""
    parents = model.kernel_ints[:, 0]
    carrier: list[int] = []  # per segment: its nearest moving ancestor-or-self, -1 for the base
    above: list[np.ndarray] = []  # per segment: its tip frame in its carrier's tip frame
    attach: dict[int, int] = {}  # per moving segment: the moving segment (or -1) it now hangs on
    moved: dict[int, Segment] = {}
    bodies: dict[int, Inertia | None] = {}
    base = model.base_inertia
    for k, seg in enumerate(model.segments):
        par = int(parents[k])
        on = carrier[par] if par >= 0 else -1
        lead = above[par] if par >= 0 else np.eye(4)  # the parent's tip frame in ``on``'s tip frame
        if seg.joint.is_moving:
            carrier.append(k)
            above.append(np.eye(4))
            attach[k] = on
            bare = Segment(seg.name, seg.joint, seg.f_tip)  # its body is added once the fixed ones are in
            moved[k] = bare if par < 0 or on == par else bare.transformed(lead)
            bodies[k] = seg.inertia
            continue
        X = lead @ seg.f_tip
        carrier.append(on)
        above.append(X)
        if seg.inertia is not None:
            body = seg.inertia.transformed(X)
            if on < 0:
                base = _added(base, body)
            else:
                bodies[on] = _added(bodies[on], body)
    keep = sorted(moved)
    new_index = {k: i for i, k in enumerate(keep)}
    segs = [moved[k].with_inertia(bodies[k]) for k in keep]
    new_parents = [new_index[attach[k]] if attach[k] >= 0 else -1 for k in keep]
    return segs, new_parents, base


def _to_z(a: np.ndarray) -> np.ndarray:
    """(3, 3) a rotation whose z column is the unit vector ``a``."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, a)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(a, x), a])


def _aligned(segs: list[Segment], parents: list[int]) -> list[Segment]:
    """Rewrite 2 of the module docstring, on folded segments (all moving)."""
    n = len(segs)
    G: dict[int, np.ndarray] = {}  # a revolute joint's frame (zero motion) in the parent's tip frame
    L: dict[int, np.ndarray] = {}  # the revolute segment's tip frame in its joint frame
    for k, seg in enumerate(segs):
        if seg.joint.type == JointType.REVOLUTE:
            A = np.eye(4)
            A[:3, :3] = _to_z(np.asarray(seg.joint.axis))
            A[:3, 3] = seg.joint.origin
            G[k] = A
            L[k] = spatial.inverse(A) @ spatial.frame(position=seg.joint.origin) @ post_frame(seg)
    first: dict[int, int] = {}  # revolute parent -> its first revolute child, which steps about z
    for k in range(n):
        p = parents[k]
        if p in G and k in G:
            first.setdefault(p, k)
    # per segment: its body frame in its tip frame's terms, N (identity for prismatic segments)
    N: list[np.ndarray] = []
    rel: list[np.ndarray] = []  # tip frame in body frame: N^-1 L
    for k in range(n):
        if k not in G:
            N.append(np.eye(4))
            rel.append(np.eye(4))
            continue
        c = first.get(k)
        Nk = L[k] @ G[c] if c is not None else np.eye(4)
        N.append(Nk)
        rel.append(spatial.inverse(Nk) @ L[k])
    out: list[Segment] = []
    for k, seg in enumerate(segs):
        p = parents[k]
        tip_in_parent_body = rel[p] if p >= 0 else np.eye(4)  # the parent's tip frame in its body frame
        body = None if seg.inertia is None else seg.inertia.transformed(rel[k])
        j = seg.joint
        if k not in G:  # prismatic: its body frame stays its tip frame
            R = tip_in_parent_body[:3, :3]
            joint = Joint(j.name, JointType.PRISMATIC, tuple(R @ np.asarray(j.axis)))
            out.append(Segment(seg.name, joint, tip_in_parent_body @ post_frame(seg), body))
            continue
        if p >= 0 and first.get(p) == k:
            out.append(Segment(seg.name, Joint.rot_z(j.name), N[k], body))
            continue
        X = tip_in_parent_body @ G[k]  # the joint frame in the parent's body frame
        joint = Joint.revolute(j.name, tuple(X[:3, 2]), tuple(X[:3, 3]))
        out.append(Segment(seg.name, joint, X @ N[k], body))
    return out


def mass_model(model: Model) -> Model:
    """The model of the module docstring, kind TREE, over ``model``'s ``q`` and base frame."""
    segs, parents, base = fold_fixed_tree(model)
    segs = _aligned(segs, parents)
    index = {n: i for i, n in enumerate(model.joint_names)}
    cols = [index[s.joint.name] for s in segs]
    return compile_segments(
        segs,
        parents,
        cols,
        model.joint_names,
        model.lower,
        model.upper,
        model.base_name,
        ModelKind.TREE,
        floating_base=model.floating_base,
        base_inertia=base,
    )
