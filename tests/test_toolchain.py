"""The batch command runner (toolchain.run_all through _reaper.py): order, failures, timeouts."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from generator import toolchain  # noqa: E402
from generator.errors import BuildError  # noqa: E402

PY = sys.executable


def _touch(path: Path, delay: float = 0.0) -> list[str]:
    return [PY, "-c", f"import time, pathlib; time.sleep({delay}); pathlib.Path({str(path)!r}).write_text('x')"]


def test_every_command_runs(tmp_path: Path, monkeypatch):
    monkeypatch.setenv("ROBOTGEN_JOBS", "2")
    files = [tmp_path / f"f{i}" for i in range(5)]
    toolchain.run_all([_touch(f, 0.01 * i) for i, f in enumerate(files)], "test")
    assert all(f.read_text() == "x" for f in files)


def test_the_next_command_starts_when_any_running_one_ends(tmp_path: Path, monkeypatch):
    """Two slots: the first command waits for a file the last of four later commands writes.
    They can only all run in the second slot while the first keeps its slot, which a
    first-in-first-out wait (start the next only when the oldest ends) never allows."""
    monkeypatch.setenv("ROBOTGEN_JOBS", "2")
    last = tmp_path / "s3"
    waiter = [PY, "-c", (f"import pathlib, sys, time; p = pathlib.Path({str(last)!r})\n"
                         "for _ in range(1500):\n"
                         "    if p.exists(): sys.exit(0)\n"
                         "    time.sleep(0.02)\n"
                         "sys.exit('the later commands never ran beside me')")]
    shorts = [tmp_path / f"s{i}" for i in range(4)]
    toolchain.run_all([waiter] + [_touch(s) for s in shorts], "test")
    assert all(s.exists() for s in shorts)


def test_a_failure_names_the_command_and_its_output_and_stops_the_batch(tmp_path: Path, monkeypatch):
    monkeypatch.setenv("ROBOTGEN_JOBS", "1")
    after = tmp_path / "after"
    bad = [PY, "-c", "import sys; sys.stderr.write('error: no such thing\\n'); sys.exit(3)"]
    with pytest.raises(BuildError, match=r"compiling test failed \(.*no such thing") as info:
        toolchain.run_all([bad, _touch(after)], "test")
    assert "sys.exit(3)" in str(info.value)
    assert not after.exists(), "a command after the failure started (one job at a time)"


def test_a_missing_program_is_a_build_error(tmp_path: Path):
    with pytest.raises(BuildError, match="no-such-compiler"):
        toolchain.run_all([[str(tmp_path / "no-such-compiler"), "-c", "x.c"]], "test")


def test_a_command_past_the_timeout_is_killed(tmp_path: Path, monkeypatch):
    monkeypatch.setattr(toolchain, "COMPILE_TIMEOUT_S", 0.5)
    t = time.monotonic()
    with pytest.raises(BuildError, match="timed out after 0.5 s"):
        toolchain.run_all([[PY, "-c", "import time; time.sleep(30)"]], "test")
    assert time.monotonic() - t < 20


def _interval(log: Path, name: str, seconds: float) -> list[str]:
    """A command that appends its start and end times to ``log``."""
    return [PY, "-c", (f"import time; f = open({str(log)!r}, 'a'); t = time.monotonic()\n"
                       f"time.sleep({seconds})\n"
                       f"f.write('{name} %r %r\\n' % (t, time.monotonic())); f.close()")]


@pytest.mark.parametrize("count", [1, 2])
def test_batches_sharing_a_token_pipe_run_no_more_commands_at_once_than_it_holds(
        tmp_path: Path, monkeypatch, count: int):
    # Three batches at once, each allowed two jobs: the shared pipe holds the total to `count`.
    monkeypatch.setenv("ROBOTGEN_JOBS", "2")
    log = tmp_path / "log"
    tokens = toolchain.Tokens(count)
    try:
        batches = [toolchain.start_all([_interval(log, f"b{b}c{c}", 0.25) for c in range(2)],
                                       "test", tokens) for b in range(3)]
        for batch in batches:
            batch.wait()
    finally:
        tokens.close()
    spans = [tuple(map(float, line.split()[1:])) for line in log.read_text().splitlines()]
    assert len(spans) == 6
    events = sorted([(start, 1) for start, _ in spans] + [(end, -1) for _, end in spans])
    running = peak = 0
    for _, step in events:
        running += step
        peak = max(peak, running)
    assert peak == count


def test_a_batch_runs_without_a_helper_thread(tmp_path: Path, monkeypatch):
    """A build forks its second process while a batch compiles (forked.can_fork wants the
    calling thread alone), so a batch must start no thread of its own."""
    import threading
    monkeypatch.setenv("ROBOTGEN_JOBS", "2")
    before = threading.active_count()
    files = [tmp_path / f"f{i}" for i in range(3)]
    batch = toolchain.start_all([_touch(f, 0.2) for f in files], "test")
    assert threading.active_count() == before
    batch.wait()
    assert all(f.read_text() == "x" for f in files)


def test_a_batch_with_much_output_neither_blocks_nor_loses_it(tmp_path: Path):
    """Megabytes of compiler messages: the reaper's results go through files, not pipes that
    would fill while nobody reads them."""
    noisy = [PY, "-c", "import sys; sys.stderr.write('warning: x\\n' * 200000 + 'the end'); "
                       "sys.exit(1)"]
    started = time.monotonic()
    with pytest.raises(BuildError) as error:
        toolchain.start_all([noisy], "test").wait()
    assert str(error.value).endswith("the end")
    assert time.monotonic() - started < 60


def test_pass_flags_are_dropped_for_a_compiler_that_refuses_them(tmp_path: Path, monkeypatch):
    """-fno-tree-pre and -fno-code-hoisting are gcc's; a compiler that does not take them
    (clang warns, and -Werror makes that a refusal) builds without them."""
    import shutil
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("no gcc")
    fake = tmp_path / "cc"
    fake.write_text("#!/bin/sh\nfor a in \"$@\"; do [ \"$a\" = -fno-code-hoisting ] && exit 1; "
                    f"done\nexec {gcc} \"$@\"\n")
    fake.chmod(0o755)
    monkeypatch.delenv("ROBOTGEN_CFLAGS", raising=False)
    monkeypatch.setenv("CC", str(fake))
    assert "-fno-code-hoisting" not in toolchain.cflags()
    assert "-fno-tree-pre" not in toolchain.cflags()
    monkeypatch.setenv("CC", gcc)
    assert toolchain.cflags()[-4:] == ["-fno-tree-pre", "-fno-code-hoisting", "-fno-math-errno",
                                       "-fno-semantic-interposition"]


def test_large_function_flags_only_for_the_large_functions(tmp_path: Path, monkeypatch):
    """-mforce-drap (gcc, x86) for functions of LARGE_FUNCTION_OPERATIONS operations or more:
    their compile commands carry it, the others' do not; a compiler that refuses it, or
    $ROBOTGEN_CFLAGS (then every flag), leaves it out."""
    import shutil
    from types import SimpleNamespace
    from generator import emit
    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("no gcc")
    monkeypatch.delenv("ROBOTGEN_CFLAGS", raising=False)
    monkeypatch.setenv("CC", gcc)
    flags = toolchain.large_function_flags()
    if not flags:
        pytest.skip("this gcc does not take -mforce-drap (not x86)")
    assert flags == ["-mforce-drap"]
    specs = {"C": SimpleNamespace(operations=toolchain.LARGE_FUNCTION_OPERATIONS),
             "M": SimpleNamespace(operations=toolchain.LARGE_FUNCTION_OPERATIONS - 1)}
    large = emit.large_units("arm", specs)
    assert large == {"arm_C"}
    assert "-mforce-drap" in emit._compile_command("arm", tmp_path, "arm_C", None, "arm_C" in large)
    assert "-mforce-drap" not in emit._compile_command("arm", tmp_path, "arm_M", None, "arm_M" in large)
    record = toolchain.toolchain_record()
    assert record["large_function_flags"] == "-mforce-drap"
    monkeypatch.setenv("ROBOTGEN_CFLAGS", "-O2")
    assert toolchain.large_function_flags() == []
    fake = tmp_path / "cc"
    fake.write_text("#!/bin/sh\nfor a in \"$@\"; do [ \"$a\" = -mforce-drap ] && exit 1; "
                    f"done\nexec {gcc} \"$@\"\n")
    fake.chmod(0o755)
    monkeypatch.delenv("ROBOTGEN_CFLAGS")
    monkeypatch.setenv("CC", str(fake))
    assert toolchain.large_function_flags() == []


def test_a_build_compiles_its_large_functions_with_the_flag(models):
    """The build's manifest records the flag; the functions it applied to are those with that
    many operations, and the library holds what they compile to (the frame addressed off %rbp:
    no (%rsp) spill addresses in C's code, which panda's C had before)."""
    import subprocess
    panda = models("panda")
    record = panda.manifest.toolchain
    if not toolchain.large_function_flags():
        pytest.skip("no large-function flags with this compiler")
    assert record["large_function_flags"] == " ".join(toolchain.large_function_flags())
    big = {n for n, e in panda.manifest.functions.items()
           if e.operations >= int(record["large_function_operations"])}
    assert {"C", "all"} <= big and "M" not in big
    objdump = __import__("shutil").which("objdump")
    if objdump is None:
        pytest.skip("no objdump")
    text = subprocess.run([objdump, "-d", "--no-show-raw-insn", str(panda.folder / "libpanda.so")],
                          capture_output=True, text=True, check=True).stdout
    main = "<panda_C_f0.isra.0>:" if "<panda_C_f0.isra.0>:" in text else "<panda_C_f0>:"
    body = text.split(main)[1].split("\n\n")[0] if main in text else ""
    assert body and body.count("(%rsp)") < 10 and body.count("(%rbp)") > 1000
