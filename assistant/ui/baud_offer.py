"""The window's offer of the baud finder: when the open port gives bytes but no valid frame
for a few seconds (``doctor/garble.py`` decides), a button in the status bar offers to find
the rate.  Pressed, it closes the port (the link sends its zero as it always does), listens
at each standard rate without sending (``doctor/baud.py``, a ``Task`` off the GUI thread:
``task.py``), and reopens the port at the rate that fits, saying so in the status bar.
Everything here but the scan runs in the GUI thread.

``assistant.doctor`` (whose package imports every check it has) is imported the first time a
device port is open, not while the window starts: a simulator, a capture or no port never
needs it.
"""
from __future__ import annotations

import time
from dataclasses import replace

from PySide6.QtCore import QEvent, QObject, Signal
from PySide6.QtWidgets import QPushButton

from ..link import LineSettings, PortOpenError
from .boundary import qt_override
from .task import Task


class BaudOffer(QObject):
    """Signals (GUI thread): ``scanned(BaudScan | None)`` when a scan ends (None: the port
    could not be opened for it)."""
    scanned = Signal(object)

    def __init__(self, window) -> None:
        super().__init__(window)
        self.window = window
        self.watch = None  # doctor.garble's GarbleWatch, made at the first device port
        self._counted: tuple[int, int] | None = None  # bytes, frames at the last look without
        self.button = QPushButton(objectName="baudOfferButton")
        self.button.setFlat(True)
        self.button.setStyleSheet("color: #b35900; font-weight: bold;")
        self.button.hide()
        self.button.clicked.connect(self.scan)
        self.button.installEventFilter(self)  # its LanguageChange retranslates it
        window.statusBar().addWidget(self.button)
        self._task: Task | None = None
        self.retranslate()

    def retranslate(self) -> None:
        if self._task is not None:
            self.button.setText(self.tr("Finding the baud rate (listening, sending nothing)…"))
        else:
            self.button.setText(self.tr("Bytes but no valid frame: find the baud rate"))

    @qt_override(False)
    def eventFilter(self, watched: QObject, event: QEvent) -> bool:
        if watched is self.button and event.type() == QEvent.Type.LanguageChange:
            self.retranslate()
        return False

    @property
    def running(self) -> bool:
        return self._task is not None

    def observe(self, snapshot, live: bool) -> None:
        """The status tick: offer the scan once the port has given garble long enough."""
        status = self.window.controller.status
        device = live and status is not None and "://" not in status.url
        now = time.monotonic()
        if self.watch is None:
            if not device:  # what the watch would do: start again from these counters
                self._counted = (snapshot.bytes_in, snapshot.frames)
                return
            from ..doctor.garble import GarbleWatch
            self.watch = GarbleWatch()
            if self._counted is not None:  # as if it had watched until now
                self.watch.observe(now, *self._counted, False)
        if self.watch.observe(now, snapshot.bytes_in, snapshot.frames, bool(device)):
            self.button.show()
        elif snapshot.frames and self._task is None:
            self.button.hide()

    def scan(self) -> None:
        status = self.window.controller.status
        if self._task is not None or status is None or "://" in status.url:
            return
        try:
            settings = self.window.port_bar.line_settings().with_url(status.url)
        except ValueError:
            settings = LineSettings(status.url)
        from ..doctor import baud
        self.window.close_port()  # the finder needs the port to itself
        self.button.setEnabled(False)
        self._task = Task(lambda report: baud.find_baud(settings.url), "baud finder", self)
        self._task.done.connect(lambda result, error: self._on_found(settings, result, error))
        self.retranslate()
        self._task.start()

    def _on_found(self, settings: LineSettings, result, error) -> None:
        from ..doctor import baud
        if error is not None:  # the port would not open for it, or the finder broke: said
            result = error if isinstance(error, (PortOpenError, OSError)) else \
                f"{type(error).__name__}: {error}"
        self.finish()
        self.button.setEnabled(True)
        self.button.hide()
        self.retranslate()
        bar = self.window.statusBar()
        if not isinstance(result, baud.BaudScan):
            bar.showMessage(self.tr("The baud rate could not be looked for: {error}").format(
                error=str(result)), 15000)
            self.scanned.emit(None)
            return
        fits = result.fits
        if fits is not None:
            self.window.port_bar.baud_combo.setCurrentText(str(fits))
            self.window.open_port(replace(settings, baud=fits), self.window.port_bar
                                  .reconnect_enabled())
            bar.showMessage(self.tr("{port} speaks at {baud} baud: reopened at that rate.")
                            .format(port=settings.url, baud=fits), 15000)
        else:
            lang = getattr(self.window, "lang", "en")
            bar.showMessage(baud.verdict(result).said.get(lang), 20000)
        self.scanned.emit(result)

    def finish(self) -> None:
        """Wait for a scan still running (at most the eight rates' listening)."""
        if self._task is not None:
            self._task.wait()
            self._task = None
