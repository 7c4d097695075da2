"""Identification end to end: recorded motion -> base parameters, consistent standard parameters,
a report (Markdown, JSON, figures) and an identified description that ``generate`` accepts.

:func:`identify_chain` does the numerics (no files), :func:`write_outputs` the files;
:func:`identify` is both from a robot name and a data file (the CLI's ``identify``).

Steps: the data are read (identify_data.py) and checked (qd and qdd from q by the periodic fit
when the data carry the excitation's period and harmonics, else by Savitzky-Golay); base parameters by (weighted) least
squares (identify.least_squares); physically consistent standard parameters whose base
projection fits them (consistent.py, prior towards the description's parameters). Without
``friction`` the joint parameters stay those of the description and the rigid-body torque is
fitted to tau minus the description's joint torques (armature, viscous, Coulomb).

The identified description (out/<name>_identified.yaml): for a DH table the same table (every
key kept) with the new inertials (and armature and friction with ``friction``); for a URDF
chain a URDF written by urdf_writer.py (the chain's kinematics, merged link inertias, the
joint friction as <dynamics>) next to a YAML wrapper with the gravity and the armature.
"""

from __future__ import annotations

import copy
import json
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np
import yaml

from .consistent import ConsistentEstimate, consistent_parameters
from .description import Chain
from .identify import (DataError, IdentificationModel, IdentificationResult, identification_model,
                       least_squares, prepare_data)
from .identify_data import MotionData, read_data
from .parameters import chain_with_parameters, standard_parameters
from .regressor import regressor_functions, stacked


@dataclass(frozen=True)
class Identified:
    """Everything one identification produced (no files).

    chain: the identified chain (consistent standard parameters); nominal: the description's;
    model: base parameters and base regressor; result: the least-squares estimate;
    estimate: the consistent standard parameters; t, q, qd, qdd, tau: the samples fitted
    (after differentiation of position-only data); predicted: name -> (N, n) torques of
    ``"nominal"``, ``"base"`` (least squares) and ``"identified"`` (the identified chain);
    timings [s] per step; differentiation: how qd and qdd were obtained.
    """

    chain: Chain
    nominal: Chain
    model: IdentificationModel
    result: IdentificationResult
    estimate: ConsistentEstimate
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    predicted: dict[str, np.ndarray]
    timings: dict[str, float]
    friction: bool
    differentiation: str = ""

    def rms(self, name: str) -> np.ndarray:
        """Per-joint rms of tau - predicted[name] [N m | N]."""
        return np.sqrt(np.mean((self.tau - self.predicted[name]) ** 2, axis=0))


