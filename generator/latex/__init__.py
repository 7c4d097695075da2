"""Stage 5: the derivation as a readable LaTeX document (and the LaTeX of one quantity).

The document follows the derivation of :mod:`generator.derive`: the description, the link
transforms and the tip pose, the Jacobian, each link's energies, M, the Christoffel symbols of
M, C, G and Jdot. What it prints are the derivation's own expressions; nothing is written by
hand. Two forms exist:

* closed form (arms of up to ``CLOSED_FORM_MAX_JOINTS`` joints): the straight-line program is
  substituted back, every entry is brought into a canonical trigonometric form (a Fourier
  polynomial in the joint angles, exact), collected by masses and factored. Planar arms with
  symbolic parameters are also shown in the textbook variables l_i, lc_i and I_i.
* program form (larger arms): the entries are printed as the program computes them, through
  named intermediate quantities (entries of link rotations R^(k), origins p^(k), joint axes
  z^(i), spatial velocities V^(k), ... and the program's anonymous x_k, renumbered).

Printing is SymPy's LaTeX printer (a subclass that rounds floats and writes s_1, c_{12});
symbol names in the derivation stay plain.

Modules, in the order the stage runs:

* ``context``: the derivation of one chain and the form (closed or program) it is shown in;
* ``quantities``: QUANTITIES and the displays of each, :func:`quantity_latex`;
* ``closed_form`` with ``fourier`` (the canonical trigonometric form), ``program_view``
  (named intermediates, Christoffel symbols through the program), ``textbook``, ``checks``;
* ``assemble``: :func:`derivation`, every section as SymPy expressions (``displays``);
* ``printer`` and ``layout``: expressions to LaTeX, equations to align* and flowing text;
  ``tables``: the description's tables;
* ``render``: :func:`document`, the template filled in; ``write``: :func:`write_document` and
  :func:`compile_pdf` (pdflatex).
"""

from __future__ import annotations

from .assemble import derivation
from .displays import Check, Derivation, Display, Equation
from .quantities import QUANTITIES, UnknownQuantityError, quantity_latex
from .render import document
from .write import compile_pdf, write_document

__all__ = ["QUANTITIES", "UnknownQuantityError", "quantity_latex", "derivation", "Derivation",
           "Display", "Equation", "Check", "document", "write_document", "compile_pdf"]
