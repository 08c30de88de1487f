"""The receive pane: one line per frame with every field in its colour, bad frames marked with
the expected and the actual BCC, stray bytes apart and readable as text, sent frames marked;
hovering a byte names its field, selecting a line fills the decoded table.

Bounded and cheap: rows live in a capped list model and a delegate paints only the visible
ones, so the cost of a refresh does not depend on how fast the chassis talks.  The window
calls ``pull(session)`` on its tick; the pane never reads per frame.
"""
from __future__ import annotations

import codecs
import struct
import time
from collections import OrderedDict
from dataclasses import dataclass

from PySide6.QtCore import QAbstractListModel, QEvent, QModelIndex, QPointF, QRect, QSize, Qt, Signal
from PySide6.QtGui import (QColor, QFont, QFontDatabase, QFontMetricsF, QGuiApplication,
                           QKeySequence, QPainter, QShortcut, QTextCharFormat, QTextLayout)
from PySide6.QtWidgets import (QAbstractItemView, QCheckBox, QComboBox, QHBoxLayout,
                               QHeaderView, QLabel, QPlainTextEdit, QSplitter,
                               QStackedWidget, QStyle, QStyledItemDelegate,
                               QStyleOptionViewItem, QTableView, QTableWidget,
                               QTableWidgetItem,
                               QToolButton, QToolTip, QVBoxLayout, QWidget)

from ..protocol.annotate import format_si, printable, read_fields
from ..protocol.fields import FrameSpec
from ..session import BAD, FRAME, GAP, SENT, STRAY, LogEntry, Session
from . import palette

VIEW_ROWS = 5_000  # the pane's scrollback (capture to a file for long sessions)
STRAY_ROW_BYTES = 32  # long stray runs wrap, xxd-like
LAYOUT_CACHE = 400  # laid-out rows kept: a few screens' worth
TEXT_BLOCKS = 5_000  # plain-text mode scrollback


@dataclass(frozen=True, slots=True)
class Row:
    """One painted line: an entry, or a slice of a long stray run."""
    entry: LogEntry
    lo: int
    hi: int

    @property
    def data(self) -> bytes:
        return self.entry.data[self.lo:self.hi]


_RUNS: dict[tuple[str, int], list[tuple[int, int, str]]] = {}


def _field_runs(spec: FrameSpec, length: int) -> list[tuple[int, int, str]]:
    """(first byte, last byte + 1, colour) for each field that fits ``length`` bytes."""
    key = (spec.name, length)
    runs = _RUNS.get(key)
    if runs is None:
        runs = _RUNS[key] = [(f.offset, min(f.offset + f.size, length),
                              palette.field_color_name(f))
                             for f in spec.fields if f.offset < length]
    return runs


def _field_at(spec: FrameSpec, index: int):
    for f in spec.fields:
        if index in f.span:
            return f
    return None


class LogModel(QAbstractListModel):
    """Capped rows of the traffic log."""

    def __init__(self, capacity: int = VIEW_ROWS, parent=None) -> None:
        super().__init__(parent)
        self.capacity = capacity
        self.rows: list[Row] = []

    def rowCount(self, parent=QModelIndex()) -> int:  # noqa: B008 - Qt's signature
        return 0 if parent.isValid() else len(self.rows)

    def data(self, index, role=Qt.ItemDataRole.DisplayRole):
        if not index.isValid():
            return None
        row = self.rows[index.row()]
        if role == Qt.ItemDataRole.DisplayRole:
            return row_text(row)
        if role == Qt.ItemDataRole.UserRole:
            return row
        return None

    def append(self, entries: list[LogEntry]) -> None:
        rows = []
        for e in entries:
            if e.kind == STRAY and len(e.data) > STRAY_ROW_BYTES:
                rows += [Row(e, i, min(i + STRAY_ROW_BYTES, len(e.data)))
                         for i in range(0, len(e.data), STRAY_ROW_BYTES)]
            else:
                rows.append(Row(e, 0, len(e.data)))
        if len(rows) > self.capacity:
            rows = rows[-self.capacity:]
        overflow = len(self.rows) + len(rows) - self.capacity
        if overflow > 0:
            self.beginRemoveRows(QModelIndex(), 0, overflow - 1)
            del self.rows[:overflow]
            self.endRemoveRows()
        if rows:
            first = len(self.rows)
            self.beginInsertRows(QModelIndex(), first, first + len(rows) - 1)
            self.rows.extend(rows)
            self.endInsertRows()

    def clear(self) -> None:
        self.beginResetModel()
        self.rows.clear()
        self.endResetModel()


