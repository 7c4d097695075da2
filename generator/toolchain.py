"""The C toolchain: compiler discovery and flags, the Python headers, tool versions, and running
compiler commands in parallel so that they die with the generator.

Cheap on purpose: :func:`tool_versions` (part of the build key, computed on every
``generator.load``) imports no SymPy, CasADi or Jinja and runs no subprocess.
"""

from __future__ import annotations

import os
import sys
import sysconfig
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import subprocess

from .errors import BuildError
from .machine import cpu_fingerprint

_REAPER = Path(__file__).resolve().parent / "_reaper.py"
COMPILE_TIMEOUT_S = 1800


def compiler_name() -> str:
    return os.environ.get("CC", "gcc")


def which(name: str) -> str | None:
    """The executable ``name`` resolves to (shutil.which's answer for a command name or path):
    here so that a cached load needs neither shutil nor subprocess, whose imports (bz2, lzma,
    selectors, ...) cost milliseconds a control program's start-up need not pay."""
    candidates = [name] if os.sep in name or (os.altsep and os.altsep in name) else [
        os.path.join(folder or os.curdir, name) for folder in os.get_exec_path()]
    for path in candidates:
        if os.path.isfile(path) and os.access(path, os.X_OK):
            return path
    return None


def compiler() -> str:
    """The C compiler's path; BuildError when it is missing (checked before any derivation)."""
    cc = compiler_name()
    path = which(cc)
    if path is None:
        raise BuildError(f"C compiler {cc!r} not found; install gcc (apt-get install gcc) or set CC "
                         "to a C compiler")
    return path


def cflags() -> list[str]:
    """Compiler flags: $ROBOTGEN_CFLAGS, else -O2 plus -march=native where the compiler takes it.

    -march=native (FMA and AVX on x86) makes the larger functions 20-35 % faster than plain -O2
    (-O3 gains nothing over -O2; bench/run.py --flags measures it). Results differ from -O2 only
    by rounding (fused multiply-add), about 1e-15 relative; no -ffast-math. The build key holds the
    CPU fingerprint, so such a build is never reused on another processor (see machine.py).

    Two flags that change no result: -fno-math-errno (sqrt, and libm's sin and cos where the
    generated code falls back to them (csrc/robotgen_trig.h), need not set errno, so they are
    pure: sqrt becomes one instruction) and -fno-semantic-interposition
    (CasADi's small global helpers such as casadi_sq are inlined although the code is
    position-independent; the libraries link with -Bsymbolic, so nothing could interpose them).

    And two that only save compile time, where the compiler takes them (gcc): -fno-tree-pre and
    -fno-code-hoisting turn off partial-redundancy elimination and the code hoisting done in the
    same pass. Both move computations between the paths of branching code; the generated
    functions are one straight block whose common subexpressions CasADi already eliminated, yet
    on such a block the pass grows faster than linearly: it took 41 % of chain20's C compile.
    `python bench/compile.py sawyer panda --chains 20 --flags "<-O2 flags without them>"`
    (Xeon, 2 cores): chain20's units 17.5 -> 11.8 s of compiler CPU (C 5.8 -> 3.3 s, the fused
    call 7.6 -> 4.8 s), every call 0.95-1.02x as long natively on sawyer, panda and chain20.
    """
    env = os.environ.get("ROBOTGEN_CFLAGS")
    if env is not None:
        return env.split()
    cc = compiler_name()
    return ["-O2", *_accepted(cc, ("-march=native",)), *_accepted(cc, STRAIGHT_LINE_FLAGS),
            *SAFE_FLAGS]


SAFE_FLAGS = ("-fno-math-errno", "-fno-semantic-interposition")

# Functions of at least this many operations (casadi_functions.count_operations) are compiled
# with large_function_flags() besides cflags().
LARGE_FUNCTION_OPERATIONS = 1000


def large_function_flags() -> list[str]:
    """Extra flags for the functions of LARGE_FUNCTION_OPERATIONS operations or more (none
    when $ROBOTGEN_CFLAGS is set, which then is every flag; none where the compiler does not
    take them).

    -mforce-drap (gcc, x86): such a function spills hundreds of values into a stack frame that
    is realigned for 32-byte vectors, and gcc addresses that frame either off the realigned
    %rbp (when it keeps a pointer to the incoming arguments, "DRAP") or off %rsp, whose every
    address needs one byte more (a SIB byte). Which one it picks varies from robot to robot:
    sawyer's C got %rbp, panda's and xarm7's %rsp (2,100-2,400 spill addresses, 7 % of the
    code). Forced, the encoding is the short one everywhere; results are unchanged (the
    arithmetic is the same). AMD EPYC (Zen 3), paired native times, `python bench/compile.py
    panda XARM7.yaml ur5 --flags "<the default flags>"` (without the flag, against the build):
    C 1.32 and 1.36x on panda and xarm7 (ur5's 1.00), the fused call 1.35-1.37x, the rest
    0.97-1.04x; `bench/columns.py XARM7.yaml sawyer`, whose ratio grew from 0.91 to 1.40 with
    the code, is now 0.92-1.00 at every k. With the flag on every function instead
    (`--flags "<the default flags> -mforce-drap"`) the small ones take 0.99-1.06x as long as
    without it (a longer prologue): hence only the large ones."""
    if os.environ.get("ROBOTGEN_CFLAGS") is not None:
        return []
    return list(_accepted(compiler_name(), LARGE_FUNCTION_FLAGS))


