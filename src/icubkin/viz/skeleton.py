"""Draw a kinematic tree as a skeleton (the seed's Figure 5.4, "iCub drawn under Matlab").

Every segment is drawn as a link: a polyline from its parent's tip frame origin,
through its joint's point (the revolute joint's declared point on its axis, when
that is not the parent's tip: the iCub's shoulder pitch axis is declared through
the chest, the arm's DH frame 0, and runs out to the shoulder), to its own tip
frame origin. For DH segments the joint's point is the parent's tip, so links
join consecutive frame origins, as the iCub wiki's Matlab drawings do. Joints are dots, each revolute joint's axis a short
segment through its point, end-effectors marked and labelled, targets crosses.

Frames and units: everything is drawn in the tree's base frame (``robot.base_name``),
in metres. The named 2-D views are orthographic projections that assume the
iCub root-frame convention (x backward, y right, z up: ``icubkin.icub()``'s
default frame), so that the robot faces -x:

==========  =================  ===================  ==========================================
view        plotted (h, v)     seen from            on the screen
==========  =================  ===================  ==========================================
``front``   (y, z), h flipped  the front (-x)       the robot's right (+y) on the viewer's left
``side``    (x, z), h flipped  the robot's right    the robot's face (-x) on the viewer's right
                               (+y)
``top``     (y, x), h flipped  above (+z)           y as in the front view, the face at the bottom
``3d``      (x, y, z)          front left, above    an mplot3d axes (equal scale)
==========  =================  ===================  ==========================================

"h flipped" means the data coordinates are the true root-frame coordinates and
the horizontal axis is inverted (it increases to the left), so tick labels read
true coordinates. :func:`project` gives the plotted data coordinates;
:func:`screen_coordinates` the viewer's (right, up) coordinates. The three
views form a third-angle projection: front and top share their horizontal
axis, front and side their vertical one, and each is right-handed (right x up
points at the viewer).

matplotlib is an optional dependency (``pip install icubkin[report]``): it is
imported inside the functions, never when icubkin is imported. Figures made
here are plain :class:`matplotlib.figure.Figure` objects on an Agg canvas; pyplot
and its global backend are not touched.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import IcubkinError, ShapeError, UnknownNameError

__all__ = [
    "DEFAULT_HIGHLIGHT",
    "VIEWS",
    "JointMark",
    "SkeletonGeometry",
    "UnknownViewError",
    "draw_skeleton",
    "draw_views",
    "project",
    "save_figure",
    "screen_coordinates",
    "skeleton_geometry",
]

#: The view names :func:`draw_skeleton` and :func:`draw_views` accept.
VIEWS = ("front", "side", "top", "3d")

#: The iCub's end-effector frames, highlighted by default (names a tree lacks are skipped).
DEFAULT_HIGHLIGHT = ("r_hand", "l_hand", "r_foot", "l_foot", "head", "r_eye", "l_eye")

#: The floating base's virtual segments (the sixth joint, base_roll, moves the root body itself).
_VIRTUAL_SEGMENTS = ("base_x", "base_y", "base_z", "base_yaw", "base_pitch")

_AXIS_NAMES = ("x", "y", "z")


@dataclass(frozen=True)
class _ViewSpec:
    h: int  # root-frame coordinate on the horizontal axis
    v: int  # root-frame coordinate on the vertical axis
    h_sign: int  # +1: increases to the viewer's right; -1: the horizontal axis is inverted
    v_sign: int
    title: str


_VIEW_SPECS = {
    "front": _ViewSpec(1, 2, -1, +1, "front\nfrom \u2212x, facing the robot"),
    "side": _ViewSpec(0, 2, -1, +1, "side\nfrom +y (its right), faces \u2192"),
    "top": _ViewSpec(1, 0, -1, +1, "top\nfrom +z (above), faces \u2193"),
}

_COLORS = {
    "link": "#1d3f73",
    "link2": "#9bb5d9",
    "joint_face": "white",
    "axis": "#e8730c",
    "effector": "#c0161b",
    "root": "black",
    "target": "#b5179e",
    "frame": ("#d62728", "#2ca02c", "#1f77b4"),
}


class UnknownViewError(IcubkinError, ValueError):
    """A view name that :func:`draw_skeleton` does not know (the message names the valid ones)."""

    def __init__(self, view):
        self.view = view
        self.available = VIEWS
        self.suggestions = tuple(difflib.get_close_matches(str(view), VIEWS, n=1, cutoff=0.5))
        msg = f"unknown view {view!r}; valid views: {', '.join(map(repr, VIEWS))}"
        if self.suggestions:
            msg += f" (did you mean {self.suggestions[0]!r}?)"
        super().__init__(msg)


def _check_view(view) -> str:
    if not isinstance(view, str) or view not in VIEWS:
        raise UnknownViewError(view)
    return view


def _matplotlib():
    """Import matplotlib on first use, with a clear error where the optional extra is missing."""
    try:
        import matplotlib
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "icubkin.viz needs matplotlib: pip install 'icubkin[report]' (or pip install matplotlib)"
        ) from exc
    return matplotlib


# --- geometry (no matplotlib) --------------------------------------------------------------------


@dataclass(frozen=True)
class JointMark:
    """One moving joint at a configuration, in the base frame.

    Attributes:
        name: the joint's name; segment: the segment it moves.
        type: ``"revolute"`` or ``"prismatic"``.
        position: (3,) [m] the joint's point: for a revolute joint its declared
            point on the axis (``P @ [origin, 1]``), for a prismatic joint the
            parent's tip origin.
        axis: (3,) unit direction of the axis.
    """

    name: str
    segment: str
    type: str
    position: np.ndarray
    axis: np.ndarray


@dataclass(frozen=True)
class SkeletonGeometry:
    """What :func:`draw_skeleton` draws, as arrays in the base frame [m].

    Attributes:
        base_name: the frame everything is expressed in.
        root: (3,) origin of the root body (the base frame's origin for a fixed base).
        links: ``(segment name, (k, 3) polyline)`` pairs, ``k >= 2``: parent tip origin,
            joint point (when off the straight line's ends), tip origin.
        joints: one :class:`JointMark` per drawn moving joint.
        tips: ``{segment name: (3,) tip frame origin}`` for every drawn segment.
        frames: ``{segment name: (4, 4) tip pose}`` for every drawn segment.
        head: ``(centre (3,), radius)`` [m] of a sphere standing for the head, when the
            tree has a segment named ``head`` (see :func:`skeleton_geometry`), else None.
    """

    base_name: str
    root: np.ndarray
    links: tuple = ()
    joints: tuple = ()
    tips: dict = field(default_factory=dict)
    frames: dict = field(default_factory=dict)
    head: tuple | None = None

    def points(self) -> np.ndarray:
        """Every drawn point, (n, 3) [m] (for bounds)."""
        pts = [self.root[None]] + [p for _, p in self.links] + [j.position[None] for j in self.joints]
        if self.head is not None:
            c, r = self.head
            pts.append(c + r * np.vstack([np.eye(3), -np.eye(3)]))
        return np.concatenate(pts, axis=0)


def _parents(robot) -> list[str]:
    names = robot.segment_names
    if hasattr(robot, "parent_of"):
        return [robot.parent_of(n) for n in names]
    # a Chain: each segment hangs on the previous one
    return [robot.base_name, *names[:-1]]


def _q_vector(robot, q) -> np.ndarray:
    if isinstance(q, Mapping):
        return robot.q_from_dict(q)
    qa = np.asarray(q, dtype=np.float64)
    if qa.shape != (robot.nq,):
        raise ShapeError(f"q must have shape ({robot.nq},) (one configuration), got {qa.shape}")
    return qa


def skeleton_geometry(robot, q) -> SkeletonGeometry:
    """The skeleton of ``robot`` at ``q``: links, joints and tips in the base frame.

    Args:
        robot: a :class:`~icubkin.Tree` (or :class:`~icubkin.Chain`).
        q: (nq,) joint values [rad, m], or ``{joint name: value}`` (others 0).

    For a floating-base tree the five virtual segments ``base_x .. base_pitch``
    are not drawn; the root body is (``root`` is its origin).

    When the tree has a segment named ``head`` (the iCub's, between the eyes) the
    head is also drawn as a sphere: centred halfway between the head's tip and
    its parent's tip (the top of the neck), large enough to hold every tip of
    the head's subtree (the eyes) with a 10 % margin. It follows the neck.
    """
    qv = _q_vector(robot, q)
    T = np.asarray(robot.fk_all(qv))
    names = robot.segment_names
    index = {n: i for i, n in enumerate(names)}
    floating = bool(getattr(robot, "floating_base", False))
    skip = set(_VIRTUAL_SEGMENTS) if floating else set()
    root_seg = robot.root if floating else None

    def pose_of(name):
        return np.eye(4) if name == robot.base_name else T[index[name]]

    root = T[index[root_seg], :3, 3].copy() if floating else np.zeros(3)
    links, joints, tips, frames = [], [], {}, {}
    for name, parent in zip(names, _parents(robot), strict=True):
        if name in skip:
            continue
        seg = robot.segment(name) if hasattr(robot, "segment") else robot.segments[index[name]]
        Ti = T[index[name]]
        tips[name] = Ti[:3, 3].copy()
        frames[name] = Ti.copy()
        if name == root_seg:  # the root body: no link from the world, its joint is virtual
            continue
        P = pose_of(parent)
        start, end = P[:3, 3], Ti[:3, 3]
        j = seg.joint
        jtype = getattr(j.type, "name", str(j.type)).lower()
        if jtype == "revolute":
            jp = P[:3, :3] @ np.asarray(j.origin, dtype=np.float64) + P[:3, 3]
        else:
            jp = start.copy()
        if j.is_moving:
            axis = P[:3, :3] @ np.asarray(j.axis, dtype=np.float64)
            joints.append(JointMark(j.name, name, jtype, jp, axis / max(np.linalg.norm(axis), 1e-300)))
        pts = [start]
        for p in (jp, end):
            if np.linalg.norm(p - pts[-1]) > 1e-9:
                pts.append(p)
        if len(pts) >= 2:
            links.append((name, np.array(pts)))
    head = _head_sphere(robot, names, tips, index, pose_of)
    return SkeletonGeometry(robot.base_name, root, tuple(links), tuple(joints), tips, frames, head)


def _head_sphere(robot, names, tips, index, pose_of):
    if "head" not in tips or not hasattr(robot, "parent_of"):
        return None
    top = tips["head"]
    neck = pose_of(robot.parent_of("head"))[:3, 3]
    centre = 0.5 * (top + neck)
    # the head's subtree: segments whose chain up passes through "head"
    inside = [top]
    for n in names:
        k, seen = n, 0
        while k in index and k != "head" and seen < len(names):
            k, seen = robot.parent_of(k), seen + 1
        if k == "head" and n in tips:
            inside.append(tips[n])
    r = 1.1 * max(float(np.linalg.norm(p - centre)) for p in inside)
    if r < 1e-6:
        return None
    return centre, r


def project(points, view: str) -> np.ndarray:
    """The data coordinates a 2-D view plots: (..., 3) [m] -> (..., 2) [m].

    ``front`` -> (y, z), ``side`` -> (x, z), ``top`` -> (y, x): true base-frame
    coordinates; the views invert their horizontal axis (see the module's table),
    so use :func:`screen_coordinates` for where a point appears to the viewer.
    """
    _check_view(view)
    if view == "3d":
        raise ValueError("the '3d' view has no 2-D projection; use 'front', 'side' or 'top'")
    p = np.asarray(points, dtype=np.float64)
    if p.shape[-1:] != (3,):
        raise ShapeError(f"points must have shape (..., 3), got {p.shape}")
    s = _VIEW_SPECS[view]
    return np.stack([p[..., s.h], p[..., s.v]], axis=-1)


def screen_coordinates(points, view: str) -> np.ndarray:
    """Where points appear to the viewer of a 2-D view: (..., 3) [m] -> (..., 2) (right, up) [m].

    ``front`` -> (-y, z) (the robot's right hand, y > 0, on the viewer's left),
    ``side`` -> (-x, z) (the face, x < 0, on the right), ``top`` -> (-y, x).
    Each is right-handed: right x up points at the viewer.
    """
    hv = project(points, view)
    s = _VIEW_SPECS[view]
    return hv * np.array([s.h_sign, s.v_sign], dtype=np.float64)


# --- drawing -------------------------------------------------------------------------------------


def _new_axes(view: str, figsize=None):
    _matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize or ((6.0, 6.0) if view == "3d" else (5.0, 6.0)), layout="constrained")
    FigureCanvasAgg(fig)
    if view == "3d":
        return fig.add_subplot(projection="3d")
    return fig.add_subplot()


def _is_3d(ax) -> bool:
    return getattr(ax, "name", "") == "3d"


def _as_targets(targets) -> list[np.ndarray]:
    """Targets -> list of (4, 4) poses or (3,) points [m]."""
    if targets is None:
        return []
    if isinstance(targets, np.ndarray) and targets.dtype != object:
        arr = np.asarray(targets, dtype=np.float64)
        if arr.shape in ((3,), (4, 4)):
            return [arr]
        if arr.ndim == 2 and arr.shape[1] == 3:
            return list(arr)
        if arr.ndim == 3 and arr.shape[1:] == (4, 4):
            return list(arr)
        raise ShapeError(f"targets must be (3,), (n, 3), (4, 4) or (n, 4, 4), got {arr.shape}")
    out = []
    for t in targets:
        a = np.asarray(t, dtype=np.float64)
        if a.shape not in ((3,), (4, 4)):
            raise ShapeError(f"each target must be a point (3,) or a pose (4, 4), got {a.shape}")
        out.append(a)
    return out


def _resolve_highlight(robot, highlight) -> list[str]:
    names = robot.segment_names
    if highlight is None:
        return []
    if isinstance(highlight, str):
        highlight = (highlight,)
    highlight = tuple(highlight)
    if highlight == DEFAULT_HIGHLIGHT:
        present = [n for n in highlight if n in names]
        if present:
            return present
        # another robot: its leaves are its end-effectors
        parents = set(_parents(robot))
        return [n for n in names if n not in parents and n not in _VIRTUAL_SEGMENTS]
    for n in highlight:
        if n not in names:
            raise UnknownNameError(n, names, "segment to highlight")
    return list(highlight)


def _segments_with_breaks(starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """(n, d) starts and ends -> (3n, d) with NaN rows between segments (one Line2D for many)."""
    n, d = starts.shape
    out = np.full((3 * n, d), np.nan)
    out[0::3], out[1::3] = starts, ends
    return out


def _cluster(points: np.ndarray, tol: float) -> list[list[int]]:
    """Single-linkage groups of points closer than ``tol``."""
    n = len(points)
    group = list(range(n))

    def find(i):
        while group[i] != i:
            group[i] = group[group[i]]
            i = group[i]
        return i

    for i in range(n):
        for k in range(i + 1, n):
            if np.linalg.norm(points[i] - points[k]) < tol:
                group[find(i)] = find(k)
    out: dict[int, list[int]] = {}
    for i in range(n):
        out.setdefault(find(i), []).append(i)
    return list(out.values())


class _Painter:
    """Plots 3-D points on a 2-D view (projected) or on an mplot3d axes."""

    def __init__(self, ax, view: str):
        self.ax, self.view = ax, view
        self.three = view == "3d"

    def xy(self, pts: np.ndarray):
        pts = np.atleast_2d(pts)
        if self.three:
            return pts[:, 0], pts[:, 1], pts[:, 2]
        hv = project(pts, self.view)
        return hv[:, 0], hv[:, 1]

    def plot(self, pts, *args, **kw):
        return self.ax.plot(*self.xy(pts), *args, **kw)[0]

    def screen(self, pts):
        return np.atleast_2d(pts) if self.three else screen_coordinates(np.atleast_2d(pts), self.view)


def draw_skeleton(
    robot,
    q,
    ax=None,
    *,
    view: str = "front",
    show_axes: bool = True,
    show_frames: bool = False,
    axis_length: float = 0.03,
    highlight: Sequence[str] | None = DEFAULT_HIGHLIGHT,
    targets=None,
    title: str | None = None,
    frame_name: str = "iCub root frame",
    color: str | None = None,
    linewidth: float = 2.5,
    label: str | None = None,
    annotate: bool = True,
    label_merge: float | None = None,
    head_outline: bool = True,
    set_labels: bool = True,
):
    """Draw ``robot`` at ``q`` as a skeleton on a matplotlib Axes.

    Args:
        robot: a :class:`~icubkin.Tree` (any tree, floating base included) or a Chain.
        q: (nq,) joint values [rad, m] in ``robot.joint_names`` order, or ``{name: value}``.
        ax: an Axes to draw on (an mplot3d one for ``view="3d"``); None makes a new
            figure on an Agg canvas.
        view: ``"front"``, ``"side"``, ``"top"`` (orthographic projections in the base
            frame, which they take to be the iCub root frame: x backward, y right,
            z up) or ``"3d"``. See the module docstring for the orientation of each.
        show_axes: draw each revolute joint's axis as a segment of ``axis_length`` [m]
            centred on the joint (prismatic axes dashed).
        show_frames: draw every segment's tip frame as an x/y/z (red/green/blue) triad
            of ``axis_length`` [m].
        highlight: segments marked and labelled as end-effectors. The default, the
            iCub's hands, feet, head and eyes, falls back to the tree's leaves when the
            tree has none of them; other names must exist.
        targets: points (3,) / (n, 3) or poses (4, 4) / (n, 4, 4) in the base frame [m],
            drawn as crosses (poses also as triads).
        title: the Axes' title; None leaves it alone.
        frame_name: the frame named in the axis labels, e.g. "y [m] (iCub root frame)".
        color: the links' colour; linewidth: theirs [pt]; label: their legend entry.
        annotate: label the highlighted segments with their names; those closer than
            ``label_merge`` [m] in the view share one label, left to right as seen
            (e.g. "r_eye, head, l_eye"); None: 4.5 % of the drawing's extent.
        head_outline: draw the head's sphere (see :func:`skeleton_geometry`) when the
            tree has a ``head`` segment.
        set_labels: set the axis labels, equal aspect and (2-D) the axis inversion.

    Returns:
        The Axes drawn on. Artists carry gids for inspection: ``"link:<segment>"``
        (one Line2D per segment, data = :func:`project` of its polyline), ``"joints"``,
        ``"axes"``, ``"root"``, ``"effector:<segment>"``, ``"targets"``, ``"frames:x|y|z"``.
    """
    view = _check_view(view)
    _matplotlib()
    geo = skeleton_geometry(robot, q)
    effectors = _resolve_highlight(robot, highlight)
    tgts = _as_targets(targets)
    if ax is None:
        ax = _new_axes(view)
    elif _is_3d(ax) != (view == "3d"):
        raise ValueError(f"view {view!r} needs {'an mplot3d' if view == '3d' else 'a 2-D'} Axes, "
                         f"got a {'3-D' if _is_3d(ax) else '2-D'} one")
    pen = _Painter(ax, view)
    c_link = color or _COLORS["link"]
    primary = color is None or color == _COLORS["link"]
    ms = 4.5 if primary else 3.5

    # links
    for k, (name, pts) in enumerate(geo.links):
        pen.plot(pts, "-", color=c_link, lw=linewidth, solid_capstyle="round", solid_joinstyle="round",
                 zorder=2, gid=f"link:{name}", label=(label if k == 0 and label else "_nolegend_"))
    # the head's sphere: a circle in a 2-D view, a light wire sphere in 3-D
    if head_outline and geo.head is not None:
        _draw_head(pen, geo.head, c_link, linewidth, primary)
    # joints
    if geo.joints:
        jp = np.array([j.position for j in geo.joints])
        pen.plot(jp, "o", ms=ms, mfc=_COLORS["joint_face"], mec=c_link, mew=1.2, zorder=4, gid="joints",
                 label="joints" if primary else "_nolegend_")
    # joint axes
    if show_axes and geo.joints:
        half = 0.5 * float(axis_length)
        for kind, style in (("revolute", "-"), ("prismatic", "--")):
            js = [j for j in geo.joints if j.type == kind]
            if not js:
                continue
            p = np.array([j.position for j in js])
            a = np.array([j.axis for j in js])
            pen.plot(_segments_with_breaks(p - half * a, p + half * a), style, color=_COLORS["axis"],
                     lw=2.0 if primary else 1.2, alpha=1.0 if primary else 0.6, zorder=5,
                     gid="axes" if kind == "revolute" else "axes:prismatic",
                     label=(f"{kind} joint axes" if primary else "_nolegend_"))
    # tip frames
    if show_frames and geo.frames:
        F = np.array(list(geo.frames.values()))
        for i, axname in enumerate(_AXIS_NAMES):
            pen.plot(_segments_with_breaks(F[:, :3, 3], F[:, :3, 3] + axis_length * F[:, :3, i]), "-",
                     color=_COLORS["frame"][i], lw=1.0, zorder=3, gid=f"frames:{axname}",
                     label=(f"frame {axname}" if primary else "_nolegend_"))
    # root body
    pen.plot(geo.root, "s", ms=ms + 2, color=_COLORS["root"] if primary else c_link, zorder=6, gid="root",
             label=(_root_label(robot) if primary else "_nolegend_"))
    # end-effectors
    for k, name in enumerate(effectors):
        if primary:
            pen.plot(geo.tips[name], "D", ms=7, mfc=_COLORS["effector"], mec="white", mew=0.8, zorder=7,
                     gid=f"effector:{name}", label=("end-effectors" if k == 0 else "_nolegend_"))
        else:
            pen.plot(geo.tips[name], "D", ms=6, mfc="none", mec=_COLORS["effector"], mew=1.0, alpha=0.7,
                     zorder=7, gid=f"effector:{name}", label="_nolegend_")
    if annotate and effectors:
        _annotate(pen, geo, effectors, label_merge)
    # targets
    if tgts:
        tp = np.array([t[:3, 3] if t.shape == (4, 4) else t for t in tgts])
        pen.plot(tp, "x", ms=10, mew=2.2, color=_COLORS["target"], zorder=8, gid="targets", label="targets")
        poses = np.array([t for t in tgts if t.shape == (4, 4)])
        if len(poses):
            L = 1.5 * axis_length
            for i in range(3):
                pen.plot(_segments_with_breaks(poses[:, :3, 3], poses[:, :3, 3] + L * poses[:, :3, i]), "-",
                         color=_COLORS["frame"][i], lw=1.5, zorder=8, gid=f"targets:{_AXIS_NAMES[i]}")
    if set_labels:
        _dress(ax, view, frame_name)
    if title is not None:
        ax.set_title(title)
    return ax


def _root_label(robot) -> str:
    name = getattr(robot, "root", robot.base_name)
    return "root body" if name == "root" else f"root body ({name})"


def _draw_head(pen: _Painter, head, color, linewidth, primary) -> None:
    c, r = head
    t = np.linspace(0.0, 2.0 * np.pi, 73)
    if pen.three:
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 17), np.linspace(0, np.pi, 9))
        pen.ax.plot_wireframe(c[0] + r * np.cos(u) * np.sin(v), c[1] + r * np.sin(u) * np.sin(v),
                              c[2] + r * np.cos(v), color=color, lw=0.6, alpha=0.45 if primary else 0.3,
                              gid="head")
        return
    h, v = project(c, pen.view)
    pen.ax.plot(h + r * np.cos(t), v + r * np.sin(t), "-", color=color, lw=0.7 * linewidth, zorder=2, gid="head",
                label="_nolegend_")


def _annotate(pen: _Painter, geo: SkeletonGeometry, effectors: list[str], merge: float | None) -> None:
    pts = np.array([geo.tips[n] for n in effectors])
    scr = pen.screen(pts)
    allscr = pen.screen(geo.points())
    lo, hi = allscr.min(axis=0), allscr.max(axis=0)
    extent = float(max(np.max(hi - lo), 1e-9))
    centre = 0.5 * (lo + hi)
    for group in _cluster(scr, 0.045 * extent if merge is None else float(merge)):
        if pen.three:
            order = sorted(group, key=lambda i: effectors[i])
        else:
            order = sorted(group, key=lambda i: scr[i, 0])  # left to right as the viewer sees them
        text = ", ".join(effectors[i] for i in order)
        anchor3 = pts[group].mean(axis=0)
        if pen.three:
            x, y, z = anchor3
            pen.ax.text(x, y, z + 0.02 * extent, text, fontsize=8, color=_COLORS["effector"], zorder=9,
                        ha="center", va="bottom", gid="label")
            continue
        a = scr[group].mean(axis=0)
        d = a - centre
        d = d / max(np.linalg.norm(d), 1e-12)
        off = 9.0 * d
        ha = "right" if d[0] < -0.35 else ("left" if d[0] > 0.35 else "center")
        va = "top" if d[1] < -0.35 else ("bottom" if d[1] > 0.35 else "center")
        h, v = pen.xy(anchor3)
        pen.ax.annotate(text, (h[0], v[0]), xytext=tuple(off), textcoords="offset points", ha=ha, va=va,
                        fontsize=8, color=_COLORS["effector"], zorder=9, gid="label",
                        bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.75})


def _dress(ax, view: str, frame_name: str) -> None:
    suffix = f" [m] ({frame_name})" if frame_name else " [m]"
    if view == "3d":
        ax.set_xlabel("x" + suffix, fontsize=8)
        ax.set_ylabel("y" + suffix, fontsize=8)
        ax.set_zlabel("z" + suffix, fontsize=8)
        ax.tick_params(labelsize=7)
        from matplotlib.ticker import MaxNLocator

        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(MaxNLocator(4))
        ax.view_init(elev=20.0, azim=-130.0)  # from the front (-x), the robot's left (-y), above
        _equal_3d(ax)
        return
    s = _VIEW_SPECS[view]
    ax.set_xlabel(_AXIS_NAMES[s.h] + suffix)
    ax.set_ylabel(_AXIS_NAMES[s.v] + suffix)
    ax.set_aspect("equal", adjustable="datalim")
    ax.margins(0.08)
    if (s.h_sign < 0) != ax.xaxis_inverted():
        ax.invert_xaxis()
    if (s.v_sign < 0) != ax.yaxis_inverted():
        ax.invert_yaxis()
    ax.grid(True, lw=0.4, alpha=0.5)


def _equal_3d(ax, bounds=None) -> None:
    """Equal scale on the three axes of an mplot3d Axes: the box's sides follow the data's spans."""
    if bounds is None:
        lims = np.array([ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()])
    else:
        lims = np.asarray(bounds, dtype=np.float64).T
    span = np.maximum(lims[:, 1] - lims[:, 0], 0.25 * float(np.max(lims[:, 1] - lims[:, 0])))
    c = lims.mean(axis=1)
    ax.set_xlim3d(c[0] - span[0] / 2, c[0] + span[0] / 2)
    ax.set_ylim3d(c[1] - span[1] / 2, c[1] + span[1] / 2)
    ax.set_zlim3d(c[2] - span[2] / 2, c[2] + span[2] / 2)
    ax.set_box_aspect(tuple(span), zoom=0.85)


def _set_box(ax, view: str, lo: np.ndarray, hi: np.ndarray) -> None:
    """Limits of the box [lo, hi] (3,) [m] of the base frame, equal aspect (3-D: its enclosing cube)."""
    if view == "3d":
        _equal_3d(ax, np.stack([lo, hi]))
        return
    s = _VIEW_SPECS[view]
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlim(*((hi[s.h], lo[s.h]) if s.h_sign < 0 else (lo[s.h], hi[s.h])))
    ax.set_ylim(*((hi[s.v], lo[s.v]) if s.v_sign < 0 else (lo[s.v], hi[s.v])))


def _view_size(view: str, lo: np.ndarray, hi: np.ndarray) -> tuple[float, float]:
    """(width, height) [m] a view of the box [lo, hi] shows."""
    span = hi - lo
    if view == "3d":
        return 0.75 * float(span.max()), float(span.max())
    s = _VIEW_SPECS[view]
    return float(span[s.h]), float(span[s.v])


def draw_views(
    robot,
    q,
    *,
    views: Iterable[str] = ("front", "side", "top"),
    q_second=None,
    labels: Sequence[str] = ("pose", "second pose"),
    targets=None,
    title: str | None = None,
    figsize=None,
    frame_name: str = "iCub root frame",
    **options,
):
    """One figure, one subplot per view (in a row), of ``robot`` at ``q`` and, lighter, at ``q_second``.

    Args:
        robot, q: as for :func:`draw_skeleton`; q (nq,) [rad, m] or ``{name: value}``.
        views: names from :data:`VIEWS`.
        q_second: an optional second configuration, drawn underneath in a lighter colour.
        labels: legend entries of the two poses.
        targets: points or poses [m] drawn in every view (see :func:`draw_skeleton`).
        title: the figure's title. figsize: inches; by default the views' sizes at one scale.
        frame_name: the frame named in the axis labels.
        options: passed to :func:`draw_skeleton` (``show_axes``, ``show_frames``,
            ``axis_length``, ``highlight``, ``head_outline``, ...).

    All views show one box of the base frame (every drawn point of both poses
    and the targets, padded; no side under half the longest), and the subplots' widths follow the box's sides,
    so the 2-D views share one scale [m] and their common coordinates line up
    (front and side: z; front and top: y). Returns the
    :class:`matplotlib.figure.Figure` (Agg canvas), with a legend below the views.
    """
    views = tuple(_check_view(v) for v in ([views] if isinstance(views, str) else views))
    if not views:
        raise ValueError(f"draw_views needs at least one view from {VIEWS}")
    _matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    pts = [skeleton_geometry(robot, q).points()]
    if q_second is not None:
        pts.append(skeleton_geometry(robot, q_second).points())
    tg = _as_targets(targets)
    if tg:
        pts.append(np.array([t[:3, 3] if t.shape == (4, 4) else t for t in tg]))
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.12 * float(max(np.max(hi - lo), 1e-3))
    lo, hi = lo - pad, hi + pad
    # no side of the box under half the longest, so narrow views keep room for their labels
    grow = np.maximum(0.5 * float(np.max(hi - lo)) - (hi - lo), 0.0) / 2
    lo, hi = lo - grow, hi + grow
    sizes = [_view_size(v, lo, hi) for v in views]
    tallest = max(h for _, h in sizes)
    widths = [w for w, _ in sizes]
    if figsize is None:
        panel_h = 4.6  # inches for the tallest view
        figsize = (sum(panel_h * w / tallest + 1.0 for w in widths), panel_h + 1.4)
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(1, len(views), width_ratios=widths)
    options = dict(options)
    merge = options.pop("label_merge", 0.045 * tallest)
    second = {k: v for k, v in options.items() if k not in ("annotate", "show_frames")}
    label1, label2 = (*labels, "pose", "second pose")[:2]
    for k, view in enumerate(views):
        ax = fig.add_subplot(gs[0, k], projection="3d" if view == "3d" else None)
        if q_second is not None:
            draw_skeleton(robot, q_second, ax, view=view, color=_COLORS["link2"], linewidth=2.0, label=label2,
                          annotate=False, show_frames=False, frame_name=frame_name, targets=None, **second)
        draw_skeleton(robot, q, ax, view=view, label=label1, targets=tg or None, frame_name=frame_name,
                      label_merge=merge, **options)
        _set_box(ax, view, lo, hi)
        ax.set_title(_VIEW_SPECS[view].title if view != "3d" else "3-D\nfrom the front left, above", fontsize=9)
    handles, names = fig.axes[0].get_legend_handles_labels()
    rank = {label1: 0, label2: 1}
    order = sorted(range(len(names)), key=lambda i: (rank.get(names[i], 2), i))
    seen, hs, ls = set(), [], []
    for i in order:
        if names[i] not in seen:
            seen.add(names[i])
            hs.append(handles[i])
            ls.append(names[i])
    fig.legend(hs, ls, loc="outside lower center", ncol=min(len(ls), 5), fontsize=8, frameon=False)
    if title:
        fig.suptitle(title)
    return fig


def save_figure(fig, path, dpi: int = 150) -> Path:
    """Write ``fig`` (a Figure, or an Axes' figure) to ``path`` as a PNG at ``dpi``; returns the path.

    The file is always PNG, on a white background; a path without a suffix gets
    ``.png``; parent folders are created.
    """
    _matplotlib()
    fig = getattr(fig, "figure", fig) if not hasattr(fig, "savefig") else fig
    p = Path(path)
    if not p.suffix:
        p = p.with_suffix(".png")
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=dpi, format="png", facecolor="white")
    return p
