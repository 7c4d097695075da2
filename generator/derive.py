"""Stage 2: :class:`Chain` -> :class:`Kinematics` -> :class:`Dynamics` (SymPy).

All vectors are in base-frame coordinates. A joint's motion is described by its spatial
motion vector at the base origin (Plücker coordinates, angular part first)::

    revolute:  S_i = [z_i; o_i x z_i]        prismatic:  S_i = [0; z_i]

with z_i the joint axis and o_i a point on it. Link k moves with V_k = sum_{i<=k} S_i qd_i,
and its spatial inertia about the base origin is I_k = [[Ibar_k, [h_k]x], [[h_k]x^T, m_k 1]]
(h_k = m_k c_k the first mass moment, Ibar_k the rotational inertia about the origin).

Lagrangian terms, grouped so that the expressions stay small:

* Kinetic energy T = 1/2 sum_k V_k^T I_k V_k = 1/2 qd^T M qd, hence
  M = sum_k J_k^T I_k J_k, and regrouping the sum by composite bodies Ic_j = sum_{k>=j} I_k
  gives M_ij = S_i^T Ic_j S_j for i <= j. The emitted M evaluates exactly this sum with the
  composite bodies in joint frames (recursions.py), where it takes far fewer operations.
* Potential energy V = -sum_k m_k g . c_k, so G_i = dV/dq_i = -S_i^T [hc_i x g; mc_i g] with
  the composite mass mc_i and first moment hc_i of the bodies beyond joint i.
* C in Christoffel form, C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) qd_i. With
  dS_j/dt = V_j x S_j and dI_k/dt = V_k x* I_k - I_k V_k x, the Christoffel sums collapse
  (Echeandia & Wensing, "Numerical methods to compute the Coriolis matrix and Christoffel
  symbols for rigid-body systems", J. Comput. Nonlinear Dyn. 16(9), 2021) to
      C = sum_k J_k^T (I_k Jdot_k + B_k J_k),  B_k = 1/2 (dI_k/dt + (I_k V_k) xbar*)
  where (f xbar*) v = v x* f. Grouped by composite bodies: for i <= j,
  C_ij = S_i . (Ic_j dS_j + Bc_j S_j) and C_ji = (Ic_j S_j) . dS_i + (Bc_j^T S_j) . S_i, with
  Bc_j = 1/2 (sum_{k>=j} dI_k/dt + (sum_{k>=j} I_k V_k) xbar*). dI_k/dt has the structure of
  a spatial inertia with zero mass, so its composite is a sum of 9 numbers per body.

* The rigid-body inverse dynamics M qdd + C qd + G and the bias C qd + G come by Newton-Euler
  in joint frames (recursions.py), about half the operations of M qdd + C qd + G; the check
  compares the two.

The check stage and the tests verify all of this against finite differences of independently
computed kinematics and energies, and against Pinocchio.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import sympy as sp

from .description import Chain, Inertial, Joint
from .frames import axis_tail, derivation_chain
from .parameters import LINK_PARAMETERS, link_parameters
from .program import Program, ProgramBuilder
from .recursions import Inertia, JointStep, Transform, cross, dot, force_cross, motion_cross
from .recursions import bind_symmetric as _sym
from .recursions import articulated_forward, gravity_torques, mass_matrix, mm, newton_euler
from .transforms import Step, quarter_turns, steps_matrix

Mat = sp.ImmutableMatrix


# ---------------------------------------------------------------------------------------------
# Numbers and parameters


def exact(x: float) -> sp.Expr:
    """A float as a SymPy number; integers (0, 1, -1, ...) exactly, others as 53-bit Floats."""
    r = round(x)
    if abs(x - r) <= 1e-15 * max(1.0, abs(x)) and abs(r) < 2**31:
        return sp.Integer(r)
    return sp.Float(x, 17)


def trig_exact(angle: float) -> tuple[sp.Expr, sp.Expr]:
    """cos and sin of a fixed angle: exact at multiples of pi/2, Floats elsewhere."""
    k = quarter_turns(angle)
    if k is not None:
        return ((1, 0), (0, 1), (-1, 0), (0, -1))[k % 4]  # type: ignore[return-value]
    return sp.Float(np.cos(angle), 17), sp.Float(np.sin(angle), 17)


@dataclass(frozen=True)
class Parameters:
    """Numbers the derivation uses: numeric, or symbols with their numeric values."""

    symbolic: bool
    values: tuple[tuple[sp.Symbol, float], ...] = ()


class _ParamFactory:
    def __init__(self, symbolic: bool) -> None:
        self.symbolic = symbolic
        self.values: dict[sp.Symbol, float] = {}

    def standard(self, link: "Inertial", index: int) -> list[sp.Symbol]:
        """The 10 standard parameters of a link as symbols ``m_i, mx_i, ..., Izz_i``
        (parameters.py), zeros included, with their numeric values."""
        syms = [sp.Symbol(f"{name}_{index}", real=True) for name in LINK_PARAMETERS]
        self.values.update(zip(syms, (float(v) for v in link_parameters(link))))
        return syms

    def value(self, x: float, name: str | None) -> sp.Expr:
        if not self.symbolic or name is None or x == 0.0:
            return exact(x)
        sym = sp.Symbol(name, real=True)
        self.values[sym] = x
        return sym


def fixed_transform(steps: tuple[Step, ...], pf: _ParamFactory) -> tuple[sp.Matrix, sp.Matrix]:
    """Rotation and translation of a sequence of fixed steps."""
    if not pf.symbolic or not any(s.symbol for s in steps):
        T = steps_matrix(steps)
        R = sp.Matrix(3, 3, [exact(v) for v in T[:3, :3].ravel()])
        p = sp.Matrix([exact(v) for v in T[:3, 3]])
        return R, p
    R, p = sp.eye(3), sp.zeros(3, 1)
    for s in steps:
        if s.kind[0] == "t":
            e = sp.zeros(3, 1)
            e["xyz".index(s.kind[1])] = pf.value(s.value, s.symbol)
            p = p + mm(R, e)
        else:
            R = mm(R, axis_rotation(s.kind[1], *trig_exact(s.value)))
    return R, p


def axis_rotation(axis: str, c: sp.Expr, s: sp.Expr) -> sp.Matrix:
    if axis == "x":
        return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rodrigues(axis: tuple[float, float, float], c: sp.Expr, s: sp.Expr) -> sp.Matrix:
    """Rotation about a unit axis, linear in c = cos q and s = sin q."""
    a = [exact(v) for v in axis]
    K = sp.Matrix([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    aaT = sp.Matrix(3, 3, lambda i, j: a[i] * a[j])
    return (c * sp.eye(3) + s * K + (1 - c) * aaT).applyfunc(sp.expand)


# ---------------------------------------------------------------------------------------------
# Kinematics


@dataclass(frozen=True)
class Kinematics:
    """Kinematic quantities of every link, as expressions over the program's symbols."""

    chain: Chain
    parameters: Parameters
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    program: Program
    R: tuple[Mat, ...]        # rotation of link frame k in the base frame
    p: tuple[Mat, ...]        # origin of link frame k [m]
    axes: tuple[Mat, ...]     # joint axis z_i in the base frame
    points: tuple[Mat, ...]   # origin o_i of joint frame i (on the axis) [m]
    S: tuple[Mat, ...]        # spatial motion vector [w; v_O] of joint i
    V: tuple[Mat, ...]        # spatial velocity of link k
    Sdot: tuple[Mat, ...]     # dS_i/dt = V_i x S_i
    fk: Mat                   # 4x4 tip pose
    J: Mat                    # 6 x n geometric Jacobian, rows [v_tip; w]
    Jdot: Mat                 # dJ/dt along qd
    trig: tuple[tuple[sp.Expr, sp.Expr], ...] = ()  # (cos q_i, sin q_i); (1, 0) if prismatic
    local: "Coordinates | None" = None  # the same in link frame 1's axes (for the dynamics)
    J_local: Mat | None = None  # J again, formed in link frame 1's axes and rotated to the base
    shifted: tuple[tuple[int, tuple[sp.Expr, sp.Expr]], ...] = ()  # (i, (cos, sin) of q_i +
                                  # the fixed rotation about joint i's axis folded into it)
    Jdot_local: Mat | None = None  # Jdot and fk again, like J_local
    fk_local: Mat | None = None
    frames: tuple[JointFrame, ...] = ()  # per joint, as _link_frames bound them (jacobian_from_tip)
    frames_local: tuple[JointFrame, ...] = ()  # the same in link frame 1's axes, joints 2..n
    reframed: bool = False  # chain is frames.reframed of the chain given (other link frames)

    @property
    def n(self) -> int:
        return self.chain.n


