"""The report's text: one function per section, each a list of blocks (headings, text, tables, figures).

Every number in the text comes from the results; the seed's own numbers and
words are labelled as the seed's. :func:`build_document` puts the sections in
order.
"""

from __future__ import annotations

import numpy as np

from . import experiments as E
from .document import Bullets, Figure, Heading, Para, Pre, Table
from .formatting import CHECK, CROSS, _g, _names, _yes, mm, pct, rad

__all__ = ["SECTIONS", "build_document"]

#: Section anchors, in order (the tests check each is on the page).
SECTIONS = ("setup", "fk", "drawing", "reach", "circle-controller", "circle-ik", "sim-circle", "out-of-reach",
            "future-work", "timings")


def _setup_section(res) -> list:
    s = res.settings
    g = res.grid
    c = res.circle_controller.circle
    goal = g.goal[:3, 3]
    o = res.out_of_reach
    a = E.arm()
    stand_in = ("MuJoCo stands in for it in one section (\u201cThe circle in simulation\u201d: the circle's joint "
                "values sent to a simulated iCub, the DH model and the seed's Webots model rebuilt from its Appendix B)"
                if _sim_ran(res) else "MuJoCo would stand in for it in one section, but it did not run here")
    blocks = [
        Heading(2, "How this was run", "setup"),
        Para("This page reruns the experiments of chapter 6 of the 2009 EPFL report \u201cA kinematic model for the "
             "iCub\u201d (the seed) on icubkin's model of the iCub (the seed's DH tables of October 2008), and answers "
             "the questions of its \u201cFuture work\u201d by measurement. The seed ran its experiments in Webots, "
             f"which we do not have: {stand_in}. Elsewhere we compare what can be compared: the kinematics, and the "
             "seed's descriptions of what the robot did, read as measurable statements (each stated beside its "
             "verdict)."),
        Para(f"Mode: **{'quick (small runs, for tests)' if s.quick else 'full'}**. Every number below comes from "
             "this run, except the seed's printed matrices and words, which are labelled as the seed's."),
        Heading(3, "The choices the seed leaves open"),
        Bullets([
            "Frames and units: the iCub root frame (x backward, y to the robot's right, z up), metres, radians. "
            "The FK section uses the seed's Webots frame (x right, y up, z backward) to compare with its matrices.",
            f"The chain: torso + right arm, {a.nq} joints ({', '.join(a.joint_names)}); the seed's \u201cforearm\u201d "
            "is r_wrist_prosup. The torso is frozen (joint weights 0) wherever the seed froze it.",
            "The goal (the seed's \u201ccube\u201d): the right hand's pose (position and orientation) at the reaching "
            f"pose {', '.join(f'{k} = {v:g}' for k, v in g.goal_q.items())} rad (other joints 0), all within the "
            f"limits: hand at ({goal[0]:.4f}, {goal[1]:.4f}, {goal[2]:.4f}) m, i.e. {-goal[0] * 100:.1f} cm in front "
            f"of the torso origin, {goal[1] * 100:.1f} cm to its right, {goal[2] * 100:.1f} cm above it.",
            f"The circle (sections 6.3.1-6.3.2): centre the goal point, radius {c.radius * 100:g} cm, in the frontal "
            f"plane (normal along root x, facing the robot), {c.n} points starting at the top and going toward the "
            "robot's left, every point with the goal's hand orientation.",
            f"The point out of reach (Figure 6.9): the goal moved {o.beyond:g} m forward (-x), at "
            f"({o.target[0, 3]:.3f}, {o.target[1, 3]:.3f}, {o.target[2, 3]:.3f}) m.",
            f"Controller (section 6.3, eqs. 6.1-6.3): time_step {E.SEED_TIME_STEP:g}, gain {E.SEED_GAIN:g}, "
            f"\u0394t 1, joint limits clamped after every step, step budget {s.max_steps} per goal (the seed's "
            "loop had none). Its stopping test e is on the largest pose error component (metres and radians), so "
            f"e = {E.SEED_TOLERANCE:g} accepts a hand up to {E.SEED_TOLERANCE * 100:g} cm off on each axis; we also "
            f"run a strict e = {E.STRICT_TOLERANCE:g}.",
            "Velocity solvers: \u201cwdls\u201d is KDL 1.5's ChainIkSolverVel_wdls reproduced exactly (what the "
            "seed's controller and NR_JL used); \u201cdls\u201d is the seed's own description of it (section 4.1.1), "
            "every singular value damped, s/(s\u00b2+\u03bb\u00b2). The \u201cdefault\u201d IK is icubkin's "
            "(box-constrained Levenberg-Marquardt with restarts, limits respected).",
            f"A circle point counts as reached when the hand is within {E.POINT_POS_TOL * 1000:g} mm and "
            f"{E.POINT_ROT_TOL:g} rad of it with every joint inside its limits.",
            f"Run sizes: {s.max_steps} controller steps per goal, circles of {s.circle_points} points, step budgets "
            f"{', '.join(map(str, s.circle_budgets))} per circle point, circle radii "
            f"{', '.join(f'{r * 100:g}' for r in s.torso_radii)} cm for the torso question, {s.tree_pairs} random "
            f"pairs for the tree IK, random seed {s.seed}; in MuJoCo, a {s.sim_move_time:g} s ramp of the servo "
            f"targets and a {s.sim_hold_time:g} s hold per circle point.",
        ]),
    ]
    return blocks


