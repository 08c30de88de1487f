"""For bench/startup.py: with ``WHEELTEC_STARTUP_PROBE=<file>`` set, the window appends
``first_frame <monotonic seconds>`` to that file once the hex pane has painted its first frame
row and the paint is on its way to the screen.  Nothing happens without the variable.

Which thread: the GUI thread.
"""
from __future__ import annotations

import os
import time

from PySide6.QtCore import QEvent, QObject, QTimer

from ..session.log import FRAME
from .boundary import qt_override

PROBE_ENV = "WHEELTEC_STARTUP_PROBE"


class FirstFrameProbe(QObject):
    """Watches the hex view's viewport; after the first paint that holds a frame row (the
    next turn of the event loop, when that paint has been flushed) it writes the time once and
    lets go."""

    def __init__(self, view, path: str) -> None:
        super().__init__(view)
        self.view = view
        self.path = path
        view.viewport().installEventFilter(self)

    @qt_override(False)
    def eventFilter(self, watched: QObject, event: QEvent) -> bool:
        if event.type() == QEvent.Type.Paint and any(r.entry.kind == FRAME
                                                     for r in self.view.rows):
            self.view.viewport().removeEventFilter(self)
            QTimer.singleShot(0, self._report)
        return False

    def _report(self) -> None:
        with open(self.path, "a", encoding="ascii") as f:
            f.write(f"first_frame {time.monotonic():.6f}\n")


def install(window) -> FirstFrameProbe | None:
    path = os.environ.get(PROBE_ENV)
    return FirstFrameProbe(window.receive_pane.view, path) if path else None
