"""The capture file: one JSON header line, then binary records, written append-only.

Layout (little-endian)::

    {"format": "wheeltec-capture", "version": "1.0", ...}\\n      the header, one ASCII line
    u8 kind | u64 monotonic time, ns | u32 length | length bytes    a record, repeated

Kinds: 1 = RX (bytes read from the port), 2 = TX (bytes written to it), 3 = EVENT (a small
JSON object: ``{"event": "open" | "close" | "lost" | "reconnected" | "settings" | "modem" |
"marker" | ..., ...}``).  The wall-clock time of a record is ``header["wall_time"] +
(mono_ns - header["mono_ns"]) / 1e9``.  A reader of version 1.x reads any 1.y (unknown header
keys and event names are skipped).

Several ports in one file (``monitor --record`` of two chassis) are version 2.0: the header's
``"streams"`` lists each port (``id``, ``name``, ``port``, ``device``, ``usb``, ``line``,
``dtr``, ``rts``, ``model``) where a 1.0 header has them at the top, and a record's kind byte
carries its stream: ``stream << 2 | kind``.  One clock pair serves every stream.  A capture
of one port is written as 1.0, byte for byte as before (readers of 1.x keep reading it); a
1.x reader refuses a 2.0 file as newer instead of misreading it.  ``Capture(path, stream=N)``
reads one stream of either as if it were a file of its own (its header that stream's).

``CaptureWriter`` never raises once the file is open: a failed write (a full disk, a pulled
USB stick) sets ``error``, calls ``on_error`` once, keeps what was written and ignores the
rest.  ``open_capture`` reads a file lazily, chunk by chunk, and reports a cut-off last record
through ``truncated`` instead of failing.
"""
from __future__ import annotations

import json
import os
import platform
import struct
import threading
import time
from array import array
from dataclasses import dataclass, field
from typing import Callable, Iterable, Iterator

import numpy as np

from .. import __version__
from ..messages import QT_TRANSLATE_NOOP, Message
from ..pathcheck import PathError, check_input, check_output
from . import checks

FORMAT_NAME = "wheeltec-capture"
FORMAT_VERSION = (1, 0)
MULTI_VERSION = (2, 0)  # several streams (ports) in one file
READ_MAJOR = MULTI_VERSION[0]  # the newest major version this reader reads
MAX_STREAMS = 63  # the stream id takes the kind byte's upper six bits
STREAM_SHIFT, KIND_MASK = 2, 0b11
# what a header says about a port: at its top in 1.0, in each of "streams" in 2.0
STREAM_KEYS = ("port", "device", "usb", "line", "dtr", "rts", "model")
SUFFIX = ".wtcap"
RX, TX, EVENT = 1, 2, 3
KIND_NAMES = {RX: "RX", TX: "TX", EVENT: "EVENT"}
RECORD = struct.Struct("<BQI")  # kind, monotonic ns, length
RECORD_SIZE = RECORD.size  # 13
MAX_HEADER = 1 << 16  # a header line longer than this is not ours
MAX_RECORD = 1 << 26  # no read or event is 64 MB: a length beyond it is damage, not data
# What every capture starts with, byte for byte (the writer puts "format" first).
MAGIC = b'{"format": "' + FORMAT_NAME.encode() + b'"'
READ_CHUNK = 1 << 22


class CaptureError(Exception):
    """A file that cannot be read or written as a capture; ``str()`` is one plain line."""


class NotACapture(CaptureError):
    pass


class NewerCapture(CaptureError):
    pass


def is_capture_head(head: bytes) -> bool:
    """True when ``head`` (the first bytes of a file or stream) starts like a capture."""
    return head.startswith(MAGIC)


# A clock pair read within this of itself: a thread switch between the two reads (up to
# the interpreter's switch interval, 5 ms, or a lock waited for) would shift every wall time
# made from the pair, so a pair that took longer is read again.
PAIR_TOLERANCE_NS = 200_000
PAIR_TRIES = 5


