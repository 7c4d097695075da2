"""The loaded model: compiled functions of one robot, callable from Python in about a microsecond.

Two call paths exist, with the same behaviour:

* the CPython extension built with the model (``_<robot>_<tag>.so``, machinery in
  csrc/robotgen_pyext.h): each function is a C callable object that reads float64 contiguous
  arrays in place, calls the generated C and returns new arrays. Thread-safe (work arrays on the
  stack); ``batch`` releases the GIL. This is the default whenever the build has it.
* ctypes over lib<robot>.so (the fallback for builds made without the Python headers): buffer
  sizes come from the library's own CasADi sparsity functions (never from the manifest alone),
  and every call allocates its own buffers, so it is thread-safe too (and slower).

Either way: vectors come back with shape (rows,), matrices (rows, cols) in C order, a function
with several outputs (``all``) returns a named tuple, every call returns new arrays, an input of
the wrong shape raises ValueError naming it, and complex, masked or non-numeric input raises
TypeError instead of being silently converted.

Every artifact is checked against the content hash in the manifest before it is used. This
module imports no SymPy, CasADi or Jinja.
"""

from __future__ import annotations

import ctypes
import importlib.machinery
import importlib.util
from collections import namedtuple
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from . import manifest as manifest_mod
from .errors import BuildError
from .machine import cpu_fingerprint, is_native_build
from .manifest import Manifest

CALL_PATHS = ("auto", "extension", "ctypes")
_CASADI_INT = ctypes.c_longlong      # casadi_int in CasADi-generated C (long long by default)


def real_input(value: Any, where: str) -> np.ndarray:
    """``value`` as a float array, refusing what float conversion would silently corrupt."""
    if isinstance(value, np.ma.MaskedArray):
        raise TypeError(f"{where}: masked arrays are not accepted (the mask would be ignored); "
                        "pass np.ma.filled(x) or the data you mean")
    a = np.asarray(value)
    if a.dtype.kind == "c":
        raise TypeError(f"{where}: complex input is not accepted (the imaginary part would be "
                        "dropped); pass real numbers")
    if a.dtype.kind in "US":        # as float("a"): ValueError
        raise ValueError(f"{where}: expected real numbers, got text")
    if a.dtype.kind not in "biuf":
        raise TypeError(f"{where}: expected real numbers (an array or sequence of floats), got "
                        f"{type(value).__name__}")
    return a.astype(float, copy=False)


