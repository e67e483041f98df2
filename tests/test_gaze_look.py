"""gaze.look_at: 200 random reachable points per head, and honest answers out of range."""

from __future__ import annotations

import numpy as np
import pytest

import icubkin
from icubkin.errors import NonFiniteError, ShapeError
from icubkin.gaze import fixation_data, fixation_point, look_at, min_allowed_vergence
from icubkin.gaze.head import head_of
from icubkin.robots.icub import build_ikin

ROBOTS = {
    "v2": lambda: icubkin.icub(version="v2"),
    "v1": lambda: icubkin.icub(version="v1"),
    "v2-coupled": lambda: build_ikin("v2"),
}
TORSO = ("torso_pitch", "torso_roll", "torso_yaw")


@pytest.fixture(scope="module", params=list(ROBOTS))
def robot(request):
    return ROBOTS[request.param]()


def reachable_targets(robot, n, seed):
    """Fixation points of random feasible q (torso, neck and eyes in their limits, vergence >= iKin's
    minimum, the point in front of both eyes), and starts q0 with that torso and the head at zero."""
    h = head_of(robot)
    rng = np.random.default_rng(seed)
    vmin = min_allowed_vergence(robot)
    torso = [robot.joint_names.index(t) for t in TORSO]
    base = np.clip(np.zeros(robot.nq), robot.lower, robot.upper)
    pts, starts = [], []
    while len(pts) < n:
        q = base.copy()
        q[h.head_columns] = rng.uniform(robot.lower[h.head_columns], robot.upper[h.head_columns])
        q[torso] = rng.uniform(robot.lower[torso], robot.upper[torso]) * 0.5
        if h.eye_coords(q)[2] < vmin or not h.within_limits(q):
            continue
        fp, _, (tL, tR) = fixation_data(robot, q, jacobian=False)
        if min(tL, tR) <= 0:
            continue
        pts.append(fp)
        q0 = base.copy()
        q0[torso] = q[torso]
        starts.append(q0)
    return np.array(pts), np.array(starts)


def test_look_at_200_random_reachable_points(robot):
    h = head_of(robot)
    pts, starts = reachable_targets(robot, 200, seed=7)
    res = look_at(robot, pts, starts)
    assert res.q.shape == (200, robot.nq) and res.success.shape == (200,)
    assert res.success.all(), f"{(~res.success).sum()} of 200 failed; errors {res.pos_error[~res.success]}"
    assert np.all(res.reason == "converged")
    # recomputed independently of the solver's own numbers
    fp = fixation_point(robot, res.q)
    err = np.linalg.norm(fp - pts, axis=-1)
    assert np.all(err <= 1e-3) and np.allclose(err, res.pos_error, atol=1e-15)
    # measured: every point to ~1e-10 m or better (the Newton stage's own stop), far inside the 1 mm
    assert np.median(err) < 1e-9 and err.max() < 1e-8
    assert np.all(h.within_limits(res.q, tol=0.0))
    assert np.all(h.eye_coords(res.q)[:, 2] >= min_allowed_vergence(robot) - 1e-12)
    # only the head moved: the torso (and everything else) kept q0
    others = np.setdiff1d(np.arange(robot.nq), h.head_columns)
    assert np.array_equal(res.q[:, others], starts[:, others])
    # in front of both eyes
    _, _, (tL, tR) = fixation_data(robot, res.q, jacobian=False)
    assert np.all(tL > 0) and np.all(tR > 0)


def test_the_neck_points_the_head_at_the_target():
    """iKin's split: the head-centre z axis on the target, the eyes near straight ahead."""
    robot = icubkin.icub(version="v2")
    h = head_of(robot)
    x = np.array([-0.6, 0.15, 0.45])
    res = look_at(robot, x)
    assert res.success
    T = h.head_frame(res.q)
    d = (x - T[:3, 3]) / np.linalg.norm(x - T[:3, 3])
    assert d @ T[:3, 2] > np.cos(np.deg2rad(0.01))
    tilt, version, _ = h.eye_coords(res.q)
    assert abs(tilt) < np.deg2rad(0.5) and abs(version) < np.deg2rad(0.5)


@pytest.mark.parametrize(
    "point, what",
    [
        ([-20.0, 0.0, 0.5], "too far: beyond the distance of the minimum vergence (about 7.8 m)"),
        ([1.0, 0.0, 0.3], "behind the robot"),
        ([-0.1, 0.0, 2.0], "straight above the head"),
    ],
)
def test_out_of_range_is_answered_honestly(robot, point, what):
    h = head_of(robot)
    res = look_at(robot, point)
    assert not res.success, what
    assert res.reason == "target out of reach"
    assert np.all(np.isfinite(res.q)) and h.within_limits(res.q)
    assert h.eye_coords(res.q)[2] >= min_allowed_vergence(robot) - 1e-12
    fp = fixation_point(robot, res.q)
    assert np.isclose(np.linalg.norm(fp - point), res.pos_error, rtol=1e-12) and res.pos_error > 1e-3


def test_min_vergence_is_enforced():
    robot = icubkin.icub(version="v2")
    h = head_of(robot)
    x = np.array([-1.2, 0.0, 0.35])  # needs about 3.2 deg of vergence
    ok = look_at(robot, x)
    assert ok.success and h.eye_coords(ok.q)[2] < np.deg2rad(5)
    strict = look_at(robot, x, min_vergence=np.deg2rad(10))
    assert not strict.success and h.eye_coords(strict.q)[2] >= np.deg2rad(10) - 1e-12
    loose = look_at(robot, x, tol=0.5, min_vergence=np.deg2rad(10))  # 10 deg fixates at ~0.4 m: 0.8 m short
    assert not loose.success


def test_shapes_and_bad_input():
    robot = build_ikin("v2")
    pts = np.array([[[-0.5, 0.1, 0.4], [-0.7, -0.2, 0.3]]])
    res = look_at(robot, pts)
    assert res.q.shape == (1, 2, robot.nq) and res.success.shape == (1, 2) and res.success.all()
    one = look_at(robot, pts[0, 0])
    assert isinstance(one.success, bool) and one.q.shape == (robot.nq,)
    with pytest.raises(ShapeError):
        look_at(robot, [0.1, 0.2])
    with pytest.raises(NonFiniteError):
        look_at(robot, [np.nan, 0.0, 0.3])
