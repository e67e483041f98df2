"""Inverse-kinematics speed and success benchmark of icubkin against roboticstoolbox-python, TRAC-IK, KDL and ikpy.

Run from the repository root::

    .venv/bin/python bench/bench_ik.py            # full: 1,000 targets per arm, cold-compile timing (~3 min)
    .venv/bin/python bench/bench_ik.py --quick    # smoke: 100 targets per arm (< ~30 s)

Two chains of the iCub: ``arm10 = robot.chain("r_hand")`` (torso + right arm,
10 joints) and ``arm7 = robot.chain("r_hand", base="torso_yaw")`` (right arm, 7
joints). The targets are the tip poses (``arm.fk``) of configurations drawn
uniformly within the joint limits (``arm.sample_q``), so every target is
reachable. Every solver starts from the same ``q0``: zeros clipped into the
limits (icubkin's default; the elbow at 5.5 deg, shoulder roll at 0).

Every library runs in this one process on the same targets, from the same
``q0``; each reference model is built from icubkin's segments (``ik_refs.py``)
and its forward kinematics checked against icubkin's to 1e-12 before anything is
timed. **Success is verified, never taken from a library**: the answer's tip
pose (icubkin's ``arm.fk``) must be within 1e-5 m and 1e-4 rad of the target
(``icubkin.ik.pose_errors``) and q within the joint limits.

Timing: one target per call, each call timed alone with ``perf_counter_ns``
(garbage collector off). The libraries are interleaved by blocks of 20 targets
(block j: every library solves those 20, in an order rotated by j), so load on
the shared machine hits all alike while each library runs warm, as in a loop
of its own calls; ikpy, ~100x slower, runs in a pass of its own afterwards.
Per library: verified success rate, median, p95 and mean time per call.
icubkin also solves all targets in one batched ``arm.ik(targets)`` call (numba,
parallel), repeated; its throughput is compared with rtb's ``ik_LM`` one target
per call. Then the issue-11 measurements: the batched throughput (solves/s) on 20,000 random
reachable targets with 1 thread and with all, and the wall time of ``arm.ik(T, timeout=1e-3)`` on
hard targets one per call (p50/p99). Results go to ``bench/results/ik-<date>[-quick].{json,md}``.
"""

from __future__ import annotations

import argparse
import gc
import importlib.metadata
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from types import SimpleNamespace

import numpy as np

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import bench_kinematics as bk  # noqa: E402  (machine info, checks' helpers, rendering helpers)

REPO = HERE.parent
TOL_FK = 1e-12  # references' FK vs icubkin's [m, -]
TOL_POS = 1e-5  # success: position error [m]
TOL_ROT = 1e-4  # success: rotation error [rad]
SEED = 20240607
ARMS = {"arm10": ("r_hand", None), "arm7": ("r_hand", "torso_yaw")}
LIBS = ("icubkin", "rtb", "rtb_raw", "tracik", "kdl", "ikpy")
SUBJECT, BASELINE = "icubkin", "rtb"

GOALS = {
    "median": "icubkin median <= 1.0x rtb ik_LM median",
    "p95": "icubkin p95 <= 0.5x rtb ik_LM p95",
    "success_single": "icubkin success >= 99.9% (one target per call)",
    "success_batch": "icubkin success >= 99.9% (batched)",
    "throughput": "batched throughput >= 5x rtb ik_LM one by one",
    "solves_per_s": "batched throughput >= 100,000 solves/s on this machine (random reachable targets, all threads)",
    "timeout_p99": "ik(T, timeout=1e-3) returns within 1.5 ms at p99 (hard and unreachable targets, one per call)",
}
TIMEOUT_S = 1e-3  # the time budget measured
TIMEOUT_P99_S = 1.5e-3  # its goal


# ============================================================================================
# configuration
# ============================================================================================
@dataclass(frozen=True)
class Config:
    """How much to measure, and the references' settings.

    Attributes:
        mode: "full" or "quick".
        n_targets: targets per arm (one call each, per library).
        n_throughput, throughput_repeats: the batch of random reachable targets timed for solves/s,
            and how many times, alternating 1 thread and all of them.
        n_timeout: hard targets solved one per call with ``timeout=1e-3`` (half beyond the reach
            bound, half inside it but unreachable).
        n_ikpy: how many of them ikpy solves (the first ones; it is ~100x slower than the others).
        n_warmup: targets (not among the measured ones) each solver solves before timing.
        batch_repeats: repeats of icubkin's batched call (min and median are over these).
        block: targets per block of the interleaving (each library solves a block, then the next one).
        cold: also time icubkin's first calls in a fresh process with an empty numba cache.
        rtb_*: ``ETS.ik_LM`` settings; tracik_*: TRAC-IK's; kdl_*: ``ChainIkSolverPos_NR_JL``'s.
    """

    mode: str
    n_targets: int
    n_throughput: int
    throughput_repeats: int
    n_timeout: int
    n_ikpy: int
    n_warmup: int
    batch_repeats: int
    cold: bool
    block: int
    rtb_ilimit: int = 30
    rtb_slimit: int = 100
    rtb_tol: float = 1e-12
    tracik_solve_type: str = "Speed"
    tracik_timeout_s: float = 0.005
    tracik_epsilon: float = 1e-6
    kdl_maxiter: int = 500
    kdl_eps: float = 1e-6

    @classmethod
    def full(cls) -> Config:
        return cls("full", 1000, 20000, 7, 300, 1000, 10, 7, True, 20)

    @classmethod
    def quick(cls) -> Config:
        return cls("quick", 100, 2000, 3, 50, 100, 3, 3, False, 10)


# ============================================================================================
# solvers: one protocol for icubkin and the references
# ============================================================================================
@dataclass
class Solver:
    """One library on one arm: ``prepare`` (untimed), ``call`` (timed), ``result`` (untimed).

    ``result(raw) -> (q (n,) or None, claimed success or None, info)``; ``n`` is how many of the
    targets it solves (all, except ikpy in a short run).
    """

    key: str
    label: str
    prepare: Callable[[np.ndarray], object]
    call: Callable[[object], object]
    result: Callable[[object], tuple]
    n: int
    settings: str = ""
    meta: dict = field(default_factory=dict)


