"""A small, safe arithmetic grammar for numbers written as text in robot descriptions.

Roboticists write DH tables as ``alpha: -pi/2`` or ``a: 0.5*0.3``. Such text is parsed here by
a hand-written recursive-descent parser (never ``eval``, ``sympify`` or ``compile``)::

    expr   := term (("+" | "-") term)*
    term   := unary (("*" | "/") unary)*
    unary  := ("+" | "-") unary | atom
    atom   := NUMBER | "pi" | "(" expr ")"
    NUMBER := digits ["." [digits]] [exponent] | "." digits [exponent]
    exponent := ("e" | "E") ["+" | "-"] 1 to 3 digits

Anything else (other names, calls, attributes, ``**``, longer exponents, text longer than
:data:`MAX_LENGTH` characters, parentheses nested deeper than :data:`MAX_DEPTH`, division by
zero, a non-finite result) is refused with :class:`ArithmeticTextError`, whose message says why.
"""

from __future__ import annotations

import math
import re

MAX_LENGTH = 200     # characters of one number's text
MAX_DEPTH = 20       # nesting of parentheses and unary signs

_TOKEN = re.compile(r"\s*(?:(?P<num>(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z_]\w*)"
                    r"|(?P<op>\*\*|[-+*/()]))", re.ASCII)   # ASCII digits: not '١٢' or '１'
_EXPONENT = re.compile(r"[eE][+-]?(\d+)\Z", re.ASCII)


class ArithmeticTextError(ValueError):
    """Text that is not a number in the grammar of this module (the message says why)."""


def _tokens(text: str) -> list[tuple[str, str]]:
    out: list[tuple[str, str]] = []
    pos = 0
    while pos < len(text):
        if text[pos:].strip() == "":
            break
        m = _TOKEN.match(text, pos)
        if m is None:
            raise ArithmeticTextError(f"unexpected character {text[pos:].lstrip()[0]!r}")
        kind = m.lastgroup or ""
        value = m.group(kind)
        if kind == "name" and value != "pi":
            raise ArithmeticTextError(f"unknown name {value!r:.40} (the only name allowed is pi)")
        if kind == "op" and value == "**":
            raise ArithmeticTextError("powers (**) are not allowed")
        if kind == "num":
            exp = _EXPONENT.search(value)
            if exp and len(exp.group(1)) > 3:
                raise ArithmeticTextError(f"exponent of {value[:40]!r} has more than 3 digits")
        out.append((kind, value))
        pos = m.end()
    return out


class _Parser:
    def __init__(self, tokens: list[tuple[str, str]]) -> None:
        self.tokens, self.pos, self.depth = tokens, 0, 0

    def peek(self) -> str | None:
        return self.tokens[self.pos][1] if self.pos < len(self.tokens) else None

    def take(self) -> tuple[str, str]:
        if self.pos >= len(self.tokens):
            raise ArithmeticTextError("unexpected end of the expression")
        tok = self.tokens[self.pos]
        self.pos += 1
        return tok

    def expr(self) -> float:
        value = self.term()
        while self.peek() in ("+", "-"):
            op = self.take()[1]
            rhs = self.term()
            value = value + rhs if op == "+" else value - rhs
        return value

    def term(self) -> float:
        value = self.unary()
        while self.peek() in ("*", "/"):
            op = self.take()[1]
            rhs = self.unary()
            if op == "*":
                value = value * rhs
            elif rhs == 0.0:
                raise ArithmeticTextError("division by zero")
            else:
                value = value / rhs
        return value

    def unary(self) -> float:
        if self.peek() in ("+", "-"):
            op = self.take()[1]
            value = self.nested(self.unary)
            return -value if op == "-" else value
        return self.atom()

    def nested(self, rule):  # type: ignore[no-untyped-def]
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ArithmeticTextError(f"nested deeper than {MAX_DEPTH} levels")
        try:
            return rule()
        finally:
            self.depth -= 1

    def atom(self) -> float:
        kind, value = self.take()
        if kind == "num":
            return float(value)
        if kind == "name":
            return math.pi
        if value == "(":
            inner = self.nested(self.expr)
            if self.peek() != ")":
                raise ArithmeticTextError("expected ')'")
            self.take()
            return inner
        raise ArithmeticTextError(f"unexpected {value!r}")


def evaluate(text: str) -> float:
    """The value of ``text`` in the grammar above; raises ArithmeticTextError otherwise."""
    if len(text) > MAX_LENGTH:
        raise ArithmeticTextError(f"the text is {len(text)} characters long; at most {MAX_LENGTH}")
    tokens = _tokens(text)
    if not tokens:
        raise ArithmeticTextError("empty text")
    parser = _Parser(tokens)
    value = parser.expr()
    if parser.pos != len(tokens):
        raise ArithmeticTextError(f"unexpected {tokens[parser.pos][1]!r} "
                                  "(calls, attributes and names other than pi are not allowed)")
    if not math.isfinite(value):
        raise ArithmeticTextError("the value is not finite (overflow)")
    return value
