"""Bad input (issue 10, "What to build" 3.): each case raises an IcubkinError subclass whose message names it.

Also the two halves of "one options vocabulary" that are not errors: a dict of joint weights means
what the vector means on every path that takes joint weights, and enum options accept their strings.
Every ``pytest.raises`` goes through :func:`raises`, which checks that the class is an
:class:`~icubkin.errors.IcubkinError` and matches the message.
"""

from __future__ import annotations

import numpy as np
import pytest

import icubkin
from icubkin.errors import (
    DTypeError,
    IcubkinError,
    JointLimitError,
    ModelError,
    NonFiniteError,
    UnknownNameError,
    UrdfError,
)
from icubkin.ik import IKMethod, VelocityMethod
from icubkin.robots.icub import poses

ROBOT = icubkin.icub()
TREE = icubkin.compile(ROBOT)
CHAIN = ROBOT.chain("r_hand")
CHAIN_MODEL = icubkin.compile(CHAIN)
MODELS = {"chain": CHAIN_MODEL, "tree": TREE}
Q0 = CHAIN.clip(CHAIN.neutral())
QT0 = ROBOT.clip(ROBOT.neutral())
TARGET = CHAIN.fk(CHAIN.sample_q(seed=1))  # reachable, and not met at Q0 (0.4 m away)
TWIST = np.array([0.01, -0.02, 0.03, 0.1, 0.0, -0.1])
nan, inf = float("nan"), float("inf")


def raises(cls: type[IcubkinError], match: str):
    assert issubclass(cls, IcubkinError), cls
    return pytest.raises(cls, match=match)


# --- tolerances and iteration budgets ---------------------------------------------------------------------

BAD_NUMBERS = [
    *[
        (opt, v, rf"{opt} must be finite and > 0, got {v!r}")
        for opt in ("tol_pos", "tol_rot")
        for v in (nan, inf, -inf, 0.0, 0, -1.0)
    ],
    ("tol_pos", "1e-5", r"tol_pos must be a real number, got '1e-5'"),
    ("max_iter", -1, r"max_iter must be >= 0, got -1"),
    ("max_iter", 2.5, r"max_iter must be an integer, got 2\.5"),
    ("max_iter", True, r"max_iter must be an integer, got True"),
]


@pytest.mark.parametrize("method", ["default", "nr_jl"])
@pytest.mark.parametrize("option, value, match", BAD_NUMBERS)
def test_bad_tolerance_or_budget(method, option, value, match):
    with raises(ModelError, match):
        CHAIN.ik(TARGET, Q0, method=method, **{option: value})
    with raises(ModelError, match):
        icubkin.ik.ik(TREE, {"r_hand": ROBOT.fk(QT0, "r_hand")}, QT0, method=method, **{option: value})


@pytest.mark.parametrize("option, value", [("tol_pos", nan), ("max_iter", -1), ("max_iter", 2.5)])
def test_bad_budget_for_the_other_kdl_methods(option, value):
    for method in ("nr", "lma"):
        with raises(ModelError, match=rf"{option} must be"):
            CHAIN.ik(TARGET, Q0, method=method, **{option: value})


def test_a_zero_budget_reports_the_errors_at_q0():
    res = CHAIN.ik(TARGET, Q0, max_iter=0)
    kdl = CHAIN.ik(TARGET, Q0, max_iter=0, method="nr")  # KDL's reading: q0 and its true errors
    assert not res.success and res.iterations == 0
    np.testing.assert_array_equal(res.q, Q0)
    assert res.pos_error == pytest.approx(kdl.pos_error, rel=1e-9)  # 0.4 m: the target is far from q0
    assert CHAIN.ik(CHAIN.fk(Q0), Q0, max_iter=0).success  # nothing to do: met at q0


@pytest.mark.parametrize(
    "option, value, cls, match",
    [
        ("eps", 0.0, ModelError, r"eps must be positive, got 0\.0"),
        ("eps", -1.0, ModelError, r"eps must be positive"),
        ("eps", nan, NonFiniteError, r"eps must be finite, got nan"),
        ("lam", -1.0, ModelError, r"lam must be non-negative, got -1\.0"),
        ("lam", nan, NonFiniteError, r"lam must be finite, got nan"),
    ],
)
def test_bad_velocity_tolerance_or_damping(option, value, cls, match):
    with raises(cls, match):
        CHAIN.ik_velocity(Q0, TWIST, **{option: value})
    with raises(cls, match):
        icubkin.ik.ik_velocity(TREE, QT0, TWIST, tip="r_hand", **{option: value})


# --- q that is not real numbers -----------------------------------------------------------------------------

