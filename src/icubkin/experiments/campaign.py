"""Randomised campaigns: many walks, each pushed and perturbed at random, one Dask task a trial.

A campaign is ``trials`` draws from ``seed``. Trial ``i`` draws everything from its own generator
``numpy.random.default_rng([seed, i])``, so its world depends on ``(seed, i)`` alone, not on how many
workers run the campaign or in which order they finish: the same seed gives the same table from 1
worker or from 20. Each trial is a :class:`~.walk.WalkExperiment` in MuJoCo on the controller of the
robot's profile (leg odometry, exact sensors unless the model errors say otherwise), with:

- **a push** at the pelvis of ``impulse`` [N s] over ``push_duration`` [s] (150 N for 0.05 s is
  7.5 N s), towards a direction drawn uniformly in [0, 360) degrees of the start frame (0 the
  walking direction, 90 the robot's left), at a gait phase drawn uniformly in [0, 1) of the third
  step (0: its lift-off); an impulse range ``(lo, hi)`` draws the impulse uniformly too;
- **model errors** (``model_errors``): every link's mass and inertia times U(0.9, 1.1), friction
  U(0.4, 1.0), encoder offsets U(+-0.02 rad), a sensor delay U(0, 10) ms on top of the robot's own
  noise and delay, and a floor with either a 5 mm plate or a +-10 mm step somewhere 0.2-0.7 m ahead
  (the protocol of issue 21, after MuJoCo Playground's humanoid randomisation).

A trial *survives* when the walk completes every step without a fall (issue 12's fall: the base
drops, or a body other than the soles touches the floor). Units SI; directions in degrees.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from ..errors import IcubkinError
from ..options import count, positive

__all__ = ["CampaignSettings", "TrialSpec", "draw_trials", "run_trial", "wilson_interval"]


@dataclass(frozen=True)
class CampaignSettings:
    """The campaign (see the module docstring): ``robot``, ``trials``, ``seed``, ``steps`` of each walk,
    ``impulse`` [N s] (a float, or a ``(lo, hi)`` range drawn uniformly; 0: no push), ``push_duration``
    [s], ``model_errors`` (the randomised world), ``push_step`` (the step whose phase the push is
    drawn in, 1-based), ``step_adjustment`` (False: the walks keep their footsteps, for comparison)."""

    robot: str = "icub"
    trials: int = 64
    seed: int = 0
    steps: int = 10
    impulse: float | tuple[float, float] = 7.5
    push_duration: float = 0.05
    model_errors: bool = False
    push_step: int = 3
    step_adjustment: bool = True

    def __post_init__(self):
        count(self.trials, "trials", minimum=1)
        count(self.steps, "steps", minimum=1)
        positive(self.push_duration, "push_duration")
        lo, hi = self.impulse_range
        if not (0.0 <= lo <= hi and math.isfinite(hi)):
            raise IcubkinError(f"the impulse must be >= 0 N s (or a range lo <= hi), got {self.impulse!r}")
        if not 1 <= self.push_step <= self.steps:
            raise IcubkinError(f"push_step {self.push_step} must be one of the walk's {self.steps} steps")

    @property
    def impulse_range(self) -> tuple[float, float]:
        if isinstance(self.impulse, tuple | list):
            lo, hi = (float(v) for v in self.impulse)
            return lo, hi
        return float(self.impulse), float(self.impulse)


@dataclass(frozen=True)
class TrialSpec:
    """One trial's world: its ``index``; the push (``impulse`` [N s], ``direction_deg``, ``phase`` in
    the step, ``t_push`` [s]); the model errors (``mass_spread``, ``friction`` (None: nominal),
    ``joint_offsets`` [rad], ``delay_ms``, ``floor`` (a spec for :func:`icubkin.sim.parse_floor`, ""
    flat), ``sensing``); ``error_seed`` for the per-link draws."""

    index: int
    impulse: float
    direction_deg: float
    phase: float
    t_push: float
    mass_spread: float = 0.0
    friction: float | None = None
    joint_offsets: float = 0.0
    delay_ms: float = 0.0
    floor: str = ""
    sensing: str = "exact"
    error_seed: int = 0
    settings: dict = field(default_factory=dict)


def _push_time(settings: CampaignSettings, phase: float) -> float:
    from ..robots.profiles import robot_profile

    p = robot_profile(settings.robot).walking(False).params
    return p.initial_double_support + (settings.push_step - 1 + phase) * p.step_duration


def draw_trials(settings: CampaignSettings) -> list[TrialSpec]:
    """The campaign's trials, each drawn from ``default_rng([seed, index])`` (see the module docstring)."""
    lo, hi = settings.impulse_range
    out = []
    for i in range(settings.trials):
        rng = np.random.default_rng([settings.seed, i])
        impulse = float(rng.uniform(lo, hi)) if hi > lo else lo
        direction, phase = float(rng.uniform(0.0, 360.0)), float(rng.uniform(0.0, 1.0))
        extra: dict = {}
        if settings.model_errors:
            x = float(rng.uniform(0.2, 0.7))
            floor = (
                f"plate:x={x:.3f},height=0.005"
                if rng.uniform() < 0.5
                else f"step:x={x:.3f},height={rng.choice([-0.01, 0.01]):.3f}"
            )
            extra = dict(
                mass_spread=0.1,
                friction=float(rng.uniform(0.4, 1.0)),
                joint_offsets=0.02,
                delay_ms=float(rng.uniform(0.0, 10.0)),
                floor=floor,
                sensing="robot",
                error_seed=int(rng.integers(0, 2**31 - 1)),
            )
        out.append(
            TrialSpec(
                i,
                impulse,
                direction,
                phase,
                _push_time(settings, phase),
                settings=asdict(settings),
                **extra,
            )
        )
    return out


