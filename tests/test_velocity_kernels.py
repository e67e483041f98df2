"""The compiled velocity IK (icubkin.kernels.velocity) against numpy's SVD version it replaced.

``icubkin.kernels.reference.solve_velocity`` is the numpy code the velocity IK ran before it was
compiled (numpy's LAPACK SVD); the kernels use a Jacobi SVD (icubkin.kernels._svd). Both compute
the same formulas, so they agree to rounding: to 1e-12 (relative to the answer's size) where the
weighted Jacobian is well conditioned, and where it is not, within a rounding bound that grows with
the condition number, with ours never the farther one from the exact answer (rational arithmetic).
KDL's answers are checked in tests/test_ik_velocity.py.
"""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest
from numba import njit

import icubkin
from icubkin.errors import ModelError, NonFiniteError, ShapeError
from icubkin.ik.velocity import ik_velocity, solve_velocity, weight_matrix
from icubkin.kernels import reference
from icubkin.kernels._svd import jacobi_rows

ROBOT = icubkin.icub()
CHAINS = {
    "arm10": ROBOT.chain("r_hand"),
    "arm7": ROBOT.chain("r_hand", base="torso_yaw"),
    "forearm": ROBOT.chain("r_hand", base="r_elbow"),  # fewer than six joints
}
METHODS = ("pinv", "wdls", "dls")


def _scaled(a, b) -> np.ndarray:
    return np.abs(a - b).max(axis=-1) / np.maximum(1.0, np.abs(b).max(axis=-1))


