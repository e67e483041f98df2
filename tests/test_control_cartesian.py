"""iKin's minimum-jerk Cartesian controller (issue 14, section 2): guard band, reference profile, reaching,
constraints along the run (icub-main iKinInv.cpp MultiRefMinJerkCtrl, ctrlLib minJerkCtrl.cpp)."""

import numpy as np
import pytest

import icubkin
from icubkin.control import MinJerkCartesian
from icubkin.control.cartesian import (
    GAMMA,
    GUARD_RATIO,
    PERIOD,
    STRAIGHT_GAMMA,
    TOLERANCE,
    TRAJ_TIME,
    constraint_rows,
    guard_weights,
    project,
    reach_pose,
    violation,
)
from icubkin.control.minjerk import ikin_step_response, minimum_jerk
from icubkin.errors import IcubkinError

TORSO = ("torso_pitch", "torso_roll", "torso_yaw")


@pytest.fixture(scope="module")
def arm():
    return icubkin.icub(version="v2").chain("r_hand")


def test_ikin_constants():
    # ServerCartesianController.cpp CARTCTRL_DEFAULT_PER / _TRAJTIME / _TOL; iKinInv.cpp gamma, guardRatio
    assert (PERIOD, TRAJ_TIME, TOLERANCE, GAMMA, GUARD_RATIO) == (0.01, 2.0, 1e-2, 0.05, 0.1)


def test_guard_band_by_hand():
    lo, hi = np.array([0.0]), np.array([1.0])  # span 1: guard 0.025, ext 0.025, int 0.05, cog 0.0375
    w = lambda q: float(guard_weights(np.array([q]), lo, hi)[0])  # noqa: E731
    assert w(0.5) == GAMMA and w(0.05) == GAMMA and w(0.95) == GAMMA
    assert w(0.0) == 0.0 and w(0.025) == 0.0 and w(1.0) == 0.0 and w(0.975) == 0.0
    assert w(0.0375) == pytest.approx(GAMMA / 2, abs=1e-12)  # the band's middle
    assert w(0.9625) == pytest.approx(GAMMA / 2, abs=1e-12)
    q = 0.03
    assert w(q) == pytest.approx(0.5 * GAMMA * (1 + np.tanh(10 * (q - 0.0375) / 0.025)), rel=1e-14)
    band = guard_weights(np.linspace(0.026, 0.049, 50)[:, None], lo, hi)[:, 0]
    assert np.all(np.diff(band) > 0) and band[0] < 0.01 * GAMMA and band[-1] > 0.99 * GAMMA


def test_reference_profile_is_ctrllibs_filter(arm):
    """gamma = 0 leaves the joint-space minimum-jerk controller alone: each joint follows ctrlLib's closed form."""
    q0 = arm.clip(arm.neutral())
    q1 = q0.copy()
    q1[3:7] += [-0.4, 0.3, 0.2, 0.5]
    T = 1.0
    ctrl = MinJerkCartesian(arm, q0, mode="position", T=T, gamma=0.0, frozen=TORSO, constraints=None)
    log = reach_pose(ctrl, arm.fk(q1), 3 * T, q_goal=q1)
    ref = ikin_step_response(log.t, T, q0, q1)
    step = np.abs(q1 - q0).max()
    assert np.abs(log.q - ref).max() < 1e-2 * step  # Tustin at 10 ms against the continuous filter
    k = int(round(T / PERIOD))
    share = (log.q[k, 3:7] - q0[3:7]) / (q1 - q0)[3:7]
    assert np.allclose(share, 0.9, atol=1e-2)  # ctrlLib: 90 % at T (10 ms Tustin: 0.9075) ...
    quintic = minimum_jerk(log.t, T, q0, q1)[0]
    assert np.abs(log.q - quintic).max() > 0.05 * step  # ... not the quintic's 100 %
    assert np.all(log.q[:, :3] == q0[:3])  # the frozen torso did not move


def test_reaches_a_point_within_tolerance(arm):
    q0 = arm.clip(arm.neutral())
    q0[3:7] = [-0.5, 0.5, 0.2, 1.0]
    goal = arm.fk(q0)[:3, 3] + np.array([0.03, -0.04, 0.05])
    ctrl = MinJerkCartesian(arm, q0, mode="position", T=0.5, frozen=TORSO)
    log = reach_pose(ctrl, goal, 2.0)
    assert ctrl.ik_result.success
    assert np.isfinite(log.reached_at) and log.reached_at < 1.5
    assert log.pos_error[-1] < 1e-4
    assert log.peak_joint_speed < 3.0
    stopped = reach_pose(
        MinJerkCartesian(arm, q0, mode="position", T=0.5, frozen=TORSO), goal, 2.0, stop_at_target=True
    )
    assert stopped.in_target[-1] and len(stopped.t) < len(log.t) and stopped.error[-1] < TOLERANCE


def _deviation(log, a, b):
    p = log.poses[:, :3, 3]
    u = (b - a) / np.linalg.norm(b - a)
    r = p - a
    return np.linalg.norm(r - np.outer(r @ u, u), axis=1).max()


