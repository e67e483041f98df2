"""The swing foot: from one footprint to the next, lifted, then landed flat.

World frame, poses of the sole frames (4, 4). Over the swing's phase s in [0, 1] (lift-off to
touch-down) the sole's horizontal position and heading move along a minimum-jerk profile from the
old footprint to the new one; its height rises to ``step_height`` above the footprints' height at
``s = apex_time`` and comes back down, each along a minimum-jerk profile, so the sole has zero
velocity and acceleration at lift-off, at the apex (vertically) and at touch-down. Its orientation
turns about the world z axis only: the sole stays parallel to the floor and lands flat
(walking-controllers' ``FeetCubicSplineGenerator`` uses cubic splines through the same three
points, with the ``stepLandingVelocity`` 0 of the iCub's configuration).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ..control.minjerk import minimum_jerk_phase as minimum_jerk
from ..control.minjerk import minimum_jerk_phase_rate as minimum_jerk_rate

__all__ = ["minimum_jerk", "minimum_jerk_rate", "lift_profile", "swing_poses", "resumed_swing_poses"]


def lift_profile(s, apex_time: float) -> np.ndarray:
    """The swing height's shape (values in [0, 1]) over the phase ``s``: 1 at ``apex_time``, 0 at both ends."""
    s = np.asarray(s, dtype=float)
    up = minimum_jerk(s / apex_time)
    down = 1.0 - minimum_jerk((s - apex_time) / (1.0 - apex_time))
    return np.where(s <= apex_time, up, down)


def swing_poses(T0: np.ndarray, T1: np.ndarray, s, height: float, apex_time: float) -> np.ndarray:
    """The swing sole's poses (n, 4, 4) at phases ``s`` (n,) between the flat footprints ``T0`` and
    ``T1`` (4, 4), world frame; ``height`` [m] the apex above the footprints (their mean height)."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    a = minimum_jerk(s)
    # R0 exp(a log(R0^T R1)): for flat footprints a turn about the world z axis by the heading change
    rotvec = Rotation.from_matrix(T0[:3, :3].T @ T1[:3, :3]).as_rotvec()
    out = np.zeros((len(s), 4, 4))
    out[:, :3, :3] = T0[:3, :3] @ Rotation.from_rotvec(a[:, None] * rotvec).as_matrix()
    out[:, :3, 3] = T0[:3, 3] + a[:, None] * (T1[:3, 3] - T0[:3, 3])
    out[:, 2, 3] += height * lift_profile(s, apex_time)
    out[:, 3, 3] = 1.0
    return out


def _quintic(x0, v0, x1, duration: float, u) -> np.ndarray:
    """Positions (n, d) at the fractions ``u`` (n,) of ``duration`` [s] along the quintic from ``x0``
    moving at ``v0`` (zero acceleration) to ``x1`` at rest (zero velocity and acceleration)."""
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)[:, None]
    x0, v0, x1 = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (x0, v0, x1))
    d, w = x1 - x0, v0 * duration
    # x0 + w u + c3 u^3 + c4 u^4 + c5 u^5 with x(1) = x1, x'(1) = 0, x''(1) = 0, x''(0) = 0
    c3 = 10.0 * d - 6.0 * w
    c4 = -15.0 * d + 8.0 * w
    c5 = 6.0 * d - 3.0 * w
    return x0 + w * u + c3 * u**3 + c4 * u**4 + c5 * u**5


def resumed_swing_poses(resume, T1: np.ndarray, t, t_end: float, height: float, apex_time: float) -> np.ndarray:
    """The swing sole's poses (n, 4, 4) at times ``t`` (n,) [s] of a swing re-targeted in flight: from
    ``resume`` (a :class:`~.footsteps.SwingResume`) to the flat footprint ``T1`` (4, 4) at ``t_end``.

    Horizontally and in heading, a quintic from the sole's pose and velocity at ``resume.t`` to ``T1``
    at rest: position and velocity continuous at the re-target, zero velocity and acceleration at
    touch-down. Vertically, the lift profile continues from ``resume.phase`` to its end over the new
    remaining time (its height ``height`` [m] above ``resume.floor``, which moves to ``T1``'s height
    along a minimum-jerk profile). World frame."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    r = resume
    span = t_end - r.t
    u = np.clip((t - r.t) / span, 0.0, 1.0)
    xy = _quintic(r.pose[:2, 3], r.velocity[:2], T1[:2, 3], span, u)
    yaw0, yaw1 = np.arctan2(r.pose[1, 0], r.pose[0, 0]), np.arctan2(T1[1, 0], T1[0, 0])
    yaw1 = yaw0 + (yaw1 - yaw0 + np.pi) % (2.0 * np.pi) - np.pi  # the short way round
    yaw = _quintic([yaw0], [r.yaw_rate], [yaw1], span, u)[:, 0]
    phase = r.phase + u * (1.0 - r.phase)
    z = r.floor + minimum_jerk(u) * (T1[2, 3] - r.floor) + height * lift_profile(phase, apex_time)
    out = np.zeros((len(t), 4, 4))
    c, s = np.cos(yaw), np.sin(yaw)
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1] = c, -s, s, c
    out[:, 2, 2] = out[:, 3, 3] = 1.0
    out[:, :2, 3], out[:, 2, 3] = xy, z
    return out