def clock_pair() -> tuple[float, int]:
    """(wall-clock seconds, monotonic ns) of one moment, read back to back: the pair every
    capture header keeps, and what the link's own stamps are (wall = now's wall less the
    monotonic time since the read)."""
    best: tuple[int, float, int] | None = None
    for _ in range(PAIR_TRIES):
        before = time.monotonic_ns()
        wall = time.time()
        after = time.monotonic_ns()
        if best is None or after - before < best[0]:
            best = (after - before, wall, (before + after) // 2)
        if after - before <= PAIR_TOLERANCE_NS:
            break
    return best[1], best[2]


def make_header(*, port: str = "", device: str = "", usb: dict | None = None,
                line: dict | None = None, dtr: bool | None = None, rts: bool | None = None,
                model: str | None = None, notes: str = "", source: str = "link",
                wall_time: float | None = None, mono_ns: int | None = None,
                extra: dict | None = None) -> dict:
    """The header of a new capture: who wrote it, what port with which settings, and the
    clock pair that turns a record's monotonic time into wall-clock time."""
    if mono_ns is None and wall_time is None:
        wall, mono_ns = clock_pair()
    else:
        mono_ns = time.monotonic_ns() if mono_ns is None else int(mono_ns)
        wall = time.time() if wall_time is None else float(wall_time)
    header = {
        "format": FORMAT_NAME,
        "version": f"{FORMAT_VERSION[0]}.{FORMAT_VERSION[1]}",
        "tool": "wheeltec-assistant",
        "tool_version": __version__,
        "port": port,
        "device": device or port,
        "usb": usb,
        "line": line,
        "dtr": dtr,
        "rts": rts,
        "os": platform.platform(),
        "wall_time": wall,
        "wall_time_iso": time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(wall))
        + f".{int(wall % 1 * 1e6):06d}" + time.strftime("%z", time.localtime(wall)),
        "mono_ns": mono_ns,
        "model": model,
        "notes": notes,
        "source": source,
    }
    if extra:
        header.update(extra)
    return header


def encode_header(header: dict) -> bytes:
    body = dict(header)
    body.setdefault("format", FORMAT_NAME)
    ordered = {"format": body.pop("format"), **body}  # "format" first: the magic
    line = json.dumps(ordered, ensure_ascii=True, separators=(", ", ": ")).encode("ascii")
    if len(line) >= MAX_HEADER:
        raise CaptureError("the capture's header (its notes) is too long")
    return line + b"\n"


def encode_record(kind: int, mono_ns: int, data: bytes, stream: int = 0) -> bytes:
    """One record; ``stream`` (a 2.0 file's) goes into the kind byte's upper bits."""
    return RECORD.pack(kind | stream << STREAM_SHIFT, mono_ns, len(data)) + data


def make_streams_header(streams: list[dict], *, notes: str = "", source: str = "link",
                        wall_time: float | None = None, mono_ns: int | None = None) -> dict:
    """The header of a capture of several ports (version 2.0): each of ``streams`` a dict of
    STREAM_KEYS (``make_header``'s port fields); ``id`` and ``name`` are added here."""
    if not 1 <= len(streams) <= MAX_STREAMS:
        raise CaptureError(f"a capture holds 1 to {MAX_STREAMS} streams, not {len(streams)}")
    header = make_header(notes=notes, source=source, wall_time=wall_time, mono_ns=mono_ns)
    for key in STREAM_KEYS:
        header.pop(key, None)
    header["version"] = f"{MULTI_VERSION[0]}.{MULTI_VERSION[1]}"
    names = stream_names([str(s.get("port") or "") for s in streams])
    header["streams"] = [{"id": i, "name": names[i], **{k: s.get(k) for k in STREAM_KEYS}}
                         for i, s in enumerate(streams)]
    return header


def port_name(port: str) -> str:
    """A short name for a port, safe in a file name and an MCAP topic: ``/dev/ttyUSB0`` ->
    ``ttyUSB0``, ``/dev/pts/5`` -> ``pts5``, ``COM7`` -> ``COM7``, ``sim://diff?rate=50`` ->
    ``sim_diff``."""
    text = port.strip()
    scheme, sep, rest = text.partition("://")
    if sep and scheme.isalpha():
        base, _, query = rest.partition("?")
        base = base.strip("/").rsplit("/", 1)[-1]
        if scheme.lower() == "replay":  # a capture's file name says more than "replay"
            base = os.path.splitext(base)[0]
            stream = [p[7:] for p in query.split("&") if p.startswith("stream=")]
            text = base + (f"_{stream[0]}" if stream else "")
        else:
            text = f"{scheme}_{base}" if base else scheme
    else:
        parts = [p for p in text.replace("\\", "/").split("/") if p]
        text = parts[-1] if parts else ""
        if text.isdigit() and len(parts) > 1:  # /dev/pts/5: the number alone says little
            text = parts[-2] + text
    clean = "".join(c if c.isascii() and (c.isalnum() or c == "_") else "_" for c in text)
    clean = "_".join(p for p in clean.split("_") if p)
    return clean or "port"


