"""``icubkin view --model NAME --whole-body``: dragging with the whole-body IK, checked without a browser.

Dragging a hand keeps both feet where they were and the CoM's projection inside the support polygon
(with the margin); dragging the CoM moves it there when that is inside; dragging a foot up takes it
out of the polygon, so the CoM must then stay over the other foot.
"""

import numpy as np
import pytest

pytest.importorskip("viser", reason="the viewer needs viser (pip install 'icubkin[viewer]')")
pytest.importorskip("icub_models", reason="the official models need icub-models")
pytest.importorskip("trimesh", reason="the meshes are read with trimesh")

from icubkin.viz.official_scene import OfficialViewer  # noqa: E402
from icubkin.wholebody import stability_margin, support_polygon  # noqa: E402


@pytest.fixture()
def viewer():
    v = OfficialViewer("iCubGazeboV2_5", port=0, whole_body=True)
    yield v
    v.close()


def _margin(wbd, feet):
    poly = support_polygon([wbd.soles[{"l_sole": "l_foot", "r_sole": "r_foot"}[f]] for f in feet],
                           [wbd.tree.fk(wbd.q, {"l_sole": "l_foot", "r_sole": "r_foot"}[f]) for f in feet])  # fmt: skip
    return stability_margin(wbd.tree.com(wbd.q), poly)


def test_dragging_a_hand_keeps_the_feet_and_the_com_inside(viewer):
    wbd = viewer.whole_body
    feet0 = {f: wbd.tree.fk(wbd.q, f) for f in ("l_sole", "r_sole")}
    hand0 = wbd.tree.fk(wbd.q, "r_hand")
    for step in range(1, 9):  # pull the right hand forward (-x) and up, 5 cm at a time
        T = hand0.copy()
        T[:3, 3] += step * np.array([-0.05, 0.0, 0.02])
        res = viewer.whole_body.drag("r_hand", T)
        for f, T0 in feet0.items():
            np.testing.assert_allclose(wbd.tree.fk(wbd.q, f), T0, atol=1e-4)
        # the QP holds the margin to first order: 10 um is the linearisation's second-order error
        assert _margin(wbd, ("l_sole", "r_sole")) >= wbd.margin - 1e-5
        assert res.violation <= 1e-5
    moved = (wbd.tree.fk(wbd.q, "r_hand")[:3, 3] - hand0[:3, 3]) @ np.array([-1.0, 0.0, 0.0])
    assert moved > 0.15  # the hand went well forward
    # the scene shows it: the displayed CoM is the tree's CoM
    np.testing.assert_allclose(viewer.scene.com, wbd.tree.com(wbd.q), atol=1e-9)


def test_dragging_the_com_moves_it_and_never_outside(viewer):
    wbd = viewer.whole_body
    c0 = wbd.tree.com(wbd.q)
    T = np.eye(4)
    T[:3, 3] = c0 + [0.0, -0.04, -0.03]  # towards the left foot and down: reachable
    res = wbd.drag("com", T)
    assert res.success and np.linalg.norm(wbd.tree.com(wbd.q) - T[:3, 3]) < 1e-4
    T[:3, 3] = c0 + [0.0, -0.30, 0.0]  # far beyond the left foot: refused, the CoM stops inside
    res = wbd.drag("com", T)
    assert not res.success
    assert _margin(wbd, ("l_sole", "r_sole")) >= wbd.margin - 1e-5


def test_lifting_a_foot_leaves_the_com_over_the_other(viewer):
    wbd = viewer.whole_body
    T = wbd.tree.fk(wbd.q, "r_sole")
    for dz in (0.01, 0.02, 0.03, 0.04):
        up = T.copy()
        up[2, 3] += dz
        wbd.drag("r_sole", up)
    assert wbd.tree.fk(wbd.q, "r_sole")[2, 3] > 0.02  # the foot rose
    np.testing.assert_allclose(wbd.tree.fk(wbd.q, "l_sole"), wbd.feet["l_sole"], atol=1e-4)
    assert _margin(wbd, ("l_sole",)) >= -1e-6  # the CoM over the left foot alone
    assert viewer.scene.contacts == ("l_foot",)


def test_unknown_handle_is_refused(viewer):
    with pytest.raises(ValueError, match="unknown handle"):
        viewer.whole_body.drag("nose", np.eye(4))
