"""The receive pane: the hex log (frames with every field in its colour, bad frames with the
expected and the actual BCC, stray bytes readable as text, sent frames marked), hover naming
a byte's field, the decoded table (the newest frame live, or the selected line), pause,
clear, copy, the fields a line's reading shows, and a plain-text mode for devices that are
not chassis.

The window calls ``pull(session)`` on its tick; the pane never reads per frame.  The decoded
table's live refresh takes its turns on the window's display clock.
"""
from __future__ import annotations

import codecs

from PySide6.QtCore import QSettings, Qt, Signal
from PySide6.QtGui import QAction, QColor, QFontDatabase, QGuiApplication
from PySide6.QtWidgets import (QAbstractItemView, QCheckBox, QComboBox, QHBoxLayout,
                               QHeaderView, QLabel, QMenu, QPlainTextEdit, QSplitter,
                               QStackedWidget, QTableWidget, QTableWidgetItem, QToolButton,
                               QVBoxLayout, QWidget)

from ..link.core import LinkState
from ..protocol.annotate import clock_text, format_si, printable, read_fields, summary_groups
from ..protocol.codec import bcc
from ..protocol.fields import SUMMARY_GROUPS
from ..session import BAD, FRAME, GAP, SENT, STRAY, LogEntry, Session
from ..session.pacing import LIVE_TABLE_S
from . import palette
from .display_clock import DisplayClock
from .hex_log import VIEW_ROWS, HexLogView, Row, _field_at, row_text
from .retranslating import Retranslating

TEXT_BLOCKS = 5_000  # plain-text mode scrollback
LIVE_TABLE_MS = round(LIVE_TABLE_S * 1000)  # the decoded table's live refresh (session/pacing.py)
# A field's row of the decoded table is the same for the same bytes: the rows made are kept
# (up to this many; then made afresh), and a row whose bytes did not change is not touched.
TABLE_ROWS_KEPT = 4096
SUMMARY_KEY = "receive/summaryFields"  # QSettings: the SUMMARY_GROUPS keys a line shows