def icubkin_solver(arm, n: int) -> Solver:
    def result(sol):
        return (
            sol.q,
            bool(sol.success),
            {
                "reason": sol.reason,
                "iterations": int(sol.iterations),
                "pos_error": float(sol.pos_error),
                "rot_error": float(sol.rot_error),
            },
        )

    return Solver(
        "icubkin",
        "icubkin arm.ik(T) (default method)",
        lambda T: T,
        arm.ik,
        result,
        n,
        "default method: tol_pos 1e-5 m, tol_rot 1e-4 rad, max_iter 2000, q0 = None (zeros clipped)",
    )


def reference_solvers(arm, q0: np.ndarray, cfg: Config, skip: set[str]) -> tuple[list[Solver], list[str], dict]:
    """The references that could be built on ``arm``: (solvers, notes on the missing ones, their objects)."""
    import ik_refs as refs

    solvers, notes, objs = [], [], {}
    n = cfg.n_targets

    def attempt(key, build):
        if key in skip:
            notes.append(f"{key}: skipped (--skip)")
            return None
        try:
            return build()
        except Exception as exc:  # an uninstallable or broken package: say so and go on
            notes.append(f"{key}: not available on this machine ({type(exc).__name__}: {exc})")
            return None

    rtb = attempt("rtb", lambda: refs.RtbLM(arm, q0, ilimit=cfg.rtb_ilimit, slimit=cfg.rtb_slimit, tol=cfg.rtb_tol))
    if rtb is not None:
        objs["rtb"] = rtb
        s = (
            f"ETS.ik_LM(Tep, q0, ilimit={cfg.rtb_ilimit}, slimit={cfg.rtb_slimit}, tol={cfg.rtb_tol:g}, "
            "joint_limits=True, k=1.0, method='chan')"
        )
        meta = {"tol": cfg.rtb_tol}
        solvers.append(Solver("rtb", "rtb ETS.ik_LM (C++)", rtb.prepare, rtb.call, rtb.result, n, s, meta))
        if "rtb_raw" not in skip:
            call, result = rtb.raw_entry()
            solvers.append(
                Solver(
                    "rtb_raw",
                    "rtb fknm.IK_LM_c (no Python wrapper)",
                    rtb.prepare,
                    call,
                    result,
                    n,
                    "the C++ entry point that ETS.ik_LM wraps, same arguments",
                    meta,
                )
            )
    tr = attempt(
        "tracik",
        lambda: refs.TracIk(
            arm, q0, timeout=cfg.tracik_timeout_s, epsilon=cfg.tracik_epsilon, solve_type=cfg.tracik_solve_type
        ),
    )
    if tr is not None:
        objs["tracik"] = tr
        s = (
            f"pytracik.TRAC_IK({cfg.tracik_solve_type}, timeout {cfg.tracik_timeout_s * 1e3:g} ms, "
            f"epsilon {cfg.tracik_epsilon:g}); target quaternion computed outside the timed call"
        )
        solvers.append(
            Solver(
                "tracik",
                f"TRAC-IK {cfg.tracik_solve_type} ({cfg.tracik_timeout_s * 1e3:g} ms)",
                tr.prepare,
                tr.call,
                tr.result,
                n,
                s,
            )
        )

    def kdl():
        K = refs.import_kdl()
        if K is None:
            raise ImportError(f"PyKDL could not be imported (looked in {refs.krefs.KDL_PATH})")
        return refs.KdlNrJl(K, arm, q0, maxiter=cfg.kdl_maxiter, eps=cfg.kdl_eps)

    kd = attempt("kdl", kdl)
    if kd is not None:
        objs["kdl"] = kd
        s = (
            f"ChainIkSolverPos_NR_JL(chain, q_min, q_max, ChainFkSolverPos_recursive, ChainIkSolverVel_pinv, "
            f"maxiter={cfg.kdl_maxiter}, eps={cfg.kdl_eps:g}); CartToJnt timed alone (KDL Frame built before, "
            "q_out read after)"
        )
        solvers.append(Solver("kdl", "KDL ChainIkSolverPos_NR_JL", kd.prepare, kd.call, kd.result, n, s))
    ik = attempt("ikpy", lambda: refs.IkPy(arm, q0))
    if ik is not None:
        objs["ikpy"] = ik
        solvers.append(
            Solver(
                "ikpy",
                "ikpy inverse_kinematics_frame",
                ik.prepare,
                ik.call,
                ik.result,
                min(cfg.n_ikpy, n),
                "Chain.inverse_kinematics_frame(T, q0, orientation_mode='all'), its defaults (scipy least_squares)",
            )
        )
    return solvers, notes, objs


# ============================================================================================
# checks
# ============================================================================================
def check_fk(arm, objs: dict) -> dict[str, float]:
    """Max |difference| between each reference's FK and icubkin's on 400 configurations; asserts <= 1e-12."""
    Qc = bk.check_q(SimpleNamespace(arm=arm))
    T = arm.fk(Qc)
    out = {}
    for key, ref in objs.items():
        err = max(bk._max_err(ref.fk(q), t) for q, t in zip(Qc, T))
        assert err <= TOL_FK, f"{key}: tip pose differs from icubkin by {err:.3g} (not the same model)"
        out[f"{key}_fk_max_err"] = err
    out["n_configurations"] = int(Qc.shape[0])
    return out


def verify(arm, q: np.ndarray | None, target: np.ndarray) -> dict:
    """icubkin's verdict on one answer: errors, within limits, success."""
    if q is None or q.shape != (arm.nq,) or not np.all(np.isfinite(q)):
        return {"answer": False, "pos_error": None, "rot_error": None, "in_limits": False, "success": False}
    pe, re = (float(v) for v in _pose_errors(arm.fk(q), target))
    inl = bool(np.all(q >= arm.lower) and np.all(q <= arm.upper))
    return {
        "answer": True,
        "pos_error": pe,
        "rot_error": re,
        "in_limits": inl,
        "success": bool(pe < TOL_POS and re < TOL_ROT and inl),
    }


def verify_batch(arm, Q: np.ndarray, targets: np.ndarray) -> dict[str, np.ndarray]:
    """Vectorised :func:`verify` for (B, n) answers (all finite)."""
    pe, re = _pose_errors(arm.fk(Q), targets)
    inl = np.all((Q >= arm.lower) & (Q <= arm.upper), axis=1)
    return {"pos_error": pe, "rot_error": re, "in_limits": inl, "success": (pe < TOL_POS) & (re < TOL_ROT) & inl}


def _pose_errors(T, target):
    from icubkin.ik import pose_errors

    return pose_errors(T, target)


