"""Recording from a link: ``Recorder`` writes a capture file, ``BlackBox`` keeps the last
minutes in memory and saves them as one, ``Tee`` lets a link feed both.

Each is a *capture tap*: a link with ``link.recorder = tap`` calls, in its own thread,

    tap.rx(link, mono_s, data)      the bytes of one read, with the link's monotonic stamp
    tap.tx(link, mono_s, data)      the bytes of one write
    tap.status(link, LinkStatus)    open, lost, reconnected, closed
    tap.gap(link, Gap)              the link's own measure of a loss, just before "reconnected"
    tap.modem(link, "dtr"|"rts", on)

A tap never raises into the link and never blocks it for longer than one write to the OS.
``marker(text)`` may be called from any thread (the window's GUI thread).
"""
from __future__ import annotations

import os
import threading
import time
import zlib
from collections import deque
from dataclasses import dataclass
from typing import Callable, Iterable

from ..chassis_models import model_from_url
from ..pathcheck import PathError, check_output, temporary_beside
from .format import (EVENT, RECORD, RX, STREAM_KEYS, TX, CaptureError, CaptureWriter,
                     clock_pair, encode_record, event_payload, make_header,
                     make_streams_header)

BLACK_BOX_SECONDS = 600.0
BLACK_BOX_BYTES = 16 << 20  # bound on what it holds (compressed chunks + the open one)
_CHUNK_BYTES = 64 << 10
_CHUNK_SECONDS = 10.0


def _ns(mono_s: float) -> int:
    return round(mono_s * 1e9)


def link_header(link, *, notes: str = "", model: str | None = None, source: str = "link",
                wall_time: float | None = None, mono_ns: int | None = None) -> dict:
    """A capture header describing ``link`` (a ``assistant.link.Link``) as it is now."""
    s = link.settings
    identity = getattr(link, "identity", None)
    usb = None
    if identity is not None:
        usb = {"vid": f"{identity.vid:04x}", "pid": f"{identity.pid:04x}",
               "serial_number": identity.serial_number, "location": identity.location}
    status = getattr(link, "status", None)
    return make_header(
        port=s.url, device=(status.device if status is not None and status.device else s.url),
        usb=usb, line={"baud": s.baud, "data_bits": s.data_bits, "parity": s.parity,
                       "stop_bits": s.stop_bits, "flow": s.flow},
        dtr=s.dtr, rts=s.rts, model=model if model is not None else model_of(s.url),
        notes=notes, source=source, wall_time=wall_time, mono_ns=mono_ns)


def model_of(url: str) -> str | None:
    """The chassis model when the URL says it (a simulated chassis); else unknown (None):
    a real chassis never reports its model (protocol.md)."""
    model = model_from_url(url)
    return f"sim {model}" if model is not None else None


class _StatusEvents:
    """Turns link states into capture events: open, lost, reconnected, close."""

    def __init__(self) -> None:
        self._lost_at: int | None = None
        self._opened = False
        self._gap: tuple[float, int] | None = None  # the link's Gap: (duration, when)

    def gap(self, gap, mono_ns: int) -> None:
        """The link's Gap, reported at ``mono_ns`` just before the status that says it is
        back: the "reconnected" event keeps its duration and that time, which a replay gives
        back as the Gap the link reported live (the statuses come a little later)."""
        self._gap = (float(gap.duration), mono_ns)

    def stamp(self, status, mono_ns: int) -> int:
        """When the event for ``status`` happened: the Gap's time for the return it reports."""
        if self._gap is not None and self._lost_at is not None \
                and getattr(status.state, "value", "") == "open":
            return self._gap[1]
        return mono_ns

    def event(self, link, status, mono_ns: int) -> bytes | None:
        state = getattr(status.state, "value", str(status.state))
        reason = str(status.reason)
        if state == "open":
            if self._lost_at is not None:
                gap = (mono_ns - self._lost_at) / 1e9 if self._gap is None else self._gap[0]
                self._lost_at = self._gap = None
                return event_payload("reconnected", device=status.device, gap_s=round(gap, 6))
            self._opened = True
            s = link.settings
            return event_payload("open", url=status.url, device=status.device,
                                 settings=reason, baud=s.baud, dtr=s.dtr, rts=s.rts)
        if state == "lost":
            self._lost_at = mono_ns
            return event_payload("lost", reason=reason)
        if state == "closed":
            if status.failure:
                return event_payload("open_failed", reason=reason, failure=status.failure)
            return event_payload("close", reason=reason)
        return None



