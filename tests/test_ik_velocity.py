"""icubkin.ik.velocity: KDL's inverse velocity solvers, against PyKDL and against their own formulas.

The external truth is Debian's python3-pykdl (KDL 1.5), run under
``/usr/bin/python3`` by ``tests/oracle/kdl_ik_oracle.py`` once per test
session (its numpy 1.24 cannot share a process with the venv's numpy 2).
Without PyKDL the oracle tests skip, unless ``CI`` is set: then they fail.
The other tests need no oracle.
"""

from __future__ import annotations

import numpy as np
import pytest

import icubkin
from icubkin.errors import ModelError, NonFiniteError, ShapeError
from icubkin.ik.velocity import ik_velocity, solve_velocity, weight_matrix

TOL = 1e-9  # on |ours - KDL| / max(1, max |qdot_KDL|) per case


def _scaled_diff(ours, theirs) -> np.ndarray:
    """Per case: max |ours - KDL| / max(1, max |KDL|)."""
    d = np.abs(ours - theirs).max(axis=-1)
    return d / np.maximum(1.0, np.abs(theirs).max(axis=-1))


def _exact_min_norm(J, Wq, Wx, v) -> np.ndarray:
    """``Wq A^T (A A^T)^-1 Wx v`` with ``A = Wx J Wq`` (full row rank), in exact rational arithmetic."""
    from fractions import Fraction as F

    A = [[F(x) for x in row] for row in (Wx @ J @ Wq).tolist()]
    b = [F(x) for x in (Wx @ v).tolist()]
    m, n = len(A), len(A[0])
    M = [[sum(A[i][k] * A[j][k] for k in range(n)) for j in range(m)] + [b[i]] for i in range(m)]
    for c in range(m):  # Gauss-Jordan on [A A^T | b]
        p = next(r for r in range(c, m) if M[r][c] != 0)
        M[c], M[p] = M[p], M[c]
        for r in range(m):
            if r != c and M[r][c] != 0:
                f = M[r][c] / M[c][c]
                M[r] = [a - f * bb for a, bb in zip(M[r], M[c])]
    y = [M[i][m] / M[i][i] for i in range(m)]
    x = [sum(A[i][k] * y[i] for i in range(m)) for k in range(n)]
    Wqf = [[F(w) for w in row] for row in Wq.tolist()]
    return np.array([float(sum(Wqf[i][k] * x[k] for k in range(n))) for i in range(n)])


def _per_row(J, case, method, **kw):
    n = J.shape[-1]
    out, infos = np.zeros((len(J), n)), []
    for i in range(len(J)):
        out[i], info = solve_velocity(
            J[i],
            case["twist"][i],
            lam=case["lam"][i] if "lam" in case else 0.0,
            joint_weights=case["wq"][i] if "wq" in case else None,
            task_weights=case["wx"][i] if "wx" in case else None,
            method=method,
            return_info=True,
            **kw,
        )
        infos.append(info)
    return out, infos


# --- the oracle's chain is ours -------------------------------------------------------------------
@pytest.mark.parametrize("name", ["arm", "arm7"])
def test_kdl_chain_built_from_our_segments_has_our_fk_and_jacobian(kdl, name):
    chains, cases, out = kdl
    ch = chains[name]
    Q = cases[f"fk_{name}"]["q"]
    J, T = ch.jacobian(Q, with_pose=True)
    assert np.abs(T - out[f"fk_{name}|pose"]).max() <= 1e-12
    assert np.abs(J - out[f"fk_{name}|jac"]).max() <= 1e-12


