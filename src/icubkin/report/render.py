"""Turn the results of :mod:`icubkin.report.reproduce` into figures, one HTML page and a Markdown file.

The page is built as a list of blocks (headings, paragraphs, tables,
figures, preformatted text) and written twice: :func:`to_html` (one
self-contained file, the figures embedded as ``data:image/png;base64``, no
external reference) and :func:`to_markdown` (the figures as
``figures/<name>.png`` beside it). Every number in the text comes from the
results; the seed's own numbers and words are labelled as the seed's.

Plots: matplotlib on an Agg canvas (no display, pyplot untouched), metres in
the iCub root frame (x backward, y to the robot's right, z up), one colour
per method throughout (:data:`COLORS`).
"""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import experiments as E

__all__ = ["COLORS", "Heading", "Para", "Table", "Figure", "Pre", "Bullets", "build_document", "make_figures",
           "to_html", "to_markdown", "write_report", "SECTIONS", "FIGURES"]

FRAME = "iCub root frame"
CHECK, CROSS = "\u2713", "\u2717"

#: One colour per method, everywhere.
COLORS = {
    "wdls": "#1f77b4",            # KDL 1.5's wdls (the seed's velocity solver)
    "dls": "#ff7f0e",             # the seed's formula, damping always on
    "nr_jl": "#d62728",           # KDL's NR_JL with limits (the seed's)
    "nr_jl_nolim": "#8c564b",     # NR_JL without limits
    "nr_jl_free": "#e377c2",      # NR_JL, torso free
    "nr_jl_first": "#7f7f7f",     # the seed's first attempt (Fig. 6.3)
    "default_frozen": "#2ca02c",  # the default IK, torso frozen
    "default_free": "#9467bd",    # the default IK, torso free
    "circle": "#f2c200",          # the seed's "yellow circle"
    "target": "black",
    "goal": "#c2185b",
}

#: Section anchors, in order (the tests check each is on the page).
SECTIONS = ("setup", "fk", "drawing", "reach", "circle-controller", "circle-ik", "out-of-reach", "future-work",
            "timings")
#: Figure names (files figures/<name>.png), in order.
FIGURES = ("robot_q0", "robot_reach", "reach_grid", "reach_paths", "reach_convergence", "circle_controller",
           "circle_ik", "circle_ik_distances", "out_of_reach", "orientation", "torso", "tree_example")

_STYLE = {
    "font.size": 10, "axes.titlesize": 10.5, "axes.labelsize": 10, "legend.fontsize": 8.5,
    "xtick.labelsize": 9, "ytick.labelsize": 9, "axes.grid": True, "grid.alpha": 0.3, "grid.linewidth": 0.6,
    "axes.spines.top": False, "axes.spines.right": False, "figure.titlesize": 12.5, "figure.titleweight": "bold",
    "savefig.facecolor": "white",
}


# --- the document model --------------------------------------------------------------------------
@dataclass
class Heading:
    level: int
    text: str
    anchor: str = ""


@dataclass
class Para:
    text: str
    kind: str = "p"  # "p", "finding", "seed", "note"


@dataclass
class Table:
    header: list
    rows: list
    caption: str = ""


@dataclass
class Figure:
    name: str
    caption: str
    png: bytes = field(repr=False, default=b"")


@dataclass
class Pre:
    text: str


@dataclass
class Bullets:
    items: list


# --- number formatting ---------------------------------------------------------------------------
def mm(x_m: float) -> str:
    """A distance given in metres, written in millimetres with sensible digits."""
    if x_m is None or not np.isfinite(x_m):
        return "NaN"
    v = float(x_m) * 1000.0
    if v >= 99.95:
        return f"{v:.0f} mm"
    if v >= 0.995:
        return f"{v:.1f} mm"
    if v >= 0.00995:
        return f"{v:.2f} mm"
    return f"{v:.0e} mm"


def rad(x: float) -> str:
    """An angle [rad] with sensible digits."""
    if x is None or not np.isfinite(x):
        return "NaN"
    return f"{x:.3f} rad" if abs(x) >= 0.0995 or x == 0 else (f"{x:.4f} rad" if abs(x) >= 0.001 else f"{x:.0e} rad")


def pct(f: float) -> str:
    return f"{100.0 * float(f):.0f} %"


def _g(x: float) -> str:
    return f"{float(x):g}"


def _names(names) -> str:
    """Joint names without the arm's ``r_`` prefix, comma-separated ("none" if empty)."""
    return ", ".join(n[2:] if n.startswith("r_") else n for n in names) if names else "none"


def _yes(b) -> str:
    return "yes" if b else "no"


# --- figures -------------------------------------------------------------------------------------
def _figure(w, h, nrows=1, ncols=1, **kw):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure as MplFigure

    fig = MplFigure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def _front(ax, pts, *args, **kw):
    """Plot points (..., 3) seen from the front: y horizontal (inverted: the robot's right on the left), z up."""
    pts = np.asarray(pts)
    return ax.plot(pts[..., 1], pts[..., 2], *args, **kw)


def _side(ax, pts, *args, **kw):
    """Plot points seen from the robot's right: x horizontal (inverted: the face to the right), z up."""
    pts = np.asarray(pts)
    return ax.plot(pts[..., 0], pts[..., 2], *args, **kw)


def _dress_front(ax, title=None):
    if not ax.xaxis_inverted():
        ax.invert_xaxis()
    ax.set_xlabel(f"y [m] ({FRAME})")
    ax.set_ylabel(f"z [m] ({FRAME})")
    ax.set_aspect("equal", adjustable="datalim")
    if title:
        ax.set_title(title)


def _dress_side(ax, title=None):
    if not ax.xaxis_inverted():
        ax.invert_xaxis()
    ax.set_xlabel(f"x [m] ({FRAME})")
    ax.set_ylabel(f"z [m] ({FRAME})")
    ax.set_aspect("equal", adjustable="datalim")
    if title:
        ax.set_title(title)


def _arm_to_tree(q_arm) -> np.ndarray:
    a, rb = E.arm(), E.robot()
    return rb.q_from_dict(dict(zip(a.joint_names, np.asarray(q_arm, dtype=float).tolist())))


_SEED_CELLS = ((0.0, 0.0), (0.1, 0.0), (0.2, 0.0), (0.3, 0.0), (0.2, 0.3), (0.1, 0.3))
_CELL_COLORS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf")
_CELL_STYLES = ("-", "--", "-.", ":", "-", "--")


def fig_robot(res, which: str):
    from ..viz import draw_views

    d = res.drawing
    if which == "q0":
        return draw_views(E.robot(), d.q_zero, labels=("q = 0",), frame_name=FRAME,
                          title="Figure 5.4 reproduced: the whole iCub tree at q = 0 (links, joints, joint axes)")
    return draw_views(E.robot(), d.q_reach, q_second=d.q_zero, labels=("reaching pose (the goal)", "q = 0"),
                      targets=[d.goal], frame_name=FRAME,
                      title="The iCub at the reaching pose whose right-hand pose is our goal (q = 0 lighter)")


def fig_reach_grid(res):
    from matplotlib.colors import LogNorm

    g = res.grid
    solvers, tols = g.solvers, g.tolerances
    fig, axes = _figure(4.2 * len(tols) + 0.8, 3.7 * len(solvers), len(solvers), len(tols))
    norm = LogNorm(vmin=0.1, vmax=1000.0)
    im = None
    for i, s in enumerate(solvers):
        for j, tol in enumerate(tols):
            ax = axes[i][j]
            M = np.full((len(g.lambdas), len(g.elbows)), np.nan)
            for a, lam in enumerate(g.lambdas):
                for b, e in enumerate(g.elbows):
                    r = g.run(s, tol, lam, e)
                    M[a, b] = max(r.pos_error * 1000, 0.1) if r.finite else np.nan
                    mark = CHECK if r.converged else CROSS
                    txt = f"{mark} {r.steps} st\n{mm(r.pos_error)}" if r.finite else "NaN"
                    ax.text(b, a, txt, ha="center", va="center", fontsize=8,
                            color="black" if r.converged else "#5a0000")
            im = ax.imshow(M, cmap="RdYlGn_r", norm=norm, aspect="auto")
            ax.set_xticks(range(len(g.elbows)), [_g(e) for e in g.elbows])
            ax.set_yticks(range(len(g.lambdas)), [_g(v) for v in g.lambdas])
            ax.set_xlabel("initial elbow angle [rad]")
            ax.set_ylabel("\u03bb (damping)")
            ax.grid(False)
            name = "KDL 1.5 wdls (the seed's solver)" if s == "wdls" else "the seed's formula (dls, always damped)"
            ax.set_title(f"{name}\ntolerance e = {_g(tol)}" + (" (the seed's)" if tol == E.SEED_TOLERANCE else ""))
    cb = fig.colorbar(im, ax=[a for row in axes for a in row], shrink=0.8)
    cb.set_label("final distance of the hand to the goal [mm] (log)")
    fig.suptitle("Reaching the goal with the velocity controller: \u2713 converged / \u2717 not, steps, final distance")
    return fig


