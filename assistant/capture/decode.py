"""``decode --file CAPTURE``: the events of a capture's reads, each at the time of the read that
brought its last byte, as the link gave them live — found in bulk.

Read by read (a parser feed, an ArrivalTimes look-up and a rendering per record) a capture of
500 000 one-byte reads took 38 s.  Here the reads between two places where the link would
have acted (a line quiet for IDLE_FLUSH_NS with bytes held, a "lost" or "close" event: the
parser is flushed; a "reconnected" event: a gap line) are fed to the parser as one chunk (its
events do not depend on chunking), and each event's time is looked up among the reads' end
offsets with one ``searchsorted``.  A frame's text and JSON are put together from pieces kept
per field value, each piece cut from what ``render_event`` and ``event_json`` made of the
first frame that had that value, so the output is theirs, byte for byte.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Callable, Iterator

import numpy as np

from ..protocol import StreamParser
from ..protocol.annotate import render_event
from ..protocol.hextext import format_hex
from ..protocol.parser import Event, Frame, Stray
from .export import IDLE_FLUSH_NS, _gather
from .format import RX, TX, Capture, RecordIndex

_FLUSHING = ("lost", "close")  # the link flushes its parser when these happen


@dataclass(frozen=True)
class GapLine:
    """The link was lost and came back: ``decode`` says so where it happened."""

    t: float  # wall-clock time of the "reconnected" event
    offset: int  # the stream offset the gap sits at
    duration: float  # the event's gap_s


def event_end(event: Event) -> int:
    """The stream offset just past an event's last byte."""
    if isinstance(event, Stray):
        return event.offset + event.length
    return event.offset + len(event.data)


class _Reads:
    """The stream offset just past each read of the decoded direction, and its wall-clock
    time: only the reads an event not yet decided may still end in are kept."""

    def __init__(self) -> None:
        self.ends = np.empty(0, dtype=np.int64)
        self.walls = np.empty(0, dtype=np.float64)

    def add(self, ends: np.ndarray, walls: np.ndarray) -> None:
        self.ends = np.concatenate((self.ends, ends))
        self.walls = np.concatenate((self.walls, walls))

    def times(self, events: list[Event]) -> list[float]:
        """The wall-clock time of the read that brought each event's last byte."""
        ends = np.fromiter((event_end(e) for e in events), dtype=np.int64, count=len(events))
        at = np.searchsorted(self.ends, ends, side="left")
        return self.walls[np.minimum(at, self.ends.size - 1)].tolist()

    def keep_for(self, parser: StreamParser) -> None:
        """Forget the reads no event still to come can end in: each of those ends past the
        first byte the parser has not decided yet (the open stray run's, else its carried
        bytes'), so a read that ends at or before it is never looked up again."""
        first = parser._pending_offset if parser._pending else parser._base
        drop = int(np.searchsorted(self.ends, first, side="right"))
        if drop:
            self.ends, self.walls = self.ends[drop:], self.walls[drop:]


