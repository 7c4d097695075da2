"""The description as LaTeX: DH, joint, inertial and parameter tables, transforms as products of
elementary steps, and plain text escaped for LaTeX."""

from __future__ import annotations

import math
import unicodedata
from typing import Iterable, Sequence

import numpy as np
import sympy as sp

from ..description import Chain
from ..transforms import Step, quarter_turns, steps_matrix
from .printer import num_tex


def _angle_tex(x: float) -> str:
    k = quarter_turns(x)
    if k is None:
        return num_tex(x)
    return {0: "0", 1: r"\pi/2", -1: r"-\pi/2", 2: r"\pi", -2: r"-\pi"}.get(k, rf"{k}\pi/2")


def _step_value(s: Step, symbolic: bool) -> str:
    if s.kind[0] == "r":
        return _angle_tex(s.value)
    if symbolic and s.symbol and s.value != 0.0:
        return sp.latex(sp.Symbol(s.symbol))
    return num_tex(s.value)


def steps_tex(steps: Sequence[Step], symbolic: bool) -> str:
    kinds = {"t": "T", "r": "R"}
    return r"\,".join(f"{kinds[s.kind[0]]}_{s.kind[1]}({_step_value(s, symbolic)})" for s in steps)


def local_transform_tex(chain: Chain, symbolic: bool, k: int) -> str:
    j = chain.joints[k]
    q = f"q_{{{k + 1}}}"
    ax = tuple(j.axis)
    named = {(1.0, 0.0, 0.0): "x", (0.0, 1.0, 0.0): "y", (0.0, 0.0, 1.0): "z"}.get(ax)
    if named:
        motion = f"{'R' if j.kind == 'revolute' else 'T'}_{named}({q})"
    else:
        axis = ", ".join(num_tex(a) for a in ax)
        motion = f"{'R' if j.kind == 'revolute' else 'T'}_{{[{axis}]}}({q})"
    parts = [p for p in (steps_tex(j.origin, symbolic), motion, steps_tex(j.post, symbolic)) if p]
    return r"\,".join(parts)


def dh_table(ch: Chain, symbolic: bool) -> dict | None:
    """The DH rows of a DH chain, read back from its steps; None if they are not DH-shaped."""
    modified = ch.kind == "dh-modified"
    rows = []
    base: list[Step] = []
    for i, j in enumerate(ch.joints):
        rev = j.kind == "revolute"
        pre = (["rx", "tx"] if modified else []) + (["rz"] if rev else ["rz", "tz"])
        post = ([] if modified else ["tx", "rx"])
        post = (["tz"] + post) if rev else post
        origin = list(j.origin)
        dh: list[Step] = []
        limit = len(pre)
        while origin and limit > 0:
            kinds = pre[:limit]
            if origin[-1].kind not in kinds:
                break
            limit = len(kinds) - 1 - kinds[::-1].index(origin[-1].kind)
            dh.insert(0, origin.pop())
        if origin and i > 0:
            return None
        base = origin if i == 0 else base
        steps = dh + list(j.post)
        it = iter(post)
        if not all(any(s.kind == p for p in it) for s in j.post):
            return None
        val = {"a": "0", "alpha": "0", "d": "0", "theta": "0"}
        for s in steps:
            key = {"tx": "a", "rx": "alpha", "tz": "d", "rz": "theta"}[s.kind]
            val[key] = _step_value(s, symbolic)
        q = f"q_{{{i + 1}}}"
        if rev:
            val["theta"] = q if val["theta"] == "0" else f"{q} + {val['theta']}"
        else:
            val["d"] = q if val["d"] == "0" else f"{q} + {val['d']}"
        order = ("alpha", "a", "theta", "d") if modified else ("theta", "d", "a", "alpha")
        rows.append([str(i + 1), tex_text(j.name), j.kind] + [f"${val[k]}$" for k in order]
                    + [_limits_tex(j.lower, j.upper)])
    head = ([r"$\alpha_{i-1}$", "$a_{i-1}$", r"$\theta_i$", "$d_i$"] if modified
            else [r"$\theta_i$", "$d_i$", "$a_i$", r"$\alpha_i$"])
    return {"head": ["$i$", "joint", "type"] + head + ["limits"], "rows": rows, "spec": "rlllllll",
            "base": steps_tex(base, symbolic)}


def _limits_tex(lower: float, upper: float) -> str:
    if math.isinf(lower) and math.isinf(upper):
        return "--"
    return f"$[{num_tex(lower)}, {num_tex(upper)}]$"


