"""KDL 1.5's inverse position solvers for a chain, reproduced step by step, so the seed's experiments rerun.

Three solvers, each a line-by-line reading of Orocos KDL 1.5 (the version
Debian ships as ``liborocos-kdl1.5``, checked against its PyKDL in
``tests/test_ik_kdl.py``):

- :func:`kdl_nr` is ``ChainIkSolverPos_NR``: Newton-Raphson on KDL's pose
  error ``diff(fk(q), target)``; each iteration solves the velocity problem
  (:func:`icubkin.ik.velocity.solve_velocity`, ``"pinv"`` by default, i.e.
  ``ChainIkSolverVel_pinv``), *adds the step*, and then stops if the error it
  was computed from was below ``eps``.
- :func:`kdl_nr_jl` is ``ChainIkSolverPos_NR_JL``: the same iteration but
  the convergence test comes *before* the step, and after ``q += delta_q``
  every joint is clamped into ``[lower, upper]`` (``q_j = lower_j`` when
  below, then ``q_j = upper_j`` when above). Nothing else happens at a limit:
  no reflection, no projection of the step, so a joint pushed on its limit
  stays there and the iteration may stall until ``maxiter``.
- :func:`kdl_lma` is ``ChainIkSolverPos_LMA``: Levenberg-Marquardt on the
  weighted error ``L * diff(fk(q), target)`` with the weighted Jacobian
  ``L * J`` (KDL computes the Jacobian of the tip in the base frame with the
  tip as reference point, the same as :meth:`Chain.jacobian`), the damped
  step ``V diag(s / (s^2 + lambda)) U^T e`` (thin SVD; lambda starts at 10,
  grows by ``v = 2, 4, 8, ...`` on a rejected step and shrinks by
  ``max(1/3, 1 - (2 rho - 1)^3)`` on an accepted one, rho the gain ratio).

Conventions: ``target`` is the 4x4 pose [m] of the chain's tip in the
chain's base frame, ``(4, 4)`` or batched ``(..., 4, 4)`` (a batch loops in
Python: these solvers are for faithfulness, not speed); ``q0`` is ``(n,)``
or ``(..., n)`` [rad]. The pose error is KDL's ``diff(F1, F2)``
(:func:`kdl_diff`): translation difference [m] and the rotation vector
[rad] of ``R1^T R2`` rotated into the base frame, with KDL's own
``Rotation::GetRot`` (an angle below about 5e-7 rad reads as exactly zero,
a rotation by about pi has its axis taken from the symmetric part).
Convergence in the NR solvers is KDL's ``Equal(twist, Twist::Zero(), eps)``:
every one of the six components strictly below ``eps`` in magnitude.

Each solver returns an :class:`icubkin.ik.result.IKResult`; ``pos_error``
and ``rot_error`` are measured on the returned ``q``
(:func:`icubkin.ik.result.pose_errors`), ``success`` is KDL's own verdict
(``E_NOERROR``; for NR also ``E_DEGRADED`` after convergence) and, for
NR_JL, ``q`` within the limits. With ``return_code=True`` the KDL return
code comes too (:data:`E_NOERROR` etc., the values of KDL 1.5).

Where KDL would produce NaN (its wdls velocity solver divides 0 by 0 on a
singular weighted Jacobian with lambda = 0), the velocity solver here
returns the minimum-norm step instead (see :mod:`icubkin.ik.velocity`); ``q``
is always finite, and a step that overflows stops the solver with reason
``DIVERGED``.

Default velocity solver: ``dict(method="pinv", eps=1e-5)`` (KDL's
``ChainIkSolverVel_pinv(chain)``). The seed's experiment (report section
6.2) is ``kdl_nr_jl(arm, target, q0, velocity=dict(method="wdls", lam=0.2,
joint_weights=[0, 0, 0, 1, 1, 1, 1, 1, 1, 1]))``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .. import options, spatial
from ..errors import ArgumentTypeError, ModelError, NonFiniteError, ShapeError, UnknownNameError
from .kdl_diff import KDL_EPSILON, diff_rows, kdl_diff, kdl_rot
from .result import IKReason, IKResult, pose_errors
from .velocity import solve_velocity
from .views import chain_view

__all__ = [
    "kdl_nr",
    "kdl_nr_jl",
    "kdl_lma",
    "kdl_diff",
    "kdl_rot",
    "E_DEGRADED",
    "E_NOERROR",
    "E_MAX_ITERATIONS_EXCEEDED",
    "E_IKSOLVER_FAILED",
    "E_GRADIENT_JOINTS_TOO_SMALL",
    "E_INCREMENT_JOINTS_TOO_SMALL",
    "KDL_EPSILON",
    "LMA_DEFAULT_WEIGHTS",
]

# KDL 1.5's return codes (SolverI and the solvers' own).
E_DEGRADED = 1  #: NR: converged (or not) with a singular velocity solve on the way
E_NOERROR = 0
E_MAX_ITERATIONS_EXCEEDED = -5
E_IKSOLVER_FAILED = -100  #: NR / NR_JL: the velocity solver failed (never happens here)
E_GRADIENT_JOINTS_TOO_SMALL = -100  #: LMA
E_INCREMENT_JOINTS_TOO_SMALL = -101  #: LMA
#: KDL's ``ChainIkSolverPos_LMA(chain)`` default: L = (1, 1, 1, 0.01, 0.01, 0.01)
LMA_DEFAULT_WEIGHTS = (1.0, 1.0, 1.0, 0.01, 0.01, 0.01)
_DIVERGED = -1000  # ours: a non-finite q (KDL would carry NaN on)


# --- input handling ------------------------------------------------------------------------------
def _inputs(chain, target, q0):
    chain = chain_view(chain)
    T = spatial.check_frame(target, "target")
    batch = T.shape[:-2]
    n = chain.nq
    q = options.real_array(q0, "q0")
    if q.ndim == 0 or q.shape[-1] != n:
        raise ShapeError(f"q0 must have shape (..., {n}) for this chain's {n} joints, got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise NonFiniteError("q0 holds NaN or infinity")
    try:
        q = np.broadcast_to(q, batch + (n,))
    except ValueError:
        raise ShapeError(f"q0 {q.shape} does not broadcast against the targets' batch {batch}") from None
    return chain, T.reshape(-1, 4, 4), q.reshape(-1, n), batch


def _positive(x, what: str) -> float:
    return options.positive(x, what)


def _maxiter(x) -> int:
    return options.count(x, "maxiter", maximum=options.MAX_ITER)


#: the options of :func:`icubkin.ik.velocity.solve_velocity` a position solver may pass on
_VELOCITY_OPTIONS = {
    "lam",
    "joint_weights",
    "task_weights",
    "method",
    "q_preferred",
    "null_weights",
    "null_gain",
    "eps",
}


def _velocity(velocity) -> dict:
    opts = {"method": "pinv", "eps": 1e-5}
    if velocity is not None and not isinstance(velocity, Mapping):
        raise ArgumentTypeError(f"velocity must be a dict of the velocity solver's options, got {velocity!r}")
    if velocity:
        opts.update(dict(velocity))
    for bad in ("q", "return_info"):
        if bad in opts:
            raise ModelError(f"velocity options must not set {bad!r} (the position solver does)")
    unknown = sorted(map(str, set(opts) - _VELOCITY_OPTIONS))
    if unknown:
        raise UnknownNameError(unknown[0], sorted(_VELOCITY_OPTIONS), "velocity option")
    return opts


def _check_velocity(chain, opts) -> None:
    """Validate the velocity options once, up front (they raise here, not mid-iteration)."""
    n = chain.nq
    solve_velocity(np.zeros((6, n)), np.zeros(6), q=np.zeros(n), **opts)


def _converged(dt, eps: tuple[float, float]) -> bool:
    """KDL's ``Equal(delta_twist, Twist::Zero(), eps)``: every component in (-eps, eps).

    ``eps = (linear, angular)``: KDL has one ``eps`` for both, which equal values reproduce.
    """
    ep, er = eps
    return -ep < dt[0] < ep and -ep < dt[1] < ep and -ep < dt[2] < ep and all(-er < c < er for c in dt[3:6])


def _eps_pair(eps) -> tuple[float, float]:
    if isinstance(eps, tuple):
        if len(eps) != 2:
            raise ModelError(f"eps must be a number or (linear, angular), got {eps!r}")
        return _positive(eps[0], "eps (linear)"), _positive(eps[1], "eps (angular)")
    e = _positive(eps, "eps")
    return e, e


def _result(chain, targets, qs, codes, iters, success, reasons, batch, return_code):
    qs = np.asarray(qs, dtype=np.float64).reshape(len(targets), chain.nq)
    if len(targets):
        pos, rot = pose_errors(chain.fk(qs), targets)
    else:
        pos = rot = np.zeros(0)
    # plain strings: np.ravel would turn IKReason members into 'IKReason.X' strings
    res = IKResult.build(qs, success, pos, rot, iters, [IKReason(r).value for r in reasons], batch)
    if return_code:
        codes = np.asarray(codes, dtype=np.int64).reshape(batch)
        return res, (int(codes) if batch == () else codes)
    return res


# --- ChainIkSolverPos_NR -----------------------------------------------------------------------------
def _nr_one(chain, target, q0, maxiter, eps, opts):
    q = q0.copy()
    tgt = target.tolist()
    degraded = False
    for numiter in range(1, maxiter + 1):
        J, T = chain.jacobian(q, with_pose=True)
        dt = diff_rows(T.tolist(), tgt)
        dq, info = solve_velocity(J, dt, q=q, return_info=True, **opts)
        # KDL: ikvelstatus > E_NOERROR (E_CONVERGE_PINV_SINGULAR) -> degraded; pinv_nso always returns E_NOERROR
        degraded = bool(info.singular) and not (opts.get("method") == "pinv" and opts.get("q_preferred") is not None)
        q_new = q + dq
        if not np.all(np.isfinite(q_new)):
            return q, _DIVERGED, numiter, False
        q = q_new
        if _converged(dt, eps):
            return q, (E_DEGRADED if degraded else E_NOERROR), numiter, True
    return q, (E_DEGRADED if degraded else E_MAX_ITERATIONS_EXCEEDED), maxiter, False


def kdl_nr(
    chain,
    target,
    q0,
    *,
    maxiter: int = 100,
    eps: float | tuple[float, float] = 1e-6,
    velocity=None,
    return_code: bool = False,
):
    """KDL 1.5's ``ChainIkSolverPos_NR::CartToJnt``: Newton-Raphson without joint limits.

    Each iteration (``numiter = 1 .. maxiter``): ``dt = diff(fk(q), target)``;
    ``dq`` = the velocity solver's answer for ``dt`` at ``q``; ``q += dq``;
    stop when ``dt`` (the error *before* this step) has every component
    below ``eps``. KDL returns ``E_NOERROR``, or ``E_DEGRADED`` when the last
    velocity solve was singular (``E_CONVERGE_PINV_SINGULAR``), or at the
    iteration limit ``E_MAX_ITERATIONS_EXCEEDED`` (``E_DEGRADED`` if the last
    solve was singular).

    Args:
        chain: an :class:`icubkin.Chain` with n joints, or its compiled model.
        target: (..., 4, 4) tip pose in the chain's base frame [m].
        q0: (n,) or (..., n) initial configuration [rad].
        maxiter: KDL's ``maxiter`` (100).
        eps: KDL's ``eps`` on each twist component [m, rad] (1e-6), or a pair (linear [m], angular [rad]).
        velocity: options of :func:`icubkin.ik.velocity.solve_velocity`
            (default ``dict(method="pinv", eps=1e-5)``, KDL's pinv solver).
        return_code: also return KDL's return code(s).

    Returns:
        :class:`IKResult` (``iterations`` = KDL's ``numiter``, the velocity
        solves done), or ``(IKResult, code)``.
    """
    chain, targets, Q0, batch = _inputs(chain, target, q0)
    maxiter, eps, opts = _maxiter(maxiter), _eps_pair(eps), _velocity(velocity)
    _check_velocity(chain, opts)
    qs, codes, iters, success, reasons = [], [], [], [], []
    for T, q0_ in zip(targets, Q0):
        q, code, it, conv = _nr_one(chain, T, q0_, maxiter, eps, opts)
        qs.append(q)
        codes.append(code)
        iters.append(it)
        success.append(conv)
        reasons.append(
            IKReason.CONVERGED if conv else IKReason.DIVERGED if code == _DIVERGED else IKReason.MAX_ITERATIONS
        )
    return _result(chain, targets, qs, codes, iters, success, reasons, batch, return_code)


# --- ChainIkSolverPos_NR_JL --------------------------------------------------------------------------
def _limits(chain, lower, upper):
    n = chain.nq
    lo = np.array(chain.lower if lower is None else lower, dtype=np.float64)
    up = np.array(chain.upper if upper is None else upper, dtype=np.float64)
    if lo.shape != (n,) or up.shape != (n,):
        raise ShapeError(f"lower and upper must have shape ({n},), got {lo.shape} and {up.shape}")
    if np.any(np.isnan(lo)) or np.any(np.isnan(up)):
        raise NonFiniteError("joint limits hold NaN")
    if np.any(lo > up):
        raise ModelError(f"a lower limit is above its upper limit: {lo.tolist()} > {up.tolist()}")
    return lo, up


def _nr_jl_one(chain, target, q0, lo, up, maxiter, eps, opts):
    q = q0.copy()
    tgt = target.tolist()
    i = 0
    converged = False
    while i < maxiter:
        J, T = chain.jacobian(q, with_pose=True)
        dt = diff_rows(T.tolist(), tgt)
        if _converged(dt, eps):
            converged = True
            break
        dq = solve_velocity(J, dt, q=q, **opts)
        q_new = q + dq  # KDL: Add(q_out, delta_q, q_out)
        if not np.all(np.isfinite(q_new)):
            return q, _DIVERGED, i + 1, False
        q_new = np.where(q_new < lo, lo, q_new)  # KDL: if (q_out(j) < q_min(j)) q_out(j) = q_min(j)
        q = np.where(q_new > up, up, q_new)  # KDL: if (q_out(j) > q_max(j)) q_out(j) = q_max(j)
        i += 1
    return q, (E_NOERROR if converged else E_MAX_ITERATIONS_EXCEEDED), i, converged


def kdl_nr_jl(
    chain,
    target,
    q0,
    *,
    lower=None,
    upper=None,
    maxiter: int = 100,
    eps: float | tuple[float, float] = 1e-6,
    velocity=None,
    return_code: bool = False,
):
    """KDL 1.5's ``ChainIkSolverPos_NR_JL::CartToJnt``: Newton-Raphson with clamping to joint limits.

    ``for i in 0 .. maxiter-1``: ``dt = diff(fk(q), target)``; break if every
    component of ``dt`` is below ``eps``; ``q += dq`` (the velocity solver's
    answer); clamp each joint: ``q_j = lower_j`` if below, then
    ``q_j = upper_j`` if above. Returns ``E_NOERROR`` when it broke out,
    ``E_MAX_ITERATIONS_EXCEEDED`` when ``i == maxiter`` (even if the last step
    landed on the target: KDL tests before stepping). ``q0`` is not clamped:
    a ``q0`` outside the limits that already meets the target comes back
    unchanged with ``E_NOERROR`` (``success`` is then False, ``reason``
    converged, since ``q`` is outside the limits).

    Args:
        chain: an :class:`icubkin.Chain` with n joints, or its compiled model.
        target: (..., 4, 4) tip pose in the chain's base frame [m].
        q0: (n,) or (..., n) initial configuration [rad].
        lower, upper: (n,) limits [rad]; default the chain's own. (KDL's
            constructor without limits uses ``numeric_limits<double>::min()``,
            the smallest *positive* double, as lower limit, which clamps
            every negative angle to about 0; pass ``lower=np.full(n,
            2.2250738585072014e-308), upper=np.full(n, np.inf)`` to reproduce
            that.)
        maxiter, eps: KDL's (100, 1e-6 on each twist component [m, rad]); ``eps`` may be a pair
            (linear [m], angular [rad]).
        velocity: options of :func:`icubkin.ik.velocity.solve_velocity`
            (default ``dict(method="pinv", eps=1e-5)``).
        return_code: also return KDL's return code(s).

    Returns:
        :class:`IKResult` (``iterations`` = steps taken, KDL's ``i``), or
        ``(IKResult, code)``.
    """
    chain, targets, Q0, batch = _inputs(chain, target, q0)
    lo, up = _limits(chain, lower, upper)
    maxiter, eps, opts = _maxiter(maxiter), _eps_pair(eps), _velocity(velocity)
    _check_velocity(chain, opts)
    qs, codes, iters, success, reasons = [], [], [], [], []
    for T, q0_ in zip(targets, Q0):
        q, code, it, conv = _nr_jl_one(chain, T, q0_, lo, up, maxiter, eps, opts)
        qs.append(q)
        codes.append(code)
        iters.append(it)
        success.append(conv and bool(np.all((q >= lo) & (q <= up))))
        reasons.append(
            IKReason.CONVERGED if conv else IKReason.DIVERGED if code == _DIVERGED else IKReason.MAX_ITERATIONS
        )
    return _result(chain, targets, qs, codes, iters, success, reasons, batch, return_code)


# --- ChainIkSolverPos_LMA ----------------------------------------------------------------------------
def _lma_one(chain, target, q0, L, eps, maxiter, eps_joints):
    tgt = target.tolist()
    q = q0.copy()
    T = chain.fk(q)
    dp = L * np.array(diff_rows(T.tolist(), tgt))
    dp_norm = float(np.linalg.norm(dp))
    if dp_norm < eps:
        return q, E_NOERROR, 0, True
    J = chain.jacobian(q)
    jac = L[:, None] * J
    lam = 10.0  # tau
    v = 2.0
    for i in range(maxiter):
        U, s, Vt = np.linalg.svd(jac, full_matrices=False)  # Eigen::JacobiSVD, thin U and V
        f = s / (s * s + lam)
        diffq = Vt.T @ (f * (U.T @ dp))
        grad = jac.T @ dp
        if float(np.max(np.abs(diffq), initial=0.0)) < eps_joints:
            return q, E_INCREMENT_JOINTS_TOO_SMALL, i + 1, False
        if float(grad @ grad) < eps_joints * eps_joints:
            return q, E_GRADIENT_JOINTS_TOO_SMALL, i + 1, False
        q_new = q + diffq
        if not np.all(np.isfinite(q_new)):
            return q, _DIVERGED, i + 1, False
        T = chain.fk(q_new)
        dp_new = L * np.array(diff_rows(T.tolist(), tgt))
        dp_new_norm = float(np.linalg.norm(dp_new))
        num = dp_norm * dp_norm - dp_new_norm * dp_new_norm
        den = float(diffq @ (lam * diffq + grad))
        with np.errstate(divide="ignore", invalid="ignore"):
            rho = float(np.float64(num) / np.float64(den))
        if rho > 0:
            q, dp, dp_norm = q_new, dp_new, dp_new_norm
            if dp_norm < eps:
                return q, E_NOERROR, i + 1, True
            jac = L[:, None] * chain.jacobian(q_new)
            t = 2 * rho - 1
            lam = lam * max(1 / 3.0, 1 - t * t * t)
            v = 2.0
        else:
            lam = lam * v
            v = 2 * v
    return q, E_MAX_ITERATIONS_EXCEEDED, maxiter, False


def kdl_lma(
    chain,
    target,
    q0,
    *,
    eps: float = 1e-5,
    maxiter: int = 500,
    eps_joints: float = 1e-15,
    weights=LMA_DEFAULT_WEIGHTS,
    return_code: bool = False,
):
    """KDL 1.5's ``ChainIkSolverPos_LMA::CartToJnt``: Levenberg-Marquardt on a weighted pose error.

    ``e = L * diff(fk(q), target)`` (6,), ``Jl = L * J`` (rows scaled). If
    ``|e| < eps`` at ``q0``: done (0 iterations). Else ``lambda = 10, v = 2``
    and per iteration: thin SVD ``Jl = U S V^T``; ``dq = V S/(S^2+lambda)
    U^T e``; ``grad = Jl^T e``; stop with ``E_INCREMENT_JOINTS_TOO_SMALL``
    if ``max|dq| < eps_joints``, with ``E_GRADIENT_JOINTS_TOO_SMALL`` if
    ``|grad|^2 < eps_joints^2``; gain ratio ``rho = (|e|^2 - |e_new|^2) /
    (dq . (lambda dq + grad))``; if ``rho > 0`` accept (stop with
    ``E_NOERROR`` if ``|e_new| < eps``), recompute ``Jl`` and ``lambda *=
    max(1/3, 1 - (2 rho - 1)^3)``, ``v = 2``; else ``lambda *= v``, ``v *= 2``.

    Args:
        chain: an :class:`icubkin.Chain` with n joints, or its compiled model.
        target: (..., 4, 4) tip pose in the chain's base frame [m].
        q0: (n,) or (..., n) initial configuration [rad].
        eps: tolerance on the weighted error norm (KDL's 1e-5). With the
            default weights this allows 1e-5 m in position but 1e-3 rad in
            orientation.
        maxiter: KDL's 500.
        eps_joints: KDL's 1e-15.
        weights: KDL's ``L`` (6,): (vx, vy, vz, wx, wy, wz) weights, default
            KDL's own ``(1, 1, 1, 0.01, 0.01, 0.01)`` (the constructor
            without ``L``).
        return_code: also return KDL's return code(s).

    Returns:
        :class:`IKResult` (``iterations`` = loop passes done, KDL's
        ``lastNrOfIter + 1`` when it stops inside the loop, 0 when ``q0``
        already meets the target, ``maxiter`` at the limit), or
        ``(IKResult, code)``. ``STALLED`` for KDL's two "too small" codes.
    """
    chain, targets, Q0, batch = _inputs(chain, target, q0)
    L = np.asarray(weights, dtype=np.float64)
    if L.shape != (6,):
        raise ShapeError(f"weights must have shape (6,), got {L.shape}")
    if not np.all(np.isfinite(L)):
        raise NonFiniteError("weights hold NaN or infinity")
    if np.any(L < 0):
        raise ModelError(f"weights must be non-negative, got {L.tolist()}")
    eps, maxiter = _positive(eps, "eps"), _maxiter(maxiter)
    eps_joints = float(eps_joints)
    if not np.isfinite(eps_joints) or eps_joints < 0:
        raise ModelError(f"eps_joints must be a non-negative number, got {eps_joints!r}")
    qs, codes, iters, success, reasons = [], [], [], [], []
    for T, q0_ in zip(targets, Q0):
        q, code, it, conv = _lma_one(chain, T, q0_, L, eps, maxiter, eps_joints)
        qs.append(q)
        codes.append(code)
        iters.append(it)
        success.append(conv)
        reasons.append(
            IKReason.CONVERGED
            if conv
            else IKReason.MAX_ITERATIONS
            if code == E_MAX_ITERATIONS_EXCEEDED
            else IKReason.DIVERGED
            if code == _DIVERGED
            else IKReason.STALLED
        )
    return _result(chain, targets, qs, codes, iters, success, reasons, batch, return_code)