# --- wdls ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["arm", "arm7"])
def test_wdls_equals_kdl_on_random_cases(kdl, name):
    """ChainIkSolverVel_wdls (setWeightJS/TS, setLambda), KDL's eps 1e-5: random q, twists, weights, lambdas."""
    chains, cases, out = kdl
    case = cases[f"wdls_{name}"]
    J = chains[name].jacobian(case["q"])
    ours, infos = _per_row(J, case, "wdls")
    theirs = out[f"wdls_{name}|qdot"]
    assert np.all(np.isfinite(ours))
    assert np.all(np.isfinite(theirs)), "these random cases are chosen where KDL is finite"
    err = _scaled_diff(ours, theirs)
    labels = np.array(case["labels"])
    off = np.flatnonzero(err > TOL)
    # The only differences allowed: lambda = 0 on a badly conditioned weighted Jacobian (the undamped
    # inverse amplifies the SVD's rounding), where ours must be the more accurate one (50-digit reference).
    assert len(off) <= 2, f"{name}: {len(off)} cases differ from KDL by more than {TOL} (scaled)"
    for i in off:
        Jw = case["wx"][i] @ J[i] @ case["wq"][i]
        cond = np.linalg.cond(Jw)
        assert case["lam"][i] == 0.0 and cond > 1e5, f"{name} case {i} ({labels[i]}): {err[i]:.3e} off KDL"
        exact = _exact_min_norm(J[i], case["wq"][i], case["wx"][i], case["twist"][i])
        scale = np.abs(exact).max()
        assert np.abs(ours[i] - exact).max() <= 1e-9 * scale < np.abs(theirs[i] - exact).max()
    for label in np.unique(labels):
        keep = (labels == label) & (err <= TOL)
        assert np.count_nonzero(keep) >= 0.9 * np.count_nonzero(labels == label)
    # KDL's diagnostics agree too
    sigma_min = np.array([i.sigma_min for i in infos])
    lam_s = np.array([i.lambda_scaled for i in infos])
    assert np.allclose(sigma_min, out[f"wdls_{name}|sigma_min"], rtol=1e-9, atol=1e-15)
    assert np.allclose(lam_s, out[f"wdls_{name}|lambda_scaled"], rtol=1e-9, atol=1e-15)
    assert np.array_equal([i.nr_zero_sigmas for i in infos], out[f"wdls_{name}|nr_zero_sigmas"])
    assert np.array_equal([bool(i.singular) for i in infos], out[f"wdls_{name}|rc"] == 100)
    # the mix exercises KDL's damping branch (sigma_min < eps, lambda_scaled > 0) and both return codes
    assert np.count_nonzero(out[f"wdls_{name}|lambda_scaled"] > 0) >= 20
    assert set(np.unique(out[f"wdls_{name}|rc"])) == {0, 100}
    assert set(case["lam"]) == {0.0, 0.1, 0.2, 0.3}


def test_wdls_seed_singular_start_q0_torso_frozen(kdl):
    """The seed's start (q = 0, Wq = diag(0,0,0,1,...)): KDL's damping never switches on there.

    sigma_min of the weighted Jacobian is about 6e-3, far above eps = 1e-5, so
    lambda_scaled = 0 and every lambda of {0, 0.1, 0.2, 0.3} gives the same
    undamped answer, in KDL and here; the torso does not move.
    """
    chains, cases, out = kdl
    case = cases["wdls_arm"]
    rows = np.flatnonzero(np.array(case["labels"]) == "q0_torso_frozen")
    assert set(case["lam"][rows]) == {0.0, 0.1, 0.2, 0.3}
    assert np.all(case["q"][rows] == 0.0)
    J = chains["arm"].jacobian(case["q"][rows])
    sub = {k: case[k][rows] for k in ("twist", "wq", "wx", "lam")}
    ours, infos = _per_row(J, sub, "wdls")
    theirs = out["wdls_arm|qdot"][rows]
    assert _scaled_diff(ours, theirs).max() <= TOL
    assert np.all(ours[:, :3] == 0.0) and np.all(theirs[:, :3] == 0.0)
    assert np.all(out["wdls_arm|lambda_scaled"][rows] == 0.0)
    assert min(float(i.sigma_min) for i in infos) > 1e-3
    undamped = _per_row(J, dict(sub, lam=np.zeros(len(rows))), "wdls")[0]
    assert np.abs(ours - undamped).max() == 0.0