class _Recording:
    """What a recording into one capture file is, whatever it records (one link or several):
    its file's writer and lock, its start, and its end.  Subclasses set ``started_mono`` when
    the header is written and detach from their links in ``close`` before ``_close_file``."""

    def __init__(self, path: str | os.PathLike, on_error: Callable[[str], None] | None,
                 inputs: Iterable[str | os.PathLike]) -> None:
        self.path = os.fspath(path)
        # ``inputs``: files being read (the capture a replay plays), never written over
        self._writer = CaptureWriter(self.path, on_error=on_error, inputs=inputs)
        self._lock = threading.Lock()
        self.started_mono: float | None = None

    @property
    def error(self) -> str | None:
        return self._writer.error

    @property
    def bytes_written(self) -> int:
        return self._writer.bytes_written

    @property
    def elapsed_s(self) -> float:
        return 0.0 if self.started_mono is None else time.monotonic() - self.started_mono

    @property
    def closed(self) -> bool:
        return self._writer.closed

    def close(self) -> None:
        self._close_file()

    def _close_file(self) -> None:
        """Close the writer (under the lock: a tap may be writing); a file that never got its
        header (the port never opened) is removed: it holds nothing."""
        with self._lock:
            started = self._writer.started
            self._writer.close()
        if not started:
            try:
                os.remove(self.path)
            except OSError:
                pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Recorder(_Recording):
    """Records a link into a capture file.

    The file is created at once (so a folder without write permission is refused here, with
    a CaptureError); the header is written when the link first reports (its USB identity is
    known by then).  ``error`` is set (and ``on_error(text)`` called once, from the link's
    thread) when a write fails; the link runs on and what was written stays readable.
    """

    def __init__(self, path: str | os.PathLike, *, notes: str = "",
                 model: str | Callable[[object], str | None] | None = None,
                 on_error: Callable[[str], None] | None = None, link=None,
                 inputs: Iterable[str | os.PathLike] = ()) -> None:
        super().__init__(path, on_error, inputs)
        self.notes = notes
        self.model = model
        self._events = _StatusEvents()
        self._link = None
        self.rx_bytes = 0
        self.tx_bytes = 0
        if link is not None:
            self.attach(link)

    # -- for the window and the command line (any thread) ------------------------------------

    def attach(self, link) -> "Recorder":
        """Start recording ``link`` (sets ``link.recorder``; running or not)."""
        self._link = link
        link.recorder = self
        return self

    def marker(self, text: str = "") -> bool:
        """A user's marker (a note at this moment); False when nothing could be written."""
        return self._event(time.monotonic_ns(), event_payload("marker", text=str(text)))

    def close(self) -> None:
        """Stop recording (detaches from the link).  A file that never got its header (the
        port never opened) is removed: it holds nothing."""
        link = self._link
        if link is not None and getattr(link, "recorder", None) is self:
            link.recorder = None
        self._close_file()

    # -- the tap (the link's thread) ----------------------------------------------------------

    def rx(self, link, mono_s: float, data: bytes) -> None:
        mono_ns = _ns(mono_s)
        if self._begin(link, first_ns=mono_ns) and \
                self._writer.write_raw(encode_record(RX, mono_ns, data)):
            self.rx_bytes += len(data)

    def rx_reads(self, link, reads: list[tuple[bytes, float]]) -> None:
        """The reads of one hand-over, each its own record with its own time, in one write
        (the link stamps reads as they arrive and hands them over a few times a second)."""
        if not reads:
            return
        first_ns = _ns(reads[0][1])
        if self._begin(link, first_ns=first_ns) and self._writer.write_raw(
                b"".join(encode_record(RX, _ns(mono), data) for data, mono in reads)):
            self.rx_bytes += sum(len(data) for data, _ in reads)

    def tx(self, link, mono_s: float, data: bytes) -> None:
        mono_ns = _ns(mono_s)
        if self._begin(link, first_ns=mono_ns) and \
                self._writer.write_raw(encode_record(TX, mono_ns, data)):
            self.tx_bytes += len(data)

    def status(self, link, status) -> None:
        mono_ns = self._events.stamp(status, time.monotonic_ns())
        payload = self._events.event(link, status, mono_ns)
        if payload is None:
            return
        if not self._writer.started and getattr(status.state, "value", "") != "open":
            return  # a port that never opened leaves no capture behind
        if self._begin(link, joined=False):
            self._writer.write_raw(encode_record(EVENT, mono_ns, payload))

    def gap(self, link, gap) -> None:
        self._events.gap(gap, time.monotonic_ns())

    def modem(self, link, line: str, on: bool) -> None:
        if self._begin(link):
            self._event(time.monotonic_ns(), event_payload("modem", line=line, on=bool(on)))

    def _event(self, mono_ns: int, payload: bytes) -> bool:
        if not self._writer.started and not self._begin(self._link):
            return False
        return self._writer.write_raw(encode_record(EVENT, mono_ns, payload))

    def _begin(self, link, joined: bool = True, first_ns: int | None = None) -> bool:
        """The header, the first time anything arrives; False when nothing can be written.
        ``first_ns``: the time of the record it is written for.  A read is stamped before the
        link hands it over, so the header's clock pair starts at that stamp when it is the
        earlier: a replay from the start (and an export's t_rel_s) includes the first read of
        a recording that joined an open link."""
        writer = self._writer
        if writer.started:
            return writer.error is None
        if link is None:
            return False
        with self._lock:
            if writer.started or writer.closed:
                return writer.started and writer.error is None
            wall_now, now_ns = clock_pair()
            mono_ns = now_ns if first_ns is None else min(now_ns, first_ns)
            wall = wall_now - (now_ns - mono_ns) / 1e9
            try:
                # (a callable: the model as it is when the port first reports, from the link)
                model = self.model(link) if callable(self.model) else self.model
                header = link_header(link, notes=self.notes, model=model,
                                     wall_time=wall, mono_ns=mono_ns)
            except Exception as e:  # noqa: BLE001 - never into the link
                header = make_header(port=str(getattr(link.settings, "url", "")),
                                     notes=self.notes, extra={"header_error": str(e)},
                                     wall_time=wall, mono_ns=mono_ns)
            self.started_mono = time.monotonic()
            if not writer.start(header):
                return False
            state = getattr(getattr(link, "status", None), "state", None)
            if joined and getattr(state, "value", None) == "open":  # a link already open
                writer.write_raw(encode_record(EVENT, time.monotonic_ns(), event_payload(
                    "recording", state="open", device=link.status.device)))
        return writer.error is None


