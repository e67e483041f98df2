"""The seed's Figure 6.9: a point out of reach, for the controller, NR_JL and the default IK.

The target is the goal moved 1 m forward (-x); no hand can come closer than the
distance to the sphere the summed link lengths reach (``reach_bound`` of the
compiled chain). Root frame (x backward, y to the robot's right, z up), metres.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

import icubkin

from ...control import ControllerParams, reach
from ...ik.kdl import kdl_nr_jl
from ...robots.icub import reach_goal
from ..common import (
    ARM_TIP,
    SEED_GAIN,
    SEED_TIME_STEP,
    SEED_TOLERANCE,
    Experiment,
    Results,
    Settings,
    Tick,
    advance,
    arm,
    robot,
    start_q,
    weight_vector,
)
from ..document import Block, Figure, Heading, Para, Table
from ..formatting import FRAME, yes_no
from ..plotting import COLORS
from ..progress import Progress

__all__ = ["OutOfReachRun", "OutOfReachExperiment", "out_of_reach", "EXPERIMENT"]


@dataclass(frozen=True)
class OutOfReachRun:
    """label; distance: final hand-to-target distance [m]; closest: the smallest met on the way [m];
    success, reason (solver's); q (n,) final; path (S, 3) for the controller; hand (3,) final;
    solver and qdot_peak (largest commanded |qdot| [rad/s]) for the controller."""

    label: str
    distance: float
    closest: float
    success: bool
    reason: str
    q: np.ndarray = field(repr=False)
    hand: np.ndarray = field(repr=False)
    path: np.ndarray | None = field(repr=False, default=None)
    seconds: float = 0.0
    solver: str = ""
    qdot_peak: float = 0.0


@dataclass(frozen=True)
class OutOfReachExperiment:
    """target (4, 4); beyond [m]: how far it was moved from the goal; start_distance [m] from the start hand;
    bound_frozen / bound_free [m]: no hand can be closer (distance to the reach sphere, sum of link lengths)."""

    target: np.ndarray
    beyond: float
    start_distance: float
    bound_frozen: float
    bound_free: float
    runs: list[OutOfReachRun]


def _sphere_bound(chain, p, q_base=None) -> float:
    """Distance [m] from ``p`` (3,) to the sphere ``chain``'s tip cannot leave (its base at the pose ``q_base``)."""
    origin, r = icubkin.compile(chain).reach_bound()
    if q_base is not None:
        origin = (q_base @ np.append(origin, 1.0))[:3]
    return max(float(np.linalg.norm(p - origin)) - r, 0.0)


def out_of_reach(beyond: float = 1.0, max_steps: int = 1000, tick: Tick = None) -> OutOfReachExperiment:
    """Figure 6.9: the goal moved ``beyond`` metres forward; the controller, NR_JL and the default method."""
    a, rb = arm(), robot()
    target = reach_goal(a).copy()
    target[0, 3] -= beyond  # root x is backward: forward is -x
    p = target[:3, 3]
    q0 = start_q(0.3)
    jw = weight_vector(a)
    runs = []
    for solver in ("wdls", "dls"):
        t0 = time.perf_counter()
        log = reach(
            a,
            target,
            q0,
            ControllerParams(
                lam=0.1,
                time_step=SEED_TIME_STEP,
                gain=SEED_GAIN,
                tolerance=SEED_TOLERANCE,
                joint_weights=tuple(jw),
                method=solver,
                max_steps=max_steps,
            ),
        )
        runs.append(
            OutOfReachRun(
                f"controller ({solver}, \u03bb=0.1, {max_steps} steps)",
                float(log.pos_error[-1]),
                float(np.nanmin(log.pos_error)),
                bool(log.converged),
                "converged" if log.converged else "step budget",
                log.q[-1],
                log.poses[-1][:3, 3],
                log.poses[:, :3, 3],
                time.perf_counter() - t0,
                solver,
                float(np.nanmax(log.qdot_max)),
            )
        )
        advance(tick)
    t0 = time.perf_counter()
    res = kdl_nr_jl(a, target, q0, velocity=dict(method="wdls", lam=0.1, joint_weights=jw.tolist()))
    hand = a.fk(res.q)[:3, 3]
    runs.append(
        OutOfReachRun(
            "NR_JL (wdls, \u03bb=0.1, 100 iterations)",
            float(res.pos_error),
            float(res.pos_error),
            bool(res.success),
            str(res.reason),
            res.q,
            hand,
            None,
            time.perf_counter() - t0,
        )
    )
    advance(tick)
    for torso, w in (("frozen", jw), ("free", None)):
        t0 = time.perf_counter()
        res = a.ik(target, q0=q0, joint_weights=w)
        runs.append(
            OutOfReachRun(
                f"default, torso {torso}",
                float(res.pos_error),
                float(res.pos_error),
                bool(res.success),
                str(res.reason),
                res.q,
                a.fk(res.q)[:3, 3],
                None,
                time.perf_counter() - t0,
            )
        )
        advance(tick)
    sub = rb.chain(ARM_TIP, base="torso_yaw")
    T_yaw = rb.fk(rb.neutral(), "torso_yaw")
    return OutOfReachExperiment(
        target,
        beyond,
        float(np.linalg.norm(a.fk(q0)[:3, 3] - p)),
        _sphere_bound(sub, p, T_yaw),
        _sphere_bound(a, p),
        runs,
    )


def _arm_to_tree(q_arm) -> np.ndarray:
    """The tree's q (nq,) with the arm at ``q_arm`` (n,) and every other joint 0 (as the start)."""
    rb, a = robot(), arm()
    return rb.embed(q_arm, a.joint_names, q=rb.neutral())


def fig_out_of_reach(res: Results):
    from ...viz import draw_views, project

    o = res.out_of_reach
    best = min((r for r in o.runs if r.label.startswith("default")), key=lambda r: r.distance)
    ctrl = min((r for r in o.runs if r.path is not None), key=lambda r: r.qdot_peak)  # the smooth one
    fig = draw_views(
        robot(),
        _arm_to_tree(best.q),
        q_second=_arm_to_tree(ctrl.q),
        labels=(f"{best.label}: {best.distance:.3f} m away", f"{ctrl.label}: {ctrl.distance:.3f} m away"),
        targets=[o.target[:3, 3]],
        frame_name=FRAME,
        views=("front", "side", "top"),
        title=f"Figure 6.9: a target {o.beyond:g} m beyond the goal (\u2715), out of reach\n"
        f"(line: the hand's path under the {ctrl.solver} controller)",
    )
    for ax, view in zip(fig.axes, ("front", "side", "top")):
        p = project(ctrl.path[np.all(np.isfinite(ctrl.path), axis=1)], view)
        ax.plot(p[:, 0], p[:, 1], color=COLORS[ctrl.solver], lw=1.8, alpha=0.9)
    return fig


def section(res: Results) -> list[Block]:
    o = res.out_of_reach
    rows = [
        [r.label, f"{r.distance:.3f} m", f"{r.closest:.3f} m", yes_no(r.success), r.reason, f"{r.seconds:.2f} s"]
        for r in o.runs
    ]
    dfl = [r for r in o.runs if r.label.startswith("default")]
    ctrls = [r for r in o.runs if r.path is not None]
    jl = next(r for r in o.runs if r.label.startswith("NR_JL"))
    reasons = sorted({r.reason for r in dfl})
    best = min(o.runs, key=lambda r: r.distance)
    smooth = min(ctrls, key=lambda r: r.qdot_peak)
    return [
        Heading(2, "Figure 6.9: a point out of reach", "out-of-reach"),
        Para(
            f"The target is the goal moved {o.beyond:g} m forward; the hand starts {o.start_distance:.3f} m from it. "
            f"No hand can come closer than {o.bound_frozen:.3f} m with the torso frozen and {o.bound_free:.3f} m with "
            "it free (distance to the sphere the summed link lengths can reach, a bound that no real pose attains). "
            f"Controller: \u03bb 0.1, elbow 0.3 start, e = {SEED_TOLERANCE:g}, torso frozen; NR_JL as above."
        ),
        Para("\u201cHe nevertheless approaches the solution\u201d.", "seed"),
        Table(["method", "final distance", "closest on the way", "success", "reason", "time"], rows),
        Figure(
            "out_of_reach",
            f"The closest default solution ({min(dfl, key=lambda r: r.distance).label}, dark) "
            f"and where the {smooth.solver} controller "
            "ended (light; the line is its hand's path), with the target (\u2715).",
        ),
        Para(
            "Finding: the controller approaches, as the seed saw, and never converges: "
            + "; ".join(
                f"{r.label} {o.start_distance:.3f} m \u2192 {r.distance:.3f} m (peak |q\u0307| {r.qdot_peak:.0f} rad/s)"
                for r in ctrls
            )
            + f". NR_JL ends {jl.distance:.3f} m away ({jl.reason}"
            + ("; farther than it started" if jl.distance > o.start_distance else "")
            + "). The default method ends "
            + ", ".join(f"{r.distance:.3f} m away with the torso {r.label.split('torso ')[-1]}" for r in dfl)
            + f" and says why it failed: \u201c{'; '.join(reasons)}\u201d. Closest: {best.label} "
            f"({best.distance:.3f} m).",
            "finding",
        ),
    ]


def run(settings: Settings, res: Results, bar: Progress) -> OutOfReachExperiment:
    with bar.stage("a point out of reach (Fig. 6.9)", 5):
        return out_of_reach(max_steps=settings.max_steps, tick=bar)


EXPERIMENT = Experiment("out_of_reach", section, run, anchor="out-of-reach", figures={"out_of_reach": fig_out_of_reach})
