"""Stage 3b: CasADi Functions -> the files of a build folder, compiled, moved into place whole.

Writes, into a temporary folder that is moved into place only when everything succeeded:
  <robot>_<name>.c/.h         CasADi-generated C, one file per function; <robot>.h includes all
  <robot>_wrap.c              plain entry points <robot>_<name>_eval / _batch (templates/)
  <robot>_api.h               their documented prototypes, sizes, storage order (c_api.py)
  lib<robot>.so               the two compiled (for C users and the ctypes fallback)
  <robot>_pyext.c             CPython extension table (templates/; plain C, robotgen-table.h)
  robotgen-pyext.c            the extension's machinery, the same for every robot (csrc/),
                              compiled against the Python and NumPy headers first of all files,
                              while the robot is still being derived (Staging.start_extension)
  _<robot>_<tag>.so           the functions, <robot>_pyext.c and robotgen-pyext.c linked;
                              <tag> is unique per build, so a rebuilt module is never confused
                              with one already loaded in the same process
  <robot>_numpy.py            pure-NumPy module (needs no CasADi)
  casadi/<name>.casadi        serialized CasADi Functions (for optimal-control users)
  manifest.json               key, call layout, and the sha256 of every file above
"""

from __future__ import annotations

import fnmatch
import functools
import hashlib
import json
import os
import re
import shutil
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from . import c_api, escape, manifest as manifest_mod, render, toolchain
from .description import Chain
from .errors import BuildError
from .manifest import FunctionEntry, Manifest

if TYPE_CHECKING:         # casadi_functions imports SymPy, which the build loads later
    from .casadi_functions import FunctionSpec

CSRC = Path(__file__).resolve().parent / "csrc"
# The Python extension's robot-independent files (csrc/): its machinery, one translation unit
# compiled against the Python and NumPy headers, and the plain-C declarations of the robot's table.
# Their names hold a "-", which no robot's name (a C identifier) has: no build file of a robot
# (<robot>.h, <robot>_pyext.c, ...) can take their place.
PYEXT_UNIT = "robotgen-pyext"
PYEXT_FILES = (f"{PYEXT_UNIT}.c", "robotgen-table.h")
TRIG_HEADER = "robotgen_trig.h"


def build_tag(key: dict[str, Any], c_source: str) -> str:
    """A short hash identifying one build (same key and same C source: same tag)."""
    h = hashlib.sha256(json.dumps(key, sort_keys=True).encode())
    h.update(c_source.encode())
    return h.hexdigest()[:12]


def extension_names(robot: str, tag: str) -> tuple[str, str]:
    """(module name, file name) of the CPython extension of one build."""
    module = f"_{robot}_{tag}"
    return module, module + ".so"


# CasADi reads every input element as `arg[k]? arg[k][j] : 0` (a null input means zeros). Each
# such read is a branch, so a function of a few hundred reads becomes hundreds of basic blocks,
# which gcc schedules poorly (up to a fifth of the forward dynamics' time). _hoist_input_checks
# reads `arg[k][j]` directly and tests the inputs once at entry: when one is null, the function
# calls itself once with that input pointing to zeros. CasADi's calling convention is unchanged.
_FUNCTION_START = re.compile(r"^static int (casadi_f\d+)\(const casadi_real\*\* arg, "
                             r"casadi_real\*\* res, casadi_int\* iw, casadi_real\* w, int mem\) \{\n",
                             re.MULTILINE)
_INPUT_READ = re.compile(r"arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0")
_ARG = re.compile(r"\barg\b")


def _null_guard(function: str, reads: list[tuple[int, int]]) -> str:
    """The entry test of ``function`` for the inputs it reads ((input, element) pairs)."""
    count = max(k for k, _ in reads) + 1
    width = max(j for _, j in reads) + 1
    used = sorted({k for k, _ in reads})
    return ("  if (" + " || ".join(f"!arg[{k}]" for k in used) + ") {\n"
            f"    static const casadi_real zeros[{width}] = {{0}};\n"
            f"    const casadi_real* given[{count}];\n"
            f"    int k;\n"
            f"    for (k = 0; k < {count}; ++k) given[k] = arg[k] ? arg[k] : zeros;\n"
            f"    return {function}(given, res, iw, w, mem);\n"
            "  }\n")


