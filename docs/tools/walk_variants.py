"""The iCub's walk, one change at a time around its settings: the least measured ZMP margin and the
time spent within 10 mm of the soles' edges, per variant (docs/walking.md's robustness table).

    .venv/bin/python docs/tools/walk_variants.py --estimator odometry --ankle on --workers 2 --json out.json

The 18 variants of docs/walking.md's "lift-off dip" table (initial double support, leg stiffness and
damping, step length, walk length, physics step, double support, friction) plus the defaults. Each
runs the 10-step walk (unless the variant changes it) in MuJoCo with exact sensors.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

VARIANTS = {
    "defaults": {},
    "initial double support 0.6 s": {"params": {"initial_double_support": 0.6}},
    "initial double support 0.7 s": {"params": {"initial_double_support": 0.7}},
    "initial double support 0.75 s": {"params": {"initial_double_support": 0.75}},
    "initial double support 0.85 s": {"params": {"initial_double_support": 0.85}},
    "initial double support 0.9 s": {"params": {"initial_double_support": 0.9}},
    "initial double support 1.0 s": {"params": {"initial_double_support": 1.0}},
    "leg stiffness 3500": {"leg_kp": 3500.0},
    "leg damping 90": {"leg_kv": 90.0},
    "leg damping 110": {"leg_kv": 110.0},
    "leg damping 150": {"leg_kv": 150.0},
    "leg damping 200": {"leg_kv": 200.0},
    "0.08 m steps": {"step_length": 0.08},
    "0.12 m steps": {"step_length": 0.12},
    "2 steps": {"steps": 2},
    "20 steps": {"steps": 20},
    "0.5 ms physics step": {"timestep": 0.0005},
    "double support 0.25 s": {"params": {"double_support": 0.25}},
    "friction 0.8": {"friction": 0.8},
}


def run_variant(name: str, estimator: str, ankle: bool) -> dict:
    from icubkin.experiments.walk import WalkExperiment, WalkSettings
    from icubkin.robots.icub.humanoid import joint_group
    from icubkin.sim import MujocoPlant
    from icubkin.sim.disturbances import Disturbances, ModelErrors
    from icubkin.sim.humanoid_model import ContactSettings

    v = VARIANTS[name]
    world = Disturbances(errors=ModelErrors(friction=v["friction"])) if "friction" in v else Disturbances()
    settings = WalkSettings(
        steps=v.get("steps", 10), step_length=v.get("step_length"), estimator=estimator, disturbances=world
    )
    exp = WalkExperiment(settings)
    base = exp.controller_settings

    def controller_settings():
        w = base()
        if "params" in v:
            w = replace(w, params=replace(w.params, **v["params"]))
        return w if ankle else replace(w, ankle=None)

    exp.controller_settings = controller_settings
    robot = exp.profile.humanoid()
    actuation = exp.profile.walk_actuation(robot)
    legs = [n for n in robot.actuated if joint_group(n) == "leg"]
    if "leg_kp" in v or "leg_kv" in v:
        actuation = actuation.replace_gains(
            kp={n: v["leg_kp"] for n in legs} if "leg_kp" in v else None,
            kv={n: v["leg_kv"] for n in legs} if "leg_kv" in v else None,
        )
    contact = ContactSettings(timestep=v["timestep"]) if "timestep" in v else None
    plant = MujocoPlant(
        robot, actuation=actuation, contact=contact, privileged=estimator == "truth", disturbances=world
    )
    run = exp.run(plant)
    s = exp.summary(run)
    t, m = run.log.truth.t, run.log.truth.margin
    walking = (t >= s["first_lift_off_s"]) & (t <= s["last_touch_down_s"] + 0.5)
    period = float(t[1] - t[0])
    return {
        "variant": name,
        "steps": f"{s['steps_completed']}/{s['steps_planned']}",
        "fell": s["fell"],
        "min_margin_mm": round(1e3 * s["min_zmp_margin_m"], 1),
        "ms_below_10mm": round(1e3 * period * int((m[walking] < 0.01).sum()), 1),
        "slip_mm": round(1e3 * s["max_foot_slip_m"], 2),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--estimator", default="odometry", choices=("odometry", "truth"))
    ap.add_argument("--ankle", default="on", choices=("on", "off"), help="the ankles' damping control")
    ap.add_argument("--only", nargs="*", help="variant names (default all)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", help="write the rows here")
    args = ap.parse_args(argv)
    names = args.only or list(VARIANTS)
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(run_variant, names, [args.estimator] * len(names), [args.ankle == "on"] * len(names)))
    for r in rows:
        print(json.dumps(r))
    keep = sum(r["min_margin_mm"] >= 10.0 and not r["fell"] for r in rows)
    print(f"{keep} of {len(rows)} keep 10 mm ({args.estimator}, ankle damping {args.ankle})")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"estimator": args.estimator, "ankle": args.ankle, "rows": rows}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
