"""planar2 with symbolic parameters equals the textbook closed form exactly (M, C, G).

Textbook (e.g. Spong, Hutchinson, Vidyasagar, Robot Modeling and Control, sec. 7.3.1 / Craig,
Introduction to Robotics, sec. 6.8) for a two-link planar arm with link lengths l_i, centre of
mass at distance lc_i from joint i along the link, link inertias I_i about the centre of mass
(axis normal to the plane) and gravity g along -y:
    M11 = m1 lc1^2 + I1 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I2
    M12 = m2 (lc2^2 + l1 lc2 cos q2) + I2,   M22 = m2 lc2^2 + I2
    h = -m2 l1 lc2 sin q2,  C = [[h qd2, h (qd1 + qd2)], [-h qd1, 0]]
    G1 = (m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2),  G2 = m2 lc2 g cos(q1 + q2)
In our standard-DH description frame i sits at the distal end of link i, so the centre of mass
is at x = c_ix = lc_i - l_i in frame i, and a_i = l_i.
"""

from __future__ import annotations

import sympy as sp

import generator
from generator.derive import derive


def test_planar2_symbolic_equals_textbook():
    chain = generator.read("planar2")
    dyn = derive(chain, symbolic=True)
    kin = dyn.kinematics
    syms = {s.name: s for s, _ in dyn.parameters.values}
    l1, l2 = syms["a_1"], syms["a_2"]
    m1, m2, g = syms["m_1"], syms["m_2"], syms["g"]
    I1, I2 = syms["I_1zz"], syms["I_2zz"]
    lc1, lc2 = sp.symbols("lc1 lc2", real=True)
    q1, q2 = kin.q
    qd1, qd2 = kin.qd
    to_textbook = {syms["c_1x"]: lc1 - l1, syms["c_2x"]: lc2 - l2}

    def ours(m):
        return sp.Matrix(dyn.program.expand(m)).subs(to_textbook)

    M, C, G = ours(dyn.M), ours(dyn.C), ours(dyn.G)
    c2, s2 = sp.cos(q2), sp.sin(q2)
    h = -m2 * l1 * lc2 * s2
    M_ref = sp.Matrix([[m1 * lc1**2 + I1 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I2,
                        m2 * (lc2**2 + l1 * lc2 * c2) + I2],
                       [m2 * (lc2**2 + l1 * lc2 * c2) + I2, m2 * lc2**2 + I2]])
    C_ref = sp.Matrix([[h * qd2, h * (qd1 + qd2)], [-h * qd1, 0]])
    G_ref = sp.Matrix([(m1 * lc1 + m2 * l1) * g * sp.cos(q1) + m2 * lc2 * g * sp.cos(q1 + q2),
                       m2 * lc2 * g * sp.cos(q1 + q2)])
    for name, a, b in (("M", M, M_ref), ("C", C, C_ref), ("G", G, G_ref)):
        diff = (a - b).applyfunc(lambda e: sp.simplify(sp.expand_trig(sp.expand(e))))
        assert diff == sp.zeros(*diff.shape), f"{name} differs from the textbook: {diff}"


def test_planar2_numeric_values_are_the_symbolic_ones():
    """The shipped numbers substituted into the symbolic M equal the numeric derivation."""
    chain = generator.read("planar2")
    sym, num = derive(chain, symbolic=True), derive(chain, symbolic=False)
    values = dict(sym.parameters.values)
    q = {sym.kinematics.q[0]: 0.4, sym.kinematics.q[1]: -1.1}
    Ms = sp.Matrix(sym.program.expand(sym.M)).subs(values).subs(q)
    Mn = sp.Matrix(num.program.expand(num.M)).subs({num.kinematics.q[0]: 0.4, num.kinematics.q[1]: -1.1})
    assert max(abs(float(x)) for x in (Ms - Mn)) < 1e-14
