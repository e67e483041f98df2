"""``icubkin view``: a local web viewer of the iCub (sliders, draggable IK targets; ``pip install icubkin[viewer]``)."""

from __future__ import annotations

import ipaddress
import sys

from .common import VERSIONS, add_command


def _is_loopback(host: str) -> bool:
    try:
        return host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:  # a host name: it may resolve to anything
        return False


def _view(args) -> int:
    loopback = _is_loopback(args.host)
    if not loopback:
        print(
            f"icubkin: warning: binding {args.host}: anyone who can reach this machine on port {args.port} "
            "can see and move the viewer (no authentication)",
            file=sys.stderr,
        )
    from ..errors import IcubkinError

    if args.replay is not None and args.model is None:
        args.model = _log_model(args.replay)
    if args.model is not None:
        if args.gaze:
            raise IcubkinError("--gaze works on the DH models with eyes (--version v1, v2 or v2.5), not with --model")
        return _view_official(args, loopback)
    if args.whole_body:
        raise IcubkinError("--whole-body needs --model (an icub-models robot, e.g. iCubGazeboV2_5)")
    if args.gaze and args.version == "2008":
        raise IcubkinError(
            "--gaze needs a model with iKin's eye chains: --version v1, v2 or v2.5 (the 2008 model has none)"
        )
    from ..viz.viewer import Viewer

    viewer = Viewer(version=args.version, host=args.host, port=args.port)
    if args.gaze:
        from ..viz.gaze_ball import GazeBall

        try:
            GazeBall(viewer)
        except BaseException:
            viewer.close()
            raise
    if args.map is not None:
        try:
            points = show_map(viewer, args.map, args.version).points
        except BaseException:
            viewer.close()  # no server left running behind the error
            raise
        print(f"icubkin viewer: map {args.map}: {len(points)} position-reachable voxels, coloured by index", flush=True)
    url = viewer.url if loopback or args.host not in ("0.0.0.0", "::") else f"http://<this machine>:{viewer.port}"
    print(f"icubkin viewer: {url} (Ctrl+C to stop)", flush=True)
    viewer.serve_forever()
    return 0


def _check_model(name: str) -> str:
    """``name`` if ``icub-models`` ships it; else an :class:`IcubkinError` naming every valid name (exit 2)."""
    from ..errors import IcubkinError
    from ..robots.icub.official import official_names

    names = official_names()  # IcubkinError with the pip hint when icub-models is missing
    if name not in names:
        raise IcubkinError(f"unknown icub-models robot {name!r}; the models are: {', '.join(names)}")
    return name


def _log_model(path) -> str:
    """The model a walk log was walked with (its ``model`` entry; older logs: the default model)."""
    from ..robots.icub.official import DEFAULT_MODEL
    from ..viz.walk_replay import load_walk_log

    log = load_walk_log(path)
    return str(log["model"]) if "model" in log else DEFAULT_MODEL


def _view_official(args, loopback: bool) -> int:
    """``view --model NAME``: the official model's meshes, CoM, its ground projection and the support polygon."""
    name = _check_model(args.model)
    if args.map is not None:
        from ..errors import IcubkinError

        raise IcubkinError("--map draws on the DH model's frame; it cannot be combined with --model")
    from ..viz.official_scene import OfficialViewer

    viewer = OfficialViewer(name, host=args.host, port=args.port, whole_body=args.whole_body, replay=args.replay)
    missing = len(viewer.scene.missing)
    if missing:
        print(f"icubkin: warning: {missing} meshes could not be read; those links are drawn as frames", file=sys.stderr)
    url = viewer.url if loopback or args.host not in ("0.0.0.0", "::") else f"http://<this machine>:{viewer.port}"
    print(f"icubkin viewer: {name}, {len(viewer.scene.meshes)} meshes: {url} (Ctrl+C to stop)", flush=True)
    viewer.serve_forever()
    return 0


def show_map(viewer, directory, version: str | None = None):
    """Draw the reachability map in ``directory`` (``icubkin reachability --out``) in ``viewer``; returns its handle.

    Each voxel whose position is reachable is a point coloured by its index, from 0 % (dark red) to
    the map's highest index (dark green). The map's coordinates are in its chain's base frame; a map
    whose base is not the viewer's root frame is refused (the base moves with the torso, so there is
    no one placement).
    ``version``: the viewer's model version, to warn when the map was made with another.
    """
    from ..errors import IcubkinError
    from ..maps import index_colors, map_points, read_map

    ds = read_map(directory)
    made = ds.attrs.get("version")
    if version is not None and made is not None and made != version:
        print(f"icubkin: warning: the map is of model version {made}, the viewer shows {version}", file=sys.stderr)
    base = ds.attrs.get("base")
    root = viewer.robot.base_name if hasattr(viewer.robot, "base_name") else "root"
    if base != root:
        raise IcubkinError(f"the map is in frame {base!r}, the viewer shows {root!r} (make the map without --base)")
    points, index = map_points(ds)
    res = float(ds.attrs.get("resolution_m", 0.05))
    top = float(index.max()) if len(index) and index.max() > 0 else 100.0
    return viewer.show_points("reachability", points, index_colors(index, top), point_size=0.6 * res)


def register(subparsers) -> None:
    """Add ``view`` to the ``icubkin`` parser's subparsers."""
    v = add_command(
        subparsers,
        "view",
        "a local web viewer: sliders, draggable IK targets (pip install icubkin[viewer])",
        [
            "view",
            "view --version v2.5 --port 8081",
            "view --map rmap",
            "view --model iCubGazeboV2_5",
            "view --model iCubGazeboV2_5 --whole-body",
            "view --version v2 --gaze",
            "view --replay out/walk",
        ],
    )
    v.add_argument("--version", default="2008", choices=VERSIONS, help="model (default 2008)")
    v.add_argument("--port", type=int, default=8080, help="port (default 8080; the next free one if taken)")
    v.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to bind (default 127.0.0.1, this machine only; others print a warning)",
    )
    v.add_argument(
        "--model",
        default=None,
        metavar="NAME",
        help="show an official icub-models robot (e.g. iCubGazeboV2_5) with its meshes, CoM and support polygon",
    )
    v.add_argument("--map", default=None, metavar="DIR", help="overlay a map (icubkin reachability --out DIR)")
    v.add_argument(
        "--whole-body",
        action="store_true",
        help="with --model: drag the hands, feet and CoM with the whole-body IK (the feet stay, the CoM inside)",
    )
    v.add_argument(
        "--replay",
        default=None,
        metavar="DIR",
        help="play a walk log back (icubkin walk --out DIR) on its model, with the footprints and the ZMP",
    )
    v.add_argument("--gaze", action="store_true", help="a draggable ball the iCub looks at (with --version v1/v2/v2.5)")
    v.set_defaults(func=_view)