def stream_names(ports: list[str]) -> list[str]:
    """``port_name`` of each port, made unique (``_2``, ``_3`` after a repeated one)."""
    names: list[str] = []
    for port in ports:
        base = name = port_name(port)
        n = 1
        while name in names:
            n += 1
            name = f"{base}_{n}"
        names.append(name)
    return names


def event_payload(name: str, **fields) -> bytes:
    return json.dumps({"event": name, **fields}, ensure_ascii=True,
                      separators=(",", ":")).encode("ascii")


# -- writing ------------------------------------------------------------------------------------

class CaptureWriter:
    """Appends records to a capture file, each write straight to the OS (unbuffered), so a
    killed program loses nothing it had written.  Thread-safe.  After a failed write the
    file keeps everything before it (at most the failed record is cut off, which a reader
    reports as truncated) and every later write is ignored."""

    def __init__(self, path: str | os.PathLike, header: dict | None = None,
                 on_error: Callable[[str], None] | None = None,
                 inputs: Iterable[str | os.PathLike] = ()) -> None:
        self.path = os.fspath(path)
        self.header: dict | None = None
        self.on_error = on_error
        self.error: str | None = None
        self.reason: str | None = None  # the OS's words for the failed write
        self.bytes_written = 0
        self.writes = 0  # successful writes (a record, or a batch of them)
        self._lock = threading.Lock()
        self._fd: int | None = None
        try:
            # a FIFO, a device, a folder, a missing folder, or the capture being replayed
            # (``inputs``) is refused before anything is opened or truncated
            check_output(self.path, "capture", inputs=inputs, null=True)
        except PathError as e:
            raise CaptureError(str(e).replace("cannot write '", "cannot write the capture '", 1)) \
                from None
        try:
            self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC
                               | getattr(os, "O_BINARY", 0), 0o644)
        except OSError as e:
            raise CaptureError(f"cannot write the capture '{self.path}': "
                               f"{e.strerror or e}") from None
        if header is not None:
            self.start(header)
            if self.error:
                self.close()
                raise CaptureError(self.error)

    def start(self, header: dict) -> bool:
        """Write the header line (once, before any record); False when it failed."""
        with self._lock:
            if self.header is not None or self._fd is None:
                return False
            self.header = header
            return self._write_all(encode_header(header))

    @property
    def started(self) -> bool:
        return self.header is not None

    @property
    def closed(self) -> bool:
        return self._fd is None

    def write(self, kind: int, mono_ns: int, data: bytes) -> bool:
        """One record; False when it was not written (closed, or after an error)."""
        return self.write_raw(RECORD.pack(kind, mono_ns, len(data)) + data)

    def write_raw(self, encoded: bytes) -> bool:
        """Records already encoded (one batch): written with one system call."""
        with self._lock:
            if self._fd is None or self.error is not None or self.header is None:
                return False
            ok = self._write_all(encoded)
            if ok:
                self.writes += 1
            return ok

    def event(self, mono_ns: int, name: str, **fields) -> bool:
        return self.write(EVENT, mono_ns, event_payload(name, **fields))

    def _write_all(self, data: bytes) -> bool:
        view = memoryview(data)
        try:
            while view:
                n = os.write(self._fd, view)
                self.bytes_written += n
                view = view[n:]
            return True
        except OSError as e:
            self._fail(e.strerror or str(e))
            return False

    def _fail(self, reason: str) -> None:
        self.reason = reason
        self.error = (f"recording stopped: cannot write '{self.path}': {reason}; what was "
                      f"recorded before is kept")
        callback = self.on_error
        if callback is not None:
            try:
                callback(self.error)
            except Exception:  # noqa: BLE001 - a listener's slip must not reach the link
                pass

    def close(self) -> None:
        with self._lock:
            fd, self._fd = self._fd, None
        if fd is None:
            return
        try:
            if self.error is None:
                os.fsync(fd)
        except OSError:
            pass
        finally:
            try:
                os.close(fd)
            except OSError as e:
                if self.error is None:
                    self._fail(e.strerror or str(e))

    def __enter__(self) -> "CaptureWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# -- reading ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Record:
    kind: int  # RX, TX or EVENT
    mono_ns: int
    data: bytes
    stream: int = 0  # which port of a 2.0 file (0 in a 1.x file)

    @property
    def event(self) -> dict:
        """An EVENT's JSON object ({} for a damaged one: the reader skips those)."""
        try:
            return checks.event(self.data)
        except checks.Damage:
            return {}


