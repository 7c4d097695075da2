"""Damped least squares: the pseudo-inverse that stays bounded at singularities."""

from __future__ import annotations

import numpy as np

__all__ = ["damped_pinv"]


def damped_pinv(J: np.ndarray, epsilon: float = 0.05, max_damping: float = 0.05) -> tuple[np.ndarray, float]:
    """Damped pseudo-inverse J^+ = J^T (J J^T + lambda^2 I)^-1 and the lambda^2 used.

    The damping is zero while the smallest singular value sigma of J is at least
    ``epsilon`` (so J J^+ = I exactly away from singularities) and grows smoothly to
    ``max_damping^2`` as sigma goes to 0: lambda^2 = max_damping^2 (1 - (sigma/epsilon)^2)
    (Maciejewski & Klein 1988; Chiaverini 1997). The norm of J^+ is then at most
    max(1/epsilon, 1/(2 max_damping)), so commands stay bounded and finite near singular
    configurations. J: (m, n) with m <= n; units follow the rows of J.
    """
    w, V = np.linalg.eigh(J @ J.T)  # w ascending: sigma_i^2
    sigma2 = max(float(w[0]), 0.0)
    eps2 = epsilon * epsilon
    lam2 = max_damping * max_damping * (1.0 - sigma2 / eps2) if sigma2 < eps2 else 0.0
    scale = 1.0 / np.maximum(w + lam2, 1e-300)
    return J.T @ ((V * scale) @ V.T), lam2
