"""Section 6.3.2 (Figure 6.13): the circle by inverse kinematics, each point solved on its own.

KDL's NR_JL as the seed ran it (the wdls velocity solver, the torso frozen by
zero joint weights), with and without the joint limits, and the default IK;
:func:`solve_circle` is shared with the seed's future-work questions (the torso,
the orientation). Root frame (x backward, y to the robot's right, z up),
metres and radians.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Required, TypedDict

import numpy as np

from ...control.trajectories import Circle
from ...ik import pose_errors
from ...ik.kdl import kdl_nr_jl
from ...robots.icub import seed_circle
from ..common import (
    BENT_ELBOW,
    POINT_POS_TOL,
    POINT_ROT_TOL,
    ByLabel,
    Distances,
    Experiment,
    Results,
    Settings,
    Tick,
    advance,
    arm,
    limit_names,
    outside_names,
    start_q,
    weight_vector,
    within,
)
from ..document import Block, Figure, Heading, Para, Table
from ..formatting import joint_list, mm, plain
from ..plotting import COLORS, circle_pairs, new_figure
from ..progress import Progress

__all__ = ["CircleIKRun", "CircleIKExperiment", "solve_circle", "circle_ik", "EXPERIMENT"]


@dataclass(frozen=True)
class CircleIKRun(Distances):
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
    ok: np.ndarray = field(repr=False)
    reasons: tuple[str, ...] = ()
    at_limits: tuple[str, ...] = ()
    outside: tuple[str, ...] = ()
    seconds: float = 0.0
    params: dict = field(default_factory=dict)
    elbow_mean: float = 0.0

    @property
    def fraction_ok(self) -> float:
        return float(np.mean(self.ok))


@dataclass(frozen=True)
class CircleIKExperiment(ByLabel):
    """Section 6.3.2: the circle and one run per solver setting."""

    circle: Circle
    runs: list[CircleIKRun]


def solve_circle(
    circle: Circle,
    label: str,
    method: str,
    limits: bool = True,
    torso: str = "frozen",
    task: str = "pose",
    lam: float = 0.1,
    q0=None,
    maxiter: int = 100,
) -> CircleIKRun:
    a = arm()
    n = a.nq
    q0 = start_q(0.3) if q0 is None else np.asarray(q0, dtype=np.float64)
    P = circle.n
    Q0 = np.broadcast_to(q0, (P, n))
    jw = weight_vector(a, torso)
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
        res = a.ik(
            circle.poses,
            q0=Q0,
            joint_weights=jw if torso == "frozen" else None,
            task_weights="position" if task == "position" else None,
        )
        params = {"tol_pos": 1e-5, "tol_rot": 1e-4, "q0": _nonzero(a, q0)}
    seconds = time.perf_counter() - t0
    T = a.fk(res.q)
    pos, rot = pose_errors(T, circle.poses)
    inside = within(a, res.q)
    ok = inside & (pos < POINT_POS_TOL) & ((rot < POINT_ROT_TOL) if task == "pose" else True)
    return CircleIKRun(
        label=label,
        method=method,
        limits=limits,
        torso=torso,
        task=task,
        q=res.q,
        reached=T[:, :3, 3],
        distances=pos,
        rot_errors=rot,
        within_limits=inside,
        solver_success=np.asarray(res.success),
        reasons=tuple(np.asarray(res.reason).tolist()),
        ok=np.asarray(ok),
        at_limits=limit_names(a, res.q),
        outside=outside_names(a, res.q),
        seconds=seconds,
        params=params,
        elbow_mean=float(np.mean(res.q[:, a.joint_names.index("r_elbow")])),
    )


class _CircleSpec(TypedDict, total=False):
    """One run of the section: the keyword arguments of :func:`solve_circle` besides the circle."""

    label: Required[str]
    method: Required[str]
    limits: bool
    torso: str
    lam: float
    q0: np.ndarray


def _nonzero(chain, q) -> dict:
    return {nm: round(float(v), 6) for nm, v in zip(chain.joint_names, q) if v != 0}


def circle_ik(circle: Circle | None = None, tick: Tick = None) -> CircleIKExperiment:
    """Section 6.3.2 (Figure 6.13) and the future work: NR_JL as the seed ran it, and the default method."""
    circle = seed_circle(arm()) if circle is None else circle
    specs: list[_CircleSpec] = [
        dict(label="NR_JL, limits (Fig. 6.13 a)", method="nr_jl", limits=True, torso="frozen", lam=0.1),
        dict(label="NR_JL, no limits (Fig. 6.13 b)", method="nr_jl", limits=False, torso="frozen", lam=0.1),
        dict(
            label="NR_JL \u03bb=0.2, q0=0 (Fig. 6.3)",
            method="nr_jl",
            limits=True,
            torso="frozen",
            lam=0.2,
            q0=np.zeros(arm().nq),
        ),
        dict(label="NR_JL, limits, torso free", method="nr_jl", limits=True, torso="free", lam=0.1),
        dict(label="default, limits, torso frozen", method="default", limits=True, torso="frozen"),
        dict(label="default, limits, torso free", method="default", limits=True, torso="free"),
    ]
    runs = []
    for s in specs:
        runs.append(solve_circle(circle, **s))
        advance(tick)
    return CircleIKExperiment(circle, runs)


def _ik_color(run) -> str:
    if run.method == "default":
        return COLORS["default_frozen"] if run.torso == "frozen" else COLORS["default_free"]
    if not run.limits:
        return COLORS["nr_jl_nolim"]
    if run.torso == "free":
        return COLORS["nr_jl_free"]
    if "6.3" in run.label:
        return COLORS["nr_jl_first"]
    return COLORS["nr_jl"]


def fig_circle_ik(res: Results):
    ci = res.circle_ik
    items = [
        (
            f"{r.label}\n{int(r.ok.sum())}/{len(r.ok)} reached within the limits; mean {mm(r.distances.mean())}",
            ci.circle.points,
            r.reached,
            _ik_color(r),
            None,
        )
        for r in ci.runs
    ]
    return circle_pairs(
        ci.circle,
        items,
        2,
        "Figure 6.13 reproduced and extended: the circle by inverse "
        "kinematics\nyellow: the circle; \u25a1 input points; \u25cf where the solver's joint "
        "values put the hand (FK)",
        legend_cols=3,
    )


def fig_circle_ik_distances(res: Results):
    ci = res.circle_ik
    fig, axes = new_figure(9.5, 4.6)
    ax = axes[0][0]
    floor = 1e-4
    idx = np.arange(ci.circle.n)
    markers = "osD^v<>p"
    for k, r in enumerate(ci.runs):
        d = np.maximum(r.distances * 1000, floor)
        ax.plot(
            idx,
            d,
            marker=markers[k % len(markers)],
            ms=5,
            lw=1.3,
            color=_ik_color(r),
            label=f"{r.label} ({'within' if r.within_limits.all() else 'outside'} the limits)",
        )
    ax.axhline(POINT_POS_TOL * 1000, color="black", ls="--", lw=1, label="1 mm")
    ax.set_yscale("log")
    ax.set_ylim(floor / 2, None)
    ax.set_xticks(idx)
    ax.set_xlabel("circle point (0 = top, then toward the robot's left)")
    ax.set_ylabel("distance to the input point [mm]")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    ax.set_title(
        f"How far off each circle point is, per solver (3-D distance, log scale; below {floor:g} mm drawn at {floor:g})"
    )
    return fig


def section(res: Results) -> list[Block]:
    ci = res.circle_ik
    rows = []
    for r in ci.runs:
        p = r.params
        par = (
            f"wdls \u03bb={plain(p.get('lambda'))}, maxiter {p.get('maxiter')}, eps {plain(p.get('eps'))}"
            if r.method == "nr_jl"
            else f"tol {plain(p.get('tol_pos'))} m / {plain(p.get('tol_rot'))} rad"
        )
        q0 = ", ".join(f"{k}={v:g}" for k, v in p.get("q0", {}).items()) or "all 0"
        rows.append(
            [
                r.label,
                par,
                q0,
                "clamped" if r.limits else "none",
                r.torso,
                f"{int(r.solver_success.sum())}/{len(r.ok)}",
                f"{int(r.ok.sum())}/{len(r.ok)}",
                mm(r.distances.mean()),
                mm(r.distances.max()),
                f"{r.elbow_mean:.2f}",
                joint_list(r.at_limits),
                joint_list(r.outside),
            ]
        )
    by = {r.label: r for r in ci.runs}
    jl = next(r for r in ci.runs if r.method == "nr_jl" and r.limits and r.torso == "frozen" and "6.3" not in r.label)
    nl = next(r for r in ci.runs if r.method == "nr_jl" and not r.limits)
    first = next((r for r in ci.runs if "6.3" in r.label), None)
    jf = next((r for r in ci.runs if r.method == "nr_jl" and r.torso == "free"), None)
    df = next(r for r in ci.runs if r.method == "default" and r.torso == "frozen")
    dfree = next(r for r in ci.runs if r.method == "default" and r.torso == "free")
    del by
    find = (
        f"Finding: as the seed found (Fig. 6.13), KDL's NR_JL without limits lands on every input point "
        f"(mean {mm(nl.distances.mean())}) but with {len(nl.outside)} joints outside their limits "
        f"({joint_list(nl.outside)}); with the limits (clamping) it reaches {int(jl.ok.sum())}/{len(jl.ok)} points "
        f"(mean {mm(jl.distances.mean())}, max {mm(jl.distances.max())}). "
    )
    if first is not None:
        find += (
            f"The seed's first attempt (\u03bb 0.2 from q = 0, Fig. 6.3) reaches {int(first.ok.sum())}/"
            f"{len(first.ok)} (mean {mm(first.distances.mean())}, elbow {first.elbow_mean:.2f} rad on average: "
            f"{'not folded' if first.elbow_mean < BENT_ELBOW else 'folded'}). "
        )
    find += (
        f"The default method reaches {int(df.ok.sum())}/{len(df.ok)} points within the limits with the torso "
        f"frozen and {int(dfree.ok.sum())}/{len(dfree.ok)} with it free"
    )
    if jf is not None:
        find += f"; even NR_JL reaches {int(jf.ok.sum())}/{len(jf.ok)} once the torso is free"
    find += (
        ". So this circle is reachable within the limits: here the offset comes from NR_JL's clamping, not "
        "from the model or its reach (the seed suspected its Webots control)."
        if df.ok.all() or dfree.ok.all()
        else "."
    )
    return [
        Heading(2, "6.3.2 The circle by inverse position kinematics (Figure 6.13)", "circle-ik"),
        Para(
            "Each circle point is solved on its own from the same start. KDL's NR_JL is run as the seed ran it "
            "(wdls velocity solver, \u03bb 0.1, torso frozen through the joint weights, q0 = 0 except the elbow at "
            "0.3 rad), with and without joint limits, and as its first attempt (\u03bb 0.2 from q = 0); then the "
            "default method with the limits, torso frozen and torso free (the seed's future work), and NR_JL with "
            "the torso free."
        ),
        Para(
            "Without limits the points found are on the input points (Fig. 6.13 b); with the limits "
            "\u201cthe shape is still a circle, but not at the desired position\u201d, blamed on the frozen torso and "
            "the limits of the forearm and wrist.",
            "seed",
        ),
        Table(
            [
                "run",
                "parameters",
                "q0 [rad]",
                "limits",
                "torso",
                "solver success",
                "reached (ours)",
                "mean dist.",
                "max dist.",
                "mean elbow [rad]",
                "on a limit",
                "outside limits",
            ],
            rows,
            "\u201csolver success\u201d is the solver's own verdict (NR_JL: every error component below 1e-6); "
            "\u201creached\u201d is ours (1 mm, 0.01 rad, within the limits).",
        ),
        Figure("circle_ik", "Like the seed's Figure 6.13, per solver: circle, input points, reached points."),
        Figure("circle_ik_distances", "The distance of every point, per solver."),
        Para(find, "finding"),
    ]


def run(settings: Settings, res: Results, bar: Progress) -> CircleIKExperiment:
    with bar.stage("circle, inverse kinematics (6.3.2)", 6):
        return circle_ik(seed_circle(arm(), n=settings.circle_points), tick=bar)


EXPERIMENT = Experiment(
    "circle_ik",
    section,
    run,
    anchor="circle-ik",
    figures={"circle_ik": fig_circle_ik, "circle_ik_distances": fig_circle_ik_distances},
)
