"""A layout that puts its widgets in rows, as many to a row as the width holds, like words in
a line (Qt's flow layout example): the health badges fill a narrow dock in three rows and a
wide one in two, and never ask for more width than the widest badge."""
from __future__ import annotations

from PySide6.QtCore import QMargins, QPoint, QRect, QSize, Qt
from PySide6.QtWidgets import QLayout, QLayoutItem, QWidget

from .boundary import qt_override


class FlowLayout(QLayout):
    def __init__(self, parent: QWidget | None = None, spacing: int = 3) -> None:
        super().__init__(parent)
        self._items: list[QLayoutItem] = []
        self._spacing = spacing

    # -- QLayout's virtuals ---------------------------------------------------------------

    @qt_override()
    def addItem(self, item: QLayoutItem) -> None:  # noqa: N802
        self._items.append(item)

    @qt_override(0)
    def count(self) -> int:
        return len(self._items)

    @qt_override()
    def itemAt(self, index: int) -> QLayoutItem | None:  # noqa: N802
        return self._items[index] if 0 <= index < len(self._items) else None

    @qt_override()
    def takeAt(self, index: int) -> QLayoutItem | None:  # noqa: N802
        return self._items.pop(index) if 0 <= index < len(self._items) else None

    @qt_override(Qt.Orientation(0))
    def expandingDirections(self) -> Qt.Orientation:  # noqa: N802
        return Qt.Orientation(0)

    @qt_override(True)
    def hasHeightForWidth(self) -> bool:  # noqa: N802
        return True

    @qt_override(0)
    def heightForWidth(self, width: int) -> int:  # noqa: N802
        return self._arrange(QRect(0, 0, width, 0), move=False)

    @qt_override()
    def setGeometry(self, rect: QRect) -> None:  # noqa: N802
        super().setGeometry(rect)
        self._arrange(rect, move=True)

    @qt_override(lambda self: QSize())
    def sizeHint(self) -> QSize:  # noqa: N802
        return self.minimumSize()

    @qt_override(lambda self: QSize())
    def minimumSize(self) -> QSize:  # noqa: N802
        # The widest item on a row of its own; the height is heightForWidth's business.
        size = QSize()
        for item in self._items:
            size = size.expandedTo(item.minimumSize())
        m = self.contentsMargins()
        return size + QSize(m.left() + m.right(), m.top() + m.bottom())

    # -- placing ----------------------------------------------------------------------------

    def _arrange(self, rect: QRect, move: bool) -> int:
        """Place the items row by row in ``rect`` (when ``move``); the height they take."""
        m: QMargins = self.contentsMargins()
        area = rect.adjusted(m.left(), m.top(), -m.right(), -m.bottom())
        x, y, row_height = area.x(), area.y(), 0
        for item in self._items:
            if item.isEmpty():
                continue
            size = item.sizeHint()
            if x > area.x() and x + size.width() > area.right() + 1:
                x, y, row_height = area.x(), y + row_height + self._spacing, 0
            if move:
                item.setGeometry(QRect(QPoint(x, y), size))
            x += size.width() + self._spacing
            row_height = max(row_height, size.height())
        return y + row_height - rect.y() + m.bottom()
