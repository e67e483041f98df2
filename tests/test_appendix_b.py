"""The claims of docs/appendix_b.md and docs/frames.md, checked against the model and the tables.

The generated tables of both docs must equal what docs/tools/appendix_b_table.py renders now; the
prose's claims (which rows agree, by how much, which typos exist, what the model does about them)
are checked here on their own, mostly without the generator's code. Tests that read the seed's text
(to check the transcription in tables.py) skip when the seed is not at hand; set ICUBKIN_SEED_TEXT to
its path to run them anywhere.
"""

from __future__ import annotations

import importlib.util
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

import icubkin
from icubkin import spatial
from icubkin.robots.icub import FRAME_ROTATIONS, IcubFrame, tables

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
W = np.array([[-1.0, 0, 0], [0, 0, 1], [0, 1, 0]])
C = np.array([[0.0, 1, 0], [-1, 0, 0], [0, 0, 1]])
MIRROR = np.diag([-1.0, 1.0, 1.0])  # x -> -x: left <-> right in the seed frame
SEED_NAME = "000_420ea02ea2490723.txt"

ARM = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup", "wrist_pitch", "wrist_yaw")
LEG = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")

AGREE_1MM = ["torso_pitch", "torso_roll", "torso_yaw"] + [
    f"{s}_{j}"
    for s in "rl"
    for j in ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "hip_pitch", "hip_roll", "hip_yaw")
]
WRISTS = [f"{s}_{j}" for s in "rl" for j in ("wrist_prosup", "wrist_pitch", "wrist_yaw")]
KNEES = ["r_knee", "l_knee"]
ANKLES = [f"{s}_ankle_{j}" for s in "rl" for j in ("pitch", "roll")]