def identify_chain(chain: Chain, data: MotionData, friction: bool = True,
                   weights: str | None = "auto", prior: float = 0.3,
                   functions: dict[str, ca.Function] | None = None) -> Identified:
    """Identify ``chain`` from ``data`` (module docstring); returns the results, writes nothing.

    weights: "auto" (per-joint 1 / sigma from a first pass) or None; prior: relative standard
    deviation of the prior towards the nominal parameters (consistent.py).
    """
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    F = functions if functions is not None else regressor_functions(chain)
    model = identification_model(chain, friction=friction, functions=F)
    timings["derivation"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    t, q, qd, qdd, tau = prepare_data(model, data.t, data.q, data.qd, data.qdd, data.tau,
                                      period=data.period, harmonics=data.harmonics)
    nominal = standard_parameters(chain, joints=True)
    Yf = stacked(F["regressor_friction"], q, qd, qdd)               # (N n, 13 n)
    n = chain.n
    target = tau if friction else tau - (Yf[:, 10 * n:] @ nominal[10 * n:]).reshape(-1, n)
    result = least_squares(model, t, q, qd, qdd, target, weights=weights)
    timings["least_squares"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    p = 13 * n if friction else 10 * n
    estimate = consistent_parameters(model.base.K, result.values, result.covariance,
                                     nominal[:p], n, prior=prior)
    timings["consistent"] = time.perf_counter() - t0
    identified = chain_with_parameters(chain, estimate.pi, check="strict")
    pi_id = standard_parameters(identified, joints=True)
    Wb = stacked(model.base_regressor, q, qd, qdd)
    offset = tau - target
    predicted = {"nominal": (Yf @ nominal).reshape(-1, n),
                 "base": (Wb @ result.values).reshape(-1, n) + offset,
                 "identified": (Yf @ pi_id).reshape(-1, n)}
    how = ("given in the data" if data.qd is not None else
           f"periodic fit of q (period {data.period:g} s, {data.harmonics} harmonics)"
           if data.period is not None else "Savitzky-Golay filter of q (window 21, order 4)")
    return Identified(identified, chain, model, result, estimate, t, q, qd, qdd, tau, predicted,
                      timings, friction, how)


# ---------------------------------------------------------------------------------------------
# Files


def identified_name(chain: Chain) -> str:
    return f"{chain.name}_identified"


def _inertial_yaml(link) -> dict:
    ixx, ixy, ixz, iyy, iyz, izz = (float(v) for v in link.inertia)
    return {"mass": float(link.mass), "com": [float(c) for c in link.com],
            "inertia": {"ixx": ixx, "ixy": ixy, "ixz": ixz, "iyy": iyy, "iyz": iyz, "izz": izz}}


def write_description(ident: Identified, source: Path, out: Path, data_name: str) -> Path:
    """The identified description in ``out`` (module docstring); returns the YAML path."""
    note = (f"identified by robot-dyngen identify from {data_name} (base parameters by least "
            f"squares, standard parameters physically consistent with a prior towards "
            f"{source.name}); nominal source: {dict(ident.nominal.info).get('source', source.name)}")
    return write_chain_description(ident.chain, source, out, identified_name(ident.chain), note,
                                   ident.friction)


def write_chain_description(chain: Chain, source: Path, out: Path, name: str, note: str,
                            joint_parameters: bool = True) -> Path:
    """``chain`` (read from ``source``, its parameters changed) as a description named ``name``
    in ``out`` (module docstring); joint_parameters: also write armature and friction (DH)."""
    from .robots import load_yaml
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}.yaml"
    if chain.kind.startswith("dh"):
        data = copy.deepcopy(load_yaml(source))
        data.pop("inertia_check", None)
        data["name"], data["source"] = name, note
        for row, link, joint in zip(data["joints"], chain.links, chain.joints):
            row["inertial"] = _inertial_yaml(link)
            if joint_parameters:
                row["armature"] = float(joint.armature)
                row["friction"] = {"viscous": float(joint.viscous), "coulomb": float(joint.coulomb)}
    else:
        from .urdf_writer import tip_link_name, write_urdf
        urdf = write_urdf(chain, out / f"{name}.urdf")
        data = {"name": name, "urdf": urdf.name, "base": chain.base_link,
                "tip": tip_link_name(chain), "gravity": [float(g) for g in chain.gravity],
                "source": note,
                "joints": {j.name: {"armature": float(j.armature),
                                    "friction": {"viscous": float(j.viscous),
                                                 "coulomb": float(j.coulomb)}}
                           for j in chain.joints}}
    _write_text(path, "# Written by robot-dyngen; do not edit by hand (re-run it).\n"
                + yaml.safe_dump(data, sort_keys=False, width=100))
    return path


def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.part")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


def report_data(ident: Identified, data_name: str, description: Path | None) -> dict:
    """The report as JSON-able data (write_outputs writes it as report.json and report.md)."""
    base, res = ident.model.base, ident.result
    pi_nom = standard_parameters(ident.nominal, joints=base.friction)
    pi_id = standard_parameters(ident.chain, joints=base.friction)
    rel = res.relative_std
    params = [{"name": nm, "expression": ex, "value": float(v), "std": float(s),
               "relative_std": float(r) if np.isfinite(r) else None,
               "nominal": float(nv), "identified_consistent": float(iv)}
              for nm, ex, v, s, r, nv, iv in zip(base.names, base.expressions, res.values, res.std,
                                                 rel, base.K @ pi_nom, base.K @ pi_id)]
    joints = list(ident.chain.joint_names)
    return {
        "robot": ident.nominal.name, "data": data_name, "samples": res.samples,
        "differentiation": ident.differentiation,
        "friction": ident.friction, "weights": res.weights.tolist(),
        "condition_number": res.condition, "base_parameter_count": base.count,
        "residual_rms": {k: dict(zip(joints, ident.rms(k).tolist()))
                         for k in ("nominal", "base", "identified")},
        "parameters": params,
        "consistent": {"base_chi2": ident.estimate.base_chi2, "prior_chi2": ident.estimate.prior_chi2,
                       "iterations": ident.estimate.iterations, "converged": ident.estimate.converged,
                       "masses": {"nominal": [l.mass for l in ident.nominal.links],
                                  "identified": [l.mass for l in ident.chain.links]}},
        "identified_description": str(description) if description else None,
        "timings_s": ident.timings,
    }


def markdown(rep: dict) -> str:
    """report.md from :func:`report_data`."""
    joints = list(rep["residual_rms"]["base"])
    lines = [f"# Identification of {rep['robot']}", "",
             f"Data: `{rep['data']}`, {rep['samples']} samples (qd, qdd: "
             f"{rep.get('differentiation') or 'not recorded'}); friction "
             f"{'identified' if rep['friction'] else 'from the description'}; condition number of "
             f"the weighted base regressor {rep['condition_number']:.4g}; "
             f"{rep['base_parameter_count']} base parameters.", "",
             "## Torque residual rms [N m | N]", "",
             "| model | " + " | ".join(joints) + " |", "|---|" + "---|" * len(joints)]
    labels = {"nominal": "description (nominal)", "base": "base parameters (least squares)",
              "identified": "identified description (consistent)"}
    for key, label in labels.items():
        lines.append(f"| {label} | " + " | ".join(f"{v:.4g}" for v in rep["residual_rms"][key].values()) + " |")
    c = rep["consistent"]
    lines += ["", f"Consistent standard parameters: base fit chi^2 {c['base_chi2']:.4g} "
              f"({rep['base_parameter_count']} base parameters), prior chi^2 {c['prior_chi2']:.4g}, "
              f"{c['iterations']} iterations{'' if c['converged'] else ' (iteration limit)'}.", "",
              "## Base parameters", "",
              "| name | estimate | std | rel. std | nominal | consistent | regrouping |",
              "|---|---|---|---|---|---|---|"]
    for p in rep["parameters"]:
        r = "-" if p["relative_std"] is None else f"{100 * p['relative_std']:.3g} %"
        lines.append(f"| {p['name']} | {p['value']:.6g} | {p['std']:.3g} | {r} | {p['nominal']:.6g} "
                     f"| {p['identified_consistent']:.6g} | `{p['expression']}` |")
    if rep["identified_description"]:
        lines += ["", f"Identified description: `{rep['identified_description']}`."]
    return "\n".join(lines) + "\n"


def plot_predictions(ident: Identified, out: Path) -> list[Path]:
    """One PNG per joint: measured tau and the three predictions over t."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    paths = []
    for j, name in enumerate(ident.chain.joint_names):
        fig, ax = plt.subplots(figsize=(8, 3.5))
        ax.plot(ident.t, ident.tau[:, j], "k.", ms=2, label="measured")
        for key, style in (("nominal", "C1--"), ("base", "C0-"), ("identified", "C2:")):
            ax.plot(ident.t, ident.predicted[key][:, j], style, lw=1,
                    label=f"{key} (rms {ident.rms(key)[j]:.3g})")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"tau {name} [N m | N]")
        ax.legend(fontsize=7, loc="upper right")
        fig.tight_layout()
        path = out / f"prediction_{j + 1}_{name}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths


def write_outputs(ident: Identified, source: Path, out: str | Path, data_name: str,
                  plots: bool = True) -> dict:
    """Write report.md, report.json, the figures and the identified description into ``out``."""
    from .arguments import folder
    out = folder(out, "write_outputs")
    out.mkdir(parents=True, exist_ok=True)
    description = write_description(ident, source, out, data_name)
    rep = report_data(ident, data_name, description)
    if plots:
        rep["figures"] = [p.name for p in plot_predictions(ident, out)]
    _write_text(out / "report.json", json.dumps(rep, indent=1))
    _write_text(out / "report.md", markdown(rep))
    return rep


def identify(robot: str | Path, data: str | Path, out: str | Path, friction: bool = True,
             weights: str | None = "auto", plots: bool = True) -> tuple[Identified, dict]:
    """Read ``robot`` and the data file, identify, write the outputs into ``out``.

    A DataError from the data (columns, NaN, samples, excitation) names the data file.
    """
    from .arguments import folder
    folder(out, "identify")                 # before the work: out=5 or "" is an ArgumentError
    from .robots import read, resolve
    chain = read(robot)
    motion = read_data(data, chain)
    try:
        ident = identify_chain(chain, motion, friction=friction, weights=weights)
    except DataError as exc:
        text = str(exc)
        raise DataError(text if text.startswith(str(data)) else f"{data}: {text}") from None
    return ident, write_outputs(ident, resolve(robot), out, Path(data).name, plots)


__all__ = ["Identified", "identify_chain", "identify", "write_outputs", "write_description",
           "write_chain_description", "report_data", "markdown", "identified_name"]


# ---------------------------------------------------------------------------------------------
# Excitation files (the CLI's ``excite``)


def plot_excitation(exc, chain: Chain, path: Path) -> Path:
    """q, qd, qdd over one period, one column per quantity, the limits drawn dashed."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    lim = exc.limits
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    bounds = [(lim.lower, lim.upper), (-lim.velocity, lim.velocity), (-lim.acceleration, lim.acceleration)]
    for ax, data, (lo, hi), label in zip(axes, (exc.q, exc.qd, exc.qdd), bounds,
                                         ("q [rad | m]", "qd [rad/s | m/s]", "qdd [rad/s^2 | m/s^2]")):
        for j, name in enumerate(chain.joint_names):
            line, = ax.plot(exc.t, data[:, j], lw=1, label=name)
            for b in (lo[j], hi[j]):
                ax.axhline(b, color=line.get_color(), ls="--", lw=0.6)
        ax.set_ylabel(label)
    axes[0].legend(fontsize=7, ncol=min(chain.n, 7), loc="upper right")
    axes[0].set_title(f"{chain.name}: excitation, period {exc.period:g} s, condition number "
                      f"{exc.condition:.4g} (dashed: limits)")
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def write_excitation(exc, chain: Chain, out: str | Path) -> list[Path]:
    """excitation.csv, excitation.npz and excitation.png in ``out``."""
    from .arguments import folder
    out = folder(out, "write_excitation")
    out.mkdir(parents=True, exist_ok=True)
    return [exc.write(out / "excitation.csv", chain.joint_names),
            exc.write(out / "excitation.npz", chain.joint_names),
            plot_excitation(exc, chain, out / "excitation.png")]
