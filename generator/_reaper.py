"""Run one compiler command so that it dies with the generator (run as a script, not imported).

    python -I _reaper.py PARENT_PID -- COMMAND...

The command runs in a process group of its own; this process asks the kernel (Linux prctl
PR_SET_PDEATHSIG) for SIGTERM when its parent dies, and on SIGTERM or SIGINT kills the whole
group (the compiler driver and its cc1/as children). So a generator killed with kill -9 leaves
no compiler running. Elsewhere (no prctl) it still forwards SIGTERM from a living parent.
"""

import ctypes
import os
import signal
import subprocess
import sys


def main(argv: list) -> int:
    parent = int(argv[0])
    command = argv[2:] if argv[1:2] == ["--"] else argv[1:]
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:          # the parent died before the request took effect
        return 1
    started = []

    def stop(signum, frame):  # type: ignore[no-untyped-def]
        for proc in started:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except OSError:
                pass
        os._exit(128 + signum)

    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(sig, stop)
    started.append(subprocess.Popen(command, start_new_session=True))
    return started[0].wait()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