class StreamsRecorder(_Recording):
    """Records several links into one capture (format 2.0, a stream per link, in the order
    given), for ``monitor --record`` of several ports.  The file is made at once
    (CaptureError); the header, listing every link as it is then, is written when the first
    of them reports, on a clock pair read here (before any link runs: no stream's first read
    is stamped before it).  Each link gets its own tap (``taps[i]``, set as its
    ``link.recorder``); they share the writer, whose writes are each one system call under
    its lock, so records of two links never interleave inside one another."""

    def __init__(self, path: str | os.PathLike, links: list, *, notes: str = "",
                 on_error: Callable[[str], None] | None = None,
                 inputs: Iterable[str | os.PathLike] = (), attach: bool = True,
                 model: Callable[[object], str | None] | None = None) -> None:
        super().__init__(path, on_error, inputs)
        self.notes = notes
        self._links = list(links)
        # ``model(link)``: the model a stream's header names when its URL names none (the
        # window's drive panel's); called in a link's thread, once, with the header
        self._model = model
        self._clock = clock_pair()
        self.taps = [_StreamTap(self, i) for i in range(len(self._links))]
        if attach:  # (the window puts each tap in its port's Tee beside the black box)
            for link, tap in zip(self._links, self.taps):
                link.recorder = tap

    def close(self) -> None:
        """Stop recording every link; a file that never got its header is removed."""
        for link, tap in zip(self._links, self.taps):
            if getattr(link, "recorder", None) is tap:
                link.recorder = None
        self._close_file()

    def _write(self, encoded: bytes) -> bool:
        return self._writer.write_raw(encoded)

    def _begin(self) -> bool:
        writer = self._writer
        if writer.started:
            return writer.error is None
        with self._lock:
            if writer.started or writer.closed:
                return writer.started and writer.error is None
            streams = []
            for link in self._links:
                try:
                    model = self._model(link) if self._model is not None else None
                    h = link_header(link, model=model)
                    streams.append({k: h.get(k) for k in STREAM_KEYS})
                except Exception:  # noqa: BLE001 - never into the link
                    streams.append({"port": str(getattr(link.settings, "url", ""))})
            wall, mono = self._clock
            header = make_streams_header(streams, notes=self.notes, wall_time=wall,
                                         mono_ns=mono)
            self.started_mono = time.monotonic()
            writer.start(header)
        return writer.error is None


