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

Where it runs: every method, one configuration or a batch, is one compiled call
(:mod:`icubkin.kernels.velocity`; :func:`ik_velocity` computes the Jacobian in the
same call). The weighted Jacobian is factored ``P Jw = L Q1^T`` (rows sorted, LQ);
where every singular value is certified above the thresholds the formulas treat apart
(eps, the zero rule) the answer is ``Q1 L^-1 P c`` (pinv, wdls) or a damped QR (dls),
which equal the SVD formulas (:mod:`icubkin.kernels._reduced`); otherwise a Jacobi
SVD of ``L^T`` applies ``f`` (:mod:`icubkin.kernels._svd` says why by hand). numpy's
SVD version of this module is kept as the tests' oracle
(:func:`icubkin.kernels.reference.solve_velocity`); the answers agree to rounding.
The call from Python is kept thin: C-contiguous float64 vectors (``q`` (n,), ``twist``
(6,), and diagonal weights, ``q_preferred``, ``null_weights`` when given) with float
options go straight to the kernel, which checks finiteness and ranges itself; any
other input, or a refusal, takes the general path, which validates everything first
and raises the same messages as before.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum

import numpy as np

from .. import options
from ..errors import ModelError, NonFiniteError, ShapeError
from ..kernels import velocity as kv
from ..kernels.threads import launch
from ..kinematics.direct import Direct
from ..kinematics.inputs import non_finite_error, shape_error
from ..model.compiled import Model
from ..options import real_array
from ._velocity_inputs import _EMPTY, _finite, _null_vector, _scalar, _weight, weight_matrix
from .views import as_model
from .weights import joint_weight_vector, task_weight_vector

__all__ = ["METHODS", "VelocityMethod", "VelocityInfo", "solve_velocity", "ik_velocity", "weight_matrix"]

METHODS = ("pinv", "wdls", "dls")


class VelocityMethod(str, Enum):
    """Inverse velocity kinematics methods (the module documents each formula)."""

    PINV = "pinv"  # KDL's ChainIkSolverVel_pinv (with q_preferred: pinv_nso)
    WDLS = "wdls"  # KDL 1.5's ChainIkSolverVel_wdls, exactly
    DLS = "dls"  # the seed's damped least squares, always damped


_CODE = {"pinv": kv.PINV, "wdls": kv.WDLS, "dls": kv.DLS}
_CODE.update({m: _CODE[m.value] for m in VelocityMethod})  # a str Enum member hashes by its name, not its value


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


def _method(method) -> int:
    try:
        return _CODE[method]
    except (KeyError, TypeError):
        return _CODE[options.choice(VelocityMethod, method, "velocity IK method")]


_F64 = np.dtype(np.float64)
_ND = np.ndarray
_C8 = (8,)
_SIX = (6,)
_one = Direct(kv.ik_velocity_one)
_vectors = Direct(kv.ik_velocity_vectors_one)
_solve_one = Direct(kv.solve_one)


