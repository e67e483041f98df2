"""The seed's future work: does freeing the torso let the arm reach the circle within the limits?

Circles of several radii (:func:`icubkin.robots.icub.seed_circle`), each point
solved within the limits by NR_JL and the default IK, the torso frozen or free
(the solvers of section 6.3.2). Root frame, metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...robots.icub import seed_circle
from ..common import Experiment, Results, Settings, Tick, advance, arm
from ..document import Block, Figure, Heading, Para, Table
from ..formatting import pct
from ..plotting import COLORS, new_figure
from ..progress import Progress
from .circle_ik import solve_circle

__all__ = ["TorsoRun", "TorsoExperiment", "torso_study", "EXPERIMENT"]


@dataclass(frozen=True)
class TorsoRun:
    """One solver ("nr_jl"/"default"), torso "frozen"/"free", on a circle of ``radius`` [m]: share reached,
    mean distance [mm]."""

    radius: float
    method: str
    torso: str
    fraction_ok: float
    mean_mm: float


@dataclass(frozen=True)
class TorsoExperiment:
    """The circles' radii [m], their number of points, and one run per (radius, solver, torso)."""

    radii: tuple[float, ...]
    n: int
    runs: list[TorsoRun]

    def get(self, radius, method, torso) -> TorsoRun:
        return next(r for r in self.runs if r.radius == radius and r.method == method and r.torso == torso)


def torso_study(radii: Sequence[float] = (0.03, 0.05, 0.08, 0.10), n: int = 16, tick: Tick = None) -> TorsoExperiment:
    """Does freeing the torso let the arm reach the circle within the limits? Circles of several radii."""
    runs = []
    for rad in radii:
        c = seed_circle(arm(), n=n, radius=rad)
        for method in ("nr_jl", "default"):
            for torso in ("frozen", "free"):
                r = solve_circle(c, f"{method} {torso}", method, True, torso)
                runs.append(TorsoRun(float(rad), method, torso, r.fraction_ok, r.mean_mm))
        advance(tick)
    return TorsoExperiment(tuple(map(float, radii)), n, runs)


def fig_torso(res: Results):
    t = res.torso
    fig, axes = new_figure(7.5, 4.2)
    ax = axes[0][0]
    spec = (
        ("nr_jl", "frozen", COLORS["nr_jl"], "NR_JL (seed's), torso frozen"),
        ("nr_jl", "free", COLORS["nr_jl_free"], "NR_JL, torso free"),
        ("default", "frozen", COLORS["default_frozen"], "default, torso frozen"),
        ("default", "free", COLORS["default_free"], "default, torso free"),
    )
    look = ((7, 2.2, None), (13, 4.5, "none"), (7, 2.2, None), (6, 1.6, None))  # overlapping lines stay visible
    for k, (m, torso, c, lab) in enumerate(spec):
        v = [t.get(rad, m, torso).fraction_ok * 100 for rad in t.radii]
        ms, lw, mfc = look[k]
        ax.plot(
            np.array(t.radii) * 100,
            v,
            marker="os^D"[k],
            color=c,
            lw=lw,
            ms=ms,
            label=lab,
            mew=1.8,
            mfc=c if mfc is None else mfc,
            ls="-" if torso == "free" else "--",
            alpha=0.9,
        )
    ax.set_xlabel("circle radius [cm] (centre: the goal; frontal plane; goal orientation)")
    ax.set_ylabel("circle points reached within the limits [%]")
    ax.set_ylim(-5, 108)
    ax.legend(loc="lower left", frameon=False)
    ax.set_title(f"Does freeing the torso help? Circles of {t.n} points, every joint limit respected")
    return fig


def section(res: Results) -> list[Block]:
    t = res.torso
    trows = []
    for rad in t.radii:
        trows.append(
            [f"{rad * 100:g} cm"]
            + [pct(t.get(rad, m, s).fraction_ok) for m in ("nr_jl", "default") for s in ("frozen", "free")]
        )
    big = t.radii[-1]
    frozen_big, free_big = t.get(big, "default", "frozen"), t.get(big, "default", "free")
    jl_big, jlf_big = t.get(big, "nr_jl", "frozen"), t.get(big, "nr_jl", "free")
    return [
        Heading(3, "Does freeing the torso let the arm reach the circle within the limits?"),
        Para(
            "\u201cWe could try to allow the torso to move and see if the iCub can reach the desired "
            "position even if the joint angles are constrained.\u201d",
            "seed",
        ),
        Para(
            "The solvers as in section 6.3.2, every point from q0 = 0 except the elbow at 0.3 rad: NR_JL with the "
            "wdls velocity solver (\u03bb 0.1, 100 iterations, eps 1e-6, limits clamped), the torso frozen by zero "
            "joint weights or free (weights 1); the default method with the limits, the torso frozen or free."
        ),
        Table(
            ["radius", "NR_JL torso frozen", "NR_JL torso free", "default torso frozen", "default torso free"],
            trows,
            f"Circle points reached within the limits ({t.n} points per circle, centred on the goal, goal "
            "orientation).",
        ),
        Figure("torso", "Points reached within the limits against the circle's radius."),
        Para(
            f"Finding: yes. With the torso free, NR_JL reaches {pct(jlf_big.fraction_ok)} and the default method "
            f"{pct(free_big.fraction_ok)} of the {big * 100:g} cm circle within the limits, against "
            f"{pct(jl_big.fraction_ok)} and {pct(frozen_big.fraction_ok)} with it frozen. The clamping solver is the "
            "first obstacle; the frozen torso the second, on larger circles.",
            "finding",
        ),
    ]


def run(settings: Settings, res: Results, bar: Progress) -> TorsoExperiment:
    with bar.stage("future work: freeing the torso", len(settings.torso_radii)):
        return torso_study(settings.torso_radii, n=settings.circle_points, tick=bar)


EXPERIMENT = Experiment("torso", section, run, figures={"torso": fig_torso})
