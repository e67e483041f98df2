"""The seed's Webots model of the iCub, rebuilt from its Appendix B (section 5.3).

Webots (2008) nests one Servo node per joint: each node has a ``translation``
from its parent node and a rotation axis; the servo's position turns the node
about that axis. No node carries a fixed rotation, so at q = 0 every node frame
is aligned with the Webots world frame (x right, y up, z backward) and

    pose(node) = pose(parent) @ Trans(translation) @ Rot(axis, q).

:func:`servos` gives that data per joint, :func:`webots_tree` the model as an
icubkin :class:`~icubkin.model.tree.Tree`, with the joint names, limits and tree
structure of ``icubkin.icub()`` (the head's fixed ``head`` frame at the eyes-tilt
node), so both take the same ``q``. Appendix B has no hand or foot rows; the tips
``r_hand``, ``l_hand``, ``r_foot``, ``l_foot`` are hung on the last servo with the
DH model's offset and orientation at q = 0 (``icub(frame="webots")``), and the eyes
``r_eye``, ``l_eye`` at their vergence nodes with the DH model's orientation.

Variants (data only; the construction is the same):

* ``"printed"``: Appendix B as printed, typos included (``tables.APPENDIX_B``).
* ``"corrected"``: the typos of docs/appendix_b.md section 5 fixed (shoulder pitch x
  0.0065 -> 0.00605, the left shoulder yaw and left forearm axes, the neck pitch,
  eyes tilt and left eye version translations, the vergence axes), keeping the
  model's own simplifications: the shoulder pitch and roll turn about the body axes
  (15 deg off the iCub's) and the legs are 240 and 220 mm long (DH: 223.6, 213).
* ``"corrected_axes"``: ``"corrected"`` with every axis taken from the DH model.
* ``"dh"``: every node at the DH model's joint point (the DH frame origin, what
  Appendix B's coordinates were read from) turning about the DH axis: the Webots
  construction fed the DH model's geometry, which reproduces ``icub(frame="webots")``
  exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from itertools import pairwise

import numpy as np

from ... import spatial
from ...errors import UnknownNameError
from ...model.joint import Joint
from ...model.segment import Segment
from ...model.tree import Tree
from . import tables
from .build import FRAME_ROTATIONS, IcubFrame, icub

__all__ = ["PARENTS", "TIPS", "VARIANTS", "Servo", "dh_joint_lines", "servos", "webots_tree"]

VARIANTS = ("printed", "corrected", "corrected_axes", "dh")

#: The parent node of each servo (None: the Webots model's origin, the middle of the torso).
PARENTS: dict[str, str | None] = {
    "torso_pitch": None,
    "torso_roll": "torso_pitch",
    "torso_yaw": "torso_roll",
    "r_hip_pitch": None,
    "l_hip_pitch": None,
    "neck_pitch": "torso_yaw",
    "neck_roll": "neck_pitch",
    "neck_yaw": "neck_roll",
    "eyes_tilt": "neck_yaw",
    "r_eye_version": "eyes_tilt",
    "r_eye_vergence": "r_eye_version",
    "l_eye_version": "eyes_tilt",
    "l_eye_vergence": "l_eye_version",
}
for _s in ("r", "l"):
    _arm = ["torso_yaw"] + [
        f"{_s}_{j}"
        for j in (
            "shoulder_pitch",
            "shoulder_roll",
            "shoulder_yaw",
            "elbow",
            "wrist_prosup",
            "wrist_pitch",
            "wrist_yaw",
        )
    ]
    _leg: list[str | None] = [None]
    _leg += [f"{_s}_{j}" for j in ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")]
    for _c in (list[str | None](_arm), _leg):
        PARENTS.update({str(b): a for a, b in pairwise(_c)})

#: End-effector frames hung on the last servo of a limb (Appendix B has none).
TIPS = {
    "r_hand": "r_wrist_yaw",
    "l_hand": "l_wrist_yaw",
    "r_foot": "r_ankle_roll",
    "l_foot": "l_ankle_roll",
    "r_eye": "r_eye_vergence",
    "l_eye": "l_eye_vergence",
}

#: The typo fixes of ``"corrected"`` (Webots frame, metres), each with docs/appendix_b.md's item.
CORRECTIONS: dict[str, dict[str, tuple[tuple[float, float, float], str]]] = {
    "translation": {
        "r_shoulder_pitch": ((0.00605, 0.143, 0.0226), "item 8: 0.0065 for 0.00605"),
        "l_shoulder_pitch": ((-0.00605, 0.143, 0.0226), "item 8"),
        "neck_pitch": ((0.0, 0.193, -0.00231), "item 1: -0.231 for -0.00231"),
        "eyes_tilt": ((0.0, 0.083, -0.05399), "item 2: z component missing"),
        "l_eye_version": ((-0.034, 0.0, 0.0), "item 3: wrong sign"),
    },
    "axis": {
        "l_shoulder_yaw": ((0, -1, 0), "item 5: (0, 0, 1) is perpendicular to the DH axis"),
        "l_wrist_prosup": ((0, -1, 0), "item 6: the mirror of the right forearm"),
        "r_eye_vergence": ((0, 1, 0), "item 4: (0, 0, 1) rolls the eye"),
        "l_eye_vergence": ((0, -1, 0), "tables.HEAD_AXIS_CORRECTIONS: vergence, not a second version"),
    },
}


@dataclass(frozen=True)
class Servo:
    """One Servo node: its parent node, translation from it and rotation axis (Webots frame, metres)."""

    name: str
    parent: str | None
    translation: tuple[float, float, float]
    axis: tuple[float, float, float]


def _printed() -> dict[str, tuple]:
    return {name: (t, ax) for rows in tables.APPENDIX_B.values() for name, _, t, ax in rows}


def _w() -> np.ndarray:
    return FRAME_ROTATIONS[IcubFrame.WEBOTS]


@cache
def dh_joint_lines() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``{joint: (point, unit axis)}`` of the DH model's joint lines at q = 0 (Webots frame, metres)."""
    dh = icub(frame="webots")
    G = dh.fk_all(np.zeros(dh.nq))
    index = {n: i for i, n in enumerate(dh.segment_names)}
    out = {}
    for name in dh.joint_names:
        parent = dh.parent_of(name)
        P = np.eye(4) if parent == dh.base_name else G[index[parent]]
        j = dh.segment(name).joint
        out[name] = (P[:3, :3] @ np.asarray(j.origin) + P[:3, 3], P[:3, :3] @ np.asarray(j.axis))
    return out


