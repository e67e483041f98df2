"""Step adjustment in the loop: the swing in progress lands elsewhere, or sooner, when the measured DCM
says the plan's footstep can no longer catch the robot (:class:`FootstepAdjuster`).

Every tick of a swing (until ``freeze`` before its touch-down) the adjuster asks the step-timing QP
(:class:`~.step_adjust.StepAdjuster`, Khadiv et al. 2020) where and when the swing foot should land
for the DCM the robot has. The QP's pendulum keeps the ZMP on the stance foot's point for the rest of
the swing, which a plan need not do exactly (a re-plan's first ZMP bump lasts into the swing), so
the QP is handed the DCM the plan would need for its own landing under that model *plus the
measured DCM's error against the plan*: on the plan it returns the plan's footstep exactly. It is
asked only once the error exceeds ``ankle_room`` [m]: a DCM that close to the plan's is one the ZMP,
moving inside the sole, brings back (the stabilizer's job), and a steady tracking error of a few
millimetres, which the QP would multiply by up to ``exp(omega T)`` (13 for a 0.6 s swing at
4.2/s), must move nothing. Past it the step takes the whole error, so the re-plan's ZMP has little
left to do inside the sole.

When the answer moves the landing by ``trigger`` [m] or more, or its time by ``retime_trigger``
[s] or more, the walk is re-planned from the measured CoM and CoM velocity
(:meth:`~.planner.DcmPlanner.replan`): the swing continues from where its foot is, at its velocity,
to the new landing (:class:`~.footsteps.SwingResume`); the footsteps after it move and shift in time
with it; the new plan's DCM starts on the measured one and its ZMP must keep ``replan_margin`` [m]
inside the support polygon (a re-plan that cannot is refused and the walk keeps its plan; the
refusal is recorded). Smaller answers are left to the stabilizer: the QP's model has no ankle, and
the ZMP's room inside the sole corrects a few millimetres of DCM error by itself.

Reach and self-collision are the QP's bounds in the stance foot's frame (:class:`~.step_adjust.StepBounds`:
the next ZMP point's forward reach, its distance to the side of the swing foot, never across), and
the re-plan refuses footprints whose contact boxes overlap. World frame, z up; SI units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..options import non_negative, positive
from .footsteps import Footstep, SwingResume, yaw_of
from .params import WalkingError
from .pattern import zmp_point
from .plan import WalkPlan
from .planner import DcmPlanner
from .step_adjust import StepAdjuster, StepBounds, StepWeights, double_support_coupling
from .swing import lift_profile

__all__ = ["StepAdjustSettings", "FootstepAdjuster", "Adjustment"]

#: [s] the earliest touch-down after now the QP may choose: a re-plan needs two samples before its
#: first event (three 10 ms ticks leave one to spare)
_LANDING_MARGIN = 0.03


@dataclass(frozen=True)
class StepAdjustSettings:
    """The adjuster's settings (see the module docstring): ``bounds`` and ``weights`` of the QP,
    ``ankle_room`` [m] the DCM error left to the ankles, ``trigger`` [m] and ``retime_trigger`` [s] the
    least change that re-plans, ``freeze`` [s] before a touch-down when the landing no longer changes,
    ``replan_margin`` [m] the ZMP margin a re-plan keeps. No defaults: a robot's values live with the
    robot (``robots/<name>/walking.py``)."""

    bounds: StepBounds
    weights: StepWeights
    ankle_room: float
    trigger: float
    retime_trigger: float
    freeze: float
    replan_margin: float

    def __post_init__(self):
        non_negative(self.ankle_room, "StepAdjustSettings.ankle_room")
        positive(self.trigger, "StepAdjustSettings.trigger")
        positive(self.retime_trigger, "StepAdjustSettings.retime_trigger")
        non_negative(self.freeze, "StepAdjustSettings.freeze")
        non_negative(self.replan_margin, "StepAdjustSettings.replan_margin")


@dataclass(frozen=True)
class Adjustment:
    """One re-plan the adjuster tried: at ``t`` [s] the ``side`` swing's landing moved by ``shift``
    (2,) [m] and its touch-down by ``retime`` [s]; ``applied`` False with ``reason`` when the re-plan
    was refused."""

    t: float
    side: str
    shift: np.ndarray
    retime: float
    applied: bool
    reason: str = ""

    def describe(self) -> dict:
        return {
            "t_s": round(self.t, 4),
            "side": self.side,
            "shift_m": [round(float(v), 4) for v in self.shift],
            "retime_s": round(self.retime, 4),
            "applied": self.applied,
            "reason": self.reason,
        }


def _swing_state(plan: WalkPlan, k: int, step: Footstep) -> SwingResume:
    """Where the ``step`` swing's foot is at sample ``k`` of ``plan``: pose, velocity (central
    differences of the plan's poses), lift phase and the floor under its lift."""
    poses = plan.sole(step.side)
    t = float(plan.t[k])
    a, b = max(k - 1, 0), min(k + 1, len(plan) - 1)
    span = float(plan.t[b] - plan.t[a])
    velocity = (poses[b, :3, 3] - poses[a, :3, 3]) / span
    dyaw = (yaw_of(poses[b]) - yaw_of(poses[a]) + np.pi) % (2.0 * np.pi) - np.pi
    r = step.resume
    if r is None:
        phase = (t - step.t_start) / step.duration
    else:
        phase = r.phase + (t - r.t) / (step.t_end - r.t) * (1.0 - r.phase)
    p = plan.params
    floor = float(poses[k, 2, 3] - p.step_height * lift_profile(phase, p.apex_time))
    return SwingResume(t, poses[k].copy(), velocity, dyaw / span, min(float(phase), 1.0 - 1e-9), floor)


