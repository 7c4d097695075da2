"""The function set of a build, declared once.

Every emitted function is one :class:`FunctionDef` in :data:`FUNCTIONS`: its name, inputs,
outputs (with shapes in terms of the joint count n and units), and what it computes. Everything
else reads this table: the CasADi translator (which supplies the expressions), the C wrapper,
the C API header, the CPython extension, the NumPy module, the manifest, the loader and the
controllers (``ALL_FIELDS``, the order of the fused ``all`` output). Imports nothing heavy.

Shapes: an int, or "n" for the joint count. An output of one dimension is a vector, returned
with shape (rows,); two dimensions give a matrix, returned (rows, cols) in C order from Python
and stored column-major in C.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

Dim = Union[int, str]          # a size, or "n"


@dataclass(frozen=True)
class Argument:
    """One input or output: name, shape (in terms of n), unit."""

    name: str
    shape: tuple[Dim, ...]
    unit: str = ""

    def resolve(self, n: int) -> tuple[int, ...]:
        return tuple(n if d == "n" else int(d) for d in self.shape)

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

    def input_sizes(self, n: int) -> tuple[tuple[str, int], ...]:
        """(name, length) of each input for a robot of n joints."""
        out = []
        for a in self.inputs:
            (size,) = a.resolve(n)
            out.append((a.name, size))
        return tuple(out)

    def output_shapes(self, n: int) -> tuple[tuple[str, tuple[int, int]], ...]:
        """(name, (rows, cols)) of each output; a vector has cols 1."""
        out = []
        for a in self.outputs:
            shape = a.resolve(n)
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

BY_NAME: dict[str, FunctionDef] = {f.name: f for f in FUNCTIONS}

# The fields of the fused `all` output, in order (Model.all returns a named tuple of them).
ALL_FIELDS: tuple[str, ...] = tuple(a.name for a in BY_NAME["all"].outputs)