def clock_text(t: float) -> str:
    return time.strftime("%H:%M:%S", time.localtime(t)) + f".{int(t % 1 * 1000):03d}"


def _summary(entry: LogEntry, lang: str) -> str:
    """The few values worth reading without selecting the line."""
    spec = entry.spec
    if spec is None or len(entry.data) != spec.length:
        return ""
    raws = dict(zip((f.name for f in spec.fields),
                    struct.unpack(">" + "".join(_FMT[f.kind] for f in spec.fields), entry.data)))
    parts = []
    for f in spec.value_fields:
        if f.group in ("accel", "gyro"):
            continue  # too many to read in a line; the table has them
        parts.append(f"{f.name} {format_si(f, f.si(raws[f.name]))}")
    return "  ".join(parts)


_FMT = {"const": "B", "bcc": "B", "u8": "B", "i16": "h", "u16": "H", "u32": "I"}


def row_text(row: Row, with_time: bool = True, lang: str = "en") -> str:
    """The line as plain text (copy, accessibility)."""
    e = row.entry
    stamp = clock_text(e.t) + " " if with_time else ""
    hexes = " ".join(f"{b:02X}" for b in row.data)
    if e.kind == FRAME:
        return f"{stamp}RX {hexes}  {_summary(e, lang)}".rstrip()
    if e.kind == BAD:
        return (f"{stamp}RX {hexes}  ✗ BCC 0x{e.actual:02X}, expected 0x{e.expected:02X}"
                if e.actual >= 0 else f"{stamp}RX {hexes}  ✗ bad frame")
    if e.kind == STRAY:
        return f"{stamp}?? {hexes}  |{printable(row.data)}|"
    if e.kind == SENT:
        return f"{stamp}TX {hexes}  {_summary(e, lang)}".rstrip()
    return f"{stamp}-- link lost for {e.note} s --"


class _ColourFormats(dict):
    """A text format per colour, made on first use."""

    def __missing__(self, colour: str) -> QTextCharFormat:
        fmt = QTextCharFormat()
        fmt.setForeground(QColor(colour))
        self[colour] = fmt
        return fmt


