"""The iCub's named configurations and task choices, each defined here once.

- :data:`TORSO_JOINTS`: the torso's three joints (frozen in the seed's experiments);
- :data:`REACH_ARM`: the forward reach whose hand pose is the seed's "cube" of section 6.3
  (shoulder pitch -0.5, shoulder roll 0.4, elbow 1.2 rad, the other arm joints 0), for either arm;
- :func:`reaching_q`: a chain's or tree's q at that reach, every other joint at ``clip(neutral)``;
- :func:`reach_goal`: the hand's pose there (the goal of the seed's section 6.3);
- :func:`seed_circle`: the circle of sections 6.3.1-6.3.2 (centred on the goal, 5 cm, 16 points,
  in the frontal plane, every point with the goal's orientation);
- :class:`TorsoMode` and :func:`torso_weights`: the torso frozen (joint weight 0) or free.

Frames: poses are in the base frame of the chain or tree given (for ``icubkin.icub()`` the root
frame: x backward, y right, z up); metres and radians.
"""

from __future__ import annotations

from enum import Enum

import numpy as np

from ... import options
from ...control.trajectories import Circle, circle
from ...errors import UnknownNameError
from ...model.chain import Chain
from ...model.tree import Tree
from .frames import FRAME_ROTATIONS, IcubFrame

__all__ = [
    "standing_q",
    "TORSO_JOINTS",
    "REACH_ARM",
    "TorsoMode",
    "reaching_q",
    "reach_goal",
    "seed_circle",
    "torso_weights",
    "backward",
]

TORSO_JOINTS = ("torso_pitch", "torso_roll", "torso_yaw")

#: The reach of the seed's section 6.3, per arm joint without its side prefix [rad].
REACH_ARM = {"shoulder_pitch": -0.5, "shoulder_roll": 0.4, "shoulder_yaw": 0.0, "elbow": 1.2}

#: The seed's circle: points and radius [m].
SEED_CIRCLE_POINTS, SEED_CIRCLE_RADIUS = 16, 0.05


class TorsoMode(str, Enum):
    """Whether the torso joins an arm's motion: ``"frozen"`` (the seed's choice) or ``"free"``."""

    FROZEN = "frozen"
    FREE = "free"


def _side(tip: str) -> str:
    side = tip.split("_", 1)[0]
    if side not in ("r", "l"):
        raise UnknownNameError(tip, ("r_hand", "l_hand"), "arm tip")
    return side


def reaching_q(robot: Chain | Tree, tip: str = "r_hand") -> np.ndarray:
    """q (nq,) of ``robot`` with ``tip``'s arm at :data:`REACH_ARM`, the rest at ``clip(neutral)``.

    ``robot`` is any chain or tree of the iCub whose joints carry the iCub's names; arm joints it
    lacks are skipped.
    """
    side = _side(tip)
    names = set(robot.joint_names)
    values = {f"{side}_{k}": v for k, v in REACH_ARM.items() if f"{side}_{k}" in names}
    return robot.clip(robot.q_from_dict(values, default=robot.clip(robot.neutral())))


def reach_goal(robot: Chain | Tree, tip: str = "r_hand") -> np.ndarray:
    """The pose (4, 4) of ``tip`` at :func:`reaching_q`, in ``robot``'s base frame [m]."""
    q = reaching_q(robot, tip)
    return robot.fk(q) if isinstance(robot, Chain) else robot.fk(q, tip)


def backward(frame: IcubFrame | str = IcubFrame.ROOT) -> np.ndarray:
    """The robot's backward direction (3,) in ``frame`` (the root frame's x axis)."""
    return FRAME_ROTATIONS[IcubFrame(frame)] @ np.array([0.0, 1.0, 0.0])


def seed_circle(
    robot: Chain | Tree,
    tip: str = "r_hand",
    *,
    n: int = SEED_CIRCLE_POINTS,
    radius: float = SEED_CIRCLE_RADIUS,
    frame: IcubFrame | str = IcubFrame.ROOT,
) -> Circle:
    """Our reading of the seed's circle: centre and orientation of :func:`reach_goal`, in the frontal plane.

    The plane's normal is the robot's backward direction in ``frame`` (the frame ``robot`` was built in).
    """
    goal = reach_goal(robot, tip)
    return circle(goal[:3, 3], radius, backward(frame), goal[:3, :3], n)


def torso_weights(robot: Chain | Tree, mode: TorsoMode | str = TorsoMode.FROZEN) -> dict[str, float] | None:
    """Joint weights for :class:`TorsoMode`: ``{torso joint: 0}`` when frozen, None (all 1) when free."""
    mode = options.choice(TorsoMode, mode, "torso mode")
    if mode is TorsoMode.FREE:
        return None
    return {n: 0.0 for n in TORSO_JOINTS if n in robot.joint_names}


#: joint values [rad] of :func:`standing_q`, per side: knees bent, arms away from the body
#: (inside iKin's arm constraints)
STANDING = (
    ("shoulder_pitch", -0.3),
    ("shoulder_roll", 0.6),
    ("elbow", 0.9),
    ("hip_pitch", 0.3),
    ("knee", -0.6),
    ("ankle_pitch", -0.3),
)


def standing_q(tree: Tree) -> np.ndarray:
    """A standing pose of a floating-base iCub (official URDF names): :data:`STANDING` on both
    sides, others ``clip(neutral())``, the base lowered so that ``l_sole`` is on the ground z = 0
    of the world frame."""
    q = tree.clip(tree.neutral())
    idx = {n: i for i, n in enumerate(tree.joint_names)}
    for s in "lr":
        for j, v in STANDING:
            q[idx[f"{s}_{j}"]] = v
    q[2] -= tree.fk(q, "l_sole")[2, 3]
    return q
