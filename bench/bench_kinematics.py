"""Speed benchmark of icubkin's kinematics against pinocchio, PyKDL and plain numpy.

Run from the repository root::

    .venv/bin/python bench/bench_kinematics.py            # full: 100,000 poses, more repeats
    .venv/bin/python bench/bench_kinematics.py --quick    # smoke: 10,000 poses, few repeats (< ~20 s)

Every library runs in this one process on the same configurations, on the
iCub's right arm (``robot.chain("r_hand")``: torso + arm, 10 revolute joints)
and, for ``fk_all``, the whole tree (37 joints, 44 segments). Each reference
model is built from icubkin's own segments (see ``kinematics_refs.py``) and
checked against icubkin to 1e-12 before anything is timed.

Timing: ``timeit`` (garbage collector off) with the cases of one group
interleaved round-robin, so that noise on the shared machine hits every
library alike. Each repeat runs ``number`` calls (chosen so a repeat lasts
about ``target_s``); the time per call of a repeat is its total / number. We
report the **min** over repeats (the least disturbed estimate; ratios use it)
and the median. Ratios are ``icubkin time / reference time`` (below 1: icubkin
is faster); for batches the throughput ratio ``reference time / icubkin time``
is printed too. Results go to ``bench/results/kinematics-<date>[-quick].{json,md}``.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
TOL = 1e-12
TIP = "r_hand"
SEED = 20240601

GOALS = {
    "fk_single": ("FK single <= 1.0x pinocchio", "ratio", 1.0),
    "jac_single": ("Jacobian single <= 1.0x pinocchio", "ratio", 1.0),
    "fk_batch": ("batch >= 10x pinocchio loop throughput", "throughput", 10.0),
    "jac_batch": ("batch >= 10x pinocchio loop throughput", "throughput", 10.0),
}


# ============================================================================================
# configuration
# ============================================================================================
@dataclass(frozen=True)
class Config:
    """How much to measure.

    Attributes:
        mode: "full" or "quick".
        n_poses: batch size of the throughput cases (configurations per call).
        n_poses_all: batch size of the whole-tree ``fk_all`` batch (44 poses each).
        repeats_single, repeats_batch: repeats per case (min and median are over these).
        target_s: wall time one repeat of a single-configuration case aims for [s].
        cold: also time first calls in a fresh process with an empty numba cache.
    """

    mode: str
    n_poses: int
    n_poses_all: int
    repeats_single: int
    repeats_batch: int
    target_s: float
    cold: bool

    @classmethod
    def full(cls) -> Config:
        return cls("full", 100_000, 10_000, 15, 7, 0.05, True)

    @classmethod
    def quick(cls) -> Config:
        return cls("quick", 10_000, 2_000, 5, 3, 0.01, False)


# ============================================================================================
# timing
# ============================================================================================
@dataclass
class Timing:
    """Times of one case [s per call]: ``per_call`` holds one value per repeat."""

    number: int
    per_call: list[float] = field(default_factory=list)

    @property
    def min(self) -> float:
        return min(self.per_call)

    @property
    def median(self) -> float:
        return statistics.median(self.per_call)


def calibrate(fn: Callable[[], object], target_s: float) -> int:
    """Calls per repeat so that one repeat of ``fn`` lasts about ``target_s`` (at least 1)."""
    timer = timeit.Timer(fn)
    number = 1
    while True:
        t = timer.timeit(number)
        if t >= target_s / 4 or number >= 1 << 24:
            return max(1, int(number * target_s / max(t, 1e-9)))
        number *= 4


def time_round_robin(cases: dict[str, Callable[[], object]], repeats: int, target_s: float) -> dict[str, Timing]:
    """Time every case ``repeats`` times, interleaved: repeat r of each case before repeat r + 1."""
    timers = {k: timeit.Timer(fn) for k, fn in cases.items()}
    out = {k: Timing(calibrate(fn, target_s)) for k, fn in cases.items()}
    for _ in range(repeats):
        for k, timer in timers.items():
            out[k].per_call.append(timer.timeit(out[k].number) / out[k].number)
    return out


# ============================================================================================
# models and references
# ============================================================================================
@dataclass
class Setup:
    """Everything the cases need: the icubkin models, the references and the inputs.

    Shapes: ``q`` (10,), ``Q`` (n_poses, 10), ``q_all`` (37,), ``Q_all`` (n_poses_all, 37); radians.
    """

    robot: object
    arm: object
    pin_arm: object
    pin_tree: object
    kdl: object | None
    kdl_error: str | None
    numpy_arm: object
    q: np.ndarray
    Q: np.ndarray
    q_all: np.ndarray
    Q_all: np.ndarray


def build_setup(robot, arm, cfg: Config) -> Setup:
    """Build the references from icubkin's segments and draw the configurations."""
    import kinematics_refs as refs

    K = refs.import_kdl()
    kdl, kdl_error = None, None
    if K is None:
        kdl_error = f"PyKDL could not be imported (looked in {refs.KDL_PATH}); KDL rows skipped"
    else:
        kdl = refs.KdlChain(K, arm)
    return Setup(
        robot=robot,
        arm=arm,
        pin_arm=refs.PinModel.of_chain(arm),
        pin_tree=refs.PinModel.of_tree(robot),
        kdl=kdl,
        kdl_error=kdl_error,
        numpy_arm=refs.NumpyChain(arm),
        q=arm.sample_q(None, SEED),
        Q=arm.sample_q(cfg.n_poses, SEED + 1),
        q_all=robot.sample_q(None, SEED + 2),
        Q_all=robot.sample_q(cfg.n_poses_all, SEED + 3),
    )


