"""FK and Jacobians: kernels against their numpy twins, finite differences, batch shapes, bad input."""

import numpy as np
import pytest

import icubkin
from icubkin import spatial
from icubkin.errors import DTypeError, NonFiniteError, ShapeError
from icubkin.kernels import reference

TIPS = ["r_hand", "l_hand", "r_foot", "l_foot", "head", "r_eye", "l_eye"]
BATCHES = [(), (1,), (3, 1, 2)]


def numeric_jacobian(fk, q, h=1e-6):
    """Central differences of FK as a twist (v, w) per joint, in the base frame."""
    J = np.zeros((6, q.size))
    for i in range(q.size):
        dq = np.zeros_like(q)
        dq[i] = h
        Tp, Tm = fk(q + dq), fk(q - dq)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ fk(q)[:3, :3].T
        J[3:, i] = [dR[2, 1], dR[0, 2], dR[1, 0]]
    return J


@pytest.mark.parametrize("tip", TIPS)
def test_kernels_match_numpy_twins(robot, tip):
    Q = robot.sample_q(20, seed=1)
    model = icubkin.compile(robot).path(tip)
    for q in Q:
        np.testing.assert_allclose(robot.fk(q, tip), reference.fk_path(model.ints, model.geo, q), atol=1e-13)
        np.testing.assert_allclose(
            robot.jacobian(q, tip), reference.jacobian_path(model.ints, model.geo, q, robot.nq), atol=1e-13
        )
    all_model = icubkin.compile(robot)
    np.testing.assert_allclose(robot.fk_all(Q[0]), reference.fk_all(all_model.ints, all_model.geo, Q[0]), atol=1e-13)


def test_compiled_arrays_match_the_description(robot):
    # the product of Segment.pose along a chain (no compilation involved) equals the kernel's answer
    chain = robot.chain("r_hand")
    for q in chain.sample_q(10, seed=2):
        T, k = np.eye(4), 0
        for seg in chain.segments:
            if seg.joint.is_moving:
                T = T @ seg.pose(q[k])
                k += 1
            else:
                T = T @ seg.pose()
        np.testing.assert_allclose(chain.fk(q), T, atol=1e-13)


@pytest.mark.parametrize("tip", TIPS)
def test_jacobian_matches_central_differences(robot, tip):
    for q in robot.sample_q(5, seed=3):
        Jn = numeric_jacobian(lambda x: robot.fk(x, tip), q)
        np.testing.assert_allclose(robot.jacobian(q, tip), Jn, atol=1e-8)


def test_chain_jacobian_matches_central_differences(robot):
    chain = robot.chain("l_hand", base="r_hand")  # climbs and descends: reversed joints too
    for q in chain.sample_q(5, seed=4):
        np.testing.assert_allclose(chain.jacobian(q), numeric_jacobian(chain.fk, q), atol=1e-8)


def test_tree_fk_equals_chain_fk(robot):
    Q = robot.sample_q(50, seed=5)
    for tip in TIPS:
        chain = robot.chain(tip)
        cols = [robot.joint_names.index(n) for n in chain.joint_names]
        np.testing.assert_allclose(robot.fk(Q, tip), chain.fk(Q[:, cols]), atol=1e-14)
        J = robot.jacobian(Q, tip)
        np.testing.assert_allclose(J[:, :, cols], chain.jacobian(Q[:, cols]), atol=1e-14)
        off = [i for i in range(robot.nq) if i not in cols]
        assert np.all(J[:, :, off] == 0.0)
    everything = robot.fk_all(Q)
    for k, name in enumerate(robot.segment_names):
        np.testing.assert_allclose(everything[:, k], robot.fk(Q, name), atol=1e-14)


