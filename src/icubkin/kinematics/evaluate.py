"""Forward kinematics and Jacobians of a compiled model, for one configuration or a batch.

Every function takes ``q`` of shape ``(..., n)`` (``n = len(joint_names)``) and
returns arrays with the same leading axes. The one-configuration case takes a
short path (no reshaping) because its per-call overhead is what a control
loop pays.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..errors import ArgumentTypeError, DTypeError, ShapeError
from ..kernels.fk import fk_all as _fk_all
from ..kernels.fk import fk_all_batch as _fk_all_batch
from ..kernels.fk import fk_path as _fk_path
from ..kernels.fk import fk_path_batch as _fk_path_batch
from ..kernels.jacobian import jacobian_only as _jac_only
from ..kernels.jacobian import jacobian_path as _jac_path
from ..kernels.jacobian import jacobian_path_batch as _jac_path_batch
from ..kernels.threads import launch
from ..options import check_allocation
from .direct import Direct
from .inputs import as_batch, as_float, non_finite_error, shape_error

if TYPE_CHECKING:
    from ..model.compiled import Model


_F64 = np.dtype(np.float64)
# one-configuration kernels, called past numba's dispatch when q is a C-contiguous float64 vector
_fk_path_direct = Direct(_fk_path)
_fk_all_direct = Direct(_fk_all)
_jac_only_direct = Direct(_jac_only)
_jac_path_direct = Direct(_jac_path)


def fk_tip(model: Model, q, out: np.ndarray | None = None) -> np.ndarray:
    """Tip frame ``(..., 4, 4)`` of a serial path, in its base frame [m]; ``out`` the caller's answer array."""
    names = model.joint_names
    if out is not None and np.ndim(q) != 1:
        return _chunked(model, q, out, (4, 4), _fk_path_batch)
    a = q if q.__class__ is np.ndarray and q.dtype is _F64 else as_float(q)
    if a.ndim == 1:
        if a.shape[0] != model.nq:
            raise shape_error(a, names)
        out = np.empty((4, 4)) if out is None else _check_out(out, (4, 4), a)
        kernel = (_fk_path_direct.entry or _fk_path_direct) if a.strides[0] == 8 else _fk_path
        if not kernel(model.kernel_ints, model.kernel_geo, a, out):
            raise non_finite_error(a, names)
        return out
    _fits(_rows(a, names), (4, 4), model.nq, "fk")  # before as_batch, which may copy q
    Q, batch = as_batch(a, names)
    out = np.empty((Q.shape[0], 4, 4))
    if not launch(_fk_path_batch, model.kernel_ints, model.kernel_geo, Q, out):
        raise non_finite_error(Q, names)
    return out.reshape(batch + (4, 4))


def fk_all(model: Model, q, out: np.ndarray | None = None) -> np.ndarray:
    """Every segment's tip frame ``(..., m, 4, 4)`` in the base frame [m], ``model.segment_names`` order."""
    names = model.joint_names
    m = model.kernel_ints.shape[0]
    if out is not None and np.ndim(q) != 1:
        return _chunked(model, q, out, (m, 4, 4), _fk_all_batch)
    a = q if q.__class__ is np.ndarray and q.dtype is _F64 else as_float(q)
    if a.ndim == 1 and a.shape[0] == model.nq:
        out = np.empty((m, 4, 4)) if out is None else _check_out(out, (m, 4, 4), a)
        kernel = (_fk_all_direct.entry or _fk_all_direct) if a.strides[0] == 8 else _fk_all
        if not kernel(model.kernel_ints, model.kernel_geo, a, out):
            raise non_finite_error(a, names)
        return out
    _fits(_rows(a, names), (m, 4, 4), model.nq, "fk_all")
    Q, batch = as_batch(a, names)
    out = np.empty((Q.shape[0], m, 4, 4))
    if Q.shape[0] == 1:
        ok = _fk_all(model.kernel_ints, model.kernel_geo, Q[0], out[0])
    else:
        ok = launch(_fk_all_batch, model.kernel_ints, model.kernel_geo, Q, out)
    if not ok:
        raise non_finite_error(Q, names)
    return out.reshape(batch + (m, 4, 4))