BAD_Q = {
    "complex": (lambda n: np.full(n, 0.1) + 0.5j, r"is complex \(complex128\)"),
    "object array holding None": (
        lambda n: np.array([0.1] * (n - 1) + [None], dtype=object),
        r"holds None \(NoneType\); expected real numbers",
    ),
    "list holding None": (lambda n: [0.1] * (n - 1) + [None], r"holds None \(NoneType\)"),
    "string": (lambda n: "a" * n, r"must hold real numbers, got an array of <U"),
    "strings": (lambda n: ["0.1"] * n, r"must hold real numbers, got an array of <U"),
}
TIP = {"chain": None, "tree": "r_hand"}


@pytest.mark.parametrize("kind", list(BAD_Q))
@pytest.mark.parametrize("robot", list(MODELS))
def test_q_that_is_not_real_numbers(robot, kind):
    model, tip = MODELS[robot], TIP[robot]
    make, match = BAD_Q[kind]
    q = make(model.nq)
    with raises(DTypeError, rf"\bq {match}"):
        icubkin.fk(model, q, tip)
    with raises(DTypeError, rf"\bq {match}"):
        icubkin.jacobian(model, q, tip)
    with raises(DTypeError, rf"\bq {match}"):
        icubkin.jacobian(model, q, tip, with_pose=True)
    with raises(DTypeError, rf"\bq {match}"):
        icubkin.fk_all(model, q)
    with raises(DTypeError, rf"\bq {match}"):
        icubkin.ik.ik_velocity(model, q, TWIST, tip=tip)
    # the friendly views say the same
    view = CHAIN if robot == "chain" else ROBOT
    with raises(DTypeError, rf"\bq {match}"):
        view.fk(q) if robot == "chain" else view.fk(q, tip)


@pytest.mark.parametrize("kind", list(BAD_Q))
@pytest.mark.parametrize(
    "robot, method",
    [
        ("chain", "default"),
        ("tree", "default"),
        ("tree", "nr_jl"),
        ("chain", "nr_jl"),
        ("chain", "nr"),
        ("chain", "lma"),
    ],
)
def test_q0_that_is_not_real_numbers(robot, method, kind):
    model = MODELS[robot]
    make, match = BAD_Q[kind]
    targets = TARGET if robot == "chain" else {"r_hand": TARGET}
    with raises(DTypeError, rf"\bq0 {match}"):
        icubkin.ik.ik(model, targets, make(model.nq), method=method)


@pytest.mark.parametrize("method", ["default", "nr_jl"])
def test_complex_target(method):
    with raises(DTypeError, r"target is complex \(complex128\)"):
        icubkin.ik.ik(CHAIN_MODEL, TARGET + 0j, Q0, method=method)
    with raises(DTypeError, r"target.* is complex \(complex128\)"):
        icubkin.ik.ik(TREE, {"r_hand": TARGET + 0j}, QT0, method=method)
    with raises(DTypeError, r"target is complex"):
        CHAIN.ik(TARGET.astype(complex), Q0, method=method)


def test_complex_twist():
    with raises(DTypeError, r"twist is complex"):
        CHAIN.ik_velocity(Q0, TWIST + 0.5j)


def test_twist_holding_none():
    with raises(DTypeError, r"twist holds None"):
        CHAIN.ik_velocity(Q0, [0.0] * 5 + [None])


# --- a dict of joint weights: accepted everywhere, one meaning --------------------------------------------

WEIGHTS = {"r_elbow": 0.5, "torso_yaw": 0.0, "r_wrist_pitch": 2.0}


def as_vector(robot, weights):
    w = np.ones(robot.nq)
    w[robot.columns(list(weights))] = list(weights.values())
    return w


