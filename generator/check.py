"""Stage 4: the emitted functions against finite differences of independent quantities.

At seeded random states (joint positions within limits, velocities in [-1, 1]) every row
compares one emitted quantity with a reference computed from the description alone
(reference.py) or with a structural property, and reports the worst error over all states:

    error = max |value - reference| / max(1, max |reference|)

(absolute for quantities of order one or less, relative for larger ones).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import joint_law
from .description import Chain
from .finite_diff import DEFAULT_STEP, directional, jacobian, relative_error
from .reference import ReferenceModel


# What a row is evidence of. "independent": against a reference computed from the description
# alone (reference.py; it shares only the parsed description and transforms.steps_matrix with
# the derivation). "structure": a property every correct result has. "consistency": two emitted
# forms of the same derivation agree (they catch emission bugs, not derivation bugs).
EVIDENCE = ("independent", "structure", "consistency")


@dataclass(frozen=True)
class CheckRow:
    name: str
    what: str             # against what
    error: float          # worst over the states
    tolerance: float
    detail: str = ""      # e.g. the smallest eigenvalue met
    evidence: str = "independent"   # one of EVIDENCE

    @property
    def passed(self) -> bool:
        return bool(np.isfinite(self.error) and self.error <= self.tolerance)


@dataclass(frozen=True)
class CheckReport:
    robot: str
    samples: int
    seed: int
    step: float
    rows: tuple[CheckRow, ...]

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.rows)

    def table(self) -> str:
        width = max(len(r.name) for r in self.rows)
        wwhat = max(len(r.what) for r in self.rows)
        lines = [f"check {self.robot}: {self.samples} random states (seed {self.seed}), "
                 f"finite-difference step {self.step:g}",
                 f"{'quantity':<{width}}  {'against':<{wwhat}}  {'evidence':<11}  {'worst error':>11}  "
                 f"{'tolerance':>9}  result",
                 "-" * (width + wwhat + 51)]
        for r in self.rows:
            lines.append(f"{r.name:<{width}}  {r.what:<{wwhat}}  {r.evidence:<11}  {r.error:11.2e}  "
                         f"{r.tolerance:9.0e}  "
                         f"{'pass' if r.passed else 'FAIL'}{'  (' + r.detail + ')' if r.detail else ''}")
        failed = sum(not r.passed for r in self.rows)
        lines.append(f"{len(self.rows) - failed} passed, {failed} failed")
        return "\n".join(lines)


def orientation_rate(fk: Callable[[np.ndarray], np.ndarray], q: np.ndarray, direction: np.ndarray,
                     step: float) -> np.ndarray:
    """Angular velocity of the tip (base axes) for joint velocity ``direction``, from fk differences."""
    R = fk(q)[:3, :3]
    Rdot = directional(lambda x: fk(x)[:3, :3], q, direction, step)
    W = Rdot @ R.T
    return np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2


def sampling_window(lower: float, upper: float, width: float) -> tuple[float, float]:
    """A finite interval inside [lower, upper] (at most ``width`` wide where a side is open)."""
    if np.isfinite(lower) and np.isfinite(upper):
        return lower, upper
    if np.isfinite(lower):
        return lower, lower + width
    if np.isfinite(upper):
        return upper - width, upper
    return -width / 2, width / 2


def random_states(chain: Chain, samples: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Seeded states: q uniform within the joint limits (2 pi rad or 1 m windows where open)."""
    rng = np.random.default_rng(seed)
    windows = [sampling_window(j.lower, j.upper, 2 * np.pi if j.kind == "revolute" else 1.0)
               for j in chain.joints]
    lo, hi = np.array([w[0] for w in windows]), np.array([w[1] for w in windows])
    return [(rng.uniform(lo, hi), rng.uniform(-1, 1, chain.n)) for _ in range(samples)]


