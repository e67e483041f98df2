"""The iCub's tables from the seed report (Jesse, EPFL 2009), as printed: data only.

Units as printed: millimetres and degrees (converted to SI by the builder).
This module imports nothing from icubkin or numpy so that the KDL oracle,
which runs under Debian's Python, can load it by path.

Appendix A (the iCub wiki's DH tables of 8 October 2008): each row is
``(joint, a [mm], d [mm], alpha [multiple of pi], theta offset [deg], lower [deg], upper [deg])``
where the seed prints theta as ``offset + [lower ; upper]``. Four rows print
their interval upside down (shoulder pitch ``[95 ; -95]`` and wrist pitch ``[10 ; -65]``, in both arm tables); the limits here are
sorted. ``T_RO0`` maps the first joint's frame into the root frame of the
tables (the "seed" frame: x left, y backward, z up; see docs/frames.md).

Appendix B (the seed's Webots model): per joint, the "Matlab coord" column
(absolute joint position at q = 0 in the seed frame, metres, read off a Matlab
plot by hand), the "Webots translation" column (from the previous joint, in
the Webots frame) and the servo's rotation axis (Webots frame).
"""

TORSO = (
    ("torso_pitch", 32.0, 0.0, 0.5, 0.0, -22.0, 84.0),
    ("torso_roll", 0.0, 0.0, 0.5, -90.0, -39.0, 39.0),
)

# The torso yaw row differs between the two arm tables: it belongs to each arm.
RIGHT_ARM = (
    ("torso_yaw", -23.3647, -143.3, 0.5, -105.0, -59.0, 59.0),
    ("r_shoulder_pitch", 0.0, -107.74, 0.5, -90.0, -95.0, 95.0),
    ("r_shoulder_roll", 0.0, 0.0, -0.5, -90.0, 0.0, 160.8),
    ("r_shoulder_yaw", 0.0, -152.28, -0.5, -105.0, -37.0, 100.0),
    ("r_elbow", 15.0, 0.0, 0.5, 0.0, 5.5, 106.0),
    ("r_wrist_prosup", 0.0, -137.3, 0.5, -90.0, -50.0, 50.0),
    ("r_wrist_pitch", 0.0, 0.0, 0.5, 90.0, -65.0, 10.0),
    ("r_wrist_yaw", 62.5, 16.0, 0.0, 180.0, -25.0, 25.0),
)

LEFT_ARM = (
    ("torso_yaw", 23.3647, -143.3, -0.5, 105.0, -59.0, 59.0),
    ("l_shoulder_pitch", 0.0, 107.74, -0.5, 90.0, -95.0, 95.0),
    ("l_shoulder_roll", 0.0, 0.0, 0.5, -90.0, 0.0, 160.8),
    ("l_shoulder_yaw", 0.0, 152.28, -0.5, 75.0, -37.0, 100.0),
    ("l_elbow", -15.0, 0.0, 0.5, 0.0, 5.5, 106.0),
    ("l_wrist_prosup", 0.0, 137.3, 0.5, -90.0, -50.0, 50.0),
    ("l_wrist_pitch", 0.0, 0.0, 0.5, 90.0, -65.0, 10.0),
    ("l_wrist_yaw", 62.5, -16.0, 0.0, 0.0, -25.0, 25.0),
)

RIGHT_LEG = (
    ("r_hip_pitch", 0.0, 0.0, 0.5, 0.0, -44.0, 132.0),
    ("r_hip_roll", 0.0, 0.0, 0.5, 90.0, -119.0, 17.0),
    ("r_hip_yaw", 0.0, -223.6, -0.5, -90.0, -79.0, 79.0),
    ("r_knee", 213.0, 0.0, 0.0, 90.0, -125.0, 23.0),
    ("r_ankle_pitch", 0.0, 0.0, -0.5, 0.0, -42.0, 21.0),
    ("r_ankle_roll", -41.0, 0.0, 1.0, 180.0, -24.0, 24.0),
)

LEFT_LEG = (
    ("l_hip_pitch", 0.0, 0.0, -0.5, 0.0, -44.0, 132.0),
    ("l_hip_roll", 0.0, 0.0, -0.5, 90.0, -119.0, 17.0),
    ("l_hip_yaw", 0.0, 223.6, 0.5, -90.0, -79.0, 79.0),
    ("l_knee", 213.0, 0.0, 0.0, 90.0, -125.0, 23.0),
    ("l_ankle_pitch", 0.0, 0.0, 0.5, 0.0, -42.0, 21.0),
    ("l_ankle_roll", -41.0, 0.0, 1.0, 180.0, -24.0, 24.0),
)

# T_Ro0 as printed, rows of a 4x4 matrix, translation in millimetres.
T_RO0_ARMS = ((0, 0, 1, 0), (0, -1, 0, 0), (1, 0, 0, 0), (0, 0, 0, 1))
T_RO0_RIGHT_LEG = ((0, 0, -1, -68.1), (0, 1, 0, 0), (1, 0, 0, -119.9), (0, 0, 0, 1))
T_RO0_LEFT_LEG = ((0, 0, -1, 68.1), (0, 1, 0, 0), (1, 0, 0, -119.9), (0, 0, 0, 1))

