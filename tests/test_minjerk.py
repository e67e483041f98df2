"""control.minjerk: the exact minimum-jerk reference against its closed form, and the port of ctrlLib's filter.

The closed form: x(t) = x0 + (xf - x0)(10 s^3 - 15 s^4 + 6 s^5), s = t / T. ctrlLib's generator
(icub-main src/libraries/ctrlLib/src/minJerkCtrl.cpp) is a third-order filter, not that quintic:
its tests check it against its own continuous response and measure how far it is from the quintic.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from icubkin.control.minjerk import (
    MinJerkTrajectory,
    MinJerkTrajGen,
    MinJerkVelCtrl,
    ikin_coefficients,
    ikin_pole,
    ikin_step_response,
    minimum_jerk,
)


def quintic(t, T, x0, xf):
    s = np.clip(np.asarray(t) / T, 0, 1)
    return x0 + (xf - x0) * (10 * s**3 - 15 * s**4 + 6 * s**5)


@pytest.mark.parametrize("T", [0.25, 0.75, 2.0])
def test_reference_from_rest_is_the_closed_form(T):
    x0, xf = np.array([0.1, -0.3, 2.0]), np.array([0.5, 0.4, -1.0])
    ref = MinJerkTrajectory(x0, T)
    ref.set_goal(xf)
    dt = 0.01
    n = int(round(1.5 * T / dt))
    t = dt * np.arange(1, n + 1)
    got = np.array([ref.step(dt).copy() for _ in range(n)])
    want = quintic(t[:, None], T, x0, xf)
    assert np.abs(got - want).max() < 1e-12
    # at rest at the goal from t = T on
    assert np.allclose(ref.pos, xf, atol=1e-14) and np.allclose(ref.vel, 0, atol=1e-12) and ref.done


def test_closed_form_derivatives_and_peak_speed():
    T, x0, xf = 1.3, 0.2, 1.7
    t = np.linspace(0, T, 2001)
    x, v, a = minimum_jerk(t, T, x0, xf)
    assert np.abs(x - quintic(t, T, x0, xf)).max() < 1e-14
    h = t[1] - t[0]
    assert np.abs(np.gradient(x, h)[2:-2] - v[2:-2]).max() < 1e-5
    assert np.abs(np.gradient(v, h)[2:-2] - a[2:-2]).max() < 1e-4
    # the bell: peak speed 1.875 (xf - x0) / T at T / 2, zero speed and acceleration at both ends
    assert np.isclose(v.max(), 1.875 * (xf - x0) / T, rtol=1e-12) and np.isclose(t[np.argmax(v)], T / 2)
    assert v[0] == 0 and abs(v[-1]) < 1e-12 and a[0] == 0 and abs(a[-1]) < 1e-12


def test_replanning_keeps_the_reference_smooth():
    T, dt = 1.0, 0.01
    ref = MinJerkTrajectory([0.0], T)
    ref.set_goal([1.0])
    xs, vs = [], []
    for k in range(300):
        if k == 40:
            ref.set_goal([-0.5])  # a new goal mid-way: replanned from the current position, velocity, acceleration
        ref.step(dt)
        xs.append(ref.pos[0])
        vs.append(ref.vel[0])
    xs, vs = np.array(xs), np.array(vs)
    # position and velocity continuous across the change (no jump larger than a period's motion)
    assert np.abs(np.diff(xs)).max() < 3.0 * dt and np.abs(np.diff(vs)).max() < 0.2
    assert abs(xs[40 + int(T / dt)] - (-0.5)) < 1e-12 and abs(xs[-1] + 0.5) < 1e-12


def test_ikin_coefficients_are_a_triple_pole():
    for T in (0.25, 0.75, 2.0):
        a, b, c = ikin_coefficients(T)
        p = ikin_pole(T)
        assert np.isclose(a, -(p**3), rtol=1e-5) and np.isclose(b, -3 * p**2, rtol=1e-5) and c == -3 * p
    assert np.isclose(ikin_pole(1.0), 5.32232, rtol=1e-5)


def test_ikin_filter_is_tustins_discretisation():
    """The port against scipy's bilinear discretisation of ctrlLib's F(s) (an independent route)."""
    T, Ts = 0.75, 0.01
    a, b, c = ikin_coefficients(T)
    num_d, den_d, _ = signal.cont2discrete(([-a], [1.0, -c, -b, -a]), Ts, method="bilinear")
    u = np.ones(200)
    y_scipy = signal.lfilter(np.ravel(num_d), np.ravel(den_d), u)
    gen = MinJerkTrajGen([0.0], Ts, T)
    y_port = np.array([gen.step([1.0])[0] for _ in u])
    # same coefficients, different rounding: a third-order recursion with poles near z = 1 amplifies it to ~3e-12
    assert np.abs(y_port - y_scipy).max() < 1e-10


@pytest.mark.parametrize("T, tol", [(0.25, 2e-3), (0.75, 2e-4), (2.0, 3e-5)])
def test_ikin_profile_against_its_closed_form(T, tol):
    """ctrlLib's generator at 10 ms against x(t) = xf - (xf - x0) exp(-p t)(1 + p t + (p t)^2 / 2).

    Tustin's rule sees the step half a period early (the trapezoid averages the samples before and
    after it), so the sample k is the continuous response at (k + 1/2) Ts; the rest is O(Ts^2).
    """
    Ts, x0, xf = 0.01, np.array([0.3, -1.0]), np.array([1.3, 0.5])
    gen = MinJerkTrajGen(x0, Ts, T)
    n = int(round(3 * T / Ts))
    got = np.array([gen.step(xf).copy() for _ in range(n)])
    want = ikin_step_response(Ts * (np.arange(n) + 0.5), T, x0, xf)
    assert np.abs(got - want).max() < tol * np.abs(xf - x0).max()
    # 90% of the step at t = T, as ctrlLib's comment says
    k = int(round(T / Ts))
    frac = (got[k] - x0) / (xf - x0)
    assert np.all(np.abs(frac - 0.9) < 0.01)


def test_ikin_profile_is_not_the_quintic():
    """Measured: ctrlLib's profile departs from the quintic of the same T by about 15% of the step."""
    T, Ts = 1.0, 0.001
    gen = MinJerkTrajGen([0.0], Ts, T)
    t = Ts * (np.arange(3000) + 0.5)
    y = np.array([gen.step([1.0])[0] for _ in t])
    dev = np.abs(y - quintic(t, T, 0.0, 1.0)).max()
    assert 0.12 < dev < 0.17
    assert np.abs(y - ikin_step_response(t, T, 0.0, 1.0)).max() < 1e-5


