"""Playing a capture back: a ``Player`` delivers the RX bytes of a capture at their recorded
pace (or as fast as they are read), with the transport controls a window needs.

The ``replay://`` port (``protocol_replay.py``) reads from a player, so a replay goes through
the link, the parser and every view exactly as live traffic does.  Each read the port returns
is split back into the reads that were recorded, each stamped with its recorded time, so the
events a replay produces are the ones seen live, at the times they were seen.  What was
recorded between the reads comes back in its place among them (``recorded``): the writes, and
the port lost and back, which the link turns into the Sent and Gap it reported live.
"""
from __future__ import annotations

import bisect
import itertools
import math
import os
import threading
import time
import urllib.parse
import weakref
from collections import deque
from dataclasses import dataclass
from typing import Iterator

import serial

from ..protocol.codec import ProtocolError, check_frame
from ..protocol.fields import COMMAND
from .format import EVENT, RECORD_SIZE, RX, TX, Capture, CaptureError, Record

# How many bytes of due records a read or in_waiting looks at, at most (speed 0 makes the
# whole file due at once; a read stays a sensible size).
MAX_READ = 1 << 16
MAX_PIECES = 4096  # reads, writes and events one read hands over, at most
_players: "weakref.WeakValueDictionary[int, Player]" = weakref.WeakValueDictionary()
_ids = itertools.count(1)


class ReplayError(CaptureError, serial.SerialException):
    """A replay that cannot be opened or a URL it cannot honour.  A SerialException (what
    ``serial_for_url`` callers catch) and a CaptureError; ``str()`` is one plain line."""

    url_problem = True  # the link says this message as it is (link/urls.py)


class ReplayWriteRefused(serial.SerialException):
    """Bytes were written to a replayed capture: it is a recording, nothing receives them."""

    refused = True  # the link reports it and carries on (it is not a lost port)


class ReplayEnded(serial.SerialException):
    """The capture has been played to its end; ``truncation`` (the reader's words, else "")
    when that end is where the file was cut off inside a record."""

    end_of_stream = True  # the link closes normally instead of reconnecting

    def __init__(self, message: str, truncation: str = "") -> None:
        super().__init__(message)
        self.truncation = truncation


@dataclass(frozen=True)
class Replayed:
    """Something recorded between two reads, given back in its place among them: ``what`` is
    "tx" (``data`` was written; ``kind`` as the link says it: "command", "zero" or "raw"),
    "lost" (the port went away: the link decides what its parser holds, as it did live) or
    "back" (the port came back; ``lost_wall`` is when it went).  Times are the recorded ones:
    ``wall`` in epoch seconds, ``mono`` in the recording's monotonic seconds."""

    what: str
    wall: float
    mono: float
    data: bytes = b""
    kind: str = ""
    reason: str = ""
    lost_wall: float = 0.0


# A write or an event counts this many bytes against what a read looks ahead at (they carry
# no RX bytes, and a capture of writes alone must not be read whole into memory).
_EXTRA_COST = RECORD_SIZE


@dataclass(frozen=True)
class Marker:
    t_s: float  # seconds from the capture's start
    text: str


@dataclass(frozen=True)
class GapSpan:
    lost_s: float
    back_s: float | None  # None: the link never came back in this capture
    reason: str

    @property
    def duration_s(self) -> float | None:
        return None if self.back_s is None else self.back_s - self.lost_s


