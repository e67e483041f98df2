"""The default inverse position kinematics: one or several tips, joint limits, restarts, batches.

The algorithm is in :mod:`icubkin.kernels.ik` (box-constrained
Levenberg-Marquardt with an active set at the limits and seeded random
restarts). This module validates the inputs, stacks the tips, calls the
kernel (in parallel over a batch) and builds an :class:`IKResult`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .. import spatial
from ..errors import ModelError, ShapeError, UnknownNameError
from ..kernels import ik as kernel
from ..kinematics.inputs import as_float, non_finite_error
from ..model.compiled import CompiledModel
from .result import IKReason, IKResult

__all__ = ["solve_default", "task_weight_vector", "joint_scale_vector", "reach_bound"]

_STATUS = {kernel.CONVERGED: IKReason.CONVERGED, kernel.MAX_ITERATIONS: IKReason.MAX_ITERATIONS,
           kernel.STALLED: IKReason.STALLED}


_ONES6 = np.ones(6)
_ONES6.setflags(write=False)
_ONES: dict[int, np.ndarray] = {}


def _ones(n: int) -> np.ndarray:
    a = _ONES.get(n)
    if a is None:
        a = np.ones(n)
        a.setflags(write=False)
        _ONES[n] = a
    return a


def task_weight_vector(w) -> np.ndarray:
    """Six task weights (x, y, z, rx, ry, rz) >= 0 from None (all 1), a scalar, six values or a name.

    Names: ``"pose"`` (all 1), ``"position"`` (1, 1, 1, 0, 0, 0). A zero weight ignores that
    coordinate of the error (expressed in the base frame).
    """
    if w is None or (isinstance(w, str) and w == "pose"):
        return _ONES6
    if isinstance(w, str):
        if w == "position":
            return np.array([1.0, 1, 1, 0, 0, 0])
        raise UnknownNameError(w, ["pose", "position"], "task weight preset")
    v = np.broadcast_to(as_float(w, "task_weights"), (6,)) if np.ndim(w) == 0 else as_float(w, "task_weights")
    if v.shape != (6,):
        raise ShapeError(f"task_weights must be 6 values (x, y, z, rx, ry, rz), got shape {v.shape}")
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        raise ModelError(f"task_weights must be finite and >= 0, got {v.tolist()}")
    if not np.any(v > 0):
        raise ModelError("task_weights are all zero: nothing to solve for")
    return np.array(v, dtype=np.float64)


def joint_scale_vector(joint_weights, names: Sequence[str], frozen: Sequence[str] = ()) -> np.ndarray:
    """Per-joint step scale ``s = sqrt(w)`` (n,): w = 0 freezes a joint, w > 1 lets it move more.

    ``joint_weights``: None (all 1), n values, or ``{joint name: weight}``; ``frozen``: joint names.
    """
    n = len(names)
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
            w[index[nm]] = float(v)
    else:
        w = np.array(as_float(joint_weights, "joint_weights"), dtype=np.float64)
        if w.shape != (n,):
            raise ShapeError(f"joint_weights must have {n} values ({', '.join(names)}), got shape {w.shape}")
    for nm in frozen:
        if nm not in names:
            raise UnknownNameError(nm, names, "joint")
        w[list(names).index(nm)] = 0.0
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ModelError(f"joint weights must be finite and >= 0, got {w.tolist()}")
    return np.sqrt(w)


def reach_bound(model: CompiledModel) -> tuple[np.ndarray, float]:
    """(first joint origin (3,), an upper bound [m] on the tip's distance from it) of a serial path.

    Consecutive joint origins are rigidly connected, so the tip cannot be farther
    from the first joint's origin than the sum of those links (plus the travel of
    prismatic joints). Computed once per model.
    """
    cached = _REACH.get(id(model))
    if cached is not None and cached[0] is model:
        return cached[1]
    from ..kernels.reference import segment_transform

    T = np.eye(4)
    points, travel = [], 0.0
    for k in range(len(model.ints)):
        jt = int(model.ints[k, 1])
        M, origin, _ = segment_transform(jt, 0.0, model.geo[k])
        if jt:
            points.append(T[:3, :3] @ origin + T[:3, 3])
            if jt == 2:
                travel = np.inf
        T = T @ M
    if not points:
        answer = (T[:3, 3], 0.0)
    else:
        points.append(T[:3, 3])
        pts = np.array(points)
        answer = (pts[0], float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum() + travel))
    _REACH[id(model)] = (model, answer)
    return answer


_REACH: dict[int, tuple[CompiledModel, tuple[np.ndarray, float]]] = {}


def _targets(targets: Sequence, k: int) -> tuple[np.ndarray, tuple[int, ...]]:
    """Stack k targets (each (..., 4, 4), broadcast together) into (B, k, 4, 4)."""
    if k == 1:  # the common case, kept short: one tip
        a = spatial.check_frame(targets[0], "target", tol=1e-6)
        return np.ascontiguousarray(a.reshape((-1, 1, 4, 4))), a.shape[:-2]
    arrs = [spatial.check_frame(t, "target", tol=1e-6) for t in targets]
    batch = np.broadcast_shapes(*(a.shape[:-2] for a in arrs))
    stacked = np.stack([np.broadcast_to(a, batch + (4, 4)) for a in arrs], axis=-3)
    return np.ascontiguousarray(stacked.reshape((-1, k, 4, 4))), batch


_STACKED: dict[tuple[int, ...], tuple] = {}


def _stacked(models: Sequence[CompiledModel]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The tips' paths concatenated for the kernel (ints, geo, starts); built once per set of models."""
    key = tuple(id(m) for m in models)
    hit = _STACKED.get(key)
    if hit is not None and all(a is b for a, b in zip(hit[0], models)):
        return hit[1]
    ints = np.ascontiguousarray(np.concatenate([m.kernel_ints for m in models]))
    geo = np.ascontiguousarray(np.concatenate([m.kernel_geo for m in models]))
    starts = np.cumsum([0] + [len(m.kernel_ints) for m in models]).astype(np.int64)
    _STACKED[key] = (tuple(models), (ints, geo, starts))
    return ints, geo, starts


