"""Exports of a capture: CSV (pandas, PlotJuggler), MCAP (Foxglove, PlotJuggler) and pcap
(Wireshark), and the decoded reads behind ``decode --file CAPTURE``.

Every value comes from the field tables and the one StreamParser: the RX bytes of a stretch of
records are fed as one chunk (the parser's result does not depend on chunking), and each frame
takes the time of the recorded read that completed it (its last byte).  Text is produced with
numpy from per-field tables of each raw value's decimal text (``repr`` of the same float that
``decode --json`` prints), so a CSV cell read back with ``float()`` is the decoded value.
"""
from __future__ import annotations

import base64
import json
import os
import struct
from dataclasses import dataclass, field
from typing import Callable, Iterator, Sequence

import numpy as np

from ..protocol import DOWNLINK_SPECS, UPLINK_SPECS, FrameBlock, ParseBatch, StreamParser
from ..protocol.fields import COMMAND, COMMAND_VARIANTS, Field, FrameSpec, command_mode_spec
from .format import EVENT, RX, TX, Capture, CaptureError, Record, RecordIndex

FORMATS = ("csv", "mcap", "pcap")
# A line that went quiet this long with the parser holding bytes is flushed by the link
# (link.core.IDLE_FLUSH_S); a decoded capture does the same so that it reports what was seen.
IDLE_FLUSH_NS = 250_000_000


@dataclass
class ExportResult:
    paths: list[str]
    frames: dict[str, int] = field(default_factory=dict)
    reads: int = 0
    messages: int = 0
    truncated: str = ""  # the reader's words when the capture was cut off

    @property
    def frame_count(self) -> int:
        return sum(self.frames.values())


class MissingDependency(CaptureError):
    pass


# -- column names and text tables ---------------------------------------------------------------

_UNIT_SUFFIX = {"m/s": "m_s", "rad/s": "rad_s", "m/s²": "m_s2", "V": "v", "A": "a", "m": "m"}


def column_name(f: Field) -> str:
    """The CSV column of a field: its name, and its unit when it has one (``vx_m_s``)."""
    if not f.unit:
        return f.name
    suffix = _UNIT_SUFFIX.get(f.unit) or "".join(c if c.isalnum() else "_" for c in f.unit)
    return f"{f.name}_{suffix}"


def csv_columns(spec: FrameSpec) -> list[str]:
    return ["time_s", "t_rel_s", "offset"] + [column_name(f) for f in spec.exported_fields]


_TABLE_KINDS = {"u8": (0, 256), "i16": (-32768, 65536), "u16": (0, 65536)}


_TABLES: dict[int, tuple[Field, tuple[np.ndarray, np.ndarray, int]]] = {}


def _value_table(f: Field) -> tuple[np.ndarray, np.ndarray, int]:
    """The decoded text of every raw value a field can hold: (bytes matrix, lengths, base),
    each the ``repr`` of ``f.si(raw)``, what ``decode --json`` prints."""
    hit = _TABLES.get(id(f))
    if hit is not None and hit[0] is f:
        return hit[1]
    lo, count = _TABLE_KINDS[f.kind] if f.kind in _TABLE_KINDS else (0, 256)
    texts = [repr(f.si(raw)).encode("ascii") for raw in range(lo, lo + count)]
    arr = np.array(texts)
    width = arr.dtype.itemsize
    table = (arr.view(np.uint8).reshape(count, width), np.char.str_len(arr).astype(np.int64), lo)
    _TABLES[id(f)] = (f, table)
    return table


_POW10 = 10 ** np.arange(19, dtype=np.int64)


