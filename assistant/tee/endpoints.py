"""The places other programs open as if they were the chassis: ptys (POSIX) and TCP
listeners (any platform; pyserial's ``socket://``), and the clients on them.

Every client method runs in the tee's main thread except ``send``, which the uplink thread
calls (under the hub's lock, so a client is never written to after it is closed and its
descriptor number reused).  Sends never block: what a client has no room for is dropped and
counted, as an OS receive buffer would drop it.
"""
from __future__ import annotations

import errno
import os
import socket

from ..pathcheck import make_symlink, remove_symlink


class EndpointError(ValueError):
    """An endpoint that cannot be offered: one plain line (a --link path that is a file, a
    port in use, ptys on Windows)."""


class Client:
    """One program on one endpoint.  ``endpoint`` is the name ``--writer`` picks it by (its
    --link or pty path, or the listener's HOST:PORT); ``name`` says which connection."""

    def __init__(self, endpoint: str, name: str) -> None:
        self.endpoint = endpoint
        self.name = name
        self.dropped = 0  # uplink bytes it had no room for
        self.refused = 0  # bytes it wrote while it was not the writer
        self.refusal_said = False

    # (overridden)
    def fileno(self) -> int:
        raise NotImplementedError

    def send(self, data: bytes) -> None:
        raise NotImplementedError

    def recv(self) -> bytes | None:
        """What it wrote (b"" when nothing after all), or None when it has gone."""
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError


# -- pty --------------------------------------------------------------------------------------

class PtyEndpoint(Client):
    """A pseudo-terminal whose far side a program opens as a serial port (``--pty``, or
    ``--link PATH``, a symlink to it).  It outlives the programs that open and close it.

    The slave side is not held open here: while no program has it open the master reports a
    hang-up (POLLHUP, reads fail with EIO), which is how a client's coming and going is seen.
    Its raw settings are kept by the kernel across those opens."""

    def __init__(self, link: str | None = None, owner: tuple[int, int] | None = None) -> None:
        if os.name != "posix":
            raise EndpointError("--pty and --link need a POSIX system (Linux, macOS); on "
                                "Windows use --tcp HOST:PORT and open socket://HOST:PORT")
        import termios
        import tty
        master, slave = os.openpty()
        try:
            tty.setraw(slave, termios.TCSANOW)  # no echo, no CR/LF translation, no signals
            self.path = os.ttyname(slave)
            if owner is not None:
                # Run with sudo (to take over /dev/wheeltec_controller): the pty is the user's,
                # so the ROS driver they run can open it.
                os.fchown(slave, *owner)
        finally:
            os.close(slave)  # a client's open is what ends the hang-up
        os.set_blocking(master, False)
        self.master = master
        self.link = None
        # A --link that is a symlink already (the vendor's /dev/wheeltec_controller): it leads
        # to the tee while the tee runs, so a ROS launch file need not change, and is put back
        # at the end.
        self.previous = os.readlink(link) if link and os.path.islink(link) else None
        try:
            if link:
                make_symlink(self.path, link, EndpointError)
                self.link = link
        except BaseException:
            os.close(master)
            raise
        super().__init__(link or self.path, link or self.path)
        self.present = False

    @property
    def address(self) -> str:
        return self.link or self.path

    def fileno(self) -> int:
        return self.master

    def check_presence(self) -> bool:
        """Whether a program has the pty open now (no hang-up on the master)."""
        import select
        poller = select.poll()
        poller.register(self.master, select.POLLIN)
        events = poller.poll(0)
        return not (events and events[0][1] & (select.POLLHUP | select.POLLERR))

    def send(self, data: bytes) -> None:
        try:
            sent = os.write(self.master, data)
        except BlockingIOError:
            sent = 0
        except OSError:
            return  # gone this instant: the main thread sees it at its next read
        if sent < len(data):
            self.dropped += len(data) - sent  # the client is not reading: the pty is full

    def recv(self) -> bytes | None:
        try:
            return os.read(self.master, 4096)
        except BlockingIOError:
            return b""
        except OSError as e:
            if e.errno == errno.EIO:  # the last program that had it open closed it
                return None
            raise

    def close(self) -> None:
        if self.link:
            remove_symlink(self.path, self.link, self.previous)
            self.link = None
        if self.master >= 0:
            os.close(self.master)
            self.master = -1


# -- TCP --------------------------------------------------------------------------------------

def parse_host_port(text: str) -> tuple[str, int]:
    """``HOST:PORT``, ``[IPv6]:PORT`` or ``PORT`` (127.0.0.1), or EndpointError."""
    host, sep, port = text.rpartition(":")
    if not sep:
        host, port = "127.0.0.1", text
    host = host.strip("[]") if host.startswith("[") else host
    try:
        number = int(port)
    except ValueError:
        raise EndpointError(f"--tcp takes HOST:PORT or PORT, got {text!r}") from None
    if not 0 <= number <= 65535:
        raise EndpointError(f"--tcp: a port is 0..65535, got {number}")
    return host or "127.0.0.1", number


class TcpListener:
    """``--tcp HOST:PORT``: programs connect with pyserial's ``socket://HOST:PORT`` (or any
    TCP client); each connection is a client of its own."""

    def __init__(self, text: str) -> None:
        host, port = parse_host_port(text)
        try:
            family, _, _, _, address = socket.getaddrinfo(
                host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)[0]
            self.sock = socket.create_server(address, family=family)
        except (OSError, UnicodeError, ValueError) as e:
            raise EndpointError(f"cannot listen on {text}: {getattr(e, 'strerror', None) or e}") \
                from None
        self.sock.setblocking(False)
        self.given = text
        bound = self.sock.getsockname()
        shown = f"[{bound[0]}]" if ":" in bound[0] else bound[0]
        self.endpoint = f"{shown}:{bound[1]}"
        self._count = 0

    @property
    def address(self) -> str:
        host, port = self.endpoint.rsplit(":", 1)
        if host in ("0.0.0.0", ""):
            host = "127.0.0.1"
        elif host == "[::]":
            host = "[::1]"
        return f"socket://{host}:{port}"

    def names(self) -> tuple[str, ...]:
        return (self.given, self.endpoint, self.address)

    def fileno(self) -> int:
        return self.sock.fileno()

    def accept(self) -> "TcpClient | None":
        try:
            conn, peer = self.sock.accept()
        except (BlockingIOError, InterruptedError):
            return None
        conn.setblocking(False)
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._count += 1
        return TcpClient(conn, self.endpoint, f"{self.endpoint} #{self._count} "
                                               f"(from {peer[0]}:{peer[1]})")

    def close(self) -> None:
        self.sock.close()


class TcpClient(Client):
    def __init__(self, sock: socket.socket, endpoint: str, name: str) -> None:
        super().__init__(endpoint, name)
        self.sock = sock

    def fileno(self) -> int:
        return self.sock.fileno()

    def send(self, data: bytes) -> None:
        try:
            sent = self.sock.send(data)
        except (BlockingIOError, InterruptedError):
            sent = 0
        except OSError:
            return
        if sent < len(data):
            self.dropped += len(data) - sent

    def recv(self) -> bytes | None:
        try:
            data = self.sock.recv(4096)
        except (BlockingIOError, InterruptedError):
            return b""
        except OSError:
            return None
        return data or None

    def close(self) -> None:
        self.sock.close()