# ============================================================================================
# one target per call
# ============================================================================================
@dataclass
class Run:
    """One library's pass over the targets: time [s], the verdict and what the library said, per target."""

    solver: Solver
    times: list[float] = field(default_factory=list)
    verdicts: list[dict] = field(default_factory=list)
    claimed: list[bool | None] = field(default_factory=list)
    info: list[object] = field(default_factory=list)


def warm_up(arm, solvers: list[Solver], targets: np.ndarray) -> None:
    """Every solver solves ``targets`` once, untimed (JIT, caches, lazy initialisation)."""
    for s in solvers:
        for T in targets:
            s.result(s.call(s.prepare(T)))


def run_single(arm, solvers: list[Solver], targets: np.ndarray, block: int) -> dict[str, Run]:
    """Each solver once per target, interleaved by blocks of ``block`` consecutive targets.

    Block j: every solver solves targets ``[j * block, (j + 1) * block)``, the solvers in an order
    rotated by j. Blocks (not single targets) keep each library's caches warm as in a loop of its
    own calls, while a burst of other work on the machine still hits every library alike.
    """
    runs = {s.key: Run(s) for s in solvers}
    L = len(solvers)
    clock = time.perf_counter_ns
    gc.collect()
    gc.disable()
    try:
        for j, start in enumerate(range(0, len(targets), block)):
            for r in range(L):
                s = solvers[(j + r) % L]
                run = runs[s.key]
                for i in range(start, min(start + block, s.n)):
                    T = targets[i]
                    p = s.prepare(T)
                    t0 = clock()
                    raw = s.call(p)
                    t1 = clock()
                    q, claimed, info = s.result(raw)
                    run.times.append((t1 - t0) * 1e-9)
                    run.verdicts.append(verify(arm, q, T))
                    run.claimed.append(claimed)
                    run.info.append(info)
                gc.collect(0)  # outside any timed call; the youngest generation only (a full one takes ~0.1 s)
    finally:
        gc.enable()
    return runs


SEPARATE = ("ikpy",)  # solvers timed in a pass of their own, after the others


def passes(solvers: list[Solver]) -> list[tuple[str, list[Solver]]]:
    """The interleaved passes: icubkin with the compiled references, then each slow pure-Python one alone.

    ikpy (scipy least squares, ~100x slower) would stretch every block of the main pass by
    tens of milliseconds and is compared with no goal, so it runs in a pass of its own.
    """
    main = [s for s in solvers if s.key not in SEPARATE]
    out = [(", ".join(s.key for s in main), main)]
    return out + [(s.key, [s]) for s in solvers if s.key in SEPARATE]


def summarise_run(arm_key: str, run: Run) -> dict:
    """Success counts and time statistics of one library's pass."""
    t = np.array(run.times) * 1e6
    v = run.verdicts
    ok = np.array([d["success"] for d in v])
    claimed = run.claimed
    has_claim = any(c is not None for c in claimed)
    row = {
        "arm": arm_key,
        "case": run.solver.label,
        "key": run.solver.key,
        "settings": run.solver.settings,
        "targets": len(v),
        "success": int(ok.sum()),
        "success_rate": float(ok.mean()) if len(v) else float("nan"),
        "no_answer": sum(not d["answer"] for d in v),
        "outside_limits": sum(d["answer"] and not d["in_limits"] for d in v),
        "error_too_large": sum(d["answer"] and d["in_limits"] and not d["success"] for d in v),
        "median_us": float(np.median(t)),
        "p95_us": float(np.percentile(t, 95)),
        "mean_us": float(t.mean()),
        "min_us": float(t.min()),
        "max_us": float(t.max()),
        "median_us_successful": float(np.median(t[ok])) if ok.any() else None,
        "total_s": float(t.sum() * 1e-6),
        "times_us": [round(x, 3) for x in t.tolist()],
        "failed_indices": [i for i, d in enumerate(v) if not d["success"]],
    }
    if "tol" in run.solver.meta:  # rtb: a failure whose last search converged (E < tol) was outside the limits
        row["failures_last_search_converged_outside_limits"] = sum(
            not d["success"] and info["residual"] < run.solver.meta["tol"] for d, info in zip(v, run.info)
        )
    if has_claim:
        cl = np.array([bool(c) for c in claimed])
        row["claimed_success"] = int(cl.sum())
        row["claimed_but_failed_verification"] = int((cl & ~ok).sum())
        row["verified_but_not_claimed"] = int((~cl & ok).sum())
    return row


def icubkin_failures(run: Run) -> list[dict]:
    """Every target icubkin's default method did not solve (verified), with its own account."""
    out = []
    for i, (d, info) in enumerate(zip(run.verdicts, run.info)):
        if not d["success"]:
            out.append(
                {
                    "index": i,
                    "reason": info["reason"],
                    "iterations": info["iterations"],
                    "claimed_success": bool(run.claimed[i]),
                    "pos_error": d["pos_error"],
                    "rot_error": d["rot_error"],
                    "in_limits": d["in_limits"],
                }
            )
    return out


# ============================================================================================
# batched
# ============================================================================================
def run_batch(arm, targets: np.ndarray, repeats: int) -> tuple[list[dict], list[dict]]:
    """icubkin ``arm.ik(targets)`` in one call, ``repeats`` times, with all threads and with 1."""
    import numba

    nt = numba.get_num_threads()
    B = targets.shape[0]
    rows, failures = [], []
    cases = [
        (f"icubkin arm.ik(targets), {nt} threads", lambda: arm.ik(targets)),
        ("icubkin arm.ik(targets), 1 thread", bk.with_threads(1, lambda: arm.ik(targets))),
    ]
    for label, fn in cases:
        times, first = [], None
        deterministic = True
        for _ in range(repeats):
            gc.collect()
            gc.disable()
            try:
                t0 = time.perf_counter()
                sol = fn()
                times.append(time.perf_counter() - t0)
            finally:
                gc.enable()
            if first is None:
                first = sol
            elif not np.array_equal(sol.q, first.q):
                deterministic = False
        ver = verify_batch(arm, first.q, targets)
        ok = ver["success"]
        tmin, tmed = min(times), statistics.median(times)
        rows.append(
            {
                "case": label,
                "targets": B,
                "repeats": repeats,
                "all_s": times,
                "min_s": tmin,
                "median_s": tmed,
                "throughput_per_s_min": B / tmin,
                "throughput_per_s_median": B / tmed,
                "success": int(ok.sum()),
                "success_rate": float(ok.mean()),
                "claimed_success": int(np.sum(first.success)),
                "claimed_but_failed_verification": int(np.sum(first.success & ~ok)),
                "deterministic_across_repeats": deterministic,
                "failed_indices": np.flatnonzero(~ok).tolist(),
            }
        )
        if label == cases[0][0]:
            for i in np.flatnonzero(~ok):
                failures.append(
                    {
                        "index": int(i),
                        "reason": str(first.reason[i]),
                        "iterations": int(first.iterations[i]),
                        "claimed_success": bool(first.success[i]),
                        "pos_error": float(ver["pos_error"][i]),
                        "rot_error": float(ver["rot_error"][i]),
                        "in_limits": bool(ver["in_limits"][i]),
                    }
                )
    return rows, failures


