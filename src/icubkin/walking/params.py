"""The walking parameters, each default from the iCub's own walking configuration.

The source is robotology/walking-controllers (commit 7e76f511251a1e0ffc4a8f56aab7089dcccdb284,
July 2025), the DCM walking controller that walks the real iCub: the real iCub v2.5's planner file
``src/WalkingModule/app/robots/iCubGenova04/dcm_walking/joypad_control/plannerParams.ini`` and its
top file ``.../iCubGenova04/dcm_walking_with_joypad.ini``; the Gazebo model's files
(``.../iCubGazeboV2_5/...``) differ where noted. docs/walking.md tabulates them.

Units SI (metres, seconds, radians); angles given in degrees in the ini files are converted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..errors import IcubkinError
from ..options import non_negative, positive

__all__ = ["WalkParams", "WalkingError", "STEP_DURATION_RANGE", "STEP_LENGTH_RANGE", "MAX_HEADING_PER_STEP"]

#: [s] minStepDuration / maxStepDuration of iCubGenova04's plannerParams.ini (the Gazebo model: 0.8 / 1.0)
STEP_DURATION_RANGE = (0.8, 0.95)
#: [m] minStepLength / maxStepLength of iCubGenova04's plannerParams.ini (the Gazebo model: 0.05 / 0.20)
STEP_LENGTH_RANGE = (0.05, 0.21)
#: [rad] maxAngleVariation of iCubGenova04's plannerParams.ini, 20 deg (the Gazebo model: 10 deg)
MAX_HEADING_PER_STEP = math.radians(20.0)


class WalkingError(IcubkinError, ValueError):
    """A walking parameter, footstep plan or initial state that cannot make a valid walk; the
    message names the value and the bound it breaks."""


@dataclass(frozen=True)
class WalkParams:
    """The pattern generator's parameters (SI units); every one is checked on construction.

    Footsteps and timing:

    - ``step_length`` [m]: the forward distance between consecutive footprints (left to right), so a
      foot moves twice that in a step of steady walking. walking-controllers has no nominal step
      length (its unicycle planner picks each step from the commanded velocity) but bounds it to
      :data:`STEP_LENGTH_RANGE` (``minStepLength`` 0.05, ``maxStepLength`` 0.21); 0.1 m is the issue's.
    - ``step_duration`` [s]: one step, double support plus swing (``nominalDuration`` 0.9; the
      planner may stretch it within ``minStepDuration``/``maxStepDuration``, :data:`STEP_DURATION_RANGE`).
    - ``double_support`` [s]: the double-support part of a step. walking-controllers sets it as
      ``switchOverSwingRatio`` 0.7 (switch time over swing time), i.e. 0.7 / 1.7 * 0.9 = 0.37 s of a
      0.9 s step; the default 0.3 s is the top of the issue's 0.2-0.3 s, giving 0.6 s of swing.
    - ``width`` [m]: the lateral distance between the sole frames' origins (``nominalWidth`` 0.16).
    - ``initial_double_support`` [s]: from the start, at rest, to the first lift-off; the CoM shifts
      over the first stance foot. ``final_double_support`` [s]: from the last touch-down to rest.
      Both default to ``lastStepSwitchTime`` 0.8, walking-controllers' terminal half switch.

    Swing foot:

    - ``step_height`` [m]: the swing sole's apex above its footprints (``stepHeight`` 0.02; Gazebo 0.025).
    - ``apex_time``: the fraction of the swing at which the sole is highest (``footApexTime`` 0.8).
      The sole rises, then lands, along minimum-jerk profiles: zero velocity and acceleration at
      lift-off, apex and touch-down (``stepLandingVelocity`` 0.0); it stays flat (no roll, pitch).

    ZMP and CoM:

    - ``zmp_offset`` [m]: the stance foot's ZMP (the DCM planner's virtual repellent point) as
      (forward, inward) from the sole frame's origin: ``leftZMPDelta`` (0.03 -0.005) and
      ``rightZMPDelta`` (0.03 0.005) (the y of each foot points left: -0.005 on the left foot and
      +0.005 on the right foot are both 5 mm inward).
    - ``zmp_margin`` [m]: the least distance the planned ZMP keeps inside the support polygon (the
      soles' contact boxes); :func:`~icubkin.walking.plan_walk` raises when the plan cannot keep it.
      Not a walking-controllers value: the issue's goal is 10 mm for the *measured* ZMP, so the plan
      keeps twice that.
    - ``final_offset``: where the CoM comes to rest, as the fraction of the way from the last stance
      foot's ZMP to the other foot's (0.5: centred). walking-controllers' ``lastStepDCMOffset`` is
      0.25 (it keeps leaning on the last stance foot); centred suits standing after the walk.
    - ``com_height`` [m]: the LIPM's CoM height above the floor; ``None`` (default): the initial
      CoM's height (the standing pose's, 0.546 m above the sole boxes' bottom for the official
      model), against walking-controllers' ``com_height`` 0.53 (``dcm_walking_with_joypad.ini``).
    - ``gravity`` [m/s^2].
    """

    step_length: float = 0.1
    step_duration: float = 0.9
    double_support: float = 0.3
    width: float = 0.16
    step_height: float = 0.02
    apex_time: float = 0.8
    zmp_offset: tuple[float, float] = (0.03, 0.005)
    zmp_margin: float = 0.02
    initial_double_support: float = 0.8
    final_double_support: float = 0.8
    final_offset: float = 0.5
    com_height: float | None = None
    gravity: float = 9.81

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("zmp_offset", "com_height", "step_length"):
                continue
            non_negative(v, f"WalkParams.{f.name}")
        non_negative(abs(self.step_length), "WalkParams.step_length")  # finite; negative walks backwards
        for name in (
            "step_duration",
            "double_support",
            "width",
            "initial_double_support",
            "final_double_support",
            "gravity",
        ):
            positive(getattr(self, name), f"WalkParams.{name}")
        if self.com_height is not None:
            positive(self.com_height, "WalkParams.com_height")
        if len(self.zmp_offset) != 2:
            raise WalkingError(f"WalkParams.zmp_offset must be (forward, inward) [m], got {self.zmp_offset!r}")
        for v in self.zmp_offset:
            if not math.isfinite(float(v)):
                raise WalkingError(f"WalkParams.zmp_offset must be finite, got {self.zmp_offset!r}")
        if not self.double_support < self.step_duration:
            raise WalkingError(
                f"WalkParams.double_support ({self.double_support} s) must be shorter than step_duration "
                f"({self.step_duration} s): the rest of the step is the swing"
            )
        if not 0.0 < self.apex_time < 1.0:
            raise WalkingError(f"WalkParams.apex_time is a fraction of the swing in (0, 1), got {self.apex_time}")
        if not 0.0 <= self.final_offset <= 1.0:
            raise WalkingError(f"WalkParams.final_offset is a fraction in [0, 1], got {self.final_offset}")

    @property
    def swing_duration(self) -> float:
        """[s] the single-support (swing) part of a step."""
        return self.step_duration - self.double_support

    def omega(self, height: float) -> float:
        """[1/s] the LIPM's natural frequency ``sqrt(g / h)`` for a CoM ``height`` [m] above the floor."""
        return math.sqrt(self.gravity / positive(height, "the CoM height above the floor"))
