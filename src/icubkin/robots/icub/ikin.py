"""Today's iCub from iKin's tables: data, and the builder :func:`build_ikin`.

The tables are those of iKin (robotology/icub-main,
``src/libraries/iKin/src/iKinFwd.cpp``, BSD-3-Clause, Copyright IIT and the
RobotCub Consortium): the DH rows of ``iCubArm``, ``iCubLeg``, ``iCubEye``
(whose first rows are ``iCubTorso``'s), ``iCubHeadCenter`` and
``iCubInertialSensor``, with their ``H0`` (root frame to the first joint's
frame) and ``HN`` matrices, in iKin's units: metres, degrees (iKin writes
``M_PI/2`` for 90 degrees). A row is ``(a, d, alpha, offset, min, max)`` and
its link is iKin's ``iKinLink``: standard DH, ``T = Rz(q + offset) Tz(d) Tx(a) Rx(alpha)``.

Versions (iKin's own names, parsed by iKin as the number after ``_v``):

==========  ==========================  ===========================  ====================
part        iKin versions               rows that differ             here
==========  ==========================  ===========================  ====================
arm         v1, v1.7, v2 (any 2.x), v3  v1.7: forearm d; v2: hand d  ``arms=`` v1, v1.7, v2
leg         v1, v2.5, v3                all                          ``legs=`` v1, v2.5
eye/head    v1, v2 (= v2.5), v3         all                          ``head=`` v1, v2, v2.5
inertial    v1, v2, v2.5, v3            v2.5: an HN offset           with ``head=``
==========  ==========================  ===========================  ====================

Robot versions (``build_ikin(version)``) bundle the parts: ``"v1"`` (arms v1,
legs v1, head v1), ``"v2"`` (arms v2, legs v1, head v2: iKin has no v2 leg) and
``"v2.5"`` (arms v2, legs v2.5, head v2.5). Not built, and why:

- ``"v2.6"``/``"v2.7"``: iKin has no tables for them (an iKin leg asked for
  ``"right_v2.6"`` falls through to its *left* v2.5 leg); use ``"v2.5"``;
  docs/icub_versions.md shows the official v2.6/v2.7 URDFs match v2.5's except
  for the head IMU.
- ``"v3"`` (iCub 3): the rows are kept below as data, but no iCub 3 URDF ships
  with icub-models to check them, and iKin's v3 eye chain is inconsistent as
  published (its ``H0`` keeps two entries of the v1 ``H0``, so it is not a
  rotation; with the arm's v3 ``H0`` the "right" eye lands on the left).

The tree (same joint and segment names as :func:`icubkin.icub`, the seed's
model, where the joints exist): ``torso_pitch``, ``torso_roll`` (iKin's DH
frames), ``torso_yaw`` (its frame at the joint: each chain's yaw row is that
chain's first fixed frame, as iKin's arm and eye chains each have their own);
the arms ``<s>_shoulder_pitch`` ... ``<s>_wrist_yaw`` and ``<s>_hand`` (iKin's
arm end-effector, ``HN = I``); the legs ``<s>_hip_pitch`` ... ``<s>_ankle_roll``
and ``<s>_foot``; the head ``neck_pitch``, ``neck_roll``, ``neck_yaw`` (frame at
the joint), ``head`` (iKin's ``iCubHeadCenter``: between the eyes, tilt and pan
blocked at 0), ``eyes_tilt`` (shared by both eyes), ``l_eye_pan``,
``r_eye_pan`` with ``l_eye``, ``r_eye`` (iKin's eye frames: z along the
optical axis), and ``head_imu`` (``iCubInertialSensor``'s frame, ``HN``
included). The torso's names follow each joint's axis at q = 0 (iKin's v3
torso, not built, would start with the roll).

Eyes: iKin's eye chains end in one pan joint per eye; the robot commands
``eyes_version`` and ``eyes_vergence``, and iKin (as the gaze controller
does) sets ``left pan = version + vergence / 2``, ``right pan = version -
vergence / 2``. :func:`build_ikin` returns a
:class:`~icubkin.io.urdf.CoupledTree`: its ``q`` has ``eyes_version`` and
``eyes_vergence`` where the tree has the two pans; ``.tree`` is the uncoupled tree.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from ... import spatial
from ...errors import ModelError, UnknownNameError
from ...model.coupling import CoupledTree, Coupling
from ...model.joint import Joint
from ...model.segment import Segment
from ...model.tree import Tree
from .frames import FRAME_ROTATIONS, IcubFrame

__all__ = ["build_ikin", "ikin_tree", "VERSIONS", "PART_VERSIONS", "ARM", "LEG", "EYE", "INERTIAL", "H0", "EYES_LIMITS"]

# --------------------------------------------------------------------------------------------
# iKin's tables: (a [m], d [m], alpha [deg], offset [deg], min [deg], max [deg]) per link
# --------------------------------------------------------------------------------------------
#: H0 rotations (iKinFwd.cpp): root frame -> first joint frame; legs add their translation.
H0 = {
    "v1": ((0, -1, 0, 0), (0, 0, -1, 0), (1, 0, 0, 0), (0, 0, 0, 1)),  # arms, eyes, inertial, torso (< 3)
    "v3": ((0, 0, 1, 0), (0, -1, 0, 0), (1, 0, 0, 0), (0, 0, 0, 1)),
}
H0_LEG = {
    "v1": ((1, 0, 0, 0), (0, 0, 1, 0.0681), (0, -1, 0, -0.1199), (0, 0, 0, 1)),  # right; left: -0.0681
    "v2.5": ((1, 0, 0, 0), (0, 0, 1, 0.0681), (0, -1, 0, -0.1199), (0, 0, 0, 1)),
    "v3": ((1, 0, 0, -0.0216), (0, 0, 1, 0.07365), (0, -1, 0, -0.0605), (0, 0, 0, 1)),
}

_TORSO_LT3 = ((0.032, 0.0, 90.0, 0.0, -22.0, 84.0), (0.0, -0.0055, 90.0, -90.0, -39.0, 39.0))
_TORSO_V3 = ((0.0725, 0.0, -90.0, 0.0, -20.0, 20.0), (0.0, 0.0, 90.0, -90.0, -40.0, 40.0))


def _arm_lt3(side: str, v: float):
    r = side == "r"
    return _TORSO_LT3 + (
        (-0.0233647, -0.1433, 90.0, -105.0, -59.0, 59.0) if r else (0.0233647, -0.1433, -90.0, 105.0, -59.0, 59.0),
        (0.0, -0.10774, 90.0, -90.0, -95.5, 5.0) if r else (0.0, 0.10774, -90.0, 90.0, -95.5, 5.0),
        (0.0, 0.0, -90.0, -90.0, 0.0, 160.8) if r else (0.0, 0.0, 90.0, -90.0, 0.0, 160.8),
        (-0.015, -0.15228, -90.0, -105.0, -37.0, 100.0) if r else (0.015, 0.15228, -90.0, 75.0, -37.0, 100.0),
        (0.015, 0.0, 90.0, 0.0, 5.5, 106.0) if r else (-0.015, 0.0, 90.0, 0.0, 5.5, 106.0),
        (0.0, (-1 if r else 1) * (0.1373 if v < 1.7 else 0.1413), 90.0, -90.0, -50.0, 50.0),
        (0.0, 0.0, 90.0, 90.0, -65.0, 10.0),
        (0.0625, (1 if r else -1) * (0.016 if v < 2.0 else 0.02598), 0.0, 180.0 if r else 0.0, -25.0, 25.0),
    )


_ARM_V3 = {
    "r": _TORSO_V3
    + (
        (-0.0304112, -0.161133, 75.489181, 165.0, -20.0, 60.0),
        (0.0, -0.163978, 90.0, -90.0, -90.0, 2.0),
        (0.0, 0.0, -90.0, -104.5, -5.0, 140.0),
        (-0.01065, -0.2005, -90.0, -105.0, -45.0, 80.0),
        (0.0146593, 0.00308819, 90.0, 0.0, -5.0, 110.0),
        (-0.0020075, -0.1628, 90.0, -90.0, -60.0, 60.0),
        (0.0, 0.0, 90.0, 90.0, -70.0, 25.0),
        (0.0625, 0.016, 0.0, 180.0, -15.0, 35.0),
    ),
    "l": _TORSO_V3
    + (
        (0.0304112, -0.161133, -104.510819, 15.0, -20.0, 60.0),
        (0.0, 0.163978, 90.0, -90.0, -90.0, 2.0),
        (0.0, 0.0, 90.0, 75.5, -5.0, 140.0),
        (0.01065, 0.2005, -90.0, 75.0, -45.0, 80.0),
        (-0.0146593, -0.00308819, 90.0, 0.0, -5.0, 110.0),
        (0.0020075, 0.1628, 90.0, -90.0, -60.0, 60.0),
        (0.0, 0.0, 90.0, 90.0, -70.0, 25.0),
        (0.0625, -0.016, 0.0, 0.0, -15.0, 35.0),
    ),
}

#: iCubArm rows (torso pitch, roll, yaw, then the 7 arm joints) per version and side.
ARM = {
    (ver, side): (_arm_lt3(side, float(ver[1:])) if ver != "v3" else _ARM_V3[side])
    for ver in ("v1", "v1.7", "v2", "v3")
    for side in ("r", "l")
}

#: iCubLeg rows per version and side (hip pitch, roll, yaw, knee, ankle pitch, roll).
LEG = {
    ("v1", "r"): (
        (0.0, 0.0, 90.0, 90.0, -44.0, 132.0),
        (0.0, 0.0, 90.0, 90.0, -119.0, 17.0),
        (0.0, 0.2236, -90.0, -90.0, -79.0, 79.0),
        (-0.213, 0.0, 180.0, 90.0, -125.0, 0.0),
        (0.0, 0.0, 90.0, 0.0, -42.0, 21.0),
        (-0.041, 0.0, 180.0, 0.0, -24.0, 24.0),
    ),
    ("v1", "l"): (
        (0.0, 0.0, -90.0, 90.0, -44.0, 132.0),
        (0.0, 0.0, -90.0, 90.0, -119.0, 17.0),
        (0.0, -0.2236, 90.0, -90.0, -79.0, 79.0),
        (-0.213, 0.0, 180.0, 90.0, -125.0, 0.0),
        (0.0, 0.0, -90.0, 0.0, -42.0, 21.0),
        (-0.041, 0.0, 0.0, 0.0, -24.0, 24.0),
    ),
    ("v2.5", "r"): (
        (0.0, 0.0, 90.0, 90.0, -44.0, 132.0),
        (0.0, 0.0, 90.0, 90.0, -119.0, 17.0),
        (-0.0009175, 0.234545, -90.0, -90.0, -79.0, 79.0),
        (-0.2005, 0.0, 180.0, 90.0, -125.0, 0.0),
        (0.0, 0.0, 90.0, 0.0, -42.0, 21.0),
        (-0.06805, 0.0035, 180.0, 0.0, -24.0, 24.0),
    ),
    ("v2.5", "l"): (
        (0.0, 0.0, -90.0, 90.0, -44.0, 132.0),
        (0.0, 0.0, -90.0, 90.0, -119.0, 17.0),
        (-0.0009175, -0.234545, 90.0, -90.0, -79.0, 79.0),
        (-0.2005, 0.0, 180.0, 90.0, -125.0, 0.0),
        (0.0, 0.0, -90.0, 0.0, -42.0, 21.0),
        (-0.06805, -0.0035, 0.0, 0.0, -24.0, 24.0),
    ),
    ("v3", "r"): (
        (0.009, 0.0, 90.0, 90.0, -40.0, 125.0),
        (-0.015, 0.0106, 90.0, 90.0, 5.0, 111.0),
        (0.015, 0.2668, -90.0, -90.0, -62.5, 62.5),
        (-0.255988, 0.0062, 180.0, 90.0, -100.0, 0.0),
        (-0.035, 0.0, 90.0, 0.0, -40.0, 40.0),
        (-0.0532, 0.0, 180.0, 0.0, -20.0, 20.0),
    ),
    ("v3", "l"): (
        (0.009, 0.0, -90.0, 90.0, -40.0, 125.0),
        (-0.015, -0.0106, -90.0, 90.0, 5.0, 111.0),
        (0.015, -0.2668, 90.0, -90.0, -62.5, 62.5),
        (-0.255988, 0.0062, 180.0, 90.0, -100.0, 0.0),
        (-0.035, 0.0, -90.0, 0.0, -40.0, 40.0),
        (-0.0532, 0.0, 0.0, 0.0, -20.0, 20.0),
    ),
}


def _eye(version: str, side: str):
    if version == "v1":
        rows = _TORSO_LT3 + (
            (0.00231, -0.1933, -90.0, -90.0, -59.0, 59.0),
            (0.033, 0.0, 90.0, 90.0, -40.0, 30.0),
            (0.0, 0.001, -90.0, -90.0, -70.0, 60.0),
            (-0.054, 0.0825, -90.0, 90.0, -55.0, 55.0),
        )
        d = 0.034 if side == "r" else -0.034
    elif version == "v2":
        rows = _TORSO_LT3 + (
            (0.0, -0.2233, -90.0, -90.0, -59.0, 59.0),
            (0.0095, 0.0, 90.0, 90.0, -40.0, 30.0),
            (0.0, 0.0, -90.0, -90.0, -70.0, 60.0),
            (-0.0509, 0.08205, -90.0, 90.0, -55.0, 55.0),
        )
        d = 0.034 if side == "r" else -0.034
    else:
        rows = _TORSO_V3 + (
            (-0.00486151, -0.26377, -90.0, 180.0, -20.0, 60.0),
            (0.0095, 0.0, 90.0, 90.0, -30.0, 22.0),
            (0.0, 0.0, -90.0, -90.0, -20.0, 20.0),
            (-0.0509, 0.08205, -90.0, 90.0, -45.0, 45.0),
        )
        d = 0.034 if side == "l" else -0.034  # iKin's v3 eyes swap the sign (their H0 differs)
    return rows + ((0.0, d, -90.0, 0.0, -35.0, 15.0), (0.0, 0.0, 90.0, -90.0, -50.0, 50.0))


#: iCubEye rows (torso pitch, roll, yaw, neck pitch, roll, yaw, eyes tilt, eye pan) per version and side.
EYE = {(v, s): _eye(v, s) for v in ("v1", "v2", "v3") for s in ("r", "l")}

#: iCubInertialSensor: rows (torso, neck) and HN per version.
_HN_IMU = ((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, -1.0, 0.0), (0.0, 1.0, 0.0, 0.0066), (0.0, 0.0, 0.0, 1.0))
INERTIAL = {
    "v1": (EYE["v1", "r"][:5] + ((0.0225, 0.1005, -90.0, 90.0, -55.0, 55.0),), _HN_IMU, (0.0, 0.0, 0.0)),
    "v2": (EYE["v2", "r"][:5] + ((0.0185, 0.1108, -90.0, 90.0, -55.0, 55.0),), _HN_IMU, (0.0, 0.0, 0.0)),
    "v2.5": (EYE["v2", "r"][:5] + ((0.0185, 0.1108, -90.0, 90.0, -55.0, 55.0),), _HN_IMU, (0.0087, 0.01795, -0.0105)),
    "v3": (EYE["v3", "r"][:5] + ((0.0185, 0.1108, -90.0, 90.0, -45.0, 45.0),), _HN_IMU, (0.0087, 0.01795, -0.0105)),
}

#: Limits of the coupled eye coordinates [deg]: version within iKin's pan bounds; vergence as the
#: iCub simulator's [head] joint 5 (icub-main app/simConfig; the seed's tables.HEAD_LIMITS use it too).
EYES_LIMITS = {"eyes_version": (-50.0, 50.0), "eyes_vergence": (0.0, 90.0)}

#: Parts of each robot version.
VERSIONS = {
    "v1": {"arms": "v1", "legs": "v1", "head": "v1"},
    "v2": {"arms": "v2", "legs": "v1", "head": "v2"},
    "v2.5": {"arms": "v2", "legs": "v2.5", "head": "v2.5"},
}
#: The versions each part accepts (iKin's names; v3 is kept as data only, see _V3_REFUSED).
PART_VERSIONS = {"arms": ("v1", "v1.7", "v2"), "legs": ("v1", "v2.5"), "head": ("v1", "v2", "v2.5")}

_V3_REFUSED = (
    "iKin's v3 (iCub 3) tables are kept as data (ARM, LEG, EYE, INERTIAL) but not built: no iCub 3 "
    "URDF ships with icub-models to check them against, and iKin's v3 eye chain is not consistent as "
    "published (its H0 keeps two entries of the v1 H0, so it is not a rotation; with the arm's v3 H0 "
    "the 'right' eye lands on the left)"
)

_ARM_JOINTS = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup", "wrist_pitch", "wrist_yaw")
_LEG_JOINTS = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")


# --------------------------------------------------------------------------------------------
# builder
# --------------------------------------------------------------------------------------------
def _d2r(x: float) -> float:
    return x * math.pi / 180.0


def _link_frame(row, q: float = 0.0) -> np.ndarray:
    a, d, alpha, offset, _, _ = row
    return spatial.dh(a, _d2r(alpha), d, q + _d2r(offset))


def _dh_segment(name: str, row, base=None) -> Segment:
    """iKin's link as a segment: joint about z of its root frame, limits on q, offset in the joint."""
    a, d, alpha, offset, lo, up = row
    seg = Segment(
        name, Joint.rot_z(name, lower=_d2r(lo), upper=_d2r(up), offset=_d2r(offset)), spatial.dh(a, _d2r(alpha), d, 0.0)
    )
    return seg if base is None else seg.transformed(base)


