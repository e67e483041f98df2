"""URDF import and export (icubkin.io.urdf): against pinocchio on URDFs nobody here wrote, round trips,
mimic couplings, and hostile or broken files.

Reference URDFs come from wheels that ship them (no network at run time): ``icub-models`` (the
official iCub models) and ``example-robot-data`` (about 70 robots, with continuous, prismatic and
mimic joints). pinocchio (``pin``) is the reference: ``pin.buildModelFromUrdf`` and its frame
placements. Tests that need a missing package skip, naming it.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

import icubkin
from icubkin import Joint, Segment, Tree, spatial
from icubkin.errors import ModelError
from icubkin.io.urdf import (
    AXIS_SUFFIX,
    CoupledTree,
    Coupling,
    UrdfError,
    load_urdf,
    read_urdf,
    save_urdf,
    urdf_string,
)

pytest.importorskip("defusedxml", reason="the URDF reader needs defusedxml")

FB = {"base_x", "base_y", "base_z", "base_yaw", "base_pitch"}


# ----------------------------------------------------------------------------------------------
# reference files
# ----------------------------------------------------------------------------------------------
def _icub_models_files():
    try:
        import icub_models
    except ImportError:
        return []
    return sorted(Path(icub_models.get_model_file(n)) for n in icub_models.get_robot_names())


def _erd_files():
    from importlib import metadata

    try:  # the wheel ships its URDFs as data under cmeel.prefix/share (no Python module)
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return []
    d = Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))
    return sorted(d.rglob("*.urdf")) if d.is_dir() else []


ICUB_FILES = _icub_models_files()
ERD_FILES = _erd_files()
#: example-robot-data's ur3.urdf is an empty <robot> (a xacro stub): no links.
EMPTY = {"ur3.urdf"}
ERD_WITH_LINKS = [p for p in ERD_FILES if p.name not in EMPTY]
MIMIC_FILES = (
    "panda_description/urdf/panda.urdf",
    "pr2_description/urdf/pr2.urdf",
    "baxter_description/urdf/baxter.urdf",
    "tiago_pro_description/robots/tiago_pro.urdf",
)


def _id(p: Path) -> str:
    return "/".join(p.parts[-3:])


def _pin():
    return pytest.importorskip("pinocchio", reason="pinocchio (pip install pin) is the reference")


def _pin_q(pin, model, joint_names, q):
    """pinocchio's configuration for icubkin's q (continuous joints are (cos, sin); free flyer xyz+quat)."""
    qd = dict(zip(joint_names, np.asarray(q, dtype=float)))
    out = pin.neutral(model)
    for i in range(1, model.njoints):
        sn, k, name = model.joints[i].shortname(), model.idx_qs[i], model.names[i]
        if "Mimic" in sn or model.nqs[i] == 0:
            continue
        if sn == "JointModelFreeFlyer":
            out[k : k + 3] = [qd["base_x"], qd["base_y"], qd["base_z"]]
            out[k + 3 : k + 7] = spatial.to_quat(spatial.from_rpy(qd["base_roll"], qd["base_pitch"], qd["base_yaw"]))
        elif model.nqs[i] == 2 and model.nvs[i] == 1:  # unbounded revolute: (cos, sin)
            out[k : k + 2] = [math.cos(qd[name]), math.sin(qd[name])]
        else:
            out[k] = qd[name]
    return out


def _poses(tree, q):
    """All segment poses at one q (fk_all needs nq > 0 in the core; fk works for any nq)."""
    if tree.nq:
        return tree.fk_all(q)
    return np.stack([tree.fk(q, n) for n in tree.segment_names]) if tree.segment_names else np.zeros((0, 4, 4))


def file_links(path) -> list[str]:
    """The names of every ``<link>`` in the URDF file, in file order (duplicates kept, so they show)."""
    from defusedxml import ElementTree

    return [el.get("name") for el in ElementTree.parse(str(path)).getroot().findall("link")]


def pin_difference(path, tree=None, n=12, seed=0, mimic=False, coupled=None, compared=None) -> float:
    """Worst |T_icubkin - T_pinocchio| over every link frame and ``n`` random configurations.

    The root link of a fixed-base tree is compared too (icubkin puts it at the identity). ``compared``, a
    set, receives the names of the links whose poses were compared, so a caller can check none was dropped.
    """
    pin = _pin()
    model = pin.buildModelFromUrdf(str(path), mimic) if mimic else pin.buildModelFromUrdf(str(path))
    data = model.createData()
    subject = coupled if coupled is not None else (tree if tree is not None else load_urdf(path))
    base = subject.tree if coupled is not None else subject
    names = [s for s in subject.segment_names if s not in FB]
    fids = {nm: model.getFrameId(nm, pin.BODY) for nm in names}
    assert all(f < model.nframes for f in fids.values()), "pinocchio lacks a link frame"
    root_fid = None
    if not base.floating_base and model.existFrame(base.root, pin.BODY):
        root_fid = model.getFrameId(base.root, pin.BODY)
    worst = 0.0
    for q in subject.sample_q(n, seed=seed):
        pin.framesForwardKinematics(model, data, _pin_q(pin, model, subject.joint_names, q))
        T = subject.fk_all(q) if coupled is not None else _poses(subject, q)
        for k, nm in enumerate(subject.segment_names):
            if nm in fids:
                worst = max(worst, float(np.abs(data.oMf[fids[nm]].homogeneous - T[k]).max()))
        if root_fid is not None:
            worst = max(worst, float(np.abs(data.oMf[root_fid].homogeneous - np.eye(4)).max()))
    if compared is not None:
        compared.update(fids)
        if root_fid is not None:
            compared.add(base.root)
    return worst


def assert_every_link_compared(path, compared: set) -> None:
    """Each ``<link>`` of the file (names unique) had its pose compared against pinocchio's."""
    links = file_links(path)
    assert len(links) == len(set(links)), f"{path}: duplicate link names"
    assert links, f"{path}: no <link> in the file"
    dropped = sorted(set(links) - compared)
    assert not dropped, f"{path}: {len(dropped)} of {len(links)} links not compared: {dropped[:10]}"
    assert compared <= set(links), f"{path}: compared frames that are not links: {sorted(compared - set(links))}"


