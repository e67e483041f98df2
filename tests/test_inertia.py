"""Rigid-body inertias: validation, frames, merging (the folding of fixed links), URDF in and out, pickling."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest

import icubkin
from icubkin import Inertia, Joint, ModelError, Segment, Tree, UrdfError
from icubkin.io.urdf import load_urdf, read_urdf, urdf_string
from icubkin.model.inertia import InertiaWarning
from icubkin.model.massmodel import fold_fixed_tree

pytest.importorskip("defusedxml", reason="the URDF reader needs defusedxml")


def _box(m, a, b, c):
    """A solid box's tensor about its centre [kg m^2]."""
    return np.diag([m * (b * b + c * c), m * (a * a + c * c), m * (a * a + b * b)]) / 12.0


def _rz(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


# --- validation ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((-1.0,), "mass must be finite and >= 0"),
        ((float("nan"),), "mass must be finite"),
        (("heavy",), "mass must be a number"),
        ((1.0, (0, 0)), "centre of mass must be 3 finite numbers"),
        ((1.0, (0, 0, np.inf)), "centre of mass must be 3 finite numbers"),
        ((1.0, None, np.eye(2)), "finite 3x3"),
        ((1.0, None, [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]), "not symmetric"),
        ((1.0, None, np.diag([1.0, 1.0, -0.5])), "not positive semi-definite"),
        ((1.0, None, np.diag([0.1, 0.1, 1.0])), "triangle"),
    ],
)
def test_an_impossible_inertia_is_refused_with_what_is_wrong(args, message):
    with pytest.raises(ModelError, match=message) as info:
        Inertia(*args, what="link 'x'")
    assert isinstance(info.value, icubkin.IcubkinError)
    assert "link 'x'" in str(info.value)


def test_checks_tolerate_rounding_and_unchecked_tensors_say_their_problem():
    # a point mass written with an ixz of 1e-20 (example-robot-data's iCub does this)
    Inertia(0.2675, (0.008, 0, 0.0553), [[0, 0, 1.35e-20], [0, 0, 0], [1.35e-20, 0, 0]])
    # a thin rod: I1 + I2 = I3 exactly, and a rounding below it by a part in 10^8
    Inertia(1.0, None, np.diag([0.5, 0.5, 1.0 + 1e-8]))
    odd = Inertia(1.0, None, np.diag([0.1, 0.1, 1.0]), check=False)
    assert "triangle" in odd.problem()
    assert Inertia(2.0, None, _box(2.0, 0.1, 0.2, 0.3)).problem() is None


def test_inertias_are_immutable_comparable_and_pickle():
    a = Inertia(1.5, (0.1, 0.2, 0.3), _box(1.5, 0.1, 0.2, 0.3))
    with pytest.raises(AttributeError):
        a.mass = 2.0
    with pytest.raises(ValueError):
        a.com[0] = 1.0
    assert pickle.loads(pickle.dumps(a)) == a
    assert a != Inertia(1.5, (0.1, 0.2, 0.31), _box(1.5, 0.1, 0.2, 0.3))
    assert hash(pickle.loads(pickle.dumps(a))) == hash(a)
    assert icubkin.model.inertia.RigidBodyInertia is Inertia


# --- frames and merging ----------------------------------------------------------------------------
def test_transformed_moves_the_com_and_rotates_the_tensor():
    I0 = _box(2.0, 0.1, 0.2, 0.4)
    a = Inertia(2.0, (0.1, 0.0, 0.0), I0)
    T = np.eye(4)
    T[:3, :3] = _rz(np.pi / 2)
    T[:3, 3] = (1.0, 2.0, 3.0)
    b = a.transformed(T)
    np.testing.assert_allclose(b.com, (1.0, 2.1, 3.0), atol=1e-15)
    # a quarter turn about z swaps the x and y moments
    np.testing.assert_allclose(np.diag(b.rotational), np.diag(I0)[[1, 0, 2]], atol=1e-15)
    back = b.transformed(np.linalg.inv(T))
    assert back.isclose(a, atol=1e-15)


