"""The simulation commands of the ``icubkin`` command line (``register`` adds them to its parser).

    icubkin export-mjcf [--frame root|seed|webots] [--floating-base] [--webots VARIANT] -o FILE
    icubkin sim circle --out DIR [--frame ...] [--tip r_hand] [--model dh|printed|corrected|...]

Bad input exits with code 2 and a one-line message (as every icubkin command);
MuJoCo (``pip install icubkin[sim]``) is imported only by ``sim``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .errors import IcubkinError

FRAMES = ["root", "seed", "webots"]
MODELS = ["dh", "printed", "corrected", "corrected_axes"]

EXAMPLES = """examples:
  icubkin export-mjcf -o icub.xml
  icubkin export-mjcf --frame webots --floating-base -o icub_free.xml
  icubkin export-mjcf --webots printed -o icub_webots_appendix_b.xml
  icubkin sim circle --out out/circle
  icubkin sim circle --out out/webots --model printed --frame webots
  icubkin sim circle --out out/sag --no-gravity-compensation --no-render
"""


def _tree(frame: str, floating_base: bool, model: str):
    from .robots.icub import icub
    from .robots.icub.webots import webots_tree

    if model == "dh":
        return icub(frame=frame, floating_base=floating_base)
    if floating_base:
        raise IcubkinError("--floating-base is for the DH model only (the seed's Webots model has a fixed base)")
    return webots_tree(model, frame)


def _cmd_export(args) -> int:
    from .io import mjcf

    model = args.webots or "dh"
    tree = _tree(args.frame, args.floating_base, model)
    note = "" if model == "dh" else f"The seed's Webots model from Appendix B, variant {model!r}."
    xml = mjcf.to_mjcf(tree, mjcf.icub_style(tree, args.frame), name="icub" if model == "dh" else f"icub_webots_{model}",
                       comment=note)
    try:
        path = mjcf.write_mjcf(xml, args.output)
    except OSError as exc:
        raise IcubkinError(f"cannot write {args.output}: {exc.strerror or exc}") from None
    print(f"wrote {path} ({tree.nq} joints, {len(mjcf.body_segments(tree))} bodies, base frame {args.frame!r}"
          f"{', floating base' if args.floating_base else ''}{'' if model == 'dh' else ', Webots model ' + model})")
    return 0


def _cmd_sim_circle(args) -> int:
    from . import sim
    from .sim.render import render_log, render_pose

    if args.points < 3:
        raise IcubkinError(f"--points must be at least 3, got {args.points}")
    if not (0 < args.radius < 0.3):
        raise IcubkinError(f"--radius must be in (0, 0.3) m, got {args.radius}")
    if not args.no_render and sim.gl_backend() == "disable":  # fail before the run, not after it
        from .sim._backend import rendering_error

        raise rendering_error("or pass --no-render")
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise IcubkinError(f"cannot create {out}: {exc.strerror or exc}") from None
    tree = None if args.model == "dh" else _tree(args.frame, False, args.model)
    poses = sim.default_circle(args.frame, args.tip, args.radius, args.points)
    gravity = not args.no_gravity
    run = sim.simulate_circle(poses, frame=args.frame, tip=args.tip, tree=tree, model=args.model, gravity=gravity,
                              gravity_compensation=gravity and not args.no_gravity_compensation,
                              move_time=args.move, hold_time=args.hold)
    files = {}
    try:
        files["log"] = run.log.save(out / "circle_log.npz")
        fig = sim.plot_circle(run)
        fig.savefig(out / "circle_plot.png", dpi=120)
        files["plot"] = out / "circle_plot.png"
        if not args.no_render:
            marks = [(p, (0.9, 0.1, 0.1, 1.0), 0.006) for p in run.targets]
            marks += [(p, (0.1, 0.35, 0.9, 1.0), 0.005) for p in run.simulated]
            files["frame"] = out / "circle_frame.png"
            render_pose(run.sim, None, files["frame"], camera="close", markers=marks)
            files["animation"] = out / "circle.gif"
            render_log(run.sim, run.log, files["animation"], camera="close", markers=marks[: len(run.targets)],
                       trace=args.tip, fps=args.fps)
        summary = run.summary() | {"files": {k: str(v) for k, v in files.items()}}
        (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    except OSError as exc:
        raise IcubkinError(f"cannot write into {out}: {exc.strerror or exc}") from None
    s = run.summary()
    print(f"{args.tip} circle, {s['points']} points, model {args.model}, {args.frame} frame, gravity "
          f"{'compensated' if run.gravity_compensation else ('on' if gravity else 'off')}: simulated hand vs "
          f"kinematic model max {s['settle_error_max_m'] * 1e3:.3f} mm, centre offset "
          f"{s['centre_offset_m'] * 1e3:.3f} mm; files in {out}/ ({', '.join(Path(f).name for f in files.values())}, "
          "summary.json)")
    return 0


def register(subparsers) -> None:
    """Add ``export-mjcf`` and ``sim`` to the ``icubkin`` parser's subparsers."""
    fmt = argparse.RawDescriptionHelpFormatter
    e = subparsers.add_parser("export-mjcf", help="the iCub as a MuJoCo MJCF file", epilog=EXAMPLES,
                              formatter_class=fmt)
    e.add_argument("--frame", default="root", choices=FRAMES, help="base frame (the MuJoCo world frame)")
    e.add_argument("--floating-base", action="store_true", help="a free joint between the world and the root")
    e.add_argument("--webots", default=None, choices=MODELS[1:], metavar="VARIANT",
                   help="export the seed's Webots model (Appendix B) instead: " + ", ".join(MODELS[1:]))
    e.add_argument("-o", "--output", required=True, help="the .xml file to write")
    e.set_defaults(func=_cmd_export)

    s = subparsers.add_parser("sim", help="simulate the iCub in MuJoCo (pip install icubkin[sim])", epilog=EXAMPLES,
                              formatter_class=fmt)
    ssub = s.add_subparsers(dest="sim_command", required=True)
    c = ssub.add_parser("circle", help="the seed's circle: IK per point, servos, dynamics; plots, log, animation",
                        epilog=EXAMPLES, formatter_class=fmt)
    c.add_argument("--out", required=True, help="output folder")
    c.add_argument("--frame", default="root", choices=FRAMES)
    c.add_argument("--tip", default="r_hand", choices=["r_hand", "l_hand"])
    c.add_argument("--model", default="dh", choices=MODELS,
                   help="the simulated robot: the DH model, or the seed's Webots model (a variant)")
    c.add_argument("--points", type=int, default=24)
    c.add_argument("--radius", type=float, default=0.05, help="[m]")
    c.add_argument("--move", type=float, default=0.4, help="ramp time per point [s]")
    c.add_argument("--hold", type=float, default=0.6, help="hold time per point [s]")
    c.add_argument("--no-gravity", action="store_true")
    c.add_argument("--no-gravity-compensation", action="store_true")
    c.add_argument("--no-render", action="store_true", help="skip the PNG frame and the GIF (no OpenGL needed)")
    c.add_argument("--fps", type=float, default=12.0, help="animation frames per second")
    c.set_defaults(func=_cmd_sim_circle)
