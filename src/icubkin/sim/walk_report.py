"""What a walk measured: ``summary.json``'s numbers, ``walk_log.npz``, the plots and the GIF.

Definitions (world frame, SI units; "in contact" = the floor's vertical force on a sole above
:data:`~.balance.CONTACT_N`, every number from MuJoCo's state at each 1 ms physics step):

- ``fell``: as in the balance run (:mod:`.balance_report`): the base below :data:`FALL_HEIGHT` of
  its standing height, or any body other than the soles touching the floor;
- ``steps_completed``: the planned steps, counted from the first until one fails, whose foot lifted
  off (no contact at some time of its planned swing), touched down between :data:`LANDING_EARLY`
  before its planned touch-down and the end of the double support after it, with its sole box
  centre within :data:`LANDING_TOL` of the planned one :data:`LANDING_WAIT` after that first
  contact, the robot not fallen by then;
- ``landing_error_m``: per completed step, the landed sole box centre's distance from the planned one;
- ``distance_m``: the base's (``root_link``'s origin) travel along the walking direction (the
  initial feet's mean heading); ``turned_deg``: the base's heading change;
- ``mean_speed_m_s``: ``distance_m`` over the time from the first lift-off to the last touch-down
  (measured contact changes);
- ``min_zmp_margin_m``: the smallest signed distance of the measured ZMP (the centre of pressure of
  the sole contact forces) to the edge of the actual support polygon (the hull of the sole boxes in
  contact), over every step with support;
- ``com_tracking_rms_m``: the RMS distance between the simulated CoM and the plan's CoM at the same time;
- ``max_foot_slip_m``: the largest horizontal drift of a sole box's centre within one contact (one
  stance of one foot); ``foot_slip_m`` lists each contact's;
- ``max_joint_speed_rad_s``: the largest measured joint speed;
- ``control_step_ms``: the controller's time per 10 ms tick (stabilizer, IK targets, the QP,
  integration; median, 99th percentile, max), the plan computed once before (``plan_ms``).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .balance import CONTACT_N
from .balance_report import FALL_HEIGHT, _intervals
from .walk import WalkRun

__all__ = ["GOALS", "LANDING_TOL", "LANDING_WAIT", "summary", "save_log", "plot_walk", "render_walk"]

LANDING_TOL = 0.05  # [m] a landed sole box's centre from the planned one (a third of the sole's length)
LANDING_EARLY = 0.05  # [s] a foot may touch down this much before its planned touch-down
LANDING_WAIT = 0.05  # [s] the landed position is read this long after the first contact

#: the issue's goals: (summary key, comparison, bound, only for straight walks)
GOALS = (
    ("fell", "==", False, False),
    ("steps_completed", "==", "steps", False),
    ("mean_speed_m_s", ">=", 0.1, True),
    ("min_zmp_margin_m", ">=", 0.010, False),
    ("max_foot_slip_m", "<=", 0.005, False),
    ("control_step_median_ms", "<=", 2.0, False),
    ("wall_s", "<", 120.0, False),
)


def _box_centre(run: WalkRun, side: int, T: np.ndarray) -> np.ndarray:
    return run.plan.soles[side].world_points(T)[:, :2].mean(axis=0)


def _heading(run: WalkRun) -> np.ndarray:
    """The initial feet's mean heading (2,), a unit vector on the floor."""
    a, b = _yaw(run.plan.left[0]), _yaw(run.plan.right[0])
    h = np.array([math.cos(a) + math.cos(b), math.sin(a) + math.sin(b)])
    return h / np.linalg.norm(h)


def _yaw(T: np.ndarray) -> float:
    return math.atan2(T[1, 0], T[0, 0])


def fall_time(run: WalkRun) -> float | None:
    """[s] when the robot fell (None: never): the base first below :data:`FALL_HEIGHT` of its
    standing height, or a body other than the soles first on the floor, whichever came first."""
    low = np.flatnonzero(run.q[:, 2] < FALL_HEIGHT * run.base_height0)
    times = [float(run.t[low[0]])] if len(low) else []
    if run.other_contacts:
        times.append(run.other_contact_t if run.other_contact_t is not None else float(run.t[0]))
    return min(times) if times else None