def _int_cells(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Decimal text of integers, left-aligned: (uint8 matrix, lengths)."""
    v = np.asarray(values, dtype=np.int64)
    neg = v < 0
    a = np.abs(v)
    ndig = np.maximum(1, np.searchsorted(_POW10, a, side="right"))
    lengths = ndig + neg
    width = int(lengths.max()) if v.size else 1
    out = np.zeros((v.size, width), dtype=np.uint8)
    col = neg.astype(np.int64)  # where the first digit goes
    out[neg, 0] = ord("-")
    rows = np.arange(v.size)
    for j in range(int(ndig.max()) if v.size else 0):
        p = ndig - 1 - j
        ok = p >= 0
        digit = (a[ok] // _POW10[p[ok]]) % 10
        out[rows[ok], col[ok] + j] = digit + ord("0")
    return out, lengths


def _fixed_cells(micro: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Non-negative microsecond counts as seconds with six decimals."""
    micro = np.maximum(np.asarray(micro, dtype=np.int64), 0)
    whole, wl = _int_cells(micro // 1_000_000)
    frac = micro % 1_000_000
    n = micro.size
    out = np.zeros((n, whole.shape[1] + 7), dtype=np.uint8)
    out[:, :whole.shape[1]] = whole
    rows = np.arange(n)
    out[rows, wl] = ord(".")
    for j in range(6):
        out[rows, wl + 1 + j] = (frac // 10 ** (5 - j)) % 10 + ord("0")
    return out, wl + 7


def _field_cells(block: FrameBlock, f: Field) -> tuple[np.ndarray, np.ndarray]:
    raw = block.raw[f.name].astype(np.int64)
    if f.kind in _TABLE_KINDS or f.kind in ("bcc", "const"):
        table, lengths, lo = _value_table(f)
        idx = raw - lo
        return table[idx], lengths[idx]
    if f.scaled:  # a u32 with a unit: not in any table today
        texts = np.array([repr(f.si(int(r))).encode() for r in raw.tolist()])
        return texts.view(np.uint8).reshape(raw.size, texts.dtype.itemsize), \
            np.char.str_len(texts).astype(np.int64)
    return _int_cells(raw)


def _join(cells: Sequence[tuple[np.ndarray, np.ndarray]], literals: Sequence[bytes]) -> tuple[bytes, np.ndarray]:
    """Rows of text: literals[0] cell0 literals[1] cell1 ... literals[-1]; returns the bytes
    and each row's length.  ``len(literals) == len(cells) + 1``."""
    n = cells[0][0].shape[0] if cells else 0
    widths = [m.shape[1] for m, _ in cells]
    total = sum(widths) + sum(len(x) for x in literals)
    buf = np.zeros((n, total), dtype=np.uint8)
    mask = np.zeros((n, total), dtype=bool)
    pos = 0
    row_len = np.zeros(n, dtype=np.int64)
    for i, lit in enumerate(literals):
        if lit:
            buf[:, pos:pos + len(lit)] = np.frombuffer(lit, dtype=np.uint8)
            mask[:, pos:pos + len(lit)] = True
            pos += len(lit)
            row_len += len(lit)
        if i < len(cells):
            m, lengths = cells[i]
            w = m.shape[1]
            buf[:, pos:pos + w] = m
            mask[:, pos:pos + w] = np.arange(w) < lengths[:, None]
            pos += w
            row_len += lengths
    return buf[mask].tobytes(), row_len


# -- command frames by mode ----------------------------------------------------------------------
# A command's bytes 2-8 mean what its mode's table says (fields.command_spec).  An export writes
# each layout of columns to a table of its own (a CSV file, an MCAP channel): modes 0-2 share
# COMMAND's columns and so its table, which keeps the commanded velocities one series however
# the stream switched between plain and auto-recharge frames; docking speeds, lights, buzzer and
# unknown modes each get theirs, never a column another mode leaves empty.

def _columns_key(spec: FrameSpec) -> tuple:
    return tuple((f.name, f.kind, f.divisor, f.unit) for f in spec.exported_fields)


# the first table of each layout, in COMMAND_VARIANTS order (COMMAND first)
COMMAND_LAYOUTS: tuple[FrameSpec, ...] = tuple(
    v for i, v in enumerate(COMMAND_VARIANTS)
    if all(_columns_key(u) != _columns_key(v) for u in COMMAND_VARIANTS[:i]))
# byte 1 (the mode) -> index into COMMAND_LAYOUTS
_MODE_LAYOUT = np.array([next(i for i, lay in enumerate(COMMAND_LAYOUTS)
                              if _columns_key(lay) == _columns_key(command_mode_spec(m)))
                         for m in range(256)], dtype=np.int64)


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
    bad_times: list[tuple[int, object]]  # (mono_ns, BadChecksum|Stray), in stream order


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
        others: list[tuple[int, object]] = []
        batches = []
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
            for ev in batch.bad + batch.stray:
                end = ev.offset + len(ev.data) - 1
                others.append((int(when(np.array([end]))[0]), ev))
            # keep only the reads that may still hold the start of an undecided frame
            keep = max(0, int(np.searchsorted(read_offs, parser._base, side="right")) - 1)
            self._reads[side] = (read_offs[keep:], read_monos[keep:])
        others.sort(key=lambda p: (p[0], p[1].offset))
        return Stretch(index, blocks, times, batches, others)


def _merge(a: ParseBatch, b: ParseBatch, specs) -> ParseBatch:
    for spec in specs:
        if len(b.blocks[spec.name]):
            a.blocks[spec.name] = FrameBlock.concat(spec, [a.blocks[spec.name], b.blocks[spec.name]])
    a.bad += b.bad
    a.stray += b.stray
    return a


def _gather(data: bytes, starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """The bytes of several records of one buffer, back to back."""
    src = np.frombuffer(data, dtype=np.uint8)
    total = int(lengths.sum())
    if total == 0:
        return np.empty(0, np.uint8)
    if starts.size == 1:
        s = int(starts[0])
        return src[s:s + total]
    run_start = np.concatenate(([0], np.cumsum(lengths)[:-1]))
    idx = np.repeat(starts - run_start, lengths) + np.arange(total)
    return src[idx]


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


def export_csv(cap: Capture, out: str | None = None) -> ExportResult:
    """One CSV per frame type that occurs: ``PREFIX.uplink.csv``, ``.recharge.csv``,
    ``.ultrasonic.csv``, ``.command.csv`` (TX, modes 0-2), and for command frames of other
    modes one per layout that occurs: ``.command_docking.csv``, ``.command_lights.csv``,
    ``.command_buzzer.csv``, ``.command_raw.csv`` (unknown modes; see COMMAND_LAYOUTS).
    ``out``: a prefix, or a folder."""
    prefix = _csv_prefix(cap.path, out)
    files: dict[str, object] = {}
    result = ExportResult([])
    wall0_us = round(cap.wall0 * 1e6)
    try:
        for st in stretches(cap):
            result.reads += int((st.index.kinds != EVENT).sum())
            for name, block in st.blocks.items():
                spec = block.spec
                f = files.get(name)
                if f is None:
                    path = f"{prefix}.{name}.csv"
                    f = files[name] = _open_out(path, "wb")
                    result.paths.append(path)
                    f.write((",".join(csv_columns(spec)) + "\n").encode("ascii"))
                rel_us = (st.times[name] - cap.mono0) // 1000
                cells = [_fixed_cells(wall0_us + rel_us), _fixed_cells(rel_us),
                         _int_cells(block.offsets)]
                cells += [_field_cells(block, fl) for fl in spec.exported_fields]
                text, _ = _join(cells, [b""] + [b","] * (len(cells) - 1) + [b"\n"])
                _write(f, text, path=f"{prefix}.{name}.csv")
                result.frames[name] = result.frames.get(name, 0) + len(block)
    finally:
        for f in files.values():
            f.close()
    result.truncated = cap.truncation
    return result


def _open_out(path: str, mode: str):
    try:
        if os.path.isdir(path):
            raise CaptureError(f"cannot write '{path}': it is a directory")
        return open(path, mode)
    except OSError as e:
        raise CaptureError(f"cannot write '{path}': {e.strerror or e}") from None


def _write(f, data: bytes, path: str) -> None:
    try:
        f.write(data)
    except OSError as e:
        raise CaptureError(f"cannot write '{path}': {e.strerror or e}") from None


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


def export_pcap(cap: Capture, out: str | None = None) -> ExportResult:
    """One pcap packet per read and per write (LINKTYPE_RTAC_SERIAL: Wireshark shows each as
    serial TX or RX with its time and the DTR/RTS lines), plus a data-lost packet where the
    link was lost and a status-change packet for each DTR/RTS change."""
    path = out or os.path.splitext(cap.path)[0] + ".pcap"
    result = ExportResult([path])
    lines = (RTAC_DTR if cap.header.get("dtr") else 0) | (RTAC_RTS if cap.header.get("rts") else 0)
    wall0_us = round(cap.wall0 * 1e6)
    with _open_out(path, "wb") as f:
        _write(f, PCAP_HEADER.pack(0xA1B2C3D4, 2, 4, 0, 0, 0xFFFF, LINKTYPE_RTAC_SERIAL), path)
        for index in cap.chunks():
            kinds = index.kinds
            event_type = np.where(kinds == RX, RTAC_RX, RTAC_TX).astype(np.uint8)
            keep = kinds != EVENT
            lengths = index.lengths.copy()
            line_bits = np.full(kinds.size, lines, dtype=np.uint8)
            for i in (kinds == EVENT).nonzero()[0].tolist():
                s = int(index.starts[i])
                ev = Record(EVENT, 0, index.data[s:s + int(index.lengths[i])]).event
                name = ev.get("event")
                if name == "modem" and ev.get("line") in ("dtr", "rts"):
                    bit = RTAC_DTR if ev["line"] == "dtr" else RTAC_RTS
                    lines = (lines | bit) if ev.get("on") else (lines & ~bit)
                    line_bits[i:] = lines
                    event_type[i], keep[i] = RTAC_STATUS_CHANGE, True
                elif name == "lost":
                    event_type[i], keep[i] = RTAC_DATA_LOST, True
                else:
                    continue
                lengths[i] = 0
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
            # header, payload, header, payload...: slices of two buffers joined once (a
            # per-byte numpy gather was three times slower)
            size = _PACKET.itemsize
            heads = hdr.tobytes()
            data = memoryview(index.data)
            parts = []
            add = parts.append
            for i, s, ln in zip(range(0, n * size, size), index.starts[sel].tolist(), lens.tolist()):
                add(heads[i:i + size])
                add(data[s:s + ln])
            _write(f, b"".join(parts), path)
            result.reads += int(((kinds == RX) | (kinds == TX)).sum())
            result.messages += n
    result.truncated = cap.truncation
    return result


# -- MCAP ----------------------------------------------------------------------------------------

# Channel -> (frame type, fields): the uplink is split the way robot tools expect it.
MCAP_FRAME_CHANNELS: dict[str, tuple[str, tuple[str, ...] | None]] = {
    "/wheeltec/status": ("uplink", ("flag_stop", "battery")),
    "/wheeltec/imu": ("uplink", ("ax", "ay", "az", "gx", "gy", "gz")),
    "/wheeltec/odom": ("uplink", ("vx", "vy", "vz")),
    "/wheeltec/cmd": ("command", None),  # None: every exported field; modes 0-2
    "/wheeltec/charge": ("recharge", None),
    "/wheeltec/ultrasonic": ("ultrasonic", None),
    # the command frames of the other modes, a channel per layout (see COMMAND_LAYOUTS)
    **{f"/wheeltec/cmd/{lay.name.removeprefix('command_')}": (lay.name, None)
       for lay in COMMAND_LAYOUTS[1:]},
}
# Registered in every file; the other modes' channels only in a file that has such frames.
MCAP_CHANNELS = tuple(t for t in MCAP_FRAME_CHANNELS if not t.startswith("/wheeltec/cmd/")) \
    + ("/serial/raw", "/events")


def _spec(name: str) -> FrameSpec:
    from ..protocol import spec_by_name
    return spec_by_name(name)


def _channel_fields(topic: str) -> tuple[FrameSpec, tuple[Field, ...]]:
    frame, names = MCAP_FRAME_CHANNELS[topic]
    spec = _spec(frame)
    fields = spec.exported_fields if names is None else tuple(spec.field(n) for n in names)
    return spec, fields


def _schema(topic: str) -> dict:
    if topic == "/serial/raw":
        props = {"t": {"type": "number", "description": "wall-clock time, s"},
                 "dir": {"type": "string", "enum": ["rx", "tx"]},
                 "offset": {"type": "integer", "description": "stream offset of the first byte"},
                 "data": {"type": "string", "contentEncoding": "base64"}}
        return {"title": "wheeltec.SerialRaw", "type": "object", "properties": props}
    if topic == "/events":
        return {"title": "wheeltec.Event", "type": "object",
                "properties": {"t": {"type": "number"}, "event": {"type": "string"}},
                "additionalProperties": True}
    spec, fields = _channel_fields(topic)
    props = {"t": {"type": "number", "description": "wall-clock time, s"},
             "offset": {"type": "integer", "description": "stream offset of the frame"}}
    for f in fields:
        props[f.name] = {"type": "number" if f.scaled else "integer",
                         "description": f.label.en + (f" ({f.unit})" if f.unit else "")}
    title = topic.removeprefix("/wheeltec/").replace("/", ".")  # cmd, cmd.lights, imu, ...
    return {"title": f"wheeltec.{title}", "type": "object",
            "properties": props}


def _mcap_writer(f):
    try:
        from mcap.writer import CompressionType, Writer
    except ImportError:
        raise MissingDependency(
            "MCAP export needs the mcap package: pip install 'wheeltec-assistant[mcap]' "
            "(or pip install mcap)") from None
    try:
        import zstandard  # noqa: F401
        compression = CompressionType.ZSTD
    except ImportError:
        compression = CompressionType.NONE
    return Writer(f, compression=compression)


class _BulkMessages:
    """Adds many messages to an mcap Writer.  The writer's ``add_message`` costs a few µs a
    message (a dataclass, struct packs, a seek per record); three channels per uplink frame
    made it the whole export.  Here the message records of a batch are laid out with numpy and
    handed to the writer's chunk builder in one piece, with the index entries and statistics
    ``add_message`` would have made; where the installed mcap is not shaped as expected, it
    falls back to ``add_message``."""

    def __init__(self, writer) -> None:
        self.writer = writer
        self._builder = getattr(writer, "_Writer__chunk_builder", None)
        self._stats = getattr(writer, "_Writer__statistics", None)
        self._finalize = getattr(writer, "_Writer__maybe_finalize_chunk", None)
        self.fast = all(x is not None for x in (self._builder, self._stats, self._finalize)) \
            and hasattr(self._builder, "record_writer") and hasattr(self._builder, "message_indices")
        self.count = 0

    def add(self, channels: np.ndarray, times: np.ndarray, body: bytes, lengths: np.ndarray,
            sequences: np.ndarray) -> None:
        """Messages in time order: channel id, log time (= publish time), and their data
        back to back in ``body`` with ``lengths``."""
        n = int(channels.size)
        if n == 0:
            return
        self.count += n
        starts = np.concatenate(([0], np.cumsum(lengths)[:-1]))
        if not self.fast:
            for ch, t, s, ln, seq in zip(channels.tolist(), times.tolist(), starts.tolist(),
                                         lengths.tolist(), sequences.tolist()):
                self.writer.add_message(ch, t, body[s:s + ln], t, seq)
            return
        from mcap.records import MessageIndex
        # split so a chunk is finalised about as often as add_message would
        step = max(1, n // max(1, int(lengths.sum() + 31 * n) // (1 << 20) + 1))
        for lo in range(0, n, step):
            hi = min(n, lo + step)
            self._add_slice(channels[lo:hi], times[lo:hi], body, starts[lo:hi], lengths[lo:hi],
                            sequences[lo:hi], MessageIndex)

    def _add_slice(self, channels, times, body, starts, lengths, sequences, MessageIndex) -> None:
        n = channels.size
        rec = np.dtype([("op", "u1"), ("len", "<u8"), ("ch", "<u2"), ("seq", "<u4"),
                        ("log", "<u8"), ("pub", "<u8")])  # an MCAP message record's head
        head = np.zeros(n, dtype=rec)
        head["op"] = 0x05
        head["len"] = lengths + 22
        head["ch"] = channels
        head["seq"] = sequences
        head["log"] = head["pub"] = times
        size = rec.itemsize  # 31
        out_pos = np.arange(n, dtype=np.int64) * size + np.concatenate(([0], np.cumsum(lengths)[:-1]))
        buf = np.empty(n * size + int(lengths.sum()), dtype=np.uint8)
        buf[(out_pos[:, None] + np.arange(size)).ravel()] = head.view(np.uint8)
        total = int(lengths.sum())
        if total:
            within = np.arange(total) - np.repeat(np.concatenate(([0], np.cumsum(lengths)[:-1])), lengths)
            src = np.frombuffer(body, dtype=np.uint8)
            buf[np.repeat(out_pos + size, lengths) + within] = src[np.repeat(starts, lengths) + within]
        builder = self._builder
        base = builder.record_writer.count
        record_offsets = base + out_pos
        tl = times.tolist()
        if builder.num_messages == 0:
            builder.message_start_time = min(tl)
        else:
            builder.message_start_time = min(builder.message_start_time, min(tl))
        builder.message_end_time = max(builder.message_end_time, max(tl))
        for ch in np.unique(channels).tolist():
            sel = channels == ch
            index = builder.message_indices.get(ch)
            if index is None:
                index = builder.message_indices[ch] = MessageIndex(channel_id=ch, records=[])
            index.records.extend(zip(times[sel].tolist(), record_offsets[sel].tolist()))
            self._stats.channel_message_counts[ch] += int(sel.sum())
        builder.num_messages += n
        builder.record_writer.write(buf.tobytes())
        st = self._stats
        if st.message_count == 0:
            st.message_start_time = min(tl)
        else:
            st.message_start_time = min(st.message_start_time, min(tl))
        st.message_end_time = max(st.message_end_time, max(tl))
        st.message_count += n
        self._finalize()


def export_mcap(cap: Capture, out: str | None = None) -> ExportResult:
    """An MCAP file with JSON-schema channels (MCAP_CHANNELS), log time = publish time = the
    wall-clock time in ns, and the capture's header as the metadata record "capture"."""
    path = out or os.path.splitext(cap.path)[0] + ".mcap"
    result = ExportResult([path])
    from .. import __version__
    with _open_out(path, "wb") as f:
        writer = _mcap_writer(f)
        writer.start(profile="", library=f"wheeltec-assistant {__version__}")
        ids: dict[str, int] = {}

        def register(topic: str) -> None:
            schema = writer.register_schema(_schema(topic)["title"], "jsonschema",
                                            json.dumps(_schema(topic)).encode())
            ids[topic] = writer.register_channel(topic, "json", schema)

        for topic in MCAP_CHANNELS:
            register(topic)
        bulk = _BulkMessages(writer)
        wall0_us = round(cap.wall0 * 1e6)
        to_ns = cap.wall0 * 1e9 - cap.mono0  # wall ns = mono ns + this (as float, then int)
        seq = 0
        try:
            for st in stretches(cap):
                parts = []  # (channel ids, log times, body, lengths)
                for topic in MCAP_FRAME_CHANNELS:
                    frame = MCAP_FRAME_CHANNELS[topic][0]
                    block = st.blocks.get(frame)
                    if block is None:
                        continue
                    _, fields = _channel_fields(topic)
                    if topic not in ids:  # the first frame of a mode the file had none of
                        register(topic)
                    mono = st.times[frame]
                    cells = [_fixed_cells(wall0_us + (mono - cap.mono0) // 1000),
                             _int_cells(block.offsets)]
                    cells += [_field_cells(block, fl) for fl in fields]
                    lits = [b'{"t":', b',"offset":'] + [f',"{fl.name}":'.encode() for fl in fields] + [b"}"]
                    body, lens = _join(cells, lits)
                    parts.append((np.full(len(block), ids[topic], np.int64),
                                  _wall_ns(mono, to_ns), body, lens))
                    result.frames[topic] = result.frames.get(topic, 0) + len(block)
                parts.append(_raw_messages(st.index, cap, ids["/serial/raw"], to_ns, st))
                parts.append(_event_messages(st, cap, ids["/events"], to_ns))
                parts = [p for p in parts if p[0].size]
                if not parts:
                    continue
                channels = np.concatenate([p[0] for p in parts])
                times = np.concatenate([p[1] for p in parts])
                lens = np.concatenate([p[3] for p in parts])
                body = b"".join(p[2] for p in parts)
                order = np.argsort(times, kind="stable")
                starts = np.concatenate(([0], np.cumsum(lens)[:-1]))
                body = _gather(body, starts[order], lens[order]).tobytes()
                sequences = np.arange(seq, seq + order.size, dtype=np.int64) & 0xFFFFFFFF
                seq += order.size
                bulk.add(channels[order], times[order], body, lens[order], sequences)
                result.reads += int((st.index.kinds != EVENT).sum())
            writer.add_metadata("capture", {k: (v if isinstance(v, str) else json.dumps(v))
                                            for k, v in cap.header.items()})
            writer.finish()
        except OSError as e:
            raise CaptureError(f"cannot write '{path}': {e.strerror or e}") from None
    result.messages = bulk.count
    result.truncated = cap.truncation
    return result


def _wall_ns(mono_ns: np.ndarray, to_ns: float) -> np.ndarray:
    return (mono_ns.astype(np.float64) + to_ns).astype(np.int64)


def _raw_messages(index: RecordIndex, cap: Capture, channel: int, to_ns: float, st: Stretch):
    sel = (index.kinds != EVENT).nonzero()[0]
    if sel.size == 0:
        return np.empty(0, np.int64), np.empty(0, np.int64), b"", np.empty(0, np.int64)
    pieces = []
    data = index.data
    for i in sel.tolist():
        s, n = int(index.starts[i]), int(index.lengths[i])
        d = "rx" if index.kinds[i] == RX else "tx"
        pieces.append(b'{"t":%.6f,"dir":"%s","data":"%s"}' % (
            cap.wall(int(index.mono_ns[i])), d.encode(), base64.b64encode(data[s:s + n])))
    lens = np.array([len(p) for p in pieces], dtype=np.int64)
    return (np.full(sel.size, channel, np.int64), _wall_ns(index.mono_ns[sel], to_ns),
            b"".join(pieces), lens)


def _event_messages(st: Stretch, cap: Capture, channel: int, to_ns: float):
    index = st.index
    items: list[tuple[int, bytes]] = []
    for i in (index.kinds == EVENT).nonzero()[0].tolist():
        s = int(index.starts[i])
        ev = Record(EVENT, 0, index.data[s:s + int(index.lengths[i])]).event
        mono = int(index.mono_ns[i])
        items.append((mono, json.dumps({"t": round(cap.wall(mono), 6), **ev}).encode()))
    for mono, ev in st.bad_times:
        obj = {"t": round(cap.wall(mono), 6), "event": ev.kind, "offset": ev.offset,
               "length": len(ev.data)}
        if ev.kind == "bad_checksum":
            obj.update(frame=ev.spec.name, expected=ev.expected, actual=ev.actual)
        items.append((mono, json.dumps(obj).encode()))
    if not items:
        return np.empty(0, np.int64), np.empty(0, np.int64), b"", np.empty(0, np.int64)
    monos = np.array([m for m, _ in items], dtype=np.int64)
    return (np.full(len(items), channel, np.int64), _wall_ns(monos, to_ns),
            b"".join(b for _, b in items), np.array([len(b) for _, b in items], np.int64))


# -- one entry point -------------------------------------------------------------------------------

EXPORTERS: dict[str, Callable[[Capture, str | None], ExportResult]] = {
    "csv": export_csv, "mcap": export_mcap, "pcap": export_pcap}


def export(path: str, to: str, out: str | None = None) -> ExportResult:
    """Export the capture at ``path`` to ``to`` (csv, mcap or pcap); CaptureError in one
    line for a file that is not a capture, one that cannot be written, a missing package."""
    if to not in EXPORTERS:
        raise CaptureError(f"cannot export to {to!r}: the formats are {', '.join(FORMATS)}")
    with Capture(path) as cap:
        try:
            return EXPORTERS[to](cap, out)
        except OSError as e:  # closing a file on a full disk, say
            where = e.filename or out or "the export"
            raise CaptureError(f"cannot write '{where}': {e.strerror or e}") from None