# A joint frame's rotation R_j (axes before the joint's motion), the fixed rotation Rf from the
# previous link frame to it and the (cos, sin) of the joint's rotation.
JointFrame = tuple[sp.Matrix, sp.Matrix, tuple[sp.Expr, sp.Expr]]


def joint_motion(joint: Joint, cs: tuple[sp.Expr, sp.Expr], q: sp.Symbol, pf: _ParamFactory
                 ) -> tuple[sp.Matrix, sp.Matrix]:
    """Rotation and translation from a joint frame to its link frame: the joint's own motion
    (about its axis by the angle whose cos and sin are ``cs``, or along it by ``q``) followed by
    its ``post`` transform; expanded."""
    Rpost, ppost = fixed_transform(joint.post, pf)
    if joint.kind == "revolute":
        Rq = rodrigues(joint.axis, *cs)
        return mm(Rq, Rpost).applyfunc(sp.expand), mm(Rq, ppost).applyfunc(sp.expand)
    return Rpost, sp.Matrix([exact(a) for a in joint.axis]) * q + ppost


def columns_from_tip(chain: Chain, axes: list[sp.Matrix], legs: list[tuple[sp.Matrix, sp.Matrix]],
                     arm: sp.Matrix, b: ProgramBuilder) -> sp.Matrix:
    """J's columns [z_i x (p_e - o_i); z_i] (revolute) or [z_i; 0] (prismatic), in the axes of
    ``axes``, from the arm p_e - o_n and the legs (p_{i-1} -> o_i, o_i -> p_i) of
    _link_frames: the arms accumulate from the tip, so the points o_i are not needed."""
    cols: list[sp.Matrix] = [sp.Matrix()] * chain.n
    for i in reversed(range(chain.n)):
        z = axes[i]
        if chain.joints[i].kind == "revolute":
            cols[i] = sp.Matrix.vstack(b.let_matrix(cross(z, arm)), z)
        else:
            cols[i] = sp.Matrix.vstack(z, sp.zeros(3, 1))
        if i:
            arm = b.let_matrix(arm + legs[i][0] + legs[i - 1][1])
    return sp.Matrix.hstack(*cols)


