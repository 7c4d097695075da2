"""The C interface of a build: one documented header for the plain entry points.

``render_header`` turns a build's function table (manifest.json "functions": inputs
[(name, size)], outputs [(name, [rows, cols])], vector flags, doc) into the header that declares
``<robot>_<f>_eval`` and ``<robot>_<f>_batch`` of ``<robot>_wrap.c``, with every size as a
macro, storage order, units and thread-safety written down. It is a function of that table
only, so the export (``<robot>_dynamics.h``) and a build folder (``<robot>_api.h``) print the
same declarations. Text that comes from outside (docs, source and licence strings) passes
through :func:`comment_text`, so it can never end a comment or smuggle in a trigraph.
"""

from __future__ import annotations

import re
import textwrap
from typing import Any, Mapping, Sequence

from . import escape
from .errors import BuildError

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")

INPUT_MEANING = {
    "q": "joint coordinates [rad] (revolute) or [m] (prismatic)",
    "qd": "joint velocities [rad/s] or [m/s]",
    "qdd": "joint accelerations [rad/s^2] or [m/s^2]",
    "tau": "joint torques [N m] (revolute) or forces [N] (prismatic)",
}
OUTPUT_MEANING = {
    "M": "joint-space mass matrix [kg m^2, kg m, kg by joint types]",
    "C": "Coriolis matrix, Christoffel form (C qd in [N m] or [N])",
    "G": "gravity torques dV/dq [N m] or [N]",
    "J": "geometric Jacobian, rows [v; w] (v [m/s], w [rad/s] per unit qd), base-frame axes",
    "Jdot": "time derivative of J along qd",
    "T": "4x4 homogeneous pose of the tip frame in the base frame (translation [m])",
    "h": "bias C(q, qd) qd + G(q) [N m] or [N]",
    "tau": "joint torques [N m] or forces [N]",
    "qdd": "joint accelerations [rad/s^2] or [m/s^2]",
}


def comment_text(text: Any, limit: int = 2000) -> str:
    """``text`` as printable ASCII that is safe inside a C block comment (escape.c_comment:
    non-printable characters as \\x / \\u escapes, ``*/``, ``/*`` and ``??`` broken apart), cut
    to ``limit`` characters with an ellipsis, without a trailing backslash (a line splice)."""
    s = escape.c_comment(text)
    if len(s) > limit:
        s = escape.c_comment(s[:limit] + " ...")
    return s.rstrip("\\ ")


def comment_lines(text: Any, width: int = 92, indent: str = " * ") -> list[str]:
    """``text`` escaped and wrapped into lines of a block comment (each starting with indent)."""
    safe = comment_text(text)
    return [indent + line for line in textwrap.wrap(safe, width, break_on_hyphens=False)] or [indent.rstrip()]


def _ident(value: str, what: str) -> str:
    if not isinstance(value, str) or not _IDENT.match(value):
        raise BuildError(f"C interface: {what} {value!r:.60} is not a C identifier "
                         "(letters, digits and _, not starting with a digit)")
    return value


def size_macros(robot: str, n: int, functions: Mapping[str, Mapping[str, Any]]) -> dict[str, int]:
    """Every size of the interface as a macro name -> value, e.g. PANDA_NQ, PANDA_M_ROWS.

    Inputs give <ROBOT>_<IN>_SIZE; outputs give _ROWS, _COLS and _SIZE (rows * cols). A name
    used with two different sizes (or two names that agree once upper-cased) is an error.
    """
    prefix = _ident(robot, "robot name").upper()
    macros: dict[str, int] = {f"{prefix}_NQ": int(n)}

    def put(name: str, value: int) -> None:
        if macros.setdefault(name, value) != value:
            raise BuildError(f"C interface of {robot}: {name} would be both {macros[name]} and "
                             f"{value}; rename one of the inputs/outputs")

    for fname, f in functions.items():
        _ident(fname, "function name")
        for name, size in f["inputs"]:
            put(f"{prefix}_{_ident(name, 'input name').upper()}_SIZE", int(size))
        for name, (rows, cols) in f["outputs"]:
            key = f"{prefix}_{_ident(name, 'output name').upper()}"
            put(f"{key}_ROWS", int(rows))
            put(f"{key}_COLS", int(cols))
            put(f"{key}_SIZE", int(rows) * int(cols))
    return macros


