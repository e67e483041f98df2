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
  icubkin info
  icubkin export-urdf --version v2.5 -o icub.urdf
  icubkin info icub.urdf
  icubkin export-mjcf --frame root -o icub.xml
  icubkin sim circle --out sim_circle
"""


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
    p = argparse.ArgumentParser(prog="icubkin", description="Kinematics of the iCub humanoid (metres, radians).",
                                epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="the seed's Figures 6.1 and 6.2 reproduced, and an FK/Jacobian example")
    d.set_defaults(func=_cmd_demo)
    r = sub.add_parser("reproduce", help="rerun the seed's chapter 6 and write DIR/index.html and DIR/report.md")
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
    i = sub.add_parser("info", help="joints, limits and segments of the iCub model")
    i.add_argument("--frame", default="root", choices=["root", "seed", "webots"])
    i.add_argument("--json", action="store_true")
    i.set_defaults(func=_cmd_info)
    from .cli_model import register as register_model

    register_model(sub)
    from .cli_sim import register as register_sim

    register_sim(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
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
