"""Physically consistent standard parameters whose base projection fits identified base parameters.

Base parameters do not determine the standard ones (the null space of K, base_parameters.py),
and a generated description needs all of them, physically consistent: per link the pseudo-inertia

    J = [[Sigma, h], [h^T, m]],   Sigma = tr(I_o)/2 1 - I_o,   h = m c      (4 x 4)

(I_o the inertia about the link-frame origin) positive definite, which is exactly "a mass
distribution with this mass, centre and inertia exists" (Wensing, Kim, Slotine, IEEE RA-L 2018).
It is kept by the log-Cholesky parameterisation (Rucker & Wensing, IEEE RA-L 2022): J = U U^T
with U upper triangular and its diagonal exp(d_0..d_3), 10 free numbers per link, any value of
which is a physical body. Joint parameters (armature, viscous, Coulomb) are exp(z) >= 0.

The estimate minimises, by Levenberg-Marquardt in numpy,

    (K pi - pi_b)^T Cov^-1 (K pi - pi_b)  +  sum_links |S_k^-1 (pi_k - pi0_k)|^2

the first term the base-parameter fit weighted by the covariance of the least-squares estimate
pi_b (so it is the torque residual up to a constant), the second a prior towards the nominal
parameters pi0 that fixes the null space: per link the standard deviations S_k are
``prior`` (relative, default 0.3) times m0 for the mass, m0 l for first moments and m0 l^2 for
inertias, m0 the nominal mass (at least 1e-3 of the mean link mass) and l = sqrt(tr(Sigma0)/m0)
the nominal radius of gyration about the link origin, clipped to [0.01, 1] m. A nominal link
that is not physically consistent (a PUMA link violates the triangle inequality) starts from its
pseudo-inertia with eigenvalues below 1e-6 of its trace raised to that (a thin rod becomes a
body of 1e-6 relative thickness; directions the data do not see stay there).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .parameters import ParameterError

_OFF = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))     # off-diagonal entries of U


@dataclass(frozen=True)
class ConsistentEstimate:
    """pi: (p,) standard parameters (physically consistent); base_chi2: the fit term at pi;
    prior_chi2: the prior term; iterations: LM iterations; converged: the stopping rule of
    :func:`consistent_parameters` was met (not the iteration limit)."""

    pi: np.ndarray
    base_chi2: float
    prior_chi2: float
    iterations: int
    converged: bool


def pseudo_inertia(p: np.ndarray) -> np.ndarray:
    """The 4 x 4 pseudo-inertia of one link's 10 standard parameters (parameters.py order)."""
    m, h = p[0], p[1:4]
    Io = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
    J = np.zeros((4, 4))
    J[:3, :3] = 0.5 * np.trace(Io) * np.eye(3) - Io
    J[:3, 3] = J[3, :3] = h
    J[3, 3] = m
    return J


def from_pseudo_inertia(J: np.ndarray) -> np.ndarray:
    """The 10 standard parameters of a pseudo-inertia (linear; the inverse of pseudo_inertia)."""
    S = J[:3, :3]
    Io = np.trace(S) * np.eye(3) - S
    return np.array([J[3, 3], J[0, 3], J[1, 3], J[2, 3], Io[0, 0], Io[0, 1], Io[1, 1], Io[0, 2],
                     Io[1, 2], Io[2, 2]])


def _U(theta: np.ndarray) -> np.ndarray:
    U = np.diag(np.exp(theta[:4]))
    for k, (a, b) in enumerate(_OFF):
        U[a, b] = theta[4 + k]
    return U


def link_theta(p: np.ndarray) -> np.ndarray:
    """Log-Cholesky coordinates (10,) of one link's parameters, its pseudo-inertia made
    positive definite first (module docstring)."""
    J = pseudo_inertia(np.asarray(p, dtype=float))
    w, V = np.linalg.eigh(J)
    J = (V * np.maximum(w, 1e-6 * max(float(np.trace(J)), 1e-12))) @ V.T
    P = np.eye(4)[::-1]
    U = P @ np.linalg.cholesky(P @ J @ P) @ P            # upper triangular, J = U U^T
    return np.concatenate([np.log(np.diag(U)), [U[a, b] for a, b in _OFF]])


