"""The quantities the document can show (QUANTITIES), their displays in the context's form, and
:func:`quantity_latex`, the LaTeX of one quantity for notebooks."""

from __future__ import annotations

from typing import Any

from typing import Sequence

import sympy as sp

from ..description import Chain
from ..errors import GeneratorError
from .closed_form import christoffel_closed, closed_display
from .context import Context, build_context
from .displays import Display, Entry
from .layout import display_equations, render_aligned
from .printer import make_printer, subscript
from .program_view import christoffel_program, program_display
from .tables import local_transform_tex, steps_tex


QUANTITIES: dict[str, str] = {
    "transforms": "link transforms {}^0T_k",
    "fk": "tip pose (forward kinematics)",
    "J": "geometric Jacobian",
    "com": "centres of mass of the links",
    "kinetic": "kinetic energy of each link",
    "potential": "potential energy of each link",
    "M": "mass matrix",
    "christoffel": "non-zero Christoffel symbols of M",
    "C": "Coriolis matrix (Christoffel form)",
    "G": "gravity vector",
    "Jdot": "time derivative of the Jacobian",
}


class UnknownQuantityError(GeneratorError, LookupError):
    """A quantity name that :func:`quantity_latex` does not know."""

    def __init__(self, name: str) -> None:
        self.name = name
        valid = ", ".join(f"{k} ({v})" for k, v in QUANTITIES.items())
        super().__init__(f"unknown quantity {name!r}; valid names: {valid}")


def _display(ctx: Context, shown: set, name: str, title: str, entries: Sequence[Entry],
             shape: tuple[int, int] | None = None, lhs: str = "", note: str = "",
             skip_zero: bool = True) -> Display:
    """A quantity in the context's form; with ``shape``, shown as the matrix ``lhs`` (program
    form: a matrix of named entries, with the definitions of the names)."""
    if ctx.closed:
        return closed_display(ctx, name, title, entries, (lhs, shape) if shape else None, note,
                              skip_zero)
    matrix = (lhs, sp.Matrix(*shape, [e for _, e, _ in entries])) if shape else None
    return program_display(ctx, shown, name, title, entries, matrix, note, skip_zero)


def _matrix_entries(m: sp.MatrixBase, letter: str, upper: bool = False) -> list[Entry]:
    out = []
    for i in range(m.rows):
        for j in range(m.cols):
            if upper and j < i:
                continue
            sub = subscript(i + 1, j + 1) if m.cols > 1 else str(i + 1)
            out.append((f"{letter}_{{{sub}}}", m[i, j], (i, j) if m.cols > 1 else (i,)))
    return out


def _transforms(ctx: Context, shown: set) -> list[Display]:
    out = []
    for k in range(ctx.n):
        R, p = ctx.kin.R[k], ctx.kin.p[k]
        T = sp.Matrix.vstack(sp.Matrix.hstack(sp.Matrix(R), sp.Matrix(p)), sp.Matrix([[0, 0, 0, 1]]))
        entries = _matrix_entries(T, f"T^{{({k + 1})}}")
        note = (f"${{}}^{{0}}T_{{{k + 1}}} = {{}}^{{0}}T_{{{k}}}\\,{local_transform_tex(ctx.chain, ctx.symbolic, k)}$"
                if k else f"${{}}^{{0}}T_{{1}} = {local_transform_tex(ctx.chain, ctx.symbolic, 0)}$")
        out.append(_display(ctx, shown, "transforms", f"Link {k + 1}", entries, (4, 4),
                            f"{{}}^{{0}}T_{{{k + 1}}}", note + ".", skip_zero=False))
    return out


def _fk(ctx: Context, shown: set) -> list[Display]:
    entries = _matrix_entries(ctx.kin.fk, "T^{(t)}")
    tool = steps_tex(ctx.chain.tool, ctx.symbolic) or "I"
    note = f"Tip frame: ${{}}^{{0}}T_{{t}} = {{}}^{{0}}T_{{{ctx.n}}}\\,{tool}$."
    return [_display(ctx, shown, "fk", "Tip pose", entries, (4, 4), "{}^{0}T_{t}", note, skip_zero=False)]


