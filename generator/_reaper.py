"""Run compiler commands so that they die with the generator (run as a script, not imported).

    python -I -S _reaper.py PARENT_PID JOBS TIMEOUT_S  < commands.json  > results.json

stdin: a JSON list of commands (argument lists), largest first. They run at most JOBS at a time,
each in a process group of its own, the next one starting as soon as any running one ends; after
the first failure no further command starts. stdout: a JSON list, one entry per command in the
order given, {"rc": exit code, or null when it never ran, "err": its standard error}; a command
that ran past TIMEOUT_S seconds is killed and gets rc null with the reason in "err".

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


def run(commands: list, jobs: int, timeout: float) -> list:
    """Run ``commands`` as described in the module docstring; the results list."""
    results: list = [{"rc": None, "err": ""} for _ in commands]
    running: dict = {}          # index -> (Popen, stderr file, start time)
    pending = list(range(len(commands)))
    failed = False

    def stop(signum, frame):  # type: ignore[no-untyped-def]
        for proc, _, _ in list(running.values()):
            _kill_group(proc)
        os._exit(128 + signum)

    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(sig, stop)
    while pending or running:
        while pending and len(running) < jobs and not failed:
            i = pending.pop(0)
            err = tempfile.TemporaryFile(mode="w+", encoding="utf-8", errors="replace")
            try:
                proc = subprocess.Popen(commands[i], stdin=subprocess.DEVNULL, stdout=err,
                                        stderr=err, start_new_session=True)
            except OSError as exc:
                results[i] = {"rc": 127, "err": f"{exc}\n"}
                err.close()
                failed = True
                continue
            running[i] = (proc, err, time.monotonic())
        if not running:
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
            failed = failed or results[i]["rc"] != 0
    return results


def main(argv: list) -> int:
    parent, jobs, timeout = int(argv[0]), max(1, int(argv[1])), float(argv[2])
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:          # the parent died before the request took effect
        return 1
    commands = json.loads(sys.stdin.read())
    json.dump(run(commands, jobs, timeout), sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
