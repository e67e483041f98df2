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
"""

from __future__ import annotations

import numpy as np

from ..errors import ShapeError
from ..model.compiled import Model
from .data import Data
from .evaluate import Bound, bound, fk_tip, jacobian_tip
from .evaluate import fk_all as _fk_all
from .inputs import as_float

__all__ = ["fk", "jacobian", "fk_all", "bound", "Bound", "Data"]


def fk(model: Model, q, tip: str | None = None, *, data: Data | None = None) -> np.ndarray:
    """Pose (..., 4, 4) of segment ``tip`` in the model's base frame [m]; ``q`` (..., nq)."""
    path = model.path(tip)
    if data is None:
        return bound(path).fk(q)
    return fk_tip(path, _one(q, model), out=data.for_model(model).T)


def jacobian(model: Model, q, tip: str | None = None, *, with_pose: bool = False, data: Data | None = None):
    """Geometric Jacobian (..., 6, nq) of segment ``tip``: rows (vx, vy, vz, wx, wy, wz).

    Reference point at the tip's origin; expressed in the model's base frame (KDL's
    ``ChainJntToJacSolver``); zero columns for joints off the path from the base to ``tip``.
    With ``with_pose``, returns ``(J, T_tip)`` from the same pass.
    """
    path = model.path(tip)
    if data is None:
        return bound(path).jacobian(q, with_pose)
    return jacobian_tip(path, _one(q, model), with_pose, out=data.for_model(model).J)


def _one(q, model: Model) -> np.ndarray:
    """``q`` as one configuration: ``data=`` holds one answer, a batch allocates its own."""
    a = as_float(q)
    if a.ndim != 1:
        raise ShapeError(
            f"with data=, q must be one configuration ({model.nq},), got shape {a.shape}; "
            "a batch allocates its own answer (leave data out)"
        )
    return a


def fk_all(model: Model, q) -> np.ndarray:
    """Pose (..., m, 4, 4) of every segment's tip in the base frame [m], ``model.segment_names`` order."""
    return _fk_all(model, q)
