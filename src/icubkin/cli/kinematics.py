"""``icubkin fk``, ``jacobian``, ``ik`` and ``reach``: one chain of the iCub, from the root (or ``--base``)
to a tip segment, in a base frame of :data:`~icubkin.cli.common.FRAMES`.

Poses are 4x4 in the chain's base frame [m]; Jacobians 6 x n, rows (vx, vy, vz, wx, wy, wz), reference
point at the tip, in the base frame; joint values in radians. ``ik`` and ``reach`` exit with code 1
when the target is not reached (their output says how far it is), 2 on bad input.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from .common import TORSO_MODES, add_command, add_frame, add_json, configuration, finite

EXAMPLES = {
    "fk": ["fk r_hand r_elbow=1.85 --frame webots", "fk r_hand r_elbow=106deg --base torso_yaw --json"],
    "jacobian": ["jacobian l_foot l_knee=-0.5", "jacobian r_hand --q 0,0,0,-0.5,0.4,0,1.2,0,0,0 --json"],
    "ik": [
        "ik r_hand --xyz -0.25 0.15 0.05 --json",
        "ik r_hand --xyz -0.25 0.15 0.05 --rpy 0 90deg 0 --torso free r_elbow=1.0",
    ],
    "reach": [
        "reach r_hand --xyz -0.2845 0.1614 0.0788 --rpy -1.7836 -0.223 3.0217 r_elbow=0.3 --json",
        "reach l_foot --xyz 0 -0.07 -0.5 --method wdls --lam 0.05",
    ],
}


def _chain(args):
    from ..robots.icub import icub

    return icub(frame=args.frame).chain(args.tip, base=args.base)


def _header(chain, args) -> dict:
    return {"base": chain.base_name, "tip": chain.tip_name, "frame": args.frame}


def _fk(args) -> int:
    chain = _chain(args)
    q = configuration(chain, args.joints, args.q)
    T = chain.fk(q)
    if args.json:
        print(json.dumps(_header(chain, args) | {"q": dict(zip(chain.joint_names, q.tolist())), "pose": T.tolist()}))
    else:
        np.set_printoptions(precision=6, suppress=True)
        print(f"T_{chain.base_name}_{chain.tip_name} ({args.frame} frame, metres):\n{T}")
    return 0


def _jacobian(args) -> int:
    chain = _chain(args)
    q = configuration(chain, args.joints, args.q)
    J = chain.jacobian(q)
    if args.json:
        print(json.dumps(_header(chain, args) | {"joints": list(chain.joint_names), "jacobian": J.tolist()}))
    else:
        np.set_printoptions(precision=5, suppress=True, linewidth=160)
        print(
            f"J of {chain.tip_name} in {chain.base_name} (rows vx vy vz wx wy wz; columns "
            f"{', '.join(chain.joint_names)}):"
        )
        print(J)
    return 0


def _start(chain, args) -> np.ndarray:
    """The start q: the values given, the others at zero, all clipped into the limits."""
    return chain.clip(configuration(chain, args.joints, args.q, default=chain.neutral()))


def _goal(chain, q0, args) -> np.ndarray:
    """The target pose (4, 4) from --xyz and --rpy (without --rpy: the tip's orientation at q0)."""
    from .. import spatial

    xyz = finite(args.xyz, "--xyz")
    T = np.array(chain.fk(q0) if args.rpy is None else spatial.from_rpy(*finite(args.rpy, "--rpy")))
    T[:3, 3] = xyz
    return T


def _torso(chain, args):
    """The torso mode and its joint weights ({torso joint: 0} when frozen, None when free)."""
    from ..robots.icub.poses import TorsoMode, torso_weights

    mode = TorsoMode(args.torso)
    return mode, torso_weights(chain, mode)


def _ik(args) -> int:
    chain = _chain(args)
    q0 = _start(chain, args)
    T = _goal(chain, q0, args)
    position_only = args.position_only or args.rpy is None
    mode, weights = _torso(chain, args)
    res = chain.ik(T, q0=q0, task_weights="position" if position_only else None, joint_weights=weights)
    q = np.asarray(res.q)
    reached = chain.fk(q)
    if args.json:
        print(
            json.dumps(
                _header(chain, args)
                | {
                    "target": T.tolist(),
                    "position_only": position_only,
                    "torso": mode.value,
                    "free_torso": mode.value == "free",
                    "success": bool(res.success),
                    "reason": str(res.reason),
                    "pos_error": float(res.pos_error),
                    "rot_error": float(res.rot_error),
                    "iterations": int(res.iterations),
                    "q": dict(zip(chain.joint_names, q.tolist())),
                    "pose": reached.tolist(),
                }
            )
        )
    else:
        verdict = "reached" if res.success else f"NOT reached ({res.reason})"
        print(
            f"{chain.tip_name} -> {np.round(T[:3, 3], 6).tolist()} "
            f"({'position only' if position_only else 'full pose'}, torso {mode.value}): {verdict}"
        )
        print(
            f"  position error {res.pos_error:.3g} m, rotation error {res.rot_error:.3g} rad, "
            f"{res.iterations} iterations"
        )
        for n, v in zip(chain.joint_names, q):
            print(f"  {n:<18} {v: .6f} rad  {np.rad2deg(v): 9.3f} deg")
        print(f"  --q {','.join(f'{v:.6g}' for v in q)}")
    return 0 if res.success else 1


def _finite_or_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def _reach(args) -> int:
    from ..control import ControllerParams, reach

    chain = _chain(args)
    q0 = _start(chain, args)
    T = _goal(chain, q0, args)
    mode, weights = _torso(chain, args)
    joint_weights = None if weights is None else tuple(weights.get(n, 1.0) for n in chain.joint_names)
    params = ControllerParams(
        lam=args.lam,
        tolerance=args.tolerance,
        max_steps=args.max_steps,
        method=args.method,
        joint_weights=joint_weights,
    )
    log = reach(chain, T, q0, params)
    q = log.q[-1]
    final = float(log.pos_error[-1])
    if args.json:
        print(
            json.dumps(
                _header(chain, args)
                | {
                    "target": T.tolist(),
                    "torso": mode.value,
                    "free_torso": mode.value == "free",
                    "lam": args.lam,
                    "tolerance": args.tolerance,
                    "method": args.method,
                    "steps": int(log.steps),
                    "converged": bool(log.converged),
                    "finite": bool(log.finite),
                    "pos_error": _finite_or_none(final),
                    "error": _finite_or_none(log.error[-1]),
                    "q": dict(zip(chain.joint_names, [_finite_or_none(v) for v in q.tolist()])),
                }
            )
        )
    else:
        verdict = "converged" if log.converged else ("diverged (NaN)" if not log.finite else "did not converge")
        print(
            f"{chain.tip_name} -> {np.round(T[:3, 3], 6).tolist()} with the velocity controller "
            f"({args.method}, lambda {args.lam}, torso {mode.value}): {verdict} after {log.steps} steps"
        )
        print(f"  final position error {final:.3g} m, largest pose error component {log.error[-1]:.3g}")
        print(f"  --q {','.join(f'{v:.6g}' for v in q)}")
    return 0 if log.converged else 1


def _chain_options(c: argparse.ArgumentParser, start: bool) -> None:
    what = "start joint values" if start else "joint values"
    c.add_argument("joints", nargs="*", help=f"{what} name=value (radians, or with a deg suffix)")
    c.add_argument("--base", default=None, help="base segment of the chain (default: the root)")
    c.add_argument("--q", default=None, help=f"all {what} of the chain, comma-separated")
    add_frame(c)
    add_json(c)


def register(subparsers) -> None:
    """Add ``fk``, ``jacobian``, ``ik`` and ``reach`` to the ``icubkin`` parser's subparsers."""
    from ..ik.velocity import METHODS  # the velocity IK methods, named once there

    for name, func, text in (("fk", _fk, "pose of a chain's tip"), ("jacobian", _jacobian, "geometric Jacobian")):
        c = add_command(subparsers, name, text, EXAMPLES[name])
        c.add_argument("tip", help="tip segment, e.g. r_hand, l_foot, head, r_eye")
        _chain_options(c, start=False)
        c.set_defaults(func=func)
    for name, func, text in (
        ("ik", _ik, "joint values that put a tip at a position (or pose)"),
        ("reach", _reach, "drive a tip to a pose with the seed's velocity controller"),
    ):
        c = add_command(
            subparsers,
            name,
            text,
            EXAMPLES[name],
            description=text + ". The start q is given like fk's (default: zeros clipped into the "
            "limits); the exit code is 1 when the target is not reached.",
        )
        c.add_argument("tip", help="tip segment, e.g. r_hand, l_foot, head")
        c.add_argument("--xyz", nargs=3, required=True, metavar=("X", "Y", "Z"), help="target position [m]")
        c.add_argument(
            "--rpy",
            nargs=3,
            default=None,
            metavar=("R", "P", "Y"),
            help="target orientation, roll pitch yaw about fixed x, y, z [rad or deg suffix]; "
            + ("without it: position only" if name == "ik" else "without it: the tip's start orientation"),
        )
        if name == "ik":
            c.add_argument("--position-only", action="store_true", help="ignore --rpy's orientation")
        else:
            c.add_argument("--lam", type=float, default=0.1, help="damping lambda (default 0.1)")
            c.add_argument(
                "--tolerance",
                type=float,
                default=1e-3,
                help="stop when every pose error component is below it [m, rad] (default 1e-3)",
            )
            c.add_argument("--max-steps", type=int, default=1000, help="step budget (default 1000)")
            c.add_argument("--method", default="dls", choices=METHODS, help="velocity IK (default dls)")
        c.add_argument(
            "--torso",
            default="frozen",
            choices=TORSO_MODES,
            help="frozen (joint weight 0, the seed's choice; default) or free",
        )
        c.add_argument(
            "--free-torso", dest="torso", action="store_const", const="free", help="the same as --torso free"
        )
        _chain_options(c, start=True)
        c.set_defaults(func=func)