def test_wdls_where_kdl_is_nan_ours_is_the_minimum_norm_answer(kdl, kdl_ik_oracle):
    """KDL's wdls divides 0 by 0 when a weighted singular value is exactly zero and lambda = 0.

    Cases: task weights (1,1,1,0,0,0) and all zero; joint weights all zero,
    two or five joints free. At lambda = 0 KDL answers NaN; ours is finite and
    equals the minimum-norm answer ``Wq pinv(Wx J Wq) Wx v``, which is also
    the limit lambda -> 0+ (KDL's own answer at lambda = 1e-3). At lambda > 0
    KDL is finite and we agree with it.
    """
    chains, cases, out = kdl
    oracle = kdl_ik_oracle
    arm = chains["arm"]
    nan_cases = 0
    for spec in oracle.SINGULAR_SPECS:
        by_lam = {}
        for lam in oracle.SINGULAR_LAMBDAS:
            case = cases[f"singular_{spec}_{lam}"]
            J = arm.jacobian(case["q"])
            ours, _ = _per_row(J, case, "wdls")
            theirs = out[f"singular_{spec}_{lam}|qdot"]
            assert np.all(np.isfinite(ours)), f"{spec}, lambda {lam}: ours not finite"
            by_lam[lam] = (ours, theirs, J, case)
            if lam > 0:
                assert np.all(np.isfinite(theirs))
                assert _scaled_diff(ours, theirs).max() <= TOL, f"{spec}, lambda {lam}"
        ours0, theirs0, J, case = by_lam[0.0]
        nan_rows = ~np.all(np.isfinite(theirs0), axis=1)
        nan_cases += int(nan_rows.sum())
        min_norm = np.array(
            [
                case["wq"][i] @ np.linalg.pinv(case["wx"][i] @ J[i] @ case["wq"][i]) @ case["wx"][i] @ case["twist"][i]
                for i in range(len(J))
            ]
        )
        assert np.abs(ours0 - min_norm).max() <= 1e-9, f"{spec}: not the minimum-norm answer"
        limit = by_lam[1e-3][1]  # KDL at a small positive lambda
        assert np.abs(ours0 - limit).max() <= 1e-8, f"{spec}: not KDL's lambda -> 0+ limit"
    assert nan_cases >= 20, "KDL 1.5 returns NaN in these cases (the reason for this test)"


# --- pinv, pinv_nso ------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["arm", "arm7"])
@pytest.mark.parametrize("eps", [1e-5, 0.05])
def test_pinv_equals_kdl(kdl, name, eps):
    chains, cases, out = kdl
    case = cases[f"pinv_{name}_{eps}"]
    J = chains[name].jacobian(case["q"])
    ours, info = solve_velocity(J, case["twist"], method="pinv", eps=eps, return_info=True)
    theirs = out[f"pinv_{name}_{eps}|qdot"]
    assert _scaled_diff(ours, theirs).max() <= TOL
    assert np.array_equal(info.singular, out[f"pinv_{name}_{eps}|rc"] == 100)
    if eps == 0.05:  # the truncation is exercised
        assert np.count_nonzero(info.singular) >= 10


@pytest.mark.parametrize("name", ["arm", "arm7"])
@pytest.mark.parametrize("eps", [1e-5, 0.05])
@pytest.mark.parametrize("alpha", [0.25, 1.0])
def test_pinv_nso_equals_kdl(kdl, name, eps, alpha):
    """ChainIkSolverVel_pinv_nso: setOptPos, setWeights (some zero), setAlpha."""
    chains, cases, out = kdl
    key = f"nso_{name}_{eps}_{alpha}"
    case = cases[key]
    J = chains[name].jacobian(case["q"])
    ours = solve_velocity(
        J,
        case["twist"],
        method="pinv",
        eps=eps,
        q=case["q"],
        q_preferred=case["opt_pos"],
        null_weights=case["weights"],
        null_gain=alpha,
    )
    theirs = out[f"{key}|qdot"]
    assert _scaled_diff(ours, theirs).max() <= TOL
    assert np.all(out[f"{key}|rc"] == 0)
    plain = out[f"pinv_{name}_{eps}|qdot"]
    assert np.abs(theirs - plain).max() > 1e-3, "the null-space term is not negligible in these cases"


# --- without the oracle: formulas, properties, validation ---------------------------------------------------
@pytest.fixture(scope="module")
def arm():
    return icubkin.icub().chain("r_hand")


@pytest.fixture(scope="module")
def samples(arm):
    rng = np.random.default_rng(7)
    Q = arm.sample_q(20, seed=3)
    return Q, arm.jacobian(Q), rng.normal(size=(20, 6))


