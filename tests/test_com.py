"""The centre of mass and its Jacobian: against pinocchio on real URDFs, by hand, and by finite differences."""

from __future__ import annotations

import importlib.util
import pickle
import sys
from pathlib import Path

import numpy as np
import pytest

import icubkin
from icubkin import Chain, Inertia, Joint, ModelError, NonFiniteError, Segment, ShapeError, Tree

pin = pytest.importorskip("pinocchio")
pytest.importorskip("icub_models")

COM_TOL, JAC_TOL = 1e-12, 1e-10
N_CONF = 100  # bench/bench_com.py runs 1,000 on V2_5


def _refs():
    name = "icubkin_bench_com_refs"
    if name not in sys.modules:
        path = Path(__file__).resolve().parents[1] / "bench" / "com_refs.py"
        spec = importlib.util.spec_from_file_location(name, path)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
    return sys.modules[name]


def _official():
    from icubkin.robots.icub.official import icub_urdf_file

    return str(icub_urdf_file("iCubGazeboV2_5"))


# (label, URDF path getter, floating bases to test)
ROBOTS = [
    ("iCubGazeboV2_5", _official, (False, True)),
    ("iCubGazeboV2_7", lambda: str(__import__("icub_models").get_model_file("iCubGazeboV2_7")), (False,)),
    ("ur5", lambda: _refs().erd_urdf("ur_description/urdf/ur5_robot.urdf"), (False,)),  # root link 'world'
    ("panda", lambda: _refs().erd_urdf("panda_description/urdf/panda.urdf"), (False, True)),
    ("talos", lambda: _refs().erd_urdf("talos_data/robots/talos_full_v2.urdf"), (False, True)),
]
CASES = [(label, get, fb) for label, get, fbs in ROBOTS for fb in fbs]


@pytest.mark.parametrize(
    ("label", "get", "floating"), CASES, ids=[f"{c[0]}-{'floating' if c[2] else 'fixed'}" for c in CASES]
)
def test_mass_com_and_jacobian_equal_pinocchios(label, get, floating):
    refs = _refs()
    path = get()
    tree = icubkin.load_urdf(path, floating_base=floating)
    ref = refs.PinCom(path, tree.joint_names, floating)
    assert tree.mass == pytest.approx(ref.mass, abs=1e-12)
    Q = refs.random_q(tree, N_CONF, seed=7)
    ec, ej = refs.max_errors(tree, ref, Q)
    assert ec <= COM_TOL, f"{label}: CoM off by {ec:.3g} m"
    assert ej <= JAC_TOL, f"{label}: CoM Jacobian off by {ej:.3g}"
    # one configuration at a time gives the same numbers as the batch
    for b in range(3):
        np.testing.assert_array_equal(tree.com(Q[b]), tree.com(Q)[b])
        np.testing.assert_array_equal(tree.com_jacobian(Q[b]), tree.com_jacobian(Q)[b])


def test_icub_gazebo_v2_5_weighs_33_06_kg_with_either_base():
    fixed = icubkin.icub_urdf()
    floating = icubkin.icub_urdf(floating_base=True)
    assert fixed.mass == pytest.approx(33.0616727, abs=1e-9)
    assert floating.mass == pytest.approx(fixed.mass, abs=1e-12)
    assert round(fixed.mass, 2) == 33.06
    assert icubkin.mass(icubkin.compile(fixed)) == fixed.mass
    # pinocchio's free-flyer model (which counts the root link) agrees
    pm = pin.buildModelFromUrdf(_official(), pin.JointModelFreeFlyer())
    assert pin.computeTotalMass(pm) == pytest.approx(fixed.mass, abs=1e-12)
    # the base frame is named, and with a floating base the CoM follows the base pose
    assert icubkin.compile(floating).base_name == "world"
    q = np.zeros(floating.nq)
    q[:3] = (0.5, -0.25, 1.0)
    np.testing.assert_allclose(floating.com(q), fixed.com(np.zeros(fixed.nq)) + q[:3], rtol=0, atol=1e-15)


def test_the_official_model_has_its_meshes_resolved_to_files():
    from icubkin.robots.icub.official import icub_urdf_model, official_names

    assert "iCubGazeboV2_5" in official_names()
    um = icub_urdf_model()
    meshes = [g.filename for shapes in um.geometry.values() for g in shapes if g.kind == "mesh"]
    assert len(meshes) > 50  # a visual and a collision mesh per body (76 in icub-models 3.2)
    assert all(Path(f).is_absolute() and Path(f).is_file() for f in meshes)
    with pytest.raises(icubkin.UnknownNameError, match="iCubGazeboV2_5"):
        icubkin.icub_urdf("iCubGazeboV9")


