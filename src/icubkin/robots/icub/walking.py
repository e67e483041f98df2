"""The iCub's walking: its pattern parameters, the tracking IK, the stabilizer and the servos, each value once.

The pattern's sources are robotology/walking-controllers (commit 7e76f511251a1e0ffc4a8f56aab7089dcccdb284,
July 2025), the DCM walking controller that walks the real iCub: the real iCub v2.5's planner file
``src/WalkingModule/app/robots/iCubGenova04/dcm_walking/joypad_control/plannerParams.ini`` and its
top file ``.../iCubGenova04/dcm_walking_with_joypad.ini``; the Gazebo model's files
(``.../iCubGazeboV2_5/...``) differ where noted. docs/walking.md tabulates them. Where this walk
departs from them it says so and why:

- ``step_length`` 0.1 m (the issue's): walking-controllers has no nominal length (its unicycle
  planner picks each step from the commanded velocity) but bounds it to :data:`STEP_LENGTH_RANGE`;
- ``step_duration`` 0.9 s (``nominalDuration``; the planner may stretch it within
  :data:`STEP_DURATION_RANGE`); ``double_support`` 0.3 s (``switchOverSwingRatio`` 0.7 gives 0.37 s
  of a 0.9 s step; 0.3 s is the top of the issue's 0.2-0.3 s, giving 0.6 s of swing);
- ``width`` 0.16 m (``nominalWidth``); 0.18 m when turning (:data:`TURN_WIDTH`): at 0.16 the
  reference's thighs reach the 5 mm capsule distance as the hips turn, and the IK then swings a knee
  at 4 rad/s to keep both soles on their footprints;
- ``step_height`` 0.02 m (``stepHeight``; Gazebo 0.025); ``apex_time`` 0.5, not ``footApexTime``
  0.8: it lands the foot at a third of the descent speed;
- ``zmp_offset`` (0.0265, -0.005) m: the centre of the sole's contact box (36 mm from every edge)
  instead of ``leftZMPDelta`` / ``rightZMPDelta`` (0.03, 0.005), 26 mm from the inner edge;
- ``initial_double_support`` and ``final_double_support`` 0.8 s (``lastStepSwitchTime``);
- ``max_heading_per_step`` 20 deg (``maxAngleVariation``; Gazebo 10 deg);
- the CoM height is the standing pose's (0.546 m above the sole boxes' bottom) against
  walking-controllers' ``com_height`` 0.53.

The IK, stabilizer and stream values were tuned on the official model in MuJoCo (docs/walking.md
has the sensitivity of each). :data:`WALK_LEG_KV`: the leg servos' damping while walking, 100 N m
s/rad rather than the standing 200 (measured in docs/walking.md: at 200 the ZMP spent 355 ms within
10 mm of the soles' edges, against 10 ms; a swinging knee's speed error times 200 saturated its
37 N m and the feet slapped down).
"""

from __future__ import annotations

import math
from dataclasses import replace

from ...control.ankle_damping import AnkleDampingSettings
from ...control.streaming import StreamSettings
from ...model.humanoid import Humanoid
from ...walking.adjusting import StepAdjustSettings
from ...walking.params import WalkParams
from ...walking.settings import StabilizerSettings, TrackingSettings, WalkingSettings
from ...walking.step_adjust import StepBounds, StepWeights
from .humanoid import joint_group

__all__ = [
    "ICUB_WALK_PARAMS",
    "ICUB_WALKING",
    "STEP_DURATION_RANGE",
    "STEP_LENGTH_RANGE",
    "TURN_WIDTH",
    "WALK_LEG_KV",
    "walking_settings",
    "walking_actuation",
]

#: [s] minStepDuration / maxStepDuration of iCubGenova04's plannerParams.ini (the Gazebo model: 0.8 / 1.0)
STEP_DURATION_RANGE = (0.8, 0.95)
#: [m] minStepLength / maxStepLength of iCubGenova04's plannerParams.ini (the Gazebo model: 0.05 / 0.20)
STEP_LENGTH_RANGE = (0.05, 0.21)
#: [m] the stance width of a turning walk (see the module docstring)
TURN_WIDTH = 0.18
#: [N m s/rad] the leg servos' damping while walking
WALK_LEG_KV = 100.0

ICUB_WALK_PARAMS = WalkParams(
    step_length=0.1,
    step_duration=0.9,
    double_support=0.3,
    width=0.16,
    step_height=0.02,
    apex_time=0.5,
    zmp_offset=(0.0265, -0.005),
    initial_double_support=0.8,
    final_double_support=0.8,
    max_heading_per_step=math.radians(20.0),
)

ICUB_WALKING = WalkingSettings(
    params=ICUB_WALK_PARAMS,
    tracking=TrackingSettings(
        rate=100.0,
        com_cost=100.0,
        com_gain=0.3,
        chest_cost=1.0,
        pelvis_cost=10.0,
        posture_cost=0.01,
        limit_gain=0.2,
        collision_gain=0.85,
    ),
    # the DCM stabilizer on; the ZMP-CoM controller and the force difference control off (no better
    # here; at 3e-4 the force control lifted a foot in the 0.3 s double supports)
    stabilizer=StabilizerSettings(
        dcm_gain=1.0,
        dcm_filter=0.3,
        zmp_gain=0.0,
        com_fb_gain=0.0,
        feedback_clip=0.03,
        force_gain=0.0,
        force_leak=1.0,
        force_clip=0.005,
    ),
    stream=StreamSettings(feedforward=True, ff_filter=0.1, velocity_servo=True, hermite=True),
    ankle=AnkleDampingSettings(damping=100.0, return_time=0.05, clip=0.05),
    adjust=StepAdjustSettings(
        bounds=StepBounds(length=(-0.10, 0.21), width=(0.16, 0.40), duration=(0.35, 0.70)),
        weights=StepWeights(position=1.0, timing=0.01, offset=100.0),
        ankle_room=0.015,
        trigger=0.02,
        retime_trigger=0.03,
        freeze=0.1,
        replan_margin=0.0,
    ),
)


def walking_settings(turning: bool = False) -> WalkingSettings:
    """The iCub's walking settings; ``turning``: the wider stance of a turning walk."""
    if not turning:
        return ICUB_WALKING
    return replace(ICUB_WALKING, params=replace(ICUB_WALK_PARAMS, width=TURN_WIDTH))


def walking_actuation(robot: Humanoid):
    """The servos a walk runs with: the description's, the legs damped :data:`WALK_LEG_KV`."""
    legs = {n: WALK_LEG_KV for n in robot.actuated if joint_group(n) == "leg"}
    return robot.actuation.replace_gains(kv=legs)
