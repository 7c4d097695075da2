"""Every alternative form of a quantity the derivation builds agrees with Pinocchio.

The emitted functions use whichever form is cheapest (J, Jdot and fk in base-frame or
link-frame-1 axes, J's arms also from the tip in joint axes in either, or with the rotations
in scaled columns (generator/scaled.py),
G from joint-frame first moments, M and G of ``all`` from the composite bodies of C, the
dynamics in link frame 1's axes, fixed rotations about a joint's own axis folded into its
angle). Each form is checked here on its own, from the CasADi expressions (nothing compiled),
on a URDF arm made to exercise them: a tilted first axis with an origin rotation (gravity
then depends on q1 in link frame 1), a rotation about a joint's own axis by a quarter turn as
UR URDFs write it (1.57079632679) and by a generic angle, parallel axes, a prismatic joint.
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import generator
from generator.casadi_functions import bias_of, core_expressions, jacobian_forms
from generator.derive import derive, kinematics

pin = pytest.importorskip("pinocchio")
from oracle import oracle_from_file  # noqa: E402

INERTIAL = ('<inertial><origin xyz="{c}" rpy="0.1 -0.2 0.3"/><mass value="{m}"/>'
            '<inertia ixx="0.03" iyy="0.02" izz="0.025" ixy="0.001" ixz="-0.002" iyz="0.0015"/>'
            '</inertial>')
# (type, origin xyz, origin rpy, axis)
JOINTS = [
    ("revolute", "0.01 0.02 0.12", "0.2 -0.1 0.4", "0.6 0 0.8"),        # tilted first axis
    ("revolute", "0 0.22 0", "0 1.57079632679 0", "0 1 0"),             # UR: about its own axis
    ("revolute", "0 -0.17 0.61", "0 0 0", "0 1 0"),                     # parallel
    ("revolute", "0 0 0.57", "0 0.7 0", "0 1 0"),                       # generic, own axis
    ("prismatic", "0.05 0.1 0", "1.5708 0 0", "0 0 1"),
    ("revolute", "0 0.11 0", "0 0 -1.57079632679", "0 0 1"),            # about its own axis
    ("revolute", "0 0 0.12", "-1.57079632679 0 0", "0 1 0"),
]


def arm_urdf(path: Path) -> Path:
    links = ['<link name="base"/>']
    joints = []
    for i, (kind, xyz, rpy, axis) in enumerate(JOINTS):
        links.append(f'<link name="l{i + 1}">'
                     + INERTIAL.format(c=f"0.0{i + 1} -0.02 0.1", m=1.0 + 0.5 * i) + "</link>")
        parent = "base" if i == 0 else f"l{i}"
        limit = '<limit lower="-1" upper="1" effort="10" velocity="1"/>'
        joints.append(f'<joint name="j{i + 1}" type="{kind}"><parent link="{parent}"/>'
                      f'<child link="l{i + 1}"/><origin xyz="{xyz}" rpy="{rpy}"/>'
                      f'<axis xyz="{axis}"/>{limit}</joint>')
    links.append('<link name="tool"/>')
    joints.append(f'<joint name="tool_fix" type="fixed"><parent link="l{len(JOINTS)}"/>'
                  '<child link="tool"/><origin xyz="0 0.09 0.03" rpy="-1.57079632679 0 0.3"/></joint>')
    path.write_text('<robot name="forms">' + "".join(links + joints) + "</robot>")
    return path


def _relative(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a.reshape(b.shape) - b)) / max(1.0, float(np.max(np.abs(b)))))


@pytest.fixture(scope="module")
def forms(tmp_path_factory):
    path = arm_urdf(tmp_path_factory.mktemp("forms") / "forms.urdf")
    chain = generator.read(path, tip="tool")
    dyn = derive(chain)
    core = core_expressions(dyn)
    return dyn, core, oracle_from_file(path, tip="tool"), chain


def test_every_form_matches_pinocchio(forms):
    dyn, core, oracle, _ = forms
    q_, qd_ = core.symbols["q"], core.symbols["qd"]
    env: dict = {}
    from generator.casadi_functions import translate_program
    for i in range(dyn.kinematics.n):
        env[dyn.kinematics.q[i]], env[dyn.kinematics.qd[i]] = q_[i], qd_[i]
        env[dyn.qdd[i]] = core.symbols["qdd"][i]
    mat = translate_program(dyn, env)
    kin = dyn.kinematics
    _, _, J_tip, J_tip_local, J_scaled = jacobian_forms(kin, env, mat)
    exprs = {"J": mat(kin.J), "J_local": mat(kin.J_local), "J_tip": J_tip,
             "J_tip_local": J_tip_local, "J_scaled": J_scaled, "Jdot": mat(kin.Jdot), "fk": mat(kin.fk),
             "Jdot_local": mat(kin.Jdot_local), "fk_local": mat(kin.fk_local),
             "M": mat(dyn.M), "M_shared": mat(dyn.M_shared), "C": mat(dyn.C), "G": mat(dyn.G),
             "G_shared": mat(dyn.G_shared), "bias": bias_of(mat(dyn.rigid_tau), core.symbols["qdd"])}
    f = ca.Function("forms", [q_, qd_], list(exprs.values()))
    rng = np.random.default_rng(5)
    worst: dict[str, float] = {}
    for _ in range(10):
        q, qd = rng.uniform(-2, 2, kin.n), rng.uniform(-2, 2, kin.n)
        got = dict(zip(exprs, f(q, qd)))
        ref = {"J": oracle.J(q), "J_local": oracle.J(q), "J_tip": oracle.J(q), "J_tip_local": oracle.J(q),
               "J_scaled": oracle.J(q), "Jdot": oracle.Jdot(q, qd), "fk": oracle.fk(q),
               "Jdot_local": oracle.Jdot(q, qd), "fk_local": oracle.fk(q),
               "M": oracle.M(q), "M_shared": oracle.M(q), "C": oracle.C(q, qd), "G": oracle.G(q),
               "G_shared": oracle.G(q), "bias": oracle.rnea(q, qd, np.zeros(kin.n))}
        for k in exprs:
            worst[k] = max(worst.get(k, 0.0), _relative(got[k], ref[k]))
    bad = {k: v for k, v in worst.items() if v > 1e-10}
    assert not bad, f"forms disagree with Pinocchio: {bad}"


def test_own_axis_rotations_are_folded(forms):
    """The rotations about a joint's own axis became angle shifts (the fold is exercised)."""
    dyn, _, _, chain = forms
    # in the URDF's own frames, the joints whose origins end in a rotation about their axis; in
    # the modified DH frames the derivation uses (frames.reframed), those and any others
    assert [i for i, _ in kinematics(chain, reframe=False).shifted] == [1, 3, 5]
    assert {1, 3, 5} <= {i for i, _ in dyn.kinematics.shifted}


