"""No public call can abort the process under concurrent callers; results equal serial ones bit for bit.

Each scenario runs in a fresh interpreter (a subprocess): numba's threading layer is chosen once per
process, and an abort (exit status 134) must fail the test, not kill pytest.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

_COMMON = """
import threading, numpy as np, icubkin
from icubkin.ik import ik
robot = icubkin.icub()
arm = robot.chain("r_hand")
model = icubkin.compile(arm)
Q = arm.sample_q(20000, seed=0)
T = icubkin.fk(model, Q[:300])
q0 = np.broadcast_to(arm.clip(arm.neutral()), (300, arm.nq))
"""

# the issue's script: four threads, each running twenty batched FK calls at once
_FOUR_THREADS = """
serial = arm.fk(Q)
out = {}
def work(i):
    out[i] = [arm.fk(Q) for _ in range(20)]
ts = [threading.Thread(target=work, args=(i,)) for i in range(4)]
[t.start() for t in ts]; [t.join() for t in ts]
assert all(np.array_equal(r, serial) for rs in out.values() for r in rs)
print("ok", len(out))
"""

# ten threads mixing batched FK, Jacobians, IK, CoM and one-configuration calls
_EIGHT_MIXED = """
from icubkin.robots.icub.masses import with_official_masses
heavy = icubkin.compile(with_official_masses(robot, "seed"))  # the CoM needs masses
Qt = robot.sample_q(5000, seed=1)
jobs = {
    "fk": lambda: icubkin.fk(model, Q),
    "jac": lambda: icubkin.jacobian(model, Q[:5000]),
    "ik": lambda: ik(model, T, q0).q,
    "one": lambda: np.stack([arm.fk(q) for q in Q[:2000]]),
    "com": lambda: icubkin.com_jacobian(heavy, Qt, with_com=True),
}
serial = {k: f() for k, f in jobs.items()}
names = list(jobs) * 2
out = [None] * len(names)
errors = []
def work(i):
    try:
        out[i] = [jobs[names[i]]() for _ in range(5)]
    except BaseException as e:
        errors.append(repr(e))
ts = [threading.Thread(target=work, args=(i,)) for i in range(len(names))]
[t.start() for t in ts]; [t.join() for t in ts]
assert not errors, errors
def same(a, b):
    return all(np.array_equal(x, y) for x, y in zip(a, b)) if isinstance(a, tuple) else np.array_equal(a, b)
for name, rs in zip(names, out):
    assert all(same(r, serial[name]) for r in rs), name
print("ok", len(names))
"""

_ONE_THREAD_VS_ALL = """
import numba
full = (icubkin.fk(model, Q), icubkin.jacobian(model, Q), ik(model, T, q0).q, icubkin.fk_all(model, Q[:500]))
numba.set_num_threads(1)
one = (icubkin.fk(model, Q), icubkin.jacobian(model, Q), ik(model, T, q0).q, icubkin.fk_all(model, Q[:500]))
assert all(np.array_equal(a, b) for a, b in zip(full, one))
print("ok", numba.config.NUMBA_NUM_THREADS)
"""

_PROCESSES = """
import multiprocessing as mp
import numpy as np

def child(_):
    import numpy as np, icubkin
    from icubkin.ik import ik
    arm = icubkin.icub().chain("r_hand")
    model = icubkin.compile(arm)
    Q = arm.sample_q(20000, seed=0)
    T = icubkin.fk(model, Q[:300])
    q0 = np.broadcast_to(arm.clip(arm.neutral()), (300, arm.nq))
    return icubkin.fk(model, Q), icubkin.jacobian(model, Q), ik(model, T, q0).q

if __name__ == "__main__":
    parent = child(None)  # the parent has launched its own parallel work before forking
    for method in ("fork", "spawn"):
        with mp.get_context(method).Pool(2) as pool:
            for res in pool.map(child, range(2)):
                assert all(np.array_equal(a, b) for a, b in zip(res, parent)), method
    print("ok", 2)
"""


def _run(code: str, layer: str | None = None, timeout: float = 600) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_THREADING_LAYER"}
    if layer is not None:
        env["NUMBA_THREADING_LAYER"] = layer
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, env=env, timeout=timeout
    )


def _assert_ok(res: subprocess.CompletedProcess) -> None:
    assert res.returncode == 0, f"exit status {res.returncode}\n{res.stderr[-3000:]}"
    assert res.stdout.split()[0] == "ok", res.stdout


# None: icubkin's own choice (tbb where the wheel is installed); workqueue: the lock's fallback
@pytest.mark.parametrize("layer", [None, "workqueue"])
def test_the_issues_four_thread_script_completes_with_serial_results(layer):
    _assert_ok(_run(_COMMON + _FOUR_THREADS, layer))


@pytest.mark.parametrize("layer", [None, "workqueue"])
def test_ten_threads_mixing_fk_jacobian_ik_and_com_equal_serial(layer):
    _assert_ok(_run(_COMMON + _EIGHT_MIXED, layer))


def test_one_thread_gives_the_same_bits_as_all_threads():
    _assert_ok(_run(_COMMON + _ONE_THREAD_VS_ALL))


def test_fork_and_spawn_children_equal_the_parent(tmp_path):
    script = tmp_path / "procs.py"
    script.write_text(textwrap.dedent(_PROCESSES))
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_THREADING_LAYER"}
    res = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=600)
    _assert_ok(res)
