"""The whole command line: every subcommand's --help (with an example), JSON round trips for
fk, ik and reach, and bad input -> exit code 2 with one readable line."""

import argparse
import json

import numpy as np
import pytest

from icubkin import cli, icub, spatial

GOAL_XYZ = ("-0.2845", "0.1614", "0.0788")
GOAL_RPY = ("-1.7836", "-0.223", "3.0217")  # the report's reaching goal (REACH_POSE's hand pose), rounded


def run(capsys, *argv):
    code = cli.main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def _subcommands():
    p = cli.build_parser()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    return sorted(sub.choices)


def test_the_command_line_is_complete():
    names = set(_subcommands())
    assert {"fk", "jacobian", "ik", "reach", "reproduce", "export-urdf", "export-mjcf", "sim", "view", "bench",
            "info", "demo"} <= names


@pytest.mark.parametrize("argv", [[n] for n in _subcommands()] + [["sim", "circle"], []])
def test_help_exits_0_with_an_example(capsys, argv):
    with pytest.raises(SystemExit) as exc:
        cli.main(argv + ["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "example" in out and "icubkin " + (argv[0] if argv else "") in out.split("example", 1)[1], out[-400:]


def test_fk_json_round_trip(capsys):
    code, out, _ = run(capsys, "fk", "l_hand", "l_elbow=50deg", "--json")
    assert code == 0
    data = json.loads(out)
    chain = icub().chain("l_hand")
    q = np.array([data["q"][n] for n in chain.joint_names])
    np.testing.assert_allclose(chain.fk(q), np.array(data["pose"]), atol=1e-15)


@pytest.mark.parametrize("extra", [[], ["--rpy", *GOAL_RPY, "--free-torso"]])
def test_ik_json_round_trip(capsys, extra):
    code, out, _ = run(capsys, "ik", "r_hand", "--xyz", *GOAL_XYZ, *extra, "r_elbow=0.5", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["success"] and data["reason"] == "converged"
    chain = icub().chain("r_hand")
    q = np.array([data["q"][n] for n in chain.joint_names])
    T = chain.fk(q)
    np.testing.assert_allclose(T, np.array(data["pose"]), atol=1e-12)
    assert np.linalg.norm(T[:3, 3] - np.array(GOAL_XYZ, float)) < 1e-5
    if extra:
        R = spatial.from_rpy(*map(float, GOAL_RPY))[:3, :3]
        assert np.allclose(T[:3, :3], R, atol=1e-3) and not data["position_only"]
    else:
        assert data["position_only"] and q[:3].tolist() == [0.0, 0.0, 0.0]  # torso frozen


def test_ik_unreachable_exits_1_with_the_truth(capsys):
    code, out, _ = run(capsys, "ik", "r_hand", "--xyz", "-1.5", "0", "0", "--json")
    data = json.loads(out)
    assert code == 1 and not data["success"] and data["pos_error"] > 0.5


def test_reach_json_round_trip(capsys):
    code, out, _ = run(capsys, "reach", "r_hand", "--xyz", *GOAL_XYZ, "--rpy", *GOAL_RPY, "r_elbow=0.3", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["converged"] and 0 < data["steps"] < 1000 and data["error"] < 1e-3
    chain = icub().chain("r_hand")
    q = np.array([data["q"][n] for n in chain.joint_names])
    assert np.linalg.norm(chain.fk(q)[:3, 3] - np.array(GOAL_XYZ, float)) == pytest.approx(data["pos_error"])


@pytest.mark.parametrize(
    "argv, message",
    [
        (["ik", "r_hand", "--xyz", "0", "0", "0", "r_elbw=1"], "did you mean 'r_elbow'"),
        (["ik", "r_hnd", "--xyz", "0", "0", "0"], "unknown segment"),
        (["ik", "r_hand", "--xyz", "0", "nan", "0"], "NaN"),
        (["ik", "r_hand", "--xyz", "0", "0", "0", "r_elbow=nan"], "NaN"),
        (["ik", "r_hand", "--xyz", "0", "0", "0", "--q", "1,2"], "10 joints"),
        (["ik", "r_hand", "--xyz", "0", "0"], "expected 3 arguments"),
        (["reach", "l_foot", "--xyz", "0", "0", "-0.5", "l_knee=-1", "l_kne=2"], "did you mean 'l_knee'"),
        (["reach", "r_hand", "--xyz", "0", "0", "0", "--rpy", "0", "inf", "0"], "NaN or infinite"),
        (["reach", "hnd", "--xyz", "0", "0", "0"], "unknown segment"),
        (["fk", "r_hand", "--q", "1,2,3"], "10 joints"),
        (["jacobian", "r_hand", "r_elbow=nan"], "NaN"),
        (["fk", "r_hand", "--bogus"], "unrecognized arguments"),
        (["view", "--port", "abc"], "invalid int value"),
        (["nosuchcommand"], "invalid choice"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv, message):
    try:
        code, _, err = run(capsys, *argv)
    except SystemExit as exc:  # argparse's own errors
        code, err = exc.code, capsys.readouterr().err
    assert code == 2
    assert message in err and err.count("\n") == 1, err


def test_bench_runs_the_scripts_or_says_where_they_are(monkeypatch, capsys):
    monkeypatch.setattr(cli, "_bench_dir", lambda: None)
    code, _, err = run(capsys, "bench", "--quick")
    assert code == 2 and "bench/" in err and err.count("\n") == 1
    calls = []
    import subprocess

    monkeypatch.undo()
    monkeypatch.setattr(subprocess, "call", lambda cmd, cwd=None: calls.append(cmd) or 0)
    if cli._bench_dir() is None:
        pytest.skip("not a source tree")
    code, out, _ = run(capsys, "bench", "--quick", "--ik")
    assert code == 0 and calls and calls[0][1].endswith("bench_ik.py") and "--quick" in calls[0]
