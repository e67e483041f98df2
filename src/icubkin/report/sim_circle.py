"""The seed's loop closed: the report's circle drawn by a simulated iCub (MuJoCo in place of Webots).

The seed (section 6.3.2) sent the joint values KDL computed for a circle to its
Webots iCub, whose hand drew the circle elsewhere: "it might be that there is a
bug with the way the model under Webots is controlled". :func:`sim_circle` does
the same on MuJoCo: the joint trajectory of the report's circle (the default IK,
torso frozen, within the limits: section 6.3.2's run) goes to the position
servos of a simulated iCub, gravity on and compensated, a ramp then a hold per
point, and the hand is read at the end of each hold. The simulated robot is the
DH model itself or the seed's Webots model rebuilt from its Appendix B
(:func:`icubkin.robots.icub.webots.webots_tree`, as printed, with its typos
fixed, and with the DH model's joint axes); the DH model once more without
gravity compensation shows what a control error looks like.

Plain data, like :mod:`icubkin.report.experiments` (no text, no plots): MuJoCo
missing, the experiment comes back with ``available`` False and the reason; no
OpenGL, the runs are there and the rendered frames are not (``render_reason``).
Root frame (x backward, y to the robot's right, z up), metres.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .experiments import Circle, Tick, _tick

__all__ = ["MODELS", "MODEL_COLORS", "RENDERED", "SimModelRun", "SimCircleExperiment", "sim_circle"]

TIP = "r_hand"
FRAME = "root"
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
MODEL_COLORS = {"dh": "#00838f", "printed": "#e41a1c", "corrected": "#984ea3", "corrected_axes": "#a65628",
                "dh_nocomp": "#377eb8"}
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
    radius: float = 0.0
    normal: np.ndarray = field(repr=False, default=None)
    tracking_max: float = 0.0
    seconds: float = 0.0


@dataclass(frozen=True)
class SimCircleExperiment:
    """The circle on the simulated robots.

    Attributes:
        available: False when MuJoCo could not be imported (``reason`` says why; nothing else is set).
        circle: the report's circle. trajectory: the label of the IK run whose joint values are sent.
        q: (P, n) those joint values (``experiments.arm()`` order). within_limits: all of them.
        trajectory_error: the largest |DH kinematic hand - circle point| [m] (how well the IK solved it).
        kinematic: (P, 3) the DH model's kinematic hand for q. runs: :class:`SimModelRun` per robot.
        move_time, hold_time [s]: per point, the servo targets ramp, then hold. timestep [s],
        bandwidth [rad/s], damping_ratio: the servos and the integrator. axis_angles: {joint: (angle
        between the printed Webots servo axis and the DH axis [deg], same sense)} of the right arm.
        images: {model: (H, W, 3) uint8} the rendered frames; camera: how they were taken; render_reason: why
        there are none ("" when there are). backend: the OpenGL backend. mujoco_version. seconds: wall time.
    """

    available: bool
    reason: str = ""
    circle: Circle | None = field(repr=False, default=None)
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

    Looked up on :mod:`icubkin.sim._backend` at each call, so a test can make it raise.
    """
    from ..sim import _backend

    return _backend.import_mujoco()


def _axis_angles() -> dict:
    """The right arm's printed Webots servo axes against the DH axes (Webots frame): {joint: (deg, same sense)}."""
    from ..robots.icub import webots as wb
    from .experiments import arm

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
    return tuple(int(h[k:k + 2], 16) / 255.0 for k in (0, 2, 4)) + (alpha,)