def _link_frames(chain: Chain, pf: _ParamFactory, b: ProgramBuilder, q: tuple[sp.Symbol, ...],
                 trig: list[tuple[sp.Expr, sp.Expr]], shifted: dict[int, tuple[sp.Expr, sp.Expr]],
                 first: int, R_prev: sp.Matrix, p_prev: sp.Matrix,
                 legs: list[tuple[sp.Matrix, sp.Matrix]] | None = None,
                 frames: list[JointFrame] | None = None
                 ) -> tuple[list[Mat], list[Mat], list[Mat], list[Mat], list[Mat]]:
    """Rotations R_k, origins p_k, axes z_i, points o_i and motion vectors S_i of joints
    ``first``..n, from the pose (R_prev, p_prev) of link frame ``first - 1``; appends to
    ``trig`` the (cos q_i, sin q_i) it binds (when trig does not hold them yet).

    A fixed rotation by alpha about the joint's own axis (UR-like arms: rpy (0, pi/2, 0)
    before a y axis) is folded into the joint's angle: ``shifted[i]`` holds cos and sin of
    q_i + alpha (bound once, shared by every pass and by joint_steps). ``legs`` (if given)
    receives per joint the displacements p_{i-1} -> o_i and o_i -> p_i; ``frames`` (if given)
    its JointFrame.
    """
    Rs, ps, axes, points, S = [], [], [], [], []
    for i in range(first, chain.n):
        joint = chain.joints[i]
        Rf, pfix = fixed_transform(joint.origin, pf)
        if joint.kind == "revolute" and i >= len(trig):
            trig.append((b.let(sp.cos(q[i]), f"c{i + 1}"), b.let(sp.sin(q[i]), f"s{i + 1}")))
        elif i >= len(trig):
            trig.append((sp.Integer(1), sp.Integer(0)))
        cs = trig[i]
        Rf, alpha = _fold(joint, Rf, pf)
        if alpha is not None:
            if i not in shifted:
                shifted[i] = _shifted_trig(q[i], alpha, trig[i], b)
            cs = shifted[i]
        R_j = b.let_matrix(mm(R_prev, Rf))
        fix = b.let_matrix(mm(R_prev, pfix))                  # p_{i-1} -> o_i
        o = b.let_matrix(p_prev + fix)
        local_R, local_p = joint_motion(joint, cs, q[i], pf)
        R_k = b.let_matrix(mm(R_j, local_R).applyfunc(sp.expand))
        seg = b.let_matrix(mm(R_j, local_p).applyfunc(sp.expand))   # o_i -> p_i
        p_k = b.let_matrix(o + seg)
        if legs is not None:
            legs.append((fix, seg))
        if frames is not None:
            frames.append((R_j, Rf, cs))
        z = b.let_matrix(mm(R_j, sp.Matrix([exact(a) for a in joint.axis])))
        Rs.append(Mat(R_k)); ps.append(Mat(p_k)); axes.append(Mat(z)); points.append(Mat(o))
        S.append(Mat(_motion_vector(joint.kind, z, o, b)))
        R_prev, p_prev = R_k, p_k
    return Rs, ps, axes, points, S


def _motion_vector(kind: str, z: sp.Matrix, o: sp.Matrix, b: ProgramBuilder) -> sp.Matrix:
    """[z; o x z] of a revolute joint, [0; z] of a prismatic one."""
    if kind == "revolute":
        return sp.Matrix.vstack(z, b.let_matrix(cross(o, z)))
    return sp.Matrix.vstack(sp.zeros(3, 1), z)


def _velocities(S: list[Mat], qd: tuple[sp.Symbol, ...], b: ProgramBuilder
                ) -> tuple[list[Mat], list[Mat]]:
    """Spatial velocities V_k = sum_{i<=k} S_i qd_i and dS_i/dt = V_i x S_i."""
    V, Sdot = [], []
    v = sp.zeros(6, 1)
    for Si, qdi in zip(S, qd):
        v = b.let_matrix(v + sp.Matrix(Si) * qdi)
        V.append(Mat(v))
        Sdot.append(Mat(b.let_matrix(motion_cross(v, sp.Matrix(Si)))))
    return V, Sdot


def _link1_coordinates(chain: Chain, pf: _ParamFactory, b: ProgramBuilder, q: tuple[sp.Symbol, ...],
                       qd: tuple[sp.Symbol, ...], trig: list[tuple[sp.Expr, sp.Expr]],
                       shifted: dict[int, tuple[sp.Expr, sp.Expr]], R1: Mat, p1: Mat,
                       frames: list[JointFrame] | None = None) -> "Coordinates":
    """The base-frame quantities of the dynamics in the axes of link frame 1 (pose R1, p1).

    Joint 1's motion vector is a constant there and q_1 drops out of every link pose, so the
    composite bodies of C take far fewer operations; C and M are scalars built from covariant
    products (cross products, inertias applied, dot products), the same in any axes.
    """
    joint = chain.joints[0]
    Rpost, ppost = fixed_transform(joint.post, pf)
    z = mm(Rpost.T, sp.Matrix([exact(a) for a in joint.axis]))
    o = -mm(Rpost.T, ppost)
    Rs, ps, _, points, S = _link_frames(chain, pf, b, q, trig, shifted, 1, sp.eye(3), sp.zeros(3, 1),
                                        frames=frames)
    S = [Mat(_motion_vector(joint.kind, z, o, b))] + S
    V, Sdot = _velocities(S, qd, b)
    return Coordinates(R1, p1, tuple([Mat(sp.eye(3))] + Rs), tuple([Mat(sp.zeros(3, 1))] + ps),
                       tuple([Mat(o)] + points), tuple(S), tuple(V), tuple(Sdot))


