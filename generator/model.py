"""The loaded model: compiled functions of one robot, callable from Python in about a microsecond.

Two call paths exist, with the same behaviour:

* the CPython extension built with the model (``_<robot>_<tag>.so``, machinery in
  csrc/robotgen-pyext.c): each function is a C callable object that reads float64 contiguous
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
from dataclasses import dataclass
from functools import partial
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

    def batch(self, *args: Any, out: Any = None, **kwargs: Any) -> Any:
        """Evaluate N states at once: inputs of shape (N, size); outputs (N, rows[, cols]).

        out: preallocated outputs (an array, or a tuple of arrays for several outputs) that the
        results are written into and returned (as the extension's batch; here a copy).
        """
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
        results = [o[:, 0, :] if vec else np.ascontiguousarray(o.transpose(0, 2, 1))
                   for o, vec in zip(outs, self._vector)]
        if out is not None:
            targets = list(out) if len(results) > 1 else [out]
            if len(targets) != len(results) or any(
                    not isinstance(t, np.ndarray) or t.shape != r.shape or t.dtype != np.float64
                    for t, r in zip(targets, results)):
                raise ValueError(f"{self.name}.batch: out must match the outputs' shapes "
                                 f"{[r.shape for r in results]} (float64)")
            for t, r in zip(targets, results):
                t[...] = r
            results = targets
        return self._pack(results)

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


class FunctionSet:
    """The compiled functions of one build folder (the core build, or an on-demand group)."""

    def __init__(self, folder: Path, call_path: str = "auto") -> None:
        if call_path not in CALL_PATHS:
            raise ValueError(f"call_path must be one of {CALL_PATHS}, got {call_path!r}")
        self.folder = Path(folder)
        self.manifest: Manifest = manifest_mod.load(self.folder)
        self.call_path, self.functions, self.extension = self._load_functions(call_path)

    def _load_functions(self, call_path: str) -> tuple[str, dict[str, Any], ModuleType | None]:
        """(the call path used, {name: callable}, the extension module or None) for this build."""
        m = self.manifest
        used_flags = m.toolchain.get("cflags", "")
        if is_native_build(used_flags) and m.tools.get("cpu") != cpu_fingerprint():
            raise BuildError(f"the build in {self.folder} was compiled with {used_flags} on "
                             f"another processor and may not run here; regenerate it with "
                             f"{manifest_mod.regenerate_command(m)} (or generator.load)")
        info = m.python_extension
        if call_path != "ctypes":
            if info is None:
                if call_path == "extension":
                    raise BuildError(f"the build in {self.folder} has no Python extension "
                                     f"(built without the Python headers)")
            else:
                manifest_mod.verify_artifact(self.folder, m, info["file"])
                try:
                    module = load_extension(self.folder, info)
                except ImportError as exc:
                    raise BuildError(f"cannot import the extension of {m.robot}: {exc}; "
                                     f"regenerate with {manifest_mod.regenerate_command(m)}") from None
                return "extension", {name: getattr(module, name) for name in m.functions}, module
        lib_name = f"lib{m.robot}.so"
        manifest_mod.verify_artifact(self.folder, m, lib_name)
        lib_path = self.folder / lib_name
        try:
            lib = ctypes.CDLL(str(lib_path))
        except OSError as exc:
            raise BuildError(f"cannot load {lib_path}: {exc}; regenerate with "
                             f"{manifest_mod.regenerate_command(m)}") from None
        return "ctypes", {name: CtypesFunction(lib, m.robot, name, entry, lib_path)
                          for name, entry in m.functions.items()}, None

    def numpy_module(self) -> ModuleType:
        """The generated NumPy module of this folder (checked against its hash, then imported)."""
        name = f"{self.manifest.robot}_numpy.py"
        manifest_mod.verify_artifact(self.folder, self.manifest, name)
        spec = importlib.util.spec_from_file_location(f"robotgen_{self.manifest.robot}_numpy",
                                                      self.folder / name)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    def casadi(self, name: str) -> Any:
        """The serialized CasADi Function ``name`` of this folder; needs casadi."""
        if name not in self.functions:
            raise KeyError(f"no function {name!r}; available: {', '.join(self.functions)}")
        file = f"casadi/{name}.casadi"
        manifest_mod.verify_artifact(self.folder, self.manifest, file)
        import casadi as ca
        return ca.Function.load(str(self.folder / file))


@dataclass(frozen=True)
class BaseParameterTable:
    """The base (identifiable) parameters of a robot, as its parameters group recorded them.

    names (r,): the standard parameter each is kept as, ``R`` when others are regrouped into
    it; values (r,) = K @ robot.parameters; K (r, 10 n): the linear map from the standard
    parameters; expressions (r,): the regrouping, readable (e.g. "Izz_2 + 0.1225*m_3").
    """

    names: tuple[str, ...]
    values: np.ndarray
    K: np.ndarray
    expressions: tuple[str, ...]

    @property
    def count(self) -> int:
        return len(self.names)


class ParametricModel:
    """The dynamics of a robot with other inertial (and joint) parameters, compiled.

    M(q), C(q, qd), G(q), inverse_dynamics(q, qd, qdd), forward_dynamics(q, qd, tau), as the
    model's, evaluated with ``pi`` (13 n: the 10 n standard parameters, then armature,
    viscous, Coulomb per joint). Each is the compiled <name>_pi(pi, q, ...) with pi bound by
    functools.partial, so a call costs about what the fixed-parameter call costs.
    """

    def __init__(self, functions: dict[str, Any], pi: np.ndarray) -> None:
        self.pi = np.ascontiguousarray(pi, dtype=float)
        self.pi.setflags(write=False)
        bind = lambda name: partial(functions[f"{name}_pi"], self.pi)  # noqa: E731
        self.M, self.C, self.G = bind("M"), bind("C"), bind("G")
        self.inverse_dynamics = bind("inverse_dynamics")
        self.forward_dynamics = bind("forward_dynamics")


class Model:
    """Compiled dynamics of one robot (conventions: docs/conventions.md).

    robot.M(q), C(q, qd), G(q), J(q), Jdot(q, qd), fk(q), bias(q, qd),
    inverse_dynamics(q, qd, qdd), forward_dynamics(q, qd, tau), all(q, qd) (a named tuple
    M, C, G, J, Jdot, T): numpy in and out. robot.numpy: the generated pure-NumPy module.

    On first use, more groups of compiled functions are generated (then kept with the build):
    parameters (robot.regressor, regressor_friction, regressor_slotine_li, base_regressor,
    base_parameters, with_parameters, with_payload), derivatives
    (robot.inverse_dynamics_derivatives, forward_dynamics_derivatives, step, step_jacobians).
    and task (robot.resolved_acceleration, workspace_velocity: the task-space control laws in one
    call a tick; built when a task-space controller of controllers/ first needs it).
    """

    def __init__(self, folder: Path, call_path: str = "auto", verbose: bool = False) -> None:
        """Load the build in ``folder``.

        call_path: "auto" (the extension when the build has one, else ctypes), "extension" or
        "ctypes" (mainly for tests that compare the two). verbose: show the progress of a group
        built on first use.
        """
        core = FunctionSet(folder, call_path)
        self._core, self._groups, self._verbose = core, {}, verbose
        self.folder, self.manifest = core.folder, core.manifest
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
        self.call_path, self.functions, self.extension = core.call_path, core.functions, core.extension
        f = self.functions
        self.fk, self.J, self.Jdot = f["fk"], f["J"], f["Jdot"]
        self.M, self.C, self.G = f["M"], f["C"], f["G"]
        self.bias = f["bias"]
        self.inverse_dynamics = f["inverse_dynamics"]
        self.forward_dynamics = f["forward_dynamics"]
        self.all = f["all"]
        self._numpy: ModuleType | None = None

    # -- the on-demand groups ------------------------------------------------------------------

    def group(self, name: str) -> FunctionSet:
        """The compiled functions of group ``name`` ("parameters", "derivatives", "task"), generated on
        first use into <build>/<name>/ (a few seconds to a minute, once)."""
        if name not in self._groups:
            from .manifest import read as read_manifest
            folder = self.folder / name
            existing = read_manifest(folder)
            if existing is None or existing.key() != {**self.manifest.key(), "group": name}:
                from .build import generate_group
                generate_group(self.folder, name, self.manifest, verbose=self._verbose)
            self._groups[name] = FunctionSet(folder, self._core.call_path)
        return self._groups[name]

    def _function(self, group: str, name: str) -> Any:
        return self.group(group).functions[name]

    @property
    def regressor(self) -> Any:
        """regressor(q, qd, qdd) -> Y (n, 10 n) with inverse_dynamics minus the joint law = Y @ parameters."""
        return self._function("parameters", "regressor")

    @property
    def regressor_friction(self) -> Any:
        """regressor_friction(q, qd, qdd) -> Y (n, 13 n): inverse_dynamics = Y @ [parameters, joint_parameters]."""
        return self._function("parameters", "regressor_friction")

    @property
    def regressor_slotine_li(self) -> Any:
        """regressor_slotine_li(q, qd, v, a) -> Y (n, 10 n): M(q) a + C(q, qd) v + G(q) = Y @ parameters."""
        return self._function("parameters", "regressor_slotine_li")

    @property
    def base_regressor(self) -> Any:
        """base_regressor(q, qd, qdd) -> Y_b (n, b): Y_b @ base_parameters.values = Y @ parameters."""
        return self._function("parameters", "base_regressor")

    @property
    def parameters(self) -> np.ndarray:
        """The 10 standard inertial parameters of each moving link, base to tip (10 n,)."""
        return np.array(self.manifest.data["parameters"], dtype=float)

    @property
    def joint_parameters(self) -> np.ndarray:
        """Armature, viscous, Coulomb friction of each joint (3 n,)."""
        return np.array(self.manifest.data["joint_parameters"], dtype=float)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of [parameters, joint_parameters] (13 n): m_1, mx_1, ..., Izz_n, Ia_1, fv_1, fc_1, ..."""
        return tuple(self.manifest.data["parameter_names"])

    @property
    def base_parameters(self) -> BaseParameterTable:
        """The identifiable parameter combinations (generates the parameters group if needed)."""
        data = self.group("parameters").manifest.data
        return BaseParameterTable(tuple(data["base_names"]), np.array(data["base_values"]),
                                  np.array(data["base_K"]), tuple(data["base_expressions"]))

    def with_parameters(self, pi: Any) -> ParametricModel:
        """The dynamics with parameters ``pi``: 10 n (the joint parameters stay the description's)
        or 13 n values, in the order of ``parameter_names``."""
        pi = real_input(pi, "with_parameters: pi").ravel()
        if pi.shape == (10 * self.n,):
            pi = np.concatenate([pi, self.joint_parameters])
        if pi.shape != (13 * self.n,) or not np.all(np.isfinite(pi)):
            raise ValueError(f"with_parameters: pi must have {10 * self.n} or {13 * self.n} finite "
                             f"values, got shape {pi.shape}")
        return ParametricModel(self.group("parameters").functions, pi)

    def with_payload(self, mass: float, com: Any, inertia: Any = None) -> ParametricModel:
        """The dynamics with a rigid payload fixed to the tip frame.

        mass [kg]; com (3,): its centre of mass in the tip frame [m]; inertia: its 3x3 inertia
        about its centre of mass in tip-frame axes [kg m^2] (None: a point mass).
        """
        com = real_input(com, "with_payload: com").reshape(-1)
        I_c = np.zeros((3, 3)) if inertia is None else real_input(inertia, "with_payload: inertia")
        if com.shape != (3,) or I_c.shape != (3, 3) or not float(mass) >= 0.0:
            raise ValueError("with_payload: mass >= 0 [kg], com of shape (3,) [m] and inertia of "
                             "shape (3, 3) [kg m^2] (or None)")
        tool = np.array(self.manifest.data["tool"], dtype=float)
        R, p = tool[:3, :3], tool[:3, 3]
        c = p + R @ com                               # in the last link frame
        I_o = R @ I_c @ R.T + float(mass) * (c @ c * np.eye(3) - np.outer(c, c))
        extra = np.array([mass, *(float(mass) * c), I_o[0, 0], I_o[0, 1], I_o[1, 1], I_o[0, 2],
                          I_o[1, 2], I_o[2, 2]])
        pi = self.parameters.copy()
        pi[-10:] += extra
        return self.with_parameters(pi)

    @property
    def inverse_dynamics_derivatives(self) -> Any:
        """(q, qd, qdd) -> (dtau/dq, dtau/dqd), each (n, n); dtau/dqdd = M + diag(armature)."""
        return self._function("derivatives", "inverse_dynamics_derivatives")

    @property
    def forward_dynamics_derivatives(self) -> Any:
        """(q, qd, tau) -> (dqdd/dq, dqdd/dqd, dqdd/dtau = (M + diag(armature))^-1), each (n, n)."""
        return self._function("derivatives", "forward_dynamics_derivatives")

    def step(self, q: Any, qd: Any, tau: Any, dt: float, method: str = "rk4") -> Any:
        """The state (q_next, qd_next) after dt [s] with tau held constant; method "rk4" or
        "semi_implicit_euler"."""
        return self._step(method, "")(q, qd, tau, np.array([float(dt)]))

    def step_jacobians(self, q: Any, qd: Any, tau: Any, dt: float, method: str = "rk4") -> Any:
        """(A, B): A = d(q+, qd+)/d(q, qd) (2n, 2n), B = d(q+, qd+)/d tau (2n, n) of :meth:`step`."""
        return self._step(method, "_jacobians")(q, qd, tau, np.array([float(dt)]))

    def _step(self, method: str, suffix: str) -> Any:
        if method not in ("rk4", "semi_implicit_euler"):
            raise ValueError(f"method must be 'rk4' or 'semi_implicit_euler', got {method!r}")
        return self._function("derivatives", f"step_{method}{suffix}")

    @property
    def resolved_acceleration(self) -> Any:
        """(q, qd, pose (16,), twist (6,), accel (6,), ra_gains (81 + n,), lam2 (1,)) -> (tau, frob2, JJt):
        the resolved acceleration law of controllers.ResolvedAcceleration, compiled (layout of the
        gains and the damping: generator/task_space.py)."""
        return self._function("task", "resolved_acceleration")

    @property
    def workspace_velocity(self) -> Any:
        """(q, pose (16,), twist (6,), wv_gains (45 + n,), lam2 (1,)) -> (qd_cmd, frob2, JJt): the
        workspace velocity law of controllers.WorkspaceVelocity, compiled."""
        return self._function("task", "workspace_velocity")

    # -- other forms -----------------------------------------------------------------------------

    @property
    def numpy(self) -> ModuleType:
        """The generated NumPy module (checked and imported from the build folder on first use)."""
        if self._numpy is None:
            self._numpy = self._core.numpy_module()
        return self._numpy

    def casadi(self, name: str) -> Any:
        """The serialized CasADi Function ``name`` (e.g. "M", or a group's, e.g.
        "step_rk4_jacobians"), for optimal control; needs casadi."""
        from .functions import BY_NAME
        definition = BY_NAME.get(name)
        if definition is not None and definition.group != "core":
            return self.group(definition.group).casadi(name)
        return self._core.casadi(name)

    def operations(self) -> dict[str, int]:
        """Arithmetic operations of each emitted core function."""
        return {k: v.operations for k, v in self.manifest.functions.items()}

    def __repr__(self) -> str:
        return (f"<Model {self.name}: {self.n} joints, {self.base_link} -> {self.tip_link}, "
                f"{self.call_path} call path, {self.folder}>")


def _limits(values: list[float | None], default: float) -> np.ndarray:
    return np.array([default if v is None else v for v in values], dtype=float)