@dataclass
class RecordIndex:
    """Where every record of a stretch sits: arrays for vectorised exports."""

    kinds: np.ndarray  # uint8
    mono_ns: np.ndarray  # int64
    starts: np.ndarray  # int64: offset of each record's bytes within ``data``
    lengths: np.ndarray  # int64
    data: bytes  # the chunk of the file the records were found in
    base: int = 0  # the file offset of data[0]
    # the JSON object of each EVENT record, by its place in the arrays (checked already)
    events: dict[int, dict] = field(default_factory=dict)
    streams: np.ndarray | None = None  # uint8: each record's stream (a 2.0 file), else None

    def __len__(self) -> int:
        return int(self.kinds.size)

    def event(self, i: int) -> dict:
        return self.events.get(i, {})


MAX_PROBLEMS = 20  # problems kept in words; the rest are counted


class Capture:
    """A capture file opened for reading.  ``header`` is its header; ``records()`` iterates
    without loading the file.  After a full iteration, ``truncated`` says whether the last
    record was cut off (``truncation`` says it in words).

    Every header field and every record is checked as it is read (``checks.py``): a bad
    header field is dropped (a bad clock pair gets a stand-in: the clock starts at the first
    record), a record whose time is impossible or whose event is not a sane JSON object is
    skipped, and a place where no record starts ends the reading there; each is one line in
    ``problems`` (with its byte offset), ``damage`` says them in one line, ``skipped``
    counts the records left out.

    ``streams`` lists the ports the file holds (one for a 1.x file, from its header).
    ``stream``: read that stream alone (its id), as if it were a file of its own: ``header``
    is the file's with that stream's port fields, the records are that stream's; None reads
    every record (each ``Record.stream`` / ``RecordIndex.streams`` says whose)."""

    def __init__(self, path: str | os.PathLike, stream: int | None = None) -> None:
        self.path = os.fspath(path)
        name = f"'{self.path}'"
        try:  # a FIFO would never open, a device never end, a folder is no capture
            check_input(self.path, "capture file")
        except PathError as e:
            missing = not os.path.lexists(self.path)
            raise (CaptureError if missing else NotACapture)(str(e)) from None
        try:
            self._f = open(self.path, "rb")
        except OSError as e:
            raise CaptureError(_say(QT_TRANSLATE_NOOP("capture", "cannot read {name}: {error}"),
                                    name=name, error=e.strerror or str(e))) from None
        try:
            head = self._f.read(MAX_HEADER)
        except OSError as e:
            self._f.close()
            raise CaptureError(_say(QT_TRANSLATE_NOOP("capture", "cannot read {name}: {error}"),
                                    name=name, error=e.strerror or str(e))) from None
        try:
            header = _parse_header(head, name)
        except CaptureError:
            self._f.close()
            raise
        self.data_start = head.index(b"\n") + 1
        self.multi = _major(header) >= MULTI_VERSION[0]
        try:
            self.streams = _streams(header, name) if self.multi else [_single_stream(header)]
        except CaptureError:
            self._f.close()
            raise
        if stream is not None and not (isinstance(stream, int) and 0 <= stream < len(self.streams)):
            self._f.close()
            raise CaptureError(f"{name} has no stream {stream}: it holds "
                               f"{len(self.streams)} ({_stream_list(self.streams)})")
        self.stream = stream
        self.size = os.fstat(self._f.fileno()).st_size
        self.truncated = False
        self.truncation = ""
        self._header_problems: list[tuple[int, str]] = []
        self.header = self._checked_header(header, head,
                                           _first_mono(head, self.data_start, self.multi))
        if self.multi and stream is not None:  # the view of one port: its header as 1.0's
            self.header = {**{k: v for k, v in self.header.items() if k != "streams"},
                           **{k: self.streams[stream].get(k) for k in STREAM_KEYS},
                           "stream": stream, "stream_name": self.streams[stream]["name"]}
        self.problems: list[str] = [text for _, text in self._header_problems]
        self.skipped = 0
        self._problem_offsets = [at for at, _ in self._header_problems]
        self._unsaid: list[int] = []  # offsets of the problems not kept in words
        # the records' monotonic times whose wall-clock time is sane (1970 to 2106)
        span_lo = self.mono0 - round((self.wall0 - checks.WALL_MIN_S) * 1e9)
        span_hi = self.mono0 + round((checks.WALL_MAX_S - self.wall0) * 1e9) - 1
        self._mono_lo = max(0, span_lo)
        self._mono_hi = min(checks.MONO_MAX_NS, span_hi)

    def _checked_header(self, header: dict, head: bytes, first_mono: int | None) -> dict:
        """The header without its bad fields, and the clock pair (``wall0``, ``mono0``)."""
        clean = dict(header)
        bad = {d.key: d for d in checks.header_problems(header)}
        mono = header.get("mono_ns")
        if "mono_ns" in bad or "mono_ns" not in header:
            mono = first_mono if first_mono is not None else 0
        self.mono0 = int(mono)
        wall = header.get("wall_time")
        if "wall_time" in bad or "wall_time" not in header:
            # unknown: the first record at 1970-01-01 00:00 UTC, the rest after it
            start = first_mono if first_mono is not None else self.mono0
            wall = max(0.0, (self.mono0 - start) / 1e9)
        self.wall0 = float(wall)
        clean["mono_ns"], clean["wall_time"] = self.mono0, self.wall0  # what is used
        for key, damage in bad.items():
            at = head.find(b'"' + key.encode() + b'"')
            if key == "wall_time":
                then = ("the wall-clock times are unknown: they are counted from 1970-01-01 "
                        "00:00 UTC at its first record")
            elif key == "mono_ns":
                then = "its clock starts at its first record instead"
            else:
                then = "that field is left out"
                clean.pop(key, None)
            self._header_problems.append(
                (max(at, 0), f"'{self.path}' has a damaged header: {damage} (at byte "
                             f"{max(at, 0)}); {then}"))
        return clean

    def close(self) -> None:
        self._f.close()

    def __enter__(self) -> "Capture":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def wall(self, mono_ns: int) -> float:
        """The wall-clock time of a record."""
        return self.wall0 + (mono_ns - self.mono0) / 1e9

    @property
    def damage(self) -> str:
        """The problems found (header, and records of the last iteration) in one line; ""
        when there were none."""
        if not self.problems:
            return ""
        offsets = self._problem_offsets[1:] + self._unsaid
        if not offsets:
            return self.problems[0]
        shown = ", ".join(str(o) for o in offsets[:5]) + (", …" if len(offsets) > 5 else "")
        return f"{self.problems[0]} (and {len(offsets)} more: at bytes {shown})"

    @property
    def trouble(self) -> str:
        """Everything wrong with the file in one line (damage, a cut-off end), or ""."""
        return "; ".join(t for t in (self.damage, self.truncation) if t)

    def chunks(self, start: int | None = None) -> Iterator[RecordIndex]:
        """The records in stretches of about READ_CHUNK bytes, as arrays (vectorised
        exports), the damaged ones left out.  Sets ``truncated`` when the last record is cut
        off, and ``problems`` and ``skipped`` as it goes."""
        pos = self.data_start if start is None else start
        self.truncated, self.truncation = False, ""
        self.problems = [text for _, text in self._header_problems]
        self._problem_offsets = [at for at, _ in self._header_problems]
        self._unsaid = []
        self.skipped = 0
        carry = b""
        f = self._f
        while True:
            try:
                f.seek(pos + len(carry))  # several iterations may share the file
                more = f.read(READ_CHUNK)
            except OSError as e:
                raise CaptureError(f"cannot read '{self.path}': {e.strerror or e}") from None
            buf = carry + more if carry else more
            if not buf:
                return
            index, used, stop = _scan(buf, pos, len(self.streams) if self.multi else 0)
            if index is not None:
                index.base = pos
                if self.multi:  # the kind byte: stream << 2 | kind
                    index.streams = index.kinds >> STREAM_SHIFT
                    index.kinds = index.kinds & KIND_MASK
                index = self._checked(index, pos)
                if index is not None and self.multi and self.stream is not None:
                    index = _select(index, index.streams == self.stream)
                if index is not None:
                    yield index
            if stop is not None:
                at, kind, length = stop
                self._problem(at, f"'{self.path}' is damaged at byte {at}: no record starts "
                                  f"there (kind {kind}, length {length}); the "
                                  f"{max(0, self.size - at)} bytes from there on are not read")
                return
            pos += used
            carry = buf[used:]
            if not more:
                if carry:
                    self._cut(len(carry))
                return
            if len(carry) > MAX_RECORD + RECORD_SIZE:  # pragma: no cover - _scan refuses first
                raise CaptureError(f"'{self.path}' is damaged at byte {pos}")

    def _checked(self, index: RecordIndex, base: int) -> RecordIndex | None:
        """The index without its damaged records: a time out of the sane span (by the
        header's clock pair), an event that is not a sane JSON object.  Each is a problem."""
        keep = (index.mono_ns >= self._mono_lo) & (index.mono_ns <= self._mono_hi)
        for i in (~keep).nonzero()[0].tolist():
            mono = int(index.mono_ns[i]) & ((1 << 64) - 1)  # as it is in the file: unsigned
            self._problem(base + int(index.starts[i]) - RECORD_SIZE,
                          f"'{self.path}' is damaged at byte "
                          f"{base + int(index.starts[i]) - RECORD_SIZE}: the record's time "
                          f"(mono_ns {mono}) is not from 1970 to 2106 by the header's clock; "
                          f"that record is skipped")
        events = {}
        data = index.data
        for i in ((index.kinds == EVENT) & keep).nonzero()[0].tolist():
            s = int(index.starts[i])
            try:
                events[i] = checks.event(data[s:s + int(index.lengths[i])])
            except checks.Damage as e:
                keep[i] = False
                at = base + s - RECORD_SIZE
                self._problem(at, f"'{self.path}' is damaged at byte {at}: {e}; that event "
                                  f"is skipped")
        if keep.all():
            index.events = events
            return index
        self.skipped += int((~keep).sum())
        if not keep.any():
            return None
        index.events = events
        return _select(index, keep)

    def _problem(self, at: int, text: str) -> None:
        if len(self.problems) < MAX_PROBLEMS:
            self.problems.append(text)
            self._problem_offsets.append(at)
        else:
            self._unsaid.append(at)

    def records(self, start: int | None = None) -> Iterator[Record]:
        """Every record in file order."""
        for index in self.chunks(start):
            data = index.data
            streams = index.streams.tolist() if index.streams is not None \
                else [self.stream or 0] * len(index)
            for k, m, s, n, st in zip(index.kinds.tolist(), index.mono_ns.tolist(),
                                      index.starts.tolist(), index.lengths.tolist(), streams):
                yield Record(k, m, data[s:s + n], st)

    def _cut(self, leftover: int) -> None:
        self.truncated = True
        self.truncation = (f"'{self.path}' ends inside a record ({leftover} bytes of it "
                           f"are there): the recording was cut off; everything before it "
                           f"is read")


