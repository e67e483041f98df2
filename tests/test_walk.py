"""``icubkin walk``: the official iCub walking in MuJoCo, judged from the simulator's truth.

A 2-step walk through the command line must meet every goal (exit code 0), and its summary must
agree with its own log, recomputed here by other formulas (the support polygons from the logged
sole poses and forces, the heading from the logged plan). The log must hold one instant per row.
The README's headline walks (10 steps, the 90 deg turn, the stabilizer off) run too.
"""

from __future__ import annotations

import importlib.util
import json
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial import ConvexHull

if importlib.util.find_spec("mujoco") is None:  # never importorskip: MuJoCo must be imported by icubkin,
    pytest.skip("MuJoCo is not installed", allow_module_level=True)  # after it has chosen the GL backend
pytest.importorskip("icub_models")

from fake_logs import made_up_truth  # noqa: E402
from skip_policy import require_distribution  # noqa: E402

from icubkin.cli.main import main  # noqa: E402
from icubkin.experiments import walk_summary  # noqa: E402
from icubkin.experiments.loop import LoopLog  # noqa: E402
from icubkin.experiments.walk import WalkExperiment, WalkRun, WalkSettings  # noqa: E402
from icubkin.robots.icub.humanoid import icub_humanoid  # noqa: E402
from icubkin.sim.truth import CONTACT_N  # noqa: E402
from icubkin.walking import WalkingError  # noqa: E402


@pytest.fixture(scope="module")
def two_steps(tmp_path_factory):
    """A 2-step straight walk through the CLI (no GIF): its exit code, folder, summary and log."""
    out = tmp_path_factory.mktemp("walk2")
    rc = main(["walk", "--steps", "2", "--out", str(out), "--no-render", "--json"])
    summary = json.loads((out / "summary.json").read_text())
    log = dict(np.load(out / "walk_log.npz"))
    return rc, out, summary, log


def test_the_cli_writes_its_files_and_meets_every_goal(two_steps):
    rc, out, s, _ = two_steps
    assert (out / "walk_log.npz").stat().st_size > 0
    assert (out / "walk.png").stat().st_size > 0
    assert not (out / "walk.gif").exists()  # --no-render
    failed = {k: g for k, g in s["goals"].items() if not g["passed"]}
    assert failed == {} and s["passed"] is True and rc == 0
    # a 2-step walk is judged on its steps, falls, margin and slip; the speed goal needs 10 steps
    assert set(s["goals"]) == {"fell", "steps_completed", "min_zmp_margin_m", "max_foot_slip_m"}
    assert s["estimator"].startswith("leg odometry") and s["robot"] == "icub"  # the measurement alone


def test_two_steps_do_not_fall(two_steps):
    _, _, s, log = two_steps
    assert s["fell"] is False and s["steps_completed"] == 2 and s["other_contacts"] == []
    assert np.all(log["base_pose"][:, 2] > 0.6 * float(log["base_height0"]))
    # 2 closing steps of 0.1 m move the feet 0.1 m: the base travels about that, forward (-x)
    assert 0.05 < s["distance_m"] < 0.2
    assert s["max_foot_slip_m"] < 0.005


def _heading(log) -> np.ndarray:
    yaws = [math.atan2(T[1, 0], T[0, 0]) for T in (log["plan_left"][0], log["plan_right"][0])]
    h = np.array([sum(math.cos(y) for y in yaws), sum(math.sin(y) for y in yaws)])
    return h / np.linalg.norm(h)