def _each_function(source: str, rewrite: Callable[[str, str], str]) -> str:
    """``source`` with the body of each CasADi function (casadi_f<k>) replaced by
    ``rewrite(name, body)``."""
    pieces, last = [], 0
    for start in _FUNCTION_START.finditer(source):
        end = source.index("\n}\n", start.end())
        pieces += [source[last:start.end()], rewrite(start.group(1), source[start.end():end])]
        last = end
    return "".join(pieces) + source[last:]


def _hoist_body(function: str, body: str) -> str:
    reads = [(int(m.group(1)), int(m.group(2))) for m in _INPUT_READ.finditer(body)]
    # only functions that use arg for nothing else: the entry test hands a function an array
    # of just the inputs it reads (no slots past them, which MX code uses as scratch)
    if not reads or len(_ARG.findall(body)) != 2 * len(reads):
        return body
    body = _INPUT_READ.sub(lambda m: f"arg[{m.group(1)}][{m.group(2)}]", body)
    lines = body.split("\n")
    at = next(i for i, line in enumerate(lines) if not line.startswith("  casadi_real "))
    return "\n".join(lines[:at] + [_null_guard(function, reads).rstrip("\n")] + lines[at:])


def _hoist_input_checks(source: str) -> str:
    """``source`` with each function's per-element input null tests replaced by one at entry."""
    return _each_function(source, _hoist_body)


_TRIG_CALL = re.compile(r"\b(sin|cos)\(")
_MATH_INCLUDE = "#include <math.h>\n"


def _inline_trig(source: str) -> str:
    """``source`` with its calls of sin and cos replaced by robotgen_sin and robotgen_cos, whose
    definitions (csrc/robotgen_trig.h) it then carries after its include of math.h."""
    if not _TRIG_CALL.search(source) or _MATH_INCLUDE not in source:
        return source
    source = _TRIG_CALL.sub(lambda m: f"robotgen_{m.group(1)}(", source)
    return source.replace(_MATH_INCLUDE, _MATH_INCLUDE + "\n" + _trig_header(), 1)


# After _inline_trig: the sines and cosines of a function's input elements (the joint angles),
# each read as `aK=arg[i][j];` and then `aL=robotgen_cos(aK);`, are computed together at the
# function's entry by robotgen_sincos (csrc/robotgen_trig.h, four angles per vector) into
# local arrays that the calls are replaced by. Only functions with _hoist_input_checks' entry
# test (whose input reads cannot be null past it) are rewritten; a sine or cosine of anything
# else stays a call. Only in functions of at most _BATCH_MAX_OPS operations: `python
# bench/emitted.py` (paired native samples, the same C with and without) measured the batch 5-51 %
# faster on M, C, G, J, Jdot and the inverse and forward dynamics of panda, ur5, sawyer and the
# 2-, 7- and 20-joint chains, except the 20-joint chain's C (13,546 operations, most of its time
# spent spilling to the stack): 9-20 % slower.
_BATCH_MAX_OPS = 4000
_LOAD = re.compile(r"^  (a\d+)=arg\[(\d+)\]\[(\d+)\];$")
_ASSIGN = re.compile(r"^  (a\d+)=")
_TRIG_OF = re.compile(r"^  (a\d+)=robotgen_(sin|cos)\((a\d+)\);$")
_SLOT = re.compile(r"robotgen_([cs])@(\d+)@")
_GUARD_END = re.compile(r"^    return casadi_f\d+\(given, res, iw, w, mem\);$")


