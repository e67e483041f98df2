"""Step adjustment in the loop, without MuJoCo: the swing in progress re-targeted in flight.

A DCM on the plan, or within the ankles' room of it, changes nothing; a DCM pushed towards the
swing side moves the swing's landing that way and the walk's later footsteps with it, the swing
foot's path staying continuous in position and velocity and landing at rest where the new plan
says; the new plan's DCM starts on the pushed robot's; a DCM pushed past what any footstep can
catch is refused with the reason and the plan kept. The controller does the same on the kinematic
plant when its state estimate says it was pushed.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from kinematic_walk import icub_on_kinematic_plant

pytest.importorskip("icub_models")

from icubkin import walking  # noqa: E402
from icubkin.robots.icub.humanoid import icub_humanoid  # noqa: E402
from icubkin.robots.icub.walking import ICUB_WALKING  # noqa: E402
from icubkin.walking import DcmPlanner, FootstepAdjuster, SwingResume, WalkingError  # noqa: E402
from icubkin.walking.swing import lift_profile, resumed_swing_poses, swing_poses  # noqa: E402

SETTINGS = ICUB_WALKING.adjust


@pytest.fixture(scope="module")
def planned():
    robot = icub_humanoid()
    q = robot.standing_q
    T_l, T_r = (robot.tree.fk(q, f.sole) for f in robot.feet)
    p = ICUB_WALKING.params
    planner = DcmPlanner(p, walking.soles_of(robot), 0.01)
    plan = planner.plan_walk(walking.straight(6, left=T_l, right=T_r, params=p), robot.tree.com(q))
    return robot, planner, plan


def _fresh(planner, plan):
    p = DcmPlanner(planner.params, planner.soles, planner.dt)
    p.plan, p.plans = plan, [plan]
    return p


def _swing(plan, fraction=0.2):
    """(step, sample) ``fraction`` into the plan's second swing."""
    step = plan.steps[1]
    return step, plan.index(step.t_start + fraction * step.duration)


def _lateral(plan, step) -> np.ndarray:
    """(2,) the unit vector towards the swing foot's side, world frame."""
    other = plan.sole("r" if step.side == "l" else "l")[0]
    y = other[:2, 1]  # the stance sole's y axis: the robot's left
    return y if step.side == "l" else -y


def test_a_dcm_on_the_plan_or_within_the_ankles_room_moves_nothing(planned):
    _, planner, plan = planned
    step, k = _swing(plan)
    adjuster = FootstepAdjuster(SETTINGS)
    p = _fresh(planner, plan)
    for error in (np.zeros(2), 0.9 * SETTINGS.ankle_room * _lateral(plan, step)):
        assert adjuster.adjust(p, plan.t[k], plan.com[k], plan.com_vel[k], error) is None
    assert p.plan is plan and adjuster.history == []


def test_a_push_towards_the_swing_side_moves_the_landing_and_the_later_steps(planned):
    _, planner, plan = planned
    step, k = _swing(plan)
    side = _lateral(plan, step)
    push = 0.03 * side  # a DCM 30 mm to the swing's side: 0.13 m/s on omega 4.2/s, 4.2 N s on the iCub
    omega = plan.omega
    adjuster = FootstepAdjuster(SETTINGS)
    p = _fresh(planner, plan)
    new = adjuster.adjust(p, plan.t[k], plan.com[k], plan.com_vel[k] + np.r_[omega * push, 0.0], push)
    assert new is not None and p.plan is new and adjuster.history[-1].applied
    moved = new.steps[0]
    shift = moved.pose[:2, 3] - step.pose[:2, 3]
    assert shift @ side > 0.02  # the landing goes out by centimetres
    for old, later in zip(plan.steps[2:], new.steps[1:]):  # the walk after it moves with it
        np.testing.assert_allclose(later.pose[:2, 3] - old.pose[:2, 3], shift, atol=1e-12)
        assert later.t_start - old.t_start == pytest.approx(moved.t_end - step.t_end)
    # the new plan's DCM starts on the pushed robot's
    np.testing.assert_allclose(new.dcm[0], plan.dcm[k] + push, atol=1e-9)
    # the swing foot's path: continuous in position and velocity at the re-target, at rest on landing
    sole_old, sole_new = plan.sole(step.side), new.sole(step.side)
    np.testing.assert_allclose(sole_new[0], sole_old[k], atol=1e-12)
    v_old = (sole_old[k + 1, :3, 3] - sole_old[k - 1, :3, 3]) / (2 * plan.dt)
    v_new = (sole_new[1, :3, 3] - sole_old[k - 1, :3, 3]) / (2 * plan.dt)
    assert np.linalg.norm(v_new - v_old) < 0.02  # m/s: a new direction, no jump
    land = new.index(moved.t_end)
    np.testing.assert_allclose(sole_new[land], moved.pose, atol=1e-9)
    np.testing.assert_allclose(sole_new[land - 1, :3, 3], moved.pose[:3, 3], atol=2e-4)  # arriving at rest
    assert new.min_margin >= SETTINGS.replan_margin - 1e-9


