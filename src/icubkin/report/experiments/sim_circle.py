"""The seed's loop closed: the report's circle drawn by a simulated iCub (MuJoCo in place of Webots).

The seed (section 6.3.2) sent the joint values KDL computed for a circle to its
Webots iCub, whose hand drew the circle elsewhere: "it might be that there is a
bug with the way the model under Webots is controlled". :func:`sim_circle` does
the same on MuJoCo: the joint trajectory of the report's circle (the default IK,
torso frozen, within the limits: section 6.3.2's run :data:`SIM_TRAJECTORY`)
goes to the position servos of a simulated iCub, gravity on and compensated, a
ramp then a hold per point, and the hand is read at the end of each hold. The
simulated robot is the DH model itself or the seed's Webots model rebuilt from
its Appendix B (:func:`icubkin.robots.icub.webots.webots_tree`, as printed, with
its typos fixed, and with the DH model's joint axes); the DH model once more
without gravity compensation shows what a control error looks like.

MuJoCo missing, the experiment comes back with ``available`` False and the
reason (its section says how to install it; its figures are not drawn); no
OpenGL, the runs are there and the rendered frames are not (``render_reason``).
Root frame (x backward, y to the robot's right, z up), metres.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ... import sim as mujoco_sim
from ...control.trajectories import Circle
from ...robots.icub import icub
from ...robots.icub import webots as wb
from ..common import Experiment, Results, Settings, Tick, advance, arm, within
from ..formatting import FRAME, mm
from ..plotting import COLORS, front, locator, new_figure, side
from ..progress import Progress
from .sim_circle_section import section

__all__ = [
    "SIM_TRAJECTORY",
    "MODELS",
    "MODEL_COLORS",
    "RENDERED",
    "SimModelRun",
    "SimCircleExperiment",
    "sim_circle",
    "EXPERIMENT",
]

#: The joint trajectory sent to the simulated robots: section 6.3.2's default IK, torso frozen, within the limits.
SIM_TRAJECTORY = "default, limits, torso frozen"
TIP = "r_hand"
ICUB_FRAME = "root"  # the frame the robots are built in (FRAME is its name on the page)
#: The simulated robots, in the report's order: key -> (label, Webots variant or None for the DH model,
#: gravity compensated).
MODELS = {
    "dh": ("DH model (icubkin's)", None, True),
    "printed": ("Webots model as printed", "printed", True),
    "corrected": ("Webots model, typos fixed", "corrected", True),
    "corrected_axes": ("Webots model, typos fixed + DH axes", "corrected_axes", True),
    "dh_nocomp": ("DH model, gravity not compensated", None, False),
}
#: One colour per simulated robot (plots and the markers of the rendered frames).
MODEL_COLORS = {
    "dh": "#00838f",
    "printed": "#e41a1c",
    "corrected": "#984ea3",
    "corrected_axes": "#a65628",
    "dh_nocomp": "#377eb8",
}
#: The robots rendered (one frame each, at the last circle point after its hold).
RENDERED = ("dh", "printed")
#: The rendered frames' camera: along the MJCF's ``close`` camera, CAMERA_DISTANCE [m] from the point
#: CAMERA_LOOKAT [m] (root frame) off the circle's centre, toward the shoulder: the circle and the arm fill the frame.
CAMERA_DISTANCE, CAMERA_LOOKAT = 0.45, (0.0, -0.07, 0.06)


@dataclass(frozen=True)
class SimModelRun:
    """One simulated robot drawing the circle.

    Attributes:
        model: key of :data:`MODELS`; label: its name. gravity_compensation: as run.
        simulated: (P, 3) the hand at the end of each point's hold [m].
        own_kinematic: (P, 3) the simulated robot's own forward kinematics at the same joint values.
        settle_error: (P,) |simulated - own_kinematic|: what the servos leave after the hold.
        vs_dh: (P,) |simulated - the DH model's kinematic hand|: what the seed compared (Webots vs KDL).
        trace: (S, 3) the hand's path (subsampled). centre (3,), radius, normal (3,): the drawn circle
        (mean point, mean distance to it, normal of the best plane). tracking_max: the largest
        |hand - kinematic hand of the servo targets| while moving [m]. seconds: wall time.
    """

    model: str
    label: str
    gravity_compensation: bool
    simulated: np.ndarray = field(repr=False)
    own_kinematic: np.ndarray = field(repr=False)
    settle_error: np.ndarray = field(repr=False)
    vs_dh: np.ndarray = field(repr=False)
    trace: np.ndarray = field(repr=False)
    centre: np.ndarray = field(repr=False)
    radius: float
    normal: np.ndarray = field(repr=False)
    tracking_max: float = 0.0
    seconds: float = 0.0


@dataclass(frozen=True)
class SimCircleExperiment:
    """The circle on the simulated robots.

    Attributes:
        available: False when MuJoCo could not be imported (``reason`` says why; only ``circle`` and
            ``trajectory`` are set).
        circle: the report's circle. trajectory: the label of the IK run whose joint values are sent.
        q: (P, n) those joint values (:func:`~icubkin.report.common.arm` order). within_limits: all of them.
        trajectory_error: the largest |DH kinematic hand - circle point| [m] (how well the IK solved it).
        kinematic: (P, 3) the DH model's kinematic hand for q. runs: :class:`SimModelRun` per robot.
        move_time, hold_time [s]: per point, the servo targets ramp, then hold. timestep [s],
        bandwidth [rad/s], damping_ratio: the servos and the integrator. axis_angles: {joint: (angle
        between the printed Webots servo axis and the DH axis [deg], same sense)} of the right arm.
        images: {model: (H, W, 3) uint8} the rendered frames; camera: how they were taken; render_reason: why
        there are none ("" when there are). backend: the OpenGL backend. mujoco_version. seconds: wall time.
    """

    available: bool
    circle: Circle = field(repr=False)
    reason: str = ""
    trajectory: str = ""
    q: np.ndarray | None = field(repr=False, default=None)
    within_limits: bool = True
    trajectory_error: float = 0.0
    kinematic: np.ndarray | None = field(repr=False, default=None)
    runs: list = field(default_factory=list)
    move_time: float = 0.0
    hold_time: float = 0.0
    timestep: float = 0.0
    bandwidth: float = 0.0
    damping_ratio: float = 0.0
    axis_angles: dict = field(default_factory=dict)
    images: dict = field(repr=False, default_factory=dict)
    camera: str = ""
    render_reason: str = ""
    backend: str = ""
    mujoco_version: str = ""
    seconds: float = 0.0

    def run(self, model: str) -> SimModelRun:
        return next(r for r in self.runs if r.model == model)

    def has(self, model: str) -> bool:
        return any(r.model == model for r in self.runs)

    def from_dh(self, model: str) -> np.ndarray:
        """(P,) distances between ``model``'s settled hand and the gravity-compensated DH model's [m]."""
        return np.linalg.norm(self.run(model).simulated - self.run("dh").simulated, axis=1)

    def centre_from_dh(self, model: str) -> np.ndarray:
        """(3,) ``model``'s circle centre minus the gravity-compensated DH model's [m]."""
        return self.run(model).centre - self.run("dh").centre

    def tilt(self, model: str) -> float:
        """Angle between ``model``'s drawn circle's plane and the input circle's [deg]."""
        c = abs(float(self.run(model).normal @ self.circle.normal))
        return float(np.degrees(np.arccos(min(1.0, c))))


