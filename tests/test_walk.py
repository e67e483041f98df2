"""The official iCub walking in MuJoCo (issue 13, sections 2-3): a 2-step walk that does not fall,
whose summary agrees with its own log, and ``icubkin walk`` writing its files."""

from __future__ import annotations

import importlib.util
import json
from dataclasses import replace

import numpy as np
import pytest

if importlib.util.find_spec("mujoco") is None:  # never importorskip: MuJoCo must be imported by icubkin,
    pytest.skip("MuJoCo is not installed", allow_module_level=True)  # after it has chosen the GL backend
pytest.importorskip("icub_models")

from icubkin.cli.main import main  # noqa: E402
from icubkin.sim import walk, walk_report  # noqa: E402
from icubkin.sim.balance import CONTACT_N  # noqa: E402
from icubkin.sim.balance_report import FALL_HEIGHT  # noqa: E402


@pytest.fixture(scope="module")
def two_steps(tmp_path_factory):
    """A 2-step straight walk through the CLI (no GIF): its summary and its log."""
    out = tmp_path_factory.mktemp("walk2")
    rc = main(["walk", "--steps", "2", "--out", str(out), "--no-render", "--json"])
    summary = json.loads((out / "summary.json").read_text())
    log = dict(np.load(out / "walk_log.npz"))
    return rc, out, summary, log


def test_the_cli_writes_its_files(two_steps):
    rc, out, s, _ = two_steps
    assert (out / "walk_log.npz").stat().st_size > 0
    assert (out / "walk.png").stat().st_size > 0
    assert not (out / "walk.gif").exists()  # --no-render
    assert rc == (0 if s["passed"] else 1)
    for key in (
        "steps_completed",
        "fell",
        "distance_m",
        "mean_speed_m_s",
        "min_zmp_margin_m",
        "com_tracking_rms_m",
        "max_foot_slip_m",
        "max_joint_speed_rad_s",
        "control_step_ms",
        "goals",
        "passed",
    ):
        assert key in s


def test_two_steps_do_not_fall(two_steps):
    _, _, s, log = two_steps
    assert s["fell"] is False
    assert s["steps_completed"] == 2
    assert s["other_contacts"] == []
    assert np.all(log["base_pose"][:, 2] > FALL_HEIGHT * float(log["base_height0"]))
    # the walk went forward (the robot faces -x): 2 closing steps of 0.1 m move the feet 0.1 m
    assert 0.05 < s["distance_m"] < 0.2
    assert s["max_foot_slip_m"] < 0.005


def test_the_summary_agrees_with_the_log(two_steps):
    _, _, s, log = two_steps
    t, base = log["t"], log["base_pose"]
    forward = np.array([-1.0, 0.0])  # the official iCub starts facing -x
    assert s["distance_m"] == pytest.approx(float((base[-1, :2] - base[0, :2]) @ forward), abs=1e-3)
    m = log["margin"]
    assert s["min_zmp_margin_m"] == pytest.approx(float(m[np.isfinite(m)].min()), abs=1e-12)
    assert s["max_joint_speed_rad_s"] == pytest.approx(float(np.abs(log["joint_speed"]).max()), abs=1e-12)
    contact = log["forces"][:, :, 2] > CONTACT_N
    assert contact.any(axis=1).all() or s["steps_without_support"] > 0
    assert s["mean_speed_m_s"] == pytest.approx(s["distance_m"] / (s["last_touch_down_s"] - s["first_lift_off_s"]))
    assert t[0] < s["first_lift_off_s"] < s["last_touch_down_s"] <= t[-1]
    # the measured contacts: each foot leaves the floor once during the walk, for about its planned swing
    for side in range(2):
        lifted = ~contact[:, side] & (t > 0.1)
        assert 0.3 < lifted.sum() * 1e-3 < 0.9
    plan_com = log["plan_com"][np.clip(np.rint(t / 0.01).astype(int), 0, len(log["plan_com"]) - 1)]
    inside = t <= log["plan_t"][-1]
    rms = np.sqrt(np.mean(np.sum((log["com"][inside] - plan_com[inside]) ** 2, axis=1)))
    assert s["com_tracking_rms_m"] == pytest.approx(float(rms), rel=1e-9)
    assert s["com_tracking_rms_m"] < 0.02


def test_no_feedback_switches_the_stabilizer_off():
    s = walk.WalkSettings()
    assert s.dcm_gain > 0.0
    off = s.without_feedback()
    assert off.dcm_gain == off.zmp_gain == off.com_fb_gain == 0.0
    assert replace(off, dcm_gain=s.dcm_gain) == replace(s, zmp_gain=0.0, com_fb_gain=0.0)
    assert walk_report.GOALS  # the goals the CLI's exit status reports


def test_the_walk_starts_at_its_width_or_says_why_not():
    """The robot widens its stance to the plan's width before the first step; a width the legs
    cannot stand at is refused with the reason, not walked from a wrong pose."""
    s = walk.WalkSettings(steps=2)
    sim = walk.walk_sim(s)
    ctrl = walk._Controller(sim, s)
    T_l, T_r = (ctrl.tree.fk(ctrl.q0, f) for f in ("l_sole", "r_sole"))
    assert abs(np.linalg.norm(T_l[:3, 3] - T_r[:3, 3]) - s.step_width) < 1e-4
    # flat, on the same floor, to the whole-body solver's success tolerance (0.1 mm, 1 mrad)
    assert abs(T_l[2, 3] - T_r[2, 3]) < 1e-4 and abs(T_l[2, 2] - 1.0) < 1e-6
    mid = 0.5 * (T_l[:2, 3] + T_r[:2, 3])
    assert np.linalg.norm(ctrl.tree.com(ctrl.q0)[:2] - mid) < 2e-3
    from icubkin.walking import WalkingError

    with pytest.raises(WalkingError, match="cannot stand with the soles"):
        walk.run_walk(replace(s, width=0.6), sim=sim)
