"""A robot of your own, from DH rows and from segments; a chain between two branches of a tree.

Run: python examples/03_your_own_robot.py
"""

import numpy as np

from icubkin import Chain, DHRow, Joint, Segment, Tree, spatial

# a planar 3R arm from standard DH rows (a, alpha, d, theta offset, name, lower, upper)
arm = Chain.from_dh([DHRow(0.4, 0.0, 0.0, 0.0, f"j{i}", -2.5, 2.5) for i in range(3)])
print(arm, "tip at q = 0:", arm.fk(np.zeros(3))[:3, 3])

# a two-armed tree: a torso joint, then two arms hung under it
tree = Tree("base").add_segment(
    Segment("torso", Joint.rot_z("waist", lower=-1, upper=1), spatial.translation(0, 0, 0.5)), "base"
)
for side, y in (("left", 0.2), ("right", -0.2)):
    shoulder = Segment(
        f"{side}_shoulder",
        Joint.revolute(f"{side}_shoulder", axis=(0, 1, 0), origin=(0, y, 0)),
        spatial.translation(0, y, 0),
    )
    tree = tree.add_segment(shoulder, "torso")
    tree = tree.add_segment(
        Segment(f"{side}_hand", Joint.rot_y(f"{side}_elbow"), spatial.translation(0.3, 0, 0)), f"{side}_shoulder"
    )
print(tree, tree.joint_names)

between = tree.chain("right_hand", base="left_hand")  # climbs from the left hand to the torso, then down
print(between.joint_names, "\nright hand seen from the left hand at q = 0:\n", np.round(between.fk(np.zeros(4)), 3))
