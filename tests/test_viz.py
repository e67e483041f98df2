"""The skeleton drawings (icubkin.viz): projections, handedness, PNGs that are not blank, errors, other trees."""

import inspect
import subprocess
import sys

import numpy as np
import pytest

import icubkin
from icubkin import Joint, Segment, Tree, spatial
from icubkin.errors import IcubkinError, ShapeError, UnknownNameError
from icubkin.viz import (
    VIEWS,
    UnknownViewError,
    draw_skeleton,
    draw_views,
    project,
    save_figure,
    screen_coordinates,
    skeleton_geometry,
)

REACH = {"r_shoulder_pitch": -1.0, "r_elbow": 1.2}
# where the viewer of each 2-D view stands, as a direction in the iCub root frame
VIEWER = {"front": [-1.0, 0.0, 0.0], "side": [0.0, 1.0, 0.0], "top": [0.0, 0.0, 1.0]}


@pytest.fixture(scope="module")
def mpl():
    return pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def poses(robot):
    return {"q0": np.zeros(robot.nq), "reach": robot.q_from_dict(REACH)}


def line(ax, gid):
    found = [ln for ln in ax.lines if ln.get_gid() == gid]
    assert len(found) == 1, f"expected one line with gid {gid!r}, found {len(found)}"
    return found[0]


def display_xy(ax, xy):
    """Pixel position (x to the right, y up) of data point xy on a rendered 2-D Axes."""
    ax.figure.canvas.draw()
    return ax.transData.transform(np.asarray(xy, dtype=float))


def coloured_pixels(path):
    """Mask of the PNG's saturated pixels: the skeleton's colours (a blank Axes, all greys, has none)."""
    import matplotlib.image as mpimg

    img = mpimg.imread(path)[..., :3]
    return img.max(axis=-1) - img.min(axis=-1) > 0.25


def assert_not_blank(path, fraction=0.005, height=0.0):
    mask = coloured_pixels(path)
    assert mask.mean() > fraction, f"{path}: only {mask.mean():.2%} of the pixels are drawn in colour"
    rows = np.flatnonzero(mask.any(axis=1))
    assert (rows[-1] - rows[0]) / mask.shape[0] > height, f"{path}: the drawing is too short"


def small_tree():
    """A torso with two 2-link arms (one prismatic tool) and a fixed camera: not an iCub."""
    tree = Tree("base")
    tree = tree.add_segment(
        Segment("body", Joint.rot_z("spin", lower=-3, upper=3), spatial.translation(0, 0, 0.4)), "base"
    )
    for side, y in (("left", 0.2), ("right", -0.2)):
        tree = tree.add_chain(
            [
                Segment(
                    f"{side}_upper",
                    Joint.revolute(f"{side}_shoulder", (0, 1, 0), origin=(0, y, 0)),
                    spatial.translation(0, y, -0.25),
                ),
                Segment(
                    f"{side}_tool",
                    Joint.prismatic(f"{side}_slide", (0, 0, -1), lower=0, upper=0.1),
                    spatial.translation(0, 0, -0.1),
                ),
            ],
            "body",
        )
    return tree.add_segment(Segment("camera", None, spatial.translation(-0.05, 0, 0.1)), "body")


# --- projections (no matplotlib needed) --------------------------------------------------------


