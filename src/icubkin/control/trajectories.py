"""Reference trajectories: a circle of poses (the seed's sections 6.3.1-6.3.2), built one way.

Frames and units: every position and orientation is in the caller's base frame
(the robot's root frame for the iCub), metres and radians.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import spatial
from ..errors import ModelError

__all__ = ["Circle", "circle", "circle_poses"]


def _unit(v, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64).reshape(3)
    norm = float(np.linalg.norm(a))
    if not np.isfinite(norm) or norm == 0.0:
        raise ModelError(f"{what} must be a finite non-zero 3-vector, got {a.tolist()}")
    return a / norm


def circle_poses(center, radius: float, normal, orientation, n: int = 24) -> np.ndarray:
    """``n`` poses (n, 4, 4) evenly spaced on a circle, all with the same orientation.

    Args:
        center: (3,) circle centre [m]. radius: [m]. normal: (3,) the circle plane's normal.
        orientation: (3, 3) rotation (or a 4x4 frame) every pose keeps.
        n: number of points; the first lies along ``normal x helper`` (helper: x, or y when
            the normal is close to x), the others follow counter-clockwise about ``normal``.
    """
    c = np.asarray(center, dtype=np.float64)
    nrm = _unit(normal, "the circle's normal")
    helper = np.array([1.0, 0, 0]) if abs(nrm[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(nrm, helper)
    u /= np.linalg.norm(u)
    v = np.cross(nrm, u)
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    pts = c + radius * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)
    R = np.asarray(orientation, dtype=np.float64)[:3, :3]
    return spatial.frame(np.broadcast_to(R, (n, 3, 3)), pts)


@dataclass(frozen=True)
class Circle:
    """A circle of tip poses: centre (3,) [m], radius [m], plane normal (3,), orientation (3, 3), poses (n, 4, 4)."""

    center: np.ndarray
    radius: float
    normal: np.ndarray
    orientation: np.ndarray
    poses: np.ndarray = field(repr=False)

    @property
    def points(self) -> np.ndarray:
        """(n, 3) the circle's points [m]."""
        return self.poses[:, :3, 3]

    @property
    def n(self) -> int:
        return len(self.poses)

    def dense(self, m: int = 200) -> np.ndarray:
        """(m+1, 3) points of the whole circle, closed, for plotting."""
        return np.concatenate(
            [circle_poses(self.center, self.radius, self.normal, self.orientation, m)[:, :3, 3], self.points[:1]]
        )

    def with_orientation(self, R) -> Circle:
        """The same circle with every pose at orientation ``R`` (3, 3)."""
        return circle(self.center, self.radius, self.normal, R, self.n)


def circle(center, radius: float, normal, orientation, n: int = 24) -> Circle:
    """A :class:`Circle` of ``n`` poses (see :func:`circle_poses` for the arguments)."""
    c = np.asarray(center, dtype=np.float64).reshape(3)
    R = np.asarray(orientation, dtype=np.float64)[:3, :3]
    nrm = _unit(normal, "the circle's normal")
    return Circle(c, float(radius), nrm, R, circle_poses(c, radius, nrm, R, n))