def steps_completed(run: WalkRun) -> int:
    """The planned steps completed in a row from the first (see the module docstring)."""
    return len(landing_errors(run))


def landing_errors(run: WalkRun) -> list[float]:
    """Per completed step (in a row from the first), the landed sole box centre's horizontal
    distance from the planned one [m] (the open-loop base drifts: the error grows step by step)."""
    contact = run.forces[:, :, 2] > CONTACT_N
    t_fall = fall_time(run)
    done: list[float] = []
    window = run.plan.params.double_support
    for step in run.plan.steps:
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


def contact_slips(run: WalkRun) -> list[float]:
    """Each contact's largest horizontal drift of its sole box centre [m], in time order."""
    out = []
    for side in range(2):
        for a, b in _intervals(run.forces[:, side, 2] > CONTACT_N):
            p = run.sole_pos[a:b, side, :2]
            out.append((float(run.t[a]), float(np.linalg.norm(p - p[0], axis=1).max())))
    return [s for _, s in sorted(out)]


def _contact_events(run: WalkRun) -> tuple[float | None, float | None]:
    """The first lift-off and the last touch-down [s] (measured contact changes after the first 0.1 s)."""
    late = run.t > 0.1
    lift, land = [], []
    for side in range(2):
        c = run.forces[:, side, 2] > CONTACT_N
        change = np.flatnonzero((c[1:] != c[:-1]) & late[1:]) + 1
        lift += [run.t[i] for i in change if not c[i]]
        land += [run.t[i] for i in change if c[i]]
    return (min(lift) if lift else None), (max(land) if land else None)


def _com_plan_at(run: WalkRun, t: np.ndarray) -> np.ndarray:
    i = np.clip(np.rint(t / run.plan.dt).astype(int), 0, len(run.plan) - 1)
    return run.plan.com[i]


def summary(run: WalkRun, wall_s: float | None = None) -> dict:
    """The walk's numbers (see the module docstring) and the goals, each with ``passed``."""
    s = run.settings
    supported = np.isfinite(run.polygon_margin)
    fell = bool(fall_time(run) is not None or run.other_contacts)
    distance = float((run.q[-1, :2] - run.q[0, :2]) @ _heading(run))
    t_lift, t_land = _contact_events(run)
    speed = distance / (t_land - t_lift) if t_lift is not None and t_land is not None and t_land > t_lift else None
    in_plan = run.t <= run.plan.duration
    err = np.linalg.norm(run.com[in_plan] - _com_plan_at(run, run.t[in_plan]), axis=1)
    slips = contact_slips(run)
    landings = landing_errors(run)
    ms = run.control_s * 1e3
    out: dict[str, Any] = {
        "steps_planned": len(run.plan.steps),
        "steps_completed": len(landings),
        "landing_error_m": landings,
        "max_landing_error_m": max(landings) if landings else None,
        "fell": fell,
        "fall_time_s": fall_time(run),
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
        "control_step_median_ms": float(np.median(ms)),
        "plan_ms": run.plan_s * 1e3,
        "qp_failures": int(np.sum(~run.qp_ok)),
        "planned_min_zmp_margin_m": run.plan.min_margin,
        "simulated_s": float(run.t[-1]),
        "other_contacts": list(run.other_contacts),
        "walk": {
            "steps": s.steps,
            "step_length_m": s.step_length,
            "turn_deg": s.turn_deg,
            "step_duration_s": s.step_duration,
            "double_support_s": s.double_support,
            "width_m": s.step_width,
        },
        "feedback": {
            "zmp_gain": s.zmp_gain,
            "com_fb_gain": s.com_fb_gain,
            "dcm_gain": s.dcm_gain,
            "dcm_filter": s.dcm_filter,
        },
    }
    if wall_s is not None:
        out["wall_s"] = float(wall_s)
    straight = s.turn_deg == 0.0 and s.step_length > 0.0
    goals = {}
    for key, op, bound, straight_only in GOALS:
        if (straight_only and not straight) or key not in out:
            continue
        b = len(run.plan.steps) if bound == "steps" else bound
        v = out[key]
        if op == "==":
            ok = v == b
        else:
            ok = v is not None and (v >= b if op == ">=" else v <= b if op == "<=" else v < b)
        goals[key] = {"goal": f"{op} {b}", "op": op, "bound": b, "value": v, "passed": bool(ok)}
    out["goals"] = goals
    out["passed"] = all(g["passed"] for g in goals.values())
    return out