class ReceivePane(Retranslating, QWidget):
    """The receive side of the window."""
    entry_selected = Signal(object)  # LogEntry

    def __init__(self, parent: QWidget | None = None, *,
                 settings: QSettings | None = None, clock: DisplayClock | None = None) -> None:
        """``clock``: the window's display clock (a pane of its own has one of its own)."""
        super().__init__(parent)
        self.lang = "en"
        self.settings = settings
        self._seq = 0  # the next session log entry this pane has not shown
        self._paused = False
        # the lines of the last pause that fell out of the log before the pane saw them,
        # said once resumed; set by the first pull after the resume (_resumed)
        self._dropped_while_paused = 0
        self._resumed = False
        self._decoder = None
        # The decoded table: the newest frame ("live") or the selected line ("selected"),
        # and what is known of the link the shown entry came from.
        self._table_mode = "live"
        self._table_entry: LogEntry | None = None  # what the table shows
        self._newest_frame: LogEntry | None = None
        self._link_seq = 0  # the first log entry of the current link
        self._link_state: LinkState | None = None
        clock = clock if clock is not None else DisplayClock(self)
        self._live_turn = clock.add("decoded table", self._refresh_live, LIVE_TABLE_MS / 1000)
        self._live_due = False
        font = QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
        self.font_ = font

        self.pause_button = QToolButton(objectName="pauseButton", checkable=True)
        self.clear_button = QToolButton(objectName="clearButton")
        self.copy_button = QToolButton(objectName="copyButton")
        self.time_check = QCheckBox(objectName="timestampCheck", checked=True)
        self.follow_check = QCheckBox(objectName="followCheck", checked=True)
        self.mode_combo = QComboBox(objectName="displayModeCombo")
        self.fields_button = QToolButton(objectName="summaryFieldsButton")
        self.fields_button.setPopupMode(QToolButton.ToolButtonPopupMode.InstantPopup)
        self.fields_menu = QMenu(self.fields_button)
        self.fields_button.setMenu(self.fields_menu)
        self.field_actions: dict[str, QAction] = {}
        chosen = self._saved_summary_keys()
        for group in SUMMARY_GROUPS:
            action = QAction(self, checkable=True, checked=group.key in chosen)
            action.toggled.connect(self._on_summary_fields)
            self.fields_menu.addAction(action)
            self.field_actions[group.key] = action
        self.paused_label = QLabel(objectName="pausedLabel")
        self.paused_label.setStyleSheet("color: #b35900;")

        self.view = HexLogView(font, VIEW_ROWS, self)
        self.view.setObjectName("hexView")
        self.view.hover_text = self.hover_text
        self.view.current_changed.connect(self._on_current)
        self.view.copy_requested.connect(self.copy_selection)
        self.view.follow_changed.connect(self._on_view_follow)
        self.delegate = self.view.painter  # the row painter: metrics, hex columns
        self.delegate.summary_groups = summary_groups(chosen)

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
        self._table_spec = None  # the frame type whose rows the table holds (set in place)
        # What each row shows now (its cells, whether marked bad), and the rows made so far
        # for each field's bytes: a live refresh formats only the fields whose bytes are
        # new, and sets only the cells that changed, without asking the table for its
        # items' texts (all of that was ~0.7 ms a refresh, 1.5 ms in the running window).
        self._cells: dict[int, tuple[tuple[str, ...], bool]] = {}
        self._rows_made: dict[tuple, tuple[tuple[str, ...], QColor | None, bool]] = {}
        self._rows_made_for: tuple | None = None  # (frame type, language) they were made in
        self.table_caption = QLabel(objectName="decodedCaption")
        self.live_button = QToolButton(objectName="decodedLiveButton")
        self.live_button.clicked.connect(self.show_live)
        table_box = QWidget()
        table_layout = QVBoxLayout(table_box)
        table_layout.setContentsMargins(0, 2, 0, 0)
        table_layout.setSpacing(2)
        caption_bar = QHBoxLayout()
        caption_bar.addWidget(self.table_caption, 1)
        caption_bar.addWidget(self.live_button)
        table_layout.addLayout(caption_bar)
        table_layout.addWidget(self.table, 1)

        bar = QHBoxLayout()
        for w in (self.pause_button, self.clear_button, self.copy_button, self.time_check,
                  self.follow_check, self.fields_button, self.mode_combo):
            bar.addWidget(w)
        bar.addWidget(self.paused_label, 1)
        self.splitter = QSplitter(Qt.Orientation.Vertical, objectName="receiveSplitter")
        self.splitter.addWidget(self.stack)
        self.splitter.addWidget(table_box)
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
        self.follow_check.toggled.connect(self.view.set_following)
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
        self.follow_check.setToolTip(self.tr("Keep the newest line in view; scrolling up stops "
                                             "following, End or the ↓ button takes it back"))
        self.fields_button.setText(self.tr("Fields"))
        self.fields_button.setToolTip(self.tr("Which values a frame's line shows after its "
                                              "bytes (the decoded table has them all)"))
        for group in SUMMARY_GROUPS:
            self.field_actions[group.key].setText(group.label.get(self.lang))
        self.live_button.setText(self.tr("Show the newest"))
        self.live_button.setToolTip(self.tr("Show the newest frame here again, live"))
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
        self._show_table(self._table_entry, force=True)
        self.view.invalidate()

    def set_language(self, lang: str) -> None:
        """Field labels and explanations come from the field tables in this language."""
        self.lang = lang
        self.delegate.lang = lang
        for group in SUMMARY_GROUPS:
            self.field_actions[group.key].setText(group.label.get(lang))
        self._show_table(self._table_entry, force=True)
        self.view.invalidate()

    # -- feeding ---------------------------------------------------------------------------

    def behind(self, session: Session) -> bool:
        """Whether the session logged lines this pane, shown and not paused, has not shown
        yet (a pull would show them)."""
        return (not self._paused and session.log.next_seq != self._seq
                and self.isVisible())

    def pull(self, session: Session) -> int:
        """Show what the session logged since the last pull (nothing while paused)."""
        log = session.log
        if log.link_seq != self._link_seq:
            self._new_link(log.link_seq)
        if self._paused:
            self._update_paused_label(log.next_seq - self._seq)
            return 0
        if self._resumed:
            # Only a pause's: lines that outran the log between two pulls of a pane not
            # paused (a flood, the pane out of sight) are scrollback going by, not "while
            # paused".
            self._resumed = False
            self._dropped_while_paused = max(0, log.first_seq - self._seq)
            self._update_paused_label(0)
        entries = log.entries_since(self._seq)
        self._seq = log.next_seq
        if not entries:
            return 0
        if self.mode_combo.currentData() == "frames":
            self.view.append(entries)
        else:
            self._append_text(entries)
            self.view.append(entries)  # kept for switching back
        for e in reversed(entries):  # the newest frame, for the live table
            if e.kind == FRAME:
                self._newest_frame = e
                if self._table_mode == "live":
                    self._schedule_live()
                break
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
        self._resumed = not paused
        if paused:
            self._dropped_while_paused = 0  # (the last pause's count is said until this one)
        else:
            self._update_paused_label(0)
            self.view.set_following(True)  # resuming is going live again

    def _on_view_follow(self, on: bool) -> None:
        """The view stopped following (scrolled up) or took it back: the box says so."""
        if self.follow_check.isChecked() != on:
            self.follow_check.blockSignals(True)
            self.follow_check.setChecked(on)
            self.follow_check.blockSignals(False)

    # -- the fields a line shows -----------------------------------------------------------

    def _saved_summary_keys(self) -> set[str]:
        default = {g.key for g in SUMMARY_GROUPS if g.default}
        if self.settings is None:
            return default
        saved = self.settings.value(SUMMARY_KEY)
        if not isinstance(saved, str):
            return default
        return {k for k in saved.split(",") if k}

    def summary_keys(self) -> list[str]:
        """The SUMMARY_GROUPS keys a line's reading shows now, in the tables' order."""
        return [g.key for g in SUMMARY_GROUPS if self.field_actions[g.key].isChecked()]

    def set_summary_keys(self, keys) -> None:
        keys = set(keys)
        for key, action in self.field_actions.items():
            action.setChecked(key in keys)

    def _on_summary_fields(self, _on: bool = False) -> None:
        keys = self.summary_keys()
        groups = summary_groups(keys)
        if groups == self.delegate.summary_groups:
            return
        self.delegate.summary_groups = groups
        if self.settings is not None:
            self.settings.setValue(SUMMARY_KEY, ",".join(keys))
        self.view.invalidate()

    @property
    def paused(self) -> bool:
        return self._paused

    def clear(self) -> None:
        self.view.clear()
        self.text_view.clear()
        self._dropped_while_paused = 0
        self._newest_frame = None
        self._table_mode = "live"
        self._show_table(None)

    def copy_selection(self) -> None:
        rows = self.view.selected_rows()
        if not rows and self.view.current() is not None:
            rows = [self.view.rows[self.view.current()]]
        text = "\n".join(row_text(r, self.delegate.show_time, self.delegate.summary_groups)
                         for r in rows)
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
        self._table_mode = "selected"
        self._show_table(row.entry)
        self.entry_selected.emit(row.entry)

    # -- the decoded table -----------------------------------------------------------------

    def show_live(self) -> None:
        """The table shows the newest frame again, as it comes."""
        self._table_mode = "live"
        self._show_table(self._newest_frame if self._newest_from_this_link() else None)

    def set_link_state(self, state: LinkState, link_seq: int | None = None) -> None:
        """What the port is doing (and, from the session's log, where its link began): the
        table says when what it shows is not live."""
        self._link_state = state
        if link_seq is not None and link_seq != self._link_seq:
            self._new_link(link_seq)
        self._show_caption()

    def _new_link(self, link_seq: int) -> None:
        """A port was opened: the live table waits for its first frame; a selected line from
        before says it is from an earlier connection; the view follows the new traffic."""
        self._link_seq = link_seq
        if self._table_mode == "live":
            self._live_turn.stop(forget=True)  # the new link's first frame shows at once
            self._show_table(None)
        else:
            self._show_caption()
        self.view.set_following(True)

    def _newest_from_this_link(self) -> bool:
        e = self._newest_frame
        return e is not None and e.seq >= self._link_seq

    def _schedule_live(self) -> None:
        """A throttle (leading edge): the first new frame shows at once, then at most one
        refresh per LIVE_TABLE_MS however fast frames come."""
        self._live_due = True
        self._live_turn.poke()

    def set_live_period(self, seconds: float) -> None:
        """The decoded table's refresh period: the window slows it with the pane's pace on a
        stream too fast to read (LIVE_TABLE_MS at the least)."""
        self._live_turn.set_period(seconds)

    def _refresh_live(self) -> None:
        """The table's turn: the newest frame if a new one came, else no more turns until
        one comes."""
        if self._live_due and self._table_mode == "live":
            self._live_due = False
            self._show_table(self._newest_frame)
        else:
            self._live_turn.stop()

    def show_entry(self, e: LogEntry) -> None:
        """Fill the decoded table with one line: field, bytes, raw, SI value, meaning."""
        self._table_mode = "selected"
        self._show_table(e)

    def _show_table(self, e: LogEntry | None, force: bool = False) -> None:
        self._table_entry = e
        self._show_caption()
        table = self.table
        if e is None:
            self._clear_rows()
            self._table_spec = None
            return
        if e.spec is None or len(e.data) != e.spec.length:
            label = {STRAY: self.tr("stray bytes"), SENT: self.tr("sent bytes"),
                     GAP: self.tr("gap"), BAD: self.tr("bad frame")}.get(e.kind, "")
            self._clear_rows()
            self._table_spec = None
            self._set_row(0, [label, f"{len(e.data)}", "", "", printable(e.data)], None)
            return
        # Frame after frame of one type: the same rows with new texts (no items made, no
        # columns measured again) — the live table refreshes a few times a second.
        same = self._table_spec is e.spec and table.rowCount() == len(e.spec.fields)
        if not same:
            self._clear_rows()
        spec, data = e.spec, e.data
        made = self._rows_made
        if self._rows_made_for != (spec, self.lang) or len(made) > TABLE_ROWS_KEPT:
            made.clear()
            self._rows_made_for = (spec, self.lang)
        # A row is its field's bytes, but the checksum's row also says what was expected.
        expected = bcc(data[:spec.bcc_index])
        readings = None
        for n, f in enumerate(spec.fields):
            key = (n, data[f.offset:f.offset + f.size], expected if f.kind == "bcc" else None)
            row = made.get(key)
            if row is None:
                if readings is None:
                    readings = read_fields(spec, data, self.lang)
                row = made[key] = self._field_row(readings[n])
            self._set_row(n, *row)
        if not same or force:
            self._table_spec = e.spec
            table.resizeColumnsToContents()
            table.horizontalHeader().setSectionResizeMode(4, QHeaderView.ResizeMode.Stretch)

    def _field_row(self, r) -> tuple[tuple[str, ...], QColor | None, bool]:
        """A field's row of the decoded table: (cells, colour, marked bad)."""
        f = r.field
        value = format_si(f, r.value) if f.scaled else (f"0x{r.raw:02X}" if not f.is_value
                                                        else str(r.raw))
        raw = f"{r.raw} {f.raw_unit}".strip()
        meaning = f.explain.get(self.lang) + (f" — {r.note}" if r.note else "")
        return ((f.label.get(self.lang), f"{r.span_text}: {r.data.hex(' ').upper()}", raw, value,
                 meaning), palette.field_color(f), r.note.startswith("✗"))

    def _show_caption(self) -> None:
        """Say which line the table shows, from when and where, and whether it is live."""
        e, live = self._table_entry, self._table_mode == "live"
        self.live_button.setVisible(not live)
        if e is None:
            self.table_caption.setText(self.tr("Newest frame, live: waiting for a frame")
                                       if live else "")
            self.table_caption.setToolTip("")
            self.table_caption.setStyleSheet("")
            return
        where = (self.tr("{time}, TX byte {offset}") if e.kind == SENT
                 else self.tr("{time}, RX byte {offset}")).format(time=clock_text(e.t),
                                                                   offset=e.offset)
        stale = ""
        if e.seq < self._link_seq:
            stale = self.tr("from an earlier connection")
        elif self._link_state == LinkState.CLOSED:
            stale = self.tr("the port is closed")
        elif self._link_state in (LinkState.LOST, LinkState.RECONNECTING):
            stale = self.tr("the link is lost")
        tip = ""
        if not live:
            text = self.tr("Selected line: {where}").format(where=where)
        elif stale:
            text = self.tr("Last frame: {where}").format(where=where)
        else:
            # The same words frame after frame, the time and place in the tool tip: a label
            # with a new text lays the window out again, which at a few refreshes a second
            # cost more than the rest of the pane.
            text = self.tr("Newest frame, live")
            tip = where
        if stale:
            text = f"{text} — {stale}"
        if self.table_caption.text() != text:
            self.table_caption.setText(text)
            self.table_caption.setStyleSheet("color: #b35900;" if stale else "")
        self.table_caption.setToolTip(tip or text)

    def _clear_rows(self) -> None:
        self.table.setRowCount(0)
        self._cells.clear()

    def _set_row(self, n: int, cells, colour: QColor | None, bad: bool = False) -> None:
        """Row ``n`` of the table holds ``cells``: made when new, else only the texts that
        changed are set (the Meaning column, cut to its width, also as the tool tip)."""
        table = self.table
        cells = tuple(cells)
        before = self._cells.get(n)
        if before == (cells, bad):
            return  # as it is shown
        self._cells[n] = (cells, bad)
        if n >= table.rowCount():
            table.insertRow(n)
        for col, text in enumerate(cells):
            if before is not None and before[1] == bad and before[0][col] == text:
                continue
            item = table.item(n, col)
            if item is None:
                item = QTableWidgetItem(text)
                item.setToolTip(text)
                if bad:
                    item.setForeground(QColor(palette.BAD))
                elif colour is not None and col == 0:
                    item.setForeground(colour)
                item.setData(Qt.ItemDataRole.UserRole, bad)
                table.setItem(n, col, item)
                continue
            if item.text() != text:
                item.setText(text)
                item.setToolTip(text)
            if item.data(Qt.ItemDataRole.UserRole) != bad:  # a checksum turned bad or good
                item.setData(Qt.ItemDataRole.UserRole, bad)
                item.setForeground(QColor(palette.BAD) if bad else
                                   colour if colour is not None and col == 0 else
                                   table.palette().text().color())


__all__ = ["ReceivePane", "Row", "row_text"]
