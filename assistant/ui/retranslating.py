"""Live language switching for the window's widgets."""
from __future__ import annotations

from PySide6.QtCore import QEvent
from .boundary import qt_override


class Retranslating:
    """Mixed in before the Qt class by a widget that has ``retranslate()``: Qt sends every
    widget a LanguageChange event when a translator is installed or removed, and the widget
    sets its texts again."""

    @qt_override()
    def changeEvent(self, event: QEvent) -> None:
        if event.type() == QEvent.Type.LanguageChange:
            self.retranslate()
        super().changeEvent(event)