def _fk_section(res) -> list:
    from .seed_figures import format_comparison

    fk = res.fk
    worst = max(c.max_abs_diff for c in fk.comparisons)
    rows = [[c.title, ", ".join(f"{k} = {v:g}" for k, v in c.q.items()), f"{c.max_abs_diff:.1e}"]
            for c in fk.comparisons]
    return [
        Heading(2, "6.1\u20136.2 Forward kinematics of a chain and of the tree", "fk"),
        Para("The seed's Figures 6.1 and 6.2 print the end-effector frames KDL and Matlab computed in 2009. We "
             "compute the same frames (the seed's Webots frame, metres) and put them side by side."),
        Table(["frame", "joint values [rad] (others 0)", "largest entry difference"], rows,
              "Our frames against the seed's printed ones (the seed prints 5 to 8 digits)."),
        Pre("\n\n".join(format_comparison(c) for c in fk.comparisons)),
        Para(f"Finding: our forward kinematics reproduces every printed frame to {worst:.1e} (the printing "
             "precision), and the tree gives the same left-hand frame as the chain (largest difference "
             f"{fk.chain_vs_tree:.1e}), as the seed found with KDL.", "finding"),
    ]


def _drawing_section(res) -> list:
    return [
        Heading(2, "Figure 5.4: the iCub drawn", "drawing"),
        Para("The seed drew the iCub with the wiki's Matlab code. Here is the whole tree (torso, arms, legs, head, "
             "eyes) drawn from our model: every segment a link, every joint a dot with its axis (orange), the "
             "end-effectors in red, in three orthographic views of the root frame."),
        Figure("robot_q0", "The iCub at q = 0: front, side and top views (root frame, metres)."),
        Figure("robot_reach", "The reaching pose that defines our goal (the \u2715 at the right hand), over q = 0."),
    ]


def _cell_desc(r: E.ReachRun) -> str:
    if not r.finite:
        return "q became NaN"
    parts = [f"{'converged' if r.converged else 'not converged'} in {r.steps} steps",
             f"ends {mm(r.pos_error)} from the goal", f"first moves {r.first_motion}",
             f"elbow ends at {r.elbow_final:.2f} rad"]
    if r.qdot_peak > E.VIOLENT_QDOT:
        parts.append(f"convulses: |q\u0307| up to {r.qdot_peak:.0f} rad/s, {len(r.at_limits)} arm joints end on limits")
    elif r.overshoot > 0.02:
        parts.append(f"the hand rises {r.overshoot * 100:.0f} cm above where it ends")
    return "; ".join(parts)


def _grid_table(g: E.ReachGrid, solver: str, tol: float) -> Table:
    header = ["\u03bb \\ initial elbow"] + [f"{_g(e)} rad" for e in g.elbows]
    rows = []
    for lam in g.lambdas:
        row = [_g(lam)]
        for e in g.elbows:
            r = g.run(solver, tol, lam, e)
            if not r.finite:
                row.append("NaN")
                continue
            row.append(f"{CHECK if r.converged else CROSS} {r.steps} steps, {mm(r.pos_error)}, "
                       f"{rad(r.rot_error)}, \u03c3min {r.sigma_min:.1e}")
        rows.append(row)
    name = "KDL 1.5 wdls" if solver == "wdls" else "the seed's formula (dls)"
    return Table(header, rows, f"{name}, e = {_g(tol)}: converged (\u2713) or not (\u2717) within "
                               f"{g.params['max_steps']} steps; final hand distance and angle to the goal; smallest "
                               "\u03c3min met.")


