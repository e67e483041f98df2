"""How the friendly calls on chains and trees reach the evaluation layers without importing them.

``Chain.fk(q)``, ``Tree.jacobian(q, tip)``, ``Chain.ik(...)``, ``Chain.ik_velocity(...)`` are
one-line forwards to the free functions over a compiled :class:`~icubkin.model.compiled.Model`
(:mod:`icubkin.kinematics`, :mod:`icubkin.ik`). Descriptions sit below those layers and import
nothing above ``model/`` (a test reads the imports), so the layers above register their free
functions here when they are imported: ``icubkin/__init__.py`` imports them, and Python imports
a package's ``__init__`` before any of its modules, so the registry is always filled before a
chain or tree can be used. This is dependency inversion, not a plugin system: there is exactly
one implementation.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

__all__ = ["Evaluation", "register", "evaluation"]


class Evaluation(NamedTuple):
    """The free functions the friendly views forward to (see :mod:`icubkin.kinematics`, :mod:`icubkin.ik`)."""

    fk: Callable[..., Any]
    fk_all: Callable[..., Any]
    jacobian: Callable[..., Any]
    bound: Callable[..., Any]
    ik: Callable[..., Any]
    ik_velocity: Callable[..., Any]
    mass: Callable[..., Any]
    com: Callable[..., Any]
    com_jacobian: Callable[..., Any]
    integrate: Callable[..., Any]


_registered: list[Evaluation] = []


def register(implementation: Evaluation) -> None:
    """Install the evaluation functions (called once, by ``icubkin/__init__.py``)."""
    _registered[:] = [implementation]


def evaluation() -> Evaluation:
    """The registered functions."""
    return _registered[0]
