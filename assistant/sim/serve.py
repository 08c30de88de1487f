"""Serve a simulated chassis where any serial program can open it: a pty (POSIX) or TCP.

Both servers run in the calling thread until ``stop`` is set or Ctrl+C (KeyboardInterrupt),
then clean up and return.  They never block on a client that does not read: uplink bytes wait
in a bounded buffer whose oldest bytes are dropped, as an OS receive buffer would.
"""
from __future__ import annotations

import errno
import os
import select
import socket
import threading
import time
from typing import Callable

from ..pathcheck import make_symlink, remove_symlink
from .chassis import Chassis
from .config import SimConfig
from .pty_clients import PtyClients, watch

# The longest a server sleeps between looks at ``stop`` (seconds).
STOP_POLL = 0.1
BACKLOG_BYTES = 4096
READ_CHUNK = 4096

OnReady = Callable[[str], None]
Tap = Callable[[str, bytes], None]
OnClients = Callable[[bool], None]


class ServeError(ValueError):
    """A server that cannot start: a --link path it must not touch, a port it cannot bind."""


class _Powered:
    """A chassis on the monotonic clock, powered on when this is made, plus the uplink bytes
    it sent that the client has not taken yet (bounded: the oldest are dropped)."""

    def __init__(self, config: SimConfig) -> None:
        self.chassis = Chassis(config)
        self._timescale = config.timescale  # chassis seconds per real second
        self._power_on = time.monotonic() + config.startup / self._timescale  # its start-up
        self.pending = bytearray()
        self.overrun_bytes = 0
        # tap("rx", bytes) for what the chassis sent, tap("tx", bytes) for what it was sent,
        # as the host sees them (sim --record); called in the server's thread.
        self.tap: Tap | None = None

    def now(self) -> float:
        return (time.monotonic() - self._power_on) * self._timescale

    def catch_up(self) -> None:
        self.pending += self.chassis.advance_to(max(self.chassis.time, self.now()))
        excess = len(self.pending) - BACKLOG_BYTES
        if excess > 0:
            del self.pending[:excess]
            self.overrun_bytes += excess

    def wait_time(self) -> float:
        """How long to sleep before the next frame is due (capped so ``stop`` is seen)."""
        return max(0.0, min(STOP_POLL, (self.chassis.next_frame_time - self.now()) / self._timescale))


# -- pty --------------------------------------------------------------------------------------

def serve_pty(config: SimConfig, link: str | None = None, on_ready: OnReady | None = None,
              stop: threading.Event | None = None, tap: Tap | None = None,
              on_clients: OnClients | None = None) -> None:
    """Serve the chassis on a new pseudo-terminal; ``on_ready(slave_path)`` is called once it
    can be opened (and ``link``, if given, is a symlink to it).

    The chassis is powered on when the server starts and keeps running while clients come and
    go, as a real chassis does when a serial port is closed and reopened.  The server holds the
    slave open itself, so a client closing it causes no EIO storm and its raw settings stay.
    While no other program holds the slave (Linux: pty_clients), what the chassis sends goes
    nowhere, as a closed port's driver drops what arrives: it is neither queued for the next
    client nor tapped; ``on_clients(True/False)`` is told when the first client comes and the
    last one goes.  Where that cannot be known (not Linux) every byte is written, as before.
    """
    import termios
    import tty

    stop = stop if stop is not None else threading.Event()
    master, slave = os.openpty()
    linked = False
    clients: PtyClients | None = None
    try:
        tty.setraw(slave, termios.TCSANOW)  # no echo, no CR/LF translation, no signals
        os.set_blocking(master, False)
        path = os.ttyname(slave)
        clients = watch(path)  # before anyone can know the path: no open goes uncounted
        if link:
            make_symlink(path, link, ServeError)
            linked = True
        powered = _Powered(config)
        powered.tap = tap
        if on_ready is not None:
            on_ready(path)
        _pump_pty(powered, master, slave, stop, clients, on_clients)
    except KeyboardInterrupt:
        pass
    finally:
        if linked:
            remove_symlink(path, link)  # type: ignore[arg-type]
        if clients is not None:
            clients.close()
        os.close(master)
        os.close(slave)


