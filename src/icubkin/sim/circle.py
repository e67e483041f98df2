"""The seed's experiment closed: a circle, its joint trajectory, the simulated robot drawing it.

The seed (section 6.3) computed joint values for points of a circle with KDL and
sent them to its Webots iCub, whose hand did not draw the circle where KDL said.
:func:`simulate_circle` does the same on the MuJoCo iCub: each point's joint
values are commanded to the servos (a ramp of ``move_time``, then ``hold_time``
to settle) and the hand's position at the end of each hold is compared with the
kinematic model's hand for the same joint values. Any tree with the iCub's joint
names can be the simulated robot, e.g. the seed's Webots model
(:func:`icubkin.robots.icub.webots.webots_tree`), while the kinematic reference
stays ``icubkin.icub(frame)``: that is the seed's setting exactly.

Positions are in the base frame of the chosen iCub frame (``root``, ``seed``,
``webots``), metres. Nothing here imports MuJoCo until a simulation is made, or
matplotlib until a plot is.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..control.trajectories import circle
from ..errors import ModelError, ShapeError
from ..model.tree import Tree
from ..robots.icub.poses import REACH_ARM, TorsoMode, backward, reaching_q, torso_weights

if TYPE_CHECKING:  # for the annotations only: this module loads without .simulation (its functions import it)
    from .simulation import SimLog, Simulation

__all__ = [
    "REFERENCE_ARM",
    "reference_q",
    "CircleRun",
    "StepResponse",
    "circle_trajectory",
    "default_circle",
    "plot_circle",
    "plot_step",
    "simulate_circle",
    "step_response",
]

#: The arm configuration the default circle is centred on (each arm, radians): the seed's reach,
#: :data:`icubkin.robots.icub.REACH_ARM` (the same object).
REFERENCE_ARM = REACH_ARM
#: The tree's (or chain's) q with ``tip``'s arm at the seed's reach, the rest at ``clip(neutral())``:
#: :func:`icubkin.robots.icub.reaching_q` (the same function).
reference_q = reaching_q


def _icub(frame: str) -> Tree:
    from ..robots.icub import icub

    return icub(frame=frame)


def _vectors(frame: str) -> tuple[np.ndarray, np.ndarray]:
    """The robot's up and forward directions (3,) in ``frame``."""
    from ..robots.icub import FRAME_ROTATIONS, IcubFrame

    return FRAME_ROTATIONS[IcubFrame(frame)] @ np.array([0.0, 0.0, 1.0]), -backward(frame)


def default_circle(frame: str = "root", tip: str = "r_hand", radius: float = 0.05, n: int = 24) -> np.ndarray:
    """``n`` poses (n, 4, 4) of a circle in a vertical plane facing the robot, in front of the arm.

    The centre and the orientation are those of ``tip`` at :func:`~icubkin.robots.icub.reaching_q`
    (the seed drew on a plane in front of the iCub); the plane's normal is the robot's forward
    direction. :func:`icubkin.robots.icub.seed_circle` takes the backward one: for an even ``n``
    the same points, run the other way round from the opposite point (the numbers of
    docs/webots_model.md come from this order).
    """
    tree = _icub(frame)
    T = tree.fk(reaching_q(tree, tip), tip)
    return circle(T[:3, 3], radius, -backward(frame), T[:3, :3], n).poses


def circle_trajectory(
    poses, frame: str = "root", tip: str = "r_hand", *, freeze_torso: bool = True, q0=None, **ik_options
):
    """Joint values (P, n) of ``tip``'s chain for each pose, by ``chain.ik`` from the previous solution.

    The torso is frozen as in the seed (joint weight 0). Returns ``(q, chain, results)``.
    """
    chain = _icub(frame).chain(tip)
    if q0 is None:
        q0 = reaching_q(chain, tip)
    weights = torso_weights(chain, TorsoMode.FROZEN if freeze_torso else TorsoMode.FREE)
    out, results, q = [], [], np.asarray(q0, dtype=np.float64)
    for T in np.asarray(poses):
        res = chain.ik(T, q, joint_weights=weights, **ik_options)
        q = res.q
        out.append(q)
        results.append(res)
    return np.array(out), chain, results


