"""The serial link itself, Qt-free: open, read, timestamp, parse, write from a queue, stream
velocity commands, survive a pulled cable and reconnect — and never leave the robot driving.

``Link.run()`` is the loop; it runs in whatever thread calls it (the window's QThread worker,
or the main thread of ``monitor`` and ``send``) and it alone touches the port.  Every other
method is safe to call from any thread.  What happens is reported to a ``LinkListener``, in the
link's thread.
"""
from __future__ import annotations

import math
import os
import queue
import select
import sys
import threading
import time
import weakref
from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Callable, Sequence

import serial

from ..messages import QT_TRANSLATE_NOOP, Message
from ..protocol import UPLINK_SPECS, StreamParser, encode_command
from ..protocol.fields import FrameSpec
from ..protocol.parser import ParseBatch
from ..traffic import Gap, Received, Sent, Traffic
from .line import LineSettings, PortOpenError, open_port, set_modem_line
from .ports import UsbIdentity, find_again, identity_of, list_ports
from .restart_watch import RestartWatch, frame_times

DEFAULT_COMMAND_RATE_HZ = 20.0
# A run of nine bytes that are not 0x7B re-aligns the firmware's byte-counter receiver
# whatever state it is in (protocol.md); eight is not always enough.
PREAMBLE = bytes(9)
# Zero is sent this many times, a stream period apart, when motion stops: one frame can be
# lost to noise or to a receiver that was out of phase, and the robot would keep driving.
ZERO_REPEATS = 3
RECONNECT_INTERVAL_S = 0.5
# While it waits, a lost link looks at the device's path (and the directory it sits in) this
# often, and tries at once when anything there changed: a replugged adapter or a new pty is
# taken in tens of ms, not at the next full attempt.  A few stat() calls; no inotify needed.
WATCH_S = 0.02
# A device at the same path whose identity cannot be confirmed (no USB identity: a pty, a
# serial port without one) must answer like a chassis, an uplink frame, within this long
# before anything is written to it (a chassis sends 20 frames/s); else it is let go.
ANSWER_S = 1.5
ANSWER_BYTES = 32768  # twice what 1.5 s of 115200 baud can carry: more, and no frame, is not one
# No byte for this long and the parser still holds an open stray run or an unfinished frame:
# decide it now, so a short boot banner shows up instead of waiting for the next frame.
IDLE_FLUSH_S = 0.25
MAX_COMMAND = 3.5  # |v| beyond the firmware's clamp is certainly a mistake
# How often a quiet line is looked at.  Every wake-up costs CPU (dearly on virtual machines),
# and the window shows the log at 10 Hz anyway; a view that needs fresher data (live plots)
# asks for a shorter interval with set_poll_interval().
POLL_S = 0.1
# A view may allow a longer wait (the hex pane, when lines come faster than anyone reads);
# it is granted only while a wait gathers no more than this much, so the kernel's buffer
# (4 KB on a pty) is never near full and a read stays small.
READ_TARGET_BYTES = 1024
# ...a port read as its bytes arrive (see COALESCE_S) is granted it whatever the rate: what
# gathers between hand-overs waits in this process, read and stamped, not in the kernel's
# buffer, and each hand-over (a parse, the capture tap's write, the window's ingest) costs
# about the same whatever its size (at 480 frames/s, ten hand-overs a second were a third of
# the link thread's CPU).  Up to this much: a longer wait hands over sooner.
HAND_OVER_BYTES = 16384
SILENCE_S = 2.0  # reads further apart than this say nothing about the line's rate
SATURATED_WAIT_S = 0.005  # how soon a link whose taker is behind looks again
BURST_BYTES = 2048  # a read this big means the line is busier than the poll: read on
FAST_POLL_S = 0.002
BUSY_HOLD_S = 0.5
MAX_POLL_S = 0.6  # see set_poll_interval
# A link shares the interpreter with whatever else runs (the window's GUI thread).  When a
# command is due or set_command wakes the loop, the loop must take the GIL before it can write,
# and a busy thread is made to hand it over only after the switch interval: Python's 5 ms
# became the latency and the jitter of the commands (7-30 ms with the caller busy).  While a
# link runs, the interval is at most this; it costs a switch only when a thread is waiting.
SWITCH_INTERVAL_S = 0.0005
# Where the port can wake the loop the moment bytes arrive (a POSIX device, the simulator),
# every read is stamped when it happens and the reads gather until the poll interval is up
# (or a write, a burst) before they are parsed and handed over: a line's time is when its
# bytes reached the host, within a few ms, while the parse still runs a few times a second.
# A line that delivers faster than this apart is read at most this often: the stamps stay
# within it, and the wake-ups stay few at the line rate.
COALESCE_S = 0.004
READ_CHUNK = 65536