# ============================================================================================
# throughput and time budget
# ============================================================================================
def run_throughput(arm, n: int, repeats: int, seed: int) -> dict:
    """Solves/s of one batched ``arm.ik(targets)`` on ``n`` random reachable targets, with 1 thread and all.

    The thread counts alternate (1, all, 1, all, ...) so that a burst of other work on the shared
    machine hits both alike; medians over ``repeats`` calls each. Also the CPU time per solve
    (``time.process_time``, all threads), which other processes' load disturbs less than wall time.
    """
    import numba

    nt = numba.get_num_threads()
    targets = arm.fk(arm.sample_q(n, seed))
    arm.ik(targets[:64])  # warm
    counts = [1, nt] if nt > 1 else [1]
    wall: dict[int, list[float]] = {c: [] for c in counts}
    cpu: dict[int, list[float]] = {c: [] for c in counts}
    sols = {}
    for _ in range(repeats):
        for c in counts:
            gc.collect()
            gc.disable()
            try:
                w0, c0 = time.perf_counter(), time.process_time()
                sols[c] = bk.with_threads(c, lambda: arm.ik(targets))()
                wall[c].append(time.perf_counter() - w0)
                cpu[c].append(time.process_time() - c0)
            finally:
                gc.enable()
    sol = sols[counts[-1]]
    ok = verify_batch(arm, sol.q, targets)["success"]
    it = np.asarray(sol.iterations)
    rows = {}
    for c in counts:
        med = statistics.median(wall[c])
        rows[c] = {
            "threads": c,
            "all_s": wall[c],
            "median_s": med,
            "solves_per_s": n / med,
            "cpu_us_per_solve": 1e6 * statistics.median(cpu[c]) / n,
        }
    return {
        "targets": n,
        "repeats": repeats,
        "seed": seed,
        "success": int(ok.sum()),
        "success_rate": float(ok.mean()),
        "claimed_but_failed_verification": int(np.sum(sol.success & ~ok)),
        "iterations_mean": float(it.mean()),
        "iterations_p99": float(np.percentile(it, 99)),
        "same_q_any_threads": bool(all(np.array_equal(sols[c].q, sol.q) for c in counts)),
        "by_threads": rows,
        "scaling": rows[counts[-1]]["solves_per_s"] / rows[1]["solves_per_s"],
    }


def hard_targets(arm, n: int, seed: int) -> np.ndarray:
    """n targets no solver meets: half 0.5 m beyond the reach bound, half inside it at 98% of the bound.

    The bound (the sum of the links) is never reached: links are not collinear within the limits, so
    in trials no target at 98% of it converged (none of 200 per arm, 5,000 iterations each); the
    benchmark counts the claimed successes anyway.
    """
    origin, reach = arm.model.reach_bound(arm.tip_name)
    T = arm.fk(arm.sample_q(n, seed))
    d = T[:, :3, 3] - origin
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    far = n // 2
    T[:far, :3, 3] = origin + u[:far] * (reach + 0.5)
    T[far:, :3, 3] = origin + u[far:] * (0.98 * reach)
    return T


def run_timeout(arm, n: int, seed: int) -> dict:
    """Wall time of ``arm.ik(T, timeout=1e-3)`` one call per hard target (``max_iter`` out of the way).

    Also the calling thread's CPU time per call: where the wall time exceeds it, the process was
    descheduled (other processes on the shared machine), which no budget inside the call can prevent.
    """
    targets = hard_targets(arm, n, seed)
    for T in targets[:5]:
        arm.ik(T, timeout=TIMEOUT_S, max_iter=10**9)
    times, cpu, reasons, success = [], [], {}, 0
    gc.collect()
    gc.disable()
    try:
        for T in targets:
            c0, t0 = time.thread_time_ns(), time.perf_counter_ns()
            sol = arm.ik(T, timeout=TIMEOUT_S, max_iter=10**9)
            t1, c1 = time.perf_counter_ns(), time.thread_time_ns()
            times.append((t1 - t0) * 1e-9)
            cpu.append((c1 - c0) * 1e-9)
            reasons[sol.reason] = reasons.get(sol.reason, 0) + 1
            success += bool(sol.success)
    finally:
        gc.enable()
    t, c = np.array(times), np.array(cpu)
    return {
        "cpu_p50_s": float(np.percentile(c, 50)),
        "cpu_p99_s": float(np.percentile(c, 99)),
        "preempted_calls": int(np.sum(t - c > 2e-4)),
        "targets": n,
        "timeout_s": TIMEOUT_S,
        "p50_s": float(np.percentile(t, 50)),
        "p99_s": float(np.percentile(t, 99)),
        "max_s": float(t.max()),
        "reasons": reasons,
        "claimed_success": success,
        "all_s": times,
    }


