"""The LaTeX derivation document (generator/latex/).

What the document shows must be what the generator computes: the printed SymPy expressions are
compared with the derivation's own M, C, G (expanded), evaluated against the compiled model at
random states, and the documents must compile with pdflatex (skipped only where pdflatex is
missing; CI installs it: apt-get install texlive-latex-base).
"""
from __future__ import annotations

import os
import shutil
import stat
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import generator
from generator import latex
from generator.derive import derive
from generator.errors import BuildError, GeneratorError
from generator.robots import read

HAVE_PDFLATEX = shutil.which("pdflatex") is not None
needs_pdflatex = pytest.mark.skipif(
    not HAVE_PDFLATEX, reason="pdflatex not installed (apt-get install texlive-latex-base)")
RNG = np.random.default_rng(4)


# ----------------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="session")
def build_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("builds")


@pytest.fixture(scope="session")
def planar2_model(build_dir):
    return generator.load("planar2", out=build_dir, verbose=False)


@pytest.fixture(scope="session")
def panda_model(build_dir):
    return generator.load("panda", out=build_dir, verbose=False)


@pytest.fixture(scope="session")
def planar2_numeric():
    return latex.derivation(read("planar2"), symbolic=False)


@pytest.fixture(scope="session")
def planar2_symbolic():
    return latex.derivation(read("planar2"), symbolic=True)


@pytest.fixture(scope="session")
def panda_derivation():
    return latex.derivation(read("panda"), symbolic=False)


# ------------------------------------------------------------------------------------ helpers
def states(der: latex.Derivation, count: int = 5):
    """Random (q, qd) arrays of shape (count, n) and the matching evaluation environment."""
    kin = der.dynamics.kinematics
    q = RNG.uniform(-np.pi, np.pi, (count, kin.n))
    qd = RNG.uniform(-2.0, 2.0, (count, kin.n))
    env = {s: q[:, i] for i, s in enumerate(kin.q)}
    env.update({s: qd[:, i] for i, s in enumerate(kin.qd)})
    env.update({s: np.full(count, v) for s, v in der.parameter_values.items()})
    return q, qd, env


def as_matrix(values: dict, shape: tuple[int, int], count: int, symmetric: bool = False) -> np.ndarray:
    """Displayed entries {index: value} as arrays (count, rows, cols); missing entries are 0."""
    out = np.zeros((count,) + shape)
    for idx, v in values.items():
        i, j = idx if len(idx) == 2 else (idx[0], 0)
        out[:, i, j] = v
        if symmetric:
            out[:, j, i] = v
    return out


def reduce_trig(e: sp.Expr, q) -> sp.Expr:
    """A trigonometric polynomial in canonical form: sums of angles expanded, sin^2 -> 1 - cos^2.

    Independent of generator.latex's own canonical form; zero iff the expression is identically zero.
    """
    e = sp.expand(sp.expand_trig(e))
    for qi in q:
        s, c = sp.sin(qi), sp.cos(qi)
        while True:
            new = sp.expand(e.replace(lambda x: x.is_Pow and x.base == s and x.exp >= 2,
                                      lambda x: (1 - c ** 2) * s ** (x.exp - 2)))
            if new == e:
                break
            e = new
    return e


def program_in_sin_cos(der: latex.Derivation, e: sp.Expr) -> sp.Expr:
    return der.dynamics.program.expand(e)


# ------------------------------------------------------------------------------------ the API
def test_unknown_quantity_lists_valid_names():
    with pytest.raises(latex.UnknownQuantityError) as info:
        latex.quantity_latex(read("planar2"), "mass_matrix")
    assert isinstance(info.value, GeneratorError) and isinstance(info.value, LookupError)
    message = str(info.value)
    for name in ("M", "C", "G", "J", "Jdot", "fk", "christoffel", "kinetic", "potential"):
        assert f"{name} (" in message


def test_quantity_latex_planar2():
    chain = read("planar2")
    M = latex.quantity_latex(chain, "M")
    assert M.startswith("\\begin{aligned}") and "M_{11} &=" in M and "c_{2}" in M
    assert "M_{21}" not in M                     # symmetric entries once
    G = latex.quantity_latex(chain, "G", symbolic=True)
    assert "c_{12}" in G and "m_{2}" in G and "g" in G
    assert "\\Gamma_{112}" in latex.quantity_latex(chain, "christoffel")


