"""The named views of a drawing: orthographic projections of base-frame points to 2-D (no matplotlib).

The views assume the iCub root-frame convention (x backward, y right, z up:
``icubkin.icub()``'s default frame), so that the robot faces -x; units are metres:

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
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

import numpy as np

from ..errors import IcubkinError, ShapeError

__all__ = [
    "AXIS_NAMES",
    "VIEWS",
    "VIEW_SPECS",
    "UnknownViewError",
    "ViewSpec",
    "check_view",
    "project",
    "screen_coordinates",
    "view_size",
]

#: The view names :func:`~icubkin.viz.draw_skeleton` and :func:`~icubkin.viz.draw_views` accept.
VIEWS = ("front", "side", "top", "3d")

#: The base frame's axes, by coordinate index.
AXIS_NAMES = ("x", "y", "z")


@dataclass(frozen=True)
class ViewSpec:
    """One 2-D view: which base-frame coordinates it plots and which way its axes run.

    Attributes:
        h: the base-frame coordinate (0, 1, 2 = x, y, z) on the horizontal axis.
        v: the base-frame coordinate on the vertical axis.
        h_sign: +1 when it increases to the viewer's right, -1 when the horizontal axis is inverted.
        v_sign: +1 when it increases upwards.
        title: a caption saying where the viewer stands.
    """

    h: int
    v: int
    h_sign: int
    v_sign: int
    title: str


#: The 2-D views (``"3d"`` has none: it is drawn on an mplot3d axes).
VIEW_SPECS = {
    "front": ViewSpec(1, 2, -1, +1, "front\nfrom \u2212x, facing the robot"),
    "side": ViewSpec(0, 2, -1, +1, "side\nfrom +y (its right), faces \u2192"),
    "top": ViewSpec(1, 0, -1, +1, "top\nfrom +z (above), faces \u2193"),
}


class UnknownViewError(IcubkinError, ValueError):
    """A view name that is not one of :data:`VIEWS` (the message names the valid ones)."""

    def __init__(self, view):
        self.view = view
        self.available = VIEWS
        self.suggestions = tuple(difflib.get_close_matches(str(view), VIEWS, n=1, cutoff=0.5))
        msg = f"unknown view {view!r}; valid views: {', '.join(map(repr, VIEWS))}"
        if self.suggestions:
            msg += f" (did you mean {self.suggestions[0]!r}?)"
        super().__init__(msg)


def check_view(view) -> str:
    """``view`` itself when it is one of :data:`VIEWS`; else :class:`UnknownViewError`."""
    if not isinstance(view, str) or view not in VIEWS:
        raise UnknownViewError(view)
    return view


def project(points, view: str) -> np.ndarray:
    """The data coordinates a 2-D view plots: (..., 3) [m] -> (..., 2) [m].

    ``front`` -> (y, z), ``side`` -> (x, z), ``top`` -> (y, x): true base-frame
    coordinates; the views invert their horizontal axis (see the module's table),
    so use :func:`screen_coordinates` for where a point appears to the viewer.
    """
    check_view(view)
    if view == "3d":
        raise ValueError("the '3d' view has no 2-D projection; use 'front', 'side' or 'top'")
    p = np.asarray(points, dtype=np.float64)
    if p.shape[-1:] != (3,):
        raise ShapeError(f"points must have shape (..., 3), got {p.shape}")
    s = VIEW_SPECS[view]
    return np.stack([p[..., s.h], p[..., s.v]], axis=-1)


def screen_coordinates(points, view: str) -> np.ndarray:
    """Where points appear to the viewer of a 2-D view: (..., 3) [m] -> (..., 2) (right, up) [m].

    ``front`` -> (-y, z) (the robot's right hand, y > 0, on the viewer's left),
    ``side`` -> (-x, z) (the face, x < 0, on the right), ``top`` -> (-y, x).
    Each is right-handed: right x up points at the viewer.
    """
    hv = project(points, view)
    s = VIEW_SPECS[view]
    return hv * np.array([s.h_sign, s.v_sign], dtype=np.float64)


def view_size(view: str, lo: np.ndarray, hi: np.ndarray) -> tuple[float, float]:
    """(width, height) [m] a view of the base-frame box [lo, hi] (two (3,) corners) shows.

    For ``"3d"``: a rough footprint of the box's longest side (3/4 of it wide, all of it tall).
    """
    check_view(view)
    span = np.asarray(hi, dtype=np.float64) - np.asarray(lo, dtype=np.float64)
    if view == "3d":
        return 0.75 * float(span.max()), float(span.max())
    s = VIEW_SPECS[view]
    return float(span[s.h]), float(span[s.v])
