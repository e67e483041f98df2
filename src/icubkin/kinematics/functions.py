"""The evaluation API: free functions over a compiled :class:`~icubkin.model.compiled.Model`.

In the way of pinocchio's ``forwardKinematics(model, data, q)``::

    model = icubkin.compile(icubkin.icub())
    T = fk(model, q, "r_hand")            # (..., 4, 4) pose of r_hand in model.base_name [m]
    J = jacobian(model, q, "r_hand")      # (..., 6, nq): rows vx vy vz wx wy wz, tip reference point
    Ts = fk_all(model, q)                 # (..., m, 4, 4), model.segment_names order

``q`` has shape ``(..., nq)`` in ``model.joint_names`` order [rad, m]; a batch runs in parallel.
``tip`` names a segment; it may be omitted for a chain's model (its tip). With ``data``
(:class:`Data`, one per thread) a single configuration's answer is written into ``data``'s
buffers and returned without allocating: it is overwritten by the next call with that ``data``.

Memory: a batch's answer is allocated only when it fits. Without ``out=``, a batch whose answer
and temporaries would take more than half the memory the system reports available
(``MemAvailable`` in ``/proc/meminfo``; :data:`icubkin.options.MEMORY_FRACTION`) raises
:class:`~icubkin.errors.MemoryLimitError` naming the size, before anything is allocated (where the
available memory cannot be read, nothing is refused). With ``out=`` (the caller's array of the
answer's shape, float64, C-contiguous, writeable, not overlapping ``q``: a ``numpy.memmap`` for
answers larger than memory) the answer is written in chunks of about 32 MB, so the memory used
beyond ``out`` stays bounded whatever the batch; ``out`` is returned.
"""

from __future__ import annotations

import numpy as np

from ..errors import ArgumentTypeError, ShapeError
from ..model.compiled import Model
from .data import Data
from .evaluate import Bound, bound, fk_tip, jacobian_tip
from .evaluate import fk_all as _fk_all
from .inputs import as_float

__all__ = ["fk", "jacobian", "fk_all", "bound", "Bound", "Data"]


def fk(model: Model, q, tip: str | None = None, *, data: Data | None = None, out: np.ndarray | None = None):
    """Pose (..., 4, 4) of segment ``tip`` in the model's base frame [m]; ``q`` (..., nq).

    ``out``: the caller's (..., 4, 4) float64 array for the answer (see the module's "Memory").
    """
    try:
        path = model.path(tip)
    except AttributeError:  # checked only on failure, and inlined (a helper cost 40 ns): the control loop pays nothing
        if isinstance(model, Model):
            raise
        raise _not_a_model(model) from None
    if out is not None:
        if data is not None:
            raise ArgumentTypeError("give data= or out=, not both")
        return fk_tip(path, q, out=out)
    if data is None:
        return bound(path).fk(q)
    return fk_tip(path, _one(q, model), out=_data(data, model).T)


def jacobian(
    model: Model,
    q,
    tip: str | None = None,
    *,
    with_pose: bool = False,
    data: Data | None = None,
    out: np.ndarray | None = None,
):
    """Geometric Jacobian (..., 6, nq) of segment ``tip``: rows (vx, vy, vz, wx, wy, wz).

    Reference point at the tip's origin; expressed in the model's base frame (KDL's
    ``ChainJntToJacSolver``); zero columns for joints off the path from the base to ``tip``.
    With ``with_pose``, returns ``(J, T_tip)`` from the same pass. ``out``: the caller's
    (..., 6, nq) float64 array for J (not with ``with_pose``; see the module's "Memory").
    """
    try:
        path = model.path(tip)
    except AttributeError:  # checked only on failure: the control loop pays nothing for it
        if isinstance(model, Model):
            raise
        raise _not_a_model(model) from None
    if out is not None:
        if data is not None:
            raise ArgumentTypeError("give data= or out=, not both")
        return jacobian_tip(path, q, with_pose, out=out)
    if data is None:
        return bound(path).jacobian(q, with_pose)
    return jacobian_tip(path, _one(q, model), with_pose, out=_data(data, model).J)


def _not_a_model(model) -> ArgumentTypeError:
    return ArgumentTypeError(f"expected a compiled Model (icubkin.compile(chain_or_tree)), got {type(model).__name__}")


def _data(data, model: Model) -> Data:
    try:
        return data.for_model(model)
    except AttributeError:  # checked only on failure: the allocation-free loop pays nothing for it
        if isinstance(data, Data):
            raise
        raise ArgumentTypeError(f"data must be an icubkin.Data, got {type(data).__name__}") from None


def _one(q, model: Model) -> np.ndarray:
    """``q`` as one configuration: ``data=`` holds one answer, a batch allocates its own."""
    a = as_float(q)
    if a.ndim != 1:
        raise ShapeError(
            f"with data=, q must be one configuration ({model.nq},), got shape {a.shape}; "
            "a batch allocates its own answer (leave data out)"
        )
    return a


def fk_all(model: Model, q, *, out: np.ndarray | None = None) -> np.ndarray:
    """Pose (..., m, 4, 4) of every segment's tip in the base frame [m], ``model.segment_names`` order.

    ``out``: the caller's (..., m, 4, 4) float64 array for the answer (see the module's "Memory").
    """
    if not isinstance(model, Model):
        raise _not_a_model(model)
    return _fk_all(model, q, out)