def test_quantity_latex_program_form_is_self_contained():
    """For a 6-joint arm the LaTeX of one quantity defines every intermediate it uses."""
    text = latex.quantity_latex(read("puma560"), "G")
    assert "G_{2} &=" in text and "x_{1} &=" in text
    assert "R^{(1)}_{11}" not in text or "R^{(1)}_{11} &=" in text


# ---------------------------------------------------------------- planar2: what is shown is M
@pytest.mark.parametrize("which", ["numeric", "symbolic"])
def test_planar2_shows_the_derivations_expressions(which, planar2_numeric, planar2_symbolic):
    """Each printed entry of M, C, G equals the derivation's expanded expression exactly."""
    der = planar2_numeric if which == "numeric" else planar2_symbolic
    assert der.closed
    dyn = der.dynamics
    q = dyn.kinematics.q
    for name, matrix in (("M", dyn.M), ("C", dyn.C), ("G", dyn.G)):
        shown = {e.index: e.rhs for e in der.display(name).entries}
        for i in range(matrix.rows):
            for j in range(matrix.cols):
                idx = (i, j) if matrix.cols > 1 else (i,)
                if name == "M" and j < i:
                    idx = (j, i)
                rhs = shown.get(idx, sp.Integer(0))
                diff = reduce_trig(rhs - program_in_sin_cos(der, matrix[i, j]), q)
                if which == "numeric":        # printed floats carry the rounding of expansion
                    diff = sp.Add(*[t for t in sp.Add.make_args(diff)
                                    if abs(float(t.as_coeff_Mul()[0])) > 1e-12])
                assert diff == 0, (name, i, j, rhs)


@pytest.mark.parametrize("which", ["numeric", "symbolic"])
def test_planar2_printed_values_match_compiled_model(which, planar2_numeric, planar2_symbolic,
                                                     planar2_model):
    der = planar2_numeric if which == "numeric" else planar2_symbolic
    count = 6
    q, qd, env = states(der, count)
    shown = der.evaluate(env)
    n = 2
    expected = {
        "M": np.array([planar2_model.M(x) for x in q]),
        "C": np.array([planar2_model.C(x, v) for x, v in zip(q, qd)]),
        "G": np.array([planar2_model.G(x) for x in q])[:, :, None],
        "J": np.array([planar2_model.J(x) for x in q]),
        "Jdot": np.array([planar2_model.Jdot(x, v) for x, v in zip(q, qd)]),
        "fk": np.array([planar2_model.fk(x) for x in q]),
    }
    shapes = {"M": (n, n), "C": (n, n), "G": (n, 1), "J": (6, n), "Jdot": (6, n), "fk": (4, 4)}
    for name, want in expected.items():
        got = as_matrix(shown[name][0], shapes[name], count, symmetric=(name == "M"))
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-10, err_msg=name)
    # Christoffel symbols: C_kj = sum_i Gamma_kji qd_i reproduces the compiled C.
    gamma = np.zeros((count, n, n, n))
    for (k, j, i), v in shown["christoffel"][0].items():
        gamma[:, k, j, i] = gamma[:, k, i, j] = v
    np.testing.assert_allclose(np.einsum("skji,si->skj", gamma, qd), expected["C"], atol=1e-10)
    assert all(c.passed for c in der.checks)


