"""Centre of mass: icubkin against pinocchio, agreement and speed, in one process.

Run from the repository root::

    .venv/bin/python bench/bench_com.py            # 1,000 configurations, 41 repeats
    .venv/bin/python bench/bench_com.py --quick    # 200 configurations, 5 repeats (a few seconds)

Model: the official iCubGazeboV2_5 from ``icub-models`` (``icubkin.icub_urdf()``, 32 joints, 212
segments, 33.06 kg), fixed base and floating base, read by both libraries from the same URDF;
joints mapped by name (``com_refs.PinCom``, which also says how the root link's mass and the
floating-base coordinates are mapped).

1. Agreement on N random configurations (within the limits; the floating base within +-1 m and
   all orientations): max |com - pinocchio's| (goal 1e-12 m) and max |J - pinocchio's| (goal 1e-10).
2. Time per call, single configuration: ``icubkin.com(model, q)`` vs ``pinocchio.centerOfMass(model,
   data, q)``, ``icubkin.com_jacobian(model, q)`` vs ``pinocchio.jacobianCenterOfMass(model, data, q)``
   (which computes the CoM too; both do their own forward kinematics); also the views
   ``tree.com(q)``. Goal: ratio icubkin / pinocchio <= 1.0.
3. Batched: one icubkin call on N configurations (parallel) vs a Python loop of pinocchio calls,
   time per configuration.

Timing: ``timeit`` with the garbage collector off; the cases of a group run interleaved, round-robin,
so that noise on a shared machine hits both libraries alike; we report the min over repeats (the
least disturbed estimate; ratios use it) and the median. Results go to ``bench/results/com-<date>.json``
unless ``--no-write``.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from com_refs import PinCom, max_errors, random_q  # noqa: E402
from timing import interleaved  # noqa: E402

import icubkin  # noqa: E402
from icubkin.robots.icub.official import icub_urdf_file  # noqa: E402

COM_TOL, JAC_TOL = 1e-12, 1e-10


def _speed(pin, report: dict, label: str, tree, ref, Q: np.ndarray, n_conf: int, repeats: int, target: float) -> None:
    """Time the single and batched calls of one base kind; fill ``report`` and print."""
    model = icubkin.compile(tree)
    q = np.ascontiguousarray(Q[0])
    qp = ref.q(q)
    pm, pd = ref.model, ref.data
    cases = {
        "icubkin com": lambda: icubkin.com(model, q),
        "pinocchio centerOfMass": lambda: pin.centerOfMass(pm, pd, qp),
        "icubkin com_jacobian": lambda: icubkin.com_jacobian(model, q),
        "pinocchio jacobianCenterOfMass": lambda: pin.jacobianCenterOfMass(pm, pd, qp),
        "icubkin tree.com (view)": lambda: tree.com(q),
        "icubkin tree.com_jacobian (view)": lambda: tree.com_jacobian(q),
    }
    single = interleaved(cases, repeats, target)
    QP = [ref.q(row) for row in Q]

    def pin_loop_com():
        for x in QP:
            pin.centerOfMass(pm, pd, x)

    def pin_loop_jac():
        for x in QP:
            pin.jacobianCenterOfMass(pm, pd, x)

    batch = interleaved(
        {
            "icubkin com": lambda: icubkin.com(model, Q),
            "pinocchio centerOfMass loop": pin_loop_com,
            "icubkin com_jacobian": lambda: icubkin.com_jacobian(model, Q),
            "pinocchio jacobianCenterOfMass loop": pin_loop_jac,
        },
        max(3, repeats // 3),
        target * 5,
    )
    report["single_us"][label] = {k: [v[0] * 1e6, v[1] * 1e6] for k, v in single.items()}
    report["batch_us_per_q"][label] = {k: [v[0] * 1e6 / n_conf, v[1] * 1e6 / n_conf] for k, v in batch.items()}
    r = {
        "com single": single["icubkin com"][0] / single["pinocchio centerOfMass"][0],
        "com_jacobian single": single["icubkin com_jacobian"][0] / single["pinocchio jacobianCenterOfMass"][0],
        "com view single": single["icubkin tree.com (view)"][0] / single["pinocchio centerOfMass"][0],
        "com_jacobian view single": single["icubkin tree.com_jacobian (view)"][0]
        / single["pinocchio jacobianCenterOfMass"][0],
        "com batch": batch["icubkin com"][0] / batch["pinocchio centerOfMass loop"][0],
        "com_jacobian batch": batch["icubkin com_jacobian"][0] / batch["pinocchio jacobianCenterOfMass loop"][0],
    }
    report["ratios"][label] = r
    print(f"\n{label} base, single configuration [us per call]     min     median")
    for k, (lo, med) in single.items():
        print(f"  {k:36s} {lo * 1e6:8.3f} {med * 1e6:8.3f}")
    print(f"{label} base, batch of {n_conf} [us per configuration]")
    for k, (lo, med) in batch.items():
        print(f"  {k:36s} {lo * 1e6 / n_conf:8.3f} {med * 1e6 / n_conf:8.3f}")
    print(f"{label} base, ratios icubkin / pinocchio (min times; goal <= 1.0 single):")
    for k, v in r.items():
        print(f"  {k:28s} {v:6.3f}x")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="200 configurations, 5 repeats")
    ap.add_argument("--no-write", action="store_true", help="print only")
    ap.add_argument("--results-dir", default=str(HERE / "results"))
    args = ap.parse_args(argv)
    n_conf = 200 if args.quick else 1000
    # many short repeats, interleaved: on a shared machine the min needs chances to land in quiet moments
    repeats = 5 if args.quick else 41
    target = 0.01

    import pinocchio as pin

    path = str(icub_urdf_file())
    report: dict = {
        "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count(), "pinocchio": pin.__version__},
        "model": "iCubGazeboV2_5",
        "configurations": n_conf,
        "agreement": {},
        "single_us": {},
        "batch_us_per_q": {},
        "ratios": {},
    }
    print(f"icubkin vs pinocchio {pin.__version__}: centre of mass of iCubGazeboV2_5, {n_conf} configurations")
    print("\nagreement (max abs difference)       com [m]     Jacobian    goals 1e-12 / 1e-10")
    ok = True
    trees = {}
    for floating in (False, True):
        tree = icubkin.icub_urdf(floating_base=floating)
        ref = PinCom(path, tree.joint_names, floating)
        Q = random_q(tree, n_conf, seed=1 + floating)
        ec, ej = max_errors(tree, ref, Q)
        label = "floating base" if floating else "fixed base"
        good = ec <= COM_TOL and ej <= JAC_TOL and abs(tree.mass - ref.mass) <= 1e-12
        ok &= good
        report["agreement"][label] = {"com_m": ec, "jacobian": ej, "mass_kg": tree.mass, "pin_mass_kg": ref.mass}
        print(f"  {label:15s} mass {tree.mass:.7g} kg   {ec:10.2e}  {ej:10.2e}   {'ok' if good else 'FAIL'}")
        trees[floating] = (tree, ref, Q)

    for floating in (False, True):
        _speed(pin, report, "floating" if floating else "fixed", *trees[floating], n_conf, repeats, target)
    report["agreement_ok"] = bool(ok)
    if not args.no_write:
        out = Path(args.results_dir)
        out.mkdir(parents=True, exist_ok=True)
        stamp = _dt.date.today().isoformat() + ("-quick" if args.quick else "")
        (out / f"com-{stamp}.json").write_text(json.dumps(report, indent=2) + "\n")
        print(f"\nwrote {out / f'com-{stamp}.json'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
