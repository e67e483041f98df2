"""The seed's Figure 5.4: the whole iCub tree drawn, at q = 0 and at the reach that defines our goal.

Root frame (x backward, y to the robot's right, z up), metres; the drawing is
:func:`icubkin.viz.draw_views`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...robots.icub import reach_goal, reaching_q
from ..common import Experiment, Results, Settings, arm, robot
from ..document import Block, Figure, Heading, Para
from ..formatting import FRAME
from ..progress import Progress

__all__ = ["DrawingExperiment", "drawing", "EXPERIMENT"]


@dataclass(frozen=True)
class DrawingExperiment:
    """q_zero, q_reach (nq,) [rad]: the whole tree at 0 and at the reaching pose; goal (3,) [m]."""

    q_zero: np.ndarray
    q_reach: np.ndarray
    goal: np.ndarray


def drawing() -> DrawingExperiment:
    """The tree at q = 0 and with the right arm at the seed's reach (every other joint 0, as drawn at q = 0)."""
    rb, a = robot(), arm()
    return DrawingExperiment(rb.neutral(), rb.embed(reaching_q(a), a.joint_names, q=rb.neutral()), reach_goal(a)[:3, 3])


def run(settings: Settings, res: Results, bar: Progress) -> DrawingExperiment:
    return drawing()  # instant: no progress stage


def fig_robot(res: Results, which: str):
    from ...viz import draw_views

    d = res.drawing
    if which == "q0":
        return draw_views(
            robot(),
            d.q_zero,
            labels=("q = 0",),
            frame_name=FRAME,
            title="Figure 5.4 reproduced: the whole iCub tree at q = 0 (links, joints, joint axes)",
        )
    return draw_views(
        robot(),
        d.q_reach,
        q_second=d.q_zero,
        labels=("reaching pose (the goal)", "q = 0"),
        targets=[d.goal],
        frame_name=FRAME,
        title="The iCub at the reaching pose whose right-hand pose is our goal (q = 0 lighter)",
    )


def section(res: Results) -> list[Block]:
    return [
        Heading(2, "Figure 5.4: the iCub drawn", "drawing"),
        Para(
            "The seed drew the iCub with the wiki's Matlab code. Here is the whole tree (torso, arms, legs, head, "
            "eyes) drawn from our model: every segment a link, every joint a dot with its axis (orange), the "
            "end-effectors in red, in three orthographic views of the root frame."
        ),
        Figure("robot_q0", "The iCub at q = 0: front, side and top views (root frame, metres)."),
        Figure("robot_reach", "The reaching pose that defines our goal (the \u2715 at the right hand), over q = 0."),
    ]


EXPERIMENT = Experiment(
    "drawing",
    section,
    run,
    anchor="drawing",
    figures={"robot_q0": lambda res: fig_robot(res, "q0"), "robot_reach": lambda res: fig_robot(res, "reach")},
)