class CtypesFunction:
    """One emitted function through ctypes: ``f(*inputs) -> output`` or a named tuple."""

    def __init__(self, lib: ctypes.CDLL, robot: str, name: str, entry: manifest_mod.FunctionEntry,
                 where: Path) -> None:
        self.name = name
        self.doc = entry.doc
        self.__doc__ = self.doc
        self._lib = lib  # keeps the library loaded as long as the function lives
        self.inputs = list(entry.inputs)
        self.outputs = list(entry.outputs)
        self._vector = list(entry.vector)
        self._check_layout(lib, f"{robot}_{name}", where)
        self._eval = getattr(lib, f"{robot}_{name}_eval")
        self._eval.restype = ctypes.c_int
        self._batch = getattr(lib, f"{robot}_{name}_batch")
        self._batch.restype = ctypes.c_int
        self._result = (namedtuple(f"{name}_result", [nm for nm, _ in self.outputs])
                        if len(self.outputs) > 1 else None)

    def _check_layout(self, lib: ctypes.CDLL, symbol: str, where: Path) -> None:
        """The manifest's sizes must be the library's own (an edited manifest cannot make a
        buffer smaller than what the C code writes)."""
        try:
            n_in, n_out = getattr(lib, f"{symbol}_n_in"), getattr(lib, f"{symbol}_n_out")
            sp_in, sp_out = getattr(lib, f"{symbol}_sparsity_in"), getattr(lib, f"{symbol}_sparsity_out")
        except AttributeError as exc:
            raise BuildError(f"{where}: the library lacks {exc}; regenerate the build") from None
        for f in (n_in, n_out):
            f.restype, f.argtypes = _CASADI_INT, []
        for f in (sp_in, sp_out):
            f.restype, f.argtypes = ctypes.POINTER(_CASADI_INT), [_CASADI_INT]

        def shape(fn: Any, i: int) -> tuple[int, int]:
            ptr = fn(i)
            if not ptr:
                raise BuildError(f"{where}: {symbol} has no argument {i}; regenerate the build")
            return int(ptr[0]), int(ptr[1])

        library = ([shape(sp_in, i) for i in range(int(n_in()))],
                   [shape(sp_out, i) for i in range(int(n_out()))])
        declared = ([(sz, 1) for _, sz in self.inputs], [sh for _, sh in self.outputs])
        if library != declared:
            raise BuildError(f"{where}: manifest sizes of {self.name} {declared} differ from the "
                             f"compiled library's {library}; regenerate the build")

    def _arguments(self, args: tuple[Any, ...], kwargs: dict[str, Any], what: str) -> list[Any]:
        names = [nm for nm, _ in self.inputs]
        missing = object()
        given: list[Any] = list(args) + [missing] * (len(names) - len(args))
        unknown = set(kwargs) - set(names)
        if unknown:
            raise TypeError(f"{self.name}{what}() got an unexpected keyword argument "
                            f"{sorted(unknown)[0]!r}")
        for i, nm in enumerate(names):
            if nm in kwargs:
                if i < len(args):
                    raise TypeError(f"{self.name}{what}() got multiple values for argument '{nm}'")
                given[i] = kwargs[nm]
        if len(args) > len(names) or any(g is missing for g in given):
            s = "" if len(names) == 1 else "s"
            raise TypeError(f"{self.name}{what}() takes {len(names)} argument{s} "
                            f"({', '.join(names)}), got {len(args) + len(kwargs)}")
        return given

    def _pack(self, outs: list[np.ndarray]) -> Any:
        return outs[0] if self._result is None else self._result(*outs)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        given = self._arguments(args, kwargs, "")
        ins = []
        for arg, (nm, sz) in zip(given, self.inputs):
            a = np.ascontiguousarray(real_input(arg, f"{self.name}: {nm}"))
            if a.shape != (sz,):
                raise ValueError(f"{self.name}: {nm} must have shape ({sz},), got {a.shape}")
            ins.append(a)
        outs = [np.empty(shape, order="F") for _, shape in self.outputs]
        status = self._eval(*[ctypes.c_void_p(a.ctypes.data) for a in ins + outs])
        if status != 0:
            raise RuntimeError(f"{self.name}: the generated function returned status {status}")
        return self._pack([o[:, 0].copy() if vec else np.ascontiguousarray(o)
                           for o, vec in zip(outs, self._vector)])

    def batch(self, *args: Any, **kwargs: Any) -> Any:
        """Evaluate N states at once: inputs of shape (N, size); outputs (N, rows[, cols])."""
        arrays = [np.ascontiguousarray(real_input(a, f"{self.name}.batch: {nm}"))
                  for a, (nm, _) in zip(self._arguments(args, kwargs, ".batch"), self.inputs)]
        count = arrays[0].shape[0] if arrays[0].ndim == 2 else -1
        for a, (nm, sz) in zip(arrays, self.inputs):
            if a.ndim != 2 or a.shape != (count, sz):
                raise ValueError(f"{self.name}.batch: {nm} must have shape (N, {sz}) with the same N, "
                                 f"got {a.shape}")
        outs = [np.empty((count, shape[1], shape[0])) for _, shape in self.outputs]
        ptrs = [ctypes.c_void_p(a.ctypes.data) for a in arrays + outs]
        status = self._batch(ctypes.c_longlong(count), *ptrs)
        if status != 0:
            raise RuntimeError(f"{self.name}.batch: the generated function returned status {status}")
        # Each state's matrix is column-major: swap the last two axes to index [k, row, col].
        return self._pack([o[:, 0, :] if vec else np.ascontiguousarray(o.transpose(0, 2, 1))
                           for o, vec in zip(outs, self._vector)])

    def __repr__(self) -> str:
        return f"<compiled function (ctypes) {self.name}: {self.doc}>"


def load_extension(folder: Path, info: dict[str, str]) -> ModuleType:
    """Import the CPython extension of a build folder (by path; it is not put in sys.modules)."""
    path = Path(folder) / info["file"]
    loader = importlib.machinery.ExtensionFileLoader(info["module"], str(path))
    spec = importlib.util.spec_from_file_location(info["module"], str(path), loader=loader)
    if spec is None:
        raise ImportError(f"cannot import {path}")
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    if getattr(module, "BUILD_TAG", None) != info["tag"]:
        raise ImportError(f"{path} is not the extension of this build (tag {info['tag']})")
    return module