def _reach_section(res) -> list:
    g = res.grid
    loose, strict = E.SEED_TOLERANCE, min(g.tolerances)
    blocks = [Heading(2, "6.3 Reaching a point with the velocity controller (Figures 6.4\u20136.8)", "reach"),
              Para(f"The seed's grid: \u03bb \u2208 {{{', '.join(_g(v) for v in g.lambdas)}}} \u00d7 initial elbow "
                   f"\u2208 {{{', '.join(_g(v) for v in g.elbows)}}} rad, every other joint 0 at the start, torso "
                   f"frozen, time_step {E.SEED_TIME_STEP:g}, gain {E.SEED_GAIN:g}, e = {_g(loose)}; run with both "
                   f"velocity solvers, then again with e = {_g(strict)}. Note that the elbow's lower limit is "
                   f"{g.elbow_lower:.3f} rad ({np.rad2deg(g.elbow_lower):.1f}\u00b0): the grid's elbow 0 starts "
                   "outside it, and the first step's clamp puts it on the limit.")]
    for s in g.solvers:
        for tol in g.tolerances:
            blocks.append(_grid_table(g, s, tol))
    blocks.append(Figure("reach_grid", "The grid at a glance: colour = final distance (log), \u2713/\u2717 = "
                                       "converged or not, and the steps used."))
    # the seed's words against ours
    rows = []
    for key, claim in E.SEED_REACH.items():
        lam, e = key
        row = [f"\u03bb={_g(lam)}, elbow {_g(e)}", f"{claim.figure}: {claim.text}", claim.test]
        for s in g.solvers:
            r = g.run(s, loose, lam, e)
            v = E.claim_holds(g, r)
            row.append(f"**{'agrees' if v else 'differs'}**: {_cell_desc(r)}")
        rows.append(row)
    blocks.append(Table(["cell", "the seed observed (Webots)", "our test of it"]
                        + [f"ours, {'KDL 1.5 wdls' if s == 'wdls' else 'seed formula dls'}, e = {_g(loose)}"
                           for s in g.solvers], rows,
                        "The seed's observations (its words, condensed) beside our runs. Cells the seed does not "
                        "describe are in the tables above only."))
    blocks.append(Figure("reach_paths", "The hand's path for the cells the seed describes (front and side views)."))
    blocks.append(Figure("reach_convergence", f"Distance to the goal and the smallest singular value per step "
                                              f"(e = {_g(strict)}); the dashed line is KDL's eps = 1e-5."))
    # KDL's lambda
    wd = [r for r in g.runs if r.solver == "wdls"]
    smin = min(r.sigma_min for r in wd)
    damped = sum(r.damped_steps for r in wd)
    steps = sum(r.steps for r in wd)
    same = not g.lambda_has_effect("wdls", loose) and not g.lambda_has_effect("wdls", strict)
    r00 = g.run("wdls", loose, 0.0, 0.0)
    blocks.append(Heading(3, "What \u03bb means in KDL 1.5's wdls"))
    blocks.append(Para(
        "KDL 1.5's ChainIkSolverVel_wdls applies \u03bb only near a singularity: when the smallest singular value "
        f"\u03c3min of the weighted Jacobian is below eps = {E.KDL_EPS:g}, it damps the singular values below eps by "
        "\u03bb\u00b7sqrt(1 \u2212 (\u03c3min/eps)\u00b2); otherwise it inverts every singular value undamped, "
        "whatever "
        f"\u03bb. In all {len(wd)} wdls runs ({steps} steps) the smallest \u03c3min met was {smin:.1e}, and the "
        f"damping was switched on in {damped} steps. "
        + ("So the four \u03bb rows of the seed's grid are **bit-for-bit identical** with KDL 1.5: \u03bb has no "
           "effect at all here." if same else "\u03bb changed some runs (see the tables).")))
    blocks.append(Para(
        f"The seed's \u03bb = 0 NaN (Figure 6.4) does not happen with KDL 1.5 from this start: \u03c3min at the "
        f"start is {r00.sigmas[0]:.1e}, above eps (the stretched arm is close to, not exactly at, the "
        "singularity), so the step is an undamped pseudo-inverse, finite but huge: it commands up to "
        f"{r00.qdot_peak:.0f} rad/s, throws {len(r00.at_limits)} arm joints onto their limits "
        f"({_names(r00.at_limits)}), and the arm stays there, {mm(r00.pos_error)} from the goal "
        f"({'converged' if r00.converged else 'never converging'}). That is the seed's \u201cconvulsion\u201d without "
        "the NaN. KDL's wdls gives NaN only where a singular value is exactly 0 with no damping (0/0); icubkin's "
        "solver returns the minimum-norm step there instead."))
    # findings
    lam_pos = [v for v in g.lambdas if v > 0]
    w_conv = [e for e in g.elbows if g.run("wdls", loose, lam_pos[0], e).converged]
    w_bad = [e for e in g.elbows if g.run("wdls", loose, lam_pos[0], e).qdot_peak > E.VIOLENT_QDOT]
    w03 = g.run("wdls", loose, lam_pos[0], g.elbows[-1])
    elbow_up = float(E.arm().upper[E.arm().joint_names.index("r_elbow")])
    text = ("Finding: with KDL 1.5's wdls, \u03bb does nothing here and only the start matters. "
            if same else "Finding: ")
    if w_bad:
        never = not any(g.run("wdls", loose, lam_pos[0], e).converged for e in w_bad)
        text += (f"From elbow {', '.join(_g(e) for e in w_bad)} rad the arm convulses onto its limits"
                 f"{' and never converges' if never else ''}; ")
    if w_conv:
        text += (f"from elbow {', '.join(_g(e) for e in w_conv)} rad it converges; at elbow {_g(g.elbows[-1])} "
                 f"the first step throws the elbow to {w03.elbow_first_step:.2f} rad (its upper limit is "
                 f"{elbow_up:.2f}: the seed's \u201cfolds its elbow\u201d) and the hand stops after {w03.steps} "
                 f"steps, {mm(w03.pos_error)} from the goal with e = {_g(loose)}. ")
    dls_rows = {e: [g.run("dls", loose, lam, e) for lam in lam_pos] for e in g.elbows}
    grows = all(all(a.pos_error <= b.pos_error + 1e-9 for a, b in zip(v[:-1], v[1:])) for v in dls_rows.values())
    e_last = g.elbows[-1]
    text += ("The seed saw \u03bb change the robot's behaviour, which KDL 1.5's wdls cannot do from these starts; the "
             "seed's own formula (dls, always damped) does: at elbow " + _g(e_last) + " rad the hand stops "
             + ", ".join(f"{mm(r.pos_error)} (\u03bb = {_g(r.lam)})" for r in dls_rows[e_last]) + " from the goal"
             + (", farther for every larger \u03bb from every start, as the seed reports (\u03bb = 0.1 best)"
                if grows else "") + ". ")
    conv_dls = [r for r in g.runs if r.solver == "dls" and r.tolerance == loose and r.converged and r.lam > 0]
    if conv_dls:
        text += (f"With e = {_g(loose)} those runs stop when the angle error falls to "
                 f"{min(r.rot_error for r in conv_dls):.3f}-{max(r.rot_error for r in conv_dls):.3f} rad, the hand "
                 f"still {mm(min(r.pos_error for r in conv_dls))}-{mm(max(r.pos_error for r in conv_dls))} away: e "
                 "is too loose to say \u201creached\u201d. ")
    strict_dls = [g.run("dls", strict, lam, e) for lam in g.lambdas for e in g.elbows]
    strict_wdls = [g.run("wdls", strict, lam, e) for lam in g.lambdas for e in g.elbows]
    agree = {sv: sum(bool(E.claim_holds(g, g.run(sv, loose, *k))) for k in E.SEED_REACH) for sv in g.solvers}
    text += (f"Of the seed's {len(E.SEED_REACH)} described cells, "
             + " and ".join(f"{agree[sv]} agree with {sv}" for sv in g.solvers) + " under our tests. "
             f"With a strict e = {_g(strict)}, dls converges in "
             f"{sum(r.converged for r in strict_dls)}/{len(strict_dls)} "
             f"cells (to {mm(max(r.pos_error for r in strict_dls if r.converged))} or better) and wdls in "
             f"{sum(r.converged for r in strict_wdls)}/{len(strict_wdls)}.")
    blocks.append(Para(text, "finding"))
    # default IK
    rows = []
    for torso in ("frozen", "free"):
        for e in g.elbows:
            try:
                d = g.default_run(torso, e)
            except KeyError:
                continue
            rows.append([f"torso {torso}", f"{_g(e)} rad", _yes(d.success), mm(d.pos_error), f"{d.rot_error:.1e} rad",
                         str(d.iterations), d.reason, _yes(d.within_limits)])
    if rows:
        blocks.append(Heading(3, "The same goal with the default IK"))
        blocks.append(Table(["torso", "initial elbow", "success", "distance", "angle", "iterations", "reason",
                             "within limits"], rows,
                            "arm.ik(goal, q0) (tol 1e-5 m, 1e-4 rad); \u03bb does not apply, so one row per start."))
        ok = all(r[2] == "yes" for r in rows)
        worst = max(g.default_run(t, e).pos_error for t in ("frozen", "free") for e in g.elbows)
        verdict = "reaches the goal from every start" if ok else "fails from some starts"
        blocks.append(Para(f"Finding: the default IK {verdict}"
                           f", torso frozen or free, within the limits (worst distance {mm(worst)}); the singular "
                           "start that defeats the undamped controller is no obstacle to it.", "finding"))
    return blocks


