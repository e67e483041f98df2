"""The cost of icubkin's concurrency mechanism for one caller: threading layers tbb vs workqueue (+ lock).

Run from the repository root::

    .venv/bin/python bench/bench_threads.py [--rounds 5]

Each round starts one fresh interpreter per layer (a process has one threading layer) and times,
there, batched FK and Jacobians of 20,000 configurations and batched IK of 2,000 reachable targets
of the 10-joint arm ``icub().chain("r_hand")`` (best of 7 calls; IK best of 3), after a warm-up
call. Layers alternate within a round, so load on the shared machine falls on both alike; the
summary is the median over rounds of the per-round ratio to ``workqueue`` (icubkin's layer before
issue 11, which aborts under concurrent launches unless icubkin's lock serialises them).
It also times a batch launched through :func:`icubkin.kernels.threads.launch` against the kernel
called directly, which is the lock's cost on a layer that needs it.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

_CHILD = r"""
import json, time
import numpy as np, numba, icubkin
from icubkin.ik import ik
arm = icubkin.icub().chain("r_hand"); m = icubkin.compile(arm)
Q = arm.sample_q(20000, seed=0)
T = icubkin.fk(m, Q[:2000]); q0 = np.broadcast_to(arm.clip(arm.neutral()), (2000, arm.nq))
icubkin.fk(m, Q); icubkin.jacobian(m, Q); ik(m, T, q0)
def best(f, r):
    ts = []
    for _ in range(r):
        t = time.perf_counter(); f(); ts.append(time.perf_counter() - t)
    return min(ts)
print(json.dumps({"layer": numba.threading_layer(),
    "fk": best(lambda: icubkin.fk(m, Q), 7), "jacobian": best(lambda: icubkin.jacobian(m, Q), 7),
    "ik": best(lambda: ik(m, T, q0), 3)}))
"""


def _one(layer: str) -> dict:
    env = dict(os.environ, NUMBA_THREADING_LAYER=layer)
    out = subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _lock_cost(n: int = 20000) -> float:
    """Median time [s] of an empty launch through the lock minus the same kernel called directly."""
    import time

    import numpy as np

    import icubkin
    from icubkin.kernels.fk import fk_path_batch
    from icubkin.kernels.threads import launch

    arm = icubkin.icub().chain("r_hand")
    m = icubkin.compile(arm)
    Q = arm.sample_q(1, seed=0)
    out = np.empty((1, 4, 4))
    launch(fk_path_batch, m.kernel_ints, m.kernel_geo, Q, out)
    direct, locked = [], []
    for _ in range(n):
        t = time.perf_counter()
        fk_path_batch(m.kernel_ints, m.kernel_geo, Q, out)
        t1 = time.perf_counter()
        launch(fk_path_batch, m.kernel_ints, m.kernel_geo, Q, out)
        direct.append(t1 - t)
        locked.append(time.perf_counter() - t1)
    return statistics.median(locked) - statistics.median(direct)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    rows: dict[str, list[dict]] = {"workqueue": [], "tbb": []}
    for r in range(args.rounds):
        for layer in ("workqueue", "tbb") if r % 2 == 0 else ("tbb", "workqueue"):
            rows[layer].append(_one(layer))
    head = f"{'layer':10s} {'FK 20k [ms]':>12s} {'J 20k [ms]':>12s} {'IK 2k [ms]':>12s}"
    print(f"{head}   (median of {args.rounds} rounds)")
    for layer, rs in rows.items():
        med = [1e3 * statistics.median(x[k] for x in rs) for k in ("fk", "jacobian", "ik")]
        print(f"{layer:10s} {med[0]:12.2f} {med[1]:12.2f} {med[2]:12.1f}")
    for k in ("fk", "jacobian", "ik"):
        ratios = [t[k] / w[k] for t, w in zip(rows["tbb"], rows["workqueue"], strict=True)]
        print(
            f"tbb / workqueue, {k:8s}: median {statistics.median(ratios):.3f} (rounds: "
            + ", ".join(f"{x:.2f}" for x in ratios)
            + ")"
        )
    print(f"lock cost per launch (this process's layer): {1e9 * _lock_cost():.0f} ns")


if __name__ == "__main__":
    main()
