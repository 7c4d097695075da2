"""Adaptive computed torque (Slotine & Li): the inertial parameters estimated while tracking."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .base import Controller, ControllerError, GainError, JointTerms, Reference, RobotModel, gain_matrix

__all__ = ["AdaptiveComputedTorque", "PARAMETER_KINDS"]

# The 10 standard parameters of one link, in the order of robot.parameters (docs/conventions.md).
PARAMETER_KINDS: tuple[str, ...] = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


class AdaptiveComputedTorque(Controller):
    """Slotine-Li adaptive computed torque on the compiled regressor ``robot.regressor_slotine_li``.

    With the package's error convention e = q_d - q, edot = qd_d - qd (see controllers.base):

        v   = qd_d + Lambda e            reference velocity [rad/s]
        a   = qdd_d + Lambda edot        its derivative [rad/s^2]
        r   = v - qd = edot + Lambda e   tracking measure [rad/s] (Slotine & Li's s = qd - v = -r)
        tau = Y(q, qd, v, a) pi_hat + K_D r (+ joint terms)
        d pi_hat / dt = Gamma^-1 Y(q, qd, v, a)^T r

    where Y pi = M(q) a + C(q, qd) v + G(q) for the standard parameters pi (10 per link,
    order m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz). In Slotine & Li's own signs
    (s = qd - v): tau = Y pi_hat - K_D s, d pi_hat/dt = -Gamma^-1 Y^T s: the same law.

    Why it is stable, and why C must be the Christoffel form: with p = pi_hat - pi the plant
    M qdd + C qd + G = tau gives M rdot + C r + K_D r = -Y p. For
    V = 1/2 r^T M r + 1/2 p^T Gamma p,
    Vdot = -r^T K_D r + 1/2 r^T (Mdot - 2 C) r, and the last term vanishes because
    Mdot - 2 C is skew-symmetric for the Christoffel C (and only then is it zero for every r).
    So V never grows, r -> 0 (Barbalat) and then e -> 0, whether or not pi_hat reaches pi
    (the parameters converge only on exciting trajectories).

    The update is integrated once per call with explicit Euler over ``period`` [s] (call
    :meth:`command` once per control tick; the torque of a tick uses the estimate from before
    its update). ``mass_floor`` [kg] projects each link mass estimate back to at least that
    value after each update (None: no projection); with a diagonal Gamma this is the
    projection onto {m_i >= floor} in Gamma's metric, which keeps Vdot <= -r^T K_D r when the
    true masses lie in that set.

    Joint terms the model declares (armature, viscous and Coulomb friction; not in the
    regressor) are added as in :class:`ComputedTorque`: armature * a + viscous * qd +
    coulomb * sign(qd_d), so an exact model keeps the Lyapunov argument (armature joins M).

    Unlike the other controllers this one has state: the estimate ``pi_hat`` (10 n,) and, with
    ``record``, the estimate after every tick in :attr:`history` (N, 10 n). :meth:`reset`
    returns to the initial estimate.

    Lambda [1/s], K_D [N m s/rad]: scalars, vectors of n or n x n SPD matrices.
    adaptation = Gamma^-1: a scalar, 10 values (one per parameter kind, repeated on every
    link), 10 n values (a diagonal) or a (10 n, 10 n) SPD matrix; units [kg^2 m^2 / (N m s)]
    for the masses and alike (what makes d pi_hat/dt have the parameter's unit per second).
    A zero rate freezes that parameter at its initial value (positive semidefinite is allowed;
    the argument above then holds if the frozen parameters are exact).
    initial: the starting estimate (default ``robot.parameters``, the description's).
    """

    output = "torque"
    space = "joint"

    def __init__(self, robot: RobotModel, Lambda: float | Sequence[float] | np.ndarray,
                 K_D: float | Sequence[float] | np.ndarray, adaptation: float | Sequence[float] | np.ndarray,
                 period: float, initial: Sequence[float] | np.ndarray | None = None,
                 mass_floor: float | None = 0.0, joint_terms: bool = True, record: bool = True):
        super().__init__(robot)
        for member in ("regressor_slotine_li", "parameters"):
            if getattr(robot, member, None) is None:
                raise ControllerError(f"{type(robot).__name__} has no {member}: the adaptive controller needs the "
                                      "compiled Slotine-Li regressor of generator.load")
        if not (period > 0 and np.isfinite(period)):
            raise ControllerError(f"period: expected a positive control period [s], got {period}")
        self.period = float(period)
        self.Lambda = gain_matrix(Lambda, self.n, "Lambda")
        self.K_D = gain_matrix(K_D, self.n, "K_D")
        self.p = 10 * self.n
        self.adaptation = _adaptation_matrix(adaptation, self.p)
        self._rate_diag = np.diag(self.adaptation).copy() if np.count_nonzero(
            self.adaptation - np.diag(np.diag(self.adaptation))) == 0 else None
        pi0 = np.asarray(robot.parameters if initial is None else initial, dtype=float)
        if pi0.shape != (self.p,) or not np.all(np.isfinite(pi0)):
            raise ControllerError(f"initial: expected {self.p} finite standard parameters (10 per link), got shape "
                                  f"{pi0.shape}")
        if mass_floor is not None and not (mass_floor >= 0 and np.isfinite(mass_floor)):
            raise ControllerError(f"mass_floor: expected a mass >= 0 [kg] or None, got {mass_floor}")
        self.initial = pi0.copy()
        self.mass_floor = mass_floor
        self._regressor = robot.regressor_slotine_li
        self._joint_terms = JointTerms(robot) if joint_terms else None
        if self._joint_terms is not None and not self._joint_terms.active:
            self._joint_terms = None
        self.record = record
        self.pi_hat = pi0.copy()
        self._history: list[np.ndarray] = []

    def reset(self) -> None:
        """Back to the initial estimate, with an empty history."""
        self.pi_hat = self.initial.copy()
        self._history = []

    @property
    def history(self) -> np.ndarray:
        """The estimate after each call so far, (N, 10 n) (empty (0, 10 n) before the first)."""
        return np.array(self._history) if self._history else np.empty((0, self.p))

    def command(self, q: np.ndarray, qd: np.ndarray, ref: Reference) -> np.ndarray:
        d = self._joint(ref)
        e, edot = d.q - q, d.qd - qd
        v = d.qd + self.Lambda @ e
        a = d.qdd + self.Lambda @ edot
        r = v - qd
        Y = np.asarray(self._regressor(q, qd, v, a), dtype=float)
        tau = Y @ self.pi_hat + self.K_D @ r
        if self._joint_terms is not None:
            tau += self._joint_terms.torque(a, qd, d.qd)
        g = Y.T @ r
        step = self._rate_diag * g if self._rate_diag is not None else self.adaptation @ g
        pi = self.pi_hat + self.period * step
        if self.mass_floor is not None:
            masses = pi[0::10]
            np.maximum(masses, self.mass_floor, out=masses)
            pi[0::10] = masses
        self.pi_hat = pi
        if self.record:
            self._history.append(pi)
        return tau


def _adaptation_matrix(value: float | Sequence[float] | np.ndarray, p: int) -> np.ndarray:
    """Gamma^-1 as a (p, p) SPD matrix from a scalar, 10 per-kind values, p values or a matrix."""
    a = np.asarray(value, dtype=float)
    if a.shape == (10,) and p != 10:
        a = np.tile(a, p // 10)
    if a.ndim == 1 and a.shape != (p,):
        raise GainError(f"adaptation: expected a scalar, 10 values (one per parameter kind "
                        f"{', '.join(PARAMETER_KINDS)}), {p} values or a {p}x{p} matrix, got shape {a.shape}")
    return gain_matrix(a, p, "adaptation", semidefinite=True)
