"""Batch shapes of the free functions over a compiled model (hypothesis): FK, Jacobian, fk_all, IK, velocity IK.

For every batch shape ``...`` (``()``, ``(1,)``, ``(3, 1, 2)``, ``(2, 3)``, empty ones, and whatever
hypothesis draws): the output has shape ``... + (4, 4)`` / ``... + (6, nq)`` / ``... + (m, 4, 4)``,
each element equals the one-configuration call on that element, and the friendly views
(``chain.fk``, ``tree.fk``, ``chain.jacobian``, ``chain.ik``, ``chain.ik_velocity``) equal the free
functions. Both a tree's model (tips named) and a chain's model (tip omitted) are crossed.

Tolerances, and why:

- batch element vs. one-configuration call: ``atol=1e-15`` (a few ulps of the O(1) entries, as in
  tests/test_kinematics.py). The batch kernels are compiled separately (``parallel=True``) and LLVM may
  vectorise their trig, so bit-for-bit equality is not promised (on the 2-core dev machine they are
  in fact bit-for-bit equal).
- friendly view vs. free function, ``data=`` vs. allocating call, a q's memory layout (C order,
  strided, Fortran order, a list): bit-for-bit, because the same compiled kernel gets the same numbers.
- IK: docs/design.md promises that restarts are drawn from a stream seeded by ``(seed, index in the
  batch)``, so "a target solved alone and the same target inside a batch may take different
  restarts". Where the solve alone does not depend on the seed (seed 0 and seed 1 give the same
  answer: it converged in its first attempt, from ``q0``), the batch element must give that answer
  too (same success, reason, iterations; ``q`` to 1e-12, a few ulps of FK carried through the
  iterations). Where restarts were drawn, nothing element-wise is promised and nothing is asserted.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import array_shapes

import icubkin
from icubkin.errors import ModelError
from icubkin.ik import pose_errors

ROBOT = icubkin.icub()
TREE = icubkin.compile(ROBOT)
CHAIN = ROBOT.chain("r_hand")
CHAIN_MODEL = icubkin.compile(CHAIN)
MODELS = {"tree": TREE, "chain": CHAIN_MODEL}  # parametrized by name: hypothesis prints its arguments
TREE_TIPS = ("r_hand", "l_foot", "head")
# (model, tip): a tree's model with each tip named, and a chain's model with the tip omitted
CASES = [pytest.param("tree", tip, id=f"tree-{tip}") for tip in TREE_TIPS] + [pytest.param("chain", None, id="chain")]

ULPS = {"rtol": 0, "atol": 1e-15}  # batch kernels are compiled apart from the one-configuration ones
SHAPES = array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=3)  # includes () and empty batches
seeds = st.integers(0, 2**32 - 1)
LAYOUTS = ("c", "strided", "fortran", "list")


def random_q(model, shape, seed, margin=0.0):
    """(shape + (nq,)) joint values uniform in the limits widened by ``margin`` [rad]."""
    rng = np.random.default_rng(seed)
    lo, up = model.lower - margin, model.upper + margin
    return lo + (up - lo) * rng.random(tuple(shape) + (model.nq,))


def laid_out(Q, layout):
    """The same values as ``Q`` in another memory layout (or as nested lists)."""
    if layout == "strided":
        wide = np.zeros(Q.shape[:-1] + (2 * Q.shape[-1],))
        wide[..., ::2] = Q
        return wide[..., ::2]
    if layout == "fortran":
        return np.asfortranarray(Q)
    if layout == "list" and Q.size:  # an empty nested list has lost the (nq,) axis: nothing to compare
        return Q.tolist()
    return Q


def elements(a, batch, tail):
    """``a`` (batch + tail) as a flat list of its elements (each of shape ``tail``)."""
    return list(np.asarray(a).reshape((-1,) + tail)) if np.prod(batch, dtype=int) else []


# --- FK, Jacobian, fk_all --------------------------------------------------------------------------------------


@pytest.mark.parametrize("model, tip", CASES)
@settings(max_examples=30, deadline=None)
@given(shape=SHAPES, seed=seeds, layout=st.sampled_from(LAYOUTS))
@example(shape=(), seed=0, layout="c")
@example(shape=(1,), seed=1, layout="c")
@example(shape=(3, 1, 2), seed=2, layout="c")
@example(shape=(2, 3), seed=3, layout="strided")
@example(shape=(0,), seed=4, layout="c")
def test_fk_and_jacobian_batches(model, tip, shape, seed, layout):
    model = MODELS[model]
    n = model.nq
    Q = random_q(model, shape, seed, margin=0.3)  # FK does not care about the limits
    q = laid_out(Q, layout)
    T = icubkin.fk(model, q, tip)
    J = icubkin.jacobian(model, q, tip)
    Jp, Tp = icubkin.jacobian(model, q, tip, with_pose=True)
    assert T.shape == shape + (4, 4) and Tp.shape == shape + (4, 4)
    assert J.shape == shape + (6, n) and Jp.shape == shape + (6, n)
    assert T.dtype == J.dtype == np.float64
    # the layout does not change a number: the same kernel gets the same values
    np.testing.assert_array_equal(T, icubkin.fk(model, np.ascontiguousarray(Q), tip))
    np.testing.assert_array_equal(J, icubkin.jacobian(model, np.ascontiguousarray(Q), tip))
    flat = elements(Q, shape, (n,))
    for k, (qk, Tk, Jk, Jpk, Tpk) in enumerate(
        zip(
            flat,
            elements(T, shape, (4, 4)),
            elements(J, shape, (6, n)),
            elements(Jp, shape, (6, n)),
            elements(Tp, shape, (4, 4)),
        )
    ):
        one_T = icubkin.fk(model, np.array(qk), tip)
        one_J = icubkin.jacobian(model, np.array(qk), tip)
        assert one_T.shape == (4, 4) and one_J.shape == (6, n)
        np.testing.assert_allclose(Tk, one_T, **ULPS, err_msg=f"fk element {k}")
        np.testing.assert_allclose(Jk, one_J, **ULPS, err_msg=f"jacobian element {k}")
        np.testing.assert_allclose(Jpk, one_J, **ULPS, err_msg=f"jacobian(with_pose) element {k}")
        np.testing.assert_allclose(Tpk, one_T, **ULPS, err_msg=f"jacobian's pose, element {k}")
    if tip is None:  # a chain's model: its tip is the default, and naming it changes nothing
        np.testing.assert_array_equal(icubkin.fk(model, Q, model.tip_name), icubkin.fk(model, Q))


@pytest.mark.parametrize("model", list(MODELS))
@settings(max_examples=30, deadline=None)
@given(shape=SHAPES, seed=seeds, layout=st.sampled_from(LAYOUTS))
@example(shape=(), seed=0, layout="c")
@example(shape=(1,), seed=1, layout="c")
@example(shape=(3, 1, 2), seed=2, layout="c")
@example(shape=(2, 3), seed=3, layout="fortran")
@example(shape=(2, 0), seed=4, layout="c")
def test_fk_all_batches(model, shape, seed, layout):
    model = MODELS[model]
    n, m = model.nq, model.nsegments
    Q = random_q(model, shape, seed, margin=0.3)
    A = icubkin.fk_all(model, laid_out(Q, layout))
    assert A.shape == shape + (m, 4, 4)
    np.testing.assert_array_equal(A, icubkin.fk_all(model, np.ascontiguousarray(Q)))
    for k, (qk, Ak) in enumerate(zip(elements(Q, shape, (n,)), elements(A, shape, (m, 4, 4)))):
        one = icubkin.fk_all(model, np.array(qk))
        assert one.shape == (m, 4, 4)
        np.testing.assert_allclose(Ak, one, **ULPS, err_msg=f"fk_all element {k}")
    # fk_all's row of a segment is that segment's fk (the tip path folds fixed frames: a few ulps)
    tips = TREE_TIPS if model.kind.value == "tree" else (model.tip_name,)
    for tip in tips:
        row = model.segment_names.index(tip)
        np.testing.assert_allclose(A[..., row, :, :], icubkin.fk(model, Q, tip), rtol=0, atol=1e-14)


@settings(max_examples=25, deadline=None)
@given(shape=SHAPES, seed=seeds)
@example(shape=(), seed=0)
@example(shape=(3, 1, 2), seed=2)
@example(shape=(2, 3), seed=3)
def test_friendly_views_equal_the_free_functions(shape, seed):
    Qc = random_q(CHAIN_MODEL, shape, seed)
    np.testing.assert_array_equal(CHAIN.fk(Qc), icubkin.fk(CHAIN_MODEL, Qc))
    np.testing.assert_array_equal(CHAIN.jacobian(Qc), icubkin.jacobian(CHAIN_MODEL, Qc))
    J, T = CHAIN.jacobian(Qc, with_pose=True)
    Jf, Tf = icubkin.jacobian(CHAIN_MODEL, Qc, with_pose=True)
    np.testing.assert_array_equal(J, Jf)
    np.testing.assert_array_equal(T, Tf)
    np.testing.assert_array_equal(CHAIN.fk_all(Qc), icubkin.fk_all(CHAIN_MODEL, Qc))
    Qt = random_q(TREE, shape, seed)
    for tip in TREE_TIPS:
        np.testing.assert_array_equal(ROBOT.fk(Qt, tip), icubkin.fk(TREE, Qt, tip))
        np.testing.assert_array_equal(ROBOT.jacobian(Qt, tip), icubkin.jacobian(TREE, Qt, tip))
    np.testing.assert_array_equal(ROBOT.fk_all(Qt), icubkin.fk_all(TREE, Qt))
    # compiling is cached on the description: the views and the free functions read one model
    assert icubkin.compile(CHAIN) is CHAIN_MODEL and icubkin.compile(ROBOT) is TREE


# --- Data ----------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("model, tip", CASES)
def test_data_buffers_hold_the_answer(model, tip):
    model = MODELS[model]
    d = icubkin.Data(model)
    q1, q2 = random_q(model, (2,), 11)
    T = icubkin.fk(model, q1, tip, data=d)
    assert T is d.T
    np.testing.assert_array_equal(T, icubkin.fk(model, q1, tip))
    J = icubkin.jacobian(model, q1, tip, data=d)
    assert J is d.J
    np.testing.assert_array_equal(J, icubkin.jacobian(model, q1, tip))
    Jp, Tp = icubkin.jacobian(model, q1, tip, with_pose=True, data=d)
    assert Jp is d.J
    np.testing.assert_array_equal(Jp, icubkin.jacobian(model, q1, tip))
    np.testing.assert_array_equal(Tp, icubkin.fk(model, q1, tip))
    # the next call with the same data overwrites the answer (documented): same buffers, new numbers
    assert icubkin.fk(model, q2, tip, data=d) is T
    np.testing.assert_array_equal(T, icubkin.fk(model, q2, tip))
    assert not np.array_equal(T, icubkin.fk(model, q1, tip))


@pytest.mark.parametrize("model, other", [(TREE, CHAIN_MODEL), (CHAIN_MODEL, TREE)], ids=["tree", "chain"])
def test_data_of_another_model_is_refused(model, other):
    tip = "r_hand"
    d = icubkin.Data(other)
    q = model.clip(model.neutral())
    with pytest.raises(ModelError, match="this Data was made for"):
        icubkin.fk(model, q, tip, data=d)
    with pytest.raises(ModelError, match="this Data was made for"):
        icubkin.jacobian(model, q, tip, data=d)
    # the model of the chain's own tip path is another model too: a Data serves the one it was made for
    with pytest.raises(ModelError, match="this Data was made for"):
        icubkin.fk(CHAIN_MODEL, CHAIN_MODEL.neutral(), data=icubkin.Data(CHAIN_MODEL.path()))


def test_ik_data_holds_the_answer():
    d = icubkin.Data(CHAIN_MODEL)
    q0 = CHAIN_MODEL.clip(CHAIN_MODEL.neutral())
    target = icubkin.fk(CHAIN_MODEL, random_q(CHAIN_MODEL, (), 12))
    res = icubkin.ik.ik(CHAIN_MODEL, target, q0, data=d)
    assert res.success
    assert np.shares_memory(res.q, d.q)  # the documented allocation-free path: the answer lives in d.q
    np.testing.assert_array_equal(res.q, icubkin.ik.ik(CHAIN_MODEL, target, q0).q)


def test_ik_data_of_another_model_is_refused():
    q0 = CHAIN_MODEL.clip(CHAIN_MODEL.neutral())
    target = icubkin.fk(CHAIN_MODEL, q0)
    with pytest.raises(ModelError, match="this Data was made for"):
        icubkin.ik.ik(CHAIN_MODEL, target, q0, data=icubkin.Data(TREE))


# --- IK --------------------------------------------------------------------------------------------------------

IK_SHAPES = array_shapes(min_dims=0, max_dims=3, min_side=1, max_side=2)  # at most 8 problems: seconds
IK_CASES = [
    pytest.param("chain", None, id="chain"),
    pytest.param("tree", ("r_hand",), id="tree-r_hand"),
    pytest.param("tree", ("r_hand", "l_foot"), id="tree-r_hand+l_foot"),
]


def _targets(model, tips, Q):
    """The poses of the tips at Q: a bare pose for a chain's model, ``{tip: pose}`` for a tree's."""
    if tips is None:
        return icubkin.fk(model, Q)
    return {t: icubkin.fk(model, Q, t) for t in tips}


def _element(targets, batch, k):
    if isinstance(targets, dict):
        return {t: np.asarray(v).reshape((-1, 4, 4))[k] for t, v in targets.items()}
    return np.asarray(targets).reshape((-1, 4, 4))[k]


# derandomize: the solver succeeds on ~99.9 % of random reachable targets (tests/test_ik_default.py), so a
# fixed set of examples keeps "all but a quarter succeed" from being a lottery; the examples still vary
@pytest.mark.parametrize("model, tips", IK_CASES)
@settings(max_examples=30, deadline=None, derandomize=True)
@given(shape=IK_SHAPES, seed=seeds, per_element_q0=st.booleans())
@example(shape=(), seed=0, per_element_q0=False)
@example(shape=(1,), seed=1, per_element_q0=False)
@example(shape=(3, 1, 2), seed=2, per_element_q0=True)
@example(shape=(2, 3), seed=3, per_element_q0=False)
def test_ik_batches(model, tips, shape, seed, per_element_q0):
    model = MODELS[model]
    n = model.nq
    Q = random_q(model, shape, seed)  # within the limits: every target is reachable
    targets = _targets(model, tips, Q)
    q0 = random_q(model, shape, seed + 1) if per_element_q0 else model.clip(model.neutral())
    res = icubkin.ik.ik(model, targets, q0)
    assert res.q.shape == shape + (n,)
    for name in ("success", "pos_error", "rot_error", "iterations", "reason"):
        assert np.shape(getattr(res, name)) == shape, name
    success = np.asarray(res.success)
    size = int(np.prod(shape, dtype=int))
    assert np.count_nonzero(~success) <= size // 4, f"{np.count_nonzero(~success)} of {size} reachable targets failed"
    # a claimed success is a solution: q within the limits and every tip on its target
    qs = res.q.reshape(-1, n)
    ok = success.reshape(-1)
    assert np.all((qs[ok] >= model.lower) & (qs[ok] <= model.upper))
    for t in tips or (None,):
        pe, re = pose_errors(icubkin.fk(model, qs, t), (targets if t is None else targets[t]).reshape(-1, 4, 4))
        assert np.all(pe[ok] <= 1e-5) and np.all(re[ok] <= 1e-4)
    Q0 = np.broadcast_to(q0, shape + (n,)).reshape(-1, n)
    fields = [np.asarray(getattr(res, f)).reshape(-1) for f in ("success", "iterations", "reason")]
    compared = 0
    for k in range(size):
        alone = icubkin.ik.ik(model, _element(targets, shape, k), Q0[k])
        assert alone.q.shape == (n,) and np.ndim(alone.success) == 0
        other_seed = icubkin.ik.ik(model, _element(targets, shape, k), Q0[k], seed=1)
        if not (np.array_equal(alone.q, other_seed.q) and alone.iterations == other_seed.iterations):
            continue  # restarts were drawn: the batch's stream (seed, k) may take others (docs/design.md)
        assert (fields[0][k], fields[1][k], fields[2][k]) == (alone.success, alone.iterations, alone.reason), k
        np.testing.assert_allclose(qs[k], alone.q, rtol=0, atol=1e-12, err_msg=f"element {k}")
        compared += 1
    if size >= 4:  # most random targets converge in the first attempt: the comparison above must have run
        assert compared >= 1


@pytest.mark.parametrize("shape", [(), (3,), (2, 1)])
def test_ik_friendly_views_equal_the_free_function(shape):
    Qc = random_q(CHAIN_MODEL, shape, 21)
    Tc = icubkin.fk(CHAIN_MODEL, Qc)
    q0 = CHAIN_MODEL.clip(CHAIN_MODEL.neutral())
    for opts in ({}, {"method": "nr_jl"}, {"seed": 3, "joint_weights": np.linspace(0.5, 2, CHAIN.nq)}):
        a, b = CHAIN.ik(Tc, q0, **opts), icubkin.ik.ik(CHAIN_MODEL, Tc, q0, **opts)
        _same_result(a, b)
    Qt = random_q(TREE, shape, 22)
    targets = {t: icubkin.fk(TREE, Qt, t) for t in ("r_hand", "l_foot")}
    qt0 = TREE.clip(TREE.neutral())
    _same_result(ROBOT.ik(targets, qt0), icubkin.ik.ik(TREE, targets, qt0))
    if shape == ():  # the tree's nr_jl takes one pose per tip (test_tree_nr_jl_takes_a_batch)
        _same_result(ROBOT.ik(targets, qt0, method="nr_jl"), icubkin.ik.ik(TREE, targets, qt0, method="nr_jl"))


def test_tree_nr_jl_takes_a_batch():
    Qt = random_q(TREE, (2,), 23)
    targets = {t: icubkin.fk(TREE, Qt, t) for t in ("r_hand", "l_foot")}
    qt0 = TREE.clip(TREE.neutral())
    res = icubkin.ik.ik(TREE, targets, qt0, method="nr_jl")
    assert res.q.shape == (2, TREE.nq) and np.shape(res.success) == (2,)
    for k in range(2):  # KDL's solvers are deterministic: an element is its own solve
        alone = icubkin.ik.ik(TREE, {t: v[k] for t, v in targets.items()}, qt0, method="nr_jl")
        np.testing.assert_array_equal(res.q[k], alone.q)
        assert res.success[k] == alone.success


def _same_result(a, b):
    for name in ("q", "success", "pos_error", "rot_error", "iterations", "reason"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


# --- velocity IK -----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("model, tip", CASES)
@settings(max_examples=25, deadline=None)
@given(shape=SHAPES, seed=seeds, method=st.sampled_from(["wdls", "pinv", "dls"]), lam=st.sampled_from([0.0, 0.05]))
@example(shape=(), seed=0, method="wdls", lam=0.0)
@example(shape=(1,), seed=1, method="wdls", lam=0.0)
@example(shape=(3, 1, 2), seed=2, method="dls", lam=0.05)
@example(shape=(2, 3), seed=3, method="pinv", lam=0.0)
def test_ik_velocity_batches(model, tip, shape, seed, method, lam):
    model = MODELS[model]
    n = model.nq
    Q = random_q(model, shape, seed)
    V = np.random.default_rng(seed + 1).normal(size=shape + (6,))
    D = icubkin.ik.ik_velocity(model, Q, V, tip=tip, method=method, lam=lam)
    assert D.shape == shape + (n,)
    assert np.all(np.isfinite(D))
    for k, (qk, vk, dk) in enumerate(zip(elements(Q, shape, (n,)), elements(V, shape, (6,)), elements(D, shape, (n,)))):
        one = icubkin.ik.ik_velocity(model, np.array(qk), np.array(vk), tip=tip, method=method, lam=lam)
        assert one.shape == (n,)
        # LAPACK on a stack of matrices vs. one matrix: equal to rounding, relative to the answer's size
        scale = max(1.0, float(np.abs(one).max()))
        np.testing.assert_allclose(dk, one, rtol=0, atol=1e-12 * scale, err_msg=f"element {k}")
    if tip is None:  # the friendly view is the free function
        np.testing.assert_array_equal(CHAIN.ik_velocity(Q, V, method=method, lam=lam), D)