def _kinematics_via_link1(chain: Chain, loc: "Coordinates", tool: tuple[sp.Matrix, sp.Matrix],
                          b: ProgramBuilder) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """J, Jdot and fk formed in link frame 1's axes, then rotated to the base: q_1 stays out
    of the chain's products (fewer operations on arms whose later axes are parallel), and
    ``all`` shares them with the dynamics, which use the same axes. Every quantity there is a
    base-frame one in other axes (the time derivatives are V x S, not derivatives of
    coordinates), so one rotation by R0 maps each column back."""
    Rt, pt = tool
    R0, p0 = sp.Matrix(loc.R0), sp.Matrix(loc.p0)
    p_e = b.let_matrix(sp.Matrix(loc.p[-1]) + mm(sp.Matrix(loc.R[-1]), pt))
    Vn = sp.Matrix(loc.V[-1])
    pdot_e = b.let_matrix(Vn[3:, 0] + cross(Vn[:3, 0], p_e))
    cols, dcols = [], []
    for joint, Si, Sd, o in zip(chain.joints, loc.S, loc.Sdot, loc.points):
        w, v0 = sp.Matrix(Si)[:3, 0], sp.Matrix(Si)[3:, 0]
        dw, dv0 = sp.Matrix(Sd)[:3, 0], sp.Matrix(Sd)[3:, 0]
        v = b.let_matrix(cross(w, p_e - sp.Matrix(o))) if joint.kind == "revolute" else v0
        dv = b.let_matrix(dv0 + cross(dw, p_e) + cross(w, pdot_e))
        cols.append(sp.Matrix.vstack(b.let_matrix(mm(R0, v)), b.let_matrix(mm(R0, w))))
        dcols.append(sp.Matrix.vstack(b.let_matrix(mm(R0, dv)), b.let_matrix(mm(R0, dw))))
    R_e = mm(R0, mm(sp.Matrix(loc.R[-1]), Rt))
    fk = sp.Matrix.vstack(sp.Matrix.hstack(R_e, p0 + mm(R0, p_e)), sp.Matrix([[0, 0, 0, 1]]))
    return sp.Matrix.hstack(*cols), sp.Matrix.hstack(*dcols), fk


def _jacobian_from_tip(chain: Chain, pf: _ParamFactory, b: ProgramBuilder, q: tuple[sp.Symbol, ...],
                       frames: list[JointFrame], axes: list[sp.Matrix], outer: list[sp.Matrix | None],
                       tool: tuple[sp.Matrix, sp.Matrix]) -> sp.Matrix:
    """J with each arm p_e - o_i in joint i's own axes, accumulated from the tip.

    The arm u_i (tip minus o_i, in the axes of joint frame i after its motion) follows from
    u_{i+1} through the fixed transforms between the joints and one rotation by q_{i+1}:
    u_i = ppost_i + Rpost_i (pfix_{i+1} + Rf_{i+1} Rq_{i+1} u_{i+1}). It needs no link pose,
    so it runs from the tip while the rotations R_j run from the base, and each column is one
    product at the end: z_i x (p_e - o_i) = R_j (a_i x Rq_i u_i). ``frames`` holds per joint
    (R_j, Rf, cos/sin) as _link_frames bound them, ``axes`` the angular rows (z_i of a
    revolute joint, zero of a prismatic one), ``outer`` a
    rotation applied to a column's linear part (None: it is in the base's axes already).
    """
    n = chain.n
    rest = tool[1]
    cols: list[sp.Matrix] = [sp.Matrix()] * n
    for i in reversed(range(n)):
        joint = chain.joints[i]
        R_j, Rf, cs = frames[i]
        Rpost, ppost = fixed_transform(joint.post, pf)
        a = sp.Matrix([exact(v) for v in joint.axis])
        u = ppost + mm(Rpost, rest)
        if joint.kind == "revolute":
            u = b.let_matrix(u.applyfunc(sp.expand))
            y = b.let_matrix(mm(rodrigues(joint.axis, *cs), u).applyfunc(sp.expand))
            v = mm(R_j, cross(a, y)).applyfunc(sp.expand)
        else:
            y = b.let_matrix((u + a * q[i]).applyfunc(sp.expand))
            v = mm(R_j, a)
        if outer[i] is not None:
            v = mm(outer[i], b.let_matrix(v)).applyfunc(sp.expand)
        cols[i] = sp.Matrix.vstack(b.let_matrix(v), sp.Matrix(axes[i]))
        _, pfix = fixed_transform(joint.origin, pf)
        rest = pfix + mm(Rf, y)
    return sp.Matrix.hstack(*cols)


def jacobian_from_tip(kin: Kinematics) -> tuple[Program, tuple[Mat, Mat]]:
    """J with the arms from the tip (_jacobian_from_tip), in the base's axes and in link frame 1's,
    and the assignments they add after the kinematics' program.

    Built on demand (the emitted functions choose among J's forms; the symbolic derivations do
    not need them), in a program of its own (names t<k>) so that the dynamics' bindings keep
    their names: SymPy orders a sum's terms by them, and the order decides what CasADi's cse
    finds in the dynamics."""
    chain, n = kin.chain, kin.n
    pf = _ParamFactory(kin.parameters.symbolic)
    pf.values.update(dict(kin.parameters.values))
    tool = fixed_transform(chain.tool, pf)
    tb = ProgramBuilder(kin.program, prefix="t")
    base = _jacobian_from_tip(chain, pf, tb, kin.q, list(kin.frames),
                              [sp.Matrix(Si)[:3, 0] for Si in kin.S], [None] * n, tool)
    J_local = sp.Matrix(kin.J_local)
    local = _jacobian_from_tip(chain, pf, tb, kin.q, list(kin.frames[:1] + kin.frames_local),
                               [J_local[3:, i] for i in range(n)],
                               [None] + [sp.Matrix(kin.local.R0)] * (n - 1), tool)
    return Program(tb.freeze().assignments[len(kin.program.assignments):]), (Mat(base), Mat(local))


@dataclass(frozen=True)
class Coordinates:
    """Link poses, motion vectors and velocities in the axes of a frame at pose (R0, p0) in the
    base frame: a point x there is p0 + R0 x in base coordinates."""

    R0: Mat
    p0: Mat
    R: tuple[Mat, ...]
    p: tuple[Mat, ...]
    points: tuple[Mat, ...]
    S: tuple[Mat, ...]
    V: tuple[Mat, ...]
    Sdot: tuple[Mat, ...]


