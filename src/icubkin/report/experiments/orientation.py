"""The seed's future work: does another orientation of the hand help to reach the circle within the limits?

The circle of section 6.3.2 with five orientations of the hand targets (or
none: position only), each solved by NR_JL and the default IK (the solvers of
section 6.3.2). Root frame, metres and radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import spatial
from ...control.trajectories import Circle
from ...robots.icub import FRAME_ROTATIONS, IcubFrame, reach_goal, seed_circle
from ..common import Experiment, Results, Settings, Tick, advance, arm
from ..document import Block, Figure, Heading, Para, Table
from ..formatting import mm, pct
from ..plotting import COLORS, new_figure
from ..progress import Progress
from .circle_ik import solve_circle

__all__ = ["OrientationRun", "OrientationExperiment", "orientation_study", "EXPERIMENT"]


@dataclass(frozen=True)
class OrientationRun:
    """One solver on the circle with one orientation of the targets: share reached, mean and max distance [mm]."""

    orientation: str
    description: str
    method: str
    fraction_ok: float
    mean_mm: float
    max_mm: float


@dataclass(frozen=True)
class OrientationExperiment:
    """The circle, the orientations tried ({name: (3, 3)}, root frame; "position only" has none), their
    descriptions ({name: text}) and one run per (orientation, solver)."""

    circle: Circle
    orientations: dict  # name -> (3, 3)
    descriptions: dict  # name -> text
    runs: list[OrientationRun]


def _orientations() -> tuple[dict, dict]:
    a = arm()
    goal = reach_goal(arm())
    R_rw = FRAME_ROTATIONS[IcubFrame.ROOT] @ FRAME_ROTATIONS[IcubFrame.WEBOTS].T  # webots -> root
    hang = a.fk(a.neutral())[:3, :3]
    tilt = spatial.rot_z(np.deg2rad(30.0))[:3, :3] @ goal[:3, :3]
    Rs = {
        "goal": goal[:3, :3],
        "position only": None,
        "hanging hand": hang,
        "Webots identity": R_rw,
        "goal turned 30\u00b0": tilt,
    }
    text = {
        "goal": "the hand's orientation at the reaching pose (our main choice)",
        "position only": "no orientation: position task only (KDL: task weights 1,1,1,0,0,0)",
        "hanging hand": "the hand's orientation at q = 0 (arm hanging)",
        "Webots identity": "identity in the seed's Webots base frame (KDL::Frame(Vector(x, y, z)))",
        "goal turned 30\u00b0": "the goal orientation turned 30\u00b0 about the vertical (root z)",
    }
    return Rs, text


def orientation_study(circle: Circle | None = None, tick: Tick = None) -> OrientationExperiment:
    """Does another hand orientation help reach the circle within the limits? (seed's future work)"""
    circle = seed_circle(arm()) if circle is None else circle
    Rs, text = _orientations()
    runs = []
    for name, R in Rs.items():
        c = circle if R is None else circle.with_orientation(R)
        task = "position" if R is None else "pose"
        for label, method, torso in (
            ("NR_JL (seed's)", "nr_jl", "frozen"),
            ("default, torso frozen", "default", "frozen"),
            ("default, torso free", "default", "free"),
        ):
            r = solve_circle(c, label, method, True, torso, task)
            runs.append(OrientationRun(name, text[name], label, r.fraction_ok, r.mean_mm, r.max_mm))
        advance(tick)
    return OrientationExperiment(circle, {k: v for k, v in Rs.items() if v is not None}, text, runs)


def fig_orientation(res: Results):
    o = res.orientation
    names = list(dict.fromkeys(r.orientation for r in o.runs))
    methods = list(dict.fromkeys(r.method for r in o.runs))
    colors = {
        "NR_JL (seed's)": COLORS["nr_jl"],
        "default, torso frozen": COLORS["default_frozen"],
        "default, torso free": COLORS["default_free"],
    }
    fig, axes = new_figure(10.0, 4.2)
    ax = axes[0][0]
    w = 0.8 / len(methods)
    for j, m in enumerate(methods):
        vals = [next(r.fraction_ok for r in o.runs if r.orientation == nm and r.method == m) for nm in names]
        bars = ax.bar(
            np.arange(len(names)) + (j - (len(methods) - 1) / 2) * w,
            np.array(vals) * 100,
            w,
            color=colors.get(m, "gray"),
            label=m,
        )
        ax.bar_label(bars, [f"{100 * v:.0f}" for v in vals], fontsize=7.5, padding=1)
    ax.set_xticks(np.arange(len(names)), names)
    ax.set_ylabel("circle points reached within the limits [%]")
    ax.set_ylim(0, 110)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=len(methods), frameon=False)
    ax.set_title("Does another hand orientation help? The same circle, five orientation choices")
    return fig


def section(res: Results) -> list[Block]:
    o = res.orientation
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
    return [
        Heading(3, "Does another hand orientation help?"),
        Para(
            "\u201cAs the algorithm needs an orientation of the end-effector, we could try to see if we can "
            "improve the solution by taking another orientation.\u201d",
            "seed",
        ),
        Para(
            f"The circle of section 6.3.2 (radius {o.circle.radius * 100:g} cm, {o.circle.n} points) with five "
            "orientations of the hand targets; the solvers and their parameters as in the torso question above "
            "(position only: NR_JL with task weights 1, 1, 1, 0, 0, 0, the default method with "
            'task_weights="position"; a point then counts as reached on position alone).'
        ),
        Table(
            ["orientation", "what it is"] + methods,
            rows,
            "Share of the circle's points reached within the limits (mean distance) per orientation of the targets.",
        ),
        Figure("orientation", "Points reached within the limits per orientation choice and solver."),
        Para(
            "Finding: the orientation decides everything. "
            + "; ".join(
                f"{m}: best with \u201c{best_or[m].orientation}\u201d ({pct(best_or[m].fraction_ok)})" for m in methods
            )
            + ". "
            + (
                "Dropping the orientation (position only) lets "
                + ", ".join(f"{x.method} reach {pct(x.fraction_ok)}" for x in pos_only)
                + ". "
                if pos_only
                else ""
            )
            + "Orientations the hand cannot take at that place (the hanging hand's, the Webots identity) make "
            "every solver fail, however good.",
            "finding",
        ),
    ]


def run(settings: Settings, res: Results, bar: Progress) -> OrientationExperiment:
    with bar.stage("future work: another orientation", 5):
        return orientation_study(seed_circle(arm(), n=settings.circle_points), tick=bar)


EXPERIMENT = Experiment("orientation", section, run, figures={"orientation": fig_orientation})
