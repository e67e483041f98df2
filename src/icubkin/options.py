"""The one place where option values are checked: enums from strings, tolerances, budgets, counts.

Every fixed set of choices in icubkin is an :class:`enum.Enum` whose values are the strings a
user may pass (``method="wdls"``, ``frame="root"``); :func:`choice` turns a string into the
member once, at the API edge, and names the valid values when it cannot. The number checks
raise :class:`~icubkin.errors.ModelError` with the option's name, never a bare numpy error.
"""

from __future__ import annotations

import math
import numbers
from enum import Enum
from typing import TypeVar

import numpy as np

from .errors import DTypeError, ModelError, ShapeError, UnknownNameError

_REAL_KINDS = "fiub"  # float, signed and unsigned int, bool: converted to float64 exactly (bool as 0/1)

__all__ = ["choice", "positive", "non_negative", "count", "seed_value", "real_array"]

E = TypeVar("E", bound=Enum)


def choice(kind: type[E], value, what: str) -> E:
    """``value`` (a member of ``kind`` or one of its values) as the member; else UnknownNameError."""
    if isinstance(value, kind):
        return value
    try:
        return kind(value)
    except (ValueError, TypeError):
        raise UnknownNameError(value, [str(m.value) for m in kind], what) from None


def _real(x, what: str) -> float:
    if isinstance(x, bool) or not isinstance(x, numbers.Real):
        raise ModelError(f"{what} must be a real number, got {x!r}")
    return float(x)


def positive(x, what: str) -> float:
    """``x`` as a float that is finite and > 0 (tolerances, time steps, budgets [s])."""
    v = _real(x, what)
    if not math.isfinite(v) or v <= 0.0:
        raise ModelError(f"{what} must be finite and > 0, got {x!r}")
    return v


def non_negative(x, what: str) -> float:
    """``x`` as a float that is finite and >= 0 (damping, gains)."""
    v = _real(x, what)
    if not math.isfinite(v) or v < 0.0:
        raise ModelError(f"{what} must be finite and >= 0, got {x!r}")
    return v


def count(x, what: str, minimum: int = 0) -> int:
    """``x`` as an int >= ``minimum`` (iteration budgets, sample counts); floats and bools refused."""
    if isinstance(x, bool) or not isinstance(x, numbers.Integral):
        raise ModelError(f"{what} must be an integer, got {x!r}")
    v = int(x)
    if v < minimum:
        raise ModelError(f"{what} must be >= {minimum}, got {v}")
    return v


def seed_value(x, what: str = "seed") -> int:
    """A random seed: an int in [0, 2**63)."""
    v = count(x, what)
    if v >= 2**63:
        raise ModelError(f"{what} must be < 2**63, got {v}")
    return v


def real_array(q, what: str = "q") -> np.ndarray:
    """``q`` as a float64 array (no copy when it already is one).

    Real numbers only: a complex array, strings, or objects that are not real numbers (``None``,
    which numpy would turn into NaN silently) raise :class:`~icubkin.errors.DTypeError`; a ragged
    nesting raises :class:`~icubkin.errors.ShapeError`.
    """
    if q.__class__ is np.ndarray and q.dtype.kind in _REAL_KINDS:
        return np.asarray(q, dtype=np.float64)
    try:
        a = np.asarray(q)
    except ValueError as exc:  # ragged nesting
        raise ShapeError(f"{what} must be a rectangular array of numbers: {exc}") from None
    kind = a.dtype.kind
    if kind in _REAL_KINDS:
        return np.asarray(a, dtype=np.float64)
    if kind == "c":
        raise DTypeError(f"{what} is complex ({a.dtype}); joint values and poses are real numbers")
    if kind == "O":
        for v in a.ravel().tolist():
            if isinstance(v, bool) or not isinstance(v, numbers.Real):
                raise DTypeError(f"{what} holds {v!r} ({type(v).__name__}); expected real numbers")
        return np.asarray(a, dtype=np.float64)
    raise DTypeError(f"{what} must hold real numbers, got an array of {a.dtype}")
