"""Step adjustment (walking/step_adjust.py): the QP's answer on the nominal trajectory, under pushes,
at its bounds, in rotated frames, and on bad inputs; the periodic gait's nominal offset."""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from icubkin.errors import IcubkinError
from icubkin.walking.params import WalkingError
from icubkin.walking.step_adjust import StepAdjuster, StepBounds, StepWeights, nominal_offset

OMEGA = math.sqrt(9.81 / 0.546)  # 4.24 1/s
LENGTH, WIDTH, DURATION = 0.1, 0.16, 0.6
BOUNDS = StepBounds(length=(-0.1, 0.25), width=(0.1, 0.3), duration=(0.3, 0.9))
MARGIN = 0.01


def _rot(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def problem(side="l", elapsed=0.2, push=(0.0, 0.0), yaw=0.0, origin=(0.0, 0.0)):
    """The solve() keywords of a periodic gait's step, the DCM on the nominal plus ``push`` (stance frame)."""
    s = 1.0 if side == "l" else -1.0
    R, u0 = _rot(yaw), np.asarray(origin, dtype=float)
    u_nom = np.array([LENGTH, s * WIDTH])
    b_nom = nominal_offset(OMEGA, LENGTH, WIDTH, DURATION, side)
    xi = (u_nom + b_nom) * math.exp(-OMEGA * (DURATION - elapsed)) + np.asarray(push)
    return dict(
        elapsed=elapsed,
        dcm=u0 + R @ xi,
        stance_point=u0,
        stance_yaw=yaw,
        swing_side=side,
        nominal_point=u0 + R @ u_nom,
        nominal_duration=DURATION,
        nominal_offset=R @ b_nom,
    )


def touchdown_dcm(kw, duration):
    """The DCM at ``duration`` after lift-off, the ZMP held at the stance point."""
    u0 = np.asarray(kw["stance_point"])
    return u0 + (np.asarray(kw["dcm"]) - u0) * math.exp(OMEGA * (duration - kw["elapsed"]))


def stance(kw, point):
    """``point`` (world) in the stance frame of ``kw``."""
    return _rot(kw["stance_yaw"]).T @ (np.asarray(point) - kw["stance_point"])


@pytest.fixture(scope="module")
def adjuster():
    return StepAdjuster(OMEGA, BOUNDS, StepWeights(), margin=MARGIN)


@pytest.mark.parametrize("side", ["l", "r"])
@pytest.mark.parametrize("elapsed", [0.0, 0.2, 0.45, 0.55])
def test_nominal_trajectory_keeps_the_nominal_step(adjuster, side, elapsed):
    kw = problem(side, elapsed, yaw=0.4, origin=(0.7, -0.2))
    r = adjuster.solve(**kw)
    assert r.success and r.reason == ""
    np.testing.assert_allclose(r.point, kw["nominal_point"], atol=1e-9)
    np.testing.assert_allclose(r.offset, kw["nominal_offset"], atol=1e-9)
    assert abs(r.duration - DURATION) < 1e-9
    assert not r.moved() and r.offset_error < 1e-9 and r.at_bound == ()


@pytest.mark.parametrize("seed", range(8))
def test_the_dcm_reaches_point_plus_offset_at_the_new_touchdown(adjuster, seed):
    rng = np.random.default_rng(seed)
    kw = problem(
        "lr"[seed % 2], rng.uniform(0.0, 0.5), rng.uniform(-0.08, 0.08, 2), rng.uniform(-3, 3), rng.uniform(-2, 2, 2)
    )
    r = adjuster.solve(**kw)
    assert r.success
    np.testing.assert_allclose(touchdown_dcm(kw, r.duration), r.point + r.offset, atol=1e-9)
    np.testing.assert_allclose(r.shift, r.point - kw["nominal_point"], atol=1e-15)


@pytest.mark.parametrize("side", ["l", "r"])
@pytest.mark.parametrize("dy", [0.03, 0.05])
def test_a_lateral_push_moves_the_step_outwards_and_keeps_the_offset_closer(adjuster, side, dy):
    s = 1.0 if side == "l" else -1.0
    kw = problem(side, 0.2, push=(0.0, s * dy))
    r = adjuster.solve(**kw)
    assert r.success and r.moved()
    y, y_nom = stance(kw, r.point)[1], s * WIDTH
    assert s * (y - y_nom) > 0.01 or r.duration < DURATION - 0.01, (y, r.duration)
    assert s * (y - y_nom) > 0.0 and r.duration <= DURATION + 1e-12  # both act in the same direction
    keep = touchdown_dcm(kw, DURATION) - kw["nominal_point"]  # the offset of the unadjusted step
    assert r.offset_error < 0.5 * np.linalg.norm(keep - kw["nominal_offset"])


def test_a_forward_push_lengthens_the_step(adjuster):
    kw = problem("l", 0.4, push=(0.02, 0.0))
    r = adjuster.solve(**kw)
    assert r.success and stance(kw, r.point)[0] > LENGTH + 0.02
    assert "length" not in r.at_bound
    assert abs(stance(kw, r.point)[1] - WIDTH) < 2e-3  # a forward push barely moves the step sideways


def test_a_hard_forward_push_is_clipped_at_the_longest_step(adjuster):
    kw = problem("r", 0.3, push=(0.4, 0.0), yaw=-1.1, origin=(2.0, 1.0))
    r = adjuster.solve(**kw)
    assert r.success and r.reason == ""
    assert abs(stance(kw, r.point)[0] - BOUNDS.length[1]) < 1e-12
    assert "length" in r.at_bound
    assert r.offset_error > 0.05  # the bound stopped the step short: the offset carries the rest
    np.testing.assert_allclose(touchdown_dcm(kw, r.duration), r.point + r.offset, atol=1e-9)


@pytest.mark.parametrize("side", ["l", "r"])
@pytest.mark.parametrize("dy", [0.02, 0.05, 0.1, 0.3, 1.0])
def test_the_feet_never_cross(adjuster, side, dy):
    s = 1.0 if side == "l" else -1.0
    kw = problem(side, 0.25, push=(0.0, -s * dy), yaw=2.0)  # towards the stance side
    r = adjuster.solve(**kw)
    y = stance(kw, r.point)[1]
    assert r.success and s * y >= BOUNDS.width[0] - 1e-12 and s * y <= BOUNDS.width[1] + 1e-12
    if dy >= 0.3:
        assert "width" in r.at_bound and abs(s * y - BOUNDS.width[0]) < 1e-12


@pytest.mark.parametrize("elapsed", [0.0, 0.2, 0.5, 0.7, 0.85, 0.895, 0.9])
@pytest.mark.parametrize("push", [(0.0, 0.0), (0.2, 0.1), (-0.05, -0.05), (0.0, 0.5), (-0.3, 0.0)])
def test_the_timing_stays_in_its_bounds(adjuster, elapsed, push):
    kw = problem("l", elapsed, push=push)
    r = adjuster.solve(**kw)
    lo = min(max(BOUNDS.duration[0], elapsed + MARGIN), BOUNDS.duration[1])
    assert r.success and lo - 1e-12 <= r.duration <= BOUNDS.duration[1] + 1e-12
    np.testing.assert_allclose(touchdown_dcm(kw, r.duration), r.point + r.offset, atol=1e-9)


def test_a_strong_push_shortens_the_swing_down_to_its_bound():
    """With cheap timing, a push outwards the width bound cannot absorb ends the swing as early as allowed."""
    quick = StepAdjuster(OMEGA, BOUNDS, StepWeights(timing=0.01), margin=MARGIN)
    late = quick.solve(**problem("l", 0.5, push=(0.0, 0.3)))
    assert abs(late.duration - (0.5 + MARGIN)) < 1e-12 and "duration" in late.at_bound
    early = quick.solve(**problem("l", 0.0, push=(0.0, 0.3)))
    assert abs(early.duration - BOUNDS.duration[0]) < 1e-12 and {"duration", "width"} <= set(early.at_bound)


def _oracle(kw, weights):
    """The QP's optimum by another route (stance frame at the origin, yaw 0): for a fixed tau each axis's
    point is the clipped minimum of a 1-D quadratic; the cost left is convex in tau, minimised in 1-D."""
    from scipy.optimize import minimize_scalar

    s = 1.0 if kw["swing_side"] == "l" else -1.0
    d = np.asarray(kw["dcm"]) * math.exp(-OMEGA * kw["elapsed"])
    un, bn = np.asarray(kw["nominal_point"]), np.asarray(kw["nominal_offset"])
    lo = np.array([BOUNDS.length[0], BOUNDS.width[0] if s > 0 else -BOUNDS.width[1]])
    hi = np.array([BOUNDS.length[1], BOUNDS.width[1] if s > 0 else -BOUNDS.width[0]])
    wu, wt, wb = weights.position, weights.timing, weights.offset
    tau_nom = math.exp(OMEGA * kw["nominal_duration"])

    def cost(tau):
        u = np.clip((wu * un + wb * (tau * d - bn)) / (wu + wb), lo, hi)
        b = tau * d - u
        return wu / 2 * np.sum((u - un) ** 2) + wt / 2 * (tau - tau_nom) ** 2 + wb / 2 * np.sum((b - bn) ** 2)

    t_lo = max(BOUNDS.duration[0], kw["elapsed"] + MARGIN)
    res = minimize_scalar(
        cost,
        bounds=(math.exp(OMEGA * t_lo), math.exp(OMEGA * BOUNDS.duration[1])),
        method="bounded",
        options={"xatol": 1e-12},
    )
    return res.fun, cost


@pytest.mark.parametrize("seed", range(12))
def test_the_answer_is_the_qp_optimum(seed):
    rng = np.random.default_rng(50 + seed)
    weights = StepWeights(*rng.uniform(0.1, 200.0, 3)) if seed % 3 else StepWeights()
    adj = StepAdjuster(OMEGA, BOUNDS, weights, margin=MARGIN)
    kw = problem("lr"[seed % 2], rng.uniform(0.0, 0.7), rng.uniform(-0.15, 0.15, 2))
    r = adj.solve(**kw)
    best, cost = _oracle(kw, weights)
    mine = cost(math.exp(OMEGA * r.duration))  # the oracle's cost at the answer's timing
    assert mine <= best + 1e-9 * max(1.0, best)  # no timing the 1-D search finds does better
    d = np.asarray(kw["dcm"]) * math.exp(-OMEGA * kw["elapsed"])
    tau = math.exp(OMEGA * r.duration)
    b = tau * d - r.point
    J = (
        weights.position / 2 * np.sum((r.point - kw["nominal_point"]) ** 2)
        + weights.timing / 2 * (tau - math.exp(OMEGA * DURATION)) ** 2
        + weights.offset / 2 * np.sum((b - kw["nominal_offset"]) ** 2)
    )
    assert abs(J - mine) <= 1e-9 * max(1.0, J)  # and its point is the best for its timing


@pytest.mark.parametrize("yaw", [0.3, -1.2, 2.9])
def test_a_rotated_and_translated_problem_gives_the_rotated_answer(adjuster, yaw):
    origin = np.array([1.5, -0.7])
    base = adjuster.solve(**problem("r", 0.3, push=(0.04, -0.03)))
    r = adjuster.solve(**problem("r", 0.3, push=(0.04, -0.03), yaw=yaw, origin=origin))
    R = _rot(yaw)
    assert base.moved() and r.success
    np.testing.assert_allclose(r.point, origin + R @ base.point, atol=1e-9)
    np.testing.assert_allclose(r.offset, R @ base.offset, atol=1e-9)
    assert abs(r.duration - base.duration) < 1e-9


@pytest.mark.parametrize("first", ["l", "r"])
@pytest.mark.parametrize(("length", "width", "duration"), [(0.1, 0.16, 0.6), (0.0, 0.2, 0.4), (-0.05, 0.12, 0.8)])
def test_nominal_offset_makes_a_periodic_gait(first, length, width, duration):
    """Step after step with the same nominal, the DCM at each touchdown sits at the same offset from the new foot."""
    sides = [first, "r" if first == "l" else "l"] * 3
    u0 = np.zeros(2)
    prev = nominal_offset(OMEGA, length, width, duration, sides[1])  # the previous step swung the other foot
    xi = u0 + prev  # lift-off = the previous touchdown (no double support)
    for side in sides:
        s = 1.0 if side == "l" else -1.0
        b = nominal_offset(OMEGA, length, width, duration, side)
        u = u0 + np.array([length, s * width])
        xi = u0 + (xi - u0) * math.exp(OMEGA * duration)
        np.testing.assert_allclose(xi - u, b, atol=1e-12)
        u0 = u
    b = nominal_offset(OMEGA, length, width, duration, "l")
    np.testing.assert_allclose(nominal_offset(OMEGA, length, width, duration, "r"), [b[0], -b[1]], atol=0)
    assert b[1] < 0.0  # a left swing's offset points back towards the (right) stance foot
    assert np.sign(b[0]) == np.sign(length)


def test_nominal_offset_closed_form():
    tau = math.exp(OMEGA * DURATION)
    b = nominal_offset(OMEGA, LENGTH, WIDTH, DURATION, "r")
    np.testing.assert_allclose(b, [LENGTH / (tau - 1.0), WIDTH / (1.0 + tau)], rtol=1e-14)


def test_a_failed_solve_returns_the_nominal_step(adjuster, monkeypatch):
    import daqp

    monkeypatch.setattr(daqp, "solve", lambda *a: (np.full(5, np.nan), 0.0, -1, {}))
    kw = problem("l", 0.2, push=(0.05, 0.05))
    r = adjuster.solve(**kw)
    assert not r.success and "daqp exit flag -1" in r.reason
    np.testing.assert_array_equal(r.point, kw["nominal_point"])
    np.testing.assert_array_equal(r.offset, kw["nominal_offset"])
    assert r.duration == DURATION and not r.moved()


@pytest.mark.parametrize("seed", range(20))
def test_never_nan_even_far_off(adjuster, seed):
    rng = np.random.default_rng(100 + seed)
    kw = problem("lr"[seed % 2], rng.uniform(0.0, 0.9), rng.normal(0.0, 3.0, 2), rng.uniform(-4, 4))
    kw["nominal_duration"] = rng.uniform(0.05, 5.0)  # a nominal outside the bounds too
    r = adjuster.solve(**kw)
    assert r.success
    assert np.all(np.isfinite(r.point)) and np.all(np.isfinite(r.offset)) and math.isfinite(r.duration)
    assert BOUNDS.duration[0] - 1e-12 <= r.duration <= BOUNDS.duration[1] + 1e-12


def test_one_adjuster_serves_many_threads(adjuster):
    cases = [problem("lr"[i % 2], 0.05 * (i % 10), (0.01 * (i % 7), -0.01 * (i % 5))) for i in range(64)]
    serial = [adjuster.solve(**kw) for kw in cases]
    with ThreadPoolExecutor(4) as pool:
        parallel = list(pool.map(lambda kw: adjuster.solve(**kw), cases))
    for a, b in zip(serial, parallel):
        np.testing.assert_array_equal(a.point, b.point)
        assert a.duration == b.duration


def test_the_answer_is_read_only(adjuster):
    r = adjuster.solve(**problem())
    with pytest.raises(ValueError):
        r.point[0] = 1.0


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"dcm": np.zeros(3)}, r"dcm must be a \(2,\).*shape \(3,\)"),
        ({"stance_point": [[0.0, 0.0]]}, r"stance_point must be a \(2,\).*shape \(1, 2\)"),
        ({"dcm": [np.nan, 0.0]}, "dcm must be finite"),
        ({"nominal_offset": [0.0, np.inf]}, "nominal_offset must be finite"),
        ({"nominal_point": None}, "nominal_point"),
        ({"swing_side": "left"}, "swing_side must be 'l' or 'r'"),
        ({"swing_side": 1}, "swing_side must be 'l' or 'r'"),
        ({"elapsed": -0.01}, r"elapsed \(the time since lift-off\) must be finite and >= 0"),
        ({"elapsed": 0.95}, "elapsed = 0.95 s is beyond the longest swing"),
        ({"elapsed": np.nan}, "elapsed .* must be finite"),
        ({"stance_yaw": np.inf}, "stance_yaw must be finite"),
        ({"nominal_duration": 0.0}, "nominal_duration must be finite and > 0"),
    ],
)
def test_bad_solve_inputs_raise(adjuster, change, match):
    kw = problem() | change
    with pytest.raises(WalkingError, match=match) as info:
        adjuster.solve(**kw)
    assert isinstance(info.value, IcubkinError)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: StepBounds((0.25, -0.1), (0.1, 0.3), (0.3, 0.9)), r"StepBounds.length must be ordered"),
        (lambda: StepBounds((-0.1, 0.25), (0.3, 0.1), (0.3, 0.9)), r"StepBounds.width must be ordered"),
        (lambda: StepBounds((-0.1, 0.25), (0.0, 0.3), (0.3, 0.9)), r"StepBounds.width must have min > 0"),
        (lambda: StepBounds((-0.1, 0.25), (0.1, 0.3), (-0.1, 0.9)), r"StepBounds.duration must have min > 0"),
        (lambda: StepBounds((-0.1, np.nan), (0.1, 0.3), (0.3, 0.9)), r"StepBounds.length must be finite"),
        (lambda: StepBounds((-0.1,), (0.1, 0.3), (0.3, 0.9)), r"StepBounds.length must be a \(min, max\) pair"),
        (lambda: StepWeights(timing=0.0), r"StepWeights.timing must be finite and > 0"),
        (lambda: StepAdjuster(np.nan, BOUNDS), "omega must be finite and > 0"),
        (lambda: StepAdjuster(OMEGA, BOUNDS, margin=-0.01), "margin must be finite and >= 0"),
        (lambda: StepAdjuster(OMEGA, (0.1, 0.2)), "bounds must be a StepBounds"),
        (lambda: StepAdjuster(OMEGA, StepBounds((-0.1, 0.25), (0.1, 0.3), (0.3, 900.0))), "overflows"),
        (lambda: nominal_offset(OMEGA, LENGTH, WIDTH, DURATION, "x"), "swing_side must be 'l' or 'r'"),
        (lambda: nominal_offset(OMEGA, LENGTH, WIDTH, -1.0, "l"), "duration must be finite and > 0"),
    ],
)
def test_bad_construction_raises(make, match):
    with pytest.raises(WalkingError, match=match):
        make()


