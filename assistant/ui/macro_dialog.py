"""The macro dialog: a macro's name, what it sends (a WHEELTEC frame, raw hex or text, read
as the send box reads it, the bytes shown with their BCC) and its repeat period.  "Save as
macro…" opens it with the box's entry, a macro's "Edit…" with the macro's."""
from __future__ import annotations

from PySide6.QtCore import QCoreApplication
from PySide6.QtGui import QFontDatabase
from PySide6.QtWidgets import (QComboBox, QDialog, QDialogButtonBox, QFormLayout, QLabel,
                               QLineEdit, QSpinBox, QVBoxLayout, QWidget)

from ..messages import as_text
from ..protocol.compose import ComposeError, SendEntry, SendMode, compose
from ..protocol.hextext import format_hex
from ..session.macros import MAX_NAME, MAX_PERIOD_MS, Macro, MacroError
from .palette import BAD


class MacroDialog(QDialog):
    def __init__(self, parent: QWidget | None, macro: Macro, *, title: str) -> None:
        super().__init__(parent)
        self.setObjectName("macroDialog")
        self.setWindowTitle(title)
        self._entry = macro.entry  # its line ending and encoding are kept as they are
        fixed = QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
        self.name_edit = QLineEdit(macro.name, objectName="macroName")
        self.name_edit.setMaxLength(MAX_NAME)
        self.mode_combo = QComboBox(objectName="macroMode")
        for text, mode in ((self.tr("WHEELTEC frame (auto BCC)"), SendMode.FRAME),
                           (self.tr("Raw hex"), SendMode.HEX), (self.tr("Text"), SendMode.TEXT)):
            self.mode_combo.addItem(text, mode)
        self.mode_combo.setCurrentIndex(self.mode_combo.findData(macro.entry.mode))
        self.text_edit = QLineEdit(macro.entry.text, objectName="macroText")
        self.text_edit.setFont(fixed)
        self.text_edit.setMinimumWidth(360)
        self.bytes_label = QLabel(objectName="macroBytes")
        self.bytes_label.setFont(fixed)
        self.period = QSpinBox(objectName="macroPeriod")
        self.period.setRange(0, MAX_PERIOD_MS)
        self.period.setSingleStep(10)
        self.period.setValue(macro.period_ms)
        self.period.setSuffix(self.tr(" ms"))
        self.period.setSpecialValueText(self.tr("no: once per click"))
        self.period.setToolTip(self.tr("Sent again at this interval from a click until you "
                                       "click it again, STOP, Space or Esc"))
        self.error = QLabel(objectName="macroError", wordWrap=True)
        self.error.setStyleSheet(f"color: {BAD};")
        form = QFormLayout()
        form.addRow(self.tr("Name:"), self.name_edit)
        form.addRow(self.tr("Sends:"), self.mode_combo)
        form.addRow("", self.text_edit)
        form.addRow(self.tr("Bytes:"), self.bytes_label)
        form.addRow(self.tr("Repeat every:"), self.period)
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok
                                        | QDialogButtonBox.StandardButton.Cancel)
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        layout.addLayout(form)
        layout.addWidget(self.error)
        layout.addWidget(self.buttons)
        self.text_edit.textChanged.connect(self._show_bytes)
        self.mode_combo.currentIndexChanged.connect(self._show_bytes)
        self.result_macro: Macro | None = None
        self._show_bytes()

    def entry(self) -> SendEntry:
        mode = self.mode_combo.currentData()
        if mode is SendMode.TEXT:
            return SendEntry(mode, self.text_edit.text(), self._entry.ending, self._entry.encoding)
        return SendEntry(mode, self.text_edit.text())

    def _show_bytes(self) -> None:
        try:
            comp = compose(self.entry())
            self.bytes_label.setText(format_hex(comp.data[:32]) + (" …" if len(comp.data) > 32
                                                                   else ""))
        except ComposeError as e:
            self.bytes_label.setText("✗ " + as_text(e.message, QCoreApplication.translate))

    def macro(self) -> Macro:
        """What the dialog says; MacroError or ComposeError when it cannot be a macro."""
        macro = Macro(self.name_edit.text(), self.entry(), self.period.value())
        macro.composition()
        return macro

    def accept(self) -> None:
        try:
            self.result_macro = self.macro()
        except (MacroError, ComposeError) as e:
            message = e.message if isinstance(e, ComposeError) else e.args[0]
            self.error.setText(as_text(message, QCoreApplication.translate))
            return
        super().accept()