# ----------------------------------------------------------------------------------------------
# import against pinocchio
# ----------------------------------------------------------------------------------------------
@pytest.mark.skipif(not ICUB_FILES, reason="icub-models is not installed (pip install icub-models)")
@pytest.mark.parametrize("path", ICUB_FILES, ids=_id)
def test_icub_models_match_pinocchio(path):
    tree = load_urdf(path)
    compared: set[str] = set()
    assert pin_difference(path, tree, compared=compared) <= 1e-9
    assert_every_link_compared(path, compared)


@pytest.mark.skipif(not ERD_FILES, reason="example-robot-data is not installed (pip install example-robot-data)")
@pytest.mark.parametrize("path", ERD_WITH_LINKS, ids=_id)
def test_example_robot_data_match_pinocchio(path):
    compared: set[str] = set()
    assert pin_difference(path, compared=compared) <= 1e-9
    assert_every_link_compared(path, compared)


#: The reference files compared against pinocchio, counted 2026-12-15 (icub-models 3.2.0, example-robot-data
#: 6.0.0): 16 + 68 (ERD's 69 less the empty ur3.urdf) = 84. Fewer means files went missing from the comparison
#: (a wheel's layout changed, a glob stopped matching): a newer wheel may ship more, never fewer.
N_ICUB_FILES = 16
N_ERD_FILES = 68


@pytest.mark.skipif(not ICUB_FILES or not ERD_FILES, reason="icub-models or example-robot-data is not installed")
def test_all_reference_files_are_compared():
    _pin()  # without pinocchio every comparison above skipped
    assert len(ICUB_FILES) >= N_ICUB_FILES, f"icub-models: {len(ICUB_FILES)} URDFs, expected >= {N_ICUB_FILES}"
    n_erd = len(ERD_WITH_LINKS)
    assert n_erd >= N_ERD_FILES, f"example-robot-data: {n_erd} URDFs with links, expected >= {N_ERD_FILES}"
    assert len(ICUB_FILES) + n_erd >= 84


@pytest.mark.skipif(not ERD_FILES, reason="example-robot-data is not installed")
def test_an_empty_robot_is_refused():
    path = next(p for p in ERD_FILES if p.name in EMPTY)
    with pytest.raises(UrdfError, match="no <link>"):
        load_urdf(path)


