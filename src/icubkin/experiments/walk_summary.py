"""What a walk measured: ``summary.json``'s numbers and its goals, all from the simulator's truth.

Definitions (world frame, SI units; "in contact" = the floor's vertical force on a sole above
:data:`icubkin.sim.CONTACT_N`, every number from every 1 ms physics step; :mod:`.metrics`):

- ``fell``: the base below :data:`~.metrics.FALL_HEIGHT` of its standing height, or any body other
  than the soles touching the floor;
- ``steps_completed``: the planned steps, counted from the first until one fails, whose foot lifted
  off (no contact at some time of its planned swing), touched down between :data:`LANDING_EARLY`
  before its planned touch-down and the end of the double support after it, with its sole box
  centre within :data:`LANDING_TOL` of the planned one :data:`LANDING_WAIT` after that first
  contact, the robot not fallen by then; ``landing_error_m`` per completed step;
- ``distance_m``: the base's (the root link's origin) travel along the walking direction (the
  initial feet's mean heading); ``turned_deg``: the base's heading change;
- ``mean_speed_m_s``: ``distance_m`` over the time from the first lift-off to the last touch-down
  (measured contact changes);
- ``min_zmp_margin_m``: the least signed distance of the measured ZMP (the centre of pressure of
  the sole contact forces) to the edge of the support polygon (the hull of the sole boxes in
  contact), over every step with support;
- ``com_tracking_rms_m``: the RMS distance between the simulated CoM and the plan's at the same time;
- ``max_foot_slip_m``: the largest horizontal drift of a sole box's centre within one contact;
- ``estimation``: the controller's estimate at each tick against the truth at the measurement's
  instant (:func:`estimation_errors`): the base position's largest error ``base_drift_max_m``, the
  base's largest tilt error ``tilt_error_max_deg`` (the angle between the estimated and the true
  base z axes), the horizontal CoM velocity's RMS error ``com_velocity_rms_m_s`` (the truth's CoM
  differentiated over the 1 ms rows), the CoM's largest error ``com_error_max_m``;
- ``control_step_ms``: the controller's wall time per tick (median, p99, max), for information:
  speed is measured in ``bench/bench_walk.py``, never a goal here (it depends on the machine).

The goals (:func:`goals`): no fall, every step completed, the ZMP margin >= 10 mm, the slip <= 5 mm,
and for a robot that states one (the iCub: 0.1 m/s, issue 13) the mean speed of a straight walk of
ten steps or more (a shorter walk is mostly its start and its stop).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..sim.truth import CONTACT_N
from .goals import Goal, judge
from .metrics import contact_slips, disturbance_summary, fall_time, in_contact

__all__ = ["summary", "goals", "estimation_errors", "LANDING_TOL", "LANDING_WAIT", "LANDING_EARLY", "SPEED_STEPS"]

LANDING_TOL = 0.05  # [m] a landed sole box's centre from the planned one (a third of the iCub's sole)
LANDING_EARLY = 0.05  # [s] a foot may touch down this much before its planned touch-down
LANDING_WAIT = 0.05  # [s] the landed position is read this long after the first contact
SPEED_STEPS = 10  # a straight walk this long or longer is judged on its mean speed
COMMAND_TOL = 0.03  # [m/s] issue 21: each step's speed within this of the command, from the second step on


def goals(run, speed_goal: float | None) -> list[Goal]:
    """The walk's goals (see the module docstring)."""
    s = run.settings
    out = [
        Goal("fell", "==", False),
        Goal("steps_completed", "==", len(run.steps)),
        Goal("min_zmp_margin_m", ">=", 0.010),
        Goal("max_foot_slip_m", "<=", 0.005),
    ]
    straight = s.turn_deg == 0.0 and run.plan.params.step_length > 0.0 and not s.commands
    if speed_goal is not None and straight and s.steps >= SPEED_STEPS:
        out.insert(2, Goal("mean_speed_m_s", ">=", speed_goal))
    if s.commands:
        out.append(Goal("command_speed_error_m_s", "<=", COMMAND_TOL))
    return out