def same_result(a, b):
    for name in ("q", "success", "pos_error", "rot_error", "iterations", "reason"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.mark.parametrize("method", ["default", "nr_jl"])
def test_chain_ik_takes_a_dict_of_joint_weights(method):
    res = CHAIN.ik(TARGET, Q0, method=method, joint_weights=WEIGHTS)
    same_result(res, CHAIN.ik(TARGET, Q0, method=method, joint_weights=as_vector(CHAIN, WEIGHTS)))
    assert res.success or method == "nr_jl"  # KDL's NR_JL may need more than its 100 iterations here
    yaw = CHAIN.columns(["torso_yaw"])[0]
    assert res.q[yaw] == Q0[yaw]  # weight 0: frozen ...
    assert CHAIN.ik(TARGET, Q0, method=method).q[yaw] != Q0[yaw]  # ... where it moves when free
    same_result(icubkin.ik.ik(CHAIN_MODEL, TARGET, Q0, method=method, joint_weights=WEIGHTS), res)


@pytest.mark.parametrize("method", ["default", "nr_jl"])
def test_tree_ik_takes_a_dict_of_joint_weights(method):
    targets = {"r_hand": ROBOT.fk(ROBOT.sample_q(seed=2), "r_hand")}
    res = ROBOT.ik(targets, QT0, method=method, joint_weights=WEIGHTS)
    same_result(res, ROBOT.ik(targets, QT0, method=method, joint_weights=as_vector(ROBOT, WEIGHTS)))
    yaw = ROBOT.columns(["torso_yaw"])[0]
    assert res.q[yaw] == QT0[yaw]  # weight 0: frozen, where it moves when free
    assert ROBOT.ik(targets, QT0, method=method).q[yaw] != QT0[yaw]


def test_ik_velocity_takes_a_dict_of_joint_weights():
    q = CHAIN.sample_q(seed=3)
    for method in ("wdls", "pinv", "dls"):
        qd = CHAIN.ik_velocity(q, TWIST, method=method, lam=0.05, joint_weights=WEIGHTS)
        vec = CHAIN.ik_velocity(q, TWIST, method=method, lam=0.05, joint_weights=as_vector(CHAIN, WEIGHTS))
        np.testing.assert_array_equal(qd, vec)
        yaw = CHAIN.columns(["torso_yaw"])[0]
        assert qd[yaw] == 0.0  # weight 0: the joint does not move, where it moves when free
        assert CHAIN.ik_velocity(q, TWIST, method=method, lam=0.05)[yaw] != 0.0
        np.testing.assert_array_equal(
            icubkin.ik.ik_velocity(CHAIN_MODEL, q, TWIST, method=method, lam=0.05, joint_weights=WEIGHTS), qd
        )
    qt = ROBOT.embed(q, CHAIN.joint_names, QT0)
    qdt = icubkin.ik.ik_velocity(TREE, qt, TWIST, tip="r_hand", lam=0.05, joint_weights=WEIGHTS)
    np.testing.assert_array_equal(
        qdt, icubkin.ik.ik_velocity(TREE, qt, TWIST, tip="r_hand", lam=0.05, joint_weights=as_vector(ROBOT, WEIGHTS))
    )


def test_torso_weights_are_the_frozen_torso():
    frozen = poses.torso_weights(CHAIN, "frozen")
    same_result(CHAIN.ik(TARGET, Q0, joint_weights=frozen), CHAIN.ik(TARGET, Q0, frozen=poses.TORSO_JOINTS))
    assert poses.torso_weights(CHAIN, "free") is None


def test_lma_refuses_joint_weights_in_either_form():
    for weights in (WEIGHTS, as_vector(CHAIN, WEIGHTS)):
        with raises(ModelError, r"method 'lma' has no joint weights"):
            CHAIN.ik(TARGET, Q0, method="lma", joint_weights=weights)


UNKNOWN = {"r_elbw": 0.5}
UNKNOWN_MATCH = r"unknown joint 'r_elbw'; did you mean 'r_elbow'"  # the closest first (a tree adds others)


@pytest.mark.parametrize(
    "call",
    [
        pytest.param(lambda w: CHAIN.ik(TARGET, Q0, joint_weights=w), id="chain.ik"),
        pytest.param(lambda w: ROBOT.ik({"r_hand": TARGET}, QT0, joint_weights=w), id="tree.ik"),
        pytest.param(lambda w: CHAIN.ik(TARGET, Q0, method="nr_jl", joint_weights=w), id="chain.ik-nr_jl"),
        pytest.param(lambda w: ROBOT.ik({"r_hand": TARGET}, QT0, method="nr_jl", joint_weights=w), id="tree.ik-nr_jl"),
        pytest.param(lambda w: CHAIN.ik_velocity(Q0, TWIST, joint_weights=w), id="chain.ik_velocity"),
        pytest.param(lambda w: icubkin.ik.ik_velocity(CHAIN_MODEL, Q0, TWIST, joint_weights=w), id="ik_velocity"),
        pytest.param(
            lambda w: icubkin.ik.ik_velocity(TREE, QT0, TWIST, tip="r_hand", joint_weights=w), id="ik_velocity-tree"
        ),
    ],
)
def test_an_unknown_joint_in_the_weights_is_named_with_a_suggestion(call):
    with raises(UnknownNameError, UNKNOWN_MATCH) as exc:
        call(UNKNOWN)
    assert exc.value.name == "r_elbw" and "r_elbow" in exc.value.suggestions


@pytest.mark.parametrize(
    "value, cls, match",
    [
        (-1.0, ModelError, r"joint weights must be >= 0"),
        (nan, NonFiniteError, r"joint weights hold NaN or infinity"),
        (None, DTypeError, r"joint weight of 'r_elbow' holds None"),
        ("x", DTypeError, r"joint weight of 'r_elbow' must hold real numbers"),
        (1 + 1j, DTypeError, r"joint weight of 'r_elbow' is complex"),
    ],
)
def test_a_bad_weight_in_the_dict(value, cls, match):
    with raises(cls, match):
        CHAIN.ik(TARGET, Q0, joint_weights={"r_elbow": value})
    with raises(cls, match):
        CHAIN.ik_velocity(Q0, TWIST, joint_weights={"r_elbow": value})


# --- all joint weights zero ------------------------------------------------------------------------------

ALL_ZERO = {
    "vector": lambda robot: {"joint_weights": np.zeros(robot.nq)},
    "dict": lambda robot: {"joint_weights": dict.fromkeys(robot.joint_names, 0.0)},
    "frozen": lambda robot: {"frozen": robot.joint_names},
}


@pytest.mark.parametrize("form", list(ALL_ZERO))
def test_all_zero_joint_weights_are_refused_when_the_target_is_not_met(form):
    with raises(ModelError, r"joint weights are all zero.*1 of 1 targets are not met at q0"):
        CHAIN.ik(TARGET, Q0, **ALL_ZERO[form](CHAIN))
    with raises(ModelError, r"joint weights are all zero"):
        ROBOT.ik({"r_hand": TARGET}, QT0, **ALL_ZERO[form](ROBOT))
    # one target of two met is not enough
    q_in = CHAIN.sample_q(seed=4)
    with raises(ModelError, r"joint weights are all zero.*1 of 2 targets are not met at q0"):
        CHAIN.ik(np.stack([CHAIN.fk(q_in), TARGET]), q_in, **ALL_ZERO[form](CHAIN))


@pytest.mark.parametrize("form", list(ALL_ZERO))
def test_all_zero_joint_weights_succeed_when_the_target_is_met(form):
    q_in = CHAIN.sample_q(seed=4)  # inside the limits: the start is not clipped
    res = CHAIN.ik(CHAIN.fk(q_in), q_in, **ALL_ZERO[form](CHAIN))
    assert res.success and res.reason == "converged" and res.iterations == 0
    np.testing.assert_array_equal(res.q, q_in)
    qt = ROBOT.sample_q(seed=5)
    targets = {t: ROBOT.fk(qt, t) for t in ("r_hand", "l_foot", "head")}
    res = ROBOT.ik(targets, qt, **ALL_ZERO[form](ROBOT))
    assert res.success
    np.testing.assert_array_equal(res.q, qt)


def test_all_zero_joint_weights_met_with_nr_jl():
    q_in = CHAIN.sample_q(seed=4)
    res = CHAIN.ik(CHAIN.fk(q_in), q_in, method="nr_jl", joint_weights=np.zeros(CHAIN.nq))
    assert res.success
    np.testing.assert_array_equal(res.q, q_in)


@pytest.mark.parametrize("robot", ["chain", "tree"])
def test_all_zero_joint_weights_unmet_are_refused_by_nr_jl(robot):
    with raises(ModelError, r"joint weights are all zero"):
        if robot == "chain":
            CHAIN.ik(TARGET, Q0, method="nr_jl", joint_weights=np.zeros(CHAIN.nq))
        else:
            ROBOT.ik({"r_hand": TARGET}, QT0, method="nr_jl", joint_weights=np.zeros(ROBOT.nq))


# --- sample counts -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("robot", [CHAIN, ROBOT], ids=["chain", "tree"])
def test_bad_sample_counts(robot):
    with raises(ModelError, r"the number of samples must be >= 0, got -1"):
        robot.sample_q(-1)
    with raises(ModelError, r"the number of samples must be an integer, got 2\.5"):
        robot.sample_q(2.5)
    with raises(ModelError, r"the number of samples must be an integer, got True"):
        robot.sample_q(True)
    assert robot.sample_q(0).shape == (0, robot.nq)  # zero samples is a valid, empty answer
    assert robot.sample_q(np.int64(2), seed=0).shape == (2, robot.nq)


# --- URDF sources --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("read", [icubkin.load_urdf, icubkin.read_urdf], ids=["load_urdf", "read_urdf"])
def test_an_empty_urdf_source_says_it_is_empty(read):
    with raises(UrdfError, r"empty"):
        read("")


def test_a_missing_urdf_file_is_named(tmp_path):
    missing = tmp_path / "missing.urdf"
    with raises(UrdfError, r"no such URDF file: .*missing\.urdf"):
        icubkin.load_urdf(missing)
    with raises(UrdfError, r"is not a file"):
        icubkin.load_urdf(tmp_path)


# --- options a method does not use ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "method, options, match",
    [
        ("lma", {"seed": 1}, r"method 'lma' does not use seed"),
        ("lma", {"velocity": {}}, r"method 'lma' does not use velocity"),
        ("lma", {"tol_rot": 1e-3}, r"method 'lma' does not use tol_rot"),
        ("default", {"velocity": {"lam": 0.1}}, r"method 'default' does not use velocity"),
        ("nr", {"seed": 1}, r"method 'nr' does not use seed"),
        ("nr_jl", {"seed": 1}, r"method 'nr_jl' does not use seed"),
        ("nr_jl", {"data": icubkin.Data(CHAIN_MODEL)}, r"method 'nr_jl' does not use data"),
    ],
)
def test_an_option_the_method_does_not_use_is_refused(method, options, match):
    with raises(ModelError, match):
        CHAIN.ik(TARGET, Q0, method=method, **options)
    with raises(ModelError, match):
        icubkin.ik.ik(CHAIN_MODEL, TARGET, Q0, method=method, **options)