def jacobian_tip(model: Model, q, with_pose: bool = False, out: np.ndarray | None = None):
    """Geometric Jacobian ``(..., 6, n)`` of a serial path's tip.

    Rows (vx, vy, vz, wx, wy, wz); reference point at the tip; expressed in the
    path's base frame (KDL's ``ChainJntToJacSolver``). With ``with_pose`` the
    tip frame ``(..., 4, 4)`` comes too, from the same pass. ``out`` (6, n): write one q's J there.
    """
    names = model.joint_names
    n = model.nq
    if out is not None and np.ndim(q) != 1:
        if with_pose:
            raise ShapeError("a batch's out= takes the Jacobian only: leave with_pose out (fk takes out= too)")
        return _chunked(model, q, out, (6, n), _jacobian_batch)
    if q.__class__ is np.ndarray and q.dtype is _F64 and q.ndim == 1 and q.shape[0] == n and q.strides[0] == 8:
        # the control-loop case, kept to the bare minimum: one vector, C-contiguous, no pose
        entry = _jac_only_direct.entry
        if entry is not None and not with_pose:
            J = np.empty((6, n)) if out is None else _check_out(out, (6, n), q)
            if entry(model.kernel_ints, model.kernel_geo, q, J):
                return J
            raise non_finite_error(q, names)
    a = q if q.__class__ is np.ndarray and q.dtype is _F64 else as_float(q)
    if a.ndim == 1:
        if a.shape[0] != n:
            raise shape_error(a, names)
        J = np.empty((6, n)) if out is None else _check_out(out, (6, n), a)
        contiguous = a.strides[0] == 8
        if with_pose:
            T = np.empty((4, 4))
            kernel = (_jac_path_direct.entry or _jac_path_direct) if contiguous else _jac_path
            ok = kernel(model.kernel_ints, model.kernel_geo, a, T, J)
        else:
            kernel = (_jac_only_direct.entry or _jac_only_direct) if contiguous else _jac_only
            ok = kernel(model.kernel_ints, model.kernel_geo, a, J)
        if not ok:
            raise non_finite_error(a, names)
        return (J, T) if with_pose else J
    _fits(_rows(a, names), (10, n) if with_pose else (6, n), n, "jacobian")  # (10, n): J's 6n, T's 16 <= 10n
    Q, batch = as_batch(a, names)
    T = np.empty((Q.shape[0], 4, 4) if with_pose else (Q.shape[0], 0, 4))  # (B, 0, 4): the kernel skips the pose
    J = np.empty((Q.shape[0], 6, n))
    if not launch(_jac_path_batch, model.kernel_ints, model.kernel_geo, Q, T, J):
        raise non_finite_error(Q, names)
    J = J.reshape(batch + (6, n))
    return (J, T.reshape(batch + (4, 4))) if with_pose else J


class Bound(NamedTuple):
    """A serial path's FK and Jacobian with the one-vector case inlined (see :func:`bound`)."""

    fk: Callable[..., np.ndarray]
    jacobian: Callable[..., Any]


def bound(model: Model) -> Bound:
    """``(fk(q), jacobian(q, with_pose=False))`` of one serial path, built once and cached on the model.

    The closures keep the model's arrays and sizes in local cells, so the control-loop call (one
    C-contiguous float64 vector) costs only the checks that make the direct kernel call safe; every
    other input goes through :func:`fk_tip` / :func:`jacobian_tip`. Same results either way.
    """
    hit = model.cache.get("bound")
    if hit is None:
        hit = model.cache["bound"] = _bind(model)
    return hit


def _bind(model: Model) -> Bound:
    names = model.joint_names
    ki, kg, n = model.kernel_ints, model.kernel_geo, model.nq
    vector, contiguous, jshape, tshape = (n,), (8,), (6, n), (4, 4)
    empty, ndarray, f64 = np.empty, np.ndarray, _F64

    def fk(q):
        if q.__class__ is ndarray and q.dtype is f64 and q.shape == vector and q.strides == contiguous:
            entry = _fk_path_direct.entry
            if entry is not None:
                out = empty(tshape)
                if entry(ki, kg, q, out):
                    return out
                raise non_finite_error(q, names)
        return fk_tip(model, q)

    def jacobian(q, with_pose=False):
        """Geometric Jacobian (..., 6, n) of the tip: rows vx vy vz wx wy wz, tip reference point, base frame.

        With ``with_pose`` returns ``(J, T_tip)``.
        """
        if (
            not with_pose
            and q.__class__ is ndarray
            and q.dtype is f64
            and q.shape == vector
            and q.strides == contiguous
        ):
            entry = _jac_only_direct.entry
            if entry is not None:
                J = empty(jshape)
                if entry(ki, kg, q, J):
                    return J
                raise non_finite_error(q, names)
        return jacobian_tip(model, q, with_pose)

    return Bound(fk, jacobian)