def _circle_controller_section(res) -> list:
    cc = res.circle_controller
    rows = []
    for r in cc.runs:
        lim = "clamped" if r.limits else "none"
        rows.append([r.label, r.figure, r.solver, _g(r.lam), lim, str(r.budget), _g(r.tolerance),
                     f"{int(r.converged.sum())}/{len(r.converged)}", str(r.steps), mm(r.distances.mean()),
                     mm(r.distances.max()), _names(r.touched_lower), _names(r.touched_upper),
                     _names(r.outside) if not r.limits else "\u2014"])
    budgets = [r for r in cc.runs if r.figure == "6.3.1 (budgets)"]
    lam1 = next((r for r in cc.runs if r.solver == "wdls" and r.lam == 0.1 and r.limits
                 and r.tolerance == E.STRICT_TOLERANCE and r.budget == max(x.budget for x in cc.runs)), None)
    lam2 = next((r for r in cc.runs if r.solver == "wdls" and r.lam == 0.2), None)
    nolim = next((r for r in cc.runs if not r.limits), None)
    seed_e = next((r for r in cc.runs if r.tolerance == E.SEED_TOLERANCE), None)
    dls = [r for r in cc.runs if r.solver == "dls"]
    text = []
    if budgets:
        text.append("more steps per point give a better circle: " + ", ".join(
            f"{r.budget} steps \u2192 mean {mm(r.distances.mean())}, max {mm(r.distances.max())}" for r in budgets))
    if lam1 is not None and lam2 is not None:
        same = np.array_equal(lam1.reached, lam2.reached)
        drawn = "exactly the same circle" if same else "different circles"
        text.append(f"with wdls \u03bb = 0.2 and \u03bb = 0.1 draw {drawn}"
                    f" (mean {mm(lam2.distances.mean())} vs {mm(lam1.distances.mean())})")
    if len(dls) >= 2:
        text.append("with the seed's formula \u03bb matters: " + ", ".join(
            f"\u03bb = {_g(r.lam)} \u2192 mean {mm(r.distances.mean())} in {r.steps} steps" for r in dls))
    if nolim is not None:
        text.append(f"without limits the controller reaches the points (mean {mm(nolim.distances.mean())}) but "
                    f"{len(nolim.outside)} joints leave their limits ({_names(nolim.outside)})")
    if seed_e is not None:
        idle = int(np.sum(seed_e.steps_per_point[1:] == 0))
        text.append(f"with the seed's e = {_g(seed_e.tolerance)} the loop stops as soon as every error component is "
                    f"below {seed_e.tolerance * 100:g} cm (or {_g(seed_e.tolerance)} rad): {idle} of the "
                    f"{len(seed_e.steps_per_point) - 1} points after the first are accepted without a single step, so "
                    f"the hand hardly draws a circle at all (mean {mm(seed_e.distances.mean())}, {seed_e.steps} steps "
                    f"in all)")
    touched = sorted({n for r in cc.runs if r.limits for n in r.touched_lower + r.touched_upper})
    a = E.arm()
    at_start = [n for n, q, lo, up in zip(a.joint_names, cc.q0, a.lower, a.upper)
                if n not in E.TORSO and (abs(q - lo) < 1e-12 or abs(q - up) < 1e-12)]
    return [
        Heading(2, "6.3.1 The circle with the velocity controller (Figures 6.10\u20136.12)", "circle-controller"),
        Para("The controller goes through the circle's points in turn, each from where the previous one stopped, "
             f"with a budget of steps per point; start q = 0 except the elbow at {cc.params['q0']['r_elbow']:g} rad, "
             f"torso frozen, time_step {E.SEED_TIME_STEP:g}, gain {E.SEED_GAIN:g}. The distances are measured at "
             "the end of each point's budget (or when it converged)."),
        Para("16, 100 or 1000 loops per point, \u201cthe more loops we have, the better the shape\u201d; "
             "\u03bb = 0.2 draws a circle \u201cbut not at the right place\u201d (Fig. 6.10), \u03bb = 0.1 "
             "\u201calmost "
             "at the right place\u201d with the minimum attained for the forearm and wrist yaw and the maximum for the "
             "wrist pitch (Fig. 6.11); without limits the elbow is bent and the hand almost, not exactly, at the "
             "right place (Fig. 6.12).", "seed"),
        Table(["run", "seed", "solver", "\u03bb", "limits", "steps/point", "e", "points converged", "steps",
               "mean dist.", "max dist.", "on a lower limit", "on an upper limit", "outside limits"], rows,
              "Every run of the circle: distance of each reached point to its circle point, and the arm joints that "
              "sat on a limit at some step."),
        Figure("circle_controller", "Each run seen from the front: the circle (yellow), the input points (squares), "
                                    "the points reached (dots), the hand's path between them."),
        Para("Finding: " + "; ".join(text) + f". The joints that sat on a limit: {_names(touched)}"
             + (f" ({_names(at_start)} already at the start, q = 0 being its limit)" if at_start else "")
             + " (the seed: the forearm and the wrist yaw at their minimum, the wrist pitch at its maximum).",
             "finding"),
    ]