@pytest.mark.parametrize("T", [0.25, 0.75])
def test_velocity_controller_on_an_ideal_plant(T):
    """minJerkVelCtrlForIdealPlant driving an integrator: 90% at T (within a period), no real overshoot."""
    Ts = 0.01
    ctrl = MinJerkVelCtrl(Ts, 2)
    goal = np.array([1.0, -2.0])
    x = np.zeros(2)
    xs = [x.copy()]
    for _ in range(int(round(3 * T / Ts))):
        x = x + ctrl.command(T, goal - x) * Ts
        xs.append(x.copy())
    frac = np.array(xs) / goal
    t90 = Ts * np.argmax(frac[:, 0] >= 0.9)
    assert abs(t90 - T) <= Ts + 1e-12
    assert frac.max() < 1.002 and np.all(frac[-1] > 0.999)
    # against the triple-pole response: the forward-Euler plant lags it by at most a few percent
    t = Ts * np.arange(len(xs))
    assert np.abs(frac[:, 0] - ikin_step_response(t, T, 0.0, 1.0)).max() < 0.1 * Ts / T * 10


def test_velocity_controller_keeps_its_state_when_T_changes():
    ctrl = MinJerkVelCtrl(0.01, 1)
    v1 = ctrl.command(0.75, np.array([1.0]))
    v2 = ctrl.command(0.25, np.array([1.0]))
    assert ctrl.T == 0.25 and v2[0] != v1[0]
    ctrl.reset()
    assert ctrl.command(0.25, np.array([0.0]))[0] == 0.0
