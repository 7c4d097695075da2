"""The loaded model: compiled functions of one robot, called through ctypes.

Each call copies its inputs into buffers allocated once, calls the C entry point with pointers
prepared once, and returns fresh arrays; no CasADi is involved at call time. The model is not
thread-safe (one set of buffers per model); load one model per thread if needed.
"""

from __future__ import annotations

import ctypes
import importlib.util
import json
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from .errors import BuildError


class CompiledFunction:
    """One emitted function: ``f(*inputs) -> output`` or a tuple of outputs."""

    def __init__(self, lib: ctypes.CDLL, robot: str, name: str, spec: dict[str, Any]) -> None:
        self.name = name
        self.doc = spec["doc"]
        self.inputs = [(nm, int(sz)) for nm, sz in spec["inputs"]]
        self.outputs = [(nm, tuple(int(s) for s in shape)) for nm, shape in spec["outputs"]]
        self._eval = getattr(lib, f"{robot}_{name}_eval")
        self._eval.restype = ctypes.c_int
        self._batch = getattr(lib, f"{robot}_{name}_batch")
        self._batch.restype = ctypes.c_int
        self._in = [np.zeros(sz) for _, sz in self.inputs]
        self._out = [np.zeros(shape, order="F") for _, shape in self.outputs]
        self._vector = [shape[1] == 1 for _, shape in self.outputs]
        self._args = tuple(ctypes.c_void_p(a.ctypes.data) for a in self._in + self._out)
        self._shapes = [(sz,) for _, sz in self.inputs]

    def __call__(self, *args: Any) -> Any:
        if len(args) != len(self._in):
            raise TypeError(f"{self.name}() takes {len(self._in)} arguments "
                            f"({', '.join(nm for nm, _ in self.inputs)}), got {len(args)}")
        for buf, arg, shape, (nm, _) in zip(self._in, args, self._shapes, self.inputs):
            a = np.asarray(arg, dtype=float)
            if a.shape != shape:
                raise ValueError(f"{self.name}: {nm} must have shape {shape}, got {a.shape}")
            buf[...] = a
        self._eval(*self._args)
        outs = [o[:, 0].copy() if vec else o.copy() for o, vec in zip(self._out, self._vector)]
        return outs[0] if len(outs) == 1 else tuple(outs)

    def batch(self, *args: Any) -> Any:
        """Evaluate N states at once: inputs of shape (N, size); outputs (N, rows[, cols])."""
        arrays = [np.ascontiguousarray(a, dtype=float) for a in args]
        if len(arrays) != len(self._in):
            raise TypeError(f"{self.name}.batch() takes {len(self._in)} arrays")
        count = arrays[0].shape[0] if arrays[0].ndim == 2 else -1
        for a, (nm, sz) in zip(arrays, self.inputs):
            if a.ndim != 2 or a.shape != (count, sz):
                raise ValueError(f"{self.name}.batch: {nm} must have shape (N, {sz}) with the same N, "
                                 f"got {a.shape}")
        outs = [np.empty((count, shape[1], shape[0])) for _, shape in self.outputs]
        ptrs = [ctypes.c_void_p(a.ctypes.data) for a in arrays + outs]
        self._batch(ctypes.c_longlong(count), *ptrs)
        # Each state's matrix is column-major: swap the last two axes to index [k, row, col].
        res = [o[:, 0, :] if vec else o.transpose(0, 2, 1) for o, vec in zip(outs, self._vector)]
        return res[0] if len(res) == 1 else tuple(res)


class Model:
    """Compiled dynamics of one robot (see DESIGN.md for conventions).

    robot.M(q), C(q, qd), G(q), J(q), Jdot(q, qd), fk(q), bias(q, qd),
    inverse_dynamics(q, qd, qdd), forward_dynamics(q, qd, tau), all(q, qd): numpy in and out.
    robot.numpy: the generated pure-NumPy module (same functions, vectorised over a trailing axis).
    """

    def __init__(self, folder: Path) -> None:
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
        lib_path = self.folder / f"lib{self.name}.so"
        try:
            self._lib = ctypes.CDLL(str(lib_path))
        except OSError as exc:
            raise BuildError(f"cannot load {lib_path}: {exc}; regenerate with "
                             f"`python cli.py generate {self.name}`") from None
        self.functions: dict[str, CompiledFunction] = {
            name: CompiledFunction(self._lib, self.name, name, spec)
            for name, spec in m["functions"].items()}
        f = self.functions
        self.fk, self.J, self.Jdot = f["fk"], f["J"], f["Jdot"]
        self.M, self.C, self.G = f["M"], f["C"], f["G"]
        self.bias = f["bias"]
        self.inverse_dynamics = f["inverse_dynamics"]
        self.forward_dynamics = f["forward_dynamics"]
        self.all = f["all"]
        self._numpy: ModuleType | None = None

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
        return f"<Model {self.name}: {self.n} joints, {self.base_link} -> {self.tip_link}, {self.folder}>"


def _limits(values: list[float | None], default: float) -> np.ndarray:
    return np.array([default if v is None else v for v in values], dtype=float)
