"""The experiments of the seed's chapter 6 (and its "Future work"), rerun on our model, as plain data.

Every function returns dataclasses of numbers and arrays (no text, no plots:
:mod:`icubkin.report.render` turns them into the report). Every function is
parameterised so that the tests can run it small; the defaults are the full
runs of ``icubkin reproduce``.

Frames and units: the iCub root frame (x backward, y to the robot's right,
z up), metres and radians, unless a name says ``_mm``. The right arm chain
is ``icub().chain("r_hand")``: torso pitch, roll, yaw, then the seven arm
joints (shoulder pitch, roll, yaw, elbow, wrist prosup (the seed's
"forearm"), wrist pitch, wrist yaw).

The choices the seed leaves open, stated once here and in the report:

- the goal of section 6.3 ("the cube"): the right hand's pose (position and
  orientation) at :data:`REACH_POSE`, a forward reach within every limit
  (shoulder pitch -0.5, shoulder roll 0.4, elbow 1.2 rad, other joints 0);
- the circle of sections 6.3.1-6.3.2: centred on that goal, radius 5 cm, in
  the frontal plane (normal along root x, i.e. facing the robot), 16 points,
  every point with the goal's hand orientation (:func:`seed_circle`);
- the out-of-reach point of Figure 6.9: the goal moved 1 m forward (-x).

The seed's observations are kept verbatim-ish in :data:`SEED_REACH`, each
with the predicate we use to check it on our run (our reading of its words,
stated in the report).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .. import spatial
from ..control import ControllerParams, circle_poses, follow, reach
from ..ik import pose_errors
from ..ik.kdl import kdl_nr_jl
from ..ik.position import reach_bound
from ..robots.icub import FRAME_ROTATIONS, IcubFrame, icub

__all__ = [
    "REACH_POSE", "TORSO", "ARM_TIP", "LAMBDAS", "ELBOWS", "KDL_EPS", "REACH_THRESHOLD", "SEED_REACH",
    "Settings", "Circle", "FkExperiment", "ReachRun", "ReachGrid", "DefaultReachRun", "CircleRun",
    "CircleControllerExperiment", "CircleIKRun", "CircleIKExperiment", "OutOfReachRun", "OutOfReachExperiment",
    "OrientationRun", "OrientationExperiment", "TorsoRun", "TorsoExperiment", "TreeExperiment",
    "DrawingExperiment", "SeedClaim",
    "robot", "arm", "reach_goal", "seed_circle", "torso_frozen_weights",
    "fk_experiment", "reach_grid", "claim_holds", "default_reach_grid", "circle_controller", "circle_ik",
    "out_of_reach", "orientation_study", "torso_study", "tree_study", "drawing",
]

ARM_TIP = "r_hand"
TORSO = ("torso_pitch", "torso_roll", "torso_yaw")
#: The reaching pose whose hand pose is the seed's "cube" here [rad] (other joints 0).
REACH_POSE = {"r_shoulder_pitch": -0.5, "r_shoulder_roll": 0.4, "r_elbow": 1.2}
#: The seed's grid (Figures 6.4-6.8): damping lambda and initial elbow angle [rad].
LAMBDAS = (0.0, 0.1, 0.2, 0.3)
ELBOWS = (0.0, 0.1, 0.2, 0.3)
#: KDL 1.5's ``ChainIkSolverVel_wdls`` threshold: damping only where sigma_min < eps.
KDL_EPS = 1e-5
#: "reaches": the hand ends within this distance of the goal point [m] (our reading of the seed's pictures).
REACH_THRESHOLD = 0.03
#: "the elbow is bent": the final elbow angle is above this [rad] (the goal pose has 1.2).
BENT_ELBOW = 0.5
#: "convulses": a commanded joint speed above this [rad/s] (the damped controller asks below 1 rad/s; an
#: undamped step near the stretched-arm singularity asks hundreds and throws the arm onto its limits).
VIOLENT_QDOT = 100.0
#: The controller's parameters from the seed (section 6.3): time_step, gain, e.
SEED_TIME_STEP, SEED_GAIN, SEED_TOLERANCE = 0.1, 1.0, 0.1
#: Our strict tolerance (largest pose error component) [m, rad].
STRICT_TOLERANCE = 1e-3
#: A circle point counts as reached when the hand is within this distance [m] and angle [rad], in the limits.
POINT_POS_TOL, POINT_ROT_TOL = 1e-3, 1e-2

Tick = Callable[[], None] | None


def _tick(tick: Tick) -> None:
    if tick is not None:
        tick()


# --- the model and the choices ---------------------------------------------------------------------
@lru_cache(maxsize=None)
def robot():
    """The iCub tree in the root frame (cached)."""
    return icub(frame="root")


@lru_cache(maxsize=None)
def arm():
    """Torso + right arm, 10 joints, base = root frame (cached)."""
    return robot().chain(ARM_TIP)


def torso_frozen_weights(chain=None) -> np.ndarray:
    """The seed's joint-space weights: 0 on the torso, 1 on the arm (n,)."""
    chain = arm() if chain is None else chain
    return np.array([0.0 if n in TORSO else 1.0 for n in chain.joint_names])


