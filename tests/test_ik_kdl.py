"""icubkin.ik.kdl: KDL 1.5's position solvers (NR, NR_JL, LMA), against PyKDL run on the same inputs.

The oracle (``tests/oracle/kdl_ik_oracle.py``, Debian's python3-pykdl under
``/usr/bin/python3``) runs once per test session; its chains are built from
icubkin's own segments. Without PyKDL these tests skip, unless ``CI`` is
set: then they fail. The tests at the end need no oracle.

What is compared: the returned ``q`` (to 1e-8 rad) and KDL's return code,
on 200 targets per chain (the 10-joint ``arm`` root -> r_hand and the 7-joint
``arm7`` torso_yaw -> r_hand), targets = FK of random q within the limits,
q0 = zeros clipped into the limits, KDL's default eps and maxiter.

The one stated exception is NR without limits from the clipped zeros: there
sigma_min of J(q0) is about 1e-3, so the first pinv step is hundreds of
radians, and each later step multiplies the rounding differences of the two
implementations (sin/cos of large angles, the SVD) by about 1/sigma_min: the
first step agrees to 1e-13 relative, the second to 1e-10, then the paths part.
There we assert the first two steps, the agreement of KDL's verdicts, and
that every converged answer of ours reaches the target, and count the
configurations that differ.
"""

from __future__ import annotations

import numpy as np
import pytest

import icubkin
from icubkin.errors import InvalidFrameError, ModelError, NonFiniteError, ShapeError
from icubkin.ik import kdl as K
from icubkin.ik.result import IKReason, IKResult

Q_TOL = 1e-8


def _velocity(spec: dict) -> dict:
    """An oracle velocity spec as solve_velocity options."""
    if spec["solver"] == "pinv":
        return {"method": "pinv", "eps": spec["eps"]}
    return {
        "method": "wdls",
        "eps": spec["eps"],
        "lam": spec["lam"],
        "joint_weights": np.array(spec["wq"]),
        "task_weights": np.array(spec["wx"]),
    }


def _run(chains, case):
    ch = chains[case["chain"]]
    if case["kind"] == "nr_jl":
        return K.kdl_nr_jl(
            ch,
            case["targets"],
            case["q0"],
            lower=case["lower"],
            upper=case["upper"],
            maxiter=case["maxiter"],
            eps=case["eps"],
            velocity=_velocity(case["vel"]),
            return_code=True,
        )
    if case["kind"] == "nr":
        return K.kdl_nr(
            ch,
            case["targets"],
            case["q0"],
            maxiter=case["maxiter"],
            eps=case["eps"],
            velocity=_velocity(case["vel"]),
            return_code=True,
        )
    kw = {} if case["L"] is None else {"weights": case["L"]}
    return K.kdl_lma(
        ch,
        case["targets"],
        case["q0"],
        eps=case["eps"],
        maxiter=case["maxiter"],
        eps_joints=case["eps_joints"],
        return_code=True,
        **kw,
    )


def _compare(kdl, name):
    chains, cases, out = kdl
    res, code = _run(chains, cases[name])
    kq, kc = out[f"{name}|q"], out[f"{name}|rc"]
    d = np.abs(res.q - kq).max(axis=1)
    return res, code, kq, kc, d


def test_kdl_diff_equals_pykdl_diff(kdl):
    """KDL's diff(F1, F2): small angles (KDL reads < ~5e-7 rad as 0), angles near pi, generic ones."""
    chains, cases, out = kdl
    case = cases["diff"]
    ours = K.kdl_diff(case["T1"], case["T2"])
    theirs = out["diff|twist"]
    assert np.abs(ours - theirs).max() <= 1e-9
    # where KDL is coarse, icubkin.spatial.diff (scipy's rotation vector) is not KDL's diff
    sp = icubkin.spatial.diff(case["T1"], case["T2"])
    small = np.abs(sp - theirs)[:100].max(axis=1)
    assert small.max() > 1e-8, "expected spatial.diff to differ from KDL's at tiny angles"
    assert np.abs(sp - theirs)[200:].max() <= 1e-9