@pytest.mark.skipif(not ERD_FILES, reason="example-robot-data is not installed")
@pytest.mark.parametrize("rel", MIMIC_FILES)
def test_mimic_coupling_matches_pinocchio_mimic_models(rel):
    """read_urdf's CoupledTree (actuated q) against pinocchio's mimic joints: poses and Jacobians."""
    pin = _pin()
    path = next(p for p in ERD_FILES if str(p).endswith(rel))
    model_u = read_urdf(path)
    assert model_u.mimic and not model_u.coupling.is_identity
    ct = model_u.coupled
    assert ct.nq == ct.tree.nq - len(model_u.mimic)
    compared: set[str] = set()
    assert pin_difference(path, mimic=True, coupled=ct, n=8, compared=compared) <= 1e-9
    assert_every_link_compared(path, compared)
    model = pin.buildModelFromUrdf(str(path), True)
    data = model.createData()
    vcol = {
        model.names[i]: model.idx_vs[i] for i in range(1, model.njoints) if "Mimic" not in model.joints[i].shortname()
    }
    worst = 0.0
    for q in ct.sample_q(4, seed=1):
        pin.computeJointJacobians(model, data, _pin_q(pin, model, ct.joint_names, q))
        pin.framesForwardKinematics(model, data, _pin_q(pin, model, ct.joint_names, q))
        for tip in ct.segment_names[::5]:
            J = ct.jacobian(q, tip)
            Jp = pin.getFrameJacobian(model, data, model.getFrameId(tip, pin.BODY), pin.LOCAL_WORLD_ALIGNED)
            worst = max(worst, float(np.abs(J - Jp[:, [vcol[n] for n in ct.joint_names]]).max()))
    assert worst <= 1e-9


# ----------------------------------------------------------------------------------------------
# semantics on small files
# ----------------------------------------------------------------------------------------------
def _robot(joints: str, links=("a", "b", "c")) -> str:
    return "<robot name='t'>" + "".join(f"<link name='{n}'/>" for n in links) + joints + "</robot>"


def _joint(name, jtype, parent, child, extra=""):
    return f"<joint name='{name}' type='{jtype}'><parent link='{parent}'/><child link='{child}'/>{extra}</joint>"


def test_rpy_is_fixed_axis_roll_pitch_yaw_and_axes_are_normalised():
    r, p, y = 0.3, -0.7, 1.9
    text = _robot(
        _joint(
            "j",
            "revolute",
            "a",
            "b",
            f"<origin xyz='0.1 -0.2 0.3' rpy='{r} {p} {y}'/><axis xyz='0 0 2'/>"
            "<limit lower='-1' upper='1' effort='1' velocity='1'/>",
        ),
        links=("a", "b"),
    )
    tree = load_urdf(text)
    R = spatial.rot_z(y) @ spatial.rot_y(p) @ spatial.rot_x(r)
    T0 = spatial.translation(0.1, -0.2, 0.3) @ R
    for q in (0.0, 0.4, -0.9):
        assert np.allclose(tree.fk(np.array([q]), "b"), T0 @ spatial.rot_z(q), atol=1e-15)
    assert tree.root == "a" and tree.joint_names == ("j",)
    assert tuple(tree.lower) == (-1.0,) and tuple(tree.upper) == (1.0,)


def test_default_axis_is_x_continuous_is_unlimited_prismatic_slides():
    text = _robot(
        _joint("c", "continuous", "a", "b")
        + _joint(
            "p", "prismatic", "b", "c", "<axis xyz='0 1 0'/><limit lower='0' upper='0.2' effort='1' velocity='1'/>"
        )
    )
    tree = load_urdf(text)
    assert tree.lower[0] == -math.inf and tree.upper[0] == math.inf
    q = np.array([0.5, 0.1])
    assert np.allclose(tree.fk(q, "b"), spatial.rot_x(0.5), atol=1e-15)
    assert np.allclose(tree.fk(q, "c"), spatial.rot_x(0.5) @ spatial.translation(0, 0.1, 0), atol=1e-15)