def reach_goal() -> np.ndarray:
    """The seed's "cube" here: the right hand's pose at :data:`REACH_POSE`, root frame (4, 4) [m]."""
    a = arm()
    return a.fk(a.q_from_dict(REACH_POSE))


def _start(elbow: float) -> np.ndarray:
    """The seed's start: every joint 0, the elbow at ``elbow`` [rad] (not clipped: 0 is below the elbow's 5.5 deg)."""
    return arm().q_from_dict({"r_elbow": elbow})


def _limit_names(chain, Q, lo=True, hi=True, tol=1e-9) -> tuple[str, ...]:
    """Arm joints (torso excluded) that sit on a limit in any row of Q (..., n)."""
    Q = np.atleast_2d(Q)
    out = []
    for j, name in enumerate(chain.joint_names):
        if name in TORSO:
            continue
        on_lo = lo and np.any(np.abs(Q[:, j] - chain.lower[j]) <= tol)
        on_hi = hi and np.any(np.abs(Q[:, j] - chain.upper[j]) <= tol)
        if on_lo or on_hi:
            out.append(name)
    return tuple(out)


def _outside_names(chain, Q, tol=1e-9) -> tuple[str, ...]:
    Q = np.atleast_2d(Q)
    bad = np.any((Q < chain.lower - tol) | (Q > chain.upper + tol), axis=0)
    return tuple(n for n, b in zip(chain.joint_names, bad) if b)


def _within(chain, Q, tol=1e-9) -> np.ndarray:
    Q = np.asarray(Q)
    return np.all((Q >= chain.lower - tol) & (Q <= chain.upper + tol), axis=-1)


@dataclass(frozen=True)
class Settings:
    """How big the runs are. ``Settings()`` is the full reproduction, :meth:`quick` a small one (~10x less)."""

    max_steps: int = 1000                      # step budget of one reach (the seed: "infinite loop")
    circle_points: int = 16
    circle_budgets: tuple[int, ...] = (16, 100, 1000)
    tree_pairs: int = 100
    torso_radii: tuple[float, ...] = (0.03, 0.05, 0.08, 0.10)
    seed: int = 0
    sim_move_time: float = 0.4                 # MuJoCo: per circle point, the servo targets ramp [s] ...
    sim_hold_time: float = 0.6                 # ... then hold [s]; the hand is read at the end of the hold
    quick: bool = False

    @classmethod
    def quick_settings(cls) -> Settings:
        return cls(max_steps=250, circle_points=8, circle_budgets=(16, 100, 250), tree_pairs=20,
                   torso_radii=(0.05, 0.10), sim_move_time=0.2, sim_hold_time=0.3, quick=True)


# --- 6.1 / 6.2: forward kinematics -------------------------------------------------------------------
@dataclass(frozen=True)
class FkExperiment:
    """Figures 6.1 and 6.2: our frames beside the seed's printed ones (Webots frame, metres).

    Attributes:
        comparisons: :class:`icubkin.report.seed_figures.FkComparison` list.
        chain_vs_tree: largest entry difference between our left-arm chain FK and tree FK.
    """

    comparisons: list
    chain_vs_tree: float


def fk_experiment() -> FkExperiment:
    from .seed_figures import figure_6_1, figure_6_2

    c1, c2 = figure_6_1(), figure_6_2()
    return FkExperiment(c1 + c2, float(np.abs(c2[0].ours - c2[1].ours).max()))


# --- 6.3: reaching a point with the velocity controller ----------------------------------------------
@dataclass(frozen=True)
class SeedClaim:
    """What the seed reports for one cell of the grid, and how we test it on a run.

    Attributes:
        figure: where (e.g. "Fig. 6.5"). text: the seed's observation, condensed.
        test: our reading of it as a measurable predicate (plain words).
    """

    figure: str
    text: str
    test: str


