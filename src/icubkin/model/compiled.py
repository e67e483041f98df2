"""Compilation of a description into the flat, read-only arrays the kernels read.

This is pinocchio's *Model*: built once per chain or tree (cached on the
immutable description), in topological order:

- ``ints`` (m, 3) int64: parent index (-1 for the base), joint type code
  (:class:`JointType`, or ``REVOLUTE_Z`` = 3 for a revolute joint about z through
  the origin, or ``DH`` = 4 when the tip is moreover ``Tz(d) Tx(a) Rx(alpha)``: see
  :mod:`icubkin.kernels._step`), column of ``q`` (-1 for a fixed joint);
- ``geo`` (m, 18) float64: the joint's origin (3) and unit axis (3) in the
  segment's root frame, then the *post* frame (rotation 3x3 row-major,
  translation 3) such that the tip is ``Trans(origin) Motion(axis, q) Post``.

The offset of a joint is folded into ``Post``: rotations about one axis
commute, so ``Motion(q + offset) = Motion(q) Motion(offset)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import spatial
from ..kernels._step import DH, REVOLUTE_Z
from .joint import JointType
from .segment import Segment

__all__ = ["CompiledModel", "compile_segments"]


@dataclass(frozen=True, eq=False)
class CompiledModel:
    """Flat arrays of a serial path or a tree (see the module docstring).

    Attributes:
        ints: (m, 3) int64, read-only. geo: (m, 18) float64, read-only.
        nq: the length of the ``q`` vector the kernels index into.
        kernel_ints, kernel_geo: the same arrays as the kernels receive them (writable
            flags, because numba dispatches read-only arrays measurably slower; never written).
    """

    kernel_ints: np.ndarray
    kernel_geo: np.ndarray
    nq: int

    @property
    def ints(self) -> np.ndarray:
        v = self.kernel_ints.view()
        v.setflags(write=False)
        return v

    @property
    def geo(self) -> np.ndarray:
        v = self.kernel_geo.view()
        v.setflags(write=False)
        return v


def _post(seg: Segment) -> np.ndarray:
    j = seg.joint
    if j.type == JointType.REVOLUTE:
        o = np.asarray(j.origin)
        return spatial.rot_axis(j.axis, j.offset) @ spatial.frame(position=-o) @ seg.f_tip
    if j.type == JointType.PRISMATIC:
        return spatial.frame(position=np.asarray(j.axis) * j.offset) @ seg.f_tip
    return seg.f_tip


def _dh_form(F: np.ndarray):
    """(a, d, cos alpha, sin alpha) when ``F = Tz(d) Tx(a) Rx(alpha)`` exactly, else None."""
    R, p = F[:3, :3], F[:3, 3]
    if R[0, 0] != 1.0 or R[0, 1] != 0.0 or R[0, 2] != 0.0 or R[1, 0] != 0.0 or R[2, 0] != 0.0 or p[1] != 0.0:
        return None
    if R[1, 1] != R[2, 2] or R[2, 1] != -R[1, 2]:
        return None
    return float(p[0]), float(p[2]), float(R[1, 1]), float(R[2, 1])


def compile_segments(segments: Sequence[Segment], parents: Sequence[int], qcols: Sequence[int], nq: int) -> CompiledModel:
    """Compile segments (topological order) with parent indices and q columns."""
    m = len(segments)
    ints = np.empty((m, 3), dtype=np.int64)
    geo = np.zeros((m, 18), dtype=np.float64)
    for k, (seg, par, col) in enumerate(zip(segments, parents, qcols)):
        j = seg.joint
        code = int(j.type)
        if j.type == JointType.REVOLUTE and j.axis == (0.0, 0.0, 1.0) and j.origin == (0.0, 0.0, 0.0):
            code = REVOLUTE_Z
        dh = _dh_form(seg.f_tip) if code == REVOLUTE_Z else None
        ints[k] = (par, DH if dh else code, col if j.is_moving else -1)
        if j.type == JointType.REVOLUTE:
            geo[k, 0:3] = j.origin
        geo[k, 3:6] = j.axis
        if dh:
            a, d, ca, sa = dh
            geo[k, 0:6] = (np.cos(j.offset), np.sin(j.offset), a, d, ca, sa)
        post = _post(seg)
        geo[k, 6:15] = post[:3, :3].ravel()
        geo[k, 15:18] = post[:3, 3]
    return CompiledModel(ints, geo, nq)


def fold_fixed(segments: Sequence[Segment]) -> list[Segment]:
    """A serial path with its fixed segments folded into their moving neighbours.

    Same tip pose and Jacobian, fewer kernel steps: a fixed frame after a moving
    segment joins that segment's ``f_tip``; fixed frames before the first moving
    joint turn the first moving segment (:meth:`Segment.transformed`). The folded
    segments keep the moving segments' names; use it only where intermediate
    frames are not returned (tip FK, Jacobians, IK).
    """
    out: list[Segment] = []
    lead = None
    for seg in segments:
        if seg.joint.is_moving:
            out.append(seg if lead is None else seg.transformed(lead))
            lead = None
        elif out:
            last = out[-1]
            out[-1] = Segment(last.name, last.joint, last.f_tip @ seg.f_tip)
        else:
            lead = seg.f_tip if lead is None else lead @ seg.f_tip
    if lead is not None:  # no moving joint after them: one fixed segment carries the lot
        out.append(Segment(segments[-1].name, None, lead))
    return out