def test_importing_icubkin_and_viz_does_not_import_matplotlib():
    code = "import sys, icubkin, icubkin.viz; assert 'matplotlib' not in sys.modules, 'matplotlib imported'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_geometry_and_projection_never_import_matplotlib():
    # the skeleton computed and projected, and the browser viewer's module imported: still no matplotlib,
    # and viz never reaches up into report
    code = (
        "import sys, numpy as np, icubkin\n"
        "from icubkin.viz.geometry import skeleton_geometry\n"
        "from icubkin.viz.projection import project\n"
        "import icubkin.viz.viewer\n"
        "robot = icubkin.icub()\n"
        "g = skeleton_geometry(robot, np.zeros(robot.nq))\n"
        "assert project(g.points(), 'front').shape == (len(g.points()), 2)\n"
        "assert 'matplotlib' not in sys.modules, 'matplotlib imported'\n"
        "assert not [m for m in sys.modules if m.startswith('icubkin.report')], 'report imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
    # not even lazily: the geometry and projection modules' sources never mention an import of it
    import icubkin.viz.geometry as geometry
    import icubkin.viz.projection as projection

    for mod in (geometry, projection):
        src = inspect.getsource(mod)
        assert "import matplotlib" not in src and "from matplotlib" not in src, mod.__name__


def test_the_package_keeps_its_public_names():
    import icubkin.viz as viz

    for name in (
        "DEFAULT_HIGHLIGHT",
        "VIEWS",
        "JointMark",
        "SkeletonGeometry",
        "UnknownViewError",
        "draw_skeleton",
        "draw_views",
        "project",
        "save_figure",
        "screen_coordinates",
        "skeleton_geometry",
    ):
        assert name in viz.__all__ and getattr(viz, name) is not None, name
    assert set(viz.__all__) <= set(dir(viz))


def test_projections_are_the_right_coordinates():
    p = np.array([[0.1, 0.2, 0.3], [-1.0, -2.0, -3.0]])
    np.testing.assert_array_equal(project(p, "front"), [[0.2, 0.3], [-2.0, -3.0]])  # (y, z)
    np.testing.assert_array_equal(project(p, "side"), [[0.1, 0.3], [-1.0, -3.0]])  # (x, z)
    np.testing.assert_array_equal(project(p, "top"), [[0.2, 0.1], [-2.0, -1.0]])  # (y, x)
    # as the viewer sees them: (right, up)
    np.testing.assert_array_equal(screen_coordinates(p[0], "front"), [-0.2, 0.3])
    np.testing.assert_array_equal(screen_coordinates(p[0], "side"), [-0.1, 0.3])
    np.testing.assert_array_equal(screen_coordinates(p[0], "top"), [-0.2, 0.1])
    assert project(np.zeros((4, 5, 3)), "top").shape == (4, 5, 2)
    with pytest.raises(ShapeError):
        project(np.zeros(2), "front")
    with pytest.raises(ValueError, match="3d"):
        project(p, "3d")


@pytest.mark.parametrize("view", ["front", "side", "top"])
def test_each_view_is_an_honest_orthographic_view(view):
    # right x up must point at the viewer: a mirror image would point away
    right, up = screen_coordinates(np.eye(3), view).T
    np.testing.assert_array_equal(np.cross(right, up), VIEWER[view])


def test_front_view_puts_the_right_hand_on_the_viewers_left(robot, poses):
    for q in poses.values():
        geo = skeleton_geometry(robot, q)
        r = screen_coordinates(geo.tips["r_hand"], "front")
        l_ = screen_coordinates(geo.tips["l_hand"], "front")
        assert r[0] < 0 < l_[0]
        assert screen_coordinates(geo.tips["r_foot"], "front")[0] < screen_coordinates(geo.tips["l_foot"], "front")[0]
    # side view from the robot's right: the face (eyes, reaching hand) on the viewer's right
    geo = skeleton_geometry(robot, poses["reach"])
    assert screen_coordinates(geo.tips["r_eye"], "side")[0] > screen_coordinates(geo.root, "side")[0]
    assert screen_coordinates(geo.tips["r_hand"], "side")[0] > 0.2


def test_geometry_follows_fk(robot, poses):
    q = poses["reach"]
    geo = skeleton_geometry(robot, q)
    T = robot.fk_all(q)
    names = robot.segment_names
    links = dict(geo.links)
    assert set(links) <= set(names)
    for k, n in enumerate(names):
        np.testing.assert_allclose(geo.tips[n], T[k, :3, 3], atol=1e-12)
        if n in links:
            np.testing.assert_allclose(links[n][-1], T[k, :3, 3], atol=1e-12)
            parent = robot.parent_of(n)
            start = np.zeros(3) if parent == robot.base_name else T[names.index(parent), :3, 3]
            np.testing.assert_allclose(links[n][0], start, atol=1e-12)
    # every moving joint is marked, its axis a unit vector through a point on the joint's axis
    assert [j.name for j in geo.joints] == list(robot.joint_names)
    for j in geo.joints:
        assert np.isclose(np.linalg.norm(j.axis), 1.0)
    # the shoulder pitch axis (declared through the chest) passes through the shoulder
    sp = next(j for j in geo.joints if j.name == "r_shoulder_pitch")
    d = geo.tips["r_shoulder_pitch"] - sp.position
    assert np.linalg.norm(d - (d @ sp.axis) * sp.axis) < 1e-9
    # the head's sphere holds the eyes
    c, r = geo.head
    assert all(np.linalg.norm(geo.tips[e] - c) < r for e in ("r_eye", "l_eye", "head"))


def test_segments_are_the_links_pieces(robot, poses):
    geo = skeleton_geometry(robot, poses["reach"])
    owners, pieces = geo.segments()
    assert pieces.shape == (len(owners), 2, 3) == (sum(len(p) - 1 for _, p in geo.links), 2, 3)
    k = 0
    for name, poly in geo.links:
        for a, b in zip(poly[:-1], poly[1:], strict=True):
            assert owners[k] == name
            np.testing.assert_array_equal(pieces[k], [a, b])
            k += 1
    np.testing.assert_array_equal(geo.joint_positions(), [j.position for j in geo.joints])


def test_end_effectors(robot):
    from icubkin.viz import DEFAULT_HIGHLIGHT, end_effectors

    assert end_effectors(robot) == list(DEFAULT_HIGHLIGHT)
    assert end_effectors(robot, "r_hand") == ["r_hand"] and end_effectors(robot, None) == []
    assert sorted(end_effectors(small_tree())) == ["camera", "left_tool", "right_tool"]
    with pytest.raises(UnknownNameError):
        end_effectors(robot, ("r_hnad",))


def test_unknown_view_is_a_clear_value_error(robot, poses):
    with pytest.raises(UnknownViewError) as info:
        draw_skeleton(robot, poses["q0"], view="fornt")
    err = info.value
    assert isinstance(err, ValueError) and isinstance(err, IcubkinError)
    for v in VIEWS:
        assert repr(v) in str(err)
    assert "did you mean 'front'" in str(err)
    with pytest.raises(ValueError, match="valid views"):
        draw_views(robot, poses["q0"], views=("front", "back"))
    with pytest.raises(ValueError, match="valid views"):
        project(np.zeros(3), "bottom")


def test_bad_inputs(robot, mpl):
    with pytest.raises(ShapeError):
        draw_skeleton(robot, np.zeros(3))
    with pytest.raises(UnknownNameError):
        draw_skeleton(robot, np.zeros(robot.nq), highlight=("r_hnad",))
    with pytest.raises(ShapeError):
        draw_skeleton(robot, np.zeros(robot.nq), targets=np.zeros((2, 2)))
    ax = draw_skeleton(robot, np.zeros(robot.nq), view="front")
    with pytest.raises(ValueError, match="3d"):
        draw_skeleton(robot, np.zeros(robot.nq), ax, view="3d")


# --- drawings ------------------------------------------------------------------------------------


@pytest.mark.parametrize("pose", ["q0", "reach"])
@pytest.mark.parametrize("view", VIEWS)
def test_every_view_renders_a_non_blank_png(robot, poses, mpl, tmp_path, view, pose):
    q = poses[pose]
    ax = draw_skeleton(robot, q, view=view, title=f"{view}, {pose}", targets=[robot.fk(q, "r_hand")[:3, 3]])
    path = save_figure(ax.figure, tmp_path / f"{view}_{pose}.png", dpi=100)
    assert path.exists() and path.stat().st_size > 15_000
    # the skeleton is drawn in colour, over most of the image's height where the robot stands tall
    assert_not_blank(path, 0.005, 0.5 if view in ("front", "side") else 0.2)
    # one line per drawn segment, and the end-effectors
    gids = {ln.get_gid() for ln in ax.lines}
    assert {"link:r_elbow", "link:l_knee", "link:neck_pitch", "link:head", "joints", "axes", "root", "targets"} <= gids
    assert {f"effector:{n}" for n in ("r_hand", "l_hand", "r_foot", "l_foot", "head", "r_eye", "l_eye")} <= gids


@pytest.mark.parametrize("view", ["front", "side", "top"])
def test_plotted_data_are_the_projections(robot, poses, mpl, view):
    q = poses["reach"]
    ax = draw_skeleton(robot, q, view=view)
    geo = skeleton_geometry(robot, q)
    for name, pts in geo.links:
        np.testing.assert_allclose(np.column_stack(line(ax, f"link:{name}").get_data()), project(pts, view))
    np.testing.assert_allclose(
        np.column_stack(line(ax, "effector:r_hand").get_data())[0], project(robot.fk(q, "r_hand")[:3, 3], view)
    )
    assert ax.get_aspect() == 1.0
    assert "(iCub root frame)" in ax.get_xlabel() and "[m]" in ax.get_ylabel()


def test_rendered_front_view_shows_the_right_hand_on_the_left(robot, poses, mpl):
    for q in poses.values():
        ax = draw_skeleton(robot, q, view="front")
        r = display_xy(ax, line(ax, "effector:r_hand").get_xydata()[0])
        l_ = display_xy(ax, line(ax, "effector:l_hand").get_xydata()[0])
        head = display_xy(ax, line(ax, "effector:head").get_xydata()[0])
        foot = display_xy(ax, line(ax, "effector:r_foot").get_xydata()[0])
        assert r[0] < head[0] < l_[0]  # the robot's right hand on the viewer's left
        assert head[1] > r[1] > foot[1]  # head up, feet down
        assert ax.get_xlabel().startswith("y [m]")


def test_rendered_side_and_top_views_face_the_right_way(robot, poses, mpl):
    q = poses["reach"]
    side = draw_skeleton(robot, q, view="side")
    hand, root = (display_xy(side, line(side, g).get_xydata()[0]) for g in ("effector:r_hand", "root"))
    assert hand[0] > root[0]  # the reaching hand (in front, -x) on the viewer's right
    top = draw_skeleton(robot, q, view="top")
    hand, root, rf, lf = (
        display_xy(top, line(top, g).get_xydata()[0])
        for g in ("effector:r_hand", "root", "effector:r_foot", "effector:l_foot")
    )
    assert hand[1] < root[1]  # the face at the bottom (a plan view drawn above the front view)
    assert rf[0] < lf[0]  # same left-right as the front view


def test_draw_views_overlays_two_poses_with_a_legend(robot, poses, mpl, tmp_path):
    fig = draw_views(
        robot,
        poses["reach"],
        q_second=poses["q0"],
        labels=("reaching", "q = 0"),
        views=("front", "side", "top", "3d"),
        title="iCub",
        targets=[robot.fk(poses["reach"], "r_hand")],
    )
    assert len(fig.axes) == 4
    assert fig.axes[3].name == "3d"
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert texts[:2] == ["reaching", "q = 0"] and "end-effectors" in texts and "targets" in texts
    # the second pose is drawn (lighter) under the first: two lines per segment
    assert sum(ln.get_gid() == "link:r_elbow" for ln in fig.axes[0].lines) == 2
    # one scale: the front and side views show the same z range, front and top the same y range
    assert fig.axes[0].get_ylim() == pytest.approx(fig.axes[1].get_ylim())
    assert fig.axes[0].get_xlim() == pytest.approx(fig.axes[2].get_xlim())
    path = save_figure(fig, tmp_path / "sub" / "views")
    assert path.suffix == ".png" and path.stat().st_size > 30_000
    assert_not_blank(path, 0.005, 0.5)


def test_frames_and_pose_targets(robot, poses, mpl):
    q = poses["q0"]
    T = robot.fk(q, "r_hand")
    ax = draw_skeleton(
        robot,
        q,
        view="side",
        show_frames=True,
        show_axes=False,
        targets=np.stack([T, spatial.translation(-0.2, 0.1, 0.1)]),
    )
    gids = {ln.get_gid() for ln in ax.lines}
    assert {"frames:x", "frames:y", "frames:z", "targets", "targets:x"} <= gids and "axes" not in gids
    expected = project(np.array([T[:3, 3], [-0.2, 0.1, 0.1]]), "side")
    np.testing.assert_allclose(line(ax, "targets").get_xydata(), expected)


def test_a_small_hand_built_tree(mpl, tmp_path):
    tree = small_tree()
    q = np.array([0.3, 0.5, 0.05, -0.4, 0.1])
    assert tree.joint_names == ("spin", "left_shoulder", "left_slide", "right_shoulder", "right_slide")
    geo = skeleton_geometry(tree, q)
    assert geo.head is None
    for view in VIEWS:
        ax = draw_skeleton(tree, q, view=view, frame_name="base")
        gids = {ln.get_gid() for ln in ax.lines}
        # the iCub's names are absent: the leaves are the end-effectors
        assert {"effector:left_tool", "effector:right_tool", "effector:camera"} <= gids
        assert {"axes", "axes:prismatic", "link:body", "link:left_upper"} <= gids
        if view != "3d":
            assert ax.get_xlabel().endswith("[m] (base)")
            np.testing.assert_allclose(
                line(ax, "effector:left_tool").get_xydata()[0], project(tree.fk(q, "left_tool")[:3, 3], view)
            )
        path = save_figure(ax.figure, tmp_path / f"small_{view}.png", dpi=80)
        assert_not_blank(path, 0.002)
    fig = draw_views(tree, q, q_second=np.zeros(tree.nq), frame_name="base", highlight=("camera",))
    assert {ln.get_gid() for ln in fig.axes[0].lines} >= {"effector:camera"}
    save_figure(fig, tmp_path / "small_views.png", dpi=80)


def test_floating_base_skips_the_virtual_segments(mpl):
    robot = icubkin.icub(floating_base=True)
    q = robot.q_from_dict({"base_x": 0.5, "base_z": 0.6, "base_yaw": 0.3, **REACH})
    geo = skeleton_geometry(robot, q)
    links = dict(geo.links)
    assert not {"base_x", "base_y", "base_z", "base_yaw", "base_pitch", "root"} & set(links)
    assert "base_roll" not in [j.name for j in geo.joints] and len(geo.joints) == robot.nq - 6
    np.testing.assert_allclose(geo.root, [0.5, 0.0, 0.6], atol=1e-12)
    np.testing.assert_allclose(links["torso_pitch"][0], geo.root, atol=1e-12)
    np.testing.assert_allclose(links["r_hip_pitch"][0], geo.root, atol=1e-12)
    ax = draw_skeleton(robot, q, view="front", frame_name="world")
    np.testing.assert_allclose(line(ax, "root").get_xydata()[0], project(geo.root, "front"))
    np.testing.assert_allclose(
        line(ax, "effector:r_hand").get_xydata()[0], project(robot.fk(q, "r_hand")[:3, 3], "front")
    )


def test_q_as_a_mapping(robot, mpl):
    ax = draw_skeleton(robot, REACH, view="side")
    np.testing.assert_allclose(
        line(ax, "effector:r_hand").get_xydata()[0],
        project(robot.fk(robot.q_from_dict(REACH), "r_hand")[:3, 3], "side"),
    )


def test_a_chain_draws_too(robot, mpl):
    arm = robot.chain("r_hand")
    q = arm.q_from_dict({"r_elbow": 1.2})
    ax = draw_skeleton(arm, q, view="side")
    np.testing.assert_allclose(line(ax, "effector:r_hand").get_xydata()[0], project(arm.fk(q)[:3, 3], "side"))
    assert "link:r_elbow" in {ln.get_gid() for ln in ax.lines}
