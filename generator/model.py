"""The loaded model: compiled functions of one robot, callable from Python in about a microsecond.

Two call paths exist, with the same behaviour:

* the CPython extension built with the model (``_<robot>_<tag>.so``, see templates/pyext.c.j2):
  each function is a C callable object that reads float64 contiguous arrays in place, calls the
  generated C and returns new arrays. Thread-safe (work arrays on the stack); ``batch`` releases
  the GIL. This is the default whenever the build has it.
* ctypes over lib<robot>.so (the fallback for builds made without the Python headers): inputs are
  copied into buffers allocated once per function, so a model on this path is not thread-safe.

Either way: vectors come back with shape (rows,), matrices (rows, cols) in C order, every call
returns new arrays, and an input of the wrong shape raises ValueError naming it.
"""

from __future__ import annotations

import ctypes
import importlib.machinery
import importlib.util
import json
import warnings
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from .errors import BuildError
from .machine import cpu_fingerprint, is_native_build

CALL_PATHS = ("auto", "extension", "ctypes")


class CtypesFunction:
    """One emitted function through ctypes: ``f(*inputs) -> output`` or a tuple of outputs."""

    def __init__(self, lib: ctypes.CDLL, robot: str, name: str, spec: dict[str, Any]) -> None:
        self.name = name
        self.doc = spec["doc"]
        self.__doc__ = self.doc
        self._lib = lib  # keeps the library loaded as long as the function lives
        self.inputs = [(nm, int(sz)) for nm, sz in spec["inputs"]]
        self.outputs = [(nm, tuple(int(s) for s in shape)) for nm, shape in spec["outputs"]]
        self._eval = getattr(lib, f"{robot}_{name}_eval")
        self._eval.restype = ctypes.c_int
        self._batch = getattr(lib, f"{robot}_{name}_batch")
        self._batch.restype = ctypes.c_int
        self._in = [np.zeros(sz) for _, sz in self.inputs]
        self._out = [np.zeros(shape, order="F") for _, shape in self.outputs]
        self._vector = list(spec["vector"])
        self._args = tuple(ctypes.c_void_p(a.ctypes.data) for a in self._in + self._out)
        self._shapes = [(sz,) for _, sz in self.inputs]

    def _arguments(self, args: tuple[Any, ...], kwargs: dict[str, Any], what: str) -> list[Any]:
        names = [nm for nm, _ in self.inputs]
        given = list(args) + [None] * (len(names) - len(args))
        unknown = set(kwargs) - set(names)
        if unknown:
            raise TypeError(f"{self.name}{what}() got an unexpected keyword argument "
                            f"{sorted(unknown)[0]!r}")
        for i, nm in enumerate(names):
            if nm in kwargs:
                if i < len(args):
                    raise TypeError(f"{self.name}{what}() got multiple values for argument '{nm}'")
                given[i] = kwargs[nm]
        if len(args) > len(names) or any(g is None for g in given):
            s = "" if len(names) == 1 else "s"
            raise TypeError(f"{self.name}{what}() takes {len(names)} argument{s} "
                            f"({', '.join(names)}), got {len(args) + len(kwargs)}")
        return given

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        given = self._arguments(args, kwargs, "")
        for buf, arg, shape, (nm, _) in zip(self._in, given, self._shapes, self.inputs):
            a = np.asarray(arg, dtype=float)
            if a.shape != shape:
                raise ValueError(f"{self.name}: {nm} must have shape {shape}, got {a.shape}")
            buf[...] = a
        status = self._eval(*self._args)
        if status != 0:
            raise RuntimeError(f"{self.name}: the generated function returned status {status}")
        outs = [o[:, 0].copy() if vec else o.copy() for o, vec in zip(self._out, self._vector)]
        return outs[0] if len(outs) == 1 else tuple(outs)

    def batch(self, *args: Any, **kwargs: Any) -> Any:
        """Evaluate N states at once: inputs of shape (N, size); outputs (N, rows[, cols])."""
        arrays = [np.ascontiguousarray(a, dtype=float)
                  for a in self._arguments(args, kwargs, ".batch")]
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
        res = [o[:, 0, :] if vec else np.ascontiguousarray(o.transpose(0, 2, 1))
               for o, vec in zip(outs, self._vector)]
        return res[0] if len(res) == 1 else tuple(res)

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
    """Compiled dynamics of one robot (see DESIGN.md for conventions).

    robot.M(q), C(q, qd), G(q), J(q), Jdot(q, qd), fk(q), bias(q, qd),
    inverse_dynamics(q, qd, qdd), forward_dynamics(q, qd, tau), all(q, qd): numpy in and out.
    robot.numpy: the generated pure-NumPy module (same functions, vectorised over a trailing axis).
    """

    def __init__(self, folder: Path, call_path: str = "auto") -> None:
        """Load the build in ``folder``.

        call_path: "auto" (the extension when the build has one, else ctypes), "extension" or
        "ctypes" (mainly for tests that compare the two).
        """
        if call_path not in CALL_PATHS:
            raise ValueError(f"call_path must be one of {CALL_PATHS}, got {call_path!r}")
        self.folder = Path(folder)
        self.manifest: dict[str, Any] = json.loads((self.folder / "manifest.json").read_text())
        m = self.manifest
        self.name: str = m["robot"]
        self.n: int = int(m["n"])
        self.joint_names: list[str] = list(m["joint_names"])
        self.base_link: str = m["base_link"]
        self.tip_link: str = m["tip_link"]
        self.gravity = np.array(m["gravity"], dtype=float)
        lim = m["limits"]
        self.lower = _limits(lim["lower"], -np.inf)
        self.upper = _limits(lim["upper"], np.inf)
        self.velocity_limit = _limits(lim["velocity"], np.inf)
        self.effort_limit = _limits(lim["effort"], np.inf)
        self.armature = np.array(m["armature"], dtype=float)
        self.viscous = np.array(m["viscous"], dtype=float)
        self.coulomb = np.array(m["coulomb"], dtype=float)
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
        tools = self.manifest.get("tools", {})
        if is_native_build(tools.get("cflags", "")) and tools.get("cpu") != cpu_fingerprint():
            raise BuildError(f"the build in {self.folder} was compiled with {tools['cflags']} on "
                             f"another processor and may not run here; regenerate it with "
                             f"`python cli.py generate {self.name}` (or generator.load)")
        info = self.manifest.get("python_extension")
        if call_path != "ctypes":
            if info is None:
                if call_path == "extension":
                    raise BuildError(f"the build in {self.folder} has no Python extension "
                                     f"(built without the Python headers)")
            else:
                try:
                    module = load_extension(self.folder, info)
                except ImportError as exc:
                    if call_path == "extension":
                        raise BuildError(f"cannot import the extension of {self.name}: {exc}; "
                                         f"regenerate with `python cli.py generate {self.name}`") from None
                    warnings.warn(f"{self.name}: the Python extension failed to import ({exc}); "
                                  f"falling back to ctypes (slower)", RuntimeWarning, stacklevel=3)
                else:
                    return "extension", {name: getattr(module, name)
                                         for name in self.manifest["functions"]}, module
        lib_path = self.folder / f"lib{self.name}.so"
        try:
            lib = ctypes.CDLL(str(lib_path))
        except OSError as exc:
            raise BuildError(f"cannot load {lib_path}: {exc}; regenerate with "
                             f"`python cli.py generate {self.name}`") from None
        return "ctypes", {name: CtypesFunction(lib, self.name, name, spec)
                          for name, spec in self.manifest["functions"].items()}, None

    @property
    def numpy(self) -> ModuleType:
        """The generated NumPy module (imported from the build folder on first use)."""
        if self._numpy is None:
            path = self.folder / f"{self.name}_numpy.py"
            spec = importlib.util.spec_from_file_location(f"robotgen_{self.name}_numpy", path)
            assert spec is not None and spec.loader is not None
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            self._numpy = module
        return self._numpy

    def casadi(self, name: str) -> Any:
        """The serialized CasADi Function ``name`` (e.g. "M"), for optimal control; needs casadi."""
        import casadi as ca
        if name not in self.functions:
            raise KeyError(f"no function {name!r}; available: {', '.join(self.functions)}")
        return ca.Function.load(str(self.folder / "casadi" / f"{name}.casadi"))

    def latex(self, quantity: str, symbolic: bool = False) -> str:
        """LaTeX of one derived quantity ("M", "C", "G", "J", "Jdot", "fk", ...) for notebooks.

        symbolic: parameters as symbols (m_1, a_1, I_1zz, ...) instead of numbers.
        """
        from .latex import quantity_latex
        from .robots import read
        chain = read(self.manifest["source"], self.manifest["base_link"] if self.manifest.get("kind") == "urdf" else None,
                     self.manifest["tip_link"] if self.manifest.get("kind") == "urdf" else None)
        return quantity_latex(chain, quantity, symbolic=symbolic)

    def operations(self) -> dict[str, int]:
        """Arithmetic operations of each emitted function."""
        return {k: int(v["operations"]) for k, v in self.manifest["functions"].items()}

    def __repr__(self) -> str:
        return (f"<Model {self.name}: {self.n} joints, {self.base_link} -> {self.tip_link}, "
                f"{self.call_path} call path, {self.folder}>")


def _limits(values: list[float | None], default: float) -> np.ndarray:
    return np.array([default if v is None else v for v in values], dtype=float)