def kinematics(chain: Chain, symbolic: bool = False, reframe: bool = True) -> Kinematics:
    """Link poses, joint motion vectors, velocities, tip pose, J and Jdot of ``chain``.

    symbolic: DH lengths (named steps) become symbols; otherwise every parameter is a number.
    reframe: a numeric derivation whose chain's frames are not minimal works in the modified DH
    frames of frames.reframed (frames.derivation_chain: fewer operations, the same outputs to
    rounding); False keeps the chain's own link frames, in which its standard inertial
    parameters are defined (the regressor's derivation).
    """
    given = chain
    if reframe and not symbolic:
        chain = derivation_chain(chain)
    n = chain.n
    q = tuple(sp.Symbol(f"q{i + 1}", real=True) for i in range(n))
    qd = tuple(sp.Symbol(f"qd{i + 1}", real=True) for i in range(n))
    pf = _ParamFactory(symbolic)
    b = ProgramBuilder()
    trig: list[tuple[sp.Expr, sp.Expr]] = []
    shifted: dict[int, tuple[sp.Expr, sp.Expr]] = {}
    legs: list[tuple[sp.Matrix, sp.Matrix]] = []
    frames: list[JointFrame] = []
    frames_local: list[JointFrame] = []
    Rs, ps, axes, points, S = _link_frames(chain, pf, b, q, trig, shifted, 0, sp.eye(3),
                                           sp.zeros(3, 1), legs, frames)
    R_prev, p_prev = sp.Matrix(Rs[-1]), sp.Matrix(ps[-1])
    V, Sdot = _velocities(S, qd, b)
    local = _link1_coordinates(chain, pf, b, q, qd, trig, shifted, Rs[0], ps[0], frames_local)

    # Tip pose, J (linear rows: velocity of the tip origin) and Jdot.
    Rt, pt = fixed_transform(chain.tool, pf)
    R_e = b.let_matrix(mm(R_prev, Rt))
    p_e = b.let_matrix(p_prev + mm(R_prev, pt))
    dcols = []
    Jm = columns_from_tip(chain, [sp.Matrix(z) for z in axes], legs,
                          b.let_matrix(legs[-1][1] + mm(R_prev, pt)), b)
    Vn = sp.Matrix(V[-1])
    pdot_e = b.let_matrix(Vn[3:, 0] + cross(Vn[:3, 0], p_e))     # J_v qd from the tip's twist
    for i in range(n):
        w, dw, dv0 = sp.Matrix(S[i])[:3, 0], sp.Matrix(Sdot[i])[:3, 0], sp.Matrix(Sdot[i])[3:, 0]
        dcols.append(sp.Matrix.vstack(b.let_matrix(dv0 + cross(dw, p_e) + cross(w, pdot_e)), dw))
    fk = sp.Matrix.vstack(sp.Matrix.hstack(R_e, p_e), sp.Matrix([[0, 0, 0, 1]]))
    J_local, Jdot_local, fk_local = _kinematics_via_link1(chain, local, (Rt, pt), b)
    params = Parameters(symbolic, tuple(pf.values.items()))
    return Kinematics(chain, params, q, qd, b.freeze(), tuple(Rs), tuple(ps), tuple(axes),
                      tuple(points), tuple(S), tuple(V), tuple(Sdot), Mat(fk), Mat(Jm),
                      Mat(sp.Matrix.hstack(*dcols)), tuple(trig), local, Mat(J_local),
                      tuple(sorted(shifted.items())), Mat(Jdot_local), Mat(fk_local),
                      tuple(frames), tuple(frames_local), chain is not given)


# ---------------------------------------------------------------------------------------------
# Dynamics


@dataclass(frozen=True)
class Dynamics:
    """M, C, G, the rigid-body inverse dynamics and each link's energies, over the program of
    the kinematics. A half derived alone (dynamics(part=...)) leaves the other half's matrices
    None and its tuples empty."""

    kinematics: Kinematics
    parameters: Parameters
    program: Program
    M: Mat                        # mass matrix (n x n) [kg m^2, kg m, kg], composite rigid bodies
    C: Mat                        # Coriolis matrix (n x n), Christoffel form
    G: Mat                        # gravity torques (n x 1) [N m or N]
    com: tuple[Mat, ...]          # centre of mass of each link in the base frame [m]
    kinetic: tuple[sp.Expr, ...]  # T_k = 1/2 V_k . I_k V_k  [J]
    potential: tuple[sp.Expr, ...]  # V_k = -m_k g . c_k  [J]
    gravity: Mat                  # gravity vector in the base frame [m/s^2]
    qdd: tuple[sp.Symbol, ...]    # joint accelerations of rigid_tau
    rigid_tau: Mat                # rigid-body M qdd + C qd + G (n x 1) by Newton-Euler; no
                                  # armature or friction (joint_law.py adds them)
    M_shared: Mat                 # M again, as S_i . Ic_j S_j over the base-frame composite
                                  # bodies of C: cheaper where C is computed anyway (all)
    G_shared: Mat                 # G again, as -S_i . [hc_i x g; mc_i g] over those bodies (all)
    rhs: tuple[sp.Symbol, ...] = ()   # the right-hand side b of (M + diag(armature)) qdd = b
    qdd_articulated: Mat | None = None  # that qdd by articulated bodies (O(n)), over rhs;
                                        # numeric derivations only


@dataclass(frozen=True)
class _WorldBody:
    """One link in base-frame coordinates: its spatial inertia, the rate of change of that
    inertia (a zero-mass spatial inertia), its momentum I_k V_k, centre of mass, energies."""

    inertia: Inertia
    rate: Inertia
    momentum: sp.Matrix
    com: Mat
    kinetic: sp.Expr
    potential: sp.Expr


def _link_inertia(link: Inertial, index: int, pf: _ParamFactory, standard: bool) -> Inertia:
    """Spatial inertia of a link about its link frame's origin, in link-frame axes.

    standard: the 10 standard parameters as symbols (parameters.py); otherwise mass, centre of
    mass and inertia about it as numbers (or named symbols for the LaTeX document).
    """
    if standard:
        m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = pf.standard(link, index)
        Io = sp.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        return Inertia(m, sp.Matrix([hx, hy, hz]), Io)
    m, com, Ic = _com_inertial(link, index, pf)
    return Inertia(m, m * com, Ic + m * (dot(com, com) * sp.eye(3) - mm(com, com.T)))


