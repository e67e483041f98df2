"""Hostile input at every public entry point (issue 11, section 6), by hypothesis.

Each case draws a *recipe* (a dtype, a shape, a kind of bad value, a seed) and builds the input
with numpy from it, so that drawing stays cheap and 10^5 cases fit in CI's time. Every call must
either raise an :class:`~icubkin.errors.IcubkinError` subclass, or return a finite, honest answer:
finite arrays of the right shape, and an IK ``success`` only where the errors recomputed with FK
are within the tolerances. Anything else (another exception, NaN or infinity in an answer, a
hang, an abort) fails the test.

``ICUBKIN_FUZZ_EXAMPLES`` scales the number of examples (default: the sum of ``DEFAULT_EXAMPLES``,
about 33,000 examples, each making several calls: about 100,000 calls at the entry points), shared
by the tests in the proportions of ``DEFAULT_EXAMPLES``. The runs are derandomized (the same cases
on every run, no example database), so a failure in CI is a failure on every machine.
"""

from __future__ import annotations

import os
import warnings

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import icubkin
from icubkin import spatial
from icubkin.errors import IcubkinError
from icubkin.ik.position import weighted_errors
from icubkin.ik.result import pose_errors
from icubkin.io.urdf import urdf_string

#: examples per test by default: together about 33,000 examples making about 100,000 calls at the entry
#: points in about 70 s on a 2-core machine (the IK solves cost the most; KDL's methods are Python loops)
DEFAULT_EXAMPLES = {
    "kinematics": 11000,
    "views": 4000,
    "jointset": 5000,
    "spatial": 5000,
    "ik_velocity": 2500,
    "ik_default": 2000,
    "ik_kdl": 400,
    "out": 2000,
    "urdf": 1200,
    "describe": 1500,
}
_DEFAULT_TOTAL = sum(DEFAULT_EXAMPLES.values())
TOTAL = int(os.environ.get("ICUBKIN_FUZZ_EXAMPLES", str(_DEFAULT_TOTAL)))


def fuzz(name: str):
    return settings(
        max_examples=max(1, round(DEFAULT_EXAMPLES[name] * TOTAL / _DEFAULT_TOTAL)),
        deadline=None,
        database=None,
        derandomize=True,
        suppress_health_check=list(HealthCheck),
    )


ROBOT = icubkin.icub()
TREE = icubkin.compile(ROBOT)
CHAIN = ROBOT.chain("r_hand")
CHAIN_MODEL = icubkin.compile(CHAIN)
TIPS = ("r_hand", "l_hand", "head", "l_foot")
nan, inf = float("nan"), float("inf")

# --- recipes ----------------------------------------------------------------------------------------------

DTYPES = ["float64", "float32", "float16", "int64", "int8", "uint8", "bool", "complex", "object", "str", "list"]
VALUES = ["normal", "nan", "inf", "-inf", "huge", "1e300", "tiny", "zero", "none", "bigint"]
recipes = st.tuples(
    st.sampled_from(DTYPES),
    st.sampled_from(VALUES),
    st.lists(st.integers(0, 3), max_size=3),  # batch shape
    st.integers(-2, 2),  # the last axis: n + this (0 = right)
    st.integers(0, 2**32 - 1),
    st.booleans(),  # a non-contiguous view
)


def build(recipe, n: int, scale: float = 1.0):
    """The array (or list) a recipe describes: batch shape + (n + delta,)."""
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # casting NaN to int, say: the point is the odd array
        return _build(recipe, n, scale)


def _build(recipe, n: int, scale: float):
    dtype, value, batch, delta, seed, strided = recipe
    rng = np.random.default_rng(seed)
    shape = tuple(batch) + (max(n + delta, 0),)
    a = rng.uniform(-2.0, 2.0, size=shape) * scale
    if a.size:
        flat = a.reshape(-1)
        k = rng.integers(0, a.size)
        flat[k] = {"nan": nan, "inf": inf, "-inf": -inf, "huge": 1e300 * rng.choice([-1, 1]), "1e300": 1e300}.get(
            value, flat[k]
        )
        if value == "tiny":
            a *= 1e-300
        if value == "zero":
            a[...] = 0.0
    if strided and a.ndim:
        a = np.repeat(a, 2, axis=-1)[..., ::2]
    if dtype == "list" or value in ("none", "bigint"):
        out = a.tolist()
        if value in ("none", "bigint") and a.size:
            cell = out
            while isinstance(cell, list) and isinstance(cell[0], list):
                cell = cell[0]
            if isinstance(cell, list):
                cell[0] = None if value == "none" else 10**400
        return out
    if dtype == "complex":
        return a + 1j * rng.uniform(size=shape)[..., : a.shape[-1]]
    if dtype == "object":
        return a.astype(object)
    if dtype == "str":
        return a.astype(str)
    return a.astype(dtype) if dtype != "float64" else a


