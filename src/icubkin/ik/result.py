"""The answer of an inverse kinematics solver: it tells the truth, never raises for a bad target."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

__all__ = ["IKReason", "IKResult", "pose_errors"]


class IKReason(str, Enum):
    """Why a solver stopped."""

    CONVERGED = "converged"
    MAX_ITERATIONS = "iteration limit"
    STALLED = "stalled: no progress (local minimum or joint limits)"
    OUT_OF_REACH = "target out of reach"
    TIME_BUDGET = "time budget"
    DIVERGED = "diverged (non-finite step)"


@dataclass(frozen=True)
class IKResult:
    """Inverse kinematics result; every field has the batch shape of the targets.

    Attributes:
        q: (..., n) the best configuration found [rad, m] (finite, always).
        success: (...) True when both errors are within tolerance (and q within
            the limits for solvers that enforce them).
        pos_error: (...) distance from the reached tip to the target [m] (the default
            method measures it on the weighted axes only, e.g. 0 weight ignores that
            coordinate; with several tips, the worst tip's).
        rot_error: (...) angle of the rotation between the reached and the target
            orientation [rad] (the default method: the rotation vector's norm on the
            weighted axes; 0 for a position-only task).
        iterations: (...) iterations used (summed over restarts).
        reason: (...) :class:`IKReason` values, as strings. ``TIME_BUDGET``: the default
            method's ``timeout`` ran out first (the best q so far is returned).
    """

    q: np.ndarray
    # arrays with the batch shape; plain Python scalars for one target (batch shape ())
    success: np.ndarray | bool
    pos_error: np.ndarray | float
    rot_error: np.ndarray | float
    iterations: np.ndarray | int
    reason: np.ndarray | str

    @classmethod
    def build(cls, q, success, pos_error, rot_error, iterations, reason, batch: tuple[int, ...]) -> IKResult:
        """Reshape flat (B, ...) arrays to ``batch``; scalars when ``batch == ()``."""
        q = np.asarray(q, dtype=np.float64).reshape(batch + (np.shape(q)[-1],))
        fields = [
            np.asarray(success, bool),
            np.asarray(pos_error, float),
            np.asarray(rot_error, float),
            np.asarray(iterations, np.int64),
            _reason_values(reason),
        ]
        fields = [f.reshape(batch) for f in fields]
        if batch == ():
            fields = [f.item() for f in fields]
            q = q.copy()
        return cls(q, *fields)

    def __repr__(self) -> str:
        if np.ndim(self.success) == 0:
            return (
                f"IKResult(success={self.success}, pos_error={self.pos_error:.3g} m, "
                f"rot_error={self.rot_error:.3g} rad, iterations={self.iterations}, reason={self.reason!r})"
            )
        rate = float(np.mean(self.success)) if np.size(self.success) else float("nan")
        return f"IKResult(batch {np.shape(self.success)}, success rate {rate:.4f})"


def _reason_values(reason) -> np.ndarray:
    """The reasons as an object array of :class:`IKReason` value strings (each distinct one checked once)."""
    flat = np.asarray(reason, dtype=object).ravel()
    values = {r: IKReason(r).value for r in set(flat.tolist())}  # a batch has a handful of distinct reasons
    if all(k is v for k, v in values.items()):
        return flat
    out = np.empty(flat.shape[0], dtype=object)
    out[:] = [values[r] for r in flat.tolist()]
    return out


def pose_errors(T, target) -> tuple[np.ndarray, np.ndarray]:
    """Position error [m] and rotation angle error [rad] between frames (..., 4, 4)."""
    T = np.asarray(T)
    target = np.asarray(target)
    pos = np.linalg.norm(T[..., :3, 3] - target[..., :3, 3], axis=-1)
    Rrel = np.swapaxes(T[..., :3, :3], -1, -2) @ target[..., :3, :3]
    c = np.clip((np.trace(Rrel, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    # arccos loses precision near 0: use the norm of the skew part there
    skew = np.stack(
        [Rrel[..., 2, 1] - Rrel[..., 1, 2], Rrel[..., 0, 2] - Rrel[..., 2, 0], Rrel[..., 1, 0] - Rrel[..., 0, 1]],
        axis=-1,
    )
    s = np.linalg.norm(skew, axis=-1) / 2.0
    rot = np.arctan2(s, c)
    return pos, rot
