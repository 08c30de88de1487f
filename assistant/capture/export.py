"""Exports of a capture: CSV (pandas, PlotJuggler), MCAP (Foxglove, PlotJuggler; written by
export_mcap.py from the stretches decoded here) and pcap (Wireshark), and the decoded reads
behind ``decode --file CAPTURE``.

Every value comes from the field tables and the one StreamParser: the RX bytes of a stretch of
records are fed as one chunk (the parser's result does not depend on chunking), and each frame
takes the time of the recorded read that completed it (its last byte).  Text is produced with
numpy from per-field tables of each raw value's decimal text (``repr`` of the same float that
``decode --json`` prints), so a CSV cell read back with ``float()`` is the decoded value.
"""
from __future__ import annotations

import csv
import io
import json
import os
import struct
import threading
from dataclasses import dataclass, field
from typing import Callable, Iterator, Sequence

import numpy as np

from ..messages import QT_TRANSLATE_NOOP, Message
from ..protocol import DOWNLINK_SPECS, UPLINK_SPECS, FrameBlock, ParseBatch, StreamParser
from ..protocol.fields import COMMAND, COMMAND_VARIANTS, Field, FrameSpec, command_mode_spec
from ..pathcheck import PathError, StagedFiles, check_output
from .events import EventRow, rows as event_rows
from .format import EVENT, RX, TX, Capture, CaptureError, Record, RecordIndex

FORMATS = ("csv", "mcap", "pcap")
# A line that went quiet this long with the parser holding bytes is flushed by the link
# (link.core.IDLE_FLUSH_S); a decoded capture does the same so that it reports what was seen.
IDLE_FLUSH_NS = 250_000_000


@dataclass
class ExportResult:
    paths: list[str]
    # what the files hold, per file or channel: a CSV file per frame type, but an MCAP channel
    # per part of a frame (one uplink frame is /wheeltec/odom, /wheeltec/imu and /wheeltec/power)
    frames: dict[str, int] = field(default_factory=dict)
    decoded: int = 0  # frames decoded from the capture, each counted once
    reads: int = 0
    messages: int = 0
    truncated: str = ""  # the reader's words when the capture was cut off
    damage: str = ""  # the reader's words for what it skipped (Capture.damage)

    @property
    def frame_count(self) -> int:
        """The frames exported (not the messages: see ``frames``)."""
        return self.decoded


class MissingDependency(CaptureError):
    pass


class ExportWriteFailed(CaptureError):
    """The output was opened but writing it failed part-way (a full disk): not bad input."""


# -- column names and text tables ---------------------------------------------------------------

_UNIT_SUFFIX = {"m/s": "m_s", "rad/s": "rad_s", "m/s²": "m_s2", "V": "v", "A": "a", "m": "m"}


def column_name(f: Field) -> str:
    """The CSV column of a field: its name, and its unit when it has one (``vx_m_s``)."""
    if not f.unit:
        return f.name
    suffix = _UNIT_SUFFIX.get(f.unit) or "".join(c if c.isalnum() else "_" for c in f.unit)
    return f"{f.name}_{suffix}"


def csv_fields(spec: FrameSpec) -> tuple[Field, ...]:
    """The fields of a frame type's CSV file: the exported ones, and the BCC where the table
    does not export it (a command's is derived from its values), so that every frame file
    has the ``bcc`` column the uplink's has."""
    fields = spec.exported_fields
    if any(f.kind == "bcc" for f in fields):
        return fields
    return fields + tuple(f for f in spec.fields if f.kind == "bcc")


def csv_columns(spec: FrameSpec) -> list[str]:
    return ["time_s", "t_rel_s", "offset"] + [column_name(f) for f in csv_fields(spec)]


# events.csv: one row per event of the link and the parser (events.py), in time order, with
# the frame files' time columns so that pandas joins them on time_s (merge_asof)
EVENT_COLUMNS = ("time_s", "t_rel_s", "kind", "dir", "offset", "bytes", "text")


_TABLE_KINDS = {"u8": (0, 256), "i16": (-32768, 65536), "u16": (0, 65536)}
_CELL = 24  # the longest repr of a float64 ("-2.2250738585072014e-308")


