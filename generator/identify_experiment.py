"""The identification experiment: a simulated "true" robot, an excitation run, identification.

The "true" robot is the description with a seeded, documented perturbation (:func:`perturbed`):
per link the mass and the inertia about the centre of mass scaled by independent factors
uniform in [1 - mass_scale, 1 + mass_scale] and [1 - inertia_scale, 1 + inertia_scale], the
centre of mass moved by a vector uniform in [-com_shift, com_shift]^3 [m] (link frame); a payload
(a solid sphere, default 1 kg of radius 5 cm, centred payload_com = (0, 0, 0.05) m in the last
link's frame) added to the last link; per joint armature + uniform [0, 0.05] kg m^2, viscous
friction + uniform [0.1, 0.5] N m s/rad and Coulomb friction + uniform [0.1, 1.0] N m.

The run: the excitation trajectory (identify.excitation, designed on the NOMINAL model) is
sampled every ``dt`` for ``periods`` periods; the true torques come from the project's numeric
inverse dynamics of the true chain (casadi_functions.build_functions of its own derivation,
independent of the regressor); the sensors add Gaussian noise, torque_noise [N m] on tau and
position_noise [rad] on q; qd and qdd are NOT given to identification, they come from q by the
periodic fit of identify.py (the measured data carry the excitation's period and harmonics, as
an excitation file does; ``periodic=False`` uses the Savitzky-Golay filter instead).
Identification (identify_report.identify_chain, friction identified) then yields base
parameters and an identified chain.

The default run is 20 periods of 10 s at 100 Hz (20000 samples). Identification error is
estimation noise, not bias (measured on Sawyer, seed 0: the base-parameter errors are about one
standard deviation each; without sensor noise the identified model tracks the circle within
1.2x of the exact one; with the torque noise alone 0.064 mm, with the position noise alone
0.017 mm after 2 periods), so the tracking error after identification falls with the length of
the run: 2 periods (the previous default) gave 0.054 mm rms on the circle against 0.011 mm of
the exact model, 20 periods 0.011 to 0.016 mm over noise seeds
(``python -m controllers.experiments.identified sawyer``).

Reported: torque prediction error (rms per joint of the noise-free true torque minus the model's)
before (the description) and after (the identified chain), on the excitation and on a
validation trajectory (a second Fourier trajectory, seed + 1, not optimised); base-parameter
errors against the true base parameters (absolute, in standard deviations); masses per link.
The true and identified chains are written as descriptions into ``out`` (for the controller
experiments: run computed torque on the true plant with the identified model).
"""

from __future__ import annotations

import json
import tempfile
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from .description import Chain, Inertial
from .identify import Excitation, excitation
from .identify_data import MotionData
from .identify_report import Identified, identify_chain, write_chain_description, write_outputs
from .parameters import chain_with_parameters, link_parameters, standard_parameters


@dataclass(frozen=True)
class Perturbation:
    """The documented perturbation of :func:`perturbed` (module docstring); lengths [m],
    masses [kg]."""

    seed: int = 0
    mass_scale: float = 0.2
    inertia_scale: float = 0.2
    com_shift: float = 0.02
    payload_mass: float = 1.0
    payload_com: tuple[float, float, float] = (0.0, 0.0, 0.05)
    payload_radius: float = 0.05