@pytest.mark.parametrize("name", ["arm", "arm7"])
def test_fk_of_the_oracle_chain_is_ours(kdl, name):
    chains, cases, out = kdl
    T = chains[name].fk(cases[f"fk_{name}"]["q"])
    assert np.abs(T - out[f"fk_{name}|pose"]).max() <= 1e-12


@pytest.mark.parametrize("name", ["arm", "arm7"])
def test_nr_jl_equals_kdl(kdl, name):
    """ChainIkSolverPos_NR_JL + ChainIkSolverVel_pinv on 200 targets: the same q and the same return code."""
    res, code, kq, kc, d = _compare(kdl, f"nr_jl_{name}")
    assert len(d) == 200
    assert np.array_equal(code, kc)
    assert d.max() <= Q_TOL, f"max |q - q_KDL| = {d.max():.3e}"
    assert np.array_equal(res.success, kc == K.E_NOERROR)
    assert np.all(res.reason[kc == K.E_MAX_ITERATIONS_EXCEEDED] == IKReason.MAX_ITERATIONS.value)
    lo, up = kdl[0][name].lower, kdl[0][name].upper
    assert np.all((res.q >= lo) & (res.q <= up))
    assert np.all(res.pos_error[res.success] < 1e-6) and np.all(res.rot_error[res.success] < 2e-6)


@pytest.mark.parametrize("name", ["arm", "arm7"])
@pytest.mark.parametrize("weights", ["default", "L"])
def test_lma_equals_kdl(kdl, name, weights):
    """ChainIkSolverPos_LMA: KDL's default constructor (L = 1,1,1,0.01,0.01,0.01) and L = (1,1,1,0.1,0.1,0.1)."""
    res, code, kq, kc, d = _compare(kdl, f"lma_{name}" if weights == "default" else f"lma_L_{name}")
    assert len(d) == (200 if weights == "default" else 50)
    assert np.array_equal(code, kc)
    assert d.max() <= Q_TOL, f"max |q - q_KDL| = {d.max():.3e}"
    assert np.array_equal(res.success, kc == K.E_NOERROR)
    assert np.all(res.pos_error[res.success] < 1e-5)


def test_lma_default_weights_are_kdls(kdl):
    """kdl_lma's default weights are KDL's default L: our default run equals PyKDL's default constructor."""
    assert K.LMA_DEFAULT_WEIGHTS == (1.0, 1.0, 1.0, 0.01, 0.01, 0.01)
    chains, cases, out = kdl
    case = cases["lma_arm"]
    assert case["L"] is None
    res = K.kdl_lma(chains["arm"], case["targets"][:20], case["q0"][:20])
    assert np.abs(res.q - out["lma_arm|q"][:20]).max() <= Q_TOL


def _check_nr(kdl, name):
    """NR (no limits) against KDL: exact where KDL's answer stayed within one turn, else the stated exception.

    Returns (number of configurations that differ, number of KDL answers with a joint beyond 2 pi).
    """
    chains, cases, out = kdl
    res, code, kq, kc, d = _compare(kdl, name)
    tame = np.abs(kq).max(axis=1) <= 2 * np.pi
    assert np.array_equal(code[tame], kc[tame])
    assert d[tame].max(initial=0.0) <= Q_TOL, f"{name}: max |q - q_KDL| = {d[tame].max():.3e} on tame paths"
    # wild paths (a joint beyond 2 pi: steps of radians amplified by 1/sigma_min): verdicts and poses
    agree = np.mean(code == kc)
    assert agree >= 0.9, f"{name}: only {agree:.0%} of KDL's verdicts reproduced"
    assert np.all(res.pos_error[res.success] < 1e-6)
    ch, targets = chains[cases[name]["chain"]], cases[name]["targets"]
    conv = kc == K.E_NOERROR
    assert np.all(icubkin.ik.result.pose_errors(ch.fk(kq[conv]), targets[conv])[0] < 1e-6)
    return int(np.count_nonzero(d > Q_TOL)), int(np.count_nonzero(~tame))


