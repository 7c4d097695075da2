"""J with the link rotations in scaled columns (generator/scaled.py), checked on its own.

The emitted J uses this form only where it is the quickest (casadi_functions.quickest_index),
so it is compared here directly, from its CasADi expression: with Pinocchio on an arm whose
twists are not quarter turns (written 1.5708 rad, as xarm7's URDF does), with finite
differences of the independent reference model (generator/reference.py) and with the base
form on random chains, and the scales and operations it is there for are checked too.
"""

from __future__ import annotations

import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import generator
from generator.casadi_functions import _translate, count_operations
from generator.derive import kinematics
from generator.description import Chain, Inertial, Joint
from generator.reference import ReferenceModel
from generator.scaled import HIGH, LOW, jacobian_scaled, plan
from generator.transforms import xyz_rpy_steps

INERTIAL = ('<inertial><origin xyz="{c}" rpy="0 0 0"/><mass value="{m}"/>'
            '<inertia ixx="0.03" iyy="0.02" izz="0.025" ixy="0.001" ixz="-0.002" iyz="0.0015"/>'
            '</inertial>')
# xarm7-like: every twist 1.5708 rad about x (3.7e-6 rad from a quarter turn), offsets between
# the axes, the last joint prismatic; (type, origin xyz, origin rpy)
JOINTS = [("revolute", "0 0 0.267", "0 0 0"), ("revolute", "0 0 0", "-1.5708 0 0"),
          ("revolute", "0 -0.293 0", "1.5708 0 0"), ("revolute", "0.0525 0 0", "1.5708 0 0"),
          ("revolute", "0.0775 -0.3425 0", "1.5708 0 0"), ("revolute", "0 0 0", "1.5708 0 0"),
          ("prismatic", "0.076 0.097 0", "-1.5708 0 0")]


def _arm(path: Path) -> Path:
    links, joints = ['<link name="base"/>'], []
    for i, (kind, xyz, rpy) in enumerate(JOINTS):
        links.append(f'<link name="l{i + 1}">' + INERTIAL.format(c="0.01 -0.02 0.05", m=1 + i) + "</link>")
        parent = "base" if i == 0 else f"l{i}"
        joints.append(f'<joint name="j{i + 1}" type="{kind}"><parent link="{parent}"/>'
                      f'<child link="l{i + 1}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="0 0 1"/>'
                      '<limit lower="-1" upper="1" effort="10" velocity="1"/></joint>')
    links.append('<link name="tool"/>')
    joints.append(f'<joint name="tool_fix" type="fixed"><parent link="l{len(JOINTS)}"/>'
                  '<child link="tool"/><origin xyz="0.02 0 0.1" rpy="0.3 0 0"/></joint>')
    path.write_text('<robot name="twists">' + "".join(links + joints) + "</robot>")
    return path


def _forms(chain: Chain):
    """The base form and the scaled form of J as one casadi Function of q, and the two alone."""
    kin = kinematics(chain)
    q = ca.SX.sym("q", kin.n)
    env = {kin.q[i]: q[i] for i in range(kin.n)}
    env.update({s: ca.SX.sym(f"qd{i}") for i, s in enumerate(kin.qd)})
    program, J = jacobian_scaled(kin)
    for sym, expr in kin.program.assignments + program.assignments:
        env[sym] = _translate(expr, env)

    def mat(m):
        return ca.densify(ca.SX(ca.vertcat(*[ca.horzcat(*[_translate(m[i, j], env) for j in range(m.cols)])
                                             for i in range(m.rows)])))

    base, scaled = mat(kin.J), mat(J)
    return (ca.Function("forms", [q], [base, scaled]), ca.Function("base", [q], [base], {"cse": True}),
            ca.Function("scaled", [q], [scaled], {"cse": True}))


