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
  gives M_ij = S_i^T Ic_j S_j for i <= j.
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

* Inverse dynamics and the bias C qd + G also come by Newton-Euler over the same quantities,
  f_k = I_k a_k + V_k x* (I_k V_k), tau_i = S_i . sum_{k>=i} f_k, with the base accelerated by
  -g: about half the operations of M qdd + C qd + G, against which the check compares it.

The check stage and the tests verify all of this against finite differences of independently
computed kinematics and energies, and against Pinocchio.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from .description import Chain, Inertial
from .parameters import LINK_PARAMETERS, link_parameters
from .program import Program, ProgramBuilder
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
            p = p + R * e
        else:
            R = R * axis_rotation(s.kind[1], *trig_exact(s.value))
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


def cross(a: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    return sp.Matrix([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def dot(a: sp.Matrix, b: sp.Matrix) -> sp.Expr:
    return sum((x * y for x, y in zip(a, b)), sp.Integer(0))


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

    @property
    def n(self) -> int:
        return self.chain.n


def motion_cross(a: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    """Spatial motion cross product a x b, vectors [w; v]."""
    wa, va, wb, vb = a[:3, 0], a[3:, 0], b[:3, 0], b[3:, 0]
    return sp.Matrix.vstack(cross(wa, wb), cross(wa, vb) + cross(va, wb))


def force_cross(a: sp.Matrix, f: sp.Matrix) -> sp.Matrix:
    """Spatial force cross product a x* f, motion a = [w; v], force f = [n; f]."""
    wa, va, n, fl = a[:3, 0], a[3:, 0], f[:3, 0], f[3:, 0]
    return sp.Matrix.vstack(cross(wa, n) + cross(va, fl), cross(wa, fl))


def kinematics(chain: Chain, symbolic: bool = False) -> Kinematics:
    """Link poses, joint motion vectors, velocities, tip pose, J and Jdot of ``chain``.

    symbolic: DH lengths (named steps) become symbols; otherwise every parameter is a number.
    """
    n = chain.n
    q = tuple(sp.Symbol(f"q{i + 1}", real=True) for i in range(n))
    qd = tuple(sp.Symbol(f"qd{i + 1}", real=True) for i in range(n))
    pf = _ParamFactory(symbolic)
    b = ProgramBuilder()
    R_prev, p_prev = sp.eye(3), sp.zeros(3, 1)
    Rs, ps, axes, points, S = [], [], [], [], []
    for i, joint in enumerate(chain.joints):
        Rf, pfix = fixed_transform(joint.origin, pf)
        R_j = b.let_matrix(R_prev * Rf)
        o = b.let_matrix(p_prev + R_prev * pfix)
        Rpost, ppost = fixed_transform(joint.post, pf)
        if joint.kind == "revolute":
            s = b.let(sp.sin(q[i]), f"s{i + 1}")
            c = b.let(sp.cos(q[i]), f"c{i + 1}")
            Rq = rodrigues(joint.axis, c, s)
            local_R = (Rq * Rpost).applyfunc(sp.expand)
            local_p = (Rq * ppost).applyfunc(sp.expand)
        else:
            local_R = Rpost
            local_p = sp.Matrix([exact(a) for a in joint.axis]) * q[i] + ppost
        R_k = b.let_matrix((R_j * local_R).applyfunc(sp.expand))
        p_k = b.let_matrix(o + (R_j * local_p).applyfunc(sp.expand))
        z = b.let_matrix(R_j * sp.Matrix([exact(a) for a in joint.axis]))
        if joint.kind == "revolute":
            Si = sp.Matrix.vstack(z, b.let_matrix(cross(o, z)))
        else:
            Si = sp.Matrix.vstack(sp.zeros(3, 1), z)
        Rs.append(Mat(R_k)); ps.append(Mat(p_k)); axes.append(Mat(z)); points.append(Mat(o))
        S.append(Mat(Si))
        R_prev, p_prev = R_k, p_k

    # Spatial velocities and the time derivatives of the motion vectors.
    V, Sdot = [], []
    v = sp.zeros(6, 1)
    for i in range(n):
        v = b.let_matrix(v + sp.Matrix(S[i]) * qd[i])
        V.append(Mat(v))
        Sdot.append(Mat(b.let_matrix(motion_cross(v, sp.Matrix(S[i])))))

    # Tip pose, J (linear rows: velocity of the tip origin) and Jdot.
    Rt, pt = fixed_transform(chain.tool, pf)
    R_e = b.let_matrix(R_prev * Rt)
    p_e = b.let_matrix(p_prev + R_prev * pt)
    cols, dcols = [], []
    for i in range(n):
        w, v0 = sp.Matrix(S[i])[:3, 0], sp.Matrix(S[i])[3:, 0]
        cols.append(sp.Matrix.vstack(b.let_matrix(v0 + cross(w, p_e)), w))
    Jm = sp.Matrix.hstack(*cols)
    pdot_e = b.let_matrix(Jm[:3, :] * sp.Matrix(qd))
    for i in range(n):
        w, dw, dv0 = sp.Matrix(S[i])[:3, 0], sp.Matrix(Sdot[i])[:3, 0], sp.Matrix(Sdot[i])[3:, 0]
        dcols.append(sp.Matrix.vstack(b.let_matrix(dv0 + cross(dw, p_e) + cross(w, pdot_e)), dw))
    fk = sp.Matrix.vstack(sp.Matrix.hstack(R_e, p_e), sp.Matrix([[0, 0, 0, 1]]))
    params = Parameters(symbolic, tuple(pf.values.items()))
    return Kinematics(chain, params, q, qd, b.freeze(), tuple(Rs), tuple(ps), tuple(axes),
                      tuple(points), tuple(S), tuple(V), tuple(Sdot), Mat(fk), Mat(Jm),
                      Mat(sp.Matrix.hstack(*dcols)))


# ---------------------------------------------------------------------------------------------
# Dynamics


@dataclass(frozen=True)
class Dynamics:
    """M, C and G (and each link's energies) over the same program as the kinematics."""

    kinematics: Kinematics
    parameters: Parameters
    program: Program
    M: Mat
    C: Mat
    G: Mat
    com: tuple[Mat, ...]          # centre of mass of each link in the base frame [m]
    kinetic: tuple[sp.Expr, ...]  # T_k = 1/2 V_k . I_k V_k  [J]
    potential: tuple[sp.Expr, ...]  # V_k = -m_k g . c_k  [J]
    gravity: Mat                  # gravity vector in the base frame [m/s^2]
    qdd: tuple[sp.Symbol, ...] = ()   # joint accelerations of the Newton-Euler terms
    tau: Mat | None = None        # rigid-body inverse dynamics M qdd + C qd + G (Newton-Euler)
    bias: Mat | None = None       # C qd + G by Newton-Euler (tau at qdd = 0)


class _SpatialInertia:
    """World-frame spatial inertia (m, h = m c, Ibar about the origin), applied to motions."""

    def __init__(self, m: sp.Expr, h: sp.Matrix, Ibar: sp.Matrix) -> None:
        self.m, self.h, self.Ibar = m, h, Ibar

    def apply(self, s: sp.Matrix) -> sp.Matrix:
        w, v = s[:3, 0], s[3:, 0]
        top = self.Ibar * w + cross(self.h, v)
        bottom = self.m * v - cross(self.h, w)
        return sp.Matrix.vstack(top, bottom)

    def plus(self, other: "_SpatialInertia", b: ProgramBuilder) -> "_SpatialInertia":
        """The composite of two bodies, its 10 parameters bound in the program."""
        return _SpatialInertia(b.let(self.m + other.m), b.let_matrix(self.h + other.h),
                               b.let_matrix(self.Ibar + other.Ibar))


def dynamics(kin: Kinematics, standard_parameters: bool = False) -> Dynamics:
    """M, C (Christoffel form) and G of the kinematics' chain; see the module docstring.

    standard_parameters: every link inertial enters as its 10 standard parameters (m, h = m c
    and the inertia about the link origin, parameters.py) as symbols, so that M, C, G and tau
    are linear in them (the regressor's derivation, regressor.py).
    """
    chain, n = kin.chain, kin.n
    b = ProgramBuilder(kin.program)
    pf = _ParamFactory(kin.parameters.symbolic)
    pf.values.update(dict(kin.parameters.values))
    g = _gravity(chain, pf)

    bodies, dbodies, momenta, coms, kinetic, potential = [], [], [], [], [], []
    for k, link in enumerate(chain.links):
        i1 = k + 1
        R, p = sp.Matrix(kin.R[k]), sp.Matrix(kin.p[k])
        Vk = sp.Matrix(kin.V[k])
        w, v0 = Vk[:3, 0], Vk[3:, 0]
        W = sp.Matrix([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        if standard_parameters:
            # Linear in (m, hl = m c_l, Io about the link origin): hr = R hl, h = m p + hr,
            # Ibar = R Io R^T + m (p.p 1 - p p^T) + 2 p.hr 1 - p hr^T - hr p^T;
            # dh = m v0 + w x h, dIbar = [w]x Ibar - Ibar [w]x + 2 h.v0 1 - v0 h^T - h v0^T.
            m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = pf.standard(link, i1)
            Io = sp.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
            hr = b.let_matrix(R * sp.Matrix([hx, hy, hz]))
            RI = b.let_matrix((R * Io).applyfunc(sp.expand))
            h = b.let_matrix(m * p + hr)
            Ibar = _sym(b, RI * R.T + m * (dot(p, p) * sp.eye(3) - p * p.T)
                        + 2 * dot(p, hr) * sp.eye(3) - p * hr.T - hr * p.T)
            coms.append(Mat(h / m))                  # for reading only; not in the program
            WI = b.let_matrix(W * Ibar)
            dh = b.let_matrix(m * v0 + cross(w, h))
            dIbar = _sym(b, WI + WI.T + 2 * dot(h, v0) * sp.eye(3) - v0 * h.T - h * v0.T)
            pot = -dot(g, h)
        else:
            m = pf.value(link.mass, f"m_{i1}")
            com_l = sp.Matrix([pf.value(v, f"c_{i1}{ax}") for v, ax in zip(link.com, "xyz")])
            ixx, ixy, ixz, iyy, iyz, izz = (pf.value(v, f"I_{i1}{nm}") for v, nm in
                                            zip(link.inertia, ("xx", "xy", "xz", "yy", "yz", "zz")))
            Ic = sp.Matrix([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
            c = b.let_matrix(p + R * com_l)
            coms.append(Mat(c))
            RI = b.let_matrix((R * Ic).applyfunc(sp.expand))
            Iw = _sym(b, RI * R.T)                                        # about the COM
            h = b.let_matrix(m * c)
            Ibar = _sym(b, Iw + m * (dot(c, c) * sp.eye(3) - c * c.T))    # about the origin
            # Rate of change of the inertia (zero-mass spatial inertia): dh = m dc,
            # dIbar = [w]x Iw - Iw [w]x + m (2 c.dc 1 - dc c^T - c dc^T).
            dc = b.let_matrix(v0 + cross(w, c))
            WI = b.let_matrix(W * Iw)
            dIbar = _sym(b, WI + WI.T + m * (2 * dot(c, dc) * sp.eye(3) - dc * c.T - c * dc.T))
            dh = b.let_matrix(m * dc)
            pot = -m * dot(g, c)
        body = _SpatialInertia(m, h, Ibar)
        bodies.append(body)
        dbodies.append(_SpatialInertia(sp.Integer(0), dh, dIbar))
        mom = b.let_matrix(body.apply(Vk))
        momenta.append(mom)
        kinetic.append(b.let(dot(Vk, mom) / 2))
        potential.append(b.let(pot))

    # Composite bodies, from the tip down.
    comp: list[_SpatialInertia] = [None] * n  # type: ignore[list-item]
    dcomp: list[_SpatialInertia] = [None] * n  # type: ignore[list-item]
    hcomp: list[sp.Matrix] = [None] * n  # type: ignore[list-item]
    for k in reversed(range(n)):
        if k == n - 1:
            comp[k], dcomp[k], hcomp[k] = bodies[k], dbodies[k], momenta[k]
        else:
            comp[k] = bodies[k].plus(comp[k + 1], b)
            dcomp[k] = dbodies[k].plus(dcomp[k + 1], b)
            hcomp[k] = b.let_matrix(momenta[k] + hcomp[k + 1])

    S = [sp.Matrix(s) for s in kin.S]
    Sd = [sp.Matrix(s) for s in kin.Sdot]
    F = [b.let_matrix(comp[j].apply(S[j])) for j in range(n)]          # Ic_j S_j
    M = sp.zeros(n, n)
    for j in range(n):
        for i in range(j + 1):
            M[i, j] = M[j, i] = b.let(dot(S[i], F[j]))

    G = sp.zeros(n, 1)
    for i in range(n):
        wrench = sp.Matrix.vstack(cross(comp[i].h, g), comp[i].m * g)
        G[i] = b.let(-dot(S[i], wrench))

    C = sp.zeros(n, n)
    for j in range(n):
        U = dcomp[j].apply(S[j])                     # dIc_j/dt S_j
        Wf = force_cross(S[j], hcomp[j])             # S_j x* hc_j
        P = b.let_matrix(comp[j].apply(Sd[j]) + (U + Wf) / 2)   # Ic_j dS_j + Bc_j S_j
        Q = b.let_matrix((U - Wf) / 2)                           # Bc_j^T S_j
        for i in range(j + 1):
            C[i, j] = b.let(dot(S[i], P))
            if i < j:
                C[j, i] = b.let(dot(F[j], Sd[i]) + dot(Q, S[i]))

    # Inverse dynamics by Newton-Euler over the same quantities (far fewer operations than
    # M qdd + C qd + G; the check compares the two). In base coordinates the body equation is
    # f_k = I_k a_k + V_k x* (I_k V_k), with a_k = sum_{j<=k} S_j qdd_j + dS_j/dt qd_j and the
    # base accelerated by -g (Luh, Walker and Paul's trick) so that f_k includes gravity.
    qdd = tuple(sp.Symbol(f"qdd{i + 1}", real=True) for i in range(n))
    V = [sp.Matrix(v) for v in kin.V]

    def newton_euler(acc: tuple[sp.Expr, ...]) -> Mat:
        a = sp.Matrix.vstack(sp.zeros(3, 1), -g)
        forces = []
        for k in range(n):
            a = b.let_matrix(a + Sd[k] * kin.qd[k] + S[k] * acc[k])
            forces.append(b.let_matrix(bodies[k].apply(a) + force_cross(V[k], momenta[k])))
        tau, total = [sp.Integer(0)] * n, sp.zeros(6, 1)
        for k in reversed(range(n)):
            total = b.let_matrix(total + forces[k])
            tau[k] = b.let(dot(S[k], total))
        return Mat(tau)

    tau = newton_euler(qdd)
    bias = newton_euler((sp.Integer(0),) * n)
    params = Parameters(kin.parameters.symbolic or standard_parameters, tuple(pf.values.items()))
    return Dynamics(kin, params, b.freeze(), Mat(M), Mat(C), Mat(G), tuple(coms), tuple(kinetic),
                    tuple(potential), Mat(g), qdd, tau, bias)


def _sym(b: ProgramBuilder, m: sp.Matrix) -> sp.Matrix:
    """Bind the 6 distinct entries of a symmetric 3x3 matrix."""
    out = sp.zeros(3, 3)
    for i in range(3):
        for j in range(i, 3):
            out[i, j] = out[j, i] = b.let(sp.expand(m[i, j]))
    return out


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