class LogDelegate(QStyledItemDelegate):
    """Paints one row: time, direction tag, coloured hex, then a short reading."""

    def __init__(self, font: QFont, parent=None) -> None:
        super().__init__(parent)
        self.font = font
        # Float metrics: an integer advance drifts by a pixel every few characters.
        self.metrics = QFontMetricsF(font)
        self.cw = self.metrics.horizontalAdvance("0")
        self.show_time = True
        self.lang = "en"
        self.tr_bad = "✗ BCC 0x{actual:02X}, expected 0x{expected:02X}"
        self.tr_gap = "link lost for {seconds} s"
        self._cache: OrderedDict[tuple, QTextLayout] = OrderedDict()
        self._formats: dict[str, QTextCharFormat] = _ColourFormats()

    def sizeHint(self, option, index) -> QSize:
        return QSize(int(self.cw * 150), int(self.metrics.height()) + 2)

    def hex_x(self) -> float:
        """Where the first hex digit starts, from the row's left edge."""
        return 4 + self.cw * ((13 if self.show_time else 0) + 3)

    def byte_at(self, row: Row, x: float) -> int | None:
        """Index (into the entry's data) of the byte under x, or None."""
        rel = x - self.hex_x()
        if rel < 0:
            return None
        i, within = divmod(rel, 3 * self.cw)
        i = int(i)
        if within >= 2 * self.cw or i >= row.hi - row.lo:
            return None
        return row.lo + i

    def runs(self, row: Row) -> list[tuple[str, str]]:
        """The row as (text, colour) runs, left to right; every character one cell wide."""
        e = row.entry
        out = []
        if self.show_time:
            out.append((clock_text(e.t) + " ", palette.TIME))
        if e.kind == GAP:
            out.append(("-- " + self.tr_gap.format(seconds=e.note) + " --", palette.GAP))
            return out
        tag = {FRAME: "RX ", BAD: "RX ", STRAY: "?? ", SENT: "TX "}[e.kind]
        out.append((tag, palette.SENT if e.kind == SENT else palette.TIME))
        data = row.data
        if e.spec is not None and e.kind in (FRAME, BAD, SENT):
            bcc_at = e.spec.bcc_index
            hexes = data.hex(" ").upper() + " "
            for lo, hi, colour in _field_runs(e.spec, len(data)):
                out.append((hexes[3 * lo:3 * hi],
                            palette.BAD if e.kind == BAD and lo == bcc_at else colour))
            if e.kind == BAD:
                out.append((" " + (self.tr_bad.format(actual=e.actual, expected=e.expected)
                                   if e.actual >= 0 else "✗"), palette.BAD))
            else:
                out.append((" " + _summary(e, self.lang), palette.DEFAULT))
        else:
            colour = palette.SENT if e.kind == SENT else palette.STRAY
            pad = 3 * max(0, STRAY_ROW_BYTES - len(data)) if e.kind == STRAY else 1
            out.append((data.hex(" ").upper() + " " * (1 + pad), colour))
            out.append(("|" + printable(data) + "|", palette.STRAY_TEXT))
        return out

    def _layout(self, row: Row) -> QTextLayout:
        """A laid-out line, cached: a row scrolls through many refreshes before it leaves the
        view, and laying it out once is what keeps a refresh cheap."""
        key = (row.entry.seq, row.lo, self.show_time, self.lang, self.tr_bad)
        layout = self._cache.get(key)
        if layout is not None:
            self._cache.move_to_end(key)
            return layout
        runs = self.runs(row)
        text = "".join(t for t, _ in runs)
        formats = []
        at = 0
        for chunk, colour in runs:
            fr = QTextLayout.FormatRange()
            fr.start, fr.length = at, len(chunk)
            fr.format = self._formats[colour]
            formats.append(fr)
            at += len(chunk)
        layout = QTextLayout(text, self.font)
        layout.setFormats(formats)
        layout.setCacheEnabled(True)
        layout.beginLayout()
        line = layout.createLine()
        line.setLineWidth(1e6)
        line.setPosition(QPointF(0, 0))
        layout.endLayout()
        self._cache[key] = layout
        if len(self._cache) > LAYOUT_CACHE:
            self._cache.popitem(last=False)
        return layout

    def paint(self, painter: QPainter, option: QStyleOptionViewItem, index) -> None:
        row: Row = index.data(Qt.ItemDataRole.UserRole)
        if row is None:
            return
        rect: QRect = option.rect
        if option.state & QStyle.StateFlag.State_Selected:
            painter.fillRect(rect, option.palette.highlight())
            painter.save()
            painter.setFont(self.font)
            painter.setPen(option.palette.highlightedText().color())
            painter.drawText(QPointF(rect.x() + 4, rect.y() + 1 + self.metrics.ascent()),
                             "".join(t for t, _ in self.runs(row)))
            painter.restore()
            return
        background = _BACKGROUND.get(row.entry.kind)
        if background is not None:
            painter.fillRect(rect, background)
        self._layout(row).draw(painter, QPointF(rect.x() + 4, rect.y() + 1))


