# Rethink Robotics Baxter, LEFT arm, from the full two-arm URDF.
# URDF: robots/baxter/baxter.urdf - example-robot-data 6.0.0 robots/baxter_description/urdf/baxter.urdf
#   (BSD-3-Clause, Rethink Robotics 2013-2015; upstream RethinkRobotics/baxter_common), see
#   robots/baxter/SOURCE.md.
#
# Chain base -> left_gripper (checked by walking the URDF):
#   base --torso_t0 (fixed)--> torso --left_torso_arm_mount (fixed)--> left_arm_mount
#        --left_s0--> left_upper_shoulder --left_s1--> left_lower_shoulder --left_e0--> left_upper_elbow
#        --left_e1--> left_lower_elbow --left_w0--> left_upper_forearm --left_w1--> left_lower_forearm
#        --left_w2--> left_wrist --left_hand_joint (fixed, z + 0.11355)--> left_hand_link
#        --left_gripper_base_joint (fixed, z + 0.025)--> left_gripper_base_link
#        --left_endpoint (fixed, z + 0.1327)--> left_gripper
#   moving joints (q order): left_s0, left_s1, left_e0, left_e1, left_w0, left_w1, left_w2 (all revolute)
# Merged rigidly into chain links: left_upper_elbow_visual -> left_lower_shoulder (left_e0_fixed);
#   left_upper_forearm_visual -> left_lower_elbow (left_w0_fixed); left_arm_itb -> left_upper_forearm;
#   left_hand_camera_link, left_hand_camera_axis_link, left_hand_range_link,
#   left_hand_accelerometer_link, left_gripper_base_link, left_gripper, and the two electric-gripper
#   fingers l_gripper_l_finger(_tip), l_gripper_r_finger(_tip) (PRISMATIC finger joints frozen at their
#   zero position) -> left_wrist (the last chain link).
# Fixed to the base, not in the dynamics: torso, pedestal, sonar_ring, collision_head_link_1/2,
#   left/right_torso_itb, the head (head_pan is revolute but hangs off the base-fixed torso, so it is
#   not on this chain) and the whole RIGHT arm (hangs off the torso).
# Tip = left_gripper, the electric-gripper endpoint frame (Rethink's "endpoint"); use --tip
#   left_hand_link for the wrist flange. At q = 0 left_gripper is at [0.90897, 1.10398, 0.32098] m in 'base'
#   (pinocchio; matches reference/parameters/rethink_dh.yaml left_gripper_at_q0).
# Limits come from the URDF; cross-checked against rethink_dh.yaml limits_urdf: identical.
# Armature: none published. Friction: the URDF's <dynamics damping="0.7"/> tags (viscous, every arm
#   joint) are declared by the URDF and enter the generated inverse and forward dynamics; a
#   `joints:` entry here would override them. M, C, G are the rigid-body terms only.
name: baxter_left
urdf: baxter/baxter.urdf
base: base
tip: left_gripper
gravity: [0.0, 0.0, -9.81]
source: "example-robot-data 6.0.0 robots/baxter_description/urdf/baxter.urdf (upstream RethinkRobotics/baxter_common baxter_description)"
licence: "BSD-3-Clause, Copyright (c) 2013-2015 Rethink Robotics (robots/baxter/LICENSE)"