def _margin(point, corners) -> float:
    """Signed distance of ``point`` (2,) to the hull of ``corners`` (k, 2): Qhull's facets, not the project's."""
    hull = ConvexHull(corners)
    d = -(hull.equations[:, :2] @ point + hull.equations[:, 2])  # > 0 inside each facet
    if np.all(d >= 0):
        return float(d.min())
    V = corners[hull.vertices]
    edges = [(V[i], V[(i + 1) % len(V)]) for i in range(len(V))]
    dist = [
        np.linalg.norm(point - (a + np.clip((point - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1) * (b - a)))
        for a, b in edges
    ]
    return -float(min(dist))


def test_the_summary_agrees_with_the_log(two_steps):
    """Every headline number recomputed from the log by other formulas."""
    _, _, s, log = two_steps
    t, base = log["t"], log["base_pose"]
    assert s["distance_m"] == pytest.approx(float((base[-1, :2] - base[0, :2]) @ _heading(log)), abs=1e-12)
    # the ZMP margin: the support polygon rebuilt from the logged sole poses, sizes and forces
    size = icub_humanoid().feet[0].size
    # the boxes' eight corners: the polygon is the hull of the boxes in contact, projected on the floor
    half = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * size / 2
    contact = log["forces"][:, :, 2] > CONTACT_N
    rows = np.flatnonzero(contact.any(axis=1))[::7]  # every 7th supported row (the summary saw them all)
    margins = []
    for r in rows:
        pts = np.concatenate(
            [
                (half @ log["sole_pose"][r, k, :3, :3].T + log["sole_pose"][r, k, :3, 3])[:, :2]
                for k in range(2)
                if contact[r, k]
            ]
        )
        margins.append(_margin(log["zmp"][r], pts))
    np.testing.assert_allclose(margins, log["margin"][rows], atol=1e-9)
    assert s["min_zmp_margin_m"] <= min(margins) + 1e-12
    assert s["min_zmp_margin_m"] == pytest.approx(
        float(np.nanmin(np.where(np.isfinite(log["margin"]), log["margin"], np.nan)))
    )
    assert s["max_joint_speed_rad_s"] == pytest.approx(float(np.abs(log["joint_speed"]).max()), abs=1e-12)
    # the contact events, from the forces
    changes = [
        (t[i], k, contact[i, k])
        for k in range(2)
        for i in np.flatnonzero(contact[1:, k] != contact[:-1, k]) + 1
        if t[i] > 0.1
    ]
    lift = min(x for x, _, on in changes if not on)
    land = max(x for x, _, on in changes if on)
    assert (s["first_lift_off_s"], s["last_touch_down_s"]) == (lift, land)
    # and against the plan's own contact timeline, an independent clock: measured 2026-12-22, the
    # foot unloads below 10 N 59 ms before the planned lift-off and loads 130 ms after the planned
    # touch-down (the last swing lands late on the position-controlled leg)
    pc, pt = log["plan_contact"], log["plan_t"]
    planned = [(pt[i], pc[i, k]) for k in range(2) for i in np.flatnonzero(pc[1:, k] != pc[:-1, k]) + 1]
    planned_lift = min(x for x, on in planned if not on)
    planned_land = max(x for x, on in planned if on)
    assert planned_lift - 0.1 < lift < planned_lift + 0.02
    assert planned_land < land < planned_land + 0.2
    assert s["mean_speed_m_s"] == pytest.approx(s["distance_m"] / (land - lift))
    for side in range(2):  # each foot leaves the floor once, for about its planned swing (0.6 s)
        lifted = ~contact[:, side] & (t > 0.1)
        assert 0.3 < lifted.sum() * 1e-3 < 0.9
    plan_com = log["plan_com"][np.clip(np.rint(t / 0.01).astype(int), 0, len(log["plan_com"]) - 1)]
    inside = t <= log["plan_t"][-1]
    rms = np.sqrt(np.mean(np.sum((log["com"][inside] - plan_com[inside]) ** 2, axis=1)))
    assert s["com_tracking_rms_m"] == pytest.approx(float(rms), rel=1e-9)
    assert rms < 3e-3  # measured 1.05 mm: the CoM follows the plan, not merely the summary the log
    assert s["com_tracking_rms_m"] < 0.02


def test_the_log_holds_one_instant_per_row(two_steps):
    """The CoM and the sole boxes of a row are those of the row's q (the description's own kinematics)."""
    _, _, _, log = two_steps
    robot = icub_humanoid()
    tree = robot.tree
    for r in np.linspace(0, len(log["t"]) - 1, 25).astype(int):
        q = log["q"][r]
        np.testing.assert_allclose(tree.com(q), log["com"][r], atol=1e-9)
        for k, foot in enumerate(robot.feet):
            np.testing.assert_allclose(tree.fk(q, foot.sole) @ foot.box_pose, log["sole_pose"][r, k], atol=1e-9)


def _fake_run(q, forces, sole_pose, other_t=None, others=()) -> WalkRun:
    """A walk log made up around a real 1-step plan (for the summary's rules)."""
    exp = WalkExperiment(WalkSettings(steps=1))
    robot = exp.profile.humanoid()
    from icubkin.walking import WalkingController

    ctrl = WalkingController(robot, exp.controller_settings(), 0.001)
    ctrl.reset(_standing_measurement(robot), robot.standing_q)
    plan = ctrl.walk(1)
    truth = made_up_truth(q, forces, sole_pose, others, other_t)
    return WalkRun(
        exp.settings,
        ctrl.s,
        robot,
        plan,
        0.0,
        robot.actuated,
        np.ones(32),
        LoopLog(truth, [], np.ones(1)),
        float(robot.standing_q[2]),
    )


def _standing_measurement(robot):
    from icubkin.sim import KinematicPlant

    plant = KinematicPlant(robot, privileged=True)
    plant.reset(robot.standing_q)
    return plant.measure()


def test_the_fall_and_landing_rules_fire_on_made_up_logs():
    """A foot that never lifts completes no step; a body on the floor or a sunk base is a fall."""
    robot = icub_humanoid()
    S = 3000
    q = np.repeat(robot.standing_q[None], S, axis=0)
    forces = np.zeros((S, 2, 3))
    forces[:, :, 2] = 160.0  # both soles loaded throughout: the swing foot never left the floor
    poses = np.repeat(np.array([robot.tree.fk(robot.standing_q, f.sole) @ f.box_pose for f in robot.feet])[None], S, 0)
    s = walk_summary.summary(_fake_run(q, forces, poses))
    assert s["steps_completed"] == 0 and s["fell"] is False and not s["goals"]["steps_completed"]["passed"]
    s = walk_summary.summary(_fake_run(q, forces, poses, other_t=1.2, others=["r_hand"]))
    assert s["fell"] is True and s["fall_time_s"] == pytest.approx(1.2) and not s["passed"]
    sunk = q.copy()
    sunk[2000:, 2] *= 0.5
    s = walk_summary.summary(_fake_run(sunk, forces, poses))
    assert s["fell"] is True and s["fall_time_s"] == pytest.approx(2.0)
    slid = poses.copy()
    slid[:, 0, 0, 3] += np.linspace(0.0, 0.008, S)  # the left sole slides 8 mm while it stands
    s = walk_summary.summary(_fake_run(q, forces, slid))
    assert s["max_foot_slip_m"] == pytest.approx(0.008, abs=1e-9) and not s["goals"]["max_foot_slip_m"]["passed"]


def test_the_walk_starts_at_its_width_or_says_why_not():
    """The robot widens its stance to the plan's width before the first step; a width the legs
    cannot stand at is refused with the reason, not walked from a wrong pose."""
    exp = WalkExperiment(WalkSettings(steps=2))
    from icubkin.walking import WalkingController

    robot = exp.profile.humanoid()
    ctrl = WalkingController(robot, exp.controller_settings(), 0.001)
    q0 = ctrl.initial_posture()
    T_l, T_r = (robot.tree.fk(q0, f.sole) for f in robot.feet)
    assert abs(np.linalg.norm(T_l[:3, 3] - T_r[:3, 3]) - 0.16) < 1e-4
    assert abs(T_l[2, 3] - T_r[2, 3]) < 1e-4 and abs(T_l[2, 2] - 1.0) < 1e-6
    assert np.linalg.norm(robot.tree.com(q0)[:2] - 0.5 * (T_l[:2, 3] + T_r[:2, 3])) < 2e-3
    wide = replace(exp.controller_settings(), params=replace(exp.controller_settings().params, width=0.6))
    with pytest.raises(WalkingError, match="cannot stand with the soles"):
        WalkingController(robot, wide, 0.001).initial_posture()


@pytest.mark.slow
def test_the_ten_step_walk_of_the_readme():
    """10 steps of 0.1 m and 0.9 s on leg odometry with the ankles' damping: every goal met, the
    numbers the README quotes (to its digits); no footstep needed moving."""
    exp = WalkExperiment(WalkSettings(steps=10))
    s = exp.summary(exp.run())
    assert s["passed"] and s["steps_completed"] == 10 and not s["fell"]
    assert s["mean_speed_m_s"] == pytest.approx(0.105, abs=5e-4)
    assert s["min_zmp_margin_m"] == pytest.approx(0.0156, abs=5e-5)
    assert s["distance_m"] == pytest.approx(0.931, abs=5e-4)
    assert s["max_foot_slip_m"] == pytest.approx(0.00066, abs=5e-6)
    assert s["com_tracking_rms_m"] == pytest.approx(0.00168, abs=5e-6)
    assert s["step_adjustments"] == []


@pytest.mark.slow
def test_a_ninety_degree_turn_on_the_spot():
    exp = WalkExperiment(WalkSettings(steps=8, turn_deg=90.0, step_length=0.0))
    s = exp.summary(exp.run())
    assert s["passed"] and s["steps_completed"] == 8
    assert s["turned_deg"] == pytest.approx(90.0, abs=2.0)
    assert "mean_speed_m_s" not in s["goals"]  # not a straight walk


@pytest.mark.slow
def test_without_the_stabilizer_the_walk_falls(tmp_path):
    """--no-feedback: the README says the straight walk falls after 2 steps; the CLI says so and exits 1."""
    rc = main(["walk", "--steps", "10", "--no-feedback", "--out", str(tmp_path), "--no-render", "--json"])
    s = json.loads((tmp_path / "summary.json").read_text())
    assert rc == 1 and s["fell"] is True and s["feedback"]["dcm_gain"] == 0.0
    assert s["steps_completed"] < 10 and not s["goals"]["fell"]["passed"]
    assert s["other_contacts"] or s["fall_time_s"] is not None


@pytest.mark.slow
def test_talos_walks_four_steps_with_the_same_controller(tmp_path):
    """TALOS (example-robot-data) walks 4 steps with the iCub's controllers, its own description and gains."""
    require_distribution("example-robot-data", "TALOS's URDF")
    code = main(["walk", "--robot", "talos", "--steps", "4", "--out", str(tmp_path), "--no-render", "--json"])
    s = json.loads((tmp_path / "summary.json").read_text())
    assert code == 0 and s["passed"] and s["model"] == "talos"
    assert s["steps_completed"] == 4 and s["fell"] is False and s["min_zmp_margin_m"] >= 0.010


@pytest.mark.slow
def test_a_sideways_push_is_survived_with_a_wider_step(tmp_path):
    """5 N s (100 N for 0.05 s) to the robot's left 0.09 s into a left swing: the step adjustment lands
    the left foot more than 0.1 m further out, and the robot walks on (issue 21: a push survived)."""
    rc = main(["walk", "--steps", "6", "--push", "2.7:100:0.05:90", "--out", str(tmp_path), "--no-render", "--json"])
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["disturbances"]["pushes"][0]["survived"] is True and not s["fell"] and s["steps_completed"] == 6
    moved = [a for a in s["step_adjustments"] if a["applied"]]
    assert moved and moved[0]["side"] == "l"
    left = np.array([0.0, -1.0])  # the iCub faces -x: its left is -y
    assert np.dot(moved[0]["shift_m"], left) > 0.1
    log = np.load(tmp_path / "walk_log.npz")
    third = log["steps_pose"][2][:2, 3] - log["planned_steps_pose"][2][:2, 3]
    assert third @ left > 0.1  # the log keeps the footstep as walked beside the plan's
    assert rc == (0 if s["passed"] else 1)


@pytest.mark.slow
def test_a_velocity_command_changed_while_walking_is_tracked(tmp_path):
    """0.1 m a step, then 0.135 m from 2.5 s: every step from the second after the change within
    0.03 m/s of the command (issue 21's goal), no fall."""
    args = ["walk", "--steps", "7", "--command", "0:0.111:0:0", "--command", "2.5:0.15:0:0"]
    main([*args, "--out", str(tmp_path), "--no-render", "--json"])
    s = json.loads((tmp_path / "summary.json").read_text())
    t = s["command_tracking"]
    assert not s["fell"] and s["steps_completed"] == 7
    assert t["changes"][0]["applied"] and t["command_speed_error_m_s"] <= 0.03
    assert s["goals"]["command_speed_error_m_s"]["passed"]
    fast = [r for r in t["steps"] if r["vx_cmd"] == 0.15]
    assert len(fast) >= 3 and abs(fast[-1]["vx"] - 0.15) < 0.03
