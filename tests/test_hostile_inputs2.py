"""Hostile inputs, second round (a fuzzing review): deep trees, formats read by the wrong
reader, argument types of the Python API, and one implementation of the CLI's bounded numbers.

Each test fails on the code before the fix (the docstrings say how); none builds a robot except
through the session fixture, and none fetches anything.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import cli
import generator
from conftest import DATA
from generator.errors import ArgumentError, DescriptionError, GeneratorError

ROOT = Path(__file__).resolve().parent.parent
LINK = ('<link name="l{i}"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" '
        'ixy="0" ixz="0" iyz="0"/></inertial></link>')
JOINT = ('<joint name="j{i}" type="revolute"><parent link="l{i}"/><child link="l{k}"/>'
         '<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>'
         '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')


def deep_urdf(path: Path, links: int) -> Path:
    """A serial chain of ``links`` links (links - 1 revolute joints)."""
    parts = ['<robot name="deep">'] + [LINK.format(i=i) for i in range(links)]
    parts += [JOINT.format(i=i, k=i + 1) for i in range(links - 1)] + ["</robot>"]
    path.write_text("\n".join(parts))
    return path


# ------------------------------------------------------------------ 1. trees and file formats
def test_list_walks_a_deep_urdf_without_recursion(tmp_path, capsys):
    """`list deep.urdf` of a 1500-link chain was a RecursionError from the recursive walk; the
    indentation is capped (a deep level prints its depth), so the output stays linear."""
    urdf = deep_urdf(tmp_path / "deep.urdf", 1500)
    assert cli.main(["list", str(urdf)]) == 0
    out = capsys.readouterr().out
    assert "1500 links, 1499 joints (1499 moving)" in out
    assert "[2998] l1499" in out and "l0 -> l1499: 1499 moving joints" in out
    assert max(len(line) for line in out.splitlines()[:-1]) < 200


def test_a_deep_urdf_chain_is_refused_by_the_joint_count(tmp_path):
    urdf = deep_urdf(tmp_path / "deep.urdf", 1500)
    with pytest.raises(DescriptionError, match="1499 moving joints; at most 64"):
        generator.read(urdf)


def test_list_reads_mjcf_and_xacro_with_their_own_readers(tmp_path, capsys):
    """`list arm3.xml` and `list x.urdf.xacro` were read as YAML ("not valid YAML: could not
    find expected ':'"); now the MJCF body tree is printed, and a xacro file is expanded (its
    error is xacro's, naming the package to give with --package-path)."""
    pytest.importorskip("mujoco")
    assert cli.main(["list", str(DATA / "formats" / "arm3.xml")]) == 0
    out = capsys.readouterr().out
    assert "MJCF model" in out and "world ->" in out and "YAML" not in out
    pytest.importorskip("xacro")
    xacro = DATA / "formats" / "xarm.urdf.xacro"
    assert cli.main(["list", str(xacro)]) == 2
    err = capsys.readouterr().err
    assert "YAML" not in err and "--package-path xarm_pkg=DIR" in err
    pkg = DATA / "formats" / "xarm_pkg"
    assert cli.main(["list", str(xacro), "--package-path", f"xarm_pkg={pkg}"]) == 0
    assert "links and joints" in capsys.readouterr().out


@pytest.mark.parametrize("depth", [33, 999])
def test_deeply_nested_yaml_is_refused_before_it_is_built(tmp_path, depth):
    """A list nested 999 deep was a RecursionError (PyYAML and the message's repr recurse)."""
    path = tmp_path / "deep.yaml"
    path.write_text("name: deep\nconvention: standard\njoints: " + "[" * depth + "]" * depth + "\n")
    with pytest.raises(DescriptionError, match="nested more than 32 levels") as info:
        generator.read(path)
    assert str(info.value).startswith(str(path))


# ------------------------------------------------------------------ 6. one number parser
def test_the_cli_number_types_have_one_implementation():
    """cli.py and controllers/ each had their own argparse number types (_positive, _natural,
    _positive_float; _number): only generator/argtypes.py raises ArgumentTypeError now."""
    files = [ROOT / "cli.py", *sorted((ROOT / "controllers").rglob("*.py")),
             *sorted((ROOT / "generator").rglob("*.py"))]
    raising = []
    for path in files:
        for node in ast.walk(ast.parse(path.read_text())):
            # argparse.ArgumentTypeError, or the name imported bare (from argparse import ...)
            if ((isinstance(node, ast.Attribute) and node.attr == "ArgumentTypeError")
                    or (isinstance(node, ast.Name) and node.id == "ArgumentTypeError")):
                raising.append(path.relative_to(ROOT).as_posix())
    assert sorted(set(raising)) == ["generator/argtypes.py"]


def test_argtypes_messages():
    import argparse

    from generator.argtypes import number, seed, whole
    assert whole(1, 1000)("7") == 7 and number(0, 1, above=True)("0.5") == 0.5
    for parse, text, message in ((whole(1, 1000), "2.5", "expected a whole number, got '2.5'"),
                                 (whole(1, 10 ** 7), "0", "must be a whole number >= 1 and <= 10,000,000"),
                                 (number(0, 1e5, above=True), "nan", "must be > 0 and <= 100000, got nan"),
                                 (number(0, above=True), "inf", "must be > 0 and finite, got inf"),
                                 (seed(), "-1", "must be a whole number >= 0 and <= 9,223,372")):
        with pytest.raises(argparse.ArgumentTypeError, match=message.replace("(", r"\(")):
            parse(text)


# ------------------------------------------------------------------ 7. the Python API
@pytest.mark.parametrize("kwargs, message", [
    (dict(out=5), "generator.load: out must be a str or os.PathLike, got int 5"),
    (dict(out=""), "generator.load: out must not be empty"),
    (dict(out=b"generated"), "generator.load: out must be a str or os.PathLike, got bytes"),
    (dict(out="gen\0x"), "generator.load: out contains a NUL character"),
    (dict(base=5), "generator.load: base must be a link name (str) or None, got int 5"),
    (dict(verbose="no"), "generator.load: verbose must be True or False (or 1 or 0), got str 'no'"),
    (dict(verbose=2), "generator.load: verbose must be True or False (or 1 or 0), got int 2"),
    (dict(xacro="no"), "generator.load: xacro must be True or False"),
    (dict(inertia_check=1), "generator.load: inertia_check must be 'strict', 'semidefinite' or None"),
    (dict(package_paths=5), "generator.load: package_paths must be a mapping"),
    (dict(package_paths={"pkg": 5}), "generator.load: package_paths['pkg'] must be a str")])
def test_load_checks_its_arguments(kwargs, message, tmp_path, monkeypatch):
    """out=5 was a TypeError from pathlib, out="" built into the current folder, xacro="no"
    expanded a YAML with xacro, package_paths=5 an AttributeError: each is an ArgumentError
    (a GeneratorError and a TypeError) naming the argument, before anything is written."""
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ArgumentError) as info:
        generator.load("planar2", **kwargs)
    assert message in str(info.value)
    assert isinstance(info.value, GeneratorError) and isinstance(info.value, TypeError)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("call", [
    lambda: generator.generate("planar2", force="yes"),
    lambda: generator.generate("planar2", out=3.5),
    lambda: generator.read(5),
    lambda: generator.read(None),
    lambda: generator.read("planar2", tip=["x"]),
    lambda: generator.load(""),
])
def test_the_other_entry_points_check_their_arguments(call, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ArgumentError, match=r"^generator\.(generate|read|load): "):
        call()
    assert list(tmp_path.iterdir()) == []