# ============================================================================================
# goals
# ============================================================================================
def goals_of(arm_key: str, single: dict[str, dict], batch: list[dict]) -> list[dict]:
    """The goals of one arm (against rtb ``ik_LM``; ``None`` values where rtb is missing)."""
    sub, ref = single.get(SUBJECT), single.get(BASELINE)
    out = []

    def add(key, value, met, detail):
        out.append({"arm": arm_key, "key": key, "goal": GOALS[key], "value": value, "met": met, "detail": detail})

    if ref is not None:
        r = sub["median_us"] / ref["median_us"]
        add("median", r, r <= 1.0, f"{sub['median_us']:.1f} us vs {ref['median_us']:.1f} us: {r:.2f}x")
        r = sub["p95_us"] / ref["p95_us"]
        add("p95", r, r <= 0.5, f"{sub['p95_us']:.1f} us vs {ref['p95_us']:.1f} us: {r:.2f}x")
    else:
        add("median", None, None, "rtb not available")
        add("p95", None, None, "rtb not available")
    add(
        "success_single",
        sub["success_rate"],
        sub["success_rate"] >= 0.999,
        f"{sub['success']}/{sub['targets']} = {100 * sub['success_rate']:.2f}%",
    )
    b = batch[0]
    add(
        "success_batch",
        b["success_rate"],
        b["success_rate"] >= 0.999,
        f"{b['success']}/{b['targets']} = {100 * b['success_rate']:.2f}%",
    )
    if ref is not None:
        # rtb one by one: its targets over the sum of its call times; icubkin: the median batch call
        rtb_tp = ref["targets"] / ref["total_s"]
        r = b["throughput_per_s_median"] / rtb_tp
        add(
            "throughput",
            r,
            r >= 5.0,
            f"{b['throughput_per_s_median']:,.0f}/s (median of {b['repeats']} batch calls) "
            f"vs {rtb_tp:,.0f}/s: {r:.1f}x",
        )
    else:
        add("throughput", None, None, "rtb not available")
    return out


def scale_only(cfg: Config) -> int:
    """``--scale-only``: the throughput and time-budget rows and goals of both arms, printed (nothing written)."""
    import icubkin

    robot = icubkin.icub()
    print(f"load average at start {bk.load_average()}")
    arms, goals = {}, []
    for k, (ai, (tip, base)) in enumerate(ARMS.items()):
        arm = robot.chain(tip) if base is None else robot.chain(tip, base=base)
        tp = run_throughput(arm, cfg.n_throughput, cfg.throughput_repeats, SEED + 10 * k + 2)
        to = run_timeout(arm, cfg.n_timeout, SEED + 10 * k + 3)
        arms[ai] = {"throughput": tp, "timeout": to}
        goals += scale_goals(ai, tp, to, None)
    print("\n".join(_text_table(scale_cells(arms))))
    print("\n".join(_goal_line(g) for g in goals))
    print(f"load average at end {bk.load_average()}")
    return 0


def scale_goals(arm_key: str, tp: dict, to: dict, rtb: dict | None) -> list[dict]:
    """The issue-11 goals: solves/s with all threads, and the time budget's p99."""
    best = max(tp["by_threads"].values(), key=lambda r: r["threads"])
    rate = best["solves_per_s"]
    rtb_note = f"; {rate / (rtb['targets'] / rtb['total_s']):.1f}x rtb ik_LM one by one" if rtb else ""
    detail = (
        f"{rate:,.0f}/s with {best['threads']} threads (median of {tp['repeats']}), "
        f"{tp['by_threads'][1]['solves_per_s']:,.0f}/s with 1; scaling {tp['scaling']:.2f}x{rtb_note}"
    )
    p99 = to["p99_s"]
    return [
        {
            "arm": arm_key,
            "key": "solves_per_s",
            "goal": GOALS["solves_per_s"],
            "value": rate,
            "met": rate >= 1e5,
            "detail": detail,
        },
        {
            "arm": arm_key,
            "key": "timeout_p99",
            "goal": GOALS["timeout_p99"],
            "value": p99,
            "met": p99 <= TIMEOUT_P99_S,
            "detail": f"p50 {to['p50_s'] * 1e3:.3f} ms, p99 {p99 * 1e3:.3f} ms, max {to['max_s'] * 1e3:.3f} ms "
            f"over {to['targets']} calls (CPU time of the calling thread: p50 {to['cpu_p50_s'] * 1e3:.3f} ms, p99 "
            f"{to['cpu_p99_s'] * 1e3:.3f} ms; {to['preempted_calls']} calls lost > 0.2 ms to other processes); "
            f"reasons {to['reasons']}",
        },
    ]


def scale_cells(arms: dict[str, dict]) -> list[list[str]]:
    head = [
        "arm",
        "batch of random reachable targets",
        "verified success",
        "iterations mean / p99",
        "solves/s (median)",
        "CPU us/solve",
        "same q",
    ]
    out = [head]
    for a, res in arms.items():
        tp = res.get("throughput")
        if not tp:
            continue
        for c, r in sorted(tp["by_threads"].items()):
            out.append(
                [
                    a,
                    f"arm.ik(targets), {tp['targets']:,} targets, {c} thread{'s' if c > 1 else ''}",
                    _pct(tp["success"], tp["targets"]),
                    f"{tp['iterations_mean']:.2f} / {tp['iterations_p99']:.0f}",
                    f"{r['solves_per_s']:,.0f}",
                    f"{r['cpu_us_per_solve']:.2f}",
                    "yes" if tp["same_q_any_threads"] else "NO",
                ]
            )
        to = res["timeout"]
        out.append(
            [
                a,
                f"arm.ik(T, timeout=1 ms), {to['targets']} hard targets one per call: p50 / p99 / max ms",
                f"{to['claimed_success']} claimed",
                "",
                f"{to['p50_s'] * 1e3:.3f} / {to['p99_s'] * 1e3:.3f} / {to['max_s'] * 1e3:.3f}",
                "",
                "",
            ]
        )
    return out


# ============================================================================================
# first calls
# ============================================================================================
def ik_first_calls() -> tuple[dict[str, float], object, dict]:
    """Wall time [s] of the first IK calls in this process (numba cache load, or compile).

    Must run before anything else in the process touches icubkin's IK kernels.
    Returns (times, robot, arms).
    """
    times: dict[str, float] = {}
    clock = bk.stopwatch(times)

    icubkin = clock("import icubkin", lambda: __import__("icubkin"))
    robot = clock("icubkin.icub()", icubkin.icub)
    arms = {}
    for k, (tip, base) in ARMS.items():
        arm = arms[k] = robot.chain(tip) if base is None else robot.chain(tip, base=base)
        T = arm.fk(arm.sample_q(8, SEED - 1))
        clock(f"{k}: arm.ik(T) first", lambda: arm.ik(T[0]))
        clock(f"{k}: arm.ik(T) second", lambda: arm.ik(T[1]))
        clock(f"{k}: arm.ik(targets) first, 8 targets", lambda: arm.ik(T))
        clock(f"{k}: arm.ik(targets) second, 8 targets", lambda: arm.ik(T))
    return times, robot, arms


def ik_cache_stats() -> dict[str, dict[str, int]]:
    """numba cache hits and misses of icubkin's IK kernels in this process."""
    from icubkin.kernels import ik

    out = {}
    for name in dir(ik):
        stats = getattr(getattr(ik, name), "stats", None)
        if stats is not None and hasattr(stats, "cache_hits"):
            out[f"ik.{name}"] = {"hits": sum(stats.cache_hits.values()), "misses": sum(stats.cache_misses.values())}
    return out