def _batch_trig_body(function: str, body: str) -> str:
    lines = body.split("\n")
    guard = next((i for i, line in enumerate(lines) if _GUARD_END.match(line)), None)
    if guard is None or lines[guard + 1] != "  }":
        return body
    held: dict[str, tuple[int, int]] = {}      # work variable -> the input element it holds
    angles: dict[tuple[int, int], int] = {}    # input element -> its slot in the arrays
    out = []
    for line in lines:
        trig = _TRIG_OF.match(line)
        if trig and trig.group(3) in held:
            slot = angles.setdefault(held[trig.group(3)], len(angles))
            line = f"  {trig.group(1)}=robotgen_{'c' if trig.group(2) == 'cos' else 's'}@{slot}@;"
        assign = _ASSIGN.match(line)
        if assign:
            held.pop(assign.group(1), None)
        load = _LOAD.match(line)
        if load:
            held[load.group(1)] = (int(load.group(2)), int(load.group(3)))
        out.append(line)
    if not angles:
        return body
    at = next(i for i, line in enumerate(out) if not line.startswith("  casadi_real "))
    inputs = {k for k, _ in angles}
    if len(inputs) == 1:
        # one input (the joint angles): the range of its elements, read in place (a gap, as of
        # a prismatic joint, costs a lane, not a copy that the vector loads would wait for)
        (k,) = inputs
        first = min(j for _, j in angles)
        n = max(j for _, j in angles) - first + 1
        declare = f"  casadi_real robotgen_c[{n}], robotgen_s[{n}];"
        fill = [f"  ROBOTGEN_SINCOS(arg[{k}]{f' + {first}' if first else ''}, {n}, robotgen_c, robotgen_s);"]
        slots = {key: key[1] - first for key in angles}
    else:
        n = len(angles)
        declare = f"  casadi_real robotgen_x[{n}], robotgen_c[{n}], robotgen_s[{n}];"
        slots = {key: i for i, key in enumerate(sorted(angles))}
        fill = [f"  robotgen_x[{slot}]=arg[{k}][{j}];" for (k, j), slot in slots.items()]
        fill.append(f"  ROBOTGEN_SINCOS(robotgen_x, {n}, robotgen_c, robotgen_s);")
    order = list(angles)                       # first-use index -> input element
    out = [_SLOT.sub(lambda m: f"robotgen_{m.group(1)}[{slots[order[int(m.group(2))]]}]", line)
           for line in out]
    guard += 1                                   # the line index in ``out`` after the declaration
    return "\n".join(out[:at] + [declare] + out[at:guard + 1] + fill + out[guard + 1:])


def _batch_trig(source: str) -> str:
    """``source`` (after _inline_trig) with the sines and cosines of input elements computed in
    one robotgen_sincos call per function."""
    if "ROBOTGEN_SINCOS" not in source:
        return source
    return _each_function(source, _batch_trig_body)


@functools.lru_cache(maxsize=1)
def _trig_header() -> str:
    return (CSRC / TRIG_HEADER).read_text()


def write_function_c(robot: str, spec: FunctionSpec, folder: Path, banner: str) -> tuple[str, str]:
    """<robot>_<name>.c and .h of one function (CasADi's code generator, then the input checks
    hoisted and the sines inlined); returns the two file names."""
    import casadi as ca
    comment = f"/* {escape.c_comment(banner)} */\n"
    stem = f"{robot}_{spec.name}"
    cg = ca.CodeGenerator(f"{stem}.c", {"with_header": True})
    cg.add(spec.function)
    cg.generate(str(folder) + os.sep)
    for file in (f"{stem}.c", f"{stem}.h"):
        path = folder / file
        text = path.read_text()
        if file.endswith(".c"):
            text = _inline_trig(_hoist_input_checks(text))
            if spec.operations <= _BATCH_MAX_OPS:
                text = _batch_trig(text)
        path.write_text(comment + text)
    return f"{stem}.c", f"{stem}.h"


def write_header(robot: str, names: list[str], folder: Path, banner: str) -> str:
    """<robot>.h, which includes every function's header; returns its file name."""
    guard = f"{robot.upper()}_CASADI_H"
    includes = "".join(f'#include "{robot}_{name}.h"\n' for name in names)
    (folder / f"{robot}.h").write_text(f"/* {escape.c_comment(banner)} */\n#ifndef {guard}\n"
                                       f"#define {guard}\n{includes}#endif\n")
    return f"{robot}.h"


def write_c(robot: str, specs: dict[str, FunctionSpec], folder: Path, banner: str) -> list[str]:
    """One C file per function (<robot>_<name>.c, CasADi's code generator) and <robot>.h that
    declares them all; returns the C file names. Separate translation units compile in parallel,
    and gcc's optimiser is superlinear in the size of one function, so this compiles faster than
    one large file."""
    pairs = [write_function_c(robot, spec, folder, banner) for spec in specs.values()]
    return ([c for c, _ in pairs] + [h for _, h in pairs]
            + [write_header(robot, list(specs), folder, banner)])


