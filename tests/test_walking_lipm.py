"""The LIPM of icubkin.walking against its closed form and an independent ODE integration."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from icubkin.walking import com_of_dcm, dcm_of_zmp, lipm_closed_form, lipm_of_zmp, preview_control
from icubkin.wholebody import zmp_cart_table

OMEGA = np.sqrt(9.81 / 0.546)  # the official iCub's standing CoM height above its sole boxes


def _ode(t_eval, x0, v0, zmp_of_t):
    """x'' = omega^2 (x - p(t)) by an adaptive Runge-Kutta at tight tolerances (an independent oracle)."""

    def f(t, y):
        d = len(y) // 2
        return np.r_[y[d:], OMEGA**2 * (y[:d] - zmp_of_t(t))]

    sol = solve_ivp(f, (t_eval[0], t_eval[-1]), np.r_[x0, v0], t_eval=t_eval, rtol=1e-12, atol=1e-13, method="DOP853")
    d = len(x0)
    return sol.y[:d].T, sol.y[d:].T


def test_closed_form_solves_the_lipm():
    """x(t) = p + (x0 - p) cosh(wt) + v0/w sinh(wt) is the LIPM's motion under a constant ZMP."""
    t = np.linspace(0.0, 1.5, 151)
    x0, v0, p = np.array([0.01, -0.02]), np.array([0.05, 0.1]), np.array([0.03, 0.0])
    x, v = lipm_closed_form(t, x0, v0, p, OMEGA)
    xr, vr = _ode(t, x0, v0, lambda s: p)
    np.testing.assert_allclose(x, xr, atol=1e-10)
    np.testing.assert_allclose(v, vr, atol=1e-9)


@pytest.mark.parametrize("dt", [0.01, 0.005, 0.0371])
def test_dcm_and_com_recursions_equal_the_closed_form(dt):
    """A constant ZMP with the DCM ending anywhere: the backward DCM and forward CoM recursions give
    the closed form at every sample, both the decaying and the diverging mode (to 1e-12 m). Over 2 s:
    further the closed form itself, run forward, grows its rounding errors as exp(omega t)."""
    N = int(2.0 / dt) + 1
    t = np.arange(N) * dt
    p = np.array([0.02, -0.07])
    zmp = np.repeat(p[None], N, axis=0)
    xi_end = np.array([0.025, -0.06])  # the DCM off the ZMP: it diverged from there
    xi = dcm_of_zmp(zmp, dt, OMEGA, xi_end)
    np.testing.assert_allclose(xi, p + (xi_end - p) * np.exp(OMEGA * (t - t[-1]))[:, None], atol=1e-14)
    x0 = np.array([0.0, -0.01])
    x = com_of_dcm(zmp, xi, x0, dt, OMEGA)
    v0 = OMEGA * (xi[0] - x0)
    xc, vc = lipm_closed_form(t, x0, v0, p, OMEGA)
    np.testing.assert_allclose(x, xc, atol=1e-12)
    np.testing.assert_allclose(OMEGA * (xi - x), vc, atol=1e-11)


def test_piecewise_linear_zmp_is_integrated_exactly():
    """A ZMP linear between samples (jumps in slope, as the planner's): the recursions' CoM and
    velocity equal an adaptive ODE integration of the same LIPM from the same start, and the CoM's
    acceleration gives back the ZMP through the cart-table model."""
    dt, N = 0.02, 101
    t = np.arange(N) * dt
    rng = np.random.default_rng(5)
    zmp = np.cumsum(rng.normal(0.0, 0.01, (N, 2)), axis=0)
    x0 = np.array([0.01, 0.0])
    x, v, acc, xi = lipm_of_zmp(zmp, x0, dt, OMEGA)

    def p_of_t(s):
        return np.array([np.interp(s, t, zmp[:, i]) for i in range(2)])

    # forward from sample 0 the ODE diverges with any error: compare over the first second only
    k = 51
    xr, vr = _ode(t[:k], x0, v[0], p_of_t)
    np.testing.assert_allclose(x[:k], xr, atol=1e-9)
    np.testing.assert_allclose(v[:k], vr, atol=1e-8)
    h = 9.81 / OMEGA**2
    np.testing.assert_allclose(
        zmp_cart_table(np.column_stack([x, np.full(N, h)]), np.column_stack([acc, np.zeros(N)])), zmp, atol=1e-12
    )
    np.testing.assert_allclose(xi, x + v / OMEGA, atol=1e-12)


def test_preview_control_tracks_a_zmp_step():
    """Kajita's preview control from rest: the CoM settles on a stepped ZMP reference, and the ZMP it
    makes is within 1 mm of the reference except around the step (where it must lead it)."""
    dt, N = 0.01, 600
    t = np.arange(N) * dt
    ref = np.where(t < 2.0, 0.0, 0.05)[:, None]
    res = preview_control(ref, np.zeros(1), dt, 9.81 / OMEGA**2)
    assert res.com[-1, 0] == pytest.approx(0.05, abs=1e-4)
    assert abs(res.com_vel[-1, 0]) < 1e-3
    far = np.abs(t - 2.0) > 0.6
    assert np.abs(res.zmp - ref)[far].max() < 1e-3
    assert res.com[0, 0] == 0.0 and res.com[:150].max() < 0.05  # it starts before the step, from rest
