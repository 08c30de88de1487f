"""Texts longer than their room: cut in the middle ("Recording saved (26.2 kB): …-183654.wtcap"
keeps what it says and the file's own name), never at the end, with the whole text in the
tooltip — and, for the status bar's messages, in the window's log file too.

Which thread: the GUI thread.
"""
from __future__ import annotations

import logging
import time
from typing import Callable

from PySide6.QtCore import QEvent, QSize, Qt
from PySide6.QtGui import QPainter
from PySide6.QtWidgets import QLabel, QSizePolicy, QStatusBar, QWidget

from .boundary import qt_override

log = logging.getLogger("wheeltec.ui")

MESSAGE_MARGIN_PX = 12  # between a message and the first counter, and the bar's own margins


class ElidedLabel(QLabel):
    """A one-line label that is cut in the middle with "…" when the row is too narrow; the full
    text stays in ``text()`` and in the tooltip, so nothing the link says is ever lost."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Preferred)

    def setText(self, text: str) -> None:  # noqa: N802
        super().setText(text)
        self.setToolTip(text)

    @qt_override(lambda self: QSize(self.minimumWidth(), 0))
    def minimumSizeHint(self) -> QSize:  # noqa: N802
        # However long the text, the label asks only for its minimum width: it elides.
        hint = super().minimumSizeHint()
        hint.setWidth(self.minimumWidth())
        return hint

    @qt_override(lambda self: QSize(self.minimumWidth(), 0))
    def sizeHint(self) -> QSize:  # noqa: N802
        hint = super().sizeHint()
        hint.setWidth(self.minimumWidth())
        return hint

    @qt_override()
    def paintEvent(self, event) -> None:  # noqa: N802
        painter = QPainter(self)
        rect = self.contentsRect()
        elided = self.fontMetrics().elidedText(self.text(), Qt.TextElideMode.ElideMiddle,
                                              rect.width())
        painter.drawText(rect, int(Qt.AlignmentFlag.AlignVCenter | Qt.AlignmentFlag.AlignLeft),
                         elided)


class ElidingStatusBar(QStatusBar):
    """A status bar whose messages are cut in the middle to the room the counters leave, not
    covered by them; ``currentMessage()`` and the tooltip are the whole message, which the
    window's log keeps too.  (Qt's own status tips, shown from C++, are left as Qt shows them.)"""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._permanent: list[QWidget] = []
        self._full = ""  # the message as it was given
        self._shown = ""  # what is drawn: the message cut to its room
        self._until: float | None = None  # monotonic end of the message's time, if it has one
        self._make: Callable[[], str] | None = None  # makes the message again (see say)
        self.messageChanged.connect(self._on_changed)

    def addPermanentWidget(self, widget: QWidget, stretch: int = 0) -> None:  # noqa: N802
        self._permanent.append(widget)
        super().addPermanentWidget(widget, stretch)

    def say(self, make: Callable[[], str], timeout: int = 0) -> None:
        """Show ``make()``, and make it again when the window's language changes while it is
        shown (a message said in English stays no English after a switch to 中文)."""
        self.showMessage(make(), timeout)
        self._make = make

    def showMessage(self, text: str, timeout: int = 0) -> None:  # noqa: N802
        self._make = None
        self._full = text
        self._until = time.monotonic() + timeout / 1000 if timeout > 0 else None
        if text:
            log.info("status: %s", text)
        self._put(timeout)

    def currentMessage(self) -> str:  # noqa: N802
        shown = super().currentMessage()
        return self._full if shown and shown == self._shown else shown

    def message_room(self) -> int:
        """The width a message may take: up to the first counter."""
        if not self.isVisible():
            return 1 << 20  # not laid out yet: cut when it is (resizeEvent)
        lefts = [w.geometry().left() for w in self._permanent if w.isVisible()]
        right = min(lefts) if lefts else self.width()
        return max(0, right - MESSAGE_MARGIN_PX)

    def _put(self, timeout: int) -> None:
        self._shown = self.fontMetrics().elidedText(self._full, Qt.TextElideMode.ElideMiddle,
                                                    self.message_room())
        self.setToolTip(self._full if self._shown != self._full else "")
        super().showMessage(self._shown, timeout)

    def _on_changed(self, text: str) -> None:
        if text != self._shown:  # cleared, or a status tip Qt showed itself
            self._full = self._shown = ""
            self._until = None
            self._make = None
            self.setToolTip("")

    def _left_ms(self) -> int:
        """The time the message shown has left (0: it stays)."""
        return 0 if self._until is None else max(1, round(
            (self._until - time.monotonic()) * 1000))

    @qt_override()
    def changeEvent(self, event: QEvent) -> None:  # noqa: N802
        super().changeEvent(event)
        if event.type() == QEvent.Type.LanguageChange and self._make is not None \
                and self._full and super().currentMessage() == self._shown:
            self._full = self._make()  # in the new language, for the time it has left
            self._put(self._left_ms())

    @qt_override()
    def resizeEvent(self, event) -> None:  # noqa: N802
        super().resizeEvent(event)
        if self._full and super().currentMessage() == self._shown:
            # cut again to the new room, for the time the message has left
            self._put(self._left_ms())
