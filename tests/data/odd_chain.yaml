# Test robot: the chain world -> tool_tip of odd_chain.urdf (the finger link is another leaf).
urdf: odd_chain.urdf
base: world
tip: tool_tip
gravity: [0.0, 0.0, -9.81]
joints:
  j1: {armature: 0.02}