def perturbed(chain: Chain, p: Perturbation = Perturbation()) -> Chain:
    """The "true" chain: ``chain`` perturbed as the module docstring says (physically checked)."""
    rng = np.random.default_rng(p.seed)
    parts = []
    for link in chain.links:
        m = link.mass * rng.uniform(1 - p.mass_scale, 1 + p.mass_scale)
        com = np.array(link.com) + rng.uniform(-p.com_shift, p.com_shift, 3)
        I = link.tensor() * rng.uniform(1 - p.inertia_scale, 1 + p.inertia_scale)
        parts.append(link_parameters(Inertial(m, tuple(com), (I[0, 0], I[0, 1], I[0, 2], I[1, 1],
                                                              I[1, 2], I[2, 2]))))
    sphere = 0.4 * p.payload_mass * p.payload_radius ** 2
    parts[-1] = parts[-1] + link_parameters(Inertial(p.payload_mass, p.payload_com,
                                                     (sphere, 0.0, 0.0, sphere, 0.0, sphere)))
    n = chain.n
    nominal = standard_parameters(chain, joints=True)[10 * n:].reshape(n, 3)
    joints = nominal + np.column_stack([rng.uniform(0, 0.05, n), rng.uniform(0.1, 0.5, n),
                                        rng.uniform(0.1, 1.0, n)])
    true = chain_with_parameters(chain, np.concatenate(parts + [joints.ravel()]))
    return replace(true, name=f"{chain.name}_true")


@dataclass(frozen=True)
class ExperimentResult:
    """What :func:`experiment` produced.

    true, identified: the chains; true_description, identified_description: their files;
    excitation: the trajectory; ident: the identification (identify_report.Identified);
    metrics: the numbers of the report (also metrics.json in ``folder``).
    """

    true: Chain
    identified: Chain
    true_description: Path
    identified_description: Path
    excitation: Excitation
    ident: Identified
    metrics: dict
    folder: Path