#: The seed's observations on the reaching grid, keyed by (lambda, initial elbow [rad]) (its section 6.3).
SEED_REACH: dict[tuple[float, float], SeedClaim] = {
    (0.0, 0.0): SeedClaim("Fig. 6.4", "NaN in the pseudo-inverse: the robot \u201cconvulses\u201d and falls",
                          f"q becomes NaN, or a commanded joint speed above {VIOLENT_QDOT:g} rad/s"),
    (0.1, 0.0): SeedClaim("Fig. 6.5", "the arm goes up vertically, then down until it stops; aligned with the cube, "
                          "the elbow not bent",
                          f"no convulsion (peak |q\u0307| \u2264 {VIOLENT_QDOT:g} rad/s), first motion vertical, "
                          f"the hand peaks > 2 cm above its end, final elbow < {BENT_ELBOW} rad"),
    (0.2, 0.0): SeedClaim("Fig. 6.6", "the same final position as with \u03bb = 0.1, but moving the arm laterally",
                          "no convulsion, first motion lateral (y), and ends within 2 cm of the \u03bb = 0.1 "
                          "run's end"),
    (0.3, 0.0): SeedClaim("text", "like Fig. 6.6 but stuck with the arm horizontal: no convergence",
                          "no convulsion, and not converged within the step budget"),
    (0.2, 0.1): SeedClaim("text", "the same behaviour as Fig. 6.6",
                          "no convulsion, first motion lateral (y), and ends within 2 cm of the "
                          "\u03bb = 0.1, elbow 0 run's end"),
    (0.2, 0.2): SeedClaim("text", "the same behaviour as Fig. 6.6",
                          "no convulsion, first motion lateral (y), and ends within 2 cm of the "
                          "\u03bb = 0.1, elbow 0 run's end"),
    (0.2, 0.3): SeedClaim("Fig. 6.7", "folds the elbow, but does not really reach the point",
                          f"no convulsion, final elbow \u2265 {BENT_ELBOW} rad and the hand ends > "
                          f"{REACH_THRESHOLD * 1000:.0f} mm from the goal"),
    (0.1, 0.3): SeedClaim("Fig. 6.8", "reaches the point with its hand (the seed's best parameters)",
                          f"no convulsion, converged, and the hand ends \u2264 {REACH_THRESHOLD * 1000:.0f} mm "
                          "from the goal"),
}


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
            was below KDL's eps (where KDL 1.5's wdls applies lambda at all).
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
    sigmas: np.ndarray = field(repr=False, default=None)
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
    params = ControllerParams(lam=lam, time_step=SEED_TIME_STEP, gain=SEED_GAIN, tolerance=tolerance,
                              joint_weights=tuple(torso_frozen_weights(chain)), method=solver,
                              respect_limits=True, max_steps=max_steps)
    log = reach(chain, goal, _start(elbow0), params)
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
        solver=solver, lam=lam, elbow0=elbow0, tolerance=tolerance, max_steps=max_steps,
        converged=bool(log.converged), steps=log.steps, finite=log.finite,
        pos_error=float(pos) if log.finite else float("nan"), rot_error=float(rot) if log.finite else float("nan"),
        error=float(log.error[-1]), sigma_min=float(sig.min()) if sig.size else float("nan"),
        damped_steps=int(np.count_nonzero(sig[:-1] < KDL_EPS)) if sig.size > 1 else 0,
        qdot_peak=float(np.nanmax(log.qdot_max)), path=path, pos_errors=log.pos_error, q_final=log.q[-1],
        sigmas=log.sigma_min,
        elbow_final=float(log.q[last][elbow_i]), elbow_first_step=float(log.q[min(1, len(log.q) - 1)][elbow_i]),
        at_limits=_limit_names(chain, log.q[last]),
        first_motion=_first_motion(path), overshoot=overshoot, seconds=time.perf_counter() - t0)


def default_reach_grid(elbows: Sequence[float] = ELBOWS, torsos: Sequence[str] = ("frozen", "free"),
                       tick: Tick = None) -> list[DefaultReachRun]:
    """The default IK on the goal from each start, torso frozen (the seed's weights) and free."""
    a = arm()
    goal = reach_goal()
    out = []
    for torso in torsos:
        jw = torso_frozen_weights(a) if torso == "frozen" else None
        for e in elbows:
            t0 = time.perf_counter()
            res = a.ik(goal, q0=_start(e), joint_weights=jw)
            out.append(DefaultReachRun(torso, float(e), bool(res.success), float(res.pos_error), float(res.rot_error),
                                       int(res.iterations), str(res.reason), res.q, bool(_within(a, res.q)),
                                       time.perf_counter() - t0))
            _tick(tick)
    return out


def reach_grid(lambdas: Sequence[float] = LAMBDAS, elbows: Sequence[float] = ELBOWS,
               solvers: Sequence[str] = ("wdls", "dls"),
               tolerances: Sequence[float] = (SEED_TOLERANCE, STRICT_TOLERANCE),
               max_steps: int = 1000, with_default: bool = True, tick: Tick = None) -> ReachGrid:
    """The seed's Figures 6.4-6.8: every (solver, tolerance, lambda, initial elbow) run of the controller.

    time_step 0.1, gain 1.0, torso frozen (joint weights 0), the other joints 0 at the start, joint
    limits clamped after each step; plus the default IK from the same starts (``with_default``).
    """
    a = arm()
    goal = reach_goal()
    runs = []
    for s in solvers:
        for tol in tolerances:
            for lam in lambdas:
                for e in elbows:
                    runs.append(_reach_run(a, goal, s, float(lam), float(e), float(tol), max_steps))
                    _tick(tick)
    default = default_reach_grid(elbows, tick=tick) if with_default else []
    params = {"time_step": SEED_TIME_STEP, "gain": SEED_GAIN, "dt": 1.0, "max_steps": max_steps,
              "joint_weights": dict(zip(a.joint_names, torso_frozen_weights(a).tolist())),
              "respect_limits": True, "kdl_eps": KDL_EPS}
    return ReachGrid(goal, dict(REACH_POSE), params, runs, default, tuple(map(float, lambdas)),
                     tuple(map(float, elbows)), tuple(solvers), tuple(map(float, tolerances)),
                     float(a.lower[a.joint_names.index("r_elbow")]))