def save_log(run: WalkRun, path) -> Path:
    """``walk_log.npz``: per 1 ms physics step ``t`` (S,), ``q`` (S, 38), ``base_pose`` (S, 6) (x, y,
    z, yaw, pitch, roll), ``com`` (S, 3), ``zmp`` (S, 2) measured, ``zmp_plan`` (S, 2), ``forces``
    (S, 2, 3) on the left and right sole, ``sole_pos`` (S, 2, 3), ``sole_pose`` (S, 2, 4, 4) of the
    sole boxes, ``margin`` (S,), ``joint_speed`` and ``torque`` (S, 32) in ``actuated`` order; per
    IK tick ``tick_t``, ``q_ref``, ``com_plan``, ``com_cmd``, ``com_ref``, ``dcm_plan``, ``dcm_meas``,
    ``control_s``; the plan's ``plan_t``, ``plan_com``, ``plan_zmp``, ``plan_left``, ``plan_right``,
    ``plan_contact``; ``model`` the icub-models robot walked. World frame, SI units."""
    path = Path(path)
    p = run.plan
    i = np.clip(np.rint(run.t / p.dt).astype(int), 0, len(p) - 1)
    np.savez_compressed(
        path,
        t=run.t,
        q=run.q,
        base_pose=run.q[:, :6],
        com=run.com,
        zmp=run.zmp,
        zmp_plan=p.zmp[i],
        forces=run.forces,
        sole_pos=run.sole_pos,
        sole_pose=run.sole_pose,
        margin=run.polygon_margin,
        joint_speed=run.joint_speed,
        torque=run.torque,
        actuated=np.array(run.actuated),
        tick_t=run.tick_t,
        q_ref=run.q_ref,
        com_plan=run.com_plan,
        com_cmd=run.com_cmd,
        com_ref=run.com_ref,
        dcm_plan=run.dcm_plan,
        dcm_meas=run.dcm_meas,
        control_s=run.control_s,
        plan_t=p.t,
        plan_com=p.com,
        plan_zmp=p.zmp,
        plan_left=p.left,
        plan_right=p.right,
        plan_contact=p.contact,
        base_height0=run.base_height0,
        model=run.settings.model,
    )
    return path


