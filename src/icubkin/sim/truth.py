"""The simulator's truth about a humanoid at one instant: for the log, never for a controller.

:class:`GroundTruth` is what an experiment logs and judges a run by: the full ``q`` with the true
floating base, the true CoM, the floor's contact forces on each sole and where they act, the ZMP
(their centre of pressure) and its margin inside the support polygon of the soles in contact, the
sole boxes' poses, the joint speeds and actuator torques, and which other bodies touch the floor.

Definitions (world frame, z up, the floor z = 0; SI units): a sole is *in contact* when the floor's
vertical force on it exceeds :data:`CONTACT_N`; the ZMP is :func:`icubkin.wholebody.center_of_pressure`
of every sole contact force (NaN without support) and the margin its signed distance to the edge of
the convex hull of the contact boxes in contact (``-inf`` without support).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import wholebody as wb
from ..model.humanoid import Humanoid
from ..spatial import quat_wxyz_matrix, yaw_pitch_roll
from .humanoid_model import FREE_JOINT, sole_geom_name

__all__ = ["CONTACT_N", "GroundTruth", "TruthReader"]

#: [N] a sole carrying less vertical force is not in contact (3 % of the iCub's weight; the same
#: definition for every robot, so that "in contact" means the same in every log)
CONTACT_N = 10.0


@dataclass(frozen=True)
class GroundTruth:
    """One instant's truth (see the module docstring).

    ``t`` [s]; ``q`` (nq,) the description's coordinates with the true base; ``com`` (3,) [m];
    ``forces`` (2, 3) [N] the floor's total force on the left and right sole; ``sole_pose`` (2, 4, 4)
    the sole boxes' centre frames; ``zmp`` (2,) [m]; ``margin`` [m]; ``joint_speed``, ``torque``
    (n,) in the description's actuated order [rad/s, N m]; ``other_contacts`` the bodies other than
    the soles touching the floor.
    """

    t: float
    q: np.ndarray
    com: np.ndarray
    forces: np.ndarray
    sole_pose: np.ndarray
    zmp: np.ndarray
    margin: float
    joint_speed: np.ndarray
    torque: np.ndarray
    other_contacts: tuple[str, ...]


class TruthReader:
    """Reads :class:`GroundTruth` off a MuJoCo model compiled by :func:`.humanoid_model.humanoid_spec`."""

    def __init__(self, robot: Humanoid, model, data):
        self.robot, self.model, self.data = robot, model, data
        self.root = model.body(robot.tree.root).id
        self.sole_geoms = [model.geom(sole_geom_name(f.sole)).id for f in robot.feet]
        self.by_geom = {g: i for i, g in enumerate(self.sole_geoms)}  # sole geom id -> side
        self.boxes = [wb.Sole.box(sole_geom_name(f.sole), f.size) for f in robot.feet]
        names = robot.actuated
        self.vadr = np.array([model.joint(n).dofadr[0] for n in names])
        self.qadr = np.array([model.joint(n).qposadr[0] for n in names])
        self.cols = robot.tree.columns(names)
        self.base = int(model.joint(FREE_JOINT).qposadr[0])
        self.actuator = np.array([model.actuator(n).id for n in names])

    def q_of(self, qpos: np.ndarray) -> np.ndarray:
        """The description's ``q`` (nq,) of MuJoCo's ``qpos``: the base (x, y, z, yaw, pitch, roll), the joints."""
        q = np.zeros(self.robot.tree.nq)
        a = self.base
        q[:3] = qpos[a : a + 3]
        q[3:6] = yaw_pitch_roll(quat_wxyz_matrix(*qpos[a + 3 : a + 7]))
        q[self.cols] = qpos[self.qadr]
        return q

    def sole_pose(self, side: int) -> np.ndarray:
        """The pose (4, 4) of sole ``side``'s (0 left, 1 right) contact box centre, world frame."""
        g = self.sole_geoms[side]
        T = np.eye(4)
        T[:3, :3] = self.data.geom_xmat[g].reshape(3, 3)
        T[:3, 3] = self.data.geom_xpos[g]
        return T

    def contacts(self, floor_contacts) -> tuple[list[tuple[np.ndarray, np.ndarray]], tuple[str, ...]]:
        """Per sole ``(points (k, 3), forces (k, 3))`` of its floor contacts (the floor's force on the
        foot, world frame), and the other bodies touching the floor; from :func:`.contacts.floor_contacts`."""
        m, by_geom = self.model, self.by_geom
        pts: list[list] = [[], []]
        fs: list[list] = [[], []]
        others: set[str] = set()
        for geom, p, f in floor_contacts:
            side = by_geom.get(geom)
            if side is None:
                others.add(m.body(m.geom_bodyid[geom]).name)
                continue
            pts[side].append(p)
            fs[side].append(f)
        out = [(np.array(p).reshape(-1, 3), np.array(f).reshape(-1, 3)) for p, f in zip(pts, fs)]
        return out, tuple(sorted(others))

    def read(self, t: float, qpos: np.ndarray, qvel: np.ndarray, floor_contacts) -> GroundTruth:
        """The truth at the state ``(t, qpos, qvel)`` MuJoCo's last forward pass computed its
        kinematics, contacts and forces at (``floor_contacts`` from that pass)."""
        d = self.data
        contacts, others = self.contacts(floor_contacts)
        forces = np.zeros((2, 3))
        poses = np.array([self.sole_pose(i) for i in range(2)])
        pts, fs, touching, at = [], [], [], []
        for i, (p, f) in enumerate(contacts):
            if len(f):
                forces[i] = f.sum(axis=0)
                pts.append(p)
                fs.append(f)
            if forces[i, 2] > CONTACT_N:
                touching.append(self.boxes[i])
                at.append(poses[i])
        if touching and np.concatenate(fs)[:, 2].sum() <= 0.0:
            # a foot pulled down on an edge of a floor piece (its contacts' normals point down) as much
            # as the other pushes: the loaded feet alone have a centre of pressure
            loaded = [i for i in range(len(pts)) if fs[i][:, 2].sum() > CONTACT_N]
            pts, fs = [pts[i] for i in loaded], [fs[i] for i in loaded]
        if touching and pts:
            zmp = wb.center_of_pressure(np.concatenate(pts), np.concatenate(fs))
            margin = wb.stability_margin(zmp, wb.support_polygon(touching, at))
        else:
            zmp, margin = np.full(2, np.nan), -np.inf
        return GroundTruth(
            t=float(t),
            q=self.q_of(qpos),
            com=d.subtree_com[self.root].copy(),
            forces=forces,
            sole_pose=poses,
            zmp=zmp,
            margin=float(margin),
            joint_speed=qvel[self.vadr].copy(),
            torque=d.actuator_force[self.actuator].copy(),
            other_contacts=others,
        )