def _moved(pose: np.ndarray, shift: np.ndarray) -> np.ndarray:
    out = pose.copy()
    out[:2, 3] += shift
    return out


class FootstepAdjuster:
    """Moves the swing in progress when the measured DCM needs it (see the module docstring).

    State: :attr:`history`, every :class:`Adjustment` tried, in order."""

    def __init__(self, settings: StepAdjustSettings):
        self.s = settings
        self.history: list[Adjustment] = []
        self._qp: StepAdjuster | None = None

    def reset(self) -> None:
        self.history = []

    def _solver(self, omega: float, coupling: float) -> StepAdjuster:
        qp = self._qp
        if qp is None or abs(qp.omega - omega) > 1e-12 or abs(qp.coupling - coupling) > 1e-12:
            self._qp = qp = StepAdjuster(omega, self.s.bounds, self.s.weights, _LANDING_MARGIN, coupling)
        return qp

    def _answer(self, plan: WalkPlan, stance: str, T_stance, step: Footstep, after, elapsed: float, error):
        """The QP's answer for ``step`` swung from the ``stance`` sole at ``T_stance`` (4, 4), ``elapsed``
        [s] after its lift-off, the DCM ``error`` (2,) [m] off the plan; None when the QP fails."""
        offset = plan.params.zmp_offset
        u0 = zmp_point(T_stance, stance, offset)
        nominal = zmp_point(step.pose, step.side, offset)
        b_nom = plan.dcm[plan.index(step.t_end)] - nominal
        # the DCM that lands nominally under the QP's pendulum, then the error on top
        consistent = u0 + (nominal + b_nom - u0) * np.exp(-plan.omega * (step.duration - elapsed))
        # the double support after the landing moves the ZMP from the stance point to the landing's:
        # the landing's DCM offset depends on where it is (the last step: the final one, as if to it)
        support = after.t_start - step.t_end if after is not None else plan.params.double_support
        f = double_support_coupling(plan.omega, support)
        answer = self._solver(plan.omega, f).solve(
            elapsed=elapsed,
            dcm=consistent + error,
            stance_point=u0,
            stance_yaw=yaw_of(T_stance),
            swing_side=step.side,
            nominal_point=nominal,
            nominal_duration=step.duration,
            nominal_offset=b_nom,
        )
        return answer if answer.success else None

    def adjust(self, planner: DcmPlanner, t: float, com, com_vel, dcm_error) -> WalkPlan | None:
        """The re-planned walk when the swing in progress at ``t`` [s] must land elsewhere, given the
        measured CoM ``com`` (3,) [m], its velocity ``com_vel`` (3,) [m/s] and the DCM's error
        against the plan ``dcm_error`` (2,) [m] (measured minus planned, low-passed by the caller: the
        QP multiplies it by up to ``exp(omega T)``, 13 for a 0.6 s swing at omega 4.2/s; the re-plan
        starts its DCM on the plan's plus this error, its CoM on ``com``); None when the plan stands
        (no swing, too late, a small change, or a refused re-plan)."""
        plan = planner.plan
        if plan is None:
            return None
        k = plan.index(t)
        tk = float(plan.t[k])
        steps = planner.remaining(tk)
        if not steps or not steps[0].t_start < tk < steps[0].t_end - self.s.freeze:
            return None
        swing = steps[0]
        error = np.asarray(dcm_error, dtype=float)[:2]
        if float(np.linalg.norm(error)) <= self.s.ankle_room:
            return None
        stance = "r" if swing.side == "l" else "l"
        after = steps[1] if len(steps) > 1 else None
        answer = self._answer(plan, stance, plan.sole(stance)[k], swing, after, tk - swing.t_start, error)
        if answer is None:
            return None
        shift = np.asarray(answer.shift, dtype=float)
        retime = round(float(answer.retime) / plan.dt) * plan.dt  # touch-downs stay on the plan's samples
        if np.linalg.norm(shift) < self.s.trigger and abs(retime) < self.s.retime_trigger:
            return None
        # the re-plan starts from the same DCM the QP answered (the filtered one: a raw DCM's noise,
        # times exp(omega T), would swing the landing back and forth), the CoM where it is
        com = np.asarray(com, dtype=float)
        com_vel = np.asarray(com_vel, dtype=float).copy()
        com_vel[:2] = plan.omega * (plan.dcm[k] + error - com[:2])
        resume = _swing_state(plan, k, swing)
        moved = [Footstep(swing.side, _moved(swing.pose, shift), swing.t_start, swing.t_end + retime, resume)]
        moved += [Footstep(st.side, _moved(st.pose, shift), st.t_start + retime, st.t_end + retime) for st in steps[1:]]
        try:
            new = planner.replan(tk, com, com_vel, moved, zmp_margin=self.s.replan_margin)
        except WalkingError as e:
            self.history.append(Adjustment(tk, swing.side, shift, retime, False, str(e)))
            return None
        self.history.append(Adjustment(tk, swing.side, shift, retime, True))
        return new