# Appendix B, as printed: (joint, matlab coord [m], webots translation [m], webots rotation axis).
APPENDIX_B = {
    "torso": (
        ("torso_pitch", (0, 0, 0), (0, 0, 0), (-1, 0, 0)),
        ("torso_roll", (0, 0, 0.032), (0, 0.032, 0), (0, 0, 1)),
        ("torso_yaw", (0, 0, 0.032), (0, 0, 0), (0, -1, 0)),
    ),
    "right_arm": (
        ("r_shoulder_pitch", (-0.00605, 0.0226, 0.175), (0.0065, 0.143, 0.0226), (-1, 0, 0)),
        ("r_shoulder_roll", (-0.110, -0.00532, 0.175), (0.10395, 0, -0.02792), (0, 0, 1)),
        ("r_shoulder_yaw", (-0.110, -0.00532, 0.175), (0, 0, 0), (0, 1, 0)),
        ("r_elbow", (-0.110, -0.00532, 0.023), (0, -0.152, 0), (1, 0, 0)),
        ("r_wrist_prosup", (-0.110, -0.00968, 0.023), (0, 0, 0.015), (0, 1, 0)),
        ("r_wrist_pitch", (-0.110, -0.00968, -0.114), (0, -0.137, 0), (0, 0, -1)),
        ("r_wrist_yaw", (-0.110, -0.00968, -0.114), (0, 0, 0), (-1, 0, 0)),
    ),
    "left_arm": (
        ("l_shoulder_pitch", (0.00605, 0.0226, 0.175), (-0.0065, 0.143, 0.0226), (-1, 0, 0)),
        ("l_shoulder_roll", (0.110, -0.00532, 0.175), (-0.10395, 0, -0.02792), (0, 0, -1)),
        ("l_shoulder_yaw", (0.110, -0.00532, 0.175), (0, 0, 0), (0, 0, 1)),
        ("l_elbow", (0.110, -0.00532, 0.023), (0, -0.152, 0), (1, 0, 0)),
        ("l_wrist_prosup", (0.110, -0.00968, 0.023), (0, 0, 0.015), (0, 1, 0)),
        ("l_wrist_pitch", (0.110, -0.00968, -0.114), (0, -0.137, 0), (0, 0, 1)),
        ("l_wrist_yaw", (0.110, -0.00968, -0.114), (0, 0, 0), (-1, 0, 0)),
    ),
    "right_leg": (
        ("r_hip_pitch", (-0.0681, 0, -0.120), (0.0681, -0.120, 0), (1, 0, 0)),
        ("r_hip_roll", (-0.0681, 0, -0.120), (0, 0, 0), (0, 0, -1)),
        ("r_hip_yaw", (-0.0681, 0, -0.120), (0, 0, 0), (0, 1, 0)),
        ("r_knee", (-0.0681, 0, -0.360), (0, -0.240, 0), (1, 0, 0)),
        ("r_ankle_pitch", (-0.0681, 0, -0.580), (0, -0.220, 0), (1, 0, 0)),
        ("r_ankle_roll", (-0.0681, 0, -0.580), (0, 0, 0), (0, 0, -1)),
    ),
    "left_leg": (
        ("l_hip_pitch", (0.0681, 0, -0.120), (-0.0681, -0.120, 0), (1, 0, 0)),
        ("l_hip_roll", (0.0681, 0, -0.120), (0, 0, 0), (0, 0, 1)),
        ("l_hip_yaw", (0.0681, 0, -0.120), (0, 0, 0), (0, -1, 0)),
        ("l_knee", (0.0681, 0, -0.360), (0, -0.240, 0), (1, 0, 0)),
        ("l_ankle_pitch", (0.0681, 0, -0.580), (0, -0.220, 0), (1, 0, 0)),
        ("l_ankle_roll", (0.0681, 0, -0.580), (0, 0, 0), (0, 0, 1)),
    ),
    "head": (
        ("neck_pitch", (0, -0.00231, 0.225), (0, 0.193, -0.231), (1, 0, 0)),
        ("neck_roll", (0, -0.00231, 0.258), (0, 0.033, 0), (0, 0, 1)),
        ("neck_yaw", (0, -0.00231, 0.258), (0, 0, 0), (0, 1, 0)),
        ("eyes_tilt", (0, -0.0563, 0.341), (0, 0.083, 0), (1, 0, 0)),
        ("r_eye_version", (-0.034, -0.0563, 0.341), (0.034, 0, 0), (0, 1, 0)),
        ("r_eye_vergence", (-0.034, -0.0563, 0.341), (0, 0, 0), (0, 0, 1)),
        ("l_eye_version", (0.034, -0.0563, 0.341), (0.034, 0, 0), (0, 1, 0)),
        ("l_eye_vergence", (0.034, -0.0563, 0.341), (0, 0, 0), (0, 1, 0)),
    ),
}

# Corrections to Appendix B's head rows, with the reason (see docs/appendix_b.md).
HEAD_AXIS_CORRECTIONS = {
    # A vergence turns the eye about the vertical axis (as the left eye's row has it);
    # (0, 0, 1) in the Webots frame is the fore-aft axis, a roll of the eye.
    "r_eye_vergence": (0, 1, 0),
    # With both vergence axes pointing up, equal vergences would turn both eyes to the same
    # side (a second version). Mirrored, a positive vergence turns each eye toward the nose:
    # the eyes converge, which is what the joint's name says.
    "l_eye_vergence": (0, -1, 0),
}

# Head limits [deg]: Appendix B gives none. These are the head's ranges in the iCub
# simulator's configuration (icub-main, app/simConfig, [head] joints 0-5: neck pitch,
# roll, yaw, eyes tilt, version, vergence), each eye taking the version and vergence
# ranges; they bound sampling and IK and are not from the seed.
HEAD_LIMITS = {
    "neck_pitch": (-40.0, 30.0),
    "neck_roll": (-70.0, 60.0),
    "neck_yaw": (-55.0, 55.0),
    "eyes_tilt": (-35.0, 15.0),
    "r_eye_version": (-50.0, 50.0),
    "r_eye_vergence": (0.0, 90.0),
    "l_eye_version": (-50.0, 50.0),
    "l_eye_vergence": (0.0, 90.0),
}