def _com_inertial(link: Inertial, index: int, pf: _ParamFactory) -> tuple[sp.Expr, sp.Matrix, sp.Matrix]:
    """Mass [kg], centre of mass [m] and inertia about it [kg m^2], link-frame axes."""
    m = pf.value(link.mass, f"m_{index}")
    com = sp.Matrix([pf.value(v, f"c_{index}{ax}") for v, ax in zip(link.com, "xyz")])
    ixx, ixy, ixz, iyy, iyz, izz = (pf.value(v, f"I_{index}{nm}") for v, nm in
                                    zip(link.inertia, ("xx", "xy", "xz", "yy", "yz", "zz")))
    return m, com, sp.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def _world_body(kin: Kinematics, k: int, pf: _ParamFactory, standard: bool, g: sp.Matrix,
                b: ProgramBuilder) -> _WorldBody:
    """Link k's inertia, its rate of change, momentum and energies in the base frame, in the
    axes of kin.local (g is gravity in those axes); com is in base coordinates."""
    link, loc = kin.chain.links[k], kin.local
    R, p, Vk = sp.Matrix(loc.R[k]), sp.Matrix(loc.p[k]), sp.Matrix(loc.V[k])
    R0, p0 = sp.Matrix(loc.R0), sp.Matrix(loc.p0)
    g0 = mm(R0, g)                                # gravity in base coordinates
    w, v0 = Vk[:3, 0], Vk[3:, 0]
    W = sp.Matrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    if standard:
        # Linear in (m, hl = m c_l, Io about the link origin): hr = R hl, h = m p + hr,
        # Ibar = R Io R^T + m (p.p 1 - p p^T) + 2 p.hr 1 - p hr^T - hr p^T;
        # dh = m v0 + w x h, dIbar = [w]x Ibar - Ibar [w]x + 2 h.v0 1 - v0 h^T - h v0^T.
        local = _link_inertia(link, k + 1, pf, True)
        m = local.m
        hr = b.let_matrix(mm(R, local.h))
        RI = b.let_matrix(mm(R, local.Ibar).applyfunc(sp.expand))
        h = b.let_matrix(m * p + hr)
        Ibar = _sym(b, mm(RI, R.T) + m * (dot(p, p) * sp.eye(3) - mm(p, p.T))
                    + 2 * dot(p, hr) * sp.eye(3) - mm(p, hr.T) - mm(hr, p.T))
        com = Mat(p0 + mm(R0, h) / m)             # for reading only; not in the program
        WI = b.let_matrix(mm(W, Ibar))
        dh = b.let_matrix(m * v0 + cross(w, h))
        dIbar = _sym(b, WI + WI.T + 2 * dot(h, v0) * sp.eye(3) - mm(v0, h.T) - mm(h, v0.T))
        pot = -dot(g, h) - m * dot(g0, p0)
    else:
        m, com_l, Ic = _com_inertial(link, k + 1, pf)
        c = b.let_matrix(p + mm(R, com_l))
        com = Mat(p0 + mm(R0, c))                 # for reading only; not in the program
        RI = b.let_matrix(mm(R, Ic).applyfunc(sp.expand))
        Iw = _sym(b, mm(RI, R.T))                                        # about the COM
        h = b.let_matrix(m * c)
        Ibar = _sym(b, Iw + m * (dot(c, c) * sp.eye(3) - mm(c, c.T)))    # about the origin
        # Rate of change of the inertia (zero-mass spatial inertia): dh = m dc,
        # dIbar = [w]x Iw - Iw [w]x + m (2 c.dc 1 - dc c^T - c dc^T).
        dc = b.let_matrix(v0 + cross(w, c))
        WI = b.let_matrix(mm(W, Iw))
        dIbar = _sym(b, WI + WI.T + m * (2 * dot(c, dc) * sp.eye(3) - mm(dc, c.T) - mm(c, dc.T)))
        dh = b.let_matrix(m * dc)
        pot = -m * (dot(g, c) + dot(g0, p0))
    body = Inertia(m, h, Ibar)
    mom = b.let_matrix(body.apply(Vk))
    return _WorldBody(body, Inertia(sp.Integer(0), dh, dIbar), mom, com,
                      b.let(dot(Vk, mom) / 2), b.let(pot))


def _world_composites(bodies: list[_WorldBody], b: ProgramBuilder
                      ) -> tuple[list[Inertia], list[Inertia], list[sp.Matrix]]:
    """Composite inertias Ic_j, their rates dIc_j/dt and momenta hc_j (bodies j..n, base frame)."""
    n = len(bodies)
    comp, dcomp, hcomp = [b_.inertia for b_ in bodies], [b_.rate for b_ in bodies], \
        [b_.momentum for b_ in bodies]
    for k in reversed(range(n - 1)):
        comp[k] = bodies[k].inertia.plus(comp[k + 1], b)
        dcomp[k] = bodies[k].rate.plus(dcomp[k + 1], b)
        hcomp[k] = b.let_matrix(hcomp[k] + hcomp[k + 1])
    return comp, dcomp, hcomp


def _gravity_torques(kin: Kinematics, comp: list[Inertia], g: sp.Matrix, b: ProgramBuilder) -> sp.Matrix:
    """G_i = -S_i . [hc_i x g; mc_i g] over the composite bodies beyond joint i."""
    G = sp.zeros(kin.n, 1)
    for i in range(kin.n):
        wrench = sp.Matrix.vstack(cross(comp[i].h, g), comp[i].m * g)
        G[i] = b.let(-dot(sp.Matrix(kin.local.S[i]), wrench))
    return G


