"""Forward dynamics by articulated bodies (recursions.articulated_forward) against Pinocchio.

The articulated-body form is derived from ARTICULATED_MIN_JOINTS joints on and emitted where it
takes fewer operations than the L D L^T solve of M. Here it is derived for small arms too
(the threshold lowered) and checked on its own, from the CasADi expressions: against
Pinocchio's aba without armature, and against a solve with Pinocchio's M plus the armature
diagonal (the joint law: armature adds to M, friction to the right-hand side) with armature,
on the forms arm of test_derivation_forms (a tilted first axis, generic fixed rotations, a
prismatic joint) and on puma560 (armature and friction). A 12-joint chain checks that the
emitted forward_dynamics takes the articulated form and equals the solve.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import generator
import generator.derive as derive_module
import generator.robots
from generator import joint_law
from generator.casadi_functions import build_functions, cholesky_apply, cholesky_factor, translate_program
from generator.derive import derive

pin = pytest.importorskip("pinocchio")
from oracle import oracle_from_file  # noqa: E402
from test_derivation_forms import arm_urdf  # noqa: E402


def _relative(a, b) -> float:
    a, b = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def _articulated(chain) -> ca.Function:
    """qdd(q, qd, rhs) of the articulated-body form, derived whatever the number of joints."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(derive_module, "ARTICULATED_MIN_JOINTS", 1)
        dyn = derive(chain)
    n = chain.n
    q, qd, rhs = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("rhs", n)
    env = {**{dyn.kinematics.q[i]: q[i] for i in range(n)}, **{dyn.kinematics.qd[i]: qd[i] for i in range(n)},
           **{dyn.rhs[i]: rhs[i] for i in range(n)}, **{dyn.qdd[i]: ca.SX.sym("qdd") for i in range(n)}}
    mat = translate_program(dyn, env)
    return ca.Function("aba", [q, qd, rhs], [mat(dyn.qdd_articulated)])


def _with_joint_terms(chain):
    """The chain with armature and friction on every joint."""
    joints = tuple(replace(j, armature=0.05 + 0.01 * i, viscous=0.2, coulomb=0.3)
                   for i, j in enumerate(chain.joints))
    return replace(chain, joints=joints)


def _cases(tmp_path: Path):
    urdf = arm_urdf(tmp_path / "forms.urdf")
    forms = generator.read(urdf, tip="tool")
    puma = generator.robots.resolve("puma560")
    return [(forms, oracle_from_file(urdf, tip="tool")),
            (_with_joint_terms(forms), oracle_from_file(urdf, tip="tool")),
            (generator.read(puma), oracle_from_file(puma))]


def test_articulated_forward_dynamics_matches_pinocchio(tmp_path):
    for chain, oracle in _cases(tmp_path):
        f = _articulated(chain)
        n = chain.n
        arm = np.array([j.armature for j in chain.joints])
        vis = np.array([j.viscous for j in chain.joints])
        cou = np.array([j.coulomb for j in chain.joints])
        rng = np.random.default_rng(7)
        for _ in range(10):
            q, qd, tau = rng.uniform(-3, 3, n), rng.uniform(-2, 2, n), rng.uniform(-20, 20, n)
            rhs = joint_law.forward_dynamics_rhs(tau, oracle.rnea(q, qd, np.zeros(n)), qd, vis, cou, np.sign)
            qdd = np.asarray(f(q, qd, rhs), float).ravel()
            ref = np.linalg.solve(oracle.M(q) + np.diag(arm), rhs)
            assert _relative(qdd, ref) < 1e-10, chain.name
            if not arm.any() and not vis.any() and not cou.any():
                ref_aba = pin.aba(oracle.model, oracle.data, oracle.q_pin(q), qd, tau)
                assert _relative(qdd, ref_aba) < 1e-10, chain.name


def _chain_yaml(n: int) -> str:
    """A standard-DH n-joint arm, alternate rows twisted by pi/2, armature and friction on."""
    rng = np.random.default_rng(50 + n)
    rows = []
    for i in range(n):
        com = ", ".join(repr(float(x)) for x in rng.uniform(-0.1, 0.1, 3))
        ixx, iyy, izz = (float(x) for x in rng.uniform(0.01, 0.02, 3))
        rows.append(f"""  - name: j{i + 1}
    type: revolute
    d: {float(rng.uniform(0.05, 0.3))!r}
    a: {0.0 if i % 2 == 0 else float(rng.uniform(0.1, 0.4))!r}
    alpha: {1.5707963267948966 if i % 2 == 0 else 0.0!r}
    armature: {0.02 * (i % 3)!r}
    friction: {{viscous: 0.1, coulomb: 0.2}}
    inertial:
      mass: {float(rng.uniform(0.5, 4.0))!r}
      com: [{com}]
      inertia: {{ixx: {ixx!r}, iyy: {iyy!r}, izz: {izz!r}, ixy: 0.0, ixz: 0.0, iyz: 0.0}}""")
    return (f"name: chain{n}\nconvention: standard\ngravity: [0.0, 0.0, -9.81]\njoints:\n"
            + "\n".join(rows) + "\n")


def test_long_chain_emits_the_articulated_form(tmp_path):
    n = 12
    path = tmp_path / "chain12.yaml"
    path.write_text(_chain_yaml(n))
    chain = generator.read(path)
    dyn = derive(chain)
    assert dyn.qdd_articulated is not None
    fd = build_functions(dyn)["forward_dynamics"].function
    # the L D L^T solve of M + armature, as the functions M and bias give them
    specs = build_functions(dyn)
    q_, qd_, tau_ = (ca.SX.sym(s, n) for s in ("q", "qd", "tau"))
    arm = np.array([j.armature for j in chain.joints])
    b = joint_law.forward_dynamics_rhs(tau_, specs["bias"].function(q_, qd_), qd_, 0.1, 0.2, ca.sign)
    solve = ca.Function("solve", [q_, qd_, tau_],
                        [cholesky_apply(cholesky_factor(specs["M"].function(q_) + ca.diag(arm)), b)])
    assert specs["forward_dynamics"].operations < ca.Function(
        "s", [q_, qd_, tau_], [solve(q_, qd_, tau_)], {"cse": True}).expand().n_instructions()
    oracle = oracle_from_file(path)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, qd, tau = rng.uniform(-3, 3, n), rng.uniform(-2, 2, n), rng.uniform(-20, 20, n)
        ours = np.asarray(fd(q, qd, tau), float).ravel()
        assert _relative(ours, np.asarray(solve(q, qd, tau), float)) < 1e-12
        rhs = joint_law.forward_dynamics_rhs(tau, oracle.rnea(q, qd, np.zeros(n)), qd, 0.1, 0.2, np.sign)
        assert _relative(ours, np.linalg.solve(oracle.M(q) + np.diag(arm), rhs)) < 1e-10
