"""The seed's future work: inverse kinematics of the tree, both hands at once, against chain IK.

Random pairs of hand poses, reachable together by construction (from random
configurations of the torso and both arms within the limits), solved by the
tree IK and by chain IKs in three ways. Root frame, metres and radians.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ...robots.icub import torso_weights
from ..common import Experiment, Results, Settings, Tick, advance, robot
from ..document import Block, Figure, Heading, Para, Table
from ..formatting import FRAME, pct
from ..progress import Progress

__all__ = ["TreeExperiment", "tree_study", "EXPERIMENT"]


@dataclass(frozen=True)
class TreeExperiment:
    """Both hands at once: tree IK vs chain IK on random reachable pairs.

    Attributes:
        pairs: how many. success: {approach: fraction of pairs with both hands reached (pose, tolerance
        of the default method) and one consistent q}. torso_mismatch: median of the largest torso
        disagreement [rad] between the two independent chain solutions. seconds: {approach: wall time}.
        example_q: (nq,) the tree solution of the first pair; example_targets: (2, 4, 4).
    """

    pairs: int
    success: dict
    torso_mismatch: float
    seconds: dict
    example_q: np.ndarray = field(repr=False)
    example_targets: np.ndarray = field(repr=False)
    descriptions: dict = field(default_factory=dict)


def tree_study(pairs: int = 100, seed: int = 0, tick: Tick = None) -> TreeExperiment:
    """The tree IK the seed could not test: both hands' poses at once, on ``pairs`` random reachable pairs.

    The pairs come from random configurations of the torso and both arms (uniform in the limits):
    both hand poses are then reachable together. Approaches: the tree IK (torso shared, free); two
    chain IKs with the torso frozen at 0 (the seed's way); the right chain with the torso free, then the
    left chain with the torso frozen where the right one left it; two independent chain IKs (each
    reaches, but their torsos disagree: no single robot configuration).
    """
    rb = robot()
    r, lc = rb.chain("r_hand"), rb.chain("l_hand")
    used = [i for i, nm in enumerate(rb.joint_names) if nm in set(r.joint_names) | set(lc.joint_names)]
    rng = np.random.default_rng(seed)
    Q = np.zeros((pairs, rb.nq))
    Q[:, used] = rng.uniform(rb.lower[used], rb.upper[used], size=(pairs, len(used)))
    TR, TL = rb.fk(Q, "r_hand"), rb.fk(Q, "l_hand")
    secs, succ = {}, {}
    t0 = time.perf_counter()
    tree = rb.ik({"r_hand": TR, "l_hand": TL}, seed=seed)
    secs["tree"] = time.perf_counter() - t0
    succ["tree"] = float(np.mean(tree.success))
    advance(tick)
    frozen = torso_weights(r)
    t0 = time.perf_counter()
    rf, lf = r.ik(TR, joint_weights=frozen, seed=seed), lc.ik(TL, joint_weights=frozen, seed=seed)
    secs["chains, torso frozen at 0"] = time.perf_counter() - t0
    succ["chains, torso frozen at 0"] = float(np.mean(rf.success & lf.success))
    advance(tick)
    t0 = time.perf_counter()
    rr = r.ik(TR, seed=seed)
    q0l = np.concatenate([rr.q[:, :3], np.zeros((pairs, lc.nq - 3))], axis=1)
    ls = lc.ik(TL, q0=q0l, joint_weights=frozen, seed=seed)
    secs["right chain, then left chain"] = time.perf_counter() - t0
    succ["right chain, then left chain"] = float(np.mean(rr.success & ls.success))
    advance(tick)
    t0 = time.perf_counter()
    li = lc.ik(TL, seed=seed)
    secs["independent chains"] = secs["right chain, then left chain"] + time.perf_counter() - t0
    agree = np.abs(rr.q[:, :3] - li.q[:, :3]).max(axis=1)
    succ["independent chains"] = float(np.mean(rr.success & li.success & (agree < 1e-6)))
    advance(tick)
    desc = {
        "tree": "Tree IK, both hands at once, the torso shared and free (robot.ik({...}))",
        "chains, torso frozen at 0": "the seed's way: each arm chain with the torso frozen at 0",
        "right chain, then left chain": "right arm chain with the torso free, then the left arm chain with "
        "the torso frozen where the right one left it",
        "independent chains": "each chain on its own with the torso free; counts only if the two torsos agree",
    }
    return TreeExperiment(pairs, succ, float(np.median(agree)), secs, tree.q[0], np.stack([TR[0], TL[0]]), desc)


def fig_tree(res: Results):
    from ...viz import draw_views

    t = res.tree
    return draw_views(
        robot(),
        t.example_q,
        targets=list(t.example_targets),
        frame_name=FRAME,
        labels=("tree IK solution",),
        title="Tree IK: both hands' poses at once (one of the random pairs; \u2715 the two targets)",
    )


def section(res: Results) -> list[Block]:
    tr = res.tree
    tree_rows = [[k, tr.descriptions.get(k, ""), pct(v), f"{tr.seconds[k]:.2f} s"] for k, v in tr.success.items()]
    return [
        Heading(3, "Inverse kinematics for a tree: both hands at once"),
        Para(
            "\u201cBecause of lack of time, we could not test the inverse position kinematics for a tree, "
            "but it might be interesting to test it and compare it with the inverse kinematics for a chain.\u201d",
            "seed",
        ),
        Para(
            f"{tr.pairs} random reachable pairs: a configuration of the torso and both arms drawn uniformly within "
            "the limits gives the two hand poses (position and orientation), so each pair is reachable at once by "
            "construction. Success = both hands within the default tolerance (1e-5 m, 1e-4 rad) with one "
            "configuration of the robot."
        ),
        Table(["approach", "what it does", "success", "time"], tree_rows),
        Figure("tree_example", "One pair solved by the tree IK."),
        Para(
            f"Finding: the tree IK solves {pct(tr.success.get('tree', 0))} of the pairs. Chain IK cannot do it "
            f"alone: freezing the torso at 0 (the seed's way) solves {pct(tr.success['chains, torso frozen at 0'])}, "
            f"solving the right arm first and then the left around its torso "
            f"{pct(tr.success['right chain, then left chain'])}, and two independent chains each reach their hand "
            f"but disagree on the shared torso by {tr.torso_mismatch:.2f} rad (median), so they are not one robot "
            f"configuration ({pct(tr.success['independent chains'])}).",
            "finding",
        ),
    ]


def run(settings: Settings, res: Results, bar: Progress) -> TreeExperiment:
    with bar.stage("future work: tree IK, both hands", 4):
        return tree_study(settings.tree_pairs, seed=settings.seed, tick=bar)


EXPERIMENT = Experiment("tree", section, run, figures={"tree_example": fig_tree})
