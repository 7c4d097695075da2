# Rethink Robotics Baxter, RIGHT arm, from the full two-arm URDF.
# URDF: robots/baxter/baxter.urdf - example-robot-data 6.0.0 robots/baxter_description/urdf/baxter.urdf
#   (BSD-3-Clause, Rethink Robotics 2013-2015; upstream RethinkRobotics/baxter_common), see
#   robots/baxter/SOURCE.md.
#
# Chain base -> right_gripper (checked by walking the URDF):
#   base --torso_t0 (fixed)--> torso --right_torso_arm_mount (fixed)--> right_arm_mount
#        --right_s0--> right_upper_shoulder --right_s1--> right_lower_shoulder --right_e0--> right_upper_elbow
#        --right_e1--> right_lower_elbow --right_w0--> right_upper_forearm --right_w1--> right_lower_forearm
#        --right_w2--> right_wrist --right_hand_joint (fixed, z + 0.11355)--> right_hand_link
#        --right_gripper_base_joint (fixed, z + 0.025)--> right_gripper_base_link
#        --right_endpoint (fixed, z + 0.1327)--> right_gripper
#   moving joints (q order): right_s0, right_s1, right_e0, right_e1, right_w0, right_w1, right_w2 (all revolute)
# Merged rigidly into chain links: right_upper_elbow_visual -> right_lower_shoulder (right_e0_fixed);
#   right_upper_forearm_visual -> right_lower_elbow (right_w0_fixed); right_arm_itb -> right_upper_forearm;
#   right_hand_camera_link, right_hand_camera_axis_link, right_hand_range_link,
#   right_hand_accelerometer_link, right_gripper_base_link, right_gripper, and the two electric-gripper
#   fingers r_gripper_l_finger(_tip), r_gripper_r_finger(_tip) (PRISMATIC finger joints frozen at their
#   zero position) -> right_wrist (the last chain link).
# Fixed to the base, not in the dynamics: torso, pedestal, sonar_ring, collision_head_link_1/2,
#   left/right_torso_itb, the head (head_pan is revolute but hangs off the base-fixed torso, so it is
#   not on this chain) and the whole LEFT arm (hangs off the torso).
# Tip = right_gripper, the electric-gripper endpoint frame (Rethink's "endpoint"); use --tip
#   right_hand_link for the wrist flange. At q = 0 right_gripper is at [0.90897, -1.10398, 0.32098] m in 'base'
#   (pinocchio; mirror image in y of rethink_dh.yaml left_gripper_at_q0).
# Limits come from the URDF; cross-checked against rethink_dh.yaml limits_urdf: identical.
# Armature: none published. Friction: the URDF's <dynamics damping="0.7"/> tags (viscous, every arm
#   joint) are declared by the URDF and enter the generated inverse and forward dynamics; a
#   `joints:` entry here would override them. M, C, G are the rigid-body terms only.
name: baxter_right
urdf: baxter/baxter.urdf
base: base
tip: right_gripper
gravity: [0.0, 0.0, -9.81]
source: "example-robot-data 6.0.0 robots/baxter_description/urdf/baxter.urdf (upstream RethinkRobotics/baxter_common baxter_description)"
licence: "BSD-3-Clause, Copyright (c) 2013-2015 Rethink Robotics (robots/baxter/LICENSE)"
