"""The official iCub free-standing in MuJoCo, and the balance run (issue 12, section 5).

The model checks compare MuJoCo's compile of the official URDF with icubkin's own reading of it
(poses, CoM, mass); the run checks replay the CI setting of ``icubkin balance`` once and test its
goals and that its numbers agree with its own log.
"""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest

if importlib.util.find_spec("mujoco") is None:  # never importorskip: MuJoCo must be imported by icubkin,
    pytest.skip("MuJoCo is not installed", allow_module_level=True)  # after it has chosen the GL backend
pytest.importorskip("icub_models")

from icubkin.cli.main import main  # noqa: E402
from icubkin.sim import balance, balance_report  # noqa: E402
from icubkin.sim.official_sim import SOLE_GEOMS, OfficialSim, ServoSettings  # noqa: E402


@pytest.fixture(scope="module")
def sim():
    return OfficialSim()


def test_mujoco_model_is_the_official_one(sim):
    """Mass, CoM and body poses equal icubkin's reading of the same URDF, at random joint values."""
    tree = sim.tree
    assert float(sim.model.body_mass.sum()) == pytest.approx(tree.mass, abs=1e-9)
    assert tree.mass == pytest.approx(33.06, abs=0.01)
    rng = np.random.default_rng(3)
    lo, hi = tree.clip(np.full(tree.nq, -1e9)), tree.clip(np.full(tree.nq, 1e9))
    for _ in range(5):
        q = rng.uniform(np.maximum(lo, -2), np.minimum(hi, 2))
        q[:6] = rng.uniform(-0.5, 0.5, 6)
        sim.set_q(q)
        np.testing.assert_allclose(sim.com(), tree.com(q), atol=1e-12)
        for body in ("r_hand", "l_ankle_2", "head", "chest"):
            T = tree.fk(q, body)
            np.testing.assert_allclose(sim.data.body(body).xpos, T[:3, 3], atol=1e-12)
            np.testing.assert_allclose(sim.data.body(body).xmat.reshape(3, 3), T[:3, :3], atol=1e-12)
        np.testing.assert_allclose(sim.q(), q, atol=1e-12)


def test_nothing_holds_the_base(sim):
    """No weld or equality, one free joint on root_link, every actuator on a hinge joint, no applied force."""
    m, mj = sim.model, sim.mujoco
    assert m.neq == 0
    free = [j for j in range(m.njnt) if m.jnt_type[j] == mj.mjtJoint.mjJNT_FREE]
    assert len(free) == 1 and m.body(m.jnt_bodyid[free[0]]).name == "root_link"
    assert m.nu == 32
    for a in range(m.nu):
        assert m.actuator_trntype[a] == mj.mjtTrn.mjTRN_JOINT
        assert m.jnt_type[m.actuator_trnid[a, 0]] == mj.mjtJoint.mjJNT_HINGE
    assert not np.any(sim.data.xfrc_applied) and not np.any(sim.data.qfrc_applied)


def test_torque_limits_come_from_the_urdf(sim):
    caps = ServoSettings().torque_caps
    for name, limit in zip(sim.actuated, sim.torque_limits):
        if name.endswith("hip_pitch"):
            assert limit == 55.5
        elif any(k in name for k in ("hip", "knee", "ankle")):
            assert limit == 37.0
        else:  # the URDF's placeholder 50000: our stated caps
            assert limit == caps[ServoSettings.group(name)]


def test_only_the_soles_touch_a_floor_when_standing(sim):
    """At the standing pose on the floor, the contacts are the two sole boxes' corners, none else."""
    ctrl_q = balance.standing_q(sim.tree)
    ctrl_q[2] += balance.SOLE_CLEARANCE
    sim.set_q(ctrl_q)
    sim.step(200)
    contacts, others = sim.contacts()
    assert others == []
    for side in SOLE_GEOMS:
        pts, forces = contacts[side]
        assert len(pts) >= 3
        assert forces[:, 2].sum() > 0.3 * 9.81 * sim.tree.mass / 2


@pytest.fixture(scope="module")
def ci_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("balance")
    code = main(["balance", "--out", str(out), "--short", "--no-render", "--json"])
    return code, out, json.loads((out / "summary.json").read_text()), np.load(out / "balance_log.npz")