def _compile_command(robot: str, folder: Path, unit: str,
                     python_includes: list[str] | None = None, large: bool = False) -> list[str]:
    """The compiler command of one translation unit <unit>.c -> <unit>.o in ``folder``;
    ``large``: a function of toolchain.LARGE_FUNCTION_OPERATIONS operations or more."""
    extra = toolchain.large_function_flags() if large else []
    if unit in (f"{robot}_pyext", PYEXT_UNIT):
        # -DNDEBUG as CPython builds its own extensions: the asserts in its inline functions
        # and macros are off, so they neither run on every call nor write the source path of
        # the (temporary) build folder into the extension, which would differ between builds
        extra += ["-pthread", "-fvisibility=hidden", "-DNDEBUG", "-Wall", f"-I{folder}"]
    if unit == PYEXT_UNIT:
        extra += [f"-I{d}" for d in python_includes or []]
    return [toolchain.compiler(), *toolchain.cflags(), "-fPIC", *extra, "-c",
            "-o", str(folder / f"{unit}.o"), str(folder / f"{unit}.c")]


def large_units(robot: str, specs: dict[str, FunctionSpec] | dict[str, FunctionEntry]) -> set[str]:
    """The translation units of the functions of ``specs`` (FunctionSpecs, or a manifest's
    FunctionEntries) that get the large-function flags."""
    return {f"{robot}_{name}" for name, spec in specs.items()
            if spec.operations >= toolchain.LARGE_FUNCTION_OPERATIONS}


def start_compiles(robot: str, folder: Path, units: list[str],
                   python_includes: list[str] | None = None,
                   tokens: toolchain.Tokens | None = None,
                   large: set[str] | frozenset[str] = frozenset()) -> toolchain.Batch:
    """Compile the translation units <unit>.c of ``folder`` in the background (Batch.wait);
    the units in ``large`` with toolchain.large_function_flags() too.

    The longest first, by file size, so that the last compiler to finish started early."""
    commands = [_compile_command(robot, folder, unit, python_includes, unit in large)
                for unit in units]
    commands.sort(key=lambda cmd: -os.path.getsize(cmd[-1]))
    return toolchain.start_all(commands, robot, tokens)


def link_libraries(robot: str, folder: Path, functions: list[str],
                   extension: str | None = None) -> Path:
    """Link lib<robot>.so and, when ``extension`` names a file, the CPython extension from the
    compiled objects (``functions``: the function units' names), then remove the objects."""
    cc, flags = toolchain.compiler(), toolchain.cflags()
    lib = folder / f"lib{robot}.so"
    objects = [str(folder / f"{unit}.o") for unit in functions]
    # -Bsymbolic: each library calls its own copy of <robot>_M etc., never another build's.
    links = [[cc, *flags, "-shared", "-Wl,-Bsymbolic", "-o", str(lib), *objects,
              str(folder / f"{robot}_wrap.o"), "-lm"]]
    if extension:
        links.append([cc, *flags, "-shared", "-pthread", "-Wl,-Bsymbolic", "-o",
                      str(folder / extension), *objects, str(folder / f"{robot}_pyext.o"),
                      str(folder / f"{PYEXT_UNIT}.o"), "-lm"])
    toolchain.run_all(links, robot)
    for path in folder.glob("*.o"):
        path.unlink(missing_ok=True)
    return lib


def limits(chain: Chain) -> dict[str, list[float | None]]:
    """Joint limits for the manifest (JSON has no infinity: None stands for none)."""
    out: dict[str, list[float | None]] = {}
    for k in ("lower", "upper", "velocity", "effort"):
        values = [float(getattr(j, k)) for j in chain.joints]
        out[k] = [v if abs(v) != float("inf") else None for v in values]
    return out


