"""The web viewer (``icubkin view``): the page in headless Chromium shows the robot, the Python API
solves IK like a drag does, the callback viser calls on a drag solves IK at the dragged pose, and the
server listens on 127.0.0.1 only by default.

Without chromium the browser test skips, unless the environment variable CI is set: then it fails.
No traffic leaves this machine: the page is loaded from 127.0.0.1, the bound address is read from
/proc/net/tcp*, and the non-loopback check connects to this machine's own address.
"""

import os
import shutil
import socket
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

viser = pytest.importorskip("viser", reason="the viewer needs viser (pip install 'icubkin[viewer]')")

from icubkin.errors import UnknownNameError  # noqa: E402
from icubkin.viz.viewer import Viewer, _wxyz, limb_groups  # noqa: E402

SHOT = Path("/tmp/icubkin_viewer.png")

#: ``{id(transform controls handle): [callbacks]}`` registered through viser's public ``on_update``
#: while the module's viewer was built: what viser calls when the control is dragged in the browser.
REGISTERED: dict[int, list] = {}


@pytest.fixture(scope="module")
def viewer():
    real = viser.TransformControlsHandle.on_update

    def spy(handle, func):
        REGISTERED.setdefault(id(handle), []).append(func)
        return real(handle, func)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(viser.TransformControlsHandle, "on_update", spy)
        v = Viewer(port=0)
    yield v
    v.close()


def _chromium() -> str:
    for name in ("/usr/bin/chromium", "chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    msg = "chromium is not installed (apt-get install -y chromium)"
    if os.environ.get("CI"):
        pytest.fail(msg + "; CI is set, so this is a failure")
    pytest.skip(msg + "; set CI to make this a failure")


def _screenshot(chromium: str, url: str, png: Path) -> np.ndarray:
    from PIL import Image

    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [
                chromium,
                "--headless",
                "--no-sandbox",
                "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader",
                "--disable-gpu-sandbox",
                "--disable-quic",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                f"--user-data-dir={profile}",
                "--virtual-time-budget=15000",
                "--window-size=1280,800",
                f"--screenshot={png}",
                url,
            ],
            capture_output=True,
            timeout=120,
            check=False,
        )
    assert png.exists(), f"chromium wrote no screenshot of {url}"
    return np.asarray(Image.open(png).convert("RGB"), dtype=np.int16)


def _colourful(img: np.ndarray) -> np.ndarray:
    """Pixels with a clear hue (the limbs' colours; the grid, background and panel are greys)."""
    return (img.max(axis=2) - img.min(axis=2)) > 60


@pytest.mark.slow
def test_the_page_shows_the_robot(viewer, tmp_path):
    chromium = _chromium()
    shown = _screenshot(chromium, viewer.url, tmp_path / "robot.png")
    shutil.copy(tmp_path / "robot.png", SHOT)
    viewer.set_robot_visible(False)
    for h in viewer._controls.values():
        h.visible = False
    try:
        hidden = _screenshot(chromium, viewer.url, tmp_path / "hidden.png")
    finally:
        viewer.set_robot_visible(True)
        for h in viewer._controls.values():
            h.visible = True
    scene = np.s_[160:, :930]  # below the toast, left of the control panel
    changed = np.abs(shown[scene] - hidden[scene]).max(axis=2) > 40
    assert changed.sum() > 5000, f"only {changed.sum()} pixels differ with the robot hidden: a blank scene?"
    assert _colourful(shown[scene]).sum() > 3000, "the limbs' colours are missing"
    assert _colourful(hidden[scene]).sum() < 500, "coloured pixels without the robot"
    # the robot is within the scene area: coloured pixels spread over a large vertical extent
    rows = np.nonzero(_colourful(shown[scene]).any(axis=1))[0]
    assert rows.max() - rows.min() > 300


