"""``icubkin walk``: a humanoid walking a LIPM/DCM plan in MuJoCo (:mod:`icubkin.experiments.walk`).

Needs ``pip install icubkin[sim,official,wholebody]`` (TALOS: ``example-robot-data``). Writes
``summary.json`` (the measured numbers and the goals), ``walk_log.npz``, ``walk.png`` and
``walk.gif`` (from the following camera) into ``--out``; exits 1 when a goal is missed (a fall, a
step not completed, the measured ZMP within 10 mm of the support polygon's edge, a foot slipping
more than 5 mm in one stance, or for the iCub less than 0.1 m/s on a straight walk of 10 steps or more).
"""

from __future__ import annotations

from ..errors import IcubkinError
from ..experiments.walk import SENSING
from ..options import count, non_negative, positive
from ..walking.controller import ESTIMATORS
from .common import add_command, add_disturbances, add_json, add_robot, disturbances, run_experiment

EXAMPLES = [
    "walk --out out/walk",
    "walk --steps 10 --out out/walk --json",
    "walk --steps 8 --turn 90 --step-length 0 --out out/turn --no-render",
    "walk --steps 10 --step-duration 0.8 --step-length 0.12 --out out/fast",
    "walk --steps 2 --out out/walk2 --no-render --no-feedback",
    "walk --robot talos --steps 4 --out out/talos --json",
    "walk --steps 10 --estimator odometry --sensing robot --out out/sensed --no-render",
    "walk --steps 6 --push 3.0:150:0.05:90 --out out/push --no-render",
    "walk --steps 12 --command 0:0.1:0:0 --command 4:0.15:0:0 --command 8:0.1:0:10 --out out/cmd --no-render",
    "walk --steps 10 --floor 'plate:x=0.5,height=0.005' --friction 0.5 --mass-noise 0.05 --seed 1 --out out/rough",
]


def _line(s: dict) -> str:
    w, m = s["walk"], s["min_zmp_margin_m"]
    return (
        f"walk ({s['model']}, {w['steps']} steps of {w['step_length_m']:g} m, {w['step_duration_s']:g} s"
        + (f", turning {w['turn_deg']:g} deg" if w["turn_deg"] else "")
        + f"): {'fell' if s['fell'] else 'walked'} {s['steps_completed']}/{s['steps_planned']} steps, "
        f"{s['distance_m']:.3f} m at {(s['mean_speed_m_s'] or 0.0):.3f} m/s, turned {s['turned_deg']:.1f} deg; "
        f"ZMP margin min {(m if m is not None else float('nan')) * 1e3:.1f} mm, "
        f"slip max {s['max_foot_slip_m'] * 1e3:.2f} mm, CoM RMS {s['com_tracking_rms_m'] * 1e3:.1f} mm, "
        f"control step median {s['control_step_ms']['median']:.2f} ms, {s['wall_s']:.1f} s wall" + _estimate(s)
    )


def _estimate(s: dict) -> str:
    e = s.get("estimation")
    if not e or "truth" in s["estimator"]:
        return ""
    return (
        f"; estimate ({s['sensing']} sensors): base drift max {e['base_drift_max_m'] * 1e3:.1f} mm, "
        f"tilt {e['tilt_error_max_deg']:.2f} deg, CoM velocity RMS {e['com_velocity_rms_m_s']:.3f} m/s"
    )


def _walk(args) -> int:
    from ..experiments.walk import WalkExperiment, WalkSettings

    length = None if args.step_length is None else float(args.step_length)
    if length is not None:
        non_negative(abs(length), "--step-length")
    settings = WalkSettings(
        robot=args.robot,
        steps=count(args.steps, "--steps", minimum=1),
        step_length=length,
        step_duration=None if args.step_duration is None else positive(args.step_duration, "--step-duration"),
        turn_deg=float(args.turn),
        feedback=not args.no_feedback,
        disturbances=disturbances(args),
        estimator=args.estimator,
        sensing=args.sensing,
        commands=_commands(args),
        step_adjustment=not args.no_step_adjustment,
    )
    return run_experiment(WalkExperiment(settings), args, _line)


def _commands(args) -> tuple:
    from ..walking.commands import parse_command

    commands = tuple(sorted((parse_command(c) for c in args.command or ()), key=lambda c: c.t))
    if commands and (args.step_length is not None or args.turn):
        raise IcubkinError("--command sets the footsteps: it does not go with --step-length or --turn")
    if commands and commands[0].t > 0.0:
        raise IcubkinError(f"the first --command starts the walk: its time must be 0, got {commands[0].t:g} s")
    return commands


def register(subparsers) -> None:
    """Add ``walk`` to the ``icubkin`` parser's subparsers."""
    p = add_command(
        subparsers,
        "walk",
        "a humanoid walking a LIPM/DCM plan in MuJoCo (pip install icubkin[sim,official])",
        EXAMPLES,
    )
    add_robot(p)
    p.add_argument("--steps", type=int, default=10, help="number of steps (the last one closes the feet)")
    p.add_argument(
        "--step-length", type=float, default=None, help="forward distance between footprints [m] (the robot's)"
    )
    p.add_argument("--turn", type=float, default=0.0, help="heading change of the whole walk [deg]")
    p.add_argument(
        "--step-duration", type=float, default=None, help="one step, double support + swing [s] (the robot's)"
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--no-render", action="store_true", help="skip the GIF (no OpenGL needed)")
    p.add_argument("--no-feedback", action="store_true", help="switch the stabilizer off (open loop on the CoM)")
    p.add_argument("--no-step-adjustment", action="store_true", help="keep the planned footsteps whatever the DCM does")
    p.add_argument(
        "--estimator",
        default="odometry",
        choices=ESTIMATORS,
        help="how the controller knows its base: odometry (default: the IMU, encoders and feet F/T "
        "alone) or truth (privileged: the simulator's, for comparison only)",
    )
    p.add_argument(
        "--sensing",
        default="exact",
        choices=SENSING,
        help="exact sensors (default) or the robot's own noise and delay (robots/icub/sensing.py)",
    )
    p.add_argument(
        "--command",
        action="append",
        metavar="T:VX:VY:WZ",
        help="a velocity command from T [s]: VX forward and VY left [m/s], WZ turning left [deg/s]; "
        "repeatable (the first, at 0, starts the walk; each later one re-plans the steps not yet lifted off)",
    )
    add_disturbances(p)
    add_json(p)
    p.set_defaults(func=_walk)
