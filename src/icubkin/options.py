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

from .errors import ModelError, UnknownNameError

__all__ = ["choice", "positive", "non_negative", "count", "seed_value"]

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