def _christoffel(kin: Kinematics, comp: list[Inertia], dcomp: list[Inertia],
                 hcomp: list[sp.Matrix], b: ProgramBuilder) -> tuple[sp.Matrix, sp.Matrix]:
    """C in Christoffel form over composite bodies (module docstring), and M_ij = S_i . Ic_j S_j
    from the same momenta Ic_j S_j."""
    n = kin.n
    S = [sp.Matrix(s) for s in kin.local.S]
    Sd = [sp.Matrix(s) for s in kin.local.Sdot]
    C, M = sp.zeros(n, n), sp.zeros(n, n)
    for j in range(n):
        F = b.let_matrix(comp[j].apply(S[j]))                  # Ic_j S_j
        for i in range(j + 1):
            M[i, j] = M[j, i] = b.bind(dot(S[i], F))
        U = dcomp[j].apply(S[j])                               # dIc_j/dt S_j
        Wf = force_cross(S[j], hcomp[j])                       # S_j x* hc_j
        P = b.let_matrix(comp[j].apply(Sd[j]) + (U + Wf) / 2)   # Ic_j dS_j + Bc_j S_j
        Q = b.let_matrix((U - Wf) / 2)                          # Bc_j^T S_j
        for i in range(j + 1):
            C[i, j] = b.let(dot(S[i], P))
            if i < j:
                C[j, i] = b.let(dot(F, Sd[i]) + dot(Q, S[i]))
    return C, M


# Forward dynamics by articulated bodies (O(n)) is derived from this many joints on; the emitter
# keeps it where it takes fewer operations than the L D L^T solve of M (O(n^3)). Measured on
# the synthetic chains of bench/scaling.py (articulated bodies against the solve): chain8 1842
# against 1678 operations, chain9 2116 against 2073, chain10 2468 against 2505, chain20 5597
# against 9548; on the 6- and 7-joint arms the solve is cheaper by 6-12 %. Below the threshold
# it is not derived at all, so that those arms keep their derivation time.
ARTICULATED_MIN_JOINTS = 9


def joint_steps(kin: Kinematics, pf: _ParamFactory, b: ProgramBuilder) -> list[JointStep]:
    """The transforms from joint frame k-1 (the base for k = 0) to joint frame k.

    A fixed rotation about the joint's own axis (UR-like arms: rpy (0, pi/2, 0) before a y
    axis) is folded into the joint's angle, so that the fixed part is a pure translation.
    """
    steps, before = [], ()
    for k, joint in enumerate(kin.chain.joints):
        R, r = fixed_transform(before + joint.origin, pf)
        axis = sp.Matrix([exact(a) for a in joint.axis])
        if joint.kind == "revolute":
            c, s = kin.trig[k]
            R, alpha = _fold(replace(joint, origin=before + joint.origin), R, pf)
            if alpha is not None:
                folded = dict(kin.shifted)
                c, s = folded[k] if not before and k in folded else _shifted_trig(kin.q[k], alpha, (c, s), b)
            motion = Transform(rodrigues(joint.axis, c, s), sp.zeros(3, 1))
            sk = sp.Matrix.vstack(axis, sp.zeros(3, 1))
        else:
            motion = Transform(sp.eye(3), axis * kin.q[k])
            sk = sp.Matrix.vstack(sp.zeros(3, 1), axis)
        steps.append(JointStep(Transform(R, r), motion, sk))
        before = joint.post
    return steps


def _fold(joint: Joint, Rf: sp.Matrix, pf: _ParamFactory) -> tuple[sp.Matrix, float | None]:
    """The fixed rotation ``Rf`` of a revolute joint's origin with its part about the joint's own
    axis taken out, and that part's angle (None: nothing to fold), which the joint's angle
    absorbs (it commutes with the joint's rotation).

    Rotations about the axis's coordinate axis at the end of the origin's steps come off by
    steps, so that the rest keeps its exact zeros (frames.reframed ends every origin so); else
    the whole of Rf is folded when it is a rotation about the axis.
    """
    if pf.symbolic or joint.kind != "revolute":
        return Rf, None
    tail = axis_tail(joint.origin, joint.axis)
    if tail is not None:
        return fixed_transform(tail[0], pf)[0], tail[1]
    alpha = _angle_about(Rf, joint.axis)
    return (Rf, None) if alpha is None else (sp.eye(3), alpha)


def _angle_about(R: sp.Matrix, axis: tuple[float, float, float]) -> float | None:
    """The angle [rad] of a numeric rotation R about ``axis``, if R is one (and not 1), else None."""
    Rn = np.array(R.tolist(), dtype=float)
    a = np.asarray(axis, dtype=float)
    if np.allclose(Rn, np.eye(3), atol=0.0, rtol=0.0):
        return None
    c = (np.trace(Rn) - 1.0) / 2.0
    s = float(a @ np.array([Rn[2, 1] - Rn[1, 2], Rn[0, 2] - Rn[2, 0], Rn[1, 0] - Rn[0, 1]])) / 2.0
    alpha = float(np.arctan2(s, c))
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    if np.abs(np.eye(3) + np.sin(alpha) * K + (1 - np.cos(alpha)) * (K @ K) - Rn).max() > 1e-15:
        return None
    return alpha


def _shifted_trig(q: sp.Symbol, alpha: float, trig: tuple[sp.Expr, sp.Expr],
                  b: ProgramBuilder) -> tuple[sp.Expr, sp.Expr]:
    """cos and sin of q + alpha, bound in the program; from trig = (cos q, sin q) at quarter
    turns."""
    k = quarter_turns(alpha)
    if k is not None:
        c, s = trig
        return ((c, s), (-s, c), (-c, -s), (s, -c))[k % 4]
    angle = q + sp.Float(alpha, 17)
    return b.let(sp.cos(angle)), b.let(sp.sin(angle))


