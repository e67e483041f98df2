"""The exception tree of icubkin.

Every error raised by the package derives from :class:`IcubkinError`; each one
also derives from the built-in exception a user would expect (``ValueError``
for bad shapes and values, ``KeyError`` for unknown names), so ``except
ValueError`` keeps working in code that does not know icubkin.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = [
    "IcubkinError",
    "ShapeError",
    "DTypeError",
    "ArgumentTypeError",
    "MemoryLimitError",
    "NonFiniteError",
    "InvalidFrameError",
    "UnknownNameError",
    "DuplicateNameError",
    "JointLimitError",
    "ModelError",
    "UrdfError",
    "did_you_mean",
]


class IcubkinError(Exception):
    """Root of every exception raised by icubkin."""


class ShapeError(IcubkinError, ValueError):
    """An array has the wrong shape (the message names the expected one)."""


class DTypeError(IcubkinError, TypeError):
    """An array of the wrong kind of values: complex, strings, or objects such as ``None``."""


class ArgumentTypeError(IcubkinError, TypeError):
    """An argument of the wrong kind of object: not a model where a model is needed, a string where names are."""


class MemoryLimitError(IcubkinError, MemoryError):
    """An answer too large for the memory available; the message gives both sizes and the way out.

    Attributes:
        needed: bytes the call would allocate; available: bytes the system reported available.
    """

    def __init__(self, message: str, needed: int, available: int | None):
        self.needed, self.available = int(needed), available
        super().__init__(message)


class NonFiniteError(IcubkinError, ValueError):
    """An input holds NaN or infinity."""


class InvalidFrameError(IcubkinError, ValueError):
    """A 4x4 matrix is not a rigid transform (rotation not orthonormal, bad last row)."""


class ModelError(IcubkinError, ValueError):
    """A robot description is inconsistent (a missing parent, a zero axis, ...)."""


class UrdfError(ModelError):
    """A URDF that cannot be read or written: malformed, hostile, too large, or not a tree."""


def did_you_mean(name, names) -> str:
    """``"; did you mean 'x', 'y'?"`` for the names close to ``name``, or ``""``."""
    close = difflib.get_close_matches(str(name), list(names), n=3, cutoff=0.6)
    return f"; did you mean {', '.join(map(repr, close))}?" if close else ""


class DuplicateNameError(ModelError):
    """Two joints or two segments share a name."""


class UnknownNameError(IcubkinError, KeyError):
    """A joint or segment name that the model does not have.

    Attributes:
        name: the name that was asked for.
        available: the names that exist.
        suggestions: the closest existing names (may be empty).
    """

    def __init__(self, name: str, available: Iterable[str], kind: str = "name"):
        self.name = name
        self.available = tuple(available)
        self.kind = kind
        self.suggestions = tuple(difflib.get_close_matches(str(name), self.available, n=3, cutoff=0.5))
        super().__init__(name)

    def __str__(self) -> str:
        msg = f"unknown {self.kind} {self.name!r}"
        if self.suggestions:
            msg += f"; did you mean {', '.join(map(repr, self.suggestions))}?"
        else:
            shown = ", ".join(self.available[:12]) + (", ..." if len(self.available) > 12 else "")
            msg += f"; available: {shown}"
        return msg


class JointLimitError(IcubkinError, ValueError):
    """A joint value outside its limits, where the caller asked for strict limits.

    Attributes:
        joint: the joint's name; value, lower, upper: radians (or metres for a prismatic joint).
    """

    def __init__(self, joint: str, value: float, lower: float, upper: float):
        self.joint, self.value, self.lower, self.upper = joint, float(value), float(lower), float(upper)
        super().__init__(f"joint {joint!r} = {value:.6g} is outside its limits [{lower:.6g}, {upper:.6g}]")