def claim_holds(grid: ReachGrid, run: ReachRun) -> bool | None:
    """Whether ``run`` shows what the seed reports for its cell (None: the seed reports nothing there)."""
    key = (run.lam, run.elbow0)
    if key not in SEED_REACH:
        return None
    if key == (0.0, 0.0):
        return (not run.finite) or run.qdot_peak > VIOLENT_QDOT
    if not run.finite or run.qdot_peak > VIOLENT_QDOT:
        return False
    if key == (0.1, 0.0):
        return run.first_motion in ("up", "down") and run.overshoot > 0.02 and run.elbow_final < BENT_ELBOW
    if key in ((0.2, 0.0), (0.2, 0.1), (0.2, 0.2)):
        try:
            ref = grid.run(run.solver, run.tolerance, 0.1, 0.0)
        except KeyError:
            return None
        same = ref.finite and float(np.linalg.norm(ref.path[-1] - run.path[-1])) < 0.02
        return run.first_motion.startswith("lateral") and same
    if key == (0.3, 0.0):
        return not run.converged
    if key == (0.2, 0.3):
        return run.elbow_final >= BENT_ELBOW and run.pos_error > REACH_THRESHOLD
    if key == (0.1, 0.3):
        return run.converged and run.pos_error <= REACH_THRESHOLD
    return None


# --- the circle --------------------------------------------------------------------------------------
class _Distances:
    """Mean and largest of ``self.distances`` [m], in millimetres."""

    @property
    def mean_mm(self) -> float:
        return float(np.mean(self.distances) * 1000)

    @property
    def max_mm(self) -> float:
        return float(np.max(self.distances) * 1000)


class _Runs:
    """Look a run up by its label in ``self.runs``."""

    def by_label(self, label: str):
        return next(r for r in self.runs if r.label == label)


@dataclass(frozen=True)
class Circle:
    """A circle of hand poses: centre (3,) [m], radius [m], plane normal (3,), orientation (3, 3), poses (n, 4, 4)."""

    center: np.ndarray
    radius: float
    normal: np.ndarray
    orientation: np.ndarray
    poses: np.ndarray = field(repr=False)

    @property
    def points(self) -> np.ndarray:
        return self.poses[:, :3, 3]

    @property
    def n(self) -> int:
        return len(self.poses)

    def dense(self, m: int = 200) -> np.ndarray:
        """(m+1, 3) points of the whole circle, closed, for plotting."""
        return np.concatenate([circle_poses(self.center, self.radius, self.normal, self.orientation, m)[:, :3, 3],
                               self.points[:1]])

    def with_orientation(self, R) -> Circle:
        R = np.asarray(R, dtype=np.float64)[:3, :3]
        return Circle(self.center, self.radius, self.normal, R,
                      circle_poses(self.center, self.radius, self.normal, R, self.n))


def seed_circle(n: int = 16, radius: float = 0.05, center=None, normal=(1.0, 0.0, 0.0), orientation=None) -> Circle:
    """Our reading of the seed's circle: centre the goal point, 5 cm, frontal plane, the goal's orientation."""
    goal = reach_goal()
    c = goal[:3, 3] if center is None else np.asarray(center, dtype=np.float64)
    R = goal[:3, :3] if orientation is None else np.asarray(orientation, dtype=np.float64)[:3, :3]
    nrm = np.asarray(normal, dtype=np.float64)
    return Circle(c, float(radius), nrm / np.linalg.norm(nrm), R, circle_poses(c, radius, nrm, R, n))


# --- 6.3.1: the circle with the velocity controller -------------------------------------------------
@dataclass(frozen=True)
class CircleRun(_Distances):
    """The controller through the circle's points, each from where the previous one stopped.

    Attributes:
        label, figure: what it reproduces. solver, lam, limits (joint limits clamped), budget (steps per
        point), tolerance (e). targets (P, 3), reached (P, 3) [m], distances (P,) [m], converged (P,).
        steps: total steps. touched_lower / touched_upper: arm joints that sat on that limit at some step.
        outside: joints that left their limits (runs without limits). path: (S, 3) every hand position.
        seconds: wall time.
    """

    label: str
    figure: str
    solver: str
    lam: float
    limits: bool
    budget: int
    tolerance: float
    targets: np.ndarray = field(repr=False)
    reached: np.ndarray = field(repr=False)
    distances: np.ndarray = field(repr=False)
    converged: np.ndarray = field(repr=False)
    steps: int = 0
    touched_lower: tuple[str, ...] = ()
    touched_upper: tuple[str, ...] = ()
    outside: tuple[str, ...] = ()
    path: np.ndarray = field(repr=False, default=None)
    approach_steps: int = 0
    seconds: float = 0.0
    steps_per_point: np.ndarray = field(repr=False, default=None)



@dataclass(frozen=True)
class CircleControllerExperiment(_Runs):
    circle: Circle
    q0: np.ndarray
    runs: list[CircleRun]
    params: dict



