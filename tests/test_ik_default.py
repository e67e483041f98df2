"""The default inverse position kinematics: success rates, honesty, limits, trees, floating base, errors."""

import numpy as np
import pytest

import icubkin
from icubkin import spatial
from icubkin.errors import InvalidFrameError, ModelError, NonFiniteError, ShapeError, UnknownNameError
from icubkin.ik import IKReason, pose_errors

TOL_P, TOL_R = 1e-5, 1e-4


def verified(chain_or_tree, sol, targets, tips=None):
    """Which results are really solutions: FK of the returned q within tolerance and q within the limits."""
    within = np.all((sol.q >= chain_or_tree.lower) & (sol.q <= chain_or_tree.upper), axis=-1)
    ok = within
    if tips is None:
        pe, re = pose_errors(chain_or_tree.fk(sol.q), targets)
        return ok & (pe < TOL_P) & (re < TOL_R)
    for tip, T in zip(tips, targets):
        pe, re = pose_errors(chain_or_tree.fk(sol.q, tip), T)
        ok = ok & (pe < TOL_P) & (re < TOL_R)
    return ok


@pytest.mark.parametrize("base", [None, "torso_yaw"])
def test_success_rate_on_random_reachable_targets(robot, base):
    arm = robot.chain("r_hand", base=base)
    targets = arm.fk(arm.sample_q(1000, seed=2026))
    batch = arm.ik(targets)  # q0 = zeros clipped into the limits: elbow at 5.5 deg, nearly stretched
    ok = verified(arm, batch, targets)
    assert ok.mean() >= 0.999
    assert not np.any(batch.success & ~ok)  # a result that claims success is a solution
    assert np.all(np.isfinite(batch.q))
    one_by_one = [arm.ik(T) for T in targets[:300]]
    singles = np.array([s.success for s in one_by_one])
    assert singles.mean() >= 0.995
    for s, T in zip(one_by_one, targets[:300]):
        if s.success:
            pe, re = pose_errors(arm.fk(s.q), T)
            assert pe < TOL_P and re < TOL_R


def test_result_fields_and_reproducibility(robot):
    arm = robot.chain("r_hand", base="torso_yaw")
    targets = arm.fk(arm.sample_q((6), seed=3)).reshape(2, 3, 4, 4)
    a = arm.ik(targets, seed=7)
    b = arm.ik(targets, seed=7)
    assert a.q.shape == (2, 3, 7) and a.success.shape == (2, 3) and a.reason.shape == (2, 3)
    np.testing.assert_array_equal(a.q, b.q)
    one = arm.ik(targets[0, 0])
    assert isinstance(one.success, bool) and isinstance(one.reason, str) and one.q.shape == (7,)
    assert one.reason == IKReason.CONVERGED.value and one.iterations >= 1


def test_out_of_reach_is_answered_honestly(robot):
    """The seed's Figure 6.9: a point far from the iCub. The solver gets as close as it can and says so."""
    arm = robot.chain("r_hand", base="torso_yaw")
    T = arm.fk(arm.q_from_dict({"r_elbow": 0.3}))
    target = T.copy()
    shoulder = arm.fk_all(np.clip(np.zeros(7), arm.lower, arm.upper))[0, :3, 3]
    direction = (T[:3, 3] - shoulder) / np.linalg.norm(T[:3, 3] - shoulder)
    target[:3, 3] = T[:3, 3] + 1.0 * direction  # 1 m beyond the hand
    sol = arm.ik(target, task_weights="position")
    assert not sol.success and sol.reason == IKReason.OUT_OF_REACH.value
    assert np.all(np.isfinite(sol.q)) and np.all((sol.q >= arm.lower) & (sol.q <= arm.upper))
    reached = arm.fk(sol.q)[:3, 3]
    # the best effort stretches toward the target: about 1 m short, pointing the right way
    assert sol.pos_error == pytest.approx(np.linalg.norm(reached - target[:3, 3]), abs=1e-9)
    assert sol.pos_error < 1.0 + 1e-3
    assert np.dot(reached - shoulder, direction) > np.dot(T[:3, 3] - shoulder, direction)


def test_position_only_and_frozen_torso(robot):
    arm = robot.chain("r_hand")
    q_true = arm.sample_q(seed=4)
    q_true[:3] = 0.0
    target = arm.fk(q_true)
    target_rot_off = target @ spatial.rot_x(0.8)  # orientation we do not care about
    sol = arm.ik(target_rot_off, task_weights="position", joint_weights=[0, 0, 0, 1, 1, 1, 1, 1, 1, 1])
    assert sol.success
    np.testing.assert_array_equal(sol.q[:3], np.zeros(3))  # the torso did not move
    assert np.linalg.norm(arm.fk(sol.q)[:3, 3] - target[:3, 3]) < TOL_P
    # weights by name, partial orientation (ignore rotation about z of the base frame)
    sol2 = arm.ik(target, task_weights=[1, 1, 1, 1, 1, 0], joint_weights={"torso_pitch": 0, "torso_roll": 0})
    assert sol2.success and sol2.q[0] == 0.0 and sol2.q[1] == 0.0