def _select(index: RecordIndex, keep: np.ndarray) -> RecordIndex | None:
    """The records of ``index`` where ``keep`` is true (None when none is)."""
    if keep.all():
        return index
    if not keep.any():
        return None
    place = np.cumsum(keep) - 1
    return RecordIndex(index.kinds[keep], index.mono_ns[keep], index.starts[keep],
                       index.lengths[keep], index.data, index.base,
                       {int(place[i]): ev for i, ev in index.events.items() if keep[i]},
                       None if index.streams is None else index.streams[keep])


def _major(header: dict) -> int:
    return int(str(header.get("version", "1")).split(".")[0])  # checked by _parse_header


def _single_stream(header: dict) -> dict:
    """The one stream of a 1.x file, described as a 2.0 header lists its streams."""
    port = header.get("port") if isinstance(header.get("port"), str) else ""
    return {"id": 0, "name": port_name(port), **{k: header.get(k) for k in STREAM_KEYS}}


def _streams(header: dict, name: str) -> list[dict]:
    """A 2.0 header's streams, checked: 1 to MAX_STREAMS objects, each with a unique name."""
    streams = header.get("streams")
    if not isinstance(streams, list) or not 1 <= len(streams) <= MAX_STREAMS \
            or not all(isinstance(s, dict) for s in streams):
        raise NotACapture(f"{name} is damaged: its header's streams are not a list of 1 to "
                          f"{MAX_STREAMS} ports")
    ports = [s.get("port") if isinstance(s.get("port"), str) else "" for s in streams]
    names = stream_names(ports)
    out = []
    for i, s in enumerate(streams):
        given = s.get("name")
        own = given if isinstance(given, str) and given and port_name(given) == given \
            and given not in [o["name"] for o in out] else names[i]
        out.append({**{k: s.get(k) for k in STREAM_KEYS}, "port": ports[i], "id": i,
                    "name": own})
    return out