def test_move_target_solves_ik_and_moves_the_robot(viewer):
    viewer.reset()
    q_before = viewer.q
    T = viewer.target("r_hand")
    T[:3, 3] += [-0.06, 0.04, 0.08]  # forward, to the right, up
    res = viewer.move_target("r_hand", T)
    assert res.success and res.reason == "converged"
    q = viewer.q
    np.testing.assert_allclose(q, res.q, atol=1e-12)
    assert np.linalg.norm(viewer.robot.fk(q, "r_hand")[:3, 3] - T[:3, 3]) < 1e-5
    moved = [n for n, a, b in zip(viewer.robot.joint_names, q_before, q) if abs(a - b) > 1e-6]
    assert moved and all(n.startswith("r_") for n in moved), moved  # torso frozen by default
    i, slider = viewer._sliders["r_elbow"]
    assert slider.value == pytest.approx(np.rad2deg(q[i]), abs=1e-3)
    assert viewer._q_text.value.count(",") == viewer.robot.nq - 1
    # the full pose with the torso free
    T2 = viewer.robot.fk(q, "l_hand")
    T2[:3, 3] += [-0.03, -0.02, 0.03]
    res2 = viewer.move_target("l_hand", T2, torso="free", position_only=False)
    assert res2.success
    T_now = viewer.robot.fk(viewer.q, "l_hand")
    assert np.linalg.norm(T_now[:3, 3] - T2[:3, 3]) < 1e-5 and res2.rot_error < 1e-4


def _drag(viewer, tip: str, T: np.ndarray, phase: str = "update") -> None:
    """What viser does when the browser drags ``tip``'s control to ``T``: set the handle's pose, then
    call every callback registered on it with a TransformControlsEvent whose target is the handle."""
    h = viewer._controls[tip]
    callbacks = REGISTERED.get(id(h), [])
    assert callbacks, f"no on_update callback registered on {tip}'s transform control"
    h.position = tuple(T[:3, 3])
    h.wxyz = tuple(_wxyz(T))
    event = viser.TransformControlsEvent(client=None, client_id=None, target=h, phase=phase)
    for cb in callbacks:
        cb(event)


def test_dragging_a_target_calls_the_registered_callback_which_solves_ik(viewer):
    viewer.reset()
    assert set(viewer.tips) == {"r_hand", "l_hand", "r_foot", "l_foot"}
    assert all(REGISTERED.get(id(viewer._controls[t])) for t in viewer.tips)
    q_before = viewer.q
    T = viewer.target("r_hand")
    T[:3, 3] += [-0.05, 0.03, 0.06]  # forward, to the right, up
    # grabbing the control (phase "start", the pose unchanged) solves nothing
    _drag(viewer, "r_hand", viewer.target("r_hand"), phase="start")
    np.testing.assert_array_equal(viewer.q, q_before)
    viewer._status.content = "before the drag"
    _drag(viewer, "r_hand", T)
    res = viewer.last_result["r_hand"]
    assert res.success
    hand = viewer.robot.fk(viewer.q, "r_hand")[:3, 3]
    assert np.linalg.norm(hand - T[:3, 3]) < 1e-5
    assert viewer._status.content != "before the drag"
    assert viewer._status.content.startswith("**r_hand**: reached") and "torso frozen" in viewer._status.content
    assert tuple(viewer._marker["r_hand"].color) == (40, 200, 80)
    moved = [n for n, a, b in zip(viewer.robot.joint_names, q_before, viewer.q) if abs(a - b) > 1e-6]
    assert moved and all(n.startswith("r_") for n in moved), moved  # torso frozen by default
    i, slider = viewer._sliders["r_elbow"]
    assert slider.value == pytest.approx(np.rad2deg(viewer.q[i]), abs=1e-3)
    # the release (phase "end") a little further on: solved too, from where the drag left the robot
    T_end = T.copy()
    T_end[:3, 3] += [0.0, 0.0, 0.01]
    _drag(viewer, "l_hand", viewer.target("l_hand"))  # another tip's control leaves r_hand alone
    assert np.linalg.norm(viewer.robot.fk(viewer.q, "r_hand")[:3, 3] - T[:3, 3]) < 1e-5
    _drag(viewer, "r_hand", T_end, phase="end")
    assert np.linalg.norm(viewer.robot.fk(viewer.q, "r_hand")[:3, 3] - T_end[:3, 3]) < 1e-5
    # an unreachable drag: the callback shows it
    T_far = T.copy()
    T_far[:3, 3] += [-1.0, 0.0, 0.0]
    _drag(viewer, "r_hand", T_far)
    assert "not reached" in viewer._status.content
    assert tuple(viewer._marker["r_hand"].color) == (230, 30, 30)
    viewer.reset()


