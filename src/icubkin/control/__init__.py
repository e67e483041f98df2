"""Controllers built on the kinematics: the seed's resolved-rate velocity controller, trajectories."""

from .resolved_rate import ControllerLog, ControllerParams, follow, reach
from .trajectories import circle_poses

__all__ = ["ControllerParams", "ControllerLog", "reach", "follow", "circle_poses"]