def test_floating_root_joint_becomes_the_floating_base_and_matches_pinocchio(tmp_path):
    text = (
        "<robot name='f'><link name='world'/><link name='body'/><link name='arm'/>"
        + _joint("free", "floating", "world", "body")
        + _joint(
            "j",
            "revolute",
            "body",
            "arm",
            "<origin xyz='0 0 0.5'/><axis xyz='0 1 0'/><limit lower='-2' upper='2' effort='1' velocity='1'/>",
        )
        + "</robot>"
    )
    m = read_urdf(text)
    assert m.tree.floating_base and m.tree.root == "body" and m.world == "world"
    assert m.tree.joint_names[:6] == icubkin.Tree("x", floating_base=True).joint_names
    path = tmp_path / "f.urdf"
    path.write_text(text)
    assert pin_difference(path, m.tree) <= 1e-9
    # export then import keeps the floating base
    again = load_urdf(urdf_string(m.tree))
    assert again.floating_base and again.segment_names == m.tree.segment_names
    q = m.tree.sample_q(20, seed=3)
    assert np.abs(again.fk_all(q) - m.tree.fk_all(q)).max() <= 1e-12


def test_floating_joint_ok_only_as_the_roots_single_joint():
    assert load_urdf(_robot(_joint("f", "floating", "a", "b") + _joint("g", "fixed", "b", "c"))).floating_base
    with pytest.raises(UrdfError, match="floating"):
        load_urdf(_robot(_joint("g", "fixed", "a", "b") + _joint("f", "floating", "b", "c")))
    with pytest.raises(UrdfError, match="floating"):
        load_urdf(_robot(_joint("f", "floating", "a", "b", "<origin xyz='1 0 0'/>") + _joint("g", "fixed", "b", "c")))


def test_geometry_is_read_only_when_asked():
    text = (
        "<robot name='g'><link name='a'><visual><origin xyz='0 0 0.1'/><geometry><mesh filename='package://x/y.dae' "
        "scale='1 2 3'/></geometry></visual><collision><geometry><cylinder radius='0.1' length='0.4'/></geometry>"
        "</collision></link></robot>"
    )
    assert read_urdf(text).geometry is None
    geo = read_urdf(text, geometry=True).geometry["a"]
    assert [(g.role, g.kind) for g in geo] == [("visual", "mesh"), ("collision", "cylinder")]
    assert geo[0].filename == "package://x/y.dae" and geo[0].size == (1.0, 2.0, 3.0)
    assert geo[0].origin[2, 3] == 0.1 and geo[1].size == (0.1, 0.4)


# ----------------------------------------------------------------------------------------------
# couplings
# ----------------------------------------------------------------------------------------------
def test_mimic_chains_resolve_and_cycles_are_refused():
    lim = "<limit lower='-1' upper='1' effort='1' velocity='1'/>"
    text = _robot(
        _joint("j1", "revolute", "a", "b", lim)
        + _joint("j2", "revolute", "b", "c", lim + "<mimic joint='j3' multiplier='2' offset='0.1'/>")
        + _joint("j3", "revolute", "c", "d", lim + "<mimic joint='j1' multiplier='-0.5' offset='0.2'/>"),
        links=("a", "b", "c", "d"),
    )
    m = read_urdf(text)
    c = m.coupling
    assert c.actuated == ("j1",)
    q = np.array([0.3])
    assert np.allclose(c.full(q), [0.3, 2 * (-0.5 * 0.3 + 0.2) + 0.1, -0.5 * 0.3 + 0.2])
    assert np.allclose(c.actuated_from_full(c.full(q)), q)
    with pytest.raises(ModelError, match="breaks the coupling"):
        c.actuated_from_full(np.array([0.3, 0.0, 0.0]))
    # Jacobian of the coupled tree = finite differences of its poses
    ct, h = m.coupled, 1e-6
    J = ct.jacobian(q, "d")
    dp = (ct.fk(q + h, "d")[:3, 3] - ct.fk(q - h, "d")[:3, 3]) / (2 * h)
    assert np.allclose(J[:3, 0], dp, atol=1e-8)
    cyc = text.replace("<mimic joint='j1'", "<mimic joint='j2'")
    with pytest.raises(UrdfError, match="cycle"):
        read_urdf(cyc)
    assert load_urdf(cyc).nq == 3  # load_urdf ignores mimics, as pinocchio does by default
    missing = text.replace("<mimic joint='j1'", "<mimic joint='nope'")
    with pytest.raises(UrdfError, match="nope"):
        read_urdf(missing)


