"""Entry points behind ``Chain.ik`` and ``Tree.ik``: pick the method, check the input, solve."""

from __future__ import annotations

from collections.abc import Mapping
from enum import Enum

import numpy as np

from ..errors import ModelError, UnknownNameError
from .position import joint_scale_vector, solve_default, task_weight_vector
from .result import IKResult

__all__ = ["IKMethod", "chain_ik", "tree_ik"]


class IKMethod(str, Enum):
    DEFAULT = "default"  # box-constrained LM with restarts (icubkin.kernels.ik)
    NR = "nr"  # KDL's ChainIkSolverPos_NR, reproduced
    NR_JL = "nr_jl"  # KDL's ChainIkSolverPos_NR_JL, reproduced (clamping at the limits)
    LMA = "lma"  # KDL's ChainIkSolverPos_LMA, reproduced


def _method(method) -> IKMethod:
    try:
        return IKMethod(method)
    except ValueError:
        raise UnknownNameError(method, [m.value for m in IKMethod], "IK method") from None


def chain_ik(chain, target, q0=None, *, method="default", task_weights=None, joint_weights=None,
             tol_pos: float = 1e-5, tol_rot: float = 1e-4, max_iter: int = 2000, seed: int = 0,
             **options) -> IKResult:
    """Inverse position kinematics of a chain's tip; see :meth:`icubkin.Chain.ik`."""
    m = _method(method)
    if m is not IKMethod.DEFAULT:
        from . import kdl

        solver = {IKMethod.NR: kdl.kdl_nr, IKMethod.NR_JL: kdl.kdl_nr_jl, IKMethod.LMA: kdl.kdl_lma}[m]
        if task_weights is not None or joint_weights is not None:
            options.setdefault("velocity", {})
            if joint_weights is not None:
                options["velocity"]["joint_weights"] = joint_weights
            if task_weights is not None:
                options["velocity"]["task_weights"] = task_weights
        return solver(chain, target, q0, **options)
    if options:
        raise ModelError(f"unknown options for the default IK method: {', '.join(options)}")
    return solve_default([chain.compiled_tip], [target], chain.joint_names, chain.lower, chain.upper, q0,
                         [task_weight_vector(task_weights)], joint_scale_vector(joint_weights, chain.joint_names),
                         tol_pos=tol_pos, tol_rot=tol_rot, max_iter=max_iter, seed=seed, **_attempt(chain.nq))


def _attempt(n: int) -> dict:
    return {"attempt_iter": 60 + 4 * n}


def tree_ik(tree, targets: Mapping, q0=None, *, method="default", task_weights=None, joint_weights=None,
            frozen=(), tol_pos: float = 1e-5, tol_rot: float = 1e-4, max_iter: int = 3000, seed: int = 0,
            **options) -> IKResult:
    """Several tips of a tree at once; see :meth:`icubkin.Tree.ik`."""
    m = _method(method)
    if m is IKMethod.NR_JL:
        from .kdl_tree import kdl_tree_nr_jl

        w = joint_weights
        if frozen:
            w = joint_scale_vector(joint_weights, tree.joint_names, frozen) ** 2
        return kdl_tree_nr_jl(tree, targets, q0, joint_weights=w, task_weights=task_weights, **options)
    if m is not IKMethod.DEFAULT:
        raise ModelError(f"tree IK supports method='default' and 'nr_jl' (KDL's TreeIkSolverPos_NR_JL), got {method!r}")
    if options:
        raise ModelError(f"unknown options for the default IK method: {', '.join(options)}")
    if not isinstance(targets, Mapping) or not targets:
        raise ModelError("targets must be a non-empty {tip segment name: 4x4 pose} mapping")
    tips = list(targets)
    models = [tree._tip_model(t) for t in tips]
    if isinstance(task_weights, Mapping):
        unknown = set(task_weights) - set(tips)
        if unknown:
            raise UnknownNameError(sorted(unknown)[0], tips, "tip")
        weights = [task_weight_vector(task_weights.get(t)) for t in tips]
    else:
        weights = [task_weight_vector(task_weights) for _ in tips]
    scale = joint_scale_vector(joint_weights, tree.joint_names, frozen)
    # joints that no tip depends on never move: freezing them keeps the problem small and q0 intact
    used = np.zeros(tree.nq, dtype=bool)
    for m in models:
        cols = m.ints[:, 2]
        used[cols[cols >= 0]] = True
    scale = np.where(used, scale, 0.0)
    return solve_default(models, [targets[t] for t in tips], tree.joint_names, tree.lower, tree.upper, q0,
                         weights, scale, tol_pos=tol_pos, tol_rot=tol_rot, max_iter=max_iter, seed=seed,
                         **_attempt(int(used.sum())))
