"""Test peers: the far end of a pty (the test plays the chassis) and a link run on a thread
with everything it reports collected.  Built from protocol.md, not from the project's encoder."""
from __future__ import annotations

import os
import select
import threading
import time

from assistant.link import Link, LinkListener, LinkState, LinkStatus
from assistant.traffic import Received, Sent


class PtyPeer:
    """A pty pair; the test holds the master, the code under test opens ``path`` (the slave's
    name, or a symlink to it that survives the pty being replaced)."""

    def __init__(self, link: str | None = None) -> None:
        import tty  # POSIX only: imported here so that this module still imports on Windows
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        tty.setraw(self.master)
        self.device = os.ttyname(self.slave)
        self.link = link
        if link:
            if os.path.islink(link):
                os.unlink(link)
            os.symlink(self.device, link)
        self.path = link or self.device
        self.received = bytearray()

    def write(self, data: bytes) -> None:
        os.write(self.master, data)

    def read_for(self, seconds: float) -> bytes:
        """Everything the code under test wrote during the next ``seconds``."""
        end = time.monotonic() + seconds
        got = bytearray()
        while (left := end - time.monotonic()) > 0:
            r, _, _ = select.select([self.master], [], [], left)
            if r:
                try:
                    chunk = os.read(self.master, 4096)
                except OSError:
                    break
                got += chunk
        self.received += got
        return bytes(got)

    def read_until(self, predicate, timeout: float = 5.0) -> bytes:
        """Read until ``predicate(all bytes read so far)`` holds; the bytes, or AssertionError."""
        end = time.monotonic() + timeout
        got = bytearray()
        while not predicate(bytes(got)):
            left = end - time.monotonic()
            if left <= 0:
                raise AssertionError(f"timed out; the peer read {bytes(got).hex(' ')}")
            r, _, _ = select.select([self.master], [], [], min(left, 0.05))
            if r:
                got += os.read(self.master, 4096)
        self.received += got
        return bytes(got)

    def close_master(self) -> None:
        """What an unplugged USB adapter looks like to the code holding the slave."""
        if self.master is not None:
            os.close(self.master)
            self.master = None

    def close(self) -> None:
        self.close_master()
        if self.slave is not None:
            os.close(self.slave)
            self.slave = None
        if self.link and os.path.islink(self.link) and os.readlink(self.link) == self.device:
            os.unlink(self.link)


class Recorder(LinkListener):
    """Collects what a link reports and lets the test wait for it."""

    def __init__(self) -> None:
        self.statuses: list[LinkStatus] = []
        self.traffic: list = []
        self.notices: list[str] = []
        self.cond = threading.Condition()

    def on_status(self, status: LinkStatus) -> None:
        with self.cond:
            self.statuses.append(status)
            self.cond.notify_all()

    def on_traffic(self, item) -> None:
        with self.cond:
            self.traffic.append(item)
            self.cond.notify_all()

    def on_notice(self, text: str) -> None:
        with self.cond:
            self.notices.append(text)
            self.cond.notify_all()

    def wait(self, predicate, timeout: float = 5.0):
        with self.cond:
            if not self.cond.wait_for(lambda: predicate(self), timeout):
                raise AssertionError(f"timed out; statuses {[s.state.value for s in self.statuses]}"
                                     f", {len(self.traffic)} traffic items")

    def wait_state(self, state: LinkState, timeout: float = 5.0) -> LinkStatus:
        self.wait(lambda r: any(s.state == state for s in r.statuses), timeout)
        return next(s for s in self.statuses if s.state == state)

    def frames(self, name: str = "uplink") -> list:
        with self.cond:
            items = [t for t in self.traffic if isinstance(t, Received)]
        return [f for item in items for f in item.batch.events() if getattr(f, "kind", "") == "frame"
                and f.spec.name == name]

    def sent(self) -> list[Sent]:
        with self.cond:
            return [t for t in self.traffic if isinstance(t, Sent)]


class LinkRunner:
    """Link.run() on a daemon thread (as a worker would run it), joined by stop()."""

    def __init__(self, link: Link) -> None:
        self.link = link
        self.thread = threading.Thread(target=link.run, name="test link", daemon=True)

    def __enter__(self) -> "LinkRunner":
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def stop(self, timeout: float = 5.0) -> None:
        self.link.close()
        self.thread.join(timeout)
        assert not self.thread.is_alive(), "the link's loop did not end"


class Streaming(threading.Thread):
    """The peer plays a powered chassis: ``frame`` every ``period`` s until stopped or the
    pty is gone (written whether or not anyone has the slave open, as a chassis does)."""

    def __init__(self, peer: PtyPeer, frame: bytes, period: float = 0.05) -> None:
        super().__init__(daemon=True, name="test chassis")
        self.peer, self.frame, self.period = peer, frame, period
        self.stop_event = threading.Event()

    def run(self) -> None:
        while not self.stop_event.wait(self.period):
            try:
                os.set_blocking(self.peer.master, False)
                self.peer.write(self.frame)
            except BlockingIOError:
                continue  # nobody reads and the pty is full: this frame is lost, as on a wire
            except (OSError, TypeError):  # closed (TypeError: the master is None)
                return

    def stop(self) -> None:
        self.stop_event.set()
        if self.is_alive():
            self.join()

    def __enter__(self) -> "Streaming":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
