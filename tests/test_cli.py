"""The command line: output, JSON round trip, bad input -> exit code 2 with one readable line."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from icubkin import cli, icub


def run(capsys, *argv):
    code = cli.main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_demo_prints_the_figures(capsys):
    code, out, _ = run(capsys, "demo")
    assert code == 0
    assert "Figure 6.1 (b)" in out and "Figure 6.2 (d)" in out and "0.0941161" in out


def test_fk_json_round_trip(capsys):
    code, out, _ = run(capsys, "fk", "r_hand", "r_elbow=106deg", "torso_yaw=0.1", "--json")
    assert code == 0
    data = json.loads(out)
    robot = icub()
    q = robot.chain("r_hand").q_from_dict({"r_elbow": np.deg2rad(106), "torso_yaw": 0.1})
    np.testing.assert_allclose(np.array(data["pose"]), robot.chain("r_hand").fk(q), atol=1e-15)
    assert data["q"]["r_elbow"] == pytest.approx(np.deg2rad(106))


def test_jacobian_json(capsys):
    code, out, _ = run(capsys, "jacobian", "l_foot", "--q", "0,0,0,-0.5,0,0", "--json")
    assert code == 0
    data = json.loads(out)
    chain = icub().chain("l_foot")
    np.testing.assert_allclose(np.array(data["jacobian"]), chain.jacobian([0, 0, 0, -0.5, 0, 0]), atol=1e-15)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["fk", "r_hand", "r_elbw=1"], "did you mean 'r_elbow'"),
        (["fk", "r_hnd"], "unknown segment"),
        (["fk", "r_hand", "--q", "1,2"], "10 joints"),
        (["fk", "r_hand", "r_elbow=nan"], "NaN"),
        (["fk", "r_hand", "r_elbow"], "name=value"),
        (["jacobian", "r_hand", "r_elbow=abc"], "could not convert"),
    ],
)
def test_bad_input_exits_2_with_a_message(capsys, argv, message):
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert message in err and err.count("\n") == 1


def _console_script() -> str | None:
    """The installed ``icubkin`` script of this interpreter's environment (next to it), else the one on PATH."""
    here = Path(sys.executable).parent / ("icubkin.exe" if os.name == "nt" else "icubkin")
    return str(here) if here.is_file() else shutil.which("icubkin")


def _run(cmd):
    return subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=600)


def test_python_m_icubkin_cli_runs_the_command_line():
    out = _run([sys.executable, "-m", "icubkin.cli", "--help"])
    assert out.returncode == 0, out.stderr
    assert "examples:" in out.stdout and "fk" in out.stdout and "export" in out.stdout
    out = _run([sys.executable, "-m", "icubkin.cli", "fk", "r_hnd"])
    assert out.returncode == 2 and "unknown segment" in out.stderr and out.stderr.count("\n") == 1


def test_the_installed_console_script_runs_and_agrees_with_the_module():
    """The `icubkin` executable of the environment (pyproject's [project.scripts]) and `python -m icubkin.cli`."""
    script = _console_script()
    if script is None:
        pytest.skip("icubkin is not installed in this environment (pip install -e .)")
    help_ = _run([script, "--help"])
    assert help_.returncode == 0, help_.stderr
    assert help_.stdout.startswith("usage: icubkin") and "examples:" in help_.stdout
    argv = ["fk", "r_hand", "r_elbow=106deg", "--json"]
    by_script, by_module = _run([script, *argv]), _run([sys.executable, "-m", "icubkin.cli", *argv])
    assert by_script.returncode == 0 and by_module.returncode == 0, by_script.stderr + by_module.stderr
    a, b = json.loads(by_script.stdout), json.loads(by_module.stdout)
    assert a["tip"] == b["tip"] == "r_hand" and a["q"] == b["q"]
    np.testing.assert_allclose(np.array(a["pose"]), np.array(b["pose"]), rtol=0, atol=1e-15)
    chain = icub().chain("r_hand")
    np.testing.assert_allclose(
        np.array(a["pose"]), chain.fk(chain.q_from_dict({"r_elbow": np.deg2rad(106)})), rtol=0, atol=1e-15
    )