def test_large_gamma_over_the_controlled_rows_straightens_the_path(arm):
    """gamma = 1e3 over the position rows: the hand goes along the chord; over iKin's six rows the
    zero rotation velocity it asks for holds the hand back from a goal that needs the wrist to turn."""
    q0 = arm.clip(arm.neutral())
    q0[3:7] = [-0.5, 0.5, 0.2, 1.0]
    a = arm.fk(q0)[:3, 3]
    b = a + np.array([0.0, -0.15, 0.05])
    logs = {}
    settings = (("ikin", GAMMA, "all"), ("straight", STRAIGHT_GAMMA, "controlled"), ("six", STRAIGHT_GAMMA, "all"))
    for name, gamma, rows in settings:
        ctrl = MinJerkCartesian(arm, q0, mode="position", T=1.0, frozen=TORSO, gamma=gamma, task_rows=rows)
        logs[name] = reach_pose(ctrl, b, 3.0)
    assert logs["straight"].pos_error[-1] < 1e-4 and logs["ikin"].pos_error[-1] < 1e-3
    # measured: 2.3 mm from the chord against iKin's 15 mm, at the same peak joint speed (1.6 rad/s)
    assert _deviation(logs["straight"], a, b) < 0.25 * _deviation(logs["ikin"], a, b)
    assert _deviation(logs["straight"], a, b) < 5e-3
    assert logs["straight"].peak_joint_speed < 1.2 * logs["ikin"].peak_joint_speed
    assert logs["six"].pos_error[-1] > 0.05  # held back: 0.12 m short after 3 s


def test_full_pose_with_free_torso(arm):
    q1 = arm.clip(arm.neutral())
    q1[:7] = [0.1, -0.1, 0.2, -0.6, 0.6, 0.3, 0.9]
    goal = arm.fk(q1)
    ctrl = MinJerkCartesian(arm, arm.clip(arm.neutral()), mode="full", T=0.6)
    log = reach_pose(ctrl, goal, 3.0)
    assert log.in_target[-1]
    assert log.pos_error[-1] < 1e-4
    assert np.linalg.norm(icubkin.spatial.diff(log.poses[-1], goal)[3:]) < 1e-3
    assert np.abs(log.q[-1, :3] - arm.clip(arm.neutral())[:3]).max() > 1e-3  # the torso took part


def test_constraints_respected_along_the_run(arm):
    A, lo, hi = constraint_rows(arm, "ikin", TORSO)
    assert len(A) == 7  # iKin's rows for hardware < 3 with the shoulder and forearm free
    rng = np.random.default_rng(3)
    start = arm.clip(arm.neutral())
    assert violation(start, A, lo, hi) > 0.1  # zeros break the arm-clear-of-torso row: start from inside
    start[3:], _ = project(start[3:], A[:, 3:], lo, hi, arm.lower[3:], arm.upper[3:])
    assert violation(start, A, lo, hi) <= 1e-9
    ctrl = MinJerkCartesian(arm, start, mode="position", T=0.4, frozen=TORSO)
    q = ctrl.q.copy()
    for _ in range(4):
        qs = q.copy()
        qs[3:7] = arm.lower[3:7] + rng.random(4) * (arm.upper[3:7] - arm.lower[3:7])
        log = reach_pose(ctrl, arm.fk(qs)[:3, 3], 1.0)
        assert violation(log.q, A, lo, hi).max() <= 1e-9
        assert np.all(log.q >= arm.lower - 1e-12) and np.all(log.q <= arm.upper + 1e-12)
        q = ctrl.q


def test_project_onto_rows_and_box():
    A = np.array([[1.0, 1.0]])
    q, before = project(np.array([1.0, 1.0]), A, np.array([-np.inf]), np.array([1.0]), np.zeros(2), np.full(2, 0.8))
    assert before == pytest.approx(0.6)  # measured in the box (the integrator clamps first)
    assert q @ A[0] <= 1.0 + 1e-9 and np.all(q <= 0.8) and np.allclose(q, [0.5, 0.5], atol=1e-9)
    inside, before = project(np.array([0.2, 0.3]), A, np.array([-np.inf]), np.array([1.0]), np.zeros(2), np.ones(2))
    assert before == 0.0 and np.array_equal(inside, [0.2, 0.3])


def test_bad_inputs(arm):
    ctrl = MinJerkCartesian(arm, mode="position", frozen=TORSO)
    with pytest.raises(IcubkinError):
        ctrl.step(0.02)  # the filters are discretised at 10 ms
    with pytest.raises(IcubkinError):
        MinJerkCartesian(arm).set_goal(np.zeros(3))  # a point needs position mode
    with pytest.raises(IcubkinError):
        MinJerkCartesian(arm, frozen=("r_knee",))
    with pytest.raises(IcubkinError):
        MinJerkCartesian(arm, mode="joint")
    with pytest.raises(IcubkinError):
        MinJerkCartesian(arm, task_rows="some")
    assert MinJerkCartesian(arm, T=0.01).T == pytest.approx(10 * PERIOD)  # iKin's set_execTime bound