def test_torso_mode_is_checked(viewer):
    viewer.reset()
    T0 = viewer.target("r_hand")
    T = T0.copy()
    T[:3, 3] += [-0.02, 0.0, 0.02]
    with pytest.raises(UnknownNameError, match="frozen"):
        viewer.move_target("r_hand", T, torso="loose")
    np.testing.assert_allclose(viewer.target("r_hand"), T0, atol=1e-9)  # nothing moved
    res = viewer.move_target("r_hand", T, torso="free")
    assert res.success and "torso free" in viewer._status.content


def test_unreachable_target_is_shown_as_such(viewer):
    viewer.reset()
    T = viewer.target("r_hand")
    T[:3, 3] += [-1.0, 0.0, 0.0]
    res = viewer.move_target("r_hand", T)
    assert not res.success and res.pos_error > 0.5
    assert tuple(viewer._marker["r_hand"].color) == (230, 30, 30)
    assert "not reached" in viewer._status.content and str(res.reason) in viewer._status.content
    assert np.all(np.isfinite(viewer.q))
    viewer.reset()
    assert tuple(viewer._marker["r_hand"].color) != (230, 30, 30)


def test_circle_and_sliders(viewer):
    viewer.reset()
    results = viewer.run_circle(n=8, delay=0)
    assert len(results) == 8 and all(r.success for r in results)
    assert "8/8" in viewer._status.content
    i, slider = viewer._sliders["l_elbow"]
    slider.value = 45.0  # as if dragged in the browser
    assert viewer.q[i] == pytest.approx(np.deg2rad(45.0))
    viewer.set_q({"l_elbow": 10.0})  # clipped into the limits
    assert viewer.q[i] == pytest.approx(viewer.robot.upper[i])


def test_groups_cover_every_joint(robot):
    groups = limb_groups(robot)
    assert list(groups) == ["torso", "right arm", "left arm", "right leg", "left leg", "head"]
    assert sorted(sum(groups.values(), [])) == sorted(robot.joint_names)
    assert groups["torso"] == ["torso_pitch", "torso_roll", "torso_yaw"]


def _listening(port: int) -> set[str]:
    """Local addresses of the LISTEN sockets on ``port`` (Linux /proc/net/tcp and tcp6)."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            addr, p = local.split(":")
            if state != "0A" or int(p, 16) != port:
                continue
            if len(addr) == 8:
                found.add(socket.inet_ntop(socket.AF_INET, bytes.fromhex(addr)[::-1]))
            else:
                raw = b"".join(bytes.fromhex(addr[i : i + 8])[::-1] for i in range(0, 32, 8))
                found.add(socket.inet_ntop(socket.AF_INET6, raw))
    return found


def _own_address() -> str | None:
    """This machine's non-loopback IPv4 address, if any (a UDP connect sends nothing)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.connect(("10.254.254.254", 1))
        addr = s.getsockname()[0]
    except OSError:
        return None
    finally:
        s.close()
    return None if addr.startswith("127.") or addr == "0.0.0.0" else addr


def test_listens_on_loopback_only_by_default(viewer):
    assert viewer.host == "127.0.0.1" and viewer.url.startswith("http://127.0.0.1:")
    if Path("/proc/net/tcp").exists():
        assert _listening(viewer.port) == {"127.0.0.1"}
    with socket.create_connection(("127.0.0.1", viewer.port), timeout=2):
        pass
    own = _own_address()
    if own is not None:
        with pytest.raises(OSError):
            socket.create_connection((own, viewer.port), timeout=2).close()
