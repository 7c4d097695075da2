"""Local-frame recursions: M by composite rigid bodies, inverse dynamics by Newton-Euler.

Every body's quantities are expressed in its *joint frame* J_k: the frame after joint k's fixed
origin and its motion, before the fixed ``post`` steps to the link frame. There the joint's
motion subspace is a constant ``s_k`` (the joint axis, axis-aligned for almost every real arm,
so that ``s_k . f`` picks one component), the body's spatial inertia is a set of constant
numbers, and the transform from J_{k-1} to J_k is a constant transform (``post`` of joint k-1
then ``origin`` of joint k, exact zeros kept) followed by the joint's own rotation about its
axis (or translation along it). Applying the two parts one after the other keeps every product
sparse; a rotation about an axis-aligned axis touches two components of a vector.

Notation (Featherstone, "Rigid Body Dynamics Algorithms", 2008, ch. 2, 5, 6): a motion is
[w; v] (v the velocity of the frame's origin), a force [n; f] (n the moment about the origin),
a spatial inertia about the origin is (m, h = m c, Ibar). A transform (R, r) places a child
frame in its parent: R its axes and r its origin, both in parent coordinates.

* Composite rigid bodies (Featherstone 6.2): Ic_k = I_k + sum over children of X^T Ic X; then
  F = Ic_j s_j and M_ij = s_i . (X_{i+1}^T ... X_j^T F) for i <= j.
* Newton-Euler in its classical form (Luh, Walker and Paul, "On-line computational scheme for
  mechanical manipulators", J. Dyn. Sys. Meas. Control 102(2), 1980): angular velocity w_k,
  angular acceleration dw_k and the acceleration a_k of frame k's origin, the base accelerated
  by -g; body forces about the origin F_k = m a + dw x h + w x (w x h), moments
  N_k = Ibar dw + w x (Ibar w) + h x a; tau_k = s_k . (f_k + X_{k+1}^T (...)), tip to base.
  No linear velocities are needed, which saves a third of the spatial form's operations.

These are the same M and rigid-body joint torques as the Lagrangian composite-body forms in
derive.py, computed with far fewer operations; the tests compare both with Pinocchio.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .program import ProgramBuilder


def mm(A: sp.MatrixBase, B: sp.MatrixBase) -> sp.Matrix:
    """A B for the small matrices of the derivation, skipping zero terms (SymPy's own product
    goes through its domain-matrix machinery, which dominates the derivation's time)."""
    rows, inner, cols = A.shape[0], A.shape[1], B.shape[1]
    a, bb = A.tolist(), B.tolist()
    out = []
    for i in range(rows):
        for j in range(cols):
            out.append(sp.Add(*[a[i][k] * bb[k][j] for k in range(inner)
                                if a[i][k] != 0 and bb[k][j] != 0]))
    return sp.Matrix(rows, cols, out)


def cross(a: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    """a x b of two 3-vectors."""
    return sp.Matrix([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def dot(a: sp.Matrix, b: sp.Matrix) -> sp.Expr:
    return sum((x * y for x, y in zip(a, b)), sp.Integer(0))


def motion_cross(a: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    """Spatial motion cross product a x b, vectors [w; v]."""
    wa, va, wb, vb = a[:3, 0], a[3:, 0], b[:3, 0], b[3:, 0]
    return sp.Matrix.vstack(cross(wa, wb), cross(wa, vb) + cross(va, wb))


def force_cross(a: sp.Matrix, f: sp.Matrix) -> sp.Matrix:
    """Spatial force cross product a x* f, motion a = [w; v], force f = [n; f]."""
    wa, va, n, fl = a[:3, 0], a[3:, 0], f[:3, 0], f[3:, 0]
    return sp.Matrix.vstack(cross(wa, n) + cross(va, fl), cross(wa, fl))


def _is_identity(R: sp.Matrix) -> bool:
    return R == sp.eye(3)


def _is_zero(v: sp.Matrix) -> bool:
    return all(x == 0 for x in v)


def bind_symmetric(b: ProgramBuilder, m: sp.Matrix) -> sp.Matrix:
    """Bind the 6 distinct entries of a symmetric 3x3 matrix (upper triangle, expanded)."""
    out = sp.zeros(3, 3)
    for i in range(3):
        for j in range(i, 3):
            out[i, j] = out[j, i] = b.let(sp.expand(m[i, j]))
    return out


@dataclass(frozen=True)
class Inertia:
    """Spatial inertia about a frame's origin in its axes: mass m [kg], first moment h = m c
    [kg m] (3x1), rotational inertia Ibar about the origin [kg m^2] (3x3, symmetric)."""

    m: sp.Expr
    h: sp.Matrix
    Ibar: sp.Matrix
    com: sp.Matrix | None = None    # centre of mass c = h / m [m], where known exactly
    Icom: sp.Matrix | None = None   # inertia about the centre of mass [kg m^2], same axes

    def apply(self, s: sp.Matrix) -> sp.Matrix:
        """The momentum (a force [n; f]) of motion s = [w; v]."""
        w, v = s[:3, 0], s[3:, 0]
        return sp.Matrix.vstack(mm(self.Ibar, w) + cross(self.h, v), self.m * v - cross(self.h, w))

    def plus(self, other: "Inertia", b: ProgramBuilder) -> "Inertia":
        """The composite of two bodies in the same frame, its 10 numbers bound."""
        return Inertia(b.let(self.m + other.m), b.let_matrix(self.h + other.h),
                       bind_symmetric(b, self.Ibar + other.Ibar))


@dataclass(frozen=True)
class Transform:
    """A child frame placed in its parent: axes R (3x3) and origin r [m] (3x1), parent coords."""

    R: sp.Matrix
    r: sp.Matrix

    def motion_to_child(self, s: sp.Matrix, b: ProgramBuilder) -> sp.Matrix:
        """A motion [w; v] in parent coordinates, seen in the child frame."""
        w, v = s[:3, 0], s[3:, 0]
        if not _is_zero(self.r):
            v = b.let_matrix(v - cross(self.r, w))
        if _is_identity(self.R):
            return sp.Matrix.vstack(w, v)
        return sp.Matrix.vstack(b.let_matrix(mm(self.R.T, w)), b.let_matrix(mm(self.R.T, v)))

    def force_to_parent(self, f: sp.Matrix, b: ProgramBuilder) -> sp.Matrix:
        """A force [n; f] in child coordinates, seen in the parent frame."""
        n, fl = f[:3, 0], f[3:, 0]
        if not _is_identity(self.R):
            n, fl = b.let_matrix(mm(self.R, n)), b.let_matrix(mm(self.R, fl))
        if not _is_zero(self.r):
            n = b.let_matrix(n + cross(self.r, fl))
        return sp.Matrix.vstack(n, fl)

    def inertia_to_parent(self, body: Inertia, b: ProgramBuilder) -> Inertia:
        """A spatial inertia in child coordinates, about the parent's origin in its axes."""
        m, h, Ibar = body.m, body.h, body.Ibar
        if not _is_identity(self.R):
            h = b.let_matrix(mm(self.R, h).applyfunc(sp.expand))
            Ibar = _rotate_inertia(self.R, Ibar, b)
        if _is_zero(self.r):
            return Inertia(m, h, Ibar)
        r = self.r
        h2 = b.let_matrix(h + m * r)
        # Parallel axes: Ibar_p = Ibar + [r]x^T [h]x + [h2]x^T [r]x, [a]x^T [b]x = (a.b) 1 - b a^T.
        shift = (dot(r, h) + dot(r, h2)) * sp.eye(3) - mm(h, r.T) - mm(r, h2.T)
        return Inertia(m, h2, bind_symmetric(b, Ibar + shift))


def _fixed_axis(R: sp.Matrix) -> int | None:
    """k when R is a rotation about the coordinate axis e_k (row and column k are e_k)."""
    for k in range(3):
        if R[k, k] == 1 and all(R[k, j] == 0 and R[j, k] == 0 for j in range(3) if j != k):
            return k
    return None


def _rotate_inertia(R: sp.Matrix, Ibar: sp.Matrix, b: ProgramBuilder) -> sp.Matrix:
    """R Ibar R^T, bound. About a coordinate axis e_k the trace of the other two diagonal
    entries is unchanged, so the second of them is that trace minus the first."""
    full = mm(mm(R, Ibar), R.T)
    k = _fixed_axis(R)
    if k is None:
        return bind_symmetric(b, full)
    i, j = (x for x in range(3) if x != k)
    out = sp.zeros(3, 3)
    for r in range(3):
        for c in range(r, 3):
            if (r, c) != (j, j):
                out[r, c] = out[c, r] = b.let(sp.expand(full[r, c]))
    out[j, j] = b.let(Ibar[i, i] + Ibar[j, j] - out[i, i])
    return out


@dataclass(frozen=True)
class JointStep:
    """From joint frame k-1 to joint frame k: a fixed transform, then the joint's motion.

    fixed: the constant part; motion: the joint's rotation about (or translation along) its
    axis by q_k; s: the joint's motion subspace in frame k (6x1, [axis; 0] or [0; axis]).
    """

    fixed: Transform
    motion: Transform
    s: sp.Matrix

    def motion_to_child(self, x: sp.Matrix, b: ProgramBuilder) -> sp.Matrix:
        return self.motion.motion_to_child(self.fixed.motion_to_child(x, b), b)

    def force_to_parent(self, f: sp.Matrix, b: ProgramBuilder) -> sp.Matrix:
        return self.fixed.force_to_parent(self.motion.force_to_parent(f, b), b)

    def inertia_to_parent(self, body: Inertia, b: ProgramBuilder) -> Inertia:
        return self.fixed.inertia_to_parent(self.motion.inertia_to_parent(body, b), b)


def composite_inertias(steps: list[JointStep], bodies: list[Inertia],
                       b: ProgramBuilder) -> list[Inertia]:
    """Ic_k: body k and every body beyond it, in joint frame k (tip to base)."""
    n = len(bodies)
    comp = list(bodies)
    for k in reversed(range(1, n)):
        comp[k - 1] = bodies[k - 1].plus(steps[k].inertia_to_parent(comp[k], b), b)
    return comp


def mass_matrix(steps: list[JointStep], bodies: list[Inertia], b: ProgramBuilder) -> sp.Matrix:
    """M (n x n) by composite rigid bodies in joint frames."""
    n = len(bodies)
    comp = composite_inertias(steps, bodies, b)
    M = sp.zeros(n, n)
    for j in range(n):
        F = b.let_matrix(comp[j].apply(steps[j].s))
        M[j, j] = b.bind(dot(steps[j].s, F))
        for i in reversed(range(j)):
            F = steps[i + 1].force_to_parent(F, b)
            M[i, j] = M[j, i] = b.bind(dot(steps[i].s, F))
    return M


def _point_acceleration(w: sp.Matrix, dw: sp.Matrix, a: sp.Matrix, r: sp.Matrix,
                        A: sp.Matrix | None = None) -> sp.Matrix:
    """Acceleration of the body point at r, from the origin's acceleration a and w, dw
    (A: their acceleration matrix, when bound already)."""
    if _is_zero(r):
        return a
    if A is not None:
        return a + mm(A, r)
    return a + cross(dw, r) + cross(w, cross(w, r))


@dataclass(frozen=True)
class _Products:
    """The quadratic monomials of an angular velocity w: squares and w_x w_y, w_x w_z, w_y w_z."""

    sq: tuple[sp.Expr, sp.Expr, sp.Expr]
    xy: sp.Expr
    xz: sp.Expr
    yz: sp.Expr


def acceleration_matrix(w: sp.Matrix, dw: sp.Matrix, b: ProgramBuilder
                        ) -> tuple[sp.Matrix, _Products]:
    """A = [dw]x + [w]x [w]x, bound, and the monomials of w it is made of: A r = dw x r +
    w x (w x r) is the acceleration of the body point at r relative to the origin's. Formed
    once per body (15 operations), it serves the body's centre of mass and the child frame's
    origin; the two cross products per vector cost 18 operations each time."""
    sq = tuple(b.let(x * x) for x in w)
    p = _Products(sq, b.let(w[0] * w[1]), b.let(w[0] * w[2]), b.let(w[1] * w[2]))  # type: ignore[arg-type]
    A = sp.Matrix([
        [b.let(-(sq[1] + sq[2])), b.let(p.xy - dw[2]), b.let(p.xz + dw[1])],
        [b.let(p.xy + dw[2]), b.let(-(sq[0] + sq[2])), b.let(p.yz - dw[0])],
        [b.let(p.xz - dw[1]), b.let(p.yz + dw[0]), b.let(-(sq[0] + sq[1]))]])
    return A, p


def _gyroscopic(J: sp.Matrix, p: _Products) -> sp.Matrix:
    """w x (J w) for a constant symmetric J, linear in the monomials of w (shared with A):
    a diagonal J costs 3 products."""
    sq = p.sq
    return sp.Matrix([
        J[0, 2] * p.xy - J[0, 1] * p.xz + (J[2, 2] - J[1, 1]) * p.yz + J[1, 2] * (sq[1] - sq[2]),
        J[0, 1] * p.yz - J[1, 2] * p.xy + (J[0, 0] - J[2, 2]) * p.xz + J[0, 2] * (sq[2] - sq[0]),
        J[1, 2] * p.xz - J[0, 2] * p.yz + (J[1, 1] - J[0, 0]) * p.xy + J[0, 1] * (sq[0] - sq[1])])


def _body_wrench(body: Inertia, w: sp.Matrix, dw: sp.Matrix, a: sp.Matrix, A: sp.Matrix,
                 p: _Products, b: ProgramBuilder) -> sp.Matrix:
    """[N; F]: the moment about the frame's origin and the force that give the body its
    motion (w, dw, a the origin's classical acceleration, A = [dw]x + [w]x^2), in whichever
    of two forms takes fewer operations (_centre_pays):

    * about the origin: F = m a + A h, N = Ibar dw + w x (Ibar w) + h x a (a full inertia,
      or sparse w, dw, a near the base);
    * with the centre of mass c and the inertia Ic about it known exactly: F = m (a + A c),
      N = Ic dw + w x (Ic w) + c x F, the gyroscopic term 3 products for a diagonal Ic.
    """
    if body.com is not None and body.Icom is not None and _centre_pays(body.Icom, w, a):
        F = b.let_matrix(body.m * b.let_matrix(a + mm(A, body.com)))
        N = mm(body.Icom, dw) + _gyroscopic(body.Icom, p) + cross(body.com, F)
        return b.let_matrix(sp.Matrix.vstack(N.applyfunc(sp.expand), F))
    F = body.m * a + mm(A, body.h)
    N = mm(body.Ibar, dw) + cross(w, b.let_matrix(mm(body.Ibar, w))) + cross(body.h, a)
    return b.let_matrix(sp.Matrix.vstack(N, F))


def _centre_pays(Ic: sp.Matrix, w: sp.Matrix, a: sp.Matrix) -> bool:
    """Whether the centre-of-mass form takes fewer operations (measured on the shipped arms
    and synthetic chains): Ic with at most one product of inertia, and w and a with more than
    two nonzero components between them (the first body of a vertical chain, w and a both
    along its axis, keeps the origin form: there h x a and w x (Ibar w) are cheap)."""
    nonzero = sum(1 for x in (*w, *a) if x != 0)
    return sum(1 for i, j in ((0, 1), (0, 2), (1, 2)) if Ic[i, j] != 0) <= 1 and nonzero > 2


def _joint_kinematics(step: JointStep, w: sp.Matrix, dw: sp.Matrix, a: sp.Matrix, qd: sp.Expr,
                      qdd: sp.Expr, b: ProgramBuilder, A: sp.Matrix | None = None
                      ) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """Angular velocity, angular acceleration and the origin's (classical) acceleration of
    joint frame k from those of frame k-1 (A: frame k-1's acceleration matrix), all in their
    own frame's coordinates."""
    fixed, motion = step.fixed, step.motion
    a = _point_acceleration(w, dw, a, fixed.r, A)
    if not _is_identity(fixed.R):
        w, dw, a = (b.let_matrix(mm(fixed.R.T, x)) for x in (w, dw, a))
    else:
        a = b.let_matrix(a)
    axis_w, axis_v = step.s[:3, 0], step.s[3:, 0]
    if _is_zero(axis_v):                                   # revolute: rotation about the axis
        Rq = motion.R
        w, dw, a = (b.let_matrix(mm(Rq.T, x)) for x in (w, dw, a))
        dw = b.let_matrix(dw + axis_w * qdd + cross(w, axis_w) * qd)
        w = b.let_matrix(w + axis_w * qd)
    else:                                                  # prismatic: translation along it
        a = b.let_matrix(_point_acceleration(w, dw, a, motion.r) + 2 * cross(w, axis_v) * qd
                         + axis_v * qdd)
    return w, dw, a


def newton_euler(steps: list[JointStep], bodies: list[Inertia], qd: tuple[sp.Expr, ...],
                 qdd: tuple[sp.Expr, ...], g: sp.Matrix, b: ProgramBuilder) -> sp.Matrix:
    """Rigid-body joint torques (n x 1) [N m or N] for qd, qdd, gravity g in the base frame.

    The classical form (Luh, Walker and Paul 1980) in joint frames: angular velocity w,
    angular acceleration dw and the origin's acceleration a, the base accelerated by -g; each
    body's force about its frame's origin F = m a + dw x h + w x (w x h) and moment
    N = Ibar dw + w x (Ibar w) + h x a; no linear velocities are needed.
    """
    n = len(bodies)
    w, dw, a = sp.zeros(3, 1), sp.zeros(3, 1), -g
    A = sp.zeros(3, 3)
    forces = []
    for k in range(n):
        w, dw, a = _joint_kinematics(steps[k], w, dw, a, qd[k], qdd[k], b, A)
        A, products = acceleration_matrix(w, dw, b)
        forces.append(_body_wrench(bodies[k], w, dw, a, A, products, b))
    tau = [sp.Integer(0)] * n
    total = forces[n - 1]
    for k in reversed(range(n)):
        if k < n - 1:
            total = b.let_matrix(forces[k] + steps[k + 1].force_to_parent(total, b))
        tau[k] = b.let(dot(steps[k].s, total))
    return sp.Matrix(tau)


def gravity_torques(steps: list[JointStep], bodies: list[Inertia], g: sp.Matrix,
                    b: ProgramBuilder) -> sp.Matrix:
    """G (n x 1) [N m or N] from composite first moments in joint frames.

    At rest Newton-Euler reduces to the base accelerated by -g: frame k sees a_k = -g in its
    axes, the bodies beyond joint k weigh mc_k a_k with moment hc_k x a_k (mc_k, hc_k their
    composite mass and first moment about frame k's origin), and G_k = s_k . [hc_k x a_k;
    mc_k a_k]. A joint's own motion leaves s_k unchanged, so G_k is evaluated either after the
    motion (a_k, hc_k) or before it (the parent's a rotated by the fixed part only, and hc_k
    moved through the motion, which the parent needs anyway): the first joint needs no moved
    hc, the last no rotated a.
    """
    n = len(bodies)
    pre, post = [], []                     # a_k before and after joint k's motion
    a = -g
    for k in range(n):
        if not _is_identity(steps[k].fixed.R):
            a = b.let_matrix(mm(steps[k].fixed.R.T, a))
        pre.append(a)
        if (k < n - 1 or k == 0) and not _is_identity(steps[k].motion.R):
            a = b.let_matrix(mm(steps[k].motion.R.T, a))
        post.append(a)
    G = [sp.Integer(0)] * n
    m, h = bodies[n - 1].m, bodies[n - 1].h
    for k in reversed(range(n)):
        # (m, h): composite mass and first moment of bodies k..n about frame k's origin.
        if k == 0:
            G[k] = _gravity_torque(steps[k].s, m, h, post[k], b)
            break
        moved = steps[k].motion
        hm = h if _is_identity(moved.R) else b.let_matrix(mm(moved.R, h).applyfunc(sp.expand))
        hm = b.let_matrix(hm + m * moved.r) if not _is_zero(moved.r) else hm
        G[k] = _gravity_torque(steps[k].s, m, hm, pre[k], b)
        fixed, parent = steps[k].fixed, bodies[k - 1]
        hf = hm if _is_identity(fixed.R) else mm(fixed.R, hm)
        h = b.let_matrix(hf + m * fixed.r + parent.h)
        m = b.let(m + parent.m)
    return sp.Matrix(G)


def _gravity_torque(s: sp.Matrix, m: sp.Expr, h: sp.Matrix, a: sp.Matrix, b: ProgramBuilder) -> sp.Expr:
    """s . [h x a; m a]: the torque that holds first moment h and mass m against acceleration a."""
    return b.let(sp.expand(dot(s[:3, 0], cross(h, a)) + m * dot(s[3:, 0], a)))



# ---------------------------------------------------------------------------------------------
# Articulated bodies: qdd = (M + diag(armature))^-1 rhs without forming M.


def spatial_matrix(body: Inertia) -> sp.Matrix:
    """The 6x6 symmetric matrix of a rigid body's inertia, [n; f] = I [w; v]."""
    h = body.h
    hx = sp.Matrix([[0, -h[2], h[1]], [h[2], 0, -h[0]], [-h[1], h[0], 0]])
    return sp.Matrix(sp.BlockMatrix([[body.Ibar, hx], [hx.T, body.m * sp.eye(3)]]))


def _skew(r: sp.Matrix) -> sp.Matrix:
    return sp.Matrix([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])


def _blocks(A: sp.Matrix, B: sp.Matrix, C: sp.Matrix) -> sp.Matrix:
    return sp.Matrix(sp.BlockMatrix([[A, B], [B.T, C]]))


@dataclass(frozen=True)
class _Planar:
    """A rotation about the coordinate axis e_k by (c, s): R e_i = c e_i + s e_j,
    R e_j = -s e_i + c e_j for the other two axes i < j; the double-angle terms bound."""

    k: int
    i: int
    j: int
    c: sp.Expr
    s: sp.Expr
    ss: sp.Expr     # s^2
    cs: sp.Expr     # c s
    s2: sp.Expr     # sin of the double angle, 2 c s
    c2: sp.Expr     # cos of the double angle, 1 - 2 s^2


def _planar(R: sp.Matrix, b: ProgramBuilder) -> _Planar | None:
    k = _fixed_axis(R)
    if k is None:
        return None
    i, j = (x for x in range(3) if x != k)
    c, s = R[i, i], R[j, i]
    if R[j, j] != c or R[i, j] != -s:
        return None
    ss, cs = b.let(s * s), b.let(c * s)
    return _Planar(k, i, j, c, s, ss, cs, b.let(2 * cs), b.let(1 - 2 * ss))


def _planar_block(P: _Planar, p: sp.Expr, q: sp.Expr, r: sp.Expr, t: sp.Expr, b: ProgramBuilder
                  ) -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """The 2x2 block [[p, q], [r, t]] (rows and columns i, j) of R B R^T. Its trace and its
    antisymmetric part q - r are invariant; the symmetric traceless part turns by the double
    angle: p' = p - s^2 (p - t) - c s (q + r), q' + r' = 2 c s (p - t) + cos(2 angle) (q + r)."""
    delta = b.let(p - t)
    if q == r:
        p2 = b.let(p - P.ss * delta - P.s2 * q)
        q2 = b.let(P.cs * delta + P.c2 * q)
        return p2, q2, q2, b.let(p + t - p2)
    sigma = b.let(q + r)
    p2 = b.let(p - P.ss * delta - P.cs * sigma)
    sigma2 = b.let(P.s2 * delta + P.c2 * sigma)
    q2 = b.let(sp.Mul(sp.Rational(1, 2), b.let(sigma2 + q - r), evaluate=False))
    return p2, q2, b.let(sigma2 - q2), b.let(p + t - p2)


def _rotate_planar(P: _Planar, B: sp.Matrix, b: ProgramBuilder) -> sp.Matrix:
    """R B R^T for a 3x3 B (symmetric or not) and a rotation about a coordinate axis."""
    i, j, k, c, s = P.i, P.j, P.k, P.c, P.s
    out = sp.zeros(3, 3)
    out[i, i], out[i, j], out[j, i], out[j, j] = _planar_block(P, B[i, i], B[i, j], B[j, i], B[j, j], b)
    out[i, k], out[j, k] = b.let(c * B[i, k] - s * B[j, k]), b.let(s * B[i, k] + c * B[j, k])
    if B[k, i] == B[i, k] and B[k, j] == B[j, k]:
        out[k, i], out[k, j] = out[i, k], out[j, k]
    else:
        out[k, i], out[k, j] = b.let(c * B[k, i] - s * B[k, j]), b.let(s * B[k, i] + c * B[k, j])
    out[k, k] = B[k, k]
    return out


def articulated_to_parent(T: Transform, I: sp.Matrix, b: ProgramBuilder) -> sp.Matrix:
    """X^T I X: a symmetric 6x6 inertia [[A, B], [B^T, C]] in child coordinates, about the
    parent's origin in its axes (not of a rigid body's form: an articulated inertia). Rotated
    first, A' = R A R^T, B' = R B R^T, C' = R C R^T; then shifted by r: B'' = B' + [r] C',
    A'' = A' - B' [r] + [r] B''^T."""
    A, B, C = I[:3, :3], I[:3, 3:], I[3:, 3:]
    if not _is_identity(T.R):
        P = _planar(T.R, b)
        if P is not None:
            A, B, C = (_rotate_planar(P, X, b) for X in (A, B, C))
        else:
            A, C = _rotate_inertia(T.R, A, b), _rotate_inertia(T.R, C, b)
            B = b.let_matrix(mm(b.let_matrix(mm(T.R, B)), T.R.T))
    if _is_zero(T.r):
        return _blocks(A, B, C)
    rx = _skew(T.r)
    B2 = b.let_matrix((B + mm(rx, C)).applyfunc(sp.expand))
    A2 = bind_symmetric(b, A - mm(B, rx) + mm(rx, B2.T))
    return _blocks(A2, B2, C)


def _articulated_through(step: JointStep, I: sp.Matrix, b: ProgramBuilder) -> sp.Matrix:
    """An articulated inertia in joint frame k, about frame k-1's origin in its axes.

    The part of the fixed translation along a revolute joint's (axis-aligned) axis commutes
    with the joint's rotation: applied first, where the inertia's row and column of the axis
    are still zero (no armature), it is a cheap shift, and what is left of the translation is
    often along one axis only (standard DH: d first, then a)."""
    fixed, motion = step.fixed, step.motion
    axis = step.s[:3, 0]
    if not _is_identity(motion.R) and _unit_index(axis) is not None and not _is_zero(fixed.r):
        along = mm(fixed.R, axis)                   # the axis in frame k-1
        if sum(1 for x in along if x != 0) == 1:    # along a coordinate axis (+ or -)
            lam = dot(fixed.r, along)
            if lam != 0:
                I = articulated_to_parent(Transform(sp.eye(3), axis * lam), I, b)
                fixed = Transform(fixed.R, fixed.r - along * lam)
    return articulated_to_parent(fixed, articulated_to_parent(motion, I, b), b)


def _unit_index(s: sp.Matrix) -> int | None:
    """k when s is the unit vector e_k."""
    nz = [k for k in range(len(s)) if s[k] != 0]
    return nz[0] if len(nz) == 1 and s[nz[0]] == 1 else None


@dataclass(frozen=True)
class _Articulated:
    """Joint k's articulated-body terms: U = I^A s, Ud = U / D, 1/D, u = rhs - s^T p^A."""

    Ud: sp.Matrix
    inv_d: sp.Expr
    u: sp.Expr


def _articulated_step(IA: sp.Matrix, pA: sp.Matrix, s: sp.Matrix, armature: sp.Expr, rhs: sp.Expr,
                      b: ProgramBuilder) -> tuple[_Articulated, sp.Matrix, sp.Matrix]:
    """The joint's terms and what the parent receives: I^a = I^A - U U^T / D and
    p^a = p^A + Ud u (in the joint's frame). Without armature, I^a s = 0 exactly: for an
    axis-aligned s its row and column are zero and Ud_k = 1."""
    U = mm(IA, s)
    inv_d = b.let(1 / b.let(dot(s, U) + armature))
    k = _unit_index(s) if armature == 0 else None
    Ud = b.let_matrix(U * inv_d)
    if k is not None:
        Ud[k] = sp.Integer(1)
    u = b.let(rhs - dot(s, pA))
    Ia = sp.zeros(6, 6)
    for i in range(6):
        for j in range(i, 6):
            if k in (i, j):
                continue
            Ia[i, j] = Ia[j, i] = b.let(IA[i, j] - U[i] * Ud[j])
    pa = b.let_matrix(pA + Ud * u)
    return _Articulated(Ud, inv_d, u), Ia, pa


def articulated_forward(steps: list[JointStep], bodies: list[Inertia], armature: list[sp.Expr],
                        rhs: tuple[sp.Expr, ...], b: ProgramBuilder) -> sp.Matrix:
    """qdd (n x 1) with (M + diag(armature)) qdd = rhs, by articulated bodies at rest
    (Featherstone 2008, 7.3, with zero velocity and gravity: M^-1 rhs in O(n))."""
    n = len(bodies)
    terms: list[_Articulated] = [None] * n  # type: ignore[list-item]
    IA, pA = spatial_matrix(bodies[n - 1]), sp.zeros(6, 1)
    for k in reversed(range(n)):
        terms[k], Ia, pa = _articulated_step(IA, pA, steps[k].s, armature[k], rhs[k], b)
        if k == 0:
            break
        step = steps[k]
        Ip = _articulated_through(step, Ia, b)
        IA = (spatial_matrix(bodies[k - 1]) + Ip).applyfunc(b.let)
        pA = step.force_to_parent(pa, b)
    qdd = [sp.Integer(0)] * n
    a = sp.zeros(6, 1)
    for k in range(n):
        a = steps[k].motion_to_child(a, b)
        t = terms[k]
        qdd[k] = b.let(t.u * t.inv_d - dot(t.Ud, a))
        a = a + steps[k].s * qdd[k]
    return sp.Matrix(qdd)