@pytest.mark.parametrize("name", ["arm", "arm7"])
def test_nr_equals_kdl_from_near_the_answer(kdl, name):
    """ChainIkSolverPos_NR + pinv from q0 within 0.3 rad of a solution (50 targets)."""
    n_diff, n_wild = _check_nr(kdl, f"nr_near_{name}")
    assert n_diff <= 2 and n_diff <= n_wild
    res = _compare(kdl, f"nr_near_{name}")[0]
    assert np.mean(res.success) >= 0.95
    print(f"\nNR near the answer, {name}: {n_diff}/50 configurations differ from KDL's (all on wild paths)")


@pytest.mark.parametrize("name", ["arm", "arm7"])
def test_nr_from_the_clipped_zeros_parts_from_kdl_only_by_amplified_rounding(kdl, name):
    """NR without limits from q0 = clip(0): the stated exception (see the module docstring)."""
    for m, tol in ((1, 1e-9), (2, 1e-6)):  # the first two steps agree (relative), then rounding is amplified
        res, code, kq, kc, d = _compare(kdl, f"nr_far_{name}_{m}")
        scale = np.maximum(1.0, np.abs(kq).max(axis=1))
        assert (d / scale).max() <= tol, f"step {m}: {(d / scale).max():.3e} relative"
        assert np.array_equal(code, kc)
    n_diff, n_wild = _check_nr(kdl, f"nr_far_{name}_100")
    assert n_diff <= n_wild
    print(
        f"\nNR from clip(0), {name}: {n_diff}/50 configurations differ from KDL's, "
        f"{n_wild}/50 KDL answers have a joint beyond 2 pi"
    )


@pytest.mark.parametrize("lam", [0.0, 0.2])
def test_seed_experiment_nr_jl_wdls_torso_frozen(kdl, lam):
    """The seed's section 6.2 set-up: NR_JL + wdls, Wq = diag(0,0,0,1,...), q0 = 0, lambda 0 and 0.2.

    The targets keep the torso at 0, so they are reachable with the torso
    frozen; KDL and we agree on every q and code, and the torso never moves.
    """
    chains, cases, out = kdl
    res, code, kq, kc, d = _compare(kdl, f"seed_nr_jl_{lam}")
    assert np.array_equal(code, kc)
    assert d.max() <= Q_TOL
    assert np.all(res.q[:, :3] == 0.0)
    print(f"\nseed set-up, lambda {lam}: KDL converged on {np.mean(kc == 0):.0%} of the targets")


def test_where_kdl_steps_are_nan_ours_stay_finite(kdl):
    """NR_JL + wdls with lambda = 0 and orientation weighted out: KDL's q is NaN, ours finite and limited."""
    chains, cases, out = kdl
    res, code, kq, kc, d = _compare(kdl, "nan_nr_jl")
    assert np.all(np.isnan(kq).any(axis=1)), "KDL 1.5 answers NaN here (the reason for this test)"
    assert np.all(np.isfinite(res.q))
    arm = chains["arm"]
    assert np.all((res.q >= arm.lower) & (res.q <= arm.upper))
    assert np.array_equal(code, kc)  # both run to maxiter: KDL's NaN never converges
    assert np.all(~res.success)
    assert np.median(res.pos_error) < 0.05


# --- without the oracle ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def arm():
    return icubkin.icub().chain("r_hand")


def test_result_shapes_and_fields(arm):
    Q = arm.sample_q(6, seed=2)
    T = arm.fk(Q)
    q0 = np.clip(np.zeros(10), arm.lower, arm.upper)
    one = K.kdl_lma(arm, T[0], q0)
    assert isinstance(one, IKResult) and one.q.shape == (10,) and isinstance(one.success, bool)
    assert one.success and one.reason == IKReason.CONVERGED.value and one.iterations > 0
    batch = K.kdl_nr_jl(arm, T.reshape(2, 3, 4, 4), q0)
    assert batch.q.shape == (2, 3, 10) and batch.success.shape == (2, 3) and batch.reason.shape == (2, 3)
    res, code = K.kdl_nr(arm, T[:2], Q[:2], return_code=True)  # already there: first test passes
    assert np.all(res.success) and np.all(code == K.E_NOERROR) and np.all(res.iterations == 1)


