"""Rigid-body inertia: mass, centre of mass and rotational inertia (KDL's ``RigidBodyInertia``).

An :class:`Inertia` is expressed in one named frame, the frame of the body that carries it (a
segment's tip frame, which is the URDF link frame): ``com`` is the centre of mass in that frame
[m] and ``rotational`` is the 3x3 inertia tensor about the centre of mass, with axes parallel to
that frame's [kg m^2]. Moving it to another frame (:meth:`Inertia.transformed`) rotates both;
adding two bodies expressed in the same frame (``a + b``) applies the parallel-axis theorem, which
is how a fixed child link is folded into its parent.

Validation: the mass is finite and >= 0; the centre of mass finite; the tensor finite, symmetric,
positive semi-definite, and its principal moments satisfy the triangle inequalities
``I1 + I2 >= I3`` (a physical body's do). Measured CAD exports round their numbers, so each test
allows a tolerance relative to the tensor's trace (``TOLERANCE``) plus an absolute one
(``ABS_TOLERANCE``, for the all-but-zero tensors of point masses); the tensor is then symmetrised.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ModelError

__all__ = ["Inertia", "RigidBodyInertia", "InertiaWarning", "TOLERANCE", "ABS_TOLERANCE"]

#: relative tolerance of the symmetry, positivity and triangle checks (a fraction of the trace)
TOLERANCE = 1e-6
#: absolute tolerance added to it [kg m^2] (e.g. a point mass written with an ixz of 1e-20)
ABS_TOLERANCE = 1e-12


class InertiaWarning(UserWarning):
    """A model file holds an inertia no rigid body has (kept as written; see ``Inertia(check=False)``)."""


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


class Inertia:
    """The inertia of one rigid body, immutable.

    Args:
        mass: [kg], finite and >= 0.
        com: (3,) centre of mass in the body's frame [m]; the origin by default.
        rotational: (3, 3) inertia about the centre of mass, axes of the body's frame [kg m^2];
            zero by default (a point mass).
        what: a name for error messages (the segment or link).
        check: refuse a tensor that is not positive semi-definite or breaks the triangle
            inequalities (True by default). ``check=False`` keeps such a tensor (many published URDFs
            hold one; pinocchio keeps them too): :meth:`problem` then says what is wrong. The mass,
            centre of mass and symmetry are always checked.

    Raises:
        ModelError: a negative or non-finite mass, a non-finite or malformed centre of mass, or a
            tensor that is not symmetric positive semi-definite with the triangle inequalities.
    """

    __slots__ = ("mass", "com", "rotational")
    mass: float
    com: np.ndarray
    rotational: np.ndarray

    def __init__(self, mass: float, com=None, rotational=None, *, what: str = "inertia", check: bool = True):
        try:
            m = float(mass)
        except (TypeError, ValueError):
            raise ModelError(f"{what}: the mass must be a number [kg], got {mass!r}") from None
        if not math.isfinite(m) or m < 0.0:
            raise ModelError(f"{what}: the mass must be finite and >= 0 [kg], got {m!r}")
        c = np.zeros(3) if com is None else np.array(com, dtype=np.float64).reshape(-1)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ModelError(f"{what}: the centre of mass must be 3 finite numbers [m], got {com!r}")
        inertia = np.zeros((3, 3)) if rotational is None else np.array(rotational, dtype=np.float64)
        if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
            raise ModelError(f"{what}: the rotational inertia must be a finite 3x3 matrix [kg m^2], got {rotational!r}")
        inertia = _symmetric(inertia, what)
        if check:
            problem = _tensor_problem(inertia, what)
            if problem:
                raise ModelError(problem)
        object.__setattr__(self, "mass", m)
        object.__setattr__(self, "com", _readonly(c))
        object.__setattr__(self, "rotational", _readonly(inertia))

    @classmethod
    def from_urdf(
        cls, mass: float, origin: np.ndarray, moments, *, what: str = "inertial", check: bool = True
    ) -> Inertia:
        """A URDF ``<inertial>``: ``origin`` (4, 4) is the inertial frame in the link frame, ``moments``
        ``(ixx, ixy, ixz, iyy, iyz, izz)`` the tensor about the CoM in the inertial frame's axes."""
        ixx, ixy, ixz, iyy, iyz, izz = (float(v) for v in moments)
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        # validate in the inertial frame (where the file states it), then rotate into the link frame
        local = cls(mass, None, inertia, what=what, check=check)
        R = origin[:3, :3]
        return cls(mass, origin[:3, 3], R @ local.rotational @ R.T, what=what, check=False)

    def problem(self, what: str = "inertia") -> str | None:
        """Why the tensor is not a rigid body's (not positive semi-definite, or a triangle inequality
        broken beyond the tolerance), or None when it is."""
        return _tensor_problem(self.rotational, what)

    @classmethod
    def zero(cls) -> Inertia:
        """No mass."""
        return cls(0.0)

    def __setattr__(self, key, value):
        raise AttributeError("Inertia is immutable")

    def __reduce__(self):
        return (Inertia, (self.mass, np.array(self.com), np.array(self.rotational)))

    def __eq__(self, other) -> bool:
        if not isinstance(other, Inertia):
            return NotImplemented
        return (
            self.mass == other.mass
            and bool(np.array_equal(self.com, other.com))
            and bool(np.array_equal(self.rotational, other.rotational))
        )

    def __hash__(self) -> int:
        return hash((self.mass, self.com.tobytes(), self.rotational.tobytes()))

    def __repr__(self) -> str:
        return f"Inertia(mass={self.mass:.6g} kg, com={np.round(self.com, 6).tolist()} m)"

    def isclose(self, other: Inertia, *, atol: float = 1e-12) -> bool:
        """Equal mass, centre of mass and tensor within ``atol`` (in each one's SI unit)."""
        return (
            abs(self.mass - other.mass) <= atol
            and bool(np.allclose(self.com, other.com, rtol=0.0, atol=atol))
            and bool(np.allclose(self.rotational, other.rotational, rtol=0.0, atol=atol))
        )

    @property
    def first_moment(self) -> np.ndarray:
        """(3,) ``mass * com`` [kg m]."""
        return self.mass * self.com

    def about_origin(self) -> np.ndarray:
        """(3, 3) the tensor about the frame's origin (parallel-axis theorem) [kg m^2]."""
        c = self.com
        return self.rotational + self.mass * (float(c @ c) * np.eye(3) - np.outer(c, c))

    def transformed(self, T) -> Inertia:
        """The same body expressed in frame A, given ``T`` (4, 4): this frame's pose in A."""
        T = np.asarray(T, dtype=np.float64)
        R, p = T[:3, :3], T[:3, 3]
        return Inertia(self.mass, R @ self.com + p, R @ self.rotational @ R.T, check=False)

    def __add__(self, other: Inertia) -> Inertia:
        """Two bodies expressed in the same frame as one rigid body (parallel-axis theorem)."""
        if not isinstance(other, Inertia):
            return NotImplemented
        m = self.mass + other.mass
        if m == 0.0:
            return Inertia(0.0, None, self.rotational + other.rotational, check=False)
        c = (self.first_moment + other.first_moment) / m
        total = np.zeros((3, 3))
        for body in (self, other):
            d = body.com - c
            total += body.rotational + body.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))
        return Inertia(m, c, total, check=False)