def _svd_formula(J, v, f, Wq=None, Wx=None):
    n = J.shape[1]
    Wq = np.eye(n) if Wq is None else Wq
    Wx = np.eye(6) if Wx is None else Wx
    U, s, Vt = np.linalg.svd(Wx @ J @ Wq, full_matrices=False)
    return Wq @ Vt.T @ (f(s) * (U.T @ Wx.T @ v))


def test_dls_is_the_seeds_formula_with_lam_squared(samples):
    """dls: every 1/s -> s/(s^2 + lam^2); lam = sqrt(seed's lambda) gives the seed's s/(s^2 + lambda)."""
    _, J, V = samples
    Wq = np.diag(np.linspace(0.5, 2.0, 10))
    for lam in (0.05, 0.2):
        for i in range(5):
            ours = solve_velocity(J[i], V[i], lam=lam, method="dls", joint_weights=np.diag(Wq))
            ref = _svd_formula(J[i], V[i], lambda s, lam=lam: s / (s * s + lam * lam), Wq)
            assert np.abs(ours - ref).max() <= 1e-12
    seed_lambda = 0.04
    ours = solve_velocity(J[0], V[0], lam=np.sqrt(seed_lambda), method="dls")
    assert np.abs(ours - _svd_formula(J[0], V[0], lambda s: s / (s * s + seed_lambda))).max() <= 1e-12


def test_dls_damps_always_wdls_only_below_eps(samples):
    """The same lam: dls changes a well-conditioned answer, KDL's wdls does not (sigma_min > eps)."""
    _, J, V = samples
    wdls0 = solve_velocity(J[0], V[0], lam=0.0, method="wdls")
    wdls = solve_velocity(J[0], V[0], lam=0.2, method="wdls")
    dls = solve_velocity(J[0], V[0], lam=0.2, method="dls")
    assert np.abs(wdls - wdls0).max() == 0.0
    assert np.abs(dls - wdls0).max() > 1e-3
    assert np.linalg.norm(dls) < np.linalg.norm(wdls0)


def test_pinv_is_the_pseudo_inverse_and_tracks_the_twist(arm, samples):
    Q, J, V = samples
    for i in range(5):
        qd = ik_velocity(arm, Q[i], V[i], method="pinv")
        assert np.abs(qd - np.linalg.pinv(J[i]) @ V[i]).max() <= 1e-9
        assert np.abs(J[i] @ qd - V[i]).max() <= 1e-9


def test_pinv_truncates_below_eps():
    J = np.zeros((6, 7))
    J[:6, :6] = np.diag([3.0, 2.0, 1.0, 0.5, 0.01, 1e-6])
    v = np.ones(6)
    qd = solve_velocity(J, v, method="pinv", eps=1e-5)
    assert np.allclose(qd[:6], [1 / 3, 1 / 2, 1, 2, 100, 0])
    qd = solve_velocity(J, v, method="pinv", eps=0.1)
    assert np.allclose(qd[:6], [1 / 3, 1 / 2, 1, 2, 0, 0])
    # wdls with lambda = 0 inverts a singular value below eps undamped (KDL's formula), with lambda > 0 damps it
    w0 = solve_velocity(J, v, method="wdls", lam=0.0)
    assert np.isclose(w0[5], 1e6)
    w = solve_velocity(J, v, method="wdls", lam=0.1)
    ls = 0.1 * np.sqrt(1 - (1e-6 / 1e-5) ** 2)
    assert np.isclose(w[5], 1e-6 / (1e-12 + ls * ls)) and np.allclose(w[:5], w0[:5])


def test_task_weights_do_not_matter_when_the_task_is_feasible(samples):
    """KDL's documentation: with rank J = 6, the task weighting does not change the answer."""
    _, J, V = samples
    for method in ("pinv", "wdls"):
        plain = solve_velocity(J[1], V[1], method=method)
        weighted = solve_velocity(J[1], V[1], method=method, task_weights=[5, 1, 0.3, 2, 0.7, 1])
        assert np.abs(plain - weighted).max() <= 1e-9