def fig_reach_paths(res):
    g = res.grid
    tol = E.SEED_TOLERANCE
    fig, axes = _figure(11.0, 4.4 * len(g.solvers), len(g.solvers), 2)
    for i, s in enumerate(g.solvers):
        same = "" if g.lambda_has_effect(s, tol) else "\n(every \u03bb gives the same path: the lines coincide)"
        for k, (lam, e) in enumerate(_SEED_CELLS):
            r = g.run(s, tol, lam, e)
            p = r.path[np.all(np.isfinite(r.path), axis=1)]
            kw = dict(color=_CELL_COLORS[k], ls=_CELL_STYLES[k], lw=1.6 if k < 4 else 2.0,
                      label=f"\u03bb={_g(lam)}, elbow {_g(e)}: {mm(r.pos_error)}")
            _front(axes[i][0], p, **kw)
            _side(axes[i][1], p, **kw)
            for ax, f in ((axes[i][0], _front), (axes[i][1], _side)):
                f(ax, p[-1], marker="o", ms=5, color=_CELL_COLORS[k], ls="none")
        for ax, f in ((axes[i][0], _front), (axes[i][1], _side)):
            f(ax, g.run(s, tol, 0.0, 0.0).path[0], marker="s", ms=7, color="black", ls="none",
              label="start, elbow 0 (q = 0)")
            f(ax, g.run(s, tol, 0.1, 0.3).path[0], marker="s", ms=7, mfc="white", mec="black", ls="none",
              label="start, elbow 0.3")
            f(ax, g.goal[:3, 3], marker="*", ms=15, color=COLORS["goal"], ls="none", label="goal")
        name = "KDL 1.5 wdls" if s == "wdls" else "the seed's formula (dls)"
        _dress_front(axes[i][0], f"{name}, e = {_g(tol)}: seen from the front{same}")
        _dress_side(axes[i][1], f"{name}: seen from the robot's right (it faces \u2192)")
        axes[i][1].legend(loc="center left", bbox_to_anchor=(1.02, 0.5), frameon=False)
    fig.suptitle("Hand paths of the seed's Figures 6.4\u20136.8 cells (dot: where each run stopped)")
    return fig


def fig_reach_convergence(res):
    g = res.grid
    tol = min(g.tolerances)
    fig, axes = _figure(12.5, 7.2, 2, len(g.solvers), sharex=True)
    for j, s in enumerate(g.solvers):
        for k, (lam, e) in enumerate(_SEED_CELLS):
            r = g.run(s, tol, lam, e)
            kw = dict(color=_CELL_COLORS[k], ls=_CELL_STYLES[k], lw=1.5, label=f"\u03bb={_g(lam)}, elbow {_g(e)}")
            d = np.where(np.isfinite(r.pos_errors), r.pos_errors * 1000, np.nan)
            axes[0][j].plot(np.arange(len(d)), np.maximum(d, 1e-3), **kw)
            sg = np.where(np.isfinite(r.sigmas), r.sigmas, np.nan)
            axes[1][j].plot(np.arange(len(sg)), np.maximum(sg, 1e-12), **kw)
        axes[0][j].set_yscale("log")
        axes[0][j].set_ylabel("distance to the goal [mm]")
        name = "KDL 1.5 wdls" if s == "wdls" else "the seed's formula (dls)"
        axes[0][j].set_title(f"{name}, strict tolerance e = {_g(tol)}")
        axes[1][j].set_yscale("log")
        axes[1][j].axhline(E.KDL_EPS, color="black", lw=1.2, ls="--", label="KDL's eps = 1e-5: wdls damps below")
        axes[1][j].set_ylabel("\u03c3_min of the weighted Jacobian")
        axes[1][j].set_xlabel("controller step")
        axes[1][j].set_title(f"{name}: smallest singular value met")
        axes[1][j].set_xscale("symlog", linthresh=10)
        axes[0][j].set_xscale("symlog", linthresh=10)
    h, lab = axes[1][-1].get_legend_handles_labels()
    fig.legend(h, lab, loc="outside right center", frameon=False)
    fig.suptitle("Convergence of the seed's cells, and how close to singular the arm gets")
    return fig


def _circle_pairs(circle, items, per_row: int, title: str, legend_cols: int = 4):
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
    first = None
    for k, (ttl, targets, reached, color, path) in enumerate(items):
        row, col = divmod(k, per_row)
        ax = fig.add_subplot(gs[row, 2 * col])
        bx = fig.add_subplot(gs[row, 2 * col + 1], sharey=ax)
        first = first or ax
        for a, f in ((ax, _front), (bx, _side)):
            f(a, circle.dense(), color=COLORS["circle"], lw=4, alpha=0.85, label="circle", zorder=1)
            if path is not None and len(path):
                f(a, path, color=color, lw=0.7, alpha=0.5, label="hand path", zorder=2)
            f(a, targets, marker="s", ms=6.5, mfc="none", mec=COLORS["target"], ls="none", label="input points",
              zorder=3)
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
            a.xaxis.set_major_locator(_locator())
        ax.set_title(ttl, fontsize=8.5, loc="left")
        bx.set_title("side", fontsize=8)
    h, lab = first.get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncol=legend_cols, frameon=False)
    fig.suptitle(title)
    return fig


def _locator():
    from matplotlib.ticker import MaxNLocator

    return MaxNLocator(4)


def fig_circle_controller(res):
    cc = res.circle_controller
    items = []
    for r in cc.runs:
        path = r.path[r.approach_steps:] if r.path is not None else None
        items.append((f"{r.label}\n{'limits' if r.limits else 'no limits'}, e = {_g(r.tolerance)}: "
                      f"mean {mm(r.distances.mean())}, max {mm(r.distances.max())}", r.targets, r.reached,
                      COLORS[r.solver], path))
    return _circle_pairs(cc.circle, items, 2, "Section 6.3.1: the circle with the velocity controller "
                         "\n(blue: KDL 1.5 wdls, orange: the seed's formula); front and side views")


def _ik_color(run) -> str:
    if run.method == "default":
        return COLORS["default_frozen"] if run.torso == "frozen" else COLORS["default_free"]
    if not run.limits:
        return COLORS["nr_jl_nolim"]
    if run.torso == "free":
        return COLORS["nr_jl_free"]
    if "6.3" in run.label:
        return COLORS["nr_jl_first"]
    return COLORS["nr_jl"]


def fig_circle_ik(res):
    ci = res.circle_ik
    items = [(f"{r.label}\n{int(r.ok.sum())}/{len(r.ok)} reached within the limits; mean {mm(r.distances.mean())}",
              ci.circle.points, r.reached, _ik_color(r), None) for r in ci.runs]
    return _circle_pairs(ci.circle, items, 2, "Figure 6.13 reproduced and extended: the circle by inverse "
                         "kinematics\nyellow: the circle; \u25a1 input points; \u25cf where the solver's joint "
                         "values put the hand (FK)", legend_cols=3)


