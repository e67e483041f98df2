"""The ``icubkin`` parser and dispatch: each command group registers its subcommands.

Groups: :mod:`.kinematics` (fk, jacobian, ik, reach), :mod:`.exchange` (info, export and its
aliases export-urdf, export-mjcf), :mod:`.report` (demo, reproduce, bench), :mod:`.sim` (sim circle),
:mod:`.view` (view), :mod:`.reachability` (reachability), :mod:`.warmup` (warmup). Exit codes: 0 done,
1 a target not reached (ik, reach), 2 bad input (one line on standard error).
"""

from __future__ import annotations

import argparse
import sys

from ..errors import IcubkinError
from . import balance, campaign, control, exchange, kinematics, reachability, report, sim, view, walk, warmup
from .common import RAW, Parser, error_line

EXAMPLES = """examples:
  icubkin demo
  icubkin reproduce --out report
  icubkin fk r_hand r_elbow=1.85 --frame webots
  icubkin fk r_hand r_elbow=106deg --base torso_yaw --json
  icubkin jacobian l_foot l_knee=-0.5
  icubkin ik r_hand --xyz -0.25 0.15 0.05 --json
  icubkin ik r_hand --xyz -0.25 0.15 0.05 --rpy 0 90deg 0 --torso free r_elbow=1.0
  icubkin reach r_hand --xyz -0.2845 0.1614 0.0788 --rpy -1.7836 -0.223 3.0217 r_elbow=0.3 --json
  icubkin view --port 8080
  icubkin bench --quick --ik
  icubkin info
  icubkin export urdf --version v2.5 -o icub.urdf
  icubkin info icub.urdf
  icubkin export mjcf --frame root -o icub.xml
  icubkin sim circle --out sim_circle
  icubkin balance --out balance
  icubkin walk --steps 10 --out walk
  icubkin control p2p --controller all --out p2p
  icubkin reachability --tip r_hand --resolution 0.05 --orientations 20 --out rmap
  icubkin warmup
"""

#: The groups in the order of ``icubkin --help``.
GROUPS = (report, kinematics, view, exchange, sim, balance, walk, campaign, control, reachability, warmup)


def build_parser() -> argparse.ArgumentParser:
    p = Parser(
        prog="icubkin",
        description="Kinematics of the iCub humanoid (metres, radians).",
        epilog=EXAMPLES,
        formatter_class=RAW,
    )
    sub = p.add_subparsers(dest="command", required=True)
    for group in GROUPS:
        group.register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run one ``icubkin`` command (``argv`` without the program name; default ``sys.argv[1:]``)."""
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
        print(f"icubkin: error: {error_line(exc)}", file=sys.stderr)
        return 2