def test_planar2_textbook_form(planar2_symbolic):
    """The l_i, lc_i form is the displayed a_i, c_ix form with a_i = l_i, c_ix = lc_i - l_i, and
    it is the textbook closed form (Spong, Hutchinson & Vidyasagar; robots/planar2.yaml)."""
    der = planar2_symbolic
    assert [d.name for d in der.textbook] == ["M", "C", "G"]
    sym = {s.name: s for s in der.parameter_values}
    l1, l2, lc1, lc2, I1, I2 = sp.symbols("l_1 l_2 lc_1 lc_2 I_1 I_2", real=True)
    m1, m2, g = sym["m_1"], sym["m_2"], sym["g"]
    q1, q2 = der.dynamics.kinematics.q
    qd1, qd2 = der.dynamics.kinematics.qd
    back = {l1: sym["a_1"], l2: sym["a_2"], lc1: sym["a_1"] + sym["c_1x"], lc2: sym["a_2"] + sym["c_2x"],
            I1: sym["I_1zz"], I2: sym["I_2zz"]}
    h = -m2 * l1 * lc2 * sp.sin(q2)
    textbook = {
        ("M", (0, 0)): m1 * lc1**2 + I1 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * sp.cos(q2)) + I2,
        ("M", (0, 1)): m2 * (lc2**2 + l1 * lc2 * sp.cos(q2)) + I2,
        ("M", (1, 1)): m2 * lc2**2 + I2,
        ("C", (0, 0)): h * qd2, ("C", (0, 1)): h * (qd1 + qd2), ("C", (1, 0)): -h * qd1,
        ("G", (0,)): (m1 * lc1 + m2 * l1) * g * sp.cos(q1) + m2 * lc2 * g * sp.cos(q1 + q2),
        ("G", (1,)): m2 * lc2 * g * sp.cos(q1 + q2),
    }
    for d in der.textbook:
        plain = {e.index: e.rhs for e in der.display(d.name).entries}
        for e in d.entries:
            assert reduce_trig(e.rhs.xreplace(back) - plain[e.index], (q1, q2)) == 0
            assert reduce_trig(e.rhs - textbook[(d.name, e.index)], (q1, q2)) == 0, (d.name, e.index)
    assert {(d.name, e.index) for d in der.textbook for e in d.entries} == set(textbook)
    text = latex.document(read("planar2"), symbolic=True)
    assert r"\ell_{c2}" in text and r"c_{ix} = \ell_{ci} - \ell_i" in text


# ---------------------------------------------------------------- panda: the program form
def test_panda_document_program_matches_compiled_model(panda_derivation, panda_model):
    """The intermediate quantities shown for the 7-joint arm, evaluated line by line as a reader
    would, give the compiled M, C, G, J, Jdot and fk; the Christoffel symbols give C."""
    der = panda_derivation
    assert not der.closed
    count, n = 4, 7
    q, qd, env = states(der, count)
    shown = der.evaluate(env)
    want = {
        "M": np.array([panda_model.M(x) for x in q]),
        "C": np.array([panda_model.C(x, v) for x, v in zip(q, qd)]),
        "G": np.array([panda_model.G(x) for x in q])[:, :, None],
        "J": np.array([panda_model.J(x) for x in q]),
        "Jdot": np.array([panda_model.Jdot(x, v) for x, v in zip(q, qd)]),
        "fk": np.array([panda_model.fk(x) for x in q]),
    }
    shapes = {"M": (n, n), "C": (n, n), "G": (n, 1), "J": (6, n), "Jdot": (6, n), "fk": (4, 4)}
    for name, expected in want.items():
        got = as_matrix(shown[name][0], shapes[name], count, symmetric=(name == "M"))
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-9, err_msg=name)
    gamma = np.zeros((count, n, n, n))
    for (k, j, i), v in shown["christoffel"][0].items():
        gamma[:, k, j, i] = gamma[:, k, i, j] = v
    np.testing.assert_allclose(np.einsum("skji,si->skj", gamma, qd), want["C"], atol=1e-9)
    assert all(c.passed for c in der.checks)


def test_panda_document_is_readable_and_small(panda_derivation):
    text = latex.document(read("panda"))
    assert len(text) < 400_000
    assert "$x_{1} = " in text and "renumbered" in text           # named intermediates, said so
    assert "$M_{12} = " in text and "M_{21} =" not in text         # symmetric entries once
    assert "\\Gamma_{" in text and "omitted" in text               # derivative lines omitted, said so
    longest = max(len(line) for line in text.splitlines())
    assert longest < 2000


# --------------------------------------------------------------------------- writing, pdflatex
@needs_pdflatex
@pytest.mark.parametrize("robot, symbolic", [("planar2", False), ("planar2", True), ("panda", False)])
def test_documents_compile(robot, symbolic, tmp_path):
    tex, pdf = latex.write_document(robot, out=tmp_path, symbolic=symbolic)
    assert tex == tmp_path / robot / "derivation.tex" and tex.is_file()
    assert pdf == tmp_path / robot / "derivation.pdf"
    assert pdf.read_bytes()[:5] == b"%PDF-"
    assert not [p for p in (tmp_path / robot).iterdir() if p.name.startswith(".")]   # no temporaries


