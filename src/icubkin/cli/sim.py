"""``icubkin sim circle``: the seed's circle simulated in MuJoCo (``pip install icubkin[sim]``).

IK per point, position servos, dynamics; writes a log, a plot, a PNG frame and a GIF into ``--out``.
MuJoCo is imported by this command only (not by parsing it, nor by ``export mjcf``).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from ..errors import IcubkinError
from .common import add_command, add_frame, add_json, out_dir

EXAMPLES = [
    "sim circle --out out/circle",
    "sim gaze --out out/gaze",
    "sim circle --out out/webots --model printed --frame webots",
    "sim circle --out out/sag --no-gravity-compensation --no-render",
]


def _models() -> tuple[str, ...]:
    """``dh`` (the seed's tables, icubkin.icub) and the seed's Webots model variants (Appendix B)."""
    from ..robots.icub.webots import VARIANTS

    return ("dh", *(v for v in VARIANTS if v != "dh"))


def _no_rendering(sim) -> IcubkinError:
    pk = sim.DEBIAN_GL_PACKAGES
    return sim.RenderingUnavailable(
        f"no OpenGL backend renders offscreen (MUJOCO_GL={os.environ.get('MUJOCO_GL', 'unset')}): on Debian install "
        f"{' '.join(pk['egl'])} (EGL) or {' '.join(pk['osmesa'])} (OSMesa), or set MUJOCO_GL, or pass --no-render"
    )


def _circle(args) -> int:
    from .. import sim
    from ..robots.icub.webots import webots_tree

    if args.points < 3:
        raise IcubkinError(f"--points must be at least 3, got {args.points}")
    if not (0 < args.radius < 0.3):
        raise IcubkinError(f"--radius must be in (0, 0.3) m, got {args.radius}")
    if not args.no_render and sim.gl_backend() == "disable":  # fail before the run, not after it
        raise _no_rendering(sim)
    out = out_dir(args.out)
    tree = None if args.model == "dh" else webots_tree(args.model, args.frame)
    poses = sim.default_circle(args.frame, args.tip, args.radius, args.points)
    gravity = not args.no_gravity
    run = sim.simulate_circle(
        poses,
        frame=args.frame,
        tip=args.tip,
        tree=tree,
        model=args.model,
        gravity=gravity,
        gravity_compensation=gravity and not args.no_gravity_compensation,
        move_time=args.move,
        hold_time=args.hold,
    )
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
            sim.render_pose(run.sim, None, files["frame"], camera="close", markers=marks)
            files["animation"] = out / "circle.gif"
            sim.render_log(
                run.sim,
                run.log,
                files["animation"],
                camera="close",
                markers=marks[: len(run.targets)],
                trace=args.tip,
                fps=args.fps,
            )
        summary = run.summary() | {"files": {k: str(v) for k, v in files.items()}}
        (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    except OSError as exc:
        raise IcubkinError(f"cannot write into {out}: {exc.strerror or exc}") from None
    s = run.summary()
    print(
        f"{args.tip} circle, {s['points']} points, model {args.model}, {args.frame} frame, gravity "
        f"{'compensated' if run.gravity_compensation else ('on' if gravity else 'off')}: simulated hand vs "
        f"kinematic model max {s['settle_error_max_m'] * 1e3:.3f} mm, centre offset "
        f"{s['centre_offset_m'] * 1e3:.3f} mm; files in {out}/ ({', '.join(Path(f).name for f in files.values())}, "
        "summary.json)"
    )
    return 0


def _gaze(args) -> int:
    from .. import sim
    from ..sim import gaze_sim
    from ..sim.render import save_gif

    if args.duration <= 0 or args.hold < 0.5:
        raise IcubkinError(f"--duration must be positive and --hold at least 0.5 s, got {args.duration}, {args.hold}")
    if sim.gl_backend() == "disable":  # the eyes' images are the point of the run
        raise _no_rendering(sim)
    out = out_dir(args.out)
    run = gaze_sim.run_gaze(duration=args.duration, hold=args.hold)
    s = run.summary()
    try:
        gaze_sim.save_log(run, out / "gaze_log.npz")
        gaze_sim.plot_gaze(run, s).savefig(out / "gaze_plot.png", dpi=110)
        save_gif(run.frames, out / "gaze.gif", fps=20.0)
        s["files"] = {
            k: str(out / f) for k, f in (("log", "gaze_log.npz"), ("plot", "gaze_plot.png"), ("eyes", "gaze.gif"))
        }
        (out / "summary.json").write_text(json.dumps(s, indent=2) + "\n")
    except OSError as exc:
        raise IcubkinError(f"cannot write into {out}: {exc.strerror or exc}") from None
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        L, R = s["eyes"]["left"], s["eyes"]["right"]
        print(
            f"gaze: the ball {'stayed in both views' if s['goals']['ball_in_view'] else 'LEFT a view'}; while it moved "
            f"{L['median_offset_px']:.1f} / {R['median_offset_px']:.1f} px from the centre (median, left / right), "
            f"still {L['final_offset_px']:.1f} / {R['final_offset_px']:.1f} px; images vs gaze.project within "
            f"{max(L['max_seen_vs_projected_px'], R['max_seen_vs_projected_px']):.1f} px; "
            + ("all goals met" if s["passed"] else "MISSED: " + ", ".join(k for k, v in s["goals"].items() if not v))
            + f"; files in {out}/"
        )
    return 0 if s["passed"] else 1


def register(subparsers) -> None:
    """Add ``sim`` (and its ``circle``) to the ``icubkin`` parser's subparsers."""
    s = add_command(subparsers, "sim", "simulate the iCub in MuJoCo (pip install icubkin[sim])", EXAMPLES)
    ssub = s.add_subparsers(dest="sim_command", required=True)
    c = add_command(
        ssub, "circle", "the seed's circle: IK per point, servos, dynamics; plots, log, animation", EXAMPLES
    )
    c.add_argument("--out", required=True, help="output folder")
    add_frame(c)
    c.add_argument("--tip", default="r_hand", choices=["r_hand", "l_hand"])
    c.add_argument(
        "--model",
        default="dh",
        choices=_models(),
        help="the simulated robot: the DH model, or the seed's Webots model (a variant)",
    )
    c.add_argument("--points", type=int, default=24)
    c.add_argument("--radius", type=float, default=0.05, help="[m]")
    c.add_argument("--move", type=float, default=0.4, help="ramp time per point [s]")
    c.add_argument("--hold", type=float, default=0.6, help="hold time per point [s]")
    c.add_argument("--no-gravity", action="store_true")
    c.add_argument("--no-gravity-compensation", action="store_true")
    c.add_argument("--no-render", action="store_true", help="skip the PNG frame and the GIF (no OpenGL needed)")
    c.add_argument("--fps", type=float, default=12.0, help="animation frames per second")
    c.set_defaults(func=_circle)
    g = add_command(
        ssub,
        "gaze",
        "cameras in the eyes: iKinGazeCtrl tracks a ball, each eye's image measured (needs OpenGL)",
        EXAMPLES,
    )
    g.add_argument("--out", required=True, help="output folder")
    g.add_argument("--duration", type=float, default=8.0, help="how long the ball moves [s]")
    g.add_argument("--hold", type=float, default=1.5, help="then how long it stays still [s]")
    add_json(g)
    g.set_defaults(func=_gaze)