def make_manifest(chain: Chain, specs: dict[str, FunctionSpec], key: dict[str, Any],
                  request: dict[str, Any], timings: dict[str, float], derivation_size: int,
                  extension: dict[str, str] | None, artifacts: dict[str, str], prefix: str,
                  data: dict[str, Any], inputs: dict[str, str]) -> Manifest:
    return Manifest(
        description_hash=key["description_hash"], generator_hash=key["generator_hash"],
        tools=key["tools"], robot=prefix, kind=chain.kind, source=str(chain.source),
        request=request, n=chain.n, joint_names=tuple(chain.joint_names),
        base_link=chain.base_link, tip_link=chain.tip_link, gravity=tuple(chain.gravity),
        limits=limits(chain), armature=tuple(j.armature for j in chain.joints),
        viscous=tuple(j.viscous for j in chain.joints),
        coulomb=tuple(j.coulomb for j in chain.joints),
        functions={name: FunctionEntry(s.inputs, s.outputs, s.vector, s.operations, s.doc)
                   for name, s in specs.items()},
        artifacts=artifacts, python_extension=extension, derivation_assignments=derivation_size,
        timings_s={k: round(v, 3) for k, v in timings.items()}, info=dict(chain.info),
        toolchain=toolchain.toolchain_record(), group=key["group"], data=data, inputs=inputs,
        format_version=key["format_version"])


def write_build(chain: Chain, specs: dict[str, FunctionSpec], target: Path, key: dict[str, Any],
                timings: dict[str, float], derivation_size: int,
                progress: Callable[[str], Any] | None = None,
                request: dict[str, Any] | None = None, keep_documents: bool = False,
                prefix: str | None = None, data: dict[str, Any] | None = None,
                inputs: dict[str, str] | None = None) -> Path:
    """Write every artifact into a temporary folder, then move it to ``target`` atomically.

    prefix: the C symbol and file prefix (default the robot's name; <robot>_<group> for an
    on-demand group). data: numbers recorded in the manifest (Manifest.data). inputs: the
    description files and their hashes (a cached load compares them without parsing).
    """
    request = request or {"robot": chain.name}
    with Staging(target) as staging:
        t = time.perf_counter()
        staging.write_functions(prefix or chain.name, specs, banner_of(chain, request))
        timings["emit"] = time.perf_counter() - t
        return staging.finish(chain, specs, key, timings, derivation_size, progress, request,
                              keep_documents, prefix, data, inputs)


def write_functions(robot: str, specs: dict[str, FunctionSpec], folder: Path, banner: str) -> None:
    """Each function's C source and header, and its serialized CasADi Function (casadi/)."""
    for spec in specs.values():
        write_function_c(robot, spec, folder, banner)
        spec.function.save(str(folder / "casadi" / f"{spec.name}.casadi"))


def banner_of(chain: Chain, request: dict[str, Any]) -> str:
    """The comment at the head of every generated file: what made it, with which command."""
    return render.banner(chain, manifest_mod.command_for(request))


