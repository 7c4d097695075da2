"""Identification of the base parameters from recorded motion, and excitation trajectories.

least_squares: stack the base regressor over the samples, W pi_b = tau, and solve by (weighted)
least squares. Standard deviations from the residual: cov = s^2 (W^T W)^-1 with
s^2 = |r|^2 / (N n - r) in the weighted system (Gautier's classic estimate; weights are per
joint, 1 / sigma_j, or ``"auto"`` for two passes with sigma_j from the first pass's residual).

Data given as positions only: qd and qdd come from a Savitzky-Golay filter (a least-squares
polynomial of degree ``order`` over a centred window of ``window`` samples, differentiated at
its centre; zero phase, needs uniform sampling), and the first and last window // 2 samples are
dropped (they have no centred window).

Data of a periodic excitation (period T and harmonics L known, e.g. from ``excitation``):
qd and qdd come from a least-squares fit of the finite Fourier series of the excitation (below)
to q over all samples, differentiated analytically (:func:`periodic_fit`; Swevers et al. 1997
average the periods and differentiate in the frequency domain, the same estimate for whole
periods). White position noise sigma then enters qdd only through the 2 L + 1 coefficients per
joint fitted to all N samples, with standard deviation sqrt(2 / N sum_l (w l)^4) sigma: for
Sawyer's excitation (T = 10 s, L = 5) and N = 10000 samples 0.17 sigma [1/s^2], where the
Savitzky-Golay filter (window 21, order 4, at 100 Hz) gives 480 sigma; no edge samples are
dropped and the fit has no smoothing bias on a band-limited trajectory.

excitation: a finite Fourier series per joint (Swevers et al., IEEE T-RA 13(5), 1997)

    q_j(t) = q0_j + sum_{l=1}^{L} a_jl / (w l) sin(w l t) - b_jl / (w l) cos(w l t),

periodic in T = 2 pi / w, whose coefficients minimise the condition number of the stacked base
regressor subject to position, velocity and acceleration limits (checked on the sample grid,
enforced by a penalty), by a seeded (1+1) evolution strategy with the 1/5 success rule: no
optimiser dependency, and the condition number is not smooth enough for a gradient method to
gain much.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from .base_parameters import BaseParameters, base_parameters, base_regressor_function, independent_columns
from .description import Chain
from .parameters import ParameterError
from .regressor import regressor_functions, stacked


class DataError(ParameterError):
    """Identification data with the wrong shape, non-finite values or too little excitation."""


# Upper bounds of the counts that size identification (as the command line's excite options).
HARMONICS_MAX = 1000
SAMPLES_MAX = 10 ** 7
ITERATIONS_MAX = 10 ** 6
WINDOW_MAX = 10 ** 4


def count(value: object, field: str, low: int = 1, high: int = SAMPLES_MAX) -> int:
    """``value`` as an int when it is a whole number in [low, high] (an int, or a float or NumPy
    scalar with an integral value: 5.0 from an NPZ is 5); 2.7, nan, True, text or arrays are a
    DataError naming ``field``, never truncated or cast."""
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise DataError(f"{field}: expected a whole number >= {low:,} and <= {high:,}, got "
                        f"{type(value).__name__} {value!r:.40}")
    if isinstance(value, (int, np.integer)):     # exact, however large (no float conversion)
        whole = low <= int(value) <= high
    else:
        whole = bool(np.isfinite(value)) and float(value).is_integer() and low <= value <= high
    if not whole:
        raise DataError(f"{field}: expected a whole number >= {low:,} and <= {high:,}, got {value!r:.40}")
    return int(value)


def positive_number(value: object, field: str) -> float:
    """``value`` as a float when it is a real number, finite and > 0; else a DataError naming
    ``field`` (text, True, complex or arrays are not cast)."""
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    try:
        number = float(value) if not isinstance(value, (bool, np.bool_)) else None
    except (TypeError, ValueError, OverflowError):  # text, complex; an int past float's range
        number = None
    if (number is None or not isinstance(value, (int, float, np.integer, np.floating))
            or not (np.isfinite(number) and number > 0)):
        raise DataError(f"{field}: expected a finite number > 0, got {value!r:.40}")
    return number


def real_array(value: object, field: str, unit: str = "") -> np.ndarray:
    """``value`` as a float array when its numbers are integers or floats; datetimes, text,
    bools, complex numbers and objects are a DataError naming ``field`` (and ``unit``, what the
    numbers should be), never cast."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):
        raise DataError(f"{field}: not an array of numbers") from None
    if raw.dtype.kind not in "iuf":
        raise DataError(f"{field}: expected real numbers{f' ({unit})' if unit else ''}, got an "
                        f"array of {raw.dtype}")
    return raw.astype(float)


