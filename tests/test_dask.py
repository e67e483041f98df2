"""icubkin.dask: FK, Jacobian and IK over dask arrays equal the direct batch calls, bit for bit.

Blocks run on dask's threaded scheduler (several threads launching batches at once, which
icubkin's kernels.threads.launch makes safe) and on the synchronous one.
"""

import numpy as np
import pytest

da = pytest.importorskip("dask.array", reason="icubkin.dask needs the dask extra (pip install 'icubkin[dask]')")

import icubkin  # noqa: E402
import icubkin.dask as ikd  # noqa: E402
from icubkin.errors import ModelError, ShapeError  # noqa: E402


@pytest.fixture(scope="module")
def model():
    return icubkin.compile(icubkin.icub().chain("r_hand"))


@pytest.fixture(scope="module")
def Q(model):
    return model.clip(np.random.default_rng(3).uniform(-1.5, 1.5, (2, 150, model.nq)))


@pytest.mark.parametrize("chunks", [(-1, -1, -1), (1, 40, -1), (2, 7, 3)])
def test_fk_and_jacobian_equal_the_direct_calls(model, Q, chunks):
    Qd = da.from_array(Q, chunks=chunks)  # (2, 7, 3): the joint axis split too, and rechunked whole
    T = ikd.fk(model, Qd)
    J = ikd.jacobian(model, Qd, "r_hand")
    assert T.shape == (2, 150, 4, 4) and J.shape == (2, 150, 6, model.nq)
    Tc, Jc = T.compute(scheduler="threads"), J.compute(scheduler="threads")
    assert np.array_equal(Tc, icubkin.fk(model, Q, "r_hand"))
    assert np.array_equal(Jc, icubkin.jacobian(model, Q, "r_hand"))


def test_fk_of_another_tip_and_of_a_chain(model, Q):
    arm = icubkin.icub().chain("r_hand")
    Qd = da.from_array(Q[0], chunks=(50, -1))
    assert np.array_equal(ikd.fk(arm, Qd, "r_elbow").compute(), icubkin.fk(model, Q[0], "r_elbow"))


def test_ik_one_chunk_is_the_direct_call(model, Q):
    T = icubkin.fk(model, Q[0, :60])
    direct = icubkin.ik.ik(model, T, max_iter=300, seed=7)
    res = ikd.ik(model, da.from_array(T, chunks=-1), max_iter=300, seed=7).compute()
    for field in ("q", "success", "pos_error", "rot_error", "iterations", "reason"):
        assert np.array_equal(getattr(res, field), getattr(direct, field)), field
    assert res.success.any()


def test_ik_blocks_are_direct_calls_with_their_block_seed(model, Q):
    T = icubkin.fk(model, Q[0, :90])
    T[1::3, :3, 3] += 0.5  # out of reach: these restart, so the seeds matter
    q0 = model.clip(np.zeros(model.nq))
    res = ikd.ik(model, da.from_array(T, chunks=(30, 4, 4)), q0, max_iter=250, seed=5).compute(scheduler="threads")
    parts = [
        icubkin.ik.ik(model, T[k : k + 30], q0, max_iter=250, seed=ikd.block_seed(5, k // 30)) for k in (0, 30, 60)
    ]
    assert np.array_equal(res.q, np.concatenate([p.q for p in parts]))
    assert np.array_equal(res.iterations, np.concatenate([p.iterations for p in parts]))
    assert list(res.reason) == [r for p in parts for r in p.reason]
    assert not res.success[1::3].any() and "target out of reach" in set(res.reason)
    assert ikd.block_seed(5, 0) == 5 and len({ikd.block_seed(5, k) for k in range(100)}) == 100


def test_ik_with_a_dask_q0_and_options(model, Q):
    T = icubkin.fk(model, Q[1, :40])
    q0 = model.clip(Q[0, :40])
    res = ikd.ik(
        model,
        da.from_array(T, chunks=(20, 4, 4)),
        da.from_array(q0, chunks=(10, -1)),
        task_weights="position",
        frozen=("torso_pitch",),
        max_iter=100,
    ).compute()
    parts = [
        icubkin.ik.ik(
            model,
            T[k : k + 20],
            q0[k : k + 20],
            task_weights="position",
            frozen=("torso_pitch",),
            max_iter=100,
            seed=ikd.block_seed(0, k // 20),
        )
        for k in (0, 20)
    ]
    assert np.array_equal(res.q, np.concatenate([p.q for p in parts]))
    assert np.array_equal(res.q[:, 0], q0[:, 0])  # the frozen joint stayed put


def test_bad_input_fails_before_any_task(model):
    with pytest.raises(ShapeError):
        ikd.fk(model, da.zeros((5, model.nq + 1)))
    with pytest.raises(ShapeError):
        ikd.ik(model, da.zeros((5, 3, 4)))
    with pytest.raises(ModelError):  # KDL's methods take no seed, as icubkin.ik.ik says
        ikd.ik(model, da.from_array(np.eye(4)[None]), method="nr", seed=3)
    with pytest.raises(ModelError):
        ikd.ik(model, da.from_array(np.eye(4)[None]), tol_pos=-1.0)
    with pytest.raises(icubkin.UnknownNameError):
        ikd.fk(model, da.zeros((5, model.nq)), "no_such_tip")


def test_kdl_method_by_blocks(model, Q):
    T = icubkin.fk(model, Q[0, :8])
    res = ikd.ik(model, da.from_array(T, chunks=(4, 4, 4)), method="lma", max_iter=50).compute()
    direct = icubkin.ik.ik(model, T, method="lma", max_iter=50)
    assert np.array_equal(res.q, direct.q) and np.array_equal(res.success, direct.success)


def test_client_refuses_a_size_for_a_running_cluster():
    with pytest.raises(ModelError, match="LocalCluster"):
        with ikd.client("tcp://127.0.0.1:1", workers=2):
            pass
