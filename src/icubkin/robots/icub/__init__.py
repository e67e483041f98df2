"""The iCub humanoid: tables (data), the builders, and its named poses and task choices."""

from .build import icub
from .frames import FRAME_CHOICES, FRAME_ROTATIONS, IcubFrame
from .ikin import build_ikin, ikin_tree
from .poses import REACH_ARM, TORSO_JOINTS, TorsoMode, reach_goal, reaching_q, seed_circle, torso_weights

__all__ = [
    "icub",
    "IcubFrame",
    "FRAME_ROTATIONS",
    "FRAME_CHOICES",
    "build_ikin",
    "ikin_tree",
    "TORSO_JOINTS",
    "REACH_ARM",
    "TorsoMode",
    "reaching_q",
    "reach_goal",
    "seed_circle",
    "torso_weights",
]