# ============================================================================================
# equivalence checks (a benchmark of a different model is worthless)
# ============================================================================================
def _max_err(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def check_q(s: Setup) -> np.ndarray:
    """Test configurations (400, 10): 200 within the limits, 200 uniform in [-pi, pi]."""
    rng = np.random.default_rng(SEED + 10)
    return np.vstack([s.arm.sample_q(200, SEED + 11), rng.uniform(-np.pi, np.pi, (200, s.arm.nq))])


def check_pinocchio(s: Setup, Qc: np.ndarray) -> dict[str, object]:
    """Tip pose and LOCAL_WORLD_ALIGNED frame Jacobian of pinocchio vs icubkin, and the FK question.

    The FK question: does ``computeFrameJacobian(model, data, q, ...)`` need a
    preceding ``forwardKinematics``? We run FK at another configuration first
    (stale ``data``) and at none (fresh ``data``); if the Jacobian still matches
    icubkin's at ``q``, the call does its own forward pass and timing it alone is fair.
    """
    pin, m, fid = s.pin_arm.pin, s.pin_arm.model, s.pin_arm.frame_ids[-1]
    T, J = s.arm.fk(Qc), s.arm.jacobian(Qc)
    err_fk = max(_max_err(s.pin_arm.fk(q, fid), t) for q, t in zip(Qc, T))
    err_jac = max(_max_err(s.pin_arm.jacobian(q, fid), j) for q, j in zip(Qc, J))
    stale = m.createData()
    pin.forwardKinematics(m, stale, Qc[1])
    J_stale = pin.computeFrameJacobian(m, stale, Qc[0], fid, pin.LOCAL_WORLD_ALIGNED)
    J_fresh = pin.computeFrameJacobian(m, m.createData(), Qc[0], fid, pin.LOCAL_WORLD_ALIGNED)
    err_stale = max(_max_err(J_stale, J[0]), _max_err(J_fresh, J[0]))
    err_pose = _max_err(stale.oMf[fid].homogeneous, T[0])
    tree = s.robot
    Qt = tree.sample_q(50, SEED + 12)
    A = tree.fk_all(Qt)
    err_tree = max(_max_err(s.pin_tree.fk_all(q), a) for q, a in zip(Qt, A))
    assert err_fk <= TOL, f"pinocchio tip pose differs from icubkin by {err_fk:.3g}"
    assert err_jac <= TOL, f"pinocchio frame Jacobian differs from icubkin by {err_jac:.3g}"
    assert err_tree <= TOL, f"pinocchio whole-tree poses differ from icubkin by {err_tree:.3g}"
    return {
        "pinocchio_fk_max_err": err_fk,
        "pinocchio_jacobian_max_err": err_jac,
        "pinocchio_tree_fk_all_max_err": err_tree,
        "pinocchio_frame_jacobian_needs_forward_kinematics": err_stale > TOL,
        "pinocchio_frame_jacobian_also_updates_oMf_tip": err_pose <= TOL,
    }


def check_kdl(s: Setup, Qc: np.ndarray) -> dict[str, object]:
    """KDL tip pose (ChainFkSolverPos_recursive) and Jacobian (ChainJntToJacSolver) vs icubkin."""
    if s.kdl is None:
        return {"kdl": s.kdl_error}
    T, J = s.arm.fk(Qc), s.arm.jacobian(Qc)
    err_fk = max(_max_err(s.kdl.fk(q), t) for q, t in zip(Qc, T))
    err_jac = max(_max_err(s.kdl.jacobian(q), j) for q, j in zip(Qc, J))
    assert err_fk <= TOL, f"KDL tip pose differs from icubkin by {err_fk:.3g}"
    assert err_jac <= TOL, f"KDL Jacobian differs from icubkin by {err_jac:.3g}"
    return {"kdl_fk_max_err": err_fk, "kdl_jacobian_max_err": err_jac}


def check_numpy(s: Setup, Qc: np.ndarray) -> dict[str, object]:
    """The vectorised numpy reference vs icubkin on the whole test batch."""
    err_fk = _max_err(s.numpy_arm.fk(Qc), s.arm.fk(Qc))
    err_jac = _max_err(s.numpy_arm.jacobian(Qc), s.arm.jacobian(Qc))
    assert err_fk <= TOL, f"numpy FK differs from icubkin by {err_fk:.3g}"
    assert err_jac <= TOL, f"numpy Jacobian differs from icubkin by {err_jac:.3g}"
    return {"numpy_fk_max_err": err_fk, "numpy_jacobian_max_err": err_jac}


def run_checks(s: Setup) -> dict[str, object]:
    """All equivalence checks; raises AssertionError if a reference is not icubkin's model."""
    Qc = check_q(s)
    out: dict[str, object] = {"tolerance": TOL, "n_configurations": int(Qc.shape[0])}
    for check in (check_pinocchio, check_kdl, check_numpy):
        out.update(check(s, Qc))
    return out


# ============================================================================================
# cases
# ============================================================================================
def pin_fk_case(s: Setup) -> Callable[[], np.ndarray]:
    """pinocchio tip pose from Python: forwardKinematics + updateFramePlacement + oMf[id].homogeneous."""
    pin, m, d, fid, q = s.pin_arm.pin, s.pin_arm.model, s.pin_arm.data, s.pin_arm.frame_ids[-1], s.q
    fk, upd = pin.forwardKinematics, pin.updateFramePlacement

    def run():
        fk(m, d, q)
        upd(m, d, fid)
        return d.oMf[fid].homogeneous

    return run


def pin_jac_case(s: Setup) -> Callable[[], np.ndarray]:
    """pinocchio ``computeFrameJacobian(m, d, q, id, LOCAL_WORLD_ALIGNED)`` (does its own forward pass)."""
    pin, m, d, fid, q = s.pin_arm.pin, s.pin_arm.model, s.pin_arm.data, s.pin_arm.frame_ids[-1], s.q
    jac, lwa = pin.computeFrameJacobian, pin.LOCAL_WORLD_ALIGNED
    return lambda: jac(m, d, q, fid, lwa)


def kdl_cases(s: Setup) -> tuple[dict, dict]:
    """KDL FK cases (own types; numpy conversions) and the Jacobian case; empty without PyKDL."""
    if s.kdl is None:
        return {}, {}
    k = s.kdl
    k.set_q(s.q)
    jnt, frame, jac = k.jnt, k.frame, k.jac
    cart, to_jac = k.fk_solver.JntToCart, k.jac_solver.JntToJac
    fk = {
        "KDL ChainFkSolverPos_recursive (JntArray in, Frame out)": lambda: cart(jnt, frame),
        "KDL FK with numpy conversions (q -> JntArray, Frame -> 4x4)": lambda: k.fk(s.q),
    }
    jc = {
        "KDL ChainJntToJacSolver (JntArray in, Jacobian out)": lambda: to_jac(jnt, jac),
        "KDL Jacobian with numpy conversions": lambda: k.jacobian(s.q),
    }
    return fk, jc


def pin_tree_case(s: Setup) -> Callable[[], None]:
    """Whole-tree pinocchio FK of ``q_all`` (37,): forwardKinematics + updateFramePlacements, no output."""
    pin, m, d, q = s.pin_tree.pin, s.pin_tree.model, s.pin_tree.data, s.q_all
    fk, upd = pin.forwardKinematics, pin.updateFramePlacements

    def run():
        fk(m, d, q)
        upd(m, d)

    return run


def pin_fk_loop(s: Setup, Q: np.ndarray) -> np.ndarray:
    """Tip poses (B, 4, 4) for ``Q`` (B, 10) with pinocchio in a Python loop."""
    pin, m, d, fid = s.pin_arm.pin, s.pin_arm.model, s.pin_arm.data, s.pin_arm.frame_ids[-1]
    fk, upd, oMf = pin.forwardKinematics, pin.updateFramePlacement, d.oMf
    out = np.empty((Q.shape[0], 4, 4))
    for i, q in enumerate(Q):
        fk(m, d, q)
        upd(m, d, fid)
        out[i] = oMf[fid].homogeneous
    return out


def pin_jac_loop(s: Setup, Q: np.ndarray) -> np.ndarray:
    """Jacobians (B, 6, 10) for ``Q`` (B, 10) with pinocchio's computeFrameJacobian in a Python loop."""
    pin, m, d, fid = s.pin_arm.pin, s.pin_arm.model, s.pin_arm.data, s.pin_arm.frame_ids[-1]
    jac, lwa = pin.computeFrameJacobian, pin.LOCAL_WORLD_ALIGNED
    out = np.empty((Q.shape[0], 6, Q.shape[1]))
    for i, q in enumerate(Q):
        out[i] = jac(m, d, q, fid, lwa)
    return out


def pin_tree_loop(s: Setup, Q: np.ndarray, extract: bool) -> np.ndarray | None:
    """Whole-tree FK for ``Q`` (B, 37): forwardKinematics + updateFramePlacements [+ 44 poses to numpy]."""
    pt = s.pin_tree
    pin, m, d = pt.pin, pt.model, pt.data
    fk, upd = pin.forwardKinematics, pin.updateFramePlacements
    out = np.empty((Q.shape[0], len(pt.frame_ids), 4, 4)) if extract else None
    for i, q in enumerate(Q):
        fk(m, d, q)
        upd(m, d)
        if extract:
            out[i] = [d.oMf[f].homogeneous for f in pt.frame_ids]
    return out


def with_threads(n: int, fn: Callable[[], object]) -> Callable[[], object]:
    """``fn`` run with numba's thread count set to ``n`` (restored afterwards)."""
    import numba

    def run():
        old = numba.get_num_threads()
        numba.set_num_threads(n)
        try:
            return fn()
        finally:
            numba.set_num_threads(old)

    return run


# ============================================================================================
# groups of cases timed together
# ============================================================================================
@dataclass
class Group:
    """One comparison: ``subject`` (an icubkin case) and references, all on the same input.

    ``poses`` is the number of configurations one call handles (1, or the batch size).
    """

    key: str
    title: str
    poses: int
    subject: str
    cases: dict[str, Callable[[], object]]
    repeats: int
    target_s: float
    notes: list[str] = field(default_factory=list)


def single_groups(s: Setup, cfg: Config) -> list[Group]:
    """One configuration per call on the right arm: FK and Jacobian."""
    arm, q = s.arm, s.q
    kdl_fk, kdl_jac = kdl_cases(s)
    fk = {
        "icubkin arm.fk(q)": lambda: arm.fk(q),
        "pinocchio forwardKinematics + updateFramePlacement + oMf[id].homogeneous": pin_fk_case(s),
        **kdl_fk,
    }
    jac = {
        "icubkin arm.jacobian(q)": lambda: arm.jacobian(q),
        "pinocchio computeFrameJacobian(LOCAL_WORLD_ALIGNED)": pin_jac_case(s),
        **kdl_jac,
    }
    note = (
        "computeFrameJacobian(model, data, q, ...) runs its own forward pass (checked: a stale or "
        "fresh data gives the right Jacobian), so no forwardKinematics is timed with it."
    )
    return [
        Group(
            "fk_single",
            "FK, one configuration per call (right arm, 10 joints)",
            1,
            "icubkin arm.fk(q)",
            fk,
            cfg.repeats_single,
            cfg.target_s,
        ),
        Group(
            "jac_single",
            "Jacobian, one configuration per call (right arm, 10 joints)",
            1,
            "icubkin arm.jacobian(q)",
            jac,
            cfg.repeats_single,
            cfg.target_s,
            [note],
        ),
    ]


def batch_groups(s: Setup, cfg: Config) -> list[Group]:
    """All of ``Q`` (n_poses, 10) in one call on the right arm: FK and Jacobian (one call per repeat)."""
    import numba

    arm, Q, nt = s.arm, s.Q, numba.get_num_threads()
    B = Q.shape[0]
    fk = {
        f"icubkin arm.fk(Q), {nt} threads": lambda: arm.fk(Q),
        "icubkin arm.fk(Q), 1 thread": with_threads(1, lambda: arm.fk(Q)),
        "pinocchio, Python loop": lambda: pin_fk_loop(s, Q),
        "numpy vectorised (batched 4x4 @)": lambda: s.numpy_arm.fk(Q),
    }
    jac = {
        f"icubkin arm.jacobian(Q), {nt} threads": lambda: arm.jacobian(Q),
        "icubkin arm.jacobian(Q), 1 thread": with_threads(1, lambda: arm.jacobian(Q)),
        "pinocchio computeFrameJacobian, Python loop": lambda: pin_jac_loop(s, Q),
        "numpy vectorised": lambda: s.numpy_arm.jacobian(Q),
    }
    return [
        Group("fk_batch", f"FK, {B:,} configurations in one call", B, next(iter(fk)), fk, cfg.repeats_batch, 0.0),
        Group(
            "jac_batch", f"Jacobian, {B:,} configurations in one call", B, next(iter(jac)), jac, cfg.repeats_batch, 0.0
        ),
    ]


def tree_groups(s: Setup, cfg: Config) -> list[Group]:
    """Whole-tree FK (37 joints, 44 poses): one configuration, and ``Q_all`` (n_poses_all, 37) in one call."""
    import numba

    robot, nt, Ba = s.robot, numba.get_num_threads(), s.Q_all.shape[0]
    single = {
        "icubkin robot.fk_all(q)": lambda: robot.fk_all(s.q_all),
        "pinocchio forwardKinematics + updateFramePlacements (poses left in data)": pin_tree_case(s),
        "pinocchio, same + 44 poses to numpy": lambda: s.pin_tree.fk_all(s.q_all),
    }
    batch = {
        f"icubkin robot.fk_all(Q), {nt} threads": lambda: robot.fk_all(s.Q_all),
        "icubkin robot.fk_all(Q), 1 thread": with_threads(1, lambda: robot.fk_all(s.Q_all)),
        "pinocchio, Python loop (poses left in data)": lambda: pin_tree_loop(s, s.Q_all, False),
        "pinocchio, Python loop + poses to numpy": lambda: pin_tree_loop(s, s.Q_all, True),
    }
    notes = [
        "Whole-tree pinocchio rows: the 'poses left in data' rows omit building the (44, 4, 4) array per "
        "configuration that icubkin returns; the 'to numpy' rows build it (44 x oMf[id].homogeneous).",
        f"Whole-tree batch of {Ba:,}, not {s.Q.shape[0]:,}: its output is {Ba:,} x 44 x 4 x 4 doubles "
        f"({Ba * 44 * 128 / 1e6:.0f} MB).",
    ]
    return [
        Group(
            "fk_all_single",
            "Whole-tree FK, one configuration (37 joints, 44 segment poses)",
            1,
            "icubkin robot.fk_all(q)",
            single,
            cfg.repeats_single,
            cfg.target_s,
            notes[:1],
        ),
        Group(
            "fk_all_batch",
            f"Whole-tree FK, {Ba:,} configurations in one call",
            Ba,
            next(iter(batch)),
            batch,
            cfg.repeats_batch,
            0.0,
            notes[1:],
        ),
    ]


def make_groups(s: Setup, cfg: Config) -> list[Group]:
    """The comparisons to time, in the order they are printed (the first case of each is icubkin's)."""
    return single_groups(s, cfg) + batch_groups(s, cfg) + tree_groups(s, cfg)


# ============================================================================================
# results
# ============================================================================================
def goal_of(group: Group, label: str) -> tuple[str, str, float] | None:
    """The goal attached to a (group, reference) row: the first pinocchio row of a goal group."""
    if group.key not in GOALS:
        return None
    pins = [k for k in group.cases if k.startswith("pinocchio")]
    return GOALS[group.key] if pins and label == pins[0] else None


def summarise(group: Group, timings: dict[str, Timing]) -> list[dict]:
    """One row per case: per-pose times [us] and, for references, ratios to the subject."""
    subj = timings[group.subject]
    rows = []
    for label, t in timings.items():
        row = {
            "group": group.key,
            "title": group.title,
            "case": label,
            "poses_per_call": group.poses,
            "repeats": len(t.per_call),
            "calls_per_repeat": t.number,
            "min_s_per_call": t.min,
            "median_s_per_call": t.median,
            "all_s_per_call": t.per_call,
            "min_us_per_pose": t.min / group.poses * 1e6,
            "median_us_per_pose": t.median / group.poses * 1e6,
            "is_subject": label == group.subject,
        }
        if label != group.subject:
            row["ratio_min"] = subj.min / t.min
            row["ratio_median"] = subj.median / t.median
            row["throughput_ratio_min"] = t.min / subj.min
        goal = goal_of(group, label)
        if goal is not None:
            text, kind, bound = goal
            value = row["ratio_min"] if kind == "ratio" else row["throughput_ratio_min"]
            row["goal"] = text
            row["goal_met"] = bool(value <= bound if kind == "ratio" else value >= bound)
        rows.append(row)
    return rows


def run_groups(groups: list[Group]) -> list[dict]:
    """Time each group (round-robin inside it) and summarise it, printing progress to stderr."""
    rows: list[dict] = []
    for g in groups:
        t0 = time.perf_counter()
        rows += summarise(g, time_round_robin(g.cases, g.repeats, g.target_s))
        print(f"  timed {g.key} in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return rows


# ============================================================================================
# first calls
# ============================================================================================
def stopwatch(times: dict[str, float]):
    """``clock(key, fn)``: run ``fn``, record its wall time [s] in ``times[key]``, return its result."""

    def clock(key, fn):
        t0 = time.perf_counter()
        out = fn()
        times[key] = time.perf_counter() - t0
        return out

    return clock


def first_calls(n_batch: int) -> tuple[dict[str, float], object, object]:
    """Wall time [s] of the first call of each entry point in this process (JIT compile or cache load).

    Must run before anything else in the process touches icubkin's kernels.
    Returns (times, robot, arm).
    """
    times: dict[str, float] = {}
    clock = stopwatch(times)

    icubkin = clock("import icubkin", lambda: __import__("icubkin"))
    robot = clock("icubkin.icub() (its builder runs tree.fk: fk_path)", icubkin.icub)
    arm = clock('robot.chain("r_hand")', lambda: robot.chain(TIP))
    q, Q = arm.sample_q(None, 1), arm.sample_q(n_batch, 2)
    qa, Qa = robot.sample_q(None, 3), robot.sample_q(64, 4)
    clock("arm.fk(q) first", lambda: arm.fk(q))
    clock("arm.fk(q) second", lambda: arm.fk(q))
    clock("arm.jacobian(q) first", lambda: arm.jacobian(q))
    clock(f"arm.fk(Q) first, Q ({n_batch}, 10)", lambda: arm.fk(Q))
    clock(f"arm.jacobian(Q) first, Q ({n_batch}, 10)", lambda: arm.jacobian(Q))
    clock("robot.fk_all(q) first", lambda: robot.fk_all(qa))
    clock("robot.fk_all(Q) first, Q (64, 37)", lambda: robot.fk_all(Qa))
    return times, robot, arm


def cache_stats() -> dict[str, dict[str, int]]:
    """numba cache hits and misses of icubkin's kernels in this process."""
    from icubkin.kernels import fk, jacobian

    out = {}
    for mod in (fk, jacobian):
        for name in dir(mod):
            disp = getattr(mod, name)
            stats = getattr(disp, "stats", None)
            if stats is not None and hasattr(stats, "cache_hits"):
                out[f"{mod.__name__.rsplit('.', 1)[-1]}.{name}"] = {
                    "hits": sum(stats.cache_hits.values()),
                    "misses": sum(stats.cache_misses.values()),
                }
    return out


def cold_first_calls() -> dict[str, float] | str:
    """First-call times in a fresh process whose numba cache (NUMBA_CACHE_DIR) is empty: compile times."""
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, NUMBA_CACHE_DIR=d)
        cmd = [sys.executable, str(Path(__file__).resolve()), "--first-calls-only"]
        r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        return f"failed: {r.stderr.strip()[-500:]}"
    return json.loads(r.stdout)


# ============================================================================================
# environment
# ============================================================================================
def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def git_commit() -> str:
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", "src"], cwd=REPO, capture_output=True, text=True
        ).stdout.strip()
        return head + ("+dirty(src)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def load_average() -> list[float] | None:
    """The 1, 5 and 15 minute load averages (other work on the shared machine), or None."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def environment(s: Setup) -> dict[str, object]:
    """Date, machine, versions and numba's threading (call after a parallel kernel has run)."""
    import numba
    import pinocchio
    import scipy

    import icubkin

    try:
        layer = numba.threading_layer()
    except ValueError:
        layer = "not initialised"
    kdl_version = "not available"
    if s.kdl is not None:
        kdl_version = getattr(s.kdl.K, "__version__", "unknown")
    return {
        "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "cpu_model": cpu_model(),
        "cpu_count": os.cpu_count(),
        "cpus_usable": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count(),
        "platform": platform.platform(),
        "load_average_at_end": load_average(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "scipy": scipy.__version__,
        "pinocchio": pinocchio.__version__,
        "pykdl": kdl_version,
        "icubkin": icubkin.__version__,
        "git_commit": git_commit(),
        "numba_threading_layer": layer,
        "numba_threading_layer_requested": numba.config.THREADING_LAYER,
        "numba_num_threads": numba.get_num_threads(),
        "numba_config_num_threads": numba.config.NUMBA_NUM_THREADS,
    }


# ============================================================================================
# rendering
# ============================================================================================
def _fmt_us(x: float) -> str:
    return f"{x:,.3f}" if x < 10 else (f"{x:,.2f}" if x < 1000 else f"{x:,.0f}")


def _fmt_ratio(row: dict, key: str) -> str:
    return f"{row[key]:.2f}x" if key in row else "-"


def _goal_cell(row: dict) -> str:
    if "goal" not in row:
        return ""
    return f"{row['goal']}: {'MET' if row['goal_met'] else 'NOT MET'}"


def table_rows(rows: list[dict]) -> list[list[str]]:
    """Cells of the result table, one list per row (header first)."""
    head = [
        "group",
        "case",
        "poses/call",
        "min us/pose",
        "median us/pose",
        "icubkin/ref time (min)",
        "icubkin/ref time (median)",
        "throughput icubkin/ref",
        "goal",
    ]
    out = [head]
    for r in rows:
        out.append(
            [
                r["group"],
                r["case"],
                f"{r['poses_per_call']:,}",
                _fmt_us(r["min_us_per_pose"]),
                _fmt_us(r["median_us_per_pose"]),
                _fmt_ratio(r, "ratio_min"),
                _fmt_ratio(r, "ratio_median"),
                _fmt_ratio(r, "throughput_ratio_min") if r["poses_per_call"] > 1 else "-",
                _goal_cell(r),
            ]
        )
    return out


def render_text(report: dict) -> str:
    """The plain-text report printed to stdout."""
    env, cfg = report["environment"], report["config"]
    lines = [
        f"icubkin kinematics benchmark ({cfg['mode']}) -- {env['date']}",
        f"machine: {env['cpu_model']}, {env['cpu_count']} cores ({env['cpus_usable']} usable); {env['platform']}; "
        f"load average at start {env.get('load_average_at_start')}, at end {env['load_average_at_end']}",
        f"python {env['python']}, numpy {env['numpy']}, numba {env['numba']}, scipy {env['scipy']}, "
        f"pinocchio {env['pinocchio']}, PyKDL {env['pykdl']}, icubkin {env['icubkin']} ({env['git_commit']})",
        f"numba threading layer: {env['numba_threading_layer']} (requested {env['numba_threading_layer_requested']}),"
        f" {env['numba_num_threads']} threads",
        f"timing: timeit, GC off, cases of a group interleaved; {cfg['repeats_single']} repeats (single) / "
        f"{cfg['repeats_batch']} (batch); MIN over repeats (median also shown); ratio = icubkin time / ref time "
        "(<1: icubkin faster); throughput = ref time / icubkin time.",
        "",
        "equivalence checks (max |difference| vs icubkin, must be <= 1e-12):",
    ]
    lines += [f"  {k}: {v:.3g}" if isinstance(v, float) else f"  {k}: {v}" for k, v in report["checks"].items()]
    lines += ["", "first calls in this process [ms] (numba cache: " + _cache_summary(report["numba_cache"]) + "):"]
    lines += [f"  {k}: {v * 1e3:.1f}" for k, v in report["first_calls"].items()]
    cold = report.get("first_calls_cold")
    if isinstance(cold, dict):
        lines += ["first calls in a fresh process with an empty numba cache (compile) [ms]:"]
        lines += [f"  {k}: {v * 1e3:.1f}" for k, v in cold.items()]
    elif cold:
        lines += [f"cold first calls: {cold}"]
    lines += ["", *_text_table(table_rows(report["results"]))]
    lines += ["", "notes:"] + [f"  - {n}" for n in report["notes"]]
    lines += ["", "goals:"] + [
        f"  {g['goal']} ({g['group']}): {g['measure']} {g['value']:.2f}x -> {'MET' if g['met'] else 'NOT MET'}"
        for g in report["goals"]
    ]
    return "\n".join(lines)


def _cache_summary(stats: dict) -> str:
    hits = sum(v["hits"] for v in stats.values())
    misses = sum(v["misses"] for v in stats.values())
    return f"{hits} hits, {misses} misses"


def _text_table(cells: list[list[str]]) -> list[str]:
    widths = [max(len(r[i]) for r in cells) for i in range(len(cells[0]))]
    right = {2, 3, 4, 5, 6, 7}

    def fmt(r: list[str]) -> str:
        return "  ".join(c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths)))

    out = [fmt(cells[0]), "  ".join("-" * w for w in widths)]
    prev = None
    for r in cells[1:]:
        if prev is not None and r[0] != prev:
            out.append("")
        out.append(fmt(r))
        prev = r[0]
    return out


