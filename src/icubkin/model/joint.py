"""Joints: the motion between a segment's root frame and its tip (KDL's ``Joint``).

A joint lives in the *root frame of its segment* (the tip frame of the
parent segment). A revolute joint turns about a line given by a unit
``axis`` through a point ``origin``; a prismatic joint slides along
``axis``; a fixed joint does not move. The joint value seen by the motion is
``q + offset``: ``q`` is the coordinate the user commands and on which the
limits ``[lower, upper]`` hold (radians or metres).

Unlike KDL, where a joint's offset cancels out of the segment's pose, the
offset here shifts the motion, so a DH row's theta offset can live in its
joint while the limits stay on the robot's own joint angle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import IntEnum

import numpy as np

from ..errors import ModelError, ShapeError
from ..options import choice, real_array

__all__ = ["JointType", "Joint"]


class JointType(IntEnum):
    """The kind of motion; the integer values are the kernels' codes."""

    FIXED = 0
    REVOLUTE = 1
    PRISMATIC = 2


def _vec3(v, what: str) -> tuple[float, float, float]:
    a = real_array(v, what)
    if a.shape != (3,):
        raise ModelError(f"{what} must be 3 numbers, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ModelError(f"{what} holds NaN or infinity: {a.tolist()}")
    return (float(a[0]), float(a[1]), float(a[2]))


def _number(v, what: str) -> float:
    a = real_array(v, what)
    if a.ndim != 0:
        raise ShapeError(f"{what} must be one number, got shape {a.shape}")
    return float(a)


@dataclass(frozen=True)
class Joint:
    """One joint, immutable.

    Attributes:
        name: unique among the moving joints of a chain or tree ("" allowed for fixed joints).
        type: :class:`JointType`.
        axis: unit vector (3,) in the segment's root frame (ignored when fixed).
        origin: a point (3,) [m] on a revolute joint's axis, in the segment's root frame.
        lower, upper: limits on ``q`` [rad or m]; infinite when unlimited.
        offset: added to ``q`` before the motion [rad or m].
    """

    name: str = ""
    type: JointType = JointType.FIXED
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    lower: float = -math.inf
    upper: float = math.inf
    offset: float = 0.0

    def __post_init__(self):
        if not isinstance(self.name, str):
            raise ModelError(f"joint name must be a string, got {self.name!r}")
        object.__setattr__(self, "type", choice(JointType, self.type, "joint type"))
        axis = _vec3(self.axis, f"axis of joint {self.name!r}")
        n = math.hypot(*axis)  # no overflow: an axis of (1e300, 0, 0) is the x axis, not zero
        if self.type != JointType.FIXED and n < 1e-12:
            raise ModelError(f"joint {self.name!r}: the axis must not be zero")
        if n > 0:
            axis = (axis[0] / n, axis[1] / n, axis[2] / n)
        object.__setattr__(self, "axis", axis)
        object.__setattr__(self, "origin", _vec3(self.origin, f"origin of joint {self.name!r}"))
        lo, up, off = (_number(v, f"{k} of joint {self.name!r}") for v, k in self._bounds())
        if math.isnan(lo) or math.isnan(up) or not math.isfinite(off):
            raise ModelError(f"joint {self.name!r}: limits and offset must be numbers (got {lo}, {up}, {off})")
        if lo > up:
            raise ModelError(f"joint {self.name!r}: lower limit {lo} is above upper limit {up}")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", up)
        object.__setattr__(self, "offset", off)

    def _bounds(self):
        return ((self.lower, "lower limit"), (self.upper, "upper limit"), (self.offset, "offset"))

    # --- constructors in KDL's vocabulary -------------------------------------------------
    @classmethod
    def fixed(cls, name: str = "") -> Joint:
        """KDL's ``Joint::None``."""
        return cls(name, JointType.FIXED)

    @classmethod
    def revolute(cls, name: str, axis=(0, 0, 1), origin=(0, 0, 0), **limits) -> Joint:
        """KDL's ``RotAxis``: rotation about ``axis`` through ``origin``; ``lower, upper, offset`` [rad]."""
        return cls(name, JointType.REVOLUTE, axis, origin, **limits)

    @classmethod
    def prismatic(cls, name: str, axis=(0, 0, 1), **limits) -> Joint:
        """KDL's ``TransAxis``: translation along ``axis``; ``lower, upper, offset`` [m]."""
        return cls(name, JointType.PRISMATIC, axis, **limits)

    @classmethod
    def rot_x(cls, name: str, **limits) -> Joint:
        return cls.revolute(name, (1, 0, 0), **limits)

    @classmethod
    def rot_y(cls, name: str, **limits) -> Joint:
        return cls.revolute(name, (0, 1, 0), **limits)

    @classmethod
    def rot_z(cls, name: str, **limits) -> Joint:
        return cls.revolute(name, (0, 0, 1), **limits)

    @classmethod
    def trans_x(cls, name: str, **limits) -> Joint:
        return cls.prismatic(name, (1, 0, 0), **limits)

    @classmethod
    def trans_y(cls, name: str, **limits) -> Joint:
        return cls.prismatic(name, (0, 1, 0), **limits)

    @classmethod
    def trans_z(cls, name: str, **limits) -> Joint:
        return cls.prismatic(name, (0, 0, 1), **limits)

    # --- queries --------------------------------------------------------------------------
    @property
    def is_moving(self) -> bool:
        return self.type != JointType.FIXED

    def motion(self, q: float = 0.0) -> np.ndarray:
        """The joint's 4x4 motion at coordinate ``q`` (offset included), in the segment's root frame."""
        from .. import spatial

        v = float(q) + self.offset
        if self.type == JointType.REVOLUTE:
            o = np.asarray(self.origin)
            return spatial.frame(position=o) @ spatial.rot_axis(self.axis, v) @ spatial.frame(position=-o)
        if self.type == JointType.PRISMATIC:
            return spatial.frame(position=np.asarray(self.axis) * v)
        return np.eye(4)

    def with_limits(self, lower: float, upper: float) -> Joint:
        return replace(self, lower=lower, upper=upper)