def test_the_tree_nr_jl_refuses_what_it_does_not_use():
    with raises(ModelError, r"method 'nr_jl' does not use tol_rot"):
        ROBOT.ik({"r_hand": TARGET}, QT0, method="nr_jl", tol_rot=1e-3)
    with raises(ModelError, r"method 'nr_jl' does not use seed"):
        ROBOT.ik({"r_hand": TARGET}, QT0, method="nr_jl", seed=1)
    with raises(ModelError, r"several tips \(a tree\) support method 'default' and 'nr_jl'.*got 'lma'"):
        ROBOT.ik({"r_hand": TARGET}, QT0, method="lma")


def test_an_unknown_keyword_is_refused_by_python():
    # Not an IcubkinError: ik's keywords are explicit, so Python's TypeError names the argument (and
    # any future IcubkinError for this should still derive from TypeError, as DTypeError does).
    with pytest.raises(TypeError, match="unexpected keyword argument 'bogus'"):
        CHAIN.ik(TARGET, Q0, bogus=1)
    with pytest.raises(TypeError, match="unexpected keyword argument 'bogus'"):
        icubkin.ik.ik(CHAIN_MODEL, TARGET, Q0, bogus=1)
    with pytest.raises(TypeError, match="unexpected keyword argument 'bogus'"):
        CHAIN.ik_velocity(Q0, TWIST, bogus=1)