def _torques(chain: Chain, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Inverse dynamics of ``chain`` (its own derivation) at the samples, (N, n) [N m | N]."""
    from .casadi_functions import build_functions
    from .derive import derive
    f = build_functions(derive(chain))["inverse_dynamics"].function.map(q.shape[0])
    return np.array(f(q.T, qd.T, qdd.T)).T


def _rms(e: np.ndarray) -> list[float]:
    return np.sqrt(np.mean(e ** 2, axis=0)).tolist()


def experiment(robot: str = "sawyer", perturbation: Perturbation = Perturbation(),
               period: float = 10.0, harmonics: int = 5, samples: int = 200,
               iterations: int = 100, dt: float = 0.01, periods: int = 20,
               torque_noise: float = 0.1, position_noise: float = 1e-4, noise_seed: int = 1,
               out: str | Path | None = None, plots: bool = True, periodic: bool = True
               ) -> ExperimentResult:
    """Run the experiment of the module docstring on ``robot`` and write into ``out`` (default a
    new temporary folder): the measured data (measured.npz: t, noisy q, noisy tau; the input
    of ``robot-dyngen identify ROBOT --data out/measured.npz``), the true and identified
    descriptions, report.md/json and figures of the identification, and metrics.json.

    iterations: of the excitation design; dt [s]: sampling step; torque_noise [N m] and
    position_noise [rad]: standard deviations of the sensor noise; periodic: differentiate q by
    the periodic fit (else Savitzky-Golay).
    """
    from .regressor import regressor_functions
    from .robots import read, resolve
    from .identify import SAMPLES_MAX, DataError, count, identification_model, positive_number
    period, dt = positive_number(period, "period"), positive_number(dt, "dt")
    periods = count(periods, "periods", 1, SAMPLES_MAX)
    if periods * period / dt > SAMPLES_MAX:
        raise DataError(f"periods * period / dt: {periods} periods of {period:g} s sampled every "
                        f"{dt:g} s are {periods * period / dt:.3g} samples; at most {SAMPLES_MAX:,}")
    for name, value in (("torque_noise", torque_noise), ("position_noise", position_noise)):
        if value != 0:
            positive_number(value, name)
    noise_seed = count(noise_seed, "noise_seed", 0, 2 ** 63 - 1)
    perturbation_seed = count(perturbation.seed, "perturbation.seed", 0, 2 ** 63 - 1)
    from .arguments import folder as out_folder
    given = out_folder(out, "experiment")    # None, or a non-empty path: out=5 or "" is refused
    chain = read(robot)
    folder = given if given is not None else Path(tempfile.mkdtemp(prefix=f"identify-{chain.name}-"))
    F = regressor_functions(chain)
    model = identification_model(chain, friction=True, functions=F)
    true = perturbed(chain, perturbation)
    exc = excitation(model, period=period, harmonics=harmonics, samples=samples,
                     iterations=iterations, seed=perturbation_seed)
    t = np.arange(0.0, periods * period, dt)
    q, qd, qdd = exc.sample(t)
    tau_true = _torques(true, q, qd, qdd)
    rng = np.random.default_rng(noise_seed)
    data = MotionData(t, q + rng.normal(scale=position_noise, size=q.shape), None, None,
                      tau_true + rng.normal(scale=torque_noise, size=tau_true.shape), "simulated",
                      period if periodic else None, harmonics if periodic else None)
    folder.mkdir(parents=True, exist_ok=True)
    extra = dict(period=period, harmonics=harmonics) if periodic else {}
    np.savez(folder / "measured.npz", t=data.t, q=data.q, tau=data.tau, **extra)
    ident = identify_chain(chain, data, friction=True, weights="auto", functions=F)
    source = resolve(robot)
    true_path = write_chain_description(true, source, folder, true.name,
                                        f"simulated true robot: {chain.name} perturbed, {perturbation}")
    rep = write_outputs(ident, source, folder, "simulated excitation run", plots)
    val = excitation(model, period=period, harmonics=harmonics, samples=samples, iterations=0,
                     seed=perturbation.seed + 1)
    metrics = _metrics(chain, true, ident, (q, qd, qdd, tau_true), val.sample(t), perturbation,
                       dict(torque_noise=torque_noise, position_noise=position_noise, dt=dt,
                            periods=periods, period=period, harmonics=harmonics,
                            differentiation="periodic fit" if periodic else "Savitzky-Golay",
                            excitation_condition=exc.condition))
    metrics["identification_report"] = rep
    (folder / "metrics.json").write_text(json.dumps(metrics, indent=1))
    return ExperimentResult(true, ident.chain, true_path, Path(rep["identified_description"]),
                            exc, ident, metrics, folder)


def _metrics(chain, true, ident, train, val, perturbation, settings) -> dict:
    q, qd, qdd, tau_true = train
    qv, qdv, qddv = val
    tau_val = _torques(true, qv, qdv, qddv)
    out = {"robot": chain.name, "perturbation": asdict(perturbation),
           "settings": settings}
    for label, (a, b, c, ref) in (("excitation", (q, qd, qdd, tau_true)),
                                  ("validation", (qv, qdv, qddv, tau_val))):
        out[f"torque_rms_{label}"] = {
            "nominal": _rms(ref - _torques(chain, a, b, c)),
            "identified": _rms(ref - _torques(ident.chain, a, b, c))}
    base = ident.model.base
    truth = base.from_standard(standard_parameters(true, joints=True))
    err = ident.result.values - truth
    nominal_err = base.values - truth
    out["base_parameter_errors"] = {
        "max_abs_error_in_std": float(np.max(np.abs(err) / ident.result.std)),
        "rms_error_in_std": float(np.sqrt(np.mean((err / ident.result.std) ** 2))),
        "relative_error_norm": float(np.linalg.norm(err) / np.linalg.norm(truth)),
        "nominal_relative_error_norm": float(np.linalg.norm(nominal_err) / np.linalg.norm(truth)),
        "per_parameter": [{"name": nm, "true": float(tv), "estimate": float(ev), "std": float(s)}
                          for nm, tv, ev, s in zip(base.names, truth, ident.result.values,
                                                   ident.result.std)]}
    out["masses"] = {"nominal": [l.mass for l in chain.links], "true": [l.mass for l in true.links],
                     "identified": [l.mass for l in ident.chain.links]}
    return out


__all__ = ["Perturbation", "perturbed", "experiment", "ExperimentResult"]