class ArrivalRate:
    """The bytes/s a stream has been arriving at, from the sizes and times of successive
    reads: a rise is believed at once, a fall gradually; after a silence it is not known (0)
    until the next read.  One thread."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.rate = 0.0
        self._last = -math.inf

    def update(self, mono: float, size: int) -> float:
        elapsed = mono - self._last
        self._last = mono
        if 0 < elapsed < SILENCE_S:
            rate = size / elapsed
            self.rate = rate if rate > self.rate else 0.7 * self.rate + 0.3 * rate
        else:
            self.rate = 0.0
        return self.rate


class LinkState(str, Enum):
    CLOSED = "closed"
    OPENING = "opening"
    OPEN = "open"
    LOST = "lost"
    RECONNECTING = "reconnecting"


@dataclass(frozen=True)
class LinkStatus:
    state: LinkState
    url: str  # what the user asked for
    device: str = ""  # what is open now (a replugged adapter may have a new name)
    reason: str = ""  # plain words: why it failed, or what just happened
    failure: str = ""  # PortOpenError.reason when opening failed: missing, busy, permission...
    t: float = field(default_factory=time.time)


class LinkListener:
    """Override what you need; every call comes from the link's thread."""

    def on_status(self, status: LinkStatus) -> None: ...

    def on_traffic(self, item: Traffic) -> None: ...

    def on_notice(self, text: str) -> None: ...

    def saturated(self) -> bool:
        """True while the taker of the traffic is too far behind: the link then leaves new
        bytes in the port until it is not.  No serial line is fast enough to get here; a pty
        or a socket flooding faster than the window drains is, and its writer waits."""
        return False


@dataclass(frozen=True)
class Command:
    vx: float = 0.0
    vy: float = 0.0
    vz: float = 0.0
    mode: int = 0
    flag: int = 0

    @property
    def is_zero(self) -> bool:
        """No motion asked for (whatever the mode: a zero in recharge mode keeps it on)."""
        return self.vx == 0 and self.vy == 0 and self.vz == 0

    def frame(self) -> bytes:
        return encode_command(self.vx, self.vy, self.vz, self.mode, self.flag)

    def stopped(self) -> "Command":
        """This command's zero: no motion, the same mode and flag byte."""
        return Command(mode=self.mode, flag=self.flag)


ZERO = Command()
_live_links: "weakref.WeakSet[Link]" = weakref.WeakSet()


