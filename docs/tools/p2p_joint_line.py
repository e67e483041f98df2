#!/usr/bin/env python3
"""How straight can a joint-space line make Pattacini's point-to-point move? (docs/control.md)

iKin's minimum-jerk controller at its gamma = 0.05 moves the hand along (nearly) the straight line in
*joint* space from the start ``q0`` to the solver's target ``q1``. This script asks whether a better
``q1`` would have met the 10 mm path goal: among the arm's targets that put the hand at B (seven arm
joints, torso frozen, position only: a four-dimensional family), it minimises the hand's distance
from the segment AB along ``q0 + s (q1 - q0)`` (L-BFGS-B within the joint limits, from the default
IK's answer and from random starts), and prints the best found. ``q0`` is the protocol's start, the
IK solution at A that :func:`icubkin.control.pattacini.run_protocol` starts from.

Measured 2026-12-22 (this repository, CPU, 3 s): the default IK's target sags 24.7 mm from AB; the
best of six optimised targets (iKin's arm constraints not imposed, which only widens the search)
sags 21.1 mm. None comes near the goal: the controller needs its task-space term to dominate
(``minjerk-straight``), not a better solver.

Usage::

    python docs/tools/p2p_joint_line.py [--starts 6]
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.optimize import minimize

import icubkin
from icubkin.control import pattacini
from icubkin.control.protocol_metrics import segment_distance
from icubkin.robots.icub.poses import TORSO_JOINTS


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--starts", type=int, default=6, help="optimisations (the first from the default IK)")
    args = ap.parse_args(argv)
    chain = icubkin.icub(version="v2").chain("r_hand")
    targets = pattacini.p2p_targets(1)
    a, b = targets.start[:3, 3], targets.poses[0][:3, 3]
    opts = {"frozen": TORSO_JOINTS, "task_weights": "position", "constraints": "ikin"}  # as run_protocol's start
    q0 = chain.ik(targets.start, chain.clip(chain.neutral()), **opts).q
    arm = np.array([n not in TORSO_JOINTS for n in chain.joint_names])
    s = np.linspace(0.0, 1.0, 41)

    def hand_path(q1_arm):
        q1 = q0.copy()
        q1[arm] = q1_arm
        return chain.fk(q0 + s[:, None] * (q1 - q0))[:, :3, 3]

    def cost(q1_arm):  # mean squared sag [cm^2] + a stiff penalty on missing B
        p = hand_path(q1_arm)
        return 1e4 * np.mean(segment_distance(p, a, b) ** 2) + 1e6 * np.sum((p[-1] - b) ** 2)

    goal = chain.fk(q0)
    goal[:3, 3] = b
    q_ik = chain.ik(goal, q0, **opts).q[arm]
    print(f"default IK target: sag {segment_distance(hand_path(q_ik), a, b).max() * 1e3:.1f} mm")
    lo, hi = chain.lower[arm], chain.upper[arm]
    rng = np.random.default_rng(0)
    best = np.inf
    for k in range(args.starts):
        start = q_ik if k == 0 else np.clip(q_ik + rng.normal(0.0, 0.4, arm.sum()), lo, hi)
        r = minimize(cost, start, bounds=list(zip(lo, hi)), method="L-BFGS-B")
        p = hand_path(r.x)
        sag, miss = segment_distance(p, a, b).max(), np.linalg.norm(p[-1] - b)
        print(f"start {k}: sag {sag * 1e3:.1f} mm, {miss * 1e3:.2f} mm from B")
        if miss < 1e-3:
            best = min(best, sag)
    print(f"best joint-space line found: {best * 1e3:.1f} mm from AB (goal 10 mm)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