def _fd_jacobian(ref: ReferenceModel, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Geometric J of the reference model's tip by central differences: rows [v; w]."""
    cols = []
    for i in range(q.size):
        e = np.zeros(q.size)
        e[i] = h
        Tp, Tm = ref.fk(q + e), ref.fk(q - e)
        v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ ref.fk(q)[:3, :3].T
        cols.append(np.concatenate([v, [W[2, 1], W[0, 2], W[1, 0]]]))
    return np.array(cols).T


@pytest.fixture(scope="module")
def twists(tmp_path_factory):
    path = _arm(tmp_path_factory.mktemp("scaled") / "twists.urdf")
    return path, generator.read(path, tip="tool")


def test_scaled_form_matches_pinocchio(twists):
    pytest.importorskip("pinocchio")
    from oracle import oracle_from_file

    path, chain = twists
    oracle = oracle_from_file(path, tip="tool")
    both, _, _ = _forms(chain)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.uniform(-2, 2, chain.n)
        ref = oracle.J(q)
        _, scaled = both(q)
        assert np.max(np.abs(np.array(scaled) - ref)) <= 1e-12 * max(1.0, np.abs(ref).max())


def test_scaled_form_takes_fewer_operations_through_inexact_twists(twists):
    """What the form is for: the products through the twists get cheaper (CasADi 3.8.2: 277 ->
    264 operations on this arm after cse)."""
    _, chain = twists
    _, base, scaled = _forms(chain)
    assert count_operations(scaled) <= count_operations(base) - 8


def _jacobian_forms(chain: Chain):
    from generator.casadi_functions import jacobian_forms, translate_program
    from generator.derive import derive
    dyn = derive(chain)
    kin = dyn.kinematics
    q = ca.SX.sym("q", kin.n)
    env = {kin.q[i]: q[i] for i in range(kin.n)}
    env.update({s: ca.SX.sym("x") for s in (*kin.qd, *dyn.qdd, *dyn.rhs)})
    return q, jacobian_forms(kin, env, translate_program(dyn, env))


def test_the_fifth_form_is_built_only_where_a_scale_differs_from_one(twists):
    """Where every twist is exact (panda) no scale differs from 1 and the scaled form would be the
    base one: jacobian_forms hands the base form's own object, which quickest_index weighs once
    and never picks; through inexact twists the scaled form is built and is the quickest."""
    from generator.casadi_functions import quickest_index
    assert jacobian_scaled(kinematics(generator.read("panda")), only_if_scaled=True) is None
    q, forms = _jacobian_forms(generator.read("panda"))
    assert forms[4] is forms[0] and quickest_index([q], forms) != 4
    q, forms = _jacobian_forms(twists[1])
    assert all(forms[4] is not f for f in forms[:4])
    assert quickest_index([q], forms) == 4


def test_a_scale_that_cancels_a_single_terms_constant_leaves_the_plain_symbol() -> None:
    """_cost counts c sin q at d_j / d'_k = 1 / c as free; _coefficient must then emit sin q
    itself, not a number next to 1 times it (0.8 * 1.25 as SymPy floats is 1.0000000000000001),
    and keep any other constant."""
    import sympy as sp
    from generator.scaled import _coefficient
    s = sp.Symbol("s")
    K = sp.Matrix([[0.8 * s, -0.6 * s, 0], [0, 1, 0], [0, 0, 1]])
    assert _coefficient(K, 0, 0, 1.25, 1.0) == s
    assert _coefficient(K, 0, 1, 1.0, 0.6) == -s
    assert _coefficient(K, 0, 0, 1.0, 1.0) == 0.8 * s
    c, rest = _coefficient(K, 0, 0, 1.0, 2.0).as_coeff_Mul()
    assert rest == s and float(c) == 0.4


def test_scales_stay_within_their_range_and_axes_stay_exact() -> None:
    """plan on xarm7-like steps: the columns held exact are 1; every scale in [LOW, HIGH]; some
    differ from 1 (the twists' sines)."""
    import sympy as sp
    c, s = sp.Symbol("c"), sp.Symbol("s")
    joint = sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    ca_, sa = math.cos(1.5708), math.sin(1.5708)
    twist = sp.Matrix([[1, 0, 0], [0, ca_, -sa], [0, sa, ca_]])
    steps, exact = [], []
    for _ in range(6):
        steps += [twist, joint]
        exact += [(2,), ()]
    scales = plan(steps, exact)
    assert len(scales) == len(steps)
    assert all(d[2] == 1.0 for d, e in zip(scales, exact) if e)
    assert all(LOW <= v <= HIGH for d in scales for v in d)
    assert any(v != 1.0 for d in scales for v in d)


@pytest.mark.parametrize("twist", [math.asin(1 / 8), 1.5708])
def test_long_chains_at_the_scales_bounds(twist: float) -> None:
    """Twelve joints, every twist the same angle (alternating in sign) about x, the axes along
    z or tilted: asin(1/8) drives scales to LOW and HIGH, 1.5708 is xarm7's. The scaled form
    agrees with the base form to rounding, whatever the scales reach."""
    L = Inertial(1.0, (0.0, 0.0, 0.0), (0.02, 0.0, 0.0, 0.02, 0.0, 0.02))
    axes = [(0.0, 0.0, 1.0), (0.6, 0.0, 0.8), (0.0, 0.0, 1.0), (0.0, -0.6, 0.8)]
    joints = [Joint(f"j{i}", "prismatic" if i == 7 else "revolute",
                    xyz_rpy_steps([0.05 * (i % 3), -0.1 * (i % 2), 0.2], [twist * (1 if i % 3 else -1), 0, 0]),
                    axes[i % 4]) for i in range(12)]
    chain = Chain("long", "urdf", tuple(joints), (L,) * 12, xyz_rpy_steps([0, 0, 0.1], [0.3, 0, 0]))
    both, _, _ = _forms(chain)
    rng = np.random.default_rng(4)
    for _ in range(5):
        q = rng.uniform(-3, 3, chain.n)
        base, scaled = (np.array(x) for x in both(q))
        np.testing.assert_allclose(scaled, base, rtol=0, atol=1e-13 * np.abs(base).max())
    if twist < 1:
        import generator.scaled as S
        seen: list = []
        original = S.plan
        try:
            S.plan = lambda *a: seen.append(original(*a)) or seen[-1]
            jacobian_scaled(kinematics(chain))
        finally:
            S.plan = original
        values = [v for d in seen[0] for v in d]
        assert min(values) == LOW and max(values) == HIGH


hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402

from random_chains import random_chains  # noqa: E402

# twists of every kind: exact quarter turns, xarm7's 1.5708 either way, the URDFs' 1.57079632679
_random_chain = random_chains(6, (0.0, math.pi / 2, -math.pi / 2, 1.5708, -1.5708, 1.57079632679, 0.3), False)


@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(_random_chain)
def test_random_chains(chain: Chain) -> None:
    """Odd axes, prismatic joints, twists of every kind: the scaled form agrees with finite
    differences of the reference model's pose and, to rounding, with the base form."""
    both, _, _ = _forms(chain)
    ref = ReferenceModel(chain)
    rng = np.random.default_rng(17)
    for _ in range(3):
        q = rng.uniform(-2, 2, chain.n)
        base, scaled = (np.array(x) for x in both(q))
        scale = max(1.0, np.abs(base).max())
        np.testing.assert_allclose(scaled, base, rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(scaled, _fd_jacobian(ref, q), rtol=0, atol=1e-7 * scale)
