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
    from ..viz.viewer import Viewer

    viewer = Viewer(version=args.version, host=args.host, port=args.port)
    url = viewer.url if loopback or args.host not in ("0.0.0.0", "::") else f"http://<this machine>:{viewer.port}"
    print(f"icubkin viewer: {url} (Ctrl+C to stop)", flush=True)
    viewer.serve_forever()
    return 0


def register(subparsers) -> None:
    """Add ``view`` to the ``icubkin`` parser's subparsers."""
    v = add_command(
        subparsers,
        "view",
        "a local web viewer: sliders, draggable IK targets (pip install icubkin[viewer])",
        ["view", "view --version v2.5 --port 8081"],
    )
    v.add_argument("--version", default="2008", choices=VERSIONS, help="model (default 2008)")
    v.add_argument("--port", type=int, default=8080, help="port (default 8080; the next free one if taken)")
    v.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to bind (default 127.0.0.1, this machine only; others print a warning)",
    )
    v.set_defaults(func=_view)
