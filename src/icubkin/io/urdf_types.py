"""What the URDF reader and writer share: the model they exchange and the roll-pitch-yaw convention.

Frames: URDF's ``rpy`` is ``Rz(yaw) Ry(pitch) Rx(roll)`` (fixed axes x, y, z), angles in radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..model.coupling import CoupledTree, Coupling
from ..model.tree import Tree

__all__ = ["AXIS_SUFFIX", "UrdfModel", "matrix_rpy"]

#: name suffix of the helper segment that turns a URDF joint's axis onto a segment's joint axis
AXIS_SUFFIX = "__axis"


@dataclass(frozen=True)
class UrdfModel:
    """What :func:`read_urdf` returns.

    Attributes:
        name: the ``<robot name>``.
        tree: the kinematic tree (mimic joints are ordinary joints of it).
        coupling: mimic constraints as a :class:`Coupling` (the identity when there are none).
        mimic: ``{joint: (followed joint, multiplier, offset)}`` as written in the file.
        world: the URDF's root link when a floating joint hangs the tree on it (the tree calls it ``world``).
        geometry: ``{link: [Geometry, ...]}`` with ``geometry=True``, else None.
    """

    name: str
    tree: Tree
    coupling: Coupling
    mimic: dict = field(default_factory=dict)
    world: str | None = None
    geometry: dict | None = None

    @property
    def coupled(self) -> CoupledTree:
        """The tree driven by its actuated joints (mimic joints follow)."""
        return CoupledTree(self.tree, self.coupling)


def matrix_rpy(R: np.ndarray) -> tuple[float, float, float]:
    """Roll, pitch, yaw with ``Rz(y) Ry(p) Rx(r) = R``, stable at gimbal lock (roll absorbs the rest)."""
    y = math.atan2(R[1, 0], R[0, 0])
    c, s = math.cos(y), math.sin(y)
    p = math.atan2(-R[2, 0], c * R[0, 0] + s * R[1, 0])
    r = math.atan2(s * R[0, 2] - c * R[1, 2], c * R[1, 1] - s * R[0, 1])
    return r, p, y