def check_finite(x, shape=None):
    arr = np.asarray(x)
    assert arr.dtype.kind in "fiub", arr.dtype
    assert np.all(np.isfinite(arr)), "a NaN or infinity in an answer"
    if shape is not None:
        assert arr.shape == shape, (arr.shape, shape)


CALLS = [0]  # entry-point calls made (for the count in the report)


def attempt(call, *args, **kwargs):
    """``call(...)``, or None when it raised an IcubkinError (any other exception fails the test)."""
    CALLS[0] += 1
    try:
        return call(*args, **kwargs)
    except IcubkinError:
        return None


def batch_of(q, n: int):
    """The batch shape of a q the call accepted (a valid one has n columns)."""
    a = np.asarray(q, dtype=np.float64)
    assert a.shape[-1] == n
    return a.shape[:-1]


# --- kinematics: fk, jacobian, fk_all over a compiled model ----------------------------------------------------


@fuzz("kinematics")
@given(recipe=recipes, which=st.sampled_from(["chain", "tree"]), tip=st.sampled_from(TIPS + ("root", "bogus")))
def test_kinematics_free_functions(recipe, which, tip):
    model = CHAIN_MODEL if which == "chain" else TREE
    tip = None if which == "chain" else tip
    q = build(recipe, model.nq)
    T = attempt(icubkin.fk, model, q, tip)
    if T is not None:
        batch = batch_of(q, model.nq)
        check_finite(T, batch + (4, 4))
        check_finite(icubkin.jacobian(model, q, tip), batch + (6, model.nq))
        J, T2 = icubkin.jacobian(model, q, tip, with_pose=True)
        check_finite(J, batch + (6, model.nq))
        np.testing.assert_allclose(T2, T, atol=1e-12)
        check_finite(icubkin.fk_all(model, q), batch + (model.nsegments, 4, 4))
    else:  # refused here: refused (never crashes) by the others too
        attempt(icubkin.jacobian, model, q, tip)
        attempt(icubkin.jacobian, model, q, tip, with_pose=True)
        attempt(icubkin.fk_all, model, q)


@fuzz("views")
@given(recipe=recipes, tip=st.sampled_from(TIPS + ("root", "bogus", 3, None)), data=st.booleans())
def test_friendly_views(recipe, tip, data):
    q = build(recipe, CHAIN.nq)
    T = attempt(CHAIN.fk, q)
    if T is not None:
        check_finite(T, batch_of(q, CHAIN.nq) + (4, 4))
        check_finite(CHAIN.jacobian(q), batch_of(q, CHAIN.nq) + (6, CHAIN.nq))
        check_finite(CHAIN.fk_all(q), batch_of(q, CHAIN.nq) + (len(CHAIN), 4, 4))
    if data:
        d = icubkin.Data(CHAIN_MODEL)
        r = attempt(icubkin.fk, CHAIN_MODEL, q, data=d)
        if r is not None:
            check_finite(r, (4, 4))
    qt = build(recipe, ROBOT.nq)
    for call in (ROBOT.fk, ROBOT.jacobian):
        r = attempt(call, qt, tip)
        if r is not None:
            check_finite(r)
    r = attempt(ROBOT.fk_all, qt)
    if r is not None:
        check_finite(r, batch_of(qt, ROBOT.nq) + (len(ROBOT.segments), 4, 4))


# --- JointSet helpers --------------------------------------------------------------------------------------------

NAMES = st.one_of(
    st.just(CHAIN.joint_names),
    st.lists(st.sampled_from(ROBOT.joint_names + ("bogus",)), min_size=0, max_size=4),
    st.sampled_from(["r_elbow", 3, None, ["r_elbow", 3]]),
)


