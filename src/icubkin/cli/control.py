"""``icubkin control p2p|lemniscate``: Pattacini's protocol (IROS 2010) with iKin's minimum-jerk controller.

The right hand of ``icubkin.icub(version="v2")`` (iCub root frame), torso frozen by default, moved
between the protocol's targets (pattacini/iros2010 ``conf/``) by ``--controller minjerk`` (iKin's
``MultiRefMinJerkCtrl`` as it ships, :class:`icubkin.control.cartesian.MinJerkCartesian`),
``minjerk-straight`` (the same law at gamma 1e3 over the controlled rows: a straight hand path),
``resolved-rate`` (the seed's controller), ``both`` (minjerk and resolved-rate side by side) or
``all`` (the three), kinematically or in MuJoCo with the position servos (``--sim mujoco``, ``pip
install icubkin[sim]``). Writes ``summary.json`` (the numbers and the goals),
``<protocol>_<controller>_log.npz`` (t, q, q_cmd, hand poses, target index), plots; exits 1 when a
goal is missed (several controllers: when every minimum-jerk run among them misses one).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import IcubkinError
from .common import TORSO_MODES, add_command, add_json, out_dir

EXAMPLES = [
    "control p2p --controller minjerk --out out/p2p --json",
    "control p2p --controller minjerk-straight --out out/p2p_straight --json",
    "control lemniscate --controller both --out out/lemniscate",
    "control p2p --controller all --out out/p2p_all",
    "control p2p --controller both --sim mujoco --out out/p2p_mujoco",
    "control p2p --controller minjerk --moves 2 --out out/quick",
]


#: the --controller names that run several controllers.
_SETS = {"both": ("minjerk", "resolved-rate"), "all": ("minjerk", "minjerk-straight", "resolved-rate")}


def _write(out: Path, name: str, run, files: dict) -> None:
    path = out / f"{name}_log.npz"
    np.savez_compressed(
        path,
        t=run.t,
        q=run.q,
        q_cmd=run.q_cmd,
        hand=run.hand,
        target=run.target,
        target_poses=run.targets.poses,
        target_times=run.targets.times,
        joint_names=np.array(run.joint_names),
        frame="root",
    )
    files[f"log_{run.controller}"] = path


def _line(s: dict) -> str:
    failed = [k for k, g in s["goals"].items() if not g["passed"]]
    reach = s["time_to_tolerance_max_s"] if s["protocol"] == "p2p" else s["time_to_tolerance_s"]
    return (
        f"{s['controller']:>16} ({s['plant']}): path deviation max {s['path_deviation_max_m'] * 1e3:.2f} mm, RMS "
        f"{s['path_deviation_rms_m'] * 1e3:.2f} mm; final error {s['final_error_m'] * 1e3:.3f} mm; within "
        f"{s['tolerance']:g} in {reach:.2f} s; peak joint speed {s['peak_joint_speed_rad_s']:.3f} rad/s; jerk RMS "
        f"{s['jerk_rms_m_s3']:.3g} m/s^3; " + ("all goals met" if not failed else "MISSED: " + ", ".join(failed))
    )


def _control(args) -> int:
    from ..control import pattacini
    from ..control.protocol_metrics import goals, summarise
    from ..robots.icub import icub
    from ..robots.icub.poses import TORSO_JOINTS
    from ..wholebody import velocity_limits

    if args.moves < 1:
        raise IcubkinError(f"--moves must be at least 1, got {args.moves}")
    if not args.loops > 0:
        raise IcubkinError(f"--loops must be positive, got {args.loops}")
    if not args.T > 0 or not args.period > 0:
        raise IcubkinError("--T and --period must be positive")
    out = out_dir(args.out)
    chain = icub(version="v2").chain("r_hand")
    frozen = TORSO_JOINTS if args.torso == "frozen" else ()
    vl = velocity_limits(chain.joint_names)
    targets = pattacini.p2p_targets(args.moves) if args.protocol == "p2p" else pattacini.lemniscate_targets(args.loops)
    plant = None
    if args.sim == "mujoco":
        from ..sim import Simulation

        plant = Simulation(icub(version="v2"))
    controllers = _SETS.get(args.controller, (args.controller,))
    runs: list = []
    summaries: dict[str, dict] = {}
    files: dict[str, Path] = {}
    for c in controllers:
        run = pattacini.run_protocol(
            chain,
            targets,
            c,
            mode=args.pose,
            frozen=frozen,
            period=args.period,
            T=args.T,
            gamma=args.gamma,
            plant=plant,
        )
        s = summarise(run, vl)
        s["goals"] = goals(s)
        s["passed"] = all(g["passed"] for g in s["goals"].values())
        runs.append(run)
        summaries[c] = s
    try:
        for run in runs:
            _write(out, f"{args.protocol}_{run.controller}", run, files)
        from ..control.protocol_plots import plot_run, plot_speed_profiles

        fig = plot_run(*runs, velocity_limits=vl)
        files["plot"] = out / f"{args.protocol}_plot.png"
        fig.savefig(files["plot"], dpi=110)
        if args.protocol == "p2p":
            files["speed_profile"] = out / "p2p_speed_profile.png"
            plot_speed_profiles(*runs).savefig(files["speed_profile"], dpi=110)
        file_names = {k: str(v) for k, v in files.items()}
        if len(controllers) == 1:
            summary = summaries[controllers[0]] | {"files": file_names}
        else:
            summary = {
                "protocol": args.protocol,
                "plant": args.sim,
                "runs": summaries,
                "passed": any(s["passed"] for c, s in summaries.items() if c.startswith("minjerk")),
                "passed_means": "a minimum-jerk run met every goal (each run's own 'passed' is in 'runs'; the "
                "resolved-rate controller is beside them, held to the same goals)",
                "files": file_names,
            }
        text = json.dumps(summary, indent=2, default=float)
        (out / "summary.json").write_text(text + "\n")
    except OSError as exc:
        raise IcubkinError(f"cannot write into {out}: {exc.strerror or exc}") from None
    if args.json:
        print(text)
    else:
        print(f"{args.protocol}, {args.pose} control, torso {args.torso}, {len(targets.times)} targets, {args.sim}:")
        for s in summaries.values():
            print("  " + _line(s))
        print(f"  files in {out}/ ({', '.join(Path(f).name for f in files.values())}, summary.json)")
    return 0 if summary["passed"] else 1


def register(subparsers) -> None:
    """Add ``control`` (``p2p``, ``lemniscate``) to the ``icubkin`` parser's subparsers."""
    from ..control import pattacini
    from ..control.cartesian import GAMMA, PERIOD, STRAIGHT_GAMMA, TRAJ_TIME

    c = add_command(
        subparsers, "control", "Pattacini's protocol with iKin's minimum-jerk Cartesian controller", EXAMPLES
    )
    sub = c.add_subparsers(dest="protocol", required=True)
    for name, what in (("p2p", "point to point, A <-> B every 9 s"), ("lemniscate", "the lemniscate, 100 points")):
        p = add_command(sub, name, f"Pattacini's {what} (pattacini/iros2010 conf/)", EXAMPLES)
        p.add_argument("--controller", default="minjerk", choices=[*pattacini.CONTROLLERS, *_SETS])
        p.add_argument("--out", required=True, help="output folder")
        p.add_argument("--sim", default="kinematic", choices=["kinematic", "mujoco"], help="the plant")
        p.add_argument("--pose", default="position", choices=["position", "full"], help="what is controlled")
        p.add_argument("--torso", default="frozen", choices=TORSO_MODES)
        p.add_argument("--moves", type=int, default=20, help="p2p: moves (the protocol's 20)")
        p.add_argument("--loops", type=float, default=10.0, help="lemniscate: loops (the protocol's 10)")
        p.add_argument("--T", type=float, default=TRAJ_TIME, help="trajectory time [s] (iKin's 2)")
        p.add_argument("--period", type=float, default=PERIOD, help="control period [s] (iKin's 0.01)")
        p.add_argument(
            "--gamma",
            type=float,
            default=None,
            help=f"the minimum-jerk controllers' gamma (default theirs: iKin's {GAMMA:g}, straight {STRAIGHT_GAMMA:g})",
        )
        add_json(p)
        p.set_defaults(func=_control)
