"""The document: the derivation printed into the LaTeX template (templates/derivation.tex.j2)."""

from __future__ import annotations

from pathlib import Path

import jinja2

from ..description import Chain
from .assemble import derivation
from .base_section import base_parameter_section
from .context import CLOSED_FORM_MAX_JOINTS
from .layout import display_equations, render_align, render_flow
from .printer import FLOAT_DIGITS, make_printer
from .tables import dh_table, inertial_table, joint_table, parameter_table, steps_tex, tex_text


TEMPLATES = Path(__file__).resolve().parent.parent / "templates"


def document(chain: Chain, symbolic: bool = False, base_parameters: bool = False) -> str:
    """The whole derivation document (.tex text) of ``chain``.

    base_parameters: add the section of the base parameters as regrouped expressions
    (base_section.py; one more derivation, about 2 s for 7 joints).
    """
    from .. import __version__
    der = derivation(chain, symbolic)
    pr = make_printer(der.names, der.dynamics.kinematics.q)
    render = render_align if der.closed else render_flow
    sections = {name: [{"title": d.title, "note": d.note, "body": render(display_equations(d, pr))}
                       for d in displays] for name, displays in der.sections.items()}
    textbook = [{"title": d.title, "body": render_align(display_equations(d, pr))} for d in der.textbook]
    n = chain.n
    dyn = der.dynamics
    context = {
        "robot": tex_text(chain.name),
        "version": __version__,
        "kind": chain.kind,
        "n": n,
        "symbolic": symbolic,
        "closed": der.closed,
        "source": tex_text(chain.source),
        "info": [(tex_text(k), tex_text(v)) for k, v in chain.info],
        "joint_names": ", ".join(tex_text(j) for j in chain.joint_names),
        "base_link": tex_text(chain.base_link),
        "tip_link": tex_text(chain.tip_link),
        "dh": dh_table(chain, symbolic) if chain.kind.startswith("dh") else None,
        "joints": joint_table(chain),
        "inertials": inertial_table(chain),
        "parameters": parameter_table(der.parameter_values),
        "gravity": "(" + ", ".join(pr.doprint(v) for v in dyn.gravity) + ")",
        "tool": steps_tex(chain.tool, symbolic),
        "sections": sections,
        "textbook": textbook,
        "checks": der.checks,
        "program_size": len(dyn.program),
        "closed_max": CLOSED_FORM_MAX_JOINTS,
        "digits": FLOAT_DIGITS,
        "base": base_parameter_section(chain) if base_parameters else None,
    }
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)), autoescape=False, keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined, block_start_string="<%", block_end_string="%>",
        variable_start_string="<<", variable_end_string=">>", comment_start_string="<#",
        comment_end_string="#>", trim_blocks=True, lstrip_blocks=True)
    return env.get_template("derivation.tex.j2").render(**context)