@pytest.mark.slow
def test_both_hands_with_a_shared_torso(robot):
    Q = robot.sample_q(500, seed=5)
    targets = {"r_hand": robot.fk(Q, "r_hand"), "l_hand": robot.fk(Q, "l_hand")}
    sol = robot.ik(targets)
    ok = verified(robot, sol, list(targets.values()), tips=list(targets))
    assert ok.mean() >= 0.99
    assert not np.any(sol.success & ~ok)
    legs = [robot.joint_names.index(n) for n in robot.joint_names if "hip" in n or "knee" in n or "ankle" in n]
    assert np.all(sol.q[:, legs] == np.clip(0.0, robot.lower[legs], robot.upper[legs]))  # off every path: untouched


def test_whole_body_feet_planted_hand_reaching():
    robot = icubkin.icub(floating_base=True)
    rng = np.random.default_rng(6)
    ok = 0
    for trial in range(10):
        q = robot.sample_q(seed=100 + trial)
        q[:6] = np.concatenate([rng.normal(scale=0.1, size=3), rng.uniform(-0.3, 0.3, size=3)])
        targets = {name: robot.fk(q, name) for name in ("r_foot", "l_foot", "r_hand")}
        sol = robot.ik(targets, task_weights={"r_hand": "position"})
        if sol.success:
            ok += 1
            for name in ("r_foot", "l_foot"):
                pe, re = pose_errors(robot.fk(sol.q, name), targets[name])
                assert pe < TOL_P and re < TOL_R
            assert np.linalg.norm(robot.fk(sol.q, "r_hand")[:3, 3] - targets["r_hand"][:3, 3]) < TOL_P
    assert ok >= 9


def test_frozen_joints_in_a_tree(robot):
    q = robot.sample_q(seed=7)
    q[:3] = 0.0
    targets = {"r_hand": robot.fk(q, "r_hand"), "l_hand": robot.fk(q, "l_hand")}
    sol = robot.ik(targets, frozen=["torso_pitch", "torso_roll", "torso_yaw"])
    assert np.all(sol.q[:3] == 0.0)
    assert sol.success


def test_bad_input_gives_clear_errors(robot):
    arm = robot.chain("r_hand")
    T = arm.fk(np.zeros(10))
    with pytest.raises(InvalidFrameError):
        arm.ik(T @ np.diag([1.0, 2.0, 1.0, 1.0]))
    bad = T.copy()
    bad[0, 3] = np.nan
    with pytest.raises(NonFiniteError):
        arm.ik(bad)
    with pytest.raises(ShapeError):
        arm.ik(T[:3])
    with pytest.raises(ShapeError, match="q0"):
        arm.ik(T, q0=np.zeros(7))
    with pytest.raises(NonFiniteError, match="q0"):
        arm.ik(T, q0=np.full(10, np.nan))
    with pytest.raises(UnknownNameError, match="nr_jl"):
        arm.ik(T, method="nrjl")
    with pytest.raises(ModelError):
        arm.ik(T, task_weights=[0, 0, 0, 0, 0, 0])
    with pytest.raises(ModelError):
        arm.ik(T, joint_weights=[-1] * 10)
    with pytest.raises(UnknownNameError, match="r_elbow"):
        arm.ik(T, joint_weights={"r_elbw": 0})
    with pytest.raises(UnknownNameError, match="r_hand"):
        robot.ik({"r_hnd": T})
    with pytest.raises(ModelError):
        robot.ik({})


def test_singular_start_stays_finite(robot):
    """The seed's singular start (q = 0, arm stretched) with targets near the workspace boundary."""
    arm = robot.chain("r_hand", base="torso_yaw")
    q = np.clip(np.zeros(7), arm.lower, arm.upper)
    T = arm.fk(q)
    sol = arm.ik(T, q0=q)
    assert sol.success and sol.iterations == 0
    near = arm.fk(arm.q_from_dict({"r_elbow": np.deg2rad(6.0)}))
    sol = arm.ik(near, q0=q)
    assert sol.success and np.all(np.isfinite(sol.q))


def test_batches_are_the_same_with_any_thread_count_and_chunking(robot):
    """Each problem's answer depends on its own target and seed only: not on threads, chunks or neighbours."""
    import numba

    arm = robot.chain("r_hand")
    targets = arm.fk(arm.sample_q(150, seed=8))  # several 32-problem chunks of the kernel, and a partial one
    full = arm.ik(targets)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        serial = arm.ik(targets)
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(full.q, serial.q)
    np.testing.assert_array_equal(full.iterations, serial.iterations)
    # a problem that needs no restart never reads its seed: then its answer is the same alone, or at
    # another index (another chunk of the kernel, whose scratch buffer the previous problems used)
    shifted = arm.ik(targets[7:])
    other_seed = arm.ik(targets, seed=1)
    no_restart = np.all(other_seed.q == full.q, axis=-1)
    assert no_restart.mean() > 0.8
    np.testing.assert_array_equal(shifted.q[no_restart[7:]], full.q[7:][no_restart[7:]])
    for b in np.flatnonzero(no_restart)[[0, 20, 40, -1]]:
        np.testing.assert_array_equal(arm.ik(targets[b]).q, full.q[b])