@pytest.mark.parametrize("method", ["pinv", "wdls", "dls"])
def test_zero_joint_weights_freeze_joints(samples, method):
    _, J, V = samples
    w = np.array([0, 0, 0, 1, 1, 1, 1, 1, 1, 1.0])
    qd = solve_velocity(J[:5], V[:5], method=method, lam=0.1, joint_weights=w)
    assert np.all(qd[:, :3] == 0.0)
    assert np.all(np.abs(qd[:, 3:]).max(axis=1) > 0)


@pytest.mark.parametrize("method", ["pinv", "wdls", "dls"])
def test_never_nan(samples, method):
    """Zero weights, lambda 0, singular and zero Jacobians: always finite; a zero problem gives zero."""
    _, J, V = samples
    rng = np.random.default_rng(5)
    singular = J[:4].copy()
    singular[:, :, 5:] = 0.0
    singular[:, 3, :] = singular[:, 4, :]  # rank < 6
    cases = [
        (J[:4], {"joint_weights": np.zeros(10)}),
        (J[:4], {"task_weights": np.zeros(6)}),
        (J[:4], {"task_weights": [1, 1, 1, 0, 0, 0]}),
        (J[:4], {"joint_weights": [0, 0, 0, 0, 0, 0, 0, 1, 1, 1]}),
        (singular, {}),
        (np.zeros((4, 6, 10)), {}),
        (J[:4], {"joint_weights": np.diag(rng.uniform(0, 1, 10)) * 0}),
    ]
    for Jc, kw in cases:
        for lam in (0.0, 0.2):
            qd = solve_velocity(Jc, V[:4], method=method, lam=lam, **kw)
            assert qd.shape == (4, 10) and np.all(np.isfinite(qd)), (kw, lam)
    assert np.all(solve_velocity(np.zeros((6, 10)), V[0], method=method) == 0.0)
    assert np.all(solve_velocity(J[0], V[0], method=method, joint_weights=np.zeros(10)) == 0.0)


def test_zero_singular_value_gets_no_motion():
    """A rounding-level singular value is a zero one: the minimum-norm answer, in every method."""
    J = np.zeros((6, 6))
    J[:5, :5] = np.diag([2.0, 1.5, 1.0, 0.5, 0.25])
    v = np.arange(1.0, 7.0)
    for method in ("pinv", "wdls", "dls"):
        qd = solve_velocity(J, v, method=method, lam=0.0)
        assert np.allclose(qd, np.linalg.pinv(J) @ v), method
        assert qd[5] == 0.0


def test_batched_equals_one_by_one(samples):
    _, J, V = samples
    kw = dict(lam=0.2, joint_weights=[0.5, 1, 1, 2, 1, 1, 0.3, 1, 1, 1], task_weights=[1, 1, 1, 0.5, 0.5, 0.5])
    for method in ("pinv", "wdls", "dls"):
        batch, info = solve_velocity(J.reshape(4, 5, 6, 10), V.reshape(4, 5, 6), method=method, return_info=True, **kw)
        assert batch.shape == (4, 5, 10) and info.sigma_min.shape == (4, 5) and info.singular.shape == (4, 5)
        single = np.array([solve_velocity(J[i], V[i], method=method, **kw) for i in range(20)])
        assert np.abs(batch.reshape(20, 10) - single).max() <= 1e-12
    # one twist for many Jacobians broadcasts
    assert solve_velocity(J, V[0]).shape == (20, 10)


def test_ik_velocity_uses_the_chains_jacobian(arm, samples):
    Q, J, V = samples
    a = ik_velocity(arm, Q[:3], V[:3], method="wdls", lam=0.1)
    b = solve_velocity(J[:3], V[:3], method="wdls", lam=0.1)
    assert np.abs(a - b).max() == 0.0