def test_write_document_without_pdflatex(tmp_path, monkeypatch):
    stale = tmp_path / "planar2" / "derivation.pdf"
    stale.parent.mkdir(parents=True)
    stale.write_bytes(b"%PDF- old")
    monkeypatch.setattr(shutil, "which", lambda name: None)
    messages: list[str] = []
    tex, pdf = latex.write_document("planar2", out=tmp_path, progress=messages.append)
    assert pdf is None and tex.read_text().startswith("% Generated by robot-dyngen")
    assert not stale.exists()                    # a PDF of an older derivation is not left behind
    assert any("pdflatex not found" in m for m in messages)


def test_pdflatex_failure_is_a_build_error(tmp_path, monkeypatch):
    fake = tmp_path / "bin" / "pdflatex"
    fake.parent.mkdir()
    fake.write_text("#!/bin/sh\necho '! Undefined control sequence.' > derivation.log\n"
                    "echo 'l.42 \\\\oops' >> derivation.log\nexit 1\n")
    fake.chmod(fake.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("PATH", f"{fake.parent}{os.pathsep}{os.environ['PATH']}")
    with pytest.raises(BuildError) as info:
        latex.write_document("planar2", out=tmp_path / "out")
    assert "Undefined control sequence" in str(info.value)
    folder = tmp_path / "out" / "planar2"
    assert (folder / "derivation.tex").is_file()
    assert not (folder / "derivation.pdf").exists()
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]


def test_symbolic_panda_parameters_are_symbols():
    der_text = latex.quantity_latex(read("panda"), "G", symbolic=True)
    assert "m_{7}" in der_text and "g" in der_text and "9.80665" not in der_text


def test_document_of_urdf_chain_lists_joints():
    text = latex.document(read("panda_urdf"))
    assert "panda\\_joint1" in text and "origin xyz" in text and "child link" in text


def test_derive_is_untouched_by_printing():
    """Printing never renames the derivation's symbols (LaTeX is the printer's job)."""
    dyn = derive(read("planar2"), symbolic=True)
    names = {s.name for s in dyn.M.free_symbols}
    assert all("\\" not in nm and "{" not in nm for nm in names)


def test_tex_text_is_ascii_that_pdflatex_sets():
    """CJK and emoji stopped pdflatex ("Unicode character not set up for use with LaTeX"):
    text outside ASCII is written as accent commands or as its code point, never raw."""
    from generator.latex.tables import tex_text
    assert tex_text("肘关节🤖") == "[U+8098][U+5173][U+8282][U+1F916]"
    assert tex_text("Zürich naïve Łódź") == r'Z\"{u}rich na\"{\i}ve \L{}\'{o}d\'{z}'
    assert tex_text("a_b & 50%\ttab") == r"a\_b \& 50\% tab"
    assert tex_text("x\u200by\x07") == "x y "                   # format and control characters
    assert tex_text("".join(map(chr, range(0x20, 0x3000, 7)))).isascii()


@needs_pdflatex
def test_document_with_cjk_and_emoji_names_compiles(tmp_path):
    """Joint names and the source text in CJK and emoji: the .tex is ASCII and pdflatex makes
    the PDF (before: pdflatex failed on the first such character and no PDF was written)."""
    path = tmp_path / "arm.yaml"
    path.write_text('name: arm\nconvention: standard\nsource: "来源 🤖, Zürich"\njoints:\n'
                    '  - {name: "肘关节🤖", a: 0.5, alpha: 0, d: 0, inertial: {mass: 1, com: [-0.2, 0, 0],'
                    ' inertia: {ixx: 0.01, iyy: 0.02, izz: 0.02}}}\n', encoding="utf-8")
    tex, pdf = latex.write_document(str(path), out=tmp_path / "out")
    text = tex.read_text(encoding="utf-8")
    assert text.isascii() and "[U+8098][U+5173][U+8282][U+1F916]" in text and r'Z\"{u}rich' in text
    assert pdf is not None and pdf.is_file()


def test_write_document_checks_its_arguments(tmp_path):
    with pytest.raises(generator.ArgumentError, match="write_document: out must not be empty"):
        latex.write_document("planar2", out="")
    with pytest.raises(generator.ArgumentError, match="write_document: symbolic must be True or False"):
        latex.write_document("planar2", out=tmp_path, symbolic="yes")
