"""The walking controller: a measurement in, a command out, for any humanoid description.

::

    ctrl = WalkingController(robot, settings, period=plant.period)
    plant.reset(ctrl.initial_posture())          # standing at the walking width, at rest
    ctrl.reset(plant.measure())
    ctrl.walk(steps=10)                          # footsteps from where the feet are, a DCM plan
    for _ in range(n):
        plant.apply(ctrl.step(plant.measure()))
        plant.step()

It runs at the servo ``period`` (the plant's) and ticks at the tracking rate: on a tick it reads the
state (its estimator), runs the stabilizers (:mod:`.stabilizer`, the foot force difference), and
solves one IK step (:class:`~.tracking.WalkTracker`) towards the plan (:class:`~.planner.DcmPlanner`);
between ticks it streams the references (:class:`~icubkin.control.JointStream`). It reads nothing
but the measurement. After the plan ends it holds the last posture (standing).

World frame of the robot's floating-base tree (z up, the floor z = 0). Units SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control.ankle_damping import AnkleDamping
from ..control.command import Command
from ..control.force_difference import FootForceDifference
from ..control.measurement import Measurement
from ..control.streaming import JointStream
from ..errors import IcubkinError
from ..estimation import FootWrenches, LegOdometry, PrivilegedEstimator
from ..model.humanoid import Humanoid
from ..options import count
from ..wholebody.humanoid import soles_of, solver_for
from .adjusting import FootstepAdjuster
from .commands import VelocityCommand, commanded, footsteps_from, unicycle_after
from .footsteps import straight, turn
from .params import WalkingError
from .plan import WalkPlan
from .planner import DcmPlanner
from .settings import WalkingSettings
from .stabilizer import DcmStabilizer, ZmpComStabilizer
from .tracking import WalkTracker, stance_at_width

__all__ = ["WalkingController", "TickRecord", "ESTIMATORS"]

#: the estimators a walk may read its state with: leg odometry (the measurement alone), or the
#: simulator's truth (privileged: for comparison only)
ESTIMATORS = ("odometry", "truth")


@dataclass(frozen=True)
class TickRecord:
    """What one tick did (for the log): ``t`` [s]; ``q_ref`` (nq,) the reference after the IK step;
    ``com_plan`` (3,) the plan's CoM at the tick's target sample; ``com_cmd`` (3,) the CoM task's
    target (plan plus feedback); ``dcm_plan``, ``dcm_meas`` (2,); ``zmp_plan`` (2,); ``qp_ok``."""

    t: float
    q_ref: np.ndarray
    com_plan: np.ndarray
    com_cmd: np.ndarray
    dcm_plan: np.ndarray
    dcm_meas: np.ndarray
    zmp_plan: np.ndarray
    qp_ok: bool
    base_est: np.ndarray
    com_est: np.ndarray
    com_vel_est: np.ndarray
    contact_est: np.ndarray


class WalkingController:
    """Walks ``robot`` (a :class:`~icubkin.model.humanoid.Humanoid`) with ``settings``.

    Args:
        robot: the description.
        settings: :class:`~.settings.WalkingSettings` (the robot's: ``robots/<name>/walking.py``).
        period: the servo period [s] at which :meth:`step` is called (the plant's).

    State: :attr:`plan` (the current :class:`WalkPlan`), :attr:`q_ref` (the reference robot),
    :attr:`last_tick` (a :class:`TickRecord`, or None), :attr:`ticked` (whether the last step ticked).
    """

    def __init__(self, robot: Humanoid, settings: WalkingSettings, period: float):
        if settings.estimator not in ESTIMATORS:
            raise IcubkinError(f"unknown estimator {settings.estimator!r}; choose from {', '.join(ESTIMATORS)}")
        self.robot, self.s = robot, settings
        self.dt = 1.0 / settings.tracking.rate
        self.period = float(period)
        self.substeps = max(1, round(self.dt / float(period)))
        tr, st = settings.tracking, settings.stabilizer
        self.solver = solver_for(robot, limit_gain=tr.limit_gain, collision_gain=tr.collision_gain)
        self.planner = DcmPlanner(settings.params, soles_of(robot), self.dt)
        self.estimator = LegOdometry(robot) if settings.estimator == "odometry" else PrivilegedEstimator(robot)
        self.feet = FootWrenches(robot)
        self.dcm = DcmStabilizer(st.dcm_gain, st.dcm_filter, st.feedback_clip)
        self.zmp_com = ZmpComStabilizer(st.zmp_gain, st.com_fb_gain, st.feedback_clip)
        self.force = FootForceDifference(st.force_gain, st.force_leak, st.force_clip)
        cols = robot.tree.columns(robot.actuated)
        self.stream = JointStream(settings.stream, cols, self.substeps, self.dt)
        self.ankle = AnkleDamping(robot, settings.ankle, robot.actuated) if settings.ankle else None
        self.adjuster = FootstepAdjuster(settings.adjust) if settings.adjust else None
        inward = (-1.0, 1.0)  # the sole frames' y points left: inward is -y for the left foot
        zx, zy = settings.params.zmp_offset
        self._cop_goal = np.array([[zx, side * zy] for side in inward])  # each foot's ZMP point, its sole frame
        self.tracker: WalkTracker | None = None
        self.last_tick: TickRecord | None = None
        self.ticked = False
        self._n = 0
        self._zmp = (np.zeros(2), 0)

    # --- set-up ------------------------------------------------------------------------------------
    def initial_posture(self) -> np.ndarray:
        """The posture (nq,) to start from: the description's standing pose, its stance widened to
        the walking width when :attr:`WalkingSettings.start_at_width` (a :class:`WalkingError` says
        why when the legs cannot)."""
        q = np.array(self.robot.standing_q)
        if self.s.start_at_width:
            q = stance_at_width(self.solver, self.robot, q, self.s.params.width)
        return q

    def reset(self, measurement: Measurement, q_ref=None) -> None:
        """Start from ``measurement`` (the robot at rest), the reference robot at ``q_ref`` (nq,)
        (default :meth:`initial_posture`)."""
        q = self.initial_posture() if q_ref is None else np.asarray(q_ref, dtype=float).copy()
        self.tracker = WalkTracker(self.robot, self.solver, self.s.tracking, q)
        self.estimator.reset(measurement, q)
        self.stream.reset(q)
        for part in (self.dcm, self.zmp_com, self.force, self.ankle, self.adjuster):
            if part is not None:
                part.reset()
        self.planner.plan, self.planner.plans = None, []
        self.last_tick, self.ticked, self._n = None, False, 0
        self._zmp = (np.zeros(2), 0)  # a previous run's samples must not reach this run's first tick
        self._t0 = float(measurement.t)

    @property
    def q_ref(self) -> np.ndarray:
        return self._tracker().q

    @property
    def plan(self) -> WalkPlan | None:
        return self.planner.plan

    def _tracker(self) -> WalkTracker:
        if self.tracker is None:
            raise IcubkinError("WalkingController.reset(measurement) first")
        return self.tracker

    def walk(
        self,
        steps: int,
        step_length: float | None = None,
        turn_deg: float = 0.0,
        command: VelocityCommand | None = None,
        max_step: float = math.inf,
    ) -> WalkPlan:
        """Plan ``steps`` steps from the reference robot's feet, starting now: straight ahead by
        ``step_length`` [m] (default the pattern's), or turning ``turn_deg`` [deg] over the walk
        (``turn_deg / (steps - 1)`` per step, the last step closing the feet), or at the velocity
        ``command`` (:func:`~.commands.commanded`, at most ``max_step`` [m] a step). Returns the plan."""
        n = count(steps, "steps", minimum=1)
        tr = self._tracker()
        tree, (lf, rf), p = self.robot.tree, self.robot.feet, self.s.params
        T_l, T_r = tree.fk(tr.q, lf.sole), tree.fk(tr.q, rf.sole)
        t0 = self._t0 + self._n * self.period  # the servo periods stepped since reset
        L = p.step_length if step_length is None else float(step_length)
        if command is not None:
            plan_steps = commanded(command, n, left=T_l, right=T_r, params=p, max_step=max_step, t0=t0)
        elif turn_deg:
            per_step = math.radians(turn_deg) / max(1, n - 1)
            plan_steps = turn(n, per_step, left=T_l, right=T_r, step_length=L, params=p, t0=t0)
        else:
            plan_steps = straight(n, L, left=T_l, right=T_r, params=p, t0=t0)
        plan = self.planner.plan_walk(plan_steps, tree.com(tr.q), t0=t0)
        tr.start(plan)
        return plan

    def command(self, command: VelocityCommand, max_step: float, steps: int | None = None) -> WalkPlan:
        """Follow the velocity ``command`` from now: the footsteps not yet lifted off (as many as were
        left, or ``steps``) re-generated by the unicycle (:mod:`.commands`) from the latest
        footprint, bounded by ``max_step`` [m] a step; the walk re-planned from the last tick's
        estimated CoM and CoM velocity. Raises :class:`WalkingError` when no footstep is left, the
        command is out of bounds or the re-plan cannot keep the ZMP inside the support polygon."""
        plan, tick = self.planner.plan, self.last_tick
        if plan is None or tick is None:
            raise WalkingError("command(...) follows a walk in progress: walk(...) and step(...) first")
        t = float(plan.t[plan.index(self._t0 + self._n * self.period)])
        remaining = self.planner.remaining(t)
        flying = [s for s in remaining if s.t_start < t - 1e-9]
        todo = [s for s in remaining if s.t_start >= t - 1e-9]
        if not todo:
            raise WalkingError(f"no footstep left to re-plan at t = {t:g} s")
        k = plan.index(t)
        mid, heading, z = unicycle_after(plan.steps, plan.left[k], plan.right[k], t, self.s.params.width)
        n = len(todo) if steps is None else count(steps, "steps", minimum=1)
        new = footsteps_from(
            command,
            n,
            mid=mid,
            heading=heading,
            z=z,
            side=todo[0].side,
            t_lift=todo[0].t_start,
            params=self.s.params,
            max_step=max_step,
        )
        moved = self.planner.replan(t, tick.com_est, tick.com_vel_est, flying + new)
        self.dcm.reset()  # the new plan's DCM starts on the estimated one
        return moved

    # --- the loop ----------------------------------------------------------------------------------
    def step(self, measurement: Measurement) -> Command:
        """The command for the next servo period (a tick every ``substeps`` calls)."""
        tr = self._tracker()
        self.estimator.update(measurement)
        k = self._n % self.substeps
        self.ticked = k == 0
        if self.s.stabilizer.zmp_gain:
            self._accumulate_zmp(measurement)
        if self.ticked:
            previous = tr.q.copy()
            self._tick(measurement)
            self.stream.tick(previous, tr.q)
        self._n += 1
        command = self.stream.command(k, measurement.tau)
        if self.ankle is None:
            return command
        w = self.feet.sole_wrenches(measurement)
        self.ankle.step(w, self.feet.centres_of_pressure(w), self._cop_goal, self.period)
        return self.ankle.apply(command)

    def _tick(self, m: Measurement) -> None:
        tr, plan, dt = self._tracker(), self.planner.plan, self.dt
        if plan is None:  # nothing to walk: hold the reference
            self.last_tick = None
            return
        state = self.estimator.state(self._t0 + self._n * self.period)  # now, on the controller's clock
        dcm = state.dcm(plan.omega)
        N = len(plan)
        i = plan.index(m.t)
        j, i_now, k_prev = min(i + 1, N - 1), min(i, N - 1), int(np.clip(i - 1, 0, N - 1))
        dcm_shift = self.dcm.step(plan.dcm[i_now], dcm) if self.dcm.active else None
        if self.adjuster is not None:
            error = -self.dcm.error if self.dcm.active else dcm - plan.dcm[i_now]  # measured minus planned
            moved = self.adjuster.adjust(self.planner, m.t, state.com, state.com_vel, error)
            if moved is not None:  # the new plan's DCM starts on the measured one: no error left
                plan, N = moved, len(moved)
                i = plan.index(m.t)
                j, i_now, k_prev = min(i + 1, N - 1), min(i, N - 1), int(np.clip(i - 1, 0, N - 1))
                self.dcm.reset()
                dcm_shift = self.dcm.step(plan.dcm[i_now], dcm) if self.dcm.active else None
        forces = self.feet.vertical(m) if self.force.gain > 0.0 else np.zeros(2)
        zmp = self._tick_zmp()
        offset = self.zmp_com.step(plan.zmp[k_prev], zmp, plan.com[k_prev], state.com, dt)
        share = None
        if plan.contact[k_prev].all():
            share = self.force.share_between(plan.zmp[k_prev], plan.left[k_prev][:3, 3], plan.right[k_prev][:3, 3])
        dz = self.force.step(forces[0], forces[1], share, dt)
        com_cmd, target = tr.com_target(plan, j, offset, dcm_shift, dt)
        ok = tr.tick(plan, j, target, dz, dt)
        if self.ankle is not None:
            self.ankle.axes(state.q)
        contact = plan.contact[i_now] if self.estimator.contact is None else self.estimator.contact
        self.last_tick = TickRecord(
            m.t,
            tr.q.copy(),
            plan.com[j].copy(),
            com_cmd,
            plan.dcm[i_now].copy(),
            dcm,
            plan.zmp[i_now].copy(),
            ok,
            state.q[:6].copy(),
            state.com,
            state.com_vel,
            np.array(contact, dtype=bool),
        )

    def _accumulate_zmp(self, m: Measurement) -> None:
        """Add this period's ZMP from the feet's F/T sensors to the tick's average."""
        w = self.feet.sole_wrenches(m)
        tree, q = self.robot.tree, self.estimator.q()
        cops = self.feet.centres_of_pressure(w)
        pts, fz = [], []
        for i, foot in enumerate(self.robot.feet):
            if w[i, 2] > 0.0:
                cop = cops[i]
                T = tree.fk(q, foot.sole)
                pts.append(T[:2, :2] @ cop + T[:2, 3])
                fz.append(w[i, 2])
        if fz:
            total, n = self._zmp
            self._zmp = (total + np.average(pts, axis=0, weights=fz), n + 1)

    def _tick_zmp(self) -> np.ndarray | None:
        total, n = self._zmp
        self._zmp = (np.zeros(2), 0)
        return total / n if n else None
