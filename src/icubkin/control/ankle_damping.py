"""Foot damping control: each loaded foot's ankle yields to the measured centre-of-pressure error.

A position-servoed ankle holds the foot rigidly to the leg, so any torque the body puts through it
shows up at the sole: in MuJoCo (and on a stiff robot) the swing leg's start rocks the stance foot
on its heel or its inner edge for a few milliseconds, the ZMP touching the sole's border (issue 21's
"lift-off dip"). Kajita et al.'s damping control (*Biped walking stabilization based on linear
inverted pendulum tracking*, IROS 2010, eq. 16) closes the loop on the floor's wrench instead: the
ankle's reference angle moves with the torque error,

    d(dtheta_j)/dt = a_j . ((p - p_d) x f) / D  -  dtheta_j / T,

where, per ankle joint ``j`` of a foot in contact, ``a_j`` is its axis (sole frame), ``f`` the floor's
force on the foot and ``p``, ``p_d`` the measured and desired centres of pressure on the contact
plane (sole frame). ``a_j . ((p - p_d) x f)`` is the joint's torque error: the floor's moment about
the joint minus the moment it would have with the CoP at ``p_d`` (the joint's position cancels).
Below ``1 / T`` the ankle stays position-controlled (the offset returns to zero in ``T`` seconds:
the walk's posture is the IK's); above it, a ``D`` [N m s/rad] damper in series with the servo lets
the foot stay flat while the torque passes. ``clip`` [rad] bounds each offset.

The controller calls :meth:`AnkleDamping.axes` once per IK tick (the ankle axes move slowly) and
:meth:`AnkleDamping.step` at every servo period, with the wrenches of
:class:`~icubkin.estimation.FootWrenches`; :meth:`AnkleDamping.apply` adds the offsets to a command.
Radians, N, N m, metres, seconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import IcubkinError
from ..model.humanoid import Humanoid
from ..options import positive
from .command import Command

__all__ = ["AnkleDampingSettings", "AnkleDamping", "ankle_joints"]


@dataclass(frozen=True)
class AnkleDampingSettings:
    """``damping`` D [N m s/rad], ``return_time`` T [s], ``clip`` [rad] per offset, ``min_load`` [N]:
    the vertical force below which a foot counts as unloaded (its offsets then only return)."""

    damping: float
    return_time: float
    clip: float
    min_load: float = 20.0

    def __post_init__(self):
        positive(self.damping, "AnkleDampingSettings.damping")
        positive(self.return_time, "AnkleDampingSettings.return_time")
        positive(self.clip, "AnkleDampingSettings.clip")


def ankle_joints(robot: Humanoid, sole: str) -> tuple[str, str]:
    """The two joints nearest the sole frame ``sole`` on its chain from the base (the ankle's pitch
    and roll on the iCub and TALOS); raises when the chain has fewer than two joints."""
    names = robot.tree.chain(sole).joint_names
    if len(names) < 2:
        raise IcubkinError(f"{robot.name}: the chain to {sole!r} has {len(names)} joint(s), not an ankle's two")
    return names[-2], names[-1]


class AnkleDamping:
    """The damping control of the module docstring for both feet of ``robot``.

    Args:
        robot: the description; ``settings``: :class:`AnkleDampingSettings`.
        joints: the command's joints (the measurement's order).

    State: :attr:`offsets` (2, 2) [rad], per foot (left, right) per ankle joint (the chain's order).
    """

    def __init__(self, robot: Humanoid, settings: AnkleDampingSettings, joints):
        self.robot, self.s = robot, settings
        joints = list(joints)
        self.names = [ankle_joints(robot, f.sole) for f in robot.feet]
        missing = [n for pair in self.names for n in pair if n not in joints]
        if missing:
            raise IcubkinError(f"the ankle joints {missing} are not among the commanded joints")
        self.index = np.array([[joints.index(n) for n in pair] for pair in self.names])  # (2, 2) into the command
        tree = robot.tree
        self._cols = np.array([tree.columns(pair) for pair in self.names])  # (2, 2) into q
        self.axes_sole = np.zeros((2, 2, 3))  # per foot, per joint: the axis in the sole frame
        self.offsets = np.zeros((2, 2))
        self.axes(robot.standing_q)

    def reset(self) -> None:
        self.offsets = np.zeros((2, 2))

    def axes(self, q: np.ndarray) -> None:
        """The ankle axes in the sole frames at the posture ``q`` (nq,) (once per tick)."""
        tree = self.robot.tree
        for i, foot in enumerate(self.robot.feet):
            J, T = tree.jacobian(q, foot.sole, with_pose=True)
            self.axes_sole[i] = (T[:3, :3].T @ J[3:6, self._cols[i]]).T

    def step(self, wrenches: np.ndarray, cops: np.ndarray, desired: np.ndarray, dt: float) -> np.ndarray:
        """Advance the offsets by ``dt`` [s] and return them (2, 2) [rad].

        ``wrenches`` (2, 6): the floor's force and moment on each foot about its sole frame, in the
        sole frame; ``cops`` (2, 2): the measured centres of pressure (sole frame x, y; NaN when
        unloaded); ``desired`` (2, 2): the desired ones (sole frame)."""
        s = self.s
        decay = self.offsets * (dt / s.return_time)
        for i in range(2):
            f = wrenches[i, :3]
            rate = np.zeros(2)
            if f[2] > s.min_load and np.all(np.isfinite(cops[i])):
                d = np.array([cops[i, 0] - desired[i, 0], cops[i, 1] - desired[i, 1], 0.0])
                rate = self.axes_sole[i] @ np.cross(d, f) / s.damping
            self.offsets[i] = np.clip(self.offsets[i] + dt * rate - decay[i], -s.clip, s.clip)
        return self.offsets

    def apply(self, command: Command) -> Command:
        """``command`` with the offsets added to the ankles' position references."""
        q = command.q.copy()
        np.add.at(q, self.index.ravel(), self.offsets.ravel())
        return Command(q, command.qdot, command.tau)
