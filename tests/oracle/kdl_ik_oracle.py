#!/usr/bin/env python3
"""The Orocos KDL oracle for icubkin's inverse kinematics: KDL's own answers.

Runs under Debian's Python (``/usr/bin/python3`` with ``python3-pykdl`` and
its numpy 1.24), never under icubkin's virtual environment, and imports
nothing from icubkin. The KDL chains are built from a plain description of
icubkin's segments sent in the request, one ``KDL.Segment`` per segment:

- a revolute joint is ``KDL.Joint(name, origin, axis, KDL.Joint.RotAxis)``, a
  prismatic one ``KDL.Joint(name, origin, axis, KDL.Joint.TransAxis)``, a
  fixed one ``KDL.Joint(name, KDL.Joint.Fixed)``;
- KDL's ``Segment`` stores ``f_tip`` relative to ``joint.pose(0)`` and a KDL
  joint's own offset cancels out of the segment's pose, whereas icubkin's pose
  is ``motion(q + offset) @ f_tip``; so the offset is folded into the frame:
  ``f_tip_kdl = joint.pose(offset) * joint.pose(0)^-1 * f_tip``, the motion by
  ``offset`` (for ``RotAxis`` the rotation about the axis through ``origin``:
  KDL's ``Joint::pose`` of a ``RotAxis`` is ``Frame(Rot(axis, q), origin)``,
  and the segment's ``pose(0)^-1`` turns it into the rotation about that line).

Usage::

    /usr/bin/python3 kdl_ik_oracle.py REQUEST.json OUT.npz

REQUEST.json::

    {"chains": {NAME: [{"name": str, "type": "revolute"|"prismatic"|"fixed",
                        "joint": str, "axis": [3], "origin": [3], "offset": float,
                        "f_tip": [[4] x 4]}, ...]},
     "cases": [CASE, ...]}

Every CASE has a unique ``"name"``, a ``"kind"`` and array files (``.npy``,
float64). Kinds and what they write to OUT.npz (keys ``NAME|field``):

- ``"fk"``: ``chain``, ``q`` (N, n) -> ``pose`` (N, 4, 4) from
  ``ChainFkSolverPos_recursive`` and ``jac`` (N, 6, n) from ``ChainJntToJacSolver``.
- ``"diff"``: ``T1``, ``T2`` (N, 4, 4) -> ``twist`` (N, 6) = ``KDL.diff(F1, F2)``.
- ``"wdls"``: ``chain``, ``q`` (N, n), ``twist`` (N, 6), ``wq`` (N, n, n),
  ``wx`` (N, 6, 6), ``lam`` (N,), optional ``eps`` (float, KDL's default
  1e-5) -> ``qdot`` (N, n), ``rc`` (N,), ``sigma_min``, ``lambda_scaled``,
  ``nr_zero_sigmas`` (N,) (``ChainIkSolverVel_wdls`` with ``setWeightJS``,
  ``setWeightTS``, ``setLambda``).
- ``"pinv"``: ``chain``, ``q``, ``twist``, optional ``eps`` -> ``qdot``, ``rc``
  (``ChainIkSolverVel_pinv``).
- ``"pinv_nso"``: ``chain``, ``q``, ``twist``, ``opt_pos`` (N, n), ``weights``
  (N, n), ``alpha`` (float), optional ``eps`` -> ``qdot``, ``rc``
  (``ChainIkSolverVel_pinv_nso`` with ``setOptPos``, ``setWeights``, ``setAlpha``).
- ``"nr"`` / ``"nr_jl"``: ``chain``, ``targets`` (N, 4, 4), ``q0`` (N, n),
  ``maxiter``, ``eps``, ``vel`` (a velocity CASE without arrays: ``{"solver":
  "pinv"|"wdls", "eps", "lam", "wq" (n x n list), "wx" (6 x 6 list)}``), and for
  ``nr_jl`` ``lower``, ``upper`` (n lists) -> ``q`` (N, n), ``rc`` (N,)
  (``ChainIkSolverPos_NR`` / ``ChainIkSolverPos_NR_JL`` over
  ``ChainFkSolverPos_recursive``).
- ``"lma"``: ``chain``, ``targets``, ``q0``, ``L`` (6 list or null for KDL's
  default constructor), ``eps``, ``maxiter``, ``eps_joints`` -> ``q``, ``rc``
  (``ChainIkSolverPos_LMA``).

Only KDL types and Python floats go into KDL, except the weight matrices and
``L``, which PyKDL takes as numpy arrays (fine under numpy 1.24).

The second half of this file is the *client*, imported by the tests in the
virtual environment (PyKDL is imported by ``main`` only): it describes
icubkin chains (:func:`chain_description`), builds every case of
``tests/test_ik_velocity.py`` and ``tests/test_ik_kdl.py``
(:func:`build_cases`, deterministic seeds; this part imports icubkin), runs
this file under ``/usr/bin/python3`` (or ``$ICUBKIN_KDL_PYTHON``) and caches
the answers for the process (:func:`session`), so the oracle runs once per
test session for both test files.
"""