# --- enum options: strings accepted, unknown values refused with the valid ones -----------------------------


def test_methods_accept_their_strings():
    for m in IKMethod:
        same_result(CHAIN.ik(TARGET, Q0, method=m.value), CHAIN.ik(TARGET, Q0, method=m))
    for m in VelocityMethod:
        np.testing.assert_array_equal(
            CHAIN.ik_velocity(Q0, TWIST, method=m.value, lam=0.05), CHAIN.ik_velocity(Q0, TWIST, method=m, lam=0.05)
        )
    assert poses.torso_weights(CHAIN, "frozen") == poses.torso_weights(CHAIN, poses.TorsoMode.FROZEN)


def _lists_all(exc, values):
    assert exc.value.available == tuple(values)
    for v in values:
        assert v in str(exc.value)


def test_unknown_ik_method():
    valid = [m.value for m in IKMethod]
    with raises(UnknownNameError, r"unknown IK method 'bogus'; available: default, nr, nr_jl, lma") as exc:
        CHAIN.ik(TARGET, Q0, method="bogus")
    _lists_all(exc, valid)
    with raises(UnknownNameError, r"unknown IK method 'bogus'") as exc:
        icubkin.ik.ik(TREE, {"r_hand": TARGET}, QT0, method="bogus")
    _lists_all(exc, valid)
    with raises(UnknownNameError, r"unknown IK method 'nr-jl'; did you mean 'nr_jl'"):
        CHAIN.ik(TARGET, Q0, method="nr-jl")


def test_unknown_velocity_method():
    valid = [m.value for m in VelocityMethod]
    with raises(UnknownNameError, r"unknown velocity IK method 'bogus'; available: pinv, wdls, dls") as exc:
        CHAIN.ik_velocity(Q0, TWIST, method="bogus")
    _lists_all(exc, valid)
    with raises(UnknownNameError, r"unknown velocity IK method 'bogus'") as exc:
        icubkin.ik.ik_velocity(CHAIN_MODEL, Q0, TWIST, method="bogus")
    _lists_all(exc, valid)


def test_unknown_torso_mode():
    with raises(UnknownNameError, r"unknown torso mode 'loose'; available: frozen, free") as exc:
        poses.torso_weights(CHAIN, "loose")
    _lists_all(exc, [m.value for m in poses.TorsoMode])


# --- joint limits ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("robot", [CHAIN, ROBOT], ids=["chain", "tree"])
def test_check_limits_names_the_joint(robot):
    col = robot.columns(["r_elbow"])[0]
    q = robot.clip(robot.neutral())
    assert robot.check_limits(q) is None  # inside: nothing raised
    q[col] = robot.upper[col] + 0.1
    with raises(JointLimitError, r"joint 'r_elbow' = .* is outside its limits \[") as exc:
        robot.check_limits(q)
    err = exc.value
    assert err.joint == "r_elbow" and err.value == q[col]
    assert (err.lower, err.upper) == (robot.lower[col], robot.upper[col])
    robot.check_limits(q, tol=0.2)  # within the tolerance: accepted
    q[col] = robot.lower[col] - 0.1
    with raises(JointLimitError, r"joint 'r_elbow'"):
        robot.check_limits(q)


# --- found by the fuzz test (tests/test_fuzz.py, issue 11): each once raised a bare Python error or gave NaN ------

from icubkin import spatial  # noqa: E402
from icubkin.errors import ArgumentTypeError, InvalidFrameError, ShapeError  # noqa: E402