def cold_first_calls() -> dict[str, float] | str:
    """:func:`ik_first_calls` in a fresh process whose numba cache (NUMBA_CACHE_DIR) is empty: compile times."""
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, NUMBA_CACHE_DIR=d)
        cmd = [sys.executable, str(Path(__file__).resolve()), "--first-calls-only"]
        r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=900)
    if r.returncode != 0:
        return f"failed: {r.stderr.strip()[-500:]}"
    return json.loads(r.stdout)


# ============================================================================================
# environment
# ============================================================================================
def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def src_state() -> str:
    """sha1 of ``git diff HEAD -- src`` plus the untracked files under src/: tells two dirty runs apart."""
    import hashlib

    try:
        h = hashlib.sha1()
        h.update(subprocess.run(["git", "diff", "HEAD", "--", "src"], cwd=REPO, capture_output=True, check=True).stdout)
        untracked = subprocess.run(
            ["git", "ls-files", "--others", "--exclude-standard", "--", "src"],
            cwd=REPO,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.split()
        for f in sorted(untracked):
            h.update(f.encode() + b"\0" + (REPO / f).read_bytes())
        return h.hexdigest()[:12]
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def environment() -> dict[str, object]:
    """bench_kinematics' environment (date, machine, numba threading) plus the IK references' versions."""
    import ik_refs as refs

    K = refs.import_kdl()
    env = bk.environment(SimpleNamespace(kdl=None if K is None else SimpleNamespace(K=K)))
    env.update(
        {
            "src_state_sha1": src_state(),
            "roboticstoolbox-python": _version("roboticstoolbox-python"),
            "spatialmath-python": _version("spatialmath-python"),
            "pytracik": _version("pytracik"),
            "ikpy": _version("ikpy"),
        }
    )
    return env


# ============================================================================================
# rendering
# ============================================================================================
def _us(x: float | None) -> str:
    if x is None:
        return "-"
    return f"{x:,.1f}" if x < 1000 else f"{x:,.0f}"


def _pct(ok: int, n: int) -> str:
    return f"{ok}/{n} ({100 * ok / n:.1f}%)" if n else "-"


def _ratio(a: float, b: float | None) -> str:
    if not b:
        return "-"
    r = a / b
    return f"{r:.2f}x" if r >= 0.1 else f"{r:.2g}x"


def single_cells(arms: dict[str, dict]) -> list[list[str]]:
    head = [
        "arm",
        "library (one target per call)",
        "verified success",
        "median us",
        "p95 us",
        "mean us",
        "icubkin/this median",
        "icubkin/this p95",
        "failures: none/limits/error",
        "claimed ok (wrongly)",
    ]
    out = [head]
    for a, res in arms.items():
        sub = res["single"].get(SUBJECT)
        for key, r in res["single"].items():
            claim = (
                "-"
                if "claimed_success" not in r
                else f"{r['claimed_success']} ({r['claimed_but_failed_verification']})"
            )
            same = key == SUBJECT
            out.append(
                [
                    a,
                    r["case"],
                    _pct(r["success"], r["targets"]),
                    _us(r["median_us"]),
                    _us(r["p95_us"]),
                    _us(r["mean_us"]),
                    "-" if same else _ratio(sub["median_us"], r["median_us"]),
                    "-" if same else _ratio(sub["p95_us"], r["p95_us"]),
                    f"{r['no_answer']}/{r['outside_limits']}/{r['error_too_large']}",
                    claim,
                ]
            )
    return out


def batch_cells(arms: dict[str, dict]) -> list[list[str]]:
    head = [
        "arm",
        "icubkin batched (one call)",
        "verified success",
        "min ms",
        "median ms",
        "targets/s (median)",
        "x rtb ik_LM one by one",
        "deterministic",
    ]
    out = [head]
    for a, res in arms.items():
        ref = res["single"].get(BASELINE)
        rtb_tp = ref["targets"] / ref["total_s"] if ref else None
        for b in res["batch"]:
            out.append(
                [
                    a,
                    b["case"],
                    _pct(b["success"], b["targets"]),
                    f"{b['min_s'] * 1e3:,.1f}",
                    f"{b['median_s'] * 1e3:,.1f}",
                    f"{b['throughput_per_s_median']:,.0f}",
                    "-" if rtb_tp is None else f"{b['throughput_per_s_median'] / rtb_tp:.1f}x",
                    "yes" if b["deterministic_across_repeats"] else "NO",
                ]
            )
        if ref:
            out.append(
                [a, "(rtb ik_LM one by one: targets / sum of call times)", "", "", "", f"{rtb_tp:,.0f}", "1.0x", ""]
            )
    return out


def _text_table(cells: list[list[str]], left: int = 2) -> list[str]:
    """Fixed-width table; the first ``left`` columns left-aligned, a blank line where column 0 changes."""
    widths = [max(len(r[i]) for r in cells) for i in range(len(cells[0]))]

    def fmt(r):
        return "  ".join(c.ljust(w) if i < left else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths)))

    out = [fmt(cells[0]), "  ".join("-" * w for w in widths)]
    prev = None
    for r in cells[1:]:
        if prev is not None and r[0] != prev:
            out.append("")
        out.append(fmt(r))
        prev = r[0]
    return out


def _md_table(cells: list[list[str]], left: int = 2) -> list[str]:
    out = ["| " + " | ".join(cells[0]) + " |", "|" + "|".join(["---"] * left + ["---:"] * (len(cells[0]) - left)) + "|"]
    return out + ["| " + " | ".join(c.replace("|", "\\|") for c in r) + " |" for r in cells[1:]]


def _goal_line(g: dict) -> str:
    state = "n/a" if g["met"] is None else ("MET" if g["met"] else "NOT MET")
    return f"{g['arm']}: {g['goal']}: {g['detail']} -> {state}"


def _failure_lines(report: dict) -> list[str]:
    lines = []
    for a, res in report["arms"].items():
        for kind in ("single", "batch"):
            fails = res[f"icubkin_failures_{kind}"]
            if not fails:
                lines.append(f"{a} ({kind}): none")
            for f in fails:
                pe = "-" if f["pos_error"] is None else f"{f['pos_error']:.3g} m"
                re = "-" if f["rot_error"] is None else f"{f['rot_error']:.3g} rad"
                lines.append(
                    f"{a} ({kind}): target {f['index']}: reason '{f['reason']}', "
                    f"{f['iterations']} iterations, "
                    f"pos {pe}, rot {re}, in limits {f['in_limits']}, claimed success {f['claimed_success']}"
                )
    return lines