class Player:
    """One capture being played.  Every method is safe from any thread; the port reads from
    one thread.  Times are seconds from the capture's start (the header's clock pair).

    ``speed`` 0 = as fast as read; ``loop`` starts again at the end (the recorded clock goes
    on, so plots do not jump back); ``hold_at_end`` pauses at the end instead of ending the
    port (the window wants to seek back; ``monitor`` wants it to end).
    """

    def __init__(self, path: str | os.PathLike, *, speed: float = 1.0, loop: bool = False,
                 start_s: float = 0.0, hold_at_end: bool = False,
                 stream: int | None = None) -> None:
        _check_speed(speed)
        self.path = os.fspath(path)
        # ``stream``: which port of a capture of several (``streams(path)``); one is played
        self._scan = Capture(self.path, stream)  # raises CaptureError in one line
        if self._scan.multi and stream is None:
            listed = ", ".join(f"?stream={s['id']} ({s['port'] or s['name']})"
                               for s in self._scan.streams)
            self._scan.close()
            raise ReplayError(f"'{self.path}' holds {len(self._scan.streams)} ports; replay "
                              f"one at a time: {listed}")
        self.stream = stream
        try:
            self._open(speed, loop, start_s, hold_at_end)
        except BaseException:
            self._scan.close()  # no Player: nobody else would close it
            raise

    def _open(self, speed: float, loop: bool, start_s: float, hold_at_end: bool) -> None:
        self.header = self._scan.header
        self._mono0 = self._scan.mono0
        self._wall0 = self._scan.wall0
        self._chunk_pos: list[int] = []  # file offset of each chunk's first record
        self._chunk_mono: list[int] = []  # and its time
        self.events: list[tuple[float, dict]] = []
        self.markers: list[Marker] = []
        self.gaps: list[GapSpan] = []
        self.rx_records = 0
        self.rx_bytes = 0
        first = last = None
        lost: tuple[float, str] | None = None
        try:
            for index in self._scan.chunks():
                self._chunk_pos.append(index.base)
                self._chunk_mono.append(int(index.mono_ns[0]))
                if first is None:
                    first = int(index.mono_ns[0])
                last = int(index.mono_ns[-1])
                rx = index.kinds == RX
                self.rx_records += int(rx.sum())
                self.rx_bytes += int(index.lengths[rx].sum())
                for i in (index.kinds == EVENT).nonzero()[0].tolist():
                    rec_t = (int(index.mono_ns[i]) - self._mono0) / 1e9
                    ev = index.event(i)
                    self.events.append((rec_t, ev))
                    name = ev.get("event")
                    if name == "marker":
                        self.markers.append(Marker(rec_t, str(ev.get("text", ""))))
                    elif name == "lost":
                        lost = (rec_t, str(ev.get("reason", "")))
                    elif name == "reconnected" and lost is not None:
                        self.gaps.append(GapSpan(lost[0], rec_t, lost[1]))
                        lost = None
        finally:
            self.truncated, self.truncation = self._scan.truncated, self._scan.truncation
            # what was skipped (damaged header fields, impossible times, broken events) or
            # ended the reading early, one line each, and all of it in one line
            self.problems, self.damage = list(self._scan.problems), self._scan.damage
        if lost is not None:
            self.gaps.append(GapSpan(lost[0], None, lost[1]))
        self._first_ns = self._mono0 if first is None else min(first, self._mono0)
        self._last_ns = self._mono0 if last is None else last
        self.duration_s = max(0.0, (self._last_ns - self._mono0) / 1e9)

        self._cond = threading.Condition()
        self._speed = float(speed)
        self.loop = bool(loop)
        self.hold_at_end = bool(hold_at_end)
        self._paused = False
        self.generation = 0  # +1 at every seek: the stream jumped (views may start afresh)
        self._loop_ns = 0  # added to recorded times after each loop
        # Records to come: [mono_ns (looped), RX bytes, None], or [mono_ns, b"", (TX, bytes)]
        # or [mono_ns, b"", (EVENT, event)]: what the link is given in its place among them.
        self._ahead: deque[list] = deque()
        self._records: Iterator | None = None
        self._exhausted = False
        self._delivered_ns = self._mono0  # recorded time of the last byte delivered
        # (bytes, mono_ns, None) for each RX piece of the last read, (0, mono_ns, (TX or
        # EVENT, ...)) for what was recorded between them
        self._segments: list[tuple[int, int, tuple | None]] = []
        self._origin_real = time.monotonic()
        self._origin_ns = self._mono0
        self.id = next(_ids)
        _players[self.id] = self
        self._seek_locked(start_s)

    # -- the transport (any thread) ------------------------------------------------------------

    def url(self) -> str:
        """The ``replay://`` URL that opens a port reading from this player."""
        return f"replay://{urllib.parse.quote(self.path)}?player={self.id}"

    @property
    def speed(self) -> float:
        return self._speed

    def set_speed(self, speed: float) -> None:
        _check_speed(speed)
        with self._cond:
            self._anchor()
            self._speed = float(speed)
            self._cond.notify_all()

    @property
    def paused(self) -> bool:
        return self._paused

    def pause(self) -> None:
        with self._cond:
            self._anchor()
            self._paused = True

    def play(self) -> None:
        with self._cond:
            self._anchor()
            if self.finished:  # play after the end starts again, as players do
                self._seek_locked(0.0)
            self._paused = False
            self._cond.notify_all()

    def seek(self, t_s: float) -> None:
        """Go to ``t_s`` seconds from the start; the next bytes delivered are the first
        recorded at or after it."""
        with self._cond:
            self._seek_locked(t_s)
            self._cond.notify_all()

    @property
    def position_s(self) -> float:
        """Where the replay is, in recorded seconds from the start."""
        with self._cond:
            if self._speed == 0 or self._paused or self.finished:
                at = self._delivered_ns if not self._paused else self._origin_ns
            else:
                at = self._rec_now()
            return min(self.duration_s, max(0.0, (at - self._loop_ns - self._mono0) / 1e9))

    def follow(self, leader: "Player") -> None:
        """Play on ``leader``'s clock: the same recorded time now, the same pace (the streams
        of one capture, each on a player of its own, kept together by one transport)."""
        with leader._cond:
            origin_ns, origin_real = leader._origin_ns, leader._origin_real
        with self._cond:
            self._origin_ns, self._origin_real = origin_ns, origin_real
            self._cond.notify_all()

    @property
    def finished(self) -> bool:
        """Every RX byte has been delivered and the capture does not loop."""
        return self._exhausted and not self._ahead

    def wall_time(self, t_s: float) -> float:
        return self._wall0 + t_s

    # -- the port's side (one reading thread) -------------------------------------------------

    def due(self) -> int:
        """How many bytes are due now (at most MAX_READ)."""
        with self._cond:
            return self._due_bytes(self._rec_now(), MAX_READ)

    def read(self, size: int, timeout: float | None, cancelled=lambda: False) -> bytes:
        """Up to ``size`` due bytes, waiting up to ``timeout`` (None: for ever) for the first
        ones.  Raises ReplayEnded once everything was delivered (unless held at the end)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._cond:
            self._segments = []
            while True:
                out = self._take(size)
                if out or self._segments:  # a write or a gap with no byte after it yet: now
                    return out
                if self.finished:
                    if not self.hold_at_end:
                        raise ReplayEnded("the capture has been played to its end",
                                          self.truncation if self.truncated else "")
                    if not self._paused:
                        self._anchor()
                        self._paused = True
                if timeout == 0 or cancelled():
                    return b""
                wait = self._wait_for_next()
                if deadline is not None:
                    wait = min(wait, deadline - time.monotonic())
                    if wait <= 0:
                        return b""
                self._cond.wait(wait)

    def stamps(self, data: bytes) -> list[tuple[bytes, float, float]]:
        """``data`` (what the last read returned) cut back into the recorded reads, each with
        its recorded wall-clock and monotonic time; for b"" the recorded time now."""
        with self._cond:
            if not data:
                now = self._rec_now()  # a flush when the line went quiet: the time now
                at = self._delivered_ns if math.isinf(now) else max(int(now), self._delivered_ns)
                return [(data, self._wall(at), at / 1e9)]
            return [x for x in self._recorded(data) if isinstance(x, tuple)]

    def recorded(self, data: bytes) -> list[tuple[bytes, float, float] | Replayed]:
        """What the last read took, in recorded order: its bytes (``data``) cut back into the
        recorded reads as ``stamps`` gives them, and a ``Replayed`` for each write, loss and
        return recorded between them (for b"": those alone, when the read found no byte)."""
        with self._cond:
            return self._recorded(data)

    @property
    def recorded_waiting(self) -> bool:
        """The last read found writes or events due but no bytes: ``recorded(b"")`` has them."""
        with self._cond:
            return bool(self._segments) and not any(n for n, _, _ in self._segments)

    def wake(self) -> None:
        with self._cond:
            self._cond.notify_all()

    def close(self) -> None:
        with self._cond:
            self._replace_records(None)
            self._cond.notify_all()
        self._scan.close()

    def __enter__(self) -> "Player":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _replace_records(self, records: Iterator | None) -> None:
        """The condition held.  The iteration it replaces is closed now, not when collected:
        its file would otherwise stay open until a collection of the cycle it sits in, which
        may finalize the file before the iteration's own ``finally`` (a ResourceWarning)."""
        old, self._records = self._records, records
        if old is not None:
            old.close()

    # -- inside (the condition held) -------------------------------------------------------

    def _wall(self, mono_ns: int) -> float:
        return self._wall0 + (mono_ns - self._mono0) / 1e9

    def _recorded(self, data: bytes) -> list:
        segments = self._segments
        if sum(n for n, _, _ in segments) != len(data):
            # not what this player's last read returned: all of it at the time now
            now = self._rec_now()
            at = self._delivered_ns if math.isinf(now) else max(int(now), self._delivered_ns)
            return [(data, self._wall(at), at / 1e9)] if data else []
        out, pos = [], 0
        for n, mono_ns, extra in segments:
            if extra is None:
                out.append((data[pos:pos + n], self._wall(mono_ns), mono_ns / 1e9))
                pos += n
            else:
                out.append(self._replayed(mono_ns, *extra))
        return out

    def _replayed(self, mono_ns: int, kind: int, what) -> Replayed:
        wall, mono = self._wall(mono_ns), mono_ns / 1e9
        if kind == TX:
            return Replayed("tx", wall, mono, what, kind=sent_kind(what))
        event = what
        if event.get("event") == "lost":
            return Replayed("lost", wall, mono, reason=str(event.get("reason", "")))
        gap = event.get("gap_s")
        gap = float(gap) if isinstance(gap, (int, float)) and math.isfinite(gap) and gap >= 0 \
            else 0.0
        return Replayed("back", wall, mono, lost_wall=wall - gap)

    def _rec_now(self) -> float:
        if self._paused:
            return self._origin_ns
        if self._speed == 0:
            return math.inf
        return self._origin_ns + (time.monotonic() - self._origin_real) * 1e9 * self._speed

    def _anchor(self) -> None:
        now = self._rec_now()
        if math.isinf(now):
            now = self._delivered_ns
        self._origin_ns = now
        self._origin_real = time.monotonic()

    def _seek_locked(self, t_s: float) -> None:
        if not math.isfinite(t_s):
            raise ValueError(f"cannot seek to {t_s}")
        t_s = min(max(0.0, float(t_s)), self.duration_s)
        target = self._mono0 + round(t_s * 1e9)
        i = max(0, bisect.bisect_right(self._chunk_mono, target) - 1)
        self._replace_records(self._iterate(self._chunk_pos[i] if self._chunk_pos else None,
                                            target))
        self._ahead.clear()
        self._exhausted = not self._chunk_pos
        self._loop_ns = 0
        self._delivered_ns = target
        self._origin_ns = target
        self._origin_real = time.monotonic()
        self.generation += 1

    def _iterate(self, pos: int | None, skip_before: int
                 ) -> Iterator[tuple[int, bytes, tuple | None]]:
        """From ``pos`` on, the records at or after ``skip_before`` in file order: (mono_ns,
        bytes, None) for a read, (mono_ns, b"", (TX, bytes)) for a write and (mono_ns, b"",
        (EVENT, the event)) for the port lost or back."""
        if pos is None:
            return
        reader = Capture(self.path, self.stream)
        try:
            for index in reader.chunks(pos):
                data = index.data
                kinds = index.kinds
                for i in (index.mono_ns >= skip_before).nonzero()[0].tolist():
                    s = int(index.starts[i])
                    piece = data[s:s + int(index.lengths[i])]
                    kind = int(kinds[i])
                    if kind == RX:
                        yield int(index.mono_ns[i]), piece, None
                    elif kind == TX:
                        yield int(index.mono_ns[i]), b"", (TX, piece)
                    else:  # (markers, modem lines and the rest are the window's, not the link's)
                        event = Record(EVENT, 0, piece).event
                        if event.get("event") in ("lost", "reconnected"):
                            yield int(index.mono_ns[i]), b"", (EVENT, event)
        finally:
            reader.close()

    def _fill(self, budget: int) -> None:
        """Records ahead until ``budget`` bytes are buffered or the capture ends."""
        held = sum(len(r[1]) or _EXTRA_COST for r in self._ahead)
        while held < budget and not self._exhausted:
            rec = next(self._records, None) if self._records is not None else None
            if rec is None:
                if self.loop and self.rx_records:
                    self._loop_ns += self._last_ns - self._first_ns + 1
                    self._replace_records(self._iterate(self._chunk_pos[0], self._first_ns))
                    continue
                self._exhausted = True
                break
            self._ahead.append([rec[0] + self._loop_ns, rec[1], rec[2]])
            held += len(rec[1]) or _EXTRA_COST

    def _due_bytes(self, now: float, budget: int) -> int:
        self._fill(budget)
        total = 0
        for mono, data, _ in self._ahead:
            if mono > now or total >= budget:
                break
            total += len(data)
        return min(total, budget)

    def _take(self, size: int) -> bytes:
        now = self._rec_now()
        self._fill(min(size, MAX_READ))
        out = bytearray()
        while self._ahead and len(out) < size and len(self._segments) < MAX_PIECES:
            head = self._ahead[0]
            if head[0] > now:
                break
            if head[2] is not None:  # a write or an event: its place among the reads
                self._ahead.popleft()
                self._segments.append((0, head[0], head[2]))
                self._delivered_ns = head[0]
                if not self._ahead:
                    self._fill(1)
                continue
            room = size - len(out)
            data = head[1]
            if len(data) <= room:
                self._ahead.popleft()
                piece = data
            else:  # a read smaller than the recorded one: the rest stays, same stamp
                piece, head[1] = data[:room], data[room:]
            out += piece
            self._segments.append((len(piece), head[0], None))
            self._delivered_ns = head[0]
            if not self._ahead:
                self._fill(1)
        return bytes(out)

    def _wait_for_next(self) -> float:
        if self._paused or not self._ahead:
            return 0.1
        ahead = self._ahead[0][0] - self._rec_now()
        return max(0.0, min(0.1, ahead / 1e9 / self._speed))


