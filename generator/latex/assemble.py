"""The derivation: every section of the document, as SymPy expressions, with its checks."""

from __future__ import annotations

from ..description import Chain
from .checks import consistency_checks
from .context import build_context
from .displays import Derivation, Display
from .quantities import christoffel, quantity_displays
from .textbook import is_planar_textbook, textbook_displays


DOCUMENT_ORDER = ("transforms", "fk", "J", "energies", "M", "christoffel", "C", "G", "Jdot")


def derivation(chain: Chain, symbolic: bool = False) -> Derivation:
    """Everything :func:`document` shows, as SymPy expressions (tests compare them).

    symbolic: parameters as symbols (a_i, d_i, m_i, c_{ix}, I_{ixx}, g) instead of numbers.
    """
    ctx = build_context(chain, symbolic)
    shown: set = set()
    sections: dict[str, tuple[Display, ...]] = {}
    gamma: dict = {}
    for name in DOCUMENT_ORDER:
        if name == "christoffel":
            d, gamma = christoffel(ctx)
            shown.update(e.symbol for e in d.definitions + d.hidden)
            sections[name] = (d,)
        else:
            sections[name] = tuple(quantity_displays(ctx, shown, name))
    textbook: tuple[Display, ...] = ()
    names = dict(ctx.names)
    if is_planar_textbook(ctx):
        textbook, textbook_names = textbook_displays(ctx, sections)
        names.update(textbook_names)
    return Derivation(chain, symbolic, ctx.closed, ctx.dyn, names, sections, textbook,
                      tuple(consistency_checks(ctx, gamma)), dict(ctx.values))
