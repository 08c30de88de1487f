"""What a person types in a send box, turned into the exact bytes that will go out.

Three ways to type: a WHEELTEC command frame (its BCC and tail appended, or checked when typed),
raw hex (sent exactly as typed) and text (with a line ending and an encoding).  Qt-free: the
window's send pane shows what these functions return, and anything else may reuse the rules.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from enum import Enum
from typing import Mapping

from ..messages import QT_TRANSLATE_NOOP, Message
from .annotate import format_si
from .codec import bcc, decode
from .fields import COMMAND, command_mode_spec, command_spec
from .hextext import HexError, parse_hex
from .hextext import _pane_bytes as pane_bytes  # what parse_hex reads of pane lines

# The same separators parse_hex splits on, so byte columns found here match its reading.
_SEPARATORS = re.compile(r"[\s,]+")
_HEX_DIGITS = frozenset("0123456789abcdefABCDEF")


class SendMode(Enum):
    """How the typed text is read."""

    FRAME = "frame"  # a WHEELTEC command frame; the BCC and tail are appended or checked
    HEX = "hex"  # any bytes, sent as typed
    TEXT = "text"  # characters, encoded, with a line ending


class LineEnding(Enum):
    """What is appended to a text entry.  The value is the characters appended."""

    NONE = ""
    LF = "\n"
    CR = "\r"
    CRLF = "\r\n"

    @property
    def label(self) -> str:
        return "none" if self is LineEnding.NONE else self.name


# Encodings a text entry may use: UTF-8, and GBK for the Chinese firmware printf texts.
ENCODINGS: tuple[str, ...] = ("utf-8", "gbk")


def _say(template: str, **args: object) -> Message:
    return Message("compose", template, **args)


class ComposeError(ValueError):
    """An entry that cannot be sent.  ``column`` (1-based, as in HexError) and ``width`` mark
    the typed characters at fault, when there are such; ``column`` is None otherwise (a
    frame of the wrong length has no single culprit)."""

    def __init__(self, message: str, column: int | None = None, width: int = 1) -> None:
        super().__init__(message)
        self.message = message
        self.column = column
        self.width = width


@dataclass(frozen=True)
class Composition:
    """The bytes an entry sends, and what a view needs to explain them."""

    data: bytes
    note: str = ""  # what was done to the typed bytes, e.g. "BCC 0x1F and tail 7D appended"
    added: range = range(0)  # indices into data of the bytes added automatically
    values: Mapping[str, int | float] | None = field(default=None, hash=False)  # a valid command

    @property
    def empty(self) -> bool:
        """Nothing typed: nothing to send, and nothing wrong either."""
        return not self.data

    def describe(self, lang: str = "en") -> str:
        """The meaning of a command frame ("vx 0.100 m/s, ..."), or "" for other bytes."""
        return describe_command(self.values, lang) if self.values is not None else ""


@dataclass(frozen=True)
class SendEntry:
    """What the person typed and how it is to be read: the unit kept in history and in saved
    quick-sends, so that re-using one restores the mode as well as the text."""

    mode: SendMode
    text: str
    ending: LineEnding = LineEnding.NONE  # text mode only
    encoding: str = "utf-8"  # text mode only

    def to_strings(self) -> dict[str, str]:
        """Plain strings, for settings files."""
        return {"mode": self.mode.value, "text": self.text, "ending": self.ending.name.lower(),
                "encoding": self.encoding}

    @classmethod
    def from_strings(cls, d: Mapping[str, object]) -> SendEntry:
        """The inverse of ``to_strings``; ValueError for anything it did not write."""
        try:
            mode = SendMode(str(d["mode"]))
            ending = LineEnding[str(d.get("ending", "none")).upper()]
        except (KeyError, ValueError) as e:
            raise ValueError(f"not a send entry: {dict(d)!r}") from e
        encoding = str(d.get("encoding", "utf-8"))
        if encoding not in ENCODINGS:
            raise ValueError(f"unknown encoding {encoding!r}")
        return cls(mode, str(d.get("text", "")), ending, encoding)


def compose(entry: SendEntry) -> Composition:
    """The bytes ``entry`` sends.  Raises ComposeError when it cannot be sent."""
    if entry.mode is SendMode.FRAME:
        return compose_frame(entry.text)
    if entry.mode is SendMode.HEX:
        return compose_hex(entry.text)
    return compose_text(entry.text, entry.ending, entry.encoding)


_BODY = COMMAND.bcc_index  # 9: the bytes a person types before the BCC
_TAIL = COMMAND.tail


def compose_frame(text: str) -> Composition:
    """A WHEELTEC command frame from its 9 leading bytes (BCC and tail appended) or from all
    11 (accepted only when the tail is 7D and the BCC is right)."""
    data = _parse(text)
    if not data:
        return Composition(b"")
    columns = byte_columns(text)
    if data[0] != COMMAND.header:
        raise ComposeError(_say(QT_TRANSLATE_NOOP(
            "compose", "a command frame starts with {header:02X}; you typed {byte:02X} at "
                       "column {column}"),
            header=COMMAND.header, byte=data[0], column=columns[0]), columns[0], 2)
    if len(data) == _BODY:
        check = bcc(data)
        frame = data + bytes([check, _TAIL])
        return Composition(frame, _say(QT_TRANSLATE_NOOP(
            "compose", "BCC 0x{bcc:02X} and tail {tail:02X} appended"), bcc=check, tail=_TAIL),
                           range(_BODY, COMMAND.length), decode(command_spec(frame), frame))
    if len(data) == COMMAND.length:
        if data[-1] != _TAIL:
            raise ComposeError(_say(QT_TRANSLATE_NOOP(
                "compose", "the tail must be {tail:02X}; you typed {byte:02X} at column {column}"),
                tail=_TAIL, byte=data[-1], column=columns[-1]), columns[-1], 2)
        check = bcc(data[:_BODY])
        if data[_BODY] != check:
            col = columns[_BODY]
            raise ComposeError(_say(QT_TRANSLATE_NOOP(
                "compose", "BCC 0x{typed:02X} at column {column} should be 0x{bcc:02X} (XOR of "
                           "bytes 0–8); type just 9 bytes to have it added"),
                typed=data[_BODY], column=col, bcc=check), col, 2)
        return Composition(data, _say(QT_TRANSLATE_NOOP(
            "compose", "BCC 0x{bcc:02X} and tail {tail:02X} checked"), bcc=check, tail=_TAIL),
                           range(0), decode(command_spec(data), data))
    raise ComposeError(_say(QT_TRANSLATE_NOOP(
        "compose", "a command frame is {body} bytes before its BCC (or {whole} with BCC and "
                   "tail); you typed {count}"),
        body=_BODY, whole=COMMAND.length, count=len(data)))


def compose_hex(text: str) -> Composition:
    """Any bytes, exactly as typed.  A valid command frame is still explained, and one that is
    almost valid gets a warning in the note: it is sent anyway, the chassis will drop it."""
    data = _parse(text)
    if not data:
        return Composition(b"")
    note = _say(QT_TRANSLATE_NOOP("compose", "sent exactly as typed"))
    values = None
    if len(data) == COMMAND.length and data[0] == COMMAND.header and data[-1] == _TAIL:
        check = bcc(data[:_BODY])
        if data[_BODY] == check:
            values = decode(command_spec(data), data)
        else:
            note = _say(QT_TRANSLATE_NOOP(
                "compose", "sent exactly as typed; as a command frame its BCC should be "
                           "0x{bcc:02X}, so the chassis will drop it"), bcc=check)
    return Composition(data, note, range(0), values)


def compose_text(text: str, ending: LineEnding = LineEnding.NONE,
                 encoding: str = "utf-8") -> Composition:
    """Characters in ``encoding`` with ``ending`` appended."""
    if encoding not in ENCODINGS:
        raise ValueError(f"unknown encoding {encoding!r}; use one of {', '.join(ENCODINGS)}")
    try:
        body = text.encode(encoding)
    except UnicodeEncodeError as e:
        ch = text[e.start]
        raise ComposeError(_say(QT_TRANSLATE_NOOP(
            "compose", "{char} (U+{code:04X}) at column {column} cannot be written in {encoding}"),
            char=repr(ch), code=ord(ch), column=e.start + 1, encoding=encoding.upper()),
            e.start + 1, e.end - e.start) from None
    tail = ending.value.encode("ascii")
    data = body + tail
    note = _say(QT_TRANSLATE_NOOP("compose", "{ending} appended"), ending=ending.label) if tail else ""
    return Composition(data, note, range(len(body), len(data)))


def describe_command(values: Mapping[str, int | float], lang: str = "en") -> str:
    """'vx 0.100 m/s, vy 0.000 m/s, vz 0.000 rad/s, mode 0 (velocity control), flag 0'; in
    Chinese wholly Chinese, with the field table's labels: 'X 轴速度 0.100 m/s，…，模式 0（速度控制），
    标志 0'.  The fields are those of the values' mode (``command_spec``): a mode-4 frame reads
    'mode 4 (RGB light: …), flag 1 (set colour), r 255, g 0, b 0'."""
    zh = lang.lower().startswith("zh")
    spec = command_mode_spec(values["mode"])
    # velocities first: they are what a person checks; mode and flag follow
    fields = sorted(spec.exported_fields, key=lambda f: f.group != "velocity")
    parts = []
    for f in fields:
        value = values[f.name]
        text = f"{f.label.get(lang) if zh else f.name} {format_si(f, value)}"
        meaning = "" if f.scaled else f.meaning(int(value), lang)
        if meaning:
            text += f"（{meaning}）" if zh else f" ({meaning})"
        parts.append(text)
    return ("，" if zh else ", ").join(parts)


def byte_columns(text: str) -> list[int]:
    """The 1-based column of the first digit of each byte in hex text that parse_hex accepts
    (of a line copied from the traffic pane, only its byte pairs count, as there)."""
    text = pane_bytes(text, None)
    columns = []
    pos = 0
    for match in _SEPARATORS.finditer(text + " "):
        start, token = pos, text[pos:match.start()]
        pos = match.end()
        if token[:2] in ("0x", "0X"):
            start, token = start + 2, token[2:]
        columns.extend(start + i + 1 for i in range(0, len(token) - 1, 2))
    return columns


def _parse(text: str) -> bytes:
    try:
        return parse_hex(text)
    except HexError as e:
        raise ComposeError(e.message, e.column, _token_width(text, e.column)) from None


def _token_width(text: str, column: int) -> int:
    """The characters a view should mark: a wrong character alone, else (odd digits, a bare
    0x) from ``column`` to the end of its token."""
    rest = text[column - 1:]
    if rest and rest[0] not in _HEX_DIGITS:
        return 1
    end = _SEPARATORS.search(rest)
    return max(1, end.start() if end else len(rest))


__all__ = ["ENCODINGS", "ComposeError", "Composition", "LineEnding", "SendEntry", "SendMode",
           "byte_columns", "compose", "compose_frame", "compose_hex", "compose_text",
           "describe_command"]
