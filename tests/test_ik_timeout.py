"""The default IK's wall-clock budget (``timeout=``) and the kernel's clock."""

import time

import numpy as np
import pytest
from numba import njit

from icubkin.errors import ModelError
from icubkin.ik import IKReason, pose_errors
from icubkin.kernels.clock import monotonic


@njit(cache=True)
def _read_clock():
    return monotonic()


@njit(cache=True)
def _read_clock_many(n):
    acc = 0.0
    for _ in range(n):
        acc += monotonic()
    return acc


def test_kernel_clock_is_python_monotonic_clock():
    _read_clock()  # compile or load
    for _ in range(100):
        before = time.monotonic()
        inside = _read_clock()
        after = time.monotonic()
        assert before <= inside <= after


def test_kernel_clock_is_cheap():
    _read_clock_many(10)
    best = min(_timed(lambda: _read_clock_many(100_000)) for _ in range(5)) / 100_000
    assert best < 200e-9  # measured ~24 ns (vDSO); a syscall per read would be ~10x that


def _timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


@pytest.fixture(scope="module")
def arm(robot):
    return robot.chain("r_hand", base="torso_yaw")


def test_budget_runs_out_honestly(arm):
    target = np.eye(4)
    target[:3, 3] = arm.model.reach_bound(arm.tip_name)[0]  # the shoulder itself: inside the bound, never reached
    full = arm.ik(target, max_iter=5000)
    assert not full.success and full.reason != IKReason.OUT_OF_REACH.value
    t0 = time.perf_counter()
    sol = arm.ik(target, timeout=1e-3, max_iter=10**9)
    elapsed = time.perf_counter() - t0
    assert not sol.success
    assert sol.reason == IKReason.TIME_BUDGET.value
    assert 0 < sol.iterations < 10**9
    assert elapsed < 0.5  # the budget stopped it (10**9 iterations would take minutes)
    # the returned q is a real answer: within the limits, its errors are those of its own FK
    assert np.all((sol.q >= arm.lower) & (sol.q <= arm.upper))
    pe, re = pose_errors(arm.fk(sol.q), target)
    assert sol.pos_error == pytest.approx(float(pe), abs=1e-12)
    assert sol.rot_error == pytest.approx(float(re), abs=1e-12)


def test_budget_in_a_batch_is_per_target(arm):
    far = arm.fk(arm.sample_q(4, seed=12))
    far[:, :3, 3] += 3.0  # beyond the reach bound
    sol = arm.ik(far, timeout=2e-4, max_iter=10**9)
    assert sol.success.shape == (4,) and not sol.success.any()
    assert all(r == IKReason.TIME_BUDGET.value for r in sol.reason)  # the budget, not the geometry, stopped it
    pe, re = pose_errors(arm.fk(sol.q), far)
    np.testing.assert_allclose(sol.pos_error, pe, atol=1e-12)
    np.testing.assert_allclose(sol.rot_error, re, atol=1e-12)
    # without a budget the same targets stop on the iteration limit and say why they failed
    plain = arm.ik(far, max_iter=200)
    assert all(r == IKReason.OUT_OF_REACH.value for r in plain.reason)


@pytest.mark.parametrize("base", [None, "torso_yaw"])
def test_generous_budget_changes_nothing(robot, base):
    arm = robot.chain("r_hand", base=base)
    targets = arm.fk(arm.sample_q(200, seed=13))
    plain = arm.ik(targets)
    timed = arm.ik(targets, timeout=10.0)
    np.testing.assert_array_equal(plain.q, timed.q)
    np.testing.assert_array_equal(plain.iterations, timed.iterations)
    np.testing.assert_array_equal(plain.reason, timed.reason)
    one = arm.ik(targets[0], timeout=10.0)
    np.testing.assert_array_equal(one.q, plain.q[0])
    assert one.reason == IKReason.CONVERGED.value


def test_budget_on_a_tree(robot):
    q = robot.sample_q(seed=14)
    targets = {"r_hand": robot.fk(q, "r_hand"), "l_hand": robot.fk(q, "l_hand")}
    np.testing.assert_array_equal(robot.ik(targets, timeout=10.0).q, robot.ik(targets).q)


def test_converged_answer_wins_over_a_tiny_budget(arm):
    q0 = arm.clip(arm.neutral())
    sol = arm.ik(arm.fk(q0), q0, timeout=1e-9)  # met at the start: no iteration needed
    assert sol.success and sol.reason == IKReason.CONVERGED.value and sol.iterations == 0


@pytest.mark.parametrize("bad", [0, -1.0, np.inf, np.nan, "1", True, [1e-3]])
def test_bad_budgets_are_refused(arm, bad):
    T = arm.fk(arm.clip(arm.neutral()))
    with pytest.raises(ModelError, match="timeout"):
        arm.ik(T, timeout=bad)


@pytest.mark.parametrize("method", ["nr", "nr_jl", "lma"])
def test_kdl_methods_refuse_a_budget(arm, method):
    T = arm.fk(arm.clip(arm.neutral()))
    with pytest.raises(ModelError, match="timeout"):
        arm.ik(T, method=method, timeout=1e-3)
    assert arm.ik(T, method=method, timeout=None).success  # None means no budget, accepted everywhere
