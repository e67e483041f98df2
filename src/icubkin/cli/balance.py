"""``icubkin balance``: the official iCub standing, on one foot, reaching and squatting in MuJoCo.

Needs ``pip install icubkin[sim,official,wholebody]``. Writes ``summary.json`` (the measured numbers
and the goals), ``balance_log.npz``, ``balance.png``, ``balance.gif`` and ``balance_stills.png`` into ``--out``; exits 1
when a goal is missed (the robot fell, the ZMP came within 10 mm of the support polygon's edge, a
foot slipped more than 2 mm, less than 2 s on one foot, or a constraint was broken).
"""

from __future__ import annotations

import json
import time

from .common import add_command, add_json, out_dir, write_outputs

EXAMPLES = [
    "balance --out out/balance",
    "balance --out out/balance --json --no-render",
    "balance --out out/quick --short",
]


def _balance(args) -> int:
    from .. import sim
    from ..sim import balance, balance_report

    if not args.no_render and sim.gl_backend() == "disable":  # fail before the run, not after it
        raise sim.rendering_error()
    out = out_dir(args.out)
    settings = balance.short_settings() if args.short else balance.BalanceSettings()
    official = sim.OfficialSim(settings.model)
    t0 = time.perf_counter()
    run = balance.run_balance(settings, keep_qpos=not args.no_render, sim=official)
    s = balance_report.summary(run, wall_s=time.perf_counter() - t0)

    def plot():
        balance_report.plot_balance(run, s).savefig(out / "balance.png", dpi=110)
        return out / "balance.png"

    makers = {"log": lambda: balance_report.save_log(run, out / "balance_log.npz"), "plot": plot}
    if not args.no_render:
        makers["animation"] = lambda: balance_report.render_balance(official, run, out / "balance.gif")
        makers["stills"] = lambda: balance_report.render_stills(official, run, out / "balance_stills.png")
    write_outputs(out, s, makers)
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        failed = [k for k, g in s["goals"].items() if not g["passed"]]
        print(
            f"balance ({'short' if args.short else 'full'} script, {s['simulated_s']:.1f} s simulated): "
            f"{'fell' if s['fell'] else 'stood'}; ZMP margin min {s['min_zmp_margin_m'] * 1e3:.1f} mm, "
            f"{s['single_support_s']:.2f} s on one foot, foot slip {s['max_foot_slip_m'] * 1e3:.2f} mm, "
            f"CoM error {s['max_com_error_m'] * 1e3:.1f} mm, joint speed max {s['max_joint_speed_rad_s']:.2f} rad/s, "
            f"{s['constraint_violations']} constraint violations, reach {s['reach_m'] * 100:.1f} cm; "
            + ("all goals met" if not failed else "MISSED: " + ", ".join(failed))
            + f"; files in {out}/"
        )
    return 0 if s["passed"] else 1


def register(subparsers) -> None:
    """Add ``balance`` to the ``icubkin`` parser's subparsers."""
    p = add_command(
        subparsers,
        "balance",
        "the official iCub balancing in MuJoCo: stand, one foot, reach, squat (pip install icubkin[sim,official])",
        EXAMPLES,
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--short", action="store_true", help="the CI setting: phases 25 %% faster, 2.1 s on one foot")
    p.add_argument("--no-render", action="store_true", help="skip the GIF (no OpenGL needed)")
    add_json(p)
    p.set_defaults(func=_balance)