from __future__ import annotations

import json
import sys

import numpy as np

KDL = None  # PyKDL, imported by main() only: the client half below runs without it


def vector(v) -> KDL.Vector:
    return KDL.Vector(float(v[0]), float(v[1]), float(v[2]))


def frame(m) -> KDL.Frame:
    m = [[float(x) for x in row] for row in m]
    R = KDL.Rotation(m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2])
    return KDL.Frame(R, KDL.Vector(m[0][3], m[1][3], m[2][3]))


def frame_rows(f: KDL.Frame) -> list:
    return [[f.M[i, 0], f.M[i, 1], f.M[i, 2], f.p[i]] for i in range(3)] + [[0.0, 0.0, 0.0, 1.0]]


def jnt(values) -> KDL.JntArray:
    a = KDL.JntArray(len(values))
    for k, v in enumerate(values):
        a[k] = float(v)
    return a


def twist(t) -> KDL.Twist:
    return KDL.Twist(vector(t[:3]), vector(t[3:6]))


def build_chain(segments) -> KDL.Chain:
    chain = KDL.Chain()
    for s in segments:
        if s["type"] == "fixed":
            joint = KDL.Joint(s["joint"] or (s["name"] + "_fixed"), KDL.Joint.Fixed)
            f_tip = frame(s["f_tip"])
        else:
            kind = KDL.Joint.RotAxis if s["type"] == "revolute" else KDL.Joint.TransAxis
            joint = KDL.Joint(s["joint"], vector(s["origin"]), vector(s["axis"]), kind)
            # the motion by ``offset`` about (along) the joint's line: pose(offset) * pose(0)^-1
            f_tip = joint.pose(float(s["offset"])) * joint.pose(0.0).Inverse() * frame(s["f_tip"])
        chain.addSegment(KDL.Segment(s["name"], joint, f_tip))
    return chain


def load(case, key):
    return np.load(case[key])


def vel_solver(chain, spec):
    eps = float(spec.get("eps", 1e-5))
    kind = spec["solver"]
    if kind == "pinv":
        return KDL.ChainIkSolverVel_pinv(chain, eps, 150)
    if kind == "wdls":
        s = KDL.ChainIkSolverVel_wdls(chain, eps, 150)
        if spec.get("wq") is not None:
            s.setWeightJS(np.array(spec["wq"], dtype=np.float64))
        if spec.get("wx") is not None:
            s.setWeightTS(np.array(spec["wx"], dtype=np.float64))
        s.setLambda(float(spec.get("lam", 0.0)))
        return s
    raise ValueError(f"unknown velocity solver {kind!r}")


