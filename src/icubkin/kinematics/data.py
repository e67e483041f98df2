"""Scratch buffers for allocation-free loops (pinocchio's *Data*).

A :class:`Data` belongs to one model and one thread: the free functions given ``data=`` write
their answer for one configuration into its buffers and return them, so a control loop
allocates nothing per call; the next call with the same ``data`` overwrites the answer. Never
share one ``Data`` between threads (make one each: they are small).
"""

from __future__ import annotations

import numpy as np

from ..errors import ArgumentTypeError, ModelError
from ..model.compiled import Model

__all__ = ["Data"]


class Data:
    """Buffers for one model: ``T`` (4, 4) a tip pose, ``J`` (6, nq) a Jacobian, ``q`` (nq,) an IK answer.

    IK's own scratch (a flat float64 workspace sized by the number of tips) lives here too.

    Args:
        model: the :class:`~icubkin.model.compiled.Model` it serves.
    """

    __slots__ = ("model", "T", "J", "q", "_work")

    def __init__(self, model: Model):
        if not isinstance(model, Model):
            raise ArgumentTypeError(f"Data takes a compiled Model (icubkin.compile(...)), got {type(model).__name__}")
        self.model = model
        self.T = np.empty((4, 4))
        self.J = np.empty((6, model.nq))
        self.q = np.empty(model.nq)
        self._work = np.empty(0)

    def for_model(self, model: Model) -> Data:
        """``self``, after checking that it was made for ``model``."""
        if model is not self.model:
            raise ModelError(f"this Data was made for {self.model!r}, not for {model!r}")
        return self

    def work(self, size: int) -> np.ndarray:
        """A float64 scratch vector of at least ``size`` entries (kept for the next call)."""
        if self._work.shape[0] < size:
            self._work = np.empty(size)
        return self._work

    def __repr__(self) -> str:
        return f"Data({self.model!r})"
