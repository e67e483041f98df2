"""Inverse velocity kinematics: joint velocities for a tip twist, KDL's three ways and the seed's DLS.

Frames and units: a *twist* is ``(vx, vy, vz, wx, wy, wz)`` [m/s, rad/s] of
the chain's tip, expressed in the chain's base frame with the tip as
reference point, the rows of :meth:`icubkin.Chain.jacobian`. ``J`` is
``(..., 6, n)``; joint velocities are ``(..., n)`` [rad/s, m/s for a
prismatic joint]. "Velocity" may equally be read as "small displacement":
the position solvers of :mod:`icubkin.ik.kdl` feed these functions the pose
error (KDL's ``diff``) and add the answer to ``q``.

Every method computes, with the SVD ``Jw = Wx J Wq = U S V^T`` of the
weighted Jacobian (``Wq`` joint space weight (n, n), ``Wx`` task space
weight (6, 6), both identity by default, exactly as KDL's
``ChainIkSolverVel_wdls`` builds it)::

    qdot = Wq V f(S) U^T Wx^T twist

and the methods differ only in ``f``, applied to every singular value ``s``
(``eps`` is KDL's threshold, 1e-5 by default):

``"pinv"``
    KDL's ``ChainIkSolverVel_pinv`` (truncated SVD): ``f(s) = 1/s`` if
    ``s >= eps``, else 0. KDL's pinv has no weights; with the default
    (identity) weights this is its formula exactly.
``"wdls"``
    KDL 1.5's ``ChainIkSolverVel_wdls::CartToJnt``, reproduced step by step:
    ``sigma_min`` is the sixth singular value (0 when ``n < 6``); when
    ``sigma_min < eps`` the damping is switched on with
    ``lambda_scaled = lam * sqrt(1 - (sigma_min/eps)^2)`` (else
    ``lambda_scaled = 0``), and then ``f(s) = s / (s^2 + lambda_scaled^2)``
    for the singular values ``s < eps`` only; every ``s >= eps`` gets
    ``1/s`` *undamped*, whatever ``lam``. So ``lam`` is KDL's ``setLambda``
    value: the damping enters **squared**. (For ``n < 6`` KDL 1.5 reads
    ``U.topLeftCorner(6, 6)`` of its 6 x n ``U``, out of bounds; here the
    formula is simply applied to the ``n`` singular values, ``sigma_min = 0``
    as in KDL, so every ``s < eps`` is damped by ``lam`` itself; not compared
    with KDL.) ``Wq``/``Wx`` are KDL's
    ``setWeightJS``/``setWeightTS`` matrices used as given (no square roots,
    no inverses): KDL's solution minimises ``qdot^T Wq^-2 qdot`` and
    ``(x - J qdot)^T Wx^2 (x - J qdot)``; a zero on ``Wq``'s diagonal freezes
    that joint, a zero on ``Wx``'s diagonal drops that twist component.
``"dls"``
    The seed's description (report section 4.1.1): every ``1/s`` replaced by
    a damped inverse, damping always on: ``f(s) = s / (s^2 + lam^2)`` for all
    ``s``. The seed writes ``s / (s^2 + lambda)``; here the user's ``lam`` is
    **squared** in that formula so that one number means the same thing in
    ``"wdls"`` and ``"dls"`` (KDL's ``setLambda`` value, a singular-value
    scale, [m/s per rad/s] like the singular values themselves), and so that
    the seed's remark "it works for lambda << sigma" compares like with like.
    Pass ``lam = sqrt(seed_lambda)`` to get the seed's formula with its own
    number.

Zero singular values (where KDL divides 0 by 0): a singular value at
rounding level, ``s <= max(6, n) * 2.2e-16 * s_max`` (numpy's rank
tolerance), is taken as exactly zero and its direction gets no motion,
``f(s) = 0``, in every method. That is the minimum-norm answer and the limit
``lam -> 0+`` of the damped formulas; KDL's wdls returns NaN there when
``lambda_scaled == 0`` (``lam = 0``, or zero weights with ``lam = 0``), or
amplifies rounding noise by ``1/s``. Elsewhere KDL's formulas are kept, even
where they are poor: with ``lam = 0`` a singular value just below ``eps`` is
inverted undamped by ``"wdls"`` (KDL does the same).

Null-space motion (KDL's ``ChainIkSolverVel_pinv_nso``): with ``q`` and
``q_preferred`` (KDL's ``opt_pos``), ``null_weights`` ``w`` (KDL's
``weights``, default ones) and ``null_gain`` ``alpha`` (KDL's ``alpha``;
KDL's default is 0.25, ours 1.0)::

    g = 1/2 sum_i w_i (q_i - qp_i)^2,   A = sum_i w_i^2 (q_i - qp_i)^2
    y = w * (q - qp) / A                       (only when A > 1e-9)
    qdot += -2 alpha g Wq (I - V_r V_r^T) y

where ``V_r`` are the right singular vectors whose singular value is kept
(``s >= eps``). With identity weights and ``method="pinv"`` this is KDL's
``pinv_nso`` exactly (KDL writes the projector as ``V S^+ U^T U S V^T``);
with other weights and methods the same projector of the weighted Jacobian
is used and ``Wq`` keeps frozen joints frozen.

Nothing here returns NaN: inputs are validated (shapes, finiteness, weights
non-negative, weight matrices symmetric positive semi-definite) and the
divisions are guarded.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import ModelError, NonFiniteError, ShapeError
from ..options import real_array

__all__ = ["METHODS", "VelocityInfo", "solve_velocity", "ik_velocity", "weight_matrix"]

METHODS = ("pinv", "wdls", "dls")
_NULL_A_MIN = 1e-9  # KDL's pinv_nso: no null-space term when A <= 1e-9


@dataclass(frozen=True)
class VelocityInfo:
    """What the velocity solver saw, KDL's diagnostics; every field has the batch shape.

    Attributes:
        singular_values: (..., min(6, n)) singular values of the weighted Jacobian, descending.
        sigma_min: (...) KDL's ``sigmaMin``: the sixth singular value, 0 when n < 6.
        lambda_scaled: (...) the damping actually used: KDL's ``lambda_scaled``
            for ``"wdls"``, ``lam`` for ``"dls"``, 0 for ``"pinv"``.
        nr_zero_sigmas: (...) KDL's ``nrZeroSigmas``: singular values below
            ``eps``, counting the ``n - 6`` structural zeros of a wide Jacobian.
        singular: (...) KDL's ``E_CONVERGE_PINV_SINGULAR`` condition,
            ``nr_zero_sigmas > n - 6`` (never true when n < 6: KDL computes
            ``n - 6`` in unsigned arithmetic).
    """

    singular_values: np.ndarray
    sigma_min: np.ndarray
    lambda_scaled: np.ndarray
    nr_zero_sigmas: np.ndarray
    singular: np.ndarray


# --- validation -------------------------------------------------------------------------------
def _finite(a: np.ndarray, what: str) -> np.ndarray:
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{what} holds NaN or infinity")
    return a


def _scalar(x, what: str, positive: bool = False) -> float:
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
        return np.diag(W)
    if W.shape != (size, size):
        raise ShapeError(f"{what} must have shape ({size},) or ({size}, {size}), got {W.shape}")
    _finite(W, what)
    scale = float(np.abs(W).max(initial=0.0))
    if np.abs(W - W.T).max(initial=0.0) > 1e-12 * max(scale, 1.0):
        raise ModelError(f"{what} must be symmetric")
    if scale > 0 and np.linalg.eigvalsh(W).min() < -1e-12 * scale:
        raise ModelError(f"{what} must be positive semi-definite (it has a negative eigenvalue)")
    return W


def _null_vector(v, n: int, what: str, nonneg: bool = False) -> np.ndarray:
    a = real_array(v, what)
    if a.ndim == 0 or a.shape[-1] != n:
        raise ShapeError(f"{what} must have shape (..., {n}), got {a.shape}")
    _finite(a, what)
    if nonneg and np.any(a < 0):
        raise ModelError(f"{what} must be non-negative")
    return a


# --- the solver ---------------------------------------------------------------------------------
def solve_velocity(
    J,
    twist,
    *,
    lam: float = 0.0,
    joint_weights=None,
    task_weights=None,
    method: str = "wdls",
    q=None,
    q_preferred=None,
    null_weights=None,
    null_gain: float = 1.0,
    eps: float = 1e-5,
    return_info: bool = False,
):
    """Joint velocities (..., n) for tip twists (..., 6), given the Jacobians (..., 6, n).

    Args:
        J: (..., 6, n) tip Jacobians, rows (vx, vy, vz, wx, wy, wz), in the
            base frame with the tip as reference point (:meth:`Chain.jacobian`).
        twist: (..., 6) desired tip twists [m/s, rad/s], same frame and
            reference point; broadcast against J's batch axes.
        lam: damping >= 0 (KDL's ``setLambda``; squared in the formulas, see
            the module docstring). Ignored by ``"pinv"``.
        joint_weights: ``Wq``: (n,) diagonal or (n, n) symmetric PSD matrix; identity by default.
        task_weights: ``Wx``: (6,) diagonal or (6, 6) symmetric PSD matrix; identity by default.
        method: ``"pinv"``, ``"wdls"`` (default) or ``"dls"``.
        q: (..., n) configuration [rad], needed only with ``q_preferred``.
        q_preferred: (n,) or (..., n) configuration the null-space motion pulls toward.
        null_weights: (n,) or (..., n) non-negative weights of the null-space cost (default ones).
        null_gain: KDL's ``alpha`` of ``pinv_nso`` (>= 0).
        eps: KDL's singular value threshold (> 0), default 1e-5 as in KDL.
        return_info: also return a :class:`VelocityInfo`.

    Returns:
        ``qdot`` (..., n), finite; or ``(qdot, info)`` with ``return_info``.

    Raises:
        ShapeError, NonFiniteError, ModelError (all ``ValueError``): bad
        shapes, NaN/inf inputs, negative or non-symmetric weights, unknown method.
    """
    if method not in METHODS:
        raise ModelError(f"unknown velocity IK method {method!r}; expected one of {', '.join(METHODS)}")
    J = real_array(J, "J")
    if J.ndim < 2 or J.shape[-2] != 6:
        raise ShapeError(f"J must have shape (..., 6, n), got {J.shape}")
    n = J.shape[-1]
    _finite(J, "J")
    v = real_array(twist, "twist")
    if v.ndim < 1 or v.shape[-1] != 6:
        raise ShapeError(f"twist must have shape (..., 6), got {v.shape}")
    _finite(v, "twist")
    try:
        batch = np.broadcast_shapes(J.shape[:-2], v.shape[:-1])
    except ValueError:
        raise ShapeError(f"twist {v.shape} does not broadcast against J {J.shape}") from None
    lam = _scalar(lam, "lam")
    eps = _scalar(eps, "eps", positive=True)
    null_gain = _scalar(null_gain, "null_gain")
    Wq = weight_matrix(joint_weights, n, "joint_weights")
    Wx = weight_matrix(task_weights, 6, "task_weights")
    if q_preferred is not None:
        if q is None:
            raise ShapeError("q_preferred needs q (the configuration the Jacobian was taken at)")
        q = _null_vector(q, n, "q")
        qp = _null_vector(q_preferred, n, "q_preferred")
        wn = np.ones(n) if null_weights is None else _null_vector(null_weights, n, "null_weights", nonneg=True)
        try:
            batch = np.broadcast_shapes(batch, q.shape[:-1], qp.shape[:-1], wn.shape[:-1])
        except ValueError:
            raise ShapeError("q, q_preferred and null_weights do not broadcast against J and twist") from None

    J = np.broadcast_to(J, batch + (6, n))
    v = np.broadcast_to(v, batch + (6,))
    if n == 0:
        qdot = np.zeros(batch + (0,))
        s = np.zeros(batch + (0,))
        sigma_min = np.zeros(batch)
        ls = np.zeros(batch)
        f = s
        Vt = np.zeros(batch + (0, 0))
    else:
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is caught just below
            Jw = Wx @ (J @ Wq)  # KDL: weight_ts * (jac * weight_js)
        if not np.all(np.isfinite(Jw)):  # finite inputs, but weights so large that the product overflows
            raise NonFiniteError(
                "the weighted Jacobian Wx J Wq overflows float64: the joint or task weights are too large "
                "(weights are relative: scale them down)"
            )
        U, s, Vt = np.linalg.svd(Jw, full_matrices=False)  # U (..., 6, k), s (..., k), Vt (..., k, n)
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused below
            b = np.einsum("...ji,...j->...i", Wx @ U, v)  # KDL: sum_j (weight_ts U)(j, i) v(j)
        zero = s <= (max(6, n) * np.finfo(np.float64).eps) * s[..., :1]  # rounding-level singular values
        sigma_min = s[..., 5] if n >= 6 else np.zeros(batch)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # lam**2 may overflow: then f = 0
            inv = np.where(zero, 0.0, 1.0 / np.where(zero, 1.0, s))
            if method == "pinv":
                ls = np.zeros(batch)
                f = np.where(s < eps, 0.0, inv)
            elif method == "wdls":
                ratio = sigma_min / eps
                ls = np.where(sigma_min < eps, np.sqrt(np.clip(1.0 - ratio * ratio, 0.0, None)) * lam, 0.0)
                l2 = (ls * ls)[..., None]
                den = s * s + l2
                damped = np.where(den > 0, s / np.where(den > 0, den, 1.0), 0.0)
                f = np.where(zero, 0.0, np.where(s < eps, damped, inv))
            else:  # dls
                ls = np.full(batch, lam)
                den = s * s + lam * lam
                f = np.where(zero | (den <= 0), 0.0, s / np.where(den > 0, den, 1.0))
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused below
            qdot = np.einsum("ij,...kj,...k->...i", Wq, Vt, f * b)  # KDL: (weight_js V) tmp
        if q_preferred is not None:
            qdot = qdot + _null_space_term(Vt, s, eps, Wq, q, qp, wn, null_gain, batch, n)
    if not np.all(np.isfinite(qdot)):  # finite inputs, but so large that the answer overflows: never return NaN
        raise NonFiniteError(
            "the joint velocities overflow float64 (a huge twist, q far from q_preferred, or huge weights): "
            "scale the inputs down"
        )
    if not return_info:
        return qdot
    nz = np.count_nonzero(s < eps, axis=-1) + max(n - 6, 0)
    info = VelocityInfo(
        s,
        np.asarray(sigma_min, float),
        np.asarray(ls, float),
        np.asarray(nz),
        (nz > n - 6) if n >= 6 else np.zeros(batch, bool),
    )
    return qdot, info


def _null_space_term(Vt, s, eps, Wq, q, qp, wn, alpha, batch, n):
    """KDL pinv_nso's ``-2 alpha g (I - V_r V_r^T) y``, premultiplied by ``Wq``."""
    d = np.broadcast_to(q - qp, batch + (n,))
    w = np.broadcast_to(wn, batch + (n,))
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow of the cost is refused just below
        g = 0.5 * np.sum(w * d * d, axis=-1)
        A = np.sum(w * w * d * d, axis=-1)
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(A))):
        raise NonFiniteError("the null-space cost overflows float64: q is too far from q_preferred (or null_weights)")
    active = A > _NULL_A_MIN
    y = w * d / np.where(active, A, 1.0)[..., None]
    keep = (s >= eps).astype(np.float64)  # KDL: Sinv(i) * S(i) = 1 where 1/S(i) is kept
    Py = np.einsum("...kj,...k,...kl,...l->...j", Vt, keep, Vt, y)
    step = (-2.0 * alpha * g)[..., None] * (y - Py)
    step = np.einsum("ij,...j->...i", Wq, step)
    return np.where(active[..., None], step, 0.0)


# the model-level entry point lives with the other IK entry points; this name is kept for existing callers
from .api import ik_velocity  # noqa: E402
