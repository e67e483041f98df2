"""The viewer's walk replay (``icubkin view --replay DIR``): a walk log played back on the official iCub.

:class:`WalkReplay` reads an ``icubkin walk`` log (``walk_log.npz``, :func:`icubkin.experiments.walk_files.save_log`)
and shows, in an :class:`~icubkin.viz.official_scene.OfficialViewer`: the simulated robot at the
log's measured ``q`` (floating base, so it walks over the ground), every planned footprint (the
sole contact boxes the log records, at each pose a foot rests on), the footprints the step
adjustment moved (where the feet landed instead), each push (an arrow from the base, along its
direction, its length the impulse), the planned
ZMP path, the measured ZMP trace (green where it kept 10 mm or more inside the support polygon, red
where it did not) and two markers for the planned and measured ZMP at the time shown. The panel has
a time slider, play and pause, a speed and the numbers of the time shown (margin, sole forces).

Everything goes through :meth:`WalkReplay.show` (a time [s] -> the log's row shown), so it runs
without a browser. Frames: the log's world frame (z up, the floor z = 0, the robot faces -x), metres,
seconds.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np

from ..errors import IcubkinError
from ..robots.icub.official import icub_urdf
from ..walking import contact_polygon
from ..wholebody import Sole

__all__ = ["WalkReplay", "load_walk_log", "footprints", "moved_footprints", "push_arrows", "GOOD_MARGIN"]

#: the issue's bound on the measured ZMP's margin [m]: the trace is green at or above it, red below
GOOD_MARGIN = 0.010
_KEYS = (
    "t", "q", "zmp", "zmp_plan", "margin", "forces", "plan_left", "plan_right", "plan_contact", "plan_zmp",
    "plan_soles", "sole_frames",
)  # fmt: skip
_GOOD, _BAD, _PLAN, _FOOT = (40, 180, 70), (230, 30, 30), (60, 110, 220), (90, 90, 90)
_MOVED, _PUSH = (240, 140, 20), (200, 20, 160)


def load_walk_log(path) -> dict[str, np.ndarray]:
    """The arrays of a walk log: ``path`` is the ``walk_log.npz`` or the folder holding it.

    Raises :class:`IcubkinError` naming the problem (no file, not a walk log, a missing array).
    """
    p = Path(path)
    if p.is_dir():
        p = p / "walk_log.npz"
    if not p.is_file():
        raise IcubkinError(f"no walk log at {p} (icubkin walk --out DIR writes DIR/walk_log.npz)")
    try:
        with np.load(p, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
    except Exception as exc:  # noqa: BLE001 (any reader failure: say which file)
        raise IcubkinError(f"{p} is not a readable .npz file: {exc}") from None
    missing = [k for k in _KEYS if k not in data]
    if missing:
        raise IcubkinError(f"{p} is not an icubkin walk log: it lacks {', '.join(missing)}")
    if len(data["t"]) < 2 or data["q"].shape[0] != len(data["t"]):
        raise IcubkinError(f"{p}: t ({len(data['t'])},) and q {data['q'].shape} do not describe one run")
    return data


def footprints(log: dict[str, np.ndarray], tol: float = 1e-6) -> list[np.ndarray]:
    """The distinct planned footprints: the sole boxes' outlines (k, 2) on the floor at every pose a
    foot of the plan rests on (contact), left then right, in walking order."""
    out: list[np.ndarray] = []
    soles = [Sole(str(name), pts) for name, pts in zip(log["sole_frames"], log["plan_soles"])]
    for side, key in enumerate(("plan_left", "plan_right")):
        last = None
        for T, on in zip(log[key], log["plan_contact"][:, side]):
            if not on:
                continue
            if last is None or np.abs(T - last).max() > tol:
                out.append(contact_polygon([soles[side]], [T]))
                last = T
    return out


def moved_footprints(log: dict[str, np.ndarray], tol: float = 1e-6) -> list[np.ndarray]:
    """The footprints the step adjustment moved, where the feet landed instead (k, 2) outlines;
    empty for a log without adjusted steps (or written before they were logged)."""
    if "steps_pose" not in log or "planned_steps_pose" not in log:
        return []
    soles = {"l": Sole("l", log["plan_soles"][0]), "r": Sole("r", log["plan_soles"][1])}
    out = []
    for side, T, T_plan in zip(log["steps_side"], log["steps_pose"], log["planned_steps_pose"]):
        if np.abs(T - T_plan).max() > tol:
            out.append(contact_polygon([soles[str(side)]], [T]))
    return out


def push_arrows(log: dict[str, np.ndarray], scale: float = 0.02) -> np.ndarray:
    """(k, 2, 3) segments: each push from the base's position at its start, along its direction,
    ``scale`` [m per N s] of its impulse long; (0, 2, 3) without pushes."""
    if "push_t" not in log or len(log["push_t"]) == 0:
        return np.zeros((0, 2, 3), dtype=np.float32)
    rows = np.clip(np.searchsorted(log["t"], log["push_t"]), 0, len(log["t"]) - 1)
    start = log["q"][rows, :3]
    length = scale * log["push_force"] * log["push_duration"]
    end = start + np.column_stack([log["push_direction"] * length[:, None], np.zeros(len(rows))])
    return np.stack([start, end], axis=1).astype(np.float32)


def _closed(polygon: np.ndarray, z: float) -> np.ndarray:
    """A closed outline as line segments (k, 2, 3) at height z."""
    P = np.column_stack([polygon, np.full(len(polygon), z)])
    return np.stack([P, np.roll(P, -1, axis=0)], axis=1).astype(np.float32)


class WalkReplay:
    """A walk log played in ``viewer`` (an :class:`~icubkin.viz.official_scene.OfficialViewer`).

    Args:
        viewer: the viewer; its model should be the log's (the log's q must fit its floating tree).
        path: the ``walk_log.npz`` (or its folder).
        fps: the playback's frame rate [1/s].

    Attributes:
        log: the arrays (:func:`load_walk_log`); tree: the floating-base tree of ``q`` (38,);
        footprints: the planned footprints (:func:`footprints`); row: the row shown; playing: bool.
    """

    def __init__(self, viewer, path, *, fps: float = 30.0):
        self.viewer = viewer
        self.log = load_walk_log(path)
        self.tree = icub_urdf(viewer.scene.name, floating_base=True)
        if self.log["q"].shape[1] != self.tree.nq:
            raise IcubkinError(
                f"the log's q has {self.log['q'].shape[1]} values, {viewer.scene.name}'s floating tree {self.tree.nq}: "
                "replay it with the model it was walked with (icubkin view --model NAME --replay DIR)"
            )
        self.fps = float(fps)
        # the walk's sole frames stand above the floor (the sole boxes' bottoms are on it): the scene's
        # contact test starts from their height at the log's first row
        q0 = self.log["q"][0]
        standing = min(float(self.tree.fk(q0, str(f))[2, 3]) for f in self.log["sole_frames"])
        viewer.scene.contact_tol = max(viewer.scene.contact_tol, standing + 0.005)
        self.footprints = footprints(self.log)
        self.row = 0
        self.playing = False
        self.speed = 1.0
        self._lock = threading.RLock()
        self._thread: threading.Thread | None = None
        self._syncing = False
        t, zmp, margin = self.log["t"], self.log["zmp"], self.log["margin"]
        s = viewer.server.scene
        for k, fp in enumerate(self.footprints):
            s.add_line_segments(f"/walk/footprints/{k}", points=_closed(fp, 0.001), colors=_FOOT, thickness=0.005)
        self.moved = moved_footprints(self.log)
        for k, fp in enumerate(self.moved):  # where the step adjustment put the feet instead
            s.add_line_segments(f"/walk/moved/{k}", points=_closed(fp, 0.0015), colors=_MOVED, thickness=0.006)
        self.pushes = push_arrows(self.log)
        if len(self.pushes):
            s.add_line_segments("/walk/pushes", points=self.pushes, colors=_PUSH, thickness=0.01)
        plan = np.column_stack([self.log["plan_zmp"], np.full(len(self.log["plan_zmp"]), 0.002)])
        s.add_line_segments(
            "/walk/zmp_plan",
            points=np.stack([plan[:-1], plan[1:]], axis=1).astype(np.float32),
            colors=_PLAN,
            thickness=0.003,
        )
        ok = np.isfinite(zmp).all(axis=1)
        stride = max(1, int(round(0.01 / max(float(np.median(np.diff(t))), 1e-6))))  # one point per 10 ms
        idx = np.flatnonzero(ok)[::stride]
        pts = np.column_stack([zmp[idx], np.full(len(idx), 0.003)]).astype(np.float32)
        colors = np.where((margin[idx] >= GOOD_MARGIN)[:, None], _GOOD, _BAD).astype(np.uint8)
        s.add_point_cloud("/walk/zmp_measured", points=pts, colors=colors, point_size=0.006, point_shape="circle")
        self._zmp_now = s.add_icosphere("/walk/zmp_now", radius=0.012, color=_BAD)
        self._zmp_plan_now = s.add_icosphere("/walk/zmp_plan_now", radius=0.01, color=_PLAN)
        gui = viewer.server.gui
        self._info = gui.add_markdown(
            f"**walk replay**: {len(self.footprints)} footprints ({len(self.moved)} moved by the step adjustment: "
            f"orange), {len(self.pushes)} pushes (magenta, 2 cm per N s), {t[-1]:.2f} s; ZMP trace green where it "
            f"kept {GOOD_MARGIN * 1e3:.0f} mm inside the support polygon, red where not; blue: the plan"
        )
        self._slider = gui.add_slider("time [s]", min=0.0, max=float(t[-1]), step=0.01, initial_value=0.0)
        self._slider.on_update(lambda _e: None if self._syncing else self.show(self._slider.value))
        gui.add_button("play").on_click(lambda _e: self.play())
        gui.add_button("pause").on_click(lambda _e: self.pause())
        self._speed = gui.add_dropdown("speed", options=("0.25", "0.5", "1", "2"), initial_value="1")
        self._speed.on_update(lambda _e: setattr(self, "speed", float(self._speed.value)))
        self._now = gui.add_markdown("")
        self.show(0.0)

    @property
    def duration(self) -> float:
        return float(self.log["t"][-1])

    def show(self, t: float) -> int:
        """Show the log at time ``t`` [s] (clipped to the run): the robot, the two ZMP markers, the
        panel's numbers; returns the row shown."""
        if not np.isfinite(t):
            raise IcubkinError(f"the replay time must be finite, got {t}")
        with self._lock:
            times = self.log["t"]
            k = int(np.clip(np.searchsorted(times, float(t)), 0, len(times) - 1))
            q = self.log["q"][k]
            self.viewer.scene.update(q[6:], base=self.tree.fk(q, "root_link"))
            zmp, zp = self.log["zmp"][k], self.log["zmp_plan"][k]
            supported = bool(np.all(np.isfinite(zmp)))
            self._zmp_now.visible = supported
            if supported:
                self._zmp_now.position = (float(zmp[0]), float(zmp[1]), 0.004)
            self._zmp_plan_now.position = (float(zp[0]), float(zp[1]), 0.004)
            f = self.log["forces"][k]
            m = self.log["margin"][k]
            margin = f"{m * 1e3:+.1f} mm" if np.isfinite(m) else "no support"
            self._now.content = (
                f"t = {times[k]:.3f} s: measured ZMP margin **{margin}**; sole forces left {f[0, 2]:.0f} N, "
                f"right {f[1, 2]:.0f} N"
            )
            self._syncing = True
            try:
                self._slider.value = float(np.clip(round(float(times[k]), 2), 0.0, self.duration))
            finally:
                self._syncing = False
            self.row = k
            return k

    def play(self, speed: float | None = None) -> None:
        """Play from the time shown (to the end) in a background thread, at ``speed`` times real time."""
        if speed is not None:
            if not speed > 0:
                raise IcubkinError(f"the replay speed must be positive, got {speed}")
            self.speed = float(speed)
        with self._lock:
            if self.playing:
                return
            self.playing = True
            self._thread = threading.Thread(target=self._run, name="walk-replay", daemon=True)
            self._thread.start()

    def pause(self) -> None:
        """Stop playing (the time shown stays)."""
        self.playing = False
        thread = self._thread
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=2.0)

    def _run(self) -> None:
        t = float(self.log["t"][self.row])
        if t >= self.duration:
            t = 0.0
        period = 1.0 / self.fps
        while self.playing and t <= self.duration:
            self.show(t)
            time.sleep(period)
            t += period * self.speed
        self.playing = False
