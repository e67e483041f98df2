"""The report's figures: matplotlib on an Agg canvas (no display, pyplot untouched).

Metres in the iCub root frame (x backward, y to the robot's right, z up), one
colour per method throughout (:data:`COLORS`). :func:`make_figures` draws every
figure of a run into ``figures/<name>.png`` and returns the PNG bytes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import experiments as E
from .formatting import CHECK, CROSS, FRAME, _g, mm
from .sim_circle import MODEL_COLORS, RENDERED

__all__ = ["COLORS", "FIGURES", "SIM_FIGURES", "figure_names", "make_figures"]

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
    # the simulated robots of the MuJoCo section
    **{f"sim_{k}": v for k, v in MODEL_COLORS.items()},
}


#: Figure names (files figures/<name>.png), in order.
FIGURES = ("robot_q0", "robot_reach", "reach_grid", "reach_paths", "reach_convergence", "circle_controller",
           "circle_ik", "circle_ik_distances", "out_of_reach", "orientation", "torso", "tree_example")
#: The MuJoCo section's figures, drawn when it ran (``sim_frame`` only where OpenGL rendered).
SIM_FIGURES = ("sim_circle", "sim_frame")

_STYLE = {
    "font.size": 10, "axes.titlesize": 10.5, "axes.labelsize": 10, "legend.fontsize": 8.5,
    "xtick.labelsize": 9, "ytick.labelsize": 9, "axes.grid": True, "grid.alpha": 0.3, "grid.linewidth": 0.6,
    "axes.spines.top": False, "axes.spines.right": False, "figure.titlesize": 12.5, "figure.titleweight": "bold",
    "savefig.facecolor": "white",
}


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


#: The simulated robots' markers in the plots: (marker, filled).
_SIM_MARKERS = {"dh": ("o", True), "printed": ("D", True), "corrected": ("v", False), "corrected_axes": ("^", False),
                "dh_nocomp": ("h", False)}


def _sim_style(run, ms=5.5):
    mk, filled = _SIM_MARKERS.get(run.model, ("o", True))
    c = COLORS[f"sim_{run.model}"]
    return dict(marker=mk, ms=ms, color=c, mfc=c if filled else "none", mec=c, mew=1.5)


def fig_sim_circle(res):
    """The circle drawn in MuJoCo: front and side views of the settled hands, and the errors per point."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure as MplFigure

    x = res.simulation
    circle = x.circle
    allpts = np.concatenate([circle.dense()] + [r.simulated for r in x.runs])
    span = max(np.ptp(allpts[:, 1]), np.ptp(allpts[:, 2]), 2.6 * circle.radius) * 1.15
    yc = (allpts[:, 1].max() + allpts[:, 1].min()) / 2
    zc = (allpts[:, 2].max() + allpts[:, 2].min()) / 2
    xc = (allpts[:, 0].max() + allpts[:, 0].min()) / 2
    xspan = max(1.3 * float(np.ptp(allpts[:, 0])), 0.45 * span)
    fig = MplFigure(figsize=(14.0, 6.4), layout="constrained")
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(2, 3, width_ratios=[span, xspan, 1.15 * span])
    ax = fig.add_subplot(gs[:, 0])
    bx = fig.add_subplot(gs[:, 1], sharey=ax)
    e1 = fig.add_subplot(gs[0, 2])
    e2 = fig.add_subplot(gs[1, 2], sharex=e1)
    for a, f in ((ax, _front), (bx, _side)):
        f(a, circle.dense(), color=COLORS["circle"], lw=4, alpha=0.85, label="the circle (section 6.3.2)", zorder=1)
        f(a, circle.points, marker="s", ms=12, mfc="none", mec=COLORS["target"], mew=1.2, ls="none",
          label="input points", zorder=3)
        f(a, x.kinematic, marker="+", ms=15, mew=1.0, color=COLORS["target"], ls="none",
          label="DH kinematic model at the joint values (KDL's answer)", zorder=5)
        for r in x.runs:
            f(a, r.trace, color=COLORS[f"sim_{r.model}"], lw=0.6, alpha=0.35, zorder=2)
            f(a, r.simulated, ls="none", label=f"simulated: {r.label}", zorder=4,
              **_sim_style(r, ms=7.5 if r.model == "dh" else 5.5))
    ax.set_xlim(yc + span / 2, yc - span / 2)
    ax.set_ylim(zc - span / 2, zc + span / 2)
    bx.set_xlim(xc + xspan / 2, xc - xspan / 2)
    for a in (ax, bx):
        a.set_aspect("equal", adjustable="box")
        a.xaxis.set_major_locator(_locator())
    ax.set_xlabel(f"y [m] ({FRAME}; the robot's right \u2190)")
    ax.set_ylabel(f"z [m] ({FRAME})")
    bx.set_xlabel(f"x [m] ({FRAME})")
    bx.tick_params(labelleft=False)
    ax.set_title("seen from the front (thin lines: the hand's path)", fontsize=9.5)
    bx.set_title("seen from the robot's right\n(it faces \u2192)", fontsize=9.5)
    floor = 1e-4
    idx = np.arange(circle.n)
    for r in x.runs:
        st = _sim_style(r, ms=4.5)
        e1.plot(idx, np.maximum(r.vs_dh * 1000, floor), lw=1.2, **st)
        e2.plot(idx, np.maximum(r.settle_error * 1000, floor), lw=1.2, **st)
    for e, title in ((e1, "settled hand \u2212 DH kinematic model (what KDL predicts)"),
                     (e2, "settled hand \u2212 the simulated robot's own kinematics (the servos)")):
        e.set_yscale("log")
        e.set_ylim(floor / 2, None)
        e.axhline(1.0, color="black", ls="--", lw=0.9)
        e.set_ylabel(f"distance [mm] (log;\nbelow {floor:g} drawn at {floor:g})", fontsize=9)
        e.set_title(title, fontsize=9.5)
    e1.tick_params(labelbottom=False)
    e2.set_xlabel("circle point (0 = top, then toward the robot's left; dashed: 1 mm)")
    e2.set_xticks(idx)
    h, lab = ax.get_legend_handles_labels()
    fig.legend(h, lab, loc="outside lower center", ncol=4, frameon=False, fontsize=8.5)
    fig.suptitle(f"The circle in MuJoCo: {circle.n} points, each a {x.move_time:g} s ramp of the servo targets and "
                 f"a {x.hold_time:g} s hold; the hand read at the end of each hold")
    return fig


