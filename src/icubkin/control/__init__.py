"""Controllers and their contract with the robot: what a controller reads (:class:`Measurement`), what
it sends (:class:`Command`), the plant and controller protocols, streaming references between ticks
(:class:`JointStream`), the foot force difference control, the ankles' damping control on the measured centres of
pressure (:mod:`.ankle_damping`), and controllers built on the kinematics:
the seed's resolved-rate velocity controller, iKin's minimum-jerk Cartesian controller
(:mod:`.cartesian`), trajectories, Pattacini's protocol (:mod:`.pattacini`)."""

from .ankle_damping import AnkleDamping, AnkleDampingSettings
from .cartesian import CartesianLog, MinJerkCartesian, reach_pose
from .command import Command, Controller, Plant
from .force_difference import FootForceDifference
from .measurement import Measurement, PrivilegedState, Readings
from .resolved_rate import ControllerLog, ControllerParams, follow, reach
from .streaming import JointStream, StreamSettings
from .trajectories import circle_poses

__all__ = [
    "Measurement",
    "Readings",
    "PrivilegedState",
    "Command",
    "Plant",
    "Controller",
    "JointStream",
    "StreamSettings",
    "FootForceDifference",
    "AnkleDamping",
    "AnkleDampingSettings",
    "ControllerParams",
    "ControllerLog",
    "reach",
    "follow",
    "circle_poses",
    "MinJerkCartesian",
    "CartesianLog",
    "reach_pose",
]
