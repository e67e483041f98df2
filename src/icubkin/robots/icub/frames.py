"""The three frames the iCub can be built in (see docs/frames.md), defined once.

- ``"root"``: today's iCub root frame (iKin, the official URDFs): origin at the torso pitch axis,
  x backward, y right, z up;
- ``"seed"``: the frame of the seed's Appendix A as printed (its ``T_Ro0``): x left, y backward, z up;
- ``"webots"``: the seed's Webots frame (Figures 6.1, 6.2, Appendix B): x right, y up, z backward.
"""

from __future__ import annotations

from enum import Enum

import numpy as np

__all__ = ["IcubFrame", "FRAME_ROTATIONS", "FRAME_CHOICES"]


class IcubFrame(str, Enum):
    ROOT = "root"
    SEED = "seed"
    WEBOTS = "webots"


#: Rotations that map seed-frame coordinates into each frame: p_frame = R p_seed.
FRAME_ROTATIONS = {
    IcubFrame.ROOT: np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),  # Rz(-90 deg)
    IcubFrame.SEED: np.eye(3),
    IcubFrame.WEBOTS: np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]),
}


#: the frames' names, for command lines and messages
FRAME_CHOICES = tuple(f.value for f in IcubFrame)
