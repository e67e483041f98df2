"""The ``icubkin`` command line.

Joint values are given by name (``r_elbow=1.85``, ``r_elbow=106deg``) or as
one comma-separated vector (``--q 0,0,0.3,...``), radians unless suffixed
``deg``. Bad input exits with code 2 and a one-line message.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from .errors import IcubkinError

EXAMPLES = """examples:
  icubkin demo
  icubkin reproduce --out report
  icubkin fk r_hand r_elbow=1.85 --frame webots
  icubkin fk r_hand r_elbow=106deg --base torso_yaw --json
  icubkin jacobian l_foot l_knee=-0.5
  icubkin ik r_hand --xyz -0.25 0.15 0.05 --json
  icubkin ik r_hand --xyz -0.25 0.15 0.05 --rpy 0 90deg 0 --free-torso r_elbow=1.0
  icubkin reach r_hand --xyz -0.2845 0.1614 0.0788 --rpy -1.7836 -0.223 3.0217 r_elbow=0.3 --json
  icubkin view --port 8080
  icubkin bench --quick --ik
  icubkin info
  icubkin export-urdf --version v2.5 -o icub.urdf
  icubkin info icub.urdf
  icubkin export-mjcf --frame root -o icub.xml
  icubkin sim circle --out sim_circle
