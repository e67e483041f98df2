"""Forward kinematics and Jacobians of the iCub's right arm, one pose and a batch.

Run: python examples/01_forward_kinematics.py
"""

import numpy as np

import icubkin

robot = icubkin.icub()  # today's iCub root frame: x backward, y right, z up; metres, radians
arm = robot.chain("r_hand")  # torso + right arm, 10 joints

q = arm.q_from_dict({"r_shoulder_pitch": -0.5, "r_shoulder_roll": 0.4, "r_elbow": 1.2})
T = arm.fk(q)
J = arm.jacobian(q)
print("r_hand position in the root frame [m]:", np.round(T[:3, 3], 4))
print("Jacobian shape (rows vx vy vz wx wy wz):", J.shape)
print("smallest singular value of the arm's 7 columns:", np.linalg.svd(J[:, 3:], compute_uv=False)[-1])

Q = arm.sample_q(100_000, seed=0)
poses = arm.fk(Q)  # (100000, 4, 4), computed in parallel
reach = np.linalg.norm(poses[:, :3, 3], axis=1)
print(f"100,000 random poses: the hand is {reach.min():.3f} to {reach.max():.3f} m from the root")
