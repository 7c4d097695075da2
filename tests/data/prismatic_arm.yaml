# Test robot: a 4-joint standard-DH arm with two prismatic joints (a cylindrical/Stanford-like
# layout), non-zero offsets, fixed theta on a prismatic row, base and tool transforms and an
# off-axis inertia with products of inertia. Numbers invented for the tests.
convention: standard
gravity: [0.3, -0.2, -9.81]
base: {xyz: [0.1, -0.2, 0.3], rpy: [0.1, 0.2, 0.3]}
tool: {xyz: [0.0, 0.01, 0.12], rpy: [0.0, 0.3, 0.0]}
joints:
  - {name: base_yaw, type: revolute, d: 0.4, a: 0.05, alpha: 1.5707963267948966, offset: 0.2,
     limits: {lower: -3.0, upper: 3.0},
     inertial: {mass: 3.0, com: [0.0, -0.1, 0.02], inertia: {ixx: 0.05, iyy: 0.04, izz: 0.03, ixy: 0.002, ixz: -0.001, iyz: 0.003}}}
  - {name: lift, type: prismatic, theta: 0.3, a: 0.0, alpha: -1.5707963267948966, offset: 0.2,
     limits: {lower: 0.0, upper: 0.5},
     inertial: {mass: 2.0, com: [0.01, 0.02, -0.1], inertia: {ixx: 0.02, iyy: 0.025, izz: 0.01, ixy: 0.001}}}
  - {name: reach, type: prismatic, theta: 0.0, a: 0.0, alpha: 0.7, offset: 0.1,
     limits: {lower: 0.0, upper: 0.4},
     inertial: {mass: 1.5, com: [0.0, 0.0, -0.05], inertia: {ixx: 0.01, iyy: 0.01, izz: 0.004}}}
  - {name: wrist, type: revolute, d: 0.08, a: 0.03, alpha: 0.0, offset: -0.4,
     armature: 0.01, friction: {viscous: 0.2, coulomb: 0.1},
     inertial: {mass: 0.5, com: [0.01, 0.0, 0.02], inertia: {ixx: 0.001, iyy: 0.0012, izz: 0.0008, iyz: 0.0001}}}