def _joint_segment(name: str, row, base=None) -> Segment:
    """The joint of ``row`` with its frame at the joint (pose ``Rz(q)`` in the previous DH frame)."""
    _, _, _, _, lo, up = row
    seg = Segment(name, Joint.rot_z(name, lower=_d2r(lo), upper=_d2r(up)))
    return seg if base is None else seg.transformed(base)


def _axis_name(axis: np.ndarray) -> str:
    k = int(np.argmax(np.abs(axis)))
    return ("roll", "pitch", "yaw")[k]


def _check_version(value: str, allowed, what: str) -> str:
    v = str(value).strip().lower()
    if not v.startswith("v"):
        v = "v" + v
    if v not in allowed:
        raise UnknownNameError(value, allowed, what)
    return v


def _parts(version, arms, legs, head) -> dict[str, str]:
    given = [str(v).strip().lower().lstrip("v") for v in (version, arms, legs, head) if v is not None]
    if any(v in ("3", "3.0") for v in given):
        raise ModelError(_V3_REFUSED)
    if version in ("v2.6", "2.6", "v2.7", "2.7"):
        raise ModelError(
            f"iKin has no {version} tables (its v2.x robots use arm v2, leg v2.5 and eye v2 rows); "
            f"use version='v2.5' (docs/icub_versions.md compares it with the v2.6/v2.7 URDFs)"
        )
    parts = dict(VERSIONS[_check_version(version, tuple(VERSIONS), "iKin robot version")])
    for key, val in (("arms", arms), ("legs", legs), ("head", head)):
        if val is not None:
            parts[key] = _check_version(val, PART_VERSIONS[key], f"iKin {key[:-1]} version")
    return parts