def fig_sim_frame(res):
    """The rendered MuJoCo frames, side by side."""
    x = res.simulation
    keys = [k for k in RENDERED if k in x.images]
    fig, axes = _figure(5.9 * len(keys), 5.0, 1, len(keys))
    for ax, k in zip(axes[0], keys):
        r = x.run(k)
        ax.imshow(x.images[k])
        ax.set_axis_off()
        ax.set_title(f"{r.label}: the hand settles up to {mm(r.vs_dh.max())}\nfrom the DH kinematic model's hand",
                     fontsize=10)
    fig.suptitle("MuJoCo, at the last circle point after its hold: yellow, the circle; dots, where the hand settled "
                 "at every point", fontsize=11)
    return fig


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
    "sim_circle": fig_sim_circle,
    "sim_frame": fig_sim_frame,
}


def figure_names(res) -> tuple[str, ...]:
    """The figures of this run: :data:`FIGURES`, and the MuJoCo section's where it ran (and rendered)."""
    x = getattr(res, "simulation", None)
    sim = ()
    if x is not None and x.available:
        sim = ("sim_circle",) + (("sim_frame",) if x.images else ())
    return FIGURES + sim


def make_figures(res, figdir: Path, progress=None, dpi: int = 110) -> dict:
    """Draw every figure into ``figdir/<name>.png``; returns {name: png bytes}."""
    import matplotlib

    from ..viz import save_figure

    figdir = Path(figdir)
    figdir.mkdir(parents=True, exist_ok=True)
    out = {}
    with matplotlib.rc_context(_STYLE):
        for name in figure_names(res):
            fig = _FIGURE_MAKERS[name](res)
            path = save_figure(fig, figdir / f"{name}.png", dpi=dpi)
            out[name] = path.read_bytes()
            fig.clear()
            if progress is not None:
                progress.advance()
    return out