def _stream_list(streams: list[dict]) -> str:
    return ", ".join(f"{s['id']}: {s['port'] or s['name']}" for s in streams)


def _say(template: str, **args: object) -> Message:
    """The capture core's words: English as they are, translatable in the window."""
    return Message("capture", template, **args)


def _parse_header(head: bytes, name: str) -> dict:
    if not head:
        raise NotACapture(_say(QT_TRANSLATE_NOOP(
            "capture", "{name} is empty: not a capture (nothing was recorded)"), name=name))
    if not head.startswith(MAGIC):
        raise NotACapture(_say(QT_TRANSLATE_NOOP(
            "capture", "{name} is not a wheeltec capture (it does not start with the capture "
            "header); raw bytes can be decoded with decode --file"), name=name))
    end = head.find(b"\n")
    if end < 0:
        raise NotACapture(_say(QT_TRANSLATE_NOOP(
            "capture", "{name} is not a complete capture: its header line never ends"),
            name=name))
    try:
        header = checks.json_object(head[:end], "its header", constants=True,
                                    depth=checks.MAX_HEADER_DEPTH)
    except checks.Damage as e:
        if "not valid JSON" in str(e):
            raise NotACapture(_say(QT_TRANSLATE_NOOP(
                "capture", "{name} is damaged: its header is not valid JSON"),
                name=name)) from None
        raise NotACapture(_say(QT_TRANSLATE_NOOP("capture", "{name} is damaged: {error}"),
                               name=name, error=str(e))) from None
    if header.get("format") != FORMAT_NAME:
        raise NotACapture(_say(QT_TRANSLATE_NOOP("capture", "{name} is not a wheeltec capture"),
                               name=name))
    version = header.get("version", "")
    if not isinstance(version, str):
        raise NotACapture(_say(QT_TRANSLATE_NOOP(
            "capture", "{name} has no readable format version ({version})"), name=name,
            version=checks.shown(version)))
    try:
        major = int(version.split(".")[0])
    except ValueError:
        raise NotACapture(_say(QT_TRANSLATE_NOOP(
            "capture", "{name} has no readable format version ({version})"), name=name,
            version=repr(version))) from None
    if major > READ_MAJOR:
        raise NewerCapture(_say(QT_TRANSLATE_NOOP(
            "capture", "{name} is a capture of format {version}, newer than this program "
            "reads ({major}.x): update wheeltec-assistant"), name=name, version=version,
            major=READ_MAJOR))
    if major < 1:
        raise NotACapture(_say(QT_TRANSLATE_NOOP(
            "capture", "{name} has an unknown format version ({version})"), name=name,
            version=repr(version)))
    return header