@pytest.mark.parametrize("robot", ["prismatic_arm.yaml", "modified_prismatic.yaml", "odd_chain.yaml"])
def test_jacobian_forms_on_dh_arms(robot):
    """J's five forms on DH arms with prismatic joints, offsets, base and tool transforms."""
    path = Path(__file__).resolve().parent / "data" / robot
    dyn = derive(generator.read(path))
    kin = dyn.kinematics
    oracle = oracle_from_file(path)
    q_ = ca.SX.sym("q", kin.n)
    env: dict = {kin.q[i]: q_[i] for i in range(kin.n)}
    env.update({s: ca.SX.sym("x") for s in (*kin.qd, *dyn.qdd, *dyn.rhs)})
    from generator.casadi_functions import translate_program
    mat = translate_program(dyn, env)
    f = ca.Function("forms", [q_], jacobian_forms(kin, env, mat))
    rng = np.random.default_rng(8)
    for _ in range(10):
        q = rng.uniform(-1, 1, kin.n)
        ref = oracle.J(q)
        worst = [_relative(got, ref) for got in f(q)]
        assert max(worst) < 1e-10, worst


TWO_JOINTS = """name: vertical_first
source: test
licence: none
convention: standard
gravity: [0.0, 0.0, -9.81]
joints:
  - name: j1
    type: revolute
    d: 0.2
    a: 0.0
    alpha: 1.5707963267948966
    offset: 0.0
    inertial:
      mass: 2.0
      com: [0.03, -0.02, 0.05]
      inertia: {ixx: 0.012, iyy: 0.015, izz: 0.011, ixy: 0.001, ixz: 0.0, iyz: -0.002}
  - name: j2
    type: revolute
    d: 0.05
    a: 0.3
    alpha: 0.0
    offset: 0.4
    inertial:
      mass: 1.5
      com: [-0.1, 0.01, 0.02]
      inertia: {ixx: 0.01, iyy: 0.018, izz: 0.014, ixy: 0.0, ixz: 0.002, iyz: 0.0}
"""