def decoded_events(cap: Capture, parser: StreamParser, *, commands: bool = False
                   ) -> Iterator[list[tuple[Event, float]] | GapLine]:
    """The capture decoded as the link decoded it live: lists of (event, wall-clock time) in
    stream order, and a GapLine where the link was lost and came back.  The reads of the
    other direction and the other events are passed over, as ``decode`` passes them."""
    kind = TX if commands else RX
    reads = _Reads()
    last_ns: int | None = None  # the time of the last read fed

    def flush(t_ns: int) -> list[tuple[Event, float]]:
        batch = parser.flush()
        events = batch.events()
        if not events:
            return []
        t_flush = cap.wall(t_ns)
        # as the link's ArrivalTimes gives it for an empty read at the flush: the flush's
        # clock plus how long before it the byte came (the same float, done the same way)
        timed = [(e, t_flush + (t - t_flush)) for e, t in zip(events, reads.times(events))]
        reads.keep_for(parser)
        return timed

    for index in cap.chunks():
        own = np.flatnonzero(index.kinds == kind)  # where the reads to decode are
        breaks = _breaks(index, own, last_ns)
        done = 0  # reads of ``own`` fed so far
        for b in breaks + [len(index)]:
            upto = int(np.searchsorted(own, b, side="left"))
            if upto > done:
                timed = _feed(cap, index, own[done:upto], parser, reads)
                if timed:
                    yield timed
                last_ns = int(index.mono_ns[own[upto - 1]])
                done = upto
            if b == len(index):
                break
            if index.kinds[b] == kind:  # the line was quiet before this read
                if parser.holding:
                    timed = flush(last_ns + IDLE_FLUSH_NS)
                    if timed:
                        yield timed
                continue
            event = index.event(b)
            mono = int(index.mono_ns[b])
            if event.get("event") in _FLUSHING:
                if parser.holding:
                    timed = flush(mono)
                    if timed:
                        yield timed
            else:  # reconnected
                yield GapLine(cap.wall(mono), parser.offset, float(event.get("gap_s", 0.0)))
    if parser.holding:
        timed = flush(last_ns if last_ns is not None else cap.mono0)
        if timed:
            yield timed


def _breaks(index: RecordIndex, own: np.ndarray, last_ns: int | None) -> list[int]:
    """Where in ``index`` the link would have acted between two reads: a read after the line
    was quiet for more than IDLE_FLUSH_NS, a "lost", "close" or "reconnected" event."""
    at = [i for i, ev in index.events.items()
          if ev.get("event") in _FLUSHING or ev.get("event") == "reconnected"]
    if own.size:
        monos = index.mono_ns[own]
        before = np.empty_like(monos)
        before[1:] = monos[:-1]
        before[0] = monos[0] if last_ns is None else last_ns  # the first read of all: none
        at += own[(monos - before) > IDLE_FLUSH_NS].tolist()
    return sorted(at)


def _feed(cap: Capture, index: RecordIndex, sel: np.ndarray, parser: StreamParser,
          reads: _Reads) -> list[tuple[Event, float]]:
    """Feed the reads ``sel`` of ``index`` as one chunk; their events with their times."""
    lengths = index.lengths[sel]
    reads.add(parser.offset + np.cumsum(lengths),
              cap.wall0 + (index.mono_ns[sel] - cap.mono0) / 1e9)  # what cap.wall() gives
    data = _gather(index.data, index.starts[sel], lengths)
    if not data.size:
        return []
    events = parser.feed(data).events()
    timed = list(zip(events, reads.times(events))) if events else []
    reads.keep_for(parser)
    return timed


# -- the lines ---------------------------------------------------------------------------------

class EventLines:
    """``decode``'s line for an event: ``render_event`` after the read's clock (text), or
    ``event_json`` with the time (JSON).  A good frame's line is joined from pieces kept per
    field value (its field's lines, its ``name=value``, its JSON member), each cut from the
    real rendering of the first frame that had that value; any other event, and any frame
    whose rendering does not cut as expected, is rendered as it is."""

    def __init__(self, as_json: bool, lang: str, explain: bool,
                 clock: Callable[[float], str], to_json: Callable[[Event], dict]) -> None:
        self.as_json, self.lang, self.explain = as_json, lang, explain
        self.clock, self.to_json = clock, to_json
        self._plans: dict[int, _Plan | None] = {}

    def line(self, event: Event, t: float) -> str:
        if isinstance(event, Frame):
            table = event.table
            plan = self._plans.get(id(table), False)
            if plan is False:
                plan = self._plans[id(table)] = _Plan.make(table, event, self)
            if plan is not None:
                text = plan.line(event, t, self)
                if text is not None:
                    return text
        return self.slow(event, t)

    def slow(self, event: Event, t: float) -> str:
        if self.as_json:
            return json.dumps(dict(self.to_json(event), t=round(t, 6)))
        return f"{self.clock(t)} {render_event(event, self.lang, explain=self.explain)}" \
            + ("" if not self.explain else "\n")