def prototypes(robot: str, name: str, f: Mapping[str, Any]) -> tuple[str, str]:
    """The C declarations of ``<robot>_<name>_eval`` and ``_batch`` (without the comment)."""
    params = ([f"const double* in_{nm}" for nm, _ in f["inputs"]]
              + [f"double* out_{nm}" for nm, _ in f["outputs"]])
    joined = ", ".join(params)
    return (f"int {robot}_{name}_eval({joined});",
            f"int {robot}_{name}_batch(long long count, {joined});")


def _function_block(robot: str, name: str, f: Mapping[str, Any]) -> list[str]:
    prefix = robot.upper()
    lines = [f"/* {robot}_{name}: {comment_text(f.get('doc', ''), 300)}"]
    for nm, _ in f["inputs"]:
        lines.append(f" *   in_{nm}: [{prefix}_{nm.upper()}_SIZE] "
                     f"{comment_text(INPUT_MEANING.get(nm, ''))}".rstrip())
    for (nm, (rows, cols)), vec in zip(f["outputs"], f.get("vector", [False] * len(f["outputs"]))):
        shape = (f"[{prefix}_{nm.upper()}_ROWS]" if vec and cols == 1 else
                 f"[{prefix}_{nm.upper()}_ROWS x {prefix}_{nm.upper()}_COLS] column-major")
        meaning = comment_text(OUTPUT_MEANING.get(nm, ""))
        lines.append(f" *   out_{nm}: {shape}" + (f"; {meaning}" if meaning else ""))
    lines.append(" */")
    lines.extend(prototypes(robot, name, f))
    return lines


def render_header(robot: str, n: int, functions: Mapping[str, Mapping[str, Any]],
                  joint_names: Sequence[str] = (), info: Mapping[str, str] | None = None,
                  banner: str | None = None, guard: str | None = None) -> str:
    """The documented C header of a build's plain entry points.

    robot: the robot's name (a C identifier); n: number of joints; functions: the manifest's
    "functions" table in the order to print; joint_names: the order of q; info: source and
    licence of the description; banner: the first comment line (e.g. "Generated by ...");
    guard: the include-guard macro (default <ROBOT>_API_H).
    """
    prefix = _ident(robot, "robot name").upper()
    macros = size_macros(robot, n, functions)
    guard = _ident(guard or f"{prefix}_API_H", "include guard")
    lines = ["/*"]
    if banner:
        lines += comment_lines(banner) + [" *"]
    lines += [f" * The dynamics of the robot {robot} ({n} joints) as plain C functions.", " *"]
    if joint_names:
        lines += comment_lines("Joint order (q[0] first): " + ", ".join(joint_names)) + [" *"]
    lines += [line.rstrip() for line in _CONTRACT.format(robot=robot, prefix=prefix).splitlines()]
    for key, value in (info or {}).items():
        lines += [" *"] + comment_lines(f"{key}: {value}")
    lines += [" */", f"#ifndef {guard}", f"#define {guard}", "", "#ifdef __cplusplus",
              'extern "C" {', "#endif", ""]
    width = max(len(k) for k in macros)
    order = [f"{prefix}_NQ"] + sorted(k for k in macros if k != f"{prefix}_NQ")
    lines += [f"#define {k:<{width}} {macros[k]}" for k in order]
    lines += ["", f"/* Number of joints ({prefix}_NQ). */", f"int {robot}_n_joints(void);", ""]
    for name, f in functions.items():
        lines += _function_block(robot, name, f) + [""]
    lines += ["#ifdef __cplusplus", "}", "#endif", "", f"#endif /* {guard} */", ""]
    return "\n".join(lines)


_CONTRACT = """\
 * Every function exists twice:
 *   int {robot}_<f>_eval(inputs..., outputs...)                 one state
 *   int {robot}_<f>_batch(long long count, inputs..., outputs...) count states; input and output
 *       k are the arrays starting at k * <size> (states stored one after another)
 * Storage: arrays of double; matrices dense and column-major (Fortran order, as Eigen's
 * default): element (i, j) of an R x C matrix is out[i + j * R]. Vectors are R x 1.
 * Frames: every vector and matrix is expressed in the base frame of the chain.
 * Units: SI ([rad], [m], [s], [kg], [N], [N m]); each argument says its own below.
 * Return value: 0 (the generated code has no failing path; _batch returns the OR over states).
 * Thread-safety: reentrant. No global or static mutable state, no allocation, no locks, no
 *   system calls: work arrays live on the caller's stack (their sizes in doubles are the
 *   {robot}_<f>_SZ_W macros of {robot}.h), so any number of threads may call any function at
 *   once and a real-time loop may call them. Outputs must not overlap inputs."""

