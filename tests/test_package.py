"""The installable package: wheel contents, the command line's surface, quiet library builds.

The slow test builds the wheel from a copy of the source tree, installs it (no source checkout
on the path) into a fresh venv, and runs the installed ``robot-dyngen`` from another folder:
robots must come from the package data and builds must go to the per-user cache, never into
site-packages.
"""

from __future__ import annotations

import logging
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

import cli
import generator

ROOT = Path(__file__).resolve().parent.parent
_IGNORE = shutil.ignore_patterns(".git", ".venv", "generated", "out", "build", "*.egg-info",
                                 "__pycache__", ".pytest_cache", "*.so", "*.o")


def test_package_list_covers_every_package_of_the_tree():
    """pyproject lists packages by hand (robots/ is mapped in): a new sub-package must be added."""
    tomllib = pytest.importorskip("tomllib")
    from setuptools import find_packages
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = set(find_packages(str(ROOT), include=["generator*", "controllers*"]))
    assert found <= set(config["packages"]), sorted(found - set(config["packages"]))
    assert config["package-dir"]["generator.robot_files"] == "robots"


def test_prog_version_and_help(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"robot-dyngen {generator.__version__}"
    help_text = cli.parser().format_help()
    assert help_text.startswith("usage: robot-dyngen ")
    for command, words in (("generate", "compile them"), ("check", "finite differences"),
                           ("export", "needs no Python"), ("list", "--base and --tip")):
        sub = cli.parser()._subparsers._group_actions[0].choices[command]   # noqa: SLF001
        assert words in " ".join(sub.format_help().split()), command


def test_python_dash_m_generator_runs_the_same_main(tmp_path):
    out = subprocess.run([sys.executable, "-m", "generator", "--version"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"robot-dyngen {generator.__version__}"


@pytest.mark.parametrize("entry", [["cli.py"], ["-m", "generator"]])
def test_the_program_exits_with_mains_status_and_its_message(tmp_path, entry):
    """cli.run (every entry point) freezes the garbage collector before exiting: the status
    and the last words still come out."""
    out = subprocess.run([sys.executable, *entry, "generate", str(tmp_path / "none.yaml")],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 2, out.stderr
    assert out.stderr.startswith("error: ") and "none.yaml" in out.stderr


def test_controllers_import_error_is_not_hidden(monkeypatch):
    """Issue 9: a broken controllers package used to drop four commands silently."""
    monkeypatch.setitem(sys.modules, "controllers.commands", None)   # import raises ImportError
    with pytest.raises(ImportError):
        cli.parser()


def test_list_urdf_shows_links_joints_and_chains(capsys):
    assert cli.main(["list", str(ROOT / "robots" / "sawyer" / "sawyer.urdf")]) == 0
    out = capsys.readouterr().out
    assert "robot 'sawyer', 21 links, 20 joints (7 moving)" in out
    assert "\n        right_j0 [revolute] ->\n          right_l0\n" in out   # joint -> child link
    assert ("base -> right_hand: 7 moving joints (right_j0, right_j1, right_j2, right_j3, "
            "right_j4, right_j5, right_j6)") in out


def test_list_dh_robot_names_its_joints(capsys):
    assert cli.main(["list", "planar2"]) == 0
    out = capsys.readouterr().out
    assert "dh-standard chain, 2 joints" in out and "  q1\n  q2\n" in out


def test_library_is_quiet_by_default_and_logs(tmp_path, capfd, caplog):
    with caplog.at_level(logging.INFO, logger="robot_dyngen"):
        generator.load("planar2", out=tmp_path)
    captured = capfd.readouterr()
    assert captured.err == "" and captured.out == ""
    assert any("done:" in r.getMessage() for r in caplog.records if r.name == "robot_dyngen")
    generator.load("planar2", out=tmp_path, verbose=True)
    assert "[planar2] up to date" in capfd.readouterr().err


def test_cli_generate_shows_progress(tmp_path, capfd):
    assert cli.main(["generate", "planar2", "--out", str(tmp_path)]) == 0
    captured = capfd.readouterr()
    assert "[planar2] done:" in captured.err and "planar2: 2 joints ->" in captured.out


def test_builds_go_to_the_user_cache_outside_a_checkout(monkeypatch, tmp_path):
    from generator import build, locate as robots     # robots_dir lives in generator/locate.py
    fake = tmp_path / "site-packages"
    (fake / "generator").mkdir(parents=True)
    monkeypatch.setattr(build, "REPO_ROOT", fake)
    monkeypatch.setattr(robots, "REPO_ROOT", fake)
    monkeypatch.delenv("ROBOTGEN_GENERATED_DIR", raising=False)
    monkeypatch.delenv("ROBOTGEN_ROBOTS_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert build.generated_dir() == tmp_path / "xdg" / "robot-dyngen"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/ignored")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert build.generated_dir() == tmp_path / "home" / ".cache" / "robot-dyngen"
    monkeypatch.setenv("ROBOTGEN_GENERATED_DIR", str(tmp_path / "mine"))
    assert build.generated_dir() == tmp_path / "mine"
    assert robots.robots_dir() == Path(robots.__file__).resolve().parent / "robot_files"
    monkeypatch.setenv("ROBOTGEN_ROBOTS_DIR", str(tmp_path / "r"))
    assert robots.robots_dir() == tmp_path / "r"


# ---------------------------------------------------------------------------------------------
# The wheel, installed into a fresh venv


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel built from a copy of the source tree (building writes build/ and egg-info)."""
    pytest.importorskip("wheel", reason="the test extra's 'wheel' builds the wheel offline")
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    shutil.copytree(ROOT, src, ignore=_IGNORE)
    out = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                          "--no-index", "-q", "-w", str(tmp / "dist"), str(src)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    (path,) = (tmp / "dist").glob("robot_dyngen-*.whl")
    return path


@pytest.mark.slow
def test_wheel_ships_the_robots_and_their_licences(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    robots = {p.name for p in (ROOT / "robots").glob("*.yaml")}
    assert {f"generator/robot_files/{r}" for r in robots} <= names
    for urdf in (ROOT / "robots").glob("*/*.urdf"):
        folder = f"generator/robot_files/{urdf.parent.name}"
        assert {f"{folder}/{urdf.name}", f"{folder}/LICENSE"} <= names, folder
    assert "generator/templates/wrapper.c.j2" in names
    assert "generator/export/templates/CMakeLists.txt.j2" in names
    assert "cli.py" in names and not any(n.startswith(("tests/", "generated/")) for n in names)


def _venv_with_wheel(wheel: Path, where: Path) -> Path:
    """A fresh venv (no system site-packages) with the wheel installed, its dependencies seen
    through a .pth file pointing at this interpreter's site-packages (written after the install,
    so pip neither sees nor touches this environment)."""
    venv = where / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    out = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q",
                          "--no-deps", "--no-index", str(wheel)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    site = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()
    deps = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    (Path(site) / "_main_env_deps.pth").write_text("\n".join(sorted(deps)) + "\n")
    return venv


@pytest.mark.slow
def test_installed_wheel_works_from_another_folder(wheel, tmp_path):
    venv = _venv_with_wheel(wheel, tmp_path)
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("ROBOTGEN_", "PYTHON", "VIRTUAL_ENV"))}
    env.update(HOME=str(tmp_path / "home"), XDG_CACHE_HOME=str(tmp_path / "cache"))
    exe = str(venv / "bin" / "robot-dyngen")

    def run(*args: str) -> subprocess.CompletedProcess:
        out = subprocess.run([exe, *args], cwd=work, env=env, capture_output=True, text=True,
                             timeout=600)
        assert out.returncode == 0, f"robot-dyngen {' '.join(args)}:\n{out.stdout}\n{out.stderr}"
        return out

    where = subprocess.run([str(venv / "bin" / "python"), "-c",
                            "import generator, cli; print(generator.__file__); print(cli.__file__)"],
                           cwd=work, env=env, capture_output=True, text=True, check=True).stdout
    assert all(line.startswith(str(venv)) for line in where.split()), where
    assert "panda" in run("list").stdout
    dash_m = subprocess.run([str(venv / "bin" / "python"), "-m", "generator", "--version"], cwd=work,
                            env=env, capture_output=True, text=True, timeout=120)
    assert dash_m.stdout.strip() == f"robot-dyngen {generator.__version__}", dash_m.stderr
    assert run("--version").stdout.strip() == f"robot-dyngen {generator.__version__}"
    gen = run("generate", "panda")
    assert str(tmp_path / "cache" / "robot-dyngen" / "panda") in gen.stdout
    check = run("check", "panda", "--samples", "3")
    assert "FAIL" not in check.stdout
    assert (tmp_path / "cache" / "robot-dyngen" / "panda" / "manifest.json").is_file()
    site = venv / "lib"
    assert not list(site.rglob("generated")) and not list(site.rglob("manifest.json"))
    assert not (work / "generated").exists()