def test_two_bodies_merge_by_the_parallel_axis_theorem():
    m1, m2 = 2.0, 1.0
    c1, c2 = np.array([0.0, 0.0, 0.0]), np.array([0.3, 0.0, 0.0])
    I1, I2 = _box(m1, 0.1, 0.1, 0.1), _box(m2, 0.05, 0.05, 0.05)
    merged = Inertia(m1, c1, I1) + Inertia(m2, c2, I2)
    c = (m1 * c1 + m2 * c2) / 3.0
    assert merged.mass == 3.0
    np.testing.assert_allclose(merged.com, c, atol=1e-16)
    d1, d2 = c1 - c, c2 - c
    by_hand = I1 + I2 + m1 * (d1 @ d1 * np.eye(3) - np.outer(d1, d1)) + m2 * (d2 @ d2 * np.eye(3) - np.outer(d2, d2))
    np.testing.assert_allclose(merged.rotational, by_hand, atol=1e-16)
    # about the frame origin: the same body, whichever way it is summed
    np.testing.assert_allclose(
        merged.about_origin(), Inertia(m1, c1, I1).about_origin() + Inertia(m2, c2, I2).about_origin(), atol=1e-16
    )


# --- URDF: reading, folding fixed links, writing ------------------------------------------------------
_FIXED_CHILD = """<robot name="r">
  <link name="base"/>
  <link name="arm">
    <inertial><origin xyz="0.1 0 0" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <link name="tool">
    <inertial><origin xyz="0 0.05 0" rpy="0 0 1.5707963267948966"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0025"/></inertial>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="f" type="fixed"><parent link="arm"/><child link="tool"/><origin xyz="0.4 0 0" rpy="0 0 0"/></joint>
</robot>"""


def test_a_fixed_child_link_folds_into_its_parent_as_the_merged_body_by_hand():
    tree = load_urdf(_FIXED_CHILD)
    tool = tree.segment("tool").inertia
    # the inertial frame's yaw of 90 degrees swaps ixx and iyy in the link frame
    np.testing.assert_allclose(np.diag(tool.rotational), (0.002, 0.001, 0.0025), atol=1e-18)
    model = icubkin.compile(tree)
    segs, parents, base = fold_fixed_tree(model)
    assert [s.name for s in segs] == ["arm"] and parents == [-1] and base is None
    merged = segs[0].inertia
    # by hand, in the arm's frame: the tool's CoM is at (0.4, 0.05, 0)
    m = 2.5
    c = (2.0 * np.array([0.1, 0, 0]) + 0.5 * np.array([0.4, 0.05, 0])) / m
    d_arm, d_tool = np.array([0.1, 0, 0]) - c, np.array([0.4, 0.05, 0]) - c

    def shift(mass, d):
        return mass * (d @ d * np.eye(3) - np.outer(d, d))

    I = np.diag([0.01, 0.02, 0.02]) + shift(2.0, d_arm) + np.diag([0.002, 0.001, 0.0025]) + shift(0.5, d_tool)
    assert merged.mass == pytest.approx(m, abs=1e-15)
    np.testing.assert_allclose(merged.com, c, atol=1e-16)
    np.testing.assert_allclose(merged.rotational, I, atol=1e-16)
    # and the CoM of the tree is that body's, turned by the joint and raised by 0.2 m
    q = np.array([0.7])
    np.testing.assert_allclose(tree.com(q), _rz(0.7) @ c + (0, 0, 0.2), atol=1e-16)
    assert tree.mass == pytest.approx(2.5, abs=1e-15)


def test_fixed_links_on_the_root_join_the_root_body():
    text = _FIXED_CHILD.replace('<parent link="arm"/><child link="tool"/>', '<parent link="base"/><child link="tool"/>')
    text = text.replace(
        '<link name="base"/>',
        '<link name="base"><inertial><mass value="3"/>'
        '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>',
    )
    tree = load_urdf(text)
    assert tree.root_inertia.mass == 3.0
    segs, _, base = fold_fixed_tree(icubkin.compile(tree))
    assert base.mass == pytest.approx(3.5, abs=1e-15)
    np.testing.assert_allclose(base.com, 0.5 * np.array([0.4, 0.05, 0.0]) / 3.5, atol=1e-16)
    assert tree.mass == pytest.approx(5.5, abs=1e-15)


