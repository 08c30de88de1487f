"""Work that waits until the window is on screen: ``after_first_show(window, then)`` calls
``then`` once, on the turn of the event loop after the window's first expose (by then Qt has
painted it and flushed the paint to the display), so a person sees the window before that
work runs.  The start-up settles the memory there (app.py).

A window that is not exposed soon (started minimized, on another virtual desktop) runs it
after ``LATEST_MS`` all the same: what waits must not wait for ever.

Which thread: the GUI thread.
"""
from __future__ import annotations

from typing import Callable

from PySide6.QtCore import QEvent, QObject, QTimer

from .boundary import qt_override

LATEST_MS = 3000


class FirstExpose(QObject):
    """Watches the window's native window for its first Expose, then lets go; ``then`` runs
    on the next turn of the loop (the expose's paint is done synchronously before that)."""

    def __init__(self, window, then: Callable[[], object], latest_ms: int = LATEST_MS) -> None:
        super().__init__(window)
        self.handle = window.windowHandle()
        self.then: Callable[[], object] | None = then
        self.handle.installEventFilter(self)
        self.latest = QTimer(self, singleShot=True, interval=latest_ms)
        self.latest.timeout.connect(self._run)
        self.latest.start()

    @qt_override(False)
    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802 - Qt's name
        if watched is self.handle and event.type() == QEvent.Type.Expose \
                and self.handle.isExposed():
            self.handle.removeEventFilter(self)
            QTimer.singleShot(0, self._run)
        return False

    def _run(self) -> None:
        then, self.then = self.then, None
        if then is None:  # (the expose and the latest time both came)
            return
        self.latest.stop()
        self.handle.removeEventFilter(self)
        try:
            then()
        finally:
            self.deleteLater()


def after_first_show(window, then: Callable[[], object]) -> FirstExpose | None:
    """``then()`` once ``window``, just shown, has been exposed (at once when it is already,
    or has no native window).  Returns the watcher, None when ``then`` ran at once."""
    handle = window.windowHandle()
    if handle is None or handle.isExposed():
        then()
        return None
    return FirstExpose(window, then)
