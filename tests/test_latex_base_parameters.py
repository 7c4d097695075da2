"""The optional section of the derivation document: base parameters as regrouped expressions."""

from __future__ import annotations

import re
import shutil

import numpy as np
import pytest

import generator
from generator.base_parameters import base_parameters
from generator.latex import document
from generator.latex.base_section import base_parameter_section, parameter_tex


def test_parameter_names_in_latex():
    assert [parameter_tex(n) for n in ("m_3", "mx_2", "Izz_12", "Ixy_1", "Ia_4", "fv_1", "fc_7")] == \
        ["m_{3}", "h_{2x}", "I_{12zz}", "I_{1xy}", "I_{a4}", "f_{v1}", "f_{c7}"]


def test_section_rows_are_the_rows_of_K():
    """One equation per base parameter; each shows exactly the non-zero entries of its row of K,
    with their coefficients (to the 6 printed digits)."""
    chain = generator.read("puma560")
    sec = base_parameter_section(chain)
    base = base_parameters(chain, friction=True)
    assert sec["count"] == base.count == len(sec["rows"])
    for row, K in zip(sec["rows"], base.K):
        terms = re.findall(r"([+-]?)\s*(?:([0-9.]+(?: \\cdot 10\^\{-?\d+\})?)\\, )?"
                           r"((?:m|h|I|f)_\{[a-z0-9]+\})", row["rhs"].replace("&\\quad", ""))
        assert len(terms) == np.count_nonzero(K)
        coeffs = sorted(abs(float(K[j])) for j in np.flatnonzero(K))
        shown = sorted(float(c.replace(" \\cdot 10^{", "e").rstrip("}")) if c else 1.0
                       for _, c, _ in terms)
        assert np.allclose(shown, coeffs, rtol=1e-5)
    assert sec["rows"][0]["lhs"].endswith("^{R}")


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
    pdf = compile_pdf(document(generator.read("planar2"), base_parameters=True), tmp_path)
    assert pdf.stat().st_size > 1000
