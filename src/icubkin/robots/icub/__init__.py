"""The iCub humanoid: tables (data) and the builder."""

from .build import FRAME_ROTATIONS, IcubFrame, icub
from .ikin import build_ikin, ikin_tree

__all__ = ["icub", "IcubFrame", "FRAME_ROTATIONS", "build_ikin", "ikin_tree"]
