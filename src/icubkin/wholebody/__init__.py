"""Whole-body differential inverse kinematics with constraints, and balance quantities (issue 12, 3-4).

::

    import icubkin
    from icubkin import wholebody as wb
    robot = icubkin.icub_urdf("iCubGazeboV2_5", floating_base=True)
    solver = wb.WholeBody(robot)                        # limits + iKin's arm constraints
    tasks = [wb.FrameTask("l_sole", T_l), wb.FrameTask("r_sole", T_r),
             wb.ComTask(com_target), wb.PostureTask(q_ref, cost=1e-3)]
    v = solver.step(q, tasks, dt=0.01)                  # one QP in the velocities
    q = solver.integrate(q, v, 0.01)
    result = solver.solve(q, tasks)                     # iterate to convergence

Frames: the world frame (the floating-base tree's base frame), ground plane z = 0. Units SI. See
docs/wholebody.md.
"""

from .base import integrate
from .capsules import ICUB_COLLISION_PAIRS, Capsule, CollisionAvoidance, fit_capsule, fit_capsules
from .constraints import ComInSupport, Constraint, JointLimits, LinearConstraint
from .ikin import ikin_arm_constraints, ikin_constraint, ikin_constraints_for
from .limits import ICUB_VELOCITY_LIMITS, velocity_limits
from .solver import INFEASIBLE, StepInfo, WholeBody, WholeBodyResult
from .state import State
from .support import (
    Sole,
    center_of_pressure,
    convex_hull,
    soles_from_geometry,
    stability_margin,
    support_polygon,
    zmp_cart_table,
    zmp_of_trajectory,
)
from .tasks import ComTask, FrameTask, JointTask, PostureTask, Task

__all__ = [
    "WholeBody",
    "WholeBodyResult",
    "StepInfo",
    "INFEASIBLE",
    "State",
    "integrate",
    "Task",
    "FrameTask",
    "ComTask",
    "PostureTask",
    "JointTask",
    "Constraint",
    "JointLimits",
    "LinearConstraint",
    "ComInSupport",
    "Capsule",
    "CollisionAvoidance",
    "fit_capsule",
    "fit_capsules",
    "ICUB_COLLISION_PAIRS",
    "ikin_arm_constraints",
    "ikin_constraint",
    "ikin_constraints_for",
    "ICUB_VELOCITY_LIMITS",
    "velocity_limits",
    "Sole",
    "soles_from_geometry",
    "convex_hull",
    "support_polygon",
    "stability_margin",
    "zmp_cart_table",
    "zmp_of_trajectory",
    "center_of_pressure",
]
