"""KDL 1.5's tree solvers reproduced: ``TreeIkSolverVel_wdls`` inside ``TreeIkSolverPos_NR_JL`` (seed 4.2).

The seed could not test tree IK (its "Future work"); Debian's PyKDL does not
expose these classes, so this is a line-by-line reading of KDL's sources,
checked in the tests against the chain solvers it reduces to.

Velocity (``TreeIkSolverVel_wdls::CartToJnt``): the tips' Jacobians and
twists are stacked (6 rows per tip) into ``J`` (6k, n) and ``t`` (6k,); with
``Wy J Wq = U S V^T`` the step is ``Wq V diag(S / (S^2 + lambda^2)) U^T Wy t``.
Unlike the chain's wdls, lambda is always applied (the seed's section 4.1.1
formula). KDL divides 0 by 0 when a singular value is exactly zero and
lambda = 0; here that direction gets no motion (the minimum-norm answer).
The solver returns ``|Wy t|``, the residual NR_JL compares with ``eps``.

Position (``TreeIkSolverPos_NR_JL::CartToJnt``): up to ``maxiter`` times:
FK of every tip, ``t = diff(fk, target)`` (KDL's own ``diff``), stop if the
weighted residual is below ``eps``, else ``q += dq`` and clamp every joint
into ``[lower, upper]``. KDL returns -3 after ``maxiter`` iterations.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .. import options, spatial
from ..errors import ModelError, ShapeError, UnknownNameError
from ..kinematics.inputs import as_float, non_finite_error
from .kdl import kdl_diff
from .result import IKReason, IKResult, pose_errors
from .views import tree_view

__all__ = ["tree_wdls_step", "kdl_tree_nr_jl"]


def _weights(w, size: int, what: str) -> np.ndarray:
    if w is None:
        return np.eye(size)
    W = as_float(w, what)
    if W.ndim == 1:
        W = np.diag(W)
    if W.shape != (size, size) or not np.all(np.isfinite(W)):
        raise ShapeError(f"{what} must be {size} values or a ({size}, {size}) matrix, got shape {W.shape}")
    return W


def tree_wdls_step(J: np.ndarray, t: np.ndarray, Wq: np.ndarray, Wy: np.ndarray, lam: float):
    """(dq (n,), residual |Wy t|) of ``TreeIkSolverVel_wdls`` for stacked J (6k, n) and t (6k,)."""
    U, s, Vt = np.linalg.svd(Wy @ J @ Wq, full_matrices=False)
    Wy_t = Wy @ t
    den = s * s + lam * lam
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(den > 0, s / np.where(den > 0, den, 1.0), 0.0)
    dq = Wq @ (Vt.T @ (f * (U.T @ Wy_t)))
    return dq, float(np.linalg.norm(Wy_t))


def kdl_tree_nr_jl(
    tree,
    targets: Mapping,
    q0=None,
    *,
    lower=None,
    upper=None,
    maxiter: int = 100,
    eps: float = 1e-6,
    lam: float = 0.0,
    joint_weights=None,
    task_weights=None,
) -> IKResult:
    """Several tips of ``tree`` on their targets with KDL's ``TreeIkSolverPos_NR_JL``.

    Args:
        targets: ``{tip segment: 4x4 pose in the tree's base frame [m]}`` (one pose each).
        q0: (nq,) start over all tree joints [rad]; None = zeros.
        lower, upper: (nq,) limits used for the clamping; the tree's own by default
            (pass ``-inf``/``inf`` arrays for none).
        maxiter, eps: KDL's; ``eps`` bounds ``|Wy t|``.
        lam: the velocity solver's lambda. joint_weights: ``Wq`` (nq,) or (nq, nq);
            task_weights: ``Wy`` (6k,) or (6k, 6k), tips in the order of ``targets``.

    Returns:
        :class:`IKResult` (unbatched); ``success`` is KDL's verdict (residual below eps).
    """
    tree = tree_view(tree)
    if not isinstance(targets, Mapping) or not targets:
        raise ModelError("targets must be a non-empty {tip segment name: 4x4 pose} mapping")
    tips = list(targets)
    for tip in tips:
        if tip not in tree.segment_names:
            raise UnknownNameError(tip, tree.segment_names, "tip")
    goals = [spatial.check_frame(targets[t], f"target of {t!r}", tol=1e-6) for t in tips]
    if any(g.shape != (4, 4) for g in goals):
        raise ShapeError("kdl_tree_nr_jl takes one 4x4 pose per tip")
    n = tree.nq
    q = np.zeros(n) if q0 is None else np.array(as_float(q0, "q0"), dtype=np.float64)
    if q.shape != (n,):
        raise ShapeError(f"q0 must have shape ({n},), got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise non_finite_error(q, tree.joint_names, "q0")
    lo = np.asarray(tree.lower if lower is None else lower, dtype=np.float64)
    up = np.asarray(tree.upper if upper is None else upper, dtype=np.float64)
    Wq = _weights(joint_weights, n, "joint_weights")
    Wy = _weights(task_weights, 6 * len(tips), "task_weights")
    maxiter = options.count(maxiter, "maxiter")
    eps = options.positive(eps, "eps")
    converged, k = False, 0
    while k < maxiter:
        k += 1
        J = np.concatenate([tree.jacobian(q, tip) for tip in tips])
        t = np.concatenate([kdl_diff(tree.fk(q, tip), g) for tip, g in zip(tips, goals)])
        dq, res = tree_wdls_step(J, t, Wq, Wy, lam)
        if res < eps:
            converged = True
            break
        q = q + dq
        if not np.all(np.isfinite(q)):
            break
        q = np.where(q < lo, lo, np.where(q > up, up, q))
    finite = bool(np.all(np.isfinite(q)))
    if not finite:
        q = np.nan_to_num(q)
    errs = [pose_errors(tree.fk(q, tip), g) for tip, g in zip(tips, goals)]
    reason = IKReason.CONVERGED if converged else (IKReason.MAX_ITERATIONS if finite else IKReason.DIVERGED)
    return IKResult.build(
        q[None],
        [converged],
        [max(e[0] for e in errs)],
        [max(e[1] for e in errs)],
        [k - 1 if converged else k],
        [reason],
        (),
    )
