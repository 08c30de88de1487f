"""The streaming frame parser: bytes in, in-order events out, with absolute stream offsets.

Rules (``protocol.md``, "How readers should parse"): a frame is accepted only when its header,
length, tail and BCC all match; after any failed candidate the scan advances by ONE byte, so a
0x7B/0x7C/0x7D/0xFA/0xFC inside a payload never costs a good frame.  Every byte of the stream
ends up either in a good frame or in a stray run; a candidate whose header and tail fit but
whose BCC does not is reported as ``bad_checksum`` at its offset (its bytes are stray, or
belong to a good frame found inside it).

The scan is vectorised over whole chunks with numpy: candidates are found with two byte
comparisons, every BCC comes from one prefix-XOR array, and accepted frames are gathered into a
structured array per frame type.  The result does not depend on how the stream is chunked:
decisions that need bytes not yet seen are carried over to the next ``feed``.
"""
from __future__ import annotations

import bisect
from collections import deque
from dataclasses import dataclass, field
from typing import Iterator, Sequence, Union

import numpy as np

from .codec import decode, raw_values
from .fields import UPLINK_SPECS, FrameSpec, decoding_spec

BytesLike = Union[bytes, bytearray, memoryview, np.ndarray]

# Stray runs are cut into pieces of at most this many bytes, counted from the run's start, so
# a port at the wrong baud rate (an endless stray run) costs bounded memory and still shows.
DEFAULT_MAX_STRAY_RUN = 4096


@dataclass(frozen=True)
class Frame:
    """One good frame."""

    spec: FrameSpec
    offset: int
    data: bytes

    kind = "frame"

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def table(self) -> FrameSpec:
        """The field table its bytes are read with: ``spec``, or for a command the one of its
        mode (``spec`` stays the type it was framed as)."""
        return decoding_spec(self.spec, self.data)

    def values(self) -> dict[str, int | float]:
        """SI values of the exported fields."""
        return decode(self.table, self.data, validate=False)

    def raw(self) -> dict[str, int]:
        return raw_values(self.table, self.data)


@dataclass(frozen=True)
class BadChecksum:
    """A candidate whose header, length and tail fit but whose BCC does not."""

    spec: FrameSpec
    offset: int
    data: bytes  # the candidate's bytes, ``spec.length`` of them
    expected: int  # the XOR of the candidate's bytes before the BCC
    actual: int  # the BCC byte it carries

    kind = "bad_checksum"


@dataclass(frozen=True)
class Stray:
    """A run of bytes that belongs to no good frame (boot text, noise, broken frames)."""

    offset: int
    data: bytes

    kind = "stray"

    @property
    def length(self) -> int:
        return len(self.data)


Event = Union[Frame, BadChecksum, Stray]


@dataclass
class FrameBlock:
    """The good frames of one type from one batch, as arrays (one row per frame)."""

    spec: FrameSpec
    offsets: np.ndarray  # int64 absolute stream offsets, ascending
    raw: np.ndarray  # structured, exactly ``spec.dtype`` (big-endian, the wire layout)

    def __len__(self) -> int:
        return int(self.offsets.size)

    @classmethod
    def concat(cls, spec: FrameSpec, blocks: Sequence["FrameBlock"]) -> "FrameBlock":
        """One block from several of the same type, in the order given."""
        if not blocks:
            return cls(spec, np.empty(0, dtype=np.int64), np.empty(0, dtype=spec.dtype))
        # concatenate would turn the big-endian fields native; astype keeps the wire layout
        raw = np.concatenate([b.raw for b in blocks]).astype(spec.dtype)
        return cls(spec, np.concatenate([b.offsets for b in blocks]), raw)

    def si(self, name: str) -> np.ndarray:
        """One field for every frame, in SI units (float64) or as integers."""
        f = self.spec.field(name)
        col = self.raw[name]
        return col / f.divisor if f.scaled else col.astype(np.int64)

    def si_rows(self, names: Sequence[str]) -> np.ndarray:
        """Several fields for every frame as one float64 array, a row per field (SI units, or
        the integers as floats): what ``si`` gives, without an array per field."""
        out = np.empty((len(names), len(self)))
        for row, name in zip(out, names):
            f = self.spec.field(name)
            if f.scaled:
                np.divide(self.raw[name], f.divisor, out=row)
            else:
                row[:] = self.raw[name]
        return out

    def frames(self) -> Iterator[Frame]:
        data = self.raw.tobytes()
        n = self.spec.length
        for i, off in enumerate(self.offsets.tolist()):
            yield Frame(self.spec, off, data[i * n:(i + 1) * n])


