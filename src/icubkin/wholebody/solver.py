"""The whole-body differential IK: one QP in the joint velocities per step, and the loop over steps.

``WholeBody(robot)`` holds the hard constraints (joint position and velocity limits always; iKin's
arm constraints by default where the robot has iCub arms; any others given). Then:

- ``wb.step(q, tasks, dt)`` -> ``v`` (nv,): the velocity minimising
  ``sum_i sum_k w_ik (J_i v + gain_i r_i / dt)_k^2 + damping |v|^2`` under the constraints. With a
  floating base ``v`` is the mixed velocity (:mod:`.base`: the root's linear and angular velocity in
  the world frame, then the joint rates).
- ``wb.step(q, tasks, dt, secondary=more)``: strict two-level priority. The first QP solves
  ``tasks``; the second minimises ``more`` over the velocities that keep the first's task velocity
  ``J_1 v = J_1 v_1`` (the null space of the primary tasks), under the same constraints.
- ``wb.integrate(q, v, dt)`` (:func:`.base.integrate`).
- ``wb.solve(q0, tasks, dt)`` iterates steps until the step is stationary and returns a
  :class:`WholeBodyResult` (its ``success`` says whether the goal tasks reached their targets and no
  constraint is violated, and ``reason`` why it stopped).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..ik.result import IKReason
from ._fast import symmetrize
from .base import has_floating_base
from .base import integrate as _integrate
from .constraints import Constraint, JointLimits
from .ikin import ikin_constraints_for
from .qp import solve_qp
from .state import State
from .tasks import ComTask, FrameTask, Task

__all__ = ["WholeBody", "WholeBodyResult", "StepInfo", "INFEASIBLE"]

INFEASIBLE = "QP infeasible (the constraints leave no velocity)"


@dataclass(frozen=True)
class StepInfo:
    """One step: the velocity ``v`` (nv,), whether the QP was solved, and the solver's message."""

    v: np.ndarray
    ok: bool
    message: str = ""


@dataclass(frozen=True)
class WholeBodyResult:
    """The answer of :meth:`WholeBody.solve`, in the manner of :class:`icubkin.ik.IKResult`.

    Attributes:
        q: (nq,) the last configuration.
        success: the goal tasks (by default every frame and CoM task) within ``pos_tol`` [m] and
            ``rot_tol`` [rad], and no constraint violated by more than 1e-9.
        pos_error: the worst goal task's position error [m] (frame origins and the CoM).
        rot_error: the worst goal frame's rotation error [rad].
        iterations: steps taken.
        reason: why it stopped (an :class:`IKReason` value, or :data:`INFEASIBLE`).
        violation: the largest constraint violation at ``q`` [rad or m].
        errors: per task (in ``tasks`` order) the norm of its residual on its weighted rows.
    """

    q: np.ndarray
    success: bool
    pos_error: float
    rot_error: float
    iterations: int
    reason: str
    violation: float
    errors: list = field(default_factory=list)


def _residual_norms(task: Task, state: State) -> tuple[float, float]:
    _, r, w = task.compute(state)
    on = w > 0
    if isinstance(task, FrameTask):
        return float(np.linalg.norm(r[:3][on[:3]])), float(np.linalg.norm(r[3:][on[3:]]))
    return float(np.linalg.norm(r[on])), 0.0