class _StreamTap:
    """One link's tap of a StreamsRecorder: its records carry its stream id."""

    def __init__(self, owner: StreamsRecorder, stream: int) -> None:
        self._owner = owner
        self.stream = stream
        self._events = _StatusEvents()
        self._joined = False  # the "recording" event of a link already open, once

    def _record(self, kind: int, mono_ns: int, data: bytes) -> bool:
        return self._owner._write(encode_record(kind, mono_ns, data, self.stream))

    def _ready(self, link, joined: bool = True) -> bool:
        if not self._owner._begin():
            return False
        if joined and not self._joined:
            self._joined = True
            state = getattr(getattr(link, "status", None), "state", None)
            if getattr(state, "value", None) == "open":  # a link open before it was recorded
                self._record(EVENT, time.monotonic_ns(), event_payload(
                    "recording", state="open", device=link.status.device))
        return True

    def rx(self, link, mono_s: float, data: bytes) -> None:
        if self._ready(link):
            self._record(RX, _ns(mono_s), data)

    def rx_reads(self, link, reads: list[tuple[bytes, float]]) -> None:
        if reads and self._ready(link):
            self._owner._write(b"".join(encode_record(RX, _ns(mono), data, self.stream)
                                        for data, mono in reads))

    def tx(self, link, mono_s: float, data: bytes) -> None:
        if self._ready(link):
            self._record(TX, _ns(mono_s), data)

    def status(self, link, status) -> None:
        mono_ns = self._events.stamp(status, time.monotonic_ns())
        payload = self._events.event(link, status, mono_ns)
        if payload is None:
            return
        opened = getattr(status.state, "value", "") == "open"
        if not opened and not self._owner._writer.started:
            return  # ports that never opened leave no capture behind
        if opened:
            self._joined = True  # opened while recorded: its "open" says it
        if self._ready(link, joined=False):
            self._record(EVENT, mono_ns, payload)

    def gap(self, link, gap) -> None:
        self._events.gap(gap, time.monotonic_ns())

    def modem(self, link, line: str, on: bool) -> None:
        if self._ready(link):
            self._record(EVENT, time.monotonic_ns(),
                         event_payload("modem", line=line, on=bool(on)))

    def marker(self, text: str = "") -> bool:
        return self._owner._begin() and self._record(
            EVENT, time.monotonic_ns(), event_payload("marker", text=str(text)))

    # what the window shows of a recording, the whole capture's (every stream's)
    owner = property(lambda self: self._owner)
    path = property(lambda self: self._owner.path)
    error = property(lambda self: self._owner.error)
    bytes_written = property(lambda self: self._owner.bytes_written)
    elapsed_s = property(lambda self: self._owner.elapsed_s)


@dataclass
class _Chunk:
    first_ns: int
    last_ns: int
    size: int  # bytes of encoded records it holds
    data: bytes | bytearray  # compressed once closed
    closed: bool = False


