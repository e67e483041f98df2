"""Inverse kinematics: velocity (pinv, KDL's wdls, the seed's dls) and position (default, KDL's NR, NR_JL, LMA)."""

from .result import IKReason, IKResult, pose_errors
from .solve import IKMethod, chain_ik, tree_ik

__all__ = ["IKResult", "IKReason", "IKMethod", "pose_errors", "chain_ik", "tree_ik"]
