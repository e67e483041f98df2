"""Walking pattern generation for the iCub: footstep plans, the LIPM/DCM CoM, ZMP and swing feet.

::

    import icubkin
    from icubkin import walking
    from icubkin.robots.icub.poses import standing_q
    robot = icubkin.icub_urdf("iCubGazeboV2_5", floating_base=True)
    q = standing_q(robot)
    T_l, T_r = robot.fk(q, "l_sole"), robot.fk(q, "r_sole")
    steps = walking.straight(10, 0.1, left=T_l, right=T_r)   # 10 steps, 0.9 m, feet together at the end
    plan = walking.plan_walk(steps, walking.WalkParams(), robot.com(q))
    plan.com[i], plan.left[i], plan.right[i], plan.contact[i], plan.support(i)   # at t = i * plan.dt

Pure numpy/scipy (no MuJoCo). World frame of the floating-base tree: z up, the floor under the
initial soles; poses are the ``l_sole``/``r_sole`` frames'; the ZMP is planned against the soles'
contact boxes (:data:`ICUB_SOLES`). Units SI. docs/walking.md describes the method and where each
parameter comes from (robotology/walking-controllers).
"""

from .footsteps import Footstep, FootstepPlan, in_place, planar_pose, straight, turn, yaw_of
from .lipm import com_of_dcm, dcm_of_zmp, lipm_closed_form, lipm_of_zmp, preview_control
from .params import MAX_HEADING_PER_STEP, STEP_DURATION_RANGE, STEP_LENGTH_RANGE, WalkingError, WalkParams
from .plan import ICUB_SOLES, PHASES, Method, WalkPlan, contact_polygon, plan_walk, sole_boxes
from .plot import plot_plan
from .swing import lift_profile, minimum_jerk, swing_poses

__all__ = [
    "WalkParams",
    "WalkingError",
    "STEP_DURATION_RANGE",
    "STEP_LENGTH_RANGE",
    "MAX_HEADING_PER_STEP",
    "Footstep",
    "FootstepPlan",
    "straight",
    "turn",
    "in_place",
    "planar_pose",
    "yaw_of",
    "WalkPlan",
    "plan_walk",
    "Method",
    "PHASES",
    "ICUB_SOLES",
    "sole_boxes",
    "contact_polygon",
    "lipm_closed_form",
    "dcm_of_zmp",
    "com_of_dcm",
    "lipm_of_zmp",
    "preview_control",
    "swing_poses",
    "lift_profile",
    "minimum_jerk",
    "plot_plan",
]
