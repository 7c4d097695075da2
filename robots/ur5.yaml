# Universal Robots UR5 (CB3, "serie 3") - standard DH + link masses and centres of mass.
# Source: Universal Robots support article "DH Parameters for calculations of kinematics and dynamics"
#   (universal-robots.com/articles/ur/application-installation/dh-parameters-for-calculations-of-
#   kinematics-and-dynamics/, last modified 2022-01-19); the CB3 DH table is also in the UR CB3 user
#   manual appendix "Robot DH parameter - UR5 serie 3" and in ros-industrial ur_description (BSD).
#   Project copy: /work/shared/reference/parameters/ur5.yaml, set "ur5_cb3".
#   COM expressed in DH frame i (standard DH: frame i at the distal end of link i).
#
# Caveats (copied from the reference):
# - "CB3 masses/COMs: NOT confirmed verbatim from the stored UR page (only its e-series rows were
#   readable); values as reproduced by robotics-toolbox-python UR5.py / MATLAB mdl_ur5.m (which also
#   use d1 = 0.089459, a digit swap of the UR value 0.089159) and ros-industrial ur_description ur5
#   (3.7/8.393/2.275/1.219/1.219/0.1879)."
# - Link 3 (forearm): 2.33 kg; ros-industrial ur_description uses 2.275.
# - Link 5: COM y = +0.0018; robotics-toolbox (Python/MATLAB) has -0.0018.
# - Link 6: 0.1879 kg as in ur_description; robotics-toolbox has 0.1897 (digit swap).
# - d1 = 0.089159 (UR's value), not the toolboxes' 0.089459.
#
# Choice made here - INERTIA TENSORS ARE AN APPROXIMATION. UR publishes none (its article states that
# the link inertia tensors of UR3e/UR5e are negligible); zero tensors with point masses on the joint
# axes would make M singular in the wrist. Each link is modelled
# as a homogeneous solid cylinder of the published mass about its published COM:
#   axial moment m r^2 / 2, transverse moments m (3 r^2 + h^2) / 12, no products of inertia
#   (physically valid by construction: positive definite, triangle inequalities hold).
#   link 1 (shoulder):  r = 0.06 m,   h = 0.15 m,    axis z1 (joint-2 housing)
#   link 2 (upper arm): r = 0.06 m,   h = 0.425 m,   axis x2 (along the arm, = |a2|)
#   link 3 (forearm):   r = 0.06 m,   h = 0.39225 m, axis x3 (along the arm, = |a3|)
#   link 4 (wrist 1):   r = 0.06 m,   h = 0.12 m,    axis z4 (joint-5 housing)
#   link 5 (wrist 2):   r = 0.06 m,   h = 0.12 m,    axis z5 (joint-6 housing)
#   link 6 (wrist 3):   r = 0.0375 m, h = 0.0345 m,  axis z6 (tool flange disc)
# These radii/lengths are rough geometric guesses, not UR data: use this model for structure,
# code generation and control tests, not for accurate torque prediction.
# No joint limits, armature or friction: none are part of the reference set.
name: ur5
source: "Universal Robots, 'DH Parameters for calculations of kinematics and dynamics' (support article, 2022-01-19), UR5 CB3 table; masses/COMs as reproduced by robotics-toolbox-python UR5.py / mdl_ur5.m and ros-industrial ur_description; inertia tensors approximated here (solid cylinders)"
licence: "Manufacturer-published numeric parameters (facts); inertia approximation made for this project"
convention: standard
gravity: [0.0, 0.0, -9.81]
joints:
  - name: shoulder_pan
    type: revolute
    d: 0.089159
    a: 0.0
    alpha: 1.5707963267948966
    offset: 0.0
    inertial:
      mass: 3.7
      com: [0.0, -0.02561, 0.00193]
      inertia: {ixx: 0.0102675, iyy: 0.0102675, izz: 0.00666, ixy: 0.0, ixz: 0.0, iyz: 0.0}
  - name: shoulder_lift
    type: revolute
    d: 0.0
    a: -0.425
    alpha: 0.0
    offset: 0.0
    inertial:
      mass: 8.393
      com: [0.2125, 0.0, 0.11336]
      inertia: {ixx: 0.0151074, iyy: 0.13388584, izz: 0.13388584, ixy: 0.0, ixz: 0.0, iyz: 0.0}
  - name: elbow
    type: revolute
    d: 0.0
    a: -0.39225
    alpha: 0.0
    offset: 0.0
    inertial:
      mass: 2.33
      com: [0.15, 0.0, 0.0265]
      inertia: {ixx: 0.004194, iyy: 0.031971495, izz: 0.031971495, ixy: 0.0, ixz: 0.0, iyz: 0.0}
  - name: wrist_1
    type: revolute
    d: 0.10915
    a: 0.0
    alpha: 1.5707963267948966
    offset: 0.0
    inertial:
      mass: 1.219
      com: [0.0, -0.0018, 0.01634]
      inertia: {ixx: 0.0025599, iyy: 0.0025599, izz: 0.0021942, ixy: 0.0, ixz: 0.0, iyz: 0.0}
  - name: wrist_2
    type: revolute
    d: 0.09465
    a: 0.0
    alpha: -1.5707963267948966
    offset: 0.0
    inertial:
      mass: 1.219
      com: [0.0, 0.0018, 0.01634]
      inertia: {ixx: 0.0025599, iyy: 0.0025599, izz: 0.0021942, ixy: 0.0, ixz: 0.0, iyz: 0.0}
  - name: wrist_3
    type: revolute
    d: 0.0823
    a: 0.0
    alpha: 0.0
    offset: 0.0
    inertial:
      mass: 0.1879
      com: [0.0, 0.0, -0.001159]
      inertia: {ixx: 8.4695925e-05, iyy: 8.4695925e-05, izz: 0.00013211719, ixy: 0.0, ixz: 0.0, iyz: 0.0}