@dataclass
class CircleRun:
    """A circle drawn by the simulated robot (positions in the base frame of ``frame``, metres).

    Attributes:
        targets: (P, 3) the circle's points. q: (P, n) the joint trajectory (``joint_names``).
        kinematic: (P, 3) the kinematic model's hand for each q (``icubkin.icub(frame)``).
        simulated: (P, 3) the simulated hand after each hold. settle_error: (P,) |simulated - kinematic|.
        target_error: (P,) |kinematic - targets| (how well the trajectory solves the circle).
        tracking_error: (S,) |simulated hand - kinematic hand of the servo targets| at every logged step.
        log: the run's :class:`~icubkin.sim.SimLog`. sim: the :class:`~icubkin.sim.Simulation` (to render).
    """

    frame: str
    tip: str
    model: str
    targets: np.ndarray
    q: np.ndarray
    joint_names: tuple[str, ...]
    kinematic: np.ndarray
    simulated: np.ndarray
    settle_error: np.ndarray
    target_error: np.ndarray
    tracking_error: np.ndarray
    settle_times: np.ndarray
    gravity: bool
    gravity_compensation: bool
    move_time: float
    hold_time: float
    log: SimLog = field(repr=False)
    sim: Simulation = field(repr=False)

    @property
    def max_settle_error(self) -> float:
        return float(np.max(self.settle_error))

    def circle_fit(self, which: str = "simulated") -> tuple[np.ndarray, float]:
        """Centre (3,) and mean radius [m] of ``simulated``, ``kinematic`` or ``targets``."""
        pts = getattr(self, which)
        c = pts.mean(axis=0)
        return c, float(np.mean(np.linalg.norm(pts - c, axis=1)))

    def summary(self) -> dict:
        cs, rs = self.circle_fit("simulated")
        ck, rk = self.circle_fit("kinematic")
        return {
            "model": self.model,
            "frame": self.frame,
            "tip": self.tip,
            "points": int(len(self.targets)),
            "gravity": self.gravity,
            "gravity_compensation": self.gravity_compensation,
            "move_time_s": self.move_time,
            "hold_time_s": self.hold_time,
            "settle_error_max_m": self.max_settle_error,
            "settle_error_mean_m": float(np.mean(self.settle_error)),
            "target_error_max_m": float(np.max(self.target_error)),
            "tracking_error_max_m": float(np.max(self.tracking_error)),
            "centre_offset_m": float(np.linalg.norm(cs - ck)),
            "radius_simulated_m": rs,
            "radius_kinematic_m": rk,
        }


def _as_trajectory(q, chain) -> np.ndarray:
    if isinstance(q, (list, tuple)) and q and hasattr(q[0], "q") and hasattr(q[0], "goal"):
        q = [log.q[-1] for log in q]  # ControllerLog list from control.follow: where each point stopped
    Q = np.atleast_2d(np.asarray(q, dtype=np.float64))
    if Q.shape[1] != chain.nq:
        raise ShapeError(
            f"the joint trajectory must have {chain.nq} columns ({', '.join(chain.joint_names)}), got shape {Q.shape}"
        )
    return Q


def simulate_circle(
    poses=None,
    q=None,
    *,
    frame: str = "root",
    tip: str = "r_hand",
    tree: Tree | None = None,
    model: str = "dh",
    gravity: bool = True,
    gravity_compensation: bool = True,
    move_time: float = 0.4,
    hold_time: float = 0.6,
    log_every: int = 5,
    sim=None,
    **sim_options,
) -> CircleRun:
    """Run a circle's joint trajectory on the simulated iCub (servos and dynamics) and compare.

    Args:
        poses: (P, 4, 4) the circle (default :func:`default_circle`); only positions are compared.
        q: (P, n) joint values of ``icub(frame).chain(tip)``, or a list of the velocity controller's
            logs (``control.follow``); default: :func:`circle_trajectory` of ``poses``.
        tree: the simulated robot (default the DH model ``icub(frame)``); ``model`` names it in the results.
        gravity, gravity_compensation: the simulation's settings.
        move_time, hold_time: per point, the servo targets ramp for ``move_time`` then hold [s];
            the hand is read at the end of each hold.
        sim: an existing :class:`~icubkin.sim.Simulation` to reuse (its tree and settings win).
    """
    from .simulation import Simulation

    poses = default_circle(frame, tip) if poses is None else np.asarray(poses, dtype=np.float64)
    if poses.ndim != 3 or poses.shape[1:] != (4, 4):
        raise ShapeError(f"poses must have shape (P, 4, 4), got {poses.shape}")
    kin_tree = _icub(frame)
    chain = kin_tree.chain(tip)
    Q = circle_trajectory(poses, frame, tip)[0] if q is None else _as_trajectory(q, chain)
    if len(Q) != len(poses):
        raise ModelError(f"{len(poses)} poses but {len(Q)} rows of joint values")
    if sim is None:
        sim = Simulation(tree, frame=frame, gravity=gravity, gravity_compensation=gravity_compensation, **sim_options)
    for n in chain.joint_names:
        if n not in sim.servo_joints:
            raise ModelError(f"the simulated tree has no servoed joint {n!r}")
    times, rows, settle = [0.0, hold_time], [Q[0], Q[0]], [hold_time]
    for k in range(1, len(Q)):
        t = times[-1]
        times += [t + move_time, t + move_time + hold_time]
        rows += [Q[k], Q[k]]
        settle.append(t + move_time + hold_time)
    sim.reset(sim.tree.clip(sim.tree.neutral()))
    log = sim.run_trajectory(times, rows, chain.joint_names, tips=(tip,), log_every=log_every)
    idx = [int(np.argmin(np.abs(log.t - s))) for s in settle]
    simulated = log.tips[tip][idx, :3, 3]
    kinematic = chain.fk(Q)[:, :3, 3]
    commanded = chain.fk(log.q_cmd)[:, :3, 3]
    return CircleRun(
        frame=frame,
        tip=tip,
        model=model,
        targets=poses[:, :3, 3],
        q=Q,
        joint_names=chain.joint_names,
        kinematic=kinematic,
        simulated=simulated,
        settle_error=np.linalg.norm(simulated - kinematic, axis=1),
        target_error=np.linalg.norm(kinematic - poses[:, :3, 3], axis=1),
        tracking_error=np.linalg.norm(log.tips[tip][:, :3, 3] - commanded, axis=1),
        settle_times=np.array(settle),
        gravity=sim.gravity,
        gravity_compensation=sim.gravity_compensation,
        move_time=move_time,
        hold_time=hold_time,
        log=log,
        sim=sim,
    )