def test_coupling_validates_its_shapes():
    tree = load_urdf(_robot(_joint("j", "continuous", "a", "b"), links=("a", "b")))
    with pytest.raises(icubkin.ShapeError):
        Coupling(tree.joint_names, ("u",), np.ones((2, 1)))
    with pytest.raises(ModelError):
        CoupledTree(tree, Coupling(("other",), ("u",), np.ones((1, 1))))
    assert Coupling.identity(tree).is_identity


# ----------------------------------------------------------------------------------------------
# export -> import
# ----------------------------------------------------------------------------------------------
def _random_tree(seed=0) -> Tree:
    """A tree with every joint type, offsets, off-axis tips, and branches."""
    rng = np.random.default_rng(seed)
    tree = Tree("base")
    names = ["base"]
    for k in range(14):
        parent = names[rng.integers(len(names))]
        F = spatial.from_axis_angle(rng.normal(size=3), rng.normal(size=3) * 0.2)
        kind = k % 4
        if kind == 0:
            j = Joint.revolute(
                f"r{k}", rng.normal(size=3), rng.normal(size=3) * 0.1, lower=-1.0, upper=1.5, offset=rng.normal()
            )
        elif kind == 1:
            j = Joint.prismatic(f"p{k}", rng.normal(size=3), lower=-0.1, upper=0.2, offset=0.05)
        elif kind == 2:
            j = Joint.revolute(f"c{k}", rng.normal(size=3), rng.normal(size=3) * 0.1)
        else:
            j = Joint.fixed(f"f{k}")
        tree = tree.add_segment(Segment(f"s{k}", j, F), parent)
        names.append(f"s{k}")
    return tree


def _assert_same(a: Tree, b: Tree, n=100, tol=1e-12):
    assert b.segment_names == a.segment_names
    assert b.joint_names == a.joint_names
    assert b.root == a.root and b.floating_base == a.floating_base
    assert [b.parent_of(s) for s in b.segment_names] == [a.parent_of(s) for s in a.segment_names]
    assert np.array_equal(b.lower, a.lower) and np.array_equal(b.upper, a.upper)
    for q in (a.sample_q(n, seed=11), np.zeros((1, a.nq))):
        assert np.abs(b.fk_all(q) - a.fk_all(q)).max() <= tol


@pytest.mark.parametrize(
    "make",
    [
        lambda: icubkin.icub(),
        lambda: icubkin.icub(frame="webots", floating_base=True),
        lambda: _random_tree(0),
        lambda: _random_tree(1),
    ],
    ids=["seed-icub", "seed-icub-webots-floating", "random-0", "random-1"],
)
def test_export_then_import_is_the_identity(make, tmp_path):
    tree = make()
    path = tmp_path / "m.urdf"
    text = save_urdf(tree, path)
    assert path.read_text() == text
    _assert_same(tree, load_urdf(path))
    # without geometry too
    _assert_same(tree, load_urdf(urdf_string(tree, geometry=False)))


def test_export_of_an_imported_urdf_is_the_identity():
    if not ICUB_FILES:
        pytest.skip("icub-models is not installed")
    tree = load_urdf(next(p for p in ICUB_FILES if "iCubGazeboV2_5" in str(p)))
    text = urdf_string(tree)
    assert AXIS_SUFFIX not in text  # URDF links are on their joint axes: no extra links
    _assert_same(tree, load_urdf(text))


def test_exported_files_load_in_pinocchio_with_the_same_poses(tmp_path):
    for k, tree in enumerate((icubkin.icub(), _random_tree(2))):
        path = tmp_path / f"e{k}.urdf"
        save_urdf(tree, path)
        assert pin_difference(path, load_urdf(path)) <= 1e-9
        # the axis links are plain extra frames for pinocchio; the segments' poses are the tree's
        assert pin_difference(path, tree) <= 1e-9


def test_export_writes_limits_geometry_and_flags_inertials_as_estimates():
    text = urdf_string(icubkin.icub(), name="iCub")
    assert "INERTIALS ARE ESTIMATES" in text
    m = read_urdf(text, geometry=True)
    kinds = {g.kind for gs in m.geometry.values() for g in gs}
    assert {"sphere", "cylinder", "box"} <= kinds
    assert {g.role for gs in m.geometry.values() for g in gs} == {"visual", "collision"}
    assert 'lower="' in text and "<inertial>" in text and 'name="iCub"' in text