@fuzz("jointset")
@given(recipe=recipes, part=recipes, names=NAMES, robot=st.sampled_from(["chain", "tree"]), extra=st.integers(0, 9))
def test_jointset_helpers(recipe, part, names, robot, extra):
    js = CHAIN if robot == "chain" else ROBOT
    q = build(recipe, js.nq)
    r = attempt(js.clip, q)
    if r is not None:
        check_finite(r, batch_of(q, js.nq) + (js.nq,))
        assert np.all((r >= js.lower) & (r <= js.upper))
    attempt(js.check_limits, q, tol=[0.0, 1e-3, -1.0, nan, "x", 10**400][extra % 6])
    r = attempt(js.take, q, names)
    if r is not None:
        check_finite(r, batch_of(q, js.nq) + (len(names),))
    n_part = len(names) if isinstance(names, (tuple, list)) else 1
    qp = build(part, n_part)
    r = attempt(js.embed, qp, names, q if extra % 2 else None)
    if r is not None:
        check_finite(r)
        assert r.shape[-1] == js.nq
    values = {nm: v for nm, v in zip(names if isinstance(names, (list, tuple)) else [names], np.ravel(qp)[:4])}
    if extra == 7:
        values = {"r_elbow": [1.0, 2.0], "bogus": None}
    r = attempt(js.q_from_dict, values, default=[0.0, nan, [1.0, 2.0], "x", 1e300][extra % 5])
    if r is not None:
        check_finite(r, (js.nq,))
    count = [None, 0, 3, -1, 2.5, True, "3", 10**12, np.int64(2), 10**30][extra]
    seed = [None, 0, -1, 1.5, "x", 2**64, np.int64(3)][extra % 7]
    r = attempt(js.sample_q, count, seed=seed)
    if r is not None:
        check_finite(r)
        assert np.all((r >= js.lower) & (r <= js.upper))


# --- spatial -------------------------------------------------------------------------------------------------------

SPATIAL = {
    "frame": (lambda a, b: spatial.frame(a, b), (3, 3), (3,)),
    "translation": (lambda a, b: spatial.translation(a, b, a), (), ()),
    "rot_x": (lambda a, b: spatial.rot_x(a), (), None),
    "rot_axis": (lambda a, b: spatial.rot_axis(a, b), (3,), ()),
    "dh": (lambda a, b: spatial.dh(a, b, a, b), (), ()),
    "dh_modified": (lambda a, b: spatial.dh_modified(a, b, a, b), (), ()),
    "from_rpy": (lambda a, b: spatial.from_rpy(a, b, a), (), ()),
    "from_quat": (lambda a, b: spatial.from_quat(a, b), (4,), (3,)),
    "from_axis_angle": (lambda a, b: spatial.from_axis_angle(a, b), (3,), (3,)),
    "to_rpy": (lambda a, b: spatial.to_rpy(a), (4, 4), None),
    "to_quat": (lambda a, b: spatial.to_quat(a), (4, 4), None),
    "to_axis_angle": (lambda a, b: spatial.to_axis_angle(a), (3, 3), None),
    "inverse": (lambda a, b: spatial.inverse(a), (4, 4), None),
    "compose": (lambda a, b: spatial.compose(a, a), (4, 4), None),
    "diff": (lambda a, b: spatial.diff(a, a, b), (4, 4), ()),
    "check_frame": (lambda a, b: spatial.check_frame(a, tol=b), (4, 4), ()),
}


def build_shaped(recipe, trailing):
    """A recipe's array with the trailing shape ``trailing`` (its last axis perturbed by the recipe)."""
    if trailing == ():
        a = build(recipe, 1)
        return a[..., 0] if isinstance(a, np.ndarray) and a.ndim and a.shape[-1] else a
    a = build(recipe, int(np.prod(trailing)))
    if isinstance(a, np.ndarray) and a.shape[-1] == int(np.prod(trailing)):
        a = a.reshape(a.shape[:-1] + tuple(trailing))
    return a


