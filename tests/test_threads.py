"""Importing icubkin leaves numba's threading layer alone; icubkin picks its default (tbb) at its first batch only."""

from __future__ import annotations

import os
import subprocess
import sys

_PROBE = """
import numba
before = numba.config.THREADING_LAYER
import icubkin
after_import = numba.config.THREADING_LAYER
arm = icubkin.icub().chain("r_hand")
arm.fk(arm.sample_q(8, seed=0))
print(before, after_import, numba.config.THREADING_LAYER)
"""


def _run(env_layer: str | None, code: str = _PROBE) -> list[str]:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_THREADING_LAYER"}
    if env_layer is not None:
        env["NUMBA_THREADING_LAYER"] = env_layer
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


def test_import_changes_nothing_and_the_first_batch_picks_tbb():
    assert _run(None) == ["default", "default", "tbb"]


def test_without_tbb_the_first_batch_picks_workqueue_behind_the_lock():
    code = (
        _PROBE.replace(
            "import icubkin\n",
            "import icubkin\nimport icubkin.kernels.threads as t\nt._load_tbb = lambda: False\n",
        )
        + "print(numba.threading_layer(), t.layer_is_thread_safe())\n"
    )
    assert _run(None, code) == ["default", "default", "workqueue", "workqueue", "False"]


def test_a_caller_asking_for_tbb_gets_it_though_the_wheel_is_off_the_loader_path():
    assert _run("tbb") == ["tbb", "tbb", "tbb"]


def test_a_layer_chosen_in_the_environment_is_kept():
    assert _run("omp") == ["omp", "omp", "omp"]


def test_a_layer_chosen_in_code_is_kept():
    code = _PROBE.replace(
        "before = numba.config.THREADING_LAYER",
        'numba.config.THREADING_LAYER = "omp"\nbefore = numba.config.THREADING_LAYER',
    )
    assert _run(None, code) == ["omp", "omp", "omp"]