@dataclass(frozen=True)
class IdentificationModel:
    """What identification needs of a chain: its base parameters and base regressor."""

    chain: Chain
    base: BaseParameters
    base_regressor: ca.Function       # (q, qd, qdd) -> Yb (n, r)


def identification_model(chain: Chain, friction: bool = True,
                         functions: dict[str, ca.Function] | None = None) -> IdentificationModel:
    """Derive the regressor of ``chain`` and its base parameters (with joint friction by default).

    functions: regressor.regressor_functions(chain) when already derived.
    """
    F = functions if functions is not None else regressor_functions(chain)
    Y = F["regressor_friction" if friction else "regressor"]
    base = base_parameters(chain, friction=friction, regressor=Y)
    return IdentificationModel(chain, base, base_regressor_function(Y, base))


@dataclass(frozen=True)
class IdentificationResult:
    """Estimated base parameters.

    names, values (r,): the base parameters and their estimates [units of the kept parameter];
    std (r,): standard deviations; relative_std (r,): std / |value| (inf at 0);
    residual_rms (n,): rms of tau - Yb values per joint [N m or N];
    condition: condition number of the (weighted) stacked base regressor; samples: N used;
    covariance (r, r): s^2 (W^T W)^-1 of the weighted system (std = sqrt of its diagonal);
    weights (n,): the per-joint weights used (1 / sigma_j; ones without weighting).
    """

    names: tuple[str, ...]
    values: np.ndarray
    std: np.ndarray
    residual_rms: np.ndarray
    condition: float
    samples: int
    covariance: np.ndarray
    weights: np.ndarray

    @property
    def relative_std(self) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return self.std / np.abs(self.values)


