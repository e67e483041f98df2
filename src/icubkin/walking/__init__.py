"""Walking for any humanoid: footsteps, the LIPM/DCM pattern, a planner that replans, stabilizers, and
the walking controller (measurement in, command out).

::

    import icubkin
    from icubkin import walking
    from icubkin.robots.profiles import robot_profile
    profile = robot_profile("icub")                     # the description and its walking settings
    robot, params = profile.humanoid(), profile.walking(False).params
    q = robot.standing_q
    T_l, T_r = robot.tree.fk(q, robot.left.sole), robot.tree.fk(q, robot.right.sole)
    steps = walking.straight(10, 0.1, left=T_l, right=T_r, params=params)   # 10 steps, feet together at the end
    plan = walking.plan_walk(steps, params, robot.tree.com(q), soles=walking.soles_of(robot))
    plan.com[i], plan.left[i], plan.right[i], plan.contact[i], plan.support(i)   # at t = plan.t[i]

The pattern is pure numpy/scipy (no MuJoCo); the controller reads only a
:class:`~icubkin.control.Measurement`. World frame of the floating-base tree: z up, the floor under
the soles' contact boxes; poses are the sole frames'. Units SI. docs/walking.md describes the method.
"""

from ..wholebody.humanoid import soles_of
from .adjusting import Adjustment, FootstepAdjuster, StepAdjustSettings
from .controller import ESTIMATORS, TickRecord, WalkingController
from .footsteps import Footstep, FootstepPlan, SwingResume, in_place, planar_pose, straight, turn, yaw_of
from .lipm import com_of_dcm, dcm_of_zmp, lipm_closed_form, lipm_of_zmp, preview_control
from .params import WalkingError, WalkParams
from .pattern import StartState, plan_from_state, plan_walk
from .plan import PHASES, Method, WalkPlan, contact_polygon
from .planner import DcmPlanner
from .plot import plot_plan
from .settings import StabilizerSettings, TrackingSettings, WalkingSettings
from .stabilizer import DcmStabilizer, ZmpComStabilizer
from .step_adjust import StepAdjuster, StepAdjustment, StepBounds, StepWeights, nominal_offset
from .swing import lift_profile, minimum_jerk, swing_poses

__all__ = [
    "WalkingController",
    "WalkingSettings",
    "TrackingSettings",
    "StabilizerSettings",
    "TickRecord",
    "ESTIMATORS",
    "DcmStabilizer",
    "ZmpComStabilizer",
    "WalkParams",
    "WalkingError",
    "Footstep",
    "FootstepPlan",
    "straight",
    "turn",
    "in_place",
    "planar_pose",
    "yaw_of",
    "WalkPlan",
    "plan_walk",
    "plan_from_state",
    "StartState",
    "DcmPlanner",
    "Method",
    "PHASES",
    "soles_of",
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
    "StepAdjuster",
    "StepAdjustment",
    "StepBounds",
    "StepWeights",
    "nominal_offset",
    "FootstepAdjuster",
    "StepAdjustSettings",
    "Adjustment",
    "SwingResume",
]
