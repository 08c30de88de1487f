"""The receive pane: the hex log (frames with every field in its colour, bad frames with the
expected and the actual BCC, stray bytes readable as text, sent frames marked), hover naming
a byte's field, the decoded table of the selected line, pause, clear, copy and a plain-text
mode for devices that are not chassis.

The window calls ``pull(session)`` on its tick; the pane never reads per frame.
"""
from __future__ import annotations

import codecs

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QColor, QFontDatabase, QGuiApplication
from PySide6.QtWidgets import (QAbstractItemView, QCheckBox, QComboBox, QHBoxLayout,
                               QHeaderView, QLabel, QPlainTextEdit, QSplitter, QStackedWidget,
                               QTableWidget, QTableWidgetItem, QToolButton, QVBoxLayout, QWidget)

from ..protocol.annotate import format_si, printable, read_fields
from ..session import BAD, GAP, SENT, STRAY, LogEntry, Session
from . import palette
from .hex_log import VIEW_ROWS, HexLogView, Row, _field_at, row_text
from .retranslating import Retranslating

TEXT_BLOCKS = 5_000  # plain-text mode scrollback


class ReceivePane(Retranslating, QWidget):
    """The receive side of the window."""
    entry_selected = Signal(object)  # LogEntry

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.lang = "en"
        self._seq = 0  # the next session log entry this pane has not shown
        self._paused = False
        self._dropped_while_paused = 0
        self._decoder = None
        font = QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
        self.font_ = font

        self.pause_button = QToolButton(objectName="pauseButton", checkable=True)
        self.clear_button = QToolButton(objectName="clearButton")
        self.copy_button = QToolButton(objectName="copyButton")
        self.time_check = QCheckBox(objectName="timestampCheck", checked=True)
        self.follow_check = QCheckBox(objectName="followCheck", checked=True)
        self.mode_combo = QComboBox(objectName="displayModeCombo")
        self.paused_label = QLabel(objectName="pausedLabel")
        self.paused_label.setStyleSheet("color: #b35900;")

        self.view = HexLogView(font, VIEW_ROWS, self)
        self.view.setObjectName("hexView")
        self.view.hover_text = self.hover_text
        self.view.current_changed.connect(self._on_current)
        self.view.copy_requested.connect(self.copy_selection)
        self.delegate = self.view.painter  # the row painter: metrics, hex columns

        self.text_view = QPlainTextEdit(objectName="textView", readOnly=True)
        self.text_view.setMaximumBlockCount(TEXT_BLOCKS)
        self.text_view.setFont(font)
        self.stack = QStackedWidget()
        self.stack.addWidget(self.view)
        self.stack.addWidget(self.text_view)

        self.table = QTableWidget(0, 5, objectName="decodedTable")
        self.table.verticalHeader().hide()
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.horizontalHeader().setSectionResizeMode(4, QHeaderView.ResizeMode.Stretch)
        self.table.setWordWrap(False)

        bar = QHBoxLayout()
        for w in (self.pause_button, self.clear_button, self.copy_button, self.time_check,
                  self.follow_check, self.mode_combo):
            bar.addWidget(w)
        bar.addWidget(self.paused_label, 1)
        self.splitter = QSplitter(Qt.Orientation.Vertical, objectName="receiveSplitter")
        self.splitter.addWidget(self.stack)
        self.splitter.addWidget(self.table)
        self.splitter.setStretchFactor(0, 3)
        self.splitter.setStretchFactor(1, 2)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addLayout(bar)
        layout.addWidget(self.splitter, 1)

        self.pause_button.toggled.connect(self.set_paused)
        self.clear_button.clicked.connect(self.clear)
        self.copy_button.clicked.connect(self.copy_selection)
        self.time_check.toggled.connect(self._on_time_toggled)
        self.mode_combo.currentIndexChanged.connect(self._on_mode)
        self.retranslate()

    # -- text ------------------------------------------------------------------------------

    def retranslate(self) -> None:
        self.pause_button.setText(self.tr("Resume") if self._paused else self.tr("Pause"))
        self.pause_button.setToolTip(self.tr("Pause the display; traffic is still counted "
                                             "and kept"))
        self.clear_button.setText(self.tr("Clear"))
        self.copy_button.setText(self.tr("Copy"))
        self.copy_button.setToolTip(self.tr("Copy the selected lines as text (Ctrl+C)"))
        self.time_check.setText(self.tr("Timestamps"))
        self.follow_check.setText(self.tr("Follow"))
        self.follow_check.setToolTip(self.tr("Keep the newest line in view"))
        current = max(0, self.mode_combo.currentIndex())
        self.mode_combo.blockSignals(True)
        self.mode_combo.clear()
        self.mode_combo.addItem(self.tr("WHEELTEC frames"), "frames")
        self.mode_combo.addItem(self.tr("Text (UTF-8)"), "utf-8")
        self.mode_combo.addItem(self.tr("Text (GBK)"), "gbk")
        self.mode_combo.setCurrentIndex(current)
        self.mode_combo.blockSignals(False)
        self.delegate.tr_bad = self.tr("✗ BCC 0x{actual:02X}, expected 0x{expected:02X}")
        self.delegate.tr_gap = self.tr("link lost for {seconds} s")
        self.table.setHorizontalHeaderLabels([self.tr("Field"), self.tr("Bytes"), self.tr("Raw"),
                                              self.tr("Value"), self.tr("Meaning")])
        self._update_paused_label(0)
        self.view.invalidate()

    def set_language(self, lang: str) -> None:
        """Field labels and explanations come from the field tables in this language."""
        self.lang = lang
        self.delegate.lang = lang
        current = self.view.current()
        if current is not None:
            self._on_current(current)
        self.view.invalidate()

    # -- feeding ---------------------------------------------------------------------------

    def pull(self, session: Session) -> int:
        """Show what the session logged since the last pull (nothing while paused)."""
        log = session.log
        if self._paused:
            self._update_paused_label(log.next_seq - self._seq)
            return 0
        if self._seq < log.first_seq:
            self._dropped_while_paused += log.first_seq - self._seq
        entries = log.entries_since(self._seq)
        self._seq = log.next_seq
        if not entries:
            return 0
        if self.mode_combo.currentData() == "frames":
            self.view.append(entries, follow=self.follow_check.isChecked())
        else:
            self._append_text(entries)
            self.view.append(entries, follow=False)  # kept for switching back
        return len(entries)

    def _append_text(self, entries: list[LogEntry]) -> None:
        if self._decoder is None:
            self._decoder = codecs.getincrementaldecoder(self.mode_combo.currentData())("replace")
        parts = []
        for e in entries:
            if e.kind == SENT:
                parts.append("\n→ " + self._decoder.decode(b"", final=True)
                             + e.data.decode(self.mode_combo.currentData(), "replace") + "\n")
            elif e.kind == GAP:
                parts.append(f"\n-- {self.delegate.tr_gap.format(seconds=e.note)} --\n")
            else:
                parts.append(self._decoder.decode(e.data))
        text = "".join(parts).replace("\r\n", "\n").replace("\r", "\n")
        if text:
            cursor = self.text_view.textCursor()
            cursor.movePosition(cursor.MoveOperation.End)
            cursor.insertText(text)
            if self.follow_check.isChecked():
                self.text_view.ensureCursorVisible()

    # -- actions ---------------------------------------------------------------------------

    def set_paused(self, paused: bool) -> None:
        self._paused = paused
        if self.pause_button.isChecked() != paused:
            self.pause_button.setChecked(paused)
        self.pause_button.setText(self.tr("Resume") if paused else self.tr("Pause"))
        if not paused:
            self._update_paused_label(0)

    @property
    def paused(self) -> bool:
        return self._paused

    def clear(self) -> None:
        self.view.clear()
        self.text_view.clear()
        self.table.setRowCount(0)
        self._dropped_while_paused = 0

    def copy_selection(self) -> None:
        rows = self.view.selected_rows()
        if not rows and self.view.current() is not None:
            rows = [self.view.rows[self.view.current()]]
        text = "\n".join(row_text(r, self.delegate.show_time) for r in rows)
        if text:
            QGuiApplication.clipboard().setText(text + "\n")

    def _update_paused_label(self, waiting: int) -> None:
        if self._paused:
            self.paused_label.setText(self.tr("Paused: %n new line(s) waiting", "", waiting))
        elif self._dropped_while_paused:
            self.paused_label.setText(self.tr("%n line(s) fell out of the scrollback while "
                                              "paused", "", self._dropped_while_paused))
        else:
            self.paused_label.clear()

    def _on_time_toggled(self, on: bool) -> None:
        self.delegate.show_time = on
        self.view.invalidate()

    def _on_mode(self, _index: int) -> None:
        frames = self.mode_combo.currentData() == "frames"
        self.stack.setCurrentIndex(0 if frames else 1)
        self._decoder = None
        if not frames:
            self.text_view.clear()
            self._append_text([r.entry for r in self.view.rows if r.lo == 0])

    # -- hover and selection ---------------------------------------------------------------

    def hover_text(self, pos) -> str:
        """What the byte under ``pos`` (viewport coordinates) is: field, bytes, value."""
        hit = self.view.byte_at(pos)
        if hit is None:
            return ""
        row: Row = self.view.rows[hit[0]]
        i = hit[1]
        e = row.entry
        if e.spec is None or e.kind == STRAY:
            b = e.data[i]
            shown = chr(b) if 0x20 <= b < 0x7F else "·"
            return self.tr("stray byte {offset}: 0x{value:02X} '{char}' (belongs to no frame)"
                           ).format(offset=e.offset + i, value=b, char=shown)
        f = _field_at(e.spec, i)
        if f is None:
            return ""
        if len(e.data) == e.spec.length:
            reading = next(r for r in read_fields(e.spec, e.data, self.lang) if r.field is f)
            value = format_si(f, reading.value)
            raw = f"{reading.raw} {f.raw_unit}".strip()
            note = f" ({reading.note})" if reading.note else ""
            body = f"{raw} = {value}{note}" if f.scaled else f"{reading.raw}{note}"
        else:
            body = ""
        span = f.span
        where = f"{span.start}" if len(span) == 1 else f"{span.start}–{span.stop - 1}"
        hexes = " ".join(f"{b:02X}" for b in e.data[f.offset:f.offset + f.size])
        return (f"<b>{f.label.get(self.lang)}</b> [{where}] {hexes}<br>{body}"
                f"<br><i>{f.explain.get(self.lang)}</i>")

    def _on_current(self, i: int) -> None:
        row: Row = self.view.rows[i]
        self.show_entry(row.entry)
        self.entry_selected.emit(row.entry)

    def show_entry(self, e: LogEntry) -> None:
        """Fill the decoded table: field, bytes, raw, SI value with unit, meaning."""
        table = self.table
        table.setRowCount(0)
        if e.spec is None or len(e.data) != e.spec.length:
            label = {STRAY: self.tr("stray bytes"), SENT: self.tr("sent bytes"),
                     GAP: self.tr("gap"), BAD: self.tr("bad frame")}.get(e.kind, "")
            self._table_row([label, f"{len(e.data)}", "", "", printable(e.data)], None)
            return
        for r in read_fields(e.spec, e.data, self.lang):
            f = r.field
            value = format_si(f, r.value) if f.scaled else (f"0x{r.raw:02X}" if not f.is_value
                                                            else str(r.raw))
            raw = f"{r.raw} {f.raw_unit}".strip()
            meaning = f.explain.get(self.lang) + (f" — {r.note}" if r.note else "")
            self._table_row([f.label.get(self.lang), f"{r.span_text}: {r.data.hex(' ').upper()}",
                             raw, value, meaning], palette.field_color(f),
                            bad=r.note.startswith("✗"))
        table.resizeColumnsToContents()
        table.horizontalHeader().setSectionResizeMode(4, QHeaderView.ResizeMode.Stretch)

    def _table_row(self, cells: list[str], colour: QColor | None, bad: bool = False) -> None:
        n = self.table.rowCount()
        self.table.insertRow(n)
        for col, text in enumerate(cells):
            item = QTableWidgetItem(text)
            item.setToolTip(text)
            if colour is not None and col == 0:
                item.setForeground(colour)
            if bad:
                item.setForeground(QColor(palette.BAD))
            self.table.setItem(n, col, item)


__all__ = ["ReceivePane", "Row", "row_text"]
