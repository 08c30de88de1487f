"""The tee itself: one chassis port, many clients; every uplink byte to each client, the
chosen writer's bytes to the chassis, and zero on the chassis last, however it ends.

Two threads.  The uplink thread reads the chassis port and writes what it read to every
client at once (no parsing, no pacing: the latency a client sees is one read and one write).
The main thread (``run``) waits on the clients and listeners, forwards the writer's bytes to
the chassis as they come, refuses the others', and owns the way out: the uplink thread is
stopped, then the chassis gets the re-aligning preamble and a zero frame, and only then is
anything closed.  A signal (Ctrl-C, SIGTERM, SIGHUP through ``install_exit_guards``) arrives
in the main thread as an exception and takes the same way out.
Qt-free.
"""
from __future__ import annotations

import select
from collections import deque
import signal
import socket
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import serial

from ..link.core import ANSWER_S, PREAMBLE, SWITCH_INTERVAL_S
from ..link.line import LineSettings, PortOpenError, open_port
from ..link.restart_watch import RestartWatch
from ..protocol import DOWNLINK_SPECS, UPLINK, StreamParser, encode_command
from .endpoints import Client, PtyEndpoint, TcpListener

ZERO_FRAME = encode_command(0.0, 0.0, 0.0)
# How often ptys nobody has open are looked at for a program opening them (a hung-up pty
# master cannot be waited on: it is always "ready").
PRESENCE_S = 0.02
IDLE_S = 0.5  # the longest the main thread sleeps with nothing to look at
UPLINK_TIMEOUT_S = 0.05  # one read of the chassis port at most (the stop is seen this soon)
REOPEN_EVERY_S = 0.2
WRITER_TAIL_BYTES = 64  # room for the last whole command frame (11 bytes) and then some
WATCH_BACKLOG = 4096  # reads the restart watch may fall behind by (it drops the oldest)
WATCH_IDLE_S = 0.01  # with reads for the watch, a wait this short finds the thread idle

Say = Callable[[str], None]


@dataclass
class TeeResult:
    """How the tee ended: ``reason`` is "duration", "stopped", "interrupted", "signal",
    "lost"; ``zero_sent`` whether the zero reached the chassis."""
    reason: str = "stopped"
    zero_sent: bool = False
    to_chassis: int = 0
    from_chassis: int = 0
    refused: dict[str, int] = field(default_factory=dict)
    dropped: dict[str, int] = field(default_factory=dict)


class TeeRecording:
    """``--record FILE`` through the capture writer: RX what the chassis sent, TX what
    reached it (the writer's bytes and the zeros), markers for clients and writers."""

    def __init__(self, path: str, settings: LineSettings, say: Say) -> None:
        from ..capture import CaptureError, CaptureWriter
        self.error: str | None = None
        self._say = say
        try:
            self.writer = CaptureWriter(path, on_error=self._failed)
        except CaptureError as e:
            raise ValueError(str(e)) from None
        self.settings = settings

    def _failed(self, text: str) -> None:
        self.error = text
        self._say(f"error: {text}")

    def opened(self, device: str, notes: str) -> None:
        from ..capture import make_header
        s = self.settings
        self.writer.start(make_header(
            port=s.url, device=device, line={"baud": s.baud, "data_bits": s.data_bits,
                                             "parity": s.parity, "stop_bits": s.stop_bits,
                                             "flow": s.flow},
            dtr=s.dtr, rts=s.rts, source="tee", notes=notes))
        self.writer.event(time.monotonic_ns(), "open", url=s.url, device=device, baud=s.baud)

    def rx(self, mono_ns: int, data: bytes) -> None:
        from ..capture import RX
        self.writer.write(RX, mono_ns, data)

    def tx(self, mono_ns: int, data: bytes) -> None:
        from ..capture import TX
        self.writer.write(TX, mono_ns, data)

    def marker(self, text: str) -> None:
        self.writer.event(time.monotonic_ns(), "marker", text=text)

    def close(self, reason: str) -> None:
        if self.writer.started:
            self.writer.event(time.monotonic_ns(), "close", reason=reason)
        self.writer.close()


