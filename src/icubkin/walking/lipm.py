"""The linear inverted pendulum (LIPM): closed forms, the DCM of a ZMP reference, and preview control.

The LIPM keeps the CoM at a constant height h above the floor; its horizontal motion x (2,) obeys
``x'' = omega^2 (x - p)`` with ``omega = sqrt(g / h)`` and p the ZMP. The divergent component of
motion (DCM, Englsberger et al. 2015) ``xi = x + x' / omega`` splits it into a stable and an unstable
first-order system:

- ``x' = omega (xi - x)`` : the CoM follows the DCM (stable);
- ``xi' = omega (xi - p)`` : the ZMP pushes the DCM away (unstable forward, stable backward).

So a ZMP reference p(t) that ends at rest has exactly one bounded DCM, integrated *backward* from
the end (``xi(T) = p(T)``); the CoM then follows it forward from any start. Both integrations here
are exact for a ZMP that is linear between samples (the planner samples a smooth reference finely),
with no truncation error, and both run in their stable direction, so nothing blows up over a long
walk (a forward LIPM integration would grow its rounding errors as ``exp(omega t)``, e^40 over 10 s).

:func:`preview_control` is the other classic, Kajita et al. (ICRA 2003): the cart-table's jerk
driven by an LQ preview controller. Arrays: times (N,) [s], horizontal positions (N, 2) [m] (any
trailing axis works).
"""

from __future__ import annotations

import numpy as np

from ..options import count, positive

__all__ = ["lipm_closed_form", "dcm_of_zmp", "com_of_dcm", "lipm_of_zmp", "preview_control", "PreviewResult"]


def lipm_closed_form(t, x0, v0, p, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """The LIPM's exact motion under a constant ZMP ``p``: position and velocity at times ``t``.

    ``x(t) = p + (x0 - p) cosh(omega t) + v0 / omega sinh(omega t)``. ``t`` (N,) [s], ``x0``,
    ``v0``, ``p`` (d,) [m, m/s]; returns ``(x, v)`` each (N, d).
    """
    t = np.asarray(t, dtype=float)[:, None]
    x0, v0, p = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (x0, v0, p))
    c, s = np.cosh(omega * t), np.sinh(omega * t)
    return p + (x0 - p) * c + v0 / omega * s, (x0 - p) * omega * s + v0 * c


def dcm_of_zmp(zmp, dt: float, omega: float, xi_end=None) -> np.ndarray:
    """The DCM (N, d) of the ZMP reference ``zmp`` (N, d), sampled every ``dt`` [s], that ends at
    ``xi_end`` (default: the last ZMP, i.e. at rest).

    Exact for a ZMP linear between samples: on a sample interval with slope m the DCM is
    ``p(t) + m / omega + K exp(-omega (t_{k+1} - t))``, so
    ``xi_k = p_k + m / omega + (xi_{k+1} - p_{k+1} - m / omega) exp(-omega dt)``.
    """
    from scipy.signal import lfilter  # here: importing scipy.signal takes ~1 s

    p = np.asarray(zmp, dtype=float)
    a = np.exp(-omega * dt)
    m = np.diff(p, axis=0) / dt  # (N-1, d) slopes
    u = p[:-1] + m / omega - a * (p[1:] + m / omega)  # xi_k = a xi_{k+1} + u_k
    end = p[-1] if xi_end is None else np.asarray(xi_end, dtype=float)
    xi = np.empty_like(p)
    xi[-1] = end
    # backward first-order recursion as a filter on the reversed sequence, started from xi_end
    rev, _ = lfilter([1.0], [1.0, -a], u[::-1], axis=0, zi=(a * end)[None, ...])
    xi[:-1] = rev[::-1]
    return xi


def com_of_dcm(zmp, xi, x0, dt: float, omega: float) -> np.ndarray:
    """The CoM (N, d) that follows the DCM ``xi`` (N, d) of ``zmp`` (N, d) (from :func:`dcm_of_zmp`)
    from ``x0`` (d,): ``x' = omega (xi - x)``, exact for a ZMP linear between samples.

    On an interval (tau in [0, dt]) the DCM is ``p_k + m tau + m / omega + K exp(omega (tau - dt))``,
    so ``x(tau) = p_k + m tau + K / 2 exp(omega (tau - dt)) + C exp(-omega tau)``, with C from x_k.
    """
    from scipy.signal import lfilter

    p = np.asarray(zmp, dtype=float)
    xi = np.asarray(xi, dtype=float)
    a = np.exp(-omega * dt)
    m = np.diff(p, axis=0) / dt
    K = xi[1:] - p[1:] - m / omega
    # x_{k+1} = p_{k+1} + K/2 + (x_k - p_k - K/2 a) a  =  a x_k + w_k
    w = p[1:] + 0.5 * K - a * (p[:-1] + 0.5 * K * a)
    x = np.empty_like(p)
    x0 = np.asarray(x0, dtype=float)
    x[0] = x0
    out, _ = lfilter([1.0], [1.0, -a], w, axis=0, zi=(a * x0)[None, ...])
    x[1:] = out
    return x


