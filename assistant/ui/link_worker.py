"""The link on a QThread, for the window: ``LinkController`` lives in the GUI thread and is the
only thing ui/ talks to; its ``LinkWorker`` runs ``Link.run()`` in a thread of its own.

Why the split: a worker's signal connected to a lambda would run in the worker thread, and a
queued ``finished -> quit`` while the GUI thread sits in ``wait()`` deadlocks.  So the worker
only emits; the controller, a GUI-thread object, receives (queued) and re-emits, and it quits
and joins the thread itself.  Traffic is not signalled per read: it piles up in an inbox that
the views drain on their own tick, and ``traffic_ready`` fires once per drain at most — and
not at all while the taker drains on a clock of its own (``drain(signal_next=False)``) until
it asks again (``signal_next()``).
"""
from __future__ import annotations

import threading
import weakref
from collections import deque

from PySide6.QtCore import QObject, QThread, Signal, Slot

from ..traffic import Traffic
from ..link.core import DEFAULT_COMMAND_RATE_HZ, POLL_S, Link, LinkListener, LinkState, LinkStatus
from ..link.line import LineSettings

# Past this many reads waiting the link stops reading until the window has caught up (only a
# pty or a socket can outrun the window; the bytes wait in it, and its writer with them), so a
# flood costs a few MB, not whatever it sends.
INBOX_HIGH = 256
# An inbox nobody drains for minutes must not eat the machine: past this many items (a link
# that is not reading still reports its writes) the oldest are dropped and counted.
INBOX_LIMIT = 200_000
_threads: "weakref.WeakSet[QThread]" = weakref.WeakSet()
# Threads that would not stop in time: kept referenced, since destroying a running QThread
# aborts the process.
_orphans: list[QThread] = []


def running_link_threads() -> list[QThread]:
    return [t for t in list(_threads) if t.isRunning()]


class _Inbox(LinkListener):
    """Runs in the worker thread: hands everything to the GUI thread through the worker's
    signals and a lock-free deque."""

    def __init__(self, worker: "LinkWorker") -> None:
        self.worker = worker
        self.tap = None  # see LinkController.traffic_tap
        self.items: deque[Traffic] = deque()
        self.dropped = 0
        self.pending = threading.Event()  # set while the GUI has an undrained signal

    def on_status(self, status: LinkStatus) -> None:
        self.worker.status.emit(status)

    def on_notice(self, text: str) -> None:
        self.worker.notice.emit(text)

    def saturated(self) -> bool:
        return len(self.items) >= INBOX_HIGH

    def on_traffic(self, item: Traffic) -> None:
        tap = self.tap
        if tap is not None:
            try:
                tap(item)
            except Exception as e:  # noqa: BLE001 - a tap's slip must not end the link
                self.worker.notice.emit(f"a traffic tap failed: {e!r}")
        if len(self.items) >= INBOX_LIMIT:
            self.items.popleft()
            self.dropped += 1
        self.items.append(item)
        if not self.pending.is_set():
            self.pending.set()
            self.worker.traffic.emit()


class LinkWorker(QObject):
    """Lives in the link thread.  Emits only."""
    status = Signal(object)
    notice = Signal(object)  # a str, or a Message: the window says it in its language
    traffic = Signal()
    finished = Signal()

    def __init__(self, link: Link) -> None:
        super().__init__()
        self.link = link

    @Slot()
    def run(self) -> None:
        try:
            self.link.run()
        finally:
            self.finished.emit()