class WholeBody:
    """Whole-body differential IK over ``robot`` (a Tree, floating base or not, or a Chain).

    Args:
        robot: the model; a floating base is recognised by its six leading ``base_*`` coordinates.
        constraints: extra hard constraints (:mod:`.constraints`, :mod:`.capsules`).
        ikin: add iKin's arm constraints (:mod:`.ikin`) for each iCub arm the robot has.
        hw_version: the arms' hardware version for iKin (< 3 keeps the cable rows).
        vmax: per joint velocity limits (nq,) [rad/s]; the iCub's table (:mod:`.limits`) by default.
        damping: the ``|v|^2`` weight that makes the QP strictly convex [s^2 weight units].
        solver: a :data:`.qp.SOLVERS` name (``daqp`` by default).
    """

    def __init__(
        self,
        robot,
        constraints: Sequence[Constraint] = (),
        *,
        ikin: bool = True,
        hw_version: float = 2.5,
        vmax=None,
        damping: float = 1e-6,
        solver: str = "daqp",
        limit_gain: float = 0.95,
    ):
        self.robot = robot
        self.floating = has_floating_base(robot.joint_names)
        self.limits = JointLimits(robot, vmax, gain=limit_gain)
        self.ikin = ikin_constraints_for(robot.joint_names, hw_version) if ikin else []
        self.constraints: list[Constraint] = [self.limits, *self.ikin, *constraints]
        self.damping = float(damping)
        self.solver = solver
        self.nv = robot.nq
        self._bounds: dict = {}  # per frame evaluators, shared by the steps' states

    def state(self, q) -> State:
        """The kinematic quantities at ``q`` (shared by tasks and constraints within a step)."""
        return State(self.robot, q, self.floating, self._bounds)

    # --- the QP ------------------------------------------------------------------------------------
    def _cost(self, state: State, tasks: Sequence[Task], dt: float):
        As, bs = [], []
        for t in tasks:
            J, r, w = t.compute(state)
            s = np.sqrt(w)
            As.append(J * s[:, None])
            bs.append(s * r * (t.gain / dt))
        A = np.concatenate(As) if len(As) > 1 else As[0]
        b = np.concatenate(bs) if len(bs) > 1 else bs[0]
        return A, b

    def _objective(self, state: State, tasks: Sequence[Task], dt: float):
        """``(H, f)`` of the tasks' cost plus the damping."""
        H = np.zeros((self.nv, self.nv))
        f = np.zeros(self.nv)
        for t in tasks:
            t.add_to(state, H, f, dt)
        symmetrize(H, self.damping)
        return H, f

    def _constraints(self, state: State, dt: float):
        lb = np.full(self.nv, -np.inf)
        ub = np.full(self.nv, np.inf)
        Gs, los, his = [], [], []
        for c in self.constraints:
            bd = c.bounds(state, dt)
            if bd is not None:
                np.maximum(lb, bd[0], out=lb)
                np.minimum(ub, bd[1], out=ub)
            rw = c.rows(state, dt)
            if rw is not None:
                Gs.append(rw[0])
                los.append(rw[1])
                his.append(rw[2])
        if Gs:
            return lb, ub, np.concatenate(Gs), np.concatenate(los), np.concatenate(his)
        return lb, ub, None, None, None

    def _hard(self, state: State, hard: Sequence[Task], dt: float):
        """Equality rows ``J v = -gain r / dt`` of the hard tasks (their rows with weight > 0)."""
        if not hard:
            return None, None
        Es, es = [], []
        for t in hard:
            J, r, w = t.compute(state)
            on = w > 0
            Es.append(J[on])
            es.append(-(t.gain / dt) * r[on])
        return np.concatenate(Es), np.concatenate(es)

    def step_info(
        self, q, tasks: Sequence[Task], dt: float, secondary: Sequence[Task] = (), hard: Sequence[Task] = ()
    ) -> StepInfo:
        """One step at ``q`` (see the module docstring); never raises for an infeasible QP.

        ``hard``: tasks enforced exactly to first order (equality rows ``J v = -gain r / dt``), e.g.
        the feet in contact.
        """
        state = q if isinstance(q, State) else self.state(q)
        lb, ub, G, lo, hi = self._constraints(state, dt)
        H, f = self._objective(state, tasks, dt)
        E, e = self._hard(state, hard, dt)
        v, ok, msg = solve_qp(H, f, lb, ub, G, lo, hi, E, e, solver=self.solver)
        if not ok or not secondary:
            return StepInfo(v if ok else np.zeros(self.nv), ok, msg)
        A, _ = self._cost(state, tasks, dt)
        A = A[np.any(A != 0.0, axis=1)]
        E2 = A if E is None else np.concatenate([E, A])
        e2 = A @ v if e is None else np.concatenate([e, A @ v])
        H2, f2 = self._objective(state, secondary, dt)
        v2, ok2, msg2 = solve_qp(H2, f2, lb, ub, G, lo, hi, E2, e2, solver=self.solver)
        return StepInfo(v2, True, "") if ok2 else StepInfo(v, True, "secondary level: " + msg2)

    def step(
        self, q, tasks: Sequence[Task], dt: float, secondary: Sequence[Task] = (), hard: Sequence[Task] = ()
    ) -> np.ndarray:
        """The velocity (nv,) of one step (zeros when the QP is infeasible; :meth:`step_info` says)."""
        return self.step_info(q, tasks, dt, secondary, hard).v

    def integrate(self, q, v, dt: float) -> np.ndarray:
        """``q`` moved by ``v`` for ``dt`` [s] (floating base on SO(3) x R^3: :func:`.base.integrate`)."""
        return _integrate(q, v, dt, self.floating)

    def violation(self, q) -> float:
        """The largest violation of any constraint at ``q`` [rad or m] (0 inside all)."""
        state = q if isinstance(q, State) else self.state(q)
        return max(c.violation(state) for c in self.constraints)

    # --- the loop ----------------------------------------------------------------------------------
    def solve(
        self,
        q0,
        tasks: Sequence[Task],
        dt: float = 0.01,
        *,
        secondary: Sequence[Task] = (),
        hard: Sequence[Task] = (),
        goals: Sequence[Task] | None = None,
        max_iter: int = 1000,
        step_tol: float = 1e-7,
        pos_tol: float = 1e-4,
        rot_tol: float = 1e-3,
        check_every: int = 10,
    ) -> WholeBodyResult:
        """Step from ``q0`` until stationary (``|v| dt < step_tol``) or ``max_iter`` steps.

        Every ``check_every`` steps, a slow step (``|v| dt < 1000 step_tol``) with the goals met also
        stops the loop (the weighted soft tasks may creep on for long after the goals are reached).

        ``goals``: the tasks whose errors decide ``success`` (default: the frame and CoM tasks of
        ``hard`` and ``tasks``). Returns a :class:`WholeBodyResult`.
        """
        if goals is None:
            goals = [t for t in (*hard, *tasks) if isinstance(t, (FrameTask, ComTask))]
        q = np.array(q0, dtype=float)
        reason = IKReason.MAX_ITERATIONS.value
        it = 0

        def goal_errors(q):
            norms = [_residual_norms(t, self.state(q)) for t in goals]
            return max((p for p, _ in norms), default=0.0), max((r for _, r in norms), default=0.0)

        for it in range(1, max_iter + 1):
            info = self.step_info(q, tasks, dt, secondary, hard)
            if not info.ok:
                reason = INFEASIBLE
                break
            if not np.all(np.isfinite(info.v)):
                reason = IKReason.DIVERGED.value
                break
            q = self.integrate(q, info.v, dt)
            small = float(np.linalg.norm(info.v)) * dt
            if small < step_tol:
                reason = IKReason.CONVERGED.value
                break
            if it % check_every == 0 and small < 1e3 * step_tol:  # slow creep: stop once the goals are met
                pos, rot = goal_errors(q)
                if pos <= pos_tol and rot <= rot_tol:
                    reason = IKReason.CONVERGED.value
                    break
        pos, rot = goal_errors(q)
        viol = self.violation(q)
        ok = reason == IKReason.CONVERGED.value and pos <= pos_tol and rot <= rot_tol and viol <= 1e-9
        if reason == IKReason.CONVERGED.value and not ok:
            reason = IKReason.STALLED.value
        state = self.state(q)
        errs = [float(np.linalg.norm(t.error(state))) for t in tasks]
        return WholeBodyResult(q, ok, pos, rot, it, reason, viol, errs)
