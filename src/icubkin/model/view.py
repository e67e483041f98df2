"""How the friendly calls on chains and trees reach the evaluation layers without importing them.

``Chain.fk(q)``, ``Tree.jacobian(q, tip)``, ``Chain.ik(...)``, ``Chain.ik_velocity(...)`` are
one-line forwards to the free functions over a compiled :class:`~icubkin.model.compiled.Model`
(:mod:`icubkin.kinematics`, :mod:`icubkin.ik`). Descriptions sit below those layers and import
nothing above ``model/`` (a test reads the imports), so the layers above register their free
functions here when they are imported: ``icubkin/__init__.py`` imports them, and Python imports
a package's ``__init__`` before any of its modules, so the registry is always filled before a
chain or tree can be used. This is dependency inversion, not a plugin system: there is exactly
one implementation.

Named constraint sets for the default IK (``chain.ik(T, constraints="ikin")``) come the same way:
the layer that knows them (``wholebody``, iKin's arm rows) registers a builder by name, and
:func:`constraint_set` builds one for a model.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

from ..errors import UnknownNameError

__all__ = ["Evaluation", "register", "evaluation", "register_constraint_set", "constraint_set"]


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


_constraint_sets: dict[str, Callable[..., Any]] = {}


def register_constraint_set(name: str, build: Callable[..., Any]) -> None:
    """Install ``build(model, frozen) -> (A (c, nq), lower (c,), upper (c,))`` under ``name``."""
    _constraint_sets[name] = build


def constraint_set(name: str, model: Any, frozen: tuple[str, ...] = ()) -> Any:
    """The named set's rows for ``model`` (joints in ``frozen`` do not move); UnknownNameError for an unknown name."""
    build = _constraint_sets.get(name)
    if build is None:
        raise UnknownNameError(name, tuple(sorted(_constraint_sets)), "constraint set")
    return build(model, frozen)
