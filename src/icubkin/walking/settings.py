"""The walking controller's settings, composed: the pattern, the tracking IK, the stabilizer, the stream.

Each part is its own type with no robot's defaults; a robot's values live with the robot
(``robots/icub/walking.py``, ``robots/talos/walking.py``), each written there once:

- :class:`~.params.WalkParams`: the pattern (footsteps, timing, swing, ZMP);
- :class:`TrackingSettings`: the whole-body IK that tracks the plan every tick;
- :class:`StabilizerSettings`: the feedback from the measured state (:mod:`.stabilizer`, and the
  foot force difference control);
- :class:`~icubkin.control.StreamSettings`: the references between ticks.

SI units; weights are the QP's (unitless, relative), gains the fraction of an error corrected per tick.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..control.ankle_damping import AnkleDampingSettings
from ..control.streaming import StreamSettings
from ..options import positive
from .adjusting import StepAdjustSettings
from .params import WalkParams

__all__ = ["TrackingSettings", "StabilizerSettings", "WalkingSettings"]


@dataclass(frozen=True)
class TrackingSettings:
    """The IK that tracks the plan (one QP per tick at ``rate`` [Hz]).

    Soft tasks: the CoM (weight ``com_cost``, gain ``com_gain``: the fraction of the error corrected
    per tick), with the planned CoM velocity as a feed-forward (``velocity_feedforward``: a CoM on the
    plan stays on it); the chest's and the pelvis's orientation upright and facing the feet's mean
    heading (``chest_cost``, ``pelvis_cost``); a posture towards the starting pose (``posture_cost``).
    Hard: both soles at the plan's poses, the joint limits (approach gain ``limit_gain``), the robot's
    joint rows and self-collision capsules (``collision_gain``).
    """

    rate: float
    com_cost: float
    com_gain: float
    chest_cost: float
    pelvis_cost: float
    posture_cost: float
    limit_gain: float
    collision_gain: float
    velocity_feedforward: bool = True

    def __post_init__(self):
        positive(self.rate, "TrackingSettings.rate")
        positive(self.com_gain, "TrackingSettings.com_gain")


@dataclass(frozen=True)
class StabilizerSettings:
    """The feedback on the measured state (:meth:`without_feedback` switches all of it off).

    ``dcm_gain`` ``k`` and ``dcm_filter`` of :class:`~.stabilizer.DcmStabilizer`; ``zmp_gain`` and
    ``com_fb_gain`` [1/s] of :class:`~.stabilizer.ZmpComStabilizer`; ``feedback_clip`` [m] bounds
    both shifts. ``force_gain`` [m/(N s)], ``force_leak`` [s], ``force_clip`` [m]: the foot force
    difference control in double support (:class:`icubkin.control.FootForceDifference`).
    """

    dcm_gain: float
    dcm_filter: float
    zmp_gain: float
    com_fb_gain: float
    feedback_clip: float
    force_gain: float
    force_leak: float
    force_clip: float

    def without_feedback(self) -> StabilizerSettings:
        return replace(self, dcm_gain=0.0, zmp_gain=0.0, com_fb_gain=0.0, force_gain=0.0)


@dataclass(frozen=True)
class WalkingSettings:
    """Everything the walking controller needs besides the robot (see the module docstring).

    ``start_at_width``: before walking, the robot widens (or narrows) its stance to
    :attr:`WalkParams.width`, the CoM over the soles' middle, so the first step starts as every
    later one does. ``estimator``: how the controller knows the base: ``"odometry"``
    (:class:`~icubkin.estimation.LegOdometry`, from the measurement alone) or ``"truth"``
    (privileged: the simulator's, for comparison only). ``ankle``: the feet's damping control on the
    measured centres of pressure (:class:`~icubkin.control.AnkleDamping`; None: off). ``adjust``: step
    adjustment from the measured DCM (:class:`~.adjusting.FootstepAdjuster`; None: the footsteps as planned).
    """

    params: WalkParams
    tracking: TrackingSettings
    stabilizer: StabilizerSettings
    stream: StreamSettings
    start_at_width: bool = True
    estimator: str = "odometry"
    ankle: AnkleDampingSettings | None = None
    adjust: StepAdjustSettings | None = None

    def without_feedback(self) -> WalkingSettings:
        """These settings with the stabilizer, the ankles' damping and step adjustment off (the load feed-forward
        stays: it is the servos' gravity compensation, no feedback on the CoM)."""
        return replace(self, stabilizer=self.stabilizer.without_feedback(), ankle=None, adjust=None)