def test_the_double_support_coupling_is_the_pendulums():
    """``f`` against a direct integration: the DCM offset, relative to the landing, of a ZMP that moves
    from the stance point to the landing over the double support (minimum jerk) and then stays."""
    from icubkin.walking.step_adjust import double_support_coupling
    from icubkin.walking.swing import minimum_jerk

    D = 0.3
    t = np.linspace(0.0, 8.0, 400001)
    p = np.where(t < D, 1.0 - minimum_jerk(t / D), 0.0)  # (p - u) / (u0 - u)
    y = OMEGA * np.exp(-OMEGA * t) * p
    direct = float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))
    assert double_support_coupling(OMEGA, D) == pytest.approx(direct, rel=1e-6)
    assert double_support_coupling(OMEGA, 0.0) == 0.0  # a point foot's instant switch


@pytest.mark.parametrize("side", ["l", "r"])
def test_with_coupling_the_nominal_stands_and_a_push_moves_the_step_further(adjuster, side):
    from icubkin.walking.step_adjust import double_support_coupling

    f = double_support_coupling(OMEGA, 0.3)
    coupled = StepAdjuster(OMEGA, BOUNDS, StepWeights(), margin=MARGIN, coupling=f)
    s = 1.0 if side == "l" else -1.0
    nominal = coupled.solve(**problem(side, 0.2))
    assert not nominal.moved() and nominal.offset_error < 1e-9
    kw = problem(side, 0.2, push=(0.0, s * 0.01))
    plain, joined = adjuster.solve(**kw), coupled.solve(**kw)
    # the landing's offset shrinks as it moves out, so the step must go further: by 1 / (1 - f)
    assert abs(joined.shift[1]) == pytest.approx(abs(plain.shift[1]) / (1.0 - f), rel=0.03)
    # and the offset it leaves is the one the walk after it needs
    wanted = kw["nominal_offset"] - f * joined.shift
    np.testing.assert_allclose(joined.offset, wanted, atol=2e-3)
