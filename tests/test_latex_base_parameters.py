"""The optional section of the derivation document: base parameters as regrouped expressions."""

from __future__ import annotations

import re
import shutil
from functools import lru_cache

import numpy as np
import pytest
import sympy as sp
import yaml

import generator
from generator.base_parameters import base_parameters
from generator.latex import document
from conftest import DATA
from generator.latex.base_section import base_parameter_section, parameter_tex
from generator.latex.regrouping import symbolic_regrouping


def test_parameter_names_in_latex():
    assert [parameter_tex(n) for n in ("m_3", "mx_2", "Izz_12", "Ixy_1", "Ia_4", "fv_1", "fc_7")] == \
        ["m_{3}", "h_{2x}", "I_{12zz}", "I_{1xy}", "I_{a4}", "f_{v1}", "f_{c7}"]


@lru_cache(maxsize=None)
def regrouping(robot: str):
    return symbolic_regrouping(generator.read(robot))


def _with_lengths(robot: str, lengths: dict[str, float], folder) -> generator.Chain:
    """``robot`` (a DH table) with some DH lengths changed, e.g. {"a_2": 0.5, "d_3": 0.1}."""
    from generator.robots import load_yaml, resolve
    data = load_yaml(resolve(robot))
    for name, value in lengths.items():
        key, index = name.split("_")
        data["joints"][int(index) - 1][key] = value
    path = folder / f"{robot}_changed.yaml"
    path.write_text(yaml.safe_dump(data))
    return generator.read(path)


@pytest.mark.parametrize("robot, changed", [
    ("planar2", {"a_1": 0.7, "a_2": 1.3}),
    ("puma560", {"a_2": 0.5, "d_3": 0.1, "a_3": 0.03, "d_4": 0.35}),
    ("panda", None)])
def test_symbolic_regrouping_is_the_numeric_base_map(robot, changed, tmp_path):
    """The symbolic coefficients evaluated at the robot's DH lengths give the numeric base map of
    base_parameters.py (its own derivation and QR) to 1e-10, with the same base parameters; and
    at other lengths the base map of the robot with those lengths: the polynomials are the
    regrouping of the structure, not a fit of one geometry."""
    chain = generator.read(robot)
    reg = regrouping(robot)
    base = base_parameters(chain, friction=True)
    assert reg.method == "symbolic" and all(reg.exact)
    assert reg.base.names == base.names and reg.base.kept == base.kept
    scale = np.abs(base.K).max()
    assert np.abs(reg.K() - base.K).max() <= 1e-10 * scale
    if changed:
        other = base_parameters(_with_lengths(robot, changed, tmp_path), friction=True)
        assert other.names == base.names
        assert np.abs(reg.K(changed) - other.K).max() <= 1e-10 * np.abs(other.K).max()


def test_regrouping_literature_forms():
    """Forms of the classic rules (standard DH, frame i at the distal end of link i): planar2's
    first links regroup the masses at a_i from the joint axis, and PUMA 560's inertia about
    joint 1 collects the masses outboard with d_3 and d_4."""
    a1, a2 = sp.symbols("a_1 a_2", real=True)
    planar = regrouping("planar2")
    rows = {nm: dict((planar.base.standard_names[j], c) for j, c in t)
            for nm, t in zip(planar.base.names, planar.terms)}
    assert rows["Izz_1R"] == {"Izz_1": 1, "m_1": -a1 ** 2, "m_2": -a1 ** 2, "Ia_1": 1}
    assert rows["mx_2R"] == {"mx_2": 1, "m_2": a2}
    puma = regrouping("puma560")
    row = dict((puma.base.standard_names[j], c) for j, c in puma.terms[0])
    a2, d3, d4 = sp.symbols("a_2 d_3 d_4", real=True)
    assert sp.expand(row["m_4"] - (d3 ** 2 + d4 ** 2 - a2 ** 2)) == 0
    assert row["my_3"] == -2 * d3 and row["Iyy_2"] == 1


def test_nonright_twist_and_urdf_rotations_keep_numbers():
    """A twist of 0.7 rad (prismatic_arm) and URDF origins with rpy (odd_chain: the lengths are
    the origin translations x_i, y_i, z_i) give coefficients with cosines of those angles: such
    entries keep their numbers, the rest are symbolic; all equal the numeric base map."""
    for name, symbols in (("prismatic_arm.yaml", {"d_1", "a_1", "d_4", "a_4"}),
                          ("odd_chain.yaml", {"z_1", "x_1", "y_2", "z_2", "x_3", "x_4"})):
        chain = generator.read(str(DATA / name))
        reg = symbolic_regrouping(chain)
        base = base_parameters(chain, friction=True)
        assert reg.method == "symbolic" and symbols <= {s.name for s, _ in reg.lengths}
        assert np.abs(reg.K() - base.K).max() <= 1e-10 * np.abs(base.K).max()
        assert 0 < sum(reg.exact) < len(reg.exact)
        floats = [c for row in reg.terms for _, c in row if isinstance(c, sp.Float)]
        assert floats and all(_rational_or_none(float(c)) is None for c in floats)


def _rational_or_none(x: float):
    from fractions import Fraction
    f = Fraction(x).limit_denominator(64)
    return f if abs(float(f) - x) <= 1e-13 * max(1.0, abs(x)) else None


def test_section_rows_show_every_regrouped_parameter():
    """One equation per base parameter, showing exactly the non-zero entries of its row of K,
    with symbolic coefficients (PUMA 560: d_3, d_4 and a_2 appear, no decimal numbers)."""
    chain = generator.read("puma560")
    sec = base_parameter_section(chain)
    base = base_parameters(chain, friction=True)
    assert sec["count"] == base.count == len(sec["rows"]) and sec["method"] == "symbolic"
    for row, K in zip(sec["rows"], base.K):
        terms = re.findall(r"(?:m|h|I|f)_\{[a-z0-9]+\}", row["rhs"])
        assert len(terms) == np.count_nonzero(K), row["rhs"]
        assert not re.search(r"\d\.\d", row["rhs"]), row["rhs"]
    first = sec["rows"][0]
    assert first["lhs"] == "I_{1yy}^{R}" and r"2 d_{3}\, h_{3y}" in first["rhs"]
    assert sec["lengths"] == ["a_{2} = 0.4318", "d_{3} = 0.15005", "a_{3} = 0.0203", "d_{4} = 0.4318"]


def test_document_has_the_section_only_when_asked():
    chain = generator.read("planar2")
    plain, with_base = document(chain), document(chain, base_parameters=True)
    assert r"\section{Base parameters}" not in plain
    assert r"\section{Base parameters}" in with_base
    assert with_base.count("&=") - plain.count("&=") == 11      # planar2: 11 base parameters


def test_section_compiles(tmp_path):
    if shutil.which("pdflatex") is None:
        pytest.skip("pdflatex not installed")
    from generator.latex import compile_pdf
    text = document(generator.read("planar2"), base_parameters=True)
    assert r"I_{1zz} - a_{1}^{2}\, \left(m_{1} + m_{2}\right) + I_{a1}" in text
    pdf = compile_pdf(text, tmp_path)
    assert pdf.stat().st_size > 1000
