"""Escapers for text that comes from outside (file names, paths, link and joint names, source and
licence strings) on its way into generated code. Nothing from a description reaches a generated
file except through one of these (LaTeX has its own, latex/tables.tex_text).

* Python: :func:`py_literal` gives an ASCII string literal (``ascii()``), :func:`py_comment` one
  comment line.
* C: :func:`c_string` gives a string literal, :func:`c_comment` text that is safe inside a
  ``/* ... */`` block comment: printable ASCII only, no ``*/`` or ``/*``, no trigraph ``??``, no
  line breaks (so no backslash-newline splice either).
* XML: :func:`xml_comment` gives text that is safe inside ``<!-- ... -->`` (attribute values go
  through xml.sax.saxutils.quoteattr).
* Markdown: :func:`markdown_text` gives inline text that renders as written (no markup, no
  HTML).
"""

from __future__ import annotations

import re

_NOT_PRINTABLE = re.compile(r"[^\x20-\x7e]")


def _hex_escapes(text: str) -> str:
    """Every character outside printable ASCII as \\xNN / \\uNNNN / \\UNNNNNNNN text."""
    def one(m: re.Match[str]) -> str:
        code = ord(m.group(0))
        if code < 0x100:
            return f"\\x{code:02x}"
        if code < 0x10000:
            return f"\\u{code:04x}"
        return f"\\U{code:08x}"
    return _NOT_PRINTABLE.sub(one, text)


def c_comment(text: object) -> str:
    """``text`` as one line that cannot end or nest a C block comment (printable ASCII)."""
    out = _hex_escapes(str(text))
    while "*/" in out or "/*" in out or "??" in out:
        out = out.replace("*/", "* /").replace("/*", "/ *").replace("??", "? ?")
    return out


def c_string(text: object) -> str:
    """A C string literal of ``text``: UTF-8 bytes, everything but printable ASCII as octal."""
    out = []
    for byte in str(text).encode("utf-8"):
        ch = chr(byte)
        if ch in '"\\':
            out.append("\\" + ch)
        elif 32 <= byte < 127 and ch != "?":      # "?" escaped: no trigraphs
            out.append(ch)
        else:
            out.append(f"\\{byte:03o}")
    return '"' + "".join(out) + '"'


def py_literal(value: object) -> str:
    """A Python literal of ``value`` in pure ASCII (``ascii()``: strings, numbers, lists)."""
    return ascii(value)


def py_comment(text: object) -> str:
    """``text`` as the body of one ``#`` comment line (printable ASCII, no line break)."""
    return _hex_escapes(str(text))


def xml_comment(text: object) -> str:
    """``text`` as the body of an XML comment: printable ASCII, no ``--`` (which XML forbids
    inside a comment) and no trailing ``-`` (which would run into the closing ``-->``)."""
    out = _hex_escapes(str(text))
    while "--" in out:
        out = out.replace("--", "- -")
    return out + " " if out.endswith("-") else out


_MARKDOWN_PUNCTUATION = re.compile(r"([!-/:-@\[-`{-~])")


def markdown_text(text: object) -> str:
    """``text`` as inline Markdown that renders literally: printable ASCII (other characters as
    \\xNN text, line breaks included), every ASCII punctuation character backslash-escaped
    (CommonMark allows it for each one), so no emphasis, link, code span or HTML tag."""
    return _MARKDOWN_PUNCTUATION.sub(r"\\\1", _hex_escapes(str(text)))
