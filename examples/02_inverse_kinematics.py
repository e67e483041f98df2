"""Inverse kinematics: one target, a batch, a partial goal, both hands at once, and an honest failure.

Run: python examples/02_inverse_kinematics.py
"""

import numpy as np

import icubkin

robot = icubkin.icub()
arm = robot.chain("r_hand")
frozen_torso = {"torso_pitch": 0.0, "torso_roll": 0.0, "torso_yaw": 0.0}

target = arm.fk(arm.sample_q(seed=1))
sol = arm.ik(target)
print("one target:", sol)

targets = arm.fk(arm.sample_q(1000, seed=2))
batch = arm.ik(targets)
within = np.all((batch.q >= arm.lower) & (batch.q <= arm.upper))
print(f"1000 targets in one call: {batch.success.mean():.1%} solved; every q within the joint limits: {within}")

sol = arm.ik(target, task_weights="position", joint_weights=frozen_torso)
print("position only, torso frozen:", sol.success, "torso q:", sol.q[:3])

q = robot.sample_q(seed=3)
both = robot.ik({"r_hand": robot.fk(q, "r_hand"), "l_hand": robot.fk(q, "l_hand")})
print("both hands with one torso:", both)

far = target.copy()
far[:3, 3] += [-1.0, 0.0, 0.0]  # 1 m in front of the hand
miss = arm.ik(far, task_weights="position")
print(f"out of reach: success={miss.success}, reason={miss.reason!r}, {miss.pos_error:.3f} m short")
