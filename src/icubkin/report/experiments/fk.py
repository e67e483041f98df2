"""Sections 6.1-6.2 (Figures 6.1 and 6.2): our frames beside the seed's printed ones.

The frames are in the seed's Webots frame (x right, y up, z backward), metres;
the seed's matrices and the comparison are :mod:`icubkin.report.seed_figures`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..common import Experiment, Results, Settings
from ..document import Block, Heading, Para, Pre, Table
from ..progress import Progress
from ..seed_figures import FkComparison, figure_6_1, figure_6_2, format_comparison

__all__ = ["FkExperiment", "fk_experiment", "EXPERIMENT"]


@dataclass(frozen=True)
class FkExperiment:
    """Figures 6.1 and 6.2: our frames beside the seed's printed ones (Webots frame, metres).

    Attributes:
        comparisons: :class:`icubkin.report.seed_figures.FkComparison` list.
        chain_vs_tree: largest entry difference between our left-arm chain FK and tree FK.
    """

    comparisons: list[FkComparison]
    chain_vs_tree: float


def fk_experiment() -> FkExperiment:
    c1, c2 = figure_6_1(), figure_6_2()
    return FkExperiment(c1 + c2, float(np.abs(c2[0].ours - c2[1].ours).max()))


def run(settings: Settings, res: Results, bar: Progress) -> FkExperiment:
    with bar.stage("forward kinematics (6.1, 6.2)", 1):
        out = fk_experiment()
        bar.advance()
    return out


def section(res: Results) -> list[Block]:
    fk = res.fk
    worst = max(c.max_abs_diff for c in fk.comparisons)
    rows = [
        [c.title, ", ".join(f"{k} = {v:g}" for k, v in c.q.items()), f"{c.max_abs_diff:.1e}"] for c in fk.comparisons
    ]
    return [
        Heading(2, "6.1\u20136.2 Forward kinematics of a chain and of the tree", "fk"),
        Para(
            "The seed's Figures 6.1 and 6.2 print the end-effector frames KDL and Matlab computed in 2009. We "
            "compute the same frames (the seed's Webots frame, metres) and put them side by side."
        ),
        Table(
            ["frame", "joint values [rad] (others 0)", "largest entry difference"],
            rows,
            "Our frames against the seed's printed ones (the seed prints 5 to 8 digits).",
        ),
        Pre("\n\n".join(format_comparison(c) for c in fk.comparisons)),
        Para(
            f"Finding: our forward kinematics reproduces every printed frame to {worst:.1e} (the printing "
            "precision), and the tree gives the same left-hand frame as the chain (largest difference "
            f"{fk.chain_vs_tree:.1e}), as the seed found with KDL.",
            "finding",
        ),
    ]


EXPERIMENT = Experiment("fk", section, run, anchor="fk")
