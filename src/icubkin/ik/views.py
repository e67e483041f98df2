"""What the KDL solvers see of a model: a chain's ``fk``/``jacobian`` or a tree's per-tip ones.

The KDL readings (:mod:`icubkin.ik.kdl`, :mod:`icubkin.ik.kdl_tree`) are written, like KDL, against
a chain or a tree; these small views give them that shape over a compiled model (or over a Chain
or Tree, through its model), so the solvers take whichever the caller has.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ModelError
from ..kinematics import bound, fk, jacobian
from ..model.compiled import Model, ModelKind, compile

__all__ = ["as_model", "ChainView", "TreeView", "chain_view", "tree_view"]


def as_model(x) -> Model:
    """A :class:`Model` from a model, a Chain or a Tree (``icubkin.compile``)."""
    return x if isinstance(x, Model) else compile(x)


@dataclass(frozen=True)
class _ModelSizes:
    """The model's sizes, limits and names, as KDL's solvers read them from a chain or tree."""

    model: Model

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def lower(self) -> np.ndarray:
        return self.model.lower

    @property
    def upper(self) -> np.ndarray:
        return self.model.upper

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.model.joint_names


@dataclass(frozen=True)
class ChainView(_ModelSizes):
    """A chain model's tip: ``fk(q)`` (..., 4, 4), ``jacobian(q, with_pose=False)`` (..., 6, nq)."""

    fk: Any
    jacobian: Any


def chain_view(x) -> ChainView:
    model = as_model(x)
    if model.kind is not ModelKind.CHAIN:
        raise ModelError("KDL's chain solvers take a chain (use method 'default' or 'nr_jl' for a tree's tips)")
    b = bound(model.path())
    return ChainView(model, b.fk, b.jacobian)


@dataclass(frozen=True)
class TreeView(_ModelSizes):
    """Any tip of a model: ``fk(q, tip)``, ``jacobian(q, tip)``."""

    def fk(self, q, tip: str) -> np.ndarray:
        return fk(self.model, q, tip)

    def jacobian(self, q, tip: str) -> np.ndarray:
        return jacobian(self.model, q, tip)

    @property
    def segment_names(self) -> tuple[str, ...]:
        return self.model.segment_names


def tree_view(x) -> TreeView:
    return TreeView(as_model(x))
