"""Frame algebra: DH frames, conversions, inverse, composition, diff; batch shapes."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from icubkin import spatial
from icubkin.errors import InvalidFrameError, NonFiniteError, ShapeError

BATCHES = [(), (1,), (3, 1, 2)]
angles = st.floats(-np.pi, np.pi, allow_nan=False)
finite = st.floats(-10, 10, allow_nan=False, allow_infinity=False)


def random_frames(shape, seed=0):
    rng = np.random.default_rng(seed)
    rv = rng.normal(size=shape + (3,))
    p = rng.normal(size=shape + (3,))
    return spatial.from_axis_angle(rv, p)


def is_rigid(T):
    R = T[..., :3, :3]
    return np.allclose(np.swapaxes(R, -1, -2) @ R, np.eye(3), atol=1e-12) and np.allclose(np.linalg.det(R), 1.0)


@given(a=finite, alpha=angles, d=finite, theta=angles)
def test_dh_is_rz_tz_tx_rx(a, alpha, d, theta):
    expected = spatial.rot_z(theta) @ spatial.translation(0, 0, d) @ spatial.translation(a, 0, 0) @ spatial.rot_x(alpha)
    np.testing.assert_allclose(spatial.dh(a, alpha, d, theta), expected, atol=1e-12)


@given(a=finite, alpha=angles, d=finite, theta=angles)
def test_modified_dh_is_rx_tx_rz_tz(a, alpha, d, theta):
    expected = spatial.rot_x(alpha) @ spatial.translation(a, 0, 0) @ spatial.rot_z(theta) @ spatial.translation(0, 0, d)
    np.testing.assert_allclose(spatial.dh_modified(a, alpha, d, theta), expected, atol=1e-12)


def test_dh_matches_the_seed_equation_3_2():
    a, alpha, d, th = 0.032, np.pi / 2, 0.1, 0.3
    ct, st_, ca, sa = np.cos(th), np.sin(th), np.cos(alpha), np.sin(alpha)
    eq32 = np.array(
        [[ct, -st_ * ca, st_ * sa, a * ct], [st_, ct * ca, -ct * sa, a * st_], [0, sa, ca, d], [0, 0, 0, 1]]
    )
    np.testing.assert_allclose(spatial.dh(a, alpha, d, th), eq32, atol=1e-15)


@pytest.mark.parametrize("shape", BATCHES)
def test_inverse_and_compose(shape):
    T = random_frames(shape, 1)
    S = random_frames(shape, 2)
    np.testing.assert_allclose(
        spatial.compose(T, spatial.inverse(T)), np.broadcast_to(np.eye(4), shape + (4, 4)), atol=1e-12
    )
    np.testing.assert_allclose(
        spatial.inverse(spatial.compose(T, S)), spatial.compose(spatial.inverse(S), spatial.inverse(T)), atol=1e-12
    )
    assert spatial.compose(T, S).shape == shape + (4, 4)
    assert is_rigid(spatial.compose(T, S))


@pytest.mark.parametrize("shape", BATCHES)
def test_conversion_round_trips(shape):
    T = random_frames(shape, 3)
    R = T[..., :3, :3]
    np.testing.assert_allclose(spatial.from_quat(spatial.to_quat(T))[..., :3, :3], R, atol=1e-12)
    np.testing.assert_allclose(spatial.from_axis_angle(spatial.to_axis_angle(T))[..., :3, :3], R, atol=1e-12)
    rpy = spatial.to_rpy(T)
    assert rpy.shape == shape + (3,)
    np.testing.assert_allclose(spatial.from_rpy(rpy[..., 0], rpy[..., 1], rpy[..., 2])[..., :3, :3], R, atol=1e-12)
    assert spatial.to_quat(T).shape == shape + (4,)


@settings(max_examples=60)
@given(rpy=arrays(np.float64, 3, elements=st.floats(-1.5, 1.5)))
def test_rpy_is_kdl_convention(rpy):
    r, p, y = rpy
    expected = spatial.rot_z(y) @ spatial.rot_y(p) @ spatial.rot_x(r)
    np.testing.assert_allclose(spatial.from_rpy(r, p, y), expected, atol=1e-12)
    np.testing.assert_allclose(spatial.to_rpy(expected), rpy, atol=1e-9)


@settings(max_examples=60)
@given(rv=arrays(np.float64, 3, elements=st.floats(-1.0, 1.0)), v=arrays(np.float64, 3, elements=finite))
def test_diff_recovers_the_twist(rv, v):
    T1 = random_frames((), 4)
    w = np.asarray(rv)
    R2 = spatial.from_axis_angle(w)[:3, :3] @ T1[:3, :3]  # rotate by w expressed in the base frame
    T2 = spatial.frame(R2, T1[:3, 3] + v)
    np.testing.assert_allclose(spatial.diff(T1, T2), np.concatenate([v, w]), atol=1e-9)
    np.testing.assert_allclose(spatial.diff(T1, T2, dt=0.5), 2 * np.concatenate([v, w]), atol=1e-8)


@pytest.mark.parametrize("shape", BATCHES)
def test_diff_batches(shape):
    T1, T2 = random_frames(shape, 5), random_frames(shape, 6)
    tw = spatial.diff(T1, T2)
    assert tw.shape == shape + (6,)
    np.testing.assert_allclose(spatial.diff(T1, T1), np.zeros(shape + (6,)), atol=1e-12)


def test_rot_axis_matches_elementary_rotations():
    for axis, f in (((1, 0, 0), spatial.rot_x), ((0, 1, 0), spatial.rot_y), ((0, 0, 1), spatial.rot_z)):
        np.testing.assert_allclose(spatial.rot_axis(axis, 0.7), f(0.7), atol=1e-14)


def test_check_frame_rejects_bad_frames():
    T = np.eye(4)
    assert spatial.check_frame(T) is not None
    bad = T.copy()
    bad[0, 0] = 2.0
    with pytest.raises(InvalidFrameError, match="orthonormal"):
        spatial.check_frame(bad)
    refl = np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(InvalidFrameError, match="reflection"):
        spatial.check_frame(refl)
    row = T.copy()
    row[3, 0] = 1.0
    with pytest.raises(InvalidFrameError, match="last row"):
        spatial.check_frame(row)
    with pytest.raises(ShapeError):
        spatial.check_frame(np.eye(3))
    nan = T.copy()
    nan[0, 3] = np.nan
    with pytest.raises(NonFiniteError):
        spatial.check_frame(nan)


def test_frame_rejects_wrong_shapes():
    with pytest.raises(ShapeError):
        spatial.frame(np.eye(2))
    with pytest.raises(ShapeError):
        spatial.frame(position=[1, 2])
