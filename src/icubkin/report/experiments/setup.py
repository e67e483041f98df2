"""How the report was run: the choices the seed leaves open, stated once, and the run sizes.

A section without an experiment of its own: it reads the goal, the circle and
the point out of reach from the experiments that use them. Root frame (x
backward, y to the robot's right, z up), metres and radians.
"""

from __future__ import annotations

from ..common import (
    POINT_POS_TOL,
    POINT_ROT_TOL,
    SEED_GAIN,
    SEED_TIME_STEP,
    SEED_TOLERANCE,
    STRICT_TOLERANCE,
    Experiment,
    Results,
    arm,
)
from ..document import Block, Bullets, Heading, Para

__all__ = ["EXPERIMENT"]


def _sim_ran(res: Results) -> bool:
    x = getattr(res, "simulation", None)
    return x is not None and x.available


def section(res: Results) -> list[Block]:
    s = res.settings
    g = res.grid
    c = res.circle_controller.circle
    goal = g.goal[:3, 3]
    o = res.out_of_reach
    a = arm()
    stand_in = (
        "MuJoCo stands in for it in one section (\u201cThe circle in simulation\u201d: the circle's joint "
        "values sent to a simulated iCub, the DH model and the seed's Webots model rebuilt from its Appendix B)"
        if _sim_ran(res)
        else "MuJoCo would stand in for it in one section, but it did not run here"
    )
    blocks: list[Block] = [
        Heading(2, "How this was run", "setup"),
        Para(
            "This page reruns the experiments of chapter 6 of the 2009 EPFL report \u201cA kinematic model for the "
            "iCub\u201d (the seed) on icubkin's model of the iCub (the seed's DH tables of October 2008), and answers "
            "the questions of its \u201cFuture work\u201d by measurement. The seed ran its experiments in Webots, "
            f"which we do not have: {stand_in}. Elsewhere we compare what can be compared: the kinematics, and the "
            "seed's descriptions of what the robot did, read as measurable statements (each stated beside its "
            "verdict)."
        ),
        Para(
            f"Mode: **{'quick (small runs, for tests)' if s.quick else 'full'}**. Every number below comes from "
            "this run, except the seed's printed matrices and words, which are labelled as the seed's."
        ),
        Heading(3, "The choices the seed leaves open"),
        Bullets(
            [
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
                f"Controller (section 6.3, eqs. 6.1-6.3): time_step {SEED_TIME_STEP:g}, gain {SEED_GAIN:g}, "
                f"\u0394t 1, joint limits clamped after every step, step budget {s.max_steps} per goal (the seed's "
                "loop had none). Its stopping test e is on the largest pose error component (metres and radians), so "
                f"e = {SEED_TOLERANCE:g} accepts a hand up to {SEED_TOLERANCE * 100:g} cm off on each axis; we also "
                f"run a strict e = {STRICT_TOLERANCE:g}.",
                "Velocity solvers: \u201cwdls\u201d is KDL 1.5's ChainIkSolverVel_wdls reproduced exactly (what the "
                "seed's controller and NR_JL used); \u201cdls\u201d is the seed's own description of it (section 4.1.1), "
                "every singular value damped, s/(s\u00b2+\u03bb\u00b2). The \u201cdefault\u201d IK is icubkin's "
                "(box-constrained Levenberg-Marquardt with restarts, limits respected).",
                f"A circle point counts as reached when the hand is within {POINT_POS_TOL * 1000:g} mm and "
                f"{POINT_ROT_TOL:g} rad of it with every joint inside its limits.",
                f"Run sizes: {s.max_steps} controller steps per goal, circles of {s.circle_points} points, step budgets "
                f"{', '.join(map(str, s.circle_budgets))} per circle point, circle radii "
                f"{', '.join(f'{r * 100:g}' for r in s.torso_radii)} cm for the torso question, {s.tree_pairs} random "
                f"pairs for the tree IK, random seed {s.seed}; in MuJoCo, a {s.sim_move_time:g} s ramp of the servo "
                f"targets and a {s.sim_hold_time:g} s hold per circle point.",
            ]
        ),
    ]
    return blocks


EXPERIMENT = Experiment("setup", section, anchor="setup")
