"""Chains: segments in series from a base frame to a tip (KDL's ``Chain``)."""

from __future__ import annotations

from collections.abc import Iterable
from functools import cached_property

import numpy as np

from ..errors import ModelError, UnknownNameError
from ..kinematics import evaluate
from . import _names
from .compiled import CompiledModel, compile_segments, fold_fixed
from .segment import Segment

__all__ = ["Chain"]


class Chain(_names.JointSet):
    """An immutable serial chain.

    Frames: the chain's *base frame* (named ``base_name``) is the root frame of
    its first segment; ``fk`` and ``jacobian`` express everything in it.
    ``q`` has one value per moving joint, in root-to-tip order
    (``joint_names``), in radians (metres for prismatic joints).

    Args:
        segments: the segments, base to tip.
        base_name: name of the base frame (a tree's segment when the chain comes from ``Tree.chain``).
    """

    def __init__(self, segments: Iterable[Segment] = (), base_name: str = "base"):
        segs = tuple(segments)
        for s in segs:
            if not isinstance(s, Segment):
                raise ModelError(f"a chain holds Segments, got {type(s).__name__}")
        self._segments = segs
        self._base_name = str(base_name)
        self._index = _names.unique_segment_names(segs, reserved=(self._base_name,))
        self._joints = _names.moving_joints(segs)

    # --- building ---------------------------------------------------------------------
    @classmethod
    def from_dh(cls, rows, convention="standard", base=None, base_name: str = "base") -> Chain:
        """A chain from Denavit-Hartenberg rows; see :func:`icubkin.model.dh.segments_from_dh`."""
        from .dh import segments_from_dh

        return cls(segments_from_dh(rows, convention, base), base_name)

    def add_segment(self, segment: Segment) -> Chain:
        """A new chain with ``segment`` appended at the tip."""
        return Chain(self._segments + (segment,), self._base_name)

    def add_chain(self, chain: Chain) -> Chain:
        """A new chain with every segment of ``chain`` appended at the tip."""
        return Chain(self._segments + tuple(chain.segments), self._base_name)

    __add__ = add_chain

    # --- description ------------------------------------------------------------------
    @property
    def base_name(self) -> str:
        return self._base_name

    @property
    def tip_name(self) -> str:
        return self._segments[-1].name if self._segments else self._base_name

    def __len__(self) -> int:
        return len(self._segments)

    def __iter__(self):
        return iter(self._segments)

    def __repr__(self) -> str:
        return f"Chain({self._base_name!r} -> {self.tip_name!r}, {len(self)} segments, {self.nq} joints)"

    # --- evaluation -------------------------------------------------------------------
    @cached_property
    def compiled(self) -> CompiledModel:
        """The flat arrays of this chain (see :mod:`icubkin.model.compiled`)."""
        cols, k = [], 0
        for s in self._segments:
            cols.append(k if s.joint.is_moving else -1)
            k += s.joint.is_moving
        parents = list(range(-1, len(self._segments) - 1))
        return compile_segments(self._segments, parents, cols, self.nq)

    @cached_property
    def compiled_tip(self) -> CompiledModel:
        """The path to the tip with its fixed segments folded in (see :func:`fold_fixed`)."""
        segs = fold_fixed(self._segments)
        cols, k = [], 0
        for s in segs:
            cols.append(k if s.joint.is_moving else -1)
            k += s.joint.is_moving
        return compile_segments(segs, list(range(-1, len(segs) - 1)), cols, self.nq)

    @cached_property
    def _bound(self):
        return evaluate.bound_fk_and_jacobian(self.compiled_tip, self.joint_names)

    def fk(self, q, segment: str | None = None) -> np.ndarray:
        """Pose of the tip (or of ``segment``) in the base frame: (..., nq) -> (..., 4, 4) [m]."""
        if segment is None:
            return self._bound[0](q)
        if segment == self.tip_name:
            return evaluate.fk_tip(self.compiled_tip, q, self.joint_names)
        if segment == self._base_name:
            return np.broadcast_to(np.eye(4), np.shape(q)[:-1] + (4, 4)).copy()
        if segment not in self._index:
            raise UnknownNameError(segment, (self._base_name,) + self.segment_names, "segment")
        return self.fk_all(q)[..., self._index[segment], :, :]

    def fk_all(self, q) -> np.ndarray:
        """Pose of every segment's tip in the base frame: (..., nq) -> (..., len(self), 4, 4)."""
        return evaluate.fk_all(self.compiled, q, self.joint_names)

    @cached_property
    def jacobian(self):
        """``jacobian(q, with_pose=False)``: the geometric Jacobian of the tip, (..., nq) -> (..., 6, nq).

        Rows (vx, vy, vz, wx, wy, wz) [m/s, rad/s per unit joint velocity];
        reference point at the tip; expressed in the base frame (KDL's
        ``ChainJntToJacSolver``). With ``with_pose``, returns ``(J, T_tip)``.

        (A function bound to this chain's compiled arrays, cached on first use:
        a control loop calling it pays no method layer.)
        """
        return self._bound[1]

    # --- inverse kinematics -----------------------------------------------------------
    def ik(self, target, q0=None, *, method="default", task_weights=None, joint_weights=None, **options):
        """Joint values that put the tip at ``target``.

        Args:
            target: (..., 4, 4) pose of the tip in the base frame [m]; a batch is solved in parallel.
            q0: initial q, (nq,) or (..., nq); None = zeros clipped into the limits.
            method: ``"default"`` (limits respected, restarts; never NaN), or KDL's own
                ``"nr"``, ``"nr_jl"``, ``"lma"`` reproduced faithfully.
            task_weights: six weights (x, y, z, rx, ry, rz) of the error in the base frame,
                or ``"position"``; 0 ignores a coordinate.
            joint_weights: (nq,) or ``{name: w}``; 0 freezes a joint.
            options: ``tol_pos`` [m] (1e-5), ``tol_rot`` [rad] (1e-4), ``max_iter``, ``seed``
                for the default method; the KDL methods' own parameters otherwise.

        Returns:
            :class:`icubkin.ik.IKResult` with the batch shape of ``target``.
        """
        from ..ik.solve import chain_ik

        return chain_ik(self, target, q0, method=method, task_weights=task_weights,
                        joint_weights=joint_weights, **options)

