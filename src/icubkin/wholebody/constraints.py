"""Hard constraints of the whole-body step, linearised over one step of ``dt`` [s].

Each constraint returns, at a :class:`~.state.State`, either velocity bounds ``(lb, ub)`` (nv,) or
rows ``(G, lo, hi)`` with ``lo <= G v <= hi`` (``G`` (k, nv)). A constraint ``g(q) <= b`` becomes
``dg/dq v dt <= gain * (b - g(q))``: with ``gain`` < 1 the step covers only part of the remaining
slack, so the bound is approached, never jumped (as pink's and mink's limits do). Frames: world.

- :class:`JointLimits`: position limits ``lower <= q + v dt <= upper`` and velocity limits
  ``|v| <= vmax`` per joint (:mod:`.limits`), as bounds.
- :class:`LinearConstraint`: ``lower <= A q <= upper`` over named joints (``A q <= b``:
  :meth:`LinearConstraint.upper_only`).
- :class:`ComInSupport`: the CoM's ground projection inside the support polygon of the given soles
  shrunk by ``margin`` [m].
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .limits import velocity_limits
from .state import State
from .support import Sole, halfplanes, support_polygon

__all__ = ["Constraint", "JointLimits", "LinearConstraint", "ComInSupport"]


class Constraint:
    """Base class. ``bounds(state, dt)`` -> ``(lb, ub)`` or None; ``rows(state, dt)`` -> ``(G, lo, hi)`` or None."""

    def bounds(self, state: State, dt: float):
        return None

    def rows(self, state: State, dt: float):
        return None

    def violation(self, state: State) -> float:
        """How far ``state.q`` is outside the constraint (0 inside) [rad, m]."""
        return 0.0


class JointLimits(Constraint):
    """Position and velocity limits per joint; ``vmax`` (nq,) [rad/s], the iCub's table by default.

    The floating base has neither. Where ``q`` is already outside a position limit, the bound lets the
    joint only come back (at most ``vmax``).
    """

    def __init__(self, robot, vmax=None, gain: float = 0.95):
        self.lower = np.array(robot.lower, dtype=float)
        self.upper = np.array(robot.upper, dtype=float)
        self.vmax = velocity_limits(robot.joint_names) if vmax is None else np.array(vmax, dtype=float)
        self.gain = gain

    def bounds(self, state, dt):
        q = state.q
        g = self.gain / dt
        lb = np.maximum(g * (self.lower - q), -self.vmax)
        ub = np.minimum(g * (self.upper - q), self.vmax)
        bad = lb > ub  # outside a limit by more than vmax dt: come back at vmax
        if bad.any():
            lb[bad] = np.minimum(lb[bad], ub[bad])
            ub[bad] = np.maximum(lb[bad], ub[bad])
        return lb, ub

    def violation(self, state):
        q = state.q
        return float(max(0.0, np.max(self.lower - q), np.max(q - self.upper)))


class LinearConstraint(Constraint):
    """``lower <= A q[names] <= upper``: ``A`` (k, len(names)), bounds (k,) (+-inf for none).

    From outside (e.g. iKin's arm constraints at the zero pose), a row asks for a return at no more
    than half the rate the joints' velocity limits (:mod:`.limits`) allow it, so that the QP stays
    feasible while the joints come back.
    """

    def __init__(self, A, lower, upper, names: Sequence[str], gain: float = 0.95):
        self.A = np.atleast_2d(np.array(A, dtype=float))
        self.lower = np.array(lower, dtype=float).reshape(-1)
        self.upper = np.array(upper, dtype=float).reshape(-1)
        self.names = tuple(names)
        self.gain = gain
        self._robot = None

    @classmethod
    def upper_only(cls, A, b, names: Sequence[str], gain: float = 0.95) -> LinearConstraint:
        """``A q[names] <= b``."""
        b = np.array(b, dtype=float).reshape(-1)
        return cls(A, np.full_like(b, -np.inf), b, names, gain)

    def _G(self, robot, n):
        if self._robot is not robot:
            G = np.zeros((len(self.A), n))
            G[:, robot.columns(self.names)] = self.A
            vmax = velocity_limits(robot.joint_names)
            # the fastest return a row may ask for: half of what the velocity limits allow it
            self._cap = 0.5 * (np.abs(G) @ np.where(np.isfinite(vmax), vmax, 0.0))
            self._Gfull, self._robot = G, robot
        return self._Gfull

    def values(self, state: State) -> np.ndarray:
        """``A q[names]`` (k,) at ``state``."""
        return self._G(state.robot, len(state.q)) @ state.q

    def rows(self, state, dt):
        G = self._G(state.robot, len(state.q))
        a = G @ state.q
        g = self.gain / dt
        # already outside: lo > 0 (hi < 0) asks for the way back, at most at the row's capped rate
        lo = np.minimum(g * (self.lower - a), self._cap)
        hi = np.maximum(g * (self.upper - a), -self._cap)
        return G, lo, hi

    def violation(self, state):
        a = self.values(state)
        return float(max(0.0, np.max(self.lower - a, initial=0.0), np.max(a - self.upper, initial=0.0)))


class ComInSupport(Constraint):
    """The CoM's ground projection at least ``margin`` [m] inside the support polygon of ``soles``.

    The polygon is taken at each step from the soles' current poses (world frame, ground z = 0):
    each edge with outward normal ``n`` and offset ``d`` gives ``n . (c + Jc v dt)_xy <= d - margin``.
    """

    def __init__(self, soles: Sequence[Sole], margin: float = 0.01, gain: float = 0.95):
        self.soles = tuple(soles)
        self.margin = float(margin)
        self.gain = gain

    def polygon(self, state: State) -> np.ndarray:
        """The support polygon (k, 2) at ``state``, world frame."""
        return support_polygon(self.soles, [state.frame(s.frame)[1] for s in self.soles])

    def rows(self, state, dt):
        N, d = halfplanes(self.polygon(state))
        J, c = state.com()
        G = N @ J[:2]
        hi = (self.gain / dt) * (d - self.margin - N @ c[:2])
        return G, np.full_like(hi, -np.inf), hi

    def violation(self, state):
        N, d = halfplanes(self.polygon(state))
        _, c = state.com()
        return float(max(0.0, np.max(N @ c[:2] - (d - self.margin))))
