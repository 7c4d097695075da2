# Franka Emika Panda - modified (Craig) DH with identified, physically feasible inertials.
# Source: C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca, "Dynamic Identification of
#   the Franka Emika Panda Robot With Retrieval of Feasible Parameters Using Penalty-Based Optimization",
#   IEEE RA-L 4(4):4147-4154, 2019 (supplementary material, Tables VIII/IX), as transcribed by the
#   authors in github.com/marcocognetti/FrankaEmikaPandaDynModel (GPL-3.0),
#   matlab/ConvertDynPars2VREP/DynPars2VREP.m @ 24d85ce; kinematics matlab/utils/Load_Franka_DH.m
#   (= Franka's published modified-DH table). Project copy: /work/shared/reference/parameters/panda_gaz2019.yaml.
#   The numbers are facts from the paper; cite the paper.
#
# Choices made here:
# - convention: modified. Row i holds a_{i-1}, alpha_{i-1}, d_i and theta_i = q_i + offset_i
#   (T_{i-1,i} = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)); inertials in MDH frame i.
# - Inertia: the source lists [Ixx, Ixy, Ixz, Iyy, Iyz, Izz] (order of the source file!) about the COM,
#   axes parallel to frame i; re-keyed by name below. All seven tensors are positive definite and
#   satisfy the triangle inequalities (checked; link 2 has the smallest margin, ~1.7e-6 kg m^2).
# - Link 1 COM z is 0 in the paper's set (it is not identifiable: link 1 only rotates about the fixed
#   vertical axis z0, so its COM height enters neither M nor G); the Franka URDF has -0.04762.
# - Tool: the flange frame F (fixed, d = 0.107 along z7, no rotation) is the tip:
#   tool {xyz: [0, 0, 0.107], rpy: [0, 0, 0]}. The hand (+0.1034 m and Rz(-pi/4)) is NOT included, and no
#   hand / payload mass is added.
# - Gravity [0, 0, -9.80665] m/s^2 (the value used in the authors' model).
# - Limits: lower/upper = qmin/qmax of the source; velocity/effort are taken from
#   robots/panda/panda.urdf (87 N m / 2.175 rad/s for joints 1-4, 12 N m / 2.61 rad/s for joints 5-7).
# - Friction: OMITTED. The paper identifies a sigmoid friction model per joint,
#     tau_f,i(qd) = phi1_i / (1 + exp(-phi2_i (qd + phi3_i))) - phi1_i / (1 + exp(-phi2_i phi3_i)),
#     phi1 = [0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489]
#     phi2 = [5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336]
#     phi3 = [0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526]
#   which our schema (viscous + Coulomb only) cannot represent. No motor armature is given either.
name: panda
source: "Gaz, Cognetti, Oliva, Robuffo Giordano, De Luca, 'Dynamic Identification of the Franka Emika Panda Robot With Retrieval of Feasible Parameters Using Penalty-Based Optimization', IEEE RA-L 4(4):4147-4154, 2019; via marcocognetti/FrankaEmikaPandaDynModel @ 24d85ce (DynPars2VREP.m, Load_Franka_DH.m)"
licence: "Numeric parameters published in a paper (facts, cite the paper); the authors' transcription repository is GPL-3.0"
convention: modified
gravity: [0.0, 0.0, -9.80665]
tool: {xyz: [0.0, 0.0, 0.107], rpy: [0.0, 0.0, 0.0]}    # flange frame F
joints:
  - name: joint1
    type: revolute
    a: 0.0
    alpha: 0.0
    d: 0.333
    offset: 0.0
    limits: {lower: -2.8973, upper: 2.8973, velocity: 2.175, effort: 87.0}
    inertial:
      mass: 4.970684
      com: [3.875e-03, 2.081e-03, 0.0]
      inertia: {ixx: 7.0337e-01, ixy: -1.3900e-04, ixz: 6.7720e-03, iyy: 7.0661e-01, iyz: 1.9169e-02, izz: 9.1170e-03}
  - name: joint2
    type: revolute
    a: 0.0
    alpha: -1.5707963267948966
    d: 0.0
    offset: 0.0
    limits: {lower: -1.7628, upper: 1.7628, velocity: 2.175, effort: 87.0}
    inertial:
      mass: 0.646926
      com: [-3.141e-03, -2.872e-02, 3.495e-03]
      inertia: {ixx: 7.9620e-03, ixy: -3.9250e-03, ixz: 1.0254e-02, iyy: 2.8110e-02, iyz: 7.0400e-04, izz: 2.5995e-02}
  - name: joint3
    type: revolute
    a: 0.0
    alpha: 1.5707963267948966
    d: 0.316
    offset: 0.0
    limits: {lower: -2.8973, upper: 2.8973, velocity: 2.175, effort: 87.0}
    inertial:
      mass: 3.228604
      com: [2.7518e-02, 3.9252e-02, -6.6502e-02]
      inertia: {ixx: 3.7242e-02, ixy: -4.7610e-03, ixz: -1.1396e-02, iyy: 3.6155e-02, iyz: -1.2805e-02, izz: 1.0830e-02}
  - name: joint4
    type: revolute
    a: 0.0825
    alpha: 1.5707963267948966
    d: 0.0
    offset: 0.0
    limits: {lower: -3.0718, upper: -0.0698, velocity: 2.175, effort: 87.0}
    inertial:
      mass: 3.587895
      com: [-5.317e-02, 1.04419e-01, 2.7454e-02]
      inertia: {ixx: 2.5853e-02, ixy: 7.7960e-03, ixz: -1.3320e-03, iyy: 1.9552e-02, iyz: 8.6410e-03, izz: 2.8323e-02}
  - name: joint5
    type: revolute
    a: -0.0825
    alpha: -1.5707963267948966
    d: 0.384
    offset: 0.0
    limits: {lower: -2.8973, upper: 2.8973, velocity: 2.61, effort: 12.0}
    inertial:
      mass: 1.225946
      com: [-1.1953e-02, 4.1065e-02, -3.8437e-02]
      inertia: {ixx: 3.5549e-02, ixy: -2.1170e-03, ixz: -4.0370e-03, iyy: 2.9474e-02, iyz: 2.2900e-04, izz: 8.6270e-03}
  - name: joint6
    type: revolute
    a: 0.0
    alpha: 1.5707963267948966
    d: 0.0
    offset: 0.0
    limits: {lower: -0.0175, upper: 3.7525, velocity: 2.61, effort: 12.0}
    inertial:
      mass: 1.666555
      com: [6.0149e-02, -1.4117e-02, -1.0517e-02]
      inertia: {ixx: 1.9640e-03, ixy: 1.0900e-04, ixz: -1.1580e-03, iyy: 4.3540e-03, iyz: 3.4100e-04, izz: 5.4330e-03}
  - name: joint7
    type: revolute
    a: 0.088
    alpha: 1.5707963267948966
    d: 0.0
    offset: 0.0
    limits: {lower: -2.8973, upper: 2.8973, velocity: 2.61, effort: 12.0}
    inertial:
      mass: 0.735522
      com: [1.0517e-02, -4.252e-03, 6.1597e-02]
      inertia: {ixx: 1.2516e-02, ixy: -4.2800e-04, ixz: -1.1960e-03, iyy: 1.0027e-02, iyz: -7.4100e-04, izz: 4.8150e-03}