def joint_frame_bodies(kin: Kinematics, pf: _ParamFactory, standard: bool,
                       b: ProgramBuilder) -> list[Inertia]:
    """Each link's spatial inertia in its joint frame (constants with numeric parameters)."""
    bodies = []
    for k, (joint, link) in enumerate(zip(kin.chain.joints, kin.chain.links)):
        local = _link_inertia(link, k + 1, pf, standard)
        R, r = fixed_transform(joint.post, pf)
        body = Transform(R, r).inertia_to_parent(local, b)
        if not standard:
            # centre of mass and inertia about it, exact (zeros kept), for Newton-Euler
            _, com, Ic = _com_inertial(link, k + 1, pf)
            body = replace(body, com=sp.Matrix(r + mm(R, com)).applyfunc(sp.expand),
                           Icom=mm(mm(R, Ic), R.T).applyfunc(sp.expand))
        bodies.append(body)
    return bodies


# The two halves of dynamics(), each over its own program builder started from the kinematics'
# program: "world" (C, G and M again from the base-frame composite bodies, the energies) and
# "joint" (M, G, the Newton-Euler torques and articulated bodies in joint frames). Neither uses
# the other's quantities, so a build derives them in two processes at once (build.py); the joint
# half names its quantities y_k, so that both halves name them alike however they are run.
PARTS = ("world", "joint")


def dynamics(kin: Kinematics, standard_parameters: bool = False,
             part: str | None = None) -> Dynamics:
    """M, C (Christoffel form), G and the rigid-body inverse dynamics of the kinematics' chain.

    M and the inverse dynamics come from the local-frame recursions (recursions.py); C, G and
    the energies from the base-frame composite bodies (module docstring).
    standard_parameters: every link inertial enters as its 10 standard parameters (m, h = m c
    and the inertia about the link origin, parameters.py) as symbols, so that M, C, G and the
    torques are linear in them (the regressor's derivation, regressor.py).
    part: "world" or "joint" (PARTS) derives that half only; the other half's fields are None
    and the program holds the kinematics and that half.
    """
    if part not in (None, *PARTS):
        raise ValueError(f"part must be one of {PARTS} or None, not {part!r}")
    if standard_parameters and kin.reframed:
        raise ValueError("standard parameters are defined in the chain's own link frames: "
                         "derive the kinematics with reframe=False")
    n = kin.n
    pf = _ParamFactory(kin.parameters.symbolic)
    pf.values.update(dict(kin.parameters.values))
    g = _gravity(kin.chain, pf)
    qdd = tuple(sp.Symbol(f"qdd{i + 1}", real=True) for i in range(n))
    fields: dict[str, Any] = {}
    added: list[tuple[sp.Symbol, sp.Expr]] = []
    if part in (None, "world"):
        b = ProgramBuilder(kin.program)
        g1 = b.let_matrix(mm(sp.Matrix(kin.local.R0).T, g))     # gravity in link frame 1's axes
        world = [_world_body(kin, k, pf, standard_parameters, g1, b) for k in range(n)]
        comp, dcomp, hcomp = _world_composites(world, b)
        G_shared = _gravity_torques(kin, comp, g1, b)
        C, M_shared = _christoffel(kin, comp, dcomp, hcomp, b)
        fields.update(C=Mat(C), M_shared=Mat(M_shared), G_shared=Mat(G_shared),
                      com=tuple(w.com for w in world), kinetic=tuple(w.kinetic for w in world),
                      potential=tuple(w.potential for w in world))
        added += b.freeze().assignments[len(kin.program):]
    if part in (None, "joint"):
        b = ProgramBuilder(kin.program, prefix="y")
        steps = joint_steps(kin, pf, b)
        bodies = joint_frame_bodies(kin, pf, standard_parameters, b)
        M = mass_matrix(steps, bodies, b)
        G = gravity_torques(steps, bodies, g, b)
        # the bias C qd + G is tau at qdd = 0, set after translation (casadi_functions.bias_of):
        # a second pass here would cost sawyer's derivation 0.16 s for one operation more
        tau = newton_euler(steps, bodies, kin.qd, qdd, g, b)
        fields.update(M=Mat(M), G=Mat(G), rigid_tau=Mat(tau))
        if not (kin.parameters.symbolic or standard_parameters) and n >= ARTICULATED_MIN_JOINTS:
            rhs = tuple(sp.Symbol(f"rhs{i + 1}", real=True) for i in range(n))
            armature = [exact(j.armature) for j in kin.chain.joints]
            fields.update(rhs=rhs, qdd_articulated=Mat(articulated_forward(steps, bodies,
                                                                           armature, rhs, b)))
        added += b.freeze().assignments[len(kin.program):]
    if part == "world":
        fields.update(M=None, G=None, rigid_tau=None)
    if part == "joint":
        fields.update(C=None, M_shared=None, G_shared=None, com=(), kinetic=(), potential=())
    params = Parameters(kin.parameters.symbolic or standard_parameters, tuple(pf.values.items()))
    return Dynamics(kinematics=kin, parameters=params,
                    program=Program(kin.program.assignments + tuple(added)), gravity=Mat(g),
                    qdd=qdd, **fields)


def _gravity(chain: Chain, pf: _ParamFactory) -> sp.Matrix:
    """Gravity vector; with symbolic parameters an axis-aligned one becomes +-g along its axis."""
    gvec = np.array(chain.gravity, dtype=float)
    norm = float(np.linalg.norm(gvec))
    nz = np.flatnonzero(gvec)
    if pf.symbolic and len(nz) == 1:
        gs = pf.value(norm, "g")
        out = sp.zeros(3, 1)
        out[int(nz[0])] = gs * int(np.sign(gvec[nz[0]]))
        return out
    return sp.Matrix([exact(v) for v in gvec])


def derive(chain: Chain, symbolic: bool = False) -> Dynamics:
    """Kinematics and dynamics of ``chain`` in one call."""
    return dynamics(kinematics(chain, symbolic))