def _owned(a: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """``a`` as a C-contiguous, writeable float64 array of ``shape`` (numba compiles read-only arrays apart)."""
    a = np.ascontiguousarray(np.broadcast_to(a, shape))
    return a if a.flags.writeable else a.copy()


def _rows(a: np.ndarray, batch: tuple[int, ...], width: int) -> np.ndarray:
    """``a`` (..., width) as the kernels' (B, width) rows, or (1, width) when it is one row for the whole batch."""
    if a.ndim == 1:
        return _owned(a, (1, width))
    return _owned(a, batch + (width,)).reshape(-1, width)


# --- the solver ---------------------------------------------------------------------------------
def _solve(
    path, q, J, twist, lam, joint_weights, task_weights, code, q_preferred, null_weights, null_gain, eps, return_info
):
    """The general path: validate, broadcast, call the kernel once; ``path`` (a model's path) or ``J`` is given."""
    if path is not None:
        names = path.joint_names
        n = path.nq
        q = real_array(q, "q")
        if q.ndim == 0 or q.shape[-1] != n:
            raise shape_error(q, names)
        if not np.all(np.isfinite(q)):
            raise non_finite_error(q, names)
        batch = q.shape[:-1]
    else:
        J = real_array(J, "J")
        if J.ndim < 2 or J.shape[-2] != 6:
            raise ShapeError(f"J must have shape (..., 6, n), got {J.shape}")
        n = J.shape[-1]
        _finite(J, "J")
        batch = J.shape[:-2]
    v = real_array(twist, "twist")
    if v.ndim < 1 or v.shape[-1] != 6:
        raise ShapeError(f"twist must have shape (..., 6), got {v.shape}")
    _finite(v, "twist")
    try:
        batch = np.broadcast_shapes(batch, v.shape[:-1])
    except ValueError:
        what = f"q {q.shape}" if path is not None else f"J {J.shape}"
        raise ShapeError(f"twist {v.shape} does not broadcast against {what}") from None
    lam = _scalar(lam, "lam")
    eps = _scalar(eps, "eps", positive=True)
    null_gain = _scalar(null_gain, "null_gain")
    wq, jm = _weight(joint_weights, n, "joint_weights")
    wx, tm = _weight(task_weights, 6, "task_weights")
    nso = q_preferred is not None
    if nso:
        if q is None:
            raise ShapeError("q_preferred needs q (the configuration the Jacobian was taken at)")
        q = _null_vector(q, n, "q")
        qp = _null_vector(q_preferred, n, "q_preferred")
        wn = np.ones(n) if null_weights is None else _null_vector(null_weights, n, "null_weights", nonneg=True)
        try:
            batch = np.broadcast_shapes(batch, q.shape[:-1], qp.shape[:-1], wn.shape[:-1])
        except ValueError:
            raise ShapeError("q, q_preferred and null_weights do not broadcast against J and twist") from None
    flags = kv.flags(code, jm, tm, nso, return_info)
    k = min(6, n)
    if n == 0:
        qdot, info = np.zeros(batch + (0,)), np.zeros(batch + (2,))
    elif batch == ():
        extra = np.concatenate([wq, wx] + ([qp, wn] if nso else []) + [np.empty(k + 2 if return_info else 0)])
        qdot = np.empty(n)
        if path is not None:
            status = kv.ik_velocity_one(
                path.kernel_ints,
                path.kernel_geo,
                _owned(q, (n,)),
                _owned(v, _SIX),
                extra,
                flags,
                lam,
                eps,
                null_gain,
                qdot,
            )
        else:
            qq = _owned(q, (n,)) if nso else _EMPTY
            status = kv.solve_one(_owned(J, (6, n)), _owned(v, _SIX), qq, extra, flags, lam, eps, null_gain, qdot)
        info = extra[extra.shape[0] - (k + 2) :]
    else:
        B = math.prod(batch)
        qd = np.empty((B, n))
        infos = np.empty((B if return_info else 0, k + 2))
        V = _rows(v, batch, 6)
        QP = _rows(qp, batch, n) if nso else np.zeros((1, n))
        WN = _rows(wn, batch, n) if nso else np.zeros((1, n))
        if path is not None:
            Q = _owned(q, batch + (n,)).reshape(B, n)
            args = (Q, V, wq, wx, QP, WN, flags, lam, eps, null_gain, qd, infos)
            status = launch(kv.ik_velocity_batch, path.kernel_ints, path.kernel_geo, *args)
        else:
            Js = _owned(J, batch + (6, n)).reshape(B, 6, n)
            Q = _rows(q, batch, n) if nso else np.zeros((1, n))
            status = launch(kv.solve_batch, Js, V, wq, wx, Q, QP, WN, flags, lam, eps, null_gain, qd, infos)
        qdot = qd.reshape(batch + (n,))
        info = infos.reshape(batch + (k + 2,)) if return_info else infos
    if n and status != kv.OK:
        raise _error(status, q, path)
    if not return_info:
        return qdot
    s = info[..., :k]
    nz = np.count_nonzero(s < eps, axis=-1) + max(n - 6, 0)
    singular = (nz > n - 6) if n >= 6 else np.zeros(batch, bool)
    return qdot, VelocityInfo(
        s, np.asarray(info[..., k], float), np.asarray(info[..., k + 1], float), np.asarray(nz), singular
    )


def _error(status: int, q, path) -> Exception:
    """The exception for a kernel's code, after validation passed (only the overflows are left)."""
    if status == kv.OVERFLOW_JW:  # finite inputs, but weights so large that the product overflows
        return NonFiniteError(
            "the weighted Jacobian Wx J Wq overflows float64: the joint or task weights are too large "
            "(weights are relative: scale them down)"
        )
    if status == kv.OVERFLOW_NULL:
        return NonFiniteError("the null-space cost overflows float64: q is too far from q_preferred (or null_weights)")
    if status == kv.OVERFLOW_QDOT:  # finite inputs, but so large that the answer overflows: never return NaN
        return NonFiniteError(
            "the joint velocities overflow float64 (a huge twist, q far from q_preferred, or huge weights): "
            "scale the inputs down"
        )
    if status == kv.BAD_Q and path is not None:
        return non_finite_error(real_array(q), path.joint_names)
    return NonFiniteError(f"the velocity IK kernel refused its input (code {status})")  # validated: not expected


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
    try:
        code = _CODE[method]
    except (KeyError, TypeError):
        raise ModelError(f"unknown velocity IK method {method!r}; expected one of {', '.join(METHODS)}") from None
    if (
        J.__class__ is np.ndarray
        and twist.__class__ is np.ndarray
        and J.dtype is _F64
        and J.ndim == 2
        and J.shape[0] == 6
        and J.flags.c_contiguous
        and twist.dtype is _F64
        and twist.shape == _SIX
        and twist.strides == _C8
        and joint_weights is None
        and task_weights is None
        and q_preferred is None
        and not return_info
        and lam.__class__ is float
        and 0.0 <= lam < math.inf
        and eps.__class__ is float
        and 0.0 < eps < math.inf
        and J.shape[1] > 0
    ):  # a control loop's call: the kernel checks finiteness; any refusal goes to the general path for its message
        qdot = np.empty(J.shape[1])
        entry = _solve_one.entry or _solve_one
        if entry(J, twist, _EMPTY, _EMPTY, code, lam, eps, 1.0, qdot) == kv.OK:
            return qdot
    return _solve(
        None,
        q,
        J,
        twist,
        lam,
        joint_weights,
        task_weights,
        code,
        q_preferred,
        null_weights,
        null_gain,
        eps,
        return_info,
    )


def ik_velocity(
    model,
    q,
    twist,
    *,
    lam: float = 0.0,
    joint_weights=None,
    task_weights=None,
    method: VelocityMethod | str = VelocityMethod.WDLS,
    tip: str | None = None,
    q_preferred=None,
    null_weights=None,
    null_gain: float = 1.0,
    eps: float = 1e-5,
    return_info: bool = False,
):
    """Joint velocities (..., nq) [rad/s] that give ``tip`` the twist (..., 6) at ``q`` (..., nq).

    The twist (vx, vy, vz, wx, wy, wz) [m/s, rad/s] is in the model's base frame with the tip as
    reference point (the rows of :func:`icubkin.kinematics.jacobian`); ``tip`` defaults to a chain's
    tip. KDL's ``ChainIkSolverVel_*::CartToJnt(q, v, qdot)``: the Jacobian is taken at ``q`` and
    solved as :func:`solve_velocity` documents (methods and options), in one compiled call.
    ``joint_weights`` may be ``{joint name: w}`` (see :mod:`icubkin.ik.weights`).
    """
    try:
        path, ki, kg, vector, ones = model.cache["velocity"][tip]
    except (AttributeError, KeyError, TypeError):
        path, ki, kg, vector, ones = _path(model, tip)
    try:
        code = _CODE[method]
    except (KeyError, TypeError):
        code = _method(method)
    if (
        q.__class__ is _ND
        and twist.__class__ is _ND
        and q.dtype is _F64
        and twist.dtype is _F64
        and q.shape == vector
        and twist.shape == _SIX
        and q.strides == _C8
        and twist.strides == _C8
        and not return_info
        and lam.__class__ is float
        and eps.__class__ is float
    ):  # a control loop's call: the kernel checks finiteness and the options' ranges; a refusal goes to the
        # general path, which raises the message
        if joint_weights is None and task_weights is None and q_preferred is None:
            qdot = np.empty(vector)
            entry = _one.entry or _one  # the compiled entry point itself, past Direct.__call__ (0.1 us)
            if entry(ki, kg, q, twist, _EMPTY, code, lam, eps, 1.0, qdot) == kv.OK:
                return qdot
        elif null_gain.__class__ is float:  # weights or null-space vectors as plain float64 vectors (checks inlined)
            flags, wq, wx, qp, wn = code, _EMPTY, _EMPTY, _EMPTY, ones
            w = joint_weights
            plain = w is None or (w.__class__ is _ND and w.dtype is _F64 and w.shape == vector and w.strides == _C8)
            if w is not None:
                flags, wq = flags | kv.DIAGONAL << 2, w
            w = task_weights
            plain &= w is None or (w.__class__ is _ND and w.dtype is _F64 and w.shape == _SIX and w.strides == _C8)
            if w is not None:
                flags, wx = flags | kv.DIAGONAL << 4, w
            w = q_preferred
            plain &= w is None or (w.__class__ is _ND and w.dtype is _F64 and w.shape == vector and w.strides == _C8)
            if w is not None:
                flags, qp = flags | 1 << 6, w
                w = null_weights
                plain &= w is None or (
                    w.__class__ is _ND and w.dtype is _F64 and w.shape == vector and w.strides == _C8
                )
                if w is not None:
                    wn = w
            if plain:
                qdot = np.empty(vector)
                entry = _vectors.entry or _vectors
                if entry(ki, kg, q, twist, wq, wx, qp, wn, flags, lam, eps, null_gain, qdot) == kv.OK:
                    return qdot
    if isinstance(joint_weights, Mapping):
        joint_weights = joint_weight_vector(joint_weights, path.joint_names)
    if isinstance(task_weights, str):
        task_weights = task_weight_vector(task_weights)
    return _solve(
        path,
        q,
        None,
        twist,
        lam,
        joint_weights,
        task_weights,
        code,
        q_preferred,
        null_weights,
        null_gain,
        eps,
        return_info,
    )


def _path(model, tip) -> tuple[Model, np.ndarray, np.ndarray, tuple[int], np.ndarray]:
    """(path to ``tip``, its kernel arrays, q's shape, ones), cached on the model for :func:`ik_velocity`."""
    model = as_model(model)
    path = model.path(tip)  # raises for an unknown tip, or for None on a tree
    vector = (path.nq,) if path.nq else (-1,)  # nq = 0: the general path
    ones = np.ones(path.nq)  # the default null weights (read, never written)
    entry = (path, path.kernel_ints, path.kernel_geo, vector, ones)
    model.cache.setdefault("velocity", {})[tip] = entry
    return entry