def render_markdown(report: dict) -> str:
    """The Markdown report (environment, the table, goals, notes)."""
    env, cfg = report["environment"], report["config"]
    md = [
        f"# icubkin kinematics benchmark ({cfg['mode']}), {env['date']}",
        "",
        f"- machine: {env['cpu_model']}, {env['cpu_count']} cores ({env['cpus_usable']} usable); "
        f"load average (1, 5, 15 min) at start {env.get('load_average_at_start')}, at end {env['load_average_at_end']}",
        f"- python {env['python']}, numpy {env['numpy']}, numba {env['numba']}, pinocchio {env['pinocchio']}, "
        f"PyKDL {env['pykdl']}, icubkin {env['icubkin']} ({env['git_commit']})",
        f"- numba threading layer `{env['numba_threading_layer']}`, {env['numba_num_threads']} threads",
        f"- timing: min over {cfg['repeats_single']} (single) / {cfg['repeats_batch']} (batch) interleaved "
        "repeats (median in its own column); ratio = icubkin time / reference time (< 1: icubkin faster); "
        "throughput = reference time / icubkin time",
        "",
    ]
    cells = table_rows(report["results"])
    md.append("| " + " | ".join(cells[0]) + " |")
    md.append("|" + "|".join(["---", "---"] + ["---:"] * 6 + ["---"]) + "|")
    md += ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in cells[1:]]
    md += ["", "## Goals", ""]
    md += [
        f"- {g['goal']} ({g['group']}): {g['measure']} {g['value']:.2f}x, **{'met' if g['met'] else 'not met'}**"
        for g in report["goals"]
    ]
    md += ["", "## Notes", ""] + [f"- {n}" for n in report["notes"]]
    md += ["", "## First calls (ms)", ""] + [f"- {k}: {v * 1e3:.1f}" for k, v in report["first_calls"].items()]
    cold = report.get("first_calls_cold")
    if isinstance(cold, dict):
        md += ["", "Empty numba cache (compile):", ""] + [f"- {k}: {v * 1e3:.1f}" for k, v in cold.items()]
    return "\n".join(md) + "\n"