def _circle_ik_section(res) -> list:
    ci = res.circle_ik
    rows = []
    for r in ci.runs:
        p = r.params
        par = (f"wdls \u03bb={_g(p.get('lambda'))}, maxiter {p.get('maxiter')}, eps {_g(p.get('eps'))}"
               if r.method == "nr_jl" else f"tol {_g(p.get('tol_pos'))} m / {_g(p.get('tol_rot'))} rad")
        q0 = ", ".join(f"{k}={v:g}" for k, v in p.get("q0", {}).items()) or "all 0"
        rows.append([r.label, par, q0, "clamped" if r.limits else "none", r.torso,
                     f"{int(r.solver_success.sum())}/{len(r.ok)}", f"{int(r.ok.sum())}/{len(r.ok)}",
                     mm(r.distances.mean()), mm(r.distances.max()), f"{r.elbow_mean:.2f}",
                     _names(r.at_limits), _names(r.outside)])
    by = {r.label: r for r in ci.runs}
    jl = next(r for r in ci.runs if r.method == "nr_jl" and r.limits and r.torso == "frozen" and "6.3" not in r.label)
    nl = next(r for r in ci.runs if r.method == "nr_jl" and not r.limits)
    first = next((r for r in ci.runs if "6.3" in r.label), None)
    jf = next((r for r in ci.runs if r.method == "nr_jl" and r.torso == "free"), None)
    df = next(r for r in ci.runs if r.method == "default" and r.torso == "frozen")
    dfree = next(r for r in ci.runs if r.method == "default" and r.torso == "free")
    del by
    find = (f"Finding: as the seed found (Fig. 6.13), KDL's NR_JL without limits lands on every input point "
            f"(mean {mm(nl.distances.mean())}) but with {len(nl.outside)} joints outside their limits "
            f"({_names(nl.outside)}); with the limits (clamping) it reaches {int(jl.ok.sum())}/{len(jl.ok)} points "
            f"(mean {mm(jl.distances.mean())}, max {mm(jl.distances.max())}). ")
    if first is not None:
        find += (f"The seed's first attempt (\u03bb 0.2 from q = 0, Fig. 6.3) reaches {int(first.ok.sum())}/"
                 f"{len(first.ok)} (mean {mm(first.distances.mean())}, elbow {first.elbow_mean:.2f} rad on average: "
                 f"{'not folded' if first.elbow_mean < E.BENT_ELBOW else 'folded'}). ")
    find += (f"The default method reaches {int(df.ok.sum())}/{len(df.ok)} points within the limits with the torso "
             f"frozen and {int(dfree.ok.sum())}/{len(dfree.ok)} with it free")
    if jf is not None:
        find += f"; even NR_JL reaches {int(jf.ok.sum())}/{len(jf.ok)} once the torso is free"
    find += (". So this circle is reachable within the limits: here the offset comes from NR_JL's clamping, not "
             "from the model or its reach (the seed suspected its Webots control)." if df.ok.all() or dfree.ok.all()
             else ".")
    return [
        Heading(2, "6.3.2 The circle by inverse position kinematics (Figure 6.13)", "circle-ik"),
        Para("Each circle point is solved on its own from the same start. KDL's NR_JL is run as the seed ran it "
             "(wdls velocity solver, \u03bb 0.1, torso frozen through the joint weights, q0 = 0 except the elbow at "
             "0.3 rad), with and without joint limits, and as its first attempt (\u03bb 0.2 from q = 0); then the "
             "default method with the limits, torso frozen and torso free (the seed's future work), and NR_JL with "
             "the torso free."),
        Para("Without limits the points found are on the input points (Fig. 6.13 b); with the limits "
             "\u201cthe shape is still a circle, but not at the desired position\u201d, blamed on the frozen torso and "
             "the limits of the forearm and wrist.", "seed"),
        Table(["run", "parameters", "q0 [rad]", "limits", "torso", "solver success", "reached (ours)", "mean dist.",
               "max dist.", "mean elbow [rad]", "on a limit", "outside limits"], rows,
              "\u201csolver success\u201d is the solver's own verdict (NR_JL: every error component below 1e-6); "
              "\u201creached\u201d is ours (1 mm, 0.01 rad, within the limits)."),
        Figure("circle_ik", "Like the seed's Figure 6.13, per solver: circle, input points, reached points."),
        Figure("circle_ik_distances", "The distance of every point, per solver."),
        Para(find, "finding"),
    ]


def _sim_ran(res) -> bool:
    x = getattr(res, "simulation", None)
    return x is not None and x.available


_DIRECTIONS = (("backward", "forward"), ("to the robot's right", "to the robot's left"), ("up", "down"))


def _offset_words(v) -> str:
    """A root-frame offset [m] in words: its components of 1 mm or more, largest first."""
    parts = sorted(((abs(float(c)), k) for k, c in enumerate(v)), reverse=True)
    words = [f"{mm(m)} {_DIRECTIONS[k][0 if v[k] > 0 else 1]}" for m, k in parts if m >= 1e-3]
    return ", ".join(words) if words else "less than 1 mm along every axis"


def _vec_mm(v) -> str:
    return "(" + ", ".join(f"{round(1000 * float(c), 1) + 0.0:+.1f}" for c in v) + ")"   # + 0.0: no "-0.0"


def _sim_install_sentence() -> str:
    from ..sim._backend import DEBIAN_GL_PACKAGES as pk

    return (f"`pip install 'icubkin[sim]'` adds MuJoCo, and on Debian `apt-get install {' '.join(pk['egl'])}` "
            f"(EGL) or `{' '.join(pk['osmesa'])}` (OSMesa) lets it render offscreen")