def _pump_pty(powered: _Powered, master: int, slave: int, stop: threading.Event,
              clients: PtyClients | None = None, on_clients: OnClients | None = None) -> None:
    import termios

    held = clients.present if clients is not None else None  # None: cannot tell
    watched = [master] + ([clients.fd] if clients is not None else [])
    while not stop.is_set():
        writable = [master] if powered.pending and held is not False else []
        readable, _, _ = select.select(watched, writable, [], powered.wait_time())
        if clients is not None and clients.fd in readable:
            clients.update()
            if clients.present != held:
                held = clients.present
                if held is False:  # what the last client left unread, no one will read
                    termios.tcflush(slave, termios.TCIFLUSH)
                if held is not None and on_clients is not None:
                    on_clients(held)
        powered.catch_up()  # what came due is sent after the client's bytes are taken
        if held is False:
            powered.pending.clear()  # nobody holds the pty: the chassis talks to no one
        if master in readable:
            try:
                data = os.read(master, READ_CHUNK)
            except BlockingIOError:
                data = b""
            except OSError as e:
                if e.errno != errno.EIO:
                    raise
                stop.wait(STOP_POLL)  # no slave open at all: nothing to do but wait
                data = b""
            if data:
                powered.chassis.receive(data)
                if powered.tap is not None:
                    powered.tap("tx", data)
        if powered.pending:
            try:
                sent = os.write(master, powered.pending)
            except BlockingIOError:
                # The client has stopped reading and the pty is full: drop what it has not
                # read, so that it sees fresh frames when it reads (or reopens) again.
                termios.tcflush(slave, termios.TCIFLUSH)
                sent = 0
            if sent and powered.tap is not None:
                powered.tap("rx", bytes(powered.pending[:sent]))
            del powered.pending[:sent]


# -- TCP --------------------------------------------------------------------------------------

def serve_tcp(config: SimConfig, port: int, host: str = "127.0.0.1",
              on_ready: OnReady | None = None, stop: threading.Event | None = None,
              tap: Tap | None = None) -> None:
    """Serve the chassis on a TCP port; ``on_ready(url)`` gets the pyserial URL to open,
    ``socket://HOST:PORT`` (port 0 picks a free port).

    One client at a time; a second one is accepted and closed at once, as a serial port opened
    twice would refuse it.  Each connection is a fresh power-on (boot gate included), so what
    one client latched never leaks to the next.
    """
    stop = stop if stop is not None else threading.Event()
    listener = _listen(host, port)
    client: socket.socket | None = None
    try:
        listener.setblocking(False)
        if on_ready is not None:
            on_ready(_socket_url(host, listener.getsockname()[1]))
        powered: _Powered | None = None
        while not stop.is_set():
            watch = [listener] + ([client] if client else [])
            writable = [client] if client and powered and powered.pending else []
            wait = powered.wait_time() if powered else STOP_POLL
            readable, _, _ = select.select(watch, writable, [], wait)
            if client is not None and powered is not None:
                if not _pump_tcp(powered, client, client in readable):
                    client.close()
                    client, powered = None, None
            if listener in readable:
                try:
                    conn, _ = listener.accept()
                except BlockingIOError:
                    continue
                if client is not None:
                    conn.close()
                    continue
                conn.setblocking(False)
                conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                client, powered = conn, _Powered(config)
                powered.tap = tap
    except KeyboardInterrupt:
        pass
    finally:
        if client is not None:
            client.close()
        listener.close()


def _listen(host: str, port: int) -> socket.socket:
    """A socket listening on ``host`` (a name, an IPv4 or an IPv6 address; "" for every IPv4
    interface) in the address family the host has, or ServeError saying why not."""
    where = f"[{host}]:{port}" if ":" in host else f"{host}:{port}"
    if not host.isprintable():  # a NUL or a newline in it: shown as typed, in one line
        where = f"{host!r}:{port}"
    try:
        family, _, _, _, address = socket.getaddrinfo(
            host or None, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)[0]
        return socket.create_server(address, family=family)
    except UnicodeError as e:  # a name the IDNA codec cannot encode (a label over 63 letters)
        raise ServeError(f"cannot listen on {host!r}: not a host name ({e})") from None
    except OSError as e:
        raise ServeError(f"cannot listen on {where}: {e.strerror or e}") from None
    except ValueError as e:  # a NUL in the name
        raise ServeError(f"cannot listen on {host!r}: not a host name ({e})") from None


def _pump_tcp(powered: _Powered, client: socket.socket, readable: bool) -> bool:
    """One round for the connected client; False when it has gone."""
    powered.catch_up()
    if readable:
        try:
            data = client.recv(READ_CHUNK)
        except BlockingIOError:
            data = None
        except OSError:
            return False
        if data == b"":
            return False
        if data:
            powered.chassis.receive(data)
            if powered.tap is not None:
                powered.tap("tx", data)
    if powered.pending:
        try:
            sent = client.send(powered.pending)
        except BlockingIOError:
            sent = 0  # the bounded buffer drops the oldest bytes if this goes on
        except OSError:
            return False
        if sent and powered.tap is not None:
            powered.tap("rx", bytes(powered.pending[:sent]))
        del powered.pending[:sent]
    return True


def _socket_url(host: str, port: int) -> str:
    if host in ("", "0.0.0.0"):
        host = "127.0.0.1"
    elif host == "::":
        host = "::1"
    if ":" in host:
        host = f"[{host}]"
    return f"socket://{host}:{port}"