def goals_of(rows: list[dict]) -> list[dict]:
    """The goal rows: group, goal text, the reference it is measured against, the value and whether it is met."""
    out = []
    for r in rows:
        if "goal" in r:
            kind = GOALS[r["group"]][1]
            value = r["ratio_min"] if kind == "ratio" else r["throughput_ratio_min"]
            measure = "icubkin/ref time" if kind == "ratio" else "throughput icubkin/ref"
            out.append(
                {
                    "group": r["group"],
                    "goal": r["goal"],
                    "against": r["case"],
                    "measure": measure,
                    "value": value,
                    "met": r["goal_met"],
                }
            )
    return out


def write_results(report: dict, directory: Path) -> tuple[Path, Path]:
    """Write ``kinematics-<date>[-quick].json`` and ``.md`` under ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    stem = (
        "kinematics-" + report["environment"]["date"][:10] + ("-quick" if report["config"]["mode"] == "quick" else "")
    )
    jp, mp = directory / f"{stem}.json", directory / f"{stem}.md"
    jp.write_text(json.dumps(report, indent=2) + "\n")
    mp.write_text(render_markdown(report))
    return jp, mp


# ============================================================================================
# main
# ============================================================================================
def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="10,000 poses and few repeats (smoke test, < ~20 s)")
    p.add_argument("--no-cold", action="store_true", help="skip the empty-numba-cache first-call run")
    p.add_argument("--no-write", action="store_true", help="print only; write no results files")
    p.add_argument("--results-dir", type=Path, default=HERE / "results")
    p.add_argument("--first-calls-only", action="store_true", help=argparse.SUPPRESS)
    return p.parse_args(argv)


def finish(report: dict, load_start, t_start: float, args, render, write) -> int:
    """Stamp the load and wall time, print ``render(report)``, write the results unless ``--no-write``."""
    report["environment"]["load_average_at_start"] = load_start
    report["wall_s"] = time.perf_counter() - t_start
    print(render(report))
    print(f"\n(total wall time {report['wall_s']:.1f} s)")
    if not args.no_write:
        for path in write(report, args.results_dir):
            print(f"wrote {path.relative_to(REPO) if path.is_relative_to(REPO) else path}")
    return 0


def main(argv=None) -> int:
    args = parse_args(argv)
    sys.path.insert(0, str(HERE))
    if args.first_calls_only:
        print(json.dumps(first_calls(1000)[0]))
        return 0
    cfg = Config.quick() if args.quick else Config.full()
    if args.no_cold:
        cfg = Config(**{**asdict(cfg), "cold": False})
    t_start = time.perf_counter()
    load_start = load_average()
    first, robot, arm = first_calls(1000)
    cache = cache_stats()
    setup = build_setup(robot, arm, cfg)
    checks = run_checks(setup)
    print("equivalence checks passed", file=sys.stderr)
    groups = make_groups(setup, cfg)
    rows = run_groups(groups)
    notes = [n for g in groups for n in g.notes]
    if setup.kdl_error:
        notes.append(setup.kdl_error)
    report = {
        "environment": environment(setup),
        "config": asdict(cfg),
        "checks": checks,
        "first_calls": first,
        "numba_cache": cache,
        "first_calls_cold": cold_first_calls() if cfg.cold else None,
        "results": rows,
        "goals": goals_of(rows),
        "notes": notes,
    }
    return finish(report, load_start, t_start, args, render_text, write_results)


if __name__ == "__main__":
    raise SystemExit(main())
