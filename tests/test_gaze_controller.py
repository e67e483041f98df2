"""gaze.controller: iKinGazeCtrl's timing; a saccade of the eyes, then the neck following, with vergence."""

from __future__ import annotations

import numpy as np
import pytest

import icubkin
from icubkin.gaze import IKIN_TIMING, GazeController, look_and_track, look_at, min_allowed_vergence
from icubkin.gaze.head import head_of
from icubkin.robots.icub import build_ikin


@pytest.fixture(scope="module")
def v2():
    return icubkin.icub(version="v2")


def start(robot, vergence_deg=5.0):
    h = head_of(robot)
    return h.with_eye_coords(
        np.clip(np.zeros(robot.nq), robot.lower, robot.upper), [0.0, 0.0, np.deg2rad(vergence_deg)]
    )


def side_target(robot, q0, azimuth_deg, distance):
    """A point ``distance`` ahead of the head centre, ``azimuth_deg`` to its right (head frame x)."""
    T = head_of(robot).head_frame(q0)
    a = np.deg2rad(azimuth_deg)
    return T[:3, 3] + distance * (T[:3, :3] @ [np.sin(a), 0.0, np.cos(a)])


def test_ikin_timing():
    """main.cpp: Controller at 10 ms, EyePinvRefGen and Solver at 20 ms, trajectory_time neck 0.75 / eyes 0.25."""
    assert IKIN_TIMING["period"] == 0.01 and IKIN_TIMING["solver_period"] == 0.02
    assert IKIN_TIMING["neck_time"] == 0.75 and IKIN_TIMING["eyes_time"] == 0.25
    assert np.isclose(np.rad2deg(IKIN_TIMING["saccade_speed"]), 1000.0)
    assert np.isclose(np.rad2deg(IKIN_TIMING["saccade_angle"]), 10.0)
    ctrl = GazeController(icubkin.icub(version="v2"), start(icubkin.icub(version="v2")), neck_time=0.3)
    assert ctrl.neck_time == pytest.approx(0.45)  # iKin's setTneck: at least the eyes' time + 0.2 s


def test_saccade_then_the_neck_follows_with_vergence(v2):
    h = head_of(v2)
    q0 = start(v2)
    x = side_target(v2, q0, 25.0, 0.6)
    log = look_and_track(v2, x, q0, duration=2.0)
    names = [e for _, e in log.events]
    assert names[:2] == ["motion-onset", "saccade-onset"] and "saccade-done" in names and "motion-done" in names
    t_sac = dict((e, t) for t, e in log.events)["saccade-done"]
    assert t_sac <= 0.04  # 25 deg at 1000 deg/s: 25 ms, in 10 ms periods

    def at(t):
        return int(round(t / 0.01))

    neck0, goal = q0[h.neck], log.neck_goal
    progress = np.linalg.norm(log.q[:, h.neck] - neck0, axis=1) / np.linalg.norm(goal - neck0)
    g = h.eye_coords(log.q)
    # the eyes arrive first: right after the saccade the fixation error is millimetres, the neck has not moved
    assert log.error[at(0.05)] < 5e-3 and progress[at(0.05)] < 0.01
    assert g[at(0.05), 1] > np.deg2rad(20)  # the eyes took the version
    # the neck follows with its minimum-jerk time: about 90% of the way at 0.75 s (ctrlLib's 90% at T)
    assert 0.85 < progress[at(0.75)] < 0.95
    assert np.all(log.error[at(0.05) :] < 0.015)  # the counter-rotation holds the gaze while the neck turns
    # at the end the neck has taken over: eyes straight ahead, the vergence of the distance
    assert log.error[-1] < 1e-4 and abs(progress[-1] - 1.0) < 1e-3
    assert abs(g[-1, 0]) < np.deg2rad(0.1) and abs(g[-1, 1]) < np.deg2rad(0.1)
    ref = look_at(v2, x)
    assert abs(g[-1, 2] - h.eye_coords(ref.q)[2]) < np.deg2rad(0.01)
    # speeds: the saccade at 1000 deg/s per eye coordinate at most; limits and vergence held throughout
    v = np.diff(g, axis=0) / 0.01
    assert np.abs(v).max() <= IKIN_TIMING["saccade_speed"] * (1 + 1e-9)
    assert np.all(h.within_limits(log.q)) and np.all(g[:, 2] >= min_allowed_vergence(v2) - 1e-12)


def test_motion_done_as_ikin_without_tracking(v2):
    """iKin's default: the joints stop at "motion-done" (neck within 0.5 deg, eyes 0.1 deg of their references)."""
    q0 = start(v2)
    x = side_target(v2, q0, 15.0, 0.8)
    log = look_and_track(v2, x, q0, duration=2.0, tracking=False)
    assert log.done_time is not None and log.done_time < 1.5
    k = int(round(log.done_time / 0.01))
    assert np.array_equal(log.q[k], log.q[-1])  # nothing moves after it
    assert log.error[-1] < 0.03  # 0.1 deg of vergence at 0.8 m is about 1.7 cm of depth


def test_short_setting_reaches_within_tolerance():
    robot = build_ikin("v2")
    q0 = start(robot)
    x = side_target(robot, q0, -30.0, 0.5) + [0.0, 0.0, 0.1]
    log = look_and_track(robot, x, q0, duration=1.0, neck_time=0.4, eyes_time=0.1)
    assert log.error[-1] < 1e-3


def test_small_targets_are_pursued_without_a_saccade(v2):
    q0 = start(v2)
    x = side_target(v2, q0, 5.0, 0.7)
    log = look_and_track(v2, x, q0, duration=1.5)
    assert "saccade-onset" not in [e for _, e in log.events] and not log.saccade.any()
    assert log.error[-1] < 1e-3
    off = look_and_track(v2, side_target(v2, q0, 25.0, 0.7), q0, duration=2.0, saccades=False)
    assert not off.saccade.any() and off.error[-1] < 1e-3


def test_step_by_step_and_retargeting(v2):
    h = head_of(v2)
    ctrl = GazeController(v2, start(v2), tracking=True)
    q_before = ctrl.q.copy()
    ctrl.step()
    assert np.array_equal(ctrl.q, q_before) and ctrl.t == pytest.approx(0.01)  # no target: holds
    with pytest.raises(ValueError):
        ctrl.step(0.02)
    a, b = side_target(v2, q_before, 20.0, 0.6), side_target(v2, q_before, -20.0, 0.9)
    ctrl.look(a)
    for _ in range(30):
        ctrl.step(0.01)
    ctrl.look(b)  # a new target mid-motion
    for _ in range(250):
        ctrl.step()
    assert np.linalg.norm(ctrl.fixation_point() - b) < 1e-3
    assert ctrl.eyes_ref.shape == (3,) and ctrl.neck_goal.shape == (3,) and h.within_limits(ctrl.q)
    onsets = [t for t, e in ctrl.events if e == "motion-onset"]
    assert onsets == pytest.approx([0.01, 0.31])
