"""What a drawing of a kinematic tree shows, computed from FK: links, joints, tips, the head (no matplotlib).

Every segment is drawn as a link: a polyline from its parent's tip frame origin,
through its joint's point (the revolute joint's declared point on its axis, when
that is not the parent's tip: the iCub's shoulder pitch axis is declared through
the chest, the arm's DH frame 0, and runs out to the shoulder), to its own tip
frame origin. For DH segments the joint's point is the parent's tip, so links
join consecutive frame origins, as the iCub wiki's Matlab drawings do.

Frames and units: everything is in the robot's base frame (``robot.base_name``), in metres.

This module is shared by the matplotlib drawings (:mod:`icubkin.viz.drawing`) and the
browser viewer (:mod:`icubkin.viz.viewer`); it needs numpy only, so the viewer and any
other consumer never pull in matplotlib.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ShapeError, UnknownNameError

__all__ = [
    "DEFAULT_HIGHLIGHT",
    "VIRTUAL_SEGMENTS",
    "JointMark",
    "SkeletonGeometry",
    "end_effectors",
    "skeleton_geometry",
]

#: The iCub's end-effector frames, highlighted by default (names a tree lacks are skipped).
DEFAULT_HIGHLIGHT = ("r_hand", "l_hand", "r_foot", "l_foot", "head", "r_eye", "l_eye")

#: The floating base's virtual segments (the sixth joint, base_roll, moves the root body itself).
VIRTUAL_SEGMENTS = ("base_x", "base_y", "base_z", "base_yaw", "base_pitch")


@dataclass(frozen=True)
class JointMark:
    """One moving joint at a configuration, in the base frame.

    Attributes:
        name: the joint's name; segment: the segment it moves.
        type: ``"revolute"`` or ``"prismatic"``.
        position: (3,) [m] the joint's point: for a revolute joint its declared
            point on the axis (``P @ [origin, 1]``), for a prismatic joint the
            parent's tip origin.
        axis: (3,) unit direction of the axis.
    """

    name: str
    segment: str
    type: str
    position: np.ndarray
    axis: np.ndarray


@dataclass(frozen=True)
class SkeletonGeometry:
    """The skeleton of a robot at one configuration, as arrays in the base frame [m].

    Attributes:
        base_name: the frame everything is expressed in.
        root: (3,) origin of the root body (the base frame's origin for a fixed base).
        links: ``(segment name, (k, 3) polyline)`` pairs, ``k >= 2``: parent tip origin,
            joint point (when off the straight line's ends), tip origin.
        joints: one :class:`JointMark` per drawn moving joint.
        tips: ``{segment name: (3,) tip frame origin}`` for every drawn segment.
        frames: ``{segment name: (4, 4) tip pose}`` for every drawn segment.
        head: ``(centre (3,), radius)`` [m] of a sphere standing for the head, when the
            tree has a segment named ``head`` (see :func:`skeleton_geometry`), else None.
    """

    base_name: str
    root: np.ndarray
    links: tuple = ()
    joints: tuple = ()
    tips: dict = field(default_factory=dict)
    frames: dict = field(default_factory=dict)
    head: tuple[np.ndarray, float] | None = None

    def points(self) -> np.ndarray:
        """Every drawn point, (n, 3) [m] (for bounds)."""
        pts = [self.root[None]] + [p for _, p in self.links] + [j.position[None] for j in self.joints]
        if self.head is not None:
            c, r = self.head
            pts.append(c + r * np.vstack([np.eye(3), -np.eye(3)]))
        return np.concatenate(pts, axis=0)

    def segments(self) -> tuple[tuple[str, ...], np.ndarray]:
        """The links as straight pieces: (owner segment names (m,), (m, 2, 3) [start, end] [m]).

        Each link's polyline of ``k`` points gives ``k - 1`` pieces, all named after its
        segment (what a line-segment renderer, e.g. the browser viewer's, draws and colours).
        """
        names: list[str] = []
        pieces: list[np.ndarray] = []
        for seg, poly in self.links:
            names.extend([seg] * (len(poly) - 1))
            pieces.append(np.stack([poly[:-1], poly[1:]], axis=1))
        if not pieces:
            return (), np.zeros((0, 2, 3))
        return tuple(names), np.concatenate(pieces, axis=0)

    def joint_positions(self) -> np.ndarray:
        """(n, 3) [m] the drawn joints' points, in :attr:`joints` order."""
        if not self.joints:
            return np.zeros((0, 3))
        return np.array([j.position for j in self.joints])


def _parents(robot) -> list[str]:
    names = robot.segment_names
    if hasattr(robot, "parent_of"):
        return [robot.parent_of(n) for n in names]
    # a Chain: each segment hangs on the previous one
    return [robot.base_name, *names[:-1]]


def _q_vector(robot, q) -> np.ndarray:
    if isinstance(q, Mapping):
        return robot.q_from_dict(q)
    qa = np.asarray(q, dtype=np.float64)
    if qa.shape != (robot.nq,):
        raise ShapeError(f"q must have shape ({robot.nq},) (one configuration), got {qa.shape}")
    return qa


def skeleton_geometry(robot, q) -> SkeletonGeometry:
    """The skeleton of ``robot`` at ``q``: links, joints and tips in the base frame.

    Args:
        robot: a :class:`~icubkin.Tree` (or :class:`~icubkin.Chain`).
        q: (nq,) joint values [rad, m], or ``{joint name: value}`` (others 0).

    For a floating-base tree the five virtual segments ``base_x .. base_pitch``
    are not drawn; the root body is (``root`` is its origin).

    When the tree has a segment named ``head`` (the iCub's, between the eyes) the
    head is also drawn as a sphere: centred halfway between the head's tip and
    its parent's tip (the top of the neck), large enough to hold every tip of
    the head's subtree (the eyes) with a 10 % margin. It follows the neck.
    """
    qv = _q_vector(robot, q)
    T = np.asarray(robot.fk_all(qv))
    names = robot.segment_names
    index = {n: i for i, n in enumerate(names)}
    floating = bool(getattr(robot, "floating_base", False))
    skip = set(VIRTUAL_SEGMENTS) if floating else set()
    root_seg = robot.root if floating else None

    def pose_of(name):
        return np.eye(4) if name == robot.base_name else T[index[name]]

    root = T[index[root_seg], :3, 3].copy() if floating else np.zeros(3)
    links, joints, tips, frames = [], [], {}, {}
    for name, parent in zip(names, _parents(robot), strict=True):
        if name in skip:
            continue
        seg = robot.segment(name) if hasattr(robot, "segment") else robot.segments[index[name]]
        Ti = T[index[name]]
        tips[name] = Ti[:3, 3].copy()
        frames[name] = Ti.copy()
        if name == root_seg:  # the root body: no link from the world, its joint is virtual
            continue
        P = pose_of(parent)
        start, end = P[:3, 3], Ti[:3, 3]
        j = seg.joint
        jtype = getattr(j.type, "name", str(j.type)).lower()
        if jtype == "revolute":
            jp = P[:3, :3] @ np.asarray(j.origin, dtype=np.float64) + P[:3, 3]
        else:
            jp = start.copy()
        if j.is_moving:
            axis = P[:3, :3] @ np.asarray(j.axis, dtype=np.float64)
            joints.append(JointMark(j.name, name, jtype, jp, axis / max(np.linalg.norm(axis), 1e-300)))
        pts = [start]
        for p in (jp, end):
            if np.linalg.norm(p - pts[-1]) > 1e-9:
                pts.append(p)
        if len(pts) >= 2:
            links.append((name, np.array(pts)))
    head = _head_sphere(robot, names, tips, index, pose_of)
    return SkeletonGeometry(robot.base_name, root, tuple(links), tuple(joints), tips, frames, head)


def _head_sphere(robot, names, tips, index, pose_of) -> tuple[np.ndarray, float] | None:
    if "head" not in tips or not hasattr(robot, "parent_of"):
        return None
    top = tips["head"]
    neck = pose_of(robot.parent_of("head"))[:3, 3]
    centre = 0.5 * (top + neck)
    # the head's subtree: segments whose chain up passes through "head"
    inside = [top]
    for n in names:
        k, seen = n, 0
        while k in index and k != "head" and seen < len(names):
            k, seen = robot.parent_of(k), seen + 1
        if k == "head" and n in tips:
            inside.append(tips[n])
    r = 1.1 * max(float(np.linalg.norm(p - centre)) for p in inside)
    if r < 1e-6:
        return None
    return centre, r


def end_effectors(robot, highlight: str | Sequence[str] | None = DEFAULT_HIGHLIGHT) -> list[str]:
    """The segments to mark as end-effectors: ``highlight``, checked against ``robot``'s segments.

    None marks none; the default, :data:`DEFAULT_HIGHLIGHT` (the iCub's hands, feet, head and
    eyes), keeps the names the robot has and falls back to the tree's leaves (its segments that
    are nobody's parent, the floating base's virtual ones excepted) when it has none of them.
    Other names must exist (else :class:`~icubkin.errors.UnknownNameError`).
    """
    names = robot.segment_names
    if highlight is None:
        return []
    if isinstance(highlight, str):
        highlight = (highlight,)
    highlight = tuple(highlight)
    if highlight == DEFAULT_HIGHLIGHT:
        present = [n for n in highlight if n in names]
        if present:
            return present
        # another robot: its leaves are its end-effectors
        parents = set(_parents(robot))
        return [n for n in names if n not in parents and n not in VIRTUAL_SEGMENTS]
    for n in highlight:
        if n not in names:
            raise UnknownNameError(n, names, "segment to highlight")
    return list(highlight)