def _load_generator():
    path = DOCS / "tools" / "appendix_b_table.py"
    spec = importlib.util.spec_from_file_location("appendix_b_table", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


gen = _load_generator()


@pytest.fixture(scope="module")
def seed():
    return icubkin.icub(frame="seed")


@pytest.fixture(scope="module")
def root():
    return icubkin.icub(frame="root")


@pytest.fixture(scope="module")
def rows(seed):
    return {r["joint"]: r for r in gen.compare_dh_rows(seed)}


def b_row(joint):
    for group in tables.APPENDIX_B.values():
        for row in group:
            if row[0] == joint:
                return row
    raise KeyError(joint)


def joint_line(robot, joint):
    """(point, axis) of a joint at q = 0 in the base frame, straight from the segments."""
    q = np.zeros(robot.nq)
    seg = robot.segment(joint)
    parent = robot.parent_of(joint)
    T = np.eye(4) if parent == robot.base_name else robot.fk(q, parent)
    return T[:3, :3] @ np.array(seg.joint.origin) + T[:3, 3], T[:3, :3] @ np.array(seg.joint.axis)


def dh_frames(table, base):
    """DH frames 1..n of a table from ``base`` (frame 0), at q = 0, straight from the printed rows."""
    T = np.array(base, float)
    T[:3, 3] /= 1000.0
    frames = [T]
    for _, a, d, alpha, theta, _, _ in table:
        T = T @ spatial.dh(a / 1000.0, alpha * math.pi, d / 1000.0, math.radians(theta))
        frames.append(T)
    return frames


def table_frames():
    """{segment name: (frame the joint turns about, frame of the segment)} for every DH segment."""
    out = {}
    torso = dh_frames(tables.TORSO, tables.T_RO0_ARMS)
    for k, (name, *_) in enumerate(tables.TORSO):
        out[name] = (torso[k], torso[k + 1])
    out["torso_yaw"] = (torso[2], torso[2])
    for table in (tables.RIGHT_ARM, tables.LEFT_ARM):
        fr = dh_frames(table, np.eye(4))
        fr = [torso[2] @ F for F in fr]  # frame 2 of the torso is the arm table's frame "2"
        for k, (name, *_) in enumerate(table[1:], start=1):
            out[name] = (fr[k], fr[k + 1])
    for table, base in ((tables.RIGHT_LEG, tables.T_RO0_RIGHT_LEG), (tables.LEFT_LEG, tables.T_RO0_LEFT_LEG)):
        fr = dh_frames(table, base)
        for k, (name, *_) in enumerate(table):
            out[name] = (fr[k], fr[k + 1])
    return out


# --------------------------------------------------------------------- the docs are current
@pytest.mark.parametrize("doc", sorted(gen.BLOCKS))
def test_generated_tables_are_current(doc):
    text = (DOCS / doc).read_text()
    for name, render in gen.BLOCKS[doc].items():
        block = gen.extract_block(text, name)
        assert block is not None, f"{doc} lost its generated block {name!r}"
        assert block == render(), f"{doc}: block {name!r} is stale; run docs/tools/appendix_b_table.py --write"


def test_generator_check_mode_passes():
    assert gen.main(["--check"]) == 0


# ----------------------------------------------------------- the DH side of the comparison
def test_dh_joint_lines_are_the_z_axes_of_the_table_frames(seed):
    """Joint i turns about z of DH frame i through its origin; segment i is DH frame i+1 (frames.md)."""
    frames = table_frames()
    q = np.zeros(seed.nq)
    assert set(frames) == {n for n in seed.joint_names if not n.startswith(("neck", "eyes", "r_eye", "l_eye"))}
    for name, (F_joint, F_seg) in frames.items():
        p, a = joint_line(seed, name)
        np.testing.assert_allclose(p, F_joint[:3, 3], atol=1e-12, err_msg=name)
        np.testing.assert_allclose(a, F_joint[:3, 2], atol=1e-12, err_msg=name)
        np.testing.assert_allclose(seed.fk(q, name), F_seg, atol=1e-12, err_msg=name)
    for side, arm_end, leg_end in (("r", "r_wrist_yaw", "r_ankle_roll"), ("l", "l_wrist_yaw", "l_ankle_roll")):
        np.testing.assert_allclose(seed.fk(q, f"{side}_hand"), frames[arm_end][1], atol=1e-12)
        np.testing.assert_allclose(seed.fk(q, f"{side}_foot"), frames[leg_end][1], atol=1e-12)


def test_generator_rows_use_the_model(seed, rows):
    for name, r in rows.items():
        p, a = joint_line(seed, name)
        np.testing.assert_allclose(r["dh_point"], p * 1000.0, atol=1e-9)
        np.testing.assert_allclose(r["dh_axis"], a, atol=1e-12)
        np.testing.assert_allclose(r["printed"], np.array(b_row(name)[1]) * 1000.0, atol=1e-9)
    assert len(rows) == 3 + 2 * 7 + 2 * 6


# ------------------------------------------------------------------------------ the verdict
@pytest.mark.parametrize("joint", AGREE_1MM)
def test_rows_that_agree_to_a_millimetre(seed, joint):
    p, a = joint_line(seed, joint)
    printed = np.array(b_row(joint)[1])
    assert np.linalg.norm(p - printed) < 0.33e-3
    d = printed - p
    assert np.linalg.norm(d - (d @ a) * a) < 0.33e-3


@pytest.mark.parametrize("joint", WRISTS)
def test_wrists_are_19_4_mm_off_by_the_sign_of_y(seed, joint):
    p, a = joint_line(seed, joint)
    printed = np.array(b_row(joint)[1])
    assert np.linalg.norm(p - printed) * 1000 == pytest.approx(19.37, abs=0.01)
    assert printed[1] == pytest.approx(-0.00968) and p[1] == pytest.approx(+0.00968, abs=1e-5)
    fixed = printed * (1, -1, 1)
    assert np.linalg.norm(p - fixed) < 0.32e-3  # "with the sign fixed the rows agree to 0.32 mm"
    d = printed - p
    to_line = np.linalg.norm(d - (d @ a) * a) * 1000
    if joint.endswith("wrist_pitch"):
        assert to_line == pytest.approx(0.30, abs=0.01)  # the error runs along the wrist pitch axis
    else:
        assert to_line == pytest.approx(19.37, abs=0.01)


def test_dh_wrist_y_is_elbow_y_plus_the_elbow_a(seed):
    for side in "rl":
        elbow = joint_line(seed, f"{side}_elbow")[0]
        wrist = joint_line(seed, f"{side}_wrist_prosup")[0]
        np.testing.assert_allclose(wrist - elbow, [0, 0.015, 0], atol=1e-12)
        trans = W @ np.array(b_row(f"{side}_wrist_prosup")[2])  # Appendix B's own step, in the seed frame
        np.testing.assert_allclose(trans, [0, 0.015, 0], atol=1e-15)


@pytest.mark.parametrize("joints, mm", [(KNEES, 16.50), (ANKLES, 23.50)])
def test_legs_disagree(seed, joints, mm):
    for joint in joints:
        p, a = joint_line(seed, joint)
        printed = np.array(b_row(joint)[1])
        d = printed - p
        assert np.linalg.norm(d) * 1000 == pytest.approx(mm, abs=0.005)
        assert np.linalg.norm(d - (d @ a) * a) * 1000 == pytest.approx(mm, abs=0.005)


def test_leg_lengths_dh_versus_appendix_b():
    hip_yaw = dict((r[0], r) for r in tables.RIGHT_LEG)["r_hip_yaw"]
    knee = dict((r[0], r) for r in tables.RIGHT_LEG)["r_knee"]
    assert abs(hip_yaw[2]) == 223.6 and knee[1] == 213.0
    z = {j: b_row(f"r_{j}")[1][2] for j in ("hip_pitch", "knee", "ankle_pitch")}
    assert (z["hip_pitch"] - z["knee"]) * 1000 == pytest.approx(240.0)
    assert (z["knee"] - z["ankle_pitch"]) * 1000 == pytest.approx(220.0)


def test_axes_agree_except_the_shoulders_and_two_left_arm_typos(rows):
    special = {
        "r_shoulder_pitch",
        "r_shoulder_roll",
        "l_shoulder_pitch",
        "l_shoulder_roll",
        "l_shoulder_yaw",
        "l_wrist_prosup",
    }
    for name, r in rows.items():
        if name not in special:
            assert r["angle"] < 1e-6 and r["same_sign"], name
    for name in ("r_shoulder_pitch", "r_shoulder_roll", "l_shoulder_pitch", "l_shoulder_roll"):
        assert rows[name]["angle"] == pytest.approx(15.0, abs=1e-9) and rows[name]["same_sign"]
        assert rows[name]["d_line"] < 0.33  # the printed point is on the DH axis line
    assert rows["l_shoulder_yaw"]["angle"] == pytest.approx(90.0)
    assert rows["l_wrist_prosup"]["angle"] < 1e-6 and not rows["l_wrist_prosup"]["same_sign"]


def test_the_15_degrees_come_from_the_yaw_rows():
    base = dh_frames(tables.TORSO, tables.T_RO0_ARMS)[2]
    arm = [base @ F for F in dh_frames(tables.RIGHT_ARM, np.eye(4))]
    assert math.degrees(math.acos(abs(arm[1][:3, 2] @ [1, 0, 0]))) == pytest.approx(15.0)  # shoulder pitch
    np.testing.assert_allclose(abs(arm[4][:3, 2]), [1, 0, 0], atol=1e-12)  # elbow back on the body axes
    alt = list(tables.RIGHT_ARM)
    alt[3] = alt[3][:4] + (-90.0,) + alt[3][5:]
    arm = [base @ F for F in dh_frames(alt, np.eye(4))]
    assert math.degrees(math.acos(abs(arm[4][:3, 2] @ [1, 0, 0]))) == pytest.approx(15.0)


def test_dh_left_side_is_the_mirror_image_of_the_right(seed):
    """Positions mirror for equal q (torso roll and yaw at 0); axes mirror as axial vectors."""
    idx = {n: i for i, n in enumerate(seed.joint_names)}
    Q = seed.sample_q(200, seed=7)
    for j in ARM + LEG:
        Q[:, idx[f"l_{j}"]] = Q[:, idx[f"r_{j}"]]
    Q[:, idx["torso_roll"]] = Q[:, idx["torso_yaw"]] = 0.0
    for a, b in (("r_hand", "l_hand"), ("r_foot", "l_foot"), ("r_elbow", "l_elbow")):
        np.testing.assert_allclose(seed.fk(Q, a)[:, :3, 3] @ MIRROR, seed.fk(Q, b)[:, :3, 3], atol=1e-14)
    for j in ARM + LEG:
        (pr, ar), (pl, al) = joint_line(seed, f"r_{j}"), joint_line(seed, f"l_{j}")
        np.testing.assert_allclose(MIRROR @ pr, pl, atol=1e-14)
        np.testing.assert_allclose(-MIRROR @ ar, al, atol=1e-14, err_msg=j)


def test_appendix_b_axes_mirror_except_two(seed):
    not_mirrored = []
    for j in ARM + LEG:
        ar, al = np.array(b_row(f"r_{j}")[3], float), np.array(b_row(f"l_{j}")[3], float)
        if not np.allclose(-MIRROR @ ar, al):  # Webots x = -seed x: the same mirror
            not_mirrored.append(j)
    assert not_mirrored == ["shoulder_yaw", "wrist_prosup"]


# ------------------------------------------------------------------- a model from Appendix B
def test_product_of_exponentials_reproduces_the_dh_model(seed):
    Q = seed.sample_q(50, seed=3)
    for tip in gen.TIP_CHAINS:
        cols = [seed.joint_names.index(j) for j in gen.tip_joints(tip)]
        T = gen.poe(gen.dh_lines(seed, tip), Q[:, cols], seed.fk(np.zeros(seed.nq), tip))
        np.testing.assert_allclose(T, seed.fk(Q, tip), atol=1e-12)


@pytest.fixture(scope="module")
def tip_errors(seed):
    Q = seed.sample_q(gen.N_SAMPLES, seed=gen.SAMPLE_SEED)
    return {(tip, v): gen.tip_errors(tip, v, Q, seed) for tip in gen.TIP_CHAINS for v, _ in gen.VARIANTS}


def test_hand_and_foot_errors_at_q0(tip_errors):
    for hand in ("r_hand", "l_hand"):
        assert tip_errors[hand, "coords"]["q0"] == pytest.approx(19.37, abs=0.01)
        assert tip_errors[hand, "translations"]["q0"] < 0.5
        assert tip_errors[hand, "dh_points_b_axes"]["q0"] < 1e-9
    for foot in ("r_foot", "l_foot"):
        for v in ("coords", "translations"):
            assert tip_errors[foot, v]["q0"] == pytest.approx(23.5, abs=1e-6)


def test_hand_errors_over_the_ranges(tip_errors):
    for v in ("coords", "translations", "dh_points_b_axes"):
        e = tip_errors["r_hand", v]
        assert 75 < e["median"] < 90 and 140 < e["max"] < 155 and 25 < e["rot_max"] < 35
    assert tip_errors["l_hand", "coords"]["max"] > 500 and tip_errors["l_hand", "coords"]["rot_max"] > 170
    fixed = tip_errors["l_hand", "typos_fixed"]
    assert 75 < fixed["median"] < 90 and fixed["max"] < 155  # like the right hand
    for hand in ("r_hand", "l_hand"):
        assert tip_errors[hand, "coords_dh_axes"]["max"] < 20.1  # the points alone
        assert tip_errors[hand, "coords_dh_axes"]["rot_max"] < 1e-6


def test_figure_6_1_configuration_hides_the_shoulder_axes(seed):
    q = seed.q_from_dict({"r_elbow": 1.85})[None]  # Figure 6.1: only the elbow moves
    assert gen.tip_errors("r_hand", "translations", q, seed)["max"] == pytest.approx(0.45, abs=0.01)
    assert gen.tip_errors("r_hand", "dh_points_b_axes", q, seed)["max"] < 1e-9


def test_foot_errors_never_exceed_q0(tip_errors):
    for foot in ("r_foot", "l_foot"):
        for v in ("coords", "translations", "coords_dh_axes"):
            assert tip_errors[foot, v]["max"] <= 23.5 + 1e-6 and tip_errors[foot, v]["rot_max"] < 1e-6
        assert tip_errors[foot, "dh_points_b_axes"]["max"] < 1e-9  # the legs' axes agree


# --------------------------------------------------------------------------- Appendix B typos
def webots_coord(joint):
    return W @ np.array(b_row(joint)[1], float)


def test_neck_pitch_translation_typo():
    coord = np.array(b_row("neck_pitch")[1])
    trans = np.array(b_row("neck_pitch")[2])
    assert coord[1] == -0.00231 and trans[2] == -0.231
    np.testing.assert_allclose(webots_coord("neck_pitch") - webots_coord("torso_yaw"), [0, 0.193, -0.00231], atol=1e-15)


def test_eyes_tilt_translation_lacks_z():
    assert b_row("eyes_tilt")[2] == (0, 0.083, 0)
    step = webots_coord("eyes_tilt") - webots_coord("neck_yaw")
    np.testing.assert_allclose(step, [0, 0.083, -0.05399], atol=1e-12)


def test_left_eye_version_translation_sign():
    assert b_row("l_eye_version")[2] == (0.034, 0, 0) == b_row("r_eye_version")[2]
    np.testing.assert_allclose(webots_coord("l_eye_version") - webots_coord("eyes_tilt"), [-0.034, 0, 0])
    np.testing.assert_allclose(webots_coord("r_eye_version") - webots_coord("eyes_tilt"), [0.034, 0, 0])


def test_shoulder_pitch_translation_typo():
    for side, s in (("r", 1), ("l", -1)):
        assert b_row(f"{side}_shoulder_pitch")[2][0] == s * 0.0065
        step = webots_coord(f"{side}_shoulder_pitch") - webots_coord("torso_yaw")
        assert step[0] == pytest.approx(s * 0.00605)


def test_the_translation_mismatches_are_exactly_those_listed():
    bad = {r["joint"]: r["error"] for r in gen.translation_checks() if r["error"] > 1e-6}
    assert set(bad) == {
        "r_shoulder_pitch",
        "l_shoulder_pitch",
        "r_wrist_prosup",
        "l_wrist_prosup",
        "neck_pitch",
        "eyes_tilt",
        "l_eye_version",
    }
    assert bad["neck_pitch"] == pytest.approx(228.69, abs=0.005)
    assert bad["eyes_tilt"] == pytest.approx(53.99, abs=0.005)
    assert bad["l_eye_version"] == pytest.approx(68.0)
    assert bad["r_shoulder_pitch"] == pytest.approx(0.45) and bad["r_wrist_prosup"] == pytest.approx(19.36)


def test_axis_typos_are_in_the_tables_and_the_head_correction():
    assert b_row("r_eye_vergence")[3] == (0, 0, 1) and b_row("l_eye_vergence")[3] == (0, 1, 0)
    assert b_row("l_shoulder_yaw")[3] == (0, 0, 1) and b_row("r_shoulder_yaw")[3] == (0, 1, 0)
    assert b_row("l_wrist_prosup")[3] == b_row("r_wrist_prosup")[3] == (0, 1, 0)
    assert tables.HEAD_AXIS_CORRECTIONS == {"r_eye_vergence": (0, 1, 0), "l_eye_vergence": (0, -1, 0)}


def test_translation_chain_misplaces_the_head(seed):
    pts = gen.translation_chain_points()
    for j in ("neck_pitch", "neck_roll", "neck_yaw"):
        assert np.linalg.norm(pts[j] - b_row(j)[1]) * 1000 == pytest.approx(228.69, abs=0.005)
        assert pts[j][1] == pytest.approx(-0.231)  # 0.23 m in front (seed y is backward)
    np.testing.assert_allclose(pts["l_eye_version"], pts["r_eye_version"])  # the left eye lands on the right
    for side in "rl":  # the arms' translations carry the right +15 mm; off the DH points by < 0.55 mm
        for j in ARM:
            assert np.linalg.norm(pts[f"{side}_{j}"] - joint_line(seed, f"{side}_{j}")[0]) < 0.55e-3


# ------------------------------------------------------------------------------------ the head
def test_head_joints_sit_at_the_matlab_coords(seed):
    for joint, coord, _, axis_w in tables.APPENDIX_B["head"]:
        p, a = joint_line(seed, joint)
        np.testing.assert_allclose(p, coord, atol=1e-15, err_msg=joint)
        used = tables.HEAD_AXIS_CORRECTIONS.get(joint, axis_w)
        np.testing.assert_allclose(a, W @ np.array(used, float), atol=1e-15, err_msg=joint)
    q = np.zeros(seed.nq)
    np.testing.assert_allclose(seed.fk(q, "head")[:3, 3], b_row("eyes_tilt")[1], atol=1e-15)
    np.testing.assert_allclose(seed.fk(q, "r_eye")[:3, 3], b_row("r_eye_vergence")[1], atol=1e-15)
    np.testing.assert_allclose(seed.fk(q, "l_eye")[:3, 3], b_row("l_eye_vergence")[1], atol=1e-15)
    assert seed.parent_of("neck_pitch") == "torso_yaw"
    assert seed.parent_of("r_eye_version") == seed.parent_of("l_eye_version") == "eyes_tilt"


def test_head_frames_are_root_aligned_at_q0(root):
    q = np.zeros(root.nq)
    for name in (
        "neck_pitch",
        "neck_roll",
        "neck_yaw",
        "head",
        "eyes_tilt",
        "r_eye_version",
        "r_eye_vergence",
        "l_eye_version",
        "l_eye_vergence",
        "r_eye",
        "l_eye",
    ):
        np.testing.assert_allclose(root.fk(q, name)[:3, :3], np.eye(3), atol=1e-15, err_msg=name)


def test_eye_version_and_vergence_columns_are_parallel(root):
    """Each eye's version and vergence share one point and one vertical line: +-equal Jacobian columns."""
    Q = root.sample_q(20, seed=5)
    for side, sign in (("r", 1.0), ("l", -1.0)):
        J = root.jacobian(Q, f"{side}_eye")
        i, k = root.joint_names.index(f"{side}_eye_version"), root.joint_names.index(f"{side}_eye_vergence")
        np.testing.assert_allclose(J[..., i], sign * J[..., k], atol=1e-14)
        assert np.abs(J[..., i]).max() > 0.5


def test_positive_vergence_converges_and_version_turns_both_eyes_alike(root):
    gaze = {}
    for what in ("vergence", "version"):
        q = root.q_from_dict({f"r_eye_{what}": 0.2, f"l_eye_{what}": 0.2})
        gaze[what] = [root.fk(q, e)[:3, :3] @ [-1.0, 0, 0] for e in ("r_eye", "l_eye")]  # forward is -x
    r, l = gaze["vergence"]
    assert r[1] < -0.19 and l[1] > 0.19  # the right eye (y > 0) turns left, the left eye turns right
    np.testing.assert_allclose(gaze["version"][0], gaze["version"][1], atol=1e-15)


# ---------------------------------------------------------------------------------- Appendix A
def test_upside_down_intervals_are_sorted():
    for table in (tables.RIGHT_ARM, tables.LEFT_ARM):
        lim = {r[0][2:]: (r[5], r[6]) for r in table}
        assert lim["shoulder_pitch"] == (-95.0, 95.0) and lim["wrist_pitch"] == (-65.0, 10.0)
    for table in (tables.TORSO, tables.RIGHT_ARM, tables.LEFT_ARM, tables.RIGHT_LEG, tables.LEFT_LEG):
        assert all(r[5] < r[6] for r in table)


def test_left_wrist_yaw_offset_zero_is_right(seed):
    r = dict((row[0], row) for row in tables.RIGHT_ARM)["r_wrist_yaw"]
    l = dict((row[0], row) for row in tables.LEFT_ARM)["l_wrist_yaw"]
    assert (r[2], r[4]) == (16.0, 180.0) and (l[2], l[4]) == (-16.0, 0.0)
    q = np.zeros(seed.nq)
    frames = table_frames()
    assert frames["r_wrist_pitch"][1][2, 0] == pytest.approx(1.0)  # A.1 frame 9: x up
    assert frames["l_wrist_pitch"][1][2, 0] == pytest.approx(-1.0)  # A.2 frame 9: x down
    np.testing.assert_allclose(MIRROR @ seed.fk(q, "r_hand")[:3, 3], seed.fk(q, "l_hand")[:3, 3], atol=1e-15)
    alt = list(tables.LEFT_ARM)
    alt[-1] = alt[-1][:4] + (180.0,) + alt[-1][5:]
    base = dh_frames(tables.TORSO, tables.T_RO0_ARMS)[2]
    hand = (base @ dh_frames(alt, np.eye(4))[-1])[:3, 3]
    wrist = seed.fk(q, "l_wrist_pitch")[:3, 3]
    assert (hand[2] - wrist[2]) * 1000 == pytest.approx(62.5) and hand[2] * 1000 == pytest.approx(-51.78)


def test_left_shoulder_yaw_offset_is_the_right_one_plus_180():
    r = dict((row[0][2:], row) for row in tables.RIGHT_ARM)
    l = dict((row[0][2:], row) for row in tables.LEFT_ARM)
    assert (l["shoulder_yaw"][4] - r["shoulder_yaw"][4]) == 180.0
    assert l["elbow"][1] == -r["elbow"][1] == -15.0


def test_torso_yaw_rows_differ_but_the_joint_is_one(seed):
    ry, ly = tables.RIGHT_ARM[0], tables.LEFT_ARM[0]
    assert ry[0] == ly[0] == "torso_yaw"
    assert (ry[1], ry[3], ry[4]) == (-ly[1], -ly[3], -ly[4]) and ry[2] == ly[2]
    j = seed.segment("torso_yaw").joint
    np.testing.assert_allclose(seed.segment("torso_yaw").f_tip, np.eye(4))
    assert j.axis == (0.0, 0.0, 1.0) and j.offset == 0.0 and j.origin == (0.0, 0.0, 0.0)


# ------------------------------------------------------------------------------------ frames.md
def test_base_frame_rotations():
    np.testing.assert_array_equal(FRAME_ROTATIONS[IcubFrame.ROOT], C)
    np.testing.assert_array_equal(FRAME_ROTATIONS[IcubFrame.WEBOTS], W)
    np.testing.assert_array_equal(FRAME_ROTATIONS[IcubFrame.SEED], np.eye(3))
    np.testing.assert_allclose(C, spatial.rot_z(-math.pi / 2)[:3, :3], atol=1e-15)
    for R in (C, W):
        assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_array_equal(W @ W, np.eye(3))
    np.testing.assert_array_equal(C @ W, [[0, 0, 1], [1, 0, 0], [0, 1, 0]])
    np.testing.assert_array_equal(W @ C.T, [[0, 1, 0], [0, 0, 1], [1, 0, 0]])
    left, back, up = np.eye(3)  # seed axes
    np.testing.assert_array_equal(C @ back, [1, 0, 0])  # root: x backward
    np.testing.assert_array_equal(C @ -left, [0, 1, 0])  # root: y to the right
    np.testing.assert_array_equal(C @ up, [0, 0, 1])  # root: z up
    np.testing.assert_array_equal(W @ -left, [1, 0, 0])  # webots: x to the right
    np.testing.assert_array_equal(W @ up, [0, 1, 0])  # webots: y up
    np.testing.assert_array_equal(W @ back, [0, 0, 1])  # webots: z backward


def test_seed_kdl_base_rotation_is_W_times_T_Ro0():
    kdl = np.array([[0, 0, -1], [1, 0, 0], [0, -1, 0]], float)  # Rotation(0,0,-1, 1,0,0, 0,-1,0), row-major
    np.testing.assert_array_equal(W @ np.array(tables.T_RO0_ARMS, float)[:3, :3], kdl)


@pytest.mark.parametrize("frame", ["root", "webots"])
def test_segment_frames_are_the_same_physical_frames(seed, frame):
    other = icubkin.icub(frame=frame)
    Q = seed.sample_q(10, seed=11)
    R = spatial.frame(FRAME_ROTATIONS[IcubFrame(frame)])
    np.testing.assert_allclose(other.fk_all(Q), R @ seed.fk_all(Q), atol=1e-14)


def test_base_origin_and_q0_posture(root):
    q = np.zeros(root.nq)
    p, a = joint_line(root, "torso_pitch")
    np.testing.assert_allclose(p, 0, atol=1e-15)
    for side, y in (("r", 1), ("l", -1)):
        hip = joint_line(root, f"{side}_hip_pitch")[0]
        np.testing.assert_allclose(hip, [0, y * 0.0681, -0.1199], atol=1e-15)
        sh, el, wr = (joint_line(root, f"{side}_{j}")[0] for j in ("shoulder_yaw", "elbow", "wrist_pitch"))
        assert sh[2] > el[2] > wr[2] and abs(sh[1] - wr[1]) < 1e-12  # the arm hangs straight down
        assert root.fk(q, f"{side}_hand")[2, 3] < wr[2] < 0
    assert root.fk(q, "r_eye")[0, 3] == pytest.approx(-0.0563)  # the eyes are 56.3 mm in front


def test_jacobian_convention(root):
    """Rows (vx, vy, vz, wx, wy, wz), tip origin, base frame: against finite differences of fk."""
    rng = np.random.default_rng(0)
    q = root.sample_q(seed=2)
    for tip in ("r_hand", "l_foot", "l_eye"):
        J = root.jacobian(q, tip)
        h = 1e-6
        for k in rng.choice(root.nq, 8, replace=False):
            dq = np.zeros(root.nq)
            dq[k] = h
            Tp, Tm = root.fk(q + dq, tip), root.fk(q - dq, tip)
            v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ root.fk(q, tip)[:3, :3].T
            w = np.array([dR[2, 1], dR[0, 2], dR[1, 0]])
            np.testing.assert_allclose(J[:3, k], v, atol=1e-7, err_msg=f"{tip} {k}")
            np.testing.assert_allclose(J[3:, k], w, atol=1e-7, err_msg=f"{tip} {k}")
    path = set(root.chain("r_hand").joint_names)
    J = root.jacobian(q, "r_hand")
    for k, name in enumerate(root.joint_names):
        assert (np.abs(J[:, k]).max() > 0) == (name in path), name


# --------------------------------------------------------------- transcription of the seed's text
def _seed_text():
    candidates = [os.environ.get("ICUBKIN_SEED_TEXT")]
    candidates += [str(p / "shared" / "seed" / SEED_NAME) for p in (REPO, *REPO.parents)]
    for c in candidates:
        if c and Path(c).is_file():
            return Path(c).read_text()
    pytest.skip("the seed's text is not at hand (set ICUBKIN_SEED_TEXT)")


def _sections(part, prefix):
    heads = list(re.finditer(rf"^#+\s*({prefix}\.\d)\s+(.*)$", part, re.M))
    return {
        h.group(1): part[h.end() : (nxt.start() if nxt else len(part))] for h, nxt in zip(heads, heads[1:] + [None])
    }


def _alpha(cell):
    s = cell.strip().strip("$").replace(" ", "")
    m = re.fullmatch(r"(-?)\\pi(?:/(\d+))?", s)
    if m:
        return (-1.0 if m.group(1) else 1.0) / (int(m.group(2)) if m.group(2) else 1)
    return float(s)


def _theta(cell):
    s = cell.strip().strip("$")
    m = re.search(r"\[\s*(-?[\d.]+)\s*;\s*(-?[\d.]+)\s*\]", s)
    rest = (s[: m.start()] + s[m.end() :]).replace(" ", "").strip("+")
    return (float(rest) if rest else 0.0), float(m.group(1)), float(m.group(2))


@pytest.fixture(scope="module")
def seed_appendices():
    text = _seed_text()
    a = text[text.index("# Appendix A") : text.index("# Appendix B")]
    b = text[text.index("# Appendix B") : text.index("# Bibliography")]
    A = {}
    for k, body in _sections(a, "A").items():
        A[k] = []
        for line in body.splitlines():
            cells = line.split("\t")
            if len(cells) == 6 and cells[1].strip().startswith("i ="):
                A[k].append((cells[0], float(cells[2]), float(cells[3]), _alpha(cells[4])) + _theta(cells[5]))
    B, headers = {}, {}
    for k, body in _sections(b, "B").items():
        B[k] = []
        for line in body.splitlines():
            cells = [re.sub(r"</?b>", "", c).strip() for c in line.split("\t")]
            if len(cells) == 5 and cells[1].startswith("("):
                B[k].append((cells[0], *[tuple(float(x) for x in c.strip("()").split(",")) for c in cells[1:]]))
            elif len(cells) == 5:
                headers[k] = cells
    return A, B, headers


def test_appendix_a_transcription(seed_appendices):
    A, _, _ = seed_appendices
    pairs = {
        "A.1": tables.TORSO + tables.RIGHT_ARM,
        "A.2": tables.TORSO + tables.LEFT_ARM,
        "A.3": tables.RIGHT_LEG,
        "A.4": tables.LEFT_LEG,
    }
    upside_down = []
    for k, ours in pairs.items():
        printed = A[k]
        assert len(printed) == len(ours) == {"A.1": 10, "A.2": 10, "A.3": 6, "A.4": 6}[k]
        for p, o in zip(printed, ours):
            assert p[1:5] == pytest.approx(o[1:5]), (k, p, o)
            assert (min(p[5:]), max(p[5:])) == (o[5], o[6]), (k, p, o)
            if p[5] > p[6]:
                upside_down.append((k, p[0]))
    assert upside_down == [
        ("A.1", "Shoulder pitch"),
        ("A.1", "Wrist pitch"),
        ("A.2", "Shoulder pitch"),
        ("A.2", "Wrist pitch"),
    ]


def test_appendix_b_transcription_and_webots_coords(seed_appendices):
    _, B, headers = seed_appendices
    groups = {
        "B.1": "torso",
        "B.2": "right_arm",
        "B.3": "left_arm",
        "B.4": "right_leg",
        "B.5": "left_leg",
        "B.6": "head",
    }
    for k, group in groups.items():
        printed, ours = B[k], tables.APPENDIX_B[group]
        assert len(printed) == len(ours)
        for (name, matlab, webots, trans, rot), (joint, o_matlab, o_trans, o_rot) in zip(printed, ours):
            assert matlab == pytest.approx(o_matlab) and trans == pytest.approx(o_trans), joint
            assert rot == pytest.approx(o_rot), joint
            np.testing.assert_allclose(webots, W @ np.array(matlab), atol=1e-12, err_msg=name)  # W coord = W·Matlab
    assert headers["B.5"][-1] == "Webots translation" and headers["B.5"][-2].startswith("Webots Translation")
    assert all(headers[k][-1] == "Webots rotation" for k in groups if k != "B.5")
