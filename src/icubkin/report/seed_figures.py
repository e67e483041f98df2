"""Figures 6.1 and 6.2 of the seed: forward kinematics of a chain and of the tree.

Both are in the seed's Webots frame (x right, y up, z backward; see docs/frames.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..robots.icub import icub

#: Figure 6.1 (b), KDL's end-effector frame of the torso + right arm chain, as printed.
FIGURE_6_1_KDL = np.array(
    [
        [6.71e-17, 2.96e-16, -1.0, 0.0941161],
        [0.27559, -0.961275, -2.4e-16, 0.0636638],
        [-0.961275, -0.27559, -1.39e-16, -0.201513],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
#: Figure 6.1 (c), Matlab's end-effector frame, as printed.
FIGURE_6_1_MATLAB = np.array(
    [
        [0.0, 0.0, -1.0, 0.09411608],
        [0.27559, -0.96128, -0.0, 0.06366380],
        [-0.96128, -0.27559, -0.0, -0.20151324],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
#: Figure 6.2 (c) and (d), KDL's left-arm frame as a chain and in the tree, as printed.
FIGURE_6_2_KDL = np.array(
    [
        [1.25e-16, 6.87e-17, -1.0, -0.0941161],
        [0.27559, -0.961275, -3.17e-17, 0.0636638],
        [-0.961275, -0.27559, -1.39e-16, -0.201513],
        [0.0, 0.0, 0.0, 1.0],
    ]
)


@dataclass(frozen=True)
class FkComparison:
    """Our frame beside the seed's printed one.

    Attributes:
        title: what was computed. q: the joint values used, by name [rad].
        ours, printed: 4x4 frames in the Webots frame [m]. max_abs_diff: the largest entry difference.
    """

    title: str
    q: dict
    ours: np.ndarray
    printed: np.ndarray

    @property
    def max_abs_diff(self) -> float:
        return float(np.abs(self.ours - self.printed).max())


def figure_6_1() -> list[FkComparison]:
    """The right arm chain (torso + right arm), q = 0 except the elbow at 1.85 rad."""
    arm = icub(frame="webots").chain("r_hand")
    q = {"r_elbow": 1.85}
    T = arm.fk(arm.q_from_dict(q))
    return [
        FkComparison("Figure 6.1 (b): chain root -> r_hand vs KDL 2009", q, T, FIGURE_6_1_KDL),
        FkComparison("Figure 6.1 (c): chain root -> r_hand vs Matlab 2009", q, T, FIGURE_6_1_MATLAB),
    ]


def figure_6_2() -> list[FkComparison]:
    """The left arm as a chain (elbow 1.85) and in the tree (Figure 6.2 (b): right elbow 0.1 too)."""
    robot = icub(frame="webots")
    arm = robot.chain("l_hand")
    q_chain = {"l_elbow": 1.85}
    q_tree = {"r_elbow": 0.1, "l_elbow": 1.85}
    return [
        FkComparison("Figure 6.2 (c): chain root -> l_hand", q_chain, arm.fk(arm.q_from_dict(q_chain)), FIGURE_6_2_KDL),
        FkComparison(
            "Figure 6.2 (d): tree, segment l_hand",
            q_tree,
            robot.fk(robot.q_from_dict(q_tree), "l_hand"),
            FIGURE_6_2_KDL,
        ),
    ]


def _matrix_lines(T: np.ndarray) -> list[str]:
    return ["[" + " ".join(f"{v:>12.7g}" for v in row) + " ]" for row in T]


def format_comparison(c: FkComparison) -> str:
    """Two matrices side by side with the largest difference."""
    lines = [c.title, f"  q: {c.q} (other joints 0)", f"  {'icubkin (Webots frame)':<55}seed, as printed"]
    for a, b in zip(_matrix_lines(c.ours), _matrix_lines(c.printed)):
        lines.append(f"  {a:<55}{b}")
    lines.append(f"  largest difference: {c.max_abs_diff:.2e} (the seed prints 5 to 8 digits)")
    return "\n".join(lines)