@pytest.mark.parametrize("shape", BATCHES)
def test_batch_shapes(robot, shape):
    chain = robot.chain("r_hand")
    Q = chain.sample_q(int(np.prod(shape)), seed=6).reshape(shape + (chain.nq,))
    T = chain.fk(Q)
    J = chain.jacobian(Q)
    assert T.shape == shape + (4, 4) and J.shape == shape + (6, chain.nq)
    flat = Q.reshape(-1, chain.nq)
    # the batch kernels are compiled separately (vectorised, threaded): equal to a few ulps, not bit for bit
    for i, q in enumerate(flat):
        np.testing.assert_allclose(T.reshape(-1, 4, 4)[i], chain.fk(q), rtol=0, atol=1e-15)
        np.testing.assert_allclose(J.reshape(-1, 6, chain.nq)[i], chain.jacobian(q), rtol=0, atol=1e-15)
    Qt = robot.sample_q(int(np.prod(shape)), seed=7).reshape(shape + (robot.nq,))
    assert robot.fk_all(Qt).shape == shape + (len(robot.segment_names), 4, 4)
    assert robot.fk(Qt, "head").shape == shape + (4, 4)
    J, T = robot.jacobian(Qt, "l_foot", with_pose=True)
    assert J.shape == shape + (6, robot.nq) and T.shape == shape + (4, 4)


def test_jacobian_with_pose_is_the_fk_pose(robot):
    chain = robot.chain("r_hand")
    q = chain.sample_q(seed=8)
    J, T = chain.jacobian(q, with_pose=True)
    np.testing.assert_allclose(T, chain.fk(q), rtol=0, atol=1e-15)  # separately compiled kernels: ulps
    np.testing.assert_allclose(J, chain.jacobian(q), rtol=0, atol=0)


def test_fk_results_are_rigid(robot):
    T = robot.fk_all(robot.sample_q(100, seed=9))
    R = T[..., :3, :3]
    assert np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max() < 1e-13


@pytest.mark.parametrize("bad", [np.zeros(9), np.zeros((2, 11)), np.zeros(())])
def test_wrong_shapes_name_the_joints(robot, bad):
    chain = robot.chain("r_hand")
    with pytest.raises(ShapeError, match=r"\(\.\.\., 10\).*torso_pitch"):
        chain.fk(bad)
    with pytest.raises(ShapeError, match="torso_pitch"):
        chain.jacobian(bad)
    with pytest.raises(ShapeError, match=r"\(\.\.\., 37\).*l_eye_vergence"):
        robot.fk_all(bad)


def test_non_numbers_are_refused(robot):
    with pytest.raises(DTypeError, match="real numbers, got an array of <U3"):
        robot.chain("r_hand").fk("abc")
    with pytest.raises(ShapeError, match="rectangular array of numbers"):
        robot.fk([[0.0] * robot.nq, [0.0]], "r_hand")  # ragged
    with pytest.raises(DTypeError, match="holds None"):  # numpy would read None as NaN: say what it is
        robot.fk([None] * robot.nq, "r_hand")
    with pytest.raises(DTypeError, match="complex"):  # numpy would drop the imaginary part with a warning
        robot.chain("r_hand").jacobian(np.zeros(10, dtype=complex))
    with pytest.raises(DTypeError, match="complex"):
        robot.chain("r_hand").ik(np.eye(4, dtype=complex))


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_q_is_refused(robot, value):
    chain = robot.chain("r_hand")
    q = np.zeros(10)
    q[6] = value
    with pytest.raises(NonFiniteError, match="r_elbow"):
        chain.fk(q)
    with pytest.raises(NonFiniteError, match="r_elbow"):
        chain.jacobian(q)
    Q = np.zeros((4, 10))
    Q[2, 6] = value
    with pytest.raises(NonFiniteError, match="r_elbow"):
        chain.fk(Q)
    with pytest.raises(NonFiniteError):
        chain.jacobian(Q)
    qt = np.zeros(robot.nq)
    qt[0] = value
    with pytest.raises(NonFiniteError, match="torso_pitch"):
        robot.fk_all(qt)
    with pytest.raises(NonFiniteError):
        robot.fk_all(np.stack([qt, qt]))


