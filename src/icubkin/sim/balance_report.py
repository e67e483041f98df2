"""What a balance run measured: ``summary.json``'s numbers, the ``.npz`` log, the plots and the GIF.

Definitions (world frame, SI units; "in contact" = the floor's vertical force on a sole above
:data:`CONTACT_N`):

- ``fell``: the base (``root_link``'s origin) ever below :data:`FALL_HEIGHT` of its standing height,
  or any body other than the soles ever touching the floor;
- ``min_zmp_margin_m``: the smallest signed distance of the ZMP (the centre of pressure of every sole
  contact force, on the floor) to the edge of the measured support polygon (the convex hull of the
  sole boxes in contact), over every physics step (1 ms) with support;
- ``single_support_s``: the time with exactly one sole in contact;
- ``max_com_error_m``: the largest distance between the simulated robot's CoM and the reference
  robot's (what the IK planned), over the run;
- ``max_foot_slip_m``: the largest horizontal drift of a sole box's centre while it stays in contact
  (measured from where each contact began);
- ``max_joint_speed_rad_s``: the largest measured joint speed;
- ``constraint_violations``: the IK ticks at which the reference broke a hard constraint (joint
  position or velocity limits, iKin's arm rows, self-collision, the CoM in the support polygon) by
  more than 1e-6, plus the ticks whose QP had no solution.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .balance import CONTACT_N, BalanceRun

__all__ = [
    "GOALS",
    "STILLS",
    "summary",
    "save_log",
    "plot_balance",
    "render_balance",
    "render_stills",
    "stills",
    "FALL_HEIGHT",
]

FALL_HEIGHT = 0.6  # fraction of the standing base height
VIOLATION_TOL = 1e-6  # [rad or m]

#: the issue's goals: (summary key, comparison, bound)
GOALS = (
    ("fell", "==", False),
    ("min_zmp_margin_m", ">=", 0.010),
    ("single_support_s", ">=", 2.0),
    ("max_foot_slip_m", "<=", 0.002),
    ("constraint_violations", "==", 0),
)


def _intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    """``[start, stop)`` index runs where ``mask`` is true."""
    m = np.r_[False, mask, False].astype(np.int8)
    d = np.diff(m)
    return list(zip(np.nonzero(d == 1)[0], np.nonzero(d == -1)[0]))


def foot_slip(run: BalanceRun) -> float:
    """The largest horizontal drift of a sole centre within one contact [m]."""
    worst = 0.0
    for side in range(2):
        for a, b in _intervals(run.forces[:, side, 2] > CONTACT_N):
            p = run.sole_pos[a:b, side, :2]
            worst = max(worst, float(np.linalg.norm(p - p[0], axis=1).max()))
    return worst


def _plan_per_step(run: BalanceRun) -> np.ndarray:
    """The reference CoM (S, 3) held over each tick's physics steps."""
    idx = np.searchsorted(run.tick_t, run.t, side="right") - 1
    return run.com_plan[np.clip(idx, 0, len(run.tick_t) - 1)]


def summary(run: BalanceRun, wall_s: float | None = None) -> dict:
    """The run's numbers (see the module docstring) and the goals, each with ``passed``."""
    contact = run.forces[:, :, 2] > CONTACT_N
    supported = np.isfinite(run.polygon_margin)
    height = run.q[:, 2]
    fell = bool(np.any(height < FALL_HEIGHT * run.base_height0) or run.other_contacts)
    dt = float(np.median(np.diff(run.t))) if len(run.t) > 1 else 0.0
    viol = int(np.sum(run.violation > VIOLATION_TOL) + np.sum(~run.qp_ok))
    out: dict[str, Any] = {
        "fell": fell,
        "min_zmp_margin_m": float(run.polygon_margin[supported].min()) if supported.any() else None,
        "steps_without_support": int(np.sum(~supported)),
        "single_support_s": float(np.sum(contact.sum(axis=1) == 1) * dt),
        "max_com_error_m": float(np.linalg.norm(run.com - _plan_per_step(run), axis=1).max()),
        "max_foot_slip_m": foot_slip(run),
        "max_joint_speed_rad_s": float(np.abs(run.joint_speed).max()),
        "constraint_violations": viol,
        "max_constraint_violation": float(run.violation.max()),
        "reach_m": run.hand_reach,
        "squat": dict(run.squat),
        "min_base_height_m": float(height.min()),
        "standing_base_height_m": run.base_height0,
        "max_torque_fraction": float(np.abs(run.torque / run.torque_limits).max()),
        "simulated_s": float(run.t[-1]) if len(run.t) else 0.0,
        "other_contacts": list(run.other_contacts),
        "phases": [
            {"name": p.name, "start_s": float(run.t[run.phase == k][0]), "end_s": float(run.t[run.phase == k][-1])}
            for k, p in enumerate(run.phases)
            if np.any(run.phase == k)
        ],
    }
    if wall_s is not None:
        out["wall_s"] = float(wall_s)
    goals = {}
    for key, op, bound in GOALS:
        v = out[key]
        ok = v is not None and (v == bound if op == "==" else v >= bound if op == ">=" else v <= bound)
        goals[key] = {"goal": f"{op} {bound}", "value": v, "passed": bool(ok)}
    out["goals"] = goals
    out["passed"] = all(g["passed"] for g in goals.values())
    return out