def test_bad_inertials_name_the_link():
    bad_mass = _FIXED_CHILD.replace('<mass value="2.0"/>', '<mass value="-2.0"/>')
    with pytest.raises(UrdfError, match=r"link 'arm'.*mass must be finite and >= 0"):
        load_urdf(bad_mass)
    with pytest.raises(UrdfError, match=r"link 'arm'.*not a number"):
        load_urdf(_FIXED_CHILD.replace('<mass value="2.0"/>', '<mass value="two"/>'))
    odd = _FIXED_CHILD.replace('iyy="0.02" iyz="0" izz="0.02"', 'iyy="0.02" iyz="0" izz="0.5"')
    with pytest.warns(InertiaWarning, match=r"link 'arm'.*triangle"):
        tree = load_urdf(odd)
    assert tree.segment("arm").inertia.rotational[2, 2] == 0.5  # kept as written, as pinocchio does
    with pytest.raises(UrdfError, match=r"link 'arm'.*triangle"):
        load_urdf(odd, strict_inertia=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_urdf(_FIXED_CHILD)  # a sound file warns nothing


def test_save_urdf_writes_the_models_inertias_and_estimates_only_the_rest():
    tree = load_urdf(_FIXED_CHILD).add_segment(Segment("tip", Joint.rot_x("k"), np.eye(4)), "tool")
    text = urdf_string(tree)
    assert "Inertials of 2 links are the model's own" in text
    assert "INERTIALS ARE ESTIMATES for 1 links (tip)" in text
    back = read_urdf(text).tree
    for name in ("arm", "tool"):
        assert back.segment(name).inertia.isclose(tree.segment(name).inertia, atol=1e-15)
    assert back.segment("tip").inertia is not None  # the estimate
    # without geometry the model's inertias are still written, and nothing is estimated
    bare = read_urdf(urdf_string(tree, geometry=False)).tree
    assert bare.segment("tool").inertia.isclose(tree.segment("tool").inertia, atol=1e-15)
    assert bare.segment("tip").inertia is None


def test_dh_segments_with_inertias_survive_export_and_import():
    """A DH segment's joint axis misses its frame: the exporter writes an axis link; the import folds it back."""
    seg = Segment("s", Joint.rot_z("j"), icubkin.spatial.dh(0.1, 0.5, 0.05, 0.0), Inertia(1.2, (0.01, 0.02, 0.03)))
    tree = Tree("root", root_inertia=Inertia(4.0, (0, 0, -0.1))).add_segment(seg, "root")
    back = read_urdf(urdf_string(tree)).tree
    assert back.segment_names == ("s",)
    assert back.segment("s").inertia.isclose(seg.inertia, atol=1e-15)
    assert back.root_inertia.isclose(tree.root_inertia, atol=1e-15)
    q = np.array([0.9])
    np.testing.assert_allclose(back.com(q), tree.com(q), atol=1e-15)


# --- segments and trees keep their masses --------------------------------------------------------
def test_segments_and_trees_carry_inertias_through_pickling_and_rebuilding():
    body = Inertia(1.0, (0.1, 0, 0), _box(1.0, 0.2, 0.05, 0.05))
    seg = Segment("a", Joint.rot_z("j"), np.eye(4), body)
    assert seg.mass == 1.0 and "1 kg" in repr(seg)
    assert Segment("b").mass == 0.0 and Segment("b").inertia is None
    again = pickle.loads(pickle.dumps(seg))
    assert again.inertia == body and again.name == "a"
    # a segment without inertia pickles as before (three arguments)
    assert len(Segment("b").__reduce__()[1]) == 3
    assert seg.transformed(np.eye(4)).inertia is body  # the tip frame is the same frame
    with pytest.raises(ModelError, match="inertia must be an Inertia"):
        Segment("c", None, None, 1.0)
    tree = Tree("root", root_inertia=Inertia(2.0)).add_segment(seg, "root")
    assert tree.add_segment(Segment("x"), "a").root_inertia == Inertia(2.0)
    assert pickle.loads(pickle.dumps(tree)).root_inertia == Inertia(2.0)
    floating = Tree("root", floating_base=True, root_inertia=Inertia(2.0))
    assert floating.segment("root").inertia == Inertia(2.0) and floating.mass == 2.0
    assert Tree("root").mass == 0.0