def run_trial(spec: TrialSpec) -> dict:
    """Walk ``spec``'s world in MuJoCo; the table's row (a flat dict of numbers and strings)."""
    from ..sim.disturbances import Disturbances, ModelErrors, PushSpec
    from ..sim.floor import parse_floor
    from .walk import WalkExperiment, WalkSettings

    fields: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in spec.settings.items()}
    s = CampaignSettings(**fields)
    force = spec.impulse / s.push_duration
    pushes = (PushSpec(spec.t_push, force, s.push_duration, spec.direction_deg),) if spec.impulse > 0.0 else ()
    errors = ModelErrors(
        mass_spread=spec.mass_spread,
        friction=spec.friction,
        joint_offset_noise=spec.joint_offsets,
        seed=spec.error_seed,
    )
    world = Disturbances(pushes=pushes, errors=errors, floor=parse_floor(spec.floor), delay=spec.delay_ms * 1e-3)
    exp = WalkExperiment(
        WalkSettings(
            robot=s.robot, steps=s.steps, disturbances=world, sensing=spec.sensing, step_adjustment=s.step_adjustment
        )
    )
    row = {k: v for k, v in asdict(spec).items() if k != "settings"}
    row["friction"] = float("nan") if spec.friction is None else spec.friction
    try:
        summary = exp.summary(exp.run())
    except IcubkinError as e:  # one trial's failure is its row, not the campaign's end
        return {**row, **_failed(str(e))}
    survived = (not summary["fell"]) and summary["steps_completed"] == summary["steps_planned"]
    margin = summary["min_zmp_margin_m"]
    row.update(
        survived=bool(survived),
        fell=bool(summary["fell"]),
        fall_time_s=float("nan") if summary["fall_time_s"] is None else float(summary["fall_time_s"]),
        steps_completed=int(summary["steps_completed"]),
        min_zmp_margin_m=float("nan") if margin is None else float(margin),
        max_foot_slip_m=float(summary["max_foot_slip_m"]),
        adjustments=int(sum(a["applied"] for a in summary["step_adjustments"])),
        error="",
    )
    return row


def _failed(reason: str) -> dict:
    """The outcome columns of a trial that raised: not survived, the reason in ``error``."""
    nan = float("nan")
    return dict(
        survived=False,
        fell=False,
        fall_time_s=nan,
        steps_completed=0,
        min_zmp_margin_m=nan,
        max_foot_slip_m=nan,
        adjustments=0,
        error=reason,
    )


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (default 95 %): ``(low, high)``."""
    if n <= 0:
        raise IcubkinError("a proportion needs at least one trial")
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)