def _header(report: dict) -> list[str]:
    env, cfg = report["environment"], report["config"]
    return [
        f"machine: {env['cpu_model']}, {env['cpu_count']} cores ({env['cpus_usable']} usable); {env['platform']}; "
        f"load average (1, 5, 15 min) at start {env.get('load_average_at_start')}, at end {env['load_average_at_end']}",
        f"python {env['python']}, numpy {env['numpy']}, numba {env['numba']}, icubkin {env['icubkin']} "
        f"({env['git_commit']}, src state {env['src_state_sha1']}); "
        f"roboticstoolbox-python {env['roboticstoolbox-python']}, pytracik {env['pytracik']}, "
        f"PyKDL {env['pykdl']}, ikpy {env['ikpy']}",
        f"numba threading layer: {env['numba_threading_layer']} (requested {env['numba_threading_layer_requested']}), "
        f"{env['numba_num_threads']} threads",
        f"targets: {cfg['n_targets']} per arm (FK of uniform q within the limits, seed {report['seed']}); ikpy on the "
        f"first {cfg['n_ikpy']}; q0 = zeros clipped into the limits for every library; success = pos < 1e-5 m, "
        "rot < 1e-4 rad, q within the limits, verified with icubkin's FK",
    ]


def render_text(report: dict) -> str:
    env, cfg = report["environment"], report["config"]
    lines = [f"icubkin inverse kinematics benchmark ({cfg['mode']}) -- {env['date']}", *_header(report), ""]
    lines += ["reference FK vs icubkin (max |difference|, must be <= 1e-12):"]
    for a, res in report["arms"].items():
        lines.append(f"  {a}: " + ", ".join(f"{k} {v:.2g}" for k, v in res["checks"].items() if k.endswith("_err")))
    lines += ["", "first calls in this process [ms] (numba cache: " + bk._cache_summary(report["numba_cache"]) + "):"]
    lines += [f"  {k}: {v * 1e3:.1f}" for k, v in report["first_calls"].items()]
    cold = report.get("first_calls_cold")
    if isinstance(cold, dict):
        lines += ["first calls in a fresh process with an empty numba cache (compile) [ms]:"]
        lines += [f"  {k}: {v * 1e3:.1f}" for k, v in cold.items()]
    elif cold:
        lines += [f"cold first calls: {cold}"]
    lines += ["", *_text_table(single_cells(report["arms"])), "", *_text_table(batch_cells(report["arms"]))]
    lines += ["", *_text_table(scale_cells(report["arms"]))]
    lines += ["", "goals:"] + [f"  {_goal_line(g)}" for g in report["goals"]]
    lines += ["", "icubkin default-method failures (verified):"] + [f"  {x}" for x in _failure_lines(report)]
    lines += ["", "settings:"] + [f"  {k}: {v}" for k, v in report["settings"].items()]
    lines += ["", "notes:"] + [f"  - {n}" for n in report["notes"]]
    return "\n".join(lines)


def render_markdown(report: dict) -> str:
    env, cfg = report["environment"], report["config"]
    md = [f"# icubkin inverse kinematics benchmark ({cfg['mode']}), {env['date']}", ""]
    md += [f"- {x}" for x in _header(report)]
    md += ["", "## One target per call", "", *_md_table(single_cells(report["arms"])), ""]
    md += [
        "`failures: none/limits/error`: no answer / answer outside the joint limits / answer within them but "
        "too far from the target. `claimed ok (wrongly)`: the library's own success flag (how many of those "
        "failed the verification). `icubkin/this`: below 1.0x icubkin is faster.",
        "",
    ]
    md += ["## Batched", "", *_md_table(batch_cells(report["arms"])), ""]
    md += ["## Throughput and time budget", "", *_md_table(scale_cells(report["arms"])), ""]
    md += ["## Goals", ""] + [f"- {_goal_line(g)}" for g in report["goals"]]
    md += ["", "## icubkin default-method failures (verified)", ""] + [f"- {x}" for x in _failure_lines(report)]
    md += ["", "## Settings", ""] + [f"- {k}: {v}" for k, v in report["settings"].items()]
    md += ["", "## Notes", ""] + [f"- {n}" for n in report["notes"]]
    md += ["", "## Reference FK vs icubkin (max abs difference)", ""]
    for a, res in report["arms"].items():
        md.append(f"- {a}: " + ", ".join(f"{k} {v:.2g}" for k, v in res["checks"].items() if k.endswith("_err")))
    md += ["", "## First calls (ms)", ""] + [f"- {k}: {v * 1e3:.1f}" for k, v in report["first_calls"].items()]
    cold = report.get("first_calls_cold")
    if isinstance(cold, dict):
        md += ["", "Empty numba cache (compile):", ""] + [f"- {k}: {v * 1e3:.1f}" for k, v in cold.items()]
    return "\n".join(md) + "\n"