@dataclass
class StepResponse:
    """A commanded step of the servos, seen at a tip (base frame, metres, seconds).

    Attributes:
        t: (S,) time. error: (S,) |tip - kinematic tip of the target|. step: the tip's step length.
        settling_time: from the step until the tip stays within ``band`` of where it ends up.
        steady_state_error: |tip at the end - kinematic tip of the target|. overshoot: beyond the final value,
        along the step.
    """

    t: np.ndarray
    error: np.ndarray
    step: float
    band: float
    settling_time: float
    steady_state_error: float
    overshoot: float
    gravity: bool
    gravity_compensation: bool


def step_response(
    q_to=None,
    q_from=None,
    *,
    frame: str = "root",
    tip: str = "r_hand",
    gravity: bool = True,
    gravity_compensation: bool = True,
    duration: float = 2.0,
    band: float | None = None,
    sim=None,
    tree: Tree | None = None,
) -> StepResponse:
    """Command a step from rest at ``q_from`` to ``q_to`` (full q or ``{joint: value}``) and measure it.

    Defaults: from ``clip(neutral())`` (zeros clipped into the limits) to
    :func:`~icubkin.robots.icub.reaching_q`. ``band``: the settling
    band [m], default 2 % of the step (at least 1 mm).
    """
    from .simulation import Simulation

    if sim is None:
        sim = Simulation(tree, frame=frame, gravity=gravity, gravity_compensation=gravity_compensation)
    tr = sim.tree
    zero = tr.clip(tr.neutral())
    q_from = zero if q_from is None else sim._full_q(q_from, zero)
    q_to = tr.clip(reaching_q(tr, tip) if q_to is None else sim._full_q(q_to, q_from))
    sim.reset(q_from)
    goal = tr.fk(q_to, tip)[:3, 3]
    start = sim.body_pose(tip)[:3, 3]
    sim.command(q_to)
    n = round(duration / sim.timestep)
    t, pts = np.zeros(n + 1), np.zeros((n + 1, 3))
    pts[0] = start
    for k in range(1, n + 1):
        sim.step()
        t[k], pts[k] = sim.time, sim.body_pose(tip)[:3, 3]
    t -= t[0]
    step = float(np.linalg.norm(goal - start))
    band = max(0.02 * step, 1e-3) if band is None else float(band)
    final = pts[-1]
    outside = np.nonzero(np.linalg.norm(pts - final, axis=1) > band)[0]
    settling = float(t[outside[-1] + 1]) if len(outside) else 0.0
    u = (final - start) / max(np.linalg.norm(final - start), 1e-12)
    overshoot = float(max(0.0, np.max((pts - final) @ u)))
    return StepResponse(
        t=t,
        error=np.linalg.norm(pts - goal, axis=1),
        step=step,
        band=band,
        settling_time=settling,
        steady_state_error=float(np.linalg.norm(final - goal)),
        overshoot=overshoot,
        gravity=sim.gravity,
        gravity_compensation=sim.gravity_compensation,
    )


# --- plots ----------------------------------------------------------------------------------------------
def _figure(w: float, h: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(w, h), layout="constrained")


