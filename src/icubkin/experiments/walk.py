"""The walk: a humanoid walking a DCM plan in MuJoCo, measured from the simulator's truth.

:class:`WalkExperiment` wires a robot (:func:`icubkin.robots.robot_profile`), the walking controller
(:class:`icubkin.walking.WalkingController`, reading only its measurements) and a plant
(:class:`icubkin.sim.MujocoPlant`, by default the robot's walking servos and the privileged base
channel the controller's ``truth`` estimator reads): ``run(plant)`` -> :class:`WalkRun` ->
:meth:`~WalkExperiment.summary` (the numbers and the goals, :mod:`.walk_summary`) ->
:meth:`~WalkExperiment.files` (log, plot, GIF, :mod:`.walk_files`).

World frame of the robot's tree (z up, the floor z = 0). SI units.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import IcubkinError
from ..model.humanoid import Humanoid
from ..options import count, non_negative, positive
from ..robots.profiles import robot_profile
from ..sim.disturbances import Disturbances
from ..walking import ESTIMATORS, WalkingController, WalkingError, WalkPlan
from .loop import LoggedRun, LoopLog, run_loop

__all__ = ["WalkSettings", "WalkRun", "WalkExperiment", "SENSING"]

#: how well the simulated robot senses itself: its own figures (noise and delay), or exactly
SENSING = ("robot", "exact")


@dataclass(frozen=True)
class WalkSettings:
    """The walk to run: ``robot`` (a :data:`icubkin.robots.profiles.ROBOTS` name), ``steps``, ``step_length`` [m]
    and ``step_duration`` [s] (None: the robot's), ``turn_deg`` (the heading change of the whole
    walk), ``feedback`` (False: the stabilizer off), ``settle`` [s] simulated after the plan;
    ``commands``: :class:`~icubkin.walking.VelocityCommand` s (the first starts the walk, each later one
    is followed from its time on: the footsteps re-generated, the walk re-planned);
    ``step_adjustment`` (False: the footsteps as planned, whatever the DCM does)."""

    robot: str = "icub"
    steps: int = 10
    step_length: float | None = None
    step_duration: float | None = None
    turn_deg: float = 0.0
    feedback: bool = True
    settle: float = 0.5
    disturbances: Disturbances = field(default_factory=Disturbances)
    estimator: str = "odometry"
    sensing: str = "exact"
    commands: tuple = ()
    step_adjustment: bool = True

    def __post_init__(self):
        if self.sensing not in SENSING:
            raise IcubkinError(f"unknown sensing {self.sensing!r}; choose from {', '.join(SENSING)}")
        if self.estimator not in ESTIMATORS:
            raise IcubkinError(f"unknown estimator {self.estimator!r}; choose from {', '.join(ESTIMATORS)}")
        count(self.steps, "steps", minimum=1)
        if self.step_length is not None:
            non_negative(abs(self.step_length), "step_length")
        if self.step_duration is not None:
            positive(self.step_duration, "step_duration")
        non_negative(self.settle, "settle")


@dataclass
class WalkRun(LoggedRun):
    """What a walk logged: the settings, the controller's settings (``walking``), the robot (its
    :class:`~icubkin.model.humanoid.Humanoid`),
    the :class:`WalkPlan`, its computation time ``plan_s`` [s], the servos' joints (``actuated``)
    and torque limits, the :class:`~.loop.LoopLog` (truth per physics step, the controller's ticks),
    ``base_height0`` [m] (the standing base height) and ``estimator``."""

    settings: WalkSettings
    walking: object
    robot: Humanoid
    plan: WalkPlan
    plan_s: float
    actuated: tuple[str, ...]
    torque_limits: np.ndarray
    log: LoopLog
    base_height0: float
    estimator: str = "truth"
    wall_s: float | None = None
    footsteps: tuple = ()
    adjustments: tuple = ()
    command_changes: tuple = ()
    plans: tuple = ()

    def planned(self, name: str, t: np.ndarray) -> np.ndarray:
        """The plan's ``name`` (``"com"``, ``"zmp"``, ...) at the times ``t`` (n,) [s], from the plan in
        force at each (the last re-plan made by then: step adjustments and commands re-plan)."""
        plans = self.plans or (self.plan,)
        starts = np.array([p.t0 for p in plans])
        which = np.clip(np.searchsorted(starts, t + 1e-9, side="right") - 1, 0, len(plans) - 1)
        out = np.empty((len(t), *getattr(plans[0], name).shape[1:]))
        for j, p in enumerate(plans):
            rows = which == j
            k = np.clip(np.rint((t[rows] - p.t0) / p.dt).astype(int), 0, len(p) - 1)
            out[rows] = getattr(p, name)[k]
        return out

    @property
    def steps(self) -> tuple:
        """The footsteps as walked: the plan's, with any the step adjustment moved."""
        return tuple(self.footsteps) or tuple(self.plan.steps)


class _Commanded:
    """The controller, told each later velocity command at its time (an operator's input, not a
    measurement); records each change ``{t_s, vx, vy, wz, applied, reason}``."""

    def __init__(self, ctrl, commands, max_step: float):
        self.ctrl, self.pending, self.max_step = ctrl, list(commands), max_step
        self.applied: list[dict] = []

    @property
    def ticked(self) -> bool:
        return self.ctrl.ticked

    @property
    def last_tick(self):
        return self.ctrl.last_tick

    def step(self, m):
        while self.pending and m.t >= self.pending[0].t - 1e-9 and self.ctrl.last_tick is not None:
            c = self.pending.pop(0)
            row = {"t_s": c.t, "vx": c.vx, "vy": c.vy, "wz": c.wz, "applied": True, "reason": ""}
            try:
                self.ctrl.command(c, self.max_step)
            except WalkingError as e:
                row.update(applied=False, reason=str(e))
            self.applied.append(row)
        return self.ctrl.step(m)


class WalkExperiment:
    """The walk of ``settings`` (see the module docstring)."""

    name = "walk"
    needs_rendering = False  # runs without OpenGL (the GIF is optional)

    def __init__(self, settings: WalkSettings | None = None):
        self.settings = settings or WalkSettings()
        self.profile = robot_profile(self.settings.robot)

    def controller_settings(self):
        """The walking controller's settings: the robot's, with this walk's step length and duration."""
        s = self.settings
        w = self.profile.walking(bool(s.turn_deg))
        params = w.params
        if s.step_duration is not None:
            params = replace(params, step_duration=s.step_duration)
        if s.step_length is not None:
            params = replace(params, step_length=s.step_length)
        w = replace(w, params=params, estimator=s.estimator)
        if not s.step_adjustment:
            w = replace(w, adjust=None)
        return w if s.feedback else w.without_feedback()

    def plant(self):
        """The MuJoCo plant a walk runs in: the robot's walking servos, the settings' disturbances,
        and the privileged base channel only for the ``truth`` estimator."""
        from ..sim import MujocoPlant, SensorNoise

        robot, s, p = self.profile.humanoid(), self.settings, self.profile
        noisy = s.sensing == "robot"
        world = s.disturbances
        if noisy:  # the robot's own delay, before any the settings add
            world = replace(world, delay=world.delay + p.sensor_delay)
        return MujocoPlant(
            robot,
            actuation=p.walk_actuation(robot),
            privileged=s.estimator == "truth",
            noise=SensorNoise(**p.sensor_noise, seed=world.errors.seed) if noisy else None,
            disturbances=world,
        )

    def run(self, plant=None, *, keep_qpos: bool = False) -> WalkRun:
        """Walk in ``plant`` (default :meth:`plant`); ``keep_qpos`` keeps MuJoCo's states (to render)."""
        s = self.settings
        plant = plant or self.plant()
        robot = plant.robot
        wall = time.perf_counter()
        ctrl = WalkingController(robot, self.controller_settings(), plant.period)
        q0 = ctrl.initial_posture()
        plant.reset(q0)
        ctrl.reset(plant.measure(), q0)
        t0 = time.perf_counter()
        reach = ctrl.s.adjust.bounds.length[1] if ctrl.s.adjust is not None else math.inf
        if s.commands:
            plan = ctrl.walk(s.steps, command=s.commands[0], max_step=reach)
        else:
            plan = ctrl.walk(s.steps, s.step_length, s.turn_deg)
        plan_s = time.perf_counter() - t0
        ticks = len(plan) + round(s.settle * ctrl.s.tracking.rate)
        driver = _Commanded(ctrl, s.commands[1:], reach)
        log = run_loop(plant, driver, ticks * ctrl.substeps, keep_qpos=keep_qpos)
        return WalkRun(
            s,
            ctrl.s,
            robot,
            plan,
            plan_s,
            plant.joints,
            plant.torque_limits,
            log,
            float(q0[2]),
            estimator=ctrl.estimator.name,
            wall_s=time.perf_counter() - wall,
            footsteps=ctrl.planner.footsteps(),
            command_changes=tuple(driver.applied),
            plans=tuple(ctrl.planner.plans),
            adjustments=tuple(a.describe() for a in ctrl.adjuster.history) if ctrl.adjuster else (),
        )

    def summary(self, run: WalkRun) -> dict:
        from .walk_summary import summary

        return summary(run, speed_goal=self.profile.walk_speed)

    def files(self, run: WalkRun, summary: dict, out, render: bool, plant=None) -> dict:
        """The file makers (``{name: () -> path}``): the log and the plot; with ``render`` the GIF
        (``plant``: the one the run used, which renders the kept states)."""
        from . import walk_files
        from .render import render_run

        makers = {
            "log": lambda: walk_files.save_log(run, out / "walk_log.npz"),
            "plot": lambda: walk_files.save_plot(run, summary, out / "walk.png"),
        }
        if render:
            makers["animation"] = lambda: render_run(plant, run, out / "walk.gif", fps=10.0, speed=1.0)
        return makers