def write_results(report: dict, directory: Path) -> tuple[Path, Path]:
    """Write ``ik-<date>[-quick].json`` and ``.md`` under ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    stem = "ik-" + report["environment"]["date"][:10] + ("-quick" if report["config"]["mode"] == "quick" else "")
    jp, mp = directory / f"{stem}.json", directory / f"{stem}.md"
    jp.write_text(json.dumps(report, indent=1) + "\n")
    mp.write_text(render_markdown(report))
    return jp, mp


# ============================================================================================
# main
# ============================================================================================
NOTES = [
    "Times are wall time per call from Python, each call timed alone (perf_counter_ns, GC off), libraries "
    "interleaved by blocks of consecutive targets (icubkin, rtb, TRAC-IK and KDL in one pass; ikpy, ~100x "
    "slower, in a pass of its own after it). Interleaving target by target (--block 1) doubled icubkin's median "
    "in trials (its Python and numba code goes cold between two of its calls) and raised rtb's by ~7%. "
    "What is timed: icubkin arm.ik(T) "
    "whole (input checks and IKResult included); "
    "rtb ETS.ik_LM whole (its Python wrapper included; the IK_LM_c row shows it without); TRAC-IK pytracik.ik "
    "alone (quaternion from the target computed before); KDL CartToJnt alone (target Frame built before, q_out "
    "read after); ikpy inverse_kinematics_frame whole. Leaving the conversions out favours the references.",
    "TRAC-IK runs two solver threads (KDL NR_JL and an SQP) until the first answer or its wall-clock timeout: "
    "on this 2-core shared machine its success rate and times depend on the load (see the load averages).",
    "rtb ik_LM restarts from random q within the limits (Eigen's Random) and rejects a converged answer outside "
    "the limits; after the last search it returns a random q (hence 'error' failures). JSON field "
    "failures_last_search_converged_outside_limits: failures whose last search converged, outside the limits.",
    "KDL NR_JL has no restarts: from q0 it clamps into the limits and can stall at a corner of the box.",
    "TRAC-IK epsilon 1e-6 (its default is 1e-5): epsilon bounds each component of the twist error, and 1e-5 "
    "per component lets the position error reach 1.7e-5 m, over this benchmark's 1e-5 m (in trials ~4% of its "
    "answers failed the check at 1e-5, none at 1e-6).",
    "The batched goal compares the median batched call with rtb ik_LM's targets per second one by one "
    "(its targets over the sum of its call times in the single pass).",
    "Throughput: one arm.ik call on a batch of random reachable targets (FK of arm.sample_q), timed with 1 "
    "thread and with all (numba.set_num_threads), alternating, medians; the 2 cores are shared with other "
    "processes, so the 2-thread scaling reads whatever share of the second core was free (see the load averages "
    "and the CPU time per solve, which load disturbs less).",
    "Time budget: arm.ik(T, timeout=1e-3, max_iter=10**9) one call per target, wall time of the whole call; the "
    "targets are half 0.5 m beyond the reach bound and half inside it at 98% of the bound (never reached: "
    "the links are not collinear within the limits), so the budget is what stops the solver. The budget of one "
    "target counts from the start of the call.",
]


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="100 targets per arm, 3 batch repeats (smoke test, < ~30 s)")
    p.add_argument("--no-cold", action="store_true", help="skip the empty-numba-cache first-call run")
    p.add_argument("--no-write", action="store_true", help="print only; write no results files")
    p.add_argument(
        "--skip",
        action="append",
        default=[],
        choices=[k for k in LIBS if k != SUBJECT],
        help="leave a reference out (repeatable)",
    )
    p.add_argument("--n-ikpy", type=int, default=None, help="how many targets ikpy solves (default: all)")
    p.add_argument(
        "--block",
        type=int,
        default=None,
        help="targets per interleaving block (default 20, quick 10; 1 = target by target)",
    )
    p.add_argument("--results-dir", type=Path, default=HERE / "results")
    p.add_argument("--first-calls-only", action="store_true", help=argparse.SUPPRESS)
    p.add_argument(
        "--scale-only", action="store_true", help="only the throughput and time-budget measurements, printed"
    )
    return p.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.first_calls_only:
        print(json.dumps(ik_first_calls()[0]))
        return 0
    if args.scale_only:
        return scale_only(Config.quick() if args.quick else Config.full())
    cfg = Config.quick() if args.quick else Config.full()
    if args.no_cold:
        cfg = Config(**{**asdict(cfg), "cold": False})
    if args.n_ikpy is not None:
        cfg = Config(**{**asdict(cfg), "n_ikpy": args.n_ikpy})
    if args.block is not None:
        cfg = Config(**{**asdict(cfg), "block": max(1, args.block)})
    t_start = time.perf_counter()
    load_start = bk.load_average()
    first, robot, arms = ik_first_calls()
    cache = ik_cache_stats()
    notes = list(NOTES)
    report_arms: dict[str, dict] = {}
    goals: list[dict] = []
    settings: dict[str, str] = {}
    for k, (ai, arm) in enumerate(arms.items()):
        q0 = np.clip(np.zeros(arm.nq), arm.lower, arm.upper)
        targets = arm.fk(arm.sample_q(cfg.n_targets, SEED + 10 * k))
        warm = arm.fk(arm.sample_q(cfg.n_warmup, SEED + 10 * k + 1))
        refs, missing, objs = reference_solvers(arm, q0, cfg, set(args.skip))
        notes += [f"{ai}: {m}" for m in missing]
        checks = check_fk(arm, objs)
        print(f"{ai}: reference FK checks passed ({', '.join(objs) or 'no references'})", file=sys.stderr)
        solvers = [icubkin_solver(arm, cfg.n_targets)] + refs
        settings.update({s.label: s.settings for s in solvers})
        warm_up(arm, solvers, warm)
        runs: dict[str, Run] = {}
        for name, group in passes(solvers):
            t0 = time.perf_counter()
            runs.update(run_single(arm, group, targets, cfg.block))
            print(f"{ai}: one-by-one pass ({name}) in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
        single = {key: summarise_run(ai, run) for key, run in runs.items()}
        batch, batch_fail = run_batch(arm, targets, cfg.batch_repeats)
        report_arms[ai] = {
            "nq": arm.nq,
            "joint_names": list(arm.joint_names),
            "q0": q0.tolist(),
            "checks": checks,
            "single": single,
            "batch": batch,
            "icubkin_failures_single": icubkin_failures(runs[SUBJECT]),
            "icubkin_failures_batch": batch_fail,
        }
        goals += goals_of(ai, single, batch)
        t0 = time.perf_counter()
        throughput = run_throughput(arm, cfg.n_throughput, cfg.throughput_repeats, SEED + 10 * k + 2)
        timeout = run_timeout(arm, cfg.n_timeout, SEED + 10 * k + 3)
        print(f"{ai}: throughput and time budget in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
        report_arms[ai].update(throughput=throughput, timeout=timeout)
        goals += scale_goals(ai, throughput, timeout, single.get(BASELINE))
    report = {
        "environment": environment(),
        "config": asdict(cfg),
        "seed": SEED,
        "success_criterion": {
            "pos_m": TOL_POS,
            "rot_rad": TOL_ROT,
            "q_within_limits": True,
            "verified_with": "icubkin arm.fk + icubkin.ik.pose_errors",
        },
        "first_calls": first,
        "numba_cache": cache,
        "first_calls_cold": cold_first_calls() if cfg.cold else None,
        "arms": report_arms,
        "goals": goals,
        "settings": settings,
        "notes": notes,
    }
    return bk.finish(report, load_start, t_start, args, render_text, write_results)


if __name__ == "__main__":
    raise SystemExit(main())
