"""The side dock's body: STOP and the line that says what goes out, fixed at its top, and the
sections under them (the drive panel, the live values, health, link quality) in a column that
scrolls.  The window's minimum size is then the panes' and STOP's, not the whole column's (it
had made the window 940-1038 px tall), and nothing a section shows or hides moves STOP or
grows the window.

Which thread: the GUI thread.
"""
from __future__ import annotations

from typing import Iterable

from PySide6.QtCore import QEvent, QObject, QSize, Qt
from PySide6.QtWidgets import QFrame, QScrollArea, QVBoxLayout, QWidget

from .boundary import qt_override

# The scrolling part asks for this much height at least: a few lines of the first section.
MIN_SCROLL_HEIGHT = 120


class DockScroll(QScrollArea):
    """Scrolls up and down only: it is as wide as its sections need (the widest of their
    minimum widths, room for the scroll bar included), so nothing in it is cut at the side."""

    def __init__(self, content: QWidget, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("dockScroll")
        self.setWidgetResizable(True)
        self.setFrameShape(QFrame.Shape.NoFrame)
        self.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        self.setWidget(content)
        self._said_width = self._width()
        # The sections' own layout runs when what they need changes (a language, the badges
        # made); the dock hears of it only when that changes the width it asks for.
        content.installEventFilter(self)

    def _width(self) -> int:
        return (self.widget().minimumSizeHint().width()
                + self.verticalScrollBar().sizeHint().width() + 2 * self.frameWidth())

    @qt_override(False)
    def eventFilter(self, watched: QObject, event: QEvent) -> bool:  # noqa: N802
        if watched is self.widget() and event.type() == QEvent.Type.LayoutRequest:
            width = self._width()
            if width != self._said_width:
                self._said_width = width
                self.updateGeometry()
        return super().eventFilter(watched, event)

    @qt_override(lambda self: QSize(MIN_SCROLL_HEIGHT, MIN_SCROLL_HEIGHT))
    def minimumSizeHint(self) -> QSize:  # noqa: N802
        return QSize(self._width(), MIN_SCROLL_HEIGHT)

    @qt_override(lambda self: QSize(MIN_SCROLL_HEIGHT, MIN_SCROLL_HEIGHT))
    def sizeHint(self) -> QSize:  # noqa: N802
        return QSize(self._width(), max(MIN_SCROLL_HEIGHT, self.widget().sizeHint().height()))


class DockBody(QWidget):
    """STOP's area on top, the sections in a scrolling column (``scroll``) under it."""

    def __init__(self, stop_area: QWidget, sections: Iterable[QWidget],
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("dockBody")
        column = QWidget(objectName="dockSections")
        inner = QVBoxLayout(column)
        inner.setContentsMargins(0, 0, 0, 0)
        for section in sections:
            inner.addWidget(section)
        inner.addStretch(1)
        outer = QVBoxLayout(self)
        outer.setContentsMargins(4, 4, 4, 0)
        outer.setSpacing(4)
        outer.addWidget(stop_area)
        self.scroll = DockScroll(column, self)
        outer.addWidget(self.scroll, 1)