def command_tracking(run) -> dict:
    """Per step: the base's mean velocity over the step (from its lift-off to the next lift-off; the
    last to its touch-down) in the step's heading (forward, left) against the command in force at its
    lift-off; ``command_speed_error_m_s`` the largest forward error over the steps that start a
    second step or later after a command (the first step after a change is the transition). The
    lateral velocity sways from one foot to the other within a step, so it is judged over strides
    (two steps); ``lateral_error_m_s`` likewise."""
    commands = sorted(run.settings.commands, key=lambda c: c.t)
    steps = run.steps
    rows, judged_fwd, judged_lat = [], [], []
    for k, st in enumerate(steps[:-1] if len(steps) > 1 else steps):
        t0 = st.t_start
        t1 = steps[k + 1].t_start if k + 1 < len(steps) else st.t_end
        i0, i1 = (int(np.clip(np.searchsorted(run.t, x), 0, len(run.t) - 1)) for x in (t0, t1))
        yaw = float(np.arctan2(st.pose[1, 0], st.pose[0, 0]))
        fwd, left = np.array([np.cos(yaw), np.sin(yaw)]), np.array([-np.sin(yaw), np.cos(yaw)])
        v = (run.q[i1, :2] - run.q[i0, :2]) / max(t1 - t0, 1e-9)
        active = [c for c in commands if c.t <= t0 + 1e-9]
        c = active[-1] if active else commands[0]
        since = sum(1 for s in steps[: k + 1] if s.t_start >= c.t - 1e-9)  # this step's rank after the change
        row = {"t_s": t0, "vx_cmd": c.vx, "vx": float(v @ fwd), "vy_cmd": c.vy, "vy": float(v @ left)}
        rows.append(row)
        if since >= 2 or (c is commands[0] and k >= 1):
            judged_fwd.append(abs(row["vx"] - c.vx))
    for k in range(1, len(rows) - 1, 2):  # strides: the lateral sway cancels over two steps
        a, b = rows[k], rows[k + 1]
        if a["vy_cmd"] == b["vy_cmd"]:
            judged_lat.append(abs(0.5 * (a["vy"] + b["vy"]) - a["vy_cmd"]))
    return {
        "steps": rows,
        "command_speed_error_m_s": max(judged_fwd) if judged_fwd else None,
        "lateral_error_m_s": max(judged_lat) if judged_lat else None,
        "changes": list(run.command_changes),
    }


def _box_centre(run, side: int, T: np.ndarray) -> np.ndarray:
    return run.plan.soles[side].world_points(T)[:, :2].mean(axis=0)


def _yaw(T: np.ndarray) -> float:
    return math.atan2(T[1, 0], T[0, 0])


def _heading(run) -> np.ndarray:
    """The initial feet's mean heading (2,), a unit vector on the floor."""
    a, b = _yaw(run.plan.left[0]), _yaw(run.plan.right[0])
    h = np.array([math.cos(a) + math.cos(b), math.sin(a) + math.sin(b)])
    return h / np.linalg.norm(h)


def walk_fall_time(run) -> float | None:
    return fall_time(run.t, run.q[:, 2], run.base_height0, run.other_contact_t)


def landing_errors(run, contact: np.ndarray, t_fall: float | None) -> list[float]:
    """Per completed step (in a row from the first), the landed sole box centre's horizontal
    distance from the planned one [m]; ``contact`` (S, 2) the soles in contact, ``t_fall`` [s] when
    the robot fell (None: never)."""
    done: list[float] = []
    window = run.plan.params.double_support
    for step in run.steps:
        side = 0 if step.side == "l" else 1
        t_check = step.t_end + window
        if t_check > run.t[-1] or (t_fall is not None and t_fall <= t_check):
            break
        swing = (run.t > step.t_start) & (run.t < step.t_end)
        after = np.flatnonzero((run.t >= step.t_end - LANDING_EARLY) & (run.t <= t_check) & contact[:, side])
        if not (np.any(~contact[swing, side]) and len(after)):
            break
        i = after[min(len(after) - 1, int(np.searchsorted(run.t[after], run.t[after[0]] + LANDING_WAIT)))]
        error = float(np.linalg.norm(run.sole_pos[i, side, :2] - _box_centre(run, side, step.pose)))
        if error > LANDING_TOL:
            break
        done.append(error)
    return done


def contact_events(run, contact: np.ndarray) -> tuple[float | None, float | None]:
    """The first lift-off and the last touch-down [s] (changes of ``contact`` (S, 2) after the first 0.1 s)."""
    late = run.t > 0.1
    lift, land = [], []
    for side in range(2):
        c = contact[:, side]
        change = np.flatnonzero((c[1:] != c[:-1]) & late[1:]) + 1
        lift += [run.t[i] for i in change if not c[i]]
        land += [run.t[i] for i in change if c[i]]
    return (min(lift) if lift else None), (max(land) if land else None)


def _com_plan_at(run, t: np.ndarray) -> np.ndarray:
    """The planned CoM at ``t`` from the plan in force then (a run without re-plans: its one plan)."""
    return run.planned("com", t)