def _sim_section(res) -> list:
    head = [
        Heading(2, "The circle in simulation (MuJoCo in place of Webots)", "sim-circle"),
        Para("\u201cIt might be that there is a bug with the way the model under Webots is controlled\u201d: the "
             "seed's Webots iCub, given KDL's joint values for the circle, drew it at the wrong place.", "seed"),
    ]
    x = getattr(res, "simulation", None)
    if x is None or not x.available:
        why = ("These results have no simulation" if x is None else "MuJoCo is not installed here"
               if x.reason.startswith("MuJoCo is not installed") else f"MuJoCo could not be loaded here ({x.reason})")
        return head + [Para(f"{why}, so this section did not run: {_sim_install_sentence()}.", "note")]
    c = x.circle
    dh, p = x.run("dh"), x.run("printed")
    comp = [r for r in x.runs if r.gravity_compensation]
    axes = {n: v for n, v in x.axis_angles.items() if v[0] > 0.5 or not v[1]}
    also = []
    if x.has("corrected") or x.has("corrected_axes"):
        also.append("to find the cause, the same model " + " and ".join(
            w for k, w in (("corrected", "with its typos fixed,"),
                           ("corrected_axes", "with its typos fixed and the DH model's joint axes")) if x.has(k)))
    if x.has("dh_nocomp"):
        also.append("to see what a control error looks like, the DH model once more without gravity compensation")
    blocks = head + [
        Para(f"We close the seed's loop in MuJoCo. The circle is section 6.3.2's ({c.n} points, radius "
             f"{mm(c.radius)}, centred on the goal, the goal's hand orientation) and so are its joint values: the "
             f"default IK with the torso frozen (the run \u201c{x.trajectory}\u201d, "
             f"{'every point within the limits' if x.within_limits else 'NOT every point within the limits'}, the "
             f"kinematic hand within {mm(x.trajectory_error)} of every point). They go to the position servos of a "
             f"simulated iCub as the seed's went to Webots: per point, the servo targets ramp for {x.move_time:g} s "
             f"and hold for {x.hold_time:g} s; the hand is read at the end of the hold and compared with where "
             "icubkin's kinematic model (the DH tables, what KDL computed) puts it for the same joint values. Gravity "
             "on and compensated (each step the servoed joints' bias forces are applied), servos of natural "
             f"frequency {x.bandwidth:g} rad/s and damping ratio {x.damping_ratio:g}, time step {x.timestep:g} s, "
             f"MuJoCo {x.mujoco_version}. The simulated robots: the DH model itself, and the seed's Webots model "
             "rebuilt from its Appendix B as printed (section 5.3 says it was built from those tables)"
             + ("; and, " + "; and, ".join(also) if also else "") + "."),
        Table(["simulated robot", "gravity", "settle error: hand \u2212 its own kinematics, mean / max",
               "hand \u2212 DH kinematic model, mean / max", "drawn circle: centre offset from the input's, "
               "(x, y, z) mm", f"drawn radius (input {mm(c.radius)})", "plane tilt",
               "from the DH model's simulated circle: centre offset; points mean / max"],
              [[r.label, "compensated" if r.gravity_compensation else "not compensated",
                f"{mm(r.settle_error.mean())} / {mm(r.settle_error.max())}",
                f"{mm(r.vs_dh.mean())} / {mm(r.vs_dh.max())}",
                f"{mm(np.linalg.norm(r.centre - c.center))} {_vec_mm(r.centre - c.center)}", mm(r.radius),
                f"{x.tilt(r.model):.1f}\u00b0",
                "\u2014" if r.model == "dh" else (f"{mm(np.linalg.norm(x.centre_from_dh(r.model)))}; "
                                                  f"{mm(x.from_dh(r.model).mean())} / {mm(x.from_dh(r.model).max())}")]
               for r in x.runs],
              "The hand after each hold, per simulated robot (root frame). \u201cIts own kinematics\u201d: the "
              "simulated robot's forward kinematics at the same joint values (what its servos aim at); the drawn "
              "circle: the mean of the settled points, their mean distance to it, the plane fitted through them."),
        Figure("sim_circle", "Left: the circle from the front and from the robot's right, the input points "
                             "(\u25a1), the DH kinematic model's hand at the joint values (+) and where each simulated "
                             "hand settled. Right: per point, the settled hand's distance to the DH kinematic model's "
                             "hand (top) and to its own robot's kinematics (bottom)."),
    ]
    if x.images:
        blocks.append(Figure("sim_frame", "One MuJoCo frame per robot at the last circle point, after its hold "
                                          f"(camera: {x.camera}): the DH model's hand on the yellow circle, the "
                                          "printed Webots model's off it. "
                                          "The printed model's head is misplaced by Appendix B's neck translation "
                                          "as printed (a typo, docs/appendix_b.md)."))
    elif x.render_reason:
        from ..sim._backend import DEBIAN_GL_PACKAGES as pk

        blocks.append(Para(f"No OpenGL backend rendered offscreen here, so there is no MuJoCo frame: on Debian, "
                           f"`apt-get install {' '.join(pk['egl'])}` (EGL) or `{' '.join(pk['osmesa'])}` (OSMesa), "
                           "or set MUJOCO_GL.", "note"))
    settle = max(float(r.settle_error.max()) for r in comp)
    p_off = x.centre_from_dh("printed")
    p_from = x.from_dh("printed")
    if settle < 1e-3 and max(float(np.linalg.norm(p_off)), float(p_from.max())) > 0.01:
        text = ("Finding: the Webots model, not its control, puts the circle at the wrong place. With gravity "
                f"compensated, the servos leave every simulated hand within {mm(settle)} of its own robot's "
                "kinematics after the hold. So the DH model's hand lands where "
                f"KDL said (within {mm(dh.vs_dh.max())}) and draws the input circle (centre "
                f"{mm(np.linalg.norm(dh.centre - c.center))} off, radius {mm(dh.radius)}). The Webots model as printed "
                f"draws its circle {mm(np.linalg.norm(p_off))} from the DH model's ({_offset_words(p_off)}), radius "
                f"{mm(p.radius)}, its plane tilted {x.tilt('printed'):.1f}\u00b0, every point {mm(p_from.min())} to "
                f"{mm(p_from.max())} off.")
        if x.has("corrected"):
            text += (f" Fixing Appendix B's typos leaves it {mm(np.linalg.norm(x.centre_from_dh('corrected')))} "
                     "away")
        if x.has("corrected_axes"):
            ca = x.from_dh("corrected_axes")
            text += ("; " if x.has("corrected") else " ") + (
                f"taking the joint axes from the DH tables brings every point within {mm(ca.max())} of the DH "
                "model's")
            if axes:
                angles = [f"{v[0]:.1f}\u00b0" + ("" if v[1] else ", the other way") for v in axes.values()]
                text += (": as printed, " + " and ".join(axes) + " turn about the body's axes, "
                         + (f"both {angles[0]}" if len(set(angles)) == 1 and len(angles) == 2 else
                            " and ".join(angles)) + " from the DH axes")
        if x.has("corrected") or x.has("corrected_axes"):
            text += "."
        if x.has("dh_nocomp"):
            nc = x.run("dh_nocomp")
            text += (f" A control error looks different: without gravity compensation the same servos let the DH "
                     f"model's hand sag up to {mm(nc.settle_error.max())} (the circle's centre "
                     f"{_offset_words(nc.centre - dh.centre)}).")
        text += (" Any servo that settles on its targets puts the hand where its own model's kinematics says "
                 "(MuJoCo's stand in for Webots's here). So, if the seed's Webots iCub was the model of its Appendix "
                 "B, no bug in how Webots controlled it is needed to explain the misplaced circle: Webots and KDL "
                 "computed two different arms once the shoulder moves.")
        jl = next((r for r in res.circle_ik.runs if r.method == "nr_jl" and r.limits and r.torso == "frozen"
                   and "6.3" not in r.label), None)
        if jl is not None and not jl.ok.all():
            text += (f" (Section 6.3.2 shows a second cause in the seed's own setting: with the limits, NR_JL reaches "
                     f"{int(jl.ok.sum())}/{len(jl.ok)} points even in the kinematic model.)")
    else:
        text = (f"Finding: the servos leave the simulated hands within {mm(settle)} of their own robots' kinematics "
                f"after the hold (gravity compensated); the Webots model as printed draws its circle "
                f"{mm(np.linalg.norm(p_off))} from the DH model's, points up to {mm(p_from.max())} off. These numbers "
                "do not separate the model from its control (a settle error of 1 mm or more, or a printed model "
                "within 10 mm of the DH one): see the table.")
    blocks.append(Para(text, "finding"))
    return blocks


