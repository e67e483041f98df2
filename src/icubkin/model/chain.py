"""Chains: segments in series from a base frame to a tip (KDL's ``Chain``)."""

from __future__ import annotations

from collections.abc import Iterable
from functools import cached_property, partial

import numpy as np

from ..errors import ModelError
from . import _names
from .compiled import Model, ModelKind, compile_segments
from .segment import Segment
from .view import evaluation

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
        try:
            segs = tuple(segments)
        except TypeError:
            raise ModelError(f"a chain takes a sequence of Segments, got {type(segments).__name__}") from None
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

    # --- the friendly view: one-line forwards to the free functions over ``self.model`` ----------------
    @cached_property
    def model(self) -> Model:
        """The compiled :class:`~icubkin.model.compiled.Model` of this chain (``icubkin.compile(chain)``)."""
        cols = [self._q_index[s.joint.name] if s.joint.is_moving else -1 for s in self._segments]
        parents = list(range(-1, len(self._segments) - 1))
        return compile_segments(
            self._segments,
            parents,
            cols,
            self.joint_names,
            self.lower,
            self.upper,
            self._base_name,
            ModelKind.CHAIN,
            tip_name=self.tip_name,
        )

    @cached_property
    def _bound(self):
        return evaluation().bound(self.model.path())

    def fk(self, q, segment: str | None = None) -> np.ndarray:
        """Pose of the tip (or of ``segment``) in the base frame: (..., nq) -> (..., 4, 4) [m]."""
        if segment is None:
            return self._bound.fk(q)
        return evaluation().fk(self.model, q, segment)

    def fk_all(self, q) -> np.ndarray:
        """Pose of every segment's tip in the base frame: (..., nq) -> (..., len(self), 4, 4)."""
        return evaluation().fk_all(self.model, q)

    @cached_property
    def jacobian(self):
        """``jacobian(q, with_pose=False)``: the geometric Jacobian of the tip, (..., nq) -> (..., 6, nq).

        Rows (vx, vy, vz, wx, wy, wz) [m/s, rad/s per unit joint velocity];
        reference point at the tip; expressed in the base frame (KDL's
        ``ChainJntToJacSolver``). With ``with_pose``, returns ``(J, T_tip)``.

        (The function bound to this chain's compiled arrays, cached on first use:
        a control loop calling it pays no method layer.)
        """
        return self._bound.jacobian

    def ik(self, target, q0=None, **options):
        """Joint values that put the tip at ``target`` (..., 4, 4), a pose in the base frame [m].

        ``icubkin.ik.ik(self.model, target, q0, **options)``: see :func:`icubkin.ik.ik` for the
        methods, the weights and the options. Returns an :class:`icubkin.ik.IKResult` with the
        batch shape of ``target``.
        """
        return evaluation().ik(self.model, target, q0, **options)

    @cached_property
    def ik_velocity(self):
        """``ik_velocity(q, twist, **options)``: joint velocities (..., nq) giving the tip the twist (..., 6) at ``q``.

        ``icubkin.ik.ik_velocity(self.model, q, twist, **options)`` (see it for the methods and options),
        bound to this chain's model once (``functools.partial``): a control loop's call pays no
        method layer nor a repacking of its keyword arguments (about 0.5 us of a 3 us call).
        """
        return partial(evaluation().ik_velocity, self.model)

    # --- masses: the bodies the chain's joints carry ----------------------------------------------
    @property
    def mass(self) -> float:
        """The mass of the chain's segments [kg]: the bodies its joints carry (each segment's
        inertia; a segment without one counts as massless). The body at the chain's base frame is
        not in the chain (see :meth:`icubkin.model.tree.Tree.chain`)."""
        return evaluation().mass(self.model)

    def com(self, q) -> np.ndarray:
        """Centre of mass of the chain's segments in its base frame [m]: (..., nq) -> (..., 3)."""
        return evaluation().com(self.model, q)

    def com_jacobian(self, q) -> np.ndarray:
        """d com / d q of the chain's segments, base frame: (..., nq) -> (..., 3, nq)."""
        return evaluation().com_jacobian(self.model, q)
