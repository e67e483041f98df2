"""Velocity IK: icubkin's ``ik_velocity`` (every method) against KDL's velocity solvers, in one process.

Run from the repository root::

    .venv/bin/python bench/bench_velocity_ik.py            # 41 repeats, 100,000 configurations batched
    .venv/bin/python bench/bench_velocity_ik.py --quick    # 7 repeats, 10,000 configurations (a few seconds)

Chain: the iCub's right arm with the torso, ``icubkin.icub().chain("r_hand")`` (10 revolute joints).
KDL is Debian's python3-pykdl (KDL 1.5), imported in this process as ``bench_kinematics.py`` does
(``kinematics_refs.import_kdl``; nothing numpy crosses into it), on the chain built from icubkin's
segments (``kinematics_refs.KdlChain``, whose FK and Jacobian equal icubkin's to 1e-12).

1. Agreement on 200 random configurations and twists (KDL's default eps 1e-5, lambda 0.1):
   ``method="wdls"`` against ``ChainIkSolverVel_wdls``, ``"pinv"`` against ``ChainIkSolverVel_pinv``,
   pinv with ``q_preferred`` against ``ChainIkSolverVel_pinv_nso``: max |ours - KDL| / max(1, |KDL|)
   (goal 1e-9, as tests/test_ik_velocity.py).
2. Time per call, one configuration: ``arm.ik_velocity(q, twist, method=m, lam=0.1)`` for each method
   (and pinv_nso, and the free function ``icubkin.ik.ik_velocity(model, ...)``), q and twist float64
   vectors, the answer a new (10,) array; KDL's ``CartToJnt(q, v, qdot)`` on its own types (a
   ``JntArray`` and ``Twist`` built beforehand, the answer left in a ``JntArray``), and with the
   conversions a numpy caller pays (q into a ``JntArray`` element by element, qdot back to numpy).
   Goal: every method <= 0.5x KDL's wdls on its own types, in the same run.
3. Batched: one ``ik_velocity(Q, V)`` call on N configurations (numba, parallel): calls per second.

Timing: ``timeit`` with the garbage collector off; the cases run interleaved, round-robin, so noise
on a shared machine hits every case alike; min over repeats (ratios use it) and median.
Results go to ``bench/results/velocity-<date>.json`` unless ``--no-write``.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import kinematics_refs as krefs  # noqa: E402
from timing import interleaved  # noqa: E402

import icubkin  # noqa: E402

LAM, EPS, ALPHA = 0.1, 1e-5, 0.25
AGREE_TOL = 1e-9
GOAL = 0.5  # every method's time per call / KDL wdls's


class Kdl:
    """KDL's wdls, pinv and pinv_nso on the arm, with preallocated KDL buffers."""

    def __init__(self, K, arm, q_pref: np.ndarray, weights: np.ndarray):
        self.K = K
        self.kc = krefs.KdlChain(K, arm)
        chain, n = self.kc.chain, self.kc.n
        self.n = n
        self.wdls = K.ChainIkSolverVel_wdls(chain, EPS, 150)
        self.wdls.setLambda(LAM)
        self.pinv = K.ChainIkSolverVel_pinv(chain, EPS, 150)
        self.nso = K.ChainIkSolverVel_pinv_nso(chain, EPS, 150, ALPHA)
        self.nso.setOptPos(self._jnt(q_pref))
        self.nso.setWeights(self._jnt(weights))
        self.q = K.JntArray(n)
        self.qdot = K.JntArray(n)
        self.v = K.Twist()

    def _jnt(self, values) -> object:
        a = self.K.JntArray(len(values))
        for i, x in enumerate(np.asarray(values, float).tolist()):
            a[i] = x
        return a

    def set(self, q: np.ndarray, twist: np.ndarray) -> None:
        for i, x in enumerate(q.tolist()):
            self.q[i] = x
        t = twist.tolist()
        self.v = self.K.Twist(self.K.Vector(t[0], t[1], t[2]), self.K.Vector(t[3], t[4], t[5]))

    def answer(self) -> np.ndarray:
        return np.array([self.qdot[i] for i in range(self.n)])

    def solve(self, solver, q: np.ndarray, twist: np.ndarray) -> np.ndarray:
        """With the conversions a numpy caller pays: numpy in, numpy out."""
        self.set(q, twist)
        solver.CartToJnt(self.q, self.v, self.qdot)
        return self.answer()