def save_log(run: BalanceRun, path, every: int = 10) -> Path:
    """The ``.npz`` log, one row per ``every`` physics steps (10: at the IK's 100 Hz; the summary's
    numbers come from every step): ``t`` (S,), ``q`` (S, 38), ``base_pose`` (S, 6) (x, y, z, yaw,
    pitch, roll), ``com`` (S, 3), ``zmp`` (S, 2), ``forces`` (S, 2, 3) on the left and right sole,
    ``sole_pos`` (S, 2, 3), ``margin`` (S,), ``joint_speed`` and ``torque`` (S, 32) in ``actuated``
    order, ``phase`` (S,) with ``phase_names``, and the reference (``tick_t``, ``q_ref``,
    ``com_ref``, ``com_plan``) per IK tick. World frame, SI units."""
    path = Path(path)
    k = slice(None, None, max(1, int(every)))
    np.savez_compressed(
        path,
        t=run.t[k],
        q=run.q[k],
        base_pose=run.q[k, :6],
        com=run.com[k],
        zmp=run.zmp[k],
        forces=run.forces[k],
        sole_pos=run.sole_pos[k],
        margin=run.polygon_margin[k],
        joint_speed=run.joint_speed[k],
        torque=run.torque[k],
        phase=run.phase[k],
        phase_names=np.array([p.name for p in run.phases]),
        tick_t=run.tick_t,
        q_ref=run.q_ref,
        com_ref=run.com_ref,
        com_plan=run.com_plan,
        actuated=np.array(run.actuated),
    )
    return path


def _phase_bands(ax, run: BalanceRun) -> None:
    for k, p in enumerate(run.phases):
        ts = run.t[run.phase == k]
        if len(ts) and p.support == "left":
            ax.axvspan(ts[0], ts[-1], color="0.9", lw=0)