@dataclass
class ParseBatch:
    """What one ``feed`` or ``flush`` produced.  Every event of a batch comes after every
    event of the batches before it."""

    blocks: dict[str, FrameBlock]
    bad: list[BadChecksum] = field(default_factory=list)
    stray: list[Stray] = field(default_factory=list)

    @property
    def frame_count(self) -> int:
        return sum(len(b) for b in self.blocks.values())

    def __bool__(self) -> bool:
        return bool(self.frame_count or self.bad or self.stray)

    def events(self) -> list[Event]:
        """All events in stream order.  At one offset a stray run comes before the
        bad-checksum candidate that starts it."""
        keyed: list[tuple[int, int, Event]] = [(s.offset, 0, s) for s in self.stray]
        keyed += [(b.offset, 1, b) for b in self.bad]
        for block in self.blocks.values():
            keyed += [(f.offset, 2, f) for f in block.frames()]
        keyed.sort(key=lambda t: (t[0], t[1]))
        return [e for _, _, e in keyed]


class StreamParser:
    """Feed chunks of any size; get every good frame, every bad-checksum candidate and every
    stray run, in stream order, with absolute offsets.  Not thread-safe: one owner."""

    def __init__(self, specs: Sequence[FrameSpec] = UPLINK_SPECS,
                 max_stray_run: int = DEFAULT_MAX_STRAY_RUN) -> None:
        if len({s.header for s in specs}) != len(specs):
            raise ValueError("frame types sharing a parser need distinct header bytes")
        if max_stray_run < 1:
            raise ValueError("max_stray_run must be at least 1")
        self.specs = tuple(specs)
        self.max_stray_run = max_stray_run
        self._lengths = np.array([s.length for s in self.specs], dtype=np.int64)
        self._windows = [np.arange(s.length, dtype=np.int64) for s in self.specs]
        self._empty = {s.name: (np.empty(0, dtype=np.int64), np.empty(0, dtype=s.dtype))
                       for s in self.specs}
        self.reset()

    # -- state -----------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget everything, counters included (a new stream)."""
        self._carry = np.empty(0, dtype=np.uint8)
        self._base = 0  # absolute offset of self._carry[0]
        self._pending = bytearray()  # the stray run still open at the end of what was decided
        self._pending_offset = 0
        self._pending_bad: deque[BadChecksum] = deque()
        self.bytes_in = 0
        self.frames = {s.name: 0 for s in self.specs}
        self.bad_checksum = {s.name: 0 for s in self.specs}
        self.stray_bytes = 0

    @property
    def offset(self) -> int:
        """Absolute offset of the next byte to be fed."""
        return self.bytes_in

    @property
    def holding(self) -> bool:
        """True while bytes wait for a decision (an unfinished frame or an open stray run);
        ``flush()`` decides them, e.g. when the line goes quiet."""
        return bool(self._carry.size or self._pending or self._pending_bad)

    def summary(self) -> dict:
        return {
            "kind": "summary",
            "bytes": self.bytes_in,
            "frames": dict(self.frames),
            "bad_checksum": sum(self.bad_checksum.values()),
            "stray_bytes": self.stray_bytes,
        }

    # -- feeding ---------------------------------------------------------------------------

    def feed(self, chunk: BytesLike) -> ParseBatch:
        """Parse the next chunk.  Decisions that need later bytes wait for the next call."""
        new = _as_u8(chunk)
        self.bytes_in += new.size
        buf = np.concatenate((self._carry, new)) if self._carry.size else new
        return self._run(buf, final=False)

    def flush(self) -> ParseBatch:
        """End of stream: whatever is still undecided is decided now (an incomplete frame is
        stray), and the open stray run is emitted."""
        batch = self._run(self._carry, final=True)
        self._close_pending(batch)
        return batch

    def parse(self, data: BytesLike) -> ParseBatch:
        """Convenience: feed one whole stream and flush it; events of both in one batch."""
        first = self.feed(data)
        last = self.flush()
        for name, block in last.blocks.items():
            if len(block):
                first.blocks[name] = FrameBlock.concat(block.spec, [first.blocks[name], block])
        first.bad += last.bad
        first.stray += last.stray
        return first

    # -- the scan --------------------------------------------------------------------------

    def _run(self, a: np.ndarray, final: bool) -> ParseBatch:
        n = a.size
        base = self._base
        batch = ParseBatch({s.name: FrameBlock(s, *self._empty[s.name]) for s in self.specs})
        if n == 0:
            return batch

        # prefix XOR: the BCC over a[i:j] is px[j] ^ px[i]
        px = np.empty(n + 1, dtype=np.uint8)
        px[0] = 0
        np.bitwise_xor.accumulate(a, out=px[1:])

        good_starts, good_kinds = [], []
        bad_found = []  # (starts, kind, expected, actual)
        for k, spec in enumerate(self.specs):
            ln = spec.length
            if n < ln:
                continue
            m = n - ln + 1
            cand = np.flatnonzero((a[:m] == spec.header) & (a[ln - 1:] == spec.tail))
            if cand.size == 0:
                continue
            expected = px[cand + (ln - 2)] ^ px[cand]
            actual = a[cand + (ln - 2)]
            ok = expected == actual
            if ok.all():
                good_starts.append(cand)
            else:
                good_starts.append(cand[ok])
                nok = ~ok
                bad_found.append((cand[nok], k, expected[nok], actual[nok]))
            good_kinds.append(np.full(good_starts[-1].size, k, dtype=np.int64))

        starts, kinds = _merge_sorted(good_starts, good_kinds)
        ends = starts + self._lengths[kinds]
        if starts.size > 1 and not bool(np.all(starts[1:] >= ends[:-1])):
            keep = _greedy_non_overlapping(starts, ends)
            starts, kinds, ends = starts[keep], kinds[keep], ends[keep]

        # The scan stops at the first position it reaches that may start a frame whose end
        # has not arrived yet; everything from there on waits for more bytes.
        stop = n
        if not final:
            undecided = []
            for spec in self.specs:
                lo = max(0, n - spec.length + 1)
                undecided.append(lo + np.flatnonzero(a[lo:] == spec.header))
            for u in sorted(np.concatenate(undecided).tolist()):
                if not _covered(starts, ends, u):
                    stop = u
                    break

        # bad candidates the scan reaches (outside good frames), of which only those whose
        # whole span is stray are reported; one whose span reaches past the stop moves the
        # stop back to it, since a frame not decided yet may start inside it
        bad_events, stop = self._reported_bad(a, base, bad_found, starts, ends, stop)

        cut = int(np.searchsorted(starts, stop, side="left"))
        starts, kinds, ends = starts[:cut], kinds[:cut], ends[:cut]

        # good frames, gathered per type into structured arrays
        for k, spec in enumerate(self.specs):
            sel = starts[kinds == k] if len(self.specs) > 1 else starts
            if sel.size == 0:
                continue
            rows = a[sel[:, None] + self._windows[k]]  # (frames, length), a fresh copy
            raw = rows.view(spec.dtype).reshape(sel.size)
            batch.blocks[spec.name] = FrameBlock(spec, sel + base, raw)
            self.frames[spec.name] += int(sel.size)

        # stray runs: the gaps between good frames, up to the stop
        gap_lo = np.concatenate(([0], ends))
        gap_hi = np.concatenate((starts, [stop]))
        gaps = np.flatnonzero(gap_hi > gap_lo)
        if self._pending and starts.size and starts[0] == 0:
            self._close_pending(batch)  # this call begins with a frame: the open run ended
        bi = 0
        last_gap = starts.size  # index of the gap that runs up to the stop
        for g in gaps.tolist():
            lo, hi = int(gap_lo[g]), int(gap_hi[g])
            if not self._pending:
                self._pending_offset = base + lo
            self._pending += a[lo:hi].tobytes()
            while bi < len(bad_events) and bad_events[bi].offset < base + hi:
                self._pending_bad.append(bad_events[bi])
                bi += 1
            if g != last_gap:
                self._close_pending(batch)  # a good frame follows this gap
            else:
                self._emit_full_pieces(batch)

        self._carry = a[stop:].copy() if stop < n else np.empty(0, dtype=np.uint8)
        self._base = base + stop
        return batch

    def _reported_bad(self, a: np.ndarray, base: int, bad_found: list, starts: np.ndarray,
                      ends: np.ndarray, stop: int) -> tuple[list[BadChecksum], int]:
        """The bad-checksum candidates to report, in stream order, and the stop.

        A candidate is a bad frame only when every byte of it is stray: one that runs into a
        good frame is the remains of a broken frame whose last bytes are missing (the 0x7D at
        its tail position is a payload byte of the frame after it), and one that starts inside
        a reported candidate is part of that one.  So each reported candidate owns its whole
        span, and the log can show it whole, wherever its stray run is cut.
        """
        found = []
        for cand, k, expected, actual in bad_found:
            mask = cand < stop
            if starts.size:
                j = np.searchsorted(starts, cand, side="right") - 1
                mask &= ~((j >= 0) & (ends[np.maximum(j, 0)] > cand))  # inside a good frame
            if mask.any():
                found += zip(cand[mask].tolist(), [k] * int(mask.sum()),
                             expected[mask].tolist(), actual[mask].tolist())
        if not found:
            return [], stop
        found.sort()
        reported: list[BadChecksum] = []
        starts_list = starts.tolist()
        last_end = 0  # reported candidates end at or before the stop: nothing carries over
        for c, k, e, x in found:
            if c >= stop:
                break
            spec = self.specs[k]
            end = c + spec.length
            if c < last_end:
                continue  # inside the candidate before it
            if end > stop:
                stop = c  # a frame that starts at or after the stop may run into it
                break
            j = bisect.bisect_right(starts_list, c)
            if j < len(starts_list) and starts_list[j] < end:
                continue  # runs into a good frame: stray bytes, not a frame
            reported.append(BadChecksum(spec, base + c, a[c:end].tobytes(), e, x))
            last_end = end
        return reported, stop

    def _emit_piece(self, batch: ParseBatch, size: int) -> None:
        piece = Stray(self._pending_offset, bytes(self._pending[:size]))
        end = piece.offset + size
        batch.stray.append(piece)
        self.stray_bytes += size
        while self._pending_bad and self._pending_bad[0].offset < end:
            bad = self._pending_bad.popleft()
            batch.bad.append(bad)
            self.bad_checksum[bad.spec.name] += 1
        del self._pending[:size]
        self._pending_offset = end

    def _emit_full_pieces(self, batch: ParseBatch) -> None:
        while len(self._pending) >= self.max_stray_run:
            self._emit_piece(batch, self._piece_size(self.max_stray_run))

    def _piece_size(self, size: int) -> int:
        """A cut never splits a bad candidate: the piece ends before the one the cut would
        fall in (or, when that one starts the piece, after it), so the candidate and the
        stray bytes it is shown with travel in one piece and one batch."""
        cut = self._pending_offset + size
        for bad in self._pending_bad:
            if bad.offset >= cut:
                break
            end = bad.offset + len(bad.data)
            if end > cut:
                return bad.offset - self._pending_offset or end - self._pending_offset
        return size

    def _close_pending(self, batch: ParseBatch) -> None:
        self._emit_full_pieces(batch)
        if self._pending:
            self._emit_piece(batch, len(self._pending))


def _as_u8(chunk: BytesLike) -> np.ndarray:
    if isinstance(chunk, np.ndarray):
        return np.ascontiguousarray(chunk, dtype=np.uint8).ravel()
    return np.frombuffer(chunk, dtype=np.uint8)


def _merge_sorted(parts: list[np.ndarray], kinds: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    if not parts:
        return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    if len(parts) == 1:
        return parts[0].astype(np.int64, copy=False), kinds[0]
    starts = np.concatenate(parts).astype(np.int64, copy=False)
    kind = np.concatenate(kinds)
    order = np.argsort(starts, kind="stable")
    return starts[order], kind[order]


def _greedy_non_overlapping(starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Left to right, a good frame is taken unless it starts inside the last one taken:
    exactly what a byte-by-byte scan that jumps over each accepted frame does."""
    keep = np.zeros(starts.size, dtype=bool)
    last_end = -1
    for i, (s, e) in enumerate(zip(starts.tolist(), ends.tolist())):
        if s >= last_end:
            keep[i] = True
            last_end = e
    return keep


def _covered(starts: np.ndarray, ends: np.ndarray, pos: int) -> bool:
    j = int(np.searchsorted(starts, pos, side="right")) - 1
    return j >= 0 and int(ends[j]) > pos
