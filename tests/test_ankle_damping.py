"""The ankles' damping control on the measured centres of pressure (``icubkin.control.AnkleDamping``).

The sign is checked against the kinematics, not against itself: the offsets it asks for must turn
each foot, relative to its shank, about the floor's excess moment (the foot yields to it), for the
iCub and for TALOS, whose ankle axes point other ways.
"""

from __future__ import annotations

import numpy as np
import pytest

from icubkin.control import AnkleDamping, AnkleDampingSettings, Command
from icubkin.control.ankle_damping import ankle_joints
from icubkin.errors import IcubkinError
from icubkin.wholebody.tasks.so3 import so3_log

pytest.importorskip("icub_models")

from icubkin.robots.icub.humanoid import icub_humanoid  # noqa: E402

SETTINGS = AnkleDampingSettings(damping=100.0, return_time=0.05, clip=0.05)


def _talos():
    from icubkin.robots.talos import talos_humanoid

    return talos_humanoid()


def test_the_ankle_joints_are_the_two_nearest_the_soles():
    robot = icub_humanoid()
    assert ankle_joints(robot, "l_sole") == ("l_ankle_pitch", "l_ankle_roll")
    assert ankle_joints(robot, "r_sole") == ("r_ankle_pitch", "r_ankle_roll")


@pytest.mark.parametrize("which", ["icub", "talos"])
@pytest.mark.parametrize("cop_error", [(0.02, 0.0), (0.0, 0.015), (-0.01, -0.02)])
def test_the_offsets_turn_each_foot_about_the_floors_excess_moment(which, cop_error):
    robot = icub_humanoid() if which == "icub" else _talos()
    damping = AnkleDamping(robot, SETTINGS, robot.actuated)
    q = np.array(robot.standing_q)
    damping.axes(q)
    f = np.array([0.0, 0.0, 150.0])
    wrenches = np.tile(np.r_[f, 0.0, 0.0, 0.0], (2, 1))
    desired = np.zeros((2, 2))
    cops = np.tile(np.array(cop_error), (2, 1))
    offsets = damping.step(wrenches, cops, desired, 0.001).copy()
    assert np.abs(offsets).max() > 0.0
    excess = np.cross(np.r_[cop_error, 0.0], f)  # the floor's moment beyond the desired one, sole frame
    cmd = damping.apply(Command(q[robot.tree.columns(robot.actuated)]))
    q_new = q.copy()
    q_new[robot.tree.columns(robot.actuated)] = cmd.q
    for foot in robot.feet:
        R0, R1 = robot.tree.fk(q, foot.sole)[:3, :3], robot.tree.fk(q_new, foot.sole)[:3, :3]
        turn = so3_log(R0.T @ R1)  # the foot's turn in its own (sole) frame, shank fixed
        cosine = turn @ excess / (np.linalg.norm(turn) * np.linalg.norm(excess))
        assert cosine > 0.99, (foot.sole, turn, excess)


def test_the_rate_is_the_torque_error_over_the_damping():
    robot = icub_humanoid()
    damping = AnkleDamping(robot, SETTINGS, robot.actuated)
    damping.axes(robot.standing_q)
    wrenches = np.tile([0.0, 0.0, 200.0, 0.0, 0.0, 0.0], (2, 1))
    cops = np.array([[0.01, 0.0], [0.0, 0.0]])
    offsets = damping.step(wrenches, cops, np.zeros((2, 2)), 0.001)
    # 10 mm times 200 N is 2 N m about the sole's y axis; 2 / 100 rad/s for 1 ms, spread on the axes
    torque_error = damping.axes_sole[0] @ np.cross([0.01, 0.0, 0.0], [0.0, 0.0, 200.0])
    assert np.allclose(offsets[0], 0.001 * torque_error / 100.0, rtol=1e-12)
    assert np.linalg.norm(torque_error) == pytest.approx(2.0, rel=0.05)  # the axes nearly span x and y
    assert np.all(offsets[1] == 0.0)  # the other foot's CoP is where it should be


def test_an_unloaded_foot_only_returns_and_the_offsets_are_clipped():
    robot = icub_humanoid()
    damping = AnkleDamping(robot, SETTINGS, robot.actuated)
    damping.offsets[:] = 0.01
    wrenches = np.tile([0.0, 0.0, 5.0, 0.0, 0.0, 0.0], (2, 1))  # below min_load
    for _ in range(50):  # 50 ms, one return time
        damping.step(wrenches, np.full((2, 2), np.nan), np.zeros((2, 2)), 0.001)
    assert np.allclose(damping.offsets, 0.01 * (1 - 0.001 / 0.05) ** 50)
    loaded = np.tile([0.0, 0.0, 3000.0, 0.0, 0.0, 0.0], (2, 1))
    for _ in range(2000):
        damping.step(loaded, np.full((2, 2), 0.05), np.zeros((2, 2)), 0.001)
    assert np.abs(damping.offsets).max() == pytest.approx(SETTINGS.clip)
    damping.reset()
    assert np.all(damping.offsets == 0.0)


def test_bad_settings_and_joints_are_refused():
    with pytest.raises(IcubkinError, match="damping"):
        AnkleDampingSettings(damping=0.0, return_time=0.05, clip=0.05)
    with pytest.raises(IcubkinError, match="return_time"):
        AnkleDampingSettings(damping=10.0, return_time=-1.0, clip=0.05)
    robot = icub_humanoid()
    with pytest.raises(IcubkinError, match="ankle joints"):
        AnkleDamping(robot, SETTINGS, [n for n in robot.actuated if "ankle" not in n])