@cache
def _build(arms: str, legs: str, head: str, frame: IcubFrame, floating_base: bool) -> CoupledTree:
    v3 = arms == "v3"
    eye_ver = {"v1": "v1", "v2": "v2", "v2.5": "v2", "v3": "v3"}[head]
    to_frame = spatial.frame(FRAME_ROTATIONS[frame] @ FRAME_ROTATIONS[IcubFrame.ROOT].T)
    H0_arm = np.array(H0["v3" if v3 else "v1"], dtype=np.float64)

    arm_rows = {s: ARM[arms, s] for s in ("r", "l")}
    eye_rows = {s: EYE[eye_ver, s] for s in ("r", "l")}
    imu_rows, imu_hn, imu_shift = INERTIAL[head]
    # the chains share their first two (torso) rows, the eyes their first six, the IMU its first five
    torso = arm_rows["r"][:2]
    assert all(rows[:2] == torso for rows in (arm_rows["l"], eye_rows["r"], eye_rows["l"], imu_rows))
    assert eye_rows["r"][:6] == eye_rows["l"][:6] and imu_rows[:5] == eye_rows["r"][:5]

    # torso: names from each joint's axis at q = 0 (v3 starts with a roll)
    T = H0_arm.copy()
    names = []
    for row in torso + (arm_rows["r"][2],):
        names.append("torso_" + _axis_name(T[:3, 2]))
        T = T @ _link_frame(row)
    if len(set(names)) != 3:
        raise ModelError(f"torso axes not recognised: {names}")
    tp, tr, ty = names
    tree = Tree("root", floating_base=floating_base)
    root = tree.root
    segs = [
        _dh_segment(tp, torso[0], base=to_frame @ H0_arm),
        _dh_segment(tr, torso[1]),
        _joint_segment(ty, arm_rows["r"][2]),
    ]
    tree = tree.add_chain(segs, root)

    for side in ("r", "l"):
        rows = arm_rows[side]
        base = _link_frame(rows[2])  # this chain's torso-yaw frame at q = 0
        chain = [
            _dh_segment(f"{side}_{j}", row, base=base if k == 0 else None)
            for k, (j, row) in enumerate(zip(_ARM_JOINTS, rows[3:]))
        ]
        tree = tree.add_chain(chain + [Segment(f"{side}_hand")], ty)

    for side in ("r", "l"):
        H = np.array(H0_LEG[legs], dtype=np.float64)
        if side == "l":
            H[1, 3] = -H[1, 3]
        chain = [
            _dh_segment(f"{side}_{j}", row, base=to_frame @ H if k == 0 else None)
            for k, (j, row) in enumerate(zip(_LEG_JOINTS, LEG[legs, side]))
        ]
        tree = tree.add_chain(chain + [Segment(f"{side}_foot")], root)

    er = eye_rows["r"]
    neck = [
        _dh_segment("neck_pitch", er[3], base=_link_frame(er[2])),
        _dh_segment("neck_roll", er[4]),
        _joint_segment("neck_yaw", er[5]),
    ]
    tree = tree.add_chain(neck, ty)
    # head centre (iCubHeadCenter): link 6 with d = 0, links 6 and 7 blocked at 0
    r6 = (er[6][0], 0.0) + er[6][2:]
    tree = tree.add_segment(
        Segment("head", Joint.fixed("head"), _link_frame(er[5]) @ _link_frame(r6) @ _link_frame(er[7])), "neck_yaw"
    )
    tree = tree.add_segment(_dh_segment("eyes_tilt", r6, base=_link_frame(er[5])), "neck_yaw")
    for side in ("l", "r"):
        rows = eye_rows[side]
        a6, d6, alpha6 = rows[6][0], rows[6][1], _d2r(rows[6][2])
        assert a6 == 0.0
        # T6 = Rz(q + off) Tz(d) Rx(alpha) = [Rz(q + off) Rx(alpha)] [Rx(-alpha) Tz(d) Rx(alpha)]
        shift = spatial.rot_x(-alpha6) @ spatial.translation(0.0, 0.0, d6) @ spatial.rot_x(alpha6)
        tree = tree.add_chain(
            [_dh_segment(f"{side}_eye_pan", rows[7], base=shift), Segment(f"{side}_eye")], "eyes_tilt"
        )
    HN = np.array(imu_hn, dtype=np.float64) @ spatial.translation(*imu_shift)
    tree = tree.add_segment(Segment("head_imu", Joint.fixed("head_imu"), _link_frame(imu_rows[5]) @ HN), "neck_yaw")

    # coupling: eyes_version and eyes_vergence drive the two pans
    names = list(tree.joint_names)
    il, ir = names.index("l_eye_pan"), names.index("r_eye_pan")
    actuated = [n for n in names if n not in ("l_eye_pan", "r_eye_pan")]
    k = names.index("eyes_tilt") + 1
    actuated[k:k] = ["eyes_version", "eyes_vergence"]
    col = {n: i for i, n in enumerate(actuated)}
    A = np.zeros((len(names), len(actuated)))
    for i, n in enumerate(names):
        if n not in ("l_eye_pan", "r_eye_pan"):
            A[i, col[n]] = 1.0
    A[il, col["eyes_version"]], A[il, col["eyes_vergence"]] = 1.0, 0.5
    A[ir, col["eyes_version"]], A[ir, col["eyes_vergence"]] = 1.0, -0.5
    lim = {n: (lo, up) for n, lo, up in zip(names, tree.lower, tree.upper)}
    lim.update({n: (_d2r(lo), _d2r(up)) for n, (lo, up) in EYES_LIMITS.items()})
    lo = [lim[n][0] for n in actuated]
    up = [lim[n][1] for n in actuated]
    return CoupledTree(tree, Coupling(names, actuated, A, None, lo, up))


