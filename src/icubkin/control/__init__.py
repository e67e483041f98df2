"""Controllers built on the kinematics: the seed's resolved-rate velocity controller, iKin's minimum-jerk
Cartesian controller (:mod:`.cartesian`), trajectories, Pattacini's protocol (:mod:`.pattacini`)."""

from .cartesian import CartesianLog, MinJerkCartesian, reach_pose
from .resolved_rate import ControllerLog, ControllerParams, follow, reach
from .trajectories import circle_poses

__all__ = [
    "ControllerParams",
    "ControllerLog",
    "reach",
    "follow",
    "circle_poses",
    "MinJerkCartesian",
    "CartesianLog",
    "reach_pose",
]