@fuzz("spatial")
@given(name=st.sampled_from(sorted(SPATIAL)), a=recipes, b=recipes, rigid=st.booleans())
def test_spatial_constructors(name, a, b, rigid):
    call, sa, sb = SPATIAL[name]
    x = build_shaped(a, sa)
    if rigid and sa in ((4, 4), (3, 3)):  # a rigid frame now and then, so the code past validation runs too
        x = spatial.from_rpy(*np.random.default_rng(a[4]).uniform(-3.0, 3.0, (3,) + tuple(a[2])))
        x = x[..., :3, :3] if sa == (3, 3) else x
    y = None if sb is None else build_shaped(b, sb)
    r = attempt(call, x, y)
    if r is not None:
        check_finite(r)


# --- IK: the default method, chain and tree ---------------------------------------------------------------------

# valid values most of the time: with several options drawn, mostly-bad ones would refuse nearly every case
TOLS = st.sampled_from([None] * 8 + [1e-5, 1e-3, 1e-8, 1e300, 1e-300] * 2 + [0.0, -1.0, nan, inf, "1e-5", True])
TARGET_FAULTS = ["none", "scaled", "shear", "row", "reflect", "far", "huge", "nan", "complex", "shape", "list"]


def target(q_seed: int, fault: str, robot, tip):
    """A reachable pose of ``tip`` (FK at random q), then spoilt as ``fault`` says."""
    rng = np.random.default_rng(q_seed)
    T = np.array(
        robot.fk(robot.sample_q(seed=q_seed), tip) if robot is ROBOT else robot.fk(robot.sample_q(seed=q_seed))
    )
    if fault == "scaled":
        T[:3, :3] *= 1.0 + rng.uniform(1e-7, 0.1)
    elif fault == "shear":
        T[0, 1] += rng.uniform(1e-7, 0.1)
    elif fault == "row":
        T[3, rng.integers(0, 4)] += rng.uniform(1e-7, 1.0)
    elif fault == "reflect":
        T[:3, 0] *= -1
    elif fault == "far":
        T[:3, 3] *= rng.uniform(10.0, 1e8)
    elif fault == "huge":
        T[:3, 3] = 1e300
    elif fault == "nan":
        T[rng.integers(0, 4), rng.integers(0, 4)] = nan
    elif fault == "complex":
        return T + 0j
    elif fault == "shape":
        return T[:3]
    elif fault == "list":
        return T.tolist()
    return T


def weights_for(kind: str, names, rng, n_task: bool):
    n = 6 if n_task else len(names)
    return {
        "none": None,
        "ones": np.ones(n),
        "random": rng.uniform(0.0, 3.0, n),
        "negative": -np.ones(n),
        "nan": np.full(n, nan),
        "short": np.ones(n - 1),
        "zeros": np.zeros(n),
        "huge": np.full(n, 1e300),
        "preset": "position" if n_task else "pose",
        "dict": {names[0]: 0.5, names[-1]: 0.0} if not n_task else {"r_hand": "position"},
        "dict-unknown": {"bogus": 1.0},
        "dict-bad": {names[0]: [1.0, 2.0]},
    }[kind]


WEIGHT_KINDS = st.sampled_from(
    ["none"] * 10
    + ["ones", "random", "preset", "dict"] * 2
    + ["negative", "nan", "short", "zeros", "huge", "dict-unknown", "dict-bad"]
)


def honest_ik(res, model, tips, targets, tw, tol_pos, tol_rot, default: bool, batch_allowed=True):
    check_finite(res.q)
    check_finite(res.pos_error)
    check_finite(res.rot_error)
    succ = np.asarray(res.success)
    Q = np.asarray(res.q).reshape(-1, model.nq)
    ok = succ.reshape(-1)
    for k, tip in enumerate(tips):
        goal = np.broadcast_to(np.asarray(targets[k], dtype=float), succ.shape + (4, 4)).reshape(-1, 4, 4)
        T = icubkin.fk(model, Q, tip)
        if default:
            w = np.ones(6) if tw[k] is None else np.asarray(tw[k], dtype=float)
            p, r = weighted_errors(T, goal, w)
        else:
            p, r = pose_errors(T, goal)
        lim_p, lim_r = (tol_pos, tol_rot) if default else (np.sqrt(3) * tol_pos, np.sqrt(3) * tol_rot)
        bad = ok & ((p > lim_p * (1 + 1e-9) + 1e-12) | (r > lim_r * (1 + 1e-9) + 1e-12))
        assert not bad.any(), f"success claimed at errors {p[bad]}, {r[bad]} above {lim_p}, {lim_r} ({tip})"


