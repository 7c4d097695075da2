"""Stage 1's whole-chain dynamic validation: M(q) and G(q) finite, M non-singular.

This belongs to the description stage (it refuses descriptions), so it imports nothing from
the derivation or the check: M and G come from a small numeric routine of its own, the
geometric Jacobians of every link's centre of mass at one state,

    M(q) = sum_k m_k Jv_k^T Jv_k + Jw_k^T R_k I_k R_k^T Jw_k + diag(armature)
    G(q) = -sum_k m_k Jv_k^T g

(revolute joint i <= k: Jv col = z_i x (c_k - p_i), Jw col = z_i; prismatic: Jv col = z_i),
with link poses from the frame rule of description.py. It is exact (no differences) and costs
a few milliseconds; the check stage's reference model (energies differenced along qd) is the
independent oracle the tests compare it with.
"""

from __future__ import annotations

import numpy as np

from .description import Chain
from .errors import DescriptionError
from .transforms import axis_angle_matrix, steps_matrix

# M + diag(armature) is called singular when a joint's own entry M_jj is at most this fraction
# of the largest it could be for what the joint moves (zero to rounding: nothing it moves has
# mass or inertia about its axis), or when M scaled to a unit diagonal has an eigenvalue at most
# this small (a joint's motion is a combination of the others'). Both are free of units and of
# the arm's size: a millimetre arm is judged as a metre one, and prismatic rows (kg) beside
# revolute ones (kg m^2) do not make a well-conditioned arm look singular.
SINGULAR_TOL = 1e-9


def mass_matrix_and_gravity(chain: Chain, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """M(q) (n, n) [kg m^2, kg] with the armature on its diagonal, and G(q) (n,) [N m, N]."""
    M, G, _ = _mass_terms(chain, q)
    return M, G


def _mass_terms(chain: Chain, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M(q), G(q) and, per joint, a bound of M_jj from magnitudes alone: its armature plus, over
    the links it moves, m |c - p_j|^2 + tr(I_c) (revolute; >= m |a x (c - p_j)|^2 + a^T I_c a)
    or m (prismatic)."""
    n = chain.n
    q = np.asarray(q, dtype=float)
    gravity = np.array(chain.gravity, dtype=float)
    T = np.eye(4)
    axes, points = np.zeros((n, 3)), np.zeros((n, 3))
    M = np.diag([j.armature for j in chain.joints]).astype(float)
    bound = np.array([j.armature for j in chain.joints], dtype=float)
    G = np.zeros(n)
    with np.errstate(all="ignore"):          # overflow shows up as inf/nan, tested by the caller
        for k, joint in enumerate(chain.joints):
            J = T @ steps_matrix(joint.origin)             # joint frame before the motion
            axes[k] = J[:3, :3] @ np.array(joint.axis)
            points[k] = J[:3, 3]
            motion = np.eye(4)
            if joint.kind == "revolute":
                motion[:3, :3] = axis_angle_matrix(joint.axis, q[k])
            else:
                motion[:3, 3] = np.array(joint.axis) * q[k]
            T = J @ motion @ steps_matrix(joint.post)
            link = chain.links[k]
            R = T[:3, :3]
            com = R @ np.array(link.com) + T[:3, 3]
            Jv, Jw = np.zeros((3, n)), np.zeros((3, n))
            for i in range(k + 1):
                if chain.joints[i].kind == "revolute":
                    Jv[:, i] = np.cross(axes[i], com - points[i])
                    Jw[:, i] = axes[i]
                    bound[i] += link.mass * float((com - points[i]) @ (com - points[i])) \
                        + float(np.trace(link.tensor()))
                else:
                    Jv[:, i] = axes[i]
                    bound[i] += link.mass
            M += link.mass * Jv.T @ Jv + Jw.T @ (R @ link.tensor() @ R.T) @ Jw
            G -= link.mass * Jv.T @ gravity
    return M, G, bound


def _joint_field(chain: Chain, k: int) -> str:
    if chain.kind == "urdf":
        return f"joint[{chain.joints[k].name}]"
    return f"joints[{k}] ({chain.joints[k].name})"


def check_mass_matrix(chain: Chain, samples: int = 3, seed: int = 12345) -> None:
    """Raise a DescriptionError unless M(q) + diag(armature) and G(q) are finite and M is
    non-singular at ``samples`` random states (q uniform in [-pi, pi] [rad] or [m]).

    A joint that moves nothing with mass or inertia about its axis (a massless chain end, say)
    makes M singular, and forward dynamics meaningless; say so when the description is read.
    """
    rng = np.random.default_rng(seed)
    for _ in range(samples):
        q = rng.uniform(-np.pi, np.pi, chain.n)
        M, G, bound = _mass_terms(chain, q)
        if not (np.all(np.isfinite(M)) and np.all(np.isfinite(G))):
            raise DescriptionError(
                chain.source, "joints",
                "the mass matrix or the gravity vector is not finite (a float overflow): the "
                "magnitudes of the description are too large (see 'Bounds' in robots/README.md)")
        d = np.diag(M).copy()
        for k in range(chain.n):
            if not d[k] > SINGULAR_TOL * bound[k]:
                raise DescriptionError(
                    chain.source, _joint_field(chain, k),
                    f"the mass matrix is singular (M_{k}{k} = {d[k]:.3g}): nothing that this joint "
                    "moves has mass or inertia about its axis; give the links beyond it an "
                    "inertial, or the joint an armature")
        scale = 1.0 / np.sqrt(d)
        eig, vec = np.linalg.eigh((M + M.T) / 2 * np.outer(scale, scale))
        if eig[0] <= SINGULAR_TOL:
            k = int(np.argmax(np.abs(vec[:, 0])))
            raise DescriptionError(
                chain.source, _joint_field(chain, k),
                f"the mass matrix is singular (scaled to a unit diagonal, its smallest eigenvalue "
                f"is {eig[0]:.3g}): this joint's motion is a combination of the other joints' "
                "(e.g. two joints on one axis with no mass between them); give the links "
                "between them an inertial, or the joint an armature")
