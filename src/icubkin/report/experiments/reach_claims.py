"""The seed's observations on the reaching grid (its section 6.3), and our reading of each as a test.

Each observation is kept verbatim-ish in :data:`SEED_REACH`, with the predicate
we check it with on a run (stated in the report beside the verdict).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..common import BENT_ELBOW

if TYPE_CHECKING:
    from .reach import ReachGrid, ReachRun

__all__ = ["REACH_THRESHOLD", "VIOLENT_QDOT", "SeedClaim", "SEED_REACH", "claim_holds"]

#: "reaches": the hand ends within this distance of the goal point [m] (our reading of the seed's pictures).
REACH_THRESHOLD = 0.03
#: "convulses": a commanded joint speed above this [rad/s] (the damped controller asks below 1 rad/s; an
#: undamped step near the stretched-arm singularity asks hundreds and throws the arm onto its limits).
VIOLENT_QDOT = 100.0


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
    (0.0, 0.0): SeedClaim(
        "Fig. 6.4",
        "NaN in the pseudo-inverse: the robot \u201cconvulses\u201d and falls",
        f"q becomes NaN, or a commanded joint speed above {VIOLENT_QDOT:g} rad/s",
    ),
    (0.1, 0.0): SeedClaim(
        "Fig. 6.5",
        "the arm goes up vertically, then down until it stops; aligned with the cube, the elbow not bent",
        f"no convulsion (peak |q\u0307| \u2264 {VIOLENT_QDOT:g} rad/s), first motion vertical, "
        f"the hand peaks > 2 cm above its end, final elbow < {BENT_ELBOW} rad",
    ),
    (0.2, 0.0): SeedClaim(
        "Fig. 6.6",
        "the same final position as with \u03bb = 0.1, but moving the arm laterally",
        "no convulsion, first motion lateral (y), and ends within 2 cm of the \u03bb = 0.1 run's end",
    ),
    (0.3, 0.0): SeedClaim(
        "text",
        "like Fig. 6.6 but stuck with the arm horizontal: no convergence",
        "no convulsion, and not converged within the step budget",
    ),
    (0.2, 0.1): SeedClaim(
        "text",
        "the same behaviour as Fig. 6.6",
        "no convulsion, first motion lateral (y), and ends within 2 cm of the \u03bb = 0.1, elbow 0 run's end",
    ),
    (0.2, 0.2): SeedClaim(
        "text",
        "the same behaviour as Fig. 6.6",
        "no convulsion, first motion lateral (y), and ends within 2 cm of the \u03bb = 0.1, elbow 0 run's end",
    ),
    (0.2, 0.3): SeedClaim(
        "Fig. 6.7",
        "folds the elbow, but does not really reach the point",
        f"no convulsion, final elbow \u2265 {BENT_ELBOW} rad and the hand ends > "
        f"{REACH_THRESHOLD * 1000:.0f} mm from the goal",
    ),
    (0.1, 0.3): SeedClaim(
        "Fig. 6.8",
        "reaches the point with its hand (the seed's best parameters)",
        f"no convulsion, converged, and the hand ends \u2264 {REACH_THRESHOLD * 1000:.0f} mm from the goal",
    ),
}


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