def fig_circle_ik_distances(res):
    ci = res.circle_ik
    fig, axes = _figure(9.5, 4.6)
    ax = axes[0][0]
    floor = 1e-4
    idx = np.arange(ci.circle.n)
    markers = "osD^v<>p"
    for k, r in enumerate(ci.runs):
        d = np.maximum(r.distances * 1000, floor)
        ax.plot(idx, d, marker=markers[k % len(markers)], ms=5, lw=1.3, color=_ik_color(r),
                label=f"{r.label} ({'within' if r.within_limits.all() else 'outside'} the limits)")
    ax.axhline(E.POINT_POS_TOL * 1000, color="black", ls="--", lw=1, label="1 mm")
    ax.set_yscale("log")
    ax.set_ylim(floor / 2, None)
    ax.set_xticks(idx)
    ax.set_xlabel("circle point (0 = top, then toward the robot's left)")
    ax.set_ylabel("distance to the input point [mm]")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    ax.set_title(f"How far off each circle point is, per solver (3-D distance, log scale; below {floor:g} mm "
                 f"drawn at {floor:g})")
    return fig


def fig_out_of_reach(res):
    from ..viz import draw_views, project

    o = res.out_of_reach
    best = min((r for r in o.runs if r.label.startswith("default")), key=lambda r: r.distance)
    ctrl = min((r for r in o.runs if r.path is not None), key=lambda r: r.qdot_peak)   # the smooth one
    fig = draw_views(E.robot(), _arm_to_tree(best.q), q_second=_arm_to_tree(ctrl.q),
                     labels=(f"{best.label}: {best.distance:.3f} m away", f"{ctrl.label}: {ctrl.distance:.3f} m away"),
                     targets=[o.target[:3, 3]], frame_name=FRAME, views=("front", "side", "top"),
                     title=f"Figure 6.9: a target {o.beyond:g} m beyond the goal (\u2715), out of reach\n"
                           f"(line: the hand's path under the {ctrl.solver} controller)")
    for ax, view in zip(fig.axes, ("front", "side", "top")):
        p = project(ctrl.path[np.all(np.isfinite(ctrl.path), axis=1)], view)
        ax.plot(p[:, 0], p[:, 1], color=COLORS[ctrl.solver], lw=1.8, alpha=0.9)
    return fig


def fig_orientation(res):
    o = res.orientation
    names = list(dict.fromkeys(r.orientation for r in o.runs))
    methods = list(dict.fromkeys(r.method for r in o.runs))
    colors = {"NR_JL (seed's)": COLORS["nr_jl"], "default, torso frozen": COLORS["default_frozen"],
              "default, torso free": COLORS["default_free"]}
    fig, axes = _figure(10.0, 4.2)
    ax = axes[0][0]
    w = 0.8 / len(methods)
    for j, m in enumerate(methods):
        vals = [next(r.fraction_ok for r in o.runs if r.orientation == nm and r.method == m) for nm in names]
        bars = ax.bar(np.arange(len(names)) + (j - (len(methods) - 1) / 2) * w, np.array(vals) * 100, w,
                      color=colors.get(m, "gray"), label=m)
        ax.bar_label(bars, [f"{100 * v:.0f}" for v in vals], fontsize=7.5, padding=1)
    ax.set_xticks(np.arange(len(names)), names)
    ax.set_ylabel("circle points reached within the limits [%]")
    ax.set_ylim(0, 110)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=len(methods), frameon=False)
    ax.set_title("Does another hand orientation help? The same circle, five orientation choices")
    return fig


def fig_torso(res):
    t = res.torso
    fig, axes = _figure(7.5, 4.2)
    ax = axes[0][0]
    spec = (("nr_jl", "frozen", COLORS["nr_jl"], "NR_JL (seed's), torso frozen"),
            ("nr_jl", "free", COLORS["nr_jl_free"], "NR_JL, torso free"),
            ("default", "frozen", COLORS["default_frozen"], "default, torso frozen"),
            ("default", "free", COLORS["default_free"], "default, torso free"))
    look = ((7, 2.2, None), (13, 4.5, "none"), (7, 2.2, None), (6, 1.6, None))   # overlapping lines stay visible
    for k, (m, torso, c, lab) in enumerate(spec):
        v = [t.get(rad, m, torso).fraction_ok * 100 for rad in t.radii]
        ms, lw, mfc = look[k]
        ax.plot(np.array(t.radii) * 100, v, marker="os^D"[k], color=c, lw=lw, ms=ms, label=lab, mew=1.8,
                mfc=c if mfc is None else mfc, ls="-" if torso == "free" else "--", alpha=0.9)
    ax.set_xlabel("circle radius [cm] (centre: the goal; frontal plane; goal orientation)")
    ax.set_ylabel("circle points reached within the limits [%]")
    ax.set_ylim(-5, 108)
    ax.legend(loc="lower left", frameon=False)
    ax.set_title(f"Does freeing the torso help? Circles of {t.n} points, every joint limit respected")
    return fig


def fig_tree(res):
    from ..viz import draw_views

    t = res.tree
    return draw_views(E.robot(), t.example_q, targets=list(t.example_targets), frame_name=FRAME,
                      labels=("tree IK solution",),
                      title="Tree IK: both hands' poses at once (one of the random pairs; \u2715 the two targets)")


_FIGURE_MAKERS = {
    "robot_q0": (lambda r: fig_robot(r, "q0")),
    "robot_reach": (lambda r: fig_robot(r, "reach")),
    "reach_grid": fig_reach_grid,
    "reach_paths": fig_reach_paths,
    "reach_convergence": fig_reach_convergence,
    "circle_controller": fig_circle_controller,
    "circle_ik": fig_circle_ik,
    "circle_ik_distances": fig_circle_ik_distances,
    "out_of_reach": fig_out_of_reach,
    "orientation": fig_orientation,
    "torso": fig_torso,
    "tree_example": fig_tree,
}


def make_figures(res, figdir: Path, progress=None, dpi: int = 110) -> dict:
    """Draw every figure into ``figdir/<name>.png``; returns {name: png bytes}."""
    import matplotlib

    from ..viz import save_figure

    figdir = Path(figdir)
    figdir.mkdir(parents=True, exist_ok=True)
    out = {}
    with matplotlib.rc_context(_STYLE):
        for name in FIGURES:
            fig = _FIGURE_MAKERS[name](res)
            path = save_figure(fig, figdir / f"{name}.png", dpi=dpi)
            out[name] = path.read_bytes()
            fig.clear()
            if progress is not None:
                progress.advance()
    return out


