"""A build's second process (generator/forked.py): the same build as one process, errors that
cross the fork with their class and message, nothing half-written when it fails, and a child
that never outlives its parent nor runs the parent's clean-up."""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

import pytest

import generator
from conftest import processes, start_generate, wait_for
from generator import derive, forked
from generator.build import generate
from generator.errors import BuildError, DescriptionError, UnknownRobotError

ROOT = Path(__file__).resolve().parent.parent
LINUX = sys.platform.startswith("linux")
needs_fork = pytest.mark.skipif(not (LINUX and forked.can_fork(2)),
                                reason="forks on Linux only, with this thread alone")


def _value(x: int) -> list[int]:
    return [x, os.getpid()]


def _raises(exc: BaseException) -> None:
    raise exc


@needs_fork
def test_the_call_runs_in_another_process_and_returns_its_value():
    value, pid = forked.start(_value, 7).result()
    assert value == 7 and pid != os.getpid()
    value, pid = forked.start(_value, 7, fork=False).result()
    assert value == 7 and pid == os.getpid()


@needs_fork
@pytest.mark.parametrize("fork", [True, False])
def test_errors_cross_with_their_class_and_message(fork: bool):
    with pytest.raises(UnknownRobotError, match="no robot called x"):
        forked.start(_raises, UnknownRobotError("no robot called x"), fork=fork).result()
    # a class whose constructor takes other arguments than its message keeps its class, its
    # message and its attributes (and so stays a ValueError for callers that catch that)
    with pytest.raises(ValueError, match=r"arm\.yaml: joints\[0\]: bad") as caught:
        forked.start(_raises, DescriptionError("arm.yaml", "joints[0]", "bad"),
                     fork=fork).result()
    assert type(caught.value) is DescriptionError
    assert (caught.value.source, caught.value.field, caught.value.problem) == (
        "arm.yaml", "joints[0]", "bad")


@needs_fork
def test_other_errors_of_the_child_become_a_build_error_that_names_them():
    with pytest.raises(BuildError, match="second derivation process failed: ZeroDivisionError"):
        forked.start(_raises, ZeroDivisionError("division by zero")).result()


def _append_pid(path: Path) -> None:
    with open(path, "a") as f:
        f.write(f"{os.getpid()}\n")


@needs_fork
def test_the_child_never_runs_the_callers_clean_up(tmp_path: Path):
    marker = tmp_path / "cleanups"
    for target in (_value, _raises):
        try:
            call = forked.start(target, ValueError("x") if target is _raises else 1)
            try:
                call.result()
            except BuildError:
                pass
        finally:
            _append_pid(marker)
    assert marker.read_text().split() == [str(os.getpid())] * 2


@needs_fork
def test_cancel_kills_the_child_at_once():
    call = forked.start(time.sleep, 60)
    t = time.monotonic()
    call.cancel()
    assert time.monotonic() - t < 5


def _build_files(folder: Path) -> dict[str, str]:
    return {p.name: p.read_text() for p in sorted(folder.iterdir())
            if p.suffix in (".c", ".h", ".py")}


@needs_fork
@pytest.mark.parametrize("robot", ["puma560", "panda"])
def test_a_forked_build_is_the_same_build_as_one_in_one_process(tmp_path: Path, monkeypatch, robot):
    """Both halves name their quantities alike however they run, so the files are the same.
    panda: the child's half has a function of toolchain.LARGE_FUNCTION_OPERATIONS operations
    or more (the forward dynamics), compiled with the large-function flags either way."""
    said: list[str] = []
    forked_build = generate(robot, out=tmp_path / "forked", force=True,
                                      progress=said.append)
    assert any("while a second process derives" in line for line in said)
    monkeypatch.setenv("ROBOTGEN_FORK", "0")
    said.clear()
    single = generate(robot, out=tmp_path / "single", force=True,
                                progress=said.append)
    assert any("derived first" in line for line in said)
    a, b = _build_files(forked_build.folder), _build_files(single.folder)
    assert a.keys() == b.keys() and len(a) > 20
    assert [name for name in a if a[name] != b[name]] == []
    # the compiled libraries too, byte for byte: no path of the temporary build folder in them
    libraries = sorted(p.name for p in forked_build.folder.glob("*.so"))
    assert len(libraries) == 2 and libraries == sorted(p.name for p in single.folder.glob("*.so"))
    assert [name for name in libraries if (forked_build.folder / name).read_bytes()
            != (single.folder / name).read_bytes()] == []
    assert ({k: v.operations for k, v in forked_build.manifest.functions.items()}
            == {k: v.operations for k, v in single.manifest.functions.items()})


