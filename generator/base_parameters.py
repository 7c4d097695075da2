"""Base (identifiable) parameters: the independent combinations of the standard parameters.

Numerical method (Gautier, "Numerical calculation of the base inertial parameters of robots",
J. Robotic Systems 8(4), 1991): stack the regressor at N random states into W (N n x p), scale
every column to unit norm, and run a QR factorisation in which a column whose residual after
orthogonalisation against the columns kept so far is below ``tolerance`` (relative, on unit
columns) is pivoted to the end. Columns are visited link by link from base to tip (inertias, then
first moments, then the mass of each link; joint parameters last), so the kept ones are the
earliest: the base parameter of a kept standard parameter regroups later dependent ones into it,
e.g. ``Izz_1 + Iyy_2 + 0.1866*m_3 + ...`` as in the classic identification literature. With W1 the
kept columns and W2 = W1 beta the dependent ones,

    W pi = W1 (pi_1 + beta pi_2) = W1 pi_b,     pi_b = K pi,   K = [1 beta] (columns permuted)

and the base regressor is Y_b = Y[:, kept] (full column rank). Columns that are identically
zero (parameters with no effect, e.g. those of a link that only spins about its own axis)
belong to no base parameter. Default tolerance RANK_TOL = 1e-8: at random states the residuals
of dependent columns are at rounding level (~1e-13) and those of independent ones above 1e-4.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .description import Chain
from .parameters import ParameterError, parameter_names, standard_parameters
from .regressor import regressor_functions, stacked

RANK_TOL = 1e-8
COEFF_TOL = 1e-9      # relative size below which a regrouping coefficient is rounding noise


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters of a chain.

    names: (r,) one per base parameter, the standard parameter it is kept as, with an ``R``
        suffix when other parameters are regrouped into it (e.g. ``Izz_2R``).
    values: (r,) K @ pi of the chain's standard parameters [units of the kept parameter].
    K: (r, p) the linear map pi_b = K pi (p = 10 n, or 13 n with friction).
    expressions: (r,) readable regrouping, e.g. ``"Izz_2 + 0.1225*m_3 - 0.35*mx_3"``.
    standard_names: (p,) names of the standard parameters (columns of K).
    kept: (r,) indices of the kept standard parameters: Y_b = Y[:, kept].
    friction: whether joint parameters (Ia, fv, fc) are included.
    tolerance: the relative rank tolerance used; samples: the number of random states.
    """

    names: tuple[str, ...]
    values: np.ndarray
    K: np.ndarray
    expressions: tuple[str, ...]
    standard_names: tuple[str, ...]
    kept: tuple[int, ...]
    friction: bool
    tolerance: float
    samples: int

    def __post_init__(self) -> None:
        r, p = len(self.names), len(self.standard_names)
        if self.K.shape != (r, p) or self.values.shape != (r,) or len(self.kept) != r:
            raise ParameterError(f"inconsistent base parameters: K {self.K.shape}, values "
                                 f"{self.values.shape}, {r} names, {p} standard names")

    @property
    def count(self) -> int:
        return len(self.names)

    def from_standard(self, pi: np.ndarray) -> np.ndarray:
        """pi_b = K pi for a standard parameter vector of shape (p,)."""
        pi = np.asarray(pi, dtype=float)
        if pi.shape != (self.K.shape[1],):
            raise ParameterError(f"expected standard parameters of shape ({self.K.shape[1]},), "
                                 f"got {pi.shape}")
        return self.K @ pi