def sim_circle(circle: Circle, q, *, trajectory: str = "", models=tuple(MODELS), move_time: float = 0.4,
               hold_time: float = 0.6, timestep: float = 0.002, bandwidth: float = 30.0, damping_ratio: float = 1.0,
               render: bool = True, size: tuple[int, int] = (640, 480),
               tick: Tick = None) -> SimCircleExperiment:
    """Send the circle's joint trajectory ``q`` (P, n) to each simulated robot of ``models`` and read the hand.

    ``models`` must start with ``"dh"`` (the others are measured against it) and hold ``"printed"``. One
    tick per robot, and one at the end. ``render``: one frame of each robot of :data:`RENDERED`.
    """
    from ..sim import _backend
    from ..sim._backend import RenderingUnavailable, SimUnavailable

    models = tuple(models)
    if not models or models[0] != "dh" or "printed" not in models:
        raise ValueError("models must start with 'dh' and hold 'printed' (the two the report compares)")
    t_all = time.perf_counter()
    try:
        mj = _mujoco()
    except (SimUnavailable, RenderingUnavailable) as exc:
        return SimCircleExperiment(available=False, reason=str(exc), circle=circle, trajectory=trajectory)
    from ..robots.icub import icub
    from ..robots.icub import webots as wb
    from ..sim import simulate_circle
    from .experiments import _within, arm

    a = arm()
    Q = np.asarray(q, dtype=np.float64)
    kinematic = a.fk(Q)[:, :3, 3]
    dense = circle.dense(60)[:-1]
    runs, images, render_reason = [], {}, ""
    for key in models:
        label, variant, compensate = MODELS[key]
        t0 = time.perf_counter()
        tree = icub(frame=FRAME) if variant is None else wb.webots_tree(variant, FRAME)
        r = simulate_circle(circle.poses, Q, frame=FRAME, tip=TIP, tree=tree, model=key, gravity=True,
                            gravity_compensation=compensate, move_time=move_time, hold_time=hold_time,
                            timestep=timestep, bandwidth=bandwidth, damping_ratio=damping_ratio)
        full = np.repeat(np.clip(np.zeros(tree.nq), tree.lower, tree.upper)[None], len(Q), axis=0)
        for k, n in enumerate(a.joint_names):
            full[:, tree.joint_names.index(n)] = Q[:, k]
        own = tree.fk(full, TIP)[:, :3, 3]
        path = r.log.tips[TIP][:, :3, 3]
        trace = path[np.linspace(0, len(path) - 1, min(len(path), 1500)).astype(int)]
        c, rad, nrm = _fit(r.simulated)
        if key in RENDERED and render and not render_reason:
            color = _rgba(MODEL_COLORS[key])
            markers = [(p, _rgba("#f2c200"), 0.004) for p in dense] + [(p, color, 0.008) for p in r.simulated]
            try:
                cam = _camera(mj, r.sim, circle.center + np.asarray(CAMERA_LOOKAT))
                images[key] = r.sim.render(cam, size[0], size[1], markers)
            except RenderingUnavailable as exc:
                render_reason = str(exc)
            except Exception as exc:  # noqa: BLE001 (a GL failure comes as many types; the rest still reports)
                render_reason = f"{type(exc).__name__}: {exc}"
        r.sim.close()
        runs.append(SimModelRun(
            model=key, label=label, gravity_compensation=compensate, simulated=r.simulated, own_kinematic=own,
            settle_error=np.linalg.norm(r.simulated - own, axis=1),
            vs_dh=np.linalg.norm(r.simulated - kinematic, axis=1),
            trace=trace, centre=c, radius=rad, normal=nrm, tracking_max=float(np.max(r.tracking_error)),
            seconds=time.perf_counter() - t0))
        _tick(tick)
    backend = _backend.gl_backend() if render else ""
    _tick(tick)
    return SimCircleExperiment(
        available=True, circle=circle, trajectory=trajectory, q=Q, within_limits=bool(np.all(_within(a, Q))),
        trajectory_error=float(np.max(np.linalg.norm(kinematic - circle.points, axis=1))), kinematic=kinematic,
        runs=runs, move_time=float(move_time), hold_time=float(hold_time), timestep=float(timestep),
        bandwidth=float(bandwidth), damping_ratio=float(damping_ratio), axis_angles=_axis_angles(), images=images,
        camera=f"the \u201cclose\u201d camera's direction, {CAMERA_DISTANCE:g} m from the circle",
        render_reason=render_reason, backend=backend, mujoco_version=str(mj.__version__),
        seconds=time.perf_counter() - t_all)
