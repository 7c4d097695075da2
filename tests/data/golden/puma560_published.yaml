# PUMA 560 - PUBLISHED inertia matrix M(q) and gravity torques G(q) (Corke & Armstrong-Helouvry
# consensus parameter set, standard DH). These numbers are copied verbatim from the published unit tests
# of Peter Corke's Robotics Toolbox; they were NOT computed by this project.
#
# What the numbers include (both sources):
# - M(q) = robot.inertia(q): link inertia PLUS the motor armature reflected to the link side,
#   Jm * G^2, on the diagonal (the toolbox RNE adds  G^2 * Jm * qdd_j  to every joint torque, and
#   inertia() is RNE with qd = 0, unit qdd columns and zero gravity; Coulomb friction is zero at qd = 0).
#   Link-side armature values: [0.784029968642, 2.324814845, 0.576873331938, 0.19079062612368,
#   0.170706291657, 0.194064505668] kg m^2 - exactly the `armature` of robots/puma560.yaml. To compare
#   a model WITHOUT armature, subtract these from the diagonal.
# - G(q) = robot.gravload(q): the joint torque needed to hold the arm static against gravity
#   (= dV/dq, our G convention), gravity 9.81 m/s^2 along -z of the base frame (toolbox default).
# - Pedestal: the Python toolbox model (case qn_python) has d1 = 26.45 in = 0.67183 m; the MATLAB
#   mdl_puma560 (case q4_1_matlab, ...) has d1 = 0 like robots/puma560.yaml. A pedestal is a pure
#   translation of the base along the joint-1 axis; it changes neither M nor G.
# - Parameters: identical in both toolboxes and in robots/puma560.yaml (link 1 ixx/izz aside, which
#   never enter M or G - see robots/puma560.yaml); the joint limits differ between the toolboxes
#   but do not enter M or G.
#
# Precision: printed with 4 decimals (MATLAB "format short" values; "-0.0000" is a tiny negative
# number). Tolerance for comparison = half a unit in the last printed digit: atol = 5.0e-5
# (absolute, per element). The sources' own tests used looser bounds: numpy
# assert_array_almost_equal(decimal=4), i.e. |err| < 1.5e-4, and MATLAB verifyEqual absTol 1e-4.
#
# Units: M [kg m^2], G [N m], q [rad].
source_python:
  repo: petercorke/robotics-toolbox-python
  path: tests/test_DHRobot.py
  commit: dff37c952d93d8e0655636f86803693221c7e337
  tests: "TestDHRobot.test_inertia (Ir), TestDHRobot.test_gravload (taur; same vector as tr0 in test_rne)"
  model: "roboticstoolbox.models.DH.Puma560() - Corke & Armstrong-Helouvry 1994 consensus set, with Jm, G, B, Tc; d1 = 0.67183 m pedestal"
  licence: "MIT (robotics-toolbox-python)"
source_matlab:
  repo: petercorke/robotics-toolbox-matlab
  path: unit_test/SerialLinkTest.m
  commit: 38f19609815d44ed0c2b76b780d3ee29e1798642
  tests: "inertia_test, gravload_test"
  model: "models/mdl_puma560.m (p560) - same consensus set, d1 = 0"
  licence: "LGPL-3.0 (robotics-toolbox-matlab); the numbers are results, quoted with attribution"
convention: standard
pedestal_d1_in_source: {qn_python: 0.67183, q4_1_matlab: 0.0, q4_1_matlab_b: 0.0}
gravity: [0.0, 0.0, -9.81]
includes_armature: true          # M diagonal includes Jm * G^2
includes_friction: false         # qd = 0: no viscous or Coulomb contribution
printed_decimals: 4
atol: 5.0e-5
cases:
  # The named nominal pose qn of the toolbox.
  - name: qn_python
    source: source_python
    pose_name: qn
    q: [0.0, 0.7853981633974483, 3.141592653589793, 0.0, 0.7853981633974483, 0.0]   # [0, pi/4, pi, 0, pi/4, 0]
    M:
      - [ 3.6594, -0.4044,  0.1006, -0.0025,  0.0000, -0.0000]
      - [-0.4044,  4.4137,  0.3509,  0.0000,  0.0024,  0.0000]
      - [ 0.1006,  0.3509,  0.9378,  0.0000,  0.0015,  0.0000]
      - [-0.0025,  0.0000,  0.0000,  0.1925,  0.0000,  0.0000]
      - [ 0.0000,  0.0024,  0.0015,  0.0000,  0.1713,  0.0000]
      - [-0.0000,  0.0000,  0.0000,  0.0000,  0.0000,  0.1941]
    G: [-0.0000, 31.6399, 6.0351, 0.0000, 0.0283, 0.0]
  # NOT a named pose: the MATLAB test calls this vector "qn" but it has q4 = 1 (and q3 = -pi).
  - name: q4_1_matlab
    source: source_matlab
    pose_name: null
    q: [0.0, 0.7853981633974483, -3.141592653589793, 1.0, 0.7853981633974483, 0.0]  # [0, pi/4, -pi, 1, pi/4, 0]
    M:
      - [ 3.6591, -0.4042,  0.1013, -0.0021, -0.0015, -0.0000]
      - [-0.4042,  4.4128,  0.3504, -0.0008,  0.0017,  0.0000]
      - [ 0.1013,  0.3504,  0.9377, -0.0008,  0.0008,  0.0000]
      - [-0.0021, -0.0008, -0.0008,  0.1925,  0.0000,  0.0000]
      - [-0.0015,  0.0017,  0.0008,  0.0000,  0.1713,  0.0000]
      - [-0.0000,  0.0000,  0.0000,  0.0000,  0.0000,  0.1941]
    G: [-0.0000, 31.6334, 6.0286, -0.0119, 0.0218, 0.0]
  - name: q4_1_matlab_b
    source: source_matlab
    pose_name: null
    q: [0.0, 1.5707963267948966, -3.141592653589793, 1.0, 1.5707963267948966, 0.0]  # [0, pi/2, -pi, 1, pi/2, 0]
    M:
      - [ 2.6621, -0.6880,  0.0035, -0.0007, -0.0010,  0.0000]
      - [-0.6880,  4.4114,  0.3487, -0.0010,  0.0015,  0.0000]
      - [ 0.0035,  0.3487,  0.9359, -0.0010,  0.0003,  0.0000]
      - [-0.0007, -0.0010, -0.0010,  0.1926,  0.0000,  0.0000]
      - [-0.0010,  0.0015,  0.0003,  0.0000,  0.1713,  0.0000]
      - [ 0.0000,  0.0000,  0.0000,  0.0000,  0.0000,  0.1941]
    G: [0.0000, 7.7198, 8.7439, -0.0238, -0.0000, 0.0]
