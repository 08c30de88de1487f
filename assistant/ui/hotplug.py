"""Hotplug for the port picker: the port list is polled on a thread of its own (``comports()``
can take seconds on Windows) and ``ports_changed`` fires in the GUI thread only when the list
really changed.

A poll looks first at a cheap stamp of where ports appear, and scans only when that changed:
pyserial's scan (a glob of /dev and a read of /sys for each port) took 1.4 ms here, 0.2-0.3 %
of a core once a second in a window that only streams — as much as the health badges.
"""
from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable

from PySide6.QtCore import QMetaObject, QObject, Qt, QThread, QTimer, Signal, Slot

from ..link.ports import PortInfo, list_ports

POLL_INTERVAL_MS = 1000
# However still the stamp stays, the list is scanned again this often: whatever a stamp
# could miss (a port's description read before its driver had filled it in) is put right.
FULL_SCAN_S = 10.0


def dev_stamp() -> object:
    """Where a port appears on Linux: every node pyserial's scan lists (ttyUSB*, ttyACM*,
    ttyS*, rfcomm*, the vendor's /dev/wheeltec_controller link...) sits directly in /dev, so
    plugging or unplugging one changes /dev's mtime; /dev/serial/by-id follows a moment
    later as udev makes its links.  One stat each."""
    stamp = []
    for path in ("/dev", "/dev/serial/by-id"):
        try:
            stamp.append(os.stat(path).st_mtime_ns)
        except OSError:
            stamp.append(None)
    return tuple(stamp)


def default_stamp() -> Callable[[], object] | None:
    """The stamp for pyserial's own scan on this system, or None: scan at every poll
    (Windows and macOS list ports from their device registries, not from a directory)."""
    return dev_stamp if sys.platform.startswith("linux") else None


class _Poller(QObject):
    """Lives in the poll thread."""
    found = Signal(object)  # list[PortInfo]
    failed = Signal(str)

    def __init__(self, scan: Callable[[], list[PortInfo]], interval_ms: int,
                 stamp: Callable[[], object] | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        super().__init__()
        self._scan = scan
        self._interval = interval_ms
        self._stamp = stamp
        self._clock = clock
        self._timer: QTimer | None = None
        self._last: list[PortInfo] | None = None
        self._last_stamp: object = None
        self._scanned_at = -FULL_SCAN_S

    @Slot()
    def start(self) -> None:
        self._timer = QTimer(self)  # created here, so it lives and fires in the poll thread
        self._timer.setInterval(self._interval)
        self._timer.timeout.connect(self.poll)
        self._timer.start()
        self.poll()

    @Slot()
    def poll(self) -> None:
        if self._stamp is not None:
            # (taken before the scan: a port plugged in during it changes the next stamp)
            try:
                stamp = self._stamp()
            except Exception:  # noqa: BLE001 - no stamp: scan, as without one
                stamp = object()
            now = self._clock()
            if (self._last is not None and stamp == self._last_stamp
                    and now - self._scanned_at < FULL_SCAN_S):
                return  # nowhere a port appears has changed
            self._last_stamp, self._scanned_at = stamp, now
        try:
            ports = self._scan()
        except Exception as e:  # noqa: BLE001 - a broken driver must not kill the picker
            self.failed.emit(f"could not list the serial ports: {e}")
            return
        if ports != self._last:
            self._last = ports
            self.found.emit(ports)

    @Slot()
    def stop(self) -> None:
        if self._timer is not None:
            self._timer.stop()


class PortWatcher(QObject):
    """GUI-thread object: ``ports_changed(list[PortInfo])`` on start and on every change."""
    ports_changed = Signal(object)
    error = Signal(str)

    _DEFAULT = object()

    def __init__(self, parent: QObject | None = None, *,
                 scan: Callable[[], list[PortInfo]] = list_ports,
                 interval_ms: int = POLL_INTERVAL_MS,
                 stamp: Callable[[], object] | None | object = _DEFAULT,
                 clock: Callable[[], float] = time.monotonic) -> None:
        """``stamp``: a cheap look at where ports appear; the list is scanned only when it
        changed (or FULL_SCAN_S passed).  By default dev_stamp for pyserial's own scan on
        Linux, and none (a scan at every poll) for any other scan or system."""
        super().__init__(parent)
        if stamp is PortWatcher._DEFAULT:
            stamp = default_stamp() if scan is list_ports else None
        self.ports: list[PortInfo] = []
        self._thread = QThread()
        self._thread.setObjectName("port watcher")
        self._poller = _Poller(scan, interval_ms, stamp, clock)
        self._poller.moveToThread(self._thread)
        self._thread.started.connect(self._poller.start)
        self._thread.finished.connect(self._poller.deleteLater)
        self._poller.found.connect(self._on_found)
        self._poller.failed.connect(self.error)

    def start(self) -> None:
        if not self._thread.isRunning():
            self._thread.start()

    def stop(self) -> None:
        """Join the poll thread (a poll in progress finishes first)."""
        if self._thread.isRunning():
            # The timer belongs to the poll thread: stop it there, then end the thread.
            QMetaObject.invokeMethod(self._poller, "stop", Qt.ConnectionType.BlockingQueuedConnection)
            self._thread.quit()
            self._thread.wait()

    @Slot(object)
    def _on_found(self, ports: list[PortInfo]) -> None:
        self.ports = ports
        self.ports_changed.emit(ports)