def build_ikin(
    version: str = "v2.5",
    frame: str = "root",
    floating_base: bool = False,
    *,
    arms: str | None = None,
    legs: str | None = None,
    head: str | None = None,
) -> CoupledTree:
    """The whole iCub of iKin's tables for a hardware version.

    Args:
        version: ``"v1"``, ``"v2"``, ``"v2.5"`` or ``"v3"`` (see the module docstring).
        frame: ``"root"`` (iKin's root frame: x backward, y right, z up), ``"seed"`` or ``"webots"``
            (as :func:`icubkin.icub`).
        floating_base: a 6-DoF joint between ``world`` and the root (coordinates lead ``q``).
        arms, legs, head: override one part's iKin version (``arms="v1.7"``, ...).

    Returns:
        A :class:`~icubkin.io.urdf.CoupledTree` whose ``q`` has ``eyes_version`` and
        ``eyes_vergence`` (radians); ``.tree`` is the tree with the two eye pans.
    """
    parts = _parts(version, arms, legs, head)
    try:
        f = IcubFrame(frame)
    except ValueError:
        raise UnknownNameError(frame, [m.value for m in IcubFrame], "iCub frame") from None
    return _build(parts["arms"], parts["legs"], parts["head"], f, bool(floating_base))


def ikin_tree(version: str = "v2.5", frame: str = "root", floating_base: bool = False, **parts) -> Tree:
    """The uncoupled tree of :func:`build_ikin` (eye pans as joints ``l_eye_pan``, ``r_eye_pan``)."""
    return build_ikin(version, frame, floating_base, **parts).tree
