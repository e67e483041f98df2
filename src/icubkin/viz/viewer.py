"""A local web viewer of the iCub (``icubkin view``), built on viser (``pip install icubkin[viewer]``).

The robot is drawn from the model as a skeleton (:func:`icubkin.viz.geometry.skeleton_geometry`, the
geometry the matplotlib drawings use too): thick lines between consecutive joint points, a sphere per
joint, a sphere for the head and a frame per end-effector. The panel has a slider per joint (degrees,
within its limits) grouped by limb, a reset button, the current ``q`` as copyable text (radians, in
``robot.joint_names`` order, the format of ``icubkin fk --q``), a draggable target per end-effector
(r_hand, l_hand, r_foot, l_foot) that solves IK when moved (at each pose viser reports while it is
dragged), and a button that runs the seed's circle (:func:`icubkin.robots.icub.poses.seed_circle`, IK
per point) and animates it.

Everything the browser does goes through a Python API, so it can be driven without a browser::

    from icubkin.viz.viewer import Viewer
    v = Viewer()                       # 127.0.0.1, port 8080 (the next free one if taken)
    print(v.url)
    v.set_q({"r_elbow": 1.2})
    res = v.move_target("r_hand", T)   # the same solve as a drag; returns the IKResult
    v.close()

Frames and units: the scene is the tree's base frame (``icubkin.icub(frame="root")`` by default:
x backward, y right, z up), metres. viser is imported when a :class:`Viewer` is made, never when
icubkin is imported; matplotlib never is.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping

import numpy as np

from .. import options
from ..errors import IcubkinError, UnknownNameError
from ..robots.icub.poses import TorsoMode, seed_circle, torso_weights
from .geometry import SkeletonGeometry, skeleton_geometry

__all__ = ["Viewer", "END_EFFECTORS", "LIMBS", "limb_groups", "serve_until_interrupted"]

#: The end-effectors that get a draggable target.
END_EFFECTORS = ("r_hand", "l_hand", "r_foot", "l_foot")
#: The slider folders, in display order.
LIMBS = ("torso", "right arm", "left arm", "right leg", "left leg", "head")
_LIMB_TIPS = {"right arm": "r_hand", "left arm": "l_hand", "right leg": "r_foot", "left leg": "l_foot"}
_COLORS = {
    "torso": (120, 120, 130),
    "right arm": (220, 70, 60),
    "left arm": (60, 110, 220),
    "right leg": (230, 140, 40),
    "left leg": (40, 170, 160),
    "head": (150, 90, 190),
    "other": (100, 100, 100),
}
_OK, _BAD = (40, 200, 80), (230, 30, 30)


def _require_viser():
    try:
        import viser
    except ImportError:  # pragma: no cover - depends on the environment
        raise IcubkinError("the viewer needs viser: pip install 'icubkin[viewer]' (or pip install viser)") from None
    return viser


def limb_groups(robot) -> dict[str, list[str]]:
    """``{limb: [joint names]}`` for :data:`LIMBS` (plus ``"other"`` when some joint fits none).

    The torso is the joints shared by both hands' chains; an arm (leg) is its hand's (foot's)
    chain without the torso; the head is what is left (neck and eyes).
    """
    chains = {limb: set(robot.chain(tip).joint_names) for limb, tip in _LIMB_TIPS.items() if tip in robot.segment_names}
    torso = chains.get("right arm", set()) & chains.get("left arm", set())
    groups: dict[str, list[str]] = {limb: [] for limb in LIMBS}
    for name in robot.joint_names:
        limb = "torso" if name in torso else next((lb for lb, js in chains.items() if name in js), "head")
        groups[limb].append(name)
    return {k: v for k, v in groups.items() if v}


def serve_until_interrupted(close) -> None:  # pragma: no cover - interactive
    """Block until Ctrl+C, then call ``close()`` (a viewer's serving loop)."""
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        close()


def _wxyz(R) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(np.asarray(R)[:3, :3]).as_quat()
    return np.array([w, x, y, z])


def _pose(wxyz, position) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    w, x, y, z = np.asarray(wxyz, dtype=np.float64)
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat([x, y, z, w]).as_matrix()
    T[:3, 3] = np.asarray(position, dtype=np.float64)
    return T


class Viewer:
    """The iCub in a browser (viser), with sliders, IK targets and the seed's circle.

    Args:
        robot: a :class:`~icubkin.Tree` (default ``icubkin.icub(frame="root", version=version)``).
        version: the model version when ``robot`` is None (``"2008"``, ``"v1"``, ``"v2"``, ``"v2.5"``).
        host: the address to bind (default ``127.0.0.1``: this machine only).
        port: the port (0: any free one; a taken port moves on to the next free one).
        verbose: let viser print its banner.

    Attributes:
        q: (nq,) the shown configuration [rad] (a copy; use :meth:`set_q` to change it).
        last_result: ``{tip: IKResult}`` of the last solve per target.
    """

    def __init__(
        self, robot=None, *, version: str = "2008", host: str = "127.0.0.1", port: int = 8080, verbose: bool = False
    ):
        viser = _require_viser()
        if robot is None:
            from ..robots.icub import icub

            robot = icub(frame="root", version=version)
        self.robot = robot
        self._lock = threading.RLock()
        self._syncing = False
        self._q = robot.clip(robot.neutral())
        self._home = self._q.copy()
        self.last_result: dict = {}
        self.tips = tuple(t for t in END_EFFECTORS if t in robot.segment_names)
        self.groups = limb_groups(robot)
        self._limb_of = {j: limb for limb, js in self.groups.items() for j in js}
        self.server = viser.ViserServer(host=host, port=port, verbose=verbose)
        self._build_scene()
        self._build_gui()
        self._redraw(move_targets=True)

    # --- public API --------------------------------------------------------------------------
    @property
    def host(self) -> str:
        return self.server.get_host()

    @property
    def port(self) -> int:
        return self.server.get_port()

    @property
    def url(self) -> str:
        host = self.host
        shown = "127.0.0.1" if host in ("127.0.0.1", "localhost") else host
        return f"http://{shown}:{self.port}"

    @property
    def q(self) -> np.ndarray:
        return self._q.copy()

    def set_q(self, q, *, move_targets: bool = True) -> np.ndarray:
        """Show ``q``: (nq,) [rad] or ``{joint name: value}`` (others keep their value); clipped into the limits.

        The sliders, the q text and the robot follow; the targets snap to the end-effectors
        unless ``move_targets`` is False. Returns the configuration shown.
        """
        with self._lock:
            if isinstance(q, Mapping):
                new = self._q.copy()
                index = {n: i for i, n in enumerate(self.robot.joint_names)}
                for name, v in q.items():
                    if name not in index:
                        raise UnknownNameError(name, list(index), "joint")
                    new[index[name]] = float(v)
            else:
                new = np.array(q, dtype=np.float64).reshape(-1)
                if new.shape != (self.robot.nq,):
                    raise IcubkinError(f"q has {new.size} values; the robot has {self.robot.nq} joints")
            if not np.all(np.isfinite(new)):
                raise IcubkinError("q has NaN or infinite values")
            self._q = self.robot.clip(new)
            self._redraw(move_targets=move_targets)
            return self.q

    def reset(self) -> np.ndarray:
        """Back to the home configuration (``robot.clip(robot.neutral())``); targets on the end-effectors."""
        with self._lock:
            for tip in self.tips:
                self._marker[tip].color = _OK
            self._status.content = "reset"
            return self.set_q(self._home)

    def target(self, tip: str) -> np.ndarray:
        """The (4, 4) pose of ``tip``'s target (base frame, metres)."""
        h = self._controls[self._tip(tip)]
        return _pose(h.wxyz, h.position)

    def move_target(self, tip: str, T, *, torso: TorsoMode | str | None = None, position_only: bool | None = None):
        """Put ``tip``'s target at ``T`` (4x4, base frame) and solve IK as a drag does; returns the IKResult.

        ``torso`` (:class:`~icubkin.robots.icub.poses.TorsoMode` or ``"frozen"`` / ``"free"``) and
        ``position_only`` default to the panel's checkboxes. The robot moves to the solver's ``q``
        (its best, also when it fails); a failed solve turns the target red.
        """
        tip = self._tip(tip)
        T = np.asarray(T, dtype=np.float64)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise IcubkinError("the target must be a finite 4x4 pose")
        mode = None if torso is None else options.choice(TorsoMode, torso, "torso mode")  # before anything moves
        with self._lock:
            h = self._controls[tip]
            h.position = tuple(T[:3, 3])
            h.wxyz = tuple(_wxyz(T))
            return self._solve(tip, T, mode, position_only)

    def circle(self, n: int = 16) -> np.ndarray:
        """The seed's circle for this robot (:func:`~icubkin.robots.icub.poses.seed_circle`): (n, 4, 4) r_hand poses.

        In the robot's base frame [m], which the viewer takes to be the iCub root frame.
        """
        return seed_circle(self.robot, "r_hand", n=n).poses

    def run_circle(
        self,
        n: int = 16,
        delay: float = 0.08,
        *,
        torso: TorsoMode | str | None = None,
        position_only: bool | None = None,
    ) -> list:
        """Solve IK at each point of the seed's circle (each from the previous q) and animate it.

        Returns the IKResult of every point. ``delay`` [s] between frames (0: no animation).
        """
        poses = self.circle(n)
        with self._lock:
            self._circle_line.points = np.asarray(np.concatenate([poses[:, :3, 3], poses[:1, :3, 3]]), dtype=np.float32)
            self._circle_line.visible = True
        results = []
        for T in list(poses) + [poses[0]]:
            results.append(self.move_target("r_hand", T, torso=torso, position_only=position_only))
            if delay:
                time.sleep(delay)
        ok = sum(bool(r.success) for r in results[:-1])
        worst = max(float(r.pos_error) for r in results)
        self._status.content = f"**circle**: {ok}/{n} points reached, worst position error {worst:.2e} m"
        return results[:-1]

    def show_points(self, name: str, points, colors, *, point_size: float = 0.02):
        """Draw points (n, 3) [m, the scene's frame] with RGB colours (n, 3) uint8 under ``/overlays/name``.

        ``icubkin view --map DIR`` draws a reachability map's voxels this way, coloured by their index.
        Returns viser's point cloud handle (its ``points`` and ``colors`` are what the browser shows).
        """
        pts = np.asarray(points, dtype=np.float32).reshape(-1, 3)
        cols = np.asarray(colors, dtype=np.uint8).reshape(-1, 3)
        if len(cols) != len(pts) or not np.all(np.isfinite(pts)):
            raise IcubkinError(f"show_points takes finite points (n, 3), colours (n, 3); got {pts.shape}, {cols.shape}")
        with self._lock:
            return self.server.scene.add_point_cloud(
                f"/overlays/{name}", points=pts, colors=cols, point_size=float(point_size), point_shape="rounded"
            )

    def set_robot_visible(self, visible: bool) -> None:
        """Show or hide the robot drawing (targets and grid stay)."""
        for h in self._robot_nodes:
            h.visible = visible

    def close(self) -> None:
        """Stop the server."""
        self.server.stop()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def serve_forever(self) -> None:  # pragma: no cover - interactive
        """Block until Ctrl+C, then close."""
        serve_until_interrupted(self.close)

    # --- internals ---------------------------------------------------------------------------
    def _tip(self, tip: str) -> str:
        if tip not in self.tips:
            raise UnknownNameError(tip, list(self.tips), "end-effector")
        return tip

    def _geometry(self) -> SkeletonGeometry:
        return skeleton_geometry(self.robot, self._q)

    def _link_segments(self, g: SkeletonGeometry) -> tuple[np.ndarray, np.ndarray]:
        """(m, 2, 3) float32 link pieces [m] and (m, 2, 3) uint8 colours (their segment's limb)."""
        owners, pieces = g.segments()
        cols = []
        for seg in owners:
            joint = self.robot.segment(seg).joint.name if seg in self.robot.segment_names else seg
            color = _COLORS.get(self._limb_of.get(joint, self._limb_of.get(seg, "other")), _COLORS["other"])
            cols.append((color, color))
        return np.asarray(pieces, dtype=np.float32), np.asarray(cols, dtype=np.uint8).reshape(-1, 2, 3)

    def _build_scene(self) -> None:
        import trimesh

        s = self.server.scene
        s.set_up_direction("+z")
        g = self._geometry()
        lo = g.points().min(axis=0)
        hi = g.points().max(axis=0)
        centre = (lo + hi) / 2
        s.add_grid(
            "/ground",
            width=2.0,
            height=2.0,
            cell_size=0.1,
            section_size=0.5,
            plane="xy",
            position=(0.0, 0.0, float(lo[2]) - 0.005),
        )
        cam = self.server.initial_camera
        cam.fov = np.deg2rad(45.0)
        eye = np.array([-1.5, -0.8, 0.35])  # in front (-x), on the robot's left (-y), a little above
        right = np.cross(-eye, (0.0, 0.0, 1.0))
        aim = centre + 0.22 * right / np.linalg.norm(right)  # the robot left of the image's centre (the panel)
        cam.position = tuple(aim + eye)
        cam.look_at = tuple(aim)
        cam.up = (0.0, 0.0, 1.0)
        s.add_light_directional("/sun", intensity=2.0, position=(-2.0, -1.0, 3.0))
        pts, cols = self._link_segments(g)
        self._links = s.add_line_segments(
            "/robot/links", points=pts, colors=cols, thickness=0.022, thickness_units="world"
        )
        sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.018)
        n = len(g.joints)
        self._joints = s.add_batched_meshes_simple(
            "/robot/joints",
            vertices=np.asarray(sphere.vertices, np.float32),
            faces=np.asarray(sphere.faces, np.uint32),
            batched_wxyzs=np.tile([1.0, 0, 0, 0], (n, 1)),
            batched_positions=g.joint_positions(),
            batched_colors=(245, 245, 245),
        )
        self._robot_nodes = [self._links, self._joints]
        self._head = None
        if g.head is not None:
            c, r = g.head
            self._head = s.add_icosphere(
                "/robot/head", radius=float(r), color=(240, 210, 170), position=tuple(c), opacity=0.85
            )
            self._robot_nodes.append(self._head)
        self._frames = {}
        for tip in self.tips + tuple(t for t in ("head",) if t in self.robot.segment_names):
            T = g.frames[tip]
            self._frames[tip] = s.add_frame(
                f"/robot/frames/{tip}",
                axes_length=0.07,
                axes_radius=0.004,
                wxyz=tuple(_wxyz(T)),
                position=tuple(T[:3, 3]),
            )
            self._robot_nodes.append(self._frames[tip])
        self._controls, self._marker = {}, {}
        for tip in self.tips:
            T = g.frames[tip]
            h = s.add_transform_controls(
                f"/targets/{tip}", scale=0.12, line_width=2.0, wxyz=tuple(_wxyz(T)), position=tuple(T[:3, 3])
            )
            self._marker[tip] = s.add_icosphere(f"/targets/{tip}/marker", radius=0.014, color=_OK, opacity=0.7)
            h.on_update(lambda event, tip=tip: self._on_drag(tip, event))
            self._controls[tip] = h
        self._circle_line = s.add_spline_catmull_rom(
            "/circle", points=np.zeros((2, 3)), closed=False, thickness=0.004, color=(20, 120, 20), visible=False
        )

    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.add_markdown("**iCub** (icubkin): drag a target to solve IK; sliders in degrees")
        self._free_torso = gui.add_checkbox(
            "free torso", initial_value=False, hint="unchecked: the torso is frozen during IK"
        )
        self._position_only = gui.add_checkbox(
            "position only", initial_value=True, hint="unchecked: IK matches the full pose of the target"
        )
        self._status = gui.add_markdown("drag a target (r_hand, l_hand, r_foot, l_foot)")
        reset = gui.add_button("reset")
        reset.on_click(lambda _: self.reset())
        circle = gui.add_button("run the seed's circle (r_hand)")
        circle.on_click(lambda _: self.run_circle())
        self._q_text = gui.add_text("q [rad]", initial_value="", hint="robot.joint_names order; copy it")
        self._sliders = {}
        for limb, names in self.groups.items():
            with gui.add_folder(limb, expand_by_default=limb in ("torso", "right arm")):
                for name in names:
                    i = self.robot.joint_names.index(name)
                    lo, up = np.rad2deg(self.robot.lower[i]), np.rad2deg(self.robot.upper[i])
                    sl = gui.add_slider(
                        name,
                        min=float(np.round(lo, 3)),
                        max=float(np.round(up, 3)),
                        step=0.1,
                        initial_value=float(np.clip(np.rad2deg(self._q[i]), lo, up)),
                    )
                    sl.on_update(lambda event, i=i, sl=sl: self._on_slider(i, sl))
                    self._sliders[name] = (i, sl)

    def _on_slider(self, i: int, slider) -> None:
        if self._syncing:
            return
        with self._lock:
            q = self._q.copy()
            q[i] = np.deg2rad(slider.value)
            self.set_q(q)

    def _on_drag(self, tip: str, event) -> None:
        """viser's callback of ``tip``'s transform control: solve IK at the pose it reports.

        ``event`` is viser's ``TransformControlsEvent``: ``event.target`` is the control, whose
        ``wxyz`` and ``position`` viser has set to the dragged pose; ``event.phase`` is ``"start"``
        (grabbed, the pose unchanged: nothing to solve), ``"update"`` or ``"end"``.
        """
        if self._syncing or getattr(event, "phase", "update") == "start":
            return
        with self._lock:
            h = event.target
            self._solve(tip, _pose(h.wxyz, h.position), None, None)

    def _solve(self, tip: str, T: np.ndarray, mode: TorsoMode | None, position_only: bool | None):
        """Solve IK for ``tip`` at ``T`` (4, 4) [m] from the shown q; None options: the panel's checkboxes."""
        if mode is None:
            mode = TorsoMode.FREE if self._free_torso.value else TorsoMode.FROZEN
        pos = self._position_only.value if position_only is None else bool(position_only)
        res = self.robot.ik(
            {tip: T},
            q0=self._q,
            joint_weights=torso_weights(self.robot, mode),
            task_weights="position" if pos else None,
        )
        self.last_result[tip] = res
        self._q = self.robot.clip(np.asarray(res.q, dtype=np.float64))
        self._redraw(move_targets=False)
        self._marker[tip].color = _OK if res.success else _BAD
        rot = "" if pos else f", rot error {res.rot_error:.2e} rad"
        verdict = "reached" if res.success else f"**not reached** ({res.reason})"
        self._status.content = (
            f"**{tip}**: {verdict}; position error {res.pos_error:.2e} m{rot}, "
            f"{res.iterations} iterations (torso {mode.value}, "
            f"{'position only' if pos else 'full pose'})"
        )
        return res

    def _redraw(self, move_targets: bool) -> None:
        g = self._geometry()
        pts, _ = self._link_segments(g)
        self._links.points = pts
        self._joints.batched_positions = np.asarray(g.joint_positions(), dtype=np.float32)
        if self._head is not None and g.head is not None:  # the same tree has a head at every q: _head was made from it
            self._head.position = tuple(g.head[0])
        for tip, h in self._frames.items():
            T = g.frames[tip]
            h.position, h.wxyz = tuple(T[:3, 3]), tuple(_wxyz(T))
        self._syncing = True
        try:
            for _name, (i, sl) in self._sliders.items():
                sl.value = float(np.clip(np.round(np.rad2deg(self._q[i]), 3), sl.min, sl.max))
            if move_targets:
                for tip, h in self._controls.items():
                    T = g.frames[tip]
                    h.position, h.wxyz = tuple(T[:3, 3]), tuple(_wxyz(T))
            self._q_text.value = ",".join(f"{v:.6g}" for v in self._q)
        finally:
            self._syncing = False
