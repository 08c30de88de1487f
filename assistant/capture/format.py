"""The capture file: one JSON header line, then binary records, written append-only.

Layout (little-endian)::

    {"format": "wheeltec-capture", "version": "1.0", ...}\\n      the header, one ASCII line
    u8 kind | u64 monotonic time, ns | u32 length | length bytes    a record, repeated

Kinds: 1 = RX (bytes read from the port), 2 = TX (bytes written to it), 3 = EVENT (a small
JSON object: ``{"event": "open" | "close" | "lost" | "reconnected" | "settings" | "modem" |
"marker" | ..., ...}``).  The wall-clock time of a record is ``header["wall_time"] +
(mono_ns - header["mono_ns"]) / 1e9``.  A reader of version 1.x reads any 1.y (unknown header
keys and event names are skipped); a 2.0 file is refused.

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


def encode_record(kind: int, mono_ns: int, data: bytes) -> bytes:
    return RECORD.pack(kind, mono_ns, len(data)) + data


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
    counts the records left out."""

    def __init__(self, path: str | os.PathLike) -> None:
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
        self.size = os.fstat(self._f.fileno()).st_size
        self.truncated = False
        self.truncation = ""
        self._header_problems: list[tuple[int, str]] = []
        self.header = self._checked_header(header, head, _first_mono(head, self.data_start))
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
            index, used, stop = _scan(buf, pos)
            if index is not None:
                index.base = pos
                index = self._checked(index, pos)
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
        place = np.cumsum(keep) - 1
        return RecordIndex(index.kinds[keep], index.mono_ns[keep], index.starts[keep],
                           index.lengths[keep], data, index.base,
                           {int(place[i]): ev for i, ev in events.items()})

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
            for k, m, s, n in zip(index.kinds.tolist(), index.mono_ns.tolist(),
                                  index.starts.tolist(), index.lengths.tolist()):
                yield Record(k, m, data[s:s + n])

    def _cut(self, leftover: int) -> None:
        self.truncated = True
        self.truncation = (f"'{self.path}' ends inside a record ({leftover} bytes of it "
                           f"are there): the recording was cut off; everything before it "
                           f"is read")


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
    if major > FORMAT_VERSION[0]:
        raise NewerCapture(_say(QT_TRANSLATE_NOOP(
            "capture", "{name} is a capture of format {version}, newer than this program "
            "reads ({major}.x): update wheeltec-assistant"), name=name, version=version,
            major=FORMAT_VERSION[0]))
    if major < 1:
        raise NotACapture(_say(QT_TRANSLATE_NOOP(
            "capture", "{name} has an unknown format version ({version})"), name=name,
            version=repr(version)))
    return header


def _first_mono(head: bytes, data_start: int) -> int | None:
    """The time of the first record when it is in ``head`` and sane (the stand-in clock of
    a header whose own is damaged)."""
    if len(head) < data_start + RECORD_SIZE:
        return None
    kind, mono, _ = RECORD.unpack_from(head, data_start)
    return mono if kind in KIND_NAMES and mono <= checks.MONO_MAX_NS else None


_LENGTH = struct.Struct("<I")  # a record's length, at byte 9 of its head
_RUN_PROBE = 8  # records of one length in a row before the rest of the run is looked for


def _scan(buf: bytes, base: int) -> tuple[RecordIndex | None, int, tuple[int, int, int] | None]:
    """The whole records at the start of ``buf``, how many bytes they take, and where no
    record starts (file offset, kind, length) when the chain of lengths hit damage.  The loop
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
    bad = ((kinds < RX) | (kinds > EVENT)).nonzero()[0]
    if bad.size:
        cut = int(bad[0])
        pos = int(heads[cut])
        heads, kinds = heads[:cut], kinds[:cut]
        kind, _, length = RECORD.unpack_from(buf, pos)
        stop = (base + pos, kind, length)
    elif pos <= last:
        kind, _, length = RECORD.unpack_from(buf, pos)
        if kind not in KIND_NAMES or length > MAX_RECORD:
            stop = (base + pos, kind, length)
    if not heads.size:
        return None, pos, stop
    monos = np.concatenate([_bytes_at(u8, h + 1, stride, 8, "<i8") for h, stride in pieces])
    monos = monos[:heads.size]
    lengths = np.empty(heads.size, dtype=np.int64)
    lengths[:-1] = np.diff(heads) - RECORD_SIZE
    lengths[-1] = pos - heads[-1] - RECORD_SIZE
    return RecordIndex(kinds, monos, heads + RECORD_SIZE, lengths, buf), pos, stop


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


def open_capture(path: str | os.PathLike) -> Capture:
    """Open a capture for reading, or raise CaptureError with one plain line."""
    return Capture(path)


def sniff(path: str) -> bool:
    """True when the file at ``path`` starts like a capture (False when it cannot be read)."""
    try:
        with open(path, "rb") as f:
            return is_capture_head(f.read(len(MAGIC)))
    except OSError:
        return False