def _jacobian_batch(ints, geo, Q, J) -> bool:
    return _jac_path_batch(ints, geo, Q, np.empty((Q.shape[0], 0, 4)), J)  # (B, 0, 4): the kernel skips the pose


# --- a batch's answer: refused when it would not fit in memory, or written in chunks into out= --------

#: rows of one chunk are sized so that a chunk's answer and temporaries stay near this many bytes
CHUNK_BYTES = 32 << 20


def _rows(a: np.ndarray, names) -> int:
    """The number of configurations in ``a`` (..., n), after checking its last axis."""
    if a.ndim == 0 or a.shape[-1] != len(names):
        raise shape_error(a, names)
    return math.prod(a.shape[:-1])


def _fits(rows: int, shape: tuple[int, ...], n: int, what: str) -> None:
    """Refuse a batch whose answer (rows x shape float64) and temporaries (3 x rows x n) would not fit."""
    nbytes = rows * 8 * (math.prod(shape) + 3 * n)  # answer, q's float64 copy, the kernel's sin and cos rows
    check_allocation(
        nbytes,
        f"{what} of a batch of {rows} configurations",
        " (icubkin refuses above that, to fail with this message rather than be killed by the out-of-memory "
        "killer): pass out= (e.g. a numpy.memmap of the answer's shape) or split the batch",
    )


def _check_out(out, shape: tuple[int, ...], q: np.ndarray) -> np.ndarray:
    """``out`` as a plain ndarray view, after checking shape, dtype, layout, writability and overlap with ``q``."""
    if (
        out.__class__ is np.ndarray
        and out.base is None
        and q.base is None
        and out.shape == shape
        and out.dtype is _F64
        and out.flags.c_contiguous
        and out.flags.writeable
    ):  # the Data buffers' case, kept cheap: two arrays that own their memory cannot overlap
        return out
    if not isinstance(out, np.ndarray):
        raise ArgumentTypeError(f"out must be a numpy array (e.g. a numpy.memmap), got {type(out).__name__}")
    if out.shape != shape:
        raise ShapeError(f"out must have the answer's shape {shape}, got {out.shape}")
    if out.dtype != _F64:
        raise DTypeError(f"out must be float64, got {out.dtype}")
    if not out.flags.c_contiguous:
        raise ShapeError("out must be C-contiguous")
    if not out.flags.writeable:
        raise ShapeError("out must be writeable (it is read-only)")
    if np.may_share_memory(out, q):
        raise ShapeError("out shares memory with q: the answer would overwrite the configurations")
    return out if out.__class__ is np.ndarray else out.view(np.ndarray)  # np.memmap: the kernels take a plain view


def _chunked(model: Model, q, out, shape: tuple[int, ...], kernel) -> np.ndarray:
    """Fill ``out`` (..., *shape) for ``q`` (..., n), a bounded chunk of rows at a time; returns ``out``.

    Memory beyond ``out`` stays below about :data:`CHUNK_BYTES` whatever the batch: each chunk's
    rows of ``q`` are made float64 and contiguous on their own, and the kernel writes straight into
    ``out``'s rows. On a NaN in ``q`` the rows before its chunk are written and NonFiniteError is raised.
    """
    names = model.joint_names
    n = model.nq
    # an array of real numbers (a memmap of float32, say) is converted chunk by chunk, not at once
    a = q if isinstance(q, np.ndarray) and q.dtype.kind in "fiub" else as_float(q)
    if a.ndim == 0 or a.shape[-1] != n:
        raise shape_error(a, names)
    batch = a.shape[:-1]
    plain = _check_out(out, batch + shape, a)
    rows = math.prod(batch)
    flat = plain.reshape((rows,) + shape)  # a view: out is C-contiguous
    try:
        Q = np.reshape(a.view(np.ndarray), (rows, n), copy=False)  # a view, never a copy of the whole batch ...
    except ValueError:  # ... unless the batch axes cannot be flattened without one (a transposed q)
        _fits(rows, (), n, "a copy of q")
        Q = a.reshape(rows, n)
    step = max(1, CHUNK_BYTES // (8 * (math.prod(shape) + 3 * n)))
    for start in range(0, rows, step):
        chunk = np.ascontiguousarray(Q[start : start + step], dtype=np.float64)
        if not launch(kernel, model.kernel_ints, model.kernel_geo, chunk, flat[start : start + step]):
            raise non_finite_error(chunk, names)
    return out