def plot_walk(run: WalkRun, summary_: dict | None = None):
    """A 2 x 2 figure: footprints with the planned and measured ZMP and the CoM from above; the CoM
    against the plan; the sole forces; the ZMP margin."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    s = summary_ or summary(run)
    p = run.plan
    fig, axes = plt.subplots(2, 2, figsize=(13, 9))
    ax = axes[0, 0]
    prints = [("l", p.left[0]), ("r", p.right[0])] + [(st.side, st.pose) for st in p.steps]
    for side, T in prints:
        k = 0 if side == "l" else 1
        pts = p.soles[k].world_points(T)[:, :2]
        hull = pts[np.argsort(np.arctan2(*(pts - pts.mean(0)).T[::-1]))]
        ax.add_patch(Polygon(hull, closed=True, fill=False, ec="tab:blue" if k == 0 else "tab:red", lw=1))
    ok = np.isfinite(run.zmp[:, 0])
    ax.plot(run.zmp[ok, 0], run.zmp[ok, 1], ".", ms=0.8, color="0.55", label="ZMP (measured)")
    ax.plot(p.zmp[:, 0], p.zmp[:, 1], "-", color="tab:orange", lw=1, label="ZMP (planned)")
    ax.plot(run.com[:, 0], run.com[:, 1], "k-", lw=1, label="CoM (simulated)")
    ax.plot(p.com[:, 0], p.com[:, 1], "--", color="tab:green", lw=1, label="CoM (planned)")
    ax.set_aspect("equal")
    ax.invert_xaxis()
    ax.set(xlabel="x [m] (world; the robot starts facing -x)", ylabel="y [m]", title="Footprints, ZMP and CoM")
    ax.legend(fontsize=7, loc="best")
    ax = axes[0, 1]
    for k, (name, c) in enumerate((("x", "tab:purple"), ("y", "tab:cyan"))):
        ax.plot(p.t, p.com[:, k], "--", color=c, lw=1, label=f"CoM {name} planned")
        ax.plot(run.t, run.com[:, k], "-", color=c, lw=0.8, label=f"CoM {name} simulated")
    rms = s["com_tracking_rms_m"] * 1e3
    ax.set(xlabel="t [s]", ylabel="[m]", title=f"CoM against the plan (RMS error {rms:.1f} mm)")
    ax.legend(fontsize=7)
    ax = axes[1, 0]
    ax.plot(run.t, run.forces[:, 0, 2], color="tab:blue", lw=0.7, label="left sole")
    ax.plot(run.t, run.forces[:, 1, 2], color="tab:red", lw=0.7, label="right sole")
    for k, c in ((0, "tab:blue"), (1, "tab:red")):
        for a, b in _intervals(~p.contact[:, k]):
            ax.axvspan(p.t[a], p.t[min(b, len(p) - 1)], color=c, alpha=0.08, lw=0)
    ax.set(xlabel="t [s]", ylabel="vertical force [N]", title="Sole contact forces (shaded: planned swing)")
    ax.legend(fontsize=7)
    ax = axes[1, 1]
    ax.plot(run.t, np.where(np.isfinite(run.polygon_margin), run.polygon_margin, np.nan) * 1e3, lw=0.6)
    ax.plot(p.t, p.margin * 1e3, "--", color="tab:orange", lw=0.8, label="planned")
    ax.axhline(10, color="tab:red", ls="--", lw=1, label="goal 10 mm")
    m = s["min_zmp_margin_m"]
    ax.set(
        xlabel="t [s]",
        ylabel="[mm]",
        title=f"Measured ZMP margin (min {m * 1e3 if m is not None else float('nan'):.1f} mm)",
    )
    ax.legend(fontsize=7)
    failed = [k for k, g in s["goals"].items() if not g["passed"]]
    verdict = "goals met" if not failed else "MISSED: " + ", ".join(failed)
    fig.suptitle(
        f"The official iCub walking in MuJoCo: {s['steps_completed']}/{s['steps_planned']} steps, "
        f"{s['distance_m']:.2f} m, {(s['mean_speed_m_s'] or 0.0):.3f} m/s ({verdict})"
    )
    fig.tight_layout()
    return fig


def render_walk(sim, run: WalkRun, path, fps: float = 10.0, speed: float = 1.0, size=(480, 360)) -> Path:
    """A GIF of the walk from the following camera (``run`` logged with ``keep_qpos=True``)."""
    from .render import save_gif

    if run.qpos is None:
        raise ValueError("the walk kept no MuJoCo states: run it with keep_qpos=True")
    stamps = np.arange(run.t[0], run.t[-1] + 1e-9, speed / fps)
    frames = []
    for r in np.searchsorted(run.t, stamps).clip(0, len(run.t) - 1):
        sim.data.qpos[:] = run.qpos[r]
        sim.mujoco.mj_forward(sim.model, sim.data)
        frames.append(sim.render(*size))
    return save_gif(frames, path, fps)
