# Rethink Robotics Sawyer (single right arm), from its URDF.
# URDF: robots/sawyer/sawyer.urdf - RethinkRobotics/sawyer_robot (Apache-2.0),
#   sawyer_description/urdf/sawyer.urdf.xacro @ d1ef3d0 expanded with xacro (pedestal:=false); visuals
#   dropped, head_pan fixed at 0, dummy 1e-8 inertias had their off-diagonal terms zeroed (see
#   robots/sawyer/SOURCE.md).
#
# Chain base -> right_hand (checked by walking the URDF):
#   base --right_arm_mount (fixed, identity)--> right_arm_base_link
#        --right_j0--> right_l0 --right_j1--> right_l1 --right_j2--> right_l2 --right_j3--> right_l3
#        --right_j4--> right_l4 --right_j5--> right_l5 --right_j6--> right_l6
#        --right_hand (fixed, z + 0.0245)--> right_hand
#   moving joints (q order): right_j0, right_j1, right_j2, right_j3, right_j4, right_j5, right_j6
#   all revolute, axis z of the joint frame.
# Merged rigidly into chain links (fixed joints): head (head_pan is FIXED in this URDF) + screen +
#   head_camera and right_torso_itb -> right_l0; right_l1_2 -> right_l1; right_l2_2 -> right_l2;
#   right_arm_itb, right_l4_2 -> right_l4; right_hand_camera, right_wrist -> right_l5.
# Fixed to the base, not in the dynamics: torso, right_arm_base_link.
# Base = 'base', the URDF root on which the arm mounts (right_arm_base_link coincides with it).
# Tip = right_hand (the hand / flange frame Rethink's SDK reports as the endpoint).
#   At q = 0 right_hand is at [1.0155, 0.1603, 0.3170] m in 'base' (pinocchio, matches
#   reference/parameters/rethink_dh.yaml right_hand_at_q0).
# Limits come from the URDF (lower/upper/effort/velocity); cross-checked against rethink_dh.yaml
#   limits_urdf: identical. No armature or friction data are published: none declared.
name: sawyer
urdf: sawyer/sawyer.urdf
base: base
tip: right_hand
gravity: [0.0, 0.0, -9.81]
source: "RethinkRobotics/sawyer_robot sawyer_description/urdf/sawyer.urdf.xacro @ d1ef3d0 (xacro-expanded, pedestal:=false)"
licence: "Apache-2.0 (robots/sawyer/LICENSE)"
