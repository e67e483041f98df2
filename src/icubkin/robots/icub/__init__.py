"""The iCub humanoid: tables (data), the builders, and its named poses and task choices."""

from .build import FRAME_ROTATIONS, IcubFrame, icub
from .ikin import build_ikin, ikin_tree
from .poses import REACH_ARM, TORSO_JOINTS, TorsoMode, reach_goal, reaching_q, seed_circle, torso_weights

__all__ = ["icub", "IcubFrame", "FRAME_ROTATIONS", "build_ikin", "ikin_tree", "TORSO_JOINTS", "REACH_ARM",
           "TorsoMode", "reaching_q", "reach_goal", "seed_circle", "torso_weights"]
