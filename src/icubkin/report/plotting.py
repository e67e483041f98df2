"""What the report's figures share: matplotlib on an Agg canvas (no display, pyplot untouched), one style.

Metres in the iCub root frame (x backward, y to the robot's right, z up), one
colour per method throughout (:data:`COLORS`). Each experiment of
:mod:`icubkin.report.experiments` draws its own figures with these helpers.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .formatting import FRAME

if TYPE_CHECKING:  # matplotlib is imported where a figure is drawn, never on import
    from matplotlib.typing import RcKeyType

__all__ = ["COLORS", "STYLE", "new_figure", "front", "side", "dress_front", "dress_side", "locator", "circle_pairs"]

#: One colour per method, everywhere.
COLORS = {
    "wdls": "#1f77b4",  # KDL 1.5's wdls (the seed's velocity solver)
    "dls": "#ff7f0e",  # the seed's formula, damping always on
    "nr_jl": "#d62728",  # KDL's NR_JL with limits (the seed's)
    "nr_jl_nolim": "#8c564b",  # NR_JL without limits
    "nr_jl_free": "#e377c2",  # NR_JL, torso free
    "nr_jl_first": "#7f7f7f",  # the seed's first attempt (Fig. 6.3)
    "default_frozen": "#2ca02c",  # the default IK, torso frozen
    "default_free": "#9467bd",  # the default IK, torso free
    "circle": "#f2c200",  # the seed's "yellow circle"
    "target": "black",
    "goal": "#c2185b",
}

#: The matplotlib style of every figure (an ``rc_context``).
STYLE: dict[RcKeyType, Any] = {
    "font.size": 10,
    "axes.titlesize": 10.5,
    "axes.labelsize": 10,
    "legend.fontsize": 8.5,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "figure.titlesize": 12.5,
    "figure.titleweight": "bold",
    "savefig.facecolor": "white",
}


def new_figure(w, h, nrows=1, ncols=1, **kw):
    """A (w, h) inch figure on an Agg canvas and its axes, always a 2-D (nrows, ncols) array."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure as MplFigure

    fig = MplFigure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def front(ax, pts, *args, **kw):
    """Plot points (..., 3) seen from the front: y horizontal (inverted: the robot's right on the left), z up."""
    pts = np.asarray(pts)
    return ax.plot(pts[..., 1], pts[..., 2], *args, **kw)


def side(ax, pts, *args, **kw):
    """Plot points seen from the robot's right: x horizontal (inverted: the face to the right), z up."""
    pts = np.asarray(pts)
    return ax.plot(pts[..., 0], pts[..., 2], *args, **kw)


def dress_front(ax, title=None):
    """Label a front view (y, z in the root frame), the robot's right on the left, equal scales."""
    if not ax.xaxis_inverted():
        ax.invert_xaxis()
    ax.set_xlabel(f"y [m] ({FRAME})")
    ax.set_ylabel(f"z [m] ({FRAME})")
    ax.set_aspect("equal", adjustable="datalim")
    if title:
        ax.set_title(title)


def dress_side(ax, title=None):
    """Label a side view (x, z in the root frame), seen from the robot's right, equal scales."""
    if not ax.xaxis_inverted():
        ax.invert_xaxis()
    ax.set_xlabel(f"x [m] ({FRAME})")
    ax.set_ylabel(f"z [m] ({FRAME})")
    ax.set_aspect("equal", adjustable="datalim")
    if title:
        ax.set_title(title)


def circle_pairs(circle, items, per_row: int, title: str, legend_cols: int = 4):
    """One (front view, side view) pair of axes per item; item = (title, targets, reached, color, path or None).

    Both views of a pair share z and one scale [m]: the front view shows the circle's plane, the side view
    (seen from the robot's right, it faces the right) the depth, where the front view cannot show an error.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure as MplFigure

    n = len(items)
    nrows = int(np.ceil(n / per_row))
    allpts = np.concatenate([circle.dense()] + [np.asarray(it[2]) for it in items])
    span = max(np.ptp(allpts[:, 1]), np.ptp(allpts[:, 2]), 2.6 * circle.radius) * 1.15
    yc = (allpts[:, 1].max() + allpts[:, 1].min()) / 2
    zc = (allpts[:, 2].max() + allpts[:, 2].min()) / 2
    xc = float(circle.center[0])
    xspan = max(2.3 * float(np.max(np.abs(allpts[:, 0] - xc))), 0.45 * span)
    ratios = [span, xspan] * per_row
    fig = MplFigure(figsize=(sum(ratios) / span * 2.9 + 0.6 * per_row, 3.55 * nrows + 1.0), layout="constrained")
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(nrows, 2 * per_row, width_ratios=ratios)
    for k, (ttl, targets, reached, color, path) in enumerate(items):
        row, col = divmod(k, per_row)
        ax = fig.add_subplot(gs[row, 2 * col])
        bx = fig.add_subplot(gs[row, 2 * col + 1], sharey=ax)
        for a, f in ((ax, front), (bx, side)):
            f(a, circle.dense(), color=COLORS["circle"], lw=4, alpha=0.85, label="circle", zorder=1)
            if path is not None and len(path):
                f(a, path, color=color, lw=0.7, alpha=0.5, label="hand path", zorder=2)
            f(
                a,
                targets,
                marker="s",
                ms=6.5,
                mfc="none",
                mec=COLORS["target"],
                ls="none",
                label="input points",
                zorder=3,
            )
            f(a, reached, marker="o", ms=4.5, color=color, ls="none", label="reached points", zorder=4)
        ax.set_xlim(yc + span / 2, yc - span / 2)
        ax.set_ylim(zc - span / 2, zc + span / 2)
        bx.set_xlim(xc + xspan / 2, xc - xspan / 2)
        for a in (ax, bx):
            a.set_aspect("equal", adjustable="box")
        ax.set_xlabel(f"y [m] ({FRAME})", fontsize=8)
        ax.set_ylabel(f"z [m] ({FRAME})", fontsize=8)
        bx.set_xlabel(f"x [m] ({FRAME})", fontsize=7.5)
        bx.tick_params(labelleft=False)
        for a in (ax, bx):
            a.tick_params(labelsize=7.5)
            a.xaxis.set_major_locator(locator())
        ax.set_title(ttl, fontsize=8.5, loc="left")
        bx.set_title("side", fontsize=8)
    h, lab = fig.axes[0].get_legend_handles_labels()  # the first item's front view
    fig.legend(h, lab, loc="outside lower center", ncol=legend_cols, frameon=False)
    fig.suptitle(title)
    return fig


def locator():
    """At most 4 ticks: the small panels stay legible."""
    from matplotlib.ticker import MaxNLocator

    return MaxNLocator(4)
