"""Denavit-Hartenberg rows as one way to make segments.

Standard DH (KDL's ``Frame::DH``, the seed's eq. 3.2): the joint turns about
the z axis of the previous frame and ``T_i = Rz(theta_i + q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.
Modified DH (Craig's, KDL's ``Frame::DH_Craig1989``): the joint turns about
the z axis of its own frame and ``T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i + q_i) Tz(d_i)``.
For a prismatic row ``q`` adds to ``d`` instead of ``theta``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from enum import Enum

import numpy as np

from .. import spatial
from ..errors import ModelError
from ..options import choice
from .joint import Joint, JointType
from .segment import Segment

__all__ = ["DHConvention", "DHRow", "segments_from_dh"]


class DHConvention(str, Enum):
    STANDARD = "standard"
    MODIFIED = "modified"


@dataclass(frozen=True)
class DHRow:
    """One DH row. Lengths in metres, angles in radians.

    ``theta`` (revolute) or ``d`` (prismatic) is the value at ``q = 0``; the
    limits hold on ``q``. ``name`` names the joint and its segment.
    """

    a: float
    alpha: float
    d: float
    theta: float
    name: str
    lower: float = -math.inf
    upper: float = math.inf
    joint: JointType = JointType.REVOLUTE


def _as_row(r, k: int) -> DHRow:
    if isinstance(r, DHRow):
        return r
    if isinstance(r, Mapping):
        return DHRow(**r)
    try:
        return DHRow(*r)
    except TypeError as exc:
        raise ModelError(f"DH row {k}: expected (a, alpha, d, theta, name[, lower, upper]), got {r!r}") from exc


def segments_from_dh(rows: Iterable, convention: str | DHConvention = "standard", base=None) -> list[Segment]:
    """Segments from DH rows, one segment per row, named after the row.

    Args:
        rows: :class:`DHRow`, mappings with its fields, or tuples
            ``(a, alpha, d, theta, name[, lower, upper[, joint]])``.
        convention: ``"standard"`` or ``"modified"``.
        base: an optional fixed 4x4 frame from the chain's base to the first
            joint's frame (the iCub tables' ``T_Ro0``), folded into the first segment.
    """
    conv = choice(DHConvention, convention, "DH convention")
    if isinstance(rows, (str, bytes)) or not hasattr(rows, "__iter__"):
        raise ModelError(f"DH rows must be a sequence of rows, got {type(rows).__name__}")
    segs: list[Segment] = []
    for k, r in enumerate(rows):
        r = _as_row(r, k)
        jt = choice(JointType, r.joint, f"joint type of DH row {k}")
        lim = dict(lower=r.lower, upper=r.upper)
        if conv is DHConvention.STANDARD:
            if jt == JointType.REVOLUTE:
                seg = Segment(r.name, Joint.rot_z(r.name, offset=r.theta, **lim), spatial.dh(r.a, r.alpha, r.d, 0.0))
            elif jt == JointType.PRISMATIC:
                seg = Segment(r.name, Joint.trans_z(r.name, **lim), spatial.dh(r.a, r.alpha, r.d, r.theta))
            else:
                seg = Segment(r.name, Joint.fixed(r.name), spatial.dh(r.a, r.alpha, r.d, r.theta))
        else:
            axis = (0.0, -math.sin(r.alpha), math.cos(r.alpha))
            if jt == JointType.REVOLUTE:
                joint = Joint.revolute(r.name, axis, (r.a, 0.0, 0.0), offset=r.theta, **lim)
                seg = Segment(r.name, joint, spatial.dh_modified(r.a, r.alpha, r.d, 0.0))
            elif jt == JointType.PRISMATIC:
                seg = Segment(
                    r.name, Joint.prismatic(r.name, axis, **lim), spatial.dh_modified(r.a, r.alpha, r.d, r.theta)
                )
            else:
                seg = Segment(r.name, Joint.fixed(r.name), spatial.dh_modified(r.a, r.alpha, r.d, r.theta))
        segs.append(seg)
    if base is not None and segs:
        segs[0] = segs[0].transformed(np.asarray(base, dtype=np.float64))
    return segs