def run(model: Any, chain: Chain, samples: int = 20, seed: int = 0,
        step: float = DEFAULT_STEP, groups: tuple[str, ...] = ()) -> CheckReport:
    """Check a loaded model (generator.model.Model) against its description ``chain``.

    groups: also check the on-demand groups ("parameters", "derivatives"), generating them if
    needed (GROUP_ROWS).
    """
    if samples < 1:
        raise ValueError("samples must be >= 1")
    ref = ReferenceModel(chain)
    n = chain.n
    # Armature and friction as the description declares them (not as the model reports them).
    armature = np.array([j.armature for j in chain.joints])
    viscous = np.array([j.viscous for j in chain.joints])
    coulomb = np.array([j.coulomb for j in chain.joints])
    states = random_states(chain, samples, seed)
    worst: dict[str, float] = {}

    def record(key: str, err: float) -> None:
        worst[key] = max(worst.get(key, 0.0), err if np.isfinite(err) else np.inf)

    npm = model.numpy
    cas = {name: model.casadi(name) for name in ("M", "C", "G", "J", "Jdot", "fk")}
    rng = np.random.default_rng(seed + 1)
    eig_min = np.inf
    for q, qd in states:
        M, C, G = model.M(q), model.C(q, qd), model.G(q)
        J, Jdot, T = model.J(q), model.Jdot(q, qd), model.fk(q)
        record("fk", relative_error(T, ref.fk(q)))
        # J: linear rows against differences of the tip position, angular rows against
        # differences of the tip orientation.
        Jref = np.zeros((6, n))
        Jref[:3] = jacobian(lambda x: ref.fk(x)[:3, 3], q, step)
        for i in range(n):
            Jref[3:, i] = orientation_rate(ref.fk, q, np.eye(n)[i], step)
        record("J", relative_error(J, Jref))
        record("Jdot", relative_error(Jdot, directional(model.J, q, qd, step)))
        Gref = jacobian(lambda x: np.array(ref.potential_energy(x)), q, step)
        record("G", relative_error(G, Gref))
        Mref = ref.mass_matrix_from_energy(q, step)
        record("M", relative_error(M, Mref))
        record("M symmetric", float(np.max(np.abs(M - M.T))) / max(1.0, float(np.max(np.abs(M)))))
        eig_min = min(eig_min, float(np.linalg.eigvalsh((M + M.T) / 2 + np.diag(armature))[0]))
        record("M positive definite", 0.0 if eig_min > 0 else np.inf)
        # Euler-Lagrange: d/dt(dT/dqd) - dT/dq = M qdd + C qd  =>  C qd = Mdot qd - dT/dq.
        Mdot = directional(model.M, q, qd, step)
        dTdq = jacobian(lambda x: np.array(ref.kinetic_energy(x, qd, step)), q, step)
        record("C qd", relative_error(C @ qd, Mdot @ qd - dTdq))
        # Christoffel form: C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) qd_i.
        dM = jacobian(model.M, q, step)                          # dM[a, b, i] = dM_ab/dq_i
        Cref = 0.5 * (np.einsum("kji,i->kj", dM, qd) + np.einsum("kij,i->kj", dM, qd)
                      - np.einsum("ijk,i->kj", dM, qd))
        record("C Christoffel", relative_error(C, Cref))
        S = Mdot - 2 * C
        record("Mdot - 2C skew", float(np.max(np.abs(S + S.T))) / max(1.0, float(np.max(np.abs(Mdot)))))
        # Compiled C against the generated NumPy module and the serialized CasADi Functions.
        ours = {"M": M, "C": C, "G": G, "J": J, "Jdot": Jdot, "fk": T}
        args = {"M": (q,), "C": (q, qd), "G": (q,), "J": (q,), "Jdot": (q, qd), "fk": (q,)}
        record("C library = NumPy module",
               max(relative_error(v, getattr(npm, k)(*args[k])) for k, v in ours.items()))
        record("C library = CasADi Function",
               max(relative_error(v, np.array(cas[k](*args[k])).reshape(v.shape)) for k, v in ours.items()))
        qdd = rng.uniform(-1, 1, n)
        tau = model.inverse_dynamics(q, qd, qdd)
        tau_ref = joint_law.inverse_dynamics(M @ qdd + C @ qd + G, qdd, qd, armature, viscous, coulomb,
                                             np.sign)
        record("inverse dynamics", relative_error(tau, tau_ref))
        record("forward dynamics", relative_error(model.forward_dynamics(q, qd, tau), qdd))

    spec = [
        ("fk", "numeric product of link transforms", 1e-12, "independent"),
        ("J", "differences of fk (position, orientation)", 1e-9, "independent"),
        ("Jdot", "differences of J along qd", 1e-9, "independent"),
        ("G", "differences of the potential energy", 1e-9, "independent"),
        ("M", "kinetic energy of differenced link poses", 1e-9, "independent"),
        ("M symmetric", "|M - M^T|", 1e-12, "structure"),
        ("M positive definite", "smallest eigenvalue of M + armature > 0", 0.0, "structure"),
        ("C qd", "Euler-Lagrange: Mdot qd - dT/dq", 1e-8, "independent"),
        ("C Christoffel", "Christoffel symbols of differenced M", 1e-9, "independent"),
        ("Mdot - 2C skew", "|S + S^T|, S = Mdot - 2C", 1e-9, "structure"),
        ("C library = NumPy module", "generated NumPy module", 1e-12, "consistency"),
        ("C library = CasADi Function", "serialized CasADi Functions", 1e-12, "consistency"),
        ("inverse dynamics", "emitted function vs (M + armature) qdd + C qd + G + friction", 1e-12,
         "consistency"),
        ("forward dynamics", "inverse of inverse dynamics", 1e-9, "consistency"),
    ]
    for group in groups:
        GROUP_CHECKS[group](model, states, np.random.default_rng(seed + 2), step, record)
        spec += GROUP_ROWS[group]
    details = {"M positive definite": f"smallest eigenvalue {eig_min:.3g}"}
    rows = tuple(CheckRow(name, what, worst[name], tol, details.get(name, ""), evidence)
                 for name, what, tol, evidence in spec if name in worst)
    return CheckReport(chain.name, samples, seed, step, rows)