def solve_default(models: Sequence[CompiledModel], targets: Sequence, names: Sequence[str], lower, upper, q0,
                  task_weights: Sequence[np.ndarray], joint_scale: np.ndarray, *, tol_pos: float = 1e-5,
                  tol_rot: float = 1e-4, max_iter: int = 2000, attempt_iter: int = 80, seed: int = 0) -> IKResult:
    """Solve for several tips at once (one model per tip, all indexing one q of len(names)).

    Args:
        models: serial paths from the common base to each tip.
        targets: per tip, a pose (..., 4, 4) of the tip in the base frame [m]; batch axes broadcast.
        q0: (n,) or (..., n) initial configuration; None = zeros clipped into the limits.
        task_weights: per tip, six weights (x, y, z, rx, ry, rz).
        joint_scale: (n,) step scale per joint (0 = frozen).
        tol_pos [m], tol_rot [rad]: success thresholds on each tip's weighted errors.
        max_iter: iterations over all restarts; attempt_iter: iterations before a restart.
        seed: seeds the restarts; problem b of a batch uses the stream ``(seed, b)``.
    """
    k = len(models)
    n = len(names)
    T, batch = _targets(targets, k)
    B = T.shape[0]
    lo = np.ascontiguousarray(lower, dtype=np.float64)
    up = np.ascontiguousarray(upper, dtype=np.float64)
    if q0 is None:
        Q0 = np.broadcast_to(np.minimum(np.maximum(0.0, lo), up), (B, n))
    else:
        q0 = as_float(q0, "q0")
        if q0.shape[-1:] != (n,):
            raise ShapeError(f"q0 must have shape (..., {n}) ({', '.join(names[:4])}, ...), got {q0.shape}")
        if not np.all(np.isfinite(q0)):
            raise non_finite_error(q0, names, "q0")
        Q0 = np.broadcast_to(q0, batch + (n,)).reshape(B, n)
        clipped = np.minimum(np.maximum(Q0, lo), up)
        Q0 = clipped if joint_scale.all() else np.where(joint_scale > 0, clipped, Q0)  # frozen joints stay put
    Q0 = np.ascontiguousarray(Q0)
    ints, geo, starts = _stacked(models)
    tw = np.ascontiguousarray(task_weights[0][None] if k == 1 else np.stack(task_weights), dtype=np.float64)
    s = np.ascontiguousarray(joint_scale, dtype=np.float64)
    Q = np.empty((B, n))
    errs = np.empty((B, k, 2))
    status = np.empty(B, dtype=np.int64)
    iters = np.empty(B, dtype=np.int64)
    if B == 1:
        st, it = kernel.solve_one(ints, geo, starts, T[0], tw, s, lo, up, Q0[0], tol_pos, tol_rot,
                                  max_iter, attempt_iter, np.uint64(seed) * np.uint64(0x100000001B3), Q[0], errs[0])
        if batch == () and st == kernel.CONVERGED:  # the common answer, built without the batch machinery
            return IKResult(Q[0], True, float(errs[0, :, 0].max()), float(errs[0, :, 1].max()), int(it),
                            IKReason.CONVERGED.value)
        status[0], iters[0] = st, it
    elif B:
        seeds = np.uint64(seed) * np.uint64(0x100000001B3) + np.arange(B, dtype=np.uint64)
        kernel.solve_batch(ints, geo, starts, T, tw, s, lo, up, Q0, tol_pos, tol_rot, max_iter, attempt_iter,
                           seeds, Q, errs, status, iters)
    success = status == kernel.CONVERGED
    reasons = np.array([_STATUS[int(v)] for v in status], dtype=object)
    # An honest reason for a failure: a target farther than the tip can ever be.
    for t, m in enumerate(models if not success.all() else ()):
        origin, reach = reach_bound(m)
        far = np.linalg.norm(T[:, t, :3, 3] - origin, axis=-1) > reach + tol_pos
        reasons[far & ~success] = IKReason.OUT_OF_REACH
    pos = errs[:, :, 0].max(axis=1) if k else np.zeros(B)
    rot = errs[:, :, 1].max(axis=1) if k else np.zeros(B)
    return IKResult.build(Q, success, pos, rot, iters, reasons, batch)
