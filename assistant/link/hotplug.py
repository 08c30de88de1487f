"""Hotplug for the port picker: the port list is polled on a thread of its own (``comports()``
can take seconds on Windows) and ``ports_changed`` fires in the GUI thread only when the list
really changed.
"""
from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QMetaObject, QObject, Qt, QThread, QTimer, Signal, Slot

from .ports import PortInfo, list_ports

POLL_INTERVAL_MS = 1000


class _Poller(QObject):
    """Lives in the poll thread."""
    found = Signal(object)  # list[PortInfo]
    failed = Signal(str)

    def __init__(self, scan: Callable[[], list[PortInfo]], interval_ms: int) -> None:
        super().__init__()
        self._scan = scan
        self._interval = interval_ms
        self._timer: QTimer | None = None
        self._last: list[PortInfo] | None = None

    @Slot()
    def start(self) -> None:
        self._timer = QTimer(self)  # created here, so it lives and fires in the poll thread
        self._timer.setInterval(self._interval)
        self._timer.timeout.connect(self.poll)
        self._timer.start()
        self.poll()

    @Slot()
    def poll(self) -> None:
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

    def __init__(self, parent: QObject | None = None, *,
                 scan: Callable[[], list[PortInfo]] = list_ports,
                 interval_ms: int = POLL_INTERVAL_MS) -> None:
        super().__init__(parent)
        self.ports: list[PortInfo] = []
        self._thread = QThread()
        self._thread.setObjectName("port watcher")
        self._poller = _Poller(scan, interval_ms)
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