# --- the text ------------------------------------------------------------------------------------
def _setup_section(res) -> list:
    s = res.settings
    g = res.grid
    c = res.circle_controller.circle
    goal = g.goal[:3, 3]
    o = res.out_of_reach
    a = E.arm()
    blocks = [
        Heading(2, "How this was run", "setup"),
        Para("This page reruns the experiments of chapter 6 of the 2009 EPFL report \u201cA kinematic model for the "
             "iCub\u201d (the seed) on icubkin's model of the iCub (the seed's DH tables of October 2008), and answers "
             "the questions of its \u201cFuture work\u201d by measurement. The seed ran its experiments in Webots; we "
             "have no simulator, so we compare what can be compared: the kinematics, and the seed's descriptions of "
             "what the robot did, read as measurable statements (each stated beside its verdict)."),
        Para(f"Mode: **{'quick (small runs, for tests)' if s.quick else 'full'}**. Every number below comes from "
             "this run, except the seed's printed matrices and words, which are labelled as the seed's."),
        Heading(3, "The choices the seed leaves open"),
        Bullets([
            "Frames and units: the iCub root frame (x backward, y to the robot's right, z up), metres, radians. "
            "The FK section uses the seed's Webots frame (x right, y up, z backward) to compare with its matrices.",
            f"The chain: torso + right arm, {a.nq} joints ({', '.join(a.joint_names)}); the seed's \u201cforearm\u201d "
            "is r_wrist_prosup. The torso is frozen (joint weights 0) wherever the seed froze it.",
            "The goal (the seed's \u201ccube\u201d): the right hand's pose (position and orientation) at the reaching "
            f"pose {', '.join(f'{k} = {v:g}' for k, v in g.goal_q.items())} rad (other joints 0), all within the "
            f"limits: hand at ({goal[0]:.4f}, {goal[1]:.4f}, {goal[2]:.4f}) m, i.e. {-goal[0] * 100:.1f} cm in front "
            f"of the torso origin, {goal[1] * 100:.1f} cm to its right, {goal[2] * 100:.1f} cm above it.",
            f"The circle (sections 6.3.1-6.3.2): centre the goal point, radius {c.radius * 100:g} cm, in the frontal "
            f"plane (normal along root x, facing the robot), {c.n} points starting at the top and going toward the "
            "robot's left, every point with the goal's hand orientation.",
            f"The point out of reach (Figure 6.9): the goal moved {o.beyond:g} m forward (-x), at "
            f"({o.target[0, 3]:.3f}, {o.target[1, 3]:.3f}, {o.target[2, 3]:.3f}) m.",
            f"Controller (section 6.3, eqs. 6.1-6.3): time_step {E.SEED_TIME_STEP:g}, gain {E.SEED_GAIN:g}, "
            f"\u0394t 1, joint limits clamped after every step, step budget {s.max_steps} per goal (the seed's "
            "loop had none). Its stopping test e is on the largest pose error component (metres and radians), so "
            f"e = {E.SEED_TOLERANCE:g} accepts a hand up to {E.SEED_TOLERANCE * 100:g} cm off on each axis; we also "
            f"run a strict e = {E.STRICT_TOLERANCE:g}.",
            "Velocity solvers: \u201cwdls\u201d is KDL 1.5's ChainIkSolverVel_wdls reproduced exactly (what the "
            "seed's controller and NR_JL used); \u201cdls\u201d is the seed's own description of it (section 4.1.1), "
            "every singular value damped, s/(s\u00b2+\u03bb\u00b2). The \u201cdefault\u201d IK is icubkin's "
            "(box-constrained Levenberg-Marquardt with restarts, limits respected).",
            f"A circle point counts as reached when the hand is within {E.POINT_POS_TOL * 1000:g} mm and "
            f"{E.POINT_ROT_TOL:g} rad of it with every joint inside its limits.",
            f"Run sizes: {s.max_steps} controller steps per goal, circles of {s.circle_points} points, step budgets "
            f"{', '.join(map(str, s.circle_budgets))} per circle point, circle radii "
            f"{', '.join(f'{r * 100:g}' for r in s.torso_radii)} cm for the torso question, {s.tree_pairs} random "
            f"pairs for the tree IK, random seed {s.seed}.",
        ]),
    ]
    return blocks


def _fk_section(res) -> list:
    from .seed_figures import format_comparison

    fk = res.fk
    worst = max(c.max_abs_diff for c in fk.comparisons)
    rows = [[c.title, ", ".join(f"{k} = {v:g}" for k, v in c.q.items()), f"{c.max_abs_diff:.1e}"]
            for c in fk.comparisons]
    return [
        Heading(2, "6.1\u20136.2 Forward kinematics of a chain and of the tree", "fk"),
        Para("The seed's Figures 6.1 and 6.2 print the end-effector frames KDL and Matlab computed in 2009. We "
             "compute the same frames (the seed's Webots frame, metres) and put them side by side."),
        Table(["frame", "joint values [rad] (others 0)", "largest entry difference"], rows,
              "Our frames against the seed's printed ones (the seed prints 5 to 8 digits)."),
        Pre("\n\n".join(format_comparison(c) for c in fk.comparisons)),
        Para(f"Finding: our forward kinematics reproduces every printed frame to {worst:.1e} (the printing "
             "precision), and the tree gives the same left-hand frame as the chain (largest difference "
             f"{fk.chain_vs_tree:.1e}), as the seed found with KDL.", "finding"),
    ]


def _drawing_section(res) -> list:
    return [
        Heading(2, "Figure 5.4: the iCub drawn", "drawing"),
        Para("The seed drew the iCub with the wiki's Matlab code. Here is the whole tree (torso, arms, legs, head, "
             "eyes) drawn from our model: every segment a link, every joint a dot with its axis (orange), the "
             "end-effectors in red, in three orthographic views of the root frame."),
        Figure("robot_q0", "The iCub at q = 0: front, side and top views (root frame, metres)."),
        Figure("robot_reach", "The reaching pose that defines our goal (the \u2715 at the right hand), over q = 0."),
    ]


def _cell_desc(r: E.ReachRun) -> str:
    if not r.finite:
        return "q became NaN"
    parts = [f"{'converged' if r.converged else 'not converged'} in {r.steps} steps",
             f"ends {mm(r.pos_error)} from the goal", f"first moves {r.first_motion}",
             f"elbow ends at {r.elbow_final:.2f} rad"]
    if r.qdot_peak > E.VIOLENT_QDOT:
        parts.append(f"convulses: |q\u0307| up to {r.qdot_peak:.0f} rad/s, {len(r.at_limits)} arm joints end on limits")
    elif r.overshoot > 0.02:
        parts.append(f"the hand rises {r.overshoot * 100:.0f} cm above where it ends")
    return "; ".join(parts)


def _grid_table(g: E.ReachGrid, solver: str, tol: float) -> Table:
    header = ["\u03bb \\ initial elbow"] + [f"{_g(e)} rad" for e in g.elbows]
    rows = []
    for lam in g.lambdas:
        row = [_g(lam)]
        for e in g.elbows:
            r = g.run(solver, tol, lam, e)
            if not r.finite:
                row.append("NaN")
                continue
            row.append(f"{CHECK if r.converged else CROSS} {r.steps} steps, {mm(r.pos_error)}, "
                       f"{rad(r.rot_error)}, \u03c3min {r.sigma_min:.1e}")
        rows.append(row)
    name = "KDL 1.5 wdls" if solver == "wdls" else "the seed's formula (dls)"
    return Table(header, rows, f"{name}, e = {_g(tol)}: converged (\u2713) or not (\u2717) within "
                               f"{g.params['max_steps']} steps; final hand distance and angle to the goal; smallest "
                               "\u03c3min met.")


