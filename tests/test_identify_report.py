"""Identification end to end: consistent standard parameters, data files, the excite and identify
commands, the identified description (generated and compared with the data), the experiment.

Data come from a perturbed "true" chain simulated with the project's numeric inverse dynamics of
that chain (its own derivation, not the regressor), plus noise (test_identify.setup/simulate)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

import generator
from cli import main
from conftest import DATA
from generator.casadi_functions import build_functions
from generator.consistent import (consistent_parameters, from_pseudo_inertia,
                                  link_parameters_and_jacobian, link_theta, pseudo_inertia)
from generator.derive import derive
from generator.description import check_inertial
from generator.identify import DataError
from generator.identify_data import MotionData, read_data
from generator.identify_report import identify_chain
from generator.parameters import standard_parameters
from test_identify import SIGMA, setup, simulate

ODD = str(DATA / "odd_chain.yaml")


def inverse_dynamics(chain, q, qd, qdd):
    f = build_functions(derive(chain))["inverse_dynamics"].function.map(q.shape[0])
    return np.array(f(q.T, qd.T, qdd.T)).T


def write_csv(path, t, q, tau, qd=None, qdd=None, names=None):
    label = (lambda k, i: f"{k}{i + 1}") if names is None else (lambda k, i: f"{k}_{names[i]}")
    cols, arrays = ["t"], [t[:, None]]
    for k, a in (("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau)):
        if a is not None:
            cols += [label(k, i) for i in range(a.shape[1])]
            arrays.append(a)
    np.savetxt(path, np.hstack(arrays), delimiter=",", header=",".join(cols), comments="")
    return path


def test_log_cholesky_map():
    """The parameterisation against finite differences, its inverse, and its image: every
    theta is a physical body (mass > 0, pseudo-inertia positive definite, triangle inequality)."""
    rng = np.random.default_rng(0)
    for _ in range(20):
        th = rng.normal(size=10)
        pi, D = link_parameters_and_jacobian(th)
        h = 1e-6
        Dn = np.column_stack([(link_parameters_and_jacobian(th + h * e)[0]
                               - link_parameters_and_jacobian(th - h * e)[0]) / (2 * h) for e in np.eye(10)])
        assert np.allclose(D, Dn, atol=1e-7 * max(1, np.abs(D).max()))
        assert np.allclose(link_parameters_and_jacobian(link_theta(pi))[0], pi, atol=1e-12 * np.abs(pi).max())
        assert np.allclose(from_pseudo_inertia(pseudo_inertia(pi)), pi)
        from generator.parameters import inertial_from_parameters
        assert pi[0] > 0 and np.linalg.eigvalsh(pseudo_inertia(pi)).min() > 0
        check_inertial(inertial_from_parameters(pi), "test", "theta", "strict")


@pytest.mark.parametrize("robot", ["planar2", "puma560", ODD])
def test_identified_chain_fits_the_data(robot):
    """The consistent standard parameters are physical and their independent inverse dynamics
    (a new derivation of the identified chain) fits the data to the noise level; the nominal
    description does not. PUMA's link 3 violates the triangle inequality in the description;
    the identified one is strict."""
    chain, model, true, exc = setup(robot)
    t, q, qd, qdd, tau = simulate(true, exc)
    ident = identify_chain(chain, MotionData(t, q, qd, qdd, tau))
    for link in ident.chain.links:
        check_inertial(link, "identified", "link", "strict")
    rms = np.sqrt(np.mean((tau - inverse_dynamics(ident.chain, q, qd, qdd)) ** 2, axis=0))
    assert np.all(rms < 1.25 * SIGMA), rms
    assert np.allclose(rms, ident.rms("identified"), rtol=1e-6)
    assert np.all(ident.rms("base") < 1.1 * SIGMA)
    assert ident.rms("nominal").max() > 5 * SIGMA       # the perturbation is visible
    assert ident.estimate.converged
    # the base projection fits the least-squares estimate: chi^2 well below 3 x its dimension
    assert ident.estimate.base_chi2 < 3 * model.base.count


def test_consistent_with_exact_base_values_is_the_truth_in_identifiable_directions():
    """Given the true base parameters with a tiny covariance, the estimate's base projection
    reproduces them (relative 1e-6), whatever the prior does in the null space."""
    chain, model, true, _ = setup("puma560")
    pib = model.base.from_standard(standard_parameters(true, joints=True))
    cov = np.diag((1e-8 * np.maximum(np.abs(pib), 1e-3)) ** 2)
    est = consistent_parameters(model.base.K, pib, cov, standard_parameters(chain, True), chain.n)
    assert np.allclose(model.base.K @ est.pi, pib, rtol=1e-6, atol=1e-8 * np.abs(pib).max())


def test_data_files(tmp_path):
    chain, model, true, exc = setup("planar2")
    t, q, qd, qdd, tau = simulate(true, exc)
    by_index = read_data(write_csv(tmp_path / "a.csv", t, q, tau, qd, qdd), chain)
    by_name = read_data(write_csv(tmp_path / "b.csv", t, q, tau, names=chain.joint_names), chain)
    assert np.allclose(by_index.qdd, qdd) and np.allclose(by_name.tau, tau) and by_name.qd is None
    np.savez(tmp_path / "c.npz", t=t, q=q, tau=tau)
    assert np.array_equal(read_data(tmp_path / "c.npz", chain).q, q)
    bad = tmp_path / "bad.csv"
    cases = [("t,q1,tau1,tau2\n0,1,2,3\n", "columns q2 are missing"),
             ("t,q1,q2,tau1,tau2,foo\n0,1,2,3,4,5\n", "unknown columns foo"),
             ("time,q1\n", "header starting with 't'"),
             ("t,q1,q2,tau1,tau2\n0,1,2,3\n", "line 2 has 4 values"),
             ("t,q1,q2,tau1,tau2\n0,1,x,3,4\n", "line 2, column 'q2': expected a number, got 'x'"),
             ("t,q1,q2\n0,1,2\n", "no tau columns")]
    for text, message in cases:
        bad.write_text(text)
        with pytest.raises(DataError, match=message) as err:
            read_data(bad, chain)
        assert str(err.value).startswith(str(bad))
    np.savez(tmp_path / "d.npz", t=t, q=q)
    with pytest.raises(DataError, match="arrays tau are missing"):
        read_data(tmp_path / "d.npz", chain)


def test_non_numeric_time_and_counts_are_refused(tmp_path):
    """A datetime64 or text time column, a bool array, and a periodic excitation's harmonics of
    2.7 (truncated to 2), -1, 1e12, inf (an OverflowError traceback) or nan, or a period of 'x':
    each a DataError naming the file and the field, nothing cast or truncated."""
    chain = generator.read("planar2")
    t = np.linspace(0.0, 1.0, 11)
    q, tau = np.zeros((11, 2)), np.ones((11, 2))
    stamps = np.datetime64("2024-01-01T00:00:00") + np.arange(11).astype("timedelta64[s]")
    arrays = {"datetime": ({"t": stamps}, "array 't' holds datetime64"),
              "text": ({"t": t.astype(str)}, "array 't' holds <U"),
              "bool": ({"t": t > 0.5}, "array 't' holds bool"),
              "harm27": ({"period": 1.0, "harmonics": 2.7}, "harmonics: expected a whole number >= 1"),
              "harm_neg": ({"period": 1.0, "harmonics": -1}, "harmonics: expected a whole number >= 1"),
              "harm_huge": ({"period": 1.0, "harmonics": 10 ** 12}, "harmonics: expected a whole number"),
              "harm_inf": ({"period": 1.0, "harmonics": np.inf}, "harmonics: expected a whole number"),
              "harm_nan": ({"period": 1.0, "harmonics": np.nan}, "harmonics: expected a whole number"),
              "harm_vec": ({"period": 1.0, "harmonics": [2, 3]}, "'harmonics' must be a scalar"),
              "period_neg": ({"period": -1.0, "harmonics": 2}, "period: expected a finite number > 0")}
    for name, (changes, message) in arrays.items():
        path = tmp_path / f"{name}.npz"
        np.savez(path, **{"t": t, "q": q, "tau": tau, **changes})
        with pytest.raises(DataError, match=re.escape(message)) as err:
            read_data(path, chain)
        assert str(err.value).startswith(str(path))
    csv = tmp_path / "stamped.csv"
    csv.write_text("t,q1,q2,tau1,tau2\n2024-01-01T00:00:00,0,0,1,1\n")
    with pytest.raises(DataError, match=r"line 2, column 't': expected a number \(seconds\), got '2024"):
        read_data(csv, chain)


def _npy_header(shape) -> bytes:
    import io
    from numpy.lib import format as npy
    out = io.BytesIO()
    npy.write_array_header_1_0(out, {"descr": "<f8", "fortran_order": False, "shape": shape})
    return out.getvalue()


def test_hostile_npz_files_are_refused_before_decompressing(tmp_path):
    """Not a zip, a header claiming 10^12 numbers, a zip bomb (3.2 GB of zeros in 3 MB), complex
    numbers and a truncated array: each a one-line DataError naming the file, none read into
    memory; an array identification does not use is never decompressed."""
    import zipfile
    chain = generator.read("planar2")
    t = np.linspace(0.0, 1.0, 11)
    (tmp_path / "notzip.npz").write_bytes(b"PK\x03\x04" + bytes(100))
    with zipfile.ZipFile(tmp_path / "liar.npz", "w") as z:
        z.writestr("t.npy", _npy_header((10 ** 12,)) + bytes(24))
    with zipfile.ZipFile(tmp_path / "bomb.npz", "w", zipfile.ZIP_DEFLATED) as z:
        with z.open("t.npy", "w", force_zip64=True) as member:
            member.write(_npy_header((400_000_000,)))
            for _ in range(191):
                member.write(bytes(1 << 24))
    np.savez(tmp_path / "complex.npz", t=t, q=np.zeros((11, 2), complex), tau=np.zeros((11, 2)))
    with zipfile.ZipFile(tmp_path / "short.npz", "w") as z:
        z.writestr("t.npy", _npy_header((100,)) + bytes(16))
    cases = {"notzip": "not a zip file", "liar": r"declares shape \(1000000000000,\)",
             "bomb": "bytes uncompressed; at most", "complex": "holds complex128, expected real",
             "short": "EOF"}
    for name, message in cases.items():
        path = tmp_path / f"{name}.npz"
        with pytest.raises(DataError, match=message) as err:
            read_data(path, chain)
        assert str(err.value).startswith(f"{path}: not a readable .npz file")
    with zipfile.ZipFile(tmp_path / "extra.npz", "w") as z:     # an unused array: not read
        z.writestr("notes.npy", _npy_header((10 ** 12,)))
        for key, value in {"t": t, "q": np.zeros((11, 2)), "tau": np.ones((11, 2))}.items():
            with z.open(f"{key}.npy", "w") as member:
                np.lib.format.write_array(member, value)
    assert np.array_equal(read_data(tmp_path / "extra.npz", chain).tau, np.ones((11, 2)))


@pytest.fixture(scope="module")
def planar_run(tmp_path_factory):
    """`identify planar2` from a position-only CSV through the CLI."""
    tmp = tmp_path_factory.mktemp("ident")
    chain, model, true, exc = setup("planar2")
    t, q, qd, qdd, tau = simulate(true, exc, dt=0.005)
    csv = write_csv(tmp / "run.csv", t, q, tau)
    assert main(["identify", "planar2", "--data", str(csv), "--out", str(tmp / "out")]) == 0
    return tmp, chain, true, (t, q, qd, qdd, tau)


def test_identify_command_writes_report(planar_run):
    tmp, chain, true, _ = planar_run
    rep = json.loads((tmp / "out" / "report.json").read_text())
    assert rep["base_parameter_count"] == 11 and rep["friction"] is True
    assert all(v < 1.2 * SIGMA for v in rep["residual_rms"]["base"].values())
    assert "Izz_1R" in [p["name"] for p in rep["parameters"]]
    assert all(p["std"] > 0 for p in rep["parameters"])
    assert "| Izz_1R |" in (tmp / "out" / "report.md").read_text()
    for j, name in enumerate(chain.joint_names):
        assert (tmp / "out" / f"prediction_{j + 1}_{name}.png").stat().st_size > 1000


def test_identified_description_generates_and_fits(planar_run, tmp_path):
    """`generate` accepts the identified DH description; its compiled inverse dynamics fits the
    recorded torques to the noise level (the samples away from the filter's edges)."""
    tmp, chain, true, (t, q, qd, qdd, tau) = planar_run
    desc = tmp / "out" / "planar2_identified.yaml"
    assert main(["generate", str(desc), "--out", str(tmp_path)]) == 0
    robot = generator.load(desc, out=tmp_path)
    pred = np.array([robot.inverse_dynamics(a, b, c) for a, b, c in zip(q, qd, qdd)])
    rms = np.sqrt(np.mean((tau - pred)[20:-20] ** 2, axis=0))
    assert np.all(rms < 1.3 * SIGMA), rms


def test_identified_urdf_description_round_trips(tmp_path):
    """A URDF chain's identified description (URDF + YAML wrapper) reads back to the identified
    chain's parameters (every standard and joint parameter to 1e-9 relative)."""
    from generator.identify_report import write_outputs
    from generator.robots import resolve
    chain, model, true, exc = setup(ODD)
    t, q, qd, qdd, tau = simulate(true, exc)
    ident = identify_chain(chain, MotionData(t, q, qd, qdd, tau))
    rep = write_outputs(ident, resolve(ODD), tmp_path, "sim", plots=False)
    back = generator.read(rep["identified_description"])
    a, b = standard_parameters(back, joints=True), standard_parameters(ident.chain, joints=True)
    assert np.allclose(a, b, rtol=1e-9, atol=1e-12 * np.abs(b).max())
    assert back.gravity == chain.gravity and back.n == chain.n


def test_identify_command_errors(tmp_path, capsys):
    chain, model, true, exc = setup("planar2")
    t, q, qd, qdd, tau = simulate(true, exc)
    bad = tmp_path / "bad.csv"
    tau_nan = tau.copy()
    tau_nan[5, 0] = np.nan
    q_still = q.copy()
    q_still[:, 1] = 0.3
    qd_still, qdd_still = qd.copy(), qdd.copy()
    qd_still[:, 1] = qdd_still[:, 1] = 0.0
    cases = [(dict(t=t, q=q[:, :1], tau=tau), "columns q2 are missing"),
             (dict(t=t, q=q, tau=tau_nan), "tau: 1 non-finite values"),
             (dict(t=t[:3], q=q[:3], tau=tau[:3], qd=qd[:3], qdd=qdd[:3]), "samples give 6 equations"),
             (dict(t=t, q=q_still, tau=tau, qd=qd_still, qdd=qdd_still), "does not excite .*fv_2")]
    for arrays, message in cases:
        write_csv(bad, arrays["t"], arrays["q"], arrays["tau"], arrays.get("qd"), arrays.get("qdd"))
        assert main(["identify", "planar2", "--data", str(bad), "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err
        assert f"error: {bad}: " in err and "Traceback" not in err
        assert re.search(message, err), err
    assert not (tmp_path / "o" / "report.json").exists()


def test_excite_command(tmp_path, capsys):
    out = tmp_path / "exc"
    assert main(["excite", "planar2", "--period", "4", "--harmonics", "3", "--samples", "80",
                 "--iterations", "20", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "condition number" in text and "position: default" in text
    data = np.load(out / "excitation.npz")
    assert data["q"].shape == (80, 2)
    assert np.all(data["q"] >= data["lower"]) and np.all(data["q"] <= data["upper"])
    assert np.all(np.abs(data["qd"]) <= data["velocity_limit"] + 1e-12)
    assert np.all(np.abs(data["qdd"]) <= data["acceleration_limit"] + 1e-12)
    assert (out / "excitation.png").stat().st_size > 1000 and (out / "excitation.csv").is_file()
    # planar2 has no limits: the defaults +-pi/2 rad, 1 rad/s, 5 rad/s^2
    assert np.allclose(data["upper"], np.pi / 2) and np.allclose(data["velocity_limit"], 1.0)


def test_experiment_small(tmp_path):
    """The Sawyer experiment at small settings: the identified model predicts the true torques
    on a validation trajectory far better than the description, and both descriptions read."""
    from generator.identify_experiment import experiment
    res = experiment("sawyer", period=6.0, harmonics=3, samples=100, iterations=5, dt=0.02,
                     periods=1, out=tmp_path, plots=False)
    m = res.metrics
    before = np.array(m["torque_rms_validation"]["nominal"])
    after = np.array(m["torque_rms_validation"]["identified"])
    assert np.all(after < before / 3), (before, after)
    assert m["base_parameter_errors"]["relative_error_norm"] < 0.1
    assert abs(res.true.links[-1].mass - generator.read("sawyer").links[-1].mass) > 0.5  # payload
    assert generator.read(res.identified_description).n == 7
    assert generator.read(res.true_description).links[-1].mass == pytest.approx(res.true.links[-1].mass)
    assert (tmp_path / "metrics.json").is_file()


def test_without_friction_keeps_the_description_joint_parameters():
    """--no-friction: the rigid-body parameters are fitted to tau minus the description's joint
    torques, and the identified chain keeps the description's armature and friction (PUMA's)."""
    from generator.parameters import chain_with_parameters
    chain, model, true, exc = setup("puma560")
    rigid_true = chain_with_parameters(chain, standard_parameters(true)[:10 * chain.n])
    assert rigid_true.joints == chain.joints
    t, q, qd, qdd, tau = simulate(rigid_true, exc)
    ident = identify_chain(chain, MotionData(t, q, qd, qdd, tau), friction=False)
    assert ident.chain.joints == chain.joints and ident.model.base.friction is False
    rms = np.sqrt(np.mean((tau - inverse_dynamics(ident.chain, q, qd, qdd)) ** 2, axis=0))
    assert np.all(rms < 1.25 * SIGMA), rms


def test_npz_with_period_uses_the_periodic_fit(tmp_path):
    """An NPZ that carries the excitation's period and harmonics (or its coefficients a) is
    differentiated by the periodic fit: every sample is kept."""
    from generator.identify_data import read_data
    from generator.identify_experiment import experiment
    res = experiment("planar2", samples=60, iterations=3, periods=2, out=tmp_path, plots=False)
    data = read_data(tmp_path / "measured.npz", res.true)
    assert (data.period, data.harmonics) == (10.0, 5)
    assert res.ident.result.samples == len(data.t)
    assert res.ident.differentiation == "periodic fit of q (period 10 s, 5 harmonics)"
    assert "periodic fit of q" in (tmp_path / "report.md").read_text()
    d = dict(np.load(tmp_path / "measured.npz"))
    del d["harmonics"]
    np.savez(tmp_path / "a.npz", a=np.zeros((2, 3)), **d)
    assert read_data(tmp_path / "a.npz", res.true).harmonics == 3
    del d["period"]
    np.savez(tmp_path / "h.npz", harmonics=4, **d)
    with pytest.raises(DataError, match="needs both 'period' and 'harmonics'"):
        read_data(tmp_path / "h.npz", res.true)