def _plane_axes(frame: str) -> tuple[int, int, bool]:
    """The base-frame axes of a front view (horizontal, vertical) and whether to flip the horizontal one."""
    up, forward = _vectors(frame)
    left = np.cross(up, forward)
    h = int(np.argmax(np.abs(left)))
    return h, int(np.argmax(np.abs(up))), bool(left[h] < 0)  # seen from the front, the robot's left is on the right


def plot_circle(*runs: CircleRun, labels: Sequence[str] | None = None):
    """The circle seen from the front (targets, kinematic and simulated hands) and the errors per point.

    Several runs (same frame) are overlaid, e.g. the DH model and the seed's Webots model. Returns a
    :class:`matplotlib.figure.Figure` (Agg canvas, no pyplot).
    """
    if not runs:
        raise ModelError("plot_circle needs at least one CircleRun")
    frame = runs[0].frame
    h, v, flip = _plane_axes(frame)
    names = ("x", "y", "z")
    labels = (
        list(labels)
        if labels is not None
        else [
            f"{r.model}, gravity {'compensated' if r.gravity_compensation else ('on' if r.gravity else 'off')}"
            for r in runs
        ]
    )
    fig = _figure(11.0, 5.6)
    ax, ax2 = fig.subplots(1, 2, width_ratios=(1.1, 1.0))
    T = runs[0].targets
    loop = np.r_[T, T[:1]]
    ax.plot(loop[:, h], loop[:, v], color="gold", lw=3, alpha=0.7, label="circle")
    ax.plot(T[:, h], T[:, v], "s", mfc="none", mec="k", ms=8, label="input points")
    ax.plot(
        runs[0].kinematic[:, h],
        runs[0].kinematic[:, v],
        "o",
        color="tab:red",
        ms=4,
        label="kinematic model (icubkin FK)",
    )
    markers = "x+1234"
    for k, (r, lab) in enumerate(zip(runs, labels)):
        ax.plot(
            r.simulated[:, h], r.simulated[:, v], markers[k % len(markers)], ms=8, mew=1.6, label=f"simulated: {lab}"
        )
        idx = np.linspace(0, len(r.log.t) - 1, min(len(r.log.t), 4000)).astype(int)
        trace = r.log.tips[r.tip][idx, :3, 3]
        ax.plot(trace[:, h], trace[:, v], lw=0.6, alpha=0.5, color=ax.lines[-1].get_color())
        ax2.plot(
            np.arange(len(r.settle_error)),
            r.settle_error * 1e3,
            "-" + markers[k % len(markers)],
            label=f"simulated - kinematic: {lab}",
        )
    ax2.plot(
        np.arange(len(runs[0].target_error)),
        runs[0].target_error * 1e3,
        "--",
        color="k",
        label="kinematic - input point (IK)",
    )
    ax.set_xlabel(f"{names[h]} [m] ({frame} frame)")
    ax.set_ylabel(f"{names[v]} [m] ({frame} frame)")
    ax.set_aspect("equal", adjustable="datalim")
    if flip:
        ax.invert_xaxis()  # seen from the front: the robot's right on the viewer's left
    ax.set_title(f"{runs[0].tip} circle, seen from the front")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, frameon=False)
    ax.grid(alpha=0.3)
    ax2.set_xlabel("circle point")
    ax2.set_ylabel("hand position error [mm]")
    ax2.set_yscale("symlog", linthresh=1e-3)
    ax2.set_title(f"after {runs[0].hold_time:g} s of hold per point")
    ax2.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=1, frameon=False)
    ax2.grid(alpha=0.3)
    return fig


def plot_step(*responses: StepResponse, labels: Sequence[str] | None = None, frame: str = "root", tip: str = "r_hand"):
    """Hand distance to the kinematic target over time after a commanded step (metres, log scale)."""
    fig = _figure(7.0, 4.2)
    ax = fig.subplots()
    labels = (
        list(labels)
        if labels is not None
        else [
            f"gravity {'compensated' if r.gravity_compensation else ('on' if r.gravity else 'off')}" for r in responses
        ]
    )
    for r, lab in zip(responses, labels):
        (line,) = ax.semilogy(
            r.t,
            np.maximum(r.error, 1e-9),
            label=f"{lab}: settles in {r.settling_time:.3f} s, steady-state {r.steady_state_error * 1e3:.3g} mm",
        )
        ax.axvline(r.settling_time, color=line.get_color(), ls=":", lw=1)
    ax.axhline(1e-3, color="k", ls="--", lw=0.8, label="1 mm")
    ax.set_xlabel("time since the step [s]")
    ax.set_ylabel(f"{tip} distance to target [m] ({frame} frame)")
    ax.set_title("servo step response (position servos, MuJoCo)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    return fig