def _reach_section(res) -> list:
    g = res.grid
    loose, strict = E.SEED_TOLERANCE, min(g.tolerances)
    blocks = [Heading(2, "6.3 Reaching a point with the velocity controller (Figures 6.4\u20136.8)", "reach"),
              Para(f"The seed's grid: \u03bb \u2208 {{{', '.join(_g(v) for v in g.lambdas)}}} \u00d7 initial elbow "
                   f"\u2208 {{{', '.join(_g(v) for v in g.elbows)}}} rad, every other joint 0 at the start, torso "
                   f"frozen, time_step {E.SEED_TIME_STEP:g}, gain {E.SEED_GAIN:g}, e = {_g(loose)}; run with both "
                   f"velocity solvers, then again with e = {_g(strict)}. Note that the elbow's lower limit is "
                   f"{g.elbow_lower:.3f} rad ({np.rad2deg(g.elbow_lower):.1f}\u00b0): the grid's elbow 0 starts "
                   "outside it, and the first step's clamp puts it on the limit.")]
    for s in g.solvers:
        for tol in g.tolerances:
            blocks.append(_grid_table(g, s, tol))
    blocks.append(Figure("reach_grid", "The grid at a glance: colour = final distance (log), \u2713/\u2717 = "
                                       "converged or not, and the steps used."))
    # the seed's words against ours
    rows = []
    for key, claim in E.SEED_REACH.items():
        lam, e = key
        row = [f"\u03bb={_g(lam)}, elbow {_g(e)}", f"{claim.figure}: {claim.text}", claim.test]
        for s in g.solvers:
            r = g.run(s, loose, lam, e)
            v = E.claim_holds(g, r)
            row.append(f"**{'agrees' if v else 'differs'}**: {_cell_desc(r)}")
        rows.append(row)
    blocks.append(Table(["cell", "the seed observed (Webots)", "our test of it"]
                        + [f"ours, {'KDL 1.5 wdls' if s == 'wdls' else 'seed formula dls'}, e = {_g(loose)}"
                           for s in g.solvers], rows,
                        "The seed's observations (its words, condensed) beside our runs. Cells the seed does not "
                        "describe are in the tables above only."))
    blocks.append(Figure("reach_paths", "The hand's path for the cells the seed describes (front and side views)."))
    blocks.append(Figure("reach_convergence", f"Distance to the goal and the smallest singular value per step "
                                              f"(e = {_g(strict)}); the dashed line is KDL's eps = 1e-5."))
    # KDL's lambda
    wd = [r for r in g.runs if r.solver == "wdls"]
    smin = min(r.sigma_min for r in wd)
    damped = sum(r.damped_steps for r in wd)
    steps = sum(r.steps for r in wd)
    same = not g.lambda_has_effect("wdls", loose) and not g.lambda_has_effect("wdls", strict)
    r00 = g.run("wdls", loose, 0.0, 0.0)
    blocks.append(Heading(3, "What \u03bb means in KDL 1.5's wdls"))
    blocks.append(Para(
        "KDL 1.5's ChainIkSolverVel_wdls applies \u03bb only near a singularity: when the smallest singular value "
        f"\u03c3min of the weighted Jacobian is below eps = {E.KDL_EPS:g}, it damps the singular values below eps by "
        "\u03bb\u00b7sqrt(1 \u2212 (\u03c3min/eps)\u00b2); otherwise it inverts every singular value undamped, "
        "whatever "
        f"\u03bb. In all {len(wd)} wdls runs ({steps} steps) the smallest \u03c3min met was {smin:.1e}, and the "
        f"damping was switched on in {damped} steps. "
        + ("So the four \u03bb rows of the seed's grid are **bit-for-bit identical** with KDL 1.5: \u03bb has no "
           "effect at all here." if same else "\u03bb changed some runs (see the tables).")))
    blocks.append(Para(
        f"The seed's \u03bb = 0 NaN (Figure 6.4) does not happen with KDL 1.5 from this start: \u03c3min at the "
        f"start is {r00.sigmas[0]:.1e}, above eps (the stretched arm is close to, not exactly at, the "
        "singularity), so the step is an undamped pseudo-inverse, finite but huge: it commands up to "
        f"{r00.qdot_peak:.0f} rad/s, throws {len(r00.at_limits)} arm joints onto their limits "
        f"({_names(r00.at_limits)}), and the arm stays there, {mm(r00.pos_error)} from the goal "
        f"({'converged' if r00.converged else 'never converging'}). That is the seed's \u201cconvulsion\u201d without "
        "the NaN. KDL's wdls gives NaN only where a singular value is exactly 0 with no damping (0/0); icubkin's "
        "solver returns the minimum-norm step there instead."))
    # findings
    lam_pos = [v for v in g.lambdas if v > 0]
    w_conv = [e for e in g.elbows if g.run("wdls", loose, lam_pos[0], e).converged]
    w_bad = [e for e in g.elbows if g.run("wdls", loose, lam_pos[0], e).qdot_peak > E.VIOLENT_QDOT]
    w03 = g.run("wdls", loose, lam_pos[0], g.elbows[-1])
    elbow_up = float(E.arm().upper[E.arm().joint_names.index("r_elbow")])
    text = ("Finding: with KDL 1.5's wdls, \u03bb does nothing here and only the start matters. "
            if same else "Finding: ")
    if w_bad:
        never = not any(g.run("wdls", loose, lam_pos[0], e).converged for e in w_bad)
        text += (f"From elbow {', '.join(_g(e) for e in w_bad)} rad the arm convulses onto its limits"
                 f"{' and never converges' if never else ''}; ")
    if w_conv:
        text += (f"from elbow {', '.join(_g(e) for e in w_conv)} rad it converges; at elbow {_g(g.elbows[-1])} "
                 f"the first step throws the elbow to {w03.elbow_first_step:.2f} rad (its upper limit is "
                 f"{elbow_up:.2f}: the seed's \u201cfolds its elbow\u201d) and the hand stops after {w03.steps} "
                 f"steps, {mm(w03.pos_error)} from the goal with e = {_g(loose)}. ")
    dls_rows = {e: [g.run("dls", loose, lam, e) for lam in lam_pos] for e in g.elbows}
    grows = all(all(a.pos_error <= b.pos_error + 1e-9 for a, b in zip(v[:-1], v[1:])) for v in dls_rows.values())
    e_last = g.elbows[-1]
    text += ("The seed saw \u03bb change the robot's behaviour, which KDL 1.5's wdls cannot do from these starts; the "
             "seed's own formula (dls, always damped) does: at elbow " + _g(e_last) + " rad the hand stops "
             + ", ".join(f"{mm(r.pos_error)} (\u03bb = {_g(r.lam)})" for r in dls_rows[e_last]) + " from the goal"
             + (", farther for every larger \u03bb from every start, as the seed reports (\u03bb = 0.1 best)"
                if grows else "") + ". ")
    conv_dls = [r for r in g.runs if r.solver == "dls" and r.tolerance == loose and r.converged and r.lam > 0]
    if conv_dls:
        text += (f"With e = {_g(loose)} those runs stop when the angle error falls to "
                 f"{min(r.rot_error for r in conv_dls):.3f}-{max(r.rot_error for r in conv_dls):.3f} rad, the hand "
                 f"still {mm(min(r.pos_error for r in conv_dls))}-{mm(max(r.pos_error for r in conv_dls))} away: e "
                 "is too loose to say \u201creached\u201d. ")
    strict_dls = [g.run("dls", strict, lam, e) for lam in g.lambdas for e in g.elbows]
    strict_wdls = [g.run("wdls", strict, lam, e) for lam in g.lambdas for e in g.elbows]
    agree = {sv: sum(bool(E.claim_holds(g, g.run(sv, loose, *k))) for k in E.SEED_REACH) for sv in g.solvers}
    text += (f"Of the seed's {len(E.SEED_REACH)} described cells, "
             + " and ".join(f"{agree[sv]} agree with {sv}" for sv in g.solvers) + " under our tests. "
             f"With a strict e = {_g(strict)}, dls converges in "
             f"{sum(r.converged for r in strict_dls)}/{len(strict_dls)} "
             f"cells (to {mm(max(r.pos_error for r in strict_dls if r.converged))} or better) and wdls in "
             f"{sum(r.converged for r in strict_wdls)}/{len(strict_wdls)}.")
    blocks.append(Para(text, "finding"))
    # default IK
    rows = []
    for torso in ("frozen", "free"):
        for e in g.elbows:
            try:
                d = g.default_run(torso, e)
            except KeyError:
                continue
            rows.append([f"torso {torso}", f"{_g(e)} rad", _yes(d.success), mm(d.pos_error), f"{d.rot_error:.1e} rad",
                         str(d.iterations), d.reason, _yes(d.within_limits)])
    if rows:
        blocks.append(Heading(3, "The same goal with the default IK"))
        blocks.append(Table(["torso", "initial elbow", "success", "distance", "angle", "iterations", "reason",
                             "within limits"], rows,
                            "arm.ik(goal, q0) (tol 1e-5 m, 1e-4 rad); \u03bb does not apply, so one row per start."))
        ok = all(r[2] == "yes" for r in rows)
        worst = max(g.default_run(t, e).pos_error for t in ("frozen", "free") for e in g.elbows)
        verdict = "reaches the goal from every start" if ok else "fails from some starts"
        blocks.append(Para(f"Finding: the default IK {verdict}"
                           f", torso frozen or free, within the limits (worst distance {mm(worst)}); the singular "
                           "start that defeats the undamped controller is no obstacle to it.", "finding"))
    return blocks