N = CHAIN.nq
FOUND = [
    # (call, error class, message): before the fix, the comment's exception or answer
    (lambda: CHAIN.fk([10**400] * N), NonFiniteError, r"q holds an integer too large for a float64"),  # OverflowError
    (lambda: CHAIN.ik(TARGET, [10**400] * N), NonFiniteError, r"q0 holds an integer too large"),  # OverflowError
    (lambda: CHAIN.clip(np.zeros(N + 1)), ShapeError, rf"q must have shape \(\.\.\., {N}\)"),  # numpy ValueError
    (lambda: CHAIN.clip(np.full(N, nan)), NonFiniteError, r"q holds NaN"),  # NaN returned
    (lambda: CHAIN.clip("abc"), DTypeError, r"q must hold real numbers"),  # ValueError
    (lambda: TREE.clip([None] * TREE.nq), DTypeError, r"q holds None"),  # NaN returned (Model.clip)
    (lambda: ROBOT.embed(Q0, CHAIN.joint_names, q=np.full(ROBOT.nq, nan)), NonFiniteError, r"q holds NaN"),  # NaN
    (
        lambda: ROBOT.embed(np.zeros((2, N)), CHAIN.joint_names, q=np.zeros((3, ROBOT.nq))),
        ShapeError,
        r"do not broadcast",
    ),
    (lambda: ROBOT.embed(Q0[:1], "r_elbow"), ArgumentTypeError, r"got the string 'r_elbow' \(write \['r_elbow'\]\)"),
    (lambda: ROBOT.columns(3), ArgumentTypeError, r"joint names must be a list of names, got int"),  # TypeError
    (lambda: CHAIN.check_limits(Q0, tol="x"), ModelError, r"tol must be a real number"),  # UFuncTypeError
    (lambda: CHAIN.check_limits(Q0, tol=nan), ModelError, r"tol must be finite and >= 0"),  # every joint "outside"
    (lambda: CHAIN.check_limits(np.full(N, nan)), NonFiniteError, r"q holds NaN"),  # JointLimitError "= nan"
    (lambda: CHAIN.q_from_dict({"r_elbow": "x"}), DTypeError, r"joint 'r_elbow' must hold real numbers"),  # ValueError
    (lambda: CHAIN.q_from_dict({"r_elbow": [1, 2]}), ShapeError, r"joint 'r_elbow' must be one number"),  # TypeError
    (lambda: CHAIN.q_from_dict({}, default=nan), NonFiniteError, r"default holds NaN"),  # NaN returned
    (lambda: CHAIN.q_from_dict({}, default=[1, 2]), ShapeError, rf"default must be a number or {N} values"),
    (lambda: CHAIN.q_from_dict([1, 2]), ArgumentTypeError, r"expected \{joint name: value\}, got list"),
    (lambda: CHAIN.sample_q(3, seed=-1), ModelError, r"seed must be >= 0"),  # numpy ValueError
    (lambda: CHAIN.sample_q(3, seed="x"), ModelError, r"seed must be an integer"),  # TypeError
    (lambda: ROBOT.q_to_dict("x" * ROBOT.nq), DTypeError, r"q must hold real numbers"),  # ValueError
    (lambda: CHAIN.ik(TARGET, Q0, joint_weights={"r_elbow": [1, 2]}), ShapeError, r"must be one number"),  # TypeError
    (lambda: CHAIN.ik(TARGET, Q0, frozen=3), ArgumentTypeError, r"frozen must be a list of names, got int"),
    (lambda: CHAIN.ik(TARGET, Q0, frozen="r_elbow"), ArgumentTypeError, r"frozen .* got the string"),  # 'r' unknown
    (lambda: CHAIN.ik(TARGET, Q0, max_iter=2**70), ModelError, r"max_iter must be <= 2147483647"),  # OverflowError
    (lambda: CHAIN.ik(TARGET, Q0, method="nr", max_iter=2**40), ModelError, r"max_iter must be <= "),  # a 10^12 loop
    (lambda: CHAIN.ik(TARGET, Q0, method="nr", velocity={"bogus": 1}), UnknownNameError, r"velocity option 'bogus'"),
    (lambda: CHAIN.ik(TARGET, Q0, method="nr", velocity=3), ArgumentTypeError, r"velocity must be a dict"),
    (lambda: ROBOT.ik({"r_hand": TARGET}, method="nr_jl", velocity={"lam": "x"}), ModelError, r"lam must be a real"),
    (lambda: ROBOT.ik({"r_hand": TARGET}, np.zeros(ROBOT.nq + 1), method="nr_jl"), ShapeError, r"q0 must have shape"),
    (lambda: CHAIN.ik(TARGET, data=3), ArgumentTypeError, r"data must be an icubkin.Data, got int"),  # AttributeError
    (lambda: icubkin.fk(CHAIN_MODEL, Q0, data=3), ArgumentTypeError, r"data must be an icubkin.Data"),
    (lambda: icubkin.Data(3), ArgumentTypeError, r"Data takes a compiled Model"),  # AttributeError
    (lambda: icubkin.fk(CHAIN, Q0), ArgumentTypeError, r"expected a compiled Model .* got Chain"),  # AttributeError
    (lambda: icubkin.fk_all(3, Q0), ArgumentTypeError, r"expected a compiled Model"),
    (lambda: icubkin.compile(3), ArgumentTypeError, r"compile takes a Chain or a Tree, got int"),  # bare TypeError
    (lambda: ROBOT.fk(QT0, ["r_hand"]), ArgumentTypeError, r"tip must be a segment name"),  # unhashable list
    (lambda: icubkin.fk(TREE, QT0, ["r_hand"]), ArgumentTypeError, r"tip must be a segment name"),
    # a target 1e300 m away: the KDL methods returned an infinite pos_error (the squared norm overflowed)
    (lambda: CHAIN.ik(spatial.translation(1e300, 0, 0), Q0, method="nr"), InvalidFrameError, r"beyond 1e\+09 m"),
    (lambda: CHAIN.ik(spatial.translation(0, 0, 1e155), Q0, method="lma"), InvalidFrameError, r"translation 1e\+155"),
    # weights whose product overflows: numpy's LinAlgError "SVD did not converge"
    (
        lambda: CHAIN.ik_velocity(Q0, TWIST, joint_weights=np.full(N, 1e300), task_weights=np.full(6, 1e300)),
        NonFiniteError,
        r"weighted Jacobian Wx J Wq overflows",
    ),
    # q 1e300 rad from q_preferred: the null-space step was inf * 0 = NaN, then silently zeroed
    (
        lambda: CHAIN.ik_velocity(np.full(N, 1e300), TWIST, q_preferred=np.full(N, -1e300)),
        NonFiniteError,
        r"the null-space cost overflows float64",
    ),
    (lambda: spatial.rot_x("x"), DTypeError, r"angle must hold real numbers"),  # ValueError
    (lambda: spatial.to_rpy(1.0), ShapeError, r"must have shape \(\.\.\., 4, 4\) or \(\.\.\., 3, 3\)"),  # IndexError
    (lambda: spatial.to_quat(np.zeros((4, 4))), InvalidFrameError, r"rotation: Non-positive determinant"),  # ValueError
    (lambda: spatial.from_quat([0, 0, 0, 0]), InvalidFrameError, r"quaternion: Found zero norm"),  # ValueError
    (lambda: spatial.inverse(np.full((4, 4), nan)), NonFiniteError, r"frame holds NaN"),  # NaN returned
    (lambda: spatial.compose(), ShapeError, r"compose needs at least one frame"),  # IndexError
    (lambda: spatial.compose(np.eye(4), 1.0), ShapeError, r"frame must have shape"),  # ValueError from matmul
    (lambda: spatial.diff(np.eye(4), np.eye(4), 0), ModelError, r"dt must be finite and > 0"),  # NaN returned
    (lambda: spatial.check_frame(np.eye(4), tol="x"), ModelError, r"tol must be a real number"),  # TypeError
    (lambda: spatial.frame(np.eye(3)[None].repeat(2, 0), np.zeros((3, 3))), ShapeError, r"do not broadcast"),
    (lambda: spatial.rot_axis(np.ones((0, 3)), [1.0, 2.0]), ShapeError, r"do not broadcast"),  # ValueError
    (lambda: icubkin.load_urdf("\x00\xff"), UrdfError, r"not a file path, nor XML text"),  # ValueError (NUL)
    (lambda: icubkin.read_urdf("<?xml version='1.0' encoding='bogus'?><robot/>"), UrdfError, r"cannot be parsed"),
]