class BlackBox:
    """The last ``seconds`` of a link's traffic (and at most ``max_bytes`` of memory), kept
    as encoded capture records in zlib-compressed chunks; ``save(path)`` writes them out as
    a capture.  A tap: attach it with ``link.recorder = box`` (or inside a ``Tee``).
    ``clock_ns`` is the monotonic clock the link stamps its reads on (its events and the
    save's "now" are read from it)."""

    def __init__(self, seconds: float = BLACK_BOX_SECONDS, max_bytes: int = BLACK_BOX_BYTES,
                 clock_ns: Callable[[], int] = time.monotonic_ns) -> None:
        if not seconds > 0 or max_bytes < _CHUNK_BYTES:
            raise ValueError("a black box needs a positive time span and at least 64 KiB")
        self.seconds = float(seconds)
        self.max_bytes = int(max_bytes)
        self._clock_ns = clock_ns
        self._chunks: deque[_Chunk] = deque()
        self._held = 0  # bytes held in memory (compressed closed chunks + the open one)
        self._lock = threading.Lock()
        self._events = _StatusEvents()
        self._link = None
        self._header: dict | None = None  # the link as it was when last opened

    # -- the tap ---------------------------------------------------------------------------

    def rx(self, link, mono_s: float, data: bytes) -> None:
        self._link = link
        self._append(RX, _ns(mono_s), data)

    def rx_reads(self, link, reads: list[tuple[bytes, float]]) -> None:
        self._link = link
        for data, mono in reads:
            self._append(RX, _ns(mono), data)

    def tx(self, link, mono_s: float, data: bytes) -> None:
        self._link = link
        self._append(TX, _ns(mono_s), data)

    def status(self, link, status) -> None:
        self._link = link
        mono_ns = self._events.stamp(status, self._clock_ns())
        payload = self._events.event(link, status, mono_ns)
        if payload is not None:
            self._append(EVENT, mono_ns, payload)

    def gap(self, link, gap) -> None:
        self._events.gap(gap, self._clock_ns())

    def modem(self, link, line: str, on: bool) -> None:
        self._append(EVENT, self._clock_ns(), event_payload("modem", line=line, on=bool(on)))

    def marker(self, text: str = "") -> None:
        self._append(EVENT, self._clock_ns(), event_payload("marker", text=str(text)))

    # -- for the window ----------------------------------------------------------------------

    @property
    def memory_bytes(self) -> int:
        return self._held

    @property
    def span_s(self) -> float:
        """How many seconds of traffic it holds now."""
        with self._lock:
            if not self._chunks:
                return 0.0
            return (self._chunks[-1].last_ns - self._chunks[0].first_ns) / 1e9

    def clear(self) -> None:
        with self._lock:
            self._chunks.clear()
            self._held = 0

    def save(self, path: str | os.PathLike, *, notes: str = "", model: str | None = None,
             inputs: Iterable[str | os.PathLike] = ()) -> int:
        """Write what it holds (the last ``seconds``) as a capture; returns the number of
        records written.  Raises CaptureError (one plain line) when the file cannot be
        written, or is one of ``inputs`` (a capture being replayed); the box keeps its
        contents either way."""
        # The clock pair first, and read together: it was read apart, the wall clock after
        # the box's lock and the chunks' decompression, and every time the capture gave was
        # that much late (10-11 ms against the pane's, a recording's and the link's stamps).
        # The box's own clock (injected in tests) gives "now"; the system pair, read at
        # once, turns it into wall time.
        wall_now, pair_ns = clock_pair()
        now_ns = self._clock_ns()
        if self._clock_ns is time.monotonic_ns:
            now_ns = pair_ns
        cutoff = now_ns - int(self.seconds * 1e9)
        with self._lock:
            chunks = [(c.data if not c.closed else zlib.decompress(c.data)) for c in self._chunks
                      if c.last_ns >= cutoff]
            chunks = [bytes(c) for c in chunks]
        link = self._link
        if link is not None:
            header = link_header(link, notes=notes, model=model, source="black box",
                                 wall_time=wall_now, mono_ns=now_ns)
        else:
            header = make_header(notes=notes, source="black box", wall_time=wall_now,
                                 mono_ns=now_ns)
        header["black_box_seconds"] = self.seconds
        # written under a temporary name and renamed when complete: a failed save leaves
        # no file, and never half of one over an older capture of the same name
        try:
            target = check_output(path, "capture", inputs=inputs)
        except PathError as e:
            raise CaptureError(str(e)) from None
        temp = temporary_beside(target)
        try:
            writer = CaptureWriter(temp)
        except CaptureError as e:
            raise CaptureError(str(e).replace(temp, os.fspath(path))) from None
        count, saved = 0, False
        try:
            if writer.start(header):
                for data in chunks:
                    kept, n = _records_since(data, cutoff)
                    if kept and not writer.write_raw(kept):
                        break
                    count += n
            writer.close()
            if writer.reason is None:
                os.replace(temp, target)
                saved = True
        except OSError as e:
            writer.reason = writer.reason or e.strerror or str(e)
        finally:
            writer.close()
            if not saved:
                try:
                    os.remove(temp)
                except OSError:
                    pass
        if not saved:
            raise CaptureError(f"cannot write '{os.fspath(path)}': {writer.reason}")
        return count

    # -- inside ----------------------------------------------------------------------------

    def _append(self, kind: int, mono_ns: int, data: bytes) -> None:
        try:
            record = encode_record(kind, mono_ns, data)
            with self._lock:
                chunk = self._chunks[-1] if self._chunks else None
                if chunk is None or chunk.closed:
                    chunk = _Chunk(mono_ns, mono_ns, 0, bytearray())
                    self._chunks.append(chunk)
                chunk.data += record
                chunk.size += len(record)
                chunk.last_ns = mono_ns
                self._held += len(record)
                if chunk.size >= _CHUNK_BYTES or mono_ns - chunk.first_ns > _CHUNK_SECONDS * 1e9:
                    packed = zlib.compress(bytes(chunk.data), 1)
                    self._held += len(packed) - chunk.size
                    chunk.data, chunk.closed = packed, True
                self._trim(mono_ns)
        except Exception:  # noqa: BLE001 - a black box must never stop the link
            pass

    def _trim(self, now_ns: int) -> None:
        cutoff = now_ns - int(self.seconds * 1e9)
        while len(self._chunks) > 1 and (self._chunks[0].last_ns < cutoff
                                         or self._held > self.max_bytes):
            old = self._chunks.popleft()
            self._held -= len(old.data)