class Model:
    """Compiled dynamics of one robot (conventions: docs/conventions.md).

    robot.M(q), C(q, qd), G(q), J(q), Jdot(q, qd), fk(q), bias(q, qd),
    inverse_dynamics(q, qd, qdd), forward_dynamics(q, qd, tau), all(q, qd) (a named tuple
    M, C, G, J, Jdot, T): numpy in and out. robot.numpy: the generated pure-NumPy module.
    """

    def __init__(self, folder: Path, call_path: str = "auto") -> None:
        """Load the build in ``folder``.

        call_path: "auto" (the extension when the build has one, else ctypes), "extension" or
        "ctypes" (mainly for tests that compare the two).
        """
        if call_path not in CALL_PATHS:
            raise ValueError(f"call_path must be one of {CALL_PATHS}, got {call_path!r}")
        self.folder = Path(folder)
        self.manifest: Manifest = manifest_mod.load(self.folder)
        m = self.manifest
        self.name: str = m.robot
        self.n: int = m.n
        self.joint_names: list[str] = list(m.joint_names)
        self.base_link: str = m.base_link
        self.tip_link: str = m.tip_link
        self.gravity = np.array(m.gravity, dtype=float)
        self.lower = _limits(m.limits["lower"], -np.inf)
        self.upper = _limits(m.limits["upper"], np.inf)
        self.velocity_limit = _limits(m.limits["velocity"], np.inf)
        self.effort_limit = _limits(m.limits["effort"], np.inf)
        self.armature = np.array(m.armature, dtype=float)
        self.viscous = np.array(m.viscous, dtype=float)
        self.coulomb = np.array(m.coulomb, dtype=float)
        # extension: the CPython extension module when it is used (its BATCH_THREADS, BUILD_TAG)
        self.call_path, self.functions, self.extension = self._load_functions(call_path)
        f = self.functions
        self.fk, self.J, self.Jdot = f["fk"], f["J"], f["Jdot"]
        self.M, self.C, self.G = f["M"], f["C"], f["G"]
        self.bias = f["bias"]
        self.inverse_dynamics = f["inverse_dynamics"]
        self.forward_dynamics = f["forward_dynamics"]
        self.all = f["all"]
        self._numpy: ModuleType | None = None

    def _load_functions(self, call_path: str) -> tuple[str, dict[str, Any], ModuleType | None]:
        """(the call path used, {name: callable}, the extension module or None) for this build."""
        tools = self.manifest.tools
        used_flags = self.manifest.toolchain.get("cflags", "")
        if is_native_build(used_flags) and tools.get("cpu") != cpu_fingerprint():
            raise BuildError(f"the build in {self.folder} was compiled with {used_flags} on "
                             f"another processor and may not run here; regenerate it with "
                             f"{manifest_mod.regenerate_command(self.manifest)} (or generator.load)")
        info = self.manifest.python_extension
        if call_path != "ctypes":
            if info is None:
                if call_path == "extension":
                    raise BuildError(f"the build in {self.folder} has no Python extension "
                                     f"(built without the Python headers)")
            else:
                manifest_mod.verify_artifact(self.folder, self.manifest, info["file"])
                try:
                    module = load_extension(self.folder, info)
                except ImportError as exc:
                    raise BuildError(f"cannot import the extension of {self.name}: {exc}; "
                                     f"regenerate with "
                                     f"{manifest_mod.regenerate_command(self.manifest)}") from None
                return "extension", {name: getattr(module, name)
                                     for name in self.manifest.functions}, module
        lib_name = f"lib{self.name}.so"
        manifest_mod.verify_artifact(self.folder, self.manifest, lib_name)
        lib_path = self.folder / lib_name
        try:
            lib = ctypes.CDLL(str(lib_path))
        except OSError as exc:
            raise BuildError(f"cannot load {lib_path}: {exc}; regenerate with "
                             f"{manifest_mod.regenerate_command(self.manifest)}") from None
        return "ctypes", {name: CtypesFunction(lib, self.name, name, entry, lib_path)
                          for name, entry in self.manifest.functions.items()}, None

    @property
    def numpy(self) -> ModuleType:
        """The generated NumPy module (checked and imported from the build folder on first use)."""
        if self._numpy is None:
            name = f"{self.name}_numpy.py"
            manifest_mod.verify_artifact(self.folder, self.manifest, name)
            spec = importlib.util.spec_from_file_location(f"robotgen_{self.name}_numpy",
                                                          self.folder / name)
            assert spec is not None and spec.loader is not None
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            self._numpy = module
        return self._numpy

    def casadi(self, name: str) -> Any:
        """The serialized CasADi Function ``name`` (e.g. "M"), for optimal control; needs casadi."""
        if name not in self.functions:
            raise KeyError(f"no function {name!r}; available: {', '.join(self.functions)}")
        file = f"casadi/{name}.casadi"
        manifest_mod.verify_artifact(self.folder, self.manifest, file)
        import casadi as ca
        return ca.Function.load(str(self.folder / file))

    def operations(self) -> dict[str, int]:
        """Arithmetic operations of each emitted function."""
        return {k: v.operations for k, v in self.manifest.functions.items()}

    def __repr__(self) -> str:
        return (f"<Model {self.name}: {self.n} joints, {self.base_link} -> {self.tip_link}, "
                f"{self.call_path} call path, {self.folder}>")


def _limits(values: list[float | None], default: float) -> np.ndarray:
    return np.array([default if v is None else v for v in values], dtype=float)
