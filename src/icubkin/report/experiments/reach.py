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
from ..document import Block, Figure, Heading, Para, Table
from ..formatting import CHECK, CROSS, joint_list, mm, plain, rad, yes_no
from ..progress import Progress
from .reach_claims import SEED_REACH, VIOLENT_QDOT, claim_holds
from .reach_figures import fig_reach_convergence, fig_reach_grid, fig_reach_paths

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


def _cell_desc(r: ReachRun) -> str:
    if not r.finite:
        return "q became NaN"
    parts = [
        f"{'converged' if r.converged else 'not converged'} in {r.steps} steps",
        f"ends {mm(r.pos_error)} from the goal",
        f"first moves {r.first_motion}",
        f"elbow ends at {r.elbow_final:.2f} rad",
    ]
    if r.qdot_peak > VIOLENT_QDOT:
        parts.append(f"convulses: |q\u0307| up to {r.qdot_peak:.0f} rad/s, {len(r.at_limits)} arm joints end on limits")
    elif r.overshoot > 0.02:
        parts.append(f"the hand rises {r.overshoot * 100:.0f} cm above where it ends")
    return "; ".join(parts)


def _grid_table(g: ReachGrid, solver: str, tol: float) -> Table:
    header = ["\u03bb \\ initial elbow"] + [f"{plain(e)} rad" for e in g.elbows]
    rows = []
    for lam in g.lambdas:
        row = [plain(lam)]
        for e in g.elbows:
            r = g.run(solver, tol, lam, e)
            if not r.finite:
                row.append("NaN")
                continue
            row.append(
                f"{CHECK if r.converged else CROSS} {r.steps} steps, {mm(r.pos_error)}, "
                f"{rad(r.rot_error)}, \u03c3min {r.sigma_min:.1e}"
            )
        rows.append(row)
    name = "KDL 1.5 wdls" if solver == "wdls" else "the seed's formula (dls)"
    return Table(
        header,
        rows,
        f"{name}, e = {plain(tol)}: converged (\u2713) or not (\u2717) within "
        f"{g.params['max_steps']} steps; final hand distance and angle to the goal; smallest "
        "\u03c3min met.",
    )