PRISMATIC_FIRST = """convention: standard
gravity: [0.3, -0.2, -9.81]
joints:
  - {name: lift, type: prismatic, theta: 0.3, a: 0.0, alpha: -1.5707963267948966, offset: 0.2,
     limits: {lower: 0.0, upper: 0.5},
     inertial: {mass: 2.0, com: [0.01, 0.02, -0.1], inertia: {ixx: 0.02, iyy: 0.025, izz: 0.01, ixy: 0.001}}}
  - {name: reach, type: prismatic, theta: 0.0, a: 0.0, alpha: 0.7, offset: 0.1,
     limits: {lower: 0.0, upper: 0.4},
     inertial: {mass: 1.5, com: [0.0, 0.0, -0.05], inertia: {ixx: 0.01, iyy: 0.01, izz: 0.004}}}
  - {name: wrist, type: revolute, d: 0.08, a: 0.03, alpha: 0.0, offset: -0.4,
     inertial: {mass: 0.5, com: [0.01, 0.0, 0.02], inertia: {ixx: 0.001, iyy: 0.0012, izz: 0.0008, iyz: 0.0001}}}
"""


def _polynomial_against_rnea(path: Path, scale: float, seed: int):
    """The description at ``path``'s one-angle polynomial torques (which must exist), translated,
    against Pinocchio's rnea at 20 random states in [-scale, scale]; returns (dyn, (q, qd, qdd)
    symbols, translator, oracle, rng) for further checks."""
    from generator.casadi_functions import one_angle_polynomial, translate_program
    dyn = derive(generator.read(path))
    kin = dyn.kinematics
    polynomial = one_angle_polynomial(dyn)
    assert polynomial is not None
    syms = tuple(ca.SX.sym(x, kin.n) for x in ("q", "qd", "qdd"))
    env: dict = {}
    for i in range(kin.n):
        env[kin.q[i]], env[kin.qd[i]], env[dyn.qdd[i]] = (s[i] for s in syms)
    env.update({s: ca.SX.sym("x") for s in dyn.rhs})
    mat = translate_program(dyn, env)
    f = ca.Function("poly", list(syms), [mat(polynomial)])
    oracle = oracle_from_file(path)
    rng = np.random.default_rng(seed)
    for _ in range(20):
        q, qd, qdd = (rng.uniform(-scale, scale, kin.n) for _ in range(3))
        assert _relative(f(q, qd, qdd), oracle.rnea(q, qd, qdd)) < 1e-12
    return dyn, syms, mat, oracle, rng


def test_prismatic_joints_and_one_angle(tmp_path):
    """Two prismatic joints, then a revolute one, under a tilted gravity: the torques are
    polynomials in the prismatic positions and in the one angle's cosine and sine."""
    path = tmp_path / "ppr.yaml"
    path.write_text(PRISMATIC_FIRST)
    _polynomial_against_rnea(path, 1.0, 13)


def test_inverse_dynamics_as_a_polynomial_in_one_angle(tmp_path):
    """A 2-joint arm whose first axis is along gravity: its torques depend on q2 alone (through
    cos and sin of q2 + offset), and their polynomial in those two agrees with Pinocchio's
    rnea; the build takes it over Newton-Euler, for the inverse dynamics, the bias and the
    forward dynamics. An arm whose torques depend on two angles is not expanded."""
    from generator.casadi_functions import count_operations, one_angle_polynomial
    path = tmp_path / "vertical_first.yaml"
    path.write_text(TWO_JOINTS)
    dyn, (q_, qd_, qdd_), mat, oracle, rng = _polynomial_against_rnea(path, 2.0, 12)
    newton_euler = ca.Function("ne", [q_, qd_, qdd_], [mat(dyn.rigid_tau)], {"cse": True})
    core = core_expressions(dyn)
    built = ca.Function("id", [core.symbols[x] for x in ("q", "qd", "qdd")],
                        [core.outputs["inverse_dynamics"][0]], {"cse": True})
    assert count_operations(built) < count_operations(newton_euler)
    # the bias and the forward dynamics come from the same form
    syms = [core.symbols[x] for x in ("q", "qd", "qdd", "tau")]
    bias = ca.Function("bias", syms[:2], [core.outputs["bias"][0]])
    fd = ca.Function("fd", [syms[0], syms[1], syms[3]], [core.outputs["forward_dynamics"][0]])
    identity = ca.Function("id", syms[:3], [core.outputs["inverse_dynamics"][0]])
    for _ in range(10):
        q, qd, qdd = (rng.uniform(-2, 2, 2) for _ in range(3))
        assert _relative(bias(q, qd), oracle.rnea(q, qd, np.zeros(2))) < 1e-12
        assert _relative(fd(q, qd, identity(q, qd, qdd)), qdd) < 1e-10
    # planar2 (vertical plane): gravity brings in q1 as well
    assert one_angle_polynomial(derive(generator.read("planar2"))) is None
