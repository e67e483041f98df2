"""The ``icubkin`` commands for model exchange: ``export-urdf`` and ``info FILE.urdf``.

``register(subparsers)`` adds them to the main command line (:mod:`icubkin.cli`): it adds
``export-urdf``, and gives the existing ``info`` command an optional ``FILE`` (a URDF to
describe; without it ``info`` describes the built-in iCub as before). Bad input exits
with code 2 and a one-line message, as the rest of the command line does.

Examples::

    icubkin export-urdf -o icub2008.urdf
    icubkin export-urdf --version v2.5 --frame root -o icub_v2_5.urdf
    icubkin info icub_v2_5.urdf
    icubkin info model.urdf --json
"""

from __future__ import annotations

import argparse
import json
import math

from .errors import IcubkinError

VERSIONS = ("2008", "v1", "v2", "v2.5")

EXAMPLES = """examples:
  icubkin export-urdf -o icub2008.urdf
  icubkin export-urdf --version v2.5 -o icub_v2_5.urdf
  icubkin info icub_v2_5.urdf
"""


def _model(version: str, frame: str, floating_base: bool):
    """The seed's 2008 tree, or iKin's CoupledTree of a version."""
    if version == "2008":
        from .robots.icub import icub

        return icub(frame=frame, floating_base=floating_base)
    from .robots.icub.ikin import build_ikin

    return build_ikin(version, frame=frame, floating_base=floating_base)


def _cmd_export(args) -> int:
    from pathlib import Path

    from .io.urdf import save_urdf

    model = _model(args.version, args.frame, args.floating_base)
    name = args.name or ("iCub" if args.version == "2008" else f"iCub_{args.version}")
    out = Path(args.output)
    try:
        text = save_urdf(model, out, name=name, geometry=not args.no_geometry)
    except OSError as exc:
        raise IcubkinError(f"cannot write {out}: {exc.strerror or exc}") from None
    tree = getattr(model, "tree", model)
    print(f"wrote {out}: {len(tree.segment_names)} links, {tree.nq} moving joints, {len(text)} bytes "
          f"({'seed 2008 tables' if args.version == '2008' else 'iKin ' + args.version}, {args.frame} frame)")
    return 0


def _limits(j) -> tuple[float | None, float | None, str]:
    from .model.joint import JointType

    unit = "m" if j.type == JointType.PRISMATIC else "deg"
    conv = (lambda v: v) if unit == "m" else math.degrees
    lo = None if not math.isfinite(j.lower) else round(conv(j.lower), 6)
    up = None if not math.isfinite(j.upper) else round(conv(j.upper), 6)
    return lo, up, unit


def _chains(tree) -> list[dict]:
    """Root-to-leaf paths, leaves with the same moving joints grouped."""
    groups: dict[tuple[str, ...], list[str]] = {}
    for name in tree.segment_names:
        if tree.children_of(name):
            continue
        joints = []
        n = name
        while n != tree.base_name:
            j = tree.segment(n).joint
            if j.is_moving:
                joints.append(j.name)
            n = tree.parent_of(n)
        groups.setdefault(tuple(reversed(joints)), []).append(name)
    return [{"tips": tips, "joints": list(joints)} for joints, tips in groups.items() if joints]


def _cmd_info_file(args) -> int:
    from .io.urdf import read_urdf

    m = read_urdf(args.file, mimic=False)
    tree = m.tree
    joints = []
    for s in tree.segments:
        j = s.joint
        if not j.is_moving or j.name in ("base_x", "base_y", "base_z", "base_yaw", "base_pitch") or (
                tree.floating_base and j.name == "base_roll"):
            continue
        lo, up, unit = _limits(j)
        joints.append({"joint": j.name, "type": j.type.name.lower(), "lower": lo, "upper": up, "unit": unit,
                       "parent": tree.parent_of(s.name), "child": s.name,
                       **({"mimic": list(m.mimic[j.name])} if j.name in m.mimic else {})})
    chains = _chains(tree)
    if args.json:
        print(json.dumps({"robot": m.name, "root": tree.root, "floating_base": tree.floating_base,
                          "links": len(tree.segment_names) + (0 if tree.floating_base else 1),
                          "joints": joints, "chains": chains}))
        return 0
    fb = f", floating base on {m.world!r}" if tree.floating_base else ""
    print(f"{args.file}: robot {m.name!r}, root link {tree.root!r}{fb}; "
          f"{len(tree.segment_names) + (0 if tree.floating_base else 1)} links, {len(joints)} moving joints"
          + (f" ({len(m.mimic)} mimic)" if m.mimic else ""))
    for r in joints:
        lim = "unlimited" if r["lower"] is None and r["upper"] is None else \
            f"[{r['lower'] if r['lower'] is not None else '-inf':>9}, {r['upper'] if r['upper'] is not None else 'inf':>9}] {r['unit']}"
        mim = f"  mimics {r['mimic'][0]} x{r['mimic'][1]:g} {r['mimic'][2]:+g}" if "mimic" in r else ""
        print(f"  {r['joint']:<28} {r['type']:<9} {lim:<28} {r['parent']} -> {r['child']}{mim}")
    print(f"chains (root to end links, {len(chains)}):")
    for c in chains:
        tips = ", ".join(c["tips"][:4]) + (f", ... ({len(c['tips'])} links)" if len(c["tips"]) > 4 else "")
        print(f"  {tips}: {len(c['joints'])} joints ({', '.join(c['joints'])})")
    return 0


def register(subparsers) -> None:
    """Add ``export-urdf`` and ``info FILE`` to an argparse ``add_subparsers()`` object."""
    e = subparsers.add_parser("export-urdf", help="write an iCub model as URDF",
                              epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter)
    e.add_argument("--version", default="2008", choices=VERSIONS,
                   help="2008: the seed's tables (default); v1, v2, v2.5: iKin's tables")
    e.add_argument("--frame", default="root", choices=["root", "seed", "webots"])
    e.add_argument("--floating-base", action="store_true", help="add a world link and a floating joint")
    e.add_argument("--no-geometry", action="store_true", help="links without visual, collision or inertial")
    e.add_argument("--name", default=None, help="the <robot name> (default iCub or iCub_<version>)")
    e.add_argument("-o", "--output", required=True, help="the URDF file to write")
    e.set_defaults(func=_cmd_export)

    existing = subparsers.choices.get("info")
    if existing is None:
        i = subparsers.add_parser("info", help="joints, limits and chains of a URDF file")
        i.add_argument("file", help="a URDF file")
        i.add_argument("--json", action="store_true")
        i.set_defaults(func=_cmd_info_file)
        return
    # extend the built-in `info`: with FILE it describes that URDF, without it the iCub as before
    builtin = existing.get_default("func")
    existing.add_argument("file", nargs="?", default=None, help="a URDF file to describe instead of the iCub")
    if not any("--json" in a.option_strings for a in existing._actions):
        existing.add_argument("--json", action="store_true")

    def info(args):
        return _cmd_info_file(args) if args.file else builtin(args)

    existing.set_defaults(func=info)
