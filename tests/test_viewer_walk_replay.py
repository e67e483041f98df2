"""``icubkin view --replay DIR``: a walk log played back on the official iCub, checked without a browser.

The replay shows the log's measured robot (its root link where MuJoCo had it), every planned
footprint, and the measured and planned ZMP of the time shown; bad logs are refused with a reason.
"""

from __future__ import annotations

import importlib.util
import time

import numpy as np
import pytest

if importlib.util.find_spec("mujoco") is None:  # never importorskip: icubkin imports MuJoCo after choosing GL
    pytest.skip("MuJoCo is not installed", allow_module_level=True)
pytest.importorskip("viser", reason="the viewer needs viser (pip install 'icubkin[viewer]')")
pytest.importorskip("icub_models", reason="the official models need icub-models")
pytest.importorskip("trimesh", reason="the meshes are read with trimesh")

from icubkin.errors import IcubkinError  # noqa: E402
from icubkin.experiments import walk_files  # noqa: E402
from icubkin.experiments.walk import WalkExperiment, WalkSettings  # noqa: E402
from icubkin.viz.official_scene import OfficialViewer  # noqa: E402
from icubkin.viz.walk_replay import footprints, load_walk_log  # noqa: E402


@pytest.fixture(scope="module")
def log_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("walk_replay")
    run = WalkExperiment(WalkSettings(steps=2)).run()
    walk_files.save_log(run, out / "walk_log.npz")
    return out, run


@pytest.fixture()
def viewer(log_dir):
    v = OfficialViewer("iCubGazeboV2_5", port=0, replay=log_dir[0])
    yield v
    v.close()


def test_footprints_are_the_plans_resting_poses(log_dir):
    log = load_walk_log(log_dir[0])
    fps = footprints(log)
    # two steps: each foot's start, the first step's landing (left) and the second's (right)
    assert len(fps) == 4
    for fp in fps:
        assert fp.shape == (4, 2)
        sides = np.linalg.norm(np.roll(fp, -1, axis=0) - fp, axis=1)
        np.testing.assert_allclose(sorted(sides), [0.072, 0.072, 0.16, 0.16], atol=1e-9)  # the sole boxes
    centres = np.array([fp.mean(axis=0) for fp in fps])
    travel = np.ptp(centres[:, 0])  # the robot faces -x: the footprints spread along x by the steps
    assert 0.05 < travel < 0.25


def test_show_puts_the_robot_and_the_zmp_where_the_log_has_them(viewer, log_dir):
    rp, run = viewer.replay, log_dir[1]
    assert viewer.replay is not None and viewer.whole_body is None
    t = 0.5 * rp.duration
    k = rp.show(t)
    assert abs(rp.log["t"][k] - t) <= 1e-3 + 1e-9
    q = rp.log["q"][k]
    np.testing.assert_allclose(q, run.q[k])
    # the scene's CoM is the tree's at the log's q, in the world frame: the robot is drawn where it walked
    np.testing.assert_allclose(viewer.scene.com, rp.tree.com(q), atol=1e-9)
    # MuJoCo's CoM of the same state: the log holds one instant per row
    np.testing.assert_allclose(viewer.scene.com, run.com[k], atol=1e-9)
    zmp = rp.log["zmp"][k]
    if np.all(np.isfinite(zmp)):
        np.testing.assert_allclose(rp._zmp_now.position[:2], zmp, atol=1e-9)
    assert rp.show(1e9) == len(rp.log["t"]) - 1  # clipped to the run
    with pytest.raises(IcubkinError):
        rp.show(float("nan"))


def test_play_moves_through_the_log(viewer):
    rp = viewer.replay
    rp.show(0.0)
    rp.play(speed=2.0)
    time.sleep(0.4)
    rp.pause()
    assert not rp.playing and rp.row > 0


def test_bad_logs_are_refused(tmp_path, log_dir):
    with pytest.raises(IcubkinError, match="no walk log"):
        load_walk_log(tmp_path / "nothing")
    bad = tmp_path / "bad.npz"
    np.savez(bad, t=np.arange(3.0))
    with pytest.raises(IcubkinError, match="not an icubkin walk log"):
        load_walk_log(bad)
    with pytest.raises(IcubkinError, match="cannot be shown together"):
        OfficialViewer("iCubGazeboV2_5", port=0, whole_body=True, replay=log_dir[0])


def test_cli_refuses_a_folder_without_a_log(tmp_path, capsys):
    from icubkin.cli.main import main

    assert main(["view", "--replay", str(tmp_path)]) == 2
    assert "no walk log" in capsys.readouterr().err


def test_adjusted_footprints_and_pushes_are_drawn(tmp_path):
    """A log whose third footstep was moved and which records a push: the replay finds the moved
    footprint (where the foot landed) and the push's arrow (from the base, along the push, 2 cm per N s)."""
    from icubkin.sim.disturbances import Disturbances, parse_push
    from icubkin.viz.walk_replay import moved_footprints, push_arrows

    run = WalkExperiment(WalkSettings(steps=2, disturbances=Disturbances(pushes=(parse_push("1.0:20:0.1:90"),)))).run()
    walk_files.save_log(run, tmp_path / "walk_log.npz")
    log = load_walk_log(tmp_path)
    assert moved_footprints(log) == []  # a 20 N push moves no footstep
    arrows = push_arrows(log)
    assert arrows.shape == (1, 2, 3)
    d = arrows[0, 1] - arrows[0, 0]
    assert np.linalg.norm(d) == pytest.approx(0.02 * 20 * 0.1, rel=1e-6)
    assert d[1] < 0.0 and abs(d[0]) < 1e-6  # 90 deg: the robot's left, -y for the iCub facing -x
    log["steps_pose"] = log["steps_pose"].copy()
    log["steps_pose"][1][:2, 3] += [0.0, 0.05]
    moved = moved_footprints(log)
    assert len(moved) == 1 and moved[0].shape == (4, 2)
