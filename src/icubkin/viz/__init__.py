"""Drawings of kinematic trees (optional: needs matplotlib, ``pip install icubkin[report]``).

Importing this package does not import matplotlib; the drawing functions do,
on an Agg canvas (no display needed).
"""

from .skeleton import (
    DEFAULT_HIGHLIGHT,
    VIEWS,
    JointMark,
    SkeletonGeometry,
    UnknownViewError,
    draw_skeleton,
    draw_views,
    project,
    save_figure,
    screen_coordinates,
    skeleton_geometry,
)

__all__ = [
    "DEFAULT_HIGHLIGHT", "VIEWS", "JointMark", "SkeletonGeometry", "UnknownViewError", "draw_skeleton",
    "draw_views", "project", "save_figure", "screen_coordinates", "skeleton_geometry",
]
