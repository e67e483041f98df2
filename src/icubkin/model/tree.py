"""Trees: segments hung under named parents (KDL's ``Tree``).

A tree starts from a root frame (``root``, KDL's "root" segment) and grows by
hanging segments, or whole chains, under a named segment. It is immutable:
``add_segment`` and ``add_chain`` return a new tree, so compiled arrays
cached on a tree are never stale.

With ``floating_base=True`` the root body is joined to a fixed ``world``
frame by a 6-DoF joint (the seed's section 1.1), modelled as six
one-DoF joints whose values lead ``q``: ``base_x, base_y, base_z`` [m] then
``base_yaw, base_pitch, base_roll`` [rad], so the root's pose in the world is
``Trans(x, y, z) Rz(yaw) Ry(pitch) Rx(roll)`` (KDL's ``Frame(RPY(roll,
pitch, yaw), p)``). These coordinates are singular at pitch = +-pi/2 only.

Masses: each segment may carry an :class:`~icubkin.model.inertia.Inertia` (in its tip frame), and
the root body one too (``root_inertia``, in the root frame): with a fixed base it stays fixed in
the base frame and counts in ``mass`` and ``com``; with a floating base it is the body of the
segment named ``root`` (the one moved by ``base_roll``).
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import cached_property

import numpy as np

from ..errors import ArgumentTypeError, ModelError, ShapeError, UnknownNameError
from . import _names
from .chain import Chain
from .compiled import Model, ModelKind, compile_segments
from .inertia import Inertia
from .joint import Joint
from .segment import Segment
from .view import evaluation

__all__ = ["Tree", "FLOATING_BASE_JOINTS"]

FLOATING_BASE_JOINTS = ("base_x", "base_y", "base_z", "base_yaw", "base_pitch", "base_roll")


def _floating_segments(root: str) -> list[Segment]:
    x, y, z, yaw, pitch, roll = FLOATING_BASE_JOINTS
    return [
        Segment(x, Joint.trans_x(x)),
        Segment(y, Joint.trans_y(y)),
        Segment(z, Joint.trans_z(z)),
        Segment(yaw, Joint.rot_z(yaw)),
        Segment(pitch, Joint.rot_y(pitch)),
        Segment(root, Joint.rot_x(roll)),
    ]


class Tree(_names.JointSet):
    """An immutable kinematic tree.

    Frames: poses are expressed in the tree's *base frame* ``base_name``: the
    root frame for a fixed base, ``world`` for a floating base. ``q`` holds
    one value per moving joint in the order the joints were added
    (``joint_names``); radians, metres for prismatic joints.

    Args:
        root: name of the root frame (KDL's "root").
        floating_base: join the root to a ``world`` frame by a 6-DoF joint.
        root_inertia: the root body's :class:`~icubkin.model.inertia.Inertia`, in the root frame
            (see the module docstring); None for a massless root.
    """

    def __init__(
        self,
        root: str = "root",
        floating_base: bool = False,
        *,
        root_inertia: Inertia | None = None,
        _segments=(),
        _parents=(),
    ):
        self._root = str(root)
        self._floating = bool(floating_base)
        if root_inertia is not None and not isinstance(root_inertia, Inertia):
            raise ModelError(f"root_inertia must be an Inertia or None, got {type(root_inertia).__name__}")
        self._root_inertia = root_inertia
        if not _segments and self._floating:
            fs = _floating_segments(self._root)
            fs[-1] = fs[-1].with_inertia(root_inertia)  # the floating root body is a segment
            _segments, _parents = tuple(fs), tuple(range(-1, len(fs) - 1))
        self._segments: tuple[Segment, ...] = tuple(_segments)
        self._parents: tuple[int, ...] = tuple(_parents)
        reserved = (self.base_name,) if self._floating else (self._root,)
        self._index = _names.unique_segment_names(self._segments, reserved=reserved)
        self._joints = _names.moving_joints(self._segments)

    # --- building ---------------------------------------------------------------------
    @classmethod
    def from_segments(
        cls,
        pairs: Iterable[tuple[Segment, str]],
        root: str = "root",
        floating_base: bool = False,
        *,
        root_inertia: Inertia | None = None,
    ) -> Tree:
        """A tree in one step from ``(segment, parent name)`` pairs, parents before children.

        Equivalent to ``add_segment`` pair by pair, without copying the tree each time.
        """
        tree = cls(root, floating_base, root_inertia=root_inertia)
        segs = list(tree._segments)
        parents = list(tree._parents)
        index = dict(tree._index)
        for seg, parent in pairs:
            if not isinstance(seg, Segment):
                raise ModelError(f"from_segments takes (Segment, parent) pairs, got {type(seg).__name__}")
            if not floating_base and parent == root:
                p = -1
            elif parent in index:
                p = index[parent]
            else:
                raise UnknownNameError(parent, [tree.base_name] + list(index), "parent segment")
            index.setdefault(seg.name, len(segs))
            segs.append(seg)
            parents.append(p)
        return cls(root, floating_base, root_inertia=root_inertia, _segments=tuple(segs), _parents=tuple(parents))

    def _parent_index(self, parent: str) -> int:
        if not isinstance(parent, str):
            raise ArgumentTypeError(f"parent must be a segment name (a string), got {type(parent).__name__}")
        if not self._floating and parent == self._root:
            return -1
        if parent in self._index:
            return self._index[parent]
        raise UnknownNameError(parent, self._names_with_base(), "parent segment")

    def add_segment(self, segment: Segment, parent: str) -> Tree:
        """A new tree with ``segment`` hung under the segment (or root) named ``parent``."""
        if not isinstance(segment, Segment):
            raise ModelError(f"add_segment takes a Segment, got {type(segment).__name__}")
        p = self._parent_index(parent)
        return Tree(
            self._root,
            self._floating,
            root_inertia=self._root_inertia,
            _segments=self._segments + (segment,),
            _parents=self._parents + (p,),
        )

    def add_chain(self, chain: Chain | Iterable[Segment], parent: str) -> Tree:
        """A new tree with the segments of ``chain`` hung in series under ``parent``."""
        try:
            segs = tuple(chain.segments if isinstance(chain, Chain) else chain)
        except TypeError:
            raise ModelError(f"add_chain takes a Chain or Segments, got {type(chain).__name__}") from None
        for seg in segs:
            if not isinstance(seg, Segment):
                raise ModelError(f"add_chain takes a Chain or Segments, got a {type(seg).__name__} among them")
        p = self._parent_index(parent)
        n0 = len(self._segments)
        parents = tuple([p] + [n0 + k for k in range(len(segs) - 1)]) if segs else ()
        return Tree(
            self._root,
            self._floating,
            root_inertia=self._root_inertia,
            _segments=self._segments + segs,
            _parents=self._parents + parents,
        )

    # --- description ------------------------------------------------------------------
    @property
    def root(self) -> str:
        """Name of the root frame (the root body's frame when floating)."""
        return self._root

    @property
    def floating_base(self) -> bool:
        return self._floating

    @property
    def root_inertia(self) -> Inertia | None:
        """The root body's inertia in the root frame, or None."""
        return self._root_inertia

    @property
    def base_name(self) -> str:
        """The frame poses are expressed in: the root, or ``world`` for a floating base."""
        return "world" if self._floating else self._root

    def _names_with_base(self) -> tuple[str, ...]:
        return (self.base_name,) + self.segment_names

    def segment(self, name: str) -> Segment:
        return self._segments[self._seg_index(name)]

    def _seg_index(self, name: str) -> int:
        if not isinstance(name, str):
            raise ArgumentTypeError(f"a segment name must be a string, got {name!r} ({type(name).__name__})")
        if name in self._index:
            return self._index[name]
        raise UnknownNameError(name, self._names_with_base(), "segment")

    def parent_of(self, name: str) -> str:
        p = self._parents[self._seg_index(name)]
        return self.base_name if p < 0 else self._segments[p].name

    def children_of(self, name: str) -> tuple[str, ...]:
        k = -1 if name == self.base_name else self._seg_index(name)
        return tuple(s.name for s, p in zip(self._segments, self._parents) if p == k)

    def __repr__(self) -> str:
        return f"Tree(base {self.base_name!r}, {len(self._segments)} segments, {self.nq} joints)"

    def q_to_dict(self, q) -> dict[str, float]:
        q = _names.q_array(q, self.nq)
        if q.shape != (self.nq,):
            raise ShapeError(f"q must have shape ({self.nq},), got {q.shape}")
        return dict(zip(self.joint_names, q.tolist()))

    # --- chains -----------------------------------------------------------------------
    def _path_up(self, name: str) -> list[int]:
        """Segment indices from ``name`` up to (excluding) the base, ``name`` first."""
        path = []
        k = -1 if isinstance(name, str) and name == self.base_name else self._seg_index(name)
        while k >= 0:
            path.append(k)
            k = self._parents[k]
        return path

    def chain(self, tip: str, base: str | None = None) -> Chain:
        """The chain from ``base`` (default: the base frame) to ``tip`` (KDL's ``Tree::getChain``).

        ``base`` need not be an ancestor of ``tip``: the chain then climbs from
        ``base`` to the deepest common ancestor (those segments reversed, so
        their joints turn the other way) and descends to ``tip``. The chain's
        base frame is the frame of segment ``base``.

        Masses: each segment of the chain carries the body its joint moves: a descending segment
        its own, a climbing (reversed) one its parent's, whose frame is that segment's tip. The
        body of ``base`` (fixed to the chain's base frame) is in no segment, so a chain's
        ``mass`` is that of the bodies its joints carry.
        """
        base = self.base_name if base is None else base
        up_tip = self._path_up(tip)
        up_base = self._path_up(base)
        common = set(up_tip) & set(up_base)
        climb = [k for k in up_base if k not in common]
        descend = [k for k in reversed(up_tip) if k not in common]
        segs = []
        for k in climb:
            p = self._parents[k]
            body = self._segments[p].inertia if p >= 0 else (None if self._floating else self._root_inertia)
            seg = self._segments[k].reversed(self.base_name if p < 0 else self._segments[p].name)
            segs.append(seg.with_inertia(body) if body is not None else seg)
        segs.extend(self._segments[k] for k in descend)
        return Chain(segs, base_name=base)

    # --- the friendly view: one-line forwards to the free functions over ``self.model`` ----------------
    @cached_property
    def model(self) -> Model:
        """The compiled :class:`~icubkin.model.compiled.Model` of the whole tree, ``segment_names`` order."""
        cols = [self._q_index[s.joint.name] if s.joint.is_moving else -1 for s in self._segments]
        return compile_segments(
            self._segments,
            self._parents,
            cols,
            self.joint_names,
            self.lower,
            self.upper,
            self.base_name,
            ModelKind.TREE,
            floating_base=self._floating,
            base_inertia=None if self._floating else self._root_inertia,
        )

    @cached_property
    def _tip_bound(self) -> dict:
        return {}

    def _bound(self, tip: str):
        try:
            bound = self._tip_bound.get(tip)
        except TypeError:  # an unhashable tip (a list of names): the model says what a tip must be
            bound = None
        if bound is None:
            bound = self._tip_bound[tip] = evaluation().bound(self.model.path(tip))
        return bound

    def fk(self, q, tip: str) -> np.ndarray:
        """Pose of segment ``tip`` in the base frame: q (..., nq) -> (..., 4, 4) [m]."""
        return self._bound(tip).fk(q)

    def fk_all(self, q) -> np.ndarray:
        """Pose of every segment (``segment_names`` order) in the base frame: (..., nq) -> (..., m, 4, 4)."""
        return evaluation().fk_all(self.model, q)

    def jacobian(self, q, tip: str, with_pose: bool = False):
        """Geometric Jacobian of segment ``tip``: q (..., nq) -> (..., 6, nq).

        Rows (vx, vy, vz, wx, wy, wz); reference point at the tip's origin;
        expressed in the base frame; zero columns for joints off the path
        from the base to ``tip``. With ``with_pose``, returns ``(J, T_tip)``.
        """
        return self._bound(tip).jacobian(q, with_pose)

    def ik(self, targets, q0=None, **options):
        """Joint values that put several tips on their targets at once (seed section 4.2).

        ``targets``: ``{tip segment: (..., 4, 4) pose in the base frame}``; batch axes broadcast.
        ``icubkin.ik.ik(self.model, targets, q0, **options)``: see :func:`icubkin.ik.ik` (``frozen``
        names joints that must not move; joints on no tip's path never move). The result's ``q``
        covers every tree joint; its errors are the worst tip's.
        """
        return evaluation().ik(self.model, targets, q0, **options)

    # --- masses: the bodies' inertias (see the module docstring) --------------------------------
    @property
    def mass(self) -> float:
        """The total mass of the tree's bodies, the root body included [kg]."""
        return evaluation().mass(self.model)

    def com(self, q) -> np.ndarray:
        """Centre of mass of the whole tree in the base frame (``world`` with a floating base) [m].

        ``q`` (..., nq) -> (..., 3); see :func:`icubkin.kinematics.com`.
        """
        return evaluation().com(self.model, q)

    def com_jacobian(self, q) -> np.ndarray:
        """d com / d q: ``q`` (..., nq) -> (..., 3, nq) [m per rad or m], base frame; see
        :func:`icubkin.kinematics.com_jacobian`."""
        return evaluation().com_jacobian(self.model, q)

    def integrate(self, q, v, dt: float) -> np.ndarray:
        """``q`` (nq,) moved by the velocity ``v`` (nq,) [rad/s, m/s] held for ``dt`` [s].

        With a floating base, ``v[0:6]`` is the root's (linear, angular) velocity in the world frame
        and the root moves on SO(3) x R^3; joints move by ``v dt``
        (:func:`icubkin.wholebody.integrate`, the velocity a whole-body ``step`` returns).
        """
        return evaluation().integrate(q, v, dt, floating_base=self.floating_base)