def _exact_min_norm(Jw: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``Jw^T (Jw Jw^T)^-1 c`` for a full-row-rank Jw (6, n), in rational arithmetic."""
    from fractions import Fraction as F

    A = [[F(x) for x in row] for row in Jw.tolist()]
    m, n = len(A), len(A[0])
    M = [[sum(A[i][k] * A[j][k] for k in range(n)) for j in range(m)] + [F(c[i])] for i in range(m)]
    for col in range(m):
        p = next(r for r in range(col, m) if M[r][col] != 0)
        M[col], M[p] = M[p], M[col]
        for r in range(m):
            if r != col and M[r][col] != 0:
                f = M[r][col] / M[col][col]
                M[r] = [a - f * b for a, b in zip(M[r], M[col])]
    y = [M[i][m] / M[i][i] for i in range(m)]
    return np.array([float(sum(A[i][k] * y[i] for i in range(m))) for k in range(n)])


def _cases(chain, count, seed):
    rng = np.random.default_rng(seed)
    n = chain.nq
    Q = chain.sample_q(count, seed=seed)
    V = rng.normal(size=(count, 6)) * [0.05, 0.05, 0.05, 0.5, 0.5, 0.5]
    Wq = rng.uniform(0.2, 2.0, size=(count, n))
    Wx = rng.uniform(0.2, 2.0, size=(count, 6))
    return Q, V, Wq, Wx


@pytest.mark.parametrize("name", list(CHAINS))
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("weights", ["none", "diagonal", "full"])
@pytest.mark.parametrize("null", [False, True])
def test_numba_equals_numpy(name, method, weights, null):
    chain = CHAINS[name]
    n = chain.nq
    # a seed fixed per case (Python's hash() of strings changes from one process to the next)
    Q, V, Wqs, Wxs = _cases(chain, 60, seed=zlib.crc32(repr((name, method, weights, null)).encode()) % 1000)
    J = chain.jacobian(Q)
    qp = chain.clip(chain.neutral())
    wn = np.linspace(0.2, 1.0, n)
    rng = np.random.default_rng(3)
    worst = 0.0
    for i in range(len(Q)):
        if weights == "none":
            jw = tw = None
        elif weights == "diagonal":
            jw, tw = Wqs[i], Wxs[i]
        else:  # symmetric positive definite matrices
            R = rng.normal(size=(n, n))
            jw = np.eye(n) + 0.1 * (R + R.T) / np.sqrt(n)
            S = rng.normal(size=(6, 6))
            tw = np.eye(6) + 0.1 * (S + S.T) / np.sqrt(6)
        lam = 0.0 if i % 3 == 0 else 0.05 * (i % 3)
        kw = dict(q_preferred=qp, null_weights=wn, null_gain=0.5) if null else {}
        ours, info = ik_velocity(
            chain, Q[i], V[i], method=method, lam=lam, joint_weights=jw, task_weights=tw, return_info=True, **kw
        )
        Wq, Wx = weight_matrix(jw, n, "jw"), weight_matrix(tw, 6, "tw")
        nso = (Q[i], qp, wn, 0.5) if null else ()
        ref, s, sigma_min, ls = reference.solve_velocity(J[i], V[i], lam, Wq, Wx, method, 1e-5, *nso)
        Jw = Wx @ J[i] @ Wq
        cond = np.linalg.cond(Jw)
        err = float(_scaled(ours, ref))
        assert err <= 1e-15 * max(cond, 1e3), (i, err, cond)  # rounding, both ways
        worst = max(worst, err if cond <= 1e3 else 0.0)
        if err > 1e-12 and method == "pinv" and not null and n >= 6:  # ill-conditioned: ours is the nearer one
            exact = Wq @ _exact_min_norm(Jw, Wx.T @ V[i])
            assert np.abs(ours - exact).max() <= np.abs(ref - exact).max() * 1.01, i
        assert np.abs(info.singular_values - s).max() <= 1e-14 * max(1.0, s[0])
        assert np.abs(info.sigma_min - sigma_min) <= 1e-14 * max(1.0, s[0])
        # lambda_scaled = lam sqrt(1 - (sigma_min / eps)^2) below eps: the sigma_min rounding allowed just above,
        # carried through that formula's slope (large just below eps), plus rounding of its own
        eps, ds = 1e-5, 1e-14 * max(1.0, s[0])
        slope = lam * sigma_min / (eps**2 * max(math.sqrt(max(1.0 - (sigma_min / eps) ** 2, 0.0)), 1e-6))
        assert np.abs(info.lambda_scaled - ls) <= 1e-12 * max(lam, 1e-300) + slope * ds
    assert worst <= 1e-12, f"well-conditioned cases differ from numpy by {worst:.2e}"


@pytest.mark.parametrize("method", METHODS)
def test_batched_equals_one_by_one_bit_for_bit(method):
    """The batch kernels (parallel) and the one-configuration kernels: the same bits, for every input kind."""
    chain = CHAINS["arm10"]
    n = chain.nq
    Q, V, Wq, Wx = _cases(chain, 150, seed=11)
    qp = chain.clip(chain.neutral())
    for kw in (
        {},
        {"joint_weights": Wq[0], "task_weights": Wx[0]},
        {"q_preferred": qp, "null_weights": np.linspace(0, 1, n), "null_gain": 0.3},
    ):
        batch, info = ik_velocity(
            chain, Q.reshape(10, 15, n), V.reshape(10, 15, 6), method=method, lam=0.1, return_info=True, **kw
        )
        assert batch.shape == (10, 15, n) and info.singular_values.shape == (10, 15, 6)
        one = np.array([ik_velocity(chain, Q[i], V[i], method=method, lam=0.1, **kw) for i in range(150)])
        np.testing.assert_array_equal(batch.reshape(150, n), one)
        sv = np.array(
            [
                ik_velocity(chain, Q[i], V[i], method=method, lam=0.1, return_info=True, **kw)[1].singular_values
                for i in range(150)
            ]
        )
        np.testing.assert_array_equal(info.singular_values.reshape(150, 6), sv)
        # the Jacobian-level solver: batch and loop, and the same as the model-level call
        J = chain.jacobian(Q)
        jl = solve_velocity(J, V, method=method, lam=0.1, q=Q, **kw)
        np.testing.assert_array_equal(jl, one)
        np.testing.assert_array_equal(
            np.array([solve_velocity(J[i], V[i], method=method, lam=0.1, q=Q[i], **kw) for i in range(150)]), one
        )
    # broadcasting: one twist for a batch, one configuration for many twists
    np.testing.assert_array_equal(
        ik_velocity(chain, Q[:5], V[0], method=method), [ik_velocity(chain, q, V[0], method=method) for q in Q[:5]]
    )
    np.testing.assert_array_equal(
        ik_velocity(chain, Q[0], V[:5], method=method), [ik_velocity(chain, Q[0], v, method=method) for v in V[:5]]
    )


def test_fast_path_equals_general_path():
    """The control-loop call (float64 vector, float options) and every other spelling: the same answer."""
    chain = CHAINS["arm10"]
    q = chain.sample_q(1, seed=5)[0]
    v = np.array([0.01, -0.02, 0.03, 0.1, -0.2, 0.3])
    for method in METHODS:
        fast = chain.ik_velocity(q, v, method=method, lam=0.1)
        np.testing.assert_array_equal(fast, chain.ik_velocity(q.tolist(), v.tolist(), method=method, lam=0.1))
        np.testing.assert_array_equal(fast, chain.ik_velocity(q[None], v, method=method, lam=np.float64(0.1))[0])
        np.testing.assert_array_equal(fast, ik_velocity(chain.model, np.asfortranarray(q), v, method=method, lam=0.1))
        strided = np.zeros(20)
        strided[::2] = q
        np.testing.assert_array_equal(fast, chain.ik_velocity(strided[::2], v, method=method, lam=0.1))
        np.testing.assert_array_equal(fast, chain.ik_velocity(q, v, method=method, lam=0.1, joint_weights=np.ones(10)))


def test_fast_path_errors_are_the_general_paths():
    chain = CHAINS["arm10"]
    q = chain.clip(chain.neutral())
    v = np.ones(6) * 0.01
    bad_q = q.copy()
    bad_q[4] = np.nan
    with pytest.raises(NonFiniteError, match=chain.joint_names[4]):
        chain.ik_velocity(bad_q, v)
    with pytest.raises(NonFiniteError, match="twist"):
        chain.ik_velocity(q, np.array([0.0, 0, 0, 0, 0, np.inf]))
    with pytest.raises(ModelError, match="lam"):
        chain.ik_velocity(q, v, lam=-0.1)
    with pytest.raises(NonFiniteError, match="lam"):
        chain.ik_velocity(q, v, lam=math.nan)
    with pytest.raises(ModelError, match="eps"):
        chain.ik_velocity(q, v, eps=0.0)
    with pytest.raises(ShapeError):
        chain.ik_velocity(q[:9], v)
    with pytest.raises(ShapeError):
        chain.ik_velocity(q, v[:5])
    with pytest.raises(NonFiniteError, match="weighted Jacobian"):
        chain.ik_velocity(q, v, joint_weights=np.full(10, 1e300), task_weights=np.full(6, 1e300))
    with pytest.raises(ModelError, match="non-negative"):
        chain.ik_velocity(q, v, joint_weights=np.r_[np.ones(9), -1.0])


# --- the Jacobi SVD on its own -----------------------------------------------------------------------------
@njit
def _svd_rows(A):
    k, m = A.shape
    W = np.empty(k * m + k * k)
    W[: k * m] = A.ravel()
    sweeps = jacobi_rows(W, 0, k, m, W, k * m)
    return W[: k * m].reshape(k, m).copy(), W[k * m :].reshape(k, k).copy(), sweeps


@pytest.mark.parametrize("shape", [(6, 6), (6, 10), (4, 6), (6, 13)])
def test_jacobi_rows_is_an_svd(shape):
    """Rows orthogonal, G orthogonal, A = G^T A_final, and the row lengths are numpy's singular values."""
    rng = np.random.default_rng(sum(shape))
    k, m = shape
    mats = [rng.normal(size=shape) for _ in range(20)]
    # graded, nearly rank-deficient and exactly rank-deficient rows
    mats.append(np.diag([1.0, 1e-3, 1e-6, 1e-9, 1e-12, 1e-15][:k]) @ rng.normal(size=shape))
    low = rng.normal(size=(k, 2)) @ rng.normal(size=(2, m))
    mats.append(low)
    z = rng.normal(size=shape)
    z[k - 1] = 0.0
    mats.append(z)
    for A in mats:
        Af, G, sweeps = _svd_rows(A)
        assert sweeps < 40
        assert np.abs(G @ G.T - np.eye(k)).max() <= 1e-14
        assert np.abs(G.T @ Af - A).max() <= 1e-14 * np.abs(A).max()
        lengths = np.linalg.norm(Af, axis=1)
        s = np.linalg.svd(A, compute_uv=False)
        assert np.abs(np.sort(lengths)[::-1] - s).max() <= 1e-14 * s[0]
        # mutually orthogonal rows, relative to their lengths
        keep = lengths > 1e-13 * s[0]
        U = Af[keep] / lengths[keep, None]
        assert np.abs(U @ U.T - np.eye(int(keep.sum()))).max() <= 1e-13
