"""Sections of the side dock that fold to their title line: a click on the title hides the
section's body (and what it refreshes stops with it), another shows it again, and the window
remembers which were folded.  The dock holds more than a 1366×768 laptop shows at once; a
section folded is one line, and the dock scrolls for the rest.

Which thread: the GUI thread.
"""
from __future__ import annotations

from PySide6.QtCore import QSettings, QSize, Qt, Signal
from PySide6.QtGui import QMouseEvent
from PySide6.QtWidgets import (QGroupBox, QStyle, QStyleOptionGroupBox, QStylePainter,
                               QVBoxLayout, QWidget)

from .boundary import qt_override

OPEN_MARK, FOLDED_MARK = "▾", "▸"
SETTINGS_GROUP = "dock/folded"
FOLDED_PAD_PX = 3  # below a folded section's title
QWIDGETSIZE_MAX = (1 << 24) - 1


class FoldBody(QWidget):
    """What a section shows under its title; says when it comes into sight and goes out of it
    (the section unfolded or folded, the dock shown or hidden), so a refresh runs only then."""
    shown = Signal()
    hidden = Signal()

    @qt_override()
    def showEvent(self, event) -> None:
        super().showEvent(event)
        self.shown.emit()

    @qt_override()
    def hideEvent(self, event) -> None:
        super().hideEvent(event)
        self.hidden.emit()


class FoldingGroupBox(QGroupBox):
    """A group box whose title folds it.  Its contents go in ``body`` (a layout set on the
    body, not on the box); ``setTitle`` takes the plain title and puts the fold mark before it."""
    fold_changed = Signal(bool)  # folded

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.body = FoldBody(self)
        column = QVBoxLayout(self)
        column.setContentsMargins(0, 0, 0, 0)
        column.setSpacing(0)
        column.addWidget(self.body)
        self._plain_title = ""
        self._settings: QSettings | None = None
        self._key = ""

    @property
    def folded(self) -> bool:
        return self.body.isHidden()

    @property
    def plain_title(self) -> str:
        return self._plain_title

    def setTitle(self, title: str) -> None:  # noqa: N802 (Qt's name)
        self._plain_title = title
        super().setTitle(f"{FOLDED_MARK if self.folded else OPEN_MARK} {title}")

    def remember(self, settings: QSettings, key: str, folded: bool = False) -> None:
        """Fold as the settings say (``folded`` the first time), and keep them told."""
        self._settings, self._key = settings, f"{SETTINGS_GROUP}/{key}"
        value = settings.value(self._key, folded)
        self.set_folded(value is True or str(value).lower() in ("true", "1"))

    def set_folded(self, folded: bool) -> None:
        if folded != self.folded:
            self.body.setVisible(not folded)
            if folded:  # the title line alone (see paintEvent)
                self.setFixedHeight(self._title_rect().bottom() + FOLDED_PAD_PX)
            else:
                self.setMinimumHeight(0)
                self.setMaximumHeight(QWIDGETSIZE_MAX)
            self.setTitle(self._plain_title)
            self.fold_changed.emit(folded)
        if self._settings is not None:
            self._settings.setValue(self._key, folded)

    @qt_override(lambda self: QGroupBox.minimumSizeHint(self))
    def minimumSizeHint(self) -> QSize:  # noqa: N802
        # Folded, as wide as unfolded: folding a section does not change the dock's width.
        hint = super().minimumSizeHint()
        if self.folded:
            margins = self.contentsMargins()
            hint.setWidth(max(hint.width(), self.body.minimumSizeHint().width()
                              + margins.left() + margins.right()))
        return hint

    def _title_rect(self):
        option = QStyleOptionGroupBox()
        self.initStyleOption(option)
        return self.style().subControlRect(QStyle.ComplexControl.CC_GroupBox, option,
                                           QStyle.SubControl.SC_GroupBoxLabel, self)

    def _on_title(self, pos) -> bool:
        # the whole row of the title, not only its letters
        return 0 <= pos.y() <= max(self._title_rect().bottom(), self.fontMetrics().height())

    @qt_override(lambda self, event: QGroupBox.paintEvent(self, event))
    def paintEvent(self, event) -> None:  # noqa: N802
        if not self.folded:
            super().paintEvent(event)
            return
        # Folded: the title without the frame (Fusion draws a flat box's frame too, an empty
        # box that looks like a field to type in).
        painter = QStylePainter(self)
        option = QStyleOptionGroupBox()
        self.initStyleOption(option)
        option.subControls = QStyle.SubControl.SC_GroupBoxLabel
        painter.drawComplexControl(QStyle.ComplexControl.CC_GroupBox, option)

    @qt_override(lambda self, event: QGroupBox.mouseReleaseEvent(self, event))
    def mouseReleaseEvent(self, event: QMouseEvent) -> None:
        if event.button() == Qt.MouseButton.LeftButton and self._on_title(event.position()):
            self.set_folded(not self.folded)
            event.accept()
            return
        super().mouseReleaseEvent(event)
