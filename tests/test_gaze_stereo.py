"""gaze.stereo: pinhole projection with icub-main's calibration files, and triangulation."""

from __future__ import annotations

import numpy as np
import pytest

import icubkin
from icubkin.errors import UnknownNameError
from icubkin.gaze import CALIBRATIONS, Intrinsics, camera_point, look_at, project, triangulate
from icubkin.gaze.head import head_of
from icubkin.robots.icub import build_ikin


@pytest.fixture(scope="module")
def v2():
    return icubkin.icub(version="v2")


def points_in_view(robot, q, rng, n):
    """Random points 0.2-1.5 m ahead of the eyes, in front of both cameras."""
    h = head_of(robot)
    T = h.head_frame(q)
    out = []
    while len(out) < n:
        local = np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.2, 1.5)])
        p = T[:3, :3] @ local + T[:3, 3]
        if camera_point(robot, q, p, "left")[2] > 0.1 and camera_point(robot, q, p, "right")[2] > 0.1:
            out.append(p)
    return np.array(out)


@pytest.mark.parametrize("calibration", list(CALIBRATIONS))
@pytest.mark.parametrize("make", [lambda: icubkin.icub(version="v2"), lambda: build_ikin("v1")])
def test_triangulate_inverts_project(make, calibration):
    robot = make()
    h = head_of(robot)
    rng = np.random.default_rng(11)
    for target in ([-0.5, 0.1, 0.4], [-0.8, -0.25, 0.2]):
        q = look_at(robot, target).q
        P = points_in_view(robot, q, rng, 100)
        uvl = project(robot, q, P, "left", calibration)
        uvr = project(robot, q, P, "right", calibration)
        X = triangulate(robot, q, uvl, uvr, calibration)
        assert X.shape == (100, 3)
        assert np.abs(X - P).max() < 1e-9
    # batched over configurations as well
    Q = np.stack([q, h.with_eye_coords(q, h.eye_coords(q) + [0.05, -0.1, 0.1])])
    P2 = P[:2]
    X2 = triangulate(robot, Q, project(robot, Q, P2, "left"), project(robot, Q, P2, "right"))
    assert np.abs(X2 - P2).max() < 1e-9


def test_pixels_by_hand(v2):
    """At q = 0 the left eye looks forward (-x of the root frame), image x to the right (+y), y down (-z).

    A point 0.5 m ahead of the left eye, 0.1 m to its right and 0.05 m below it, with icubEyes.ini's
    left camera (fx 219.057, fy 219.028, cx 174.742, cy 102.874):
    u = 219.057 * 0.1 / 0.5 + 174.742 = 218.5534, v = 219.028 * 0.05 / 0.5 + 102.874 = 124.7768.
    """
    q = np.zeros(v2.nq)
    TL, TR = head_of(v2).eye_frames(q)
    R_expected = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # columns: right, down, forward
    assert np.abs(TL[:3, :3] - R_expected).max() < 1e-15
    forward, right, down = np.array([-1.0, 0, 0]), np.array([0, 1.0, 0]), np.array([0, 0, -1.0])
    p = TL[:3, 3] + 0.5 * forward + 0.1 * right + 0.05 * down
    assert np.abs(project(v2, q, p, "left") - [218.5534, 124.7768]).max() < 1e-9
    # the right camera (fx 225.904, fy 227.041, cx 157.858, cy 113.51) sees it 0.068 m further left:
    # x = 0.1 - 0.068 = 0.032 -> u = 225.904 * 0.064 + 157.858 = 172.315856; v = 227.041 * 0.1 + 113.51 = 136.2141
    assert np.isclose(TR[1, 3] - TL[1, 3], 0.068)
    assert np.abs(project(v2, q, p, "right") - [172.315856, 136.2141]).max() < 1e-9


def test_a_fixated_point_is_at_both_principal_points(v2):
    x = np.array([-0.55, 0.12, 0.38])
    q = look_at(v2, x).q
    for eye in ("left", "right"):
        K = CALIBRATIONS["icubEyes"][eye]
        assert np.abs(project(v2, q, x, eye) - [K.cx, K.cy]).max() < 1e-5  # 1e-10 m of fixation error


def test_calibration_values_are_icub_mains():
    """app/cameraCalibration/conf/icubEyes.ini and icubSimEyes.ini, 320 x 240 (the default)."""
    left, right = CALIBRATIONS["icubEyes"]["left"], CALIBRATIONS["icubEyes"]["right"]
    assert (left.fx, left.fy, left.cx, left.cy, left.width, left.height) == (
        219.057,
        219.028,
        174.742,
        102.874,
        320,
        240,
    )
    assert (right.fx, right.fy, right.cx, right.cy) == (225.904, 227.041, 157.858, 113.51)
    sim = CALIBRATIONS["icubSimEyes"]["left"]
    assert np.isclose(sim.fy, 0.5 * 240 / np.tan(np.deg2rad(25)), atol=0.01)  # its comment: fov 50 deg


def test_noisy_pixels_triangulate_near_the_point(v2):
    rng = np.random.default_rng(3)
    q = look_at(v2, [-0.6, 0.0, 0.35]).q
    P = points_in_view(v2, q, rng, 200)
    P = P[np.linalg.norm(P - head_of(v2).head_frame(q)[:3, 3], axis=1) < 0.8]
    uvl = project(v2, q, P, "left") + rng.normal(scale=0.5, size=(len(P), 2))
    uvr = project(v2, q, P, "right") + rng.normal(scale=0.5, size=(len(P), 2))
    err = np.linalg.norm(triangulate(v2, q, uvl, uvr) - P, axis=1)
    assert np.median(err) < 0.01  # half a pixel of noise: millimetres to a centimetre within 0.8 m
    assert np.all(err > 0)


def test_custom_intrinsics_and_errors(v2):
    q = look_at(v2, [-0.5, 0.0, 0.35]).q
    cal = {
        "left": Intrinsics(300.0, 300.0, 160.0, 120.0, 320, 240),
        "right": Intrinsics(310.0, 305.0, 150, 125, 320, 240),
    }
    p = np.array([-0.45, 0.05, 0.3])
    X = triangulate(v2, q, project(v2, q, p, "left", cal), project(v2, q, p, "right", cal), cal)
    assert np.abs(X - p).max() < 1e-9
    assert np.all(np.isnan(project(v2, q, [1.0, 0.0, 0.35], "left")))  # behind the camera: no pixel
    with pytest.raises(UnknownNameError):
        project(v2, q, p, "middle")
    with pytest.raises(UnknownNameError):
        project(v2, q, p, "left", "icubEyes_1024")