def _absolute(rows: dict[str, tuple]) -> dict[str, np.ndarray]:
    pos: dict[str, np.ndarray] = {}

    def at(name):
        if name not in pos:
            parent = PARENTS[name]
            base = np.zeros(3) if parent is None else at(parent)
            pos[name] = base + np.asarray(rows[name][0], dtype=np.float64)
        return pos[name]

    for name in rows:
        at(name)
    return pos


def servos(variant: str = "printed") -> tuple[Servo, ...]:
    """The Servo nodes of a variant, in Appendix B's order."""
    if variant not in VARIANTS:
        raise UnknownNameError(variant, VARIANTS, "Webots model variant")
    rows = _printed()
    if variant != "printed":
        for name, (t, _) in CORRECTIONS["translation"].items():
            rows[name] = (t, rows[name][1])
        for name, (ax, _) in CORRECTIONS["axis"].items():
            rows[name] = (rows[name][0], ax)
    if variant in ("corrected_axes", "dh"):
        lines = dh_joint_lines()
        rows = {n: (t, tuple(lines[n][1])) for n, (t, _) in rows.items()}
    if variant == "dh":
        absolute = {n: lines[n][0] for n in rows}  # the DH frame origins, which Appendix B's coordinates read
        rows = {
            n: (tuple(absolute[n] - (absolute[p] if (p := PARENTS[n]) else 0.0)), ax) for n, (_, ax) in rows.items()
        }
    return tuple(Servo(n, PARENTS[n], _vec3(t), _vec3(ax)) for n, (t, ax) in rows.items())


def _vec3(v) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


@cache
def _build(variant: str, frame: IcubFrame) -> Tree:
    dh = icub(frame="webots")
    G = dh.fk_all(np.zeros(dh.nq))
    index = {n: i for i, n in enumerate(dh.segment_names)}
    lines = dh_joint_lines()
    nodes = {s.name: s for s in servos(variant)}
    pos = _absolute({n: (s.translation, s.axis) for n, s in nodes.items()})
    # absolute q = 0 frames: servo nodes aligned with the world; tips and the head frame as in the DH model
    frames = {n: spatial.frame(None, p) for n, p in pos.items()}
    frames["head"] = spatial.frame(G[index["head"], :3, :3], pos["eyes_tilt"])
    for tip, servo in TIPS.items():
        dh_tip = G[index[tip]]
        offset = dh_tip[:3, 3] - lines[servo][0] if tip.endswith(("hand", "foot")) else np.zeros(3)
        frames[tip] = spatial.frame(dh_tip[:3, :3], pos[servo] + offset)
    to_frame = spatial.frame(FRAME_ROTATIONS[frame] @ _w())  # Webots -> seed -> the requested frame
    tree = Tree("root")
    for name in dh.segment_names:  # the DH tree's order and structure
        parent = dh.parent_of(name)
        if name == "eyes_tilt":
            parent = "head"
        P = np.eye(4) if parent == dh.base_name else frames[parent]
        Pinv = spatial.inverse(P)
        f_tip = Pinv @ frames[name]
        seg_dh = dh.segment(name)
        if name in nodes:
            j = seg_dh.joint
            axis = Pinv[:3, :3] @ np.asarray(nodes[name].axis, dtype=np.float64)
            origin = Pinv[:3, :3] @ pos[name] + Pinv[:3, 3]
            seg = Segment(name, Joint.revolute(name, axis, origin, lower=j.lower, upper=j.upper), f_tip)
        else:
            seg = Segment(name, None, f_tip)
        if parent == dh.base_name:
            seg = seg.transformed(to_frame)
        tree = tree.add_segment(seg, parent)
    return tree


def webots_tree(variant: str = "printed", frame: str = "webots") -> Tree:
    """The seed's Webots model as a Tree (joint names, order and limits of ``icubkin.icub()``).

    Args:
        variant: ``"printed"``, ``"corrected"``, ``"corrected_axes"`` or ``"dh"`` (see the module).
        frame: the base frame: ``"webots"`` (the model's own), ``"seed"`` or ``"root"``.
    """
    if variant not in VARIANTS:
        raise UnknownNameError(variant, VARIANTS, "Webots model variant")
    try:
        f = IcubFrame(frame)
    except ValueError:
        raise UnknownNameError(frame, [m.value for m in IcubFrame], "iCub frame") from None
    return _build(variant, f)