class Staging:
    """A build being written: a temporary folder beside ``target`` that :meth:`finish` moves
    into place whole. Function files may be written (by this process or a forked one) and
    compiled in parts while the rest is still being derived; an error inside the ``with``
    block, or :meth:`abort`, stops the compilers and removes the folder."""

    def __init__(self, target: Path) -> None:
        target.parent.mkdir(parents=True, exist_ok=True)
        self.target = target
        self.folder = Path(tempfile.mkdtemp(prefix=f".tmp-{target.name}-", dir=target.parent))
        (self.folder / "casadi").mkdir()
        self._batches: list[toolchain.Batch] = []
        # one token pipe for the build's batches: jobs() compilers at once in all, not per batch
        self._tokens = toolchain.Tokens(toolchain.jobs())
        self._compiling: set[str] = set()
        self._compile_start: float | None = None
        self._extension: tuple[list[str], str | None] | None = None   # start_extension's
        self._large: set[str] = set()       # units compiled with the large-function flags

    def start_extension(self) -> None:
        """Copy the Python extension's robot-independent files in and start compiling its
        machinery, unless the Python or NumPy headers are missing (the build then has no
        extension; finish says why). Called first of all, so that this compile, as long as a
        small robot's functions, runs while SymPy is imported and the kinematics derived, when
        the build uses one core. Its batch has no helper thread, so a fork can follow."""
        includes, missing = self._extension = toolchain.python_headers()
        if missing is not None:
            return
        for name in PYEXT_FILES:
            shutil.copyfile(CSRC / name, self.folder / name)
        self._start(self.target.name, [PYEXT_UNIT], includes, timed=False)

    def __enter__(self) -> "Staging":
        return self

    def __exit__(self, kind: Any, value: Any, tb: Any) -> None:
        if kind is not None:
            self.abort()

    def write_functions(self, robot: str, specs: dict[str, FunctionSpec], banner: str) -> None:
        write_functions(robot, specs, self.folder, banner)

    def compile_functions(self, robot: str, specs: dict[str, FunctionSpec]) -> None:
        """Start compiling the functions of ``specs`` (their files written) in the background."""
        self._large |= large_units(robot, specs)
        units = [f"{robot}_{name}" for name in specs if f"{robot}_{name}" not in self._compiling]
        self._start(robot, units)

    def _start(self, robot: str, units: list[str], includes: list[str] | None = None,
               timed: bool = True) -> None:
        """Start compiling ``units``; ``timed``: the build's compile time (finish) runs from
        the first such start (not from the extension machinery's, which precedes the
        derivation)."""
        if not units:
            return
        if timed and self._compile_start is None:
            self._compile_start = time.perf_counter()
        self._compiling.update(units)
        self._batches.append(start_compiles(robot, self.folder, units, includes, self._tokens,
                                            self._large))

    def abort(self) -> None:
        for batch in self._batches:
            batch.cancel()
        self._batches = []
        self._tokens.close()
        shutil.rmtree(self.folder, ignore_errors=True)

    def finish(self, chain: Chain, specs: dict[str, FunctionSpec], key: dict[str, Any],
               timings: dict[str, float], derivation_size: int,
               progress: Callable[[str], Any] | None = None,
               request: dict[str, Any] | None = None, keep_documents: bool = False,
               prefix: str | None = None, data: dict[str, Any] | None = None,
               inputs: dict[str, str] | None = None,
               bodies: dict[str, list[str]] | None = None) -> Path:
        """The rest of the build once every function's files are written (``specs``: all of
        them, in their order): the header, wrappers, NumPy module and manifest, the remaining
        compiles and the links; then the folder replaces ``target``. bodies: the NumPy module's
        function bodies already printed (render.numpy_body), by name."""
        say = progress or (lambda msg: None)
        request = request or {"robot": chain.name}
        tmp, robot = self.folder, prefix or chain.name
        t = time.perf_counter()
        command = manifest_mod.command_for(request)
        banner = render.banner(chain, command)
        names = list(specs)
        sources = [f"{robot}_{name}.c" for name in names]
        c_files = sources + [f"{robot}_{name}.h" for name in names] + [
            write_header(robot, names, tmp, banner)]
        if self._extension is None:
            self.start_extension()
        assert self._extension is not None
        missing = self._extension[1]
        extension: dict[str, str] | None = None
        module = tag = ""
        if missing is None:
            tag = build_tag(key, "".join((tmp / f).read_text() for f in sources))
            module, filename = extension_names(robot, tag)
            extension = {"module": module, "file": filename, "tag": tag}
        else:
            say(f"emit: no Python extension ({missing}); calls from Python will use ctypes")
        # the C wrappers first, so that they compile while the NumPy module is printed
        c_templates = [t for t in render.RENDERED if t[1].endswith(".c")]
        c_templates += [render.PYEXT_TEMPLATE] if extension else []
        ctx = render.context(chain, specs, command, robot, key["description_hash"], module, tag,
                             bodies, with_bodies=False)
        files = c_files + render.render_files(ctx, tmp, c_templates)
        table = {name: {"inputs": s.inputs, "outputs": s.outputs, "vector": s.vector, "doc": s.doc}
                 for name, s in specs.items()}
        (tmp / f"{robot}_api.h").write_text(c_api.render_header(
            robot, chain.n, table, chain.joint_names, dict(chain.info), banner))
        files.append(f"{robot}_api.h")
        units = [f"{robot}_{name}" for name in names]
        self._large |= large_units(robot, specs)
        self._start(robot, [u for u in units if u not in self._compiling]
                    + [f"{robot}_wrap"] + ([f"{robot}_pyext"] if extension else []))
        ctx = render.context(chain, specs, command, robot, key["description_hash"], module, tag,
                             bodies)
        files += render.render_files(ctx, tmp, [t for t in render.RENDERED if t not in c_templates])
        files += [f"casadi/{name}.casadi" for name in names]
        timings["emit"] = timings.get("emit", 0.0) + time.perf_counter() - t
        say(f"emit: C, NumPy and CasADi files written ({timings['emit']:.2f} s)")
        for batch in self._batches:
            batch.wait()
        self._batches = []
        self._tokens.close()
        link_libraries(robot, tmp, units, extension["file"] if extension else None)
        assert self._compile_start is not None
        timings["compile"] = time.perf_counter() - self._compile_start
        files.append(f"lib{robot}.so")
        if extension:
            files += [*PYEXT_FILES, extension["file"]]
        built = f"lib{robot}.so" + (f" and {extension['file']}" if extension else "")
        say(f"compile: {built} with {' '.join(toolchain.cflags())} ({timings['compile']:.2f} s)")
        manifest = make_manifest(chain, specs, key, request, timings, derivation_size, extension,
                                 manifest_mod.hash_artifacts(tmp, files), robot, data or {},
                                 inputs or {})
        (tmp / manifest_mod.FILE_NAME).write_text(manifest.to_json())
        os.chmod(tmp, 0o755)
        _swap_into_place(tmp, self.target, keep_documents)
        return self.target