class Tee:
    """``settings``: the chassis port.  ``ptys`` and ``listeners``: the endpoints offered
    (made by the caller, closed here).  ``writer``: "first" (the first client to write, for
    as long as it stays), "none" (every client read-only), or an endpoint's name (its --link
    or pty path, its --tcp HOST:PORT).  ``say`` gets each line for standard error."""

    def __init__(self, settings: LineSettings, ptys: Sequence[PtyEndpoint] = (),
                 listeners: Sequence[TcpListener] = (), *, writer: str = "first",
                 say: Say = print, recording: TeeRecording | None = None,
                 reconnect_for: float = 3.0, on_ready: Callable[[], None] | None = None) -> None:
        self.settings = settings
        self.ptys = list(ptys)
        self.listeners = list(listeners)
        self.policy = writer
        self.say = say
        self.recording = recording
        self.reconnect_for = reconnect_for
        self.on_ready = on_ready  # called in run's thread once the endpoints serve
        self.writer: Client | None = None
        self.result = TeeResult()
        self._clients: list[Client] = []  # connected TCP clients
        self._receivers: tuple[Client, ...] = ()  # who gets uplink bytes now
        self._send_lock = threading.Lock()  # a client is closed only outside a send to it
        self._stop = threading.Event()
        self._lost: BaseException | None = None
        self._port: serial.SerialBase | None = None
        self._uplink: threading.Thread | None = None
        self._wake_r, self._wake_w = socket.socketpair()
        self._wake_r.setblocking(False)
        self._wake_w.setblocking(False)
        # The writer's last bytes, read when it leaves: was its last command a motion?  Kept
        # as bytes, parsed only then, so nothing but the write follows a command (see below).
        self._writer_tail = bytearray()
        self._watch: RestartWatch | None = None
        # What the restart watch has still to look at, taken in the main thread when it is
        # idle: work right after a write delays the kernel's delivery of the bytes on that
        # CPU (measured here: +0.7-1 ms at the median)
        self._watch_reads: deque[tuple[float, bytes]] = deque(maxlen=WATCH_BACKLOG)
        self._writer_reads: deque[tuple[float, bytes]] = deque(maxlen=WATCH_BACKLOG)
        self._commands = StreamParser(DOWNLINK_SPECS)  # the writer's, for the watch
        self.ready = threading.Event()  # set once the port is open and the endpoints serve


    def discard(self) -> None:
        """A tee made but never run (bad input found after it was made): its wake-up pair is
        closed (the endpoints are still the caller's to close)."""
        self._wake_r.close()
        self._wake_w.close()

    def endpoint_names(self) -> set[str]:
        names = {n for p in self.ptys for n in (p.path, p.address)}
        for listener in self.listeners:
            names.update(listener.names())
        return names

    # -- any thread --------------------------------------------------------------------------

    def stop(self) -> None:
        self._stop.set()
        self._wake()

    def _wake(self) -> None:
        try:
            self._wake_w.send(b"\0")
        except OSError:
            pass

    # -- the main thread ---------------------------------------------------------------------

    def run(self, duration: float | None = None) -> TeeResult:
        """Serve until ``stop``, ``duration``, a signal or the chassis port lost; zero on the
        chassis last.  PortOpenError when the port cannot be opened (nothing was offered
        yet).  KeyboardInterrupt and the exit guards' Terminated pass through, after the zero."""
        self._port = open_port(self.settings)
        # Did opening it restart the chassis (its boot gate would ignore ROS for ~10 s)?
        self._watch = RestartWatch(time.monotonic(), "://" in self.settings.url
                                   or self.settings.holds_lines(),
                                   getattr(self._port, "clock_scale", 1.0))
        self._watch_parser = StreamParser()
        # Two threads share the interpreter: a thread woken by the port (or a client) waits
        # for the other to hand over the GIL, up to Python's 5 ms switch interval; the link's
        # reasoning (core.SWITCH_INTERVAL_S) holds here too.
        switch = sys.getswitchinterval()
        sys.setswitchinterval(min(switch, SWITCH_INTERVAL_S))
        try:
            if self.recording is not None:
                self.recording.opened(self.settings.url, "tee: " + ", ".join(
                    sorted(self.endpoint_names())))
            self._uplink = threading.Thread(target=self._read_uplink, name="tee uplink",
                                            daemon=True)
            self._uplink.start()
            self.ready.set()
            if self.on_ready is not None:
                self.on_ready()
            self._serve(duration)
        except KeyboardInterrupt:
            self.result.reason = "interrupted"
            raise
        except SystemExit:
            self.result.reason = "signal"
            raise
        finally:
            self._finish()
            sys.setswitchinterval(switch)
        return self.result

    def _serve(self, duration: float | None) -> None:
        end = None if duration is None else time.monotonic() + duration
        while not self._stop.is_set():
            if self._lost is not None:
                self.result.reason = "lost"
                return
            absent = self._look_at_ptys()
            wait = PRESENCE_S if absent else IDLE_S
            if end is not None:
                left = end - time.monotonic()
                if left <= 0:
                    self.result.reason = "duration"
                    return
                wait = min(wait, left)
            if self._watch is not None and (self._watch_reads or self._writer_reads):
                wait = min(wait, WATCH_IDLE_S)
            watched = [self._wake_r, *self.listeners, *self._receivers]
            try:
                readable, _, _ = select.select(watched, [], [], wait)
            except InterruptedError:
                continue
            if not readable and self._watch is not None:
                self._watch_restart()  # idle: nothing waits on this thread now
            for item in readable:
                if item is self._wake_r:
                    self._drain_wake()
                elif isinstance(item, TcpListener):
                    client = item.accept()
                    if client is not None:
                        client.names = set(item.names())
                        self._clients.append(client)
                        self._update_receivers()
                        self._note(f"{client.name} connected")
                else:
                    self._from_client(item)

    def _drain_wake(self) -> None:
        try:
            while self._wake_r.recv(256):
                pass
        except (BlockingIOError, InterruptedError, OSError):
            pass

    def _look_at_ptys(self) -> bool:
        """Programs opening a pty are noticed here; True while any pty has none."""
        changed, absent = False, False
        for pty in self.ptys:
            if not pty.present and pty.check_presence():
                pty.present = True
                pty.refusal_said = False
                changed = True
                self._note(f"{pty.name} opened")
            absent = absent or not pty.present
        if changed:
            self._update_receivers()
        return absent

    def _update_receivers(self) -> None:
        with self._send_lock:
            self._receivers = tuple([p for p in self.ptys if p.present] + self._clients)

    def _from_client(self, client: Client) -> None:
        try:
            data = client.recv()
        except OSError as e:
            self.say(f"{client.name}: {e}")
            data = None
        if data is None:
            self._gone(client)
            return
        if not data:
            return
        if self.writer is None and self._may_write(client):
            self.writer = client
            self._note(f"{client.name} is the writer: its commands go to the chassis; every "
                       f"other client is read-only")
        if client is self.writer:
            self._to_chassis(data)
            tail = self._writer_tail
            tail += data
            del tail[:-WRITER_TAIL_BYTES]
            if self._watch is not None:
                self._writer_reads.append((time.monotonic(), data))
            return
        client.refused += len(data)
        self.result.refused[client.name] = client.refused
        if not client.refusal_said:
            client.refusal_said = True
            who = self.writer.name if self.writer is not None else "none (--writer none)" \
                if self.policy == "none" else f"{self.policy} only"
            self.say(f"{client.name} is read-only (the writer is {who}): what it writes is "
                     f"dropped and counted, not sent to the chassis")

    def _may_write(self, client: Client) -> bool:
        if self.policy == "none":
            return False
        if self.policy == "first":
            return True
        names = getattr(client, "names", None) or {client.endpoint}
        if isinstance(client, PtyEndpoint):
            names = {client.path, client.address}
        return self.policy in names

    def _gone(self, client: Client) -> None:
        if isinstance(client, PtyEndpoint):
            client.present = False
            self._update_receivers()
            self._note(f"{client.name} closed")
        else:
            with self._send_lock:
                self._clients.remove(client)
                self._receivers = tuple(c for c in self._receivers if c is not client)
                client.close()
            self._note(f"{client.name} disconnected")
        if client.dropped:
            self.result.dropped[client.name] = client.dropped
        if client is self.writer:
            self.writer = None
            if self._writer_was_driving():
                self._zero()
                self.say(f"the writer {client.name} left while driving: zero sent to the chassis")
            self._writer_tail.clear()
            self._commands = StreamParser(DOWNLINK_SPECS)  # a half frame of it is no command

    def _writer_was_driving(self) -> bool:
        """Whether the writer's last whole command frame (since the last zero) asked for
        motion."""
        block = StreamParser(DOWNLINK_SPECS).feed(bytes(self._writer_tail)).blocks.get("command")
        if block is None or not len(block):
            return False
        last = block.raw[-1]
        return bool(last["vx"] or last["vy"] or last["vz"])

    def _to_chassis(self, data: bytes) -> bool:
        port = self._port
        try:
            port.write(data)
        except (serial.SerialException, OSError) as e:
            self._port_lost(e)
            return False
        self.result.to_chassis += len(data)
        if self.recording is not None:
            self.recording.tx(time.monotonic_ns(), data)
        return True

    def _zero(self) -> bool:
        """The preamble (it re-aligns a receiver a cut frame left out of phase) and a zero."""
        if self._to_chassis(PREAMBLE + ZERO_FRAME):
            self._writer_tail.clear()
            try:
                self._port.flush()
            except (serial.SerialException, OSError):
                pass
            return True
        return False

    def _note(self, text: str) -> None:
        self.say(text)
        if self.recording is not None:
            self.recording.marker("tee: " + text)

    def _port_lost(self, error: BaseException) -> None:
        if self._lost is None:
            self._lost = error
            self._wake()

    # -- the uplink thread ---------------------------------------------------------------------

    def _read_uplink(self) -> None:
        port = self._port
        try:
            port.timeout = UPLINK_TIMEOUT_S
            while not self._stop.is_set() and self._lost is None:
                data = port.read(port.in_waiting or 1)
                if not data:
                    continue
                # The read woke on the first byte: what came with it goes out in the same
                # send (a frame arrives whole, not as its first byte and then the rest).
                more = port.in_waiting
                if more:
                    data += port.read(more)
                mono_ns = time.monotonic_ns()
                with self._send_lock:
                    for client in self._receivers:
                        client.send(data)
                self.result.from_chassis += len(data)
                if self.recording is not None:
                    self.recording.rx(mono_ns, data)
                if self._watch is not None:
                    # Parsed in the main thread: right after a send, the kernel's work that
                    # hands the bytes to the client waits on this CPU (measured: +0.7-1 ms p50)
                    self._watch_reads.append((mono_ns / 1e9, data))
        except (serial.SerialException, OSError, ValueError, TypeError) as e:
            # (a pyserial port read after its close raises TypeError or ValueError)
            if not self._stop.is_set():
                self._port_lost(e)

    def _watch_restart(self) -> None:
        """The first seconds of the uplink, for the signs that the open restarted the chassis
        (restart_watch); said on stderr, once each.  Main thread, at its next turn (at most
        IDLE_S after the reads)."""
        watch = self._watch
        while self._writer_reads:
            mono, data = self._writer_reads.popleft()
            block = self._commands.feed(data).blocks.get("command")
            if block is not None and len(block):
                last = block.raw[-1]
                watch.sent(mono, bool(last["vx"] or last["vy"] or last["vz"]))
        while self._watch_reads and not watch.done:
            mono, data = self._watch_reads.popleft()
            block = self._watch_parser.feed(data).blocks.get(UPLINK.name)
            if block is not None and len(block):
                times = np.full(len(block), mono)
                for text in watch.frames(times, block.si("vx"), block.si("vz")):
                    self.say(text)
        if watch.done:
            self._watch = None  # the watch is over: no more parsing
            self._watch_reads.clear()
            self._writer_reads.clear()

    # -- the way out (main thread) -----------------------------------------------------------

    def _finish(self) -> None:
        previous = _mask_sigint()  # a second Ctrl-C must not cut the zero short
        try:
            self._stop.set()
            port = self._port
            if self._uplink is not None:
                try:
                    port.cancel_read()
                except Exception:  # noqa: BLE001 - Windows can raise; the timeout ends it
                    pass
                self._uplink.join(2.0)
            if self._lost is None:
                self.result.zero_sent = self._zero()
            if self._lost is not None:
                self.result.reason = "lost" if self.result.reason in ("stopped", "duration") \
                    else self.result.reason
                self._close_port()
                self.result.zero_sent = self._zero_after_loss()
            else:
                self._close_port()
            for client in list(self._clients):
                client.close()
            for endpoint in (*self.ptys, *self.listeners):
                endpoint.close()
            for client in (*self.ptys, *self._clients):
                if client.dropped:
                    self.result.dropped[client.name] = client.dropped
            self._wake_r.close()
            self._wake_w.close()
            if self.recording is not None:
                self.recording.close(self.result.reason)
        finally:
            _restore_sigint(previous)

    def _close_port(self) -> None:
        try:
            self._port.close()
        except Exception:  # noqa: BLE001 - it may be gone already
            pass

    def _zero_after_loss(self) -> bool:
        """The port went away: reopen it for up to ``reconnect_for`` seconds and say zero
        there (the chassis may still be driving the writer's last command)."""
        end = time.monotonic() + self.reconnect_for
        while True:
            try:
                port = open_port(self.settings)
            except PortOpenError:
                port = None
            if port is not None and not _answers_like_a_chassis(port):
                _close_quietly(port)  # a pty number reused by a terminal: nothing is sent
                port = None
            if port is not None:
                self._port, self._lost = port, None
                try:
                    return self._zero()
                finally:
                    self._close_port()
            if time.monotonic() + REOPEN_EVERY_S > end:
                return False
            time.sleep(REOPEN_EVERY_S)


def _answers_like_a_chassis(port: serial.SerialBase) -> bool:
    """Whether a reopened device sends an uplink frame within ANSWER_S before anything is
    written to it: the same path may now be something else (the link's rule, core.py)."""
    parser = StreamParser()
    end = time.monotonic() + ANSWER_S
    try:
        port.timeout = 0.02
        while time.monotonic() < end:
            data = port.read(port.in_waiting or 1)
            if data and parser.feed(data).frame_count:
                return True
    except (serial.SerialException, OSError):
        return False
    return False


def _close_quietly(port: serial.SerialBase) -> None:
    try:
        port.close()
    except Exception:  # noqa: BLE001 - it may be gone already
        pass


def _mask_sigint():
    if threading.current_thread() is not threading.main_thread():
        return None
    try:
        return signal.signal(signal.SIGINT, signal.SIG_IGN)
    except (ValueError, OSError):
        return None


def _restore_sigint(previous) -> None:
    if previous is not None:
        try:
            signal.signal(signal.SIGINT, previous)
        except (ValueError, OSError):
            pass