"""


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (exit code 2), as the rest of the command line."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _value(text: str) -> float:
    t = text.strip().lower()
    if t.endswith("deg"):
        return float(np.deg2rad(float(t[:-3])))
    return float(t)


def _configuration(chain, assignments: list[str], vector: str | None) -> np.ndarray:
    if vector is not None:
        values = [_value(v) for v in vector.split(",") if v.strip()]
        if len(values) != chain.nq:
            raise IcubkinError(f"--q has {len(values)} values; the chain has {chain.nq} joints: {', '.join(chain.joint_names)}")
        return np.array(values)
    named = {}
    for a in assignments:
        if "=" not in a:
            raise IcubkinError(f"joint values are name=value, got {a!r}")
        name, v = a.split("=", 1)
        named[name.strip()] = _value(v)
    return chain.q_from_dict(named)


def _cmd_demo(args) -> int:
    from .report.seed_figures import figure_6_1, figure_6_2, format_comparison
    from .robots.icub import icub

    print("icubkin: the seed's Figures 6.1 and 6.2 reproduced (Webots frame, metres)\n")
    for c in figure_6_1() + figure_6_2():
        print(format_comparison(c), "\n")
    robot = icub()
    arm = robot.chain("r_hand")
    q = arm.q_from_dict({"r_shoulder_pitch": -0.5, "r_shoulder_roll": 0.4, "r_elbow": 1.2})
    np.set_printoptions(precision=4, suppress=True, linewidth=120)
    print("FK and Jacobian of the torso + right arm chain in the iCub root frame (x backward, y right, z up)")
    print(f"  q [rad]: {dict((n, round(float(v), 3)) for n, v in zip(arm.joint_names, q) if v)}")
    J, T = arm.jacobian(q, with_pose=True)
    print("  T_root_r_hand =\n" + "\n".join("    " + line for line in str(T).splitlines()))
    print("  J (rows vx vy vz wx wy wz; reference point r_hand; root frame) =\n"
          + "\n".join("    " + line for line in str(J).splitlines()))
    s = np.linalg.svd(J[:, 3:], compute_uv=False)
    print(f"  singular values of the arm's 7 columns: {np.round(s, 4).tolist()}")
    return 0


def _cmd_reproduce(args) -> int:
    from .report.reproduce import reproduce

    page = reproduce(args.out, quick=args.quick, progress=True)
    print(page)
    return 0


def _chain(args):
    from .robots.icub import icub

    return icub(frame=args.frame).chain(args.tip, base=args.base)


def _cmd_fk(args) -> int:
    chain = _chain(args)
    q = _configuration(chain, args.joints, args.q)
    T = chain.fk(q)
    if args.json:
        print(json.dumps({"base": chain.base_name, "tip": chain.tip_name, "frame": args.frame,
                          "q": dict(zip(chain.joint_names, q.tolist())), "pose": T.tolist()}))
    else:
        np.set_printoptions(precision=6, suppress=True)
        print(f"T_{chain.base_name}_{chain.tip_name} ({args.frame} frame, metres):\n{T}")
    return 0


def _cmd_jacobian(args) -> int:
    chain = _chain(args)
    q = _configuration(chain, args.joints, args.q)
    J = chain.jacobian(q)
    if args.json:
        print(json.dumps({"base": chain.base_name, "tip": chain.tip_name, "frame": args.frame,
                          "joints": list(chain.joint_names), "jacobian": J.tolist()}))
    else:
        np.set_printoptions(precision=5, suppress=True, linewidth=160)
        print(f"J of {chain.tip_name} in {chain.base_name} (rows vx vy vz wx wy wz; columns {', '.join(chain.joint_names)}):")
        print(J)
    return 0


TORSO = ("torso_pitch", "torso_roll", "torso_yaw")


def _finite(values, what: str) -> list[float]:
    out = [_value(v) for v in values]
    if not all(np.isfinite(out)):
        raise IcubkinError(f"{what} has NaN or infinite values: {' '.join(values)}")
    return out


def _goal(chain, q0, args) -> np.ndarray:
    """The target pose from --xyz and --rpy (without --rpy: the tip's orientation at q0)."""
    from . import spatial

    xyz = _finite(args.xyz, "--xyz")
    T = chain.fk(q0) if args.rpy is None else spatial.from_rpy(*_finite(args.rpy, "--rpy"))
    T = np.array(T)
    T[:3, 3] = xyz
    return T


def _start(chain, args) -> np.ndarray:
    q0 = _configuration(chain, args.joints, args.q)
    return np.clip(q0, chain.lower, chain.upper)


def _frozen_weights(chain, free_torso: bool) -> dict | None:
    return None if free_torso else {n: 0.0 for n in chain.joint_names if n in TORSO}


def _cmd_ik(args) -> int:
    chain = _chain(args)
    q0 = _start(chain, args)
    T = _goal(chain, q0, args)
    position_only = args.position_only or args.rpy is None
    res = chain.ik(T, q0=q0, task_weights="position" if position_only else None,
                   joint_weights=_frozen_weights(chain, args.free_torso))
    reached = chain.fk(res.q)
    if args.json:
        print(json.dumps({"base": chain.base_name, "tip": chain.tip_name, "frame": args.frame,
                          "target": T.tolist(), "position_only": position_only, "free_torso": args.free_torso,
                          "success": bool(res.success), "reason": str(res.reason),
                          "pos_error": float(res.pos_error), "rot_error": float(res.rot_error),
                          "iterations": int(res.iterations),
                          "q": dict(zip(chain.joint_names, np.asarray(res.q).tolist())), "pose": reached.tolist()}))
    else:
        verdict = "reached" if res.success else f"NOT reached ({res.reason})"
        print(f"{chain.tip_name} -> {np.round(T[:3, 3], 6).tolist()} ({'position only' if position_only else 'full pose'}, "
              f"torso {'free' if args.free_torso else 'frozen'}): {verdict}")
        print(f"  position error {res.pos_error:.3g} m, rotation error {res.rot_error:.3g} rad, "
              f"{res.iterations} iterations")
        for n, v in zip(chain.joint_names, np.asarray(res.q)):
            print(f"  {n:<18} {v: .6f} rad  {np.rad2deg(v): 9.3f} deg")
        print(f"  --q {','.join(f'{v:.6g}' for v in np.asarray(res.q))}")
    return 0 if res.success else 1


def _cmd_reach(args) -> int:
    from .control import ControllerParams, reach

    chain = _chain(args)
    q0 = _start(chain, args)
    T = _goal(chain, q0, args)
    w = _frozen_weights(chain, args.free_torso)
    params = ControllerParams(lam=args.lam, tolerance=args.tolerance, max_steps=args.max_steps, method=args.method,
                              joint_weights=None if w is None else tuple(0.0 if n in w else 1.0 for n in chain.joint_names))
    log = reach(chain, T, q0, params)
    q = log.q[-1]
    final = float(log.pos_error[-1])
    if args.json:
        print(json.dumps({"base": chain.base_name, "tip": chain.tip_name, "frame": args.frame, "target": T.tolist(),
                          "free_torso": args.free_torso, "lam": args.lam, "tolerance": args.tolerance,
                          "method": args.method, "steps": int(log.steps), "converged": bool(log.converged),
                          "finite": bool(log.finite), "pos_error": final if np.isfinite(final) else None,
                          "error": float(log.error[-1]) if np.isfinite(log.error[-1]) else None,
                          "q": dict(zip(chain.joint_names, [v if np.isfinite(v) else None for v in q.tolist()]))}))
    else:
        verdict = "converged" if log.converged else ("diverged (NaN)" if not log.finite else "did not converge")
        print(f"{chain.tip_name} -> {np.round(T[:3, 3], 6).tolist()} with the velocity controller "
              f"({args.method}, lambda {args.lam}, torso {'free' if args.free_torso else 'frozen'}): {verdict} "
              f"after {log.steps} steps")
        print(f"  final position error {final:.3g} m, largest pose error component {log.error[-1]:.3g}")
        print(f"  --q {','.join(f'{v:.6g}' for v in q)}")
    return 0 if log.converged else 1


def _cmd_view(args) -> int:
    import ipaddress

    try:
        loopback = args.host == "localhost" or ipaddress.ip_address(args.host).is_loopback
    except ValueError:
        loopback = False
    if not loopback:
        print(f"icubkin: warning: binding {args.host}: anyone who can reach this machine on port {args.port} "
              "can see and move the viewer (no authentication)", file=sys.stderr)
    from .viz.viewer import Viewer

    viewer = Viewer(version=args.version, host=args.host, port=args.port)
    url = viewer.url if loopback or args.host not in ("0.0.0.0", "::") else f"http://<this machine>:{viewer.port}"
    print(f"icubkin viewer: {viewer.url if loopback else url} (Ctrl+C to stop)", flush=True)
    viewer.serve_forever()
    return 0


def _bench_dir():
    from pathlib import Path

    here = Path(__file__).resolve().parents[2] / "bench"
    return here if (here / "bench_kinematics.py").is_file() else None


def _cmd_bench(args) -> int:
    import subprocess

    where = _bench_dir()
    if where is None:
        raise IcubkinError("the bench scripts are not installed with the package; they are in the source "
                           "repository's bench/ folder (clone it, pip install -e '.[bench]', then icubkin bench)")
    script = where / ("bench_ik.py" if args.ik else "bench_kinematics.py")
    cmd = [sys.executable, str(script)] + (["--quick"] if args.quick else []) + (["--no-write"] if args.no_write else [])
    print(f"icubkin: running {' '.join(cmd)}", flush=True)
    return subprocess.call(cmd, cwd=str(where.parent))


def _cmd_info(args) -> int:
    from .robots.icub import icub

    robot = icub(frame=args.frame)
    rows = [
        {"joint": n, "lower_deg": round(float(np.rad2deg(lo)), 3), "upper_deg": round(float(np.rad2deg(up)), 3)}
        for n, lo, up in zip(robot.joint_names, robot.lower, robot.upper)
    ]
    if args.json:
        print(json.dumps({"base": robot.base_name, "segments": list(robot.segment_names), "joints": rows}))
        return 0
    print(f"iCub (seed's 2008 tables), {robot.nq} joints, {len(robot.segment_names)} segments, base frame {args.frame!r}")
    for r in rows:
        print(f"  {r['joint']:<18} [{r['lower_deg']:>8.2f}, {r['upper_deg']:>8.2f}] deg  (parent {robot.parent_of(r['joint'])})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="icubkin", description="Kinematics of the iCub humanoid (metres, radians).",
                                epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="the seed's Figures 6.1 and 6.2 reproduced, and an FK/Jacobian example",
                       epilog="example:\n  icubkin demo\n", formatter_class=argparse.RawDescriptionHelpFormatter)
    d.set_defaults(func=_cmd_demo)
    r = sub.add_parser("reproduce", help="rerun the seed's chapter 6 and write DIR/index.html and DIR/report.md",
                       epilog="examples:\n  icubkin reproduce --out report\n  icubkin reproduce --quick --out /tmp/r\n",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    r.add_argument("--out", default="report", help="output directory (default: report)")
    r.add_argument("--quick", action="store_true", help="small runs (seconds), for tests and a first look")
    r.set_defaults(func=_cmd_reproduce)
    for name, func, text in (("fk", _cmd_fk, "pose of a chain's tip"), ("jacobian", _cmd_jacobian, "geometric Jacobian")):
        c = sub.add_parser(name, help=text, epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
        c.add_argument("tip", help="tip segment, e.g. r_hand, l_foot, head, r_eye")
        c.add_argument("joints", nargs="*", help="joint values name=value (radians, or with a deg suffix)")
        c.add_argument("--base", default=None, help="base segment of the chain (default: the root)")
        c.add_argument("--q", default=None, help="all joint values of the chain, comma-separated")
        c.add_argument("--frame", default="root", choices=["root", "seed", "webots"])
        c.add_argument("--json", action="store_true", help="machine-readable output")
        c.set_defaults(func=func)
    for name, func, text in (("ik", _cmd_ik, "joint values that put a tip at a position (or pose)"),
                             ("reach", _cmd_reach, "drive a tip to a pose with the seed's velocity controller")):
        c = sub.add_parser(name, help=text, epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter,
                           description=text + ". The start q is given like fk's (default: zeros clipped into the "
                           "limits); the exit code is 1 when the target is not reached.")
        c.add_argument("tip", help="tip segment, e.g. r_hand, l_foot, head")
        c.add_argument("joints", nargs="*", help="start joint values name=value (radians, or with a deg suffix)")
        c.add_argument("--xyz", nargs=3, required=True, metavar=("X", "Y", "Z"), help="target position [m]")
        c.add_argument("--rpy", nargs=3, default=None, metavar=("R", "P", "Y"),
                       help="target orientation, roll pitch yaw about fixed x, y, z [rad or deg suffix]; "
                       + ("without it: position only" if name == "ik" else "without it: the tip's start orientation"))
        if name == "ik":
            c.add_argument("--position-only", action="store_true", help="ignore --rpy's orientation")
        else:
            c.add_argument("--lam", type=float, default=0.1, help="damping lambda (default 0.1)")
            c.add_argument("--tolerance", type=float, default=1e-3,
                           help="stop when every pose error component is below it [m, rad] (default 1e-3)")
            c.add_argument("--max-steps", type=int, default=1000, help="step budget (default 1000)")
            c.add_argument("--method", default="dls", choices=["dls", "wdls", "pinv"], help="velocity IK (default dls)")
        c.add_argument("--free-torso", action="store_true", help="let the torso move (default: frozen)")
        c.add_argument("--base", default=None, help="base segment of the chain (default: the root)")
        c.add_argument("--q", default=None, help="all start joint values of the chain, comma-separated")
        c.add_argument("--frame", default="root", choices=["root", "seed", "webots"])
        c.add_argument("--json", action="store_true", help="machine-readable output")
        c.set_defaults(func=func)
    v = sub.add_parser("view", help="a local web viewer: sliders, draggable IK targets (pip install icubkin[viewer])",
                       epilog="examples:\n  icubkin view\n  icubkin view --version v2.5 --port 8081\n",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    v.add_argument("--version", default="2008", choices=["2008", "v1", "v2", "v2.5"], help="model (default 2008)")
    v.add_argument("--port", type=int, default=8080, help="port (default 8080; the next free one if taken)")
    v.add_argument("--host", default="127.0.0.1",
                   help="address to bind (default 127.0.0.1, this machine only; others print a warning)")
    v.set_defaults(func=_cmd_view)
    b = sub.add_parser("bench", help="run the benchmarks (bench/ of the source tree)",
                       epilog="examples:\n  icubkin bench --quick\n  icubkin bench --ik --quick --no-write\n",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    b.add_argument("--quick", action="store_true", help="a small smoke run")
    b.add_argument("--ik", action="store_true", help="the IK benchmark (bench_ik.py) instead of FK/Jacobians")
    b.add_argument("--no-write", action="store_true", help="print only; write no results files")
    b.set_defaults(func=_cmd_bench)
    i = sub.add_parser("info", help="joints, limits and segments of the iCub model",
                       epilog="examples:\n  icubkin info\n  icubkin info --json\n  icubkin info icub.urdf\n",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    i.add_argument("--frame", default="root", choices=["root", "seed", "webots"])
    i.add_argument("--json", action="store_true")
    i.set_defaults(func=_cmd_info)
    from .cli_model import register as register_model

    register_model(sub)
    from .cli_sim import register as register_sim

    register_sim(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # joint values after the options (argparse leaves them over): `ik r_hand --xyz 0 0 0 r_elbow=1`
        if hasattr(args, "joints") and all("=" in e and not e.startswith("-") for e in extra):
            args.joints = list(args.joints) + extra
        else:
            parser.error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        return args.func(args)
    except BrokenPipeError:  # output piped into head and the like
        return 0
    except (IcubkinError, ValueError, KeyError) as exc:
        msg = str(exc) if not isinstance(exc, KeyError) or isinstance(exc, IcubkinError) else f"unknown name {exc}"
        print(f"icubkin: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