def random_states(chain: Chain, count: int, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """q, qd, qdd of shape (count, n): q uniform within the joint limits (+-pi rad or +-1 m
    where unlimited), qd uniform in +-2, qdd in +-3 [per second, per second^2]."""
    n = chain.n
    lo = np.array([j.lower if np.isfinite(j.lower) else (-np.pi if j.kind == "revolute" else -1.0)
                   for j in chain.joints])
    hi = np.array([j.upper if np.isfinite(j.upper) else (np.pi if j.kind == "revolute" else 1.0)
                   for j in chain.joints])
    q = rng.uniform(lo, hi, (count, n))
    return q, rng.uniform(-2, 2, (count, n)), rng.uniform(-3, 3, (count, n))


# Visiting order inside a link (indices into parameters.LINK_PARAMETERS): rotational inertia
# first (Izz, Ixx, Iyy, products), then first moments, then the mass, so that as in the classic
# regrouping rules the mass and the first moments of a link are regrouped into the inertias of
# the links before it (and Iyy into Ixx and Izz: XXR = XX - YY, ZZR = ZZ + YY).
_LINK_ORDER = (9, 4, 6, 5, 7, 8, 1, 2, 3, 0)


def visiting_order(n: int, friction: bool) -> list[int]:
    """The column order of the QR: links base to tip (_LINK_ORDER inside each), then joints."""
    order = [10 * k + i for k in range(n) for i in _LINK_ORDER]
    return order + (list(range(10 * n, 13 * n)) if friction else [])


def independent_columns(W: np.ndarray, tolerance: float = RANK_TOL,
                        order: list[int] | None = None) -> tuple[list[int], list[int]]:
    """(kept, dependent) column indices of W by ordered QR with deferred pivoting (module doc).

    Columns are visited in ``order`` (default 0, 1, ...); both lists come back sorted.
    Identically zero columns are in neither list.
    """
    norms = np.linalg.norm(W, axis=0)
    scale = norms.max() if norms.size else 0.0
    Q = np.zeros((W.shape[0], 0))
    kept, dependent = [], []
    for j in (range(W.shape[1]) if order is None else order):
        if norms[j] <= 1e-13 * scale:
            continue
        v = W[:, j] / norms[j]
        for _ in range(2):                        # Gram-Schmidt twice: orthogonal to rounding
            v = v - Q @ (Q.T @ v)
        res = np.linalg.norm(v)
        if res > tolerance:
            kept.append(j)
            Q = np.column_stack([Q, v / res])
        else:
            dependent.append(j)
    return sorted(kept), sorted(dependent)


def _expression(name: str, coeffs: np.ndarray, names: tuple[str, ...], dependent: list[int]) -> str:
    text = name
    for c, j in zip(coeffs, dependent):
        if c == 0.0:
            continue
        sign = "-" if c < 0 else "+"
        mag = abs(c)
        term = names[j] if abs(mag - 1.0) < 1e-9 else f"{mag:.6g}*{names[j]}"
        text += f" {sign} {term}"
    return text


def base_parameters(chain: Chain, friction: bool = False, samples: int | None = None,
                    seed: int = 0, tolerance: float = RANK_TOL,
                    regressor: ca.Function | None = None) -> BaseParameters:
    """The base parameters of ``chain`` (module docstring for the method).

    friction: include the joint parameters (regressor with 13 n columns).
    samples: number of random states (default max(50, 4 p / n)).
    regressor: the Function ``regressor`` (or ``regressor_friction``) of
        regressor.parameter_functions, to avoid deriving again.
    """
    if regressor is None:
        regressor = regressor_functions(chain)["regressor_friction" if friction else "regressor"]
    names = parameter_names(chain, joints=friction)
    p = len(names)
    if regressor.size2_out(0) != p:
        raise ParameterError(f"{chain.name}: the regressor has {regressor.size2_out(0)} columns, "
                             f"expected {p} (friction={friction})")
    N = samples or max(50, (4 * p) // chain.n)
    W = stacked(regressor, *random_states(chain, N, np.random.default_rng(seed)))
    kept, dependent = independent_columns(W, tolerance, visiting_order(chain.n, friction))
    W1, W2 = W[:, kept], W[:, dependent]
    beta = np.linalg.lstsq(W1, W2, rcond=None)[0] if dependent else np.zeros((len(kept), 0))
    n1, n2 = np.linalg.norm(W1, axis=0), np.linalg.norm(W2, axis=0)
    beta[np.abs(beta) * n1[:, None] <= COEFF_TOL * n2[None, :]] = 0.0
    K = np.zeros((len(kept), p))
    K[np.arange(len(kept)), kept] = 1.0
    K[:, dependent] = beta
    base_names = tuple(names[j] + ("R" if np.any(beta[i]) else "") for i, j in enumerate(kept))
    exprs = tuple(_expression(names[j], beta[i], names, dependent) for i, j in enumerate(kept))
    values = K @ standard_parameters(chain, joints=friction)
    return BaseParameters(base_names, values, K, exprs, names, tuple(kept), friction, tolerance, N)


def base_regressor_function(regressor: ca.Function, base: BaseParameters,
                            name: str = "base_regressor") -> ca.Function:
    """Y_b = Y[:, kept], same inputs as ``regressor``: Y_b pi_b = Y pi for every pi."""
    if regressor.size2_out(0) != len(base.standard_names):
        raise ParameterError(f"regressor has {regressor.size2_out(0)} columns; the base "
                             f"parameters were computed for {len(base.standard_names)}")
    ins = [ca.SX.sym(regressor.name_in(k), regressor.size1_in(k)) for k in range(regressor.n_in())]
    Y = regressor(*ins)
    Yb = ca.cse(Y[:, list(base.kept)])
    return ca.Function(name, ins, [Yb], [regressor.name_in(k) for k in range(regressor.n_in())],
                       ["Yb"])