def sent_kind(data: bytes) -> str:
    """What the link called a write when it made it: "command" or "zero" for a velocity frame
    (after the re-align preamble, when it had one), "raw" for anything else."""
    frame = bytes(data[-COMMAND.length:])
    try:
        check_frame(COMMAND, frame)
    except ProtocolError:
        return "raw"
    if len(data) != len(frame) and any(data[:-COMMAND.length]):
        return "raw"  # bytes before the frame that are not the link's preamble of zeros
    return "zero" if not any(frame[3:9]) else "command"


def player_by_id(ident: int) -> Player | None:
    return _players.get(ident)


def _check_speed(speed: float) -> None:
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and 0 <= speed <= 1000):
        raise ValueError(f"a replay speed is 0 (as fast as read) or up to 1000, got {speed!r}")


# -- the URL ----------------------------------------------------------------------------------

SCHEME = "replay"
PARAMETERS = ("speed", "loop", "start", "player", "hold", "stream")


@dataclass(frozen=True)
class ReplayUrl:
    path: str
    speed: float = 1.0
    loop: bool = False
    start: float = 0.0
    player: int | None = None
    hold: bool = False
    stream: int | None = None  # which port of a capture of several


def parse_replay_url(url: str) -> ReplayUrl:
    """``replay://PATH?speed=1.0&loop=0&start=SECONDS``; raises ReplayError."""
    try:
        parts = urllib.parse.urlsplit(url)
    except ValueError as e:
        raise ReplayError(f"replay:// takes a file path, got {url!r} ({e})") from None
    if parts.scheme.lower() != SCHEME:
        raise ReplayError(f"expected a replay:// URL, got {url!r}")
    path = urllib.parse.unquote(parts.netloc + parts.path)
    if not path:
        raise ReplayError("replay:// needs the path of a capture: replay:///path/to/file.wtcap")
    values: dict = {"path": path}
    try:
        pairs = urllib.parse.parse_qsl(parts.query, keep_blank_values=True, strict_parsing=True)
    except ValueError:
        raise ReplayError(f"replay:// parameters must be name=value pairs joined by '&', got "
                          f"{parts.query!r}") from None
    for name, text in pairs:
        key = name.lower()
        if key not in PARAMETERS:
            raise ReplayError(f"replay:// has no parameter {name!r}; parameters: speed, loop, "
                              f"start, stream")
        if key in values:
            raise ReplayError(f"replay:// parameter {key} is given twice")
        if key in ("loop", "hold"):
            if text.lower() not in ("0", "1", "true", "false", "yes", "no", "on", "off"):
                raise ReplayError(f"replay:// parameter {key} must be 0 or 1, got {text!r}")
            values[key] = text.lower() in ("1", "true", "yes", "on")
        elif key in ("player", "stream"):
            try:
                values[key] = int(text)
            except ValueError:
                values[key] = -1
            if values[key] < 0:
                raise ReplayError(f"replay:// parameter {key} must be a whole number from 0, "
                                  f"got {text!r}") from None
        else:
            try:
                value = float(text)
            except ValueError:
                value = math.nan
            if not math.isfinite(value) or value < 0 or (key == "speed" and value > 1000):
                limit = " (0 = as fast as read, at most 1000)" if key == "speed" else ""
                raise ReplayError(f"replay:// parameter {key} must be a number from 0{limit}, "
                                  f"got {text!r}")
            values[key] = value
    return ReplayUrl(**values)