def test_coupled_tree_export_writes_mimic_rows_and_notes_the_rest():
    lim = "<limit lower='-1' upper='1' effort='1' velocity='1'/>"
    text = _robot(
        _joint("j1", "revolute", "a", "b", lim)
        + _joint("j2", "revolute", "b", "c", lim + "<mimic joint='j1' multiplier='2' offset='0.1'/>")
    )
    m = read_urdf(text)
    again = read_urdf(urdf_string(m.coupled))
    assert again.mimic == {"j2": ("j1", 2.0, 0.1)}
    from icubkin.robots.icub.ikin import build_ikin

    out = urdf_string(build_ikin("v2.5"))
    assert "COUPLING NOT EXPRESSIBLE" in out and "eyes_vergence" in out


def test_unlimited_prismatic_joints_cannot_be_written():
    tree = Tree("a").add_segment(Segment("b", Joint.prismatic("p")), "a")
    with pytest.raises(UrdfError, match="unlimited"):
        urdf_string(tree)


# ----------------------------------------------------------------------------------------------
# hostile and broken input: a clear icubkin error, quickly
# ----------------------------------------------------------------------------------------------
BOMB = (
    "<?xml version='1.0'?><!DOCTYPE lolz [<!ENTITY lol 'lol'>"
    + "".join(f"<!ENTITY lol{i} '{'&lol%s;' % ('' if i == 1 else i - 1) * 10}'>" for i in range(1, 10))
    + "]><robot name='&lol9;'><link name='a'/></robot>"
)
XXE = (
    "<?xml version='1.0'?><!DOCTYPE r [<!ENTITY x SYSTEM 'file:///etc/passwd'>]>"
    "<robot name='&x;'><link name='a'/></robot>"
)


def _quick(fn, *args, limit=1.0, **kw):
    t0 = time.perf_counter()
    try:
        fn(*args, **kw)
    finally:
        assert time.perf_counter() - t0 < limit, "took too long"


@pytest.mark.parametrize(
    "text, match",
    [
        (BOMB, "entit"),
        (XXE, "entit"),
        ("<robot name='x'><link name='a'/>", "well-formed"),
        ("<notarobot/>", "not <robot>"),
        (_robot(_joint("j", "fixed", "a", "b") + _joint("k", "fixed", "b", "a"), links=("a", "b")), "cycle"),
        (
            _robot(_joint("j", "fixed", "a", "b") + _joint("k", "fixed", "b", "c") + _joint("m", "fixed", "c", "b")),
            "two parent",
        ),
        (_robot(_joint("j", "fixed", "b", "c") + _joint("k", "fixed", "c", "b")), "cycle"),
        (_robot(_joint("j", "fixed", "a", "b") + _joint("k", "fixed", "zz", "c")), "parent link 'zz'"),
        (_robot(_joint("j", "fixed", "a", "b") + _joint("k", "fixed", "b", "missing")), "child link 'missing'"),
        (_robot(_joint("j", "fixed", "a", "b")), "2 root links"),
        (_robot(_joint("j", "fixed", "a", "b", "<origin xyz='0 nan 0'/>"), links=("a", "b")), "NaN"),
        (_robot(_joint("j", "fixed", "a", "b", "<origin xyz='0 0 0' rpy='0 inf 0'/>"), links=("a", "b")), "NaN"),
        (_robot(_joint("j", "fixed", "a", "b", "<origin xyz='0 0'/>"), links=("a", "b")), "expected 3"),
        (_robot(_joint("j", "fixed", "a", "b", "<origin xyz='0 0 1_0'/>"), links=("a", "b")), "not a number"),
        (_robot(_joint("j", "revolute", "a", "b", "<axis xyz='0 0 0'/>"), links=("a", "b")), "zero axis"),
        (_robot(_joint("j", "revolute", "a", "b", "<limit lower='1' upper='-1'/>"), links=("a", "b")), "above"),
        (_robot(_joint("j", "planar", "a", "b"), links=("a", "b")), "planar"),
        (_robot(_joint("j", "weird", "a", "b"), links=("a", "b")), "type 'weird'"),
        ("<robot name='x'><link name='a'/><link name='a'/></robot>", "two links"),
        (_robot(_joint("j", "fixed", "a", "b") + _joint("j", "fixed", "b", "c")), "two joints"),
        ("<robot xmlns:xacro='http://www.ros.org/wiki/xacro'><xacro:macro name='m'/><link name='a'/></robot>", "xacro"),
    ],
)
def test_broken_and_hostile_input_gives_a_clear_error_quickly(text, match):
    with pytest.raises(UrdfError, match=match):
        _quick(load_urdf, text)


