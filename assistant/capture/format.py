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
from dataclasses import dataclass
from typing import Callable, Iterable, Iterator

import numpy as np

from .. import __version__
from ..pathcheck import PathError, check_input, check_output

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


def make_header(*, port: str = "", device: str = "", usb: dict | None = None,
                line: dict | None = None, dtr: bool | None = None, rts: bool | None = None,
                model: str | None = None, notes: str = "", source: str = "link",
                wall_time: float | None = None, mono_ns: int | None = None,
                extra: dict | None = None) -> dict:
    """The header of a new capture: who wrote it, what port with which settings, and the
    clock pair that turns a record's monotonic time into wall-clock time."""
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
        """An EVENT's JSON object ({} for a damaged one)."""
        try:
            value = json.loads(self.data)
        except ValueError:
            return {}
        return value if isinstance(value, dict) else {}


@dataclass
class RecordIndex:
    """Where every record of a stretch sits: arrays for vectorised exports."""

    kinds: np.ndarray  # uint8
    mono_ns: np.ndarray  # int64
    starts: np.ndarray  # int64: offset of each record's bytes within ``data``
    lengths: np.ndarray  # int64
    data: bytes  # the chunk of the file the records were found in
    base: int = 0  # the file offset of data[0]

    def __len__(self) -> int:
        return int(self.kinds.size)


class Capture:
    """A capture file opened for reading.  ``header`` is its header; ``records()`` iterates
    without loading the file.  After a full iteration, ``truncated`` says whether the last
    record was cut off (``truncation`` says it in words)."""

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
            raise CaptureError(f"cannot read {name}: {e.strerror or e}") from None
        try:
            head = self._f.read(MAX_HEADER)
        except OSError as e:
            self._f.close()
            raise CaptureError(f"cannot read {name}: {e.strerror or e}") from None
        try:
            self.header = _parse_header(head, name)
        except CaptureError:
            self._f.close()
            raise
        self.data_start = head.index(b"\n") + 1
        self.size = os.fstat(self._f.fileno()).st_size
        self.truncated = False
        self.truncation = ""
        self.wall0 = float(self.header.get("wall_time") or 0.0)
        self.mono0 = int(self.header.get("mono_ns") or 0)

    def close(self) -> None:
        self._f.close()

    def __enter__(self) -> "Capture":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def wall(self, mono_ns: int) -> float:
        """The wall-clock time of a record."""
        return self.wall0 + (mono_ns - self.mono0) / 1e9

    def chunks(self, start: int | None = None) -> Iterator[RecordIndex]:
        """The records in stretches of about READ_CHUNK bytes, as arrays (vectorised
        exports).  Sets ``truncated`` when the last record is cut off."""
        pos = self.data_start if start is None else start
        self.truncated, self.truncation = False, ""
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
            index, used = _scan(buf, self.path, pos)
            if index is not None:
                index.base = pos
                yield index
            pos += used
            carry = buf[used:]
            if not more:
                if carry:
                    self._cut(len(carry))
                return
            if len(carry) > MAX_RECORD + RECORD_SIZE:  # pragma: no cover - _scan refuses first
                raise CaptureError(f"'{self.path}' is damaged at byte {pos}")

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


def _parse_header(head: bytes, name: str) -> dict:
    if not head:
        raise NotACapture(f"{name} is empty: not a capture (nothing was recorded)")
    if not head.startswith(MAGIC):
        raise NotACapture(f"{name} is not a wheeltec capture (it does not start with the "
                          f"capture header); raw bytes can be decoded with decode --file")
    end = head.find(b"\n")
    if end < 0:
        raise NotACapture(f"{name} is not a complete capture: its header line never ends")
    try:
        header = json.loads(head[:end])
    except ValueError:
        raise NotACapture(f"{name} is damaged: its header is not valid JSON") from None
    if not isinstance(header, dict) or header.get("format") != FORMAT_NAME:
        raise NotACapture(f"{name} is not a wheeltec capture")
    version = str(header.get("version", ""))
    try:
        major = int(version.split(".")[0])
    except ValueError:
        raise NotACapture(f"{name} has no readable format version ({version!r})") from None
    if major > FORMAT_VERSION[0]:
        raise NewerCapture(f"{name} is a capture of format {version}, newer than this program "
                           f"reads ({FORMAT_VERSION[0]}.x): update wheeltec-assistant")
    if major < 1:
        raise NotACapture(f"{name} has an unknown format version ({version!r})")
    return header


_LENGTH = struct.Struct("<I")  # a record's length, at byte 9 of its head
_MONO = np.arange(1, 9)  # a record's monotonic time, bytes 1-8 of its head


def _scan(buf: bytes, path: str, base: int) -> tuple[RecordIndex | None, int]:
    """The whole records at the start of ``buf``, and how many bytes they take.  The loop
    only hops from length to length (the one thing that must be sequential); kinds and
    times are read with numpy afterwards, and a damaged record is reported at the first
    place the record-by-record check would have stopped."""
    starts = array("q")
    add = starts.append
    unpack = _LENGTH.unpack_from
    n = len(buf)
    last = n - RECORD_SIZE
    pos = 0
    while pos <= last:
        (length,) = unpack(buf, pos + 9)
        end = pos + RECORD_SIZE + length
        if end > n or length > MAX_RECORD:
            break
        add(pos)
        pos = end
    heads = np.frombuffer(starts, dtype=np.int64)
    u8 = np.frombuffer(buf, dtype=np.uint8)
    kinds = u8[heads]
    bad = ((kinds < RX) | (kinds > EVENT)).nonzero()[0]
    if bad.size or pos <= last:
        at = int(heads[bad[0]]) if bad.size else pos
        kind, _, length = RECORD.unpack_from(buf, at)
        if kind not in KIND_NAMES or length > MAX_RECORD:
            raise CaptureError(f"'{path}' is damaged at byte {base + at}: no record starts "
                               f"there (kind {kind}, length {length})")
    if not heads.size:
        return None, pos
    monos = np.ascontiguousarray(u8[heads[:, None] + _MONO]).view("<i8").ravel()
    lengths = np.empty(heads.size, dtype=np.int64)
    lengths[:-1] = np.diff(heads) - RECORD_SIZE
    lengths[-1] = pos - heads[-1] - RECORD_SIZE
    return RecordIndex(kinds, monos.astype(np.int64), heads + RECORD_SIZE, lengths, buf), pos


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
