"""The one finite-difference helper behind both `cli.py check` and the tests.

Fourth-order central differences: truncation error O(h^4), round-off O(eps / h). With the
default step h = 1e-3 on functions of order one, first derivatives are good to about 1e-12 and
a derivative of a derivative (both by differences) to about 1e-9.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

DEFAULT_STEP = 1e-3


def directional(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, direction: np.ndarray,
                step: float = DEFAULT_STEP) -> np.ndarray:
    """d/dt f(x + t direction) at t = 0, by the 5-point stencil with step ``step``."""
    x = np.asarray(x, dtype=float)
    d = np.asarray(direction, dtype=float)
    h = step
    return (-np.asarray(f(x + 2 * h * d)) + 8 * np.asarray(f(x + h * d))
            - 8 * np.asarray(f(x - h * d)) + np.asarray(f(x - 2 * h * d))) / (12 * h)


def jacobian(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray,
             step: float = DEFAULT_STEP) -> np.ndarray:
    """Partial derivatives of f at x; the last axis of the result indexes x."""
    x = np.asarray(x, dtype=float)
    cols = [directional(f, x, e, step) for e in np.eye(x.size)]
    return np.stack(cols, axis=-1)


def relative_error(value: np.ndarray, reference: np.ndarray) -> float:
    """max |value - reference| / max(1, max |reference|): absolute for small, relative for large."""
    value, reference = np.asarray(value, dtype=float), np.asarray(reference, dtype=float)
    return float(np.max(np.abs(value - reference)) / max(1.0, float(np.max(np.abs(reference)))))
