"""The command line: output, JSON round trip, bad input -> exit code 2 with one readable line."""

import json
import subprocess
import sys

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


def test_console_script_help():
    out = subprocess.run([sys.executable, "-m", "icubkin.cli", "--help"], capture_output=True, text=True, check=True)
    assert "examples:" in out.stdout and "fk" in out.stdout