def _records_since(data: bytes, cutoff_ns: int) -> tuple[bytes, int]:
    """The encoded records of ``data`` from the first one at or after ``cutoff_ns``."""
    pos, n, start, count = 0, len(data), None, 0
    size = RECORD.size
    while pos + size <= n:
        _, mono, length = RECORD.unpack_from(data, pos)
        if start is None and mono >= cutoff_ns:
            start = pos
        if start is not None:
            count += 1
        pos += size + length
    return (data[start:pos] if start is not None else b""), count


class Tee:
    """Several taps on one link (the black box always, a recording now and then).  Taps are
    added and removed from any thread."""

    def __init__(self, *taps) -> None:
        self._taps = tuple(taps)
        self._lock = threading.Lock()

    @property
    def taps(self) -> tuple:
        return self._taps

    def add(self, tap) -> None:
        with self._lock:
            if tap not in self._taps:
                self._taps = self._taps + (tap,)

    def remove(self, tap) -> None:
        with self._lock:
            self._taps = tuple(t for t in self._taps if t is not tap)

    def _each(self, name: str, *args) -> None:
        for tap in self._taps:
            try:
                getattr(tap, name)(*args)
            except Exception:  # noqa: BLE001 - one tap's slip must not cost the others
                pass

    def rx(self, link, mono_s: float, data: bytes) -> None:
        self._each("rx", link, mono_s, data)

    def rx_reads(self, link, reads: list[tuple[bytes, float]]) -> None:
        for tap in self._taps:
            try:
                tap_reads(tap, link, reads)
            except Exception:  # noqa: BLE001 - one tap's slip must not cost the others
                pass

    def tx(self, link, mono_s: float, data: bytes) -> None:
        self._each("tx", link, mono_s, data)

    def status(self, link, status) -> None:
        self._each("status", link, status)

    def gap(self, link, gap) -> None:
        self._each("gap", link, gap)

    def modem(self, link, line: str, on: bool) -> None:
        self._each("modem", link, line, on)


def tap_reads(tap, link, reads: list[tuple[bytes, float]]) -> None:
    """Hand a tap the reads of one hand-over: in one call where it takes them so, else read by
    read."""
    many = getattr(tap, "rx_reads", None)
    if many is not None:
        many(link, reads)
    else:
        for data, mono in reads:
            tap.rx(link, mono, data)
