"""The centre of mass of a compiled model and its Jacobian, for one configuration or a batch.

In the way of pinocchio's ``centerOfMass`` and ``jacobianCenterOfMass``::

    model = icubkin.compile(icubkin.icub_urdf())
    mass(model)                 # total mass [kg]
    c = com(model, q)           # (..., 3) CoM in model.base_name [m]
    Jc = com_jacobian(model, q) # (..., 3, nq): d com / d q [m/rad, or m/m for a prismatic joint]

The bodies are the segments' inertias (each in its tip frame) and the base body (a fixed-base
tree's root link, fixed in the base frame); a segment without an inertia is massless. The frame is
the model's base frame ``model.base_name``: a chain's base, a tree's root, ``world`` with a
floating base (whose six coordinates ``base_x .. base_roll`` lead ``q``, so the Jacobian's first six
columns are d com / d (x, y, z, yaw, pitch, roll)). For a chain, the bodies are its segments' (the
mass its joints carry). ``q`` (..., nq) in ``model.joint_names`` order [rad, m], checked as for
:func:`icubkin.kinematics.fk`; a batch runs in parallel.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from ..errors import ModelError
from ..kernels.com import com as _com
from ..kernels.com import com_batch as _com_batch
from ..kernels.com import com_jacobian as _com_jac
from ..kernels.com import com_jacobian_only as _com_jac_only
from ..kernels.threads import launch
from ..model.compiled import Model
from .direct import Direct
from .inputs import as_batch, as_float, non_finite_error, shape_error

__all__ = ["mass", "com", "com_jacobian"]

_F64 = np.dtype(np.float64)
_com_direct = Direct(_com)
_com_jac_direct = Direct(_com_jac)
_com_jac_only_direct = Direct(_com_jac_only)


def mass(model: Model) -> float:
    """The total mass of the model's bodies [kg] (segments and base body; 0 without inertias)."""
    return model.total_mass


def _arrays(model: Model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The folded model's kernel arrays (fixed segments merged into their moving ancestors), cached."""
    hit = model.cache.get("com_arrays")
    if hit is None:
        if not model.total_mass > 0.0:
            raise ModelError(
                f"{model!r} carries no mass: its segments have no inertia (read a URDF with <inertial> "
                "elements, e.g. icubkin.icub_urdf(), or give segments an icubkin.Inertia)"
            )
        folded = model.mass_model()
        hit = model.cache["com_arrays"] = (folded.kernel_ints, folded.kernel_geo, folded.kernel_inertia)
    return hit


class _Bound(NamedTuple):
    com: Callable[[Any], np.ndarray]
    com_jacobian: Callable[..., Any]


def _bound(model: Model) -> _Bound:
    """``(com(q), com_jacobian(q, with_com))`` bound to the folded model's arrays, cached on ``model``.

    The closures hold the arrays and sizes in local cells, so the one-vector call (a C-contiguous
    float64 ``q``) costs only the checks that make the direct kernel call safe; any other input goes
    through the general path. Same results either way.
    """
    hit = model.cache.get("com_bound")
    if hit is None:
        hit = model.cache["com_bound"] = _bind(model)
    return hit


def _bind(model: Model) -> _Bound:
    ki, kg, kin = _arrays(model)
    names = model.joint_names
    n = model.nq
    vector, contiguous, jshape = (n,), (8,), (3, n)
    empty, ndarray, f64 = np.empty, np.ndarray, _F64

    def com_(q):
        if q.__class__ is ndarray and q.dtype is f64 and q.shape == vector and q.strides == contiguous:
            entry = _com_direct.entry
            if entry is not None:
                out = empty(3)
                if entry(ki, kg, kin, q, out):
                    return out
                raise non_finite_error(q, names)
        return _com_general(model, ki, kg, kin, q)

    def com_jacobian_(q, with_com=False):
        if q.__class__ is ndarray and q.dtype is f64 and q.shape == vector and q.strides == contiguous:
            if not with_com:  # the control-loop call: the Jacobian alone
                only = _com_jac_only_direct.entry
                if only is not None:
                    J = empty(jshape)
                    if only(ki, kg, kin, q, J):
                        return J
                    raise non_finite_error(q, names)
            entry = _com_jac_direct.entry
            if entry is not None:
                c = empty(3)
                J = empty(jshape)
                if entry(ki, kg, kin, q, c, J):
                    return (J, c) if with_com else J
                raise non_finite_error(q, names)
        return _com_jacobian_general(model, ki, kg, kin, q, with_com)

    return _Bound(com_, com_jacobian_)


def com(model: Model, q) -> np.ndarray:
    """Centre of mass (..., 3) of the model's bodies in its base frame [m]; ``q`` (..., nq)."""
    hit = model.cache.get("com_bound")
    return (hit or _bound(model)).com(q)


def com_jacobian(model: Model, q, *, with_com: bool = False):
    """Jacobian (..., 3, nq) of the centre of mass in the base frame: d com / d q.

    Column j is the CoM's velocity [m/s] per unit velocity of joint j [rad/s or m/s], in the
    model's base frame; zero for a joint that moves no mass. With ``with_com``, returns
    ``(J, com)`` from the same pass.
    """
    hit = model.cache.get("com_bound")
    return (hit or _bound(model)).com_jacobian(q, with_com)


def _com_general(model: Model, ki, kg, kin, q) -> np.ndarray:
    names = model.joint_names
    a = q if q.__class__ is np.ndarray and q.dtype is _F64 else as_float(q)
    if a.ndim == 1:
        if a.shape[0] != model.nq:
            raise shape_error(a, names)
        out = np.empty(3)
        kernel = (_com_direct.entry or _com_direct) if a.strides[0] == 8 else _com
        if not kernel(ki, kg, kin, a, out):
            raise non_finite_error(a, names)
        return out
    Q, batch = as_batch(a, names)
    out = np.empty((Q.shape[0], 3))
    if not launch(_com_batch, ki, kg, kin, Q, out, np.empty((Q.shape[0], 3, 0))):
        raise non_finite_error(Q, names)
    return out.reshape(batch + (3,))


def _com_jacobian_general(model: Model, ki, kg, kin, q, with_com: bool):
    names = model.joint_names
    n = model.nq
    a = q if q.__class__ is np.ndarray and q.dtype is _F64 else as_float(q)
    if a.ndim == 1:
        if a.shape[0] != n:
            raise shape_error(a, names)
        c = np.empty(3)
        J = np.empty((3, n))
        if with_com:
            kernel = (_com_jac_direct.entry or _com_jac_direct) if a.strides[0] == 8 else _com_jac
            ok = kernel(ki, kg, kin, a, c, J)
        else:
            only = (_com_jac_only_direct.entry or _com_jac_only_direct) if a.strides[0] == 8 else _com_jac_only
            ok = only(ki, kg, kin, a, J)
        if not ok:
            raise non_finite_error(a, names)
        return (J, c) if with_com else J
    Q, batch = as_batch(a, names)
    c = np.empty((Q.shape[0], 3))
    J = np.empty((Q.shape[0], 3, n))
    if not launch(_com_batch, ki, kg, kin, Q, c, J):
        raise non_finite_error(Q, names)
    J = J.reshape(batch + (3, n))
    return (J, c.reshape(batch + (3,))) if with_com else J
