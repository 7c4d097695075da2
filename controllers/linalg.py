"""Damped least squares: the pseudo-inverse that stays bounded at singularities."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["damping", "damped_gram_inverse", "damped_solve", "damped_pinv"]


def damping(sigma2_min: float, epsilon: float, max_damping: float) -> float:
    """lambda^2 for a smallest squared singular value sigma2_min (see :func:`damped_gram_inverse`)."""
    eps2 = epsilon * epsilon
    return max_damping * max_damping * (1.0 - max(sigma2_min, 0.0) / eps2) if sigma2_min < eps2 else 0.0


def damped_gram_inverse(J: np.ndarray, epsilon: float = 0.05, max_damping: float = 0.05) -> np.ndarray:
    """W = (J J^T + lambda^2 I)^-1, so that the damped pseudo-inverse is J^+ = J^T W.

    The damping is zero while the smallest singular value sigma of J is at least
    ``epsilon`` (so J J^+ = I exactly away from singularities) and grows smoothly to
    ``max_damping^2`` as sigma goes to 0: lambda^2 = max_damping^2 (1 - (sigma/epsilon)^2)
    (Maciejewski & Klein 1988; Chiaverini 1997). The norm of J^+ is then at most
    max(1/epsilon, 1/(2 max_damping)), so commands stay bounded and finite near singular
    configurations. J: (m, n) with m <= n; units follow the rows of J.

    Fast path (every tick away from singularities): invert A = J J^T and use
    sigma^2 >= 1/||A^-1||_F; only when that bound is below epsilon^2 (or A is singular) is
    the smallest eigenvalue computed to set lambda.
    """
    A = J @ J.T
    try:
        W = np.linalg.inv(A)
        f = W.ravel()
        frob2 = float(f @ f)  # nan or inf if A is numerically singular
        if math.isfinite(frob2) and 1.0 >= epsilon ** 4 * frob2:
            return W
    except np.linalg.LinAlgError:
        pass
    lam2 = damping(float(np.linalg.eigvalsh(A)[0]), epsilon, max_damping)
    if lam2 > 0.0:
        A.flat[:: A.shape[0] + 1] += lam2
    return np.linalg.inv(A)


def damped_solve(J: np.ndarray, B: np.ndarray, epsilon: float = 0.05, max_damping: float = 0.05) -> np.ndarray:
    """J^+ B for B of shape (m,) or (m, k), J^+ the damped pseudo-inverse of :func:`damped_gram_inverse`."""
    return J.T @ (damped_gram_inverse(J, epsilon, max_damping) @ B)


def damped_pinv(J: np.ndarray, epsilon: float = 0.05, max_damping: float = 0.05) -> np.ndarray:
    """The matrix J^+ = J^T (J J^T + lambda^2 I)^-1 of :func:`damped_gram_inverse` (n x m)."""
    return J.T @ damped_gram_inverse(J, epsilon, max_damping)
