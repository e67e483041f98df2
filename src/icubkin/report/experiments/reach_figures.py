"""The reaching grid's figures (the seed's Figures 6.4-6.8): the grid at a glance, the hand paths, convergence.

Root frame (x backward, y to the robot's right, z up), metres; colours of
:data:`icubkin.report.plotting.COLORS`.
"""

from __future__ import annotations

import numpy as np

from ..common import KDL_EPS, SEED_TOLERANCE, Results
from ..formatting import CHECK, CROSS, mm, plain
from ..plotting import COLORS, dress_front, dress_side, front, new_figure, side

__all__ = ["fig_reach_grid", "fig_reach_paths", "fig_reach_convergence"]

#: The cells the seed describes, each with its colour and line style.
_SEED_CELLS = ((0.0, 0.0), (0.1, 0.0), (0.2, 0.0), (0.3, 0.0), (0.2, 0.3), (0.1, 0.3))
_CELL_COLORS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf")
_CELL_STYLES = ("-", "--", "-.", ":", "-", "--")


def fig_reach_grid(res: Results):
    from matplotlib.colors import LogNorm

    g = res.grid
    solvers, tols = g.solvers, g.tolerances
    fig, axes = new_figure(4.2 * len(tols) + 0.8, 3.7 * len(solvers), len(solvers), len(tols))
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
                    ax.text(
                        b, a, txt, ha="center", va="center", fontsize=8, color="black" if r.converged else "#5a0000"
                    )
            im = ax.imshow(M, cmap="RdYlGn_r", norm=norm, aspect="auto")
            ax.set_xticks(range(len(g.elbows)), [plain(e) for e in g.elbows])
            ax.set_yticks(range(len(g.lambdas)), [plain(v) for v in g.lambdas])
            ax.set_xlabel("initial elbow angle [rad]")
            ax.set_ylabel("\u03bb (damping)")
            ax.grid(False)
            name = "KDL 1.5 wdls (the seed's solver)" if s == "wdls" else "the seed's formula (dls, always damped)"
            ax.set_title(f"{name}\ntolerance e = {plain(tol)}" + (" (the seed's)" if tol == SEED_TOLERANCE else ""))
    cb = fig.colorbar(im, ax=[a for row in axes for a in row], shrink=0.8)
    cb.set_label("final distance of the hand to the goal [mm] (log)")
    fig.suptitle("Reaching the goal with the velocity controller: \u2713 converged / \u2717 not, steps, final distance")
    return fig


def fig_reach_paths(res: Results):
    g = res.grid
    tol = SEED_TOLERANCE
    fig, axes = new_figure(11.0, 4.4 * len(g.solvers), len(g.solvers), 2)
    for i, s in enumerate(g.solvers):
        same = "" if g.lambda_has_effect(s, tol) else "\n(every \u03bb gives the same path: the lines coincide)"
        for k, (lam, e) in enumerate(_SEED_CELLS):
            r = g.run(s, tol, lam, e)
            p = r.path[np.all(np.isfinite(r.path), axis=1)]
            kw = dict(
                color=_CELL_COLORS[k],
                ls=_CELL_STYLES[k],
                lw=1.6 if k < 4 else 2.0,
                label=f"\u03bb={plain(lam)}, elbow {plain(e)}: {mm(r.pos_error)}",
            )
            front(axes[i][0], p, **kw)
            side(axes[i][1], p, **kw)
            for ax, f in ((axes[i][0], front), (axes[i][1], side)):
                f(ax, p[-1], marker="o", ms=5, color=_CELL_COLORS[k], ls="none")
        for ax, f in ((axes[i][0], front), (axes[i][1], side)):
            f(
                ax,
                g.run(s, tol, 0.0, 0.0).path[0],
                marker="s",
                ms=7,
                color="black",
                ls="none",
                label="start, elbow 0 (q = 0)",
            )
            f(
                ax,
                g.run(s, tol, 0.1, 0.3).path[0],
                marker="s",
                ms=7,
                mfc="white",
                mec="black",
                ls="none",
                label="start, elbow 0.3",
            )
            f(ax, g.goal[:3, 3], marker="*", ms=15, color=COLORS["goal"], ls="none", label="goal")
        name = "KDL 1.5 wdls" if s == "wdls" else "the seed's formula (dls)"
        dress_front(axes[i][0], f"{name}, e = {plain(tol)}: seen from the front{same}")
        dress_side(axes[i][1], f"{name}: seen from the robot's right (it faces \u2192)")
        axes[i][1].legend(loc="center left", bbox_to_anchor=(1.02, 0.5), frameon=False)
    fig.suptitle("Hand paths of the seed's Figures 6.4\u20136.8 cells (dot: where each run stopped)")
    return fig


def fig_reach_convergence(res: Results):
    g = res.grid
    tol = min(g.tolerances)
    fig, axes = new_figure(12.5, 7.2, 2, len(g.solvers), sharex=True)
    for j, s in enumerate(g.solvers):
        for k, (lam, e) in enumerate(_SEED_CELLS):
            r = g.run(s, tol, lam, e)
            kw = dict(color=_CELL_COLORS[k], ls=_CELL_STYLES[k], lw=1.5, label=f"\u03bb={plain(lam)}, elbow {plain(e)}")
            d = np.where(np.isfinite(r.pos_errors), r.pos_errors * 1000, np.nan)
            axes[0][j].plot(np.arange(len(d)), np.maximum(d, 1e-3), **kw)
            sg = np.where(np.isfinite(r.sigmas), r.sigmas, np.nan)
            axes[1][j].plot(np.arange(len(sg)), np.maximum(sg, 1e-12), **kw)
        axes[0][j].set_yscale("log")
        axes[0][j].set_ylabel("distance to the goal [mm]")
        name = "KDL 1.5 wdls" if s == "wdls" else "the seed's formula (dls)"
        axes[0][j].set_title(f"{name}, strict tolerance e = {plain(tol)}")
        axes[1][j].set_yscale("log")
        axes[1][j].axhline(KDL_EPS, color="black", lw=1.2, ls="--", label="KDL's eps = 1e-5: wdls damps below")
        axes[1][j].set_ylabel("\u03c3_min of the weighted Jacobian")
        axes[1][j].set_xlabel("controller step")
        axes[1][j].set_title(f"{name}: smallest singular value met")
        axes[1][j].set_xscale("symlog", linthresh=10)
        axes[0][j].set_xscale("symlog", linthresh=10)
    h, lab = axes[1][-1].get_legend_handles_labels()
    fig.legend(h, lab, loc="outside right center", frameon=False)
    fig.suptitle("Convergence of the seed's cells, and how close to singular the arm gets")
    return fig
