"""The function set of a build, declared once.

Every emitted function is one :class:`FunctionDef` in :data:`FUNCTIONS`: its name, inputs,
outputs (with shapes in terms of the joint count n and units), and what it computes. Everything
else reads this table: the CasADi translator (which supplies the expressions), the C wrapper,
the C API header, the CPython extension, the NumPy module, the manifest, the loader and the
controllers (``ALL_FIELDS``, the order of the fused ``all`` output). Imports nothing heavy.

Shapes: an int, or a named dimension: "n" the joint count, "p" the 10 n standard inertial
parameters, "pf" the 13 n parameters with the joint ones (armature, viscous, Coulomb per joint),
"b" the number of base parameters, "ra" and "wv" the gain vectors of the task group's laws
(81 + n and 45 + n: see generator/task_space.py). An output of one dimension is a vector,
returned with shape
(rows,); two dimensions give a matrix, returned (rows, cols) in C order from Python and stored
column-major in C.

Groups: "core" is built by every ``generator.load``; "parameters" (regressors and
parameter-dependent dynamics), "derivatives" (analytic derivatives, discrete-time steps) and
"task" (the task-space control laws of controllers/, one call a tick) are built on first use,
into a sub-folder of the build (see build.generate_group).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Union

Dim = Union[int, str]          # a size, or a named dimension ("n", "p", "pf", "b")
Dims = Mapping[str, int]
GROUPS = ("core", "parameters", "derivatives", "task")


def dimensions(n: int, base: int = 0) -> dict[str, int]:
    """The named dimensions of a robot of n joints (base: its number of base parameters)."""
    return {"n": n, "2n": 2 * n, "p": 10 * n, "pf": 13 * n, "b": base, "ra": 81 + n, "wv": 45 + n}


@dataclass(frozen=True)
class Argument:
    """One input or output: name, shape (in terms of n), unit."""

    name: str
    shape: tuple[Dim, ...]
    unit: str = ""

    def resolve(self, dims: Dims | int) -> tuple[int, ...]:
        if isinstance(dims, int):
            dims = dimensions(dims)
        return tuple(dims[d] if isinstance(d, str) else int(d) for d in self.shape)

    @property
    def vector(self) -> bool:
        return len(self.shape) == 1


@dataclass(frozen=True)
class FunctionDef:
    """One emitted function of every build."""

    name: str
    inputs: tuple[Argument, ...]
    outputs: tuple[Argument, ...]
    doc: str
    group: str = "core"

    def input_sizes(self, dims: Dims | int) -> tuple[tuple[str, int], ...]:
        """(name, length) of each input for a robot of these dimensions (or n joints)."""
        out = []
        for a in self.inputs:
            (size,) = a.resolve(dims)
            out.append((a.name, size))
        return tuple(out)

    def output_shapes(self, dims: Dims | int) -> tuple[tuple[str, tuple[int, int]], ...]:
        """(name, (rows, cols)) of each output; a vector has cols 1."""
        out = []
        for a in self.outputs:
            shape = a.resolve(dims)
            out.append((a.name, (shape[0], shape[1] if len(shape) > 1 else 1)))
        return tuple(out)

    @property
    def vector_flags(self) -> tuple[bool, ...]:
        return tuple(a.vector for a in self.outputs)


_q = Argument("q", ("n",), "rad or m")
_qd = Argument("qd", ("n",), "rad/s or m/s")
_qdd = Argument("qdd", ("n",), "rad/s^2 or m/s^2")
_tau = Argument("tau", ("n",), "N m or N")
_T = Argument("T", (4, 4), "m")
_J = Argument("J", (6, "n"), "m/rad, 1")
_Jdot = Argument("Jdot", (6, "n"), "m/(rad s), 1/s")
_M = Argument("M", ("n", "n"), "kg m^2")
_C = Argument("C", ("n", "n"), "kg m^2/s")
_G = Argument("G", ("n",), "N m")

FUNCTIONS: tuple[FunctionDef, ...] = (
    FunctionDef("fk", (_q,), (_T,), "4x4 pose of the tip frame in the base frame"),
    FunctionDef("J", (_q,), (_J,), "6 x n geometric Jacobian, rows [v; w], base-frame axes"),
    FunctionDef("Jdot", (_q, _qd), (_Jdot,), "time derivative of J along qd"),
    FunctionDef("M", (_q,), (_M,), "joint-space mass matrix [kg m^2]"),
    FunctionDef("C", (_q, _qd), (_C,), "Coriolis matrix, Christoffel form"),
    FunctionDef("G", (_q,), (_G,), "gravity torques dV/dq [N m]"),
    FunctionDef("bias", (_q, _qd), (Argument("h", ("n",), "N m"),), "C(q, qd) qd + G(q) [N m]"),
    FunctionDef("inverse_dynamics", (_q, _qd, _qdd), (_tau,),
                "tau = (M + diag(armature)) qdd + C qd + G + friction [N m]"),
    FunctionDef("forward_dynamics", (_q, _qd, _tau), (Argument("qdd", ("n",), "rad/s^2 or m/s^2"),),
                "joint accelerations for torques tau (inverse of inverse_dynamics)"),
    FunctionDef("all", (_q, _qd), (_M, _C, _G, _J, _Jdot, _T),
                "M, C, G, J, Jdot and fk in one call (shared subexpressions computed once)"),
)

_v = Argument("v", ("n",), "rad/s or m/s")
_a = Argument("a", ("n",), "rad/s^2 or m/s^2")
_pi = Argument("pi", ("pf",), "parameters.parameter_units")
_dt = Argument("dt", (1,), "s")
_Y = "N m per parameter unit"

PARAMETER_FUNCTIONS: tuple[FunctionDef, ...] = (
    FunctionDef("regressor", (_q, _qd, _qdd), (Argument("Y", ("n", "p"), _Y),),
                "Y with tau_rigid = Y pi (pi: 10 standard parameters per link)", "parameters"),
    FunctionDef("regressor_friction", (_q, _qd, _qdd), (Argument("Yf", ("n", "pf"), _Y),),
                "Y with the full inverse dynamics tau = Y pi (13 n: links, then Ia, fv, fc per joint)",
                "parameters"),
    FunctionDef("regressor_slotine_li", (_q, _qd, _v, _a), (Argument("Y", ("n", "p"), _Y),),
                "Y with M(q) a + C(q, qd) v + G(q) = Y pi (Christoffel C)", "parameters"),
    FunctionDef("base_regressor", (_q, _qd, _qdd), (Argument("Yb", ("n", "b"), _Y),),
                "Y_b with tau_rigid = Y_b pi_b, pi_b the base parameters (full column rank)",
                "parameters"),
    FunctionDef("M_pi", (_pi, _q), (_M,), "M(q) for the parameters pi (13 n)", "parameters"),
    FunctionDef("C_pi", (_pi, _q, _qd), (_C,), "C(q, qd) for the parameters pi", "parameters"),
    FunctionDef("G_pi", (_pi, _q), (_G,), "G(q) for the parameters pi", "parameters"),
    FunctionDef("inverse_dynamics_pi", (_pi, _q, _qd, _qdd), (_tau,),
                "inverse dynamics with the parameters pi (joint law included)", "parameters"),
    FunctionDef("forward_dynamics_pi", (_pi, _q, _qd, _tau),
                (Argument("qdd", ("n",), "rad/s^2 or m/s^2"),),
                "forward dynamics with the parameters pi (joint law included)", "parameters"),
)

_nn = ("n", "n")
_x = Argument("q_next", ("n",), "rad or m"), Argument("qd_next", ("n",), "rad/s or m/s")
DERIVATIVE_FUNCTIONS: tuple[FunctionDef, ...] = (
    FunctionDef("inverse_dynamics_derivatives", (_q, _qd, _qdd),
                (Argument("dtau_dq", _nn, "N m/rad"), Argument("dtau_dqd", _nn, "N m s/rad")),
                "d tau/d q and d tau/d qd of inverse_dynamics (d tau/d qdd = M + diag(armature))",
                "derivatives"),
    FunctionDef("forward_dynamics_derivatives", (_q, _qd, _tau),
                (Argument("dqdd_dq", _nn, "1/s^2"), Argument("dqdd_dqd", _nn, "1/s"),
                 Argument("dqdd_dtau", _nn, "1/(kg m^2)")),
                "d qdd/d q, d qdd/d qd and d qdd/d tau (= (M + diag(armature))^-1) of forward_dynamics",
                "derivatives"),
)
for _method, _what in (("rk4", "classic fourth-order Runge-Kutta"),
                       ("semi_implicit_euler", "semi-implicit Euler: qd+ = qd + dt qdd, q+ = q + dt qd+")):
    DERIVATIVE_FUNCTIONS += (
        FunctionDef(f"step_{_method}", (_q, _qd, _tau, _dt), _x,
                    f"the state after dt with tau held constant ({_what})", "derivatives"),
        FunctionDef(f"step_{_method}_jacobians", (_q, _qd, _tau, _dt),
                    (Argument("A", ("2n", "2n"), ""), Argument("B", ("2n", "n"), "")),
                    f"A = d(q+, qd+)/d(q, qd), B = d(q+, qd+)/d tau of step_{_method}",
                    "derivatives"),
    )

_pose = Argument("pose", (16,), "m")
_twist = Argument("twist", (6,), "m/s, rad/s")
_lam2 = Argument("lam2", (1,), "squared units of J")
_frob2 = Argument("frob2", (1,), "inverse squared units of J J^T")
_gram = Argument("JJt", (6, 6), "squared units of J")   # J_S J_S^T, zero outside the rows S
TASK_FUNCTIONS: tuple[FunctionDef, ...] = (
    FunctionDef("resolved_acceleration",
                (_q, _qd, _pose, _twist, Argument("accel", (6,), "m/s^2, rad/s^2"),
                 Argument("ra_gains", ("ra",), "1/s^2, 1/s"), _lam2),
                (_tau, _frob2, _gram),
                "the resolved acceleration torque, ||(J_S J_S^T + lam2 I)^-1||_F^2 and J_S J_S^T",
                "task"),
    FunctionDef("workspace_velocity",
                (_q, _pose, _twist, Argument("wv_gains", ("wv",), "1/s"), _lam2),
                (Argument("qd_cmd", ("n",), "rad/s or m/s"), _frob2, _gram),
                "the workspace velocity command, ||(J_S J_S^T + lam2 I)^-1||_F^2 and J_S J_S^T",
                "task"),
)

ALL_FUNCTIONS: tuple[FunctionDef, ...] = FUNCTIONS + PARAMETER_FUNCTIONS + DERIVATIVE_FUNCTIONS + TASK_FUNCTIONS
BY_NAME: dict[str, FunctionDef] = {f.name: f for f in ALL_FUNCTIONS}


def group(name: str) -> tuple[FunctionDef, ...]:
    """The functions of one group, in table order."""
    if name not in GROUPS:
        raise ValueError(f"unknown function group {name!r}; groups: {', '.join(GROUPS)}")
    return tuple(f for f in ALL_FUNCTIONS if f.group == name)


# The fields of the fused `all` output, in order (Model.all returns a named tuple of them).
ALL_FIELDS: tuple[str, ...] = tuple(a.name for a in BY_NAME["all"].outputs)
