"""Section 6.3 (Figures 6.4-6.8): reaching the goal with the velocity controller, on the seed's grid.

The grid is the seed's: damping lambda x initial elbow angle, every other joint
0 at the start, the torso frozen, run with both velocity solvers (KDL 1.5's
``wdls``, the seed's formula ``dls``) and two tolerances; plus the default IK
from the same starts. The goal (the seed's "cube") is
:func:`icubkin.robots.icub.reach_goal` of the right arm. Root frame (x
backward, y to the robot's right, z up), metres and radians.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ...control import ControllerParams, reach
from ...ik import pose_errors
from ...robots.icub import reach_goal, reaching_q
from ..common import (
    KDL_EPS,
    SEED_GAIN,
    SEED_TIME_STEP,
    SEED_TOLERANCE,
    STRICT_TOLERANCE,
    Experiment,
    Results,
    Settings,
    Tick,
    advance,
    arm,
    limit_names,
    start_q,
    weight_vector,
    within,
)
from ..progress import Progress
from .reach_figures import fig_reach_convergence, fig_reach_grid, fig_reach_paths
from .reach_section import section

__all__ = [
    "LAMBDAS",
    "ELBOWS",
    "ReachRun",
    "DefaultReachRun",
    "ReachGrid",
    "reach_grid",
    "default_reach_grid",
    "EXPERIMENT",
]

#: The seed's grid (Figures 6.4-6.8): damping lambda and initial elbow angle [rad].
LAMBDAS = (0.0, 0.1, 0.2, 0.3)
ELBOWS = (0.0, 0.1, 0.2, 0.3)


def _goal_q(chain) -> dict[str, float]:
    """The reach that defines the goal, by joint name [rad] (the joints not at 0)."""
    return {n: float(v) for n, v in zip(chain.joint_names, reaching_q(chain)) if v != 0}


@dataclass(frozen=True)
class ReachRun:
    """One run of the velocity controller toward the goal.

    Attributes:
        solver: velocity IK (``"wdls"`` KDL 1.5's, ``"dls"`` the seed's formula). lam: damping.
        elbow0: initial elbow [rad] (other joints 0). tolerance: the seed's e [m, rad]. max_steps: budget.
        converged, steps, finite: the outcome (finite: q never became NaN).
        pos_error: final hand-to-goal distance [m]. rot_error: final orientation error [rad].
        error: final stopping error (largest |pose error component|).
        sigma_min: smallest 6th singular value of the weighted Jacobian met. damped_steps: steps where it
            was below KDL's eps (where KDL 1.5's wdls applies lambda at all). sigmas: (S+1,) that singular
            value per step.
        qdot_peak: largest |qdot| commanded [rad/s]. path: (S+1, 3) hand positions [m].
        pos_errors: (S+1,) distance to the goal per step [m]. q_final: (n,) [rad].
        elbow_final [rad]; elbow_first_step: the elbow after the first step [rad]. at_limits: arm joints
        on a limit at the end. first_motion: "up", "down",
        "lateral (right)", "lateral (left)", "forward", "backward" (dominant axis of the hand's
        displacement over the first 5 steps). overshoot: peak hand height above its final height [m].
        seconds: wall time.
    """

    solver: str
    lam: float
    elbow0: float
    tolerance: float
    max_steps: int
    converged: bool
    steps: int
    finite: bool
    pos_error: float
    rot_error: float
    error: float
    sigma_min: float
    damped_steps: int
    qdot_peak: float
    path: np.ndarray = field(repr=False)
    pos_errors: np.ndarray = field(repr=False)
    q_final: np.ndarray = field(repr=False)
    sigmas: np.ndarray = field(repr=False)
    elbow_final: float = 0.0
    elbow_first_step: float = 0.0
    at_limits: tuple[str, ...] = ()
    first_motion: str = ""
    overshoot: float = 0.0
    seconds: float = 0.0

    @property
    def key(self) -> tuple[float, float]:
        return (self.lam, self.elbow0)


@dataclass(frozen=True)
class DefaultReachRun:
    """The default IK (``arm.ik``) on the same goal from the same start.

    Attributes: torso ("frozen"/"free"), elbow0 [rad], success, pos_error [m], rot_error [rad],
    iterations, reason, q (n,), within_limits, seconds.
    """

    torso: str
    elbow0: float
    success: bool
    pos_error: float
    rot_error: float
    iterations: int
    reason: str
    q: np.ndarray = field(repr=False)
    within_limits: bool = True
    seconds: float = 0.0


@dataclass(frozen=True)
class ReachGrid:
    """The seed's grid (lambda x initial elbow), velocity controller and default IK.

    Attributes:
        goal: (4, 4) the goal pose [m]. goal_q: the reaching pose it comes from (by name) [rad].
        params: the controller's parameters used (time_step, gain, dt, torso weights) as a dict.
        runs: :class:`ReachRun` for every (solver, tolerance, lambda, elbow).
        default: :class:`DefaultReachRun` for every (torso, elbow).
        lambdas, elbows, solvers, tolerances: the grid's axes.
        elbow_lower: the elbow's lower limit [rad] (the grid's elbow 0 is below it).
    """

    goal: np.ndarray
    goal_q: dict
    params: dict
    runs: list[ReachRun]
    default: list[DefaultReachRun]
    lambdas: tuple[float, ...]
    elbows: tuple[float, ...]
    solvers: tuple[str, ...]
    tolerances: tuple[float, ...]
    elbow_lower: float

    def run(self, solver: str, tolerance: float, lam: float, elbow0: float) -> ReachRun:
        for r in self.runs:
            if r.solver == solver and r.tolerance == tolerance and r.lam == lam and r.elbow0 == elbow0:
                return r
        raise KeyError((solver, tolerance, lam, elbow0))

    def default_run(self, torso: str, elbow0: float) -> DefaultReachRun:
        for r in self.default:
            if r.torso == torso and r.elbow0 == elbow0:
                return r
        raise KeyError((torso, elbow0))

    def lambda_has_effect(self, solver: str, tolerance: float) -> bool:
        """False when every lambda row of the grid gives bit-identical final q (KDL 1.5's wdls here)."""
        for e in self.elbows:
            ref = self.run(solver, tolerance, self.lambdas[0], e).q_final
            for lam in self.lambdas[1:]:
                q = self.run(solver, tolerance, lam, e).q_final
                if not np.array_equal(ref, q, equal_nan=True):
                    return True
        return False


def _first_motion(path: np.ndarray, k: int = 5) -> str:
    if len(path) < 2 or not np.all(np.isfinite(path[: k + 1])):
        return "none"
    d = path[min(k, len(path) - 1)] - path[0]
    axis = int(np.argmax(np.abs(d)))
    if axis == 2:
        return "up" if d[2] > 0 else "down"
    if axis == 1:
        return "lateral (right)" if d[1] > 0 else "lateral (left)"
    return "forward" if d[0] < 0 else "backward"


def _reach_run(chain, goal, solver, lam, elbow0, tolerance, max_steps) -> ReachRun:
    t0 = time.perf_counter()
    params = ControllerParams(
        lam=lam,
        time_step=SEED_TIME_STEP,
        gain=SEED_GAIN,
        tolerance=tolerance,
        joint_weights=tuple(weight_vector(chain)),
        method=solver,
        respect_limits=True,
        max_steps=max_steps,
    )
    log = reach(chain, goal, start_q(elbow0), params)
    path = log.poses[:, :3, 3]
    finite_rows = np.all(np.isfinite(path), axis=1)
    last = int(np.nonzero(finite_rows)[0][-1])
    Tend = log.poses[last]
    pos, rot = pose_errors(Tend, goal)
    sig = log.sigma_min[np.isfinite(log.sigma_min)]
    elbow_i = chain.joint_names.index("r_elbow")
    zf = path[last, 2]
    overshoot = float(np.nanmax(path[: last + 1, 2]) - zf)
    return ReachRun(
        solver=solver,
        lam=lam,
        elbow0=elbow0,
        tolerance=tolerance,
        max_steps=max_steps,
        converged=bool(log.converged),
        steps=log.steps,
        finite=log.finite,
        pos_error=float(pos) if log.finite else float("nan"),
        rot_error=float(rot) if log.finite else float("nan"),
        error=float(log.error[-1]),
        sigma_min=float(sig.min()) if sig.size else float("nan"),
        damped_steps=int(np.count_nonzero(sig[:-1] < KDL_EPS)) if sig.size > 1 else 0,
        qdot_peak=float(np.nanmax(log.qdot_max)),
        path=path,
        pos_errors=log.pos_error,
        q_final=log.q[-1],
        sigmas=log.sigma_min,
        elbow_final=float(log.q[last][elbow_i]),
        elbow_first_step=float(log.q[min(1, len(log.q) - 1)][elbow_i]),
        at_limits=limit_names(chain, log.q[last]),
        first_motion=_first_motion(path),
        overshoot=overshoot,
        seconds=time.perf_counter() - t0,
    )


def default_reach_grid(
    elbows: Sequence[float] = ELBOWS, torsos: Sequence[str] = ("frozen", "free"), tick: Tick = None
) -> list[DefaultReachRun]:
    """The default IK on the goal from each start, torso frozen (the seed's weights) and free."""
    a = arm()
    goal = reach_goal(arm())
    out = []
    for torso in torsos:
        jw = weight_vector(a) if torso == "frozen" else None
        for e in elbows:
            t0 = time.perf_counter()
            res = a.ik(goal, q0=start_q(e), joint_weights=jw)
            out.append(
                DefaultReachRun(
                    torso,
                    float(e),
                    bool(res.success),
                    float(res.pos_error),
                    float(res.rot_error),
                    int(res.iterations),
                    str(res.reason),
                    res.q,
                    bool(within(a, res.q)),
                    time.perf_counter() - t0,
                )
            )
            advance(tick)
    return out


def reach_grid(
    lambdas: Sequence[float] = LAMBDAS,
    elbows: Sequence[float] = ELBOWS,
    solvers: Sequence[str] = ("wdls", "dls"),
    tolerances: Sequence[float] = (SEED_TOLERANCE, STRICT_TOLERANCE),
    max_steps: int = 1000,
    with_default: bool = True,
    tick: Tick = None,
) -> ReachGrid:
    """The seed's Figures 6.4-6.8: every (solver, tolerance, lambda, initial elbow) run of the controller.

    time_step 0.1, gain 1.0, torso frozen (joint weights 0), the other joints 0 at the start, joint
    limits clamped after each step; plus the default IK from the same starts (``with_default``).
    """
    a = arm()
    goal = reach_goal(arm())
    runs = []
    for s in solvers:
        for tol in tolerances:
            for lam in lambdas:
                for e in elbows:
                    runs.append(_reach_run(a, goal, s, float(lam), float(e), float(tol), max_steps))
                    advance(tick)
    default = default_reach_grid(elbows, tick=tick) if with_default else []
    params = {
        "time_step": SEED_TIME_STEP,
        "gain": SEED_GAIN,
        "dt": 1.0,
        "max_steps": max_steps,
        "joint_weights": dict(zip(a.joint_names, weight_vector(a).tolist())),
        "respect_limits": True,
        "kdl_eps": KDL_EPS,
    }
    return ReachGrid(
        goal,
        _goal_q(a),
        params,
        runs,
        default,
        tuple(map(float, lambdas)),
        tuple(map(float, elbows)),
        tuple(solvers),
        tuple(map(float, tolerances)),
        float(a.lower[a.joint_names.index("r_elbow")]),
    )


def run(settings: Settings, res: Results, bar: Progress) -> ReachGrid:
    n = 2 * 2 * len(LAMBDAS) * len(ELBOWS) + 2 * len(ELBOWS)  # solvers x tolerances x grid, + the default IK
    with bar.stage("reaching a point: the seed's grid (6.3)", n):
        return reach_grid(max_steps=settings.max_steps, tick=bar)


EXPERIMENT = Experiment(
    "grid",
    section,
    run,
    anchor="reach",
    figures={"reach_grid": fig_reach_grid, "reach_paths": fig_reach_paths, "reach_convergence": fig_reach_convergence},
)