def section(res: Results) -> list[Block]:
    g = res.grid
    loose, strict = SEED_TOLERANCE, min(g.tolerances)
    blocks = [
        Heading(2, "6.3 Reaching a point with the velocity controller (Figures 6.4\u20136.8)", "reach"),
        Para(
            f"The seed's grid: \u03bb \u2208 {{{', '.join(plain(v) for v in g.lambdas)}}} \u00d7 initial elbow "
            f"\u2208 {{{', '.join(plain(v) for v in g.elbows)}}} rad, every other joint 0 at the start, torso "
            f"frozen, time_step {SEED_TIME_STEP:g}, gain {SEED_GAIN:g}, e = {plain(loose)}; run with both "
            f"velocity solvers, then again with e = {plain(strict)}. Note that the elbow's lower limit is "
            f"{g.elbow_lower:.3f} rad ({np.rad2deg(g.elbow_lower):.1f}\u00b0): the grid's elbow 0 starts "
            "outside it, and the first step's clamp puts it on the limit."
        ),
    ]
    for s in g.solvers:
        for tol in g.tolerances:
            blocks.append(_grid_table(g, s, tol))
    blocks.append(
        Figure(
            "reach_grid",
            "The grid at a glance: colour = final distance (log), \u2713/\u2717 = "
            "converged or not, and the steps used.",
        )
    )
    # the seed's words against ours
    rows = []
    for key, claim in SEED_REACH.items():
        lam, e = key
        row = [f"\u03bb={plain(lam)}, elbow {plain(e)}", f"{claim.figure}: {claim.text}", claim.test]
        for s in g.solvers:
            r = g.run(s, loose, lam, e)
            v = claim_holds(g, r)
            row.append(f"**{'agrees' if v else 'differs'}**: {_cell_desc(r)}")
        rows.append(row)
    blocks.append(
        Table(
            ["cell", "the seed observed (Webots)", "our test of it"]
            + [f"ours, {'KDL 1.5 wdls' if s == 'wdls' else 'seed formula dls'}, e = {plain(loose)}" for s in g.solvers],
            rows,
            "The seed's observations (its words, condensed) beside our runs. Cells the seed does not "
            "describe are in the tables above only.",
        )
    )
    blocks.append(Figure("reach_paths", "The hand's path for the cells the seed describes (front and side views)."))
    blocks.append(
        Figure(
            "reach_convergence",
            f"Distance to the goal and the smallest singular value per step "
            f"(e = {plain(strict)}); the dashed line is KDL's eps = 1e-5.",
        )
    )
    # KDL's lambda
    wd = [r for r in g.runs if r.solver == "wdls"]
    smin = min(r.sigma_min for r in wd)
    damped = sum(r.damped_steps for r in wd)
    steps = sum(r.steps for r in wd)
    same = not g.lambda_has_effect("wdls", loose) and not g.lambda_has_effect("wdls", strict)
    r00 = g.run("wdls", loose, 0.0, 0.0)
    blocks.append(Heading(3, "What \u03bb means in KDL 1.5's wdls"))
    blocks.append(
        Para(
            "KDL 1.5's ChainIkSolverVel_wdls applies \u03bb only near a singularity: when the smallest singular value "
            f"\u03c3min of the weighted Jacobian is below eps = {KDL_EPS:g}, it damps the singular values below eps by "
            "\u03bb\u00b7sqrt(1 \u2212 (\u03c3min/eps)\u00b2); otherwise it inverts every singular value undamped, "
            "whatever "
            f"\u03bb. In all {len(wd)} wdls runs ({steps} steps) the smallest \u03c3min met was {smin:.1e}, and the "
            f"damping was switched on in {damped} steps. "
            + (
                "So the four \u03bb rows of the seed's grid are **bit-for-bit identical** with KDL 1.5: \u03bb has no "
                "effect at all here."
                if same
                else "\u03bb changed some runs (see the tables)."
            )
        )
    )
    blocks.append(
        Para(
            f"The seed's \u03bb = 0 NaN (Figure 6.4) does not happen with KDL 1.5 from this start: \u03c3min at the "
            f"start is {r00.sigmas[0]:.1e}, above eps (the stretched arm is close to, not exactly at, the "
            "singularity), so the step is an undamped pseudo-inverse, finite but huge: it commands up to "
            f"{r00.qdot_peak:.0f} rad/s, throws {len(r00.at_limits)} arm joints onto their limits "
            f"({joint_list(r00.at_limits)}), and the arm stays there, {mm(r00.pos_error)} from the goal "
            f"({'converged' if r00.converged else 'never converging'}). That is the seed's \u201cconvulsion\u201d without "
            "the NaN. KDL's wdls gives NaN only where a singular value is exactly 0 with no damping (0/0); icubkin's "
            "solver returns the minimum-norm step there instead."
        )
    )
    # findings
    lam_pos = [v for v in g.lambdas if v > 0]
    w_conv = [e for e in g.elbows if g.run("wdls", loose, lam_pos[0], e).converged]
    w_bad = [e for e in g.elbows if g.run("wdls", loose, lam_pos[0], e).qdot_peak > VIOLENT_QDOT]
    w03 = g.run("wdls", loose, lam_pos[0], g.elbows[-1])
    elbow_up = float(arm().upper[arm().joint_names.index("r_elbow")])
    text = (
        "Finding: with KDL 1.5's wdls, \u03bb does nothing here and only the start matters. " if same else "Finding: "
    )
    if w_bad:
        never = not any(g.run("wdls", loose, lam_pos[0], e).converged for e in w_bad)
        text += (
            f"From elbow {', '.join(plain(e) for e in w_bad)} rad the arm convulses onto its limits"
            f"{' and never converges' if never else ''}; "
        )
    if w_conv:
        text += (
            f"from elbow {', '.join(plain(e) for e in w_conv)} rad it converges; at elbow {plain(g.elbows[-1])} "
            f"the first step throws the elbow to {w03.elbow_first_step:.2f} rad (its upper limit is "
            f"{elbow_up:.2f}: the seed's \u201cfolds its elbow\u201d) and the hand stops after {w03.steps} "
            f"steps, {mm(w03.pos_error)} from the goal with e = {plain(loose)}. "
        )
    dls_rows = {e: [g.run("dls", loose, lam, e) for lam in lam_pos] for e in g.elbows}
    grows = all(all(a.pos_error <= b.pos_error + 1e-9 for a, b in zip(v[:-1], v[1:])) for v in dls_rows.values())
    e_last = g.elbows[-1]
    text += (
        "The seed saw \u03bb change the robot's behaviour, which KDL 1.5's wdls cannot do from these starts; the "
        "seed's own formula (dls, always damped) does: at elbow "
        + plain(e_last)
        + " rad the hand stops "
        + ", ".join(f"{mm(r.pos_error)} (\u03bb = {plain(r.lam)})" for r in dls_rows[e_last])
        + " from the goal"
        + (
            ", farther for every larger \u03bb from every start, as the seed reports (\u03bb = 0.1 best)"
            if grows
            else ""
        )
        + ". "
    )
    conv_dls = [r for r in g.runs if r.solver == "dls" and r.tolerance == loose and r.converged and r.lam > 0]
    if conv_dls:
        text += (
            f"With e = {plain(loose)} those runs stop when the angle error falls to "
            f"{min(r.rot_error for r in conv_dls):.3f}-{max(r.rot_error for r in conv_dls):.3f} rad, the hand "
            f"still {mm(min(r.pos_error for r in conv_dls))}-{mm(max(r.pos_error for r in conv_dls))} away: e "
            "is too loose to say \u201creached\u201d. "
        )
    strict_dls = [g.run("dls", strict, lam, e) for lam in g.lambdas for e in g.elbows]
    strict_wdls = [g.run("wdls", strict, lam, e) for lam in g.lambdas for e in g.elbows]
    agree = {sv: sum(bool(claim_holds(g, g.run(sv, loose, *k))) for k in SEED_REACH) for sv in g.solvers}
    text += (
        f"Of the seed's {len(SEED_REACH)} described cells, "
        + " and ".join(f"{agree[sv]} agree with {sv}" for sv in g.solvers)
        + " under our tests. "
        f"With a strict e = {plain(strict)}, dls converges in "
        f"{sum(r.converged for r in strict_dls)}/{len(strict_dls)} "
        f"cells (to {mm(max(r.pos_error for r in strict_dls if r.converged))} or better) and wdls in "
        f"{sum(r.converged for r in strict_wdls)}/{len(strict_wdls)}."
    )
    blocks.append(Para(text, "finding"))
    # default IK
    rows = []
    for torso in ("frozen", "free"):
        for e in g.elbows:
            try:
                d = g.default_run(torso, e)
            except KeyError:
                continue
            rows.append(
                [
                    f"torso {torso}",
                    f"{plain(e)} rad",
                    yes_no(d.success),
                    mm(d.pos_error),
                    f"{d.rot_error:.1e} rad",
                    str(d.iterations),
                    d.reason,
                    yes_no(d.within_limits),
                ]
            )
    if rows:
        blocks.append(Heading(3, "The same goal with the default IK"))
        blocks.append(
            Table(
                ["torso", "initial elbow", "success", "distance", "angle", "iterations", "reason", "within limits"],
                rows,
                "arm.ik(goal, q0) (tol 1e-5 m, 1e-4 rad); \u03bb does not apply, so one row per start.",
            )
        )
        ok = all(r[2] == "yes" for r in rows)
        worst = max(g.default_run(t, e).pos_error for t in ("frozen", "free") for e in g.elbows)
        verdict = "reaches the goal from every start" if ok else "fails from some starts"
        blocks.append(
            Para(
                f"Finding: the default IK {verdict}"
                f", torso frozen or free, within the limits (worst distance {mm(worst)}); the singular "
                "start that defeats the undamped controller is no obstacle to it.",
                "finding",
            )
        )
    return blocks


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