# Keys every manifest this generator has written holds, in every format version: a folder whose
# manifest.json lacks them (a web app's, a package's) is not a build.
BUILD_MANIFEST_KEYS = ("format_version", "robot", "description_hash", "artifacts")


def only_documents(target: Path) -> bool:
    """Whether the folder ``target`` holds nothing but the LaTeX documents (KEPT_ACROSS_REBUILDS)
    that ``cli.py latex`` writes before the robot is first built, or their temporary files."""
    try:
        names = [p.name for p in target.iterdir()]
    except OSError:
        return False
    return bool(names) and all(
        any(fnmatch.fnmatchcase(name, keep) or fnmatch.fnmatchcase(name, "." + keep)
            for keep in KEPT_ACROSS_REBUILDS) for name in names)


def check_replaceable(target: Path) -> None:
    """BuildError unless ``target`` is absent or a build folder (a folder, not a link, whose
    manifest.json is a JSON object with the keys of a build's manifest, of any format version):
    a build replaces only an earlier build, never a user's own folder or file that happens to
    have the robot's name. A folder holding only the LaTeX documents (only_documents) is one
    that `cli.py latex` made for this robot before its first build."""
    if not os.path.lexists(target):
        return
    fix = "remove it or write the build elsewhere (--out, or ROBOTGEN_GENERATED_DIR)"
    if target.is_symlink() or not target.is_dir():
        what = "a symbolic link" if target.is_symlink() else "a file"
        raise BuildError(f"{target}: exists and is {what}, not a build folder; {fix}")
    if only_documents(target):       # `latex` ran before the first build: they are kept
        return
    path = target / manifest_mod.FILE_NAME
    try:
        with open(path, "rb") as fh:
            data = json.loads(fh.read(1 << 24))
    except (OSError, ValueError):     # missing, unreadable, not JSON (or over 16 MB)
        data = None
    if not (isinstance(data, dict) and all(k in data for k in BUILD_MANIFEST_KEYS)):
        raise BuildError(f"{target}: exists and is not a build folder (no {manifest_mod.FILE_NAME} "
                         f"of this generator), so a build will not replace it; {fix}")


def _swap_into_place(tmp: Path, target: Path, keep_documents: bool) -> None:
    """Replace ``target`` by ``tmp``; with keep_documents, the old folder's documents stay."""
    old = None
    check_replaceable(target)
    if target.exists():
        for keep in KEPT_ACROSS_REBUILDS if keep_documents else ():
            for path in target.glob(keep):
                if path.is_file() and not (tmp / path.name).exists():
                    shutil.copy2(path, tmp / path.name)
        old = Path(tempfile.mkdtemp(prefix=f".old-{target.name}-", dir=target.parent))
        os.rmdir(old)
        os.rename(target, old)
    os.rename(tmp, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


# Files of a build folder that are not build artifacts and survive a rebuild of the same
# description (the LaTeX document and its PDF; a changed description drops them as stale).
KEPT_ACROSS_REBUILDS = ("derivation.*",)
