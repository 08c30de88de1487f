"""The traffic floor: what a link hands on, read by read — the bytes that arrived (``Received``),
what was written (``Sent``), a lost stretch (``Gap``) — and when each byte arrived
(``ArrivalTimes``), and each parser event as the command lines print it (``event_json``).
Below the link, the capture files, the session and every view, so each of them reads traffic
without importing the link that makes it.  No Qt, no threads, no ports."""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from .protocol.parser import BadChecksum, Event, Frame, ParseBatch, Stray


@dataclass(frozen=True)
class Received:
    """One read: its bytes, the host time they arrived, where they sit in the stream and what
    the parser made of them (events may belong to bytes of an earlier read)."""
    t: float  # host wall-clock time, s
    mono: float  # host monotonic time, s
    offset: int  # stream offset of data[0]
    data: bytes
    batch: ParseBatch
    # When the bytes reached the host, read by read: (stream offset just past a read's last
    # byte, monotonic time of that read), ascending.  Empty: all of ``data`` at ``mono``.
    arrivals: tuple[tuple[int, float], ...] = ()

    def arrival_stamps(self) -> tuple[tuple[int, float], ...]:
        return self.arrivals or ((self.offset + len(self.data), self.mono),)


class ArrivalTimes:
    """When a stream's bytes reached the host: the time of the read that brought the byte
    just before a given offset, from the reads' stamps (``Received.arrival_stamps``).  Keeps
    the last reads too, for events the parser decides only later (a frame's start, an open
    stray run).  One thread."""

    def __init__(self, keep: int = 64) -> None:
        self._recent: deque[tuple[int, float]] = deque(maxlen=keep)

    def reset(self) -> None:
        self._recent.clear()

    def add(self, item: "Received") -> None:
        """Remember a read's stamps (call after looking up its own events)."""
        self._recent.extend(item.arrival_stamps())

    def mono(self, end: int, item: "Received") -> float:
        """The monotonic time the byte at ``end - 1`` arrived; ``item`` is the read being
        looked at, its stamps first, then the reads before it."""
        stamps = item.arrival_stamps()
        if end > item.offset:
            for read_end, mono in stamps:  # few: the reads of one hand-over
                if read_end >= end:
                    return mono
            return item.mono
        found = item.mono
        for read_end, mono in reversed(self._recent):
            if read_end < end:
                break
            found = mono
        return found

    def monos(self, ends, item: "Received") -> np.ndarray:
        """``mono`` of each of ``ends`` at once (a frame's end each, say).  A hand-over holds
        a read or more per frame: looked up one by one, a hand-over's frames cost its frames
        times its reads (288 x 120 at 480 frames/s, 0.6 s a hand-over)."""
        ends = np.asarray(ends, dtype=np.int64)
        stamps = item.arrival_stamps()
        read_ends = np.fromiter((e for e, _ in stamps), np.int64, len(stamps))
        monos = np.fromiter((m for _, m in stamps), np.float64, len(stamps))
        where = np.searchsorted(read_ends, ends, side="left")
        out = np.where(where < len(stamps), monos[np.minimum(where, len(stamps) - 1)],
                       item.mono)
        before = ends <= item.offset
        if before.any():  # a frame begun in an earlier read: that read's time, if kept
            recent = self._recent
            out[before] = [self.mono(int(end), item) for end in ends[before]] if recent \
                else item.mono
        return out

    def wall(self, end: int, item: "Received") -> float:
        """The same on the wall clock, from the read's own pair of clocks."""
        return item.t + (self.mono(end, item) - item.mono)


@dataclass(frozen=True)
class Sent:
    t: float
    mono: float
    data: bytes
    kind: str  # "command", "zero", "raw"


@dataclass(frozen=True)
class Gap:
    """The link was lost at ``t_lost`` and came back at ``t_back``; the stream offset is where
    the gap sits between the bytes before and after."""
    t_lost: float
    t_back: float
    offset: int

    @property
    def duration(self) -> float:
        return self.t_back - self.t_lost


Traffic = Received | Sent | Gap


# -- an event as the command lines print it -----------------------------------------------------

def event_end(event: Event) -> int:
    """The stream offset just past an event's last byte."""
    if isinstance(event, Stray):
        return event.offset + event.length
    return event.offset + len(event.data)


def event_json(event: Event) -> dict:
    """The JSON object of one event, as ``decode --json`` and ``monitor --json`` print it."""
    if isinstance(event, Frame):
        return {"kind": event.spec.name, "offset": event.offset, **event.values()}
    if isinstance(event, BadChecksum):
        return {"kind": "bad_checksum", "offset": event.offset, "frame": event.spec.name,
                "expected": event.expected, "actual": event.actual}
    if isinstance(event, Stray):
        return {"kind": "stray", "offset": event.offset, "length": event.length}
    raise TypeError(f"not an event: {event!r}")
