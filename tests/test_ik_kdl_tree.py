"""KDL's TreeIkSolverPos_NR_JL + TreeIkSolverVel_wdls, reproduced (no PyKDL binding: checked by reduction)."""

import numpy as np
import pytest

from icubkin.errors import ModelError, UnknownNameError
from icubkin.ik.kdl import kdl_nr_jl
from icubkin.ik.kdl_tree import kdl_tree_nr_jl, tree_wdls_step
from icubkin.ik.velocity import solve_velocity


def test_one_tip_equals_the_chain_solver_with_the_same_velocity_law(robot):
    """With one tip, the tree solver is the chain's NR_JL with an always-damped wdls (the 'dls' law)."""
    chain = robot.chain("r_hand")
    cols = [robot.joint_names.index(n) for n in chain.joint_names]
    for seed in range(5):
        q_goal = chain.sample_q(seed=seed)
        target = chain.fk(q_goal)
        q0c = np.clip(np.zeros(10), chain.lower, chain.upper)
        q0t = np.zeros(robot.nq)
        q0t[cols] = q0c
        lo = np.full(robot.nq, -np.inf)
        up = np.full(robot.nq, np.inf)
        lo[cols], up[cols] = chain.lower, chain.upper
        # eps = 1e-300: both run exactly `maxiter` iterations, so their iterates can be compared
        tree_sol = kdl_tree_nr_jl(robot, {"r_hand": target}, q0t, lower=lo, upper=up, maxiter=15, eps=1e-300, lam=0.1)
        chain_sol = kdl_nr_jl(chain, target, q0c, maxiter=15, eps=1e-300, velocity=dict(method="dls", lam=0.1))
        np.testing.assert_allclose(tree_sol.q[cols], chain_sol.q, atol=1e-9)
        off = [i for i in range(robot.nq) if i not in cols]
        assert np.all(tree_sol.q[off] == 0.0)


def test_stacked_step_is_the_weighted_damped_least_squares_solution(rng):
    J = rng.normal(size=(12, 17))
    t = rng.normal(size=12)
    Wq = np.diag(rng.uniform(0.5, 2.0, 17))
    Wy = np.diag(rng.uniform(0.5, 2.0, 12))
    lam = 0.3
    dq, res = tree_wdls_step(J, t, Wq, Wy, lam)
    # closed form: dq = Wq A^T (A A^T + lam^2 I)^-1 Wy t with A = Wy J Wq
    A = Wy @ J @ Wq
    expected = Wq @ A.T @ np.linalg.solve(A @ A.T + lam**2 * np.eye(12), Wy @ t)
    np.testing.assert_allclose(dq, expected, atol=1e-12)
    assert res == pytest.approx(np.linalg.norm(Wy @ t))
    # six rows: the same as the chain's 'dls' law
    dq6, _ = tree_wdls_step(J[:6, :10], t[:6], np.eye(10), np.eye(6), lam)
    np.testing.assert_allclose(dq6, solve_velocity(J[:6, :10], t[:6], lam=lam, method="dls"), atol=1e-12)


def test_zero_over_zero_stays_finite():
    J = np.zeros((12, 5))
    J[0, 0] = 1.0
    dq, _ = tree_wdls_step(J, np.ones(12), np.eye(5), np.eye(12), 0.0)
    assert np.all(np.isfinite(dq)) and dq[0] == pytest.approx(1.0) and np.all(dq[1:] == 0.0)


def test_two_hands_reached_and_torso_frozen(robot):
    q = robot.sample_q(seed=3)
    q[:3] = 0.0
    start = q.copy()
    start[3:17] += 0.1  # near the answer, as NR needs
    start = np.clip(start, robot.lower, robot.upper)
    targets = {"r_hand": robot.fk(q, "r_hand"), "l_hand": robot.fk(q, "l_hand")}
    sol = robot.ik(
        targets,
        start,
        method="nr_jl",
        frozen=["torso_pitch", "torso_roll", "torso_yaw"],
        velocity=dict(lam=0.01),
        max_iter=200,
        tol_pos=1e-9,
    )
    assert sol.success and sol.pos_error < 1e-6
    np.testing.assert_array_equal(sol.q[:3], np.zeros(3))


def test_bad_input(robot):
    T = robot.fk(np.zeros(robot.nq), "r_hand")
    with pytest.raises(UnknownNameError):
        kdl_tree_nr_jl(robot, {"r_hnd": T})
    with pytest.raises(ModelError):
        kdl_tree_nr_jl(robot, {})
