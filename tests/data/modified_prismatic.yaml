# Test robot: modified (Craig) DH with a prismatic joint and non-trivial alphas. Invented numbers.
convention: modified
joints:
  - {type: revolute, a: 0.0, alpha: 0.0, d: 0.3, offset: 0.1,
     inertial: {mass: 2.0, com: [0.05, 0.0, -0.1], inertia: {ixx: 0.03, iyy: 0.03, izz: 0.01}}}
  - {type: prismatic, a: 0.1, alpha: -1.2, theta: 0.4, offset: 0.05,
     inertial: {mass: 1.0, com: [0.0, 0.02, 0.05], inertia: {ixx: 0.01, iyy: 0.012, izz: 0.005, ixz: 0.001}}}
  - {type: revolute, a: 0.2, alpha: 1.5707963267948966, d: -0.05,
     inertial: {mass: 0.7, com: [0.03, -0.01, 0.0], inertia: {ixx: 0.004, iyy: 0.003, izz: 0.002}}}