_BACKGROUND = {SENT: QColor("#eef4fc"), BAD: QColor("#fdecec"), GAP: QColor("#fdecec")}


class ReceivePane(QWidget):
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

        self.model = LogModel(parent=self)
        self.delegate = LogDelegate(font, self)
        # A table with fixed row heights: its cost per refresh does not grow with the number
        # of rows (QListView's does, even with uniform item sizes).
        self.view = QTableView(objectName="hexView")
        self.view.setModel(self.model)
        self.view.setItemDelegate(self.delegate)
        self.view.setShowGrid(False)
        self.view.setWordWrap(False)
        self.view.horizontalHeader().hide()
        self.view.verticalHeader().hide()
        rows = self.view.verticalHeader()
        rows.setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
        rows.setDefaultSectionSize(int(self.delegate.metrics.height()) + 2)
        rows.setMinimumSectionSize(1)
        columns = self.view.horizontalHeader()
        columns.setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
        columns.setDefaultSectionSize(self.delegate.sizeHint(None, None).width())
        self.view.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.view.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.view.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAsNeeded)
        self.view.setMouseTracking(True)
        self.view.viewport().installEventFilter(self)
        self.view.selectionModel().currentChanged.connect(self._on_current)
        copy = QShortcut(QKeySequence.StandardKey.Copy, self.view)
        copy.setContext(Qt.ShortcutContext.WidgetShortcut)
        copy.activated.connect(self.copy_selection)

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
        self.view.viewport().update()

    def set_language(self, lang: str) -> None:
        """Field labels and explanations come from the field tables in this language."""
        self.lang = lang
        self.delegate.lang = lang
        self._on_current(self.view.currentIndex(), QModelIndex())
        self.view.viewport().update()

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
            bar = self.view.verticalScrollBar()
            follow = self.follow_check.isChecked() and bar.value() >= bar.maximum() - 2
            self.model.append(entries)
            if follow:
                self.view.scrollToBottom()
        else:
            self._append_text(entries)
            self.model.append(entries)  # kept, so switching back shows the frames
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
        self.model.clear()
        self.text_view.clear()
        self.table.setRowCount(0)
        self._dropped_while_paused = 0

    def copy_selection(self) -> None:
        rows = sorted(self.view.selectionModel().selectedRows(), key=lambda i: i.row())
        if not rows and self.view.currentIndex().isValid():
            rows = [self.view.currentIndex()]
        text = "\n".join(row_text(self.model.rows[i.row()], self.delegate.show_time, self.lang)
                         for i in rows)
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
        self.view.viewport().update()

    def _on_mode(self, _index: int) -> None:
        frames = self.mode_combo.currentData() == "frames"
        self.stack.setCurrentIndex(0 if frames else 1)
        self._decoder = None
        if not frames:
            self.text_view.clear()
            self._append_text([r.entry for r in self.model.rows if r.lo == 0])

    # -- hover and selection ---------------------------------------------------------------

    def eventFilter(self, obj, event) -> bool:
        if obj is self.view.viewport() and event.type() == QEvent.Type.ToolTip:
            text = self.hover_text(event.pos())
            if text:
                QToolTip.showText(event.globalPos(), text, self.view)
            else:
                QToolTip.hideText()
            return True
        return super().eventFilter(obj, event)

    def hover_text(self, pos) -> str:
        """What the byte under ``pos`` (viewport coordinates) is: field, bytes, value."""
        index = self.view.indexAt(pos)
        if not index.isValid():
            return ""
        row: Row = self.model.rows[index.row()]
        rect = self.view.visualRect(index)
        i = self.delegate.byte_at(row, pos.x() - rect.x())
        if i is None:
            return ""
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

    def _on_current(self, current, _previous) -> None:
        if not current.isValid():
            return
        row: Row = self.model.rows[current.row()]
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


__all__ = ["LogDelegate", "LogModel", "ReceivePane", "Row", "row_text"]
