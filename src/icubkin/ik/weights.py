"""Joint weights and task weights: one meaning on every path (default solver, KDL's solvers, velocity IK).

A **task weight** ``w_i >= 0`` multiplies component ``i`` of the tip's error (x, y, z [m],
rx, ry, rz [rad], in the base frame): the solver minimises ``sum_i (w_i e_i)^2``; 0 ignores that
component. This is KDL's task-space weight ``W_x`` (``setWeightTS``), the diagonal when given as
six numbers; KDL's velocity solvers also take a (6, 6) symmetric matrix, and so do ours.

A **joint weight** ``w_j >= 0`` multiplies joint ``j``'s share of each step: the solver prefers
small ``sum_j (dq_j / w_j)^2``, so 0 freezes the joint and 2 lets it move twice as readily. This
is KDL's joint-space weight ``W_q`` (``setWeightJS``); KDL's velocity solvers also take an (n, n)
symmetric matrix. Joint weights may be given as n numbers or as ``{joint name: weight}`` (the
others 1), on every path that knows the joint names; ``frozen`` lists joints whose weight is 0.

(Before this module, the default solver read a joint weight as the square of the step scale and
a task weight as the square of the error factor; 0 and 1 meant the same, other values did not.)
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from .. import options
from ..errors import ModelError, NonFiniteError, ShapeError, UnknownNameError
from ..options import real_array

__all__ = ["task_weight_vector", "joint_weight_vector", "TASK_PRESETS", "MAX_WEIGHT"]

#: the largest weight accepted: with errors below ~1e9 (targets are within 1e9 m) the weighted squared
#: errors stay far inside float64 (1e42 << 1e308); above it they overflow and the solver has no answer
MAX_WEIGHT = 1e12

#: named task weights
TASK_PRESETS = {"pose": (1.0, 1.0, 1.0, 1.0, 1.0, 1.0), "position": (1.0, 1.0, 1.0, 0.0, 0.0, 0.0)}

_ONES: dict[int, np.ndarray] = {}


def _ones(n: int) -> np.ndarray:
    a = _ONES.get(n)
    if a is None:
        a = np.ones(n)
        a.setflags(write=False)
        _ONES[n] = a
    return a


def task_weight_vector(w) -> np.ndarray:
    """Six task weights (x, y, z, rx, ry, rz) from None (all 1), a scalar, six values, or a preset name."""
    if w is None:
        return _ones(6)
    if isinstance(w, str):
        if w not in TASK_PRESETS:
            raise UnknownNameError(w, list(TASK_PRESETS), "task weight preset")
        return np.array(TASK_PRESETS[w])
    v = real_array(w, "task_weights")
    v = np.broadcast_to(v, (6,)) if v.ndim == 0 else v
    if v.shape != (6,):
        raise ShapeError(f"task_weights must be 6 values (x, y, z, rx, ry, rz), got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise NonFiniteError(f"task_weights hold NaN or infinity: {v.tolist()}")
    if np.any(v < 0):
        raise ModelError(f"task_weights must be >= 0, got {v.tolist()}")
    if np.any(v > MAX_WEIGHT):
        raise ModelError(f"task_weights must be <= {MAX_WEIGHT:.0e} (weights are relative), got {v.tolist()}")
    if not np.any(v > 0):
        raise ModelError("task_weights are all zero: nothing to solve for")
    return np.array(v, dtype=np.float64)


def joint_weight_vector(joint_weights, names: Sequence[str], frozen: Iterable[str] = ()) -> np.ndarray:
    """Joint weights (n,) from None (all 1), n values, or ``{joint name: weight}``; ``frozen`` names get 0."""
    n = len(names)
    frozen = options.names(frozen, "frozen")
    if joint_weights is None and not frozen:
        return _ones(n)
    if joint_weights is None:
        w = np.ones(n)
    elif isinstance(joint_weights, Mapping):
        w = np.ones(n)
        index = {nm: i for i, nm in enumerate(names)}
        for nm, v in joint_weights.items():
            if nm not in index:
                raise UnknownNameError(nm, names, "joint")
            a = real_array(v, f"joint weight of {nm!r}")
            if a.ndim != 0:
                raise ShapeError(f"the joint weight of {nm!r} must be one number, got shape {a.shape}")
            w[index[nm]] = a
    else:
        w = np.array(real_array(joint_weights, "joint_weights"), dtype=np.float64)
        if w.shape != (n,):
            raise ShapeError(
                f"joint_weights must have {n} values ({', '.join(names)}) or be a dict of them, got shape {w.shape}"
            )
    index = {nm: i for i, nm in enumerate(names)}
    for nm in frozen:
        if nm not in index:
            raise UnknownNameError(nm, names, "joint")
        w[index[nm]] = 0.0
    if not np.all(np.isfinite(w)):
        raise NonFiniteError(f"joint weights hold NaN or infinity: {w.tolist()}")
    if np.any(w < 0):
        raise ModelError(f"joint weights must be >= 0, got {w.tolist()}")
    if np.any(w > MAX_WEIGHT):
        raise ModelError(f"joint weights must be <= {MAX_WEIGHT:.0e} (weights are relative), got {w.tolist()}")
    return w
