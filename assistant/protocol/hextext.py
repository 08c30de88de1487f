"""Hex text as people type and paste it: ``7B 00 9B``, ``7b,00,9b``, ``0x7B 0x00``, ``7B009B``,
and lines copied from the window's traffic pane (``12:00:01.250 RX 7B 00 … 7D  vx 0.155 m/s``).

Shared by the command line and the window's hex send box, so both accept and reject exactly
the same input with the same words.
"""
from __future__ import annotations

import re
from collections.abc import Collection

from ..messages import QT_TRANSLATE_NOOP, Message

_SEPARATORS = re.compile(r"[\s,]+")
_HEX_DIGITS = frozenset("0123456789abcdefABCDEF")
# Well-formed texts take a fast path: drop the 0x prefixes, let bytes.fromhex do the rest (it
# skips ASCII whitespace between bytes, so a token with an odd number of digits makes a pair
# straddle a space and fails).  Anything it refuses walks token by token, to name the mistake.
_PREFIX = re.compile(r"(?:^|(?<=[\s,]))0[xX]")
_LONELY_PREFIX = re.compile(r"(?:^|(?<=[\s,]))0[xX](?=[\s,]|$)")
# A line as the traffic pane copies it: an optional HH:MM:SS.mmm stamp, a tag (RX, TX, ?? for
# stray bytes, -- for a gap), then the bytes as spaced pairs and, after two spaces, a reading.
# Only the pairs are bytes.  No such line is plain hex: plain hex reads as it always did.
_PANE_LINE = re.compile(r"^[ \t]*(?:\d\d:\d\d:\d\d\.\d{3}[ \t]+)?(RX|TX|\?\?|--)(?=[ \t]|$)"
                        r"(?:[ \t]((?:[0-9A-Fa-f]{2} )*[0-9A-Fa-f]{2})(?=[ \t]{2}|[ \t]*$))?"
                        r"[^\n]*", re.MULTILINE)


class HexError(ValueError):
    """Malformed hex text.  ``column`` is the 1-based position of the problem in the text."""

    def __init__(self, message: str, column: int) -> None:
        super().__init__(message)
        self.message = message  # a translatable Message when raised here
        self.column = column


def _say(template: str, **args: object) -> Message:
    return Message("hex", template, **args)


def _where(text: str, index: int) -> Message:
    """'column C', or 'line L, column C' in a text of several lines (both 1-based)."""
    line = text.count("\n", 0, index)
    col = index - (text.rfind("\n", 0, index) + 1) + 1
    if "\n" in text:
        return _say(QT_TRANSLATE_NOOP("hex", "line {line}, column {column}"), line=line + 1,
                    column=col)
    return _say(QT_TRANSLATE_NOOP("hex", "column {column}"), column=col)


def _pane_bytes(text: str, tags: Collection[str] | None) -> str:
    """The text with each traffic-pane line blanked but for its byte pairs (all of a gap's
    line, or of a line whose tag is not in ``tags`` when given), so that a mistake's column
    stays true."""

    def keep(m: re.Match) -> str:
        line, lo = m.group(0), m.start()
        if m.group(1) == "--" or (tags is not None and m.group(1) not in tags):
            return " " * len(line)  # a gap, or a line not asked for
        if m.group(2) is None:  # no byte column: what follows the tag, for the walk to judge
            a = m.end(1) - lo
            return " " * a + line[a:]
        a, b = m.start(2) - lo, m.end(2) - lo
        return " " * a + line[a:b] + " " * (len(line) - b)

    return _PANE_LINE.sub(keep, text)


def parse_hex(text: str, tags: Collection[str] | None = None) -> bytes:
    """Bytes from hex text.  Tokens are separated by whitespace or commas; each may carry a
    ``0x`` prefix and hold one or more whole bytes.  Of lines copied from the traffic pane
    only the bytes count (only those of lines tagged one of ``tags``, e.g. ``("RX", "??")``
    for what was received, when given)."""
    text = _pane_bytes(text, tags)
    if not _LONELY_PREFIX.search(text):
        try:
            return bytes.fromhex(_PREFIX.sub("", text).replace(",", " "))
        except ValueError:
            pass  # a mistake, or a separator fromhex does not know (U+3000): walk the tokens
    return parse_hex_tokens(text, tags)


def parse_hex_tokens(text: str, tags: Collection[str] | None = None) -> bytes:
    """The same as ``parse_hex``, token by token: slower, and says where a mistake is."""
    text = _pane_bytes(text, tags)
    out = bytearray()
    pos = 0
    for match in _SEPARATORS.finditer(text + " "):
        token, start = text[pos:match.start()], pos
        pos = match.end()
        if not token:
            continue
        digits, col = token, start
        if digits[:2] in ("0x", "0X"):
            digits, col = digits[2:], start + 2
            if not digits:
                raise HexError(_say(QT_TRANSLATE_NOOP("hex", "'0x' at {where} has no digits after it"),
                                    where=_where(text, start)), start + 1)
        for i, ch in enumerate(digits):
            if ch not in _HEX_DIGITS:
                shown = repr(ch) if ch.isprintable() else f"U+{ord(ch):04X}"
                raise HexError(_say(QT_TRANSLATE_NOOP("hex", "{char} at {where} is not a hex digit"),
                                    char=shown, where=_where(text, col + i)), col + i + 1)
        if len(digits) % 2:
            shown = token if len(token) <= 16 else token[:12] + "…"
            raise HexError(_say(QT_TRANSLATE_NOOP(
                "hex", "'{token}' at {where} has an odd number of hex digits ({count}); write "
                       "each byte as two digits"),
                token=shown, where=_where(text, start), count=len(digits)), start + 1)
        out += bytes.fromhex(digits)
    return bytes(out)


def format_hex(data: bytes, sep: str = " ") -> str:
    """Spaced upper-case hex: ``7B 00 00 00 64``."""
    return data.hex(sep).upper() if data else ""