def _fit(pts: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    c = pts.mean(axis=0)
    normal = np.linalg.svd(pts - c)[2][-1]
    return c, float(np.mean(np.linalg.norm(pts - c, axis=1))), normal


def _mujoco():
    """The MuJoCo module (raises :class:`~icubkin.sim.SimUnavailable` where it is missing).

    Looked up on :mod:`icubkin.sim` at each call, so a test can make it raise.
    """
    return mujoco_sim.import_mujoco()


def _axis_angles() -> dict:
    """The right arm's printed Webots servo axes against the DH axes (Webots frame): {joint: (deg, same sense)}."""
    lines = wb.dh_joint_lines()
    out = {}
    for s in wb.servos("printed"):
        if s.name not in arm().joint_names:
            continue
        a = np.asarray(s.axis, dtype=float)
        d = float(a @ lines[s.name][1]) / float(np.linalg.norm(a))
        out[s.name] = (float(np.degrees(np.arccos(min(1.0, abs(d))))), d > 0)
    return out


def _camera(mj, sim, target):
    """A free camera looking at ``target`` along the MJCF's ``close`` camera (the camera itself if that fails)."""
    try:
        f = -np.asarray(sim.model.cam("close").mat0, dtype=float).reshape(3, 3)[:, 2]
    except (KeyError, AttributeError, ValueError):
        return "close"
    cam = mj.MjvCamera()
    cam.type = mj.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = target
    cam.distance = CAMERA_DISTANCE
    cam.azimuth = float(np.degrees(np.arctan2(f[1], f[0])))
    cam.elevation = float(np.degrees(np.arcsin(np.clip(f[2], -1.0, 1.0))))
    return cam


def _rgba(hex_color: str, alpha: float = 1.0) -> tuple:
    h = hex_color.lstrip("#")
    return tuple(int(h[k : k + 2], 16) / 255.0 for k in (0, 2, 4)) + (alpha,)


def sim_circle(
    circle: Circle,
    q,
    *,
    trajectory: str = "",
    models=tuple(MODELS),
    move_time: float = 0.4,
    hold_time: float = 0.6,
    timestep: float = 0.002,
    bandwidth: float = 30.0,
    damping_ratio: float = 1.0,
    render: bool = True,
    size: tuple[int, int] = (640, 480),
    tick: Tick = None,
) -> SimCircleExperiment:
    """Send the circle's joint trajectory ``q`` (P, n) to each simulated robot of ``models`` and read the hand.

    ``models`` must start with ``"dh"`` (the others are measured against it) and hold ``"printed"``. One
    tick per robot, and one at the end. ``render``: one frame of each robot of :data:`RENDERED`.
    """
    models = tuple(models)
    if not models or models[0] != "dh" or "printed" not in models:
        raise ValueError("models must start with 'dh' and hold 'printed' (the two the report compares)")
    t_all = time.perf_counter()
    try:
        mj = _mujoco()
    except (mujoco_sim.SimUnavailable, mujoco_sim.RenderingUnavailable) as exc:
        return SimCircleExperiment(available=False, reason=str(exc), circle=circle, trajectory=trajectory)
    a = arm()
    Q = np.asarray(q, dtype=np.float64)
    kinematic = a.fk(Q)[:, :3, 3]
    dense = circle.dense(60)[:-1]
    runs, images, render_reason = [], {}, ""
    for key in models:
        label, variant, compensate = MODELS[key]
        t0 = time.perf_counter()
        tree = icub(frame=ICUB_FRAME) if variant is None else wb.webots_tree(variant, ICUB_FRAME)
        r = mujoco_sim.simulate_circle(
            circle.poses,
            Q,
            frame=ICUB_FRAME,
            tip=TIP,
            tree=tree,
            model=key,
            gravity=True,
            gravity_compensation=compensate,
            move_time=move_time,
            hold_time=hold_time,
            timestep=timestep,
            bandwidth=bandwidth,
            damping_ratio=damping_ratio,
        )
        own = tree.fk(tree.embed(Q, a.joint_names), TIP)[:, :3, 3]  # the other joints at clip(neutral), as sent
        path = r.log.tips[TIP][:, :3, 3]
        trace = path[np.linspace(0, len(path) - 1, min(len(path), 1500)).astype(int)]
        c, rad, nrm = _fit(r.simulated)
        if key in RENDERED and render and not render_reason:
            color = _rgba(MODEL_COLORS[key])
            markers = [(p, _rgba("#f2c200"), 0.004) for p in dense] + [(p, color, 0.008) for p in r.simulated]
            try:
                cam = _camera(mj, r.sim, circle.center + np.asarray(CAMERA_LOOKAT))
                images[key] = r.sim.render(cam, size[0], size[1], markers)
            except mujoco_sim.RenderingUnavailable as exc:
                render_reason = str(exc)
            except Exception as exc:  # noqa: BLE001 (a GL failure comes as many types; the rest still reports)
                render_reason = f"{type(exc).__name__}: {exc}"
        r.sim.close()
        runs.append(
            SimModelRun(
                model=key,
                label=label,
                gravity_compensation=compensate,
                simulated=r.simulated,
                own_kinematic=own,
                settle_error=np.linalg.norm(r.simulated - own, axis=1),
                vs_dh=np.linalg.norm(r.simulated - kinematic, axis=1),
                trace=trace,
                centre=c,
                radius=rad,
                normal=nrm,
                tracking_max=float(np.max(r.tracking_error)),
                seconds=time.perf_counter() - t0,
            )
        )
        advance(tick)
    backend = mujoco_sim.gl_backend() if render else ""
    advance(tick)
    return SimCircleExperiment(
        available=True,
        circle=circle,
        trajectory=trajectory,
        q=Q,
        within_limits=bool(np.all(within(a, Q))),
        trajectory_error=float(np.max(np.linalg.norm(kinematic - circle.points, axis=1))),
        kinematic=kinematic,
        runs=runs,
        move_time=float(move_time),
        hold_time=float(hold_time),
        timestep=float(timestep),
        bandwidth=float(bandwidth),
        damping_ratio=float(damping_ratio),
        axis_angles=_axis_angles(),
        images=images,
        camera=f"the \u201cclose\u201d camera's direction, {CAMERA_DISTANCE:g} m from the circle",
        render_reason=render_reason,
        backend=backend,
        mujoco_version=str(mj.__version__),
        seconds=time.perf_counter() - t_all,
    )


#: The simulated robots' markers in the plots: (marker, filled).
_SIM_MARKERS = {
    "dh": ("o", True),
    "printed": ("D", True),
    "corrected": ("v", False),
    "corrected_axes": ("^", False),
    "dh_nocomp": ("h", False),
}


def _sim_style(run, ms=5.5):
    mk, filled = _SIM_MARKERS.get(run.model, ("o", True))
    c = MODEL_COLORS[run.model]
    return dict(marker=mk, ms=ms, color=c, mfc=c if filled else "none", mec=c, mew=1.5)


def fig_sim_circle(res: Results):
    """The circle drawn in MuJoCo: front and side views of the settled hands, and the errors per point."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure as MplFigure

    x = res.simulation
    circle = x.circle
    allpts = np.concatenate([circle.dense()] + [r.simulated for r in x.runs])
    span = max(np.ptp(allpts[:, 1]), np.ptp(allpts[:, 2]), 2.6 * circle.radius) * 1.15
    yc = (allpts[:, 1].max() + allpts[:, 1].min()) / 2
    zc = (allpts[:, 2].max() + allpts[:, 2].min()) / 2
    xc = (allpts[:, 0].max() + allpts[:, 0].min()) / 2
    xspan = max(1.3 * float(np.ptp(allpts[:, 0])), 0.45 * span)
    fig = MplFigure(figsize=(14.0, 6.4), layout="constrained")
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(2, 3, width_ratios=[span, xspan, 1.15 * span])
    ax = fig.add_subplot(gs[:, 0])
    bx = fig.add_subplot(gs[:, 1], sharey=ax)
    e1 = fig.add_subplot(gs[0, 2])
    e2 = fig.add_subplot(gs[1, 2], sharex=e1)
    for a, f in ((ax, front), (bx, side)):
        f(a, circle.dense(), color=COLORS["circle"], lw=4, alpha=0.85, label="the circle (section 6.3.2)", zorder=1)
        f(
            a,
            circle.points,
            marker="s",
            ms=12,
            mfc="none",
            mec=COLORS["target"],
            mew=1.2,
            ls="none",
            label="input points",
            zorder=3,
        )
        f(
            a,
            x.kinematic,
            marker="+",
            ms=15,
            mew=1.0,
            color=COLORS["target"],
            ls="none",
            label="DH kinematic model at the joint values (KDL's answer)",
            zorder=5,
        )
        for r in x.runs:
            f(a, r.trace, color=MODEL_COLORS[r.model], lw=0.6, alpha=0.35, zorder=2)
            f(
                a,
                r.simulated,
                ls="none",
                label=f"simulated: {r.label}",
                zorder=4,
                **_sim_style(r, ms=7.5 if r.model == "dh" else 5.5),
            )
    ax.set_xlim(yc + span / 2, yc - span / 2)
    ax.set_ylim(zc - span / 2, zc + span / 2)
    bx.set_xlim(xc + xspan / 2, xc - xspan / 2)
    for a in (ax, bx):
        a.set_aspect("equal", adjustable="box")
        a.xaxis.set_major_locator(locator())
    ax.set_xlabel(f"y [m] ({FRAME}; the robot's right \u2190)")
    ax.set_ylabel(f"z [m] ({FRAME})")
    bx.set_xlabel(f"x [m] ({FRAME})")
    bx.tick_params(labelleft=False)
    ax.set_title("seen from the front (thin lines: the hand's path)", fontsize=9.5)
    bx.set_title("seen from the robot's right\n(it faces \u2192)", fontsize=9.5)
    floor = 1e-4
    idx = np.arange(circle.n)
    for r in x.runs:
        st = _sim_style(r, ms=4.5)
        e1.plot(idx, np.maximum(r.vs_dh * 1000, floor), lw=1.2, **st)
        e2.plot(idx, np.maximum(r.settle_error * 1000, floor), lw=1.2, **st)
    for e, title in (
        (e1, "settled hand \u2212 DH kinematic model (what KDL predicts)"),
        (e2, "settled hand \u2212 the simulated robot's own kinematics (the servos)"),
    ):
        e.set_yscale("log")
        e.set_ylim(floor / 2, None)
        e.axhline(1.0, color="black", ls="--", lw=0.9)
        e.set_ylabel(f"distance [mm] (log;\nbelow {floor:g} drawn at {floor:g})", fontsize=9)
        e.set_title(title, fontsize=9.5)
    e1.tick_params(labelbottom=False)
    e2.set_xlabel("circle point (0 = top, then toward the robot's left; dashed: 1 mm)")
    e2.set_xticks(idx)
    h, lab = ax.get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncol=4, frameon=False, fontsize=8.5)
    fig.suptitle(
        f"The circle in MuJoCo: {circle.n} points, each a {x.move_time:g} s ramp of the servo targets and "
        f"a {x.hold_time:g} s hold; the hand read at the end of each hold"
    )
    return fig


def fig_sim_frame(res: Results):
    """The rendered MuJoCo frames, side by side."""
    x = res.simulation
    keys = [k for k in RENDERED if k in x.images]
    fig, axes = new_figure(5.9 * len(keys), 5.0, 1, len(keys))
    for ax, k in zip(axes[0], keys):
        r = x.run(k)
        ax.imshow(x.images[k])
        ax.set_axis_off()
        ax.set_title(
            f"{r.label}: the hand settles up to {mm(r.vs_dh.max())}\nfrom the DH kinematic model's hand", fontsize=10
        )
    fig.suptitle(
        "MuJoCo, at the last circle point after its hold: yellow, the circle; dots, where the hand settled "
        "at every point",
        fontsize=11,
    )
    return fig


def run(settings: Settings, res: Results, bar: Progress) -> SimCircleExperiment:
    with bar.stage("the circle in MuJoCo (servos, gravity)", len(MODELS) + 1):
        trajectory = res.circle_ik.by_label(SIM_TRAJECTORY)
        return sim_circle(
            res.circle_ik.circle,
            trajectory.q,
            trajectory=trajectory.label,
            move_time=settings.sim_move_time,
            hold_time=settings.sim_hold_time,
            tick=bar,
        )


def drawn(res: Results) -> tuple[str, ...]:
    """The figures of this run: none without MuJoCo, the frames only where OpenGL rendered."""
    x = getattr(res, "simulation", None)
    if x is None or not x.available:
        return ()
    return ("sim_circle",) + (("sim_frame",) if x.images else ())


def environment(res: Results) -> dict[str, str]:
    """The MuJoCo version and its OpenGL backend, for the run's environment line."""
    x = res.simulation
    return {"mujoco": f"{x.mujoco_version} (OpenGL: {x.backend or 'none'})" if x.available else "not available"}


EXPERIMENT = Experiment(
    "simulation",
    section,
    run,
    anchor="sim-circle",
    figures={"sim_circle": fig_sim_circle, "sim_frame": fig_sim_frame},
    drawn=drawn,
    environment=environment,
)