def lipm_of_zmp(zmp, x0, dt: float, omega: float, xi_end=None):
    """``(x, v, acc, xi)`` (each (N, d)) of the LIPM driven by ``zmp`` (N, d) from ``x0`` along the
    bounded DCM: ``v = omega (xi - x)``, ``acc = omega^2 (x - zmp)`` (the cart-table ZMP of ``x`` is
    ``zmp`` exactly). The CoM starts at rest only if ``xi[0] == x0`` (the planner arranges it)."""
    xi = dcm_of_zmp(zmp, dt, omega, xi_end)
    x = com_of_dcm(zmp, xi, x0, dt, omega)
    return x, omega * (xi - x), omega**2 * (x - np.asarray(zmp, dtype=float)), xi


class PreviewResult:
    """Kajita's preview control's output: ``com``, ``com_vel``, ``com_acc``, ``zmp`` (N, d) (the
    cart-table ZMP of the CoM, which tracks the reference with a small lag), ``gains`` (the state
    feedback K (3,) and the preview gains f (n_preview,))."""

    def __init__(self, com, com_vel, com_acc, zmp, K, f):
        self.com, self.com_vel, self.com_acc, self.zmp = com, com_vel, com_acc, zmp
        self.K, self.f = K, f


def preview_gains(dt: float, height: float, g: float, n_preview: int, q: float = 1.0, r: float = 1e-6):
    """The preview controller's gains for the cart-table (Kajita et al. 2003, eqs. 5-9).

    State ``(x, x', x'')``, input the jerk, output the ZMP ``x - h / g x''``; cost
    ``sum q (p - p_ref)^2 + r u^2``. Returns ``(A, B, C, K (3,), f (n_preview,))``:
    ``u_k = -K s_k + sum_j f_j p_ref[k + j]`` (j = 1 .. n_preview).
    """
    from scipy.linalg import solve_discrete_are

    A = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    B = np.array([[dt**3 / 6.0], [dt * dt / 2.0], [dt]])
    C = np.array([[1.0, 0.0, -height / g]])
    P = solve_discrete_are(A, B, q * C.T @ C, np.array([[r]]))
    S = r + (B.T @ P @ B).item()
    K = (B.T @ P @ A / S).ravel()
    Ac = A - B @ K[None, :]
    f = np.empty(n_preview)
    X = q * C.T  # (Ac^T)^(j-1) C^T q
    for j in range(n_preview):
        f[j] = (B.T @ X).item() / S
        X = Ac.T @ X
    return A, B, C, K, f


def preview_control(
    zmp_ref, x0, dt: float, height: float, g: float = 9.81, preview: float = 2.5, q: float = 1.0, r: float = 1e-6
) -> PreviewResult:
    """The CoM of Kajita's ZMP preview control (ICRA 2003) tracking ``zmp_ref`` (N, d) from rest at
    ``x0`` (d,), with ``preview`` [s] of look-ahead (the reference is held at its last value past
    its end). Returns a :class:`PreviewResult`.

    The preview gains decay as ``exp(-omega t)``; Kajita's 1.6 s leaves 0.25 % of the feedforward's
    sum out, which this basic form (no integral action) turns into a steady offset of 0.25 % of the
    ZMP's *coordinates* (2 mm a metre from the origin), so the default looks 2.5 s ahead (1e-5).
    """
    dt = positive(dt, "dt")
    n_prev = count(int(round(positive(preview, "preview") / dt)), "preview samples", minimum=1)
    A, B, C, K, f = preview_gains(dt, positive(height, "height"), g, n_prev, q, r)
    ref_in = np.asarray(zmp_ref, dtype=float)
    ref = ref_in.reshape(len(ref_in), -1)
    N = len(ref)
    ext = np.concatenate([ref, np.repeat(ref[-1:], n_prev, axis=0)])
    # the feedforward of every sample at once: ff_k = sum_j f_j ref[k + j]
    windows = np.lib.stride_tricks.sliding_window_view(ext[1:], n_prev, axis=0)[:N]  # (N, d, n_prev)
    ff = windows @ f
    s = np.zeros((3, ref.shape[1]))
    s[0] = np.asarray(x0, dtype=float).reshape(-1)
    out = np.empty((N, 3, ref.shape[1]))
    for k in range(N):
        out[k] = s
        u = ff[k] - K @ s  # (d,) the jerk
        s = A @ s + B @ u[None, :]
    com, vel, acc = (out[:, i].reshape(ref_in.shape) for i in range(3))
    return PreviewResult(com, vel, acc, com - height / g * acc, K, f)