def default_controller_specs(budgets=(16, 100, 1000)) -> list[dict]:
    """The runs of section 6.3.1: budgets at lambda 0.1, lambda 0.2 vs 0.1, no limits, both solvers, the seed's e."""
    big = max(budgets)
    specs = [dict(label=f"wdls \u03bb=0.1, {b} steps/point", figure="6.3.1 (budgets)", solver="wdls", lam=0.1,
                  limits=True, budget=b, tolerance=STRICT_TOLERANCE) for b in budgets]
    specs += [
        dict(label=f"wdls \u03bb=0.2, {big} steps/point", figure="Fig. 6.10", solver="wdls", lam=0.2, limits=True,
             budget=big, tolerance=STRICT_TOLERANCE),
        dict(label=f"wdls \u03bb=0.1, no limits, {big}", figure="Fig. 6.12", solver="wdls", lam=0.1, limits=False,
             budget=big, tolerance=STRICT_TOLERANCE),
        dict(label=f"dls \u03bb=0.1, {big} steps/point", figure="Fig. 6.11 (seed's formula)", solver="dls", lam=0.1,
             limits=True, budget=big, tolerance=STRICT_TOLERANCE),
        dict(label=f"dls \u03bb=0.2, {big} steps/point", figure="Fig. 6.10 (seed's formula)", solver="dls", lam=0.2,
             limits=True, budget=big, tolerance=STRICT_TOLERANCE),
        dict(label=f"wdls \u03bb=0.1, e=0.1, {big}", figure="Fig. 6.11 (seed's e)", solver="wdls", lam=0.1,
             limits=True, budget=big, tolerance=SEED_TOLERANCE),
    ]
    return specs


def circle_controller(circle: Circle | None = None, specs: Sequence[dict] | None = None, elbow0: float = 0.3,
                      tick: Tick = None) -> CircleControllerExperiment:
    """Section 6.3.1: the controller through the circle (q0 = 0 except the elbow, torso frozen)."""
    a = arm()
    circle = seed_circle() if circle is None else circle
    specs = default_controller_specs() if specs is None else specs
    q0 = _start(elbow0)
    jw = tuple(torso_frozen_weights(a))
    runs = []
    for s in specs:
        t0 = time.perf_counter()
        p = ControllerParams(lam=s["lam"], time_step=SEED_TIME_STEP, gain=SEED_GAIN, tolerance=s["tolerance"],
                             joint_weights=jw, method=s["solver"], respect_limits=s["limits"])
        logs = follow(a, circle.poses, q0, p, steps_per_point=s["budget"])
        reached = np.array([lg.poses[-1][:3, 3] for lg in logs])
        allq = np.concatenate([lg.q for lg in logs])
        runs.append(CircleRun(
            label=s["label"], figure=s["figure"], solver=s["solver"], lam=s["lam"], limits=s["limits"],
            budget=s["budget"], tolerance=s["tolerance"], targets=circle.points[: len(logs)], reached=reached,
            distances=np.linalg.norm(reached - circle.points[: len(logs)], axis=1),
            converged=np.array([lg.converged for lg in logs]), steps=int(sum(lg.steps for lg in logs)),
            touched_lower=_limit_names(a, allq, hi=False), touched_upper=_limit_names(a, allq, lo=False),
            outside=_outside_names(a, allq), path=np.concatenate([lg.poses[:, :3, 3] for lg in logs]),
            approach_steps=len(logs[0].q) if logs else 0, seconds=time.perf_counter() - t0,
            steps_per_point=np.array([lg.steps for lg in logs])))
        _tick(tick)
    params = {"q0": {"r_elbow": elbow0}, "time_step": SEED_TIME_STEP, "gain": SEED_GAIN, "torso": "frozen (weights 0)"}
    return CircleControllerExperiment(circle, q0, runs, params)


# --- 6.3.2: the circle by inverse position kinematics ------------------------------------------------
@dataclass(frozen=True)
class CircleIKRun(_Distances):
    """One solver on every circle point (each solved from the same q0).

    Attributes:
        label, method ("nr_jl" KDL's NR_JL with the wdls velocity solver, or "default"), limits, torso,
        task ("pose"/"position"). q (P, n). reached (P, 3). distances (P,) [m]. rot_errors (P,) [rad].
        within_limits (P,). solver_success (P,): the solver's own verdict. reasons (P,).
        ok (P,): our criterion: within the limits, distance < 1 mm and (pose task) angle < 0.01 rad.
        at_limits: arm joints on a limit at some point. outside: joints out of their limits. seconds.
    """

    label: str
    method: str
    limits: bool
    torso: str
    task: str
    q: np.ndarray = field(repr=False)
    reached: np.ndarray = field(repr=False)
    distances: np.ndarray = field(repr=False)
    rot_errors: np.ndarray = field(repr=False)
    within_limits: np.ndarray = field(repr=False)
    solver_success: np.ndarray = field(repr=False)
    reasons: tuple[str, ...] = ()
    ok: np.ndarray = field(repr=False, default=None)
    at_limits: tuple[str, ...] = ()
    outside: tuple[str, ...] = ()
    seconds: float = 0.0
    params: dict = field(default_factory=dict)
    elbow_mean: float = 0.0

    @property
    def fraction_ok(self) -> float:
        return float(np.mean(self.ok))



@dataclass(frozen=True)
class CircleIKExperiment(_Runs):
    circle: Circle
    runs: list[CircleIKRun]