def link_parameters_and_jacobian(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """pi (10,) of log-Cholesky coordinates and d pi / d theta (10, 10)."""
    U = _U(theta)
    pi = from_pseudo_inertia(U @ U.T)
    D = np.empty((10, 10))
    for k in range(10):
        dU = np.zeros((4, 4))
        if k < 4:
            dU[k, k] = U[k, k]
        else:
            dU[_OFF[k - 4]] = 1.0
        D[:, k] = from_pseudo_inertia(dU @ U.T + U @ dU.T)
    return pi, D


def _prior_scales(nominal_links: np.ndarray, prior: float) -> np.ndarray:
    """(n, 10) standard deviations of the prior per link (module docstring)."""
    masses = nominal_links[:, 0]
    floor = 1e-3 * max(float(np.mean(np.abs(masses))), 1e-12)
    out = []
    for p in nominal_links:
        m = max(float(p[0]), floor)
        tr = float(np.trace(pseudo_inertia(p)[:3, :3]))
        ell = float(np.clip(np.sqrt(max(tr, 0.0) / m), 0.01, 1.0))
        out.append(prior * m * np.array([1, ell, ell, ell] + [ell ** 2] * 6))
    return np.array(out)


def _whitener(cov: np.ndarray) -> np.ndarray:
    """A matrix L^-1 with L L^T = cov (symmetric square root inverse, robust to rounding)."""
    w, V = np.linalg.eigh((cov + cov.T) / 2)
    w = np.maximum(w, 1e-14 * max(float(w.max()), 1e-300))
    return (V / np.sqrt(w)) @ V.T


def _linear_start(A: np.ndarray, b: np.ndarray, nominal: np.ndarray, S: np.ndarray) -> np.ndarray:
    """The minimiser of the cost without the consistency constraint (a linear least-squares
    problem; joint parameters get a weak prior, 1e3 times their nominal size or 1): the
    starting point of the iteration once every link is made consistent (link_theta)."""
    p, m = nominal.shape[0], S.shape[0]
    scale = np.concatenate([S, 1e3 * np.maximum(np.abs(nominal[m:]), 1.0)])
    A2 = np.vstack([A, np.diag(1.0 / scale)])
    b2 = np.concatenate([b - A @ nominal, np.zeros(p)])
    return nominal + np.linalg.lstsq(A2, b2, rcond=None)[0]


def consistent_parameters(K: np.ndarray, base_values: np.ndarray, covariance: np.ndarray,
                          nominal: np.ndarray, n: int, prior: float = 0.3,
                          start: np.ndarray | None = None, iterations: int = 200,
                          tolerance: float = 1e-3, window: int = 5) -> ConsistentEstimate:
    """Physically consistent standard parameters (module docstring).

    K: (r, p) base map, p = 10 n or 13 n; base_values (r,) and covariance (r, r): the
    least-squares estimate; nominal (p,): the prior's centre (joint parameters have no prior);
    start: optional (p,) starting point (default: the solution without the consistency
    constraint, see _linear_start; joint parameters at least 1e-4). Stops when the cost (half the sum of the two terms, a
    negative log-likelihood) fell by less than ``tolerance`` over ``window`` iterations:
    parameters that differ by less are statistically the same; a link or joint parameter that
    tends to a boundary (zero mass, zero friction) approaches it only slowly.
    """
    p = K.shape[1]
    if p not in (10 * n, 13 * n) or nominal.shape != (p,) or base_values.shape != (K.shape[0],):
        raise ParameterError(f"consistent_parameters: K {K.shape}, nominal {nominal.shape}, "
                             f"base values {base_values.shape} do not fit {n} joints")
    joints = p == 13 * n
    links0 = nominal[:10 * n].reshape(n, 10)
    Wd = _whitener(covariance)
    S = _prior_scales(links0, prior).reshape(-1)
    x0 = _linear_start(Wd @ K, Wd @ base_values, nominal, S) if start is None else start
    theta = np.concatenate([link_theta(q) for q in x0[:10 * n].reshape(n, 10)]
                           + ([np.log(np.maximum(x0[10 * n:], 1e-4))] if joints else []))

    def residual(th):
        pis, jacs = zip(*(link_parameters_and_jacobian(th[10 * k:10 * k + 10]) for k in range(n)))
        pi = np.concatenate(pis)
        Dpi = np.zeros((p, th.size))
        for k, D in enumerate(jacs):
            Dpi[10 * k:10 * k + 10, 10 * k:10 * k + 10] = D
        if joints:
            e = np.exp(np.minimum(th[10 * n:], 700.0))
            pi = np.concatenate([pi, e])
            Dpi[10 * n:, 10 * n:] = np.diag(e)
        r = np.concatenate([Wd @ (K @ pi - base_values), (pi[:10 * n] - links0.reshape(-1)) / S])
        Jr = np.vstack([Wd @ K @ Dpi, Dpi[:10 * n] / S[:, None]])
        return r, Jr, pi

    r, Jr, pi = residual(theta)
    cost, mu, converged, it = 0.5 * r @ r, 1e-3, False, 0
    history = [cost]
    for it in range(1, iterations + 1):
        g, H = Jr.T @ r, Jr.T @ Jr
        dH = np.maximum(np.diag(H), 1e-12 * max(float(np.diag(H).max()), 1e-300))
        improved = False
        for _ in range(30):
            step = np.linalg.solve(H + mu * np.diag(dH), -g)
            with np.errstate(over="ignore", invalid="ignore"):
                r2, J2, pi2 = residual(theta + step)
                cost2 = 0.5 * r2 @ r2
            if np.isfinite(cost2) and cost2 < cost:
                improved = True
                break
            mu *= 4.0
        if not improved:
            converged = True          # no descent direction left at rounding level
            break
        theta, r, Jr, pi, cost, mu = theta + step, r2, J2, pi2, cost2, max(mu / 3.0, 1e-12)
        history.append(cost)
        if len(history) > window and history[-window - 1] - cost < tolerance:
            converged = True
            break
    nb = K.shape[0]
    return ConsistentEstimate(pi, float(r[:nb] @ r[:nb]), float(r[nb:] @ r[nb:]), it, converged)
