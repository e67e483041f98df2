"""Input checks of the velocity IK's general path (:mod:`icubkin.ik.velocity`), and the weights' forms."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..errors import ModelError, NonFiniteError, ShapeError
from ..kernels import velocity as kv
from ..options import real_array

_EMPTY = np.empty(0)  # an argument the kernels do not read (never written)


def _finite(a: np.ndarray, what: str) -> np.ndarray:
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{what} holds NaN or infinity")
    return a


def _scalar(x, what: str, positive: bool = False) -> float:
    if x.__class__ is float and (0.0 < x if positive else 0.0 <= x) and x < math.inf:  # the usual case, cheaply
        return x
    try:
        v = float(real_array(x, what))
    except TypeError:
        raise ShapeError(f"{what} must be a number, got {x!r}") from None
    if not np.isfinite(v):
        raise NonFiniteError(f"{what} must be finite, got {v}")
    if v < 0 or (positive and v == 0):
        raise ModelError(f"{what} must be {'positive' if positive else 'non-negative'}, got {v}")
    return v


def weight_matrix(w, size: int, what: str) -> np.ndarray:
    """A weight as a (size, size) matrix: None -> identity, (size,) -> its diagonal, (size, size) as is.

    Raises:
        ShapeError: another shape.
        NonFiniteError: NaN or infinity.
        ModelError: a negative diagonal entry, or a matrix that is not
            symmetric positive semi-definite (KDL requires symmetric weights).
    """
    if w is None:
        return np.eye(size)
    W, mode = _weight(w, size, what)
    return np.diag(W) if mode == kv.DIAGONAL else W.reshape(size, size)


def _weight(w, size: int, what: str) -> tuple[np.ndarray, int]:
    """(flat C-contiguous array, kernel mode) of a weight; see :func:`weight_matrix`."""
    if w is None:
        return _EMPTY, kv.IDENTITY
    if isinstance(w, Mapping):
        raise ModelError(
            f"{what} as {{joint name: weight}} needs the joint names: pass a model to "
            f"icubkin.ik.ik_velocity (or chain.ik_velocity), or give {size} values"
        )
    W = real_array(w, what)
    if W.shape == (size,):
        _finite(W, what)
        if np.any(W < 0):
            raise ModelError(f"{what} must be non-negative, got {W.tolist()}")
        return np.ascontiguousarray(W), kv.DIAGONAL
    if W.shape != (size, size):
        raise ShapeError(f"{what} must have shape ({size},) or ({size}, {size}), got {W.shape}")
    _finite(W, what)
    scale = float(np.abs(W).max(initial=0.0))
    if np.abs(W - W.T).max(initial=0.0) > 1e-12 * max(scale, 1.0):
        raise ModelError(f"{what} must be symmetric")
    if scale > 0 and np.linalg.eigvalsh(W).min() < -1e-12 * scale:
        raise ModelError(f"{what} must be positive semi-definite (it has a negative eigenvalue)")
    return np.ascontiguousarray(W).ravel(), kv.FULL


def _null_vector(v, n: int, what: str, nonneg: bool = False) -> np.ndarray:
    a = real_array(v, what)
    if a.ndim == 0 or a.shape[-1] != n:
        raise ShapeError(f"{what} must have shape (..., {n}), got {a.shape}")
    _finite(a, what)
    if nonneg and np.any(a < 0):
        raise ModelError(f"{what} must be non-negative")
    return a
