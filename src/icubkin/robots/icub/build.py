"""The whole iCub as a :class:`~icubkin.model.tree.Tree`, from the seed's tables.

Frames (see docs/frames.md):

- ``"root"`` (default): today's iCub root frame, as iKin and the official
  URDFs use it: origin at the torso pitch axis, x backward, y right, z up.
- ``"seed"``: the frame of the seed's Appendix A as printed (its ``T_Ro0``):
  x left, y backward, z up; ``p_root = Rz(-90 deg) p_seed``.
- ``"webots"``: the seed's Webots frame (Figures 6.1, 6.2, Appendix B): x right,
  y up, z backward; ``p_webots = W p_seed`` with ``W = [[-1,0,0],[0,0,1],[0,1,0]]``.

The tree (the seed's section 5.1 and Figure 5.6): the torso (pitch, roll, yaw)
from the root; each arm on ``torso_yaw`` (the yaw row of each arm table is the
arm's own first fixed frame, as the seed's code does); the legs on the root; the
head from Appendix B on ``torso_yaw``. ``q`` are the iCub's joint angles: the
tables' theta offsets live in the joints, so the limits hold on ``q``.
End-effector frames: ``r_hand``, ``l_hand`` (after the arm tables' last row),
``r_foot``, ``l_foot`` (after the leg tables' last row), ``head`` (between the
eyes, at the eyes-tilt axis), ``r_eye``, ``l_eye`` (at each eye's centre).
Head segments have their frames at their joint, aligned with the root frame
at q = 0.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from ... import spatial
from ...model.dh import DHRow, segments_from_dh
from ...model.joint import Joint
from ...model.segment import Segment
from ...model.tree import Tree
from . import tables
from .frames import FRAME_ROTATIONS, IcubFrame

__all__ = ["IcubFrame", "icub", "FRAME_ROTATIONS"]


def _rows(table) -> list[DHRow]:
    d2r = math.pi / 180.0
    return [
        DHRow(a / 1000.0, alpha * math.pi, d / 1000.0, th * d2r, name, lo * d2r, up * d2r)
        for name, a, d, alpha, th, lo, up in table
    ]


def _t_ro0(m) -> np.ndarray:
    T = np.array(m, dtype=np.float64)
    T[:3, 3] /= 1000.0
    return T


def _arm(table) -> list[Segment]:
    """Arm segments after torso yaw: the yaw row's frame is the first segment's base."""
    yaw, *rest = _rows(table)
    base = spatial.dh(yaw.a, yaw.alpha, yaw.d, yaw.theta)
    return segments_from_dh(rest, "standard", base=base)


def _head(T_torso_yaw_seed: np.ndarray) -> list[tuple[Segment, str]]:
    """Head segments from Appendix B, hung on torso yaw; returns (segment, parent) pairs.

    Joint positions are the "Matlab coord" column (absolute, seed frame, q = 0);
    axes are the Webots rotation column brought into the seed frame, after the
    corrections of ``tables.HEAD_AXIS_CORRECTIONS``. Frames are aligned with the
    root frame at q = 0.
    """
    W = FRAME_ROTATIONS[IcubFrame.WEBOTS]
    C = FRAME_ROTATIONS[IcubFrame.ROOT]
    d2r = math.pi / 180.0
    rows = {
        name: (np.array(pos, float), np.array(tables.HEAD_AXIS_CORRECTIONS.get(name, ax), float))
        for name, pos, _, ax in tables.APPENDIX_B["head"]
    }
    parents = {
        "neck_pitch": "torso_yaw",
        "neck_roll": "neck_pitch",
        "neck_yaw": "neck_roll",
        "eyes_tilt": "head",
        "r_eye_version": "eyes_tilt",
        "r_eye_vergence": "r_eye_version",
        "l_eye_version": "eyes_tilt",
        "l_eye_vergence": "l_eye_version",
    }
    # absolute q = 0 frames (seed frame) of every head segment: at the joint, axes of the root frame
    absolute = {"torso_yaw": T_torso_yaw_seed}

    def frame_at(p):
        return spatial.frame(C.T, p)

    out: list[tuple[Segment, str]] = []

    def hang(name, parent, joint_abs_axis=None, pos=None):
        Tp = absolute[parent]
        Tc = frame_at(pos)
        absolute[name] = Tc
        Tp_inv = spatial.inverse(Tp)
        f_tip = Tp_inv @ Tc
        if joint_abs_axis is None:
            seg = Segment(name, Joint.fixed(name), f_tip)
        else:
            lo, up = tables.HEAD_LIMITS[name]
            axis = Tp_inv[:3, :3] @ joint_abs_axis
            origin = Tp_inv[:3, :3] @ pos + Tp_inv[:3, 3]
            seg = Segment(name, Joint.revolute(name, axis, origin, lower=lo * d2r, upper=up * d2r), f_tip)
        out.append((seg, parent))

    for name in ("neck_pitch", "neck_roll", "neck_yaw"):
        pos, ax = rows[name]
        hang(name, parents[name], W @ ax, pos)
    hang("head", "neck_yaw", None, rows["eyes_tilt"][0])
    for name in ("eyes_tilt", "r_eye_version", "r_eye_vergence", "l_eye_version", "l_eye_vergence"):
        pos, ax = rows[name]
        hang(name, parents[name], W @ ax, pos)
    for eye in ("r", "l"):
        hang(f"{eye}_eye", f"{eye}_eye_vergence", None, rows[f"{eye}_eye_vergence"][0])
    return out


@cache
def _build(frame: IcubFrame, floating_base: bool) -> Tree:
    R = FRAME_ROTATIONS[frame]
    to_frame = spatial.frame(R)
    torso = segments_from_dh(_rows(tables.TORSO), "standard", base=_t_ro0(tables.T_RO0_ARMS))
    yaw = _rows(tables.RIGHT_ARM)[0]
    torso_yaw = Segment("torso_yaw", Joint.rot_z("torso_yaw", lower=yaw.lower, upper=yaw.upper))
    legs = {
        "r": segments_from_dh(_rows(tables.RIGHT_LEG), "standard", base=_t_ro0(tables.T_RO0_RIGHT_LEG)),
        "l": segments_from_dh(_rows(tables.LEFT_LEG), "standard", base=_t_ro0(tables.T_RO0_LEFT_LEG)),
    }
    # Everything hung on the root is turned into the requested frame; the rest is relative.
    tree = Tree("root", floating_base=floating_base)
    root = tree.root
    torso = [torso[0].transformed(to_frame)] + torso[1:]
    tree = tree.add_chain(torso + [torso_yaw], root)
    for side, table in (("r", tables.RIGHT_ARM), ("l", tables.LEFT_ARM)):
        tree = tree.add_chain(_arm(table) + [Segment(f"{side}_hand")], "torso_yaw")
    for side in ("r", "l"):
        leg = legs[side]
        leg = [leg[0].transformed(to_frame)] + leg[1:]
        tree = tree.add_chain(leg + [Segment(f"{side}_foot")], root)
    # the head is defined in the seed frame: hang it relative to torso yaw's seed-frame pose at q = 0
    # (with a floating base, q = 0 puts the root at the world's origin, so this holds too)
    T_ty_seed = spatial.frame(R.T) @ tree.fk(np.zeros(tree.nq), "torso_yaw")
    for seg, parent in _head(T_ty_seed):
        tree = tree.add_segment(seg, parent)
    return tree


def icub(frame: str = "root", floating_base: bool = False, version: str = "2008") -> Tree:
    """The whole iCub: the seed's 2008 tables by default, or today's iCub from iKin's tables.

    Args:
        version: ``"2008"`` (the seed's Appendix A and B), or an iKin hardware version
            (``"v1"``, ``"v2"``, ``"v2.5"``; see :mod:`icubkin.robots.icub.ikin`). iKin's eye
            pans are independent joints ``l_eye_pan``, ``r_eye_pan`` in this Tree;
            :func:`icubkin.robots.icub.ikin.build_ikin` gives the coupled version with
            ``eyes_version`` and ``eyes_vergence``.
        frame: ``"root"`` (today's iCub root frame: x backward, y right, z up),
            ``"seed"`` (Appendix A as printed: x left, y backward, z up) or
            ``"webots"`` (the seed's Webots frame: x right, y up, z backward).
        floating_base: add a 6-DoF joint between a fixed ``world`` frame and the
            root (its six coordinates lead ``q``; see :class:`~icubkin.model.tree.Tree`).

    Returns:
        A :class:`Tree`; the 2008 iCub has 37 joints (43 with a floating base); metres, radians.
    """
    if version != "2008":
        from .ikin import build_ikin

        return build_ikin(version, frame=frame, floating_base=floating_base).tree
    try:
        f = IcubFrame(frame)
    except ValueError:
        from ...errors import UnknownNameError

        raise UnknownNameError(frame, [m.value for m in IcubFrame], "iCub frame") from None
    return _build(f, bool(floating_base))
