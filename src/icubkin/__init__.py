"""icubkin: a validated kinematic model of the iCub humanoid and the kinematics engine under it.

Units are SI throughout (metres, radians). Poses are 4x4 homogeneous
matrices; ``q`` has shape ``(..., n)``; Jacobians ``(..., 6, n)`` with rows
(vx, vy, vz, wx, wy, wz), reference point at the tip, expressed in the base
frame of the chain or tree.
"""

from . import spatial
from .errors import (
    DuplicateNameError,
    IcubkinError,
    InvalidFrameError,
    JointLimitError,
    ModelError,
    NonFiniteError,
    ShapeError,
    UnknownNameError,
)
from .errors import UrdfError
from .io.urdf import load_urdf, read_urdf, save_urdf
from .model.coupling import CoupledTree, Coupling
from .model import Chain, DHConvention, DHRow, Joint, JointType, Segment, Tree
from .robots.icub import icub

__version__ = "0.1.0"

__all__ = [
    "icub", "Chain", "Tree", "Segment", "Joint", "JointType", "DHRow", "DHConvention", "spatial",
    "IcubkinError", "ShapeError", "NonFiniteError", "InvalidFrameError", "UnknownNameError",
    "DuplicateNameError", "JointLimitError", "ModelError", "__version__",
    "load_urdf", "read_urdf", "save_urdf", "Coupling", "CoupledTree", "UrdfError",
]
