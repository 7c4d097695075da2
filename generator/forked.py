"""One call in a forked child process, so that a second core derives while this one does.

A build derives the two halves of the dynamics (derive.PARTS) at once: the child inherits the
kinematics already derived (fork copies the process, nothing is pickled on the way in) and
sends back a small picklable result (serialized CasADi Functions, not SymPy expressions, whose
unpickling would cost more than the derivation saves).

The child never unwinds the parent's stack: it ends with os._exit whatever happens, so no
``finally`` of the caller (a lock's release, a temporary folder's removal) runs twice. It asks
the kernel (Linux prctl PR_SET_PDEATHSIG) to be killed when the parent dies, and the parent
kills it when the call is abandoned (an error or an interrupt on the parent's side, even while
it waits for the result). Signals are blocked from the fork until each side is in a state to
handle them.

Forking is used only where it is safe and pays: Linux, more than one usable core, and no other
Python thread in the process (a fork copies only the calling thread; a lock another thread held
would stay locked in the child). Native threads are not counted: OpenBLAS's, which NumPy
starts, is re-created across a fork (pthread_atfork), and the child calls no BLAS. Elsewhere
:func:`start` runs the call in this process.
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
_BLOCKED = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT}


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
        self._pidfd = -1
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
        # No signal between the fork and the child's try (which must never unwind the caller's
        # stack) nor between the fork and the parent's bookkeeping (which cancel() relies on).
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, _BLOCKED)
        try:
            pid = os.fork()
        except BaseException:
            os.close(read)
            os.close(write)
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
            raise
        if pid == 0:                                       # the child
            code = 1
            try:
                os.close(read)
                _die_with(parent)
                signal.pthread_sigmask(signal.SIG_SETMASK, mask)
                code = _serve(fn, args, write)
            finally:
                os._exit(code)
        self._pid, self._fd = pid, read
        self._pidfd = _pidfd(pid)
        os.close(write)
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)

    def result(self) -> Any:
        if self._pid:
            data, status = self._collect(kill=False)
            try:
                kind, payload = pickle.loads(data)
            except Exception:
                raise BuildError(f"the second derivation process ended without a result "
                                 f"({len(data)} bytes received; {_ending(status)})") from None
            if kind == "ok":
                self._value = payload
            elif kind == "raise":
                self._error = _restored(*payload)
            else:
                self._error = _rebuilt(*payload)
        if self._error is not None:
            raise self._error
        return self._value

    def cancel(self) -> None:
        if self._pid:
            self._collect(kill=True)

    def _collect(self, kill: bool) -> tuple[bytes, int | None]:
        """The child's output and its wait status (None when the kernel reaped it). With
        ``kill``, or when this is interrupted (an error or KeyboardInterrupt while reading),
        the child is killed first: no child outlives an abandoned call."""
        fd, pid, pidfd = self._fd, self._pid, self._pidfd
        self._pid, self._fd, self._pidfd = 0, -1, -1
        chunks, done, status = [], False, None
        try:
            if kill:
                _kill(pid, pidfd)
            while True:
                chunk = os.read(fd, 1 << 20)
                if not chunk:
                    break
                chunks.append(chunk)
            done = True
        finally:
            os.close(fd)
            if not done:
                _kill(pid, pidfd)
            try:
                status = os.waitpid(pid, 0)[1]
            except ChildProcessError:   # SIGCHLD ignored by the program: the kernel reaped it
                pass
            if pidfd >= 0:
                os.close(pidfd)
        return b"".join(chunks), status


def start(fn: Callable[..., Any], *args: Any, fork: bool = True) -> Call:
    """Start ``fn(*args)`` in a forked child when ``fork`` (and :func:`can_fork` allowed it to
    the caller), else run it now. Its value must pickle. A GeneratorError it raises is raised
    again by Call.result() with its class, message and attributes; in the child, anything else
    becomes a BuildError that names it, while without a fork it propagates from start()
    itself, as from any call."""
    return Call(fn, args, fork)


def _serve(fn: Callable[..., Any], args: tuple, fd: int) -> int:
    """In the child: run the call and write ("ok", value), ("raise", the error's class and
    state) or ("error", (module, class name, message))."""
    try:
        payload: tuple = ("ok", fn(*args))
        data = pickle.dumps(payload)
    except BaseException as exc:   # even KeyboardInterrupt: the parent is told, then we exit
        message = str(exc) if isinstance(exc, GeneratorError) else (
            f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=-8)}")
        data = pickle.dumps(("error", (type(exc).__module__, type(exc).__qualname__, message)))
        if isinstance(exc, GeneratorError):
            try:                      # the error's class and state, where they pickle
                state = (type(exc), exc.args, dict(vars(exc)))
                whole = pickle.dumps(("raise", state))
                _restored(*pickle.loads(whole)[1])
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


def _restored(cls: type, args: tuple, state: dict) -> BaseException:
    """A GeneratorError rebuilt from its class, args and attributes without calling its
    __init__ (DescriptionError's takes (source, field, problem), not its message)."""
    if not (isinstance(cls, type) and issubclass(cls, GeneratorError)):
        raise TypeError(f"not a GeneratorError: {cls!r}")
    exc = cls.__new__(cls)
    Exception.__init__(exc, *args)
    exc.__dict__.update(state)
    return exc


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


def _pidfd(pid: int) -> int:
    """A pidfd of the child (Linux 5.3+), so that a kill never reaches another process that
    reused the pid after the kernel reaped it; -1 where there is none."""
    try:
        return os.pidfd_open(pid)
    except (AttributeError, OSError):
        return -1


def _kill(pid: int, pidfd: int) -> None:
    try:
        if pidfd >= 0:
            signal.pidfd_send_signal(pidfd, signal.SIGKILL)
        else:
            os.kill(pid, signal.SIGKILL)
    except (ProcessLookupError, OSError):
        pass


def _ending(status: int | None) -> str:
    """How the child ended, for the error message."""
    if status is None:
        return "its exit status is unknown"
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        name = signal.Signals(sig).name if sig in signal.Signals._value2member_map_ else str(sig)
        hint = " (out of memory? the kernel's OOM killer sends SIGKILL)" if sig == signal.SIGKILL else ""
        return f"killed by {name}{hint}"
    return f"exit status {os.waitstatus_to_exitcode(status)}"