class _Plan:
    """The pieces of one field table's frames, per field and field bytes."""

    def __init__(self, table, fields) -> None:
        self.table = table
        self.fields = fields  # (offset, size) of each field whose pieces are kept
        self.pieces: list[dict[bytes, str]] = [{} for _ in fields]
        self.slots = [(p, o, o + n) for p, (o, n) in zip(self.pieces, fields)]
        self.label = ""  # explain: the head between "@offset " and the frame's hex
        self.json_heads: dict[str, str] = {}

    @classmethod
    def make(cls, table, event: Frame, lines: EventLines) -> "_Plan | None":
        if lines.as_json:
            names = [f.name for f in table.exported_fields]
            if {"kind", "offset", "t"} & set(names):
                return None  # dict(..., t=) would put t elsewhere: not cut into pieces
            fields = [(f.offset, f.size) for f in table.exported_fields]
        elif lines.explain:
            fields = [(f.offset, f.size) for f in table.fields]
        else:
            fields = [(f.offset, f.size) for f in table.fields if f.is_value and f.exported]
        # every piece depends on its own field's bytes only (a good frame's BCC line says
        # "ok", its header and tail are the constants; the label column is the table's)
        return cls(table, fields)

    def line(self, event: Frame, t: float, lines: EventLines) -> str | None:
        data = event.data
        try:
            got = [p[data[o:e]] for p, o, e in self.slots]
        except KeyError:
            if not self._learn(event, [data[o:e] for _, o, e in self.slots], lines):
                return None
            got = [p[data[o:e]] for p, o, e in self.slots]
        if lines.as_json:
            head = self.json_heads.get(event.spec.name)
            if head is None:
                head = self.json_heads[event.spec.name] = \
                    '{"kind": ' + json.dumps(event.spec.name) + ', "offset": '
            # json.dumps writes a finite float as float.__repr__, an int as str
            return f'{head}{event.offset}{"".join([", " + g for g in got])}, "t": ' \
                f'{float.__repr__(round(t, 6))}}}'
        if lines.explain:
            return (f"{lines.clock(t)} @{event.offset} {self.label}{format_hex(data)}\n"
                    + "\n".join(got) + "\n")
        return f"{lines.clock(t)} @{event.offset} {self.table.name} " + ", ".join(got)

    def _learn(self, event: Frame, keys: list[bytes], lines: EventLines) -> bool:
        """Cut the real rendering of ``event`` into its pieces; False when it does not cut
        as expected (then nothing is kept and the frame is rendered as it is)."""
        n = len(self.fields)
        if lines.as_json:
            obj = lines.to_json(event)
            items = list(obj.items())[2:]
            if len(items) != n or list(obj)[:2] != ["kind", "offset"]:
                return False
            pieces = [json.dumps(dict([item]))[1:-1] for item in items]
        else:
            text = render_event(event, lines.lang, explain=lines.explain)
            start = f"@{event.offset} "
            if not text.startswith(start):
                return False
            if lines.explain:
                rows = text.split("\n")
                hexed = format_hex(event.data)
                if len(rows) != 1 + 2 * n or not rows[0].endswith(hexed):
                    return False
                label = rows[0][len(start):len(rows[0]) - len(hexed)]
                if self.label and label != self.label:
                    return False
                self.label = label
                pieces = ["\n".join(rows[1 + 2 * i:3 + 2 * i]) for i in range(n)]
            else:
                head = start + self.table.name + " "
                if not text.startswith(head):
                    return False
                pieces = text[len(head):].split(", ") if n else []
                if len(pieces) != n:
                    return False
        for store, key, piece in zip(self.pieces, keys, pieces):
            store[key] = piece
        return True


__all__ = ["EventLines", "GapLine", "decoded_events", "event_end"]