def test_already_at_the_target(arm):
    q = arm.sample_q(seed=4)
    T = arm.fk(q)
    r, code = K.kdl_nr_jl(arm, T, q, return_code=True)
    assert r.success and r.iterations == 0 and code == K.E_NOERROR and np.array_equal(r.q, q)
    r, code = K.kdl_lma(arm, T, q, return_code=True)
    assert r.success and r.iterations == 0 and code == K.E_NOERROR
    # KDL's NR_JL with maxiter = 0 never tests: E_MAX_ITERATIONS_EXCEEDED even at the target
    r, code = K.kdl_nr_jl(arm, T, q, maxiter=0, return_code=True)
    assert not r.success and code == K.E_MAX_ITERATIONS_EXCEEDED and r.reason == IKReason.MAX_ITERATIONS.value


def test_nr_jl_clamps_to_the_given_limits(arm):
    T = arm.fk(arm.sample_q(10, seed=5))
    lo, up = arm.lower * 0.5, arm.upper * 0.5
    r = K.kdl_nr_jl(arm, T, np.clip(np.zeros(10), lo, up), lower=lo, upper=up, maxiter=30)
    assert np.all((r.q >= lo) & (r.q <= up))
    assert np.any(np.isclose(r.q, lo) | np.isclose(r.q, up))


def test_unreachable_target_is_reported_not_raised(arm):
    T = np.eye(4)
    T[:3, 3] = (2.0, 0.0, 0.0)  # 2 m away
    q0 = np.clip(np.zeros(10), arm.lower, arm.upper)
    for fn in (K.kdl_nr_jl, K.kdl_lma, K.kdl_nr):
        r = fn(arm, T, q0, maxiter=50)
        assert not r.success and np.all(np.isfinite(r.q)) and r.pos_error > 1.0
        assert r.reason in {x.value for x in IKReason}


def test_lma_stall_codes(arm):
    """LMA's two 'too small' exits are KDL's codes and read as STALLED."""
    T = np.eye(4)
    T[:3, 3] = (2.0, 0.0, 0.0)
    q0 = np.clip(np.zeros(10), arm.lower, arm.upper)
    r, code = K.kdl_lma(arm, T, q0, eps_joints=1e-3, return_code=True)
    assert code in (K.E_INCREMENT_JOINTS_TOO_SMALL, K.E_GRADIENT_JOINTS_TOO_SMALL)
    assert r.reason == IKReason.STALLED.value and not r.success


def test_kdl_rot_small_angles_are_zero_and_generic_angles_agree():
    R = icubkin.spatial.from_axis_angle([[0, 0, 1e-8], [0.3, -0.2, 0.5]])[:, :3, :3]
    w = K.kdl_rot(R)
    assert np.all(w[0] == 0.0)
    assert np.allclose(w[1], [0.3, -0.2, 0.5], atol=1e-12)


def test_validation(arm):
    q0 = np.zeros(10)
    T = arm.fk(q0)
    bad = T.copy()
    bad[0, 0] = 2.0
    with pytest.raises(InvalidFrameError):
        K.kdl_nr_jl(arm, bad, q0)
    with pytest.raises(ShapeError):
        K.kdl_lma(arm, T[:3], q0)
    with pytest.raises(ShapeError):
        K.kdl_nr(arm, T, np.zeros(9))
    with pytest.raises(NonFiniteError):
        K.kdl_nr_jl(arm, T, np.full(10, np.nan))
    with pytest.raises(ModelError):
        K.kdl_nr_jl(arm, T, q0, lower=np.ones(10), upper=np.zeros(10))
    with pytest.raises(ModelError):
        K.kdl_lma(arm, T, q0, weights=[1, 1, 1, -1, 1, 1])
    with pytest.raises(ModelError):
        K.kdl_nr(arm, T, q0, eps=0.0)
    with pytest.raises(ModelError):
        K.kdl_nr(arm, T, q0, velocity={"method": "wdls", "joint_weights": -np.ones(10)})
    with pytest.raises(ModelError):
        K.kdl_nr(arm, T, q0, maxiter=-1)
