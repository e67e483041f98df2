"""Today's iCub from iKin's tables (icubkin.robots.icub.ikin): the chains, the names, the eyes' coupling,
and the agreement with the official URDFs that docs/icub_versions.md reports.

The chain tests recompute each iKin chain as iKin does (``H0`` times the product of its DH links,
``T = Rz(q + offset) Tz(d) Tx(a) Rx(alpha)``) without the builder's tree code. The URDF tests need the
``icub-models`` package and skip without it.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

import icubkin
from icubkin import spatial
from icubkin.errors import ModelError, UnknownNameError
from icubkin.io.urdf import CoupledTree, load_urdf, urdf_string
from icubkin.robots.icub import FRAME_ROTATIONS, IcubFrame, ikin
from icubkin.robots.icub.ikin import build_ikin, ikin_tree

REPO = Path(__file__).resolve().parents[1]
ARM = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_prosup", "wrist_pitch", "wrist_yaw")
LEG = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")
TIPS = ("r_hand", "l_hand", "r_foot", "l_foot", "head", "r_eye", "l_eye", "head_imu")
EYE_OF = {"v1": "v1", "v2": "v2", "v2.5": "v2"}


def ikin_chain(H0, rows, q, HN=None) -> np.ndarray:
    T = np.array(H0, dtype=float)
    for (a, d, alpha, offset, _, _), qi in zip(rows, q):
        T = T @ spatial.dh(a, math.radians(alpha), d, qi + math.radians(offset))
    return T if HN is None else T @ HN


def _chains(parts, qd):
    """{tip: pose} of every iKin chain, for joint values ``qd`` (tree names)."""
    torso = [qd["torso_pitch"], qd["torso_roll"], qd["torso_yaw"]]
    neck = [qd["neck_pitch"], qd["neck_roll"], qd["neck_yaw"]]
    ev = EYE_OF[parts["head"]]
    out = {}
    for s in "rl":
        out[f"{s}_hand"] = ikin_chain(ikin.H0["v1"], ikin.ARM[parts["arms"], s], torso + [qd[f"{s}_{j}"] for j in ARM])
        H = np.array(ikin.H0_LEG[parts["legs"]], dtype=float)
        H[1, 3] *= 1 if s == "r" else -1
        out[f"{s}_foot"] = ikin_chain(H, ikin.LEG[parts["legs"], s], [qd[f"{s}_{j}"] for j in LEG])
        out[f"{s}_eye"] = ikin_chain(
            ikin.H0["v1"], ikin.EYE[ev, s], torso + neck + [qd["eyes_tilt"], qd[f"{s}_eye_pan"]]
        )
    rows, hn, shift = ikin.INERTIAL[parts["head"]]
    out["head_imu"] = ikin_chain(ikin.H0["v1"], rows, torso + neck, np.array(hn) @ spatial.translation(*shift))
    center = list(ikin.EYE[ev, "r"])
    center[6] = (0.0, 0.0) + center[6][2:]  # iCubHeadCenter: link 6 with d = 0, tilt and pan blocked at 0
    out["head"] = ikin_chain(ikin.H0["v1"], center, torso + neck + [0.0, 0.0])
    return out


@pytest.mark.parametrize(
    "version, parts",
    [
        ("v1", {}),
        ("v2", {}),
        ("v2.5", {}),
        ("v1", {"arms": "v1.7"}),
        ("v2.5", {"head": "v1", "legs": "v1"}),
    ],
)
def test_every_chain_is_ikins_dh_product(version, parts):
    tree = ikin_tree(version, **parts)
    p = dict(ikin.VERSIONS[version], **parts)
    worst = 0.0
    for q in tree.sample_q(60, seed=5):
        ref = _chains(p, tree.q_to_dict(q))
        for tip in TIPS:
            worst = max(worst, float(np.abs(tree.fk(q, tip) - ref[tip]).max()))
    assert worst <= 1e-14


def test_limits_are_ikins():
    tree = ikin_tree("v2.5")
    lim = dict(zip(tree.joint_names, zip(np.degrees(tree.lower), np.degrees(tree.upper))))
    assert np.allclose(lim["r_shoulder_pitch"], (-95.5, 5.0))
    assert np.allclose(lim["r_elbow"], (5.5, 106.0))
    assert np.allclose(lim["torso_pitch"], (-22.0, 84.0))
    assert np.allclose(lim["l_knee"], (-125.0, 0.0))
    assert np.allclose(lim["neck_roll"], (-70.0, 60.0))
    assert np.allclose(lim["l_eye_pan"], (-50.0, 50.0))


def test_names_are_the_seed_models_where_the_joints_exist():
    seed = icubkin.icub()
    tree = ikin_tree("v2.5")
    seed_joints = [j for j in seed.joint_names if "_eye_" not in j]
    assert set(seed_joints) <= set(tree.joint_names)
    assert set(TIPS) - {"head_imu"} <= set(seed.segment_names)
    assert set(TIPS) <= set(tree.segment_names)
    # and the joints turn about the axes their names say (root frame at q = 0)
    J = tree.jacobian(np.zeros(tree.nq), "head")
    for name, k in (
        ("torso_roll", 0),
        ("torso_pitch", 1),
        ("torso_yaw", 2),
        ("neck_roll", 0),
        ("neck_pitch", 1),
        ("neck_yaw", 2),
    ):
        w = J[3:, tree.joint_names.index(name)]
        assert abs(abs(w[k]) - 1.0) < 1e-12, name


@pytest.mark.parametrize("version", list(ikin.VERSIONS))
def test_left_and_right_mirror_at_rest(version):
    tree = ikin_tree(version)
    P = {n: tree.fk(np.zeros(tree.nq), n)[:3, 3] for n in TIPS}
    M = np.diag([1.0, -1.0, 1.0])
    for part in ("hand", "foot", "eye"):
        assert np.allclose(M @ P[f"r_{part}"], P[f"l_{part}"], atol=1e-12)
    assert P["r_hand"][1] > 0 and P["r_foot"][1] > 0 and P["r_eye"][1] > 0  # y points right
    assert abs(P["head"][1]) < 1e-12


def test_eyes_version_and_vergence_drive_the_pans():
    model = build_ikin("v2.5")
    assert isinstance(model, CoupledTree)
    names = model.joint_names
    head = names[names.index("neck_pitch") : names.index("neck_pitch") + 6]
    assert head == ("neck_pitch", "neck_roll", "neck_yaw", "eyes_tilt", "eyes_version", "eyes_vergence")
    assert "l_eye_pan" not in names and model.nq == model.tree.nq
    q = model.sample_q(seed=2)
    v, g = q[names.index("eyes_version")], q[names.index("eyes_vergence")]
    full = model.tree.q_to_dict(model.full_q(q))
    assert math.isclose(full["l_eye_pan"], v + g / 2) and math.isclose(full["r_eye_pan"], v - g / 2)
    # Jacobian columns: version moves both pans, vergence half each, in opposite senses
    Jt = model.tree.jacobian(model.full_q(q), "l_eye")
    J = model.jacobian(q, "l_eye")
    lp = model.tree.joint_names.index("l_eye_pan")
    assert np.allclose(J[:, names.index("eyes_version")], Jt[:, lp])
    assert np.allclose(J[:, names.index("eyes_vergence")], 0.5 * Jt[:, lp])
    Jr = model.jacobian(q, "r_eye")
    rp = model.tree.joint_names.index("r_eye_pan")
    assert np.allclose(Jr[:, names.index("eyes_vergence")], -0.5 * model.tree.jacobian(model.full_q(q), "r_eye")[:, rp])
    # positive vergence turns the two optical axes (z) toward each other
    q0 = model.q_from_dict({"eyes_vergence": math.radians(20)})
    zl, zr = model.fk(q0, "l_eye")[:3, 2], model.fk(q0, "r_eye")[:3, 2]
    pl, pr = model.fk(q0, "l_eye")[:3, 3], model.fk(q0, "r_eye")[:3, 3]
    assert np.dot(zl, pr - pl) > 0 and np.dot(zr, pl - pr) > 0
    lo, up = np.degrees(model.lower), np.degrees(model.upper)
    assert (lo[names.index("eyes_vergence")], up[names.index("eyes_vergence")]) == pytest.approx((0.0, 90.0))


def test_frames_follow_icubkin_icub():
    root = ikin_tree("v2")
    q = root.sample_q(5, seed=0)
    for frame in ("seed", "webots"):
        other = ikin_tree("v2", frame=frame)
        R = spatial.frame(FRAME_ROTATIONS[IcubFrame(frame)] @ FRAME_ROTATIONS[IcubFrame.ROOT].T)
        assert np.allclose(other.fk_all(q), R @ root.fk_all(q), atol=1e-14)
    fb = ikin_tree("v2", floating_base=True)
    assert fb.joint_names[6:] == root.joint_names


def test_unsupported_versions_say_why():
    with pytest.raises(ModelError, match="no v2.6 tables"):
        build_ikin("v2.6")
    with pytest.raises(ModelError, match="v3"):
        build_ikin("v3")
    with pytest.raises(ModelError, match="v3"):
        build_ikin("v2.5", arms="v3")
    with pytest.raises(UnknownNameError):
        build_ikin("v9")
    with pytest.raises(UnknownNameError):
        build_ikin("v2", legs="v2")
    with pytest.raises(UnknownNameError):
        build_ikin("v2", frame="nope")
    assert build_ikin("2.5") is build_ikin("v2.5")


def test_ikin_models_survive_urdf_export():
    model = build_ikin("v2.5")
    again = load_urdf(urdf_string(model, name="iCub"))
    tree = model.tree
    assert again.segment_names == tree.segment_names and again.joint_names == tree.joint_names
    q = tree.sample_q(50, seed=4)
    assert np.abs(again.fk_all(q) - tree.fk_all(q)).max() <= 1e-12


# ----------------------------------------------------------------------------------------------
# against the official URDFs (docs/icub_versions.md)
# ----------------------------------------------------------------------------------------------
def _generator():
    pytest.importorskip("icub_models", reason="icub-models is not installed (pip install icub-models)")
    path = REPO / "docs" / "tools" / "icub_versions_table.py"
    spec = importlib.util.spec_from_file_location("icub_versions_table", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def gen():
    return _generator()


def test_v1_is_the_dh_generated_urdf_at_hands_and_feet(gen):
    c = gen.compare("v1", "iCubLisboa01")
    assert c["hand"]["pos_max"] < 0.2 and c["hand"]["rot_max"] < 0.01  # mm, deg
    assert c["foot"]["pos_max"] < 0.01 and c["foot"]["rot_max"] < 0.01
    assert gen.compare("v1", "iCubNancy01", legs="v2.5")["foot"]["pos_max"] < 0.5
    assert gen.compare("v1", "iCubGenova03")["hand"]["pos_max"] < 0.2  # its "arms V2" are iKin's v1


def test_v2_5_is_the_cad_urdfs_to_a_centimetre(gen):
    for robot in ("iCubGazeboV2_5", "iCubGazeboV2_6", "iCubGazeboV2_7"):
        c = gen.compare("v2.5", robot)
        assert c["hand"]["pos_max"] < 11.0 and c["hand"]["rot_max"] < 0.01
        assert c["foot"]["pos_max"] < 11.0 and c["foot"]["rot_max"] < 0.01
        assert c["neck"]["ang_max"] < 0.01 and c["neck"]["dist_max"] < 6.0


def test_the_seed_model_differs_by_joint_signs(gen):
    seed = icubkin.icub()
    flips = gen.flipped_joints(seed, ikin_tree("v1"))
    assert flips == [f"{s}_{j}" for s in "rl" for j in ("hip_roll", "hip_yaw", "ankle_pitch", "ankle_roll")] + [
        "neck_roll"
    ]
    aligned = gen.seed_vs_ikin("v1", align_signs=True)
    assert aligned["foot"]["pos_max"] < 1e-6
    assert gen.seed_vs_ikin("v1")["foot"]["pos_max"] > 500


def test_the_doc_tables_are_current(gen):
    assert gen.main(["--check"]) == 0, "docs/icub_versions.md is stale: run docs/tools/icub_versions_table.py --write"