def _solve_circle(circle: Circle, label: str, method: str, limits: bool = True, torso: str = "frozen",
                  task: str = "pose", lam: float = 0.1, q0=None, maxiter: int = 100) -> CircleIKRun:
    a = arm()
    n = a.nq
    q0 = _start(0.3) if q0 is None else np.asarray(q0, dtype=np.float64)
    P = circle.n
    Q0 = np.broadcast_to(q0, (P, n))
    jw = torso_frozen_weights(a) if torso == "frozen" else np.ones(n)
    tw = None if task == "pose" else np.array([1.0, 1, 1, 0, 0, 0])
    t0 = time.perf_counter()
    params = {}
    if method == "nr_jl":
        vel = dict(method="wdls", lam=lam, joint_weights=jw.tolist())
        if tw is not None:
            vel["task_weights"] = tw.tolist()
        lo, up = (None, None) if limits else (np.full(n, -np.inf), np.full(n, np.inf))
        res = kdl_nr_jl(a, circle.poses, Q0, lower=lo, upper=up, maxiter=maxiter, velocity=vel)
        params = {"velocity": "wdls", "lambda": lam, "maxiter": maxiter, "eps": 1e-6, "q0": _nonzero(a, q0)}
    else:
        res = a.ik(circle.poses, q0=Q0, joint_weights=jw if torso == "frozen" else None,
                   task_weights="position" if task == "position" else None)
        params = {"tol_pos": 1e-5, "tol_rot": 1e-4, "q0": _nonzero(a, q0)}
    seconds = time.perf_counter() - t0
    T = a.fk(res.q)
    pos, rot = pose_errors(T, circle.poses)
    within = _within(a, res.q)
    ok = within & (pos < POINT_POS_TOL) & ((rot < POINT_ROT_TOL) if task == "pose" else True)
    return CircleIKRun(label=label, method=method, limits=limits, torso=torso, task=task, q=res.q,
                       reached=T[:, :3, 3], distances=pos, rot_errors=rot, within_limits=within,
                       solver_success=np.asarray(res.success), reasons=tuple(np.asarray(res.reason).tolist()),
                       ok=np.asarray(ok), at_limits=_limit_names(a, res.q), outside=_outside_names(a, res.q),
                       seconds=seconds, params=params,
                       elbow_mean=float(np.mean(res.q[:, a.joint_names.index("r_elbow")])))


def _nonzero(chain, q) -> dict:
    return {nm: round(float(v), 6) for nm, v in zip(chain.joint_names, q) if v != 0}


def circle_ik(circle: Circle | None = None, tick: Tick = None) -> CircleIKExperiment:
    """Section 6.3.2 (Figure 6.13) and the future work: NR_JL as the seed ran it, and the default method."""
    circle = seed_circle() if circle is None else circle
    specs = [
        dict(label="NR_JL, limits (Fig. 6.13 a)", method="nr_jl", limits=True, torso="frozen", lam=0.1),
        dict(label="NR_JL, no limits (Fig. 6.13 b)", method="nr_jl", limits=False, torso="frozen", lam=0.1),
        dict(label="NR_JL \u03bb=0.2, q0=0 (Fig. 6.3)", method="nr_jl", limits=True, torso="frozen", lam=0.2,
             q0=np.zeros(arm().nq)),
        dict(label="NR_JL, limits, torso free", method="nr_jl", limits=True, torso="free", lam=0.1),
        dict(label="default, limits, torso frozen", method="default", limits=True, torso="frozen"),
        dict(label="default, limits, torso free", method="default", limits=True, torso="free"),
    ]
    runs = []
    for s in specs:
        runs.append(_solve_circle(circle, **s))
        _tick(tick)
    return CircleIKExperiment(circle, runs)


# --- Figure 6.9: a point out of reach ----------------------------------------------------------------
@dataclass(frozen=True)
class OutOfReachRun:
    """label; distance: final hand-to-target distance [m]; closest: the smallest met on the way [m];
    success, reason (solver's); q (n,) final; path (S, 3) for the controller; hand (3,) final;
    solver and qdot_peak (largest commanded |qdot| [rad/s]) for the controller."""

    label: str
    distance: float
    closest: float
    success: bool
    reason: str
    q: np.ndarray = field(repr=False)
    hand: np.ndarray = field(repr=False)
    path: np.ndarray | None = field(repr=False, default=None)
    seconds: float = 0.0
    solver: str = ""
    qdot_peak: float = 0.0


@dataclass(frozen=True)
class OutOfReachExperiment:
    """target (4, 4); beyond [m]: how far it was moved from the goal; start_distance [m] from the start hand;
    bound_frozen / bound_free [m]: no hand can be closer (distance to the reach sphere, sum of link lengths)."""

    target: np.ndarray
    beyond: float
    start_distance: float
    bound_frozen: float
    bound_free: float
    runs: list[OutOfReachRun]


def _sphere_bound(chain, p, q_base=None) -> float:
    origin, r = reach_bound(chain.compiled)
    if q_base is not None:
        origin = (q_base @ np.append(origin, 1.0))[:3]
    return float(max(np.linalg.norm(p - origin) - r, 0.0))