def test_the_feet_never_cross_and_a_hopeless_push_is_refused(planned):
    _, planner, plan = planned
    step, k = _swing(plan)
    adjuster = FootstepAdjuster(SETTINGS)
    towards_stance = -0.04 * _lateral(plan, step)
    p = _fresh(planner, plan)
    new = adjuster.adjust(
        p, plan.t[k], plan.com[k], plan.com_vel[k] + np.r_[plan.omega * towards_stance, 0], towards_stance
    )
    other = plan.sole("r" if step.side == "l" else "l")[k]
    target = (new.steps[0] if new is not None else step).pose
    width = (target[:2, 3] - other[:2, 3]) @ _lateral(plan, step)
    assert width >= SETTINGS.bounds.width[0] - 0.011  # ZMP points 5 mm outward each side of the sole frames
    hopeless = 0.5 * _lateral(plan, step)  # 0.5 m of DCM: 2 m/s
    q = _fresh(planner, plan)
    before = len(adjuster.history)
    assert (
        adjuster.adjust(q, plan.t[k], plan.com[k], plan.com_vel[k] + np.r_[plan.omega * hopeless, 0], hopeless) is None
    )
    assert q.plan is plan
    assert len(adjuster.history) == before + 1 and not adjuster.history[-1].applied
    assert "ZMP" in adjuster.history[-1].reason


def test_no_change_in_the_last_moments_of_a_swing(planned):
    _, planner, plan = planned
    step = plan.steps[1]
    k = plan.index(step.t_end - 0.5 * SETTINGS.freeze)
    push = 0.05 * _lateral(plan, step)
    p = _fresh(planner, plan)
    assert FootstepAdjuster(SETTINGS).adjust(p, plan.t[k], plan.com[k], plan.com_vel[k], push) is None


def test_a_resumed_swing_is_the_swing_when_nothing_changes(planned):
    """Resumed from its own state with its own landing, the swing follows a new path (a quintic, not
    the minimum-jerk line) but starts where the foot is, ends where it lands, and keeps its height."""
    _, _, plan = planned
    step, k = _swing(plan, 0.3)
    T0 = plan.sole(step.side)[plan.index(step.t_start)]
    poses = plan.sole(step.side)
    v = (poses[k + 1, :3, 3] - poses[k - 1, :3, 3]) / (2 * plan.dt)
    phase = (plan.t[k] - step.t_start) / step.duration
    floor = poses[k, 2, 3] - plan.params.step_height * float(lift_profile(phase, plan.params.apex_time))
    resume = SwingResume(plan.t[k], poses[k], v, 0.0, phase, floor)
    t = plan.t[k : plan.index(step.t_end) + 1]
    new = resumed_swing_poses(resume, step.pose, t, step.t_end, plan.params.step_height, plan.params.apex_time)
    old = swing_poses(T0, step.pose, (t - step.t_start) / step.duration, plan.params.step_height, plan.params.apex_time)
    np.testing.assert_allclose(new[0], poses[k], atol=1e-12)
    np.testing.assert_allclose(new[-1], step.pose, atol=1e-12)
    np.testing.assert_allclose(new[:, 2, 3], old[:, 2, 3], atol=1e-5)  # the same lift profile
    assert np.abs(new[:, :2, 3] - old[:, :2, 3]).max() < 0.01


def test_a_swing_resumes_within_its_swing_only(planned):
    _, _, plan = planned
    step = plan.steps[1]
    r = SwingResume(step.t_end + 0.1, step.pose, np.zeros(3), 0.0, 0.5, 0.0)
    with pytest.raises(WalkingError, match="resumes within its swing"):
        walking.Footstep(step.side, step.pose, step.t_start, step.t_end, r)
    with pytest.raises(WalkingError, match="phase"):
        SwingResume(step.t_start, step.pose, np.zeros(3), 0.0, 1.0, 0.0)


def test_the_controller_steps_aside_on_the_kinematic_plant_when_its_estimate_says_pushed():
    """Without MuJoCo: the kinematic plant walks the reference; at one tick of a swing the state
    estimate says the robot moves sideways (a push's effect on the measured DCM), and the controller
    moves the swing's landing once, keeps the swing foot continuous and lands it there."""
    robot, plant, ctrl = icub_on_kinematic_plant()
    plan = ctrl.walk(4)
    step = plan.steps[1]
    t_push = step.t_start + 0.1
    side = _lateral(plan, step)
    state = ctrl.estimator.state

    def pushed(now=None):
        """The estimate: the robot's until the push; then 0.12 m/s sideways (28 mm of DCM, 4 N s);
        after it, the robot on whatever plan the controller has (it follows the re-plan)."""
        s = state(now)
        if s.t < t_push - 0.5 * ctrl.dt:
            return s
        if s.t < t_push + 0.5 * ctrl.dt:
            return replace(s, com_vel=s.com_vel + np.r_[0.12 * side, 0.0])
        k = ctrl.plan.index(s.t)
        return replace(s, com=ctrl.plan.com[k].copy(), com_vel=ctrl.plan.com_vel[k].copy())

    ctrl.estimator.state = pushed
    swing_z = []
    n = (len(plan) + 20) * ctrl.substeps
    for _ in range(n):
        m = plant.measure()
        plant.apply(ctrl.step(m))
        plant.step()
        if ctrl.ticked and ctrl.last_tick is not None:
            swing_z.append(ctrl.plan.sole(step.side)[ctrl.plan.index(m.t)][:3, 3].copy())
    applied = [a for a in ctrl.adjuster.history if a.applied]
    assert len(applied) == 1 and applied[0].side == step.side
    assert applied[0].shift @ side > 0.02
    steps = ctrl.planner.footsteps()
    assert len(steps) == 4
    moved = steps[1].pose[:2, 3] - step.pose[:2, 3]
    assert moved @ side > 0.02  # the walk's record holds the footstep as it landed
    path = np.array(swing_z)
    assert np.abs(np.diff(path, axis=0)).max() < 0.02  # 10 ms apart: no jump of the swing foot's reference
    foot = robot.feet[0 if step.side == "l" else 1]
    landed = robot.tree.fk(plant.truth().q, foot.sole)[:2, 3]
    final = [s for s in steps if s.side == step.side][-1].pose[:2, 3]
    assert np.linalg.norm(landed - final) < 1e-3
