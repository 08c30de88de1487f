"""The events of a capture as rows: the link's (the port opened, lost, back after a gap, closed,
DTR/RTS, markers) and the parser's (bad checksums, stray runs), each with its time, the byte
stream it sits in and where — what ``events.csv`` lists and the MCAP's ``/events`` carries as
foxglove.Log messages, from one place so the two say the same.  Qt-free.

Where: a parser event is at its own stream offset (the first byte of the bad frame or stray
run, ``bytes`` long) in the stream it was found in (``rx`` uplink, ``tx`` commands); a link
event is at the RX offset it happened at (the received bytes before it: where a gap sits
between the bytes before and after, as ``decode`` puts its gap line).  When: a parser event
at the time of the read that brought its last byte (as its frames' times), a link event at
its record's.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from .format import EVENT, RX, RecordIndex

# foxglove.LogLevel
DEBUG, INFO, WARNING, ERROR = 1, 2, 3, 4

# The capture's event names as event kinds; any other name is its own kind.  "reconnected"
# is the end of a gap: the link's Gap, its length in ``gap_s``, reported when the port came
# back (``decode`` prints it as a gap line and monitor --json as {"kind": "gap"}).
_KIND = {"reconnected": "gap"}
_LEVEL = {"lost": ERROR, "open_failed": ERROR, "gap": WARNING, "bad_checksum": WARNING,
          "stray": WARNING, "modem": DEBUG, "settings": DEBUG}
# the Log's "name": who said it
LINK, PARSER, MARKER = "link", "parser", "marker"


@dataclass(frozen=True)
class EventRow:
    mono_ns: int
    kind: str  # gap, lost, open, close, marker, bad_checksum, stray, modem, open_failed, ...
    stream: str  # "rx" | "tx": the byte stream ``offset`` counts
    offset: int
    length: int  # bytes of a bad frame or a stray run; 0 for the link's events
    text: str  # for people (a marker: its text as it was given)
    level: int  # foxglove.LogLevel
    source: str  # LINK, PARSER or MARKER


def rows(index: RecordIndex, rx0: int, faults: Iterable[tuple[int, str, object]]) -> list[EventRow]:
    """The events of one stretch of records, in time order: its EVENT records, each at the
    RX offset ``rx0`` (where the stretch starts in the RX stream) plus the bytes read before
    it, and ``faults``, the parser's (mono_ns, "rx" | "tx", BadChecksum | Stray)."""
    out: list[tuple[int, int, EventRow]] = []
    at = np.flatnonzero(index.kinds == EVENT)
    if at.size:
        rx_len = np.where(index.kinds == RX, index.lengths, 0)
        before = rx0 + np.concatenate(([0], np.cumsum(rx_len)))[at]  # RX bytes before each
        for i, offset in zip(at.tolist(), before.tolist()):
            out.append((int(index.mono_ns[i]), i, link_row(int(index.mono_ns[i]),
                                                           index.event(i), int(offset))))
    for n, (mono, stream, ev) in enumerate(faults):
        out.append((int(mono), len(index) + n, fault_row(int(mono), stream, ev)))
    out.sort(key=lambda item: item[:2])  # by time; at one time, records before faults
    return [row for _, _, row in out]


def link_row(mono_ns: int, event: dict, rx_offset: int) -> EventRow:
    name = str(event.get("event", ""))
    kind = _KIND.get(name, name) or "event"
    source = MARKER if kind == "marker" else LINK
    return EventRow(mono_ns, kind, "rx", rx_offset, 0, _link_text(kind, event),
                    _LEVEL.get(kind, INFO), source)


def fault_row(mono_ns: int, stream: str, ev) -> EventRow:
    if ev.kind == "bad_checksum":
        text = f"bad checksum: {ev.spec.name} frame carries BCC {ev.actual:02X}, " \
               f"its bytes give {ev.expected:02X}"
    else:
        n = len(ev.data)
        text = f"{n} stray byte{'s' if n != 1 else ''}"
    return EventRow(mono_ns, ev.kind, stream, int(ev.offset), len(ev.data), text,
                    _LEVEL[ev.kind], PARSER)


def _link_text(kind: str, ev: dict) -> str:
    def said(key: str, before: str = ": ") -> str:
        value = ev.get(key)
        return f"{before}{value}" if value not in (None, "") else ""

    if kind == "marker":
        return str(ev.get("text", ""))
    if kind == "open":
        baud = ev.get("baud")
        return "port open" + (said("device") or said("url")) + (f", {baud} baud" if baud else "")
    if kind == "close":
        return "port closed" + said("reason")
    if kind == "lost":
        return "port lost" + said("reason")
    if kind == "gap":
        gap = ev.get("gap_s")
        length = f"{gap:.3f} s" if isinstance(gap, (int, float)) and not isinstance(gap, bool) \
            else str(gap)
        return f"port back after a gap of {length}" + said("device")
    if kind == "open_failed":
        return "the port did not open" + said("reason")
    if kind == "modem":
        return f"{str(ev.get('line', '?')).upper()} {'on' if ev.get('on') else 'off'}"
    if kind == "recording":
        return "recording started" + said("device", ", the port already open: ")
    rest = {k: v for k, v in ev.items() if k != "event"}
    return kind + (" " + json.dumps(rest, ensure_ascii=False, default=str) if rest else "")


__all__ = ["DEBUG", "ERROR", "INFO", "WARNING", "EventRow", "fault_row", "link_row", "rows"]
