"""The task-space control laws of the "task" group, as CasADi expressions (one compiled call a tick).

Two laws of controllers/, for the task rows S of [x y z wx wy wz] given by a 0/1 mask (D = diag
of it; J_S, e_S: the rows in S; W = (J_S J_S^T + lam2 I)^-1, see :func:`damped_gram_inverse`):

* resolved acceleration (controllers.resolved_acceleration.ResolvedAcceleration)::

      e = [p_d - p; log(R_d R^T)^vee],  a = (xdd_d - Jdot qd + Kv (V_d - J qd) + Kp e)_S
      qdd = J_S^T W (a - J_S z) + z,  z = redundant (-null_damping qd + posture_gain (q_rest - q))
      tau = M qdd + C qd + G + armature qdd + viscous qd + coulomb sign(J_S^T W V_d,S)

  ra_gains (81 + n,): Kp (36, row-major 6x6, zero outside S), Kv (36, the same), null_damping,
  posture_gain, redundant (1 when n exceeds the number of rows, else 0), mask (6), q_rest (n).

* workspace velocity (controllers.workspace_velocity.WorkspaceVelocity)::

      xi = [V(w)^-1 (p_d - p); w], w = log(R_d R^T)^vee  ([p_d - p; 0] with no orientation row)
      xi^b = log(g^-1 g_d)^vee,  U = V_d + [w_d x (p - p_d); 0]
      U_S += Kp xi (frame "tip") | blockdiag(R, R) Kp xi^b ("body")
             | [y_v + y_w x p; y_w], y = Kp Ad_g xi^b ("spatial"; body and spatial need all rows)
      qd_cmd = J_S^T W (U_S - J_S z) + z,  z = posture_gain (q_rest - q)

  wv_gains (45 + n,): Kp (36), posture_gain, frame (0 tip, 1 spatial, 2 body), orientation (1
  when a row of S is an orientation row), mask (6), q_rest (n).

The damping lam2 is an input: the controller passes 0, and each function also returns
||W||_F^2, the bound the NumPy path (controllers.linalg.damped_gram_inverse) tests, and
J_S J_S^T; when the bound fails the controller computes lam2 from the smallest eigenvalue of
J_S J_S^T and calls again. The SE(3)
error follows controllers/se3.py branch for branch (series below 1e-6 rad, the axis from the
symmetric part above 3 pi/4), with CasADi's if_else (no branch taken leaks a NaN).
"""

from __future__ import annotations

import math

import casadi as ca

from .casadi_functions import FunctionSpec, cholesky_apply, cholesky_factor, core_expressions, make_spec
from .description import Chain
from .functions import dimensions, group
from . import joint_law

# The thresholds of controllers/se3.py (_SMALL, _NEAR_PI) [rad].
SMALL = 1e-6
NEAR_PI = math.pi / 4


def _rotation_log(E: list[list[ca.SX]], sx: ca.SX, sy: ca.SX, sz: ca.SX, cos_theta: ca.SX) -> ca.SX:
    """log(E)^vee of a rotation E given its antisymmetric part s and cos(theta) (se3.pose_error)."""
    sin_theta = ca.sqrt(sx * sx + sy * sy + sz * sz)
    theta = ca.atan2(sin_theta, cos_theta)
    s = ca.vertcat(sx, sy, sz)
    small = (1.0 + theta * theta / 6.0) * s
    middle = (theta / sin_theta) * s
    # Near pi: (E + E^T)/2 - cos(theta) I = (1 - cos(theta)) a a^T; the column of the largest
    # diagonal entry (the first on ties, as numpy.argmax), normalised, signed along s.
    B = [[0.5 * (E[i][j] + E[j][i]) - (cos_theta if i == j else 0.0) for j in range(3)] for i in range(3)]
    columns = [ca.vertcat(*(B[r][i] for r in range(3))) / ca.sqrt(ca.fmax(B[i][i], 1e-300)) for i in range(3)]
    pick0 = ca.logic_and(B[0][0] >= B[1][1], B[0][0] >= B[2][2])
    pick1 = B[1][1] >= B[2][2]
    column = ca.if_else(pick0, columns[0], ca.if_else(pick1, columns[1], columns[2]))
    axis = column / ca.sqrt(ca.dot(column, column))
    axis = ca.if_else(ca.dot(axis, s) < 0.0, -axis, axis)
    near_pi = theta * axis
    return ca.if_else(theta < SMALL, small, ca.if_else(theta < math.pi - NEAR_PI, middle, near_pi))


