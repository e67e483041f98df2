"""icubkin against Orocos KDL (Debian's python3-pykdl), the external oracle.

KDL's tree is built by ``tests/oracle/kdl_oracle.py`` straight from the printed
tables, independently of icubkin's builder, and evaluated once per module in a
``/usr/bin/python3`` subprocess (PyKDL is built against Debian's numpy 1.24, not
the virtual environment's numpy 2). Configurations go over as ``.npy`` files in
icubkin's ``joint_names`` order; the oracle maps them onto KDL's joints by name.

Without PyKDL the module is skipped, unless the environment variable ``CI`` is
set: CI installs python3-pykdl, so there it fails instead.
"""

from __future__ import annotations

import json
import os
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

import icubkin

# slow: the oracle's PyKDL run takes 7-12 s and runs once per xdist worker (17 s of CPU under -n 2, a third of
# the quick subset's time); `pytest -m "not slow"` leaves it to the full run.
pytestmark = pytest.mark.slow

HERE = Path(__file__).resolve().parent
ORACLE = HERE / "oracle" / "kdl_oracle.py"
TABLES = HERE.parent / "src" / "icubkin" / "robots" / "icub" / "tables.py"
SYSTEM_PYTHON = "/usr/bin/python3"

FRAMES = ("root", "seed", "webots")
TIPS = ("r_hand", "l_hand", "r_foot", "l_foot", "head", "r_eye", "l_eye")
BASED = (("torso_yaw", "r_hand"), ("r_hand", "l_hand"), ("l_foot", "r_foot"))
N_RANDOM = 1000
SEEDS = {"root": 20090101, "seed": 20090102, "webots": 20090103}
# Bounds about 100x the worst difference measured (2026-12-15, numba 0.68.1, x86-64), so that a regression
# (a wrong frame, a lost digit in a constant) fails while noise (another libm, FMA contraction) passes:
# FK against KDL, max |icubkin - KDL| over every pose entry: 1.49e-15 (seed frame, chain l_hand based at r_hand);
# Jacobians against KDL: 1.49e-15 (same chain). The tree-vs-chain checks of each library against itself
# measured 0.0 (bit-identical) and share these bounds; T_base^-1 T_tip vs the based chain measured 1.44e-15.
FK_TOL = 2e-13
JAC_TOL = 2e-13

# The seed's printed results (Figures 6.1, 6.2), as printed: webots frame.
# See _printed for the tolerance each printed number gets.
FIG_6_1_KDL = (
    ("6.71e-17", "2.96e-16", "-1", "0.0941161"),
    ("0.27559", "-0.961275", "-2.4e-16", "0.0636638"),
    ("-0.961275", "-0.27559", "-1.39e-16", "-0.201513"),
)
FIG_6_1_MATLAB = (
    ("0.0", "0.0", "-1.0", "0.09411608"),
    ("0.27559", "-0.96128", "-0.0", "0.06366380"),
    ("-0.96128", "-0.27559", "-0.0", "-0.20151324"),
)
FIG_6_1_WEBOTS_CUBE = ("0.0941161", "0.0636638", "-0.201513")
FIG_6_2_KDL = (  # (c) KDL's chain and (d) KDL's tree end-effector frame, printed identical
    ("1.25e-16", "6.87e-17", "-1", "-0.0941161"),
    ("0.27559", "-0.961275", "-3.17e-17", "0.0636638"),
    ("-0.961275", "-0.27559", "-1.39e-16", "-0.201513"),
)
FIG_6_2_WEBOTS_CUBE = ("-0.0941161", "0.0636638", "-0.201513")
# The seed's section 5.1: KDL::Frame(Rotation::Rotation(0,0,-1, 1,0,0, 0,-1,0)), the torso's base for Webots.
SEED_WEBOTS_BASE_ROTATION = ((0, 0, -1), (1, 0, 0), (0, -1, 0))


def _printed(values, sig: int) -> tuple[np.ndarray, np.ndarray]:
    """Printed numbers -> (values, tolerances).

    A number is trusted to half a unit of its last printed decimal and of its
    ``sig``-th significant digit, whichever is finer (KDL prints with C++'s
    default 6 significant digits and drops trailing zeros, so "-1" is -1.00000;
    Matlab's ``format short g`` keeps 5). Zeros and the round-off printed like
    "6.71^{-17}" are taken as 0 within 1e-12.
    """
    vals, tols = [], []
    for s in np.ravel(values):
        v = float(s)
        if "e" in s or v == 0.0:
            vals.append(0.0)
            tols.append(1e-12)
            continue
        decimals = len(s.split(".")[1]) if "." in s else 0
        tol = min(0.5 * 10.0**-decimals, 0.5 * 10.0 ** (np.floor(np.log10(abs(v))) - (sig - 1)))
        vals.append(v)
        tols.append(tol + 1e-15)
    shape = np.shape(values)
    return np.array(vals).reshape(shape), np.array(tols).reshape(shape)


