"""``icubkin sim gaze``: MuJoCo cameras in the iCub's eyes, watching a ball the gaze controller tracks.

The robot is the DH iCub of ``icubkin.icub(version="v2")`` exported to MJCF (:func:`icubkin.io.mjcf.icub_mjcf`)
with one camera per eye, fixed in the eye's body (the ``l_eye`` / ``r_eye`` frames of docs/gaze.md:
z the optical axis, x to the image's right, y down; a MuJoCo camera looks along its -z with y up, so
the camera frame is the eye frame turned half a turn about x). The cameras have the iCub
simulator's calibration (icub-main ``app/cameraCalibration/conf/icubSimEyes.ini``: 320 x 240, 50 deg
vertical field of view, the principal point at the image centre), which a MuJoCo pinhole camera
reproduces exactly; :func:`icubkin.gaze.project` with ``calibration="icubSimEyes"`` is the same
camera. A red ball (a mocap body, 2 cm radius) moves in front of the robot; iKinGazeCtrl's
controller (:class:`icubkin.gaze.GazeController`, tracking mode, 10 ms period) looks at it, and its
joint values are set on the model each period (kinematic: the head's servos are not simulated).

What each eye sees is measured from the rendered images: the ball's pixels (red) and their centroid,
against the principal point (where a fixated point lands) and against ``gaze.project`` of the ball's
centre. Root frame of the model (x backward, y to the robot's right, z up), metres, pixels.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import gaze
from ..io import mjcf
from ..robots.icub import icub
from ._backend import import_mujoco, rendering_error
from .simulation import qpos_from_q

__all__ = ["GazeRun", "ball_path", "detect_ball", "eye_camera_model", "run_gaze"]

CALIBRATION = "icubSimEyes"
BALL_RADIUS = 0.02  # [m]
EYES = (("l_eye", "left"), ("r_eye", "right"))


def eye_camera_model(robot):
    """``(model, camera names {eye: name})``: the MJCF of ``robot`` with a camera per eye and the ball."""
    mj = import_mujoco()
    spec = mj.MjSpec.from_string(mjcf.icub_mjcf(robot))
    K = gaze.intrinsics("left", CALIBRATION)
    fovy = float(np.degrees(2.0 * np.arctan(0.5 * K.height / K.fy)))
    names = {}
    for body, eye in EYES:
        names[eye] = f"{body}_camera"
        spec.body(body).add_camera(name=names[eye], quat=[0.0, 1.0, 0.0, 0.0], fovy=fovy)  # half a turn about x
    ball = spec.worldbody.add_body(name="ball", mocap=True)
    g = ball.add_geom(type=mj.mjtGeom.mjGEOM_SPHERE, size=[BALL_RADIUS, 0, 0], rgba=[0.9, 0.05, 0.05, 1])
    g.contype = g.conaffinity = 0
    return spec.compile(), names


def detect_ball(image: np.ndarray) -> tuple[np.ndarray, int]:
    """The ball's centroid ``(u, v)`` [pixels, pixel centres at +0.5] in an RGB image and its pixel count
    (NaN, 0 when it is not in view)."""
    img = np.asarray(image).astype(np.int16)
    red = (img[..., 0] > 150) & (img[..., 1] < 80) & (img[..., 2] < 80)
    v, u = np.nonzero(red)
    if len(u) == 0:
        return np.full(2, np.nan), 0
    return np.array([u.mean() + 0.5, v.mean() + 0.5]), int(len(u))


def ball_path(t, centre, amplitude=(0.0, 0.10, 0.05), period: float = 4.0, stop: float = np.inf) -> np.ndarray:
    """The ball at times ``t`` (n,) [s]: a figure of eight around ``centre`` (3,) [m] in the plane
    facing the robot (root y and z), ``amplitude`` [m], one loop per ``period`` [s]; still from ``stop`` [s]."""
    t = np.minimum(np.asarray(t, dtype=np.float64), stop)[:, None]
    w = 2.0 * np.pi / period
    a = np.asarray(amplitude, dtype=np.float64)
    return np.asarray(centre, dtype=np.float64) + a * np.hstack([np.zeros_like(t), np.sin(w * t), np.sin(2 * w * t)])


@dataclass
class GazeRun:
    """One run: per controller period ``t`` (k,), ``q`` (k, nq), the ``ball`` (k, 3), the fixation point
    (k, 3); per rendered frame ``frame_t`` (f,), per eye the detected ball ``seen[eye]`` (f, 2) and
    pixel counts, its ``projected`` centre (f, 2) and the principal point ``centre[eye]`` (2,)."""

    t: np.ndarray
    q: np.ndarray
    ball: np.ndarray
    fixation: np.ndarray
    frame_t: np.ndarray
    seen: dict
    pixels: dict
    projected: dict
    centre: dict
    duration: float = 0.0
    frames: list = field(default_factory=list, repr=False)

    def summary(self, settle: float = 1.0, final: float = 0.2) -> dict:
        """Pixel errors of the seen ball from the principal point while it moves, after ``settle`` [s]
        (the first saccade and the neck's first move), and over the last ``final`` [s] of the hold
        (``final_offset_px``), per eye; the seen-vs-projected agreement; the fixation error [m]; the
        goals (in view throughout, the still ball within 3 px of the centre, seen = projected within
        3 px) with ``passed``."""
        out: dict = {"settle_s": settle, "eyes": {}}
        late = (self.frame_t >= settle) & (self.frame_t <= self.duration)
        end = self.frame_t >= self.frame_t[-1] - final
        for eye in self.seen:
            off = np.linalg.norm(self.seen[eye] - self.centre[eye], axis=1)
            agree = np.linalg.norm(self.seen[eye] - self.projected[eye], axis=1)
            vis = np.isfinite(off)
            out["eyes"][eye] = {
                "in_view_fraction": float(vis.mean()),
                "median_offset_px": float(np.nanmedian(off[late])) if np.any(vis & late) else None,
                "max_offset_px": float(np.nanmax(off[late])) if np.any(vis & late) else None,
                "max_seen_vs_projected_px": float(np.nanmax(agree)) if np.any(vis) else None,
                "final_offset_px": float(np.nanmean(off[end])) if np.any(vis & end) else None,
            }
        err = np.linalg.norm(self.fixation - self.ball, axis=1)
        moving = (self.t >= settle) & (self.t <= self.duration)
        out["fixation_error_m"] = {
            "moving_median": float(np.median(err[moving])),
            "moving_max": float(err[moving].max()),
            "final": float(err[-1]),
        }
        e = list(out["eyes"].values())
        goals = {
            "ball_in_view": all(x["in_view_fraction"] == 1.0 for x in e),
            "final_offset_px <= 3": all(x["final_offset_px"] is not None and x["final_offset_px"] <= 3.0 for x in e),
            "seen_vs_projected_px <= 3": all(
                x["max_seen_vs_projected_px"] is not None and x["max_seen_vs_projected_px"] <= 3.0 for x in e
            ),
        }
        out["goals"] = goals
        out["passed"] = all(goals.values())
        return out


def run_gaze(
    duration: float = 8.0, hold: float = 1.5, fps: float = 20.0, render: bool = True, width: int = 320
) -> GazeRun:
    """Track the moving ball for ``duration`` [s], then the still ball for ``hold`` [s]; render both
    eyes ``fps`` times a second (``render``)."""
    mj = import_mujoco()
    robot = icub(version="v2")
    model, cams = eye_camera_model(robot)
    data = mj.MjData(model)
    q0 = robot.clip(robot.neutral())
    eyes_mid = 0.5 * (robot.fk(q0, "l_eye")[:3, 3] + robot.fk(q0, "r_eye")[:3, 3])
    centre = eyes_mid + np.array([-0.5, 0.0, -0.05])  # half a metre ahead of the eyes, a little lower
    ctrl = gaze.GazeController(robot, q0, tracking=True)
    n = int(round((duration + hold) / ctrl.period))
    t = np.arange(n + 1) * ctrl.period
    ball = ball_path(t, centre, stop=duration)
    every = max(1, int(round(1.0 / (fps * ctrl.period))))
    renderer = None
    if render:
        try:
            renderer = mj.Renderer(model, 240, width)
        except Exception as exc:  # noqa: BLE001 (GL failures come as many types)
            raise rendering_error(str(exc).splitlines()[0] if str(exc) else type(exc).__name__) from None
    qs, fix, ft, frames = [], [], [], []
    seen: dict = {e: [] for _, e in EYES}
    pixels: dict = {e: [] for _, e in EYES}
    projected: dict = {e: [] for _, e in EYES}
    try:
        for k in range(n + 1):
            if k:
                ctrl.track(ball[k])
                ctrl.step()
            qs.append(ctrl.q.copy())
            fix.append(ctrl.fixation_point())
            if renderer is None or k % every:
                continue
            data.qpos[:] = qpos_from_q(robot, ctrl.q, model)
            data.mocap_pos[0] = ball[k]
            mj.mj_forward(model, data)
            ft.append(t[k])
            row = []
            for _, eye in EYES:
                renderer.update_scene(data, cams[eye])
                img = renderer.render().copy()
                uv, count = detect_ball(img)
                seen[eye].append(uv)
                pixels[eye].append(count)
                projected[eye].append(gaze.project(robot, ctrl.q, ball[k], eye, CALIBRATION))
                row.append(img)
            frames.append(np.concatenate(row, axis=1))
    finally:
        if renderer is not None:
            renderer.close()
    K = {e: gaze.intrinsics(e, CALIBRATION) for _, e in EYES}
    return GazeRun(
        t=t,
        q=np.array(qs),
        ball=ball,
        fixation=np.array(fix),
        frame_t=np.array(ft),
        seen={e: np.array(v).reshape(-1, 2) for e, v in seen.items()},
        pixels={e: np.array(v) for e, v in pixels.items()},
        projected={e: np.array(v).reshape(-1, 2) for e, v in projected.items()},
        centre={e: np.array([K[e].cx, K[e].cy]) for e in K},
        duration=float(duration),
        frames=frames,
    )


def plot_gaze(run: GazeRun, summary: dict | None = None):
    """The ball's distance from each eye's principal point over time [px], and the fixation error [m]."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = summary or run.summary()
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for eye, colour in (("left", "tab:blue"), ("right", "tab:red")):
        off = np.linalg.norm(run.seen[eye] - run.centre[eye], axis=1)
        a.plot(run.frame_t, off, color=colour, label=f"{eye} eye (seen in the MuJoCo image)")
    a.axvline(run.duration, color="0.5", ls=":", label="the ball stops")
    a.set(ylabel="ball from the image centre [px]", title="What the eyes see (320 x 240, icubSimEyes calibration)")
    a.legend(fontsize=8)
    b.plot(run.t, 1000 * np.linalg.norm(run.fixation - run.ball, axis=1), color="k")
    b.axvline(run.duration, color="0.5", ls=":")
    b.set(xlabel="t [s]", ylabel="fixation point to ball [mm]")
    fig.suptitle(f"iKinGazeCtrl tracking a ball ({'passed' if s['passed'] else 'FAILED'})")
    fig.tight_layout()
    return fig


def save_log(run: GazeRun, path) -> None:
    """``gaze_log.npz``: per period ``t``, ``q``, ``ball``, ``fixation``; per frame ``frame_t`` and, per eye,
    ``seen_<eye>``, ``projected_<eye>`` [px]. Root frame, metres, radians, pixels."""
    extra = {f"seen_{e}": v for e, v in run.seen.items()} | {f"projected_{e}": v for e, v in run.projected.items()}
    np.savez_compressed(path, t=run.t, q=run.q, ball=run.ball, fixation=run.fixation, frame_t=run.frame_t, **extra)
