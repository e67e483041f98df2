"""The iCub humanoid: tables (data) and the builder."""

from .build import FRAME_ROTATIONS, IcubFrame, icub

__all__ = ["icub", "IcubFrame", "FRAME_ROTATIONS"]
