"""A top view of a walk plan: the footprints (contact boxes), the planned ZMP and the CoM.

matplotlib's object API on an Agg canvas (no pyplot, no display needed). World frame, seen from
above (x right, y up on the page), metres.
"""

from __future__ import annotations

__all__ = ["plot_plan"]


def plot_plan(plan, path=None, ax=None, title: str | None = None):
    """Draw ``plan`` (a :class:`~icubkin.walking.WalkPlan`) from above: every footprint's contact box
    (left blue, right red; the initial ones dashed), the ZMP reference, the CoM and the DCM.

    ``ax``: a matplotlib Axes to draw into (default: a new figure); ``path``: where to save the
    figure (png, svg, ...). Returns the Figure.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon

    if ax is None:
        fig = Figure(figsize=(8, 5), layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    colours = {"l": "tab:blue", "r": "tab:red"}
    shapes = dict(zip("lr", plan.soles))
    from .plan import contact_polygon as support_polygon

    for side, T in (("l", plan.steps.left), ("r", plan.steps.right)):
        box = support_polygon([shapes[side]], [T])
        ax.add_patch(Polygon(box, closed=True, fill=False, ec=colours[side], ls="--", lw=1.0))
    for k, s in enumerate(plan.steps):
        box = support_polygon([shapes[s.side]], [s.pose])
        ax.add_patch(Polygon(box, closed=True, fc=colours[s.side], alpha=0.15, ec=colours[s.side], lw=1.0))
        c = box.mean(axis=0)
        ax.annotate(str(k + 1), c, ha="center", va="center", fontsize=7, color=colours[s.side])
    ax.plot(plan.zmp[:, 0], plan.zmp[:, 1], color="tab:green", lw=1.2, label="ZMP (planned)")
    ax.plot(plan.dcm[:, 0], plan.dcm[:, 1], color="tab:purple", lw=0.8, ls=":", label="DCM")
    ax.plot(plan.com[:, 0], plan.com[:, 1], color="black", lw=1.2, label="CoM")
    ax.plot(*plan.com[0, :2], "o", color="black", ms=4)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("world x [m]")
    ax.set_ylabel("world y [m]")
    n = len(plan.steps)
    ax.set_title(title or f"{n} steps, {plan.duration:.1f} s, least ZMP margin {plan.min_margin * 1e3:.1f} mm")
    ax.legend(loc="best", fontsize=8)
    ax.grid(True, lw=0.3)
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
