"""Velocity commands: footsteps from a commanded forward, sideways and turning speed, re-planned online.

A command ``(vx, vy, wz)`` asks the walk's *unicycle* (the frame midway between the feet, as
walking-controllers' unicycle planner has it) to move ``vx`` [m/s] along its heading, ``vy`` [m/s]
to its left and turn ``wz`` [rad/s] about the world z axis. Over each step (one
:attr:`WalkParams.step_duration`) the unicycle advances ``vx T``, moves ``vy T`` sideways and turns
``wz T`` (bounded by :attr:`WalkParams.max_heading_per_step`; a step longer than ``max_step`` [m] is
refused), and the swinging foot lands beside it, ``width / 2`` to its side (:func:`commanded`).

A command that changes while walking is followed by :meth:`WalkingController.command
<icubkin.walking.WalkingController.command>`: the footsteps not yet lifted off are re-generated from
where the feet will be after the swing in progress, and the walk is re-planned from the measured
state. World frame, z up; SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..options import count
from .footsteps import Footstep, FootstepPlan, planar_pose, yaw_of
from .params import WalkingError, WalkParams

__all__ = ["VelocityCommand", "parse_command", "commanded", "footsteps_from", "unicycle_after"]


@dataclass(frozen=True)
class VelocityCommand:
    """From time ``t`` [s] on: ``vx`` [m/s] forward, ``vy`` [m/s] to the left, ``wz`` [rad/s] turning left."""

    t: float
    vx: float
    vy: float = 0.0
    wz: float = 0.0

    def __post_init__(self):
        for name in ("t", "vx", "vy", "wz"):
            if not math.isfinite(getattr(self, name)):
                raise WalkingError(f"VelocityCommand.{name} must be finite, got {getattr(self, name)}")
        if self.t < 0.0:
            raise WalkingError(f"a command's time must be >= 0 s, got {self.t}")


def parse_command(text: str) -> VelocityCommand:
    """``T:VX:VY:WZ`` ([s], [m/s], [m/s], [deg/s]) as a :class:`VelocityCommand` (``wz`` in rad/s)."""
    parts = text.split(":")
    try:
        if len(parts) != 4:
            raise ValueError
        t, vx, vy, wz = (float(v) for v in parts)
    except ValueError:
        raise WalkingError(f"--command {text!r}: expected T:VX:VY:WZ (s, m/s, m/s, deg/s)") from None
    return VelocityCommand(t, vx, vy, math.radians(wz))


def footsteps_from(
    command: VelocityCommand,
    n_steps: int,
    *,
    mid: np.ndarray,
    heading: float,
    z: float,
    side: str,
    t_lift: float,
    params: WalkParams,
    max_step: float,
    close: bool = True,
) -> list[Footstep]:
    """``n_steps`` footsteps of ``command`` from the unicycle at ``mid`` (2,) [m], ``heading`` [rad],
    the floor at ``z`` [m]; the first lifts the ``side`` foot at ``t_lift`` [s]. With ``close`` the last
    step brings the feet together (no advance)."""
    p = params
    n = count(n_steps, "steps", minimum=1)
    T = p.step_duration
    turn = command.wz * T
    if abs(turn) > p.max_heading_per_step + 1e-12:
        raise WalkingError(
            f"turning {math.degrees(command.wz):.3g} deg/s is {math.degrees(turn):.3g} deg a step, more than "
            f"WalkParams.max_heading_per_step = {math.degrees(p.max_heading_per_step):.3g} deg"
        )
    if math.hypot(command.vx, command.vy) * T > max_step + 1e-12:
        raise WalkingError(
            f"the command asks {math.hypot(command.vx, command.vy) * T:.3g} m a step, more than {max_step:g} m"
        )
    xy, out, t = np.asarray(mid, dtype=float)[:2].copy(), [], float(t_lift)
    for k in range(n):
        if not (close and k == n - 1 and n > 1):
            heading += turn
            fwd = np.array([math.cos(heading), math.sin(heading)])
            xy = xy + command.vx * T * fwd + command.vy * T * np.array([-fwd[1], fwd[0]])
        lat = np.array([-math.sin(heading), math.cos(heading)])
        foot = xy + (0.5 if side == "l" else -0.5) * p.width * lat
        out.append(Footstep(side, planar_pose(foot[0], foot[1], z, heading), t, t + p.swing_duration))
        t += T
        side = "r" if side == "l" else "l"
    return out


def _unicycle_of(left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, float, float]:
    mid = 0.5 * (left[:3, 3] + right[:3, 3])
    heading = math.atan2(left[1, 0] + right[1, 0], left[0, 0] + right[0, 0])
    return mid[:2], heading, float(mid[2])


def commanded(
    command: VelocityCommand,
    n_steps: int,
    *,
    left,
    right,
    params: WalkParams,
    max_step: float,
    first: str | None = None,
    t0: float = 0.0,
) -> FootstepPlan:
    """A walk from rest of ``n_steps`` steps at ``command`` (its time ignored: the walk starts at ``t0``),
    from the initial sole poses ``left``, ``right`` (4, 4); the first swinging foot opens towards the
    sideways motion or the turn (``first`` overrides). The last step closes the feet."""
    left, right = np.asarray(left, dtype=float), np.asarray(right, dtype=float)
    mid, heading, z = _unicycle_of(left, right)
    if first is None:
        first = "r" if command.vy < 0.0 or (command.vy == 0.0 and command.wz < 0.0) else "l"
    steps = footsteps_from(
        command,
        n_steps,
        mid=mid,
        heading=heading,
        z=z,
        side=first,
        t_lift=t0 + params.initial_double_support,
        params=params,
        max_step=max_step,
    )
    return FootstepPlan(left, right, tuple(steps))


def unicycle_after(plan_steps, left: np.ndarray, right: np.ndarray, t: float, width: float):
    """The unicycle ``(mid (2,), heading [rad], z [m])`` beside the latest footprint at time ``t`` [s]:
    the swing in progress's landing, or the last landed footstep of ``plan_steps`` (None of either:
    midway between the soles ``left``, ``right`` (4, 4))."""
    recent = [s for s in plan_steps if s.t_start < t]
    if not recent:
        return _unicycle_of(left, right)
    last = recent[-1]
    heading = yaw_of(last.pose)
    lat = np.array([-math.sin(heading), math.cos(heading)])
    mid = last.pose[:2, 3] - (0.5 if last.side == "l" else -0.5) * width * lat
    return mid, heading, float(last.pose[2, 3])
