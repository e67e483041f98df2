"""``icubkin walk``: the official iCub walking a LIPM/DCM plan in MuJoCo (issue 13).

Needs ``pip install icubkin[sim,official,wholebody]``. Writes ``summary.json`` (the measured numbers
and the goals), ``walk_log.npz``, ``walk.png`` and ``walk.gif`` (from the following camera) into
``--out``; exits 1 when a goal is missed (a fall, a step not completed, less than 0.1 m/s on a
straight walk, the measured ZMP within 10 mm of the support polygon's edge, a foot slipping more
than 5 mm in one stance, a median control step over 2 ms, or more than 2 minutes wall time).
"""

from __future__ import annotations

import json
import time
from dataclasses import replace

from ..options import count, non_negative, positive
from .common import add_command, add_json, out_dir, write_outputs

EXAMPLES = [
    "walk --out out/walk",
    "walk --steps 10 --out out/walk --json",
    "walk --steps 8 --turn 90 --step-length 0 --out out/turn --no-render",
    "walk --steps 10 --step-duration 0.8 --step-length 0.12 --out out/fast",
    "walk --steps 2 --out out/walk2 --no-render --no-feedback",
]


def _walk(args) -> int:
    from .. import sim
    from ..sim import walk, walk_report

    if not args.no_render and sim.gl_backend() == "disable":  # fail before the run, not after it
        raise sim.rendering_error()
    out = out_dir(args.out)
    settings = replace(
        walk.WalkSettings(),
        steps=count(args.steps, "--steps", minimum=1),
        step_length=float(args.step_length),
        turn_deg=float(args.turn),
        step_duration=positive(args.step_duration, "--step-duration"),
    )
    non_negative(abs(settings.step_length), "--step-length")
    if args.no_feedback:
        settings = settings.without_feedback()
    official = walk.walk_sim(settings)
    t0 = time.perf_counter()
    run = walk.run_walk(settings, keep_qpos=not args.no_render, sim=official)
    s = walk_report.summary(run, wall_s=time.perf_counter() - t0)

    def plot():
        walk_report.plot_walk(run, s).savefig(out / "walk.png", dpi=110)
        return out / "walk.png"

    makers = {"log": lambda: walk_report.save_log(run, out / "walk_log.npz"), "plot": plot}
    if not args.no_render:
        makers["animation"] = lambda: walk_report.render_walk(official, run, out / "walk.gif")
    write_outputs(out, s, makers)
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        failed = [k for k, g in s["goals"].items() if not g["passed"]]
        m = s["min_zmp_margin_m"]
        print(
            f"walk ({settings.steps} steps of {settings.step_length:g} m, {settings.step_duration:g} s"
            + (f", turning {settings.turn_deg:g} deg" if settings.turn_deg else "")
            + f"): {'fell' if s['fell'] else 'walked'} {s['steps_completed']}/{s['steps_planned']} steps, "
            f"{s['distance_m']:.3f} m at {(s['mean_speed_m_s'] or 0.0):.3f} m/s, turned {s['turned_deg']:.1f} deg; "
            f"ZMP margin min {(m if m is not None else float('nan')) * 1e3:.1f} mm, "
            f"slip max {s['max_foot_slip_m'] * 1e3:.2f} mm, CoM RMS {s['com_tracking_rms_m'] * 1e3:.1f} mm, "
            f"control step median {s['control_step_ms']['median']:.2f} ms (max {s['control_step_ms']['max']:.1f}), "
            f"{s['wall_s']:.1f} s wall; "
            + ("all goals met" if not failed else "MISSED: " + ", ".join(failed))
            + f"; files in {out}/"
        )
    return 0 if s["passed"] else 1


def register(subparsers) -> None:
    """Add ``walk`` to the ``icubkin`` parser's subparsers."""
    p = add_command(
        subparsers,
        "walk",
        "the official iCub walking a LIPM/DCM plan in MuJoCo (pip install icubkin[sim,official])",
        EXAMPLES,
    )
    p.add_argument("--steps", type=int, default=10, help="number of steps (the last one closes the feet)")
    p.add_argument("--step-length", type=float, default=0.1, help="forward distance between footprints [m]")
    p.add_argument("--turn", type=float, default=0.0, help="heading change of the whole walk [deg]")
    p.add_argument("--step-duration", type=float, default=0.9, help="one step, double support + swing [s]")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--no-render", action="store_true", help="skip the GIF (no OpenGL needed)")
    p.add_argument("--no-feedback", action="store_true", help="switch the stabilizer off (open loop on the CoM)")
    add_json(p)
    p.set_defaults(func=_walk)
