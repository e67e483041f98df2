"""Input checks shared by every public entry point. Kernels never check; this module always does."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import NonFiniteError, ShapeError
from ..options import real_array


def _names_hint(names: Sequence[str]) -> str:
    if len(names) <= 12:
        return ", ".join(names)
    return ", ".join(names[:5]) + ", ..., " + ", ".join(names[-3:])


def shape_error(q: np.ndarray, names: Sequence[str], what: str = "q") -> ShapeError:
    return ShapeError(
        f"{what} must have shape (..., {len(names)}): one value per joint ({_names_hint(names)}); got shape {q.shape}"
    )


def non_finite_error(q: np.ndarray, names: Sequence[str], what: str = "q") -> NonFiniteError:
    bad = ~np.isfinite(q)
    cols = sorted(set(np.nonzero(bad)[-1].tolist())) if q.ndim else []
    which = ", ".join(names[c] for c in cols[:5] if c < len(names)) if names else ""
    return NonFiniteError(f"{what} holds NaN or infinity" + (f" (joint {which})" if which else ""))


as_float = real_array


def as_batch(q, names: Sequence[str], what: str = "q") -> tuple[np.ndarray, tuple[int, ...]]:
    """``q`` (..., n) as a C-contiguous float64 (B, n) array and its batch shape ``...``."""
    a = as_float(q, what)
    n = len(names)
    if a.ndim == 0 or a.shape[-1] != n:
        raise shape_error(a, names, what)
    batch = a.shape[:-1]
    return np.ascontiguousarray(a.reshape(math.prod(batch), n)), batch