@needs_fork
@pytest.mark.parametrize("fork", ["1", "0"])
def test_a_failure_in_the_joint_half_leaves_nothing_behind(tmp_path: Path, monkeypatch,
                                                           fork: str):
    real = derive.dynamics

    def failing(kin, standard_parameters=False, part=None):
        if part == "joint":
            raise BuildError("joint half broken on purpose")
        return real(kin, standard_parameters, part)

    monkeypatch.setattr(derive, "dynamics", failing)
    monkeypatch.setenv("ROBOTGEN_FORK", fork)
    out = tmp_path / "gen"
    with pytest.raises(BuildError, match="joint half broken on purpose"):
        generator.generate("planar2", out=out, force=True)
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".lock")) == []


def _children(pid: int) -> list[int]:
    return [child for child, parent, cmdline in processes()
            if parent == pid and "_reaper.py" not in cmdline]


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


@needs_fork
def test_killing_the_generator_kills_its_second_process(tmp_path: Path):
    out = tmp_path / "gen"
    proc = start_generate("sawyer", out, "derive kinematics")
    children = wait_for(lambda: _children(proc.pid) or proc.poll() is not None, 30, 0.01)
    assert isinstance(children, list) and children, "the second process never started"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert wait_for(lambda: not any(map(_alive, children)), 10, 0.05)
    assert not (out / "sawyer").exists()


@needs_fork
def test_a_program_that_ignores_sigchld_still_gets_the_result():
    # With SIGCHLD ignored the kernel reaps the child itself and waitpid finds no child.
    previous = signal.signal(signal.SIGCHLD, signal.SIG_IGN)
    try:
        value, pid = forked.start(_value, 3).result()
    finally:
        signal.signal(signal.SIGCHLD, previous)
    assert value == 3 and pid != os.getpid()


def _sleep_then(seconds: float, path: str) -> None:
    time.sleep(seconds)
    Path(path).write_text("the child finished")


@needs_fork
def test_an_interrupt_while_waiting_for_the_result_kills_the_child_at_once(tmp_path: Path):
    # A KeyboardInterrupt (or any error) in the parent while it reads the child's result must not
    # wait for the child to finish its work, nor leave it running.
    marker = tmp_path / "finished"
    call = forked.start(_sleep_then, 3.0, str(marker))
    pid = call._pid
    previous = signal.signal(signal.SIGALRM, lambda *a: (_ for _ in ()).throw(KeyboardInterrupt))
    signal.setitimer(signal.ITIMER_REAL, 0.3)
    t = time.perf_counter()
    try:
        with pytest.raises(KeyboardInterrupt):
            call.result()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert time.perf_counter() - t < 2.0
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)               # killed and reaped
    time.sleep(3.2)
    assert not marker.exists()
    call.cancel()                      # nothing left to cancel: no error, no stray close


def _kill_self() -> None:
    os.kill(os.getpid(), signal.SIGKILL)


@needs_fork
def test_a_child_killed_without_a_word_is_named_in_the_error():
    with pytest.raises(BuildError, match=r"0 bytes received; killed by SIGKILL \(out of memory"):
        forked.start(_kill_self).result()
