"""Hard linear inequalities on the joints for the default position IK: ``lower <= A q <= upper``.

A :class:`LinearConstraints` holds ``A`` (c, nq) over the model's joints (``joint_names`` order),
``lower`` and ``upper`` (c,) in the rows' units (radians for rows over revolute joints; ``±inf``
for a one-sided row). The default solver keeps every iterate inside them and the joint limits
(:mod:`icubkin.kernels._linear`) and reports success only where every row holds to 1e-9. A named
set (``constraints="ikin"``: iKin's arm constraints) is built above this layer and reaches it
through :func:`icubkin.model.view.constraint_set`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import ArgumentTypeError, ShapeError
from ..model.view import constraint_set

__all__ = ["LinearConstraints", "as_constraints"]


class LinearConstraints(NamedTuple):
    """``lower <= A q <= upper``: A (c, nq), lower (c,), upper (c,); q over the model's joints [rad, m]."""

    A: np.ndarray
    lower: np.ndarray
    upper: np.ndarray


def as_constraints(constraints, model, frozen: tuple[str, ...] = ()) -> LinearConstraints | None:
    """Validate ``constraints`` (None, a set's name, or a :class:`LinearConstraints` or (A, lower, upper)).

    A name is resolved for ``model`` with the joints ``frozen`` (their rows may not apply). Returns
    C-contiguous float64 copies (None for None or no rows); raises :class:`ShapeError` for shapes
    that do not match ``model.nq`` or each other, or bounds that are NaN or crossed.
    """
    if constraints is None:
        return None
    if isinstance(constraints, str):  # a named set: built and checked once per model and frozen joints
        cache = model.cache.setdefault("ik_constraint_sets", {})
        key = (constraints, tuple(frozen))
        if key not in cache:
            cache[key] = as_constraints(constraint_set(constraints, model, frozen), model)
        return cache[key]
    if not isinstance(constraints, tuple) or len(constraints) != 3:
        raise ArgumentTypeError(
            f"constraints must be None, a name (e.g. 'ikin') or LinearConstraints(A, lower, upper), got {constraints!r}"
        )
    try:
        A, lo, up = (np.array(x, dtype=np.float64, order="C") for x in constraints)
    except (TypeError, ValueError):
        raise ArgumentTypeError("the constraints' A, lower and upper must be real arrays") from None
    n = model.nq
    if A.ndim != 2 or A.shape[1] != n:
        raise ShapeError(f"the constraints' A must have shape (c, {n}) over the model's joints, got {A.shape}")
    c = A.shape[0]
    if lo.shape != (c,) or up.shape != (c,):
        raise ShapeError(f"the constraints' lower and upper must have shape ({c},), got {lo.shape} and {up.shape}")
    if not np.all(np.isfinite(A)):
        raise ShapeError("the constraints' A must be finite")
    if np.isnan(lo).any() or np.isnan(up).any() or np.any(lo > up) or np.any(lo == np.inf) or np.any(up == -np.inf):
        raise ShapeError("the constraints' bounds must satisfy lower <= upper, lower < inf and upper > -inf (no NaN)")
    return LinearConstraints(A, lo, up) if c else None