def test_the_ci_run_meets_every_goal(ci_run):
    code, _, s, _ = ci_run
    failed = {k: g for k, g in s["goals"].items() if not g["passed"]}
    assert failed == {} and s["passed"] and code == 0
    assert s["fell"] is False and s["other_contacts"] == []
    assert s["min_zmp_margin_m"] >= 0.010
    assert s["single_support_s"] >= 2.0
    assert s["max_foot_slip_m"] <= 0.002
    assert s["constraint_violations"] == 0
    assert s["reach_m"] > 0.25  # the hands got well ahead of the shoulders


def test_the_summary_agrees_with_the_log(ci_run):
    """The summary's numbers recomputed from the 100 Hz log, by other formulas."""
    _, _, s, log = ci_run
    t, f = log["t"], log["forces"]
    assert len(t) > 1000 and log["q"].shape == (len(t), 38) and log["base_pose"].shape == (len(t), 6)
    one_foot = ((f[:, 0, 2] > 10.0) != (f[:, 1, 2] > 10.0)).sum() * (t[1] - t[0])
    assert one_foot == pytest.approx(s["single_support_s"], abs=0.05)
    assert log["margin"].min() >= s["min_zmp_margin_m"] - 1e-12  # the summary saw every step
    assert np.abs(log["joint_speed"]).max() <= s["max_joint_speed_rad_s"] + 1e-12
    assert log["q"][:, 2].min() > 0.6 * s["standing_base_height_m"]
    # on one foot, the ZMP is inside that foot: within its box around the left sole centre
    single = (f[:, 1, 2] < 10.0) & (f[:, 0, 2] > 10.0)
    d = log["zmp"][single] - log["sole_pos"][single, 0, :2]
    assert np.all(np.abs(d[:, 0]) <= 0.08 - 0.01) and np.all(np.abs(d[:, 1]) <= 0.036 - 0.01)


def test_at_rest_the_zmp_is_under_the_com(ci_run):
    """Statics: once settled, the contact forces' centre of pressure is the CoM's ground projection."""
    _, _, _, log = ci_run
    last = slice(-10, None)  # the last 0.1 s of the 1 s settle
    np.testing.assert_allclose(log["zmp"][last], log["com"][last, :2], atol=2e-3)
    total = log["forces"][last].sum(axis=1)[:, 2]
    np.testing.assert_allclose(total, 33.06 * 9.81, rtol=0.01)


def test_fall_and_slip_detection_on_made_up_logs():
    """The summary's fall and slip rules on a log where the robot sinks and a foot slides 3 mm."""
    S = 100
    phases = [balance.Phase("x", 0.1)]
    sole = np.zeros((S, 2, 3))
    sole[:, 0, 0] = np.linspace(0.0, 0.003, S)
    forces = np.zeros((S, 2, 3))
    forces[:, :, 2] = 150.0
    q = np.zeros((S, 38))
    q[:, 2] = np.linspace(0.6, 0.3, S)
    run = balance.BalanceRun(
        settings=balance.BalanceSettings(),
        phases=phases,
        actuated=("j",) * 32,
        torque_limits=np.ones(32),
        t=np.arange(S) * 1e-3,
        q=q,
        com=np.zeros((S, 3)),
        zmp=np.zeros((S, 2)),
        forces=forces,
        sole_pos=sole,
        polygon_margin=np.full(S, 0.05),
        joint_speed=np.zeros((S, 32)),
        torque=np.zeros((S, 32)),
        phase=np.zeros(S, int),
        tick_t=np.array([0.0]),
        q_ref=np.zeros((1, 38)),
        com_ref=np.zeros((1, 3)),
        com_plan=np.zeros((1, 3)),
        violation=np.zeros(1),
        qp_ok=np.ones(1, bool),
        hand_reach=0.0,
        base_height0=0.6,
    )
    s = balance_report.summary(run)
    assert s["fell"] is True and s["max_foot_slip_m"] == pytest.approx(0.003)
    assert not s["goals"]["fell"]["passed"] and not s["goals"]["max_foot_slip_m"]["passed"] and not s["passed"]
    assert s["single_support_s"] == 0.0
