# Test robot: a single revolute joint (n = 1): a pendulum swinging in a vertical plane.
convention: standard
gravity: [0.0, -9.81, 0.0]
base: {xyz: [0.0, 0.0, 0.5], rpy: [0.2, 0.0, 0.0]}
tool: {xyz: [0.0, 0.0, 0.05], rpy: [0.0, 0.0, 0.3]}
joints:
  - {name: swing, a: 0.6, alpha: 0.0, d: 0.1, armature: 0.01, friction: {viscous: 0.05},
     inertial: {mass: 1.2, com: [-0.3, 0.0, 0.0], inertia: {ixx: 0.001, iyy: 0.036, izz: 0.036}}}