def _circle_controller_section(res) -> list:
    cc = res.circle_controller
    rows = []
    for r in cc.runs:
        lim = "clamped" if r.limits else "none"
        rows.append([r.label, r.figure, r.solver, _g(r.lam), lim, str(r.budget), _g(r.tolerance),
                     f"{int(r.converged.sum())}/{len(r.converged)}", str(r.steps), mm(r.distances.mean()),
                     mm(r.distances.max()), _names(r.touched_lower), _names(r.touched_upper),
                     _names(r.outside) if not r.limits else "\u2014"])
    budgets = [r for r in cc.runs if r.figure == "6.3.1 (budgets)"]
    lam1 = next((r for r in cc.runs if r.solver == "wdls" and r.lam == 0.1 and r.limits
                 and r.tolerance == E.STRICT_TOLERANCE and r.budget == max(x.budget for x in cc.runs)), None)
    lam2 = next((r for r in cc.runs if r.solver == "wdls" and r.lam == 0.2), None)
    nolim = next((r for r in cc.runs if not r.limits), None)
    seed_e = next((r for r in cc.runs if r.tolerance == E.SEED_TOLERANCE), None)
    dls = [r for r in cc.runs if r.solver == "dls"]
    text = []
    if budgets:
        text.append("more steps per point give a better circle: " + ", ".join(
            f"{r.budget} steps \u2192 mean {mm(r.distances.mean())}, max {mm(r.distances.max())}" for r in budgets))
    if lam1 is not None and lam2 is not None:
        same = np.array_equal(lam1.reached, lam2.reached)
        drawn = "exactly the same circle" if same else "different circles"
        text.append(f"with wdls \u03bb = 0.2 and \u03bb = 0.1 draw {drawn}"
                    f" (mean {mm(lam2.distances.mean())} vs {mm(lam1.distances.mean())})")
    if len(dls) >= 2:
        text.append("with the seed's formula \u03bb matters: " + ", ".join(
            f"\u03bb = {_g(r.lam)} \u2192 mean {mm(r.distances.mean())} in {r.steps} steps" for r in dls))
    if nolim is not None:
        text.append(f"without limits the controller reaches the points (mean {mm(nolim.distances.mean())}) but "
                    f"{len(nolim.outside)} joints leave their limits ({_names(nolim.outside)})")
    if seed_e is not None:
        idle = int(np.sum(seed_e.steps_per_point[1:] == 0))
        text.append(f"with the seed's e = {_g(seed_e.tolerance)} the loop stops as soon as every error component is "
                    f"below {seed_e.tolerance * 100:g} cm (or {_g(seed_e.tolerance)} rad): {idle} of the "
                    f"{len(seed_e.steps_per_point) - 1} points after the first are accepted without a single step, so "
                    f"the hand hardly draws a circle at all (mean {mm(seed_e.distances.mean())}, {seed_e.steps} steps "
                    f"in all)")
    touched = sorted({n for r in cc.runs if r.limits for n in r.touched_lower + r.touched_upper})
    a = E.arm()
    at_start = [n for n, q, lo, up in zip(a.joint_names, cc.q0, a.lower, a.upper)
                if n not in E.TORSO and (abs(q - lo) < 1e-12 or abs(q - up) < 1e-12)]
    return [
        Heading(2, "6.3.1 The circle with the velocity controller (Figures 6.10\u20136.12)", "circle-controller"),
        Para("The controller goes through the circle's points in turn, each from where the previous one stopped, "
             f"with a budget of steps per point; start q = 0 except the elbow at {cc.params['q0']['r_elbow']:g} rad, "
             f"torso frozen, time_step {E.SEED_TIME_STEP:g}, gain {E.SEED_GAIN:g}. The distances are measured at "
             "the end of each point's budget (or when it converged)."),
        Para("16, 100 or 1000 loops per point, \u201cthe more loops we have, the better the shape\u201d; "
             "\u03bb = 0.2 draws a circle \u201cbut not at the right place\u201d (Fig. 6.10), \u03bb = 0.1 "
             "\u201calmost "
             "at the right place\u201d with the minimum attained for the forearm and wrist yaw and the maximum for the "
             "wrist pitch (Fig. 6.11); without limits the elbow is bent and the hand almost, not exactly, at the "
             "right place (Fig. 6.12).", "seed"),
        Table(["run", "seed", "solver", "\u03bb", "limits", "steps/point", "e", "points converged", "steps",
               "mean dist.", "max dist.", "on a lower limit", "on an upper limit", "outside limits"], rows,
              "Every run of the circle: distance of each reached point to its circle point, and the arm joints that "
              "sat on a limit at some step."),
        Figure("circle_controller", "Each run seen from the front: the circle (yellow), the input points (squares), "
                                    "the points reached (dots), the hand's path between them."),
        Para("Finding: " + "; ".join(text) + f". The joints that sat on a limit: {_names(touched)}"
             + (f" ({_names(at_start)} already at the start, q = 0 being its limit)" if at_start else "")
             + " (the seed: the forearm and the wrist yaw at their minimum, the wrist pitch at its maximum).",
             "finding"),
    ]


def _circle_ik_section(res) -> list:
    ci = res.circle_ik
    rows = []
    for r in ci.runs:
        p = r.params
        par = (f"wdls \u03bb={_g(p.get('lambda'))}, maxiter {p.get('maxiter')}, eps {_g(p.get('eps'))}"
               if r.method == "nr_jl" else f"tol {_g(p.get('tol_pos'))} m / {_g(p.get('tol_rot'))} rad")
        q0 = ", ".join(f"{k}={v:g}" for k, v in p.get("q0", {}).items()) or "all 0"
        rows.append([r.label, par, q0, "clamped" if r.limits else "none", r.torso,
                     f"{int(r.solver_success.sum())}/{len(r.ok)}", f"{int(r.ok.sum())}/{len(r.ok)}",
                     mm(r.distances.mean()), mm(r.distances.max()), f"{r.elbow_mean:.2f}",
                     _names(r.at_limits), _names(r.outside)])
    by = {r.label: r for r in ci.runs}
    jl = next(r for r in ci.runs if r.method == "nr_jl" and r.limits and r.torso == "frozen" and "6.3" not in r.label)
    nl = next(r for r in ci.runs if r.method == "nr_jl" and not r.limits)
    first = next((r for r in ci.runs if "6.3" in r.label), None)
    jf = next((r for r in ci.runs if r.method == "nr_jl" and r.torso == "free"), None)
    df = next(r for r in ci.runs if r.method == "default" and r.torso == "frozen")
    dfree = next(r for r in ci.runs if r.method == "default" and r.torso == "free")
    del by
    find = (f"Finding: as the seed found (Fig. 6.13), KDL's NR_JL without limits lands on every input point "
            f"(mean {mm(nl.distances.mean())}) but with {len(nl.outside)} joints outside their limits "
            f"({_names(nl.outside)}); with the limits (clamping) it reaches {int(jl.ok.sum())}/{len(jl.ok)} points "
            f"(mean {mm(jl.distances.mean())}, max {mm(jl.distances.max())}). ")
    if first is not None:
        find += (f"The seed's first attempt (\u03bb 0.2 from q = 0, Fig. 6.3) reaches {int(first.ok.sum())}/"
                 f"{len(first.ok)} (mean {mm(first.distances.mean())}, elbow {first.elbow_mean:.2f} rad on average: "
                 f"{'not folded' if first.elbow_mean < E.BENT_ELBOW else 'folded'}). ")
    find += (f"The default method reaches {int(df.ok.sum())}/{len(df.ok)} points within the limits with the torso "
             f"frozen and {int(dfree.ok.sum())}/{len(dfree.ok)} with it free")
    if jf is not None:
        find += f"; even NR_JL reaches {int(jf.ok.sum())}/{len(jf.ok)} once the torso is free"
    find += (". So this circle is reachable within the limits: here the offset comes from NR_JL's clamping, not "
             "from the model or its reach (the seed suspected its Webots control)." if df.ok.all() or dfree.ok.all()
             else ".")
    return [
        Heading(2, "6.3.2 The circle by inverse position kinematics (Figure 6.13)", "circle-ik"),
        Para("Each circle point is solved on its own from the same start. KDL's NR_JL is run as the seed ran it "
             "(wdls velocity solver, \u03bb 0.1, torso frozen through the joint weights, q0 = 0 except the elbow at "
             "0.3 rad), with and without joint limits, and as its first attempt (\u03bb 0.2 from q = 0); then the "
             "default method with the limits, torso frozen and torso free (the seed's future work), and NR_JL with "
             "the torso free."),
        Para("Without limits the points found are on the input points (Fig. 6.13 b); with the limits "
             "\u201cthe shape is still a circle, but not at the desired position\u201d, blamed on the frozen torso and "
             "the limits of the forearm and wrist.", "seed"),
        Table(["run", "parameters", "q0 [rad]", "limits", "torso", "solver success", "reached (ours)", "mean dist.",
               "max dist.", "mean elbow [rad]", "on a limit", "outside limits"], rows,
              "\u201csolver success\u201d is the solver's own verdict (NR_JL: every error component below 1e-6); "
              "\u201creached\u201d is ours (1 mm, 0.01 rad, within the limits)."),
        Figure("circle_ik", "Like the seed's Figure 6.13, per solver: circle, input points, reached points."),
        Figure("circle_ik_distances", "The distance of every point, per solver."),
        Para(find, "finding"),
    ]


