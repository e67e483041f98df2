"""A walk planner with a state: :class:`DcmPlanner` plans from rest and replans from a moving robot.

bipedal-locomotion-framework's ``TimeVaryingDCMPlanner`` is replanned by giving it a new list of
contact phases; this one keeps its current :class:`~.plan.WalkPlan` and makes a new one from any
instant of it: :meth:`DcmPlanner.replan` takes the robot's CoM and CoM velocity at time ``t``
(measured, not the plan's), keeps the swing in progress (same landing, same timing, the swing
foot's path continuous), the footsteps still to come (or new ones), and the plan's ZMP reference at
``t``; the new plan's DCM starts on the robot's (:mod:`.pattern`, step 2). A replan that no
footstep plan can absorb (the ZMP would have to leave the support polygon) raises
:class:`~.params.WalkingError`: that is where step adjustment has to change the footsteps.

World frame: z up, the floor under the contact boxes; times absolute [s]; SI units.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from ..wholebody.support import Sole
from .footsteps import Footstep, FootstepPlan
from .params import WalkingError, WalkParams
from .pattern import StartState, plan_from_state, plan_walk
from .plan import WalkPlan

__all__ = ["DcmPlanner"]


class DcmPlanner:
    """Plans a walk and replans it (see the module docstring).

    Args:
        params: the robot's :class:`~.params.WalkParams`.
        soles: the contact shapes (left, right) in the sole frames.
        dt: the sample period [s] (the tracker's period).
        method: "dcm" (default) or "preview" (from rest only).

    State: :attr:`plan` (the current :class:`WalkPlan`, None before :meth:`plan_walk`) and
    :attr:`plans` (every plan since the last :meth:`plan_walk`, the current one last).
    """

    def __init__(self, params: WalkParams, soles: tuple[Sole, Sole], dt: float, method: str = "dcm"):
        self.params = params
        self.soles = tuple(soles)
        self.dt = float(dt)
        self.method = method
        self.plan: WalkPlan | None = None
        self.plans: list[WalkPlan] = []

    def plan_walk(self, steps: FootstepPlan, com, t0: float = 0.0) -> WalkPlan:
        """The walk of ``steps`` from the CoM ``com`` (3,) at rest at time ``t0`` [s]; becomes :attr:`plan`."""
        self.plan = plan_walk(steps, self.params, com, dt=self.dt, soles=self.soles, method=self.method, t0=t0)
        self.plans = [self.plan]
        return self.plan

    def footsteps(self) -> tuple[Footstep, ...]:
        """The walk's footsteps as they are now: those each plan landed before the next replaced it,
        then the current plan's (a footstep moved in flight appears once, as it was last planned)."""
        out: list[Footstep] = []
        for plan, after in zip(self.plans, self.plans[1:]):
            out += [s for s in plan.steps if s.t_end <= after.t0 + 1e-9]
        if self.plans:
            out += list(self.plans[-1].steps)
        return tuple(out)

    def remaining(self, t: float) -> tuple[Footstep, ...]:
        """The current plan's footsteps that have not landed by ``t`` [s] (the swing in progress first)."""
        if self.plan is None:
            raise WalkingError("no walk planned yet: plan_walk(...) first")
        return tuple(s for s in self.plan.steps if s.t_end > t + 1e-9)

    def replan(
        self, t: float, com, com_vel, steps: Sequence[Footstep] | None = None, *, zmp_margin: float | None = None
    ) -> WalkPlan:
        """A new plan from time ``t`` [s], the CoM ``com`` (3,) [m] moving at ``com_vel`` (3,) [m/s].

        ``steps``: the footsteps from ``t`` on (absolute times); default :meth:`remaining`. A swing in
        progress at ``t`` must come first and keep its lift-off time (it continues from its lift-off
        pose); later steps may land anywhere, anytime. Becomes :attr:`plan`.
        """
        plan = self.plan
        if plan is None:
            raise WalkingError("no walk planned yet: plan_walk(...) first")
        k = plan.index(t)
        if abs(plan.t[k] - t) > 0.5 * plan.dt + 1e-12:
            raise WalkingError(f"t = {t:g} s is outside the current plan ({plan.t0:g} to {plan.t_end:g} s)")
        todo = tuple(self.remaining(t) if steps is None else steps)
        if not todo:
            raise WalkingError(f"no footstep left after t = {t:g} s to replan")
        left, right = plan.left[k].copy(), plan.right[k].copy()
        first = todo[0]
        if first.t_start < t - 1e-9:  # the swing in progress continues from where it lifted off
            lift = plan.index(first.t_start)
            if first.side == "l":
                left = plan.left[lift].copy()
            else:
                right = plan.right[lift].copy()
        t0 = float(plan.t[k])
        K, V = plan.knots if plan.knots is not None else (np.array([t0]), plan.zmp[k][None])
        j = int(np.searchsorted(K, t0 + 1e-9, side="right")) - 1  # the reference's segment in progress
        start = StartState(t0, np.asarray(com, float), np.asarray(com_vel, float), V[j].copy(), knot_t=float(K[j]))
        params = self.params if zmp_margin is None else replace(self.params, zmp_margin=float(zmp_margin))
        self.plan = plan_from_state(
            FootstepPlan(left, right, todo), params, start, dt=self.dt, soles=self.soles, method=self.method
        )
        self.plans.append(self.plan)
        return self.plan
