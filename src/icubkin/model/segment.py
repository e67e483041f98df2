"""Segments: a joint plus the frame at its tip (KDL's ``Segment``)."""

from __future__ import annotations

import numpy as np

from .. import spatial
from ..errors import ModelError
from .inertia import Inertia
from .joint import Joint, JointType

__all__ = ["Segment"]


def _vec3(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


class Segment:
    """A rigid body hung on a joint, immutable.

    The pose of the segment's tip frame in its root frame (the parent's tip)
    is ``joint.motion(q) @ f_tip``: ``f_tip`` is the tip frame when the joint's
    motion is zero (``q + offset = 0``).

    Args:
        name: the segment's (and its tip frame's) name.
        joint: the joint at the segment's root; fixed by default.
        f_tip: 4x4 rigid frame; identity by default.
        inertia: the body's :class:`~icubkin.model.inertia.Inertia`, expressed in the segment's
            tip frame (a URDF link's ``<inertial>`` in its link frame); None (the default) for a
            segment with no mass data, which the centre of mass counts as massless.
    """

    __slots__ = ("name", "joint", "f_tip", "inertia")
    name: str
    joint: Joint
    f_tip: np.ndarray
    inertia: Inertia | None

    def __init__(self, name: str, joint: Joint | None = None, f_tip=None, inertia: Inertia | None = None):
        if not isinstance(name, str) or not name:
            raise ModelError(f"a segment needs a non-empty string name, got {name!r}")
        joint = Joint.fixed() if joint is None else joint
        if not isinstance(joint, Joint):
            raise ModelError(f"segment {name!r}: joint must be a Joint, got {type(joint).__name__}")
        F = np.eye(4) if f_tip is None else spatial.check_frame(f_tip, f"f_tip of segment {name!r}", tol=1e-6)
        if F.shape != (4, 4):
            raise ModelError(f"segment {name!r}: f_tip must be one 4x4 frame, got {F.shape}")
        if inertia is not None and not isinstance(inertia, Inertia):
            raise ModelError(f"segment {name!r}: inertia must be an Inertia or None, got {type(inertia).__name__}")
        F = F.copy()
        F.setflags(write=False)
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "joint", joint)
        object.__setattr__(self, "f_tip", F)
        object.__setattr__(self, "inertia", inertia)

    def __setattr__(self, key, value):
        raise AttributeError("Segment is immutable")

    def __reduce__(self):
        if self.inertia is None:  # the same pickle as before inertias existed
            return (Segment, (self.name, self.joint, np.array(self.f_tip)))
        return (Segment, (self.name, self.joint, np.array(self.f_tip), self.inertia))

    def __repr__(self) -> str:
        j = self.joint
        kind = j.type.name.lower()
        mass = "" if self.inertia is None else f", {self.inertia.mass:.6g} kg"
        return (
            f"Segment({self.name!r}, {kind} joint {j.name!r}, tip at {np.round(self.f_tip[:3, 3], 6).tolist()}{mass})"
        )

    @property
    def mass(self) -> float:
        """The body's mass [kg]; 0 without an inertia."""
        return 0.0 if self.inertia is None else self.inertia.mass

    def with_inertia(self, inertia: Inertia | None) -> Segment:
        """The same segment carrying ``inertia`` (in its tip frame) instead."""
        return Segment(self.name, self.joint, self.f_tip, inertia)

    def pose(self, q: float = 0.0) -> np.ndarray:
        """Tip frame in the segment's root frame at joint coordinate ``q`` (4x4)."""
        return self.joint.motion(q) @ self.f_tip

    def transformed(self, T) -> Segment:
        """The same segment with its root frame changed: pose becomes ``T @ pose(q)``.

        Used to fold a fixed frame (a chain's base, a frame convention) into the
        first segment instead of adding a fixed segment.
        """
        T = spatial.check_frame(T, "transform")
        j = self.joint
        R, p = T[:3, :3], T[:3, 3]
        joint = Joint(
            j.name,
            j.type,
            _vec3(R @ np.asarray(j.axis)),
            _vec3(R @ np.asarray(j.origin) + p),
            j.lower,
            j.upper,
            j.offset,
        )
        # the tip frame is the same frame (only the root frame changed), so the inertia stays as it is
        return Segment(self.name, joint, T @ self.f_tip, self.inertia)

    def reversed(self, name: str) -> Segment:
        """The segment walked from tip to root (KDL's ``Tree::getChain`` going up).

        Its pose at ``q`` is ``pose(q)^-1``: the frame of the parent seen from
        this segment's tip. ``name`` names the frame it arrives at. The reversed segment carries no
        inertia: the body it moves is the parent's (:meth:`Tree.chain` attaches it).
        """
        j = self.joint
        Finv = spatial.inverse(self.f_tip)
        R, p = Finv[:3, :3], Finv[:3, 3]
        axis = -(R @ np.asarray(j.axis))
        origin = R @ np.asarray(j.origin) + p if j.type == JointType.REVOLUTE else np.zeros(3)
        joint = Joint(j.name, j.type, _vec3(axis), _vec3(origin), j.lower, j.upper, j.offset)
        return Segment(name, joint, Finv)