def _parameter_rows(model: Any, states: list, rng: np.random.Generator, step: float,
                    record: Callable[[str, float], None]) -> None:
    pi = model.parameters
    base = model.base_parameters
    for q, qd in states:
        qdd, v, a = (rng.uniform(-1, 1, model.n) for _ in range(3))
        joints = joint_law.joint_torque(qdd, qd, model.armature, model.viscous, model.coulomb, np.sign)
        Y = model.regressor(q, qd, qdd)
        record("regressor", relative_error(Y @ pi, model.inverse_dynamics(q, qd, qdd) - joints))
        record("Slotine-Li regressor", relative_error(model.regressor_slotine_li(q, qd, v, a) @ pi,
                                                      model.M(q) @ a + model.C(q, qd) @ v + model.G(q)))
        record("base regressor", relative_error(model.base_regressor(q, qd, qdd) @ base.values, Y @ pi))


def _derivative_rows(model: Any, states: list, rng: np.random.Generator, step: float,
                     record: Callable[[str, float], None]) -> None:
    """Finite differences of the emitted dynamics. Velocities are kept away from zero, so that no
    difference (nor an integrator step) crosses the jump of the Coulomb term, whose derivative is
    zero wherever it is defined."""
    n = model.n
    for q, qd in states:
        qd = np.where(np.abs(qd) < 0.5, np.where(qd < 0, -0.5, 0.5), qd)
        qdd, tau = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
        dq, dqd = model.inverse_dynamics_derivatives(q, qd, qdd)
        record("inverse dynamics derivatives",
               max(relative_error(dq, jacobian(lambda x: model.inverse_dynamics(x, qd, qdd), q, step)),
                   relative_error(dqd, jacobian(lambda x: model.inverse_dynamics(q, x, qdd), qd, step))))
        fq, fqd, minv = model.forward_dynamics_derivatives(q, qd, tau)
        record("forward dynamics derivatives",
               max(relative_error(fq, jacobian(lambda x: model.forward_dynamics(x, qd, tau), q, step)),
                   relative_error(fqd, jacobian(lambda x: model.forward_dynamics(q, x, tau), qd, step)),
                   relative_error(minv, np.linalg.inv(model.M(q) + np.diag(model.armature)))))
        dt, x = 1e-3, np.concatenate([q, qd])
        for method in ("rk4", "semi_implicit_euler"):
            A, B = model.step_jacobians(q, qd, tau, dt, method)

            def state(x_: np.ndarray, u: np.ndarray = tau) -> np.ndarray:
                return np.concatenate(model.step(x_[:n], x_[n:], u, dt, method))

            record("step Jacobians", max(relative_error(A, jacobian(state, x, step)),
                                         relative_error(B, jacobian(lambda u: state(x, u), tau, step))))


GROUP_CHECKS = {"parameters": _parameter_rows, "derivatives": _derivative_rows}
GROUP_ROWS: dict[str, list[tuple[str, str, float, str]]] = {
    "parameters": [
        ("regressor", "Y pi vs inverse dynamics minus the joint law", 1e-10, "consistency"),
        ("Slotine-Li regressor", "Y(q, qd, v, a) pi vs M a + C v + G", 1e-10, "consistency"),
        ("base regressor", "Y_b pi_b vs Y pi", 1e-9, "consistency"),
    ],
    "derivatives": [
        ("inverse dynamics derivatives", "differences of inverse dynamics in q, qd", 1e-7,
         "consistency"),
        ("forward dynamics derivatives", "differences of forward dynamics; inverse of M", 1e-7,
         "consistency"),
        ("step Jacobians", "differences of step (RK4, semi-implicit Euler)", 1e-7, "consistency"),
    ],
}


def check(robot: str | Path, base: str | None = None, tip: str | None = None,
          out: str | Path | None = None, samples: int = 20, seed: int = 0,
          verbose: bool = True, groups: tuple[str, ...] = ()) -> CheckReport:
    """Generate (or reuse) ``robot`` and check it (and the function ``groups`` asked for)."""
    from .build import generate
    from .model import Model
    result = generate(robot, base=base, tip=tip, out=out, verbose=verbose)
    return run(Model(result.folder, verbose=verbose), result.chain, samples=samples, seed=seed,
               groups=groups)
