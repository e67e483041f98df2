"""``icubkin view --version v2 --gaze``: the iCub looks at a ball dragged in the viewer (no browser)."""

import numpy as np
import pytest

pytest.importorskip("viser", reason="the viewer needs viser (pip install 'icubkin[viewer]')")

from icubkin import gaze  # noqa: E402
from icubkin.viz.gaze_ball import GazeBall  # noqa: E402
from icubkin.viz.viewer import Viewer  # noqa: E402


@pytest.fixture()
def viewer():
    v = Viewer(version="v2", port=0)
    yield v
    v.close()


def test_the_eyes_fixate_the_ball_wherever_it_is_dragged(viewer):
    ball = GazeBall(viewer)
    q_before = viewer.q
    for point in ([-0.55, 0.10, 0.40], [-0.45, -0.12, 0.28], [-0.8, 0.0, 0.5]):
        res = ball.look(point)
        assert res.success, res.reason
        np.testing.assert_allclose(gaze.fixation_point(viewer.robot, viewer.q), point, atol=1e-3)
    moved = np.nonzero(np.abs(viewer.q - q_before) > 1e-12)[0]
    head = set(ball.head.neck) | set(
        np.nonzero([n.startswith(("eyes", "l_eye", "r_eye")) for n in viewer.robot.joint_names])[0]
    )
    assert set(moved) <= head  # only the neck and the eyes moved


def test_a_ball_behind_the_head_is_answered_honestly(viewer):
    ball = GazeBall(viewer)
    res = ball.look([0.5, 0.0, 0.35])  # behind the robot (the root frame's x points backward)
    assert not res.success and res.pos_error > 0.01 and "**not fixated**" in ball._status.content


def test_the_2008_model_is_refused():
    v = Viewer(version="2008", port=0)
    try:
        with pytest.raises(Exception, match="eye"):
            GazeBall(v)
    finally:
        v.close()


def test_the_cli_refuses_gaze_on_the_2008_model():
    import subprocess
    import sys

    r = subprocess.run(
        [sys.executable, "-m", "icubkin.cli", "view", "--gaze"], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 2 and "--version v1, v2 or v2.5" in r.stderr