def savitzky_golay(t: np.ndarray, q: np.ndarray, window: int = 21, order: int = 4
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Smoothed q, qd, qdd of uniformly sampled positions (module docstring).

    t: (N,) [s]; q: (N, n). Returns (t, q, qd, qdd) without the first and last window // 2
    samples.
    """
    t, q = real_array(t, "t"), real_array(q, "q")
    window, order = count(window, "window", 1, WINDOW_MAX), count(order, "order", 0, 20)
    if window % 2 != 1 or window <= order + 1:
        raise DataError(f"Savitzky-Golay window must be odd and > order + 1 = {order + 1}, got {window}")
    if t.shape[0] < window:
        raise DataError(f"{t.shape[0]} samples are fewer than the filter window {window}")
    dt = np.diff(t)
    h = float(np.mean(dt))
    if np.max(np.abs(dt - h)) > 1e-6 * h:
        raise DataError("t is not uniformly sampled; the position-only path needs a constant step")
    k = window // 2
    x = np.arange(-k, k + 1) * h
    P = np.linalg.pinv(np.vander(x, order + 1, increasing=True))    # rows: coefficients c0, c1, ...
    kernels = (P[0], P[1], 2 * P[2])                                 # value, 1st, 2nd derivative
    idx = np.arange(k, q.shape[0] - k)
    windows = np.stack([q[i - k:i + k + 1] for i in idx])            # (M, window, n)
    out = [np.einsum("w,mwn->mn", kern, windows) for kern in kernels]
    return (t[idx], *out)


def periodic_fit(t: np.ndarray, q: np.ndarray, period: float, harmonics: int
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q, qd, qdd (N, n) of the least-squares fit to q of a Fourier series of ``harmonics``
    harmonics of 1 / period [Hz] (module docstring); t (N,) [s] need not be uniform but must
    cover at least one period (N samples of mean step h cover N h)."""
    t, q = real_array(t, "t"), real_array(q, "q")
    period = positive_number(period, "period")
    harmonics = count(harmonics, "harmonics", 1, HARMONICS_MAX)
    N = t.shape[0]
    if N <= 2 * harmonics + 1:
        raise DataError(f"periodic fit: {N} samples for {2 * harmonics + 1} coefficients per joint")
    span = (t[-1] - t[0]) * N / (N - 1)             # N samples of step h cover N h
    if span < period * (1 - 1e-9):
        raise DataError(f"periodic fit: the data cover {span:.6g} s, less than one period "
                        f"{period:g} s")
    wl = 2 * np.pi / period * np.arange(1, harmonics + 1)
    S, C = np.sin(np.outer(t, wl)), np.cos(np.outer(t, wl))
    coef, *_ = np.linalg.lstsq(np.column_stack([np.ones_like(t), S, C]), q, rcond=None)
    L = wl.size
    s, c = coef[1:L + 1], coef[L + 1:]                  # (L, n) sine and cosine amplitudes
    qf = coef[0] + S @ s + C @ c
    qd = C @ (s * wl[:, None]) - S @ (c * wl[:, None])
    qdd = -(S @ (s * wl[:, None] ** 2) + C @ (c * wl[:, None] ** 2))
    return qf, qd, qdd


def _check_data(model: IdentificationModel, t, q, qd, qdd, tau):
    n = model.chain.n
    arrays = {"t": t, "q": q, "qd": qd, "qdd": qdd, "tau": tau}
    out = {}
    for name, value in arrays.items():
        if value is None:
            out[name] = None
            continue
        a = real_array(value, name, "seconds" if name == "t" else "floats")
        shape = (a.shape[0],) if name == "t" else (a.shape[0] if a.ndim else 0, n)
        if a.ndim != len(shape) or a.shape != shape:
            want = "(N,)" if name == "t" else f"(N, {n}): one column per joint {list(model.chain.joint_names)}"
            raise DataError(f"{name}: expected shape {want}, got {a.shape}")
        bad = np.argwhere(~np.isfinite(a))
        if bad.size:
            where = f"sample {bad[0][0]}" + ("" if name == "t" else f", joint {model.chain.joint_names[bad[0][1]]}")
            raise DataError(f"{name}: {len(bad)} non-finite values (NaN or inf), first at {where}")
        out[name] = a
    N = out["t"].shape[0]
    for name in ("q", "qd", "qdd", "tau"):
        if out[name] is not None and out[name].shape[0] != N:
            raise DataError(f"{name} has {out[name].shape[0]} samples, t has {N}")
    if np.any(np.diff(out["t"]) <= 0):
        raise DataError("t must be strictly increasing")
    return out


def prepare_data(model: IdentificationModel, t, q, qd=None, qdd=None, tau=None, window: int = 21,
                 order: int = 4, period: float | None = None, harmonics: int | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The checked samples (t, q, qd, qdd, tau) that :func:`least_squares` fits.

    Shapes and values are checked (DataError naming the array, sample and joint); without qd
    and qdd they are estimated from q: with ``period`` [s] and ``harmonics`` of a periodic
    excitation by periodic_fit (q replaced by the fit, every sample kept), else by
    savitzky_golay (the edge samples dropped); too few samples for the base parameters is an
    error.
    """
    if (period is None) != (harmonics is None):
        raise DataError("give both period and harmonics of the excitation, or neither")
    if tau is None:
        raise DataError("tau: the measured joint torques are required")
    if (qd is None) != (qdd is None):
        raise DataError("give both qd and qdd, or neither (then they are estimated from q)")
    d = _check_data(model, t, q, qd, qdd, tau)
    if qd is None and period is not None:
        qf, qdf, qddf = periodic_fit(d["t"], d["q"], period, harmonics)
        d.update(q=qf, qd=qdf, qdd=qddf)
    elif qd is None:
        t2, qf, qdf, qddf = savitzky_golay(d["t"], d["q"], window, order)
        k = window // 2
        d.update(t=t2, q=qf, qd=qdf, qdd=qddf, tau=d["tau"][k:d["tau"].shape[0] - k])
    n, r, N = model.chain.n, model.base.count, d["t"].shape[0]
    if N * n <= r:
        raise DataError(f"{N} samples give {N * n} equations for {r} base parameters; "
                        f"need more than {r // n + 1} samples (in practice many more)")
    return d["t"], d["q"], d["qd"], d["qdd"], d["tau"]


def least_squares(model: IdentificationModel | Chain, t, q, qd=None, qdd=None, tau=None,
                  weights: np.ndarray | str | None = None, window: int = 21, order: int = 4,
                  period: float | None = None, harmonics: int | None = None
                  ) -> IdentificationResult:
    """Estimate the base parameters from samples (module docstring).

    t: (N,) [s]; q, qd, qdd, tau: (N, n) [rad, rad/s, rad/s^2, N m] (prismatic: m, N).
    qd and qdd may be None together: they are then estimated from q (savitzky_golay with
    ``window`` and ``order``; the edge samples are dropped), or with ``period`` [s] and
    ``harmonics`` by periodic_fit (prepare_data). weights: None, (n,) per-joint
    weights (1 / sigma_j), or "auto".
    """
    if isinstance(model, Chain):
        model = identification_model(model)
    d = dict(zip(("t", "q", "qd", "qdd", "tau"),
                 prepare_data(model, t, q, qd, qdd, tau, window, order, period, harmonics)))
    n, r, N = model.chain.n, model.base.count, d["t"].shape[0]
    W = stacked(model.base_regressor, d["q"], d["qd"], d["qdd"])
    y = d["tau"].reshape(-1)
    _check_excitation(W, model.base)
    w = np.ones(n)
    if weights is not None and not isinstance(weights, str):
        w = np.asarray(weights, dtype=float)
        if w.shape != (n,) or np.any(w <= 0) or not np.all(np.isfinite(w)):
            raise DataError(f"weights: expected {n} positive numbers (1 / sigma per joint), got {w!r:.80}")
    elif weights not in (None, "auto"):
        raise DataError(f"weights: expected None, 'auto' or {n} numbers, got {weights!r:.40}")
    values, cov, cond = _solve(W, y, w, n)
    if weights == "auto":
        res = (y - W @ values).reshape(N, n)
        sigma = np.sqrt(np.mean(res ** 2, axis=0) * N * n / (N * n - r))
        w = 1.0 / np.maximum(sigma, 1e-12 * sigma.max())
        values, cov, cond = _solve(W, y, w, n)
    rms = np.sqrt(np.mean((y - W @ values).reshape(N, n) ** 2, axis=0))
    return IdentificationResult(model.base.names, values, np.sqrt(np.diag(cov)), rms, cond, N,
                                cov, w)


def _solve(W: np.ndarray, y: np.ndarray, w: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, float]:
    rows = np.tile(w, W.shape[0] // n)
    Ww, yw = W * rows[:, None], y * rows
    values, *_ = np.linalg.lstsq(Ww, yw, rcond=None)
    dof = Ww.shape[0] - Ww.shape[1]
    s2 = float(np.sum((yw - Ww @ values) ** 2)) / dof
    _, s, Vt = np.linalg.svd(Ww, full_matrices=False)
    cov = (Vt.T / s ** 2) @ Vt * s2
    return values, cov, float(s[0] / s[-1])


def _check_excitation(W: np.ndarray, base: BaseParameters, tolerance: float = 1e-6) -> None:
    """Every base parameter must be excited: independent columns of the data's regressor."""
    kept, dependent = independent_columns(W, tolerance)
    unexcited = sorted(set(range(W.shape[1])) - set(kept))
    if unexcited:
        names = [base.names[j] for j in unexcited]
        raise DataError(f"the trajectory does not excite {len(names)} of {base.count} base "
                        f"parameters (their regressor columns are zero or dependent in these data): "
                        f"{', '.join(names)}; move the joints they belong to more, and with more "
                        "varied velocities and accelerations")


# ---------------------------------------------------------------------------------------------
# Excitation trajectories


DEFAULT_POSITION = {"revolute": np.pi / 2, "prismatic": 0.2}   # +- around 0 [rad | m]
DEFAULT_VELOCITY = {"revolute": 1.0, "prismatic": 0.5}         # [rad/s | m/s]
DEFAULT_ACCELERATION = 5.0                                     # [rad/s^2 | m/s^2]


@dataclass(frozen=True)
class Limits:
    """The limits an excitation trajectory keeps, per joint (n,), and where each came from.

    lower, upper [rad | m]; velocity [rad/s | m/s]; acceleration [rad/s^2 | m/s^2];
    sources: per joint, e.g. ``"position: description, velocity: default, acceleration: given"``.
    Without a limit in the description the defaults are +-pi/2 rad (+-0.2 m) around 0,
    1 rad/s (0.5 m/s) and 5 rad/s^2 (5 m/s^2); the acceleration is never in a description.
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    sources: tuple[str, ...]


def excitation_limits(chain: Chain, acceleration_limit: float | np.ndarray | None = None,
                      velocity_limit: float | np.ndarray | None = None) -> Limits:
    """The limits :func:`excitation` uses for ``chain`` (class Limits for the defaults)."""
    n = chain.n
    lo, hi, vel, srcs = [], [], [], []
    for j in chain.joints:
        pos = np.isfinite(j.lower) and np.isfinite(j.upper)
        d = DEFAULT_POSITION[j.kind]
        lo.append(j.lower if np.isfinite(j.lower) else (min(-d, j.upper - 2 * d) if np.isfinite(j.upper) else -d))
        hi.append(j.upper if np.isfinite(j.upper) else (max(d, j.lower + 2 * d) if np.isfinite(j.lower) else d))
        vel.append(j.velocity if np.isfinite(j.velocity) else DEFAULT_VELOCITY[j.kind])
        vsrc = "given" if velocity_limit is not None else ("description" if np.isfinite(j.velocity) else "default")
        srcs.append(f"position: {'description' if pos else 'default'}, velocity: {vsrc}, "
                    f"acceleration: {'given' if acceleration_limit is not None else 'default'}")
    v = np.broadcast_to(np.asarray(velocity_limit if velocity_limit is not None else vel, dtype=float), (n,))
    a = np.broadcast_to(np.asarray(acceleration_limit if acceleration_limit is not None
                                   else DEFAULT_ACCELERATION, dtype=float), (n,))
    if np.any(v <= 0) or np.any(a <= 0) or not (np.all(np.isfinite(v)) and np.all(np.isfinite(a))):
        raise DataError(f"velocity and acceleration limits must be positive and finite, got {v}, {a}")
    return Limits(np.array(lo, dtype=float), np.array(hi, dtype=float), v.copy(), a.copy(), tuple(srcs))


@dataclass(frozen=True)
class Excitation:
    """A periodic excitation trajectory sampled on t.

    t (N,) [s]; q, qd, qdd (N, n); a, b (n, L) Fourier coefficients [rad/s], q0 (n,) [rad];
    period [s]; condition: condition number of the stacked base regressor on the samples;
    limits: the limits kept (checked on the samples).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    a: np.ndarray
    b: np.ndarray
    q0: np.ndarray
    period: float
    condition: float
    limits: Limits | None = None

    def write(self, path: str | Path, joint_names: tuple[str, ...]) -> Path:
        """Write as .npz (all arrays) or .csv (t, then q, qd, qdd per joint, with a header)."""
        path = Path(path)
        if path.suffix == ".npz":
            extra = {} if self.limits is None else dict(
                lower=self.limits.lower, upper=self.limits.upper,
                velocity_limit=self.limits.velocity, acceleration_limit=self.limits.acceleration)
            np.savez(path, t=self.t, q=self.q, qd=self.qd, qdd=self.qdd, a=self.a, b=self.b,
                     q0=self.q0, period=self.period, condition=self.condition, **extra)
        elif path.suffix == ".csv":
            cols = ["t"] + [f"{k}_{j}" for k in ("q", "qd", "qdd") for j in joint_names]
            data = np.column_stack([self.t, self.q, self.qd, self.qdd])
            np.savetxt(path, data, delimiter=",", header=",".join(cols), comments="")
        else:
            raise DataError(f"{path}: write .csv or .npz")
        return path

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, qd, qdd (len(t), n) of the series at times t [s] (periodic beyond one period)."""
        return fourier(np.asarray(t, dtype=float), self.a, self.b, self.q0, 2 * np.pi / self.period)


def fourier(t: np.ndarray, a: np.ndarray, b: np.ndarray, q0: np.ndarray, w: float):
    """q, qd, qdd (N, n) of the finite Fourier series of the module docstring."""
    L = a.shape[1]
    wl = w * np.arange(1, L + 1)                      # (L,)
    S, C = np.sin(np.outer(t, wl)), np.cos(np.outer(t, wl))   # (N, L)
    q = q0 + S @ (a / wl).T - C @ (b / wl).T
    qd = C @ a.T + S @ b.T
    qdd = -S @ (a * wl).T + C @ (b * wl).T
    return q, qd, qdd


def excitation(model: IdentificationModel | Chain, period: float = 10.0, harmonics: int = 5,
               samples: int = 200, acceleration_limit: float | np.ndarray | None = None,
               velocity_limit: float | np.ndarray | None = None, iterations: int = 300,
               seed: int = 0) -> Excitation:
    """Design a Fourier excitation trajectory (module docstring).

    period [s]; harmonics L; samples on one period; acceleration_limit [rad/s^2 | m/s^2]
    (default 5); velocity_limit: default the joints' velocity limits; positions stay inside the
    joint limits (Limits and excitation_limits for the defaults where the description has none).
    """
    if isinstance(model, Chain):
        model = identification_model(model)
    period = positive_number(period, "period")
    harmonics = count(harmonics, "harmonics", 1, HARMONICS_MAX)
    samples = count(samples, "samples", 2, SAMPLES_MAX)
    iterations = count(iterations, "iterations", 0, ITERATIONS_MAX)
    seed = count(seed, "seed", 0, 2 ** 63 - 1)
    chain, n = model.chain, model.chain.n
    limits = excitation_limits(chain, acceleration_limit, velocity_limit)
    vmax, amax = limits.velocity, limits.acceleration
    w = 2 * np.pi / period
    t = np.arange(samples) * (period / samples)
    mid, half = (limits.lower + limits.upper) / 2, (limits.upper - limits.lower) / 2
    rng = np.random.default_rng(seed)

    def unpack(x):
        return x[:n * harmonics].reshape(n, harmonics), x[n * harmonics:].reshape(n, harmonics)

    def cost(x):
        a, b = unpack(x)
        q, qd, qdd = fourier(t, a, b, mid, w)
        viol = (np.maximum(np.abs(q - mid) / (0.95 * half), 1).max() - 1
                + np.maximum(np.abs(qd) / vmax, 1).max() - 1 + np.maximum(np.abs(qdd) / amax, 1).max() - 1)
        s = np.linalg.svd(stacked(model.base_regressor, q, qd, qdd), compute_uv=False)
        cond = s[0] / max(s[-1], 1e-300)
        return np.log(cond) + 100.0 * viol, cond, viol

    x = rng.normal(scale=0.1, size=2 * n * harmonics) * np.tile(np.repeat(vmax, harmonics), 2)
    best = cost(x)
    step = 0.05 * float(np.mean(vmax))
    for _ in range(iterations):
        y = x + rng.normal(scale=step, size=x.shape)
        c = cost(y)
        if c[0] < best[0]:
            x, best, step = y, c, step * 1.5
        else:
            step *= 1.5 ** (-0.25)
    a, b = unpack(x)
    q, qd, qdd = fourier(t, a, b, mid, w)
    scale = 1.0
    if best[2] > 0:                 # shrink into the limits (the condition number may rise)
        scale = 1.0 / (1.0 + best[2])
        a, b = a * scale, b * scale
        q, qd, qdd = fourier(t, a, b, mid, w)
    s = np.linalg.svd(stacked(model.base_regressor, q, qd, qdd), compute_uv=False)
    return Excitation(t, q, qd, qdd, a, b, mid.copy(), period, float(s[0] / s[-1]), limits)
