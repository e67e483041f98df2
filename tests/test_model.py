"""Describing robots: joints, segments, chains, trees; their errors."""

import numpy as np
import pytest

import icubkin
from icubkin import Chain, DHRow, Joint, Segment, Tree, spatial
from icubkin.errors import DuplicateNameError, InvalidFrameError, ModelError, UnknownNameError


def planar_chain(n=3, length=0.5):
    return Chain.from_dh([DHRow(length, 0.0, 0.0, 0.0, f"j{i}", -2.0, 2.0) for i in range(n)])


def test_planar_chain_fk_is_analytic():
    chain = planar_chain(2, 1.0)
    q = np.array([0.3, 0.4])
    T = chain.fk(q)
    np.testing.assert_allclose(T[:3, 3], [np.cos(0.3) + np.cos(0.7), np.sin(0.3) + np.sin(0.7), 0.0], atol=1e-14)
    np.testing.assert_allclose(T[:3, :3], spatial.rot_z(0.7)[:3, :3], atol=1e-14)


def test_chain_vocabulary():
    chain = planar_chain(3)
    assert chain.nq == 3 and len(chain) == 3
    assert chain.joint_names == ("j0", "j1", "j2")
    np.testing.assert_array_equal(chain.lower, [-2.0] * 3)
    longer = chain.add_segment(Segment("tool", Joint.fixed(), spatial.translation(0.1, 0, 0)))
    assert longer.nq == 3 and len(longer) == 4 and longer.tip_name == "tool"
    assert len(chain) == 3  # immutable: the original chain did not change
    np.testing.assert_allclose(longer.fk(np.zeros(3))[:3, 3], [1.6, 0, 0], atol=1e-14)
    with pytest.raises(DuplicateNameError):
        chain.add_chain(planar_chain(1))


def test_modified_dh_equals_standard_dh_of_the_same_robot():
    # A planar 2R arm: standard rows (a_i on row i) vs modified rows (a_{i-1} on row i) plus a tool frame.
    std = Chain.from_dh([(1.0, 0.0, 0.0, 0.0, "a"), (0.7, 0.0, 0.0, 0.0, "b")])
    mod = Chain.from_dh([(0.0, 0.0, 0.0, 0.0, "a"), (1.0, 0.0, 0.0, 0.0, "b")], convention="modified")
    mod = mod.add_segment(Segment("tool", None, spatial.translation(0.7, 0, 0)))
    q = np.array([0.4, -1.1])
    np.testing.assert_allclose(std.fk(q), mod.fk(q), atol=1e-14)


def test_prismatic_and_any_axis_joints():
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    chain = Chain(
        [
            Segment("slide", Joint.prismatic("s", axis), spatial.translation(0, 0, 0.1)),
            Segment("turn", Joint.revolute("r", (0, 0, 1), origin=(0.2, 0, 0)), spatial.translation(0.3, 0, 0)),
        ]
    )
    T = chain.fk([0.5, np.pi])
    # slide moves by 0.5 along axis; turn rotates the tip (0.3, 0, 0) about the line x = 0.2 by pi -> x = 0.1
    np.testing.assert_allclose(T[:3, 3], 0.5 * axis + [0.1, 0, 0.1], atol=1e-14)


def test_joint_offset_shifts_the_motion():
    a = Chain([Segment("s", Joint.rot_z("j", offset=0.3), spatial.translation(1, 0, 0))])
    b = Chain([Segment("s", Joint.rot_z("j"), spatial.translation(1, 0, 0))])
    np.testing.assert_allclose(a.fk([0.2]), b.fk([0.5]), atol=1e-15)


def test_segment_rejects_a_non_rigid_tip():
    with pytest.raises(InvalidFrameError):
        Segment("bad", Joint.fixed(), np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(ModelError):
        Segment("", Joint.fixed())


def test_joint_rejects_bad_values():
    with pytest.raises(ModelError, match="zero"):
        Joint.revolute("j", (0, 0, 0))
    with pytest.raises(ModelError, match="lower limit"):
        Joint.rot_z("j", lower=1.0, upper=0.0)
    with pytest.raises(ModelError, match="NaN"):
        Joint.revolute("j", (np.nan, 0, 1))
    with pytest.raises(ModelError):
        Joint.rot_z("j", offset=np.inf)


def test_tree_building_errors():
    tree = Tree("base").add_segment(Segment("a", Joint.rot_z("ja")), "base")
    with pytest.raises(UnknownNameError) as e:
        tree.add_segment(Segment("b", Joint.rot_z("jb")), "aa")
    assert "did you mean 'a'" in str(e.value)
    assert isinstance(e.value, KeyError)
    with pytest.raises(DuplicateNameError):
        tree.add_segment(Segment("a", Joint.rot_z("jc")), "base")
    with pytest.raises(DuplicateNameError):
        tree.add_segment(Segment("b", Joint.rot_z("ja")), "a")
    with pytest.raises(DuplicateNameError):
        tree.add_segment(Segment("base"), "a")


def test_tree_chain_between_any_two_segments():
    tree = Tree()
    tree = tree.add_chain(planar_chain(2), "root")
    tree = tree.add_segment(Segment("other", Joint.rot_x("jx"), spatial.translation(0, 0, 1)), "j0")
    q = np.array([0.3, -0.2, 0.9])  # j0, j1, jx
    # chain other -> j1 climbs through jx (reversed) and descends through j1
    ch = tree.chain("j1", base="other")
    assert ch.joint_names == ("jx", "j1") and ch.base_name == "other"
    T_other, T_j1 = tree.fk(q, "other"), tree.fk(q, "j1")
    np.testing.assert_allclose(ch.fk(q[[2, 1]]), spatial.inverse(T_other) @ T_j1, atol=1e-14)
    # and the reverse direction
    back = tree.chain("other", base="j1")
    np.testing.assert_allclose(back.fk(q[[1, 2]]), spatial.inverse(T_j1) @ T_other, atol=1e-14)


def test_tree_names_and_dict(robot):
    q = robot.q_from_dict({"r_elbow": 1.0})
    assert q[robot.joint_names.index("r_elbow")] == 1.0 and np.count_nonzero(q) == 1
    assert robot.q_to_dict(q)["r_elbow"] == 1.0
    with pytest.raises(UnknownNameError, match="r_elbow"):
        robot.q_from_dict({"r_elbo": 1.0})
    with pytest.raises(UnknownNameError, match="r_hand"):
        robot.fk(np.zeros(robot.nq), "r_hnad")
    assert robot.parent_of("r_shoulder_pitch") == "torso_yaw"
    assert set(robot.children_of("torso_yaw")) == {"r_shoulder_pitch", "l_shoulder_pitch", "neck_pitch"}


def test_icub_rejects_unknown_frame():
    with pytest.raises(UnknownNameError, match="webots"):
        icubkin.icub(frame="webot")