def _out_of_reach_section(res) -> list:
    o = res.out_of_reach
    rows = [[r.label, f"{r.distance:.3f} m", f"{r.closest:.3f} m", _yes(r.success), r.reason,
             f"{r.seconds:.2f} s"] for r in o.runs]
    dfl = [r for r in o.runs if r.label.startswith("default")]
    ctrls = [r for r in o.runs if r.path is not None]
    jl = next(r for r in o.runs if r.label.startswith("NR_JL"))
    reasons = sorted({r.reason for r in dfl})
    best = min(o.runs, key=lambda r: r.distance)
    smooth = min(ctrls, key=lambda r: r.qdot_peak)
    return [
        Heading(2, "Figure 6.9: a point out of reach", "out-of-reach"),
        Para(f"The target is the goal moved {o.beyond:g} m forward; the hand starts {o.start_distance:.3f} m from it. "
             f"No hand can come closer than {o.bound_frozen:.3f} m with the torso frozen and {o.bound_free:.3f} m with "
             "it free (distance to the sphere the summed link lengths can reach, a bound that no real pose attains). "
             f"Controller: \u03bb 0.1, elbow 0.3 start, e = {E.SEED_TOLERANCE:g}, torso frozen; NR_JL as above."),
        Para("\u201cHe nevertheless approaches the solution\u201d.", "seed"),
        Table(["method", "final distance", "closest on the way", "success", "reason", "time"], rows),
        Figure("out_of_reach", f"The closest default solution ({min(dfl, key=lambda r: r.distance).label}, dark) "
                               f"and where the {smooth.solver} controller "
                               "ended (light; the line is its hand's path), with the target (\u2715)."),
        Para("Finding: the controller approaches, as the seed saw, and never converges: "
             + "; ".join(f"{r.label} {o.start_distance:.3f} m \u2192 {r.distance:.3f} m (peak |q\u0307| "
                         f"{r.qdot_peak:.0f} rad/s)" for r in ctrls)
             + f". NR_JL ends {jl.distance:.3f} m away ({jl.reason}"
             + ("; farther than it started" if jl.distance > o.start_distance else "") + "). The default method ends "
             + ", ".join(f"{r.distance:.3f} m away with the torso {r.label.split('torso ')[-1]}" for r in dfl)
             + f" and says why it failed: \u201c{'; '.join(reasons)}\u201d. Closest: {best.label} "
             f"({best.distance:.3f} m).", "finding"),
    ]


def _future_section(res) -> list:
    o, t, tr = res.orientation, res.torso, res.tree
    names = list(dict.fromkeys(r.orientation for r in o.runs))
    methods = list(dict.fromkeys(r.method for r in o.runs))
    rows = []
    for nm in names:
        row = [nm, o.descriptions[nm]]
        for m in methods:
            r = next(x for x in o.runs if x.orientation == nm and x.method == m)
            row.append(f"{pct(r.fraction_ok)} (mean {mm(r.mean_mm / 1000)})")
        rows.append(row)
    best_or = {m: max((x for x in o.runs if x.method == m), key=lambda x: x.fraction_ok) for m in methods}
    pos_only = [x for x in o.runs if x.orientation == "position only"]
    trows = []
    for rad in t.radii:
        trows.append([f"{rad * 100:g} cm"] + [pct(t.get(rad, m, s).fraction_ok) for m in ("nr_jl", "default")
                                              for s in ("frozen", "free")])
    big = t.radii[-1]
    frozen_big, free_big = t.get(big, "default", "frozen"), t.get(big, "default", "free")
    jl_big, jlf_big = t.get(big, "nr_jl", "frozen"), t.get(big, "nr_jl", "free")
    tree_rows = [[k, tr.descriptions.get(k, ""), pct(v), f"{tr.seconds[k]:.2f} s"] for k, v in tr.success.items()]
    return [
        Heading(2, "The seed's open questions, answered by measurement", "future-work"),
        Heading(3, "Does freeing the torso let the arm reach the circle within the limits?"),
        Para("\u201cWe could try to allow the torso to move and see if the iCub can reach the desired "
             "position even if the joint angles are constrained.\u201d", "seed"),
        Para("The solvers as in section 6.3.2, every point from q0 = 0 except the elbow at 0.3 rad: NR_JL with the "
             "wdls velocity solver (\u03bb 0.1, 100 iterations, eps 1e-6, limits clamped), the torso frozen by zero "
             "joint weights or free (weights 1); the default method with the limits, the torso frozen or free."),
        Table(["radius", "NR_JL torso frozen", "NR_JL torso free", "default torso frozen", "default torso free"], trows,
              f"Circle points reached within the limits ({t.n} points per circle, centred on the goal, goal "
              "orientation)."),
        Figure("torso", "Points reached within the limits against the circle's radius."),
        Para(f"Finding: yes. With the torso free, NR_JL reaches {pct(jlf_big.fraction_ok)} and the default method "
             f"{pct(free_big.fraction_ok)} of the {big * 100:g} cm circle within the limits, against "
             f"{pct(jl_big.fraction_ok)} and {pct(frozen_big.fraction_ok)} with it frozen. The clamping solver is the "
             "first obstacle; the frozen torso the second, on larger circles.", "finding"),
        Heading(3, "Does another hand orientation help?"),
        Para("\u201cAs the algorithm needs an orientation of the end-effector, we could try to see if we can "
             "improve the solution by taking another orientation.\u201d", "seed"),
        Para(f"The circle of section 6.3.2 (radius {o.circle.radius * 100:g} cm, {o.circle.n} points) with five "
             "orientations of the hand targets; the solvers and their parameters as in the torso question above "
             "(position only: NR_JL with task weights 1, 1, 1, 0, 0, 0, the default method with "
             "task_weights=\"position\"; a point then counts as reached on position alone)."),
        Table(["orientation", "what it is"] + methods, rows,
              "Share of the circle's points reached within the limits (mean distance) per orientation of the targets."),
        Figure("orientation", "Points reached within the limits per orientation choice and solver."),
        Para("Finding: the orientation decides everything. " + "; ".join(
            f"{m}: best with \u201c{best_or[m].orientation}\u201d ({pct(best_or[m].fraction_ok)})" for m in methods)
            + ". " + ("Dropping the orientation (position only) lets " + ", ".join(
                f"{x.method} reach {pct(x.fraction_ok)}" for x in pos_only) + ". " if pos_only else "")
            + "Orientations the hand cannot take at that place (the hanging hand's, the Webots identity) make "
            "every solver fail, however good.", "finding"),
        Heading(3, "Inverse kinematics for a tree: both hands at once"),
        Para("\u201cBecause of lack of time, we could not test the inverse position kinematics for a tree, "
             "but it might be interesting to test it and compare it with the inverse kinematics for a chain.\u201d",
             "seed"),
        Para(f"{tr.pairs} random reachable pairs: a configuration of the torso and both arms drawn uniformly within "
             "the limits gives the two hand poses (position and orientation), so each pair is reachable at once by "
             "construction. Success = both hands within the default tolerance (1e-5 m, 1e-4 rad) with one "
             "configuration of the robot."),
        Table(["approach", "what it does", "success", "time"], tree_rows),
        Figure("tree_example", "One pair solved by the tree IK."),
        Para(f"Finding: the tree IK solves {pct(tr.success.get('tree', 0))} of the pairs. Chain IK cannot do it "
             f"alone: freezing the torso at 0 (the seed's way) solves {pct(tr.success['chains, torso frozen at 0'])}, "
             f"solving the right arm first and then the left around its torso "
             f"{pct(tr.success['right chain, then left chain'])}, and two independent chains each reach their hand "
             f"but disagree on the shared torso by {tr.torso_mismatch:.2f} rad (median), so they are not one robot "
             f"configuration ({pct(tr.success['independent chains'])}).", "finding"),
    ]