def run_case(case, chains, out):
    name, kind = case["name"], case["kind"]
    if kind == "diff":
        T1, T2 = load(case, "T1"), load(case, "T2")
        out[f"{name}|twist"] = np.array(
            [[KDL.diff(frame(a), frame(b))[k] for k in range(6)] for a, b in zip(T1.tolist(), T2.tolist())]
        )
        return
    chain = chains[case["chain"]]
    n = chain.getNrOfJoints()
    if kind == "fk":
        fk = KDL.ChainFkSolverPos_recursive(chain)
        js = KDL.ChainJntToJacSolver(chain)
        poses, jacs = [], []
        for q in load(case, "q").tolist():
            f = KDL.Frame()
            if fk.JntToCart(jnt(q), f) != 0:
                raise RuntimeError("ChainFkSolverPos_recursive failed")
            J = KDL.Jacobian(n)
            if js.JntToJac(jnt(q), J) != 0:
                raise RuntimeError("ChainJntToJacSolver failed")
            poses.append(frame_rows(f))
            jacs.append([[J[r, c] for c in range(n)] for r in range(6)])
        out[f"{name}|pose"] = np.array(poses)
        out[f"{name}|jac"] = np.array(jacs).reshape(-1, 6, n)
        return
    if kind in ("wdls", "pinv", "pinv_nso"):
        Q, V = load(case, "q"), load(case, "twist")
        eps = float(case.get("eps", 1e-5))
        N = Q.shape[0]
        qdot = np.zeros((N, n))
        rc = np.zeros(N, dtype=np.int64)
        extra = {k: np.zeros(N) for k in ("sigma_min", "lambda_scaled", "nr_zero_sigmas")}
        if kind == "wdls":
            WQ, WX, LAM = load(case, "wq"), load(case, "wx"), load(case, "lam")
            solver = KDL.ChainIkSolverVel_wdls(chain, eps, 150)
        elif kind == "pinv":
            solver = KDL.ChainIkSolverVel_pinv(chain, eps, 150)
        else:
            OPT, W = load(case, "opt_pos"), load(case, "weights")
            solver = KDL.ChainIkSolverVel_pinv_nso(chain, eps, 150, float(case["alpha"]))
        for i in range(N):
            if kind == "wdls":
                rc_q = solver.setWeightJS(np.ascontiguousarray(WQ[i]))
                rc_x = solver.setWeightTS(np.ascontiguousarray(WX[i]))
                if rc_q != 0 or rc_x != 0:
                    raise RuntimeError("setWeightJS/setWeightTS failed")
                solver.setLambda(float(LAM[i]))
            elif kind == "pinv_nso":
                if solver.setOptPos(jnt(OPT[i].tolist())) != 0 or solver.setWeights(jnt(W[i].tolist())) != 0:
                    raise RuntimeError("setOptPos/setWeights failed")
            out_q = KDL.JntArray(n)
            rc[i] = solver.CartToJnt(jnt(Q[i].tolist()), twist(V[i].tolist()), out_q)
            qdot[i] = [out_q[k] for k in range(n)]
            if kind == "wdls":
                extra["sigma_min"][i] = solver.getSigmaMin()
                extra["lambda_scaled"][i] = solver.getLambdaScaled()
                extra["nr_zero_sigmas"][i] = solver.getNrZeroSigmas()
        out[f"{name}|qdot"] = qdot
        out[f"{name}|rc"] = rc
        if kind == "wdls":
            for k, v in extra.items():
                out[f"{name}|{k}"] = v
        return
    if kind in ("nr", "nr_jl", "lma"):
        targets, Q0 = load(case, "targets"), load(case, "q0")
        fk = KDL.ChainFkSolverPos_recursive(chain)
        keep = [fk]
        if kind == "lma":
            if case.get("L") is None:
                solver = KDL.ChainIkSolverPos_LMA(
                    chain, float(case["eps"]), int(case["maxiter"]), float(case["eps_joints"])
                )
            else:
                L = np.array(case["L"], dtype=np.float64).reshape(6, 1)
                solver = KDL.ChainIkSolverPos_LMA(
                    chain, L, float(case["eps"]), int(case["maxiter"]), float(case["eps_joints"])
                )
        else:
            vs = vel_solver(chain, case["vel"])
            keep.append(vs)
            if kind == "nr":
                solver = KDL.ChainIkSolverPos_NR(chain, fk, vs, int(case["maxiter"]), float(case["eps"]))
            else:
                solver = KDL.ChainIkSolverPos_NR_JL(
                    chain, jnt(case["lower"]), jnt(case["upper"]), fk, vs, int(case["maxiter"]), float(case["eps"])
                )
        N = targets.shape[0]
        qs = np.zeros((N, n))
        rc = np.zeros(N, dtype=np.int64)
        for i in range(N):
            q_out = KDL.JntArray(n)
            rc[i] = solver.CartToJnt(jnt(Q0[i].tolist()), frame(targets[i].tolist()), q_out)
            qs[i] = [q_out[k] for k in range(n)]
        out[f"{name}|q"] = qs
        out[f"{name}|rc"] = rc
        del keep
        return
    raise ValueError(f"unknown case kind {kind!r}")


def main(argv) -> int:
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    global KDL
    import PyKDL

    KDL = PyKDL
    with open(argv[1]) as fh:
        request = json.load(fh)
    chains = {name: build_chain(segs) for name, segs in request["chains"].items()}
    out: dict = {}
    for case in request["cases"]:
        run_case(case, chains, out)
    np.savez(argv[2], **out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))


# --- the client half: used from icubkin's tests (the virtual environment), never imports PyKDL ------------
SYSTEM_PYTHON = "/usr/bin/python3"  # Debian's, with python3-pykdl; override with ICUBKIN_KDL_PYTHON