@fuzz("ik_default")
@given(
    seed=st.integers(0, 2**31),
    faults=st.lists(st.sampled_from(TARGET_FAULTS[:1] * 6 + TARGET_FAULTS), min_size=1, max_size=2),
    batch=st.sampled_from([(), (2,), (1, 2)]),
    q0=st.one_of(st.none(), st.none(), recipes),
    tw=WEIGHT_KINDS,
    jw=WEIGHT_KINDS,
    tol_pos=TOLS,
    tol_rot=TOLS,
    max_iter=st.one_of(st.integers(0, 200), st.integers(-2, 200), st.sampled_from([2.5, True, "10", 2**70, None])),
    tree=st.booleans(),
)
def test_ik_default(seed, faults, batch, q0, tw, jw, tol_pos, tol_rot, max_iter, tree):
    rng = np.random.default_rng(seed)
    robot, model = (ROBOT, TREE) if tree else (CHAIN, CHAIN_MODEL)
    tips = TIPS[: len(faults)] if tree else ("r_hand",)
    poses = [target(seed + k, f, robot, t) for k, (f, t) in enumerate(zip(faults, tips))]
    poses = [np.broadcast_to(p, batch + np.shape(p)) if isinstance(p, np.ndarray) else p for p in poses]
    targets = dict(zip(tips, poses)) if tree else poses[0]
    opts = {"task_weights": weights_for(tw, robot.joint_names, rng, True) if tw != "dict" else {tips[0]: "position"}}
    opts["joint_weights"] = weights_for(jw, robot.joint_names, rng, False)
    for name, v in (("tol_pos", tol_pos), ("tol_rot", tol_rot), ("max_iter", max_iter)):
        if v is not None:
            opts[name] = v
    if isinstance(max_iter, int) and max_iter > 200:  # a huge budget must be refused, not run
        opts["max_iter"] = 2**70
    start = None if q0 is None else build(q0, robot.nq)
    res = attempt(robot.ik, targets, start, **opts)
    if res is None:
        return
    assert np.shape(res.success) == np.broadcast_shapes(*(np.shape(p)[:-2] for p in poses))
    tws = opts["task_weights"]
    per_tip = [tws.get(t) if isinstance(tws, dict) else tws for t in tips]
    per_tip = [icubkin.ik.weights.task_weight_vector(w) for w in per_tip]
    honest_ik(res, model, tips, poses, per_tip, opts.get("tol_pos", 1e-5), opts.get("tol_rot", 1e-4), True)


@fuzz("ik_kdl")
@given(
    seed=st.integers(0, 2**31),
    fault=st.sampled_from(TARGET_FAULTS[:1] * 6 + TARGET_FAULTS),
    method=st.sampled_from(["nr", "nr_jl", "lma", "tree-nr_jl"]),
    q0=st.one_of(st.none(), st.none(), recipes),
    jw=WEIGHT_KINDS,
    tol=st.sampled_from([1e-6] * 6 + [1e-3, 1e-9, 0.0, -1.0, nan, "x"]),
    max_iter=st.one_of(st.integers(0, 40), st.sampled_from([-1, 2.5, "10", 2**70])),
    velocity=st.sampled_from(
        [None] * 6 + [{}, {"lam": 0.1}, {"lam": nan}, {"lam": "x"}, {"bogus": 1}, 3, {"method": "x"}]
    ),
)
def test_ik_kdl_methods(seed, fault, method, q0, jw, tol, max_iter, velocity):
    rng = np.random.default_rng(seed)
    tree = method == "tree-nr_jl"
    robot, model = (ROBOT, TREE) if tree else (CHAIN, CHAIN_MODEL)
    pose = target(seed, fault, robot, "r_hand")
    opts = {"method": "nr_jl" if tree else method, "max_iter": max_iter, "tol_pos": tol}
    if method != "lma":
        opts["joint_weights"] = weights_for(jw, robot.joint_names, rng, False)
        if velocity is not None:
            opts["velocity"] = velocity
    start = None if q0 is None else build(q0, robot.nq)
    res = attempt(robot.ik, {"r_hand": pose} if tree else pose, start, **opts)
    if res is None:
        return
    check_finite(res.q, np.shape(res.success) + (robot.nq,))
    goal = np.asarray(pose, dtype=float)
    pos, rot = pose_errors(icubkin.fk(model, res.q, "r_hand"), goal)
    np.testing.assert_allclose(res.pos_error, pos, rtol=1e-6, atol=1e-12)  # the errors reported are the true ones
    # KDL's criteria: nr/nr_jl every twist component < eps; lma |L e| < eps (L's smallest is 0.01); tree |W t|
    factor = 100.0 if method == "lma" else np.sqrt(3.0)
    claimed = np.asarray(res.success, bool)
    assert not np.any(claimed & (pos > factor * tol * (1 + 1e-6) + 1e-12)), (pos, tol)


