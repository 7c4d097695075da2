"""One call in a forked child process, so that a second core derives while this one does.

A build derives the two halves of the dynamics (derive.PARTS) at once: the child inherits the
kinematics already derived (fork copies the process, nothing is pickled on the way in) and
sends back a small picklable result (serialized CasADi Functions, not SymPy expressions, whose
unpickling would cost more than the derivation saves).

The child never unwinds the parent's stack: it ends with os._exit whatever happens, so no
``finally`` of the caller (a lock's release, a temporary folder's removal) runs twice. It asks
the kernel (Linux prctl PR_SET_PDEATHSIG) to be killed when the parent dies, and the parent
kills it when the call is abandoned (an error or an interrupt on the parent's side).

Forking is used only where it is safe and pays: Linux, more than one usable core, and no
other thread in the process (a fork copies only the calling thread; a lock another thread held
would stay locked in the child). Elsewhere :func:`start` runs the call in this process.
"""

from __future__ import annotations

import os
import pickle
import signal
import sys
import threading
import traceback
from typing import Any, Callable

from .errors import BuildError, GeneratorError

_PR_SET_PDEATHSIG = 1


def can_fork(jobs: int) -> bool:
    """Whether :func:`start` forks: Linux, ``jobs`` > 1 usable cores, this thread alone, and
    $ROBOTGEN_FORK not "0" (set it to 0 to derive in one process)."""
    return (sys.platform.startswith("linux") and hasattr(os, "fork") and jobs > 1
            and threading.active_count() == 1 and os.environ.get("ROBOTGEN_FORK", "1") != "0")


class Call:
    """A call started by :func:`start`: :meth:`result` returns its value or raises its error;
    :meth:`cancel` abandons it."""

    def __init__(self, fn: Callable[..., Any], args: tuple, fork: bool) -> None:
        self._pid = 0
        self._fd = -1
        self._value: Any = None
        self._error: BaseException | None = None
        self.forked = fork
        if not fork:
            try:
                self._value = fn(*args)
            except GeneratorError as exc:
                self._error = exc
            return
        parent = os.getpid()
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:                                       # the child
            code = 1
            try:
                os.close(read)
                _die_with(parent)
                code = _serve(fn, args, write)
            finally:
                os._exit(code)
        os.close(write)
        self._pid, self._fd = pid, read

    def result(self) -> Any:
        if self._pid:
            data = self._collect()
            try:
                kind, payload = pickle.loads(data)
            except Exception:
                raise BuildError(f"the second derivation process ended without a result "
                                 f"({len(data)} bytes received)") from None
            if kind == "ok":
                self._value = payload
            elif kind == "raise":
                self._error = payload
            else:
                self._error = _rebuilt(*payload)
        if self._error is not None:
            raise self._error
        return self._value

    def cancel(self) -> None:
        if self._pid:
            try:
                os.kill(self._pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self._collect()

    def _collect(self) -> bytes:
        chunks = []
        try:
            while True:
                chunk = os.read(self._fd, 1 << 20)
                if not chunk:
                    break
                chunks.append(chunk)
        finally:
            os.close(self._fd)
            try:
                os.waitpid(self._pid, 0)
            except ChildProcessError:   # SIGCHLD ignored by the program: the kernel reaped it
                pass
            self._pid, self._fd = 0, -1
        return b"".join(chunks)


def start(fn: Callable[..., Any], *args: Any, fork: bool = True) -> Call:
    """Start ``fn(*args)`` in a forked child when ``fork`` (and :func:`can_fork` allowed it to
    the caller), else run it now. Its value must pickle; a GeneratorError it raises is raised
    again by Call.result() with its class and message, anything else as a BuildError."""
    return Call(fn, args, fork)


def _serve(fn: Callable[..., Any], args: tuple, fd: int) -> int:
    """In the child: run the call and write ("ok", value) or ("error", (class, message))."""
    try:
        payload: tuple = ("ok", fn(*args))
        data = pickle.dumps(payload)
    except BaseException as exc:   # even KeyboardInterrupt: the parent is told, then we exit
        message = str(exc) if isinstance(exc, GeneratorError) else (
            f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=-8)}")
        data = pickle.dumps(("error", (type(exc).__module__, type(exc).__qualname__, message)))
        if isinstance(exc, GeneratorError):
            try:                      # the error itself, where it survives pickling
                whole = pickle.dumps(("raise", exc))
                pickle.loads(whole)
                data = whole
            except Exception:
                pass
    view = memoryview(data)
    try:
        while view:
            view = view[os.write(fd, view):]
    except OSError:
        return 1                  # the parent is gone or stopped listening
    return 0


def _rebuilt(module: str, name: str, message: str) -> BaseException:
    """The parent's copy of the child's error: a GeneratorError subclass keeps its class."""
    from . import errors
    cls = getattr(errors, name, None) if module == errors.__name__ else None
    if isinstance(cls, type) and issubclass(cls, GeneratorError):
        try:
            return cls(message)
        except Exception:
            pass
    return BuildError(f"the second derivation process failed: {message}")


def _die_with(parent: int) -> None:
    """Be killed when ``parent`` dies (Linux); exit now if it already has."""
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:
        os._exit(1)
