"""The traffic log: what the receive pane shows, one entry per frame, bad frame, stray run,
sent write or gap, with a cap so an 8-hour session costs what a 5-minute one does.

Qt-free.  The window drains the link on a timer and hands the items here; views ask for the
entries after the last sequence number they have shown, so pausing a view loses nothing that
is still inside the cap.
"""
from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

from ..protocol import COMMAND, ProtocolError, check_frame, command_spec
from ..protocol.fields import FrameSpec
from ..protocol.parser import BadChecksum, ParseBatch
from ..traffic import ArrivalTimes, Gap, Received, Sent, Traffic
from .telemetry import DEFAULT_BAUD

DEFAULT_CAPACITY = 5_000  # 4 min at 20 Hz, 10 s at the 480 frames/s line rate
# A read or a write reads the monotonic clock, then the wall clock, and the GIL (its 5 ms
# switch interval) or the scheduler may come between the two: an item's wall time may run a
# few ms ahead of the next one's.  A line that would go back by less than this is shown at the
# time of the line above; more is the wall clock set back, and shows.
WALL_JITTER_S = 1.0

FRAME, BAD, STRAY, SENT, GAP = "frame", "bad", "stray", "sent", "gap"


@dataclass(frozen=True, slots=True)
class LogEntry:
    seq: int  # 0, 1, 2 ... over the whole session
    kind: str  # FRAME, BAD, STRAY, SENT or GAP
    # Host wall-clock time: of the write; of a read's line, when its last byte reached the
    # host (the time of the read that brought it: measured, never spread at a pace).
    t: float
    offset: int  # received: stream offset of data[0]; sent: bytes sent before it
    data: bytes
    spec: FrameSpec | None = None  # frame; bad (the type it failed as); sent (a valid command)
    expected: int = -1  # bad: the BCC that would have been right
    note: str = ""  # sent: "command", "zero" or "raw"; gap: how long, in seconds

    @property
    def actual(self) -> int:
        """bad: the BCC that arrived (-1 when the entry does not hold it)."""
        if self.kind != BAD or self.spec is None or len(self.data) <= self.spec.bcc_index:
            return -1
        return self.data[self.spec.bcc_index]


def _sent_spec(data: bytes) -> FrameSpec | None:
    """The table a sent write is shown with: a valid command frame's, that of its mode."""
    if len(data) == COMMAND.length:
        try:
            check_frame(COMMAND, data)
        except ProtocolError:
            return None
        return command_spec(data)
    return None