def _first_mono(head: bytes, data_start: int, multi: bool = False) -> int | None:
    """The time of the first record when it is in ``head`` and sane (the stand-in clock of
    a header whose own is damaged)."""
    if len(head) < data_start + RECORD_SIZE:
        return None
    kind, mono, _ = RECORD.unpack_from(head, data_start)
    if multi:
        kind &= KIND_MASK
    return mono if kind in KIND_NAMES and mono <= checks.MONO_MAX_NS else None


_LENGTH = struct.Struct("<I")  # a record's length, at byte 9 of its head
_RUN_PROBE = 8  # records of one length in a row before the rest of the run is looked for


def _scan(buf: bytes, base: int, streams: int = 0
          ) -> tuple[RecordIndex | None, int, tuple[int, int, int] | None]:
    """The whole records at the start of ``buf``, how many bytes they take, and where no
    record starts (file offset, kind, length) when the chain of lengths hit damage.
    ``streams``: how many a 2.0 file holds (its kind bytes carry a stream id); 0 for 1.x.  The loop
    only hops from length to length (the one thing that must be sequential), and over a run
    of records of one length (many empty or one-byte reads) with numpy; kinds and times are
    read with numpy afterwards, a run's as a strided view of the buffer."""
    starts = array("q")
    add = starts.append
    pieces: list[tuple[np.ndarray, int]] = []  # (heads, stride of a run or 0)
    unpack = _LENGTH.unpack_from
    u8 = np.frombuffer(buf, dtype=np.uint8)
    n = len(buf)
    last = n - RECORD_SIZE
    pos = 0
    prev, same = -1, 0
    while pos <= last:
        (length,) = unpack(buf, pos + 9)
        end = pos + RECORD_SIZE + length
        if end > n or length > MAX_RECORD:
            break
        add(pos)
        pos = end
        if length != prev:
            prev, same = length, 0
            continue
        same += 1
        if same < _RUN_PROBE:
            continue
        same = 0
        run = _uniform_run(u8, pos, length)
        if run.size:
            pieces.append((np.frombuffer(starts, dtype=np.int64).copy(), 0))
            starts = array("q")
            add = starts.append
            pieces.append((run, RECORD_SIZE + length))
            pos = int(run[-1]) + RECORD_SIZE + length
    pieces.append((np.frombuffer(starts, dtype=np.int64), 0))
    pieces = [(h, stride) for h, stride in pieces if h.size]
    if not pieces:
        pieces = [(np.empty(0, dtype=np.int64), 0)]
    heads = np.concatenate([h for h, _ in pieces])
    kinds = np.concatenate([_bytes_at(u8, h, stride, 1, "u1") for h, stride in pieces])
    stop = None
    bad = _bad_kinds(kinds, streams).nonzero()[0]
    if bad.size:
        cut = int(bad[0])
        pos = int(heads[cut])
        heads, kinds = heads[:cut], kinds[:cut]
        kind, _, length = RECORD.unpack_from(buf, pos)
        stop = (base + pos, kind, length)
    elif pos <= last:
        kind, _, length = RECORD.unpack_from(buf, pos)
        if _bad_kinds(np.array([kind], np.uint8), streams)[0] or length > MAX_RECORD:
            stop = (base + pos, kind, length)
    if not heads.size:
        return None, pos, stop
    monos = np.concatenate([_bytes_at(u8, h + 1, stride, 8, "<i8") for h, stride in pieces])
    monos = monos[:heads.size]
    lengths = np.empty(heads.size, dtype=np.int64)
    lengths[:-1] = np.diff(heads) - RECORD_SIZE
    lengths[-1] = pos - heads[-1] - RECORD_SIZE
    return RecordIndex(kinds, monos, heads + RECORD_SIZE, lengths, buf), pos, stop