def test_cli_generate_with_an_empty_out_is_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["generate", "planar2", "--out", ""]) == 2
    assert capsys.readouterr().err == "error: generator.generate: out must not be empty (it would " \
                                      "be the current folder; give '.' for that)\n"
    assert list(tmp_path.iterdir()) == []


class _PathLike:
    """An os.PathLike that is not a pathlib.Path."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __fspath__(self) -> str:
        return str(self.path)


def test_valid_arguments_still_load(planar2, tmp_path):
    """Path objects, str paths, other os.PathLike objects (one was an 'unknown robot'), numpy
    bools and the ints 0 and 1 as flags are accepted (the cached build is reused)."""
    import numpy as np
    yaml = ROOT / "robots" / "planar2.yaml"
    for robot, flags in ((Path(yaml), dict(verbose=np.False_)), (str(yaml), dict(verbose=0)),
                         (_PathLike(yaml), dict(verbose=False, xacro=0)),
                         ("planar2", dict(verbose=0, package_paths={"unused": tmp_path}))):
        assert generator.load(robot, **flags).n == planar2.n == 2


@pytest.mark.parametrize("call", ["identify", "write_excitation", "experiment"])
def test_the_identification_writers_check_out_before_any_work(call, tmp_path, monkeypatch):
    """identify(..., out="") wrote its report, figures and description into the current folder,
    write_excitation too, and out=5 was a TypeError from pathlib."""
    from generator import identify_experiment, identify_report
    monkeypatch.chdir(tmp_path)
    calls = {"identify": lambda out: identify_report.identify("planar2", tmp_path / "none.npz", out),
             "write_excitation": lambda out: identify_report.write_excitation(None, None, out),
             "experiment": lambda out: identify_experiment.experiment("planar2", out=out)}
    for out, message in (("", "out must not be empty"), (5, "out must be a str or os.PathLike")):
        with pytest.raises(ArgumentError, match=message):
            calls[call](out)
    assert list(tmp_path.iterdir()) == []


def test_the_smoothing_functions_and_counts_cast_nothing():
    """savitzky_golay and periodic_fit turned datetimes and text into floats; count() and
    positive_number() raised TypeError from NumPy for ints past float's range."""
    import numpy as np
    from generator.identify import DataError, count, periodic_fit, positive_number, savitzky_golay
    q = np.zeros((50, 2))
    with pytest.raises(DataError, match=r"t: expected real numbers, got an array of datetime64"):
        savitzky_golay(np.arange(50).astype("datetime64[s]"), q)
    with pytest.raises(DataError, match=r"t: expected real numbers, got an array of <U"):
        periodic_fit(np.arange(50).astype(str), q, 10.0, 3)
    with pytest.raises(DataError, match=r"q: expected real numbers"):
        periodic_fit(np.arange(50) * 0.1, q.astype(complex), 10.0, 3)
    with pytest.raises(DataError, match="seed: expected a whole number"):
        count(2 ** 70, "seed", 0, 2 ** 63 - 1)
    assert count(2 ** 63 - 1, "seed", 0, 2 ** 63 - 1) == 2 ** 63 - 1       # exact, not via float
    with pytest.raises(DataError, match="period: expected a finite number > 0"):
        positive_number(10 ** 400, "period")
    assert positive_number(np.float32(2.5), "period") == 2.5


def test_decomposed_accents_are_the_accented_letters_in_latex():
    """A decomposed e + U+0301 (macOS paths, copied text) printed as e[U+0301]."""
    from generator.latex.tables import tex_text
    assert tex_text("e\u0301cole") == tex_text("\u00e9cole") == "\\'{e}cole"