def pose_error(g_desired: ca.SX, g: ca.SX) -> ca.SX:
    """[p_d - p; log(R_d R^T)^vee] (6,) of two 4x4 transforms: controllers.se3.pose_error."""
    a = [[g_desired[i, j] for j in range(3)] for i in range(3)]
    b = [[g[i, j] for j in range(3)] for i in range(3)]
    E = [[a[i][0] * b[j][0] + a[i][1] * b[j][1] + a[i][2] * b[j][2] for j in range(3)] for i in range(3)]
    trace = E[0][0] + E[1][1] + E[2][2]
    sx, sy, sz = 0.5 * (E[2][1] - E[1][2]), 0.5 * (E[0][2] - E[2][0]), 0.5 * (E[1][0] - E[0][1])
    w = _rotation_log(E, sx, sy, sz, 0.5 * (trace - 1.0))
    return ca.vertcat(g_desired[0, 3] - g[0, 3], g_desired[1, 3] - g[1, 3], g_desired[2, 3] - g[2, 3], w)


def so3_log(E: list[list[ca.SX]]) -> ca.SX:
    """log(E)^vee of a 3x3 rotation given by its entries: controllers.se3.so3_log."""
    sx, sy, sz = 0.5 * (E[2][1] - E[1][2]), 0.5 * (E[0][2] - E[2][0]), 0.5 * (E[1][0] - E[0][1])
    return _rotation_log(E, sx, sy, sz, 0.5 * (E[0][0] + E[1][1] + E[2][2] - 1.0))


def body_error_twist(g: ca.SX, g_desired: ca.SX) -> ca.SX:
    """xi^b = log(g^-1 g_d)^vee (tip axes): controllers.se3.se3_log(se3_inverse(g) @ g_d)."""
    R, Rd = g[:3, :3], g_desired[:3, :3]
    Re = ca.mtimes(R.T, Rd)
    w = so3_log([[Re[i, j] for j in range(3)] for i in range(3)])
    p = ca.mtimes(R.T, g_desired[:3, 3]) - ca.mtimes(R.T, g[:3, 3])
    return ca.vertcat(v_inverse_times(w, p), w)


def v_inverse_times(w: ca.SX, p: ca.SX) -> ca.SX:
    """V(w)^-1 p = p - 1/2 w x p + c w x (w x p): controllers.se3._v_inverse_times."""
    theta = ca.sqrt(ca.dot(w, w))
    half = 0.5 * theta
    c = ca.if_else(theta < SMALL, 1.0 / 12.0 + theta * theta / 720.0,
                   (1.0 - half * ca.cos(half) / ca.sin(half)) / (theta * theta))
    a = ca.cross(w, p)
    return p - 0.5 * a + c * ca.cross(w, a)


def error_twist(g: ca.SX, g_desired: ca.SX) -> ca.SX:
    """blockdiag(R, R) log(g^-1 g_d)^vee as a [v; w] twist at the tip: controllers.se3.error_twist."""
    e = pose_error(g_desired, g)
    return ca.vertcat(v_inverse_times(e[3:], e[:3]), e[3:])


