"""What the report's experiments share: the robot, the run sizes, the results, and the shape of an experiment.

Every experiment of the report is one module of :mod:`icubkin.report.experiments`
that ends with an :class:`Experiment` (how it runs, what it draws, what it
writes); :data:`icubkin.report.experiments.REGISTRY` lists them in the order
of the page, and :mod:`icubkin.report.reproduce` and :mod:`icubkin.report.render`
loop over it. The results of a run are one :class:`Results`, each experiment's
under its name (``res.grid``, ``res.simulation``, ...).

Frames and units: the iCub root frame (x backward, y to the robot's right,
z up), metres and radians. The right arm chain is ``icub().chain("r_hand")``:
torso pitch, roll, yaw, then the seven arm joints (shoulder pitch, roll, yaw,
elbow, wrist prosup (the seed's "forearm"), wrist pitch, wrist yaw). The goal
of section 6.3 (the seed's "cube"), its circle and the torso modes come from
:mod:`icubkin.robots.icub.poses`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import numpy as np

from ..model import Chain, Tree
from ..robots.icub import TORSO_JOINTS, TorsoMode, icub, torso_weights
from .document import Block
from .progress import Progress

__all__ = [
    "ARM_TIP",
    "KDL_EPS",
    "SEED_TIME_STEP",
    "SEED_GAIN",
    "SEED_TOLERANCE",
    "STRICT_TOLERANCE",
    "POINT_POS_TOL",
    "POINT_ROT_TOL",
    "BENT_ELBOW",
    "Tick",
    "Settings",
    "Results",
    "Experiment",
    "Distances",
    "ByLabel",
    "robot",
    "arm",
    "advance",
    "start_q",
    "weight_vector",
    "limit_names",
    "outside_names",
    "within",
]

ARM_TIP = "r_hand"
#: KDL 1.5's ``ChainIkSolverVel_wdls`` threshold: damping only where sigma_min < eps.
KDL_EPS = 1e-5
#: The controller's parameters from the seed (section 6.3): time_step, gain, e.
SEED_TIME_STEP, SEED_GAIN, SEED_TOLERANCE = 0.1, 1.0, 0.1
#: Our strict tolerance (largest pose error component) [m, rad].
STRICT_TOLERANCE = 1e-3
#: A circle point counts as reached when the hand is within this distance [m] and angle [rad], in the limits.
POINT_POS_TOL, POINT_ROT_TOL = 1e-3, 1e-2
#: "the elbow is bent": the final elbow angle is above this [rad] (the goal pose has 1.2).
BENT_ELBOW = 0.5

#: A callable ticked once per unit of work (a :class:`~icubkin.report.progress.Progress`), or None.
Tick = Callable[[], None] | None


def advance(tick: Tick) -> None:
    """Tick ``tick`` once (nothing when it is None)."""
    if tick is not None:
        tick()


# --- the model ---------------------------------------------------------------------------------------
@cache
def robot() -> Tree:
    """The iCub tree in the root frame (cached)."""
    return icub(frame="root")


@cache
def arm() -> Chain:
    """Torso + right arm, 10 joints, base = root frame (cached)."""
    return robot().chain(ARM_TIP)


def start_q(elbow: float) -> np.ndarray:
    """The seed's start (n,): every joint 0, the elbow at ``elbow`` [rad].

    Not clipped: 0 is below the elbow's 5.5 deg, and the seed started there.
    """
    return arm().q_from_dict({"r_elbow": elbow})


def weight_vector(chain: Chain, torso: TorsoMode | str = TorsoMode.FROZEN) -> np.ndarray:
    """The joint-space weights (n,) of :func:`~icubkin.robots.icub.torso_weights` as a vector (1 elsewhere)."""
    w = torso_weights(chain, torso) or {}
    return np.array([w.get(n, 1.0) for n in chain.joint_names])


def limit_names(chain: Chain, Q, lo: bool = True, hi: bool = True, tol: float = 1e-9) -> tuple[str, ...]:
    """Arm joints (torso excluded) that sit on a limit in any row of Q (..., n)."""
    Q = np.atleast_2d(Q)
    out = []
    for j, name in enumerate(chain.joint_names):
        if name in TORSO_JOINTS:
            continue
        on_lo = lo and np.any(np.abs(Q[:, j] - chain.lower[j]) <= tol)
        on_hi = hi and np.any(np.abs(Q[:, j] - chain.upper[j]) <= tol)
        if on_lo or on_hi:
            out.append(name)
    return tuple(out)


def outside_names(chain: Chain, Q, tol: float = 1e-9) -> tuple[str, ...]:
    """Joints outside their limits in any row of Q (..., n)."""
    Q = np.atleast_2d(Q)
    bad = np.any((Q < chain.lower - tol) | (Q > chain.upper + tol), axis=0)
    return tuple(n for n, b in zip(chain.joint_names, bad) if b)


def within(chain: Chain, Q, tol: float = 1e-9) -> np.ndarray:
    """Whether each row of Q (..., n) is inside the limits (...,)."""
    Q = np.asarray(Q)
    return np.all((Q >= chain.lower - tol) & (Q <= chain.upper + tol), axis=-1)


class Distances:
    """Mean and largest of ``self.distances`` [m], in millimetres."""

    distances: np.ndarray

    @property
    def mean_mm(self) -> float:
        return float(np.mean(self.distances) * 1000)

    @property
    def max_mm(self) -> float:
        return float(np.max(self.distances) * 1000)


class ByLabel:
    """Look a run up by its label in ``self.runs``."""

    runs: list

    def by_label(self, label: str):
        return next(r for r in self.runs if r.label == label)


# --- a run -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Settings:
    """How big the runs are. ``Settings()`` is the full reproduction, :meth:`quick_settings` a small one (~10x less)."""

    max_steps: int = 1000  # step budget of one reach (the seed: "infinite loop")
    circle_points: int = 16
    circle_budgets: tuple[int, ...] = (16, 100, 1000)
    tree_pairs: int = 100
    torso_radii: tuple[float, ...] = (0.03, 0.05, 0.08, 0.10)
    seed: int = 0
    sim_move_time: float = 0.4  # MuJoCo: per circle point, the servo targets ramp [s] ...
    sim_hold_time: float = 0.6  # ... then hold [s]; the hand is read at the end of the hold
    quick: bool = False

    @classmethod
    def quick_settings(cls) -> Settings:
        return cls(
            max_steps=250,
            circle_points=8,
            circle_budgets=(16, 100, 250),
            tree_pairs=20,
            torso_radii=(0.05, 0.10),
            sim_move_time=0.2,
            sim_hold_time=0.3,
            quick=True,
        )


@dataclass
class Results:
    """Everything one run produced, plus how it was run (settings, timings [s], versions).

    ``res.<name>`` is the result of the experiment named ``name`` (``res.grid``, ``res.tree``, ...);
    ``experiments`` holds them all, in the order they ran.
    """

    settings: Settings
    experiments: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    meta: dict[str, str] = field(default_factory=dict)

    def __getattr__(self, name: str) -> Any:
        # only reached when normal lookup fails: an experiment's result (copy and pickle look up
        # attributes before __init__ ran, hence the __dict__ access)
        try:
            return self.__dict__["experiments"][name]
        except KeyError:
            raise AttributeError(f"these results have no {name!r}") from None

    def replace(self, **results: Any) -> Results:
        """A copy with some experiments' results replaced (or added), e.g. ``res.replace(simulation=x)``."""
        return Results(self.settings, {**self.experiments, **results}, dict(self.timings), dict(self.meta))

    def with_timing(self, stage: str, seconds: float) -> Results:
        """A copy with one more timing [s]."""
        return Results(self.settings, dict(self.experiments), {**self.timings, stage: seconds}, dict(self.meta))