def test_lists_and_integer_arrays_are_accepted(robot):
    chain = robot.chain("r_hand")
    np.testing.assert_array_equal(chain.fk([0] * 10), chain.fk(np.zeros(10)))
    np.testing.assert_array_equal(chain.fk(np.zeros(10, dtype=int)), chain.fk(np.zeros(10)))
    Q = np.zeros((10, 4)).T  # non-contiguous batch
    np.testing.assert_array_equal(chain.fk(Q), chain.fk(np.zeros((4, 10))))


def test_floating_base_moves_the_whole_robot():
    fixed = icubkin.icub()
    floating = icubkin.icub(floating_base=True)
    assert floating.nq == fixed.nq + 6
    assert floating.joint_names[:6] == ("base_x", "base_y", "base_z", "base_yaw", "base_pitch", "base_roll")
    assert floating.base_name == "world"
    rng = np.random.default_rng(10)
    q = fixed.sample_q(seed=11)
    base = np.concatenate([rng.normal(size=3), rng.uniform(-1, 1, size=3)])
    x, y, z, yaw, pitch, roll = base
    T_base = spatial.frame(spatial.from_rpy(roll, pitch, yaw)[:3, :3], [x, y, z])
    qf = np.concatenate([base, q])
    np.testing.assert_allclose(floating.fk(qf, "root"), T_base, atol=1e-14)
    for tip in TIPS:
        np.testing.assert_allclose(floating.fk(qf, tip), T_base @ fixed.fk(q, tip), atol=1e-13)
    # the base columns of the Jacobian are derivatives of FK too
    J = floating.jacobian(qf, "r_hand")
    np.testing.assert_allclose(J, numeric_jacobian(lambda v: floating.fk(v, "r_hand"), qf), atol=1e-8)
    chain = floating.chain("l_foot")
    assert chain.joint_names[:6] == floating.joint_names[:6] and chain.base_name == "world"


def test_direct_kernel_calls_match_the_dispatcher_and_respect_layout(robot):
    """The one-configuration paths call compiled entry points directly: same answers, any q layout."""
    from icubkin.kernels.jacobian import jacobian_only

    chain = robot.chain("r_hand")
    q = chain.sample_q(seed=12)
    J_api = chain.jacobian(q)
    J_kernel = np.empty((6, 10))
    assert jacobian_only(chain.model.path().kernel_ints, chain.model.path().kernel_geo, q, J_kernel)
    np.testing.assert_array_equal(J_api, J_kernel)
    strided = np.zeros(20)
    strided[::2] = q
    view = strided[::2]  # not contiguous: must not go through the direct entry point
    np.testing.assert_array_equal(chain.fk(view), chain.fk(q))
    np.testing.assert_array_equal(chain.jacobian(view), J_api)
    readonly = q.copy()
    readonly.setflags(write=False)
    np.testing.assert_array_equal(chain.jacobian(readonly), J_api)
    np.testing.assert_array_equal(robot.fk_all(robot.sample_q(seed=1)[::1]), robot.fk_all(robot.sample_q(seed=1)))


def test_chains_and_trees_pickle_after_use(robot):
    """Bound fast paths are caches of closures: dropped when pickling, rebuilt after."""
    import pickle

    chain = robot.chain("r_hand")
    q = chain.sample_q(seed=13)
    J, T = chain.jacobian(q), chain.fk(q)
    robot.fk(robot.sample_q(seed=1), "l_foot")
    chain2 = pickle.loads(pickle.dumps(chain))
    robot2 = pickle.loads(pickle.dumps(robot))
    np.testing.assert_array_equal(chain2.jacobian(q), J)
    np.testing.assert_array_equal(chain2.fk(q), T)
    qt = robot.sample_q(seed=2)
    np.testing.assert_array_equal(robot2.fk(qt, "l_foot"), robot.fk(qt, "l_foot"))