class _Texts:
    """The decoded text of the raw values of one field, each the ``repr`` of ``f.si(raw)``
    (what ``decode --json`` prints), NUL-padded to _CELL bytes; filled in as values occur
    (a capture holds few of a field's 65 536 values: making them all cost ~1 s a run)."""

    __slots__ = ("f", "lo", "table", "lengths", "filled", "width")

    def __init__(self, f: Field) -> None:
        self.f = f
        self.lo, count = _TABLE_KINDS.get(f.kind, (0, 256))
        self.table = np.zeros((count, _CELL), dtype=np.uint8)
        self.lengths = np.zeros(count, dtype=np.int64)
        self.filled = np.zeros(count, dtype=bool)
        self.width = 1

    def cells(self, raw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        idx = raw.astype(np.intp) - self.lo
        missing = idx[~self.filled[idx]]
        if missing.size:
            with _TABLES_LOCK:  # exports in two threads share the tables
                new = np.unique(missing)
                texts = [repr(self.f.si(r)).encode("ascii") for r in (new + self.lo).tolist()]
                arr = np.array(texts, dtype=f"S{_CELL}")
                self.table[new] = arr.view(np.uint8).reshape(new.size, _CELL)
                lens = np.char.str_len(arr).astype(np.int64)
                self.lengths[new] = lens
                self.width = max(self.width, int(lens.max()))
                self.filled[new] = True  # last: a value marked filled is complete
        return self.table[:, :self.width][idx], self.lengths[idx]


_TABLES: dict[int, tuple[Field, _Texts]] = {}
_TABLES_LOCK = threading.Lock()


def _texts(f: Field) -> _Texts:
    hit = _TABLES.get(id(f))
    if hit is not None and hit[0] is f:
        return hit[1]
    t = _Texts(f)
    _TABLES[id(f)] = (f, t)
    return t


_POW10 = 10 ** np.arange(19, dtype=np.int64)


# "0000".."9999" as ASCII rows, by arithmetic (a list of 10,000 lists took ~15 ms at import)
_QUADS = (np.arange(10000)[:, None] // np.array([1000, 100, 10, 1]) % 10
          + ord("0")).astype(np.uint8)


def _digits(a: np.ndarray, ndig: np.ndarray, width: int) -> np.ndarray:
    """The last ``width`` decimal digits of non-negative ``a``, right-aligned, as ASCII, with
    NUL where a number has fewer than ``ndig`` digits (the row join drops NUL bytes).  Four
    digits at a time from a table: a quarter of the divisions."""
    groups = -(-width // 4)
    quads = a[:, None] // _POW10[4 * np.arange(groups - 1, -1, -1)][None, :] % 10000
    out = _QUADS[quads].reshape(a.size, 4 * groups)[:, 4 * groups - width:]
    short = (ndig < width).nonzero()[0]  # often none: the times all have as many digits
    if short.size:
        out[short] *= np.arange(width)[None, :] >= (width - ndig[short])[:, None]
    return out


def _ndig(a: np.ndarray) -> np.ndarray:
    return np.maximum(1, np.searchsorted(_POW10, a, side="right"))


def _int_cells(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Decimal text of integers, NUL-padded on the left: (uint8 matrix, lengths)."""
    v = np.asarray(values, dtype=np.int64)
    if not v.size:
        return np.zeros((0, 1), np.uint8), np.zeros(0, np.int64)
    neg = v < 0
    a = np.abs(v)
    ndig = _ndig(a)
    width = int(ndig.max())
    digits = _digits(a, ndig, width)
    if not neg.any():
        return digits, ndig
    out = np.zeros((v.size, width + 1), dtype=np.uint8)
    out[:, 1:] = digits
    rows = neg.nonzero()[0]
    out[rows, width - ndig[rows]] = ord("-")
    return out, ndig + neg


def _fixed_cells(micro: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Non-negative microsecond counts as seconds with six decimals."""
    micro = np.maximum(np.asarray(micro, dtype=np.int64), 0)
    n = micro.size
    if not n:
        return np.zeros((0, 8), np.uint8), np.zeros(0, np.int64)
    ndig = np.maximum(7, _ndig(micro))  # at least "0" before the point
    width = int(ndig.max())
    digits = _digits(micro, ndig, width)
    out = np.empty((n, width + 1), dtype=np.uint8)
    out[:, :width - 6] = digits[:, :width - 6]
    out[:, width - 6] = ord(".")
    out[:, width - 5:] = digits[:, width - 6:]
    return out, ndig + 1


def _field_cells(block: FrameBlock, f: Field) -> tuple[np.ndarray, np.ndarray]:
    raw = block.raw[f.name]
    if f.kind in _TABLE_KINDS or f.kind in ("bcc", "const"):
        return _texts(f).cells(raw)
    raw = raw.astype(np.int64)
    if f.scaled:  # a u32 with a unit: not in any table today
        texts = np.array([repr(f.si(int(r))).encode() for r in raw.tolist()])
        return texts.view(np.uint8).reshape(raw.size, texts.dtype.itemsize), \
            np.char.str_len(texts).astype(np.int64)
    return _int_cells(raw)


def _join(cells: Sequence[tuple[np.ndarray, np.ndarray]], literals: Sequence[bytes]) -> tuple[bytes, np.ndarray]:
    """Rows of text: literals[0] cell0 literals[1] cell1 ... literals[-1]; returns the bytes
    and each row's length.  ``len(literals) == len(cells) + 1``.  The cells are laid side by
    side at their widest in one matrix, NUL-padded; ``bytes.translate`` then drops the NULs
    in one pass (text holds none), which is what a per-cell mask used to do at 4x the cost."""
    n = cells[0][0].shape[0] if cells else 0
    widths = [m.shape[1] for m, _ in cells]
    total = sum(widths) + sum(len(x) for x in literals)
    buf = np.zeros((n, total), dtype=np.uint8)
    pos = 0
    row_len = np.full(n, sum(len(x) for x in literals), dtype=np.int64)
    for i, lit in enumerate(literals):
        if lit:
            buf[:, pos:pos + len(lit)] = np.frombuffer(lit, dtype=np.uint8)
            pos += len(lit)
        if i < len(cells):
            m, lengths = cells[i]
            w = m.shape[1]
            buf[:, pos:pos + w] = m
            pos += w
            row_len += lengths
    return buf.tobytes().translate(None, b"\0"), row_len


# -- command frames by mode ----------------------------------------------------------------------
# A command's bytes 2-8 mean what its mode's table says (fields.command_spec).  An export writes
# each layout of columns to a table of its own (a CSV file, an MCAP channel): modes 0-2 share
# COMMAND's columns and so its table, which keeps the commanded velocities one series however
# the stream switched between plain and auto-recharge frames; docking speeds, lights, buzzer and
# unknown modes each get theirs, never a column another mode leaves empty.

def _columns_key(spec: FrameSpec) -> tuple:
    return tuple((f.name, f.kind, f.divisor, f.unit) for f in spec.exported_fields)


def _layouts() -> tuple[tuple[FrameSpec, ...], np.ndarray]:
    """The first table of each layout, in COMMAND_VARIANTS order (COMMAND first), and for
    byte 1 (the mode) the index of its layout among them.  Each table's key is made once (a
    key per mode and layout compared was ~20 ms of every start of the window)."""
    first: dict[tuple, int] = {}
    layouts: list[FrameSpec] = []
    for v in COMMAND_VARIANTS:
        if first.setdefault(_columns_key(v), len(layouts)) == len(layouts):
            layouts.append(v)
    keys: dict[int, int] = {}  # id of a mode's table -> its layout
    modes = []
    for m in range(256):
        spec = command_mode_spec(m)
        if id(spec) not in keys:
            keys[id(spec)] = first[_columns_key(spec)]
        modes.append(keys[id(spec)])
    return tuple(layouts), np.array(modes, dtype=np.int64)


COMMAND_LAYOUTS, _MODE_LAYOUT = _layouts()


def split_commands(block: FrameBlock) -> list[FrameBlock]:
    """A block of command frames as one block per layout of its frames' modes (each in stream
    order, its rows read through that layout's table); any other block as it is."""
    if block.spec is not COMMAND or not len(block):
        return [block]
    which = _MODE_LAYOUT[block.raw["mode"]]
    if not which.any():  # modes 0-2 only: COMMAND's table, the block as the parser made it
        return [block]
    out = []
    for k in np.unique(which).tolist():
        sel = which == k
        lay = COMMAND_LAYOUTS[k]
        raw = np.ascontiguousarray(block.raw[sel]).view(lay.dtype)
        out.append(FrameBlock(lay, block.offsets[sel], raw))
    return out


# -- the decoded stream of a capture -------------------------------------------------------------

@dataclass
class Stretch:
    """The records of one chunk of a capture, decoded: per frame type a FrameBlock with each
    frame's read time, plus the reads and events of the stretch."""

    index: RecordIndex
    blocks: dict[str, FrameBlock]
    times: dict[str, np.ndarray]  # mono_ns of each frame (the read that completed it)
    batches: list[ParseBatch]  # bad checksums and strays, RX and TX
    # (mono_ns, "rx" | "tx", BadChecksum | Stray), by time
    bad_times: list[tuple[int, str, object]]
    rx0: int = 0  # the RX stream offset of the stretch's first received byte
    tx0: int = 0  # and the TX one of its first written byte

    def events(self) -> list[EventRow]:
        """The link's and the parser's events of the stretch, in time order (events.py)."""
        return event_rows(self.index, self.rx0, self.bad_times)


class _Decoder:
    """Feeds the RX bytes of each stretch to the uplink parser and the TX bytes to the
    command parser, one chunk per stretch."""

    def __init__(self) -> None:
        self.up = StreamParser(UPLINK_SPECS)
        self.down = StreamParser(DOWNLINK_SPECS)
        # the stream offset and time of every read the parser has seen and not yet placed
        self._reads = {"up": (np.empty(0, np.int64), np.empty(0, np.int64)),
                       "down": (np.empty(0, np.int64), np.empty(0, np.int64))}

    def stretch(self, index: RecordIndex, final: bool = False) -> Stretch:
        blocks: dict[str, FrameBlock] = {}
        times: dict[str, np.ndarray] = {}
        others: list[tuple[int, str, object]] = []
        batches = []
        rx0, tx0 = self.up.offset, self.down.offset
        for side, kind, parser in (("up", RX, self.up), ("down", TX, self.down)):
            sel = index.kinds == kind
            starts, lengths, monos = index.starts[sel], index.lengths[sel], index.mono_ns[sel]
            data = _gather(index.data, starts, lengths)
            offs = parser.offset + np.concatenate(([0], np.cumsum(lengths)[:-1])) \
                if lengths.size else np.empty(0, np.int64)
            old_offs, old_monos = self._reads[side]
            read_offs = np.concatenate((old_offs, offs.astype(np.int64)))
            read_monos = np.concatenate((old_monos, monos))
            batch = parser.feed(data) if data.size else ParseBatch({s.name: FrameBlock.concat(s, []) for s in parser.specs})
            if final:
                tail = parser.flush()
                batch = _merge(batch, tail, parser.specs)
            batches.append(batch)

            def when(offsets: np.ndarray) -> np.ndarray:
                i = np.searchsorted(read_offs, offsets, side="right") - 1
                return read_monos[np.maximum(i, 0)] if read_monos.size else \
                    np.zeros(offsets.size, np.int64)

            for name, whole in batch.blocks.items():
                for block in split_commands(whole) if len(whole) else ():
                    blocks[block.spec.name] = block
                    times[block.spec.name] = when(block.offsets + block.spec.length - 1)
            stream = "rx" if kind == RX else "tx"
            for ev in batch.bad + batch.stray:
                end = ev.offset + len(ev.data) - 1
                others.append((int(when(np.array([end]))[0]), stream, ev))
            # keep only the reads that may still hold the start of an undecided frame
            keep = max(0, int(np.searchsorted(read_offs, parser._base, side="right")) - 1)
            self._reads[side] = (read_offs[keep:], read_monos[keep:])
        # by time, then as ParseBatch.events orders them (a stray run before the bad frame
        # it starts with)
        others.sort(key=lambda p: (p[0], p[1], p[2].offset, p[2].kind != "stray"))
        return Stretch(index, blocks, times, batches, others, rx0, tx0)


def _merge(a: ParseBatch, b: ParseBatch, specs) -> ParseBatch:
    for spec in specs:
        if len(b.blocks[spec.name]):
            a.blocks[spec.name] = FrameBlock.concat(spec, [a.blocks[spec.name], b.blocks[spec.name]])
    a.bad += b.bad
    a.stray += b.stray
    return a


def _gather(data: bytes, starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """The bytes of several records of one buffer, back to back: by one numpy index when the
    reads are small (one-byte reads: a slice each cost 10 us a read), else slices joined (a
    per-byte gather of big reads cost ~5x more)."""
    total = int(lengths.sum())
    if total == 0:
        return np.empty(0, np.uint8)
    src = np.frombuffer(data, dtype=np.uint8)
    if starts.size == 1:
        s = int(starts[0])
        return src[s:s + total]
    if total < 64 * starts.size:
        firsts = np.cumsum(lengths) - lengths  # where each read's bytes go in the result
        return src[np.repeat(starts - firsts, lengths) + np.arange(total)]
    view = memoryview(data)
    pieces = [view[s:e] for s, e in zip(starts.tolist(), (starts + lengths).tolist())]
    return np.frombuffer(b"".join(pieces), dtype=np.uint8)


def stretches(cap: Capture) -> Iterator[Stretch]:
    decoder = _Decoder()
    pending = None
    for index in cap.chunks():
        if pending is not None:
            yield decoder.stretch(pending)
        pending = index
    if pending is not None:
        yield decoder.stretch(pending, final=True)


def decoded_reads(cap: Capture, parser: StreamParser | None = None, *, commands: bool = False
                  ) -> Iterator[tuple[Record, float, ParseBatch | None]]:
    """Each record with its wall-clock time and, for the reads of the chosen direction, what
    the parser made of it, fed read by read as the link fed it live (so ``decode --json`` of a
    capture prints the objects ``monitor --json`` printed).  Lines that went quiet are
    flushed as the link flushes them; the end of the capture flushes the rest (batch of a
    record None = nothing to show)."""
    if parser is None:
        parser = StreamParser(DOWNLINK_SPECS if commands else UPLINK_SPECS)
    kind = TX if commands else RX
    last_ns = None
    for rec in cap.records():
        if rec.kind == kind:
            if last_ns is not None and parser.holding and rec.mono_ns - last_ns > IDLE_FLUSH_NS:
                yield Record(kind, last_ns + IDLE_FLUSH_NS, b""), \
                    cap.wall(last_ns + IDLE_FLUSH_NS), parser.flush()
            yield rec, cap.wall(rec.mono_ns), parser.feed(rec.data)
            last_ns = rec.mono_ns
        else:
            if rec.kind == EVENT and rec.event.get("event") in ("lost", "close") and parser.holding:
                yield Record(kind, rec.mono_ns, b""), cap.wall(rec.mono_ns), parser.flush()
            yield rec, cap.wall(rec.mono_ns), None
    if parser.holding:
        t_ns = last_ns if last_ns is not None else cap.mono0
        yield Record(kind, t_ns, b""), cap.wall(t_ns), parser.flush()


# -- CSV -----------------------------------------------------------------------------------------

def _csv_prefix(capture_path: str, out: str | None) -> str:
    stem = os.path.splitext(os.path.basename(capture_path))[0]
    if out is None:
        return os.path.join(os.path.dirname(os.path.abspath(capture_path)), stem)
    if os.path.isdir(out) or out.endswith(os.sep):
        return os.path.join(out, stem)
    return out[:-4] if out.lower().endswith(".csv") else out


def csv_paths(prefix: str) -> list[str]:
    """Every file a CSV export to ``prefix`` may write: one per frame table, and the events."""
    names = [spec.name for spec in UPLINK_SPECS] + [lay.name for lay in COMMAND_LAYOUTS]
    return [f"{prefix}.{name}.csv" for name in dict.fromkeys(names)] + [f"{prefix}.events.csv"]


def export_csv(cap: Capture, out: str | None = None) -> ExportResult:
    """One CSV per frame type that occurs: ``PREFIX.uplink.csv``, ``.recharge.csv``,
    ``.ultrasonic.csv``, ``.command.csv`` (TX, modes 0-2), and for command frames of other
    modes one per layout that occurs: ``.command_docking.csv``, ``.command_lights.csv``,
    ``.command_buzzer.csv``, ``.command_raw.csv`` (unknown modes; see COMMAND_LAYOUTS); and
    ``.events.csv`` (EVENT_COLUMNS) when anything happened: the port's events, markers, bad
    checksums and stray bytes.  ``out``: a prefix, or a folder."""
    prefix = _csv_prefix(cap.path, out)
    for path in csv_paths(prefix):  # refused before anything is read or written
        _checked_output(path, cap)
    files: dict[str, object] = {}
    result = ExportResult([])
    wall0_us = round(cap.wall0 * 1e6)
    with StagedFiles() as stage:
        for st in stretches(cap):
            result.reads += int((st.index.kinds != EVENT).sum())
            for name, block in st.blocks.items():
                spec = block.spec
                f = files.get(name)
                if f is None:
                    path = f"{prefix}.{name}.csv"
                    f = files[name] = _open_out(stage, path, cap)
                    result.paths.append(path)
                    _write(f, (",".join(csv_columns(spec)) + "\n").encode("ascii"), path)
                rel_us = (st.times[name] - cap.mono0) // 1000
                cells = [_fixed_cells(wall0_us + rel_us), _fixed_cells(rel_us),
                         _int_cells(block.offsets)]
                cells += [_field_cells(block, fl) for fl in csv_fields(spec)]
                text, _ = _join(cells, [b""] + [b","] * (len(cells) - 1) + [b"\n"])
                _write(f, text, path=f"{prefix}.{name}.csv")
                result.frames[name] = result.frames.get(name, 0) + len(block)
                result.decoded += len(block)
            events = st.events()
            if events:
                path = f"{prefix}.events.csv"
                f = files.get("events")
                if f is None:
                    f = files["events"] = _open_out(stage, path, cap)
                    result.paths.append(path)
                    _write(f, (",".join(EVENT_COLUMNS) + "\n").encode("ascii"), path)
                _write(f, _event_csv(events, wall0_us, cap.mono0), path)
    result.truncated, result.damage = cap.truncation, cap.damage
    return result


def _event_csv(events: Sequence[EventRow], wall0_us: int, mono0: int) -> bytes:
    """The rows of events.csv, the times made as the frame files' are (to the microsecond,
    so an event and the frames of its read have the same time_s)."""
    rel_us = (np.array([e.mono_ns for e in events], dtype=np.int64) - mono0) // 1000
    times = [_cell_texts(_fixed_cells(wall0_us + rel_us)), _cell_texts(_fixed_cells(rel_us))]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    for e, t, rel in zip(events, *times):
        w.writerow((t, rel, e.kind, e.stream, e.offset, e.length, e.text))
    return buf.getvalue().encode("utf-8")


def _cell_texts(cells: tuple[np.ndarray, np.ndarray]) -> list[str]:
    matrix, _ = cells
    return [row.tobytes().replace(b"\0", b"").decode("ascii") for row in matrix]


def _checked_output(path: str, cap: Capture) -> str:
    try:
        return check_output(path, "export", inputs=_protected(cap), null=True)
    except PathError as e:
        raise CaptureError(str(e)) from None


def _open_out(stage: StagedFiles, path: str, cap: Capture):
    """A temporary beside ``path``, renamed over it when the export has succeeded (never
    the capture being read: refused)."""
    try:
        return stage.open(path, "export", inputs=_protected(cap), null=True)
    except PathError as e:
        raise CaptureError(str(e)) from None


def _protected(cap: Capture) -> list[str]:
    """The files an export of ``cap`` must not write: the capture, and what else its caller
    named (``export(inputs=...)``: the capture a window replays while it exports another)."""
    return [cap.path, *getattr(cap, "protected", ())]


def _cannot_write(path: str, e: OSError) -> Message:
    return Message("capture", QT_TRANSLATE_NOOP("capture", "cannot write '{path}': {error}"),
                   path=path, error=e.strerror or str(e))


def _write(f, data: bytes, path: str) -> None:
    try:
        f.write(data)
    except OSError as e:
        raise ExportWriteFailed(_cannot_write(path, e)) from None


# -- pcap ----------------------------------------------------------------------------------------

LINKTYPE_RTAC_SERIAL = 250
PCAP_HEADER = struct.Struct("<IHHiIII")
# RTAC serial event types (Wireshark's packet-rtacser.c)
RTAC_STATUS_CHANGE, RTAC_TX, RTAC_RX, RTAC_DATA_LOST = 0x00, 0x01, 0x02, 0x05
# control-line bits of the same header
RTAC_CTS, RTAC_DCD, RTAC_DSR, RTAC_RTS, RTAC_DTR = 0x01, 0x02, 0x04, 0x08, 0x10
_PACKET = np.dtype([("ts_sec", "<u4"), ("ts_usec", "<u4"), ("incl", "<u4"), ("orig", "<u4"),
                    ("sec", ">u4"), ("usec", ">u4"), ("event", "u1"), ("lines", "u1"),
                    ("footer", ">u2")])  # the pcap record header, then RTAC's 12 bytes


@dataclass
class PcapResult(ExportResult):
    """What a pcap export wrote: a packet per read (RX), per write (TX) and per event."""

    rx: int = 0
    tx: int = 0
    events: int = 0

    @property
    def packets(self) -> int:
        return self.rx + self.tx + self.events

    def report(self) -> str:
        return (f"{self.packets} packets: {self.rx} reads, {self.tx} writes, "
                f"{self.events} events")


def pcap_event_payload(event: dict) -> bytes:
    """The payload of an event's packet: its JSON object, one line of UTF-8 (a marker's
    Chinese as it is, readable in Wireshark's byte pane)."""
    return json.dumps(event, ensure_ascii=False, separators=(",", ":")).encode("utf-8")


def export_pcap(cap: Capture, out: str | None = None) -> PcapResult:
    """One pcap packet per read and per write (LINKTYPE_RTAC_SERIAL: Wireshark shows each as
    serial TX or RX with its time and the DTR/RTS lines), and one per event of the capture,
    whose payload is the event's JSON object (``pcap_event_payload``): a DATA_LOST packet
    where the link was lost, a STATUS_CHANGE packet for every other event (open, close,
    reconnected, marker, settings, and a DTR/RTS change, whose control-line bits it
    carries).  The dissector (assistant/wireshark/wheeltec.lua) reads those payloads; other
    tools see the events as status changes with bytes, apart from the reads and writes
    (event types 0x02 and 0x01)."""
    path = out or os.path.splitext(cap.path)[0] + ".pcap"
    result = PcapResult([path])
    lines = (RTAC_DTR if cap.header.get("dtr") else 0) | (RTAC_RTS if cap.header.get("rts") else 0)
    wall0_us = round(cap.wall0 * 1e6)
    with StagedFiles() as stage:
        f = _open_out(stage, path, cap)
        _write(f, PCAP_HEADER.pack(0xA1B2C3D4, 2, 4, 0, 0, 0xFFFF, LINKTYPE_RTAC_SERIAL), path)
        for index in cap.chunks():
            kinds = index.kinds
            event_type = np.where(kinds == RX, RTAC_RX, RTAC_TX).astype(np.uint8)
            keep = kinds != EVENT
            lengths = index.lengths.copy()
            line_bits = np.full(kinds.size, lines, dtype=np.uint8)
            payloads: dict[int, bytes] = {}  # record -> its event's JSON
            for i in (kinds == EVENT).nonzero()[0].tolist():
                ev = index.event(i)
                if not ev:  # damaged: the reader has said so (Capture.damage)
                    continue
                name = ev.get("event")
                if name == "modem" and ev.get("line") in ("dtr", "rts"):
                    bit = RTAC_DTR if ev["line"] == "dtr" else RTAC_RTS
                    lines = (lines | bit) if ev.get("on") else (lines & ~bit)
                    line_bits[i:] = lines
                event_type[i] = RTAC_DATA_LOST if name == "lost" else RTAC_STATUS_CHANGE
                keep[i] = True
                payloads[i] = pcap_event_payload(ev)
                lengths[i] = len(payloads[i])
            sel = keep.nonzero()[0]
            n = sel.size
            if n == 0:
                continue
            lens = lengths[sel]
            micro = wall0_us + (index.mono_ns[sel] - cap.mono0) // 1000
            hdr = np.zeros(n, dtype=_PACKET)
            hdr["ts_sec"] = hdr["sec"] = micro // 1_000_000
            hdr["ts_usec"] = hdr["usec"] = micro % 1_000_000
            hdr["incl"] = hdr["orig"] = lens + 12
            hdr["event"] = event_type[sel]
            hdr["lines"] = line_bits[sel]
            _write(f, _packets(hdr, index, sel, lens, payloads), path)
            result.rx += int((kinds == RX).sum())
            result.tx += int((kinds == TX).sum())
            result.events += len(payloads)
    result.reads = result.rx + result.tx
    result.messages = result.packets
    result.truncated, result.damage = cap.truncation, cap.damage
    return result


def _packets(hdr: np.ndarray, index: RecordIndex, sel: np.ndarray, lens: np.ndarray,
             payloads: dict[int, bytes]) -> bytes:
    """The packets of records ``sel``: the reads' and writes' bytes from the chunk, moved by
    ``_interleave`` a run of them at a time; each event's packet with its JSON between runs."""
    src = np.frombuffer(index.data, dtype=np.uint8)
    if not payloads:
        return _interleave(hdr, src, index.starts[sel], lens)
    pieces, run = [], 0
    for j in np.flatnonzero(index.kinds[sel] == EVENT).tolist():
        if j > run:
            pieces.append(_interleave(hdr[run:j], src, index.starts[sel[run:j]], lens[run:j]))
        pieces.append(hdr[j:j + 1].tobytes() + payloads[int(sel[j])])
        run = j + 1
    if run < sel.size:
        pieces.append(_interleave(hdr[run:], src, index.starts[sel[run:]], lens[run:]))
    return b"".join(pieces)


def _interleave(heads: np.ndarray, src: np.ndarray, starts: np.ndarray, lengths: np.ndarray) -> bytes:
    """head 0, src[starts[0]:+lengths[0]], head 1, ...: the bytes are moved by numpy in a
    few passes through masks built with ``np.repeat`` from runs (no Python step per packet,
    no per-byte index: both cost more than the copy)."""
    n, size = heads.size, heads.dtype.itemsize
    total = int(lengths.sum())
    out = np.empty(n * size + total, dtype=np.uint8)
    runs = np.empty(2 * n, dtype=np.int64)  # head, payload, head, payload ...
    runs[0::2] = size
    runs[1::2] = lengths
    is_head = np.repeat(np.tile(np.array([True, False]), n), runs)
    out[is_head] = heads.view(np.uint8).reshape(-1)
    if total:
        # the source as runs too: skipped up to each payload, then the payload
        ends = starts + lengths
        gaps = np.empty(n, dtype=np.int64)
        gaps[0] = starts[0]
        gaps[1:] = starts[1:] - ends[:-1]
        runs[0::2] = gaps
        keep = np.repeat(np.tile(np.array([False, True]), n), runs)
        out[~is_head] = src[:int(ends[-1])][keep]
    return out.tobytes()


# -- MCAP ----------------------------------------------------------------------------------------

def export_mcap(cap: Capture, out: str | None = None) -> ExportResult:
    """An MCAP file (capture/export_mcap.py, which reads this module's decoded stretches)."""
    from .export_mcap import export_mcap as write
    return write(cap, out)


# -- one entry point -------------------------------------------------------------------------------

EXPORTERS: dict[str, Callable[[Capture, str | None], ExportResult]] = {
    "csv": export_csv, "mcap": export_mcap, "pcap": export_pcap}


def export(path: str, to: str, out: str | None = None, *, inputs=()) -> ExportResult:
    """Export the capture at ``path`` to ``to`` (csv, mcap or pcap); CaptureError in one
    line for a file that is not a capture, one that cannot be written, a missing package.
    No output may be the capture, nor any of ``inputs`` (other files being read)."""
    if to not in EXPORTERS:
        raise CaptureError(f"cannot export to {to!r}: the formats are {', '.join(FORMATS)}")
    with Capture(path) as cap:
        cap.protected = [os.fspath(p) for p in inputs]
        try:
            if cap.multi:  # several ports: each exported as a capture of its own (split.py)
                from .split import export_streams
                return export_streams(cap, to, out, EXPORTERS[to])
            return EXPORTERS[to](cap, out)
        except OSError as e:  # closing a file on a full disk, say
            where = e.filename or out or "the export"
            raise ExportWriteFailed(_cannot_write(where, e)) from None