def test_a_missing_icub_models_says_the_pip_command(monkeypatch):
    import builtins

    from icubkin.robots.icub import official

    real = builtins.__import__

    def no_icub_models(name, *args, **kwargs):
        if name == "icub_models":
            raise ImportError("No module named 'icub_models'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_icub_models)
    with pytest.raises(icubkin.IcubkinError, match="pip install icub-models"):
        official.icub_urdf_file("iCubGazeboV2_5")


# --- without pinocchio: hand-made bodies, finite differences, shapes and inputs -----------------
def _arm() -> Tree:
    """root (2 kg) -- revolute a (1 kg) -- fixed tool (0.5 kg) ; root -- prismatic p (3 kg) -- revolute b."""
    a = Segment("a", Joint.revolute("ja", (0, 0, 1), (0.1, 0, 0)), _frame((0.3, 0, 0)), Inertia(1.0, (0.15, 0.02, 0)))
    tool = Segment("tool", Joint.fixed("jt"), _frame((0.1, 0, 0.05), rz=0.5), Inertia(0.5, (0.0, 0.01, 0.02)))
    p = Segment("p", Joint.prismatic("jp", (0, 1, 0)), _frame((0, 0, 0.2)), Inertia(3.0, (0, 0, 0.1)))
    b = Segment("b", Joint.revolute("jb", (1, 1, 0)), _frame((0, 0.2, 0)), Inertia(0.7, (0.05, 0.1, 0.0)))
    tree = Tree("root", root_inertia=Inertia(2.0, (0.0, 0.0, -0.05)))
    return tree.add_segment(a, "root").add_segment(tool, "a").add_segment(p, "root").add_segment(b, "p")


def _frame(p, rz=0.0):
    T = np.eye(4)
    c, s = np.cos(rz), np.sin(rz)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = p
    return T


def _by_hand(tree: Tree, q) -> np.ndarray:
    """The mass-weighted mean of every body's CoM, from all-segment FK."""
    poses = tree.fk_all(q)
    total = tree.root_inertia.mass if tree.root_inertia else 0.0
    h = total * (tree.root_inertia.com if tree.root_inertia else np.zeros(3))
    for seg, T in zip(tree.segments, poses):
        if seg.inertia is not None:
            h = h + seg.inertia.mass * (T[:3, :3] @ seg.inertia.com + T[:3, 3])
            total += seg.inertia.mass
    return h / total


def test_com_is_the_mass_weighted_mean_of_the_bodies_and_the_jacobian_its_derivative(rng):
    tree = _arm()
    assert tree.mass == pytest.approx(2.0 + 1.0 + 0.5 + 3.0 + 0.7, abs=1e-15)
    for _ in range(20):
        q = rng.uniform(-2, 2, tree.nq)
        np.testing.assert_allclose(tree.com(q), _by_hand(tree, q), rtol=0, atol=1e-15)
        J = tree.com_jacobian(q)
        h = 1e-6
        fd = np.column_stack(
            [(_by_hand(tree, q + h * e) - _by_hand(tree, q - h * e)) / (2 * h) for e in np.eye(tree.nq)]
        )
        np.testing.assert_allclose(J, fd, rtol=0, atol=1e-9)
        Jc, c = icubkin.com_jacobian(tree.model, q, with_com=True)
        np.testing.assert_array_equal(Jc, J)
        np.testing.assert_array_equal(c, tree.com(q))


def test_shapes_batches_and_input_checks():
    tree = _arm()
    n = tree.nq
    Q = np.linspace(-1, 1, 2 * 5 * n).reshape(2, 5, n)
    assert tree.com(Q).shape == (2, 5, 3)
    assert tree.com_jacobian(Q).shape == (2, 5, 3, n)
    assert tree.com(Q[:0, 0]).shape == (0, 3)
    np.testing.assert_array_equal(tree.com(Q)[1, 3], tree.com(Q[1, 3]))
    np.testing.assert_array_equal(tree.com(Q[1, 3].tolist()), tree.com(Q[1, 3]))
    np.testing.assert_array_equal(tree.com(Q[:, 3, :][1]), tree.com(np.asfortranarray(Q[:, 3])[1]))
    with pytest.raises(ShapeError, match=r"\(\.\.\., 3\)"):
        tree.com(np.zeros(n + 1))
    with pytest.raises(ShapeError):
        tree.com_jacobian(np.zeros((4, n - 1)))
    bad = np.zeros(n)
    bad[1] = np.nan
    with pytest.raises(NonFiniteError, match="jp"):
        tree.com(bad)
    with pytest.raises(NonFiniteError):
        tree.com_jacobian(np.stack([np.zeros(n), bad]))
    with pytest.raises(ModelError, match="carries no mass"):
        Chain([Segment("x", Joint.rot_z("j"))]).com(np.zeros(1))


def test_a_chain_carries_the_bodies_of_its_segments_and_a_climbing_chain_its_parents():
    tree = _arm()
    down = tree.chain("tool")  # root -> a -> tool: bodies a and tool, not the root's
    assert down.mass == pytest.approx(1.5, abs=1e-15)
    q = np.array([0.4])
    full = np.array([0.4, 0.0, 0.0])  # ja, jp, jb
    T = tree.fk_all(full)
    assert tree.segment_names == ("a", "tool", "p", "b")
    expect = (
        1.0 * (T[0, :3, :3] @ (0.15, 0.02, 0) + T[0, :3, 3]) + 0.5 * (T[1, :3, :3] @ (0, 0.01, 0.02) + T[1, :3, 3])
    ) / 1.5
    np.testing.assert_allclose(down.com(q), expect, rtol=0, atol=1e-15)
    # tool -> a -> root -> p -> b: the reversed segments carry a's body and the root's; then p and b
    across = tree.chain("b", base="tool")
    assert across.mass == pytest.approx(1.0 + 2.0 + 3.0 + 0.7, abs=1e-15)
    q3 = np.array([0.3, 0.05, -0.7])
    assert across.joint_names == tree.joint_names == ("ja", "jp", "jb")
    T = tree.fk_all(q3)
    Tinv = np.linalg.inv(T[1])  # the tool's frame is the chain's base frame
    bodies = [
        (1.0, T[0], (0.15, 0.02, 0)),
        (2.0, np.eye(4), (0, 0, -0.05)),
        (3.0, T[2], (0, 0, 0.1)),
        (0.7, T[3], (0.05, 0.1, 0)),
    ]
    h = sum(m * (Tinv @ (F @ np.r_[c, 1.0]))[:3] for m, F, c in bodies)
    np.testing.assert_allclose(across.com(q3), h / 6.7, rtol=0, atol=1e-14)


def test_models_with_inertias_pickle_and_keep_their_masses():
    tree = _arm()
    back = pickle.loads(pickle.dumps(tree))
    assert back.mass == tree.mass and back.root_inertia == tree.root_inertia
    q = np.array([0.1, 0.2, 0.3])
    np.testing.assert_array_equal(back.com(q), tree.com(q))
    model = pickle.loads(pickle.dumps(icubkin.compile(tree)))
    np.testing.assert_array_equal(icubkin.com(model, q), tree.com(q))


# --- masses for the DH models, from the matching official URDF ------------------------------------
def test_the_dh_models_take_the_matching_urdfs_masses():
    from icubkin.robots.icub import build_ikin, ikin_tree
    from icubkin.robots.icub.masses import MATCHING, transfer_masses, with_official_masses

    u = icubkin.icub_urdf(MATCHING["v2.5"])
    t = transfer_masses(ikin_tree("v2.5"), u)
    assert t.tree.mass == pytest.approx(u.mass, abs=1e-12)
    assert t.unmapped == {} and set(t.massless) == {"eyes_tilt", "l_eye_pan", "r_eye_pan"}
    assert len(t.mapped) == u.nq
    # at q = 0 the CoM is the URDF's (in the iCub root frame, which is the URDF's root_link here)
    np.testing.assert_allclose(t.tree.com(np.zeros(t.tree.nq)), u.com(np.zeros(u.nq)), rtol=0, atol=1e-12)
    # elsewhere each body follows its DH segment: the CoM stays within the kinematics' centimetre
    rng = np.random.default_rng(3)
    cols = [t.tree.joint_names.index(n) for n in u.joint_names]
    for _ in range(20):
        qu = rng.uniform(np.maximum(u.lower, -3), np.minimum(u.upper, 3))
        qd = np.zeros(t.tree.nq)
        qd[cols] = qu
        assert np.linalg.norm(t.tree.com(qd) - u.com(qu)) < 0.005
    # the seed's model and a coupled iKin tree; a floating base keeps the root body on the root segment
    seed = with_official_masses(icubkin.icub(), "seed")
    assert seed.mass == pytest.approx(icubkin.icub_urdf("iCubLisboa01").mass, abs=1e-12)
    coupled = with_official_masses(build_ikin("v2"), "v2")
    assert coupled.tree.mass == pytest.approx(icubkin.icub_urdf("iCubGenova03").mass, abs=1e-12)
    floating = transfer_masses(ikin_tree("v2.5", floating_base=True), u).tree
    assert floating.mass == pytest.approx(u.mass, abs=1e-12)
    q = np.zeros(floating.nq)
    q[:3] = (0.1, 0.2, 0.3)
    np.testing.assert_allclose(floating.com(q), u.com(np.zeros(u.nq)) + q[:3], rtol=0, atol=1e-12)
    with pytest.raises(ModelError, match="no official URDF matches"):
        with_official_masses(icubkin.icub(), "v9")


def test_docs_inertia_tables_are_fresh():
    path = Path(__file__).resolve().parents[1] / "docs" / "tools" / "inertia_table.py"
    spec = importlib.util.spec_from_file_location("inertia_table", path)
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    assert gen.main(["--check"]) == 0, "docs/inertia.md is stale: run docs/tools/inertia_table.py --write"
