"""Identification (generator/identify.py): data from a perturbed "true" chain, simulated with the
project's numeric inverse dynamics of that chain (not the regressor), plus noise."""

from __future__ import annotations

import re
from functools import lru_cache

import numpy as np
import pytest

import generator
from generator.casadi_functions import build_functions
from generator.derive import derive
from generator.identify import (DataError, excitation, fourier, identification_model,
                                least_squares, savitzky_golay)
from generator.parameters import chain_with_parameters, standard_parameters

SIGMA = 0.05      # torque noise [N m]


@lru_cache(maxsize=None)
def setup(robot: str):
    chain = generator.read(robot)
    model = identification_model(chain, friction=True)
    rng = np.random.default_rng(2)
    pi = standard_parameters(chain, joints=True)
    n = chain.n
    # Seeded perturbation: masses and inertias +-20 %, centres of mass moved by up to 2 cm,
    # friction added; the result is checked to be physically consistent.
    links = []
    for link in chain.links:
        m = link.mass * rng.uniform(0.8, 1.2)
        com = np.array(link.com) + rng.uniform(-0.02, 0.02, 3)
        I = link.tensor() * rng.uniform(0.8, 1.2)
        from generator.description import Inertial
        from generator.parameters import link_parameters
        links.append(link_parameters(Inertial(m, tuple(com), (I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2]))))
    joints = np.column_stack([pi[10 * n::3] + 0.01, rng.uniform(0.1, 0.5, n), rng.uniform(0.1, 1.0, n)])
    true = chain_with_parameters(chain, np.concatenate(links + [joints.ravel()]))
    exc = excitation(model, period=8.0, harmonics=4, iterations=60, seed=1)
    return chain, model, true, exc


def simulate(true, exc, dt=0.01, periods=2, seed=0):
    t = np.arange(0, periods * exc.period, dt)
    q, qd, qdd = fourier(t, exc.a, exc.b, exc.q0, 2 * np.pi / exc.period)
    f = build_functions(derive(true))["inverse_dynamics"].function.map(len(t))
    tau = np.array(f(q.T, qd.T, qdd.T)).T
    return t, q, qd, qdd, tau + np.random.default_rng(seed).normal(scale=SIGMA, size=tau.shape)


@pytest.mark.parametrize("robot", ["planar2", "puma560"])
def test_recovers_true_base_parameters(robot):
    chain, model, true, exc = setup(robot)
    t, q, qd, qdd, tau = simulate(true, exc)
    res = least_squares(model, t, q, qd, qdd, tau)
    expected = model.base.from_standard(standard_parameters(true, joints=True))
    # Unbiased estimate with Gaussian noise: every error within 5 standard deviations, and the
    # residual is the noise (rms within 10 % of SIGMA).
    assert np.all(np.abs(res.values - expected) <= 5 * res.std), \
        dict(zip(res.names, (res.values - expected) / res.std))
    assert np.allclose(res.residual_rms, SIGMA, rtol=0.1)
    assert res.condition < 1e4 and res.samples == len(t)
    # The standard deviations follow from the noise: SIGMA^2 (W^T W)^-1 (weights 1).
    assert np.all(res.std > 0)
    auto = least_squares(model, t, q, qd, qdd, tau, weights="auto")
    assert np.all(np.abs(auto.values - expected) <= 5 * auto.std)


def test_positions_only():
    """q alone: qd, qdd by Savitzky-Golay; the estimates stay within 5 sigma."""
    chain, model, true, exc = setup("planar2")
    t, q, qd, qdd, tau = simulate(true, exc, dt=0.005)
    tt, qf, qdf, qddf = savitzky_golay(t, q, window=21, order=4)
    k = 10
    assert np.allclose(qdf, qd[k:-k], atol=1e-5 * np.abs(qd).max())
    assert np.allclose(qddf, qdd[k:-k], atol=1e-4 * np.abs(qdd).max())
    res = least_squares(model, t, q, tau=tau)
    expected = model.base.from_standard(standard_parameters(true, joints=True))
    assert res.samples == len(t) - 2 * k
    assert np.all(np.abs(res.values - expected) <= 5 * res.std)


def test_excitation_respects_limits_and_writes(tmp_path):
    chain, model, _, exc = setup("puma560")
    lo = np.array([j.lower for j in chain.joints])
    hi = np.array([j.upper for j in chain.joints])
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi / 2), np.where(np.isfinite(hi), hi, np.pi / 2)
    assert np.all(exc.q >= lo) and np.all(exc.q <= hi)
    assert np.all(np.abs(exc.qdd) <= 5.0 + 1e-12)
    vmax = np.array([j.velocity if np.isfinite(j.velocity) else 1.0 for j in chain.joints])
    assert np.all(np.abs(exc.qd) <= vmax + 1e-12)
    assert np.isfinite(exc.condition) and exc.condition < 1e4
    # periodic: the series matches at t and t + period
    q1, *_ = fourier(exc.t + exc.period, exc.a, exc.b, exc.q0, 2 * np.pi / exc.period)
    assert np.allclose(q1, exc.q, atol=1e-12)
    # the optimisation improved on the starting point (the same design with no iteration)
    start = excitation(model, period=8.0, harmonics=4, iterations=0, seed=1)
    assert exc.condition < start.condition
    csv = exc.write(tmp_path / "exc.csv", chain.joint_names)
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data.shape == (len(exc.t), 1 + 3 * chain.n)
    assert open(csv).readline().startswith("t,q_" + chain.joint_names[0])
    npz = np.load(exc.write(tmp_path / "exc.npz", chain.joint_names))
    assert np.array_equal(npz["qdd"], exc.qdd)