def test_an_entity_bomb_is_refused_before_expansion():
    t0 = time.perf_counter()
    with pytest.raises(UrdfError, match="refused"):
        read_urdf(BOMB.encode())
    assert time.perf_counter() - t0 < 1.0


def test_a_50_mb_file_is_refused_quickly(tmp_path):
    path = tmp_path / "big.urdf"
    with open(path, "wb") as fh:
        fh.write(b"<robot name='big'>")
        fh.write(b"<!--" + b"x" * (50 * 1024 * 1024) + b"-->")
        fh.write(b"<link name='a'/></robot>")
    t0 = time.perf_counter()
    with pytest.raises(UrdfError, match="above the limit"):
        load_urdf(path)
    with pytest.raises(UrdfError, match="above the limit"):
        load_urdf(b"<robot>" + b" " * (11 * 1024 * 1024) + b"</robot>")
    assert time.perf_counter() - t0 < 1.0
    # the limit is a parameter
    assert load_urdf("<robot name='s'><link name='a'/></robot>", max_bytes=100).root == "a"
    with pytest.raises(UrdfError, match="above the limit"):
        load_urdf("<robot name='s'><link name='a'/></robot>", max_bytes=10)


def test_missing_files_and_wrong_types_are_clear(tmp_path):
    with pytest.raises(UrdfError, match="no such URDF file"):
        load_urdf(tmp_path / "nope.urdf")
    with pytest.raises(UrdfError, match="not a file"):
        load_urdf(tmp_path)
    with pytest.raises(UrdfError, match="path, XML text or bytes"):
        load_urdf(42)


def test_errors_are_icubkin_model_errors():
    with pytest.raises(icubkin.ModelError):
        load_urdf(BOMB)
    with pytest.raises(ValueError):
        load_urdf(BOMB)


# ----------------------------------------------------------------------------------------------
# command line (icubkin.cli_model)
# ----------------------------------------------------------------------------------------------
def test_cli_export_then_info(tmp_path, capsys):
    from icubkin.cli import main

    out = tmp_path / "icub.urdf"
    assert main(["export-urdf", "--version", "v2.5", "-o", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    tree = load_urdf(out)
    assert "r_hand" in tree.segment_names and "l_eye_pan" in tree.joint_names
    assert main(["info", str(out)]) == 0
    text = capsys.readouterr().out
    assert "r_shoulder_pitch" in text and "chains" in text and "-95.5" in text
    assert main(["info", str(out), "--json"]) == 0
    import json

    data = json.loads(capsys.readouterr().out)
    assert data["root"] == "root" and any("r_hand" in c["tips"] for c in data["chains"])


def test_cli_bad_input_exits_2_with_one_line(tmp_path, capsys):
    from icubkin.cli import main

    bad = tmp_path / "bad.urdf"
    bad.write_text(BOMB)
    assert main(["info", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("icubkin: error:") and err.count("\n") == 1
    assert main(["info", str(tmp_path / "missing.urdf")]) == 2
    assert "no such URDF file" in capsys.readouterr().err
    assert main(["export-urdf", "-o", str(tmp_path / "no" / "dir" / "x.urdf")]) == 2
    assert "cannot write" in capsys.readouterr().err


def test_cli_register_extends_the_builtin_info(tmp_path, capsys):
    """Wired into icubkin.cli's parser, `info` keeps its old behaviour and takes a FILE."""
    from icubkin import cli

    parser = cli.build_parser()
    args = parser.parse_args(["info"])
    assert args.func(args) == 0 and "seed's 2008 tables" in capsys.readouterr().out
    out = tmp_path / "m.urdf"
    args = parser.parse_args(["export-urdf", "-o", str(out)])
    assert args.func(args) == 0
    args = parser.parse_args(["info", str(out)])
    assert args.func(args) == 0 and "r_wrist_yaw" in capsys.readouterr().out
