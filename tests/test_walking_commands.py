"""Velocity commands: the unicycle's footsteps, and a command that changes while walking.

A command equal to a straight walk's (or a turn's) speed gives that walk's footsteps exactly; bounds
are refused with the reason; on the kinematic plant a command changed mid-walk re-generates the
footsteps not yet lifted off (the swing in progress lands where it was going) and the feet land on
the new ones.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from kinematic_walk import icub_on_kinematic_plant

from icubkin.walking import WalkingError
from icubkin.walking.commands import VelocityCommand, commanded, parse_command

pytest.importorskip("icub_models")

from icubkin import walking  # noqa: E402
from icubkin.robots.icub.humanoid import icub_humanoid  # noqa: E402
from icubkin.robots.icub.walking import ICUB_WALKING  # noqa: E402

P = ICUB_WALKING.params


@pytest.fixture(scope="module")
def feet():
    """The standing soles (left, right) (4, 4)."""
    q = icub_humanoid().standing_q
    return tuple(icub_humanoid().tree.fk(q, f.sole) for f in icub_humanoid().feet)


def _same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.side == y.side and x.t_start == pytest.approx(y.t_start) and x.t_end == pytest.approx(y.t_end)
        np.testing.assert_allclose(x.pose, y.pose, atol=1e-12)


def test_a_command_at_the_walks_speed_is_the_straight_walk(feet):
    T_l, T_r = feet
    c = VelocityCommand(0.0, P.step_length / P.step_duration)
    _same(
        commanded(c, 8, left=T_l, right=T_r, params=P, max_step=0.21),
        walking.straight(8, left=T_l, right=T_r, params=P),
    )


def test_a_turning_command_is_the_turn(feet):
    T_l, T_r = feet
    per_step = math.radians(10.0)
    c = VelocityCommand(0.0, 0.05 / P.step_duration, 0.0, per_step / P.step_duration)
    plan = commanded(c, 6, left=T_l, right=T_r, params=P, max_step=0.21)
    _same(plan, walking.turn(6, per_step, left=T_l, right=T_r, step_length=0.05, params=P))


def test_a_sideways_command_opens_with_the_foot_on_its_side(feet):
    T_l, T_r = feet
    plan = commanded(VelocityCommand(0.0, 0.0, -0.05), 4, left=T_l, right=T_r, params=P, max_step=0.21)
    assert plan.steps[0].side == "r"
    lateral = np.array([-T_l[1, 0], T_l[0, 0]])  # the robot's left on the floor
    moved = (plan.steps[0].pose[:2, 3] - T_r[:2, 3]) @ lateral
    half_gap = 0.5 * abs((T_l[:2, 3] - T_r[:2, 3]) @ lateral)  # the standing stance's half width
    assert moved == pytest.approx(-0.05 * P.step_duration - (0.5 * P.width - half_gap), abs=1e-6)


def test_commands_out_of_bounds_are_refused(feet):
    T_l, T_r = feet
    with pytest.raises(WalkingError, match="max_heading_per_step"):
        commanded(VelocityCommand(0.0, 0.1, 0.0, math.radians(40.0)), 4, left=T_l, right=T_r, params=P, max_step=0.21)
    with pytest.raises(WalkingError, match="a step"):
        commanded(VelocityCommand(0.0, 0.5), 4, left=T_l, right=T_r, params=P, max_step=0.21)
    with pytest.raises(WalkingError, match="finite"):
        VelocityCommand(0.0, float("nan"))


def test_parse_command():
    c = parse_command("2.5:0.1:-0.02:10")
    assert (c.t, c.vx, c.vy) == (2.5, 0.1, -0.02) and c.wz == pytest.approx(math.radians(10.0))
    for bad in ("1:2:3", "a:b:c:d", "-1:0.1:0:0"):
        with pytest.raises(WalkingError):
            parse_command(bad)


def test_a_command_changed_mid_walk_on_the_kinematic_plant():
    robot, plant, ctrl = icub_on_kinematic_plant()
    slow = VelocityCommand(0.0, 0.1 / P.step_duration)
    plan = ctrl.walk(8, command=slow, max_step=0.21)
    t_change = plan.steps[2].t_start + 0.2  # the third swing in flight
    fast = VelocityCommand(t_change, 0.15 / P.step_duration)
    n = (len(plan) + 30) * ctrl.substeps
    changed = None
    for _ in range(n):
        m = plant.measure()
        if changed is None and m.t >= t_change and ctrl.last_tick is not None:
            changed = ctrl.command(fast, 0.21)
        plant.apply(ctrl.step(m))
        plant.step()
    assert changed is not None
    steps = ctrl.planner.footsteps()
    assert len(steps) == 8
    _same(steps[:3], plan.steps[:3])  # the swing in flight lands where it was going
    heading = np.array([steps[0].pose[0, 0], steps[0].pose[1, 0]])
    lengths = [(b.pose[:2, 3] - a.pose[:2, 3]) @ heading for a, b in zip(steps[2:-1], steps[3:-1])]
    np.testing.assert_allclose(lengths, 0.15, atol=1e-9)  # every later step at the new speed
    foot = robot.feet[0 if steps[-1].side == "l" else 1]
    np.testing.assert_allclose(robot.tree.fk(plant.truth().q, foot.sole)[:2, 3], steps[-1].pose[:2, 3], atol=1e-3)


@pytest.mark.parametrize(
    "extra, match",
    [
        (["--command", "0:0.1:0:0", "--step-length", "0.1"], "does not go with --step-length"),
        (["--command", "1.0:0.1:0:0"], "its time must be 0"),
        (["--command", "0:0.1:0"], "T:VX:VY:WZ"),
    ],
)
def test_the_cli_refuses_commands_that_cannot_start_a_walk(tmp_path, capsys, extra, match):
    from icubkin.cli.main import main

    assert main(["walk", *extra, "--out", str(tmp_path), "--no-render"]) != 0
    assert match in capsys.readouterr().err