def damped_gram_inverse(J: ca.SX, lam2: ca.SX, mask: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(W, ||W||_F^2) with W = (J_S J_S^T + lam2 I)^-1 on the rows S of J where mask is 1, zero
    elsewhere, by an unrolled Cholesky factorization.

    The factorization runs on D (J J^T + lam2 I) D + (I - D), D = diag(mask): a row not in S
    becomes a row of the identity, decoupled from the others, so every entry of the factor
    mixing it with S is an exact zero and the rows in S see the arithmetic of J_S J_S^T alone.
    """
    m = J.shape[0]
    D = ca.diag(mask)
    A = ca.mtimes(ca.mtimes(D, ca.mtimes(J, J.T) + lam2 * ca.SX.eye(m)), D) + (ca.SX.eye(m) - D)
    W = cholesky_apply(cholesky_factor(A), ca.SX.eye(m))
    W = ca.mtimes(ca.mtimes(D, W), D)
    return W, ca.sumsqr(W)


def masked_gram(J: ca.SX, mask: ca.SX) -> ca.SX:
    """D J J^T D: J_S J_S^T on the rows S, zero elsewhere (for the eigenvalue near singularities)."""
    D = ca.diag(mask)
    return ca.mtimes(ca.mtimes(D, ca.mtimes(J, J.T)), D)


def _matrix(v: ca.SX, start: int, rows: int) -> ca.SX:
    """The (rows, rows) matrix stored row-major in v[start:start + rows^2]."""
    return ca.reshape(v[start:start + rows * rows], rows, rows).T


def task_specs(chain: Chain, prefix: str) -> dict[str, FunctionSpec]:
    """FunctionSpecs of the "task" group (functions.TASK_FUNCTIONS)."""
    from .derive import dynamics, kinematics
    core = core_expressions(dynamics(kinematics(chain)))
    n = chain.n
    q, qd = core.symbols["q"], core.symbols["qd"]
    (M,), (bias,), (J,), (Jdot,), (T,) = (core.outputs[k] for k in ("M", "bias", "J", "Jdot", "fk"))
    joints = chain.joints
    armature, viscous, coulomb = (ca.DM([getattr(j, k) for j in joints]) for k in ("armature", "viscous", "coulomb"))
    dims = dimensions(n)
    sym = {name: ca.SX.sym(name, size) for name, size in (("pose", 16), ("twist", 6), ("accel", 6),
                                                         ("ra_gains", dims["ra"]), ("wv_gains", dims["wv"]),
                                                         ("lam2", 1))}
    pose = _matrix(sym["pose"], 0, 4)
    twist, lam2 = sym["twist"], sym["lam2"][0]

    # resolved acceleration
    k = sym["ra_gains"]
    Kp, Kv = _matrix(k, 0, 6), _matrix(k, 36, 6)
    null_damping, posture_gain, redundant, mask, q_rest = k[72], k[73], k[74], k[75:81], k[81:]
    D = ca.diag(mask)
    W, frob2_ra = damped_gram_inverse(J, lam2, mask)
    e = ca.mtimes(D, pose_error(pose, T))
    a = ca.mtimes(D, sym["accel"] - ca.mtimes(Jdot, qd))
    a = a + (ca.mtimes(Kv, ca.mtimes(D, twist - ca.mtimes(J, qd))) + ca.mtimes(Kp, e))
    z = redundant * (-null_damping * qd + posture_gain * (q_rest - q))
    qdd = ca.mtimes(J.T, ca.mtimes(W, a - ca.mtimes(J, z))) + z
    direction = ca.mtimes(J.T, ca.mtimes(W, twist))
    tau = (ca.mtimes(M, qdd) + bias) + joint_law.joint_torque(qdd, qd, armature, viscous, coulomb, ca.sign, direction)

    # workspace velocity: the feedback in the frame of code k[37] (0 tip, 1 spatial, 2 body)
    k = sym["wv_gains"]
    Kp, posture_gain, frame, orientation, mask, q_rest = _matrix(k, 0, 6), k[36], k[37], k[38], k[39:45], k[45:]
    D = ca.diag(mask)
    W, frob2_wv = damped_gram_inverse(J, lam2, mask)
    w_d = twist[3:]
    R, p = T[:3, :3], T[:3, 3]
    U = twist + ca.vertcat(ca.cross(w_d, p - pose[:3, 3]), ca.SX.zeros(3))
    # no orientation row controlled: xi = [p_d - p; 0] (WorkspaceVelocity.error_twist)
    xi = ca.if_else(orientation > 0.5, error_twist(T, pose), ca.vertcat(pose[:3, 3] - p, ca.SX.zeros(3)))
    tip = ca.mtimes(Kp, ca.mtimes(D, xi))
    xi_b = body_error_twist(T, pose)
    body = ca.mtimes(ca.diagcat(R, R), ca.mtimes(Kp, xi_b))                  # se3.body_to_tip_world
    adjoint = ca.vertcat(ca.horzcat(R, ca.mtimes(ca.skew(p), R)), ca.horzcat(ca.SX.zeros(3, 3), R))
    y = ca.mtimes(Kp, ca.mtimes(adjoint, xi_b))
    spatial = y + ca.vertcat(ca.cross(y[3:], p), ca.SX.zeros(3))              # se3.spatial_to_tip_world
    U = ca.mtimes(D, U) + ca.if_else(frame < 0.5, tip, ca.if_else(frame < 1.5, spatial, body))
    z = posture_gain * (q_rest - q)
    qd_cmd = ca.mtimes(J.T, ca.mtimes(W, U - ca.mtimes(J, z))) + z

    outputs = {"resolved_acceleration": (tau, frob2_ra, masked_gram(J, sym["ra_gains"][75:81])),
               "workspace_velocity": (qd_cmd, frob2_wv, masked_gram(J, sym["wv_gains"][39:45]))}
    symbols = {"q": q, "qd": qd, **sym}
    return {d.name: make_spec(prefix, dims, d, [symbols[a.name] for a in d.inputs],
                              tuple(ca.cse(ca.densify(y)) for y in outputs[d.name]))
            for d in group("task")}