@pytest.mark.parametrize("k", range(len(FOUND)))
def test_what_the_fuzz_found(k):
    call, cls, match = FOUND[k]
    with raises(cls, match):
        call()


def test_a_huge_axis_is_a_direction_not_zero():
    # |axis| overflowed to inf, so axis/|axis| was 0 and the rotation silently the identity
    np.testing.assert_allclose(spatial.rot_axis([0, 0, 1e300], 0.5), spatial.rot_z(0.5), atol=1e-15)
    with raises(ShapeError, r"axis must be a non-zero vector"):
        spatial.rot_axis([0, 0, 1e-13], 0.5)


# --- descriptions (found by the fuzz's model test) -------------------------------------------------------------

from icubkin.model.joint import Joint, JointType  # noqa: E402
from icubkin.model.segment import Segment  # noqa: E402

FOUND_IN_DESCRIPTIONS = [
    (lambda: Joint("j", "hinge"), UnknownNameError, r"unknown joint type 'hinge'"),  # ValueError
    (lambda: Joint("j", JointType.REVOLUTE, axis=("x", 0, 1)), DTypeError, r"axis of joint 'j' must hold real"),
    (lambda: Joint("j", JointType.REVOLUTE, lower=None), DTypeError, r"lower limit of joint 'j' holds None"),
    (lambda: Joint("j", JointType.REVOLUTE, offset=[1, 2]), ShapeError, r"offset of joint 'j' must be one number"),
    (lambda: Joint("j", JointType.REVOLUTE, origin=(10**400, 0, 0)), NonFiniteError, r"integer too large"),
    (lambda: icubkin.Chain(3), ModelError, r"a chain takes a sequence of Segments, got int"),  # TypeError
    (lambda: icubkin.Tree().add_chain(["s"], "root"), ModelError, r"got a str among them"),  # AttributeError
    (lambda: icubkin.Tree().add_segment(Segment("a"), ["root"]), ArgumentTypeError, r"parent must be a segment name"),
    (lambda: ROBOT.chain(np.zeros(2)), ArgumentTypeError, r"a segment name must be a string"),  # ambiguous truth
    (lambda: icubkin.Chain.from_dh(3), ModelError, r"DH rows must be a sequence of rows"),  # TypeError
    (lambda: icubkin.Chain.from_dh([(0, 0, 0, 0, "j")], convention="x"), UnknownNameError, r"DH convention 'x'"),
]