def _timing_section(res, figure_seconds=None) -> list:
    rows = [[k, f"{v:.1f} s"] for k, v in res.timings.items()]
    if figure_seconds is not None:
        rows.append(["figures", f"{figure_seconds:.1f} s"])
    m = res.meta
    return [
        Heading(2, "Run time and environment", "timings"),
        Table(["stage", "wall time"], rows),
        Para(", ".join(f"{k} {v}" for k, v in m.items()) + ". Numba kernels compile on the first run "
             "(cached afterwards), which adds to the first run's time."),
    ]


def build_document(res, figure_seconds=None) -> list:
    """Every block of the report, in order (figures without their PNG bytes)."""
    return ([Heading(1, "A kinematic model for the iCub (2009): chapter 6 reproduced")]
            + _setup_section(res) + _fk_section(res) + _drawing_section(res) + _reach_section(res)
            + _circle_controller_section(res) + _circle_ik_section(res) + _out_of_reach_section(res)
            + _future_section(res) + _timing_section(res, figure_seconds))


# --- writers -------------------------------------------------------------------------------------
_CSS = """
body{font-family:-apple-system,'Segoe UI',Roboto,'DejaVu Sans',Helvetica,Arial,sans-serif;max-width:1180px;
margin:2em auto;padding:0 1.2em;color:#1b1b1b;line-height:1.5;background:#fff}
h1{font-size:1.7em;border-bottom:3px solid #1d3f73;padding-bottom:.3em;color:#1d3f73}
h2{font-size:1.3em;margin-top:2.2em;border-bottom:1px solid #ccd;padding-bottom:.2em;color:#1d3f73}
h3{font-size:1.08em;margin-top:1.5em}
table{border-collapse:collapse;margin:.8em 0 1.4em;font-size:.82em;display:block;overflow-x:auto}
th,td{border:1px solid #d5d8e0;padding:.3em .5em;vertical-align:top;text-align:left}
th{background:#eef2f8} tr:nth-child(even) td{background:#fafbfd}
caption{caption-side:top;text-align:left;font-style:italic;color:#444;padding:.2em 0}
figure{margin:1.2em 0 1.8em;text-align:center} figure img{max-width:100%;height:auto;border:1px solid #e4e6ea}
figcaption{font-size:.88em;color:#444;margin-top:.3em}
pre{background:#f6f8fa;border:1px solid #e1e4e8;padding:.8em;overflow-x:auto;font-size:.78em;line-height:1.35}
code{background:#f2f4f7;padding:0 .2em;border-radius:3px}
.finding{background:#eef8ee;border-left:5px solid #2ca02c;padding:.6em .9em;margin:1em 0}
.seed{background:#fff8e6;border-left:5px solid #f2c200;padding:.6em .9em;margin:1em 0;font-style:italic}
.note{color:#555;font-size:.9em}
nav{background:#f4f6fa;padding:.6em 1em;border-radius:6px;font-size:.9em} nav a{margin-right:1em}
"""


def _inline_html(text: str) -> str:
    t = html.escape(text, quote=False)
    t = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", t)
    t = re.sub(r"`(.+?)`", r"<code>\1</code>", t)
    return t


def to_html(blocks, pngs: dict) -> str:
    """One self-contained HTML page: inline CSS, figures as data: URIs, no external reference."""
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           '<meta name="viewport" content="width=device-width, initial-scale=1">']
    title = next((b.text for b in blocks if isinstance(b, Heading) and b.level == 1), "report")
    out.append(f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>")
    nav = [b for b in blocks if isinstance(b, Heading) and b.level == 2 and b.anchor]
    for b in blocks:
        if isinstance(b, Heading):
            anchor = f' id="{b.anchor}"' if b.anchor else ""
            out.append(f"<h{b.level}{anchor}>{_inline_html(b.text)}</h{b.level}>")
            if b.level == 1 and nav:
                out.append("<nav>" + " ".join(f'<a href="#{h.anchor}">{_inline_html(h.text)}</a>' for h in nav)
                           + "</nav>")
        elif isinstance(b, Para):
            cls = f' class="{b.kind}"' if b.kind != "p" else ""
            lead = "<strong>The seed:</strong> " if b.kind == "seed" else ""
            out.append(f"<p{cls}>{lead}{_inline_html(b.text)}</p>")
        elif isinstance(b, Bullets):
            out.append("<ul>" + "".join(f"<li>{_inline_html(i)}</li>" for i in b.items) + "</ul>")
        elif isinstance(b, Pre):
            out.append(f"<pre>{html.escape(b.text, quote=False)}</pre>")
        elif isinstance(b, Table):
            cap = f"<caption>{_inline_html(b.caption)}</caption>" if b.caption else ""
            head = "".join(f"<th>{_inline_html(str(h))}</th>" for h in b.header)
            body = "".join("<tr>" + "".join(f"<td>{_inline_html(str(c))}</td>" for c in row) + "</tr>"
                           for row in b.rows)
            out.append(f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
        elif isinstance(b, Figure):
            data = base64.b64encode(pngs[b.name]).decode("ascii")
            out.append(f'<figure id="fig-{b.name}"><img src="data:image/png;base64,{data}" '
                       f'alt="{html.escape(b.caption)}"><figcaption>{_inline_html(b.caption)}</figcaption></figure>')
    out.append("</body></html>")
    return "\n".join(out)


def _md_cell(c) -> str:
    return str(c).replace("|", "\\|").replace("\n", "<br>")


def to_markdown(blocks, figdir: str = "figures") -> str:
    """The same content as Markdown, the figures as ``figdir/<name>.png`` links."""
    out = []
    for b in blocks:
        if isinstance(b, Heading):
            out.append("#" * b.level + " " + b.text)
        elif isinstance(b, Para):
            prefix = "> " if b.kind in ("finding", "seed") else ""
            lead = "**The seed:** " if b.kind == "seed" else ""
            out.append(prefix + lead + b.text)
        elif isinstance(b, Bullets):
            out.append("\n".join(f"- {i}" for i in b.items))
        elif isinstance(b, Pre):
            out.append("```\n" + b.text + "\n```")
        elif isinstance(b, Table):
            lines = []
            if b.caption:
                lines.append(f"*{b.caption}*\n")
            lines.append("| " + " | ".join(_md_cell(h) for h in b.header) + " |")
            lines.append("|" + "---|" * len(b.header))
            lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in b.rows]
            out.append("\n".join(lines))
        elif isinstance(b, Figure):
            out.append(f"![{b.caption}]({figdir}/{b.name}.png)\n\n*{b.caption}*")
    return "\n\n".join(out) + "\n"


def write_report(res, out, progress=None) -> Path:
    """Draw the figures and write ``out/index.html``, ``out/report.md``; returns the page's path."""
    import time

    out = Path(out)
    if progress is not None:
        progress.start("figures and the page", len(FIGURES) + 1)
    t0 = time.perf_counter()
    pngs = make_figures(res, out / "figures", progress)
    fig_s = time.perf_counter() - t0
    blocks = build_document(res, fig_s)
    missing = [b.name for b in blocks if isinstance(b, Figure) and b.name not in pngs]
    if missing:  # pragma: no cover - a programming error
        raise RuntimeError(f"figures referenced but not drawn: {missing}")
    page = out / "index.html"
    page.write_text(to_html(blocks, pngs), encoding="utf-8")
    (out / "report.md").write_text(to_markdown(blocks), encoding="utf-8")
    if progress is not None:
        progress.advance()
        progress.done()
    return page.resolve()