def _out_of_reach_section(res) -> list:
    o = res.out_of_reach
    rows = [[r.label, f"{r.distance:.3f} m", f"{r.closest:.3f} m", _yes(r.success), r.reason,
             f"{r.seconds:.2f} s"] for r in o.runs]
    dfl = [r for r in o.runs if r.label.startswith("default")]
    ctrls = [r for r in o.runs if r.path is not None]
    jl = next(r for r in o.runs if r.label.startswith("NR_JL"))
    reasons = sorted({r.reason for r in dfl})
    best = min(o.runs, key=lambda r: r.distance)
    smooth = min(ctrls, key=lambda r: r.qdot_peak)
    return [
        Heading(2, "Figure 6.9: a point out of reach", "out-of-reach"),
        Para(f"The target is the goal moved {o.beyond:g} m forward; the hand starts {o.start_distance:.3f} m from it. "
             f"No hand can come closer than {o.bound_frozen:.3f} m with the torso frozen and {o.bound_free:.3f} m with "
             "it free (distance to the sphere the summed link lengths can reach, a bound that no real pose attains). "
             f"Controller: \u03bb 0.1, elbow 0.3 start, e = {E.SEED_TOLERANCE:g}, torso frozen; NR_JL as above."),
        Para("\u201cHe nevertheless approaches the solution\u201d.", "seed"),
        Table(["method", "final distance", "closest on the way", "success", "reason", "time"], rows),
        Figure("out_of_reach", f"The closest default solution ({min(dfl, key=lambda r: r.distance).label}, dark) "
                               f"and where the {smooth.solver} controller "
                               "ended (light; the line is its hand's path), with the target (\u2715)."),
        Para("Finding: the controller approaches, as the seed saw, and never converges: "
             + "; ".join(f"{r.label} {o.start_distance:.3f} m \u2192 {r.distance:.3f} m (peak |q\u0307| "
                         f"{r.qdot_peak:.0f} rad/s)" for r in ctrls)
             + f". NR_JL ends {jl.distance:.3f} m away ({jl.reason}"
             + ("; farther than it started" if jl.distance > o.start_distance else "") + "). The default method ends "
             + ", ".join(f"{r.distance:.3f} m away with the torso {r.label.split('torso ')[-1]}" for r in dfl)
             + f" and says why it failed: \u201c{'; '.join(reasons)}\u201d. Closest: {best.label} "
             f"({best.distance:.3f} m).", "finding"),
    ]