#: Draws one figure of a run (a matplotlib Figure on an Agg canvas).
FigureMaker = Callable[[Results], Any]


def _no_environment(res: Results) -> dict[str, str]:
    return {}


@dataclass(frozen=True)
class Experiment:
    """One experiment of the report: how it runs, what it draws, what it writes.

    Attributes:
        name: its result's name in :class:`Results` (``res.<name>``).
        section: its part of the page, a list of blocks (it may read earlier experiments' results).
        run: ``run(settings, results so far, progress) -> result``; it draws its own progress stages.
            None for a section without an experiment (the setup, the timings).
        anchor: the anchor of the level-2 heading its section opens ("" when it opens none).
        figures: every figure it can draw, ``{name: maker}``, in the page's order (files figures/<name>.png).
        drawn: which of ``figures`` a run draws; None: all of them, on every run (else they are optional,
            e.g. the MuJoCo section's, drawn where MuJoCo ran).
        environment: lines it adds to the run's environment (e.g. the MuJoCo version).
    """

    name: str
    section: Callable[[Results], list[Block]]
    run: Callable[[Settings, Results, Progress], Any] | None = None
    anchor: str = ""
    figures: Mapping[str, FigureMaker] = field(default_factory=dict)
    drawn: Callable[[Results], Iterable[str]] | None = None
    environment: Callable[[Results], dict[str, str]] = _no_environment