def _rpy(R: np.ndarray) -> tuple[float, float, float]:
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if abs(math.cos(pitch)) < 1e-12:
        return math.atan2(-R[1, 2], R[1, 1]), pitch, 0.0
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


def _vec_tex(v: Iterable[float], angles: bool = False) -> str:
    f = _angle_tex if angles else num_tex
    return "$(" + ", ".join(f(float(x)) for x in v) + ")$"


def joint_table(chain: Chain) -> dict:
    rows = []
    for i, j in enumerate(chain.joints):
        T = steps_matrix(j.origin) @ steps_matrix(j.post)
        link = chain.link_names[i] if i < len(chain.link_names) else ""
        rows.append([str(i + 1), tex_text(j.name), j.kind, tex_text(link), _vec_tex(T[:3, 3]),
                     _vec_tex(_rpy(T[:3, :3]), angles=True), _vec_tex(j.axis), _limits_tex(j.lower, j.upper)])
    head = ["$i$", "joint", "type", "child link", "origin xyz [m]", "origin rpy [rad]", "axis", "limits"]
    return {"head": head, "rows": rows, "spec": "rlllllll"}


def inertial_table(chain: Chain, digits: int = 4) -> dict:
    rows = []
    for k, link in enumerate(chain.links):
        rows.append([str(k + 1)] + [f"${num_tex(v, digits)}$" for v in (link.mass,) + link.com + link.inertia])
    head = ["link", "$m$ [kg]", "$c_x$ [m]", "$c_y$", "$c_z$", "$I_{xx}$", "$I_{xy}$", "$I_{xz}$", "$I_{yy}$",
            "$I_{yz}$", "$I_{zz}$"]
    return {"head": head, "rows": rows, "spec": "r" + "l" * 10}


def parameter_table(values: dict[sp.Symbol, float], per_row: int = 4) -> list[str]:
    """Rows of ``symbol & value`` pairs, ``per_row`` pairs a row."""
    cells = [f"${sp.latex(s)}$ & ${num_tex(v)}$" for s, v in values.items()]
    cells += ["&"] * (-len(cells) % per_row)
    return [" & ".join(cells[k:k + per_row]) for k in range(0, len(cells), per_row)]


_TEX_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
                "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
                "^": r"\textasciicircum{}"}
# Accents pdflatex sets on any letter (NFD combining mark -> accent command), and letters that
# are commands of their own. Other characters outside ASCII are written as their code point.
_TEX_ACCENTS = {"\u0300": "`", "\u0301": "'", "\u0302": "^", "\u0303": "~", "\u0304": "=",
                "\u0306": "u", "\u0307": ".", "\u0308": '"', "\u030a": "r", "\u030b": "H",
                "\u030c": "v", "\u0327": "c"}
_TEX_LETTERS = {"ß": r"\ss{}", "æ": r"\ae{}", "Æ": r"\AE{}", "œ": r"\oe{}", "Œ": r"\OE{}",
                "ø": r"\o{}", "Ø": r"\O{}", "ł": r"\l{}", "Ł": r"\L{}", "å": r"\aa{}",
                "Å": r"\AA{}"}


def _tex_char(ch: str) -> str:
    """One character outside printable ASCII as text pdflatex sets with its default fonts: an
    accented Latin letter with its accent command, else ``[U+XXXX]`` (CJK, emoji, ...: pdflatex
    has no glyph for them, and an unset character stops it)."""
    if ch in _TEX_LETTERS:
        return _TEX_LETTERS[ch]
    base, *marks = unicodedata.normalize("NFD", ch)
    if " " < base <= "~" and base.isalpha() and marks and all(m in _TEX_ACCENTS for m in marks):
        out = base if base not in "ij" else "\\" + base   # dotless i, j under an accent
        for mark in marks:
            out = f"\\{_TEX_ACCENTS[mark]}{{{out}}}"
        return out
    if unicodedata.category(ch)[0] in "CZ":                  # control, format, separators
        return " "
    return f"[U+{ord(ch):04X}]"


def tex_text(text: str) -> str:
    """Plain text for LaTeX: the special characters escaped, and every character outside
    printable ASCII written so that pdflatex sets it (_tex_char); the result is ASCII. Text is
    composed first (NFC), so a decomposed e + U+0301 is the accented letter, not a code point."""
    text = unicodedata.normalize("NFC", text)
    return "".join(_TEX_SPECIAL.get(ch, ch) if " " <= ch <= "~" or ch == "\n" else _tex_char(ch)
                   for ch in text)
