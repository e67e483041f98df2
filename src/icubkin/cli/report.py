"""The project's results: ``icubkin demo``, ``icubkin reproduce`` and ``icubkin bench``.

``demo`` prints the seed's Figures 6.1 and 6.2 and an FK/Jacobian example; ``reproduce`` reruns
the seed's chapter 6 into an HTML and Markdown report; ``bench`` runs the benchmark scripts of a
source checkout (they are not installed with the package).
"""

from __future__ import annotations

import json
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np

from ..errors import IcubkinError
from .common import add_command


def _demo(args) -> int:
    from ..report.seed_figures import figure_6_1, figure_6_2, format_comparison
    from ..robots.icub import icub
    from ..robots.icub.poses import reaching_q

    print("icubkin: the seed's Figures 6.1 and 6.2 reproduced (Webots frame, metres)\n")
    for c in figure_6_1() + figure_6_2():
        print(format_comparison(c), "\n")
    arm = icub().chain("r_hand")
    q = reaching_q(arm, "r_hand")  # the seed's reach of section 6.3
    np.set_printoptions(precision=4, suppress=True, linewidth=120)
    print("FK and Jacobian of the torso + right arm chain in the iCub root frame (x backward, y right, z up)")
    moved = {n: round(float(v), 3) for n, v in zip(arm.joint_names, q) if v}
    print(f"  q [rad]: {moved}")
    J, T = arm.jacobian(q, with_pose=True)
    print("  T_root_r_hand =\n" + "\n".join("    " + line for line in str(T).splitlines()))
    print(
        "  J (rows vx vy vz wx wy wz; reference point r_hand; root frame) =\n"
        + "\n".join("    " + line for line in str(J).splitlines())
    )
    s = np.linalg.svd(J[:, 3:], compute_uv=False)
    print(f"  singular values of the arm's 7 columns: {np.round(s, 4).tolist()}")
    return 0


def _reproduce(args) -> int:
    from ..report.reproduce import reproduce

    page = reproduce(args.out, quick=args.quick, progress=True)
    print(page)
    return 0


def _is_checkout(folder: Path) -> bool:
    return (folder / "bench" / "bench_kinematics.py").is_file() and (folder / "src" / "icubkin").is_dir()


def _source_of_install() -> Path | None:
    """The source folder of an editable (``pip install -e``) install, from its ``direct_url.json`` (PEP 610)."""
    try:
        text = metadata.distribution("icubkin").read_text("direct_url.json")
    except metadata.PackageNotFoundError:
        return None
    try:
        url = urlparse(json.loads(text or "{}").get("url", ""))
    except (ValueError, AttributeError):
        return None
    return Path(unquote(url.path)) if url.scheme == "file" else None


def bench_dir() -> Path | None:
    """The ``bench/`` folder of an icubkin source checkout: the working folder's (or a parent's), else an
    editable install's; None when there is none (an installed wheel has no benchmarks)."""
    cwd = Path.cwd()
    for folder in (cwd, *cwd.parents, _source_of_install()):
        if folder is not None and _is_checkout(folder):
            return folder / "bench"
    return None


def _bench(args) -> int:
    where = bench_dir()
    if where is None:
        raise IcubkinError(
            "the bench scripts are not installed with the package; they are in the source "
            "repository's bench/ folder (clone it, pip install -e '.[bench]', then icubkin bench)"
        )
    script = where / ("bench_ik.py" if args.ik else "bench_kinematics.py")
    flags = (["--quick"] if args.quick else []) + (["--no-write"] if args.no_write else [])
    cmd = [sys.executable, str(script), *flags]
    print(f"icubkin: running {' '.join(cmd)}", flush=True)
    return subprocess.call(cmd, cwd=str(where.parent))


def register(subparsers) -> None:
    """Add ``demo``, ``reproduce`` and ``bench`` to the ``icubkin`` parser's subparsers."""
    d = add_command(
        subparsers, "demo", "the seed's Figures 6.1 and 6.2 reproduced, and an FK/Jacobian example", ["demo"]
    )
    d.set_defaults(func=_demo)
    r = add_command(
        subparsers,
        "reproduce",
        "rerun the seed's chapter 6 and write DIR/index.html and DIR/report.md",
        ["reproduce --out report", "reproduce --quick --out /tmp/r"],
    )
    r.add_argument("--out", default="report", help="output directory (default: report)")
    r.add_argument("--quick", action="store_true", help="small runs (seconds), for tests and a first look")
    r.set_defaults(func=_reproduce)
    b = add_command(
        subparsers,
        "bench",
        "run the benchmarks (bench/ of the source tree)",
        ["bench --quick", "bench --ik --quick --no-write"],
    )
    b.add_argument("--quick", action="store_true", help="a small smoke run")
    b.add_argument("--ik", action="store_true", help="the IK benchmark (bench_ik.py) instead of FK/Jacobians")
    b.add_argument("--no-write", action="store_true", help="print only; write no results files")
    b.set_defaults(func=_bench)
