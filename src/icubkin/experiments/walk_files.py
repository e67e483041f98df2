"""A walk's files: ``walk_log.npz`` (:func:`save_log`), ``walk.png`` (:func:`plot_walk`); the GIF is
:func:`.render.render_run`'s.

The log is one instant per row: every quantity of a physics row (the joints, the base, the CoM, the
contacts, the ZMP, the soles) describes the state at the same time ``t``. World frame, SI units.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .metrics import intervals

__all__ = ["save_log", "plot_walk", "save_plot"]


def save_log(run, path) -> Path:
    """``walk_log.npz``: per 1 ms physics step ``t`` (S,), ``q`` (S, nq), ``base_pose`` (S, 6) (x, y,
    z, yaw, pitch, roll), ``com`` (S, 3), ``zmp`` (S, 2) measured, ``zmp_plan`` (S, 2), ``forces``
    (S, 2, 3) on the left and right sole, ``sole_pos`` (S, 2, 3), ``sole_pose`` (S, 2, 4, 4) of the
    sole boxes, ``margin`` (S,), ``joint_speed`` and ``torque`` (S, n) in ``actuated`` order; per
    controller tick ``tick_t``, ``q_ref``, ``com_plan``, ``com_cmd``, ``com_ref``, ``dcm_plan``,
    ``dcm_meas``, ``control_s``, the estimate ``base_est`` (T, 6), ``com_est`` (T, 3), ``com_vel_est``
    (T, 3), ``contact_est`` (T, 2) beside the truth; the plan's ``plan_t``, ``plan_com``, ``plan_zmp``, ``plan_left``,
    ``plan_right``, ``plan_contact``, ``plan_soles`` (2, k, 3) the contact boxes' points in the sole
    frames ``sole_frames`` (2,); ``model`` the robot walked, ``estimator``; the footsteps as walked
    (after any step adjustment) ``steps_side`` (n,), ``steps_pose`` (n, 4, 4), ``steps_time`` (n, 2)
    (lift-off, touch-down), and as first planned ``planned_steps_pose`` (n, 4, 4); the pushes
    ``push_t``, ``push_force``, ``push_duration``, ``push_direction`` (:func:`_pushes`). World frame, SI units."""
    path = Path(path)
    p = run.plan
    tree = run.robot.tree
    q_ref = run.ticks("q_ref")
    np.savez_compressed(
        path,
        t=run.t,
        q=run.q,
        base_pose=run.q[:, :6],
        com=run.com,
        zmp=run.zmp,
        zmp_plan=run.planned("zmp", run.t),
        forces=run.forces,
        sole_pos=run.sole_pos,
        sole_pose=run.sole_pose,
        margin=run.polygon_margin,
        joint_speed=run.joint_speed,
        torque=run.torque,
        actuated=np.array(run.actuated),
        tick_t=run.ticks("t"),
        q_ref=q_ref,
        com_plan=run.ticks("com_plan"),
        com_cmd=run.ticks("com_cmd"),
        com_ref=np.array([tree.com(q) for q in q_ref]),
        dcm_plan=run.ticks("dcm_plan"),
        dcm_meas=run.ticks("dcm_meas"),
        base_est=run.ticks("base_est"),
        com_est=run.ticks("com_est"),
        com_vel_est=run.ticks("com_vel_est"),
        contact_est=run.ticks("contact_est"),
        control_s=run.log.control_s,
        plan_t=p.t,
        plan_com=p.com,
        plan_zmp=p.zmp,
        plan_left=p.left,
        plan_right=p.right,
        plan_contact=p.contact,
        plan_soles=np.array([sole.points for sole in p.soles]),
        sole_frames=np.array([f.sole for f in run.robot.feet]),
        base_height0=run.base_height0,
        model=run.robot.name,
        robot=run.settings.robot,
        estimator=run.estimator,
        steps_side=np.array([st.side for st in run.steps]),
        steps_pose=np.array([st.pose for st in run.steps]),
        steps_time=np.array([[st.t_start, st.t_end] for st in run.steps]),
        planned_steps_pose=np.array([st.pose for st in p.steps]),
        **_pushes(run),
    )
    return path


def _pushes(run) -> dict[str, Any]:
    """The pushes for the log: ``push_t`` (k,) [s], ``push_force`` (k,) [N], ``push_duration`` (k,)
    [s], ``push_direction`` (k, 2) world-frame unit vectors."""
    pushes = run.settings.disturbances.pushes
    heading = _start_heading(run)
    angles = [heading + np.radians(push.direction_deg) for push in pushes]
    return {
        "push_t": np.array([push.t for push in pushes], dtype=float),
        "push_force": np.array([push.force for push in pushes], dtype=float),
        "push_duration": np.array([push.duration for push in pushes], dtype=float),
        "push_direction": np.array([[np.cos(a), np.sin(a)] for a in angles], dtype=float).reshape(-1, 2),
    }


def _footprint(ax, p, side: str, T, **style) -> None:
    from matplotlib.patches import Polygon

    k = 0 if side == "l" else 1
    pts = p.soles[k].world_points(T)[:, :2]
    hull = pts[np.argsort(np.arctan2(*(pts - pts.mean(0)).T[::-1]))]
    ax.add_patch(Polygon(hull, closed=True, fill=False, ec="tab:blue" if k == 0 else "tab:red", **style))


def _footprints_panel(ax, run) -> None:
    p = run.plan
    walked = run.steps
    for side, T in [("l", p.left[0]), ("r", p.right[0])] + [(st.side, st.pose) for st in walked]:
        _footprint(ax, p, side, T, lw=1)
    moved = [st for st, w in zip(p.steps, walked) if np.abs(st.pose[:2, 3] - w.pose[:2, 3]).max() > 1e-6]
    for st in moved:  # where the plan had them before the step adjustment moved them
        _footprint(ax, p, st.side, st.pose, lw=0.8, ls=":")
    dcm = run.ticks("dcm_meas")
    if len(dcm):
        ax.plot(dcm[:, 0], dcm[:, 1], "-", color="tab:purple", lw=0.7, label="DCM (estimated)")
    for push in run.settings.disturbances.pushes:
        i = int(np.clip(np.searchsorted(run.t, push.t), 0, len(run.t) - 1))
        start, heading = run.com[i, :2], _start_heading(run) + np.radians(push.direction_deg)
        d = 0.1 * np.array([np.cos(heading), np.sin(heading)])
        ax.annotate("", xy=start + d, xytext=start, arrowprops=dict(arrowstyle="->", color="tab:red", lw=1.5))
    if moved:
        ax.plot([], [], ":", color="0.3", label=f"planned before adjustment ({len(moved)} moved)")
    ok = np.isfinite(run.zmp[:, 0])
    ax.plot(run.zmp[ok, 0], run.zmp[ok, 1], ".", ms=0.8, color="0.55", label="ZMP (measured)")
    zmp_plan, com_plan = run.planned("zmp", run.t), run.planned("com", run.t)  # the plan in force
    ax.plot(zmp_plan[:, 0], zmp_plan[:, 1], "-", color="tab:orange", lw=1, label="ZMP (planned)")
    ax.plot(run.com[:, 0], run.com[:, 1], "k-", lw=1, label="CoM (simulated)")
    ax.plot(com_plan[:, 0], com_plan[:, 1], "--", color="tab:green", lw=1, label="CoM (planned)")
    ax.set_aspect("equal")
    if p.left[0][0, 0] < 0.0:  # the robot faces -x (the iCub): forward is up the page seen from behind
        ax.invert_xaxis()
    ax.set(xlabel="x [m] (world)", ylabel="y [m]", title="Footprints, ZMP and CoM")
    ax.legend(fontsize=7, loc="best")


def _start_heading(run) -> float:
    """[rad] the walking direction at the start (the mean of the initial soles' x axes): pushes'
    directions are measured from it."""
    a, b = run.plan.left[0], run.plan.right[0]
    return float(np.arctan2(a[1, 0] + b[1, 0], a[0, 0] + b[0, 0]))


def plot_walk(run, summary: dict):
    """A 2 x 2 figure: footprints with the planned and measured ZMP and the CoM from above; the CoM
    against the plan; the sole forces; the ZMP margin."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s, p = summary, run.plan
    fig, axes = plt.subplots(2, 2, figsize=(13, 9))
    _footprints_panel(axes[0, 0], run)
    ax = axes[0, 1]
    com_plan = run.planned("com", run.t)
    for k, (name, c) in enumerate((("x", "tab:purple"), ("y", "tab:cyan"))):
        ax.plot(run.t, com_plan[:, k], "--", color=c, lw=1, label=f"CoM {name} planned")
        ax.plot(run.t, run.com[:, k], "-", color=c, lw=0.8, label=f"CoM {name} simulated")
    rms = s["com_tracking_rms_m"] * 1e3
    ax.set(xlabel="t [s]", ylabel="[m]", title=f"CoM against the plan (RMS error {rms:.1f} mm)")
    ax.legend(fontsize=7)
    ax = axes[1, 0]
    ax.plot(run.t, run.forces[:, 0, 2], color="tab:blue", lw=0.7, label="left sole")
    ax.plot(run.t, run.forces[:, 1, 2], color="tab:red", lw=0.7, label="right sole")
    for k, c in ((0, "tab:blue"), (1, "tab:red")):
        for a, b in intervals(~p.contact[:, k]):
            ax.axvspan(p.t[a], p.t[min(b, len(p) - 1)], color=c, alpha=0.08, lw=0)
    ax.set(xlabel="t [s]", ylabel="vertical force [N]", title="Sole contact forces (shaded: planned swing)")
    ax.legend(fontsize=7)
    ax = axes[1, 1]
    ax.plot(run.t, np.where(np.isfinite(run.polygon_margin), run.polygon_margin, np.nan) * 1e3, lw=0.6)
    ax.plot(p.t, p.margin * 1e3, "--", color="tab:orange", lw=0.8, label="planned")
    ax.axhline(10, color="tab:red", ls="--", lw=1, label="goal 10 mm")
    m = s["min_zmp_margin_m"]
    least = m * 1e3 if m is not None else float("nan")
    ax.set(xlabel="t [s]", ylabel="[mm]", title=f"Measured ZMP margin (min {least:.1f} mm)")
    ax.legend(fontsize=7)
    failed = [k for k, g in s["goals"].items() if not g["passed"]]
    verdict = "goals met" if not failed else "MISSED: " + ", ".join(failed)
    fig.suptitle(
        f"{run.robot.name} walking in MuJoCo: {s['steps_completed']}/{s['steps_planned']} steps, "
        f"{s['distance_m']:.2f} m, {(s['mean_speed_m_s'] or 0.0):.3f} m/s ({verdict})"
    )
    fig.tight_layout()
    return fig


def save_plot(run, summary: dict, path) -> Path:
    plot_walk(run, summary).savefig(path, dpi=110)
    return Path(path)
