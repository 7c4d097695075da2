# Unimation PUMA 560 - standard DH, Corke & Armstrong-Helouvry consensus parameter set.
# Source: P. Corke, B. Armstrong-Helouvry, "A search for consensus among model parameters reported
#   for the PUMA 560 robot", Proc. IEEE ICRA 1994, San Diego, pp. 1608-1613; as transcribed in
#   petercorke/robotics-toolbox-python src/roboticstoolbox/models/DH/Puma560.py (MIT, commit a9ed8d45)
#   and robotics-toolbox-matlab models/mdl_puma560.m (LGPL-3); project copy:
#   /work/shared/reference/parameters/puma560.yaml, set "corke_consensus".
#   Joint limits: Wang & Chen, IEEE T-RA 7(4) 1991 (the values used by the Python toolbox model).
#
# Choices made here:
# - d1 = 0: NO pedestal. (The Python toolbox adds a 26.45 in = 0.67183 m pedestal as d1; the MATLAB
#   mdl_puma560 uses d1 = 0. A pedestal only shifts the tip height; it does not change M, C, G or J's
#   angular rows, and adds a constant to fk z.)
# - Inertia: the source lists [Ixx, Iyy, Izz, Ixy, Iyz, Ixz] (toolbox order) about the COM in DH frame i;
#   re-keyed by name below. All products of inertia are zero in the source.
# - Link 1: mass 0 in the source (Armstrong found no value; it does not enter tau1 once the inertia is
#   taken about the link frame); the only inertia given is 0.35 kg m^2 about the joint-1 axis, which is
#   y1 of DH frame 1 (alpha1 = +pi/2 maps z0 onto y1). The source writes ixx = izz = 0; because link 1
#   only ever rotates about z0 = y1 (and has no mass), ixx1 and izz1 never enter M, C or G. We set
#   ixx1 = izz1 = 0.2 (any values with ixx1 + izz1 >= 0.35 are equivalent) so the tensor is positive
#   definite and satisfies the triangle inequalities; the dynamics are identical to the source.
#   Mass 0 with nonzero rotational inertia is allowed by the schema (mass >= 0).
# - CAVEAT (source data, kept verbatim): link 3's tensor [0.066, 0.086, 0.0125] is positive definite
#   but VIOLATES the triangle inequality ixx + izz >= iyy (0.0785 < 0.086), i.e. it is not a physically
#   realisable rigid body. It is kept because the published PUMA numbers (tests/data/golden/
#   puma560_published.yaml) are computed from exactly these values. M(q) is still positive definite.
# - Motor: link-side armature = Jm * G^2; link-side viscous friction = B * G^2; link-side Coulomb
#   friction = mean(|Tc+|, |Tc-|) * |G| (the source has direction-dependent Tc = [+dir, -dir], which
#   our schema cannot represent; we use the mean magnitude). Motor-side source values:
#     Jm = [2.00e-4, 2.00e-4, 2.00e-4, 3.3e-5, 3.3e-5, 3.3e-5] kg m^2
#     G  = [-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686]
#     B  = [1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6] N m s/rad
#     Tc = [[0.395, -0.435], [0.126, -0.071], [0.132, -0.105], [11.2e-3, -16.9e-3],
#           [9.26e-3, -14.5e-3], [3.96e-3, -10.5e-3]] N m
#   The toolbox inertia() includes the armature Jm G^2 on the diagonal of M; so does the golden data.
# - Joint limits qlim_deg = [160, 110, 135, 266, 100, 266] (symmetric), converted to rad.
#   No velocity / effort limits are given by the source.
# - Named poses (toolbox): qz = [0,0,0,0,0,0], qr = [0, pi/2, -pi/2, 0, 0, 0],
#   qn = [0, pi/4, pi, 0, pi/4, 0].
name: puma560
source: "Corke & Armstrong-Helouvry, 'A search for consensus among model parameters reported for the PUMA 560 robot', ICRA 1994, pp. 1608-1613 (consensus set, standard DH, d1 = 0); via robotics-toolbox-python models/DH/Puma560.py @ a9ed8d45 and robotics-toolbox-matlab mdl_puma560.m; limits Wang & Chen 1991"
licence: "Numeric parameters published in a paper (facts, cite the paper); transcription from robotics-toolbox-python (MIT) / robotics-toolbox-matlab (LGPL-3)"
convention: standard
# The published link-3 inertia violates the triangle inequality (see above); keep the published
# numbers and relax the physical-consistency check to positive semidefinite for this file only.
inertia_check: semidefinite
gravity: [0.0, 0.0, -9.81]
joints:
  - name: q1
    type: revolute
    d: 0.0                      # 0.67183 with the toolbox pedestal; omitted here
    a: 0.0
    alpha: 1.5707963267948966
    offset: 0.0
    limits: {lower: -2.792526803190927, upper: 2.792526803190927}     # +-160 deg
    armature: 0.784029968642                                          # 2.00e-4 * 62.6111^2
    friction: {viscous: 5.8018217679508, coulomb: 25.9836065}         # 1.48e-3 * G^2; (0.395+0.435)/2 * 62.6111
    inertial:
      mass: 0.0
      com: [0.0, 0.0, 0.0]
      inertia: {ixx: 0.2, iyy: 0.35, izz: 0.2, ixy: 0.0, ixz: 0.0, iyz: 0.0}   # source: [0, 0.35, 0]; ixx, izz dynamically irrelevant
  - name: q2
    type: revolute
    d: 0.0
    a: 0.4318
    alpha: 0.0
    offset: 0.0
    limits: {lower: -1.9198621771937625, upper: 1.9198621771937625}   # +-110 deg
    armature: 2.324814845                                             # 2.00e-4 * 107.815^2
    friction: {viscous: 9.496868641825, coulomb: 10.6197775}          # 0.817e-3 * G^2; (0.126+0.071)/2 * 107.815
    inertial:
      mass: 17.4
      com: [-0.3638, 0.006, 0.2275]
      inertia: {ixx: 0.13, iyy: 0.524, izz: 0.539, ixy: 0.0, ixz: 0.0, iyz: 0.0}
  - name: q3
    type: revolute
    d: 0.15005
    a: 0.0203
    alpha: -1.5707963267948966
    offset: 0.0
    limits: {lower: -2.356194490192345, upper: 2.356194490192345}     # +-135 deg
    armature: 0.576873331938                                          # 2.00e-4 * 53.7063^2
    friction: {viscous: 3.9804259903722, coulomb: 6.36419655}         # 1.38e-3 * G^2; (0.132+0.105)/2 * 53.7063
    inertial:
      mass: 4.8
      com: [-0.0203, -0.0141, 0.070]
      inertia: {ixx: 0.066, iyy: 0.086, izz: 0.0125, ixy: 0.0, ixz: 0.0, iyz: 0.0}  # source values; violate ixx+izz>=iyy (see header)
  - name: q4
    type: revolute
    d: 0.4318
    a: 0.0
    alpha: 1.5707963267948966
    offset: 0.0
    limits: {lower: -4.642575810304916, upper: 4.642575810304916}     # +-266 deg
    armature: 0.19079062612368                                        # 3.3e-5 * 76.0364^2
    friction: {viscous: 0.411645229697152, coulomb: 1.06831142}       # 71.2e-6 * G^2; (11.2e-3+16.9e-3)/2 * 76.0364
    inertial:
      mass: 0.82
      com: [0.0, 0.019, 0.0]
      inertia: {ixx: 1.8e-3, iyy: 1.3e-3, izz: 1.8e-3, ixy: 0.0, ixz: 0.0, iyz: 0.0}
  - name: q5
    type: revolute
    d: 0.0
    a: 0.0
    alpha: -1.5707963267948966
    offset: 0.0
    limits: {lower: -1.7453292519943295, upper: 1.7453292519943295}   # +-100 deg
    armature: 0.170706291657                                          # 3.3e-5 * 71.923^2
    friction: {viscous: 0.4272830209354, coulomb: 0.85444524}         # 82.6e-6 * G^2; (9.26e-3+14.5e-3)/2 * 71.923
    inertial:
      mass: 0.34
      com: [0.0, 0.0, 0.0]
      inertia: {ixx: 0.3e-3, iyy: 0.4e-3, izz: 0.3e-3, ixy: 0.0, ixz: 0.0, iyz: 0.0}
  - name: q6
    type: revolute
    d: 0.0
    a: 0.0
    alpha: 0.0
    offset: 0.0
    limits: {lower: -4.642575810304916, upper: 4.642575810304916}     # +-266 deg
    armature: 0.194064505668                                          # 3.3e-5 * 76.686^2
    friction: {viscous: 0.2158232532732, coulomb: 0.55443978}         # 36.7e-6 * G^2; (3.96e-3+10.5e-3)/2 * 76.686
    inertial:
      mass: 0.09
      com: [0.0, 0.0, 0.032]
      inertia: {ixx: 0.15e-3, iyy: 0.15e-3, izz: 0.04e-3, ixy: 0.0, ixz: 0.0, iyz: 0.0}