LARGE_FUNCTION_FLAGS = ("-mforce-drap",)
STRAIGHT_LINE_FLAGS = ("-fno-tree-pre", "-fno-code-hoisting")


@lru_cache(maxsize=8)
def _accepted(cc: str, flags: tuple[str, ...]) -> tuple[str, ...]:
    """``flags`` if ``cc`` compiles with all of them without a warning (probed once per
    process and set; clang, for one, only warns about gcc's pass options), else ()."""
    import subprocess
    if which(cc) is None:
        return ()
    try:
        proc = subprocess.run([cc, *flags, "-Werror", "-x", "c", "-c", "-o", os.devnull,
                               os.devnull], capture_output=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return ()
    return flags if proc.returncode == 0 else ()


def compiler_identity() -> str:
    """The compiler as the build key sees it: its resolved path, size and modification time.

    A stat instead of running ``cc --version``: a cached load must not start a subprocess. An
    upgraded compiler changes the file, so builds are redone with it.
    """
    path = which(compiler_name())
    if path is None:
        return "missing"
    real = os.path.realpath(path)
    try:
        st = os.stat(real)
    except OSError:
        return real
    return f"{real} {st.st_size} {int(st.st_mtime)}"


def compiler_version() -> str:
    """First line of ``cc --version`` (recorded in the manifest; not part of the key)."""
    import subprocess
    try:
        out = subprocess.run([compiler(), "--version"], capture_output=True, text=True, timeout=30)
        return out.stdout.splitlines()[0] if out.stdout else "unknown"
    except (OSError, subprocess.SubprocessError, BuildError):
        return "unknown"


def python_headers() -> tuple[list[str], str | None]:
    """Include folders for a CPython extension using NumPy, or ([], reason) when missing."""
    import numpy as np
    include = sysconfig.get_paths().get("include") or ""
    if not (Path(include) / "Python.h").exists():
        return [], (f"Python.h not found in {include!r} (install the Python development headers, "
                    f"e.g. apt-get install python3-dev)")
    numpy_include = np.get_include()
    if not (Path(numpy_include) / "numpy" / "arrayobject.h").exists():
        return [], f"numpy/arrayobject.h not found in {numpy_include!r}"
    return [include, numpy_include], None


@lru_cache(maxsize=1)
def _dist_infos() -> dict[str, str]:
    """{normalised distribution name: version} of the .dist-info folders on sys.path, the first
    found winning as for imports (one listing per path entry: importlib.metadata costs tens of
    milliseconds to import)."""
    found: dict[str, str] = {}
    for entry in sys.path:
        try:
            names = os.listdir(entry or ".")
        except OSError:
            continue
        for name in names:
            if name.endswith(".dist-info") and "-" in name:
                dist, _, version = name[:-len(".dist-info")].partition("-")
                found.setdefault(dist.lower().replace("-", "_").replace(".", "_"), version)
    return found


@lru_cache(maxsize=16)
def _version(dist: str) -> str:
    """The installed version of distribution ``dist``, from its .dist-info folder name."""
    version = _dist_infos().get(dist.lower().replace("-", "_").replace(".", "_"))
    if version is not None:
        return version
    from importlib import metadata
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "missing"


def tool_versions() -> dict[str, str]:
    """Everything a build depends on besides the description and the generator's sources.

    python_abi and python_headers are here so that a build made without the extension (headers
    missing) is rebuilt with it once the headers are installed, and never loaded by another ABI;
    cpu so that code compiled with -march=native is rebuilt on another processor; cflags is the
    request ($ROBOTGEN_CFLAGS or "default"), the flags used are in the manifest's toolchain.
    """
    import platform
    return {"python": platform.python_version(), "sympy": _version("sympy"),
            "casadi": _version("casadi"), "numpy": _version("numpy"), "jinja2": _version("jinja2"),
            "cc": compiler_identity(), "cflags": os.environ.get("ROBOTGEN_CFLAGS", "default"),
            "cpu": cpu_fingerprint(), "python_abi": str(sysconfig.get_config_var("SOABI")),
            "python_headers": "yes" if python_headers()[1] is None else "no"}


def toolchain_record() -> dict[str, str]:
    """What the manifest records of the compiler actually used: its version, the flags of
    every unit, and the flags added for the functions of at least
    LARGE_FUNCTION_OPERATIONS operations (the manifest records each function's operations)."""
    return {"cc_version": compiler_version(), "cflags": " ".join(cflags()),
            "large_function_flags": " ".join(large_function_flags()),
            "large_function_operations": str(LARGE_FUNCTION_OPERATIONS)}


def jobs() -> int:
    """How many compilers run at once: $ROBOTGEN_JOBS, else one per CPU this process may use."""
    env = os.environ.get("ROBOTGEN_JOBS", "")
    if env.isdigit() and int(env) > 0:
        return int(env)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def run_all(commands: list[list[str]], what: str) -> None:
    """Run compiler commands, jobs() at a time (put the largest first; the next starts as soon
    as any ends); BuildError with the first failure's output.

    One _reaper.py process runs the whole batch, each command in a process group that is killed
    when this process dies (even by kill -9) or when this call is interrupted.
    """
    start_all(commands, what).wait()


class Tokens:
    """A token pipe holding ``count`` bytes, shared by the batches of one build (Batch
    ``tokens=``): however many batches run at once, together they run at most ``count``
    compilers (each takes a byte to start one and gives it back when it ends; _reaper.py).
    :meth:`close` when the batches are done."""

    def __init__(self, count: int) -> None:
        self.read, self.write = os.pipe()
        os.write(self.write, b"+" * max(1, count))

    def close(self) -> None:
        for fd in (self.read, self.write):
            try:
                os.close(fd)
            except OSError:
                pass
        self.read = self.write = -1


class Batch:
    """Compiler commands running in the background (:func:`start_all`): :meth:`wait` returns
    when they are done (BuildError with the first failure's output), :meth:`cancel` kills them.

    The reaper is started by the calling thread, which must outlive it (the kernel signals the
    reaper when the thread that started it ends). It reads the commands from a file and writes
    its results into files, so no helper thread has to talk to it meanwhile: this thread goes on
    deriving, and may fork (forked.can_fork wants no other thread)."""

    def __init__(self, commands: list[list[str]], what: str, tokens: Tokens | None = None) -> None:
        import json
        import subprocess
        import tempfile
        self.commands, self.what = commands, what
        self._reaper: subprocess.Popen | None = None
        self._files: list[Any] = []
        if not commands:
            return
        cmd = [sys.executable, "-I", "-S", str(_REAPER), str(os.getpid()), str(jobs()),
               str(COMPILE_TIMEOUT_S)]
        fds: tuple[int, ...] = ()
        if tokens is not None:
            fds = (tokens.read, tokens.write)
            cmd += [str(fd) for fd in fds]
        try:
            self._files = [tempfile.TemporaryFile("w+", encoding="utf-8", errors="replace")
                           for _ in range(3)]
            given, out, err = self._files
            json.dump(commands, given)
            given.flush()
            given.seek(0)
            self._reaper = subprocess.Popen(cmd, stdin=given, stdout=out, stderr=err,
                                            pass_fds=fds)
        except BaseException as exc:       # an interrupt too: no reaper or file left behind
            self.cancel()
            if isinstance(exc, OSError):
                raise BuildError(f"compiling {what}: {exc}") from None
            raise

    def _close(self) -> None:
        for f in self._files:
            f.close()
        self._files = []

    def wait(self) -> None:
        import json
        reaper = self._reaper
        if reaper is None:
            return
        try:
            reaper.wait()                  # Ctrl-C interrupts it: the batch is then killed
        except BaseException:
            self.cancel()
            raise
        self._reaper = None
        _, out, err = self._files
        out.seek(0)
        err.seek(0)
        text, problems = out.read(), err.read()
        self._close()
        try:
            results = json.loads(text)
        except ValueError:
            raise BuildError(f"compiling {self.what}: the compiler runner failed (exit "
                             f"{reaper.returncode}):\n{problems[-4000:]}") from None
        for command, result in zip(self.commands, results):
            if result["rc"] != 0 and (result["rc"] is not None or result["err"]):
                raise BuildError(f"compiling {self.what} failed ({' '.join(command)}):\n"
                                 f"{result['err'][-4000:]}")

    def cancel(self) -> None:
        """Kill the batch (the reaper kills every compiler's process group) and wait for it."""
        import subprocess
        reaper = self._reaper
        self._reaper = None
        if reaper is not None:
            if reaper.poll() is None:
                reaper.terminate()
            try:
                reaper.wait(timeout=10)
            except subprocess.TimeoutExpired:
                reaper.kill()
                reaper.wait()
        self._close()


def start_all(commands: list[list[str]], what: str, tokens: Tokens | None = None) -> Batch:
    """Start compiler commands in the background, jobs() at a time, largest first (run_all);
    with ``tokens``, at most as many at a time as the token pipe holds, counted over every
    batch that shares it."""
    return Batch(commands, what, tokens)