def out_of_reach(beyond: float = 1.0, max_steps: int = 1000, tick: Tick = None) -> OutOfReachExperiment:
    """Figure 6.9: the goal moved ``beyond`` metres forward; the controller, NR_JL and the default method."""
    a, rb = arm(), robot()
    target = reach_goal().copy()
    target[0, 3] -= beyond                        # root x is backward: forward is -x
    p = target[:3, 3]
    q0 = _start(0.3)
    jw = torso_frozen_weights(a)
    runs = []
    for solver in ("wdls", "dls"):
        t0 = time.perf_counter()
        log = reach(a, target, q0, ControllerParams(lam=0.1, time_step=SEED_TIME_STEP, gain=SEED_GAIN,
                                                    tolerance=SEED_TOLERANCE, joint_weights=tuple(jw),
                                                    method=solver, max_steps=max_steps))
        runs.append(OutOfReachRun(f"controller ({solver}, \u03bb=0.1, {max_steps} steps)", float(log.pos_error[-1]),
                                  float(np.nanmin(log.pos_error)), bool(log.converged),
                                  "converged" if log.converged else "step budget", log.q[-1], log.poses[-1][:3, 3],
                                  log.poses[:, :3, 3], time.perf_counter() - t0, solver,
                                  float(np.nanmax(log.qdot_max))))
        _tick(tick)
    t0 = time.perf_counter()
    res = kdl_nr_jl(a, target, q0, velocity=dict(method="wdls", lam=0.1, joint_weights=jw.tolist()))
    hand = a.fk(res.q)[:3, 3]
    runs.append(OutOfReachRun("NR_JL (wdls, \u03bb=0.1, 100 iterations)", float(res.pos_error), float(res.pos_error),
                              bool(res.success), str(res.reason), res.q, hand, None, time.perf_counter() - t0))
    _tick(tick)
    for torso, w in (("frozen", jw), ("free", None)):
        t0 = time.perf_counter()
        res = a.ik(target, q0=q0, joint_weights=w)
        runs.append(OutOfReachRun(f"default, torso {torso}", float(res.pos_error), float(res.pos_error),
                                  bool(res.success), str(res.reason), res.q, a.fk(res.q)[:3, 3], None,
                                  time.perf_counter() - t0))
        _tick(tick)
    sub = rb.chain(ARM_TIP, base="torso_yaw")
    T_yaw = rb.fk(np.zeros(rb.nq), "torso_yaw")
    return OutOfReachExperiment(target, beyond, float(np.linalg.norm(a.fk(q0)[:3, 3] - p)),
                                _sphere_bound(sub, p, T_yaw), _sphere_bound(a, p), runs)


# --- future work: another orientation, the torso, the tree ------------------------------------------
@dataclass(frozen=True)
class OrientationRun:
    orientation: str
    description: str
    method: str
    fraction_ok: float
    mean_mm: float
    max_mm: float


@dataclass(frozen=True)
class OrientationExperiment:
    circle: Circle
    orientations: dict          # name -> (3, 3)
    descriptions: dict          # name -> text
    runs: list[OrientationRun]


def _orientations() -> tuple[dict, dict]:
    a = arm()
    goal = reach_goal()
    R_rw = FRAME_ROTATIONS[IcubFrame.ROOT] @ FRAME_ROTATIONS[IcubFrame.WEBOTS].T   # webots -> root
    hang = a.fk(np.zeros(a.nq))[:3, :3]
    tilt = spatial.rot_z(np.deg2rad(30.0))[:3, :3] @ goal[:3, :3]
    Rs = {"goal": goal[:3, :3], "position only": None, "hanging hand": hang, "Webots identity": R_rw,
          "goal turned 30\u00b0": tilt}
    text = {
        "goal": "the hand's orientation at the reaching pose (our main choice)",
        "position only": "no orientation: position task only (KDL: task weights 1,1,1,0,0,0)",
        "hanging hand": "the hand's orientation at q = 0 (arm hanging)",
        "Webots identity": "identity in the seed's Webots base frame (KDL::Frame(Vector(x, y, z)))",
        "goal turned 30\u00b0": "the goal orientation turned 30\u00b0 about the vertical (root z)",
    }
    return Rs, text


def orientation_study(circle: Circle | None = None, tick: Tick = None) -> OrientationExperiment:
    """Does another hand orientation help reach the circle within the limits? (seed's future work)"""
    circle = seed_circle() if circle is None else circle
    Rs, text = _orientations()
    runs = []
    for name, R in Rs.items():
        c = circle if R is None else circle.with_orientation(R)
        task = "position" if R is None else "pose"
        for label, method, torso in (("NR_JL (seed's)", "nr_jl", "frozen"),
                                     ("default, torso frozen", "default", "frozen"),
                                     ("default, torso free", "default", "free")):
            r = _solve_circle(c, label, method, True, torso, task)
            runs.append(OrientationRun(name, text[name], label, r.fraction_ok, r.mean_mm, r.max_mm))
        _tick(tick)
    return OrientationExperiment(circle, {k: v for k, v in Rs.items() if v is not None}, text, runs)


@dataclass(frozen=True)
class TorsoRun:
    radius: float
    method: str
    torso: str
    fraction_ok: float
    mean_mm: float


@dataclass(frozen=True)
class TorsoExperiment:
    radii: tuple[float, ...]
    n: int
    runs: list[TorsoRun]

    def get(self, radius, method, torso) -> TorsoRun:
        return next(r for r in self.runs if r.radius == radius and r.method == method and r.torso == torso)


