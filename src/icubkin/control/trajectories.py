"""Reference trajectories: circles of poses."""

from __future__ import annotations

import numpy as np

from .. import spatial


def circle_poses(center, radius: float, normal, orientation, n: int = 24) -> np.ndarray:
    """``n`` poses (n, 4, 4) evenly spaced on a circle, all with the same orientation.

    Args:
        center: (3,) circle centre [m]. radius: [m]. normal: (3,) the circle plane's normal.
        orientation: (3, 3) rotation (or a 4x4 frame) every pose keeps.
    """
    c = np.asarray(center, dtype=np.float64)
    nrm = np.asarray(normal, dtype=np.float64)
    nrm = nrm / np.linalg.norm(nrm)
    helper = np.array([1.0, 0, 0]) if abs(nrm[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(nrm, helper)
    u /= np.linalg.norm(u)
    v = np.cross(nrm, u)
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    pts = c + radius * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)
    R = np.asarray(orientation, dtype=np.float64)[:3, :3]
    return spatial.frame(np.broadcast_to(R, (n, 3, 3)), pts)