# --- velocity IK ---------------------------------------------------------------------------------------------------


@fuzz("ik_velocity")
@given(
    q=recipes,
    twist=recipes,
    tw=WEIGHT_KINDS,
    jw=WEIGHT_KINDS,
    method=st.sampled_from(["wdls", "pinv", "dls", "bogus", None]),
    lam=TOLS,
    eps=TOLS,
    tree=st.booleans(),
    null=st.booleans(),
)
def test_ik_velocity(q, twist, tw, jw, method, lam, eps, tree, null):
    rng = np.random.default_rng(q[4])
    model, robot, tip = (TREE, ROBOT, "r_hand") if tree else (CHAIN_MODEL, CHAIN, None)
    qq, v = build(q, robot.nq), build(twist, 6)
    opts = dict(
        task_weights=weights_for(tw, robot.joint_names, rng, True) if tw not in ("dict", "preset") else None,
        joint_weights=weights_for(jw, robot.joint_names, rng, False),
        method=method,
        tip=tip,
    )
    for name, val in (("lam", lam), ("eps", eps)):
        if val is not None:
            opts[name] = val
    if null:
        opts["q_preferred"] = robot.clip(robot.neutral())
    qd = attempt(icubkin.ik.ik_velocity, model, qq, v, **opts)
    if qd is not None:
        check_finite(qd)
        assert np.shape(qd)[-1] == robot.nq


# --- out= ------------------------------------------------------------------------------------------------------------


@fuzz("out")
@given(
    q=recipes,
    which=st.sampled_from(["fk", "jacobian", "fk_all"]),
    fault=st.sampled_from(["none", "none", "shape", "dtype", "fortran", "readonly", "overlap", "list"]),
)
def test_out_argument(q, which, fault):
    model = CHAIN_MODEL
    qq = build(q, model.nq)
    a = np.asarray(qq) if not isinstance(qq, list) else None
    batch = a.shape[:-1] if a is not None and a.ndim else ()
    tail = {"fk": (4, 4), "jacobian": (6, model.nq), "fk_all": (model.nsegments, 4, 4)}[which]
    out = np.full(batch + tail, -7.0)
    if fault == "shape":
        out = np.empty(batch + tail[:-1] + (tail[-1] + 1,))
    elif fault == "dtype":
        out = out.astype(np.float32)
    elif fault == "fortran":
        out = np.asfortranarray(np.empty(tail + batch)).T if batch else np.asfortranarray(out)
    elif fault == "readonly":
        out.setflags(write=False)
    elif fault == "overlap" and a is not None and a.dtype.kind == "f" and a.size:
        out = np.zeros(batch + tail)
        if out.size >= a.size:  # q a view into out's memory
            qq = out.reshape(-1)[: a.size].reshape(a.shape)
            qq[...] = a
    elif fault == "list":
        out = out.tolist()
    call = getattr(icubkin, which)
    r = attempt(call, model, qq, out=out)
    if r is not None:
        assert r is out or np.shares_memory(r, out)
        check_finite(out, batch + tail)
        np.testing.assert_array_equal(out, call(model, qq))


# --- descriptions: compile and URDF text ----------------------------------------------------------------------

URDF = urdf_string(ROBOT)


