"""Footstep plans: where and when each foot lands.

World frame: z up, the floor at the initial soles' height. A foot's pose is its sole frame's
(``l_sole`` / ``r_sole``: x forward along the foot, y to the robot's left, z up) as a 4x4 rigid
transform in the world frame. The walking direction is read from the initial feet (the mean of
their x axes), so nothing here assumes the official iCub faces -x, although it does.

Geometry (like walking-controllers' unicycle planner): a *unicycle* frame midway between the feet
moves and turns; each footprint is the unicycle's pose moved ``width / 2`` to the foot's side.
Step k (1-based) puts the swinging foot at the unicycle pose k, which is ``step_length`` ahead of
pose k - 1 and turned by ``heading_per_step``; the last step of a ``close`` plan brings the trailing
foot beside the leading one (same unicycle pose, no advance), so ``n`` steps of length L move the
feet ``(n - 1) L``: 10 steps of 0.1 m walk 0.9 m and stop with the feet side by side.

Timing (:class:`Footstep`): ``t_start`` is the lift-off, ``t_end`` the touch-down [s]; the first
lift-off is :attr:`WalkParams.initial_double_support` after the plan's start ``t0`` (default 0), and
each step starts a :attr:`~WalkParams.step_duration` after the previous one (its double support,
then its swing).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from ..options import count
from .params import WalkingError, WalkParams

__all__ = ["Footstep", "SwingResume", "FootstepPlan", "straight", "turn", "in_place", "yaw_of", "planar_pose"]

SIDES = ("l", "r")


@dataclass(frozen=True)
class SwingResume:
    """Where a swing re-targeted in flight continues from: at time ``t`` [s] the sole is at ``pose``
    (4, 4, world frame) moving at ``velocity`` (3,) [m/s] and turning at ``yaw_rate`` [rad/s] about
    the world z axis, ``phase`` (in [0, 1)) of the way through its lift profile; ``floor`` [m] the
    height its lift profile stands on (the footprints' height before the re-target)."""

    t: float
    pose: np.ndarray
    velocity: np.ndarray
    yaw_rate: float
    phase: float
    floor: float

    def __post_init__(self):
        for name, shape in (("pose", (4, 4)), ("velocity", (3,))):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != shape or not np.all(np.isfinite(a)):
                raise WalkingError(f"SwingResume.{name} must be a finite {shape} array, got shape {a.shape}")
            object.__setattr__(self, name, a)
        if not 0.0 <= self.phase < 1.0:
            raise WalkingError(f"SwingResume.phase must be in [0, 1), got {self.phase}")


@dataclass(frozen=True)
class Footstep:
    """One step: the foot ``side`` ("l" or "r") lifts off at ``t_start`` [s] and lands at ``t_end``
    [s] with its sole frame at ``pose`` (4, 4) in the world frame. ``resume``: for a swing whose
    landing changed in flight, where the swing continues from (:class:`SwingResume`; None: the swing
    goes from its lift-off footprint to ``pose``)."""

    side: str
    pose: np.ndarray
    t_start: float
    t_end: float
    resume: SwingResume | None = None

    def __post_init__(self):
        if self.side not in SIDES:
            raise WalkingError(f"Footstep.side must be 'l' or 'r', got {self.side!r}")
        T = np.asarray(self.pose, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise WalkingError(f"Footstep.pose must be a finite 4x4 transform, got shape {T.shape}")
        object.__setattr__(self, "pose", T)
        if not (math.isfinite(self.t_start) and math.isfinite(self.t_end) and self.t_end > self.t_start >= 0.0):
            raise WalkingError(f"a footstep needs 0 <= t_start < t_end, got t_start={self.t_start}, t_end={self.t_end}")
        if self.resume is not None and not self.t_start <= self.resume.t < self.t_end:
            raise WalkingError(f"a swing resumes within its swing, not at {self.resume.t:g} s")

    @property
    def duration(self) -> float:
        """[s] the swing's duration."""
        return self.t_end - self.t_start


@dataclass(frozen=True)
class FootstepPlan(Sequence):
    """The initial sole poses ``left``, ``right`` (4, 4), world frame, and the ``steps`` in time order.

    A sequence of its :class:`Footstep` (``len``, indexing, iteration); :func:`plan_walk` takes it as
    it is (the initial poses come with it)."""

    left: np.ndarray
    right: np.ndarray
    steps: tuple[Footstep, ...]

    def __len__(self) -> int:
        return len(self.steps)

    def __getitem__(self, i):
        return self.steps[i]

    def __iter__(self) -> Iterator[Footstep]:
        return iter(self.steps)

    def final_poses(self) -> dict[str, np.ndarray]:
        """The sole poses (4, 4) after the last step, by side."""
        out = {"l": self.left, "r": self.right}
        for s in self.steps:
            out[s.side] = s.pose
        return out


def yaw_of(T: np.ndarray) -> float:
    """[rad] the heading of a pose's x axis about the world z axis."""
    return math.atan2(T[1, 0], T[0, 0])


def planar_pose(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """A flat pose (4, 4): at (x, y, z), turned ``yaw`` [rad] about the world z axis."""
    c, s = math.cos(yaw), math.sin(yaw)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = (x, y, z)
    return T


def _initial(left, right) -> tuple[np.ndarray, np.ndarray]:
    out = []
    for name, T in (("left", left), ("right", right)):
        T = np.asarray(T, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise WalkingError(f"the initial {name} sole pose must be a finite 4x4 transform, got shape {T.shape}")
        if abs(T[2, 2] - 1.0) > 1e-3:
            raise WalkingError(f"the initial {name} sole is not flat (its z axis is {T[:3, 2].round(4)}, not up)")
        out.append(T)
    return out[0], out[1]


def _unicycle(left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, float, float]:
    """The unicycle's start: midpoint (3,), heading [rad], and a check that left is on the left."""
    mid = 0.5 * (left[:3, 3] + right[:3, 3])
    heading = math.atan2(left[1, 0] + right[1, 0], left[0, 0] + right[0, 0])
    lateral = np.array([-math.sin(heading), math.cos(heading)])  # the robot's left on the floor
    if (left[:2, 3] - right[:2, 3]) @ lateral <= 0.0:
        raise WalkingError("the initial left sole is not on the robot's left of the right sole")
    return mid, heading, float(mid[2])


def _params(params) -> WalkParams:
    if not isinstance(params, WalkParams):
        raise WalkingError(f"params must be a WalkParams (the robot's: e.g. robots.icub.walking), got {params!r}")
    return params


def _plan(
    n_steps, advance, heading_per_step, lateral_per_step, left, right, params, first, close, what, t0=0.0
) -> FootstepPlan:
    n = count(n_steps, f"{what}: n_steps", minimum=1)
    p = _params(params)
    left, right = _initial(left, right)
    if abs(heading_per_step) > p.max_heading_per_step + 1e-12:
        raise WalkingError(
            f"{what}: a heading change of {math.degrees(heading_per_step):.3g} deg per step exceeds "
            f"WalkParams.max_heading_per_step = {math.degrees(p.max_heading_per_step):.3g} deg"
        )
    if not math.isfinite(t0) or t0 < 0.0:
        raise WalkingError(f"{what}: the start time t0 must be finite and >= 0, got {t0}")
    if not all(math.isfinite(v) for v in (advance, heading_per_step, lateral_per_step)):
        raise WalkingError(f"{what}: the step length and heading change must be finite")
    if first is None:
        first = "r" if heading_per_step < 0.0 or lateral_per_step < 0.0 else "l"  # open towards the turn
    if first not in SIDES:
        raise WalkingError(f"{what}: first must be 'l' or 'r', got {first!r}")
    mid, heading, z = _unicycle(left, right)
    xy = mid[:2].copy()
    steps = []
    side = first
    t = t0 + p.initial_double_support
    for k in range(1, n + 1):
        last_close = close and k == n and n > 1
        if not last_close:
            heading += heading_per_step
            fwd = np.array([math.cos(heading), math.sin(heading)])
            lat = np.array([-fwd[1], fwd[0]])
            xy = xy + advance * fwd + lateral_per_step * lat
        fwd = np.array([math.cos(heading), math.sin(heading)])
        lat = np.array([-fwd[1], fwd[0]])
        sign = 1.0 if side == "l" else -1.0
        foot = xy + sign * 0.5 * p.width * lat
        steps.append(Footstep(side, planar_pose(foot[0], foot[1], z, heading), t, t + p.swing_duration))
        t += p.step_duration
        side = "r" if side == "l" else "l"
    return FootstepPlan(left, right, tuple(steps))


def straight(
    n_steps: int,
    step_length: float | None = None,
    *,
    left,
    right,
    params: WalkParams,
    first: str | None = None,
    close: bool = True,
    t0: float = 0.0,
) -> FootstepPlan:
    """``n_steps`` steps straight ahead, ``step_length`` [m] between consecutive footprints
    (default :attr:`WalkParams.step_length`); ``left``/``right``: the initial sole poses (4, 4),
    world frame. ``first``: the first swinging foot ("l" by default); ``close``: the last step brings
    the feet side by side (the feet then move ``(n_steps - 1) * step_length``); ``t0`` [s]: when the
    plan starts (its first lift-off is ``initial_double_support`` later)."""
    p = _params(params)
    L = p.step_length if step_length is None else float(step_length)
    return _plan(n_steps, L, 0.0, 0.0, left, right, p, first, close, "straight", t0)


def turn(
    n_steps: int,
    heading_per_step: float,
    *,
    left,
    right,
    step_length: float = 0.0,
    params: WalkParams,
    first: str | None = None,
    close: bool = True,
    t0: float = 0.0,
) -> FootstepPlan:
    """``n_steps`` steps turning ``heading_per_step`` [rad] each (positive: to the left, about the
    world z axis), advancing ``step_length`` [m] per step (0: on the spot). The foot on the inside of
    the turn moves first; with ``close`` the last step only brings the feet together, so the heading
    changes by ``(n_steps - 1) * heading_per_step``: a 90 deg turn in 8 steps is
    ``turn(8, radians(90 / 7), ...)`` (12.9 deg a step). ``t0``: as :func:`straight`."""
    return _plan(
        n_steps, float(step_length), float(heading_per_step), 0.0, left, right, params, first, close, "turn", t0
    )


def in_place(
    n_steps: int, *, left, right, params: WalkParams, first: str | None = None, t0: float = 0.0
) -> FootstepPlan:
    """``n_steps`` steps on the spot: each foot lifts and lands at the nominal width
    (:attr:`WalkParams.width`) beside the unicycle's start pose."""
    return _plan(n_steps, 0.0, 0.0, 0.0, left, right, params, first, False, "in_place", t0)
