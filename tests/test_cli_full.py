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
    assert {
        "fk",
        "jacobian",
        "ik",
        "reach",
        "reproduce",
        "export",
        "export-urdf",
        "export-mjcf",
        "sim",
        "view",
        "bench",
        "info",
        "demo",
    } <= names


def test_the_frame_choices_come_from_the_frame_enum():
    from icubkin.robots.icub import IcubFrame

    frames = [f.value for f in IcubFrame]
    p = cli.build_parser()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    parsers = {
        n: sub.choices[n] for n in ("fk", "jacobian", "ik", "reach", "info", "export", "export-urdf", "export-mjcf")
    }
    ssub = next(a for a in sub.choices["sim"]._actions if isinstance(a, argparse._SubParsersAction))
    parsers["sim circle"] = ssub.choices["circle"]
    for name, parser in parsers.items():
        frame = next(a for a in parser._actions if "--frame" in a.option_strings)
        assert list(frame.choices) == frames, name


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
    assert data["success"] and data["reason"] == "converged" and data["torso"] == ("free" if extra else "frozen")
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


def test_the_torso_option_and_its_old_flag_agree(capsys):
    outs = []
    for flag in (["--torso", "free"], ["--free-torso"]):
        code, out, _ = run(capsys, "ik", "r_hand", "--xyz", *GOAL_XYZ, *flag, "--json")
        assert code == 0
        outs.append(json.loads(out))
    assert outs[0] == outs[1] and outs[0]["torso"] == "free" and outs[0]["free_torso"]
    assert any(outs[0]["q"][n] != 0.0 for n in ("torso_pitch", "torso_roll", "torso_yaw"))  # the torso moved


def test_reach_not_reached_exits_1_with_the_truth(capsys):
    """Out of reach (1.5 m behind the robot): the controller stops at its step budget, exit status 1."""
    code, out, _ = run(capsys, "reach", "r_hand", "--xyz", "1.5", "0", "0", "--max-steps", "30", "--json")
    assert code == 1
    data = json.loads(out)
    assert not data["converged"] and data["steps"] == 30 and data["pos_error"] > 0.5
    chain = icub().chain("r_hand")
    q = np.array([data["q"][n] for n in chain.joint_names])
    assert np.linalg.norm(chain.fk(q)[:3, 3] - [1.5, 0.0, 0.0]) == pytest.approx(data["pos_error"])
    code, out, _ = run(capsys, "reach", "r_hand", "--xyz", "1.5", "0", "0", "--max-steps", "30")
    assert code == 1 and "did not converge after 30 steps" in out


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
        (["ik", "r_hand", "--xyz", "0", "0", "0", "--torso", "loose"], "invalid choice"),
        (["export", "stl"], "invalid choice"),
        (["export", "urdf", "--frame", "moon"], "invalid choice"),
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
    from icubkin.cli import report

    monkeypatch.setattr(report, "bench_dir", lambda: None)
    code, _, err = run(capsys, "bench", "--quick")
    assert code == 2 and "bench/" in err and err.count("\n") == 1
    calls = []
    import subprocess

    monkeypatch.undo()
    monkeypatch.setattr(subprocess, "call", lambda cmd, cwd=None: calls.append(cmd) or 0)
    if report.bench_dir() is None:
        pytest.skip("not a source tree")
    code, _, _ = run(capsys, "bench", "--quick", "--ik")
    assert code == 0 and calls and calls[0][1].endswith("bench_ik.py") and "--quick" in calls[0]


def test_bench_finds_the_checkout_from_its_working_folder_not_from_the_package_path(monkeypatch, tmp_path):
    from pathlib import Path

    from icubkin.cli import report

    repo = Path(__file__).resolve().parents[1]
    monkeypatch.setattr(report, "_source_of_install", lambda: None)
    monkeypatch.chdir(repo / "tests")
    assert report.bench_dir() == repo / "bench"
    monkeypatch.chdir(tmp_path)  # an installed package, run elsewhere: no benchmarks
    assert report.bench_dir() is None
    monkeypatch.setattr(report, "_source_of_install", lambda: repo)  # an editable install of the checkout
    assert report.bench_dir() == repo / "bench"


# --- export urdf|mjcf and the old names --------------------------------------------------------------
@pytest.mark.parametrize("argv", [["export", "urdf"], ["export-urdf"]], ids=["export urdf", "export-urdf"])
def test_export_urdf_writes_a_file_that_loads(tmp_path, capsys, argv):
    from icubkin import load_urdf

    out = tmp_path / "icub.urdf"
    code, text, _ = run(capsys, *argv, "--frame", "webots", "-o", str(out))
    assert code == 0 and text.startswith(f"wrote {out}: URDF") and "'webots'" in text
    tree = load_urdf(out)
    robot = icub(frame="webots")
    assert set(robot.joint_names) <= set(tree.joint_names) and "r_hand" in tree.segment_names
    q = robot.sample_q(seed=3)
    q_file = tree.q_from_dict(dict(zip(robot.joint_names, q)))
    np.testing.assert_allclose(tree.fk(q_file, "r_hand"), robot.fk(q, "r_hand"), rtol=0, atol=1e-9)


def test_export_and_its_aliases_write_the_same_text(tmp_path, capsys):
    for fmt in ("urdf", "mjcf"):
        a, b = tmp_path / f"a.{fmt}", tmp_path / f"b.{fmt}"
        assert run(capsys, "export", fmt, "--floating-base", "-o", str(a))[0] == 0
        assert run(capsys, f"export-{fmt}", "--floating-base", "-o", str(b))[0] == 0
        assert a.read_text() == b.read_text() and len(a.read_text()) > 10_000
        code, text, _ = run(capsys, "export", fmt, "--floating-base")  # no -o: the file on standard output
        assert code == 0 and text == a.read_text()


def test_export_urdf_of_an_ikin_version_keeps_its_name_and_mimic_joints(tmp_path, capsys):
    from icubkin import read_urdf

    out = tmp_path / "v25.urdf"
    assert run(capsys, "export", "urdf", "--version", "v2.5", "-o", str(out))[0] == 0
    m = read_urdf(out)
    assert m.name == "iCub_v2.5" and "l_eye_pan" in m.tree.joint_names


@pytest.mark.parametrize(
    "argv, message",
    [
        (["export", "mjcf", "--webots", "printed", "--floating-base"], "--floating-base"),
        (["export", "urdf", "--webots", "printed", "--version", "v2"], "exclusive"),
        (["export", "mjcf", "--no-geometry"], "--no-geometry is for urdf"),
        (["export-urdf", "-o", "/nonexistent-dir/x/y.urdf"], "cannot write"),
    ],
)
def test_export_bad_combinations_exit_2_with_one_line(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.startswith("icubkin: error:") and message in err and err.count("\n") == 1, err