def _assert_printed(actual, printed, what, sig=6):
    expected, tol = _printed(printed, sig)
    actual = np.asarray(actual, dtype=np.float64)
    err = np.abs(actual - expected)
    assert np.all(err <= tol), f"{what}: got\n{actual}\nexpected (as printed)\n{expected}\nerror/tolerance\n{err / tol}"


def _assert_close(actual, expected, tol, what):
    actual = np.asarray(actual, dtype=np.float64)
    expected = np.asarray(expected, dtype=np.float64)
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} vs KDL's {expected.shape}"
    err = np.abs(actual - expected)
    worst = float(err.max()) if err.size else 0.0
    if not worst <= tol:  # also catches NaN
        where = np.unravel_index(int(np.nanargmax(err)), err.shape)
        pytest.fail(
            f"{what}: max abs difference {worst:.3e} > {tol:.0e} at index {where}: "
            f"icubkin {actual[where]!r} vs oracle {expected[where]!r}"
        )
    return worst


# --- the oracle run, once per module --------------------------------------------------------
@dataclass
class Oracle:
    data: dict
    meta: dict
    q: dict  # case name -> (N, nq) in icubkin's joint_names order
    frame_of: dict
    robots: dict = field(default_factory=dict)


def _pykdl_problem() -> str | None:
    if not Path(SYSTEM_PYTHON).exists():
        return f"{SYSTEM_PYTHON} does not exist"
    try:
        r = subprocess.run(
            [SYSTEM_PYTHON, "-c", "import PyKDL"], capture_output=True, text=True, timeout=120, check=False
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{SYSTEM_PYTHON} -c 'import PyKDL' could not run: {exc}"
    if r.returncode != 0:
        return f"{SYSTEM_PYTHON} -c 'import PyKDL' failed: {r.stderr.strip().splitlines()[-1:]}"
    return None


def _figure_q(robot, values: dict) -> np.ndarray:
    return robot.q_from_dict(values)[None, :]


@pytest.fixture(scope="module")
def oracle(tmp_path_factory) -> Oracle:
    problem = _pykdl_problem()
    if problem is not None:
        msg = f"KDL oracle unavailable ({problem}); install Debian's python3-pykdl"
        if os.environ.get("CI"):
            pytest.fail(f"{msg}: CI is set, so the oracle tests must run", pytrace=False)
        pytest.skip(msg)
    work = tmp_path_factory.mktemp("kdl_oracle")
    robots = {f: icubkin.icub(frame=f) for f in FRAMES}
    names = robots["root"].joint_names
    for f in FRAMES:
        assert robots[f].joint_names == names, f"joint order differs between frames root and {f}"
    cases, qs, frame_of = [], {}, {}

    def add(name, frame, Q):
        Q = np.ascontiguousarray(Q, dtype=np.float64)
        path = work / f"{name}.npy"
        np.save(path, Q)
        cases.append({"name": name, "frame": frame, "q": str(path)})
        qs[name] = Q
        frame_of[name] = frame

    for f in FRAMES:
        r = robots[f]
        Q = r.sample_q(N_RANDOM, seed=SEEDS[f])
        # plus the zero configuration and both limit corners
        add(f, f, np.vstack([Q, np.zeros(r.nq), r.lower, r.upper]))
    w = robots["webots"]
    add("fig_6_1", "webots", _figure_q(w, {"r_elbow": 1.85}))
    add("fig_6_2_chain", "webots", _figure_q(w, {"l_elbow": 1.85}))
    add("fig_6_2_tree", "webots", _figure_q(w, {"l_elbow": 1.85, "r_elbow": 0.1}))
    request = {
        "tables": str(TABLES),
        "joint_names": list(names),
        "tips": list(TIPS),
        "based_chains": [list(b) for b in BASED],
        "cases": cases,
    }
    req_path = work / "request.json"
    req_path.write_text(json.dumps(request))
    out_path, meta_path = work / "kdl.npz", work / "kdl_meta.json"
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}  # keep the venv out
    proc = subprocess.run(
        [SYSTEM_PYTHON, str(ORACLE), str(req_path), str(out_path), str(meta_path)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=str(work),
        env=env,
        check=False,
    )
    if proc.returncode != 0:
        pytest.fail(f"the KDL oracle failed (rc {proc.returncode}):\n{proc.stderr[-4000:]}", pytrace=False)
    with np.load(out_path) as npz:
        data = {k: npz[k] for k in npz.files}
    meta = json.loads(meta_path.read_text())
    return Oracle(data, meta, qs, frame_of, robots)


def _cols(robot, names) -> list[int]:
    index = {n: i for i, n in enumerate(robot.joint_names)}
    return [index[n] for n in names]


# --- the oracle's own build: structure and the seed's printed results -------------------------
def test_oracle_webots_base_is_the_seeds_printed_frame(oracle):
    """The torso's fixed base segment for Webots is the seed's printed KDL::Frame (section 5.1)."""
    T = oracle.data["fig_6_1|tree_fk|torso_base"][0]
    np.testing.assert_array_equal(T[:3, :3], np.array(SEED_WEBOTS_BASE_ROTATION, float))
    np.testing.assert_array_equal(T[:3, 3], np.zeros(3))


@pytest.mark.parametrize("source", ["chain", "tree"])
def test_oracle_reproduces_figure_6_1(oracle, source):
    """Figure 6.1: webots frame, q = 0 but r_elbow = 1.85; KDL's frame, Matlab's frame, the Webots cube."""
    T = oracle.data[f"fig_6_1|{source}_fk|r_hand"][0]
    _assert_printed(T[:3], FIG_6_1_KDL, f"KDL {source} FK of r_hand vs Figure 6.1(b)")
    _assert_printed(T[:3], FIG_6_1_MATLAB, f"KDL {source} FK of r_hand vs Figure 6.1(c)", sig=5)
    _assert_printed(T[:3, 3], FIG_6_1_WEBOTS_CUBE, f"KDL {source} FK of r_hand vs Figure 6.1(d)")


def test_oracle_reproduces_figure_6_2(oracle):
    """Figure 6.2: the left arm's chain (l_elbow = 1.85) and the tree (also r_elbow = 0.1) agree and match."""
    chain = oracle.data["fig_6_2_chain|chain_fk|l_hand"][0]
    tree = oracle.data["fig_6_2_tree|tree_fk|l_hand"][0]
    _assert_close(tree, chain, FK_TOL, "KDL tree vs chain FK of l_hand (Figure 6.2 c, d)")
    for T, what in ((chain, "(c) chain"), (tree, "(d) tree")):
        _assert_printed(T[:3], FIG_6_2_KDL, f"KDL {what} FK of l_hand vs Figure 6.2")
        _assert_printed(T[:3, 3], FIG_6_2_WEBOTS_CUBE, f"KDL {what} FK of l_hand vs Figure 6.2(e)")


def test_icubkin_reproduces_figures_6_1_and_6_2(oracle):
    w = oracle.robots["webots"]
    T = w.fk(oracle.q["fig_6_1"][0], "r_hand")
    _assert_printed(T[:3], FIG_6_1_KDL, "icubkin FK of r_hand vs Figure 6.1(b)")
    _assert_printed(T[:3, 3], FIG_6_1_WEBOTS_CUBE, "icubkin FK of r_hand vs Figure 6.1(d)")
    for case in ("fig_6_2_chain", "fig_6_2_tree"):
        T = w.fk(oracle.q[case][0], "l_hand")
        _assert_printed(T[:3], FIG_6_2_KDL, f"icubkin FK of l_hand ({case}) vs Figure 6.2")
        _assert_printed(T[:3, 3], FIG_6_2_WEBOTS_CUBE, f"icubkin FK of l_hand ({case}) vs Figure 6.2(e)")


@pytest.mark.parametrize("frame", FRAMES)
def test_same_joints_and_tree_shape_as_kdl(oracle, frame):
    """Same moving joints and segments (KDL has five extra fixed base segments); same parents."""
    robot, m = oracle.robots[frame], oracle.meta["frames"][frame]
    base_segments = set(m["base_segments"])
    assert sorted(m["joint_names"]) == sorted(robot.joint_names)
    assert m["tree_nr_of_joints"] == robot.nq == 37
    assert set(m["segments"]) == set(robot.segment_names) | base_segments
    assert not base_segments & set(robot.segment_names)
    for s in robot.segment_names:
        p = m["parents"][s]
        while p in base_segments:  # icubkin folds these fixed frames into the next segment
            p = m["parents"][p]
        assert p == robot.parent_of(s), f"parent of {s}: KDL {p}, icubkin {robot.parent_of(s)}"


@pytest.mark.parametrize("frame", FRAMES)
def test_limits_are_the_tables(oracle, frame):
    robot, limits = oracle.robots[frame], oracle.meta["frames"][frame]["limits"]
    assert set(limits) == set(robot.joint_names)
    lo = np.array([limits[n][0] for n in robot.joint_names])
    up = np.array([limits[n][1] for n in robot.joint_names])
    np.testing.assert_allclose(robot.lower, lo, rtol=0, atol=1e-15)
    np.testing.assert_allclose(robot.upper, up, rtol=0, atol=1e-15)
    Q = oracle.q[frame]
    assert Q.shape == (N_RANDOM + 3, robot.nq)
    within = np.delete(Q, N_RANDOM, axis=0)  # all rows but q = 0 (the elbows' ranges exclude 0)
    assert np.all(within >= lo) and np.all(within <= up), "sampled configurations leave the tables' limits"
    assert np.all(np.ptp(Q[:N_RANDOM], axis=0) > 0.5 * (up - lo)), "samples do not spread over the ranges"


# --- FK -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("frame", FRAMES)
def test_tree_fk_of_every_segment(oracle, frame):
    """fk_all and fk of every segment against KDL's tree FK, in the root of the tree."""
    robot, Q = oracle.robots[frame], oracle.q[frame]
    all_poses = robot.fk_all(Q)
    assert all_poses.shape == (len(Q), len(robot.segment_names), 4, 4)
    for k, s in enumerate(robot.segment_names):
        kdl = oracle.data[f"{frame}|tree_fk|{s}"]
        _assert_close(all_poses[:, k], kdl, FK_TOL, f"[{frame}] fk_all[{s}] vs KDL tree FK")
        _assert_close(robot.fk(Q, s), kdl, FK_TOL, f"[{frame}] fk(q, {s!r}) vs KDL tree FK")


@pytest.mark.parametrize("tip", TIPS)
@pytest.mark.parametrize("frame", FRAMES)
def test_chain_fk_of_tip(oracle, frame, tip):
    """Chains root -> tip against the seed-style KDL chain (ChainFkSolverPos_recursive)."""
    robot, Q = oracle.robots[frame], oracle.q[frame]
    kdl = oracle.data[f"{frame}|chain_fk|{tip}"]
    chain = robot.chain(tip)
    kdl_joints = oracle.meta["frames"][frame]["chains"][tip]["joints"]
    assert list(chain.joint_names) == kdl_joints, "joint order along the chain differs from KDL's"
    _assert_close(chain.fk(Q[:, _cols(robot, chain.joint_names)]), kdl, FK_TOL, f"[{frame}] chain({tip!r}).fk vs KDL")
    _assert_close(robot.fk(Q, tip), kdl, FK_TOL, f"[{frame}] fk(q, {tip!r}) vs KDL chain FK")


# --- Jacobians ----------------------------------------------------------------------------------
@pytest.mark.parametrize("tip", TIPS)
@pytest.mark.parametrize("frame", FRAMES)
def test_chain_jacobian_of_tip(oracle, frame, tip):
    """chain(tip).jacobian against ChainJntToJacSolver (tip reference point, base frame)."""
    robot, Q = oracle.robots[frame], oracle.q[frame]
    chain = robot.chain(tip)
    kdl = oracle.data[f"{frame}|chain_jac|{tip}"]
    assert list(chain.joint_names) == oracle.meta["frames"][frame]["chains"][tip]["joints"]
    J = chain.jacobian(Q[:, _cols(robot, chain.joint_names)])
    assert np.abs(kdl).max() > 0.1  # the oracle computed something
    _assert_close(J, kdl, JAC_TOL, f"[{frame}] chain({tip!r}).jacobian vs KDL ChainJntToJacSolver")


@pytest.mark.parametrize("tip", TIPS)
@pytest.mark.parametrize("frame", FRAMES)
def test_tree_jacobian_of_tip(oracle, frame, tip):
    """Tree.jacobian (all nq columns, zero off the path) against KDL's tree Jacobian."""
    robot, Q = oracle.robots[frame], oracle.q[frame]
    kdl = oracle.data[f"{frame}|tree_jac|{tip}"]
    J = robot.jacobian(Q, tip)
    assert J.shape == (len(Q), 6, robot.nq)
    _assert_close(J, kdl, JAC_TOL, f"[{frame}] jacobian(q, {tip!r}) vs KDL tree Jacobian")


# --- tree vs chain, each library against itself -------------------------------------------------
@pytest.mark.parametrize("tip", TIPS)
@pytest.mark.parametrize("frame", FRAMES)
def test_icubkin_tree_equals_chain(oracle, frame, tip):
    robot, Q = oracle.robots[frame], oracle.q[frame]
    chain = robot.chain(tip)
    cols = _cols(robot, chain.joint_names)
    Qc = Q[:, cols]
    T_tree = robot.fk(Q, tip)
    _assert_close(chain.fk(Qc), T_tree, FK_TOL, f"[{frame}] icubkin chain vs tree FK of {tip}")
    _assert_close(
        robot.fk_all(Q)[:, robot.segment_names.index(tip)], T_tree, FK_TOL, f"[{frame}] icubkin fk_all vs fk of {tip}"
    )
    for k, s in enumerate(chain.segment_names):
        _assert_close(chain.fk_all(Qc)[:, k], robot.fk(Q, s), FK_TOL, f"[{frame}] icubkin chain.fk_all[{s}] vs tree")
    J_tree = robot.jacobian(Q, tip)
    _assert_close(J_tree[..., cols], chain.jacobian(Qc), JAC_TOL, f"[{frame}] icubkin tree vs chain Jacobian of {tip}")
    off = np.setdiff1d(np.arange(robot.nq), cols)
    assert np.all(J_tree[..., off] == 0.0), "tree Jacobian columns off the path must be zero"


@pytest.mark.parametrize("tip", TIPS)
@pytest.mark.parametrize("frame", FRAMES)
def test_kdl_tree_equals_chain(oracle, frame, tip):
    """The oracle agrees with itself: Tree.getChain route vs the chain built segment by segment."""
    robot = oracle.robots[frame]
    d = oracle.data
    _assert_close(d[f"{frame}|tree_fk|{tip}"], d[f"{frame}|chain_fk|{tip}"], FK_TOL, f"[{frame}] KDL tree vs chain FK")
    cols = _cols(robot, oracle.meta["frames"][frame]["chains"][tip]["joints"])
    _assert_close(
        d[f"{frame}|tree_jac|{tip}"][..., cols],
        d[f"{frame}|chain_jac|{tip}"],
        JAC_TOL,
        f"[{frame}] KDL tree vs chain Jacobian",
    )


# --- chains whose base is not the root (KDL's Tree::getChain) -----------------------------------
@pytest.mark.parametrize("base,tip", BASED, ids=[f"{b}-{t}" for b, t in BASED])
@pytest.mark.parametrize("frame", FRAMES)
def test_chain_with_base_against_kdl_getchain(oracle, frame, base, tip):
    robot, Q = oracle.robots[frame], oracle.q[frame]
    key = f"{base}>{tip}"
    info = oracle.meta["frames"][frame]["based"][key]
    base_segments = set(oracle.meta["frames"][frame]["base_segments"])
    chain = robot.chain(tip, base=base)
    assert list(chain.joint_names) == info["joints"], "joints (and their order) differ from KDL's getChain"
    if (base, tip) == ("torso_yaw", "r_hand"):
        assert chain.nq == 7
    # KDL's getChain may hold extra fixed base segments; every icubkin segment is in it, in order
    kdl_segments = info["segments"]
    assert set(kdl_segments) - set(chain.segment_names) <= base_segments
    idx = [kdl_segments.index(s) for s in chain.segment_names]
    assert idx == sorted(idx)
    Qc = Q[:, _cols(robot, chain.joint_names)]
    limits = oracle.meta["frames"][frame]["limits"]
    np.testing.assert_allclose(chain.lower, [limits[n][0] for n in chain.joint_names], rtol=0, atol=1e-15)
    np.testing.assert_allclose(chain.upper, [limits[n][1] for n in chain.joint_names], rtol=0, atol=1e-15)

    what = f"[{frame}] chain({tip!r}, base={base!r})"
    _assert_close(chain.fk(Qc), oracle.data[f"{frame}|based_fk|{key}"], FK_TOL, f"{what}.fk")
    kdl_all = oracle.data[f"{frame}|based_fk_all|{key}"]
    _assert_close(chain.fk_all(Qc), kdl_all[:, idx], FK_TOL, f"{what}.fk_all")
    kdl_J = oracle.data[f"{frame}|based_jac|{key}"]
    assert np.abs(kdl_J).max() > 0.1
    _assert_close(chain.jacobian(Qc), kdl_J, JAC_TOL, f"{what}.jacobian")
    # and the relative pose agrees with the tree: T_base^-1 T_tip
    T_rel = np.linalg.inv(robot.fk(Q, base)) @ robot.fk(Q, tip)
    _assert_close(chain.fk(Qc), T_rel, FK_TOL, f"{what}.fk vs T_base^-1 T_tip")
