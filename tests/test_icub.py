"""The iCub of the seed: Figures 6.1 and 6.2 to the printed digits, names, limits, frames."""

import math

import numpy as np
import pytest

import icubkin
from icubkin import spatial
from icubkin.robots.icub import FRAME_ROTATIONS, IcubFrame

# Figure 6.1 (b): KDL's end-effector frame of the torso + right arm chain, as printed (Webots frame).
FIG_6_1 = np.array(
    [
        [6.71e-17, 2.96e-16, -1, 0.0941161],
        [0.27559, -0.961275, -2.4e-16, 0.0636638],
        [-0.961275, -0.27559, -1.39e-16, -0.201513],
        [0, 0, 0, 1],
    ]
)
# Figure 6.2 (c) = (d): the left arm, as a chain and in the tree.
FIG_6_2 = np.array(
    [
        [1.25e-16, 6.87e-17, -1, -0.0941161],
        [0.27559, -0.961275, -3.17e-17, 0.0636638],
        [-0.961275, -0.27559, -1.39e-16, -0.201513],
        [0, 0, 0, 1],
    ]
)


def agrees_to_printed_digits(ours, printed):
    """Every printed entry of 6 significant digits (or ~1e-16 noise) agrees with ours when rounded the same way."""
    for o, p in zip(ours.ravel(), printed.ravel()):
        if abs(p) < 1e-10:
            assert abs(o) < 1e-14, (o, p)
        else:
            digits = 6 - int(math.floor(math.log10(abs(p)))) - 1
            assert round(o, digits) == pytest.approx(p, abs=0.51 * 10.0**-digits), (o, p)


def test_figure_6_1_right_arm_chain(webots):
    arm = webots.chain("r_hand")
    q = arm.q_from_dict({"r_elbow": 1.85})
    T = arm.fk(q)
    agrees_to_printed_digits(T, FIG_6_1)
    np.testing.assert_allclose(T[:3, 3], [0.0941161, 0.0636638, -0.201513], atol=5e-7)  # (d) Webots cube
    # (c) Matlab's frame, printed with 8 decimals for the position
    np.testing.assert_allclose(T[:3, 3], [0.09411608, 0.06366380, -0.20151324], atol=5e-9)
    np.testing.assert_allclose(T[1:3, 0:2], [[0.27559, -0.96128], [-0.96128, -0.27559]], atol=5e-6)


def test_figure_6_2_left_arm_chain_and_tree(webots):
    arm = webots.chain("l_hand")
    T_chain = arm.fk(arm.q_from_dict({"l_elbow": 1.85}))
    q_tree = webots.q_from_dict({"r_elbow": 0.1, "l_elbow": 1.85})  # Figure 6.2 (b)
    T_tree = webots.fk(q_tree, "l_hand")
    agrees_to_printed_digits(T_chain, FIG_6_2)
    agrees_to_printed_digits(T_tree, FIG_6_2)
    np.testing.assert_allclose(T_tree, T_chain, atol=1e-15)


def test_joint_and_segment_names(robot):
    arm = ["shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup", "wrist_pitch", "wrist_yaw"]
    leg = ["hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll"]
    head = [
        "neck_pitch",
        "neck_roll",
        "neck_yaw",
        "eyes_tilt",
        "r_eye_version",
        "r_eye_vergence",
        "l_eye_version",
        "l_eye_vergence",
    ]
    expected = (
        ["torso_pitch", "torso_roll", "torso_yaw"]
        + [f"{s}_{j}" for s in "rl" for j in arm]
        + [f"{s}_{j}" for s in "rl" for j in leg]
        + head
    )
    assert sorted(robot.joint_names) == sorted(expected)
    for name in expected + ["r_hand", "l_hand", "r_foot", "l_foot", "head", "r_eye", "l_eye"]:
        assert name in robot.segment_names
    assert robot.chain("r_hand").nq == 10
    assert robot.chain("r_hand", base="torso_yaw").joint_names == tuple(f"r_{j}" for j in arm)
    assert robot.chain("l_foot").joint_names == tuple(f"l_{j}" for j in leg)
    assert robot.chain("r_eye").joint_names == (
        "torso_pitch",
        "torso_roll",
        "torso_yaw",
        "neck_pitch",
        "neck_roll",
        "neck_yaw",
        "eyes_tilt",
        "r_eye_version",
        "r_eye_vergence",
    )


def test_limits_are_the_tables_intervals(robot):
    deg = np.rad2deg
    lim = dict(zip(robot.joint_names, zip(deg(robot.lower), deg(robot.upper))))
    assert lim["torso_pitch"] == pytest.approx((-22, 84))
    assert lim["r_shoulder_pitch"] == pytest.approx((-95, 95))  # printed upside down as [95 ; -95]
    assert lim["r_shoulder_roll"] == pytest.approx((0, 160.8))
    assert lim["r_elbow"] == pytest.approx((5.5, 106))
    assert lim["l_wrist_pitch"] == pytest.approx((-65, 10))
    assert lim["r_knee"] == pytest.approx((-125, 23))
    assert lim["l_ankle_roll"] == pytest.approx((-24, 24))
    assert np.all(np.isfinite(robot.lower)) and np.all(robot.lower < robot.upper)


@pytest.mark.parametrize("frame", ["seed", "webots"])
def test_frames_differ_by_a_fixed_rotation(robot, frame):
    other = icubkin.icub(frame=frame)
    assert other.joint_names == robot.joint_names
    R = FRAME_ROTATIONS[IcubFrame(frame)] @ FRAME_ROTATIONS[IcubFrame.ROOT].T  # root -> frame
    Q = robot.sample_q(20, seed=1)
    np.testing.assert_allclose(other.fk_all(Q), spatial.frame(R) @ robot.fk_all(Q), atol=1e-14)


def test_root_frame_axes(robot):
    q = robot.q_from_dict({})
    p = {n: robot.fk(q, n)[:3, 3] for n in ("r_hand", "l_hand", "r_foot", "head")}
    assert p["r_hand"][1] > 0.05 and p["l_hand"][1] < -0.05  # y to the right
    assert p["head"][2] > 0.3 and p["r_foot"][2] < -0.5  # z up
    # x backward: with the right elbow bent 90 deg the hand moves forward, to negative x
    bent = robot.fk(robot.q_from_dict({"r_elbow": np.pi / 2}), "r_hand")[:3, 3]
    assert bent[0] < p["r_hand"][0] - 0.1
    # the root-frame right-arm base equals iKin's H0 = [[0,-1,0],[0,0,-1],[1,0,0]]
    T0 = robot.chain("r_hand").segments[0].joint
    np.testing.assert_allclose(T0.axis, [0, -1, 0], atol=1e-15)


def test_torso_pitch_positive_bends_forward(robot):
    up = robot.fk(robot.q_from_dict({}), "head")[:3, 3]
    bent = robot.fk(robot.q_from_dict({"torso_pitch": 0.5}), "head")[:3, 3]
    assert bent[0] < up[0] - 0.1  # forward is -x in the root frame
