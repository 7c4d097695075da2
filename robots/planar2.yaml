# Two-link planar arm (seed 000: "Robotics II Day 11: Non-Linear Control", computed-torque and
# resolved-acceleration control of a 2-link manipulator). The seed gives the structure
# tau = M(q) qdd + H(q, qd) + G(q) but no numbers; the numbers below are OUR choice:
#   l1 = l2 = 1.0 m, m1 = m2 = 1.0 kg, centre of mass at mid-link (lc_i = l_i / 2 = 0.5 m).
#   Each link is a slender solid cylinder (rod) of radius r = 0.02 m along its x axis, so about
#   its COM:  ixx = m r^2 / 2                = 0.0002 kg m^2            (about the rod axis)
#             iyy = izz = m (3 r^2 + l^2)/12 = 1.0012/12 = 0.0834333... kg m^2
#   (izz = m l^2/12 of the ideal thin rod plus the small m r^2/4 term; keeps the tensor positive
#    definite and physically valid: ixx + iyy >= izz, iyy + izz >= ixx, ixx + izz >= iyy.)
#
# Geometry: standard DH, both joints revolute, alpha = 0, d = 0, a_i = l_i. In standard DH the
# frame i sits at the DISTAL end of link i, so the COM of link i is at x_i = -l_i/2 in frame i.
# The arm moves in the vertical x-y plane of the base frame; the joint axes are along z; gravity
# points along -y:  g = [0, -9.81, 0] m/s^2.  q1 is measured from the base x axis, q2 relative.
#
# Textbook closed form (e.g. Spong, Hutchinson & Vidyasagar, "Robot Modeling and Control", 2-link
# planar elbow arm), with lc_i = l_i/2 and I_i = izz_i (about the COM, axis normal to the plane):
#   M11 = m1 lc1^2 + I1 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I2
#   M12 = M21 = m2 (lc2^2 + l1 lc2 cos q2) + I2
#   M22 = m2 lc2^2 + I2
#   h   = -m2 l1 lc2 sin q2
#   C   = [[h qd2, h (qd1 + qd2)], [-h qd1, 0]]          (Christoffel form, Mdot - 2C skew)
#   G1  = (m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2)
#   G2  = m2 lc2 g cos(q1 + q2)                           (g = 9.81, G = dV/dq)
#   Tip position: x = l1 cos q1 + l2 cos(q1 + q2),  y = l1 sin q1 + l2 sin(q1 + q2).
# With the numbers above: M22 = 0.25 + 0.0834333 = 0.3334333, M11(q2 = 0) = 2.6668667 kg m^2.
name: planar2
source: "Seed 000 (two-link planar arm, structure only); numeric parameters chosen for this project (see comments)"
licence: "Parameters chosen for this project; no third-party data"
convention: standard
gravity: [0.0, -9.81, 0.0]
joints:
  - name: q1
    type: revolute
    a: 1.0
    alpha: 0.0
    d: 0.0
    offset: 0.0
    inertial:
      mass: 1.0
      com: [-0.5, 0.0, 0.0]
      inertia: {ixx: 0.0002, iyy: 0.08343333333333335, izz: 0.08343333333333335, ixy: 0.0, ixz: 0.0, iyz: 0.0}
  - name: q2
    type: revolute
    a: 1.0
    alpha: 0.0
    d: 0.0
    offset: 0.0
    inertial:
      mass: 1.0
      com: [-0.5, 0.0, 0.0]
      inertia: {ixx: 0.0002, iyy: 0.08343333333333335, izz: 0.08343333333333335, ixy: 0.0, ixz: 0.0, iyz: 0.0}