class _SwitchInterval:
    """Holds the interpreter's switch interval at SWITCH_INTERVAL_S or less while any link
    runs, and puts back what it was when the last one ends."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._users = 0
        self._before = 0.0

    def hold(self) -> None:
        with self._lock:
            if self._users == 0:
                self._before = sys.getswitchinterval()
                if self._before > SWITCH_INTERVAL_S:
                    sys.setswitchinterval(SWITCH_INTERVAL_S)
            self._users += 1

    def release(self) -> None:
        with self._lock:
            self._users -= 1
            if self._users == 0:
                sys.setswitchinterval(self._before)


_switch_interval = _SwitchInterval()


def live_links() -> list["Link"]:
    """Every link whose loop is running (for the exit guards)."""
    return [link for link in list(_live_links) if link.running]


class Link:
    def __init__(self, settings: LineSettings, listener: LinkListener | None = None, *,
                 specs: Sequence[FrameSpec] = UPLINK_SPECS, reconnect: bool = True,
                 command_rate: float = DEFAULT_COMMAND_RATE_HZ, preamble: bool = False,
                 zero_on_close: bool = True,
                 ports: Callable[[], list] = list_ports) -> None:
        if not command_rate > 0:
            raise ValueError("the command rate must be positive")
        self.settings = settings
        self.listener = listener or LinkListener()
        self.parser = StreamParser(specs)
        self._specs = specs
        self.reconnect = reconnect
        self.command_rate = command_rate
        self.preamble = preamble
        # Off only for devices that are not a chassis (plain-text mode): 11 stray bytes to a GPS
        # would be rude; to a chassis they are the one thing that must never be skipped.
        self.zero_on_close = zero_on_close
        self._ports = ports
        self._writes: queue.SimpleQueue[tuple[str, object]] = queue.SimpleQueue()
        self._lock = threading.Lock()
        self._command = ZERO
        self._command_changed = False
        self._zeros_left = 0
        self._next_command = 0.0
        self._closing = threading.Event()
        self._wakeup = threading.Event()  # set by every request from another thread
        # A suspension (Ctrl-Z; safety.py): hold() asks for a zero on the wire at the loop's
        # next turn, and mutes the link until release(), so that a program that is stopped and
        # then continued does not pick up the drive where it left it.
        self._hold_asked = 0
        self._hold_done = 0
        self._muted = False
        self._port: serial.SerialBase | None = None
        self._identity: UsbIdentity | None = None
        self._device = settings.url
        self._status = LinkStatus(LinkState.CLOSED, settings.url)
        self._running = False
        # The thread running the loop, and whether it is still in the loop proper: until its
        # way out begins, an exception raised in that thread (a signal's, in ``send`` and
        # ``monitor``) meets the zero on its way out; after, it could only cut the zero short.
        self.loop_thread: int | None = None
        self.serving = False
        self._last_byte = 0.0
        self._busy_until = 0.0
        self.poll_interval = POLL_S
        self._arrival = ArrivalRate()  # how fast the line has been delivering
        self._lost_at = 0.0
        self._silent_node: tuple | None = None  # a device at the path that did not answer
        self._holding = False
        self.last_command_frame: bytes | None = None  # the last velocity frame on the wire
        self._encoded: tuple[Command, bytes] | None = None  # the last command and its frame
        self.frames_sent = 0
        # What ended the stream, when the port itself did (a replay's ReplayEnded: its
        # ``truncation`` says whether the capture was cut off there).
        self.end_of_stream: BaseException | None = None
        # A capture tap (assistant.capture: Recorder, BlackBox, Tee), set from any thread; it
        # is called in this thread with each read, write, state and modem-line change.
        self.recorder = None
        self._refused: bytes | None = None  # the last write a read-only port refused
        # Prompt reading (see COALESCE_S): how the open port is waited on, the reads not yet
        # handed over, and the pipe another thread writes to to end a select().
        self._wait_mode = "poll"
        self._pending: list[tuple[bytes, float]] = []
        self._pending_bytes = 0
        self._pending_burst = False  # a read of BURST_BYTES or more is among them (a flood)
        self._pending_since = 0.0
        self._last_read = -math.inf
        self._rest_until = 0.0
        self._wake_pipe: tuple[int, int] | None = None
        self._wake_unread = False  # the pipe said a wake: emptied after the turn's writes
        self._pipe_lock = threading.Lock()
        self._restart_watch: RestartWatch | None = None

    # -- any thread ------------------------------------------------------------------------

    @property
    def status(self) -> LinkStatus:
        return self._status

    @property
    def running(self) -> bool:
        return self._running

    @property
    def identity(self) -> UsbIdentity | None:
        """The USB adapter the link has open, when it has one (a capture's header says it)."""
        return self._identity

    @property
    def command(self) -> Command:
        return self._command

    def set_command(self, vx: float = 0.0, vy: float = 0.0, vz: float = 0.0,
                    mode: int = 0, flag: int = 0) -> bytes:
        """Stream this velocity at the command rate until another one is set; zero stops the
        stream after a few zero frames.  ``mode`` and ``flag`` are bytes 1 and 2 of every frame
        of the stream, its zero frames included: a zero in recharge mode (1, 2) keeps recharge
        on, where a plain zero (mode 0) would cancel it.  Returns the frame (so a view can show
        it); raises ProtocolError or ValueError for a value no chassis could take."""
        for name, v in (("vx", vx), ("vy", vy), ("vz", vz)):
            if abs(v) > MAX_COMMAND:
                raise ValueError(f"{name} = {v} is beyond the firmware's clamp of {MAX_COMMAND}")
        command = Command(float(vx), float(vy), float(vz), mode, flag)
        frame = command.frame()  # validates ranges before anything is queued
        with self._lock:
            if self._muted:
                return frame  # held at zero (a suspension): nothing drives until release()
            if command != self._command:
                self._command = command
                self._command_changed = True
        self._wake()
        return frame

    def stop_motion(self, resend: bool = False, mode: int | None = None,
                    flag: int | None = None) -> None:
        """Zero velocity, now.  ``resend``: the zero frames go out even when the command is
        zero already (a Stop: the firmware keeps a velocity another sender gave it).
        ``mode``/``flag``: of the zero frames; None keeps the stream's (a deadman's zero while
        recharge is on must not cancel it).  A Stop passes mode 0, which also ends docking;
        closing the port always ends with a plain mode-0 zero."""
        with self._lock:
            if self._muted:
                return  # at zero already, and nothing may be written (a suspension)
            current = self._command
            zero = Command(mode=current.mode if mode is None else mode,
                           flag=current.flag if flag is None else flag)
            if resend or zero != current:
                zero.frame()  # a mode or flag byte out of range raises here, before the stream
                self._command = zero
                self._command_changed = True
        self._wake()

    def set_poll_interval(self, seconds: float) -> None:
        """How long a quiet line may wait before it is read (a burst is read at once): at
        most MAX_POLL_S, the window's slowest pane pace (ui/main_window.py FAST_PANE_TICKS)."""
        self.poll_interval = min(MAX_POLL_S, max(FAST_POLL_S, float(seconds)))
        self._wake()

    def send(self, data: bytes) -> None:
        """Queue raw bytes (the hex box, the text box) exactly as given (dropped while held)."""
        if data and not self._muted:
            self._writes.put(("raw", bytes(data)))
            self._wake()

    def set_modem_line(self, line: str, on: bool) -> None:
        """DTR or RTS, only when the user asks for it."""
        if line not in ("dtr", "rts"):
            raise ValueError("modem line must be 'dtr' or 'rts'")
        # Remembered, so a reconnect opens the port with the line as the user left it.
        self.settings = replace(self.settings, **{line: bool(on)})
        self._writes.put((line, on))
        self._wake()

    def close(self) -> None:
        """Ask the loop to send zero, close the port and return.  Does not wait."""
        self._closing.set()
        self._wake()

    def hold(self) -> int:
        """A suspension (SIGTSTP and its kin, see safety.py): one zero frame goes on the wire
        at the loop's next turn (after the bytes already queued, as at close) and is flushed;
        from now until ``release()`` every command, stop and raw write is dropped.  Returns the
        ticket ``held()`` takes.  Takes the command lock: never call it from a signal handler."""
        with self._lock:
            self._muted = True
            self._command = ZERO
            self._command_changed = False
            self._zeros_left = 0
            self._hold_asked += 1
            ticket = self._hold_asked
        self._wake()
        return ticket

    def held(self, ticket: int) -> bool:
        """The zero of ``hold()``'s ``ticket`` is on the wire, or there is no port to put it on."""
        return self._hold_done >= ticket or not self._running

    def release(self) -> None:
        """The end of a suspension: commands are taken again.  The link stays at zero until
        one comes."""
        with self._lock:
            self._muted = False

    def retry_now(self) -> None:
        """The port list changed (hotplug): a link waiting for its device looks at once."""
        self._wake()

    def _wake(self) -> None:
        self._wakeup.set()
        mode = self._wait_mode
        if mode == "select":
            # Never blocking: whoever holds the lock is writing a wake already or closing.
            if self._pipe_lock.acquire(blocking=False):
                try:
                    if self._wake_pipe is not None:
                        os.write(self._wake_pipe[1], b"\0")
                except OSError:  # full: a wake is pending anyway
                    pass
                finally:
                    self._pipe_lock.release()
        elif mode == "read":
            port = self._port
            if port is not None:
                try:
                    port.cancel_read()
                except Exception:  # noqa: BLE001 - a port that is going away
                    pass

    # -- the link's thread -----------------------------------------------------------------

    def run(self, duration: float | None = None) -> LinkStatus:
        """Open and serve until close(), ``duration`` seconds, or a failure that reconnecting
        cannot fix.  Whatever ends it, zero is sent (when the port is open) before the port
        closes — KeyboardInterrupt and exceptions included.  The status handed back is the
        one the shutdown left (CLOSED, a lost port's reason kept), not the one before it."""
        self._serve(duration)
        return self._status

    def _serve(self, duration: float | None) -> None:
        deadline = None if duration is None else time.monotonic() + duration
        self._running = True
        self.loop_thread = threading.get_ident()
        _live_links.add(self)
        _switch_interval.hold()
        try:
            self.serving = True
            if not self._open_first():
                return
            while not self._closing.is_set():
                if deadline is not None and time.monotonic() >= deadline:
                    break
                if self._port is None:
                    self._hold_done = self._hold_asked  # no port: no zero to wait for
                    if not self._reconnect_once():
                        break
                    continue
                try:
                    self._serve_once(deadline)
                except (serial.SerialException, OSError) as e:
                    if getattr(e, "end_of_stream", False):
                        self.end_of_stream = e
                        break  # a replayed capture played to its end: close as if asked to
                    self._lost(e)
        finally:
            self.serving = False  # first: nothing may interrupt what follows
            self._shutdown()
            self._running = False
            _switch_interval.release()
            with self._pipe_lock:  # no wake may write into an fd number reused after this
                pipe, self._wake_pipe = self._wake_pipe, None
                for fd in pipe or ():
                    try:
                        os.close(fd)
                    except OSError:
                        pass

    def _set_status(self, state: LinkState, reason: str = "", failure: str = "") -> None:
        self._status = LinkStatus(state, self.settings.url, self._device, reason, failure)
        self._tap("status", self._status)
        self.listener.on_status(self._status)

    def _open_first(self) -> bool:
        self._set_status(LinkState.OPENING)
        try:
            self._port = open_port(self.settings)
            self._port_opened(self._port)
        except PortOpenError as e:
            self._set_status(LinkState.CLOSED, e.message, e.reason)
            return False
        self._remember_identity()
        self._set_status(LinkState.OPEN, f"{self.settings.describe()}")
        self._last_byte = time.monotonic()
        return True

    def _remember_identity(self) -> None:
        url = self.settings.url
        if "://" in url:
            return
        try:
            self._identity = identity_of(url, self._ports())
        except Exception:  # the listing is a nicety; the path still works
            self._identity = None

    def _choose_wait(self, port: serial.SerialBase) -> str:
        """How this port is waited on: "select" (a POSIX file descriptor, with a pipe that
        ends the wait), "read" (a port whose read blocks and cancel_read() ends, as the
        simulator's), or "poll" (read at the poll interval: sockets, loop://, a replayed
        capture, Windows)."""
        if getattr(port, "prompt_read", False):
            return "read"
        if os.name != "posix" or not isinstance(port, serial.Serial):
            return "poll"
        if not isinstance(getattr(port, "fd", None), int):
            return "poll"  # not a file descriptor after all
        if self._wake_pipe is None:
            try:
                r, w = os.pipe()
                os.set_blocking(r, False)
                os.set_blocking(w, False)
            except OSError:
                return "poll"
            self._wake_pipe = (r, w)
        return "select"

    def _port_opened(self, port: serial.SerialBase) -> None:
        for text in getattr(port, "notices", list)():  # a replayed capture's damage, said once
            self.listener.on_notice(text)
        self._pending.clear()
        self._pending_bytes = 0
        self._pending_burst = False
        self._last_read = -math.inf
        self._rest_until = 0.0
        self._wait_mode = self._choose_wait(port)
        # Did the open restart the chassis?  Not asked of a replayed capture (its reads are
        # the recording's, not this open's).
        self._restart_watch = None if hasattr(port, "recorded_reads") else RestartWatch(
            time.monotonic(), "://" in self.settings.url or self.settings.holds_lines(),
            getattr(port, "clock_scale", 1.0))

    def _serve_once(self, deadline: float | None) -> None:
        """One turn of the loop: queued writes, a non-blocking read, then a wait.

        Polling every POLL_S instead of blocking in a read: on these machines every timed
        wake-up costs tens of microseconds, and a blocking read wakes once per frame (twice,
        with the read of the rest); a poll reads whatever a whole burst left, so one wake-up
        and one parse serve many frames, for a few ms of latency nobody can see.  A flood is
        read back to back; a write, a command or a close ends the wait at once.
        """
        port = self._port
        if self._wait_mode != "poll":
            self._serve_prompt(port, deadline)
            return
        self._wakeup.clear()
        self._do_writes(port)
        if port.timeout != 0:
            port.timeout = 0
        # (a listener need not subclass LinkListener: the command line's does not)
        saturated = getattr(self.listener, "saturated", None)
        if saturated is not None and saturated():
            # The taker is behind: the bytes stay in the port (a pty or a socket makes its
            # writer wait), commands still go out on time, and the read is tried again soon.
            data, now = b"", time.monotonic()
            wait = SATURATED_WAIT_S
        else:
            # read() rather than in_waiting alone: a hung-up pty only says so to a read.  At
            # timeout 0 every backend returns what is there, so ask for a chunk: socket://
            # says 0 or 1 waiting and was read a byte a poll.
            data = port.read(max(port.in_waiting, READ_CHUNK))
            now = time.monotonic()
            wait = None
        if data:
            self._arrival.update(now, len(data))
            self._ingest(data)
            if len(data) >= BURST_BYTES:
                self._busy_until = now + BUSY_HOLD_S
                return  # more is waiting: read again at once
        elif getattr(port, "recorded_waiting", False):
            self._ingest(data)  # a replay's writes or gap, recorded with no read after them yet
        elif wait is None and self._holding and now - self._last_byte > IDLE_FLUSH_S:
            self._emit_batch(self.parser.flush(), b"")
        # A line that just delivered a burst is polled fast for a while: a flood arrives in
        # pieces of any size, and a full poll period between them would throttle it.
        if wait is None:
            wait = FAST_POLL_S if now < self._busy_until else self._poll_wait()
        if self._streaming():
            # From the clock now, not from before the read was parsed and handed over: that
            # took time (a burst, a listener), and the next frame would be late by all of it.
            wait = min(wait, self._next_command - time.monotonic())
        if deadline is not None:
            wait = min(wait, deadline - now)
        if wait > 0:
            self._wakeup.wait(wait)

    def _serve_prompt(self, port: serial.SerialBase, deadline: float | None) -> None:
        """One turn of the loop on a port that can wake it: queued writes, the hand-over when
        its time has come, then a wait that the next byte ends (and that byte's read, stamped
        as it happens).  Each turn is a few system calls: at 100 frames/s it runs once a
        frame."""
        self._wakeup.clear()
        self._do_writes(port)
        saturated = getattr(self.listener, "saturated", None)
        if saturated is not None and saturated():
            # The taker is behind: see _serve_once.  Not reading is no silence on the line:
            # the idle flush counts from when reading resumes (else a frame the last read cut
            # in two is given up as stray bytes while its rest waits in the port).
            self._last_byte = max(self._last_byte, time.monotonic())
            self._wakeup.wait(SATURATED_WAIT_S)
            return
        now = time.monotonic()
        if self._pending:
            if self._pending_burst or self._pending_bytes >= HAND_OVER_BYTES:
                self._busy_until = now + BUSY_HOLD_S
                self._hand_over()  # a burst: hand it over and read on at once
                return
            due = self._pending_since + self._poll_wait()
            if now >= due:
                self._hand_over()
                wait = POLL_S
            else:
                wait = due - now
        elif self._holding and now - self._last_byte > IDLE_FLUSH_S:
            self._emit_batch(self.parser.flush(), b"")
            wait = POLL_S
        elif self._holding:
            wait = self._last_byte + IDLE_FLUSH_S - now + 0.001
        else:
            wait = POLL_S
        if self._streaming():
            wait = min(wait, self._next_command - time.monotonic())
        if deadline is not None:
            wait = min(wait, deadline - now)
        if wait <= 0:
            return
        if now < self._rest_until:
            # A busy line: rest, so that what comes in the next few ms is one read.
            self._wakeup.wait(min(wait, self._rest_until - now))
            return
        self._read_when_ready(port, wait)

    def _read_when_ready(self, port: serial.SerialBase, timeout: float) -> None:
        """Until ``timeout`` passes or another thread wakes the loop: read what arrives, each
        read stamped as it happens.  The select loop stays here between reads (a few system
        calls a frame, nothing else: on these machines a thread that slept runs every line
        of Python slowly), and returns early for a burst the hand-over must take."""
        if self._wait_mode != "select":
            self._read_blocking(port, timeout)
            return
        fd, r = port.fd, self._wake_pipe[0]
        both, wake_only = [fd, r], [r]
        monotonic, sel, read = time.monotonic, select.select, os.read
        if self._wake_unread:
            self._wake_unread = False
            try:
                read(r, 512)
            except OSError:
                pass
            if self._wakeup.is_set():
                return  # a wake since the turn began, its byte just read: the next turn's
        end = monotonic() + timeout
        left = timeout
        while left > 0:
            ready = sel(both, (), (), left)[0]
            if r in ready:
                # A write, a command, a close: the loop's turn.  The pipe is emptied after
                # that turn's writes (above): a read here hands the interpreter back and
                # takes it again before the frame goes out, and beside a busy thread that
                # was one more switch interval in every command's latency.
                self._wake_unread = True
                return
            if not ready:
                return  # the time is up
            try:
                data = read(fd, READ_CHUNK)  # non-blocking: pyserial opens the port so
            except BlockingIOError:
                data = None
            now = monotonic()
            if data:
                gap = self._keep_read(data, now)
                if self._pending_burst or self._pending_bytes >= HAND_OVER_BYTES:
                    return
                if gap < COALESCE_S:
                    # A busy line: rest (a command still wakes it), so that what comes in
                    # the next few ms is one read.
                    if sel(wake_only, (), (), max(0.0, min(COALESCE_S, end - now)))[0]:
                        continue  # the pipe is read at the top, and the loop returns
            elif data is not None:
                # what pyserial says of a pulled adapter or a hung-up pty
                raise serial.SerialException("device reports readiness to read but returned "
                                             "no data (device disconnected or multiple access "
                                             "on port?)")
            left = end - monotonic()

    def _read_blocking(self, port: serial.SerialBase, timeout: float) -> None:
        """The "read" mode: the port's own blocking read, then whatever else is there."""
        port.timeout = timeout
        try:
            data = port.read(1)
        finally:
            port.timeout = 0
        if not data:
            return
        more = port.in_waiting
        if more:
            data += port.read(more)
        now = time.monotonic()
        if self._keep_read(data, now) < COALESCE_S:
            self._rest_until = now + COALESCE_S

    def _keep_read(self, data: bytes, mono: float) -> float:
        """A read, stamped, waiting for the next hand-over (the capture tap gets it then, with
        its own time: one call and one write a hand-over instead of one a read).  Returns the
        time since the read before it (a busy line is coalesced)."""
        gap = mono - self._last_read
        self._last_read = self._last_byte = mono
        if not self._pending:
            self._pending_since = mono
        self._pending.append((data, mono))
        self._pending_bytes += len(data)
        if len(data) >= BURST_BYTES:
            self._pending_burst = True
        return gap

    def _hand_over(self) -> None:
        """Parse the reads gathered since the last hand-over, as one, and report them with
        the time of each."""
        pending = self._pending
        if not pending:
            return
        self._arrival.update(pending[-1][1], self._pending_bytes)  # the pace, hand-over to hand-over
        tap = self.recorder
        if tap is not None:
            try:
                many = getattr(tap, "rx_reads", None)  # one call a hand-over where it can
                if many is not None:
                    many(self, pending)
                else:
                    for piece, mono in pending:
                        tap.rx(self, mono, piece)
            except Exception:  # noqa: BLE001 - a recording must never cost the link
                pass
        self._pending = []
        self._pending_bytes = 0
        self._pending_burst = False
        offset = self.parser.offset
        data = pending[0][0] if len(pending) == 1 else b"".join(d for d, _ in pending)
        arrivals, end = [], offset
        for piece, mono in pending:
            end += len(piece)
            arrivals.append((end, mono))
        last = arrivals[-1][1]
        wall = time.time() - (time.monotonic() - last)
        batch = self.parser.feed(data)
        self._holding = self.parser.holding
        self._received(Received(wall, last, offset, data, batch, tuple(arrivals)))

    def _poll_wait(self) -> float:
        """The asked interval; beyond POLL_S, on a port that is polled, only while the line
        is slow enough for it (a rise in the rate is believed at once, a fall gradually); on
        a port read as its bytes arrive, always (HAND_OVER_BYTES)."""
        if self.poll_interval <= POLL_S or self._wait_mode != "poll":
            return self.poll_interval
        rate = self._arrival.rate
        if rate <= 0:
            return POLL_S
        return min(self.poll_interval, max(POLL_S, READ_TARGET_BYTES / rate))

    def _ingest(self, data: bytes) -> None:
        mono, now = time.monotonic(), time.time()  # both when the bytes were read
        if data:
            self._last_byte = mono
            self._tap("rx", mono, data)
        # A replayed capture gives back what was recorded between its reads too, in place.
        recorded = getattr(self._port, "recorded_traffic", None)
        for piece in (recorded(data) if recorded is not None else self._stamps(data, mono)):
            if not isinstance(piece, tuple):
                self._replayed(piece)
                continue
            piece, t, stamp = piece
            offset = self.parser.offset
            batch = self.parser.feed(piece)
            self._holding = self.parser.holding
            self._received(Received(now if t is None else t, stamp, offset, piece, batch))

    def _replayed(self, item) -> None:
        """What a replayed capture recorded between two reads (capture.replay.Replayed), told
        as the link told it live: a write is a Sent; the port lost ends what the parser holds
        (as _lost does); the port back is the Gap."""
        if item.what == "tx":
            self._tap("tx", item.mono, item.data)
            self.listener.on_traffic(Sent(item.wall, item.mono, item.data, item.kind))
        elif item.what == "lost":
            batch = self.parser.flush()
            self._holding = False
            if batch:
                self.listener.on_traffic(Received(item.wall, item.mono, self.parser.offset, b"",
                                                  batch))
        elif item.what == "back":
            self.listener.on_traffic(Gap(item.lost_wall, item.wall, self.parser.offset))

    def _emit_batch(self, batch: ParseBatch, data: bytes) -> None:
        self._holding = False
        if batch:
            _, t, mono = self._stamps(b"", time.monotonic())[0]
            self._received(Received(time.time() if t is None else t, mono,
                                    self.parser.offset, data, batch))

    def _received(self, item: Received) -> None:
        self.listener.on_traffic(item)
        watch = self._restart_watch
        if watch is not None and not watch.done:
            frames = frame_times(item)
            if frames is not None:
                for text in watch.frames(*frames):
                    self.listener.on_notice(text)

    def _stamps(self, data: bytes, mono: float) -> Sequence[tuple[bytes, float | None, float]]:
        """The reads behind ``data`` and their times (None: the wall clock now).  A replayed
        capture (a port with ``recorded_reads``) gives back the reads it recorded, each with
        its recorded time, so a replay shows what was seen live, when it was seen."""
        recorded = getattr(self._port, "recorded_reads", None)
        return recorded(data) if recorded is not None else ((data, None, mono),)

    def _tap(self, what: str, *args) -> None:
        """Hand a read, a write or a change to the capture tap; it never stops the link."""
        tap = self.recorder
        if tap is not None:
            try:
                getattr(tap, what)(self, *args)
            except Exception:  # noqa: BLE001 - a recording must never cost the link
                pass

    def _streaming(self) -> bool:
        return not self._command.is_zero or self._zeros_left > 0 or self._command_changed

    def _do_writes(self, port: serial.SerialBase, closing: bool = False) -> None:
        """Queued writes and modem-line changes, then the command stream's frame if one is
        due.  ``closing``: only the bytes the user queued just before closing (they still go
        out, before the final zero)."""
        while True:
            try:
                kind, payload = self._writes.get_nowait()
            except queue.Empty:
                break
            if kind == "raw":
                self._write(port, payload, "raw")
            elif closing:
                continue
            else:
                note = set_modem_line(port, kind, bool(payload))
                self._tap("modem", kind, bool(payload))
                self.listener.on_notice(note or (
                    Message("link", QT_TRANSLATE_NOOP("link", "{line} on"), line=kind.upper())
                    if payload else
                    Message("link", QT_TRANSLATE_NOOP("link", "{line} off"), line=kind.upper())))
        if closing:
            return
        if self._hold_done != self._hold_asked:
            asked = self._hold_asked
            if self.zero_on_close:  # (not to a device that is no chassis, as at close)
                self._write_command(port, ZERO)  # plain mode 0, as at close: it ends docking too
                port.flush()
            self._hold_done = asked
            return
        now = time.monotonic()
        with self._lock:
            changed, self._command_changed = self._command_changed, False
            command = self._command
        if changed:
            self._zeros_left = ZERO_REPEATS if command.is_zero else 0
            self._next_command = now  # a new command goes out at once, not at the next tick
        if now < self._next_command:
            return
        if not command.is_zero:
            self._write_command(port, command)
        elif self._zeros_left > 0:
            self._zeros_left -= 1
            self._write_command(port, command.stopped())  # in the stream's mode
        else:
            return
        # Keep to the rate's grid, but never try to catch up on ticks missed while blocked.
        self._next_command = max(self._next_command + 1.0 / self.command_rate, now)

    def _write_command(self, port: serial.SerialBase, command: Command) -> None:
        # A stream writes the same frame at every tick: encoded once (tens of us a tick, on
        # the way to the wire).
        encoded = self._encoded
        if encoded is None or encoded[0] != command:
            encoded = self._encoded = (command, command.frame())
        frame = encoded[1]
        wire = PREAMBLE + frame if self.preamble else frame
        if self._write(port, wire, "zero" if command.is_zero else "command"):
            self.last_command_frame = frame
            self.frames_sent += 1

    def _write(self, port: serial.SerialBase, data: bytes, kind: str) -> bool:
        try:
            port.write(data)
        except serial.SerialException as e:
            if not getattr(e, "refused", False):
                raise
            self._hand_over()
            # A port that takes no bytes (a replayed capture): said, never silently dropped;
            # a command stream is said once per command, not at every tick.
            if kind == "raw" or data != self._refused:
                self.listener.on_notice(str(e))
            self._refused = data
            return False
        mono, wall = time.monotonic(), time.time()
        # What arrived before this write is told before it, but handed over (parsed, tapped,
        # listened to) only now: before the write, it was in the frame's latency.
        self._hand_over()
        self._tap("tx", mono, data)
        self.listener.on_traffic(Sent(wall, mono, data, kind))
        if self._restart_watch is not None:
            self._restart_watch.sent(mono, kind in ("command", "raw"))
        return True

    def _lost(self, error: BaseException) -> None:
        t_lost = time.time()
        self._hand_over()
        self._drop_port()
        with self._lock:
            # The robot must not pick up where it left off when the cable comes back.
            self._command = ZERO
            self._command_changed = False
            self._zeros_left = 0
        self._emit_batch(self.parser.flush(), b"")
        self._lost_at = t_lost
        text = str(error) or type(error).__name__
        self._set_status(LinkState.LOST, Message(
            "link", QT_TRANSLATE_NOOP("link", "the port went away ({error})"), error=text))
        if self.reconnect and not self._closing.is_set():
            self._set_status(LinkState.RECONNECTING, Message(
                "link", QT_TRANSLATE_NOOP("link", "waiting for the same device to come back"))
                if self._identity is None else Message(
                "link", QT_TRANSLATE_NOOP("link", "waiting for the same device ({device}) to "
                                                  "come back"), device=str(self._identity)))

    def _reconnect_once(self) -> bool:
        """One attempt; False when the loop should end (no reconnecting, or closing)."""
        if not self.reconnect or self._closing.is_set():
            return False
        watched = self._watch()
        device = self._find_device()
        port, early = None, b""
        if device is not None and not (self._must_answer(device)
                                       and _node(device) in (None, self._silent_node)):
            try:
                port = open_port(self.settings.with_url(device))
            except PortOpenError:
                port = None
        if port is not None and self._must_answer(device):
            port, early = self._await_answer(port, device)
        if port is None:
            self._wait_for_change(watched, RECONNECT_INTERVAL_S)
            return True
        self._port = port
        self._port_opened(port)
        self._device = device
        self._silent_node = None
        t_back = time.time()
        gap = Gap(self._lost_at, t_back, self.parser.offset)
        self._tap("gap", gap)  # a recording keeps this measure of it (a replay gives it back)
        self.listener.on_traffic(gap)
        self._set_status(LinkState.OPEN, Message(
            "link", QT_TRANSLATE_NOOP("link", "reconnected after {seconds:.1f} s"),
            seconds=gap.duration))
        self._last_byte = time.monotonic()
        self._busy_until = self._last_byte + BUSY_HOLD_S  # the first frames, read at once
        if early:
            self._ingest(early)  # the frames it answered with are the first after the gap
        if self.zero_on_close:
            # Whatever the chassis was told before the loss, it is told to stand still now.
            with self._lock:
                self._command = ZERO
                self._command_changed = True
        return True

    def _must_answer(self, device: str) -> bool:
        """A device path whose identity cannot be confirmed: the number of a pty that is gone
        can be reused by an unrelated one (a terminal), and a chassis link writes to it."""
        return self._identity is None and "://" not in device and self.zero_on_close

    def _await_answer(self, port: serial.SerialBase, device: str
                      ) -> tuple[serial.SerialBase | None, bytes]:
        """Listen to a newly opened ``port`` for up to ANSWER_S, writing nothing: the port and
        what it sent once a frame parses, or (None, b"") with the port closed when it stays
        silent or talks nonsense (then it is not tried again while the same node stays)."""
        node = _node(device)
        probe = StreamParser(self._specs)
        heard = bytearray()
        end = time.monotonic() + ANSWER_S
        try:
            port.timeout = 0.02
            while (not self._closing.is_set() and time.monotonic() < end
                   and len(heard) < ANSWER_BYTES):
                data = port.read(max(port.in_waiting, 1))
                if data:
                    heard += data
                    if probe.feed(data).frame_count:
                        return port, bytes(heard)
        except (serial.SerialException, OSError):
            self._close_quietly(port)  # gone again before it said anything
            return None, b""
        self._close_quietly(port)
        if self._closing.is_set():
            return None, b""
        self._silent_node = node
        self.listener.on_notice(Message("link", QT_TRANSLATE_NOOP(
            "link", "a device came back at {device} but did not answer like a chassis (no "
                    "uplink frame in {seconds:.1f} s): nothing was sent to it; still waiting "
                    "for the chassis"), device=device, seconds=ANSWER_S))
        return None, b""

    def _close_quietly(self, port: serial.SerialBase) -> None:
        try:
            port.close()
        except Exception:  # noqa: BLE001 - it may be gone already
            pass

    def _watch(self) -> tuple | None:
        """What the path looks like now: a change means a device may have come (or a USB
        adapter may have come back under a new name in /dev)."""
        url = self.settings.url
        if "://" in url or os.name != "posix":
            return None
        dirs = [os.path.dirname(os.path.abspath(url))]
        if self._identity is not None:
            dirs.append("/dev")  # where the adapter's new name appears
        return (_node(url, follow=False), _node(url), *(_mtime(d) for d in dirs))

    def _wait_for_change(self, watched: tuple | None, seconds: float) -> None:
        """Until ``seconds`` have passed, the path changed, retry_now() or close()."""
        end = time.monotonic() + seconds
        self._wakeup.clear()
        while not self._closing.is_set():
            left = end - time.monotonic()
            if left <= 0:
                return
            if self._wakeup.wait(min(WATCH_S, left) if watched is not None else left):
                return
            if watched is not None and self._watch() != watched:
                return

    def _find_device(self) -> str | None:
        url = self.settings.url
        if self._identity is not None:
            try:
                return find_again(self._identity, self._ports())
            except Exception:
                return None
        if "://" in url or os.name == "nt":
            return url
        return url if os.path.exists(url) else None

    def _drop_port(self) -> None:
        self._wait_mode = "poll"  # nothing to wake in a port that is going
        port, self._port = self._port, None
        if port is not None:
            try:
                port.close()
            except Exception:  # it is gone already; closing is only tidying up
                pass

    def _shutdown(self) -> None:
        try:
            self._hand_over()
            if self._holding:
                # The bytes the parser still holds (an open stray run, a frame's start) are
                # shown and counted before the link reports itself closed.
                self._emit_batch(self.parser.flush(), b"")
        except Exception:
            # A listener that fails now must not keep the zero off the wire: monitor's stdout
            # is the terminal whose closing (SIGHUP) is why the loop is ending.
            pass
        port = self._port
        if port is not None:
            try:
                self._do_writes(port, closing=True)
                if self.zero_on_close:
                    self._write_command(port, ZERO)
                port.flush()
            except Exception:  # the port may be gone; nothing more can be done for it
                pass
            self._drop_port()
            self._set_status(LinkState.CLOSED, Message("link", QT_TRANSLATE_NOOP("link", "closed")))
        elif self._status.state not in (LinkState.CLOSED,):
            self._set_status(LinkState.CLOSED, self._status.reason)
        _live_links.discard(self)


def _node(path: str, follow: bool = True) -> tuple | None:
    """Which file ``path`` is, to tell a new device node from the old one (a reused pty number
    is a new inode with a new ctime; a re-pointed symlink is a new link); None when there is
    nothing there.  Not its mtime, which a tty's traffic moves."""
    try:
        st = os.stat(path) if follow else os.lstat(path)
    except (OSError, ValueError):
        return None
    return (st.st_dev, st.st_ino, getattr(st, "st_rdev", 0), st.st_ctime_ns)  # no st_rdev on Windows


def _mtime(directory: str) -> int | None:
    """A directory's mtime moves when an entry is added or removed."""
    try:
        return os.stat(directory).st_mtime_ns
    except (OSError, ValueError):
        return None


def stop_all_links(timeout: float = 1.0) -> None:
    """Close every running link and give each loop a moment to send its zero (exit guards)."""
    links = live_links()
    for link in links:
        link.stop_motion()
        link.close()
    end = time.monotonic() + timeout
    for link in links:
        while link.running and time.monotonic() < end:
            time.sleep(0.005)
