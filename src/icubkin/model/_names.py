"""Name bookkeeping shared by chains and trees."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from functools import cached_property

import numpy as np

from .. import options
from ..errors import (
    ArgumentTypeError,
    DuplicateNameError,
    JointLimitError,
    NonFiniteError,
    ShapeError,
    UnknownNameError,
)
from ..options import real_array
from .joint import Joint
from .segment import Segment


def moving_joints(segments: Iterable[Segment]) -> tuple[Joint, ...]:
    """The moving joints in order, checking that their names are unique."""
    joints = tuple(s.joint for s in segments if s.joint.is_moving)
    seen: set[str] = set()
    for j in joints:
        if not j.name:
            raise DuplicateNameError("every moving joint needs a name")
        if j.name in seen:
            raise DuplicateNameError(f"two moving joints are named {j.name!r}")
        seen.add(j.name)
    return joints


def unique_segment_names(segments: Iterable[Segment], reserved: Iterable[str] = ()) -> dict[str, int]:
    index: dict[str, int] = {}
    taken = set(reserved)
    for k, s in enumerate(segments):
        if s.name in index or s.name in taken:
            raise DuplicateNameError(f"two segments are named {s.name!r}")
        index[s.name] = k
    return index


def limits(joints: Sequence[Joint]) -> tuple[np.ndarray, np.ndarray]:
    lo = np.array([j.lower for j in joints], dtype=np.float64)
    up = np.array([j.upper for j in joints], dtype=np.float64)
    lo.setflags(write=False)
    up.setflags(write=False)
    return lo, up


def q_from_mapping(
    values: Mapping[str, float], names: Sequence[str], default: float | Sequence[float] = 0.0
) -> np.ndarray:
    """A q vector (n,) from ``{joint name: value}``; joints not named take ``default`` (a number or (n,))."""
    if not isinstance(values, Mapping):
        raise ArgumentTypeError(f"expected {{joint name: value}}, got {type(values).__name__}")
    d = finite_array(default, "default")
    try:
        q = np.array(np.broadcast_to(d, (len(names),)))
    except ValueError:
        raise ShapeError(f"default must be a number or {len(names)} values, got shape {d.shape}") from None
    index = {n: i for i, n in enumerate(names)}
    for name, v in values.items():
        if name not in index:
            raise UnknownNameError(name, names, "joint")
        a = finite_array(v, f"joint {name!r}")
        if a.ndim != 0:
            raise ShapeError(f"joint {name!r} must be one number, got shape {a.shape}")
        q[index[name]] = a
    return q


def finite_array(x, what: str) -> np.ndarray:
    """``x`` as a float64 array of real, finite numbers (DTypeError, NonFiniteError otherwise)."""
    a = real_array(x, what)
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{what} holds NaN or infinity")
    return a


def q_array(q, n: int, what: str = "q") -> np.ndarray:
    """``q`` (..., n) as a float64 array of finite numbers, or ShapeError / DTypeError / NonFiniteError."""
    a = real_array(q, what)
    if a.shape[-1:] != (n,):
        raise ShapeError(f"{what} must have shape (..., {n}), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{what} holds NaN or infinity")
    return a


def columns_of(names: Sequence[str], index: Mapping[str, int], all_names: Sequence[str]) -> np.ndarray:
    """(k,) the q columns of the joints ``names``, given ``{joint name: column}``; unknown names raise."""
    names = options.names(names, "joint names")
    out = np.empty(len(names), dtype=np.int64)
    for k, name in enumerate(names):
        if name not in index:
            raise UnknownNameError(name, all_names, "joint")
        out[k] = index[name]
    return out


def sample_within(lower: np.ndarray, upper: np.ndarray, n: int | None, seed) -> np.ndarray:
    """Uniform random q within the limits ((n, dof) or (dof,)); unlimited joints take [-pi, pi]."""
    if n is not None:
        n = options.count(n, "the number of samples")
        options.check_allocation(
            n * len(lower) * 8 * 2, f"sampling {n} configurations", ": ask for fewer at a time"
        )  # the answer and numpy's uniform draws
    if not (seed is None or isinstance(seed, (np.random.Generator, np.random.SeedSequence, np.random.BitGenerator))):
        seed = options.seed_value(seed)
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(lower), lower, -np.pi)
    up = np.where(np.isfinite(upper), upper, np.pi)
    shape = (len(lo),) if n is None else (n, len(lo))
    return lo + (up - lo) * rng.random(shape)


class JointSet:
    """What chains and trees share about their moving joints; needs ``self._joints`` and ``self._segments``.

    ``q`` order is ``joint_names``; limits in radians (metres for prismatic joints).
    """

    _joints: tuple[Joint, ...]
    _segments: tuple[Segment, ...]
    #: caches holding closures over compiled arrays: rebuilt on demand, never pickled
    _UNPICKLED = ("_bound", "jacobian", "_tip_bound", "model", "ik_velocity")

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k not in self._UNPICKLED}

    @property
    def segments(self) -> tuple[Segment, ...]:
        """The segments, base to tip for a chain, in topological order for a tree."""
        return self._segments

    @cached_property
    def segment_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self._segments)

    @property
    def joints(self) -> tuple[Joint, ...]:
        """The moving joints, in ``q`` order."""
        return self._joints

    @cached_property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self._joints)

    @property
    def nq(self) -> int:
        """Number of moving joints (KDL's ``getNrOfJoints``)."""
        return len(self._joints)

    @cached_property
    def _limits(self):
        return limits(self._joints)

    @property
    def lower(self) -> np.ndarray:
        """Lower joint limits (nq,) in ``joint_names`` order, read-only."""
        return self._limits[0]

    @property
    def upper(self) -> np.ndarray:
        """Upper joint limits (nq,) in ``joint_names`` order, read-only."""
        return self._limits[1]

    def q_from_dict(self, values, default=0.0) -> np.ndarray:
        """q (nq,) from ``{joint name: value}``; the others take ``default``."""
        return q_from_mapping(values, self.joint_names, default)

    def columns(self, names: Sequence[str]) -> np.ndarray:
        """Indices (k,) into ``q`` of the joints ``names`` (e.g. a chain's ``joint_names`` in a tree)."""
        return columns_of(names, self._q_index, self.joint_names)

    @cached_property
    def _q_index(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.joint_names)}

    def embed(self, q_part, names: Sequence[str], q=None) -> np.ndarray:
        """This model's q (..., nq) with the joints ``names`` set from ``q_part`` (..., len(names)).

        The other joints come from ``q`` (nq,) or (..., nq), by default ``clip(neutral())``. This is
        the chain-to-tree map: ``tree.embed(q_chain, chain.joint_names)``.
        """
        cols = self.columns(names)
        part = real_array(q_part, "q_part")
        if part.shape[-1:] != (len(cols),):
            raise ShapeError(
                f"q_part must have shape (..., {len(cols)}) for joints {', '.join(names)}; got {part.shape}"
            )
        if not np.all(np.isfinite(part)):
            raise NonFiniteError("q_part holds NaN or infinity")
        base = self.clip(self.neutral()) if q is None else q_array(q, self.nq)
        try:
            batch = np.broadcast_shapes(base.shape[:-1], part.shape[:-1])
        except ValueError:
            raise ShapeError(f"q_part {part.shape} and q {base.shape} do not broadcast") from None
        out = np.array(np.broadcast_to(base, batch + (self.nq,)))
        out[..., cols] = part
        return out

    def take(self, q, names: Sequence[str]) -> np.ndarray:
        """The values (..., len(names)) of the joints ``names`` in this model's q (..., nq)."""
        return q_array(q, self.nq)[..., self.columns(names)]

    def neutral(self) -> np.ndarray:
        """The neutral configuration (nq,): every joint at 0 (which may lie outside a joint's limits)."""
        return np.zeros(self.nq)

    def clip(self, q) -> np.ndarray:
        """``q`` (..., nq) clipped into the joint limits; ``clip(neutral())`` is the default start of IK."""
        return np.minimum(np.maximum(q_array(q, self.nq), self.lower), self.upper)

    def check_limits(self, q, tol: float = 0.0) -> None:
        """Raise :class:`~icubkin.errors.JointLimitError` for the first joint of ``q`` (..., nq) outside its limits.

        ``tol`` >= 0 [rad, m] widens every limit; NaN or infinity in ``q`` raises NonFiniteError.
        """
        q = q_array(q, self.nq)
        tol = options.non_negative(tol, "tol")
        bad = ~((q >= self.lower - tol) & (q <= self.upper + tol))
        if bad.any():
            k = np.argwhere(bad)[0]
            j = int(k[-1])
            raise JointLimitError(self.joint_names[j], float(q[tuple(k)]), float(self.lower[j]), float(self.upper[j]))

    def sample_q(self, n: int | None = None, seed=None) -> np.ndarray:
        """Uniform random configurations within the limits, (n, nq) or (nq,); unlimited joints in [-pi, pi]."""
        return sample_within(self.lower, self.upper, n, seed)
