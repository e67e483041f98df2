"""The QP of one whole-body step, and the solvers it can go to.

``minimize 1/2 x^T H x + f^T x`` subject to ``lb <= x <= ub``, ``lo <= G x <= hi`` and ``E x = e``.
``daqp`` (the default) is called directly: its bounds and two-sided rows match this form, so
nothing is stacked or copied. ``proxsuite``, ``osqp`` and ``quadprog`` go through ``qpsolvers``
(rows split into ``G x <= h``), for the comparison in docs/wholebody.md.
"""

from __future__ import annotations

import numpy as np

from ..errors import IcubkinError

__all__ = ["SOLVERS", "solve_qp"]

SOLVERS = ("daqp", "proxqp", "osqp", "quadprog", "qpsolvers-daqp")
_BIG = 1e30  # daqp's infinity (DAQP_INF)


def _daqp(H, f, lb, ub, G, lo, hi, E, e):
    import daqp

    n = len(f)
    rows = [np.zeros((0, n))]
    up = [np.minimum(ub, _BIG)]
    low = [np.maximum(lb, -_BIG)]
    sense = [np.zeros(n, dtype=np.int32)]
    if G is not None and len(G):
        rows.append(G)
        up.append(np.minimum(hi, _BIG))
        low.append(np.maximum(lo, -_BIG))
        sense.append(np.zeros(len(G), dtype=np.int32))
    if E is not None and len(E):
        rows.append(E)
        up.append(e)
        low.append(e)
        sense.append(np.full(len(E), 5, dtype=np.int32))
    A = np.ascontiguousarray(np.concatenate(rows)) if len(rows) > 1 else np.zeros((0, n))
    x, _, flag, _ = daqp.solve(H, f, A, np.concatenate(up), np.concatenate(low), np.concatenate(sense))
    return np.asarray(x), flag == 1 or flag == 2, f"daqp exit flag {flag}"


def _qpsolvers(name, H, f, lb, ub, G, lo, hi, E, e):
    import qpsolvers

    Gs, hs = [], []
    if G is not None and len(G):
        up, down = np.isfinite(hi), np.isfinite(lo)
        Gs += [G[up], -G[down]]
        hs += [hi[up], -lo[down]]
    Gm = np.concatenate(Gs) if Gs else None
    hm = np.concatenate(hs) if hs else None
    kw = {"eps_abs": 1e-9, "eps_rel": 0.0, "polish": True, "max_iter": 20000} if name == "osqp" else {}
    if name == "proxqp":
        kw = {"eps_abs": 1e-9, "eps_rel": 0.0}
    solver = "daqp" if name == "qpsolvers-daqp" else name
    # quadprog and osqp take no infinite bounds: a finite stand-in far outside any answer
    lb_ = np.where(np.isfinite(lb), lb, -1e6)
    ub_ = np.where(np.isfinite(ub), ub, 1e6)
    x = qpsolvers.solve_qp(H, f, Gm, hm, E, e, lb_, ub_, solver=solver, **kw)
    return (np.zeros(len(f)), False, f"{name} found no solution") if x is None else (x, True, "")


def solve_qp(H, f, lb, ub, G=None, lo=None, hi=None, E=None, e=None, solver: str = "daqp"):
    """``(x, ok, message)`` for the QP above; ``solver`` one of :data:`SOLVERS`."""
    if solver == "daqp":
        return _daqp(H, f, lb, ub, G, lo, hi, E, e)
    if solver not in SOLVERS:
        raise IcubkinError(f"unknown QP solver {solver!r}: one of {', '.join(SOLVERS)}")
    return _qpsolvers(solver, H, f, lb, ub, G, lo, hi, E, e)