def _future_section(res) -> list:
    o, t, tr = res.orientation, res.torso, res.tree
    names = list(dict.fromkeys(r.orientation for r in o.runs))
    methods = list(dict.fromkeys(r.method for r in o.runs))
    rows = []
    for nm in names:
        row = [nm, o.descriptions[nm]]
        for m in methods:
            r = next(x for x in o.runs if x.orientation == nm and x.method == m)
            row.append(f"{pct(r.fraction_ok)} (mean {mm(r.mean_mm / 1000)})")
        rows.append(row)
    best_or = {m: max((x for x in o.runs if x.method == m), key=lambda x: x.fraction_ok) for m in methods}
    pos_only = [x for x in o.runs if x.orientation == "position only"]
    trows = []
    for rad in t.radii:
        trows.append([f"{rad * 100:g} cm"] + [pct(t.get(rad, m, s).fraction_ok) for m in ("nr_jl", "default")
                                              for s in ("frozen", "free")])
    big = t.radii[-1]
    frozen_big, free_big = t.get(big, "default", "frozen"), t.get(big, "default", "free")
    jl_big, jlf_big = t.get(big, "nr_jl", "frozen"), t.get(big, "nr_jl", "free")
    tree_rows = [[k, tr.descriptions.get(k, ""), pct(v), f"{tr.seconds[k]:.2f} s"] for k, v in tr.success.items()]
    return [
        Heading(2, "The seed's open questions, answered by measurement", "future-work"),
        Heading(3, "Does freeing the torso let the arm reach the circle within the limits?"),
        Para("\u201cWe could try to allow the torso to move and see if the iCub can reach the desired "
             "position even if the joint angles are constrained.\u201d", "seed"),
        Para("The solvers as in section 6.3.2, every point from q0 = 0 except the elbow at 0.3 rad: NR_JL with the "
             "wdls velocity solver (\u03bb 0.1, 100 iterations, eps 1e-6, limits clamped), the torso frozen by zero "
             "joint weights or free (weights 1); the default method with the limits, the torso frozen or free."),
        Table(["radius", "NR_JL torso frozen", "NR_JL torso free", "default torso frozen", "default torso free"], trows,
              f"Circle points reached within the limits ({t.n} points per circle, centred on the goal, goal "
              "orientation)."),
        Figure("torso", "Points reached within the limits against the circle's radius."),
        Para(f"Finding: yes. With the torso free, NR_JL reaches {pct(jlf_big.fraction_ok)} and the default method "
             f"{pct(free_big.fraction_ok)} of the {big * 100:g} cm circle within the limits, against "
             f"{pct(jl_big.fraction_ok)} and {pct(frozen_big.fraction_ok)} with it frozen. The clamping solver is the "
             "first obstacle; the frozen torso the second, on larger circles.", "finding"),
        Heading(3, "Does another hand orientation help?"),
        Para("\u201cAs the algorithm needs an orientation of the end-effector, we could try to see if we can "
             "improve the solution by taking another orientation.\u201d", "seed"),
        Para(f"The circle of section 6.3.2 (radius {o.circle.radius * 100:g} cm, {o.circle.n} points) with five "
             "orientations of the hand targets; the solvers and their parameters as in the torso question above "
             "(position only: NR_JL with task weights 1, 1, 1, 0, 0, 0, the default method with "
             "task_weights=\"position\"; a point then counts as reached on position alone)."),
        Table(["orientation", "what it is"] + methods, rows,
              "Share of the circle's points reached within the limits (mean distance) per orientation of the targets."),
        Figure("orientation", "Points reached within the limits per orientation choice and solver."),
        Para("Finding: the orientation decides everything. " + "; ".join(
            f"{m}: best with \u201c{best_or[m].orientation}\u201d ({pct(best_or[m].fraction_ok)})" for m in methods)
            + ". " + ("Dropping the orientation (position only) lets " + ", ".join(
                f"{x.method} reach {pct(x.fraction_ok)}" for x in pos_only) + ". " if pos_only else "")
            + "Orientations the hand cannot take at that place (the hanging hand's, the Webots identity) make "
            "every solver fail, however good.", "finding"),
        Heading(3, "Inverse kinematics for a tree: both hands at once"),
        Para("\u201cBecause of lack of time, we could not test the inverse position kinematics for a tree, "
             "but it might be interesting to test it and compare it with the inverse kinematics for a chain.\u201d",
             "seed"),
        Para(f"{tr.pairs} random reachable pairs: a configuration of the torso and both arms drawn uniformly within "
             "the limits gives the two hand poses (position and orientation), so each pair is reachable at once by "
             "construction. Success = both hands within the default tolerance (1e-5 m, 1e-4 rad) with one "
             "configuration of the robot."),
        Table(["approach", "what it does", "success", "time"], tree_rows),
        Figure("tree_example", "One pair solved by the tree IK."),
        Para(f"Finding: the tree IK solves {pct(tr.success.get('tree', 0))} of the pairs. Chain IK cannot do it "
             f"alone: freezing the torso at 0 (the seed's way) solves {pct(tr.success['chains, torso frozen at 0'])}, "
             f"solving the right arm first and then the left around its torso "
             f"{pct(tr.success['right chain, then left chain'])}, and two independent chains each reach their hand "
             f"but disagree on the shared torso by {tr.torso_mismatch:.2f} rad (median), so they are not one robot "
             f"configuration ({pct(tr.success['independent chains'])}).", "finding"),
    ]


def _timing_section(res, figure_seconds=None) -> list:
    rows = [[k, f"{v:.1f} s"] for k, v in res.timings.items()]
    if figure_seconds is not None:
        rows.append(["figures", f"{figure_seconds:.1f} s"])
    m = res.meta
    return [
        Heading(2, "Run time and environment", "timings"),
        Table(["stage", "wall time"], rows),
        Para(", ".join(f"{k} {v}" for k, v in m.items()) + ". Numba kernels compile on the first run "
             "(cached afterwards), which adds to the first run's time."),
    ]


def build_document(res, figure_seconds=None) -> list:
    """Every block of the report, in order (figures without their PNG bytes)."""
    return ([Heading(1, "A kinematic model for the iCub (2009): chapter 6 reproduced")]
            + _setup_section(res) + _fk_section(res) + _drawing_section(res) + _reach_section(res)
            + _circle_controller_section(res) + _circle_ik_section(res) + _sim_section(res) + _out_of_reach_section(res)
            + _future_section(res) + _timing_section(res, figure_seconds))
