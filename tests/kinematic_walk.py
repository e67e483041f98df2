"""The iCub's walking controller on the kinematic plant (no MuJoCo), shared by the tests that step it.

The DCM stabilizer and the ankles' damping are off: both close their loops through the robot's
dynamics, which the kinematic plant (the reference itself) does not have (tests/test_walking_controller.py).
"""

from __future__ import annotations

from dataclasses import replace


def icub_on_kinematic_plant():
    """``(robot, plant, controller)``: the official iCub standing at the walking width, reset."""
    from icubkin.robots.icub.humanoid import icub_humanoid
    from icubkin.robots.icub.walking import ICUB_WALKING
    from icubkin.sim import KinematicPlant
    from icubkin.walking import WalkingController

    robot = icub_humanoid()
    settings = replace(ICUB_WALKING, stabilizer=replace(ICUB_WALKING.stabilizer, dcm_gain=0.0), ankle=None)
    plant = KinematicPlant(robot)
    ctrl = WalkingController(robot, settings, plant.period)
    q0 = ctrl.initial_posture()
    plant.reset(q0)
    ctrl.reset(plant.measure(), q0)
    return robot, plant, ctrl