def _bad_kinds(kinds: np.ndarray, streams: int) -> np.ndarray:
    """Kind bytes no record has: not RX, TX or EVENT (in a 2.0 file: or of no stream it
    lists)."""
    if not streams:
        return (kinds < RX) | (kinds > EVENT)
    return ((kinds & KIND_MASK) == 0) | ((kinds >> STREAM_SHIFT) >= streams)


def _bytes_at(u8: np.ndarray, offsets: np.ndarray, stride: int, size: int, dtype: str
              ) -> np.ndarray:
    """The ``size``-byte value of ``dtype`` at each offset: a strided view of the buffer for
    a run (offsets ``stride`` apart), else a gather."""
    if stride:
        return _strided(u8, int(offsets[0]), offsets.size, stride, size, dtype)
    if size == 1:
        return u8[offsets]
    return np.ascontiguousarray(u8[offsets[:, None] + np.arange(size)]).view(dtype).ravel()


def _strided(u8: np.ndarray, first: int, count: int, stride: int, size: int, dtype: str
             ) -> np.ndarray:
    rows = np.lib.stride_tricks.as_strided(u8[first:], shape=(count, size), strides=(stride, 1))
    return np.ascontiguousarray(rows).view(dtype).ravel()


def _uniform_run(u8: np.ndarray, pos: int, length: int) -> np.ndarray:
    """The heads of the records from ``pos`` on that are all ``length`` long, up to the
    first that is not (or the end of the buffer): looked at in growing blocks, so a run that
    ends soon costs little."""
    stride = RECORD_SIZE + length
    count = (u8.size - pos) // stride
    found = []
    block = 64
    while count > 0:
        take = min(block, count)
        # the four length bytes of each, as a strided view of the buffer (no index array)
        lens = _strided(u8, pos + 9, take, stride, 4, "<u4")
        off = np.flatnonzero(lens != length)
        m = int(off[0]) if off.size else take
        found.append(pos + stride * np.arange(m, dtype=np.int64))
        if m < take:
            break
        pos += stride * take
        count -= take
        block *= 4
    return np.concatenate(found) if found else np.empty(0, dtype=np.int64)


def open_capture(path: str | os.PathLike, stream: int | None = None) -> Capture:
    """Open a capture for reading (``stream``: one port of it alone), or raise CaptureError
    with one plain line."""
    return Capture(path, stream)


def sniff(path: str) -> bool:
    """True when the file at ``path`` starts like a capture (False when it cannot be read)."""
    try:
        with open(path, "rb") as f:
            return is_capture_head(f.read(len(MAGIC)))
    except OSError:
        return False
