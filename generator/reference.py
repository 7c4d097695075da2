"""Independent numeric kinematics and energies straight from a :class:`Chain`.

Nothing here shares code with the symbolic derivation beyond the description itself (the parsed
Chain and the elementary transforms of transforms.py): link poses are products of numeric 4x4
matrices, link velocities come from differencing those poses along a joint velocity, and
energies are summed link by link. The check stage compares the generated functions against
derivatives of these quantities. What this cannot catch (a misread description, a wrong
elementary transform) the Pinocchio tests do: their oracle builds its model from the files.
"""

from __future__ import annotations

import numpy as np

from .description import Chain
from .finite_diff import DEFAULT_STEP, directional
from .transforms import axis_angle_matrix, steps_matrix


class ReferenceModel:
    """Numeric forward kinematics and energies of a chain."""

    def __init__(self, chain: Chain) -> None:
        self.chain = chain
        self._origin = [steps_matrix(j.origin) for j in chain.joints]
        self._post = [steps_matrix(j.post) for j in chain.joints]
        self._tool = steps_matrix(chain.tool)
        self.gravity = np.array(chain.gravity, dtype=float)
        self.masses = np.array([link.mass for link in chain.links])
        self.coms = [np.array(link.com) for link in chain.links]
        self.inertias = [link.tensor() for link in chain.links]

    def link_poses(self, q: np.ndarray) -> list[np.ndarray]:
        """4x4 pose of every link frame in the base frame."""
        T = np.eye(4)
        out = []
        for i, joint in enumerate(self.chain.joints):
            motion = np.eye(4)
            if joint.kind == "revolute":
                motion[:3, :3] = axis_angle_matrix(joint.axis, q[i])
            else:
                motion[:3, 3] = np.array(joint.axis) * q[i]
            T = T @ self._origin[i] @ motion @ self._post[i]
            out.append(T)
        return out

    def fk(self, q: np.ndarray) -> np.ndarray:
        return self.link_poses(np.asarray(q, dtype=float))[-1] @ self._tool

    def com_positions(self, q: np.ndarray) -> np.ndarray:
        """(n, 3) centres of mass in the base frame [m]."""
        return np.array([T[:3, :3] @ c + T[:3, 3] for T, c in zip(self.link_poses(q), self.coms)])

    def potential_energy(self, q: np.ndarray) -> float:
        """V(q) = -sum_k m_k g . c_k  [J]."""
        return float(-np.sum(self.masses * (self.com_positions(q) @ self.gravity)))

    def kinetic_energy(self, q: np.ndarray, qd: np.ndarray, step: float = DEFAULT_STEP) -> float:
        """T(q, qd) from link velocities obtained by differencing link poses along qd [J]."""
        q = np.asarray(q, dtype=float)
        flat = lambda x: np.concatenate([T[:3, :].ravel() for T in self.link_poses(x)])
        rate = directional(flat, q, np.asarray(qd, dtype=float), step).reshape(-1, 3, 4)
        poses = self.link_poses(q)
        energy = 0.0
        for k, T in enumerate(poses):
            R, Rdot, pdot = T[:3, :3], rate[k][:, :3], rate[k][:, 3]
            W = Rdot @ R.T                                   # [w]x, w in base axes
            w = np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2
            v_com = pdot + np.cross(w, R @ self.coms[k])
            I_world = R @ self.inertias[k] @ R.T
            energy += 0.5 * self.masses[k] * v_com @ v_com + 0.5 * w @ I_world @ w
        return float(energy)

    def mass_matrix_from_energy(self, q: np.ndarray, step: float = DEFAULT_STEP) -> np.ndarray:
        """M from T(q, qd) = 1/2 qd^T M qd by polarization over unit velocities."""
        n = self.chain.n
        E = np.eye(n)
        t = [self.kinetic_energy(q, E[i], step) for i in range(n)]
        M = np.zeros((n, n))
        for i in range(n):
            M[i, i] = 2 * t[i]
            for j in range(i):
                M[i, j] = M[j, i] = self.kinetic_energy(q, E[i] + E[j], step) - t[i] - t[j]
        return M