def replay_source(url: str) -> str | None:
    """The capture a ``replay://`` URL plays, or None (another kind of port, or a URL that
    does not parse: opening it says why)."""
    if not url.lower().startswith(SCHEME + "://"):
        return None
    try:
        return parse_replay_url(url).path
    except ReplayError:
        return None


def open_player(url: str) -> Player:
    """The player a ``replay://`` URL names: the window's own (``player=ID``), else a new one."""
    spec = parse_replay_url(url)
    if spec.player is not None:
        player = player_by_id(spec.player)
        if player is None:
            raise ReplayError(f"replay:// player {spec.player} is not open any more")
        return player
    try:
        return Player(spec.path, speed=spec.speed, loop=spec.loop, start_s=spec.start,
                      hold_at_end=spec.hold, stream=spec.stream)
    except ReplayError:
        raise
    except CaptureError as e:
        raise ReplayError(f"cannot replay: {e}") from None


@dataclass(frozen=True)
class ReplayStream:
    """One port of a capture: ``id`` (Player's ``stream``), ``name`` (short, unique in the
    file), the port it was, its model and line settings, and the ``replay://`` URL that
    plays it alone."""

    id: int
    name: str
    port: str
    model: str | None
    line: dict | None
    url: str


def streams(path: str | os.PathLike) -> list[ReplayStream]:
    """The ports a capture holds, each replayed on its own (``Player(path, stream=s.id)``, or
    a link on ``s.url``): one for a capture of one port, whose URL is the plain one.  Raises
    CaptureError in one line."""
    path = os.fspath(path)
    with Capture(path) as cap:
        quoted = urllib.parse.quote(path)
        return [ReplayStream(s["id"], s["name"], s.get("port") or "",
                             s.get("model") if isinstance(s.get("model"), str) else None,
                             s.get("line") if isinstance(s.get("line"), dict) else None,
                             f"{SCHEME}://{quoted}" + (f"?stream={s['id']}" if cap.multi else ""))
                for s in cap.streams]


__all__ = ["GapSpan", "Marker", "Player", "ReplayEnded", "ReplayError", "ReplayStream",
           "ReplayUrl", "ReplayWriteRefused", "Replayed", "open_player", "parse_replay_url",
           "replay_source", "sent_kind", "streams"]