@pytest.mark.parametrize("method", ["pinv", "wdls", "dls"])
def test_null_space_motion_leaves_the_tip_alone_and_moves_toward_the_preference(arm, samples, method):
    Q, J, V = samples
    qp = np.clip(np.zeros(10), arm.lower, arm.upper)
    w = [0, 0, 0, 1, 1, 1, 1, 1, 1, 1] if method != "pinv" else None
    for i in range(5):
        base = solve_velocity(J[i], V[i], method=method, lam=0.05, joint_weights=w)
        nso = solve_velocity(
            J[i], V[i], method=method, lam=0.05, joint_weights=w, q=Q[i], q_preferred=qp, null_gain=0.5
        )
        d = nso - base
        assert np.abs(J[i] @ d).max() <= 1e-9, "the null-space term moves the tip"
        assert np.linalg.norm(d) > 1e-6
        assert d @ (Q[i] - qp) < 0, "the null-space term does not decrease the cost"
        if w is not None:
            assert np.all(d[:3] == 0.0), "the null-space term moves frozen joints"
    # at the preferred configuration there is nothing to do (KDL: A <= 1e-9)
    same = solve_velocity(J[0], V[0], method="pinv", q=Q[0], q_preferred=Q[0])
    assert np.abs(same - solve_velocity(J[0], V[0], method="pinv")).max() == 0.0


def test_short_chain_fewer_than_six_joints():
    """n < 6: KDL's sigma_min is 0, so wdls damps every singular value below eps with lambda itself."""
    robot = icubkin.icub()
    ch = robot.chain("r_hand", base="r_elbow")
    assert ch.nq < 6
    q = np.clip(np.zeros(ch.nq), ch.lower, ch.upper)
    v = np.array([0.01, 0, 0, 0.1, 0, 0])
    qd, info = ik_velocity(ch, q, v, method="wdls", lam=0.2, return_info=True)
    assert qd.shape == (ch.nq,) and np.all(np.isfinite(qd))
    assert info.sigma_min == 0.0 and np.isclose(info.lambda_scaled, 0.2) and not info.singular
    J = ch.jacobian(q)
    assert np.abs(qd - np.linalg.pinv(J) @ v).max() <= 1e-9  # no singular value below eps here


def test_validation_errors(samples):
    _, J, V = samples
    J0, v0 = J[0], V[0]
    with pytest.raises(ShapeError):
        solve_velocity(J0[:5], v0)
    with pytest.raises(ShapeError):
        solve_velocity(J0, v0[:5])
    with pytest.raises(ShapeError):
        solve_velocity(J[:3], V[:2])
    with pytest.raises(NonFiniteError):
        solve_velocity(J0, np.r_[v0[:5], np.nan])
    with pytest.raises(NonFiniteError):
        solve_velocity(np.where(J0 == J0[0, 0], np.inf, J0), v0)
    with pytest.raises(ModelError):
        solve_velocity(J0, v0, joint_weights=[1] * 9 + [-1])
    with pytest.raises(ModelError):
        solve_velocity(J0, v0, task_weights=[1, 1, 1, 1, 1, -0.1])
    with pytest.raises(ShapeError):
        solve_velocity(J0, v0, joint_weights=np.ones(9))
    with pytest.raises(NonFiniteError):
        solve_velocity(J0, v0, joint_weights=[np.nan] + [1] * 9)
    M = np.eye(6)
    M[0, 1] = 0.5
    with pytest.raises(ModelError):
        solve_velocity(J0, v0, task_weights=M)  # not symmetric
    with pytest.raises(ModelError):
        solve_velocity(J0, v0, task_weights=-np.eye(6))  # not positive semi-definite
    with pytest.raises(ModelError):
        solve_velocity(J0, v0, method="svd")
    with pytest.raises(ModelError):
        solve_velocity(J0, v0, lam=-0.1)
    with pytest.raises(ModelError):
        solve_velocity(J0, v0, eps=0.0)
    with pytest.raises(NonFiniteError):
        solve_velocity(J0, v0, lam=np.nan)
    with pytest.raises(ShapeError):
        solve_velocity(J0, v0, q_preferred=np.zeros(10))  # needs q
    with pytest.raises(ModelError):
        solve_velocity(J0, v0, q=np.zeros(10), q_preferred=np.zeros(10), null_weights=-np.ones(10))
    for err in (ShapeError, NonFiniteError, ModelError):
        assert issubclass(err, ValueError)


def test_weight_matrix_forms():
    assert np.array_equal(weight_matrix(None, 3, "w"), np.eye(3))
    assert np.array_equal(weight_matrix([1, 2, 0], 3, "w"), np.diag([1.0, 2.0, 0.0]))
    M = np.array([[2.0, 0.5], [0.5, 1.0]])
    assert np.array_equal(weight_matrix(M, 2, "w"), M)