class TrafficLog:
    """A bounded, append-only sequence of LogEntry."""

    def __init__(self, capacity: int = DEFAULT_CAPACITY) -> None:
        if capacity < 1:
            raise ValueError("capacity must be at least 1")
        self.capacity = capacity
        self._entries: deque[LogEntry] = deque(maxlen=capacity)
        self._next_seq = 0
        self._bytes_sent = 0
        self._last_t = -math.inf  # the wall time of the newest entry
        self.new_link(DEFAULT_BAUD)

    def new_link(self, baud: int) -> None:
        """A port is being opened at ``baud``: what is known of the old stream's reads goes."""
        if not baud > 0:
            raise ValueError(f"the baud rate must be positive, got {baud!r}")
        self._last_mono = -math.inf
        # A line the parser decides only later (a frame's start, an open stray run) is
        # stamped with the read its last byte came in.
        self._arrivals = ArrivalTimes()
        self.link_seq = self._next_seq  # the first entry of this link (views mark older ones)

    def __len__(self) -> int:
        return len(self._entries)

    @property
    def next_seq(self) -> int:
        """The sequence number the next entry will get."""
        return self._next_seq

    @property
    def first_seq(self) -> int:
        """The oldest sequence number still kept."""
        return self._entries[0].seq if self._entries else self._next_seq

    def clear(self) -> None:
        """Forget the kept entries; sequence numbers go on (views stay in step)."""
        self._entries.clear()

    def entries_since(self, seq: int) -> list[LogEntry]:
        """Entries with a sequence number >= seq that are still kept, oldest first."""
        if seq >= self._next_seq:
            return []
        start = max(0, seq - self.first_seq)
        n = len(self._entries)
        if start == 0:
            return list(self._entries)
        # deque has no slicing; walking from the newer end is cheaper when few are new
        out = []
        for i in range(n - 1, start - 1, -1):
            out.append(self._entries[i])
        out.reverse()
        return out

    def ingest(self, items: Iterable[Traffic]) -> int:
        """Log what the link reported; returns how many entries were added.  Entries that
        would fall out of the cap within the same call are numbered but never built, so a
        burst far beyond the cap costs little."""
        items = [(item, _Pieces(item.batch) if isinstance(item, Received) else None)
                 for item in items]
        sizes = [p.count if p is not None else 1 for _, p in items]
        skip = max(0, sum(sizes) - self.capacity)
        first = self._next_seq
        for (item, pieces), size in zip(items, sizes):
            if skip >= size:
                skip -= size
                self._next_seq += size
                if pieces is not None:
                    self._arrivals.add(item)
                elif isinstance(item, Sent):
                    self._bytes_sent += len(item.data)
                continue
            if pieces is not None:
                self._next_seq += skip
                # Never before the line above; kept in monotonic time, so that a wall clock
                # set back does not freeze the stamps until it has caught up.
                last = self._last_mono
                shown = pieces.last(size - skip)
                monos = self._arrivals.monos([offset + len(data)
                                              for _, offset, data, _, _ in shown], item).tolist()
                for (kind, offset, data, spec, expected), mono in zip(shown, monos):
                    mono = max(last, mono)
                    self._entries.append(LogEntry(self._next_seq, kind,
                                                  self._in_order(item.t + (mono - item.mono)),
                                                  offset, data, spec, expected))
                    self._next_seq += 1
                    last = mono
                self._last_mono = last
                self._arrivals.add(item)
            else:
                self._entries.append(self._entry(item))
                self._next_seq += 1
            skip = 0
        return self._next_seq - first

    def _entry(self, item: Sent | Gap) -> LogEntry:
        if isinstance(item, Sent):
            entry = LogEntry(self._next_seq, SENT, self._in_order(item.t), self._bytes_sent,
                             item.data, _sent_spec(item.data), note=item.kind)
            self._bytes_sent += len(item.data)
            return entry
        return LogEntry(self._next_seq, GAP, self._in_order(item.t_back), item.offset, b"",
                        note=f"{item.duration:.1f}")

    def _in_order(self, t: float) -> float:
        """``t``, or the time of the line above when it is behind that by a clock read's
        jitter (see WALL_JITTER_S)."""
        if self._last_t - WALL_JITTER_S < t < self._last_t:
            t = self._last_t
        self._last_t = t
        return t


class _Pieces:
    """The log lines of one parse batch, in stream order, counted without building them.

    A bad-checksum candidate is a line of its own and the stray bytes around it are stray
    lines, so every byte appears once.  The parser reports a candidate only when its whole
    span is stray, and never cuts a stray run inside one, so each candidate lies whole inside
    one stray run of the same batch.
    """

    def __init__(self, batch: ParseBatch) -> None:
        self.batch = batch
        self.other = _stray_and_bad(batch)  # few: built now
        self.count = batch.frame_count + len(self.other)

    def last(self, k: int) -> list[tuple]:
        """The last ``k`` lines: (kind, offset, data, spec, expected)."""
        if k <= 0:
            return []
        lines = self.other[-k:]
        for block in self.batch.blocks.values():
            n = len(block)
            if not n:
                continue
            lo = max(0, n - k)
            data = block.raw[lo:].tobytes()
            size = block.spec.length
            lines += [(FRAME, off, data[i * size:(i + 1) * size], block.spec, -1)
                      for i, off in enumerate(block.offsets[lo:].tolist())]
        lines.sort(key=lambda line: line[1])
        return lines[-k:]


def _stray_and_bad(batch: ParseBatch) -> list[tuple]:
    pieces: list[tuple] = []
    bad = sorted(batch.bad, key=lambda b: b.offset)
    bi = 0
    for event in sorted(batch.stray, key=lambda s: s.offset):
        start, end = event.offset, event.offset + event.length
        at = start
        while bi < len(bad) and bad[bi].offset < end:
            b: BadChecksum = bad[bi]
            bi += 1
            b_end = b.offset + len(b.data)
            if b.offset < at or b_end > end:
                # Not whole inside this run (the parser guarantees it is): its bytes stay
                # stray rather than make a line shorter than its frame.
                continue
            if b.offset > at:
                pieces.append((STRAY, at, event.data[at - start:b.offset - start], None, -1))
            pieces.append((BAD, b.offset, event.data[b.offset - start:b_end - start],
                           b.spec, b.expected))
            at = b_end
        if at < end:
            pieces.append((STRAY, at, event.data[at - start:], None, -1))
    return pieces
