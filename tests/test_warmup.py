"""``icubkin warmup`` caches every kernel the commands need: afterwards a fresh process compiles nothing."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys

from icubkin.cli.main import main

# after the warm-up: run every kinematics example of the CLI, then count numba cache misses (compilations)
_PROBE = """
import contextlib, io, shlex
import numba
from icubkin.cli import kinematics
from icubkin.cli.main import main
for group in kinematics.EXAMPLES.values():
    for example in group:
        with contextlib.redirect_stdout(io.StringIO()):
            main(shlex.split(example))
import icubkin.kernels.fk, icubkin.kernels.jacobian, icubkin.kernels.ik, icubkin.kernels.velocity
import numpy as np, icubkin
arm = icubkin.icub().chain("r_hand")  # the velocity IK's entry points, as a control loop calls them
q, v = arm.clip(arm.neutral()), np.ones(6) * 0.01
arm.ik_velocity(q, v, lam=0.1)
arm.ik_velocity(np.broadcast_to(q, (3, arm.nq)), np.ones((3, 6)) * 0.01, method="pinv")
arm.ik_velocity(q, v, method="pinv", q_preferred=q, null_weights=np.ones(arm.nq))
icubkin.ik.solve_velocity(arm.jacobian(q), v, method="dls", lam=0.1)
misses = {}
for mod in (icubkin.kernels.fk, icubkin.kernels.jacobian, icubkin.kernels.ik, icubkin.kernels.velocity):
    for name, obj in vars(mod).items():
        if isinstance(obj, numba.core.registry.CPUDispatcher) and obj.stats.cache_misses:
            misses[name] = sum(obj.stats.cache_misses.values())
print(misses)
"""


def test_warmup_runs_every_step_and_says_so():
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["warmup", "--quiet"]) == 0
    assert "steps in" in out.getvalue() and "cached" in out.getvalue()


def test_after_warmup_the_commands_compile_nothing(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    warm = subprocess.run(
        [sys.executable, "-m", "icubkin.cli", "warmup", "--quiet"], env=env, capture_output=True, text=True, timeout=900
    )
    assert warm.returncode == 0, warm.stderr
    probe = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=300)
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.strip() == "{}", f"kernels compiled after the warm-up: {probe.stdout}"