def test_bad_data_errors():
    chain, model, true, exc = setup("planar2")
    t, q, qd, qdd, tau = simulate(true, exc)
    with pytest.raises(DataError, match=r"q: expected shape \(N, 2\)"):
        least_squares(model, t, q[:, :1], qd, qdd, tau)
    bad = tau.copy()
    bad[7, 1] = np.nan
    with pytest.raises(DataError, match="tau: 1 non-finite values .* sample 7, joint q2"):
        least_squares(model, t, q, qd, qdd, bad)
    with pytest.raises(DataError, match="samples give 6 equations"):
        least_squares(model, t[:3], q[:3], qd[:3], qdd[:3], tau[:3])
    with pytest.raises(DataError, match="tau has"):
        least_squares(model, t, q, qd, qdd, tau[:-1])
    with pytest.raises(DataError, match="strictly increasing"):
        least_squares(model, t[::-1], q, qd, qdd, tau)
    # Joint 2 held still: the parameters of link 2 and joint 2's friction are not excited.
    q2, qd2, qdd2 = q.copy(), qd.copy(), qdd.copy()
    q2[:, 1], qd2[:, 1], qdd2[:, 1] = 0.3, 0.0, 0.0
    with pytest.raises(DataError, match="does not excite") as err:
        least_squares(model, t, q2, qd2, qdd2, tau)
    assert "fv_2" in str(err.value) and "fc_2" in str(err.value)


def test_periodic_fit_differentiates_a_periodic_excitation():
    """The fit of the excitation's Fourier series: exact on noise-free data (against the series'
    own analytic qd, qdd), and with position noise far less noisy than Savitzky-Golay."""
    from generator.identify import periodic_fit
    _, _, _, exc = setup("planar2")
    t = np.arange(0, 3 * exc.period, 0.01)
    q, qd, qdd = fourier(t, exc.a, exc.b, exc.q0, 2 * np.pi / exc.period)
    qf, qdf, qddf = periodic_fit(t, q, exc.period, exc.a.shape[1])
    assert np.allclose(qf, q, atol=1e-12) and np.allclose(qdf, qd, atol=1e-11)
    assert np.allclose(qddf, qdd, atol=1e-10)
    sigma = 1e-4
    noisy = q + np.random.default_rng(0).normal(scale=sigma, size=q.shape)
    _, _, qddf = periodic_fit(t, noisy, exc.period, exc.a.shape[1])
    w = 2 * np.pi / exc.period * np.arange(1, exc.a.shape[1] + 1)
    predicted = sigma * np.sqrt(2 / len(t) * np.sum(w ** 4))          # module docstring
    assert np.std(qddf - qdd) < 2 * predicted
    _, _, _, qdd_sg = savitzky_golay(t, noisy)
    assert np.std(qdd_sg - qdd[10:-10]) > 100 * np.std(qddf - qdd)


def test_periodic_fit_in_least_squares_and_errors():
    from generator.identify import periodic_fit
    chain, model, true, exc = setup("planar2")
    t, q, qd, qdd, tau = simulate(true, exc)
    res = least_squares(model, t, q, tau=tau, period=exc.period, harmonics=exc.a.shape[1])
    expected = model.base.from_standard(standard_parameters(true, joints=True))
    assert res.samples == len(t)                     # no edge samples dropped
    assert np.all(np.abs(res.values - expected) <= 5 * res.std)
    with pytest.raises(DataError, match="less than one period"):
        periodic_fit(t[:100], q[:100], exc.period, 4)
    with pytest.raises(DataError, match="harmonics: expected a whole number >= 1"):
        periodic_fit(t, q, exc.period, 0)
    with pytest.raises(DataError, match="both period and harmonics"):
        least_squares(model, t, q, tau=tau, period=exc.period)


def test_non_numeric_arrays_and_non_integer_counts_are_refused():
    """least_squares cast a datetime64 t to days and text to floats without a word, and
    excitation(harmonics=2.7) failed inside NumPy's reshape: each is a DataError naming the field."""
    from generator.identify import periodic_fit
    chain, model, true, exc = setup("planar2")
    t, q, qd, qdd, tau = simulate(true, exc)
    stamps = np.datetime64("2024-01-01") + np.arange(len(t)).astype("timedelta64[ms]")
    for bad, message in ((stamps, "t: expected real numbers (seconds), got an array of datetime64"),
                         (t.astype(str), "t: expected real numbers (seconds), got an array of <U"),
                         (t + 0j, "t: expected real numbers (seconds), got an array of complex")):
        with pytest.raises(DataError, match=re.escape(message)):
            least_squares(model, bad, q, qd, qdd, tau)
    with pytest.raises(DataError, match=re.escape("tau: expected real numbers (floats), got an array of <U")):
        least_squares(model, t, q, qd, qdd, tau.astype(str))
    for kwargs, message in ((dict(harmonics=2.7), "harmonics: expected a whole number >= 1 and <= 1,000, got 2.7"),
                            (dict(harmonics=True), "harmonics: expected a whole number"),
                            (dict(samples=10 ** 12), "samples: expected a whole number >= 2"),
                            (dict(samples="200"), "samples: expected a whole number"),
                            (dict(iterations=-1), "iterations: expected a whole number >= 0"),
                            (dict(period=float("nan")), "period: expected a finite number > 0")):
        with pytest.raises(DataError, match=re.escape(message)):
            excitation(model, **kwargs)
    with pytest.raises(DataError, match="harmonics: expected a whole number >= 1 and <= 1,000, got 2.7"):
        least_squares(model, t, q, tau=tau, period=exc.period, harmonics=2.7)
    with pytest.raises(DataError, match="harmonics: expected a whole number"):
        periodic_fit(t, q, exc.period, 1e12)
    with pytest.raises(DataError, match="window: expected a whole number"):
        savitzky_golay(t, q, window=21.5)