def _jacobian(ctx: Context, shown: set, which: str) -> list[Display]:
    m = ctx.kin.J if which == "J" else ctx.kin.Jdot
    letter = "J" if which == "J" else r"\dot{J}"
    entries = _matrix_entries(m, letter)
    title = "Geometric Jacobian" if which == "J" else "Time derivative of the Jacobian"
    return [_display(ctx, shown, which, title, entries, (6, ctx.n), letter)]


def _link_quantity(ctx: Context, shown: set, which: str) -> list[Display]:
    """Per link: centre of mass (com), kinetic or potential energy, or all three (energies)."""
    out = []
    for k in range(ctx.n):
        entries: list[Entry] = []
        if which in ("com", "energies"):
            entries += [(f"r^{{({k + 1})}}_{{{ax}}}", ctx.dyn.com[k][a], (k, a)) for a, ax in enumerate("xyz")]
        if which in ("kinetic", "energies"):
            entries.append((f"T_{{{k + 1}}}", ctx.dyn.kinetic[k], (k,)))
        if which in ("potential", "energies"):
            entries.append((f"U_{{{k + 1}}}", ctx.dyn.potential[k], (k,)))
        out.append(_display(ctx, shown, which, f"Link {k + 1}", entries, skip_zero=False))
    return out


def _single(ctx: Context, shown: set, which: str) -> list[Display]:
    dyn = ctx.dyn
    if which == "M":
        return [_display(ctx, shown, "M", "Mass matrix", _matrix_entries(dyn.M, "M", upper=True))]
    if which == "C":
        return [_display(ctx, shown, "C", "Coriolis matrix", _matrix_entries(dyn.C, "C"))]
    return [_display(ctx, shown, "G", "Gravity vector", _matrix_entries(dyn.G, "G"), skip_zero=False)]


def christoffel(ctx: Context) -> tuple[Display, dict[tuple[int, int, int], sp.Expr]]:
    """The Christoffel symbols in the context's form, and Gamma[(k, j, i)] for the checks."""
    return christoffel_closed(ctx) if ctx.closed else christoffel_program(ctx)


def quantity_displays(ctx: Context, shown: set, name: str) -> list[Display]:
    """The displays of quantity ``name`` (one of QUANTITIES, or energies: com, T_k and U_k per
    link); definitions of quantities already ``shown`` are not repeated."""
    if name == "transforms":
        return _transforms(ctx, shown)
    if name == "fk":
        return _fk(ctx, shown)
    if name in ("J", "Jdot"):
        return _jacobian(ctx, shown, name)
    if name in ("com", "kinetic", "potential", "energies"):
        return _link_quantity(ctx, shown, name)
    if name == "christoffel":      # program form: with M, whose entries the symbols differentiate
        return ([] if ctx.closed else _single(ctx, shown, "M")) + [christoffel(ctx)[0]]
    if name in ("M", "C", "G"):
        return _single(ctx, shown, name)
    raise UnknownQuantityError(name)


def chain_of(robot: Any) -> Chain:
    """The chain a loaded model was built from (or ``robot`` itself when it is a Chain)."""
    if isinstance(robot, Chain):
        return robot
    manifest = getattr(robot, "manifest", None)
    if manifest is None:
        raise TypeError(f"expected a Chain or a loaded model, got {type(robot).__name__}")
    from ..robots import read
    request = manifest.request or {}
    return read(manifest.source, request.get("base"), request.get("tip"))


def quantity_latex(robot: Any, quantity: str, symbolic: bool = False) -> str:
    """LaTeX (math mode, an aligned block) of one quantity of ``robot`` (a loaded model or a
    Chain), with every intermediate quantity it needs; for notebooks, e.g.
    ``IPython.display.Math(quantity_latex(robot, "M"))``.

    quantity: one of QUANTITIES (M, C, G, J, Jdot, fk, transforms, com, kinetic, potential,
    christoffel). symbolic: parameters as symbols instead of numbers.
    """
    if quantity not in QUANTITIES:
        raise UnknownQuantityError(quantity)
    ctx = build_context(chain_of(robot), symbolic)
    displays = quantity_displays(ctx, set(), quantity)
    pr = make_printer(ctx.names, ctx.q)
    lines: list[list[str]] = []
    for d in displays:
        lines += display_equations(d, pr)
    return render_aligned(lines)