def torso_study(radii: Sequence[float] = (0.03, 0.05, 0.08, 0.10), n: int = 16, tick: Tick = None) -> TorsoExperiment:
    """Does freeing the torso let the arm reach the circle within the limits? Circles of several radii."""
    runs = []
    for rad in radii:
        c = seed_circle(n=n, radius=rad)
        for method in ("nr_jl", "default"):
            for torso in ("frozen", "free"):
                r = _solve_circle(c, f"{method} {torso}", method, True, torso)
                runs.append(TorsoRun(float(rad), method, torso, r.fraction_ok, r.mean_mm))
        _tick(tick)
    return TorsoExperiment(tuple(map(float, radii)), n, runs)


@dataclass(frozen=True)
class TreeExperiment:
    """Both hands at once: tree IK vs chain IK on random reachable pairs.

    Attributes:
        pairs: how many. success: {approach: fraction of pairs with both hands reached (pose, tolerance
        of the default method) and one consistent q}. torso_mismatch: median of the largest torso
        disagreement [rad] between the two independent chain solutions. seconds: {approach: wall time}.
        example_q: (nq,) the tree solution of the first pair; example_targets: (2, 4, 4).
    """

    pairs: int
    success: dict
    torso_mismatch: float
    seconds: dict
    example_q: np.ndarray = field(repr=False)
    example_targets: np.ndarray = field(repr=False)
    descriptions: dict = field(default_factory=dict)


def tree_study(pairs: int = 100, seed: int = 0, tick: Tick = None) -> TreeExperiment:
    """The tree IK the seed could not test: both hands' poses at once, on ``pairs`` random reachable pairs.

    The pairs come from random configurations of the torso and both arms (uniform in the limits):
    both hand poses are then reachable together. Approaches: the tree IK (torso shared, free); two
    chain IKs with the torso frozen at 0 (the seed's way); the right chain with the torso free, then the
    left chain with the torso frozen where the right one left it; two independent chain IKs (each
    reaches, but their torsos disagree: no single robot configuration).
    """
    rb = robot()
    r, lc = rb.chain("r_hand"), rb.chain("l_hand")
    used = [i for i, nm in enumerate(rb.joint_names) if nm in set(r.joint_names) | set(lc.joint_names)]
    rng = np.random.default_rng(seed)
    Q = np.zeros((pairs, rb.nq))
    Q[:, used] = rng.uniform(rb.lower[used], rb.upper[used], size=(pairs, len(used)))
    TR, TL = rb.fk(Q, "r_hand"), rb.fk(Q, "l_hand")
    secs, succ = {}, {}
    t0 = time.perf_counter()
    tree = rb.ik({"r_hand": TR, "l_hand": TL}, seed=seed)
    secs["tree"] = time.perf_counter() - t0
    succ["tree"] = float(np.mean(tree.success))
    _tick(tick)
    frozen = {nm: 0.0 for nm in TORSO}
    t0 = time.perf_counter()
    rf, lf = r.ik(TR, joint_weights=frozen, seed=seed), lc.ik(TL, joint_weights=frozen, seed=seed)
    secs["chains, torso frozen at 0"] = time.perf_counter() - t0
    succ["chains, torso frozen at 0"] = float(np.mean(rf.success & lf.success))
    _tick(tick)
    t0 = time.perf_counter()
    rr = r.ik(TR, seed=seed)
    q0l = np.concatenate([rr.q[:, :3], np.zeros((pairs, lc.nq - 3))], axis=1)
    ls = lc.ik(TL, q0=q0l, joint_weights=frozen, seed=seed)
    secs["right chain, then left chain"] = time.perf_counter() - t0
    succ["right chain, then left chain"] = float(np.mean(rr.success & ls.success))
    _tick(tick)
    t0 = time.perf_counter()
    li = lc.ik(TL, seed=seed)
    secs["independent chains"] = secs["right chain, then left chain"] + time.perf_counter() - t0
    agree = np.abs(rr.q[:, :3] - li.q[:, :3]).max(axis=1)
    succ["independent chains"] = float(np.mean(rr.success & li.success & (agree < 1e-6)))
    _tick(tick)
    desc = {
        "tree": "Tree IK, both hands at once, the torso shared and free (robot.ik({...}))",
        "chains, torso frozen at 0": "the seed's way: each arm chain with the torso frozen at 0",
        "right chain, then left chain": "right arm chain with the torso free, then the left arm chain with "
                                        "the torso frozen where the right one left it",
        "independent chains": "each chain on its own with the torso free; counts only if the two torsos agree",
    }
    return TreeExperiment(pairs, succ, float(np.median(agree)), secs, tree.q[0], np.stack([TR[0], TL[0]]), desc)


# --- Figure 5.4: the robot drawn ---------------------------------------------------------------------
@dataclass(frozen=True)
class DrawingExperiment:
    """q_zero, q_reach (nq,) [rad]: the whole tree at 0 and at the reaching pose; goal (3,) [m]."""

    q_zero: np.ndarray
    q_reach: np.ndarray
    goal: np.ndarray


def drawing() -> DrawingExperiment:
    rb = robot()
    return DrawingExperiment(np.zeros(rb.nq), rb.q_from_dict(REACH_POSE), reach_goal()[:3, 3])