def estimation_errors(run) -> dict[str, float]:
    """The estimate against the truth (see the module docstring), over the ticks of the run.

    A tick's estimate is of its measurement's instant, which the tick record's ``t`` is; the truth
    rows are the physics steps' (the same instants, 1 ms apart)."""
    from ..wholebody.base import rotation

    t = run.ticks("t")
    rows = np.clip(np.searchsorted(run.t, t - 1e-9), 0, len(run.t) - 1)
    base, q = run.ticks("base_est"), run.q[rows]
    z_est = rotation(base[:, 3], base[:, 4], base[:, 5])[:, :, 2]
    z_true = rotation(q[:, 3], q[:, 4], q[:, 5])[:, :, 2]
    tilt = np.degrees(np.arccos(np.clip(np.sum(z_est * z_true, axis=1), -1.0, 1.0)))
    com_vel = np.gradient(run.com, run.t, axis=0)[rows]
    dv = run.ticks("com_vel_est")[:, :2] - com_vel[:, :2]
    return {
        "base_drift_max_m": float(np.linalg.norm(base[:, :3] - q[:, :3], axis=1).max()),
        "base_drift_final_m": float(np.linalg.norm(base[-1, :3] - q[-1, :3])),
        "tilt_error_max_deg": float(tilt.max()),
        "com_velocity_rms_m_s": float(np.sqrt(np.mean(np.sum(dv**2, axis=1)))),
        "com_error_max_m": float(np.linalg.norm(run.ticks("com_est") - run.com[rows], axis=1).max()),
    }


def _numbers(run) -> dict[str, Any]:
    supported = np.isfinite(run.polygon_margin)
    contact = in_contact(run.forces, CONTACT_N)
    t_fall = walk_fall_time(run)
    distance = float((run.q[-1, :2] - run.q[0, :2]) @ _heading(run))
    t_lift, t_land = contact_events(run, contact)
    speed = distance / (t_land - t_lift) if t_lift is not None and t_land is not None and t_land > t_lift else None
    in_plan = run.t <= (run.plans or (run.plan,))[-1].t_end
    err = np.linalg.norm(run.com[in_plan] - _com_plan_at(run, run.t[in_plan]), axis=1)
    slips = contact_slips(run.t, contact, run.sole_pos)
    landings = landing_errors(run, contact, t_fall)
    ms = run.log.control_s * 1e3
    out: dict[str, Any] = {
        "robot": run.settings.robot,
        "model": run.robot.name,
        "estimator": run.estimator,
        "steps_planned": len(run.steps),
        "steps_completed": len(landings),
        "landing_error_m": landings,
        "max_landing_error_m": max(landings) if landings else None,
        "fell": bool(t_fall is not None),
        "fall_time_s": t_fall,
        "distance_m": distance,
        "turned_deg": float(np.degrees(np.unwrap(run.q[:, 3])[-1] - run.q[0, 3])),
        "mean_speed_m_s": speed,
        "first_lift_off_s": t_lift,
        "last_touch_down_s": t_land,
        "min_zmp_margin_m": float(run.polygon_margin[supported].min()) if supported.any() else None,
        "steps_without_support": int(np.sum(~supported)),
        "com_tracking_rms_m": float(np.sqrt(np.mean(err**2))),
        "com_tracking_max_m": float(err.max()),
        "max_foot_slip_m": max(slips) if slips else 0.0,
        "foot_slip_m": slips,
        "max_joint_speed_rad_s": float(np.abs(run.joint_speed).max()),
        "max_torque_fraction": float(np.abs(run.torque / run.torque_limits).max()),
        "control_step_ms": {
            "median": float(np.median(ms)),
            "p99": float(np.percentile(ms, 99)),
            "max": float(ms.max()),
        },
        "plan_ms": run.plan_s * 1e3,
        "qp_failures": int(np.sum(~np.asarray(run.ticks("qp_ok"), dtype=bool))),
        "planned_min_zmp_margin_m": run.plan.min_margin,
        "simulated_s": float(run.t[-1]),
        "other_contacts": list(run.other_contacts),
        "disturbances": disturbance_summary(run.settings.disturbances, t_fall),
        "sensing": run.settings.sensing,
        "estimation": estimation_errors(run) if run.log.ticks else None,
        "step_adjustments": list(run.adjustments),
    }
    if run.settings.commands:
        tracking = command_tracking(run)
        out["command_tracking"] = tracking
        out["command_speed_error_m_s"] = tracking["command_speed_error_m_s"]
    return out


def summary(run, speed_goal: float | None = None) -> dict:
    """The walk's numbers (see the module docstring) and the goals, each with ``passed``."""
    out = _numbers(run)
    s, p = run.settings, run.plan.params
    st = run.walking.stabilizer
    out["walk"] = {
        "steps": s.steps,
        "step_length_m": p.step_length,
        "turn_deg": s.turn_deg,
        "step_duration_s": p.step_duration,
        "double_support_s": p.double_support,
        "width_m": p.width,
    }
    out["feedback"] = {
        "zmp_gain": st.zmp_gain,
        "com_fb_gain": st.com_fb_gain,
        "dcm_gain": st.dcm_gain,
        "dcm_filter": st.dcm_filter,
    }
    if run.wall_s is not None:
        out["wall_s"] = float(run.wall_s)
    return judge(out, goals(run, speed_goal))