@pytest.mark.parametrize("k", range(len(FOUND_IN_DESCRIPTIONS)))
def test_what_the_fuzz_found_in_descriptions(k):
    call, cls, match = FOUND_IN_DESCRIPTIONS[k]
    with raises(cls, match):
        call()


def test_a_huge_joint_axis_is_a_direction_not_zero():
    # sqrt(x^2 + y^2 + z^2) overflowed: the axis (1e300, 0, 0) became (0, 0, 0), a joint that never moved
    assert Joint("j", JointType.REVOLUTE, axis=(1e300, 0.0, 0.0)).axis == (1.0, 0.0, 0.0)
    urdf = (
        "<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='revolute'><parent link='a'/>"
        "<child link='b'/><axis xyz='0 1e300 0'/><limit lower='-1' upper='1'/></joint></robot>"
    )
    assert icubkin.load_urdf(urdf).segment("b").joint.axis == (0.0, 1.0, 0.0)


def test_huge_weights_are_refused_and_an_unwritten_answer_is_never_returned():
    # task and joint weights of 1e300: the weighted squared error overflowed, the kernel never found a best
    # q, and the result held uninitialised memory (errors of 4.7e-310, or NaN, from run to run)
    targets = {
        t: np.broadcast_to(ROBOT.fk(ROBOT.sample_q(seed=10 + k), t), (2, 4, 4)) for k, t in enumerate(["r_hand"])
    }
    with raises(ModelError, r"task_weights must be <= 1e\+12"):
        ROBOT.ik(targets, task_weights=np.full(6, 1e300), max_iter=10)
    with raises(ModelError, r"joint weights must be <= 1e\+12"):
        ROBOT.ik(targets, joint_weights=np.full(ROBOT.nq, 1e300), max_iter=10)
    with raises(ModelError, r"joint weights must be <= 1e\+12"):
        CHAIN.ik(TARGET, Q0, joint_weights={"r_elbow": 1e13})
    # below the validation, the solver's answer is the start where the kernel wrote none, with its true errors
    from icubkin.ik.position import solve_default

    T = np.broadcast_to(TARGET, (2, 4, 4))
    res = solve_default(
        CHAIN_MODEL, ("r_hand",), [T], Q0, [np.full(6, 1e300)], np.ones(CHAIN.nq),
        tol_pos=1e-5, tol_rot=1e-4, max_iter=10, seed=0,
    )  # fmt: skip
    assert not np.any(res.success)
    np.testing.assert_array_equal(res.q, np.broadcast_to(Q0, (2, CHAIN.nq)))
    pos, _ = icubkin.ik.pose_errors(CHAIN.fk(Q0), TARGET)
    np.testing.assert_allclose(res.pos_error, [pos, pos], rtol=1e-9)


@pytest.mark.parametrize(
    "call",
    [
        lambda: spatial.compose(np.diag([1e300, 1.0, 1.0, 1.0]), np.diag([1e300, 1.0, 1.0, 1.0])),
        lambda: spatial.inverse(np.full((4, 4), 1e300)),
        lambda: spatial.diff(spatial.translation(-1e308, 0, 0), spatial.translation(1e308, 0, 0)),
    ],
    ids=["compose", "inverse", "diff"],
)
def test_an_answer_that_overflows_is_refused(call):
    # finite inputs, infinite answers: these returned inf (found at 3*10^5 fuzz cases)
    with raises(NonFiniteError, r"the answer overflows float64"):
        call()


def test_a_huge_matrix_reads_as_its_nearest_rotation_without_overflow():
    import warnings

    R = spatial.from_rpy(0.3, -0.2, 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # scipy's matmul overflowed (a RuntimeWarning), luckily harmless
        np.testing.assert_allclose(spatial.to_quat(R * 1e300), spatial.to_quat(R), atol=1e-15)
