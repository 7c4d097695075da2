"""Run compiler commands so that they die with the generator (run as a script, not imported).

    python -I -S _reaper.py PARENT_PID JOBS TIMEOUT_S [TOKEN_READ_FD TOKEN_WRITE_FD]
                                                     < commands.json  > results.json

stdin: a JSON list of commands (argument lists), largest first. They run at most JOBS at a time,
each in a process group of its own, the next one starting as soon as any running one ends; after
the first failure no further command starts. stdout: a JSON list, one entry per command in the
order given, {"rc": exit code, or null when it never ran, "err": its standard error}; a command
that ran past TIMEOUT_S seconds is killed and gets rc null with the reason in "err".

With the two descriptors of a token pipe (toolchain.Tokens), shared by the reapers of several
batches that run at once, a command also starts only when this process has taken a byte from
the pipe, and the byte goes back when the command ends: together the batches run no more
commands at once than the pipe holds bytes (a jobserver, as make's).

One process for a whole batch: a Python start costs tens of milliseconds, more than a small
translation unit's compilation. This process asks the kernel (Linux prctl PR_SET_PDEATHSIG) for
SIGTERM when its parent dies, and on SIGTERM, SIGINT or SIGHUP kills every group it started (the
compiler drivers and their cc1/as children). So a generator killed with kill -9 leaves no
compiler running. Elsewhere (no prctl) it still obeys SIGTERM from a living parent.
"""

import ctypes
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

POLL_S = 0.002


def _kill_group(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except OSError:
        pass


def _take(tokens: tuple | None) -> bool:
    """Take a byte from the token pipe (True), or find none there now (False)."""
    if tokens is None:
        return True
    try:
        return len(os.read(tokens[0], 1)) == 1
    except BlockingIOError:
        return False


def _give(tokens: tuple | None, count: int = 1) -> None:
    if tokens is not None and count > 0:
        try:
            os.write(tokens[1], b"+" * count)
        except OSError:
            pass


def run(commands: list, jobs: int, timeout: float, tokens: tuple | None = None) -> list:
    """Run ``commands`` as described in the module docstring; the results list."""
    results: list = [{"rc": None, "err": ""} for _ in commands]
    running: dict = {}          # index -> (Popen, stderr file, start time)
    pending = list(range(len(commands)))
    failed = False
    if tokens is not None:
        os.set_blocking(tokens[0], False)

    def stop(signum, frame):  # type: ignore[no-untyped-def]
        for proc, _, _ in list(running.values()):
            _kill_group(proc)
        _give(tokens, len(running))
        os._exit(128 + signum)

    handled = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)
    for sig in handled:
        signal.signal(sig, stop)
    while pending or running:
        while pending and len(running) < jobs and not failed and _take(tokens):
            i = pending.pop(0)
            err = tempfile.TemporaryFile(mode="w+", encoding="utf-8", errors="replace")
            # no signal between the compiler's start and its entry in `running`, which stop()
            # kills: a compiler started there would outlive this process
            mask = signal.pthread_sigmask(signal.SIG_BLOCK, handled)
            try:
                proc = subprocess.Popen(commands[i], stdin=subprocess.DEVNULL, stdout=err,
                                        stderr=err, start_new_session=True)
                running[i] = (proc, err, time.monotonic())
            except OSError as exc:
                results[i] = {"rc": 127, "err": f"{exc}\n"}
                err.close()
                failed = True
                _give(tokens)
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        if not running:
            if pending and not failed:       # waiting for a token another batch holds
                time.sleep(POLL_S)
                continue
            break
        time.sleep(POLL_S)
        for i, (proc, err, started) in list(running.items()):
            rc = proc.poll()
            note = ""
            if rc is None and time.monotonic() - started > timeout:
                _kill_group(proc)
                proc.wait()
                note = f"timed out after {timeout:g} s\n"
            elif rc is None:
                continue
            err.seek(0)
            results[i] = {"rc": None if note else rc, "err": note + err.read()}
            err.close()
            del running[i]
            _give(tokens)
            failed = failed or results[i]["rc"] != 0
    return results


def main(argv: list) -> int:
    parent, jobs, timeout = int(argv[0]), max(1, int(argv[1])), float(argv[2])
    tokens = (int(argv[3]), int(argv[4])) if len(argv) >= 5 else None
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:          # the parent died before the request took effect
        return 1
    commands = json.loads(sys.stdin.read())
    json.dump(run(commands, jobs, timeout, tokens), sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