def _tolerance(inertia: np.ndarray) -> float:
    return TOLERANCE * float(np.trace(np.abs(inertia))) + ABS_TOLERANCE


def _symmetric(inertia: np.ndarray, what: str) -> np.ndarray:
    """The symmetrised tensor, after the symmetry check."""
    asym = float(np.max(np.abs(inertia - inertia.T)))
    if asym > _tolerance(inertia):
        raise ModelError(f"{what}: the rotational inertia is not symmetric (off by {asym:.3g} kg m^2)")
    return 0.5 * (inertia + inertia.T)


def _tensor_problem(sym: np.ndarray, what: str) -> str | None:
    """The positivity and triangle checks of a symmetric tensor: a message, or None when it passes."""
    tol = _tolerance(sym)
    moments = np.linalg.eigvalsh(sym)
    if moments[0] < -tol:
        return (
            f"{what}: the rotational inertia is not positive semi-definite "
            f"(principal moments {np.round(moments, 12).tolist()} kg m^2)"
        )
    a, b, c = moments  # ascending: the binding inequality is a + b >= c
    if a + b < c - tol:
        return (
            f"{what}: the principal moments {np.round(moments, 12).tolist()} kg m^2 violate the triangle "
            f"inequality ({a:.6g} + {b:.6g} < {c:.6g}); no rigid body has this inertia"
        )
    return None


#: KDL's name for the same thing
RigidBodyInertia = Inertia