def plot_balance(run: BalanceRun, summary_: dict | None = None):
    """A 2 x 2 figure: the CoM and ZMP over the feet (top view); the ZMP margin; the sole forces; the
    joint speeds and torques (single support shaded)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = summary_ or summary(run)
    fig, axes = plt.subplots(2, 2, figsize=(12, 8.5))
    ax = axes[0, 0]
    for side, colour in ((0, "tab:blue"), (1, "tab:red")):
        p = run.sole_pos[0, side]
        ax.add_patch(plt.Rectangle((p[0] - 0.08, p[1] - 0.036), 0.16, 0.072, fill=False, ec=colour, lw=1.5))
    ok = np.isfinite(run.zmp[:, 0])
    ax.plot(run.zmp[ok, 0], run.zmp[ok, 1], ".", ms=1, color="0.55", label="ZMP (contact forces)")
    ax.plot(run.com[:, 0], run.com[:, 1], "k-", lw=1.2, label="CoM (simulated)")
    ax.plot(run.com_ref[:, 0], run.com_ref[:, 1], "--", color="tab:green", lw=1, label="CoM (scripted)")
    ax.set_aspect("equal")
    ax.invert_xaxis()  # the robot faces -x: forward is up-left, as seen from above behind it
    ax.set(xlabel="x [m] (world; the robot faces -x)", ylabel="y [m]", title="CoM and ZMP over the soles")
    ax.legend(fontsize=8, loc="best")
    ax = axes[0, 1]
    _phase_bands(ax, run)
    m = np.where(np.isfinite(run.polygon_margin), run.polygon_margin, np.nan)
    ax.plot(run.t, m * 1e3, lw=0.8)
    ax.axhline(10, color="tab:red", ls="--", lw=1, label="goal 10 mm")
    ax.set(xlabel="t [s]", ylabel="ZMP margin [mm]", title=f"ZMP margin (min {s['min_zmp_margin_m'] * 1e3:.1f} mm)")
    ax.legend(fontsize=8)
    ax = axes[1, 0]
    _phase_bands(ax, run)
    ax.plot(run.t, run.forces[:, 0, 2], label="left sole", color="tab:blue", lw=0.8)
    ax.plot(run.t, run.forces[:, 1, 2], label="right sole", color="tab:red", lw=0.8)
    title = f"Sole forces ({s['single_support_s']:.2f} s on one foot)"
    ax.set(xlabel="t [s]", ylabel="vertical force [N]", title=title)
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    _phase_bands(ax, run)
    ax.plot(run.t, np.abs(run.joint_speed).max(axis=1), lw=0.8, label="max |joint speed| [rad/s]")
    ax.plot(run.t, np.abs(run.torque / run.torque_limits).max(axis=1), lw=0.8, label="max |torque| / limit")
    ax.set(xlabel="t [s]", title="Joint speeds and torques")
    ax.legend(fontsize=8)
    verdict = "passed" if s["passed"] else "FAILED: " + ", ".join(k for k, g in s["goals"].items() if not g["passed"])
    fig.suptitle(f"The official iCub balancing in MuJoCo ({verdict}); grey: single support")
    fig.tight_layout()
    return fig


def render_balance(sim, run: BalanceRun, path, fps: float = 12.0, speed: float = 2.0, size=(480, 360)) -> Path:
    """A GIF of the run from the tracking camera (``run`` logged with ``keep_qpos=True``)."""
    from .render import save_gif

    if run.qpos is None:
        raise ValueError("the run kept no MuJoCo states: run it with keep_qpos=True")
    stamps = np.arange(run.t[0], run.t[-1] + 1e-9, speed / fps)
    rows = np.searchsorted(run.t, stamps).clip(0, len(run.t) - 1)
    frames = []
    for r in rows:
        sim.data.qpos[:] = run.qpos[r]
        sim.mujoco.mj_forward(sim.model, sim.data)
        frames.append(sim.render(*size))
    return save_gif(frames, path, fps)


#: the moments :func:`render_stills` shows: (phase name, fraction of the phase)
STILLS = (("stand", 0.5), ("hold on one foot", 0.5), ("hold the reach", 1.0), ("squat", 1.0))


def stills(sim, run: BalanceRun, size=(400, 300)) -> np.ndarray:
    """A 2 x 2 sheet (RGB, uint8) of the run's key moments (:data:`STILLS`), each labelled with its
    phase and time."""
    from PIL import Image, ImageDraw

    if run.qpos is None:
        raise ValueError("the run kept no MuJoCo states: run it with keep_qpos=True")
    names = [p.name for p in run.phases]
    sheet = Image.new("RGB", (2 * size[0], 2 * size[1]))
    for i, (phase, frac) in enumerate(STILLS):
        rows = np.nonzero(run.phase == names.index(phase))[0]
        r = rows[min(len(rows) - 1, int(frac * len(rows)))]
        sim.data.qpos[:] = run.qpos[r]
        sim.mujoco.mj_forward(sim.model, sim.data)
        tile = Image.fromarray(sim.render(*size))
        ImageDraw.Draw(tile).text((8, 6), f"{phase}, t = {run.t[r]:.1f} s", fill=(255, 255, 255))
        sheet.paste(tile, ((i % 2) * size[0], (i // 2) * size[1]))
    return np.asarray(sheet)


def render_stills(sim, run: BalanceRun, path, size=(400, 300)) -> Path:
    """:func:`stills` written as a PNG at ``path``."""
    from .render import save_png

    return save_png(stills(sim, run, size), path)