def oracle_python() -> str:
    import os

    return os.environ.get("ICUBKIN_KDL_PYTHON") or SYSTEM_PYTHON


def chain_description(chain) -> list:
    """An icubkin Chain as the JSON list of segments this oracle builds from (duck-typed; no icubkin import)."""
    out = []
    for s in chain.segments:
        j = s.joint
        kind = {0: "fixed", 1: "revolute", 2: "prismatic"}[int(j.type)]
        out.append(
            {
                "name": s.name,
                "type": kind,
                "joint": j.name,
                "axis": list(map(float, j.axis)),
                "origin": list(map(float, j.origin)),
                "offset": float(j.offset),
                "f_tip": np.asarray(s.f_tip, dtype=np.float64).tolist(),
            }
        )
    return out


def pykdl_problem(python: str | None = None):
    """None when ``python -c 'import PyKDL'`` works, else why not."""
    import os
    import subprocess

    python = python or oracle_python()

    if not os.path.exists(python):
        return f"{python} does not exist"
    try:
        r = subprocess.run([python, "-c", "import PyKDL"], capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"{python} -c 'import PyKDL' could not run: {exc}"
    if r.returncode != 0:
        return f"{python} -c 'import PyKDL' failed: {r.stderr.strip().splitlines()[-1:]}"
    return None


def call(request: dict, workdir, python: str | None = None, timeout: float = 600.0) -> dict:
    """Run this file as the oracle on ``request`` (arrays in it are written to ``workdir`` as .npy)."""
    import os
    import subprocess
    from pathlib import Path

    python = python or oracle_python()

    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    counter = [0]

    def files(obj):
        if isinstance(obj, np.ndarray):
            counter[0] += 1
            path = workdir / f"a{counter[0]:05d}.npy"
            np.save(path, np.ascontiguousarray(obj, dtype=np.float64))
            return str(path)
        if isinstance(obj, dict):
            return {k: files(v) for k, v in obj.items()}
        if isinstance(obj, list):
            return [files(v) for v in obj]
        return obj

    req = dict(request)
    req["cases"] = [{k: (files(v) if isinstance(v, np.ndarray) else v) for k, v in c.items()} for c in request["cases"]]
    req_path, out_path = workdir / "request.json", workdir / "out.npz"
    req_path.write_text(json.dumps(req))
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}  # keep the venv out
    proc = subprocess.run(
        [python, os.path.abspath(__file__), str(req_path), str(out_path)],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=str(workdir),
        env=env,
    )
    if proc.returncode != 0:
        raise RuntimeError(f"the KDL IK oracle failed (rc {proc.returncode}):\n{proc.stderr[-4000:]}")
    with np.load(out_path) as npz:
        return {k: npz[k] for k in npz.files}


# --- the cases of tests/test_ik_velocity.py and tests/test_ik_kdl.py, run once per test session ----------
ARM_WQ_TORSO_FROZEN = (0, 0, 0, 1, 1, 1, 1, 1, 1, 1)
LAMBDAS = (0.0, 0.1, 0.2, 0.3)
SINGULAR_SPECS = {  # name -> (joint weight diagonal for the 10-joint arm, task weight diagonal)
    "task_position_only": ((1,) * 10, (1, 1, 1, 0, 0, 0)),
    "joints_all_zero": ((0,) * 10, (1,) * 6),
    "joints_two_free": ((0, 0, 0, 1, 1, 0, 0, 0, 0, 0), (1,) * 6),
    "joints_five_free": ((0, 0, 0, 1, 1, 1, 1, 1, 0, 0), (1,) * 6),
    "task_all_zero": ((1,) * 10, (0,) * 6),
}
SINGULAR_LAMBDAS = (0.0, 1e-3, 0.1)


def _spd(rng, n, scale=1.0):
    A = rng.normal(size=(n, n))
    return scale * (A @ A.T / n + 0.1 * np.eye(n))