class LinkController(QObject):
    """Open, use and close one link at a time from the GUI thread.  Signals arrive in the GUI
    thread: ``status_changed(LinkStatus)``, ``notice(str)``, ``traffic_ready()`` (call
    ``drain()``), ``finished()`` when the link's loop has ended."""
    status_changed = Signal(object)
    notice = Signal(object)  # a str, or a Message: the window says it in its language
    traffic_ready = Signal()
    finished = Signal()

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.link: Link | None = None
        self._thread: QThread | None = None
        self._worker: LinkWorker | None = None
        self._inbox: _Inbox | None = None
        self._status: LinkStatus | None = None
        self._poll_interval: float = POLL_S
        self._command_rate: float = DEFAULT_COMMAND_RATE_HZ  # stream options (window settings)
        self._preamble = False
        # A capture tap (assistant.capture: a Tee of the black box and a recording) given to
        # every link this opens, before its thread starts, so its first state is recorded too.
        self.recorder = None
        self._traffic_tap = None

    # -- state -----------------------------------------------------------------------------

    @property
    def status(self) -> LinkStatus | None:
        return self._status

    @property
    def active(self) -> bool:
        """True from open() until the link's loop has ended."""
        return self._thread is not None and self._thread.isRunning()

    @property
    def dropped(self) -> int:
        return self._inbox.dropped if self._inbox else 0

    @property
    def traffic_tap(self):
        """Called with every traffic item in the link's thread, before the GUI thread hears
        of it (this link's and the next ones'; set from the GUI thread): a guided check's
        evidence, which must not go stale while the GUI thread is busy (a stall there read as
        "no status frame: the link went away")."""
        return self._traffic_tap

    @traffic_tap.setter
    def traffic_tap(self, tap) -> None:
        self._traffic_tap = tap
        if self._inbox is not None:
            self._inbox.tap = tap

    # -- open and close --------------------------------------------------------------------

    def open(self, settings: LineSettings, **link_options) -> Link:
        """Start a link (closing the previous one first).  Failures arrive as a CLOSED status
        with the reason, never as an exception."""
        self.close()
        link_options.setdefault("command_rate", self._command_rate)
        link_options.setdefault("preamble", self._preamble)
        link = Link(settings, **link_options)
        link.set_poll_interval(self._poll_interval)
        link.recorder = self.recorder
        worker = LinkWorker(link)
        inbox = _Inbox(worker)
        inbox.tap = self._traffic_tap
        link.listener = inbox
        thread = QThread()
        thread.setObjectName(f"link {settings.url}")
        worker.moveToThread(thread)
        thread.started.connect(worker.run)
        worker.status.connect(self._on_status)
        worker.notice.connect(self._on_notice)
        worker.traffic.connect(self._on_traffic)
        worker.finished.connect(self._on_finished)
        self.link, self._worker, self._inbox, self._thread = link, worker, inbox, thread
        _threads.add(thread)
        thread.start()
        return link

    def close(self, timeout_ms: int = 3000) -> None:
        """Send zero, close the port and join the thread.  Safe to call when nothing is open."""
        thread, link = self._thread, self.link
        if thread is None:
            return
        if link is not None:
            link.close()
        thread.quit()  # the loop returns first; then the thread's event loop sees the quit
        if not thread.wait(timeout_ms):
            # A driver stuck in a system call: say so rather than hang the window.
            self.notice.emit("the port did not close in time; its thread is left to finish")
            _orphans.append(thread)
        self._thread = None
        self._worker = None

    # -- actions (any time; ignored when nothing is open) ----------------------------------

    def send(self, data: bytes) -> None:
        if self.link is not None and self.active:
            self.link.send(data)

    def set_command(self, vx: float = 0.0, vy: float = 0.0, vz: float = 0.0,
                    mode: int = 0, flag: int = 0) -> bytes | None:
        if self.link is not None and self.active:
            return self.link.set_command(vx, vy, vz, mode, flag)
        return None

    def stop_motion(self, resend: bool = False, mode: int | None = None,
                    flag: int | None = None) -> None:
        """See Link.stop_motion: ``mode`` None keeps the stream's mode (recharge stays on)."""
        if self.link is not None and self.active:
            self.link.stop_motion(resend, mode, flag)

    def set_stream_options(self, command_rate: float, preamble: bool) -> None:
        """The command stream's rate (Hz) and the nine-zero preamble, for the open link (from
        its next frame) and every link opened after."""
        if not command_rate > 0:
            raise ValueError("the command rate must be positive")
        self._command_rate, self._preamble = float(command_rate), bool(preamble)
        link = self.link
        if link is not None:
            link.command_rate, link.preamble = self._command_rate, self._preamble

    @property
    def poll_interval(self) -> float:
        """What the views last asked for (each new link is given it too)."""
        return self._poll_interval

    def set_poll_interval(self, seconds: float) -> None:
        """Live plots want fresher data than the log: see Link.set_poll_interval."""
        self._poll_interval = seconds
        if self.link is not None:
            self.link.set_poll_interval(seconds)

    @Slot(object)
    def ports_changed(self, ports: object = None) -> None:
        """Connect the port watcher here: a port appeared or went (hotplug), so a link that
        waits for its device looks at once instead of at its next attempt."""
        if self.link is not None and self.active:
            self.link.retry_now()

    def set_modem_line(self, line: str, on: bool) -> None:
        if self.link is not None and self.active:
            self.link.set_modem_line(line, on)

    def drain(self, limit: int | None = None, *, signal_next: bool = True) -> list[Traffic]:
        """What was received and sent since the last drain, oldest first, at most ``limit``
        items (GUI thread; see ``backlog`` for what is left).  ``signal_next``: the next item
        the link hands over fires ``traffic_ready``; False for a taker that will drain again
        on its own clock anyway (each signal is a wake-up of the GUI thread)."""
        inbox = self._inbox
        if inbox is None:
            return []
        if signal_next:
            inbox.pending.clear()  # before popping: a read landing now signals again
        items = []
        pop = inbox.items.popleft
        n = len(inbox.items) if limit is None else min(limit, len(inbox.items))
        try:
            for _ in range(n):
                items.append(pop())
        except IndexError:
            pass
        return items

    def signal_next(self) -> None:
        """The next item the link hands over fires ``traffic_ready`` (after a drain with
        ``signal_next=False``).  Look at ``backlog`` after this: what came just before was
        not signalled."""
        inbox = self._inbox
        if inbox is not None:
            inbox.pending.clear()

    @property
    def backlog(self) -> int:
        """Items waiting in the inbox."""
        return len(self._inbox.items) if self._inbox is not None else 0

    # -- from the worker (queued into the GUI thread) --------------------------------------

    @Slot(object)
    def _on_status(self, status: LinkStatus) -> None:
        self._status = status
        self.status_changed.emit(status)

    @Slot(object)
    def _on_notice(self, text: str) -> None:
        self.notice.emit(text)

    @Slot()
    def _on_traffic(self) -> None:
        self.traffic_ready.emit()

    @Slot()
    def _on_finished(self) -> None:
        thread = self._thread
        if thread is not None and self.sender() is self._worker:
            thread.quit()
        self.finished.emit()


__all__ = ["LinkController", "LinkWorker", "LinkState", "LinkStatus", "running_link_threads"]