@fuzz("urdf")
@given(
    seed=st.integers(0, 2**32 - 1),
    edits=st.integers(0, 8),
    kind=st.sampled_from(["garble", "garble", "truncate", "numbers", "random-text", "bytes", "object"]),
)
def test_urdf_text_and_compile(seed, edits, kind):
    rng = np.random.default_rng(seed)
    text = URDF
    if kind == "garble":
        chars = list(text)
        for _ in range(edits + 1):
            k = int(rng.integers(0, len(chars)))
            chars[k] = chr(int(rng.choice([0, 9, 32, 34, 38, 45, 46, 47, 48, 49, 60, 62, 101, 0x7F, 0xFF, 0x2603])))
        text = "".join(chars)
    elif kind == "truncate":
        text = text[: int(rng.integers(0, len(text)))]
    elif kind == "numbers":
        for word in ("0", "1", "0.0", "1.0"):
            text = text.replace(f'"{word} ', f'"{["nan", "inf", "1e300", "-1e309", "x", ""][edits % 6]} ', 1 + edits)
    elif kind == "random-text":
        text = "<" + "".join(chr(int(c)) for c in rng.integers(1, 0x3000, size=int(rng.integers(0, 200))))
    source: object = text
    if kind == "bytes":
        source = bytes(rng.integers(0, 256, size=int(rng.integers(0, 300)), dtype=np.uint8))
    elif kind == "object":
        source = [None, 3, 1.5, [URDF]][edits % 4]
    tree = attempt(icubkin.load_urdf, source)
    attempt(icubkin.read_urdf, source)
    compiled = attempt(icubkin.compile, tree if tree is not None else source)
    if compiled is not None and compiled.nq:
        T = icubkin.fk_all(compiled, compiled.clip(compiled.neutral()))
        check_finite(T)


ODD = [0.0, 1.0, -1.0, nan, inf, 1e300, "x", None, 1j, [1.0, 2.0], 10**400, True, (0.0, 0.0, 0.0), (1e300, 0.0, 0.0)]


@fuzz("describe")
@given(
    joints=st.lists(
        st.tuples(
            st.sampled_from(["revolute", "prismatic", "fixed", 0, 1, 2, 7, "hinge", None]),
            st.sampled_from(ODD[:3] * 4 + ODD),  # one of axis, origin, limits, offset spoilt now and then
            st.sampled_from(["axis", "origin", "lower", "upper", "offset", "f_tip", "name"]),
        ),
        max_size=5,
    ),
    tree=st.booleans(),
    dh=st.booleans(),
)
def test_model_descriptions_compile(joints, tree, dh):
    from icubkin.model.joint import Joint, JointType
    from icubkin.model.segment import Segment

    def joint(k, kind, value, field):
        opts = {"axis": (0.0, 0.0, 1.0), "origin": (0.0, 0.1, 0.0), "lower": -1.0, "upper": 1.0, "offset": 0.0}
        if field in opts:
            opts[field] = value
        name = value if field == "name" else f"j{k}"
        t = {"revolute": JointType.REVOLUTE, "prismatic": JointType.PRISMATIC, "fixed": JointType.FIXED}.get(kind, kind)
        return Joint(name, t, **opts)

    def segment(k, kind, value, field):
        f_tip = spatial.translation(0.1, 0.0, 0.0) if field != "f_tip" else value
        return Segment(f"s{k}", joint(k, kind, value, field), f_tip)

    if dh:
        rows = [(0.1, v if f == "axis" else 0.5, 0.0, 0.0, f"j{k}") for k, (_, v, f) in enumerate(joints)]
        chain = attempt(icubkin.Chain.from_dh, rows)
    else:
        segs = [attempt(segment, k, *j) for k, j in enumerate(joints)]
        chain = attempt(icubkin.Chain, segs)
    if chain is None:
        return
    robot = attempt(icubkin.Tree().add_chain, chain, "root") if tree else chain
    model = attempt(icubkin.compile, robot)
    if model is None:
        return
    q = model.clip(model.neutral())
    check_finite(icubkin.fk_all(model, q), (model.nsegments, 4, 4))
    if model.nsegments:
        check_finite(icubkin.jacobian(model, q, model.segment_names[-1]), (6, model.nq))