def build_cases():
    """(chains, cases): icubkin chains by name and every oracle case (arrays inline), deterministic.

    Imports icubkin (this half runs in the virtual environment).
    """
    import icubkin

    robot = icubkin.icub()
    chains = {"arm": robot.chain("r_hand"), "arm7": robot.chain("r_hand", base="torso_yaw")}
    cases = []
    rng = np.random.default_rng(20240611)

    # forward kinematics and KDL's diff: the oracle's chain is ours
    for name, ch in chains.items():
        Q = np.vstack([np.zeros(ch.nq), ch.lower, ch.upper, ch.sample_q(100, seed=11)])
        cases.append({"name": f"fk_{name}", "kind": "fk", "chain": name, "q": Q})
    T1 = chains["arm"].fk(chains["arm"].sample_q(300, seed=12))
    ang = np.concatenate(
        [10.0 ** rng.uniform(-12, -1, 100), np.pi - 10.0 ** rng.uniform(-12, -1, 100), rng.uniform(0, np.pi, 100)]
    )
    ax = rng.normal(size=(300, 3))
    R = icubkin.spatial.from_axis_angle(ax / np.linalg.norm(ax, axis=1, keepdims=True) * ang[:, None])
    T2 = T1 @ R
    T2[:, :3, 3] += rng.normal(scale=0.1, size=(300, 3))
    cases.append({"name": "diff", "kind": "diff", "T1": T1, "T2": T2})

    # ChainIkSolverVel_wdls on random cases
    for name, ch in chains.items():
        n, N = ch.nq, 400
        Q = ch.sample_q(N, seed=13 if name == "arm" else 14)
        V = rng.normal(size=(N, 6))
        WQ, WX = np.zeros((N, n, n)), np.zeros((N, 6, 6))
        lam = np.array([LAMBDAS[i % 4] for i in range(N)], dtype=np.float64)
        kind = []
        for i in range(N):
            d = rng.uniform(0.1, 3.0, n)
            wx = np.diag(rng.uniform(0.1, 3.0, 6)) if i % 2 else np.eye(6)
            if i < 16:  # the seed's singular start: q = 0, torso frozen (arm), every lambda
                Q[i] = 0.0
                d = np.array(ARM_WQ_TORSO_FROZEN, float) if name == "arm" else np.ones(n)
                wx = np.eye(6)
                kind.append("q0_torso_frozen")
            elif i % 5 == 0:  # damping active: every weighted singular value below eps
                d = d * 1e-6
                kind.append("damped")
            elif i % 5 == 1 and name == "arm":
                d[:3] = 0.0
                kind.append("torso_frozen")
            elif i % 5 == 2:
                WQ[i], WX[i] = _spd(rng, n), _spd(rng, 6)
                kind.append("full_matrices")
                continue
            else:
                kind.append("positive")
            WQ[i], WX[i] = np.diag(d), wx
        cases.append(
            {
                "name": f"wdls_{name}",
                "kind": "wdls",
                "chain": name,
                "q": Q,
                "twist": V,
                "wq": WQ,
                "wx": WX,
                "lam": lam,
                "labels": kind,
            }
        )

    # where KDL's wdls divides 0 by 0: rank-deficient weighted Jacobians
    ch = chains["arm"]
    Q = ch.sample_q(8, seed=15)
    V = rng.normal(size=(8, 6))
    for spec, (dq, dx) in SINGULAR_SPECS.items():
        for lam in SINGULAR_LAMBDAS:
            cases.append(
                {
                    "name": f"singular_{spec}_{lam}",
                    "kind": "wdls",
                    "chain": "arm",
                    "q": Q,
                    "twist": V,
                    "wq": np.repeat(np.diag(np.array(dq, float))[None], 8, 0),
                    "wx": np.repeat(np.diag(np.array(dx, float))[None], 8, 0),
                    "lam": np.full(8, lam),
                }
            )

    # ChainIkSolverVel_pinv and _pinv_nso (eps = KDL's 1e-5, and 0.05 to exercise the truncation)
    for name, ch in chains.items():
        n, N = ch.nq, 200
        Q = ch.sample_q(N, seed=16 if name == "arm" else 17)
        V = rng.normal(size=(N, 6))
        opt = ch.sample_q(N, seed=18)
        w = rng.uniform(0.0, 2.0, (N, n))
        w[::4, : n // 2] = 0.0
        for eps in (1e-5, 0.05):
            cases.append({"name": f"pinv_{name}_{eps}", "kind": "pinv", "chain": name, "q": Q, "twist": V, "eps": eps})
            for alpha in (0.25, 1.0):
                cases.append(
                    {
                        "name": f"nso_{name}_{eps}_{alpha}",
                        "kind": "pinv_nso",
                        "chain": name,
                        "q": Q,
                        "twist": V,
                        "opt_pos": opt,
                        "weights": w,
                        "alpha": alpha,
                        "eps": eps,
                    }
                )

    # position solvers: targets = FK of random q within the limits, q0 = zeros clipped into the limits
    pinv = {"solver": "pinv", "eps": 1e-5}
    for name, ch in chains.items():
        n, N = ch.nq, 200
        Qt = ch.sample_q(N, seed=19 if name == "arm" else 20)
        T = ch.fk(Qt)
        Q0 = np.repeat(np.clip(np.zeros(n), ch.lower, ch.upper)[None], N, 0)
        lims = {"lower": ch.lower.tolist(), "upper": ch.upper.tolist()}
        cases.append(
            {
                "name": f"nr_jl_{name}",
                "kind": "nr_jl",
                "chain": name,
                "targets": T,
                "q0": Q0,
                "maxiter": 100,
                "eps": 1e-6,
                "vel": pinv,
                **lims,
            }
        )
        cases.append(
            {
                "name": f"lma_{name}",
                "kind": "lma",
                "chain": name,
                "targets": T,
                "q0": Q0,
                "L": None,
                "eps": 1e-5,
                "maxiter": 500,
                "eps_joints": 1e-15,
            }
        )
        cases.append(
            {
                "name": f"lma_L_{name}",
                "kind": "lma",
                "chain": name,
                "targets": T[:50],
                "q0": Q0[:50],
                "L": [1, 1, 1, 0.1, 0.1, 0.1],
                "eps": 1e-5,
                "maxiter": 500,
                "eps_joints": 1e-15,
            }
        )
        # NR (no limits) from near the answer: well conditioned
        Qn = Qt[:50] + rng.uniform(-0.3, 0.3, (50, n))
        cases.append(
            {
                "name": f"nr_near_{name}",
                "kind": "nr",
                "chain": name,
                "targets": T[:50],
                "q0": Qn,
                "maxiter": 100,
                "eps": 1e-6,
                "vel": pinv,
            }
        )
        # NR from the clipped zeros: first steps of hundreds of radians (sigma_min ~ 1e-3)
        for m in (1, 2, 100):
            cases.append(
                {
                    "name": f"nr_far_{name}_{m}",
                    "kind": "nr",
                    "chain": name,
                    "targets": T[:50],
                    "q0": Q0[:50],
                    "maxiter": m,
                    "eps": 1e-6,
                    "vel": pinv,
                }
            )

    # the seed's experiment: NR_JL + wdls, torso frozen, q0 = 0, targets the torso cannot help with
    ch = chains["arm"]
    Qt = ch.sample_q(40, seed=21)
    Qt[:, :3] = 0.0
    T = ch.fk(Qt)
    lims = {"lower": ch.lower.tolist(), "upper": ch.upper.tolist()}
    for lam in (0.0, 0.2):
        vel = {
            "solver": "wdls",
            "eps": 1e-5,
            "lam": lam,
            "wq": np.diag(np.array(ARM_WQ_TORSO_FROZEN, float)).tolist(),
            "wx": np.eye(6).tolist(),
        }
        cases.append(
            {
                "name": f"seed_nr_jl_{lam}",
                "kind": "nr_jl",
                "chain": "arm",
                "targets": T,
                "q0": np.zeros((40, 10)),
                "maxiter": 100,
                "eps": 1e-6,
                "vel": vel,
                **lims,
            }
        )
    # NR_JL + wdls with lambda = 0 and the orientation weighted out: KDL's steps are NaN
    vel = {
        "solver": "wdls",
        "eps": 1e-5,
        "lam": 0.0,
        "wq": np.eye(10).tolist(),
        "wx": np.diag([1.0, 1, 1, 0, 0, 0]).tolist(),
    }
    cases.append(
        {
            "name": "nan_nr_jl",
            "kind": "nr_jl",
            "chain": "arm",
            "targets": T[:10],
            "q0": np.zeros((10, 10)),
            "maxiter": 100,
            "eps": 1e-6,
            "vel": vel,
            **lims,
        }
    )
    return chains, cases


_SESSION: dict = {}


def session(workdir_factory) -> tuple:
    """(chains, cases by name, oracle output), computed on the first call of the process and cached.

    ``workdir_factory()`` gives a fresh directory (pytest's ``tmp_path_factory.mktemp``).
    """
    if "result" not in _SESSION:
        chains, cases = build_cases()
        request = {
            "chains": {k: chain_description(c) for k, c in chains.items()},
            "cases": [{k: v for k, v in c.items() if k != "labels"} for c in cases],
        }
        out = call(request, workdir_factory())
        _SESSION["result"] = (chains, {c["name"]: c for c in cases}, out)
    return _SESSION["result"]