def agreement(arm, kdl: Kdl, q_pref, weights, count: int) -> dict:
    rng = np.random.default_rng(7)
    Q = arm.sample_q(count, seed=8)
    V = rng.normal(size=(count, 6)) * [0.05, 0.05, 0.05, 0.5, 0.5, 0.5]
    out = {}
    pairs = {
        "wdls": (kdl.wdls, dict(method="wdls", lam=LAM)),
        "pinv": (kdl.pinv, dict(method="pinv")),
        "pinv_nso": (kdl.nso, dict(method="pinv", q_preferred=q_pref, null_weights=weights, null_gain=ALPHA)),
    }
    for name, (solver, kw) in pairs.items():
        worst = 0.0
        for q, v in zip(Q, V):
            theirs = kdl.solve(solver, q, v)
            ours = arm.ik_velocity(q, v, **kw)
            worst = max(worst, float(np.abs(ours - theirs).max() / max(1.0, np.abs(theirs).max())))
        assert worst <= AGREE_TOL, f"{name}: icubkin differs from KDL by {worst:.3g} (scaled)"
        out[name] = worst
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="7 repeats, 10,000 configurations batched")
    p.add_argument("--no-write", action="store_true", help="print only")
    p.add_argument("--results-dir", type=Path, default=HERE / "results")
    args = p.parse_args(argv)
    repeats, n_batch, target = (7, 10_000, 0.02) if args.quick else (41, 100_000, 0.05)
    t_start = time.perf_counter()
    arm = icubkin.icub().chain("r_hand")
    model = icubkin.compile(arm)
    n = arm.nq
    q = arm.sample_q(1, seed=1)[0]
    twist = np.array([0.01, -0.02, 0.03, 0.1, -0.2, 0.3])
    q_pref = arm.clip(arm.neutral())
    weights = np.linspace(0.2, 1.0, n)
    K = krefs.import_kdl()
    if K is None:
        print(f"PyKDL could not be imported (looked in {krefs.KDL_PATH}): no reference", file=sys.stderr)
        return 1
    kdl = Kdl(K, arm, q_pref, weights)
    checks = agreement(arm, kdl, q_pref, weights, 200)
    print("agreement with KDL (max scaled difference):", {k: f"{v:.1e}" for k, v in checks.items()}, file=sys.stderr)
    kdl.set(q, twist)
    ik_velocity = icubkin.ik.ik_velocity
    cases = {
        "icubkin wdls": lambda: arm.ik_velocity(q, twist, method="wdls", lam=LAM),
        "icubkin pinv": lambda: arm.ik_velocity(q, twist, method="pinv"),
        "icubkin dls": lambda: arm.ik_velocity(q, twist, method="dls", lam=LAM),
        "icubkin pinv_nso": lambda: arm.ik_velocity(
            q, twist, method="pinv", q_preferred=q_pref, null_weights=weights, null_gain=ALPHA
        ),
        "icubkin ik_velocity(model) wdls": lambda: ik_velocity(model, q, twist, method="wdls", lam=LAM),
        "KDL wdls": lambda: kdl.wdls.CartToJnt(kdl.q, kdl.v, kdl.qdot),
        "KDL pinv": lambda: kdl.pinv.CartToJnt(kdl.q, kdl.v, kdl.qdot),
        "KDL pinv_nso": lambda: kdl.nso.CartToJnt(kdl.q, kdl.v, kdl.qdot),
        "KDL wdls + numpy conversions": lambda: kdl.solve(kdl.wdls, q, twist),
    }
    import gc

    gc.disable()
    try:
        single = interleaved(cases, repeats, target)
    finally:
        gc.enable()
    base = single["KDL wdls"][0]
    Q = arm.sample_q(n_batch, seed=2)
    V = np.random.default_rng(3).normal(size=(n_batch, 6)) * 0.1
    batch = {}
    for method in ("wdls", "pinv", "dls"):
        arm.ik_velocity(Q[:100], V[:100], method=method, lam=LAM)
        runs = []
        for _ in range(max(3, repeats // 7)):
            t0 = time.perf_counter()
            arm.ik_velocity(Q, V, method=method, lam=LAM)
            runs.append(time.perf_counter() - t0)
        batch[method] = {"configurations": n_batch, "min_s": min(runs), "calls_per_s": n_batch / min(runs)}
    lines = [
        f"velocity IK, iCub right arm + torso ({n} joints), lambda {LAM}, eps {EPS}; {platform.processor() or ''}",
        f"{'case':34s} {'min us':>8s} {'median us':>10s} {'/ KDL wdls':>11s}",
    ]
    for name, (tmin, tmed) in single.items():
        lines.append(f"{name:34s} {tmin * 1e6:8.2f} {tmed * 1e6:10.2f} {tmin / base:11.2f}")
    lines.append("batched (one call, numba parallel):")
    for method, b in batch.items():
        lines.append(f"  {method:6s} {b['configurations']:,} configurations: {b['calls_per_s']:,.0f} per s")
    ours = [k for k in single if k.startswith("icubkin")]
    worst = max(single[k][0] / base for k in ours)
    met = worst <= GOAL
    lines.append(
        f"goal: every icubkin method <= {GOAL}x KDL wdls per call: {'met' if met else 'NOT met'} (worst {worst:.2f})"
    )
    print("\n".join(lines))
    report = {
        "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "machine": {"platform": platform.platform(), "processor": platform.processor(), "cpus": os.cpu_count()},
        "load_average": os.getloadavg(),
        "numpy": np.__version__,
        "chain": {"tip": "r_hand", "joints": list(arm.joint_names)},
        "settings": {"lam": LAM, "eps": EPS, "alpha": ALPHA, "repeats": repeats},
        "agreement_with_kdl": checks,
        "single_call_s": {
            k: {"min": v[0], "median": v[1], "ratio_to_kdl_wdls": v[0] / base} for k, v in single.items()
        },
        "batched": batch,
        "goal": {"text": f"every icubkin method <= {GOAL}x KDL wdls per call", "worst_ratio": worst, "met": met},
        "wall_s": time.perf_counter() - t_start,
    }
    if not args.no_write:
        args.results_dir.mkdir(parents=True, exist_ok=True)
        day = _dt.date.today().isoformat()
        path = args.results_dir / f"velocity-{day}{'-quick' if args.quick else ''}.json"
        path.write_text(json.dumps(report, indent=2) + "\n")
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
