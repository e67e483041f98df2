"""``icubkin reachability``: a reachability map of a chain's tip on Dask (``pip install 'icubkin[dask]'``).

Writes ``DIR/map.zarr`` (:mod:`icubkin.maps.store`), ``DIR/slices.png`` (slices through the
shoulder) and appends the run's summary to ``DIR/runs.json``; prints one summary line. A LocalCluster
with a worker per core by default; ``--scheduler ADDRESS`` uses a running cluster. Rerunning the
same command on the same DIR resumes from the blocks already written.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ..errors import IcubkinError
from .common import TORSO_MODES, VERSIONS, add_command


def _shoulder_segment(chain) -> str:
    """The segment at the shoulder: the first one whose joint is not the torso's (its frame's origin)."""
    from ..robots.icub.poses import TORSO_JOINTS

    for seg in chain.segments:
        if seg.joint.is_moving and seg.joint.name not in TORSO_JOINTS:
            return seg.name
    return chain.segments[0].name


def _reachability(args) -> int:
    try:
        from ..maps import MapSpec, reachability_map, read_map, slices
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise IcubkinError(f"reachability maps need the dask extra: pip install 'icubkin[dask]' ({exc})") from None
    from .. import fk
    from ..model.compiled import compile
    from ..options import positive
    from ..robots.icub import icub
    from ..robots.icub.poses import TorsoMode, torso_weights

    robot = icub(version=args.version)
    chain = robot.chain(args.tip, base=args.base)
    weights = torso_weights(chain, TorsoMode(args.torso))
    spec = MapSpec(
        tip=args.tip,
        resolution=positive(args.resolution, "--resolution"),
        orientations=args.orientations,
        frozen=tuple(weights or ()),
        max_iter_position=args.max_iter_position,
        max_iter_pose=args.max_iter,
        seed=args.seed,
        block=args.block,
        constraints=args.constraints,
    )
    label = f"icub {args.version}, root frame; torso {args.torso}" + (
        "" if args.constraints == "none" else f"; {args.constraints} constraints"
    )
    try:
        run = reachability_map(
            chain,
            args.out,
            spec,
            label=label,
            attrs={"torso": args.torso, "version": args.version},
            scheduler=args.scheduler,
            workers=args.workers,
        )
    except KeyboardInterrupt:
        print("icubkin: interrupted; the blocks written are kept: rerun the same command to resume", file=sys.stderr)
        return 130
    model = compile(chain)
    shoulder = _shoulder_segment(chain)
    point = fk(model, model.clip(model.neutral()), shoulder)[:3, 3]
    png = slices(read_map(args.out), point, Path(args.out) / "slices.png", title=f"{label}; through {shoulder}")
    print(run.line())
    where = np.round(point, 3).tolist()
    print(f"figures: {png} (slices through {shoulder} at {where} m); view: icubkin view --map {args.out}")
    return 0


def register(subparsers) -> None:
    """Add ``reachability`` to the ``icubkin`` parser's subparsers."""
    r = add_command(
        subparsers,
        "reachability",
        "a reachability map of a tip on Dask: index, manipulability (pip install icubkin[dask])",
        [
            "reachability --tip r_hand --resolution 0.05 --orientations 20 --out rmap",
            "reachability --tip r_hand --torso free --scheduler tcp://host:8786 --out rmap",
            "reachability --tip l_hand --workers 2 --resolution 0.1 --orientations 10 --out lmap",
        ],
    )
    r.add_argument("--tip", required=True, help="the chain's tip segment (r_hand, l_hand, ...)")
    r.add_argument("--base", default=None, help="the chain's base segment (default: the tree's root)")
    r.add_argument("--resolution", type=float, default=0.05, help="voxel edge [m] (default 0.05)")
    r.add_argument("--orientations", type=int, default=50, help="hand orientations per voxel, N (default 50)")
    r.add_argument("--torso", default="frozen", choices=TORSO_MODES, help="frozen (joint weight 0; default) or free")
    r.add_argument(
        "--constraints",
        default="none",
        choices=("none", "ikin"),  # icubkin.maps.block.CONSTRAINTS (not imported: the parser must start fast)
        help="none (joint limits only; default) or ikin (iKin's arm constraints, hard in every solve)",
    )
    r.add_argument("--scheduler", default=None, metavar="ADDRESS", help="a running Dask scheduler (tcp://host:8786)")
    r.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: one per core)")
    r.add_argument("--out", required=True, help="output directory (map.zarr, slices.png, runs.json)")
    r.add_argument("--version", default="2008", choices=VERSIONS, help="model (default 2008)")
    r.add_argument("--max-iter", type=int, default=200, help="IK iterations per full-pose solve (default 200)")
    r.add_argument(
        "--max-iter-position", type=int, default=400, help="IK iterations per position-only solve (default 400)"
    )
    r.add_argument("--seed", type=int, default=0, help="the map's seed (each voxel's IK seed derives from it)")
    r.add_argument("--block", type=int, default=6, help="voxels along a block's edge (default 6)")
    r.set_defaults(func=_reachability)
