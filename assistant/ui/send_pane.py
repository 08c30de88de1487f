"""The send box: type a command frame, raw hex or text, see the exact bytes that will go out,
send them once, every N ms, from history or from a quick-send button, with a delay between
characters if asked (CuteCom's "char delay"), or send a file's raw bytes in chunks.

The pane never touches a port: it emits ``send_requested(bytes)`` and the window hands the
bytes to the link.  What goes out and when (the entry composed once, the repeat and what ends
it, a file's pieces, Stop before the zero) is ``session/send_stream.py``'s: the pane lays out
the widgets, runs the two timers the stream asks for, forwards intents and says what the
stream reports.  Everything here runs in the GUI thread.
"""
from __future__ import annotations

import os
from typing import Callable

from PySide6.QtCore import (QCoreApplication, QPoint, QSettings, QSignalBlocker,
                            Qt, QTimer, Signal, Slot)
from PySide6.QtGui import QAction, QColor, QFontDatabase, QPalette
from PySide6.QtWidgets import (QCheckBox, QComboBox, QFileDialog, QHBoxLayout, QInputDialog,
                               QLabel, QLineEdit, QMenu, QProgressBar, QPushButton, QSizePolicy,
                               QSpinBox, QStackedWidget, QToolBar, QToolButton, QVBoxLayout,
                               QWidget)

from ..protocol.compose import (ENCODINGS, ComposeError, Composition, LineEnding, SendEntry,
                                SendMode, compose)
from ..messages import as_text
from ..protocol.hextext import format_hex
from ..session.macros import Macro, MacroError, load_macros, moved, put, removed, renamed
from ..session.outgoing import MAX_CHARACTER_DELAY_MS, Outgoing, StopCause, Transmission
from ..session.send_stream import MIN_INTERVAL_MS, Ended, Note, Report, SendStream
from .palette import BAD, SENT
from .retranslating import Retranslating
from .translation import system_language

HISTORY_LIMIT = 50
PREVIEW_BYTES = 48  # more than this is elided in the preview: the line must stay one line

SETTINGS_GROUP = "sendPane"
HISTORY_KEY = "history"  # array of {mode, text, ending, encoding}
QUICK_SENDS_KEY = "quickSends"  # array of {name, mode, text, ending, encoding}
_ENTRY_KEYS = ("mode", "text", "ending", "encoding")
CHARACTER_DELAY_KEY = "characterDelayMs"
# A file is read whole before it is sent; past this it is surely not meant for a chassis.
MAX_FILE_BYTES = 16 * 1024 * 1024


class SendPane(Retranslating, QWidget):
    """The send box of the window.  Connect ``send_requested`` to the link and call
    ``set_link_open`` whenever the link opens or closes."""

    send_requested = Signal(bytes)

    def __init__(self, settings: QSettings | None = None, parent: QWidget | None = None, *,
                 outgoing: Outgoing | None = None) -> None:
        super().__init__(parent)
        self._settings = settings if settings is not None else QSettings()
        # Shared with the drive panel in the window: what goes out, and what Stop ends.
        self.outgoing = outgoing if outgoing is not None else Outgoing()
        # What goes out and when; it ends its streams on Outgoing.stop, before the zero.
        self.stream = SendStream(self.outgoing, self.send_requested.emit, self._remember)
        self.stream.subscribe(self._on_report)
        self._synced: tuple | None = None  # the stream's state the widgets last showed
        self._repeat_serial = 0  # the repeat the timer runs for
        self._stop_said = False  # the status line says what a stop just ended
        self._pieces = QTimer(self)
        self._pieces.setTimerType(Qt.TimerType.PreciseTimer)
        self._pieces.timeout.connect(self._piece_tick)
        self._lang = system_language()  # until the window says which language it shows
        self._history: list[tuple[SendEntry, bytes]] = []  # most recent first, distinct bytes
        self._quick_sends: list[Macro] = []  # the user's macros, in their order
        self.macro_dialog = None  # the open "Save as macro…" or "Edit…" dialog
        self._showing_port_hint = False
        self._repeat = QTimer(self)
        self._repeat.setTimerType(Qt.TimerType.PreciseTimer)  # 10 ms must mean about 10 ms
        self._repeat.timeout.connect(self._repeat_tick)
        self._build()
        self.stream.set_interval(self.repeat_interval.value())
        self.stream.character_delay_ms = self.character_delay.value()
        self._history = self._load_history()
        self._quick_sends = self._load_quick_sends()
        self._rebuild_history()
        self._rebuild_quick_bar()
        self._on_mode_changed()
        self._say(self.tr("Open a port first."))
        self._showing_port_hint = True
        self.retranslate()

    def retranslate(self) -> None:
        """Every text in the current language (also on Qt's LanguageChange)."""
        for i, text in enumerate((self.tr("WHEELTEC frame (auto BCC)"), self.tr("Raw hex"),
                                  self.tr("Text"))):
            self.mode_combo.setItemText(i, text)
        self.mode_combo.setToolTip(self.tr(
            "WHEELTEC frame: type the 9 bytes of a command frame, the BCC and the 7D tail are "
            "added (or type all 11 and they are checked).\nRaw hex: any bytes, sent as typed.\n"
            "Text: characters with a line ending."))
        self.ending_combo.setItemText(0, self.tr("No line ending"))
        self.send_button.setText(self.tr("Send"))
        self.repeat_check.setText(self.tr("Send every"))
        self.repeat_interval.setSuffix(self.tr(" ms"))
        self.history_combo.setToolTip(self.tr(
            "The last {limit} distinct payloads sent; pick one to put it back in the box").format(
            limit=HISTORY_LIMIT))
        self.save_button.setText(self.tr("Save as macro…"))
        self.save_button.setToolTip(self.tr("Save the entry as a macro: a quick-send button, "
                                            "sent once or again every N ms (right-click a "
                                            "macro to edit, rename, move or remove it)"))
        self.history_label.setText(self.tr("History"))
        self.quick_label.setText(self.tr("Quick send"))
        self.delay_label.setText(self.tr("Delay between bytes:"))
        self.character_delay.setSuffix(self.tr(" ms"))
        self.character_delay.setSpecialValueText(self.tr("none"))
        self.character_delay.setToolTip(self.tr(
            "Wait this long between bytes (as CuteCom's char delay), for a receiver that "
            "cannot take bytes back to back. 0: the bytes go out together."))
        self.file_button.setText(self.tr("Send file…"))
        self.file_button.setToolTip(self.tr(
            "Send a file's bytes exactly as they are, in chunks paced to the line; STOP, "
            "Space or Esc ends it"))
        self.cancel_button.setText(self.tr("Cancel"))
        self._rebuild_history()
        # The preset buttons are renamed in place: rebuilding them would delete actions that
        # may be in the middle of being triggered (a first show sends LanguageChange too).
        names = dict(zip(("quickSendStop", "quickSendManualExample"),
                         (name for name, _ in self._presets())))
        for action in self.quick_bar.actions():
            if action.objectName() in names:
                action.setText(names[action.objectName()])
        self._retip_quick_bar()
        self._on_mode_changed()
        if getattr(self, "_status_make", None) is not None:  # the status line, said again
            stop_said, hint = self._stop_said, self._showing_port_hint
            self._say(self._status_make, bad=self.status.styleSheet() == f"color: {BAD};")
            self._stop_said, self._showing_port_hint = stop_said, hint
        if self._showing_port_hint:
            self._say(self.tr("Open a port first."))
            self._showing_port_hint = True  # _say forgets it; it is still the hint

    # -- building ---------------------------------------------------------------------------

    def _build(self) -> None:
        fixed = QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
        self._muted = _mix(self.palette().color(QPalette.ColorRole.WindowText),
                           self.palette().color(QPalette.ColorRole.Window), 0.45)

        self.mode_combo = QComboBox(objectName="modeCombo")
        for text, mode in ((self.tr("WHEELTEC frame (auto BCC)"), SendMode.FRAME),
                           (self.tr("Raw hex"), SendMode.HEX), (self.tr("Text"), SendMode.TEXT)):
            self.mode_combo.addItem(text, mode)
        self.mode_combo.setToolTip(self.tr(
            "WHEELTEC frame: type the 9 bytes of a command frame, the BCC and the 7D tail are "
            "added (or type all 11 and they are checked).\nRaw hex: any bytes, sent as typed.\n"
            "Text: characters with a line ending."))

        self.input = QLineEdit(objectName="hexInput")
        self.input.setFont(fixed)
        self.input.setClearButtonEnabled(True)

        self.ending_combo = QComboBox(objectName="lineEndingCombo")
        for text, ending in ((self.tr("No line ending"), LineEnding.NONE),
                             ("LF \\n", LineEnding.LF), ("CR \\r", LineEnding.CR),
                             ("CRLF \\r\\n", LineEnding.CRLF)):
            self.ending_combo.addItem(text, ending)
        self.encoding_combo = QComboBox(objectName="encodingCombo")
        for encoding in ENCODINGS:
            self.encoding_combo.addItem(encoding.upper(), encoding)

        self.send_button = QPushButton(self.tr("Send"), objectName="sendButton")
        self.send_button.setDefault(False)
        self.send_button.setAutoDefault(False)  # Enter belongs to the input line

        self.preview = QLabel(objectName="preview")
        self.preview.setFont(fixed)
        self.preview.setTextFormat(Qt.TextFormat.RichText)
        self.preview.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.preview.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)

        # The meaning and the error share one line, so the pane does not jump as one replaces
        # the other while the person types.
        self.meaning = QLabel(objectName="meaning")
        self.meaning.setStyleSheet(f"color: {self._muted};")
        self.error_label = QLabel(objectName="errorLabel")
        self.error_label.setStyleSheet(f"color: {BAD};")
        for label in (self.meaning, self.error_label):
            label.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Preferred)
        self.detail = QStackedWidget(objectName="detail")
        self.detail.addWidget(self.meaning)
        self.detail.addWidget(self.error_label)
        self.detail.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Maximum)

        self.repeat_check = QCheckBox(self.tr("Send every"), objectName="repeatCheck")
        self.repeat_interval = QSpinBox(objectName="repeatInterval")
        self.repeat_interval.setRange(MIN_INTERVAL_MS, 3_600_000)
        self.repeat_interval.setValue(100)
        self.repeat_interval.setSuffix(self.tr(" ms"))
        self.repeat_interval.setAccelerated(True)
        self.status = QLabel(objectName="sendStatus")
        self.status.setStyleSheet(f"color: {self._muted};")

        self.history_combo = QComboBox(objectName="historyCombo")
        self.history_combo.setSizeAdjustPolicy(
            QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.history_combo.setMinimumContentsLength(20)
        self.history_combo.setFont(fixed)
        self.history_combo.setToolTip(self.tr(
            "The last {limit} distinct payloads sent; pick one to put it back in the box").format(
            limit=HISTORY_LIMIT))

        self.quick_bar = QToolBar(objectName="quickSendBar")
        self.quick_bar.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextOnly)
        self.quick_bar.setContentsMargins(0, 0, 0, 0)
        self.save_button = QToolButton(objectName="saveQuickSendButton")

        top = QHBoxLayout()
        top.addWidget(self.mode_combo)
        top.addWidget(self.input, 1)
        top.addWidget(self.ending_combo)
        top.addWidget(self.encoding_combo)
        top.addWidget(self.send_button)
        repeat = QHBoxLayout()
        repeat.addWidget(self.repeat_check)
        repeat.addWidget(self.repeat_interval)
        repeat.addWidget(self.status, 1)
        self.history_label = QLabel()
        repeat.addWidget(self.history_label)
        repeat.addWidget(self.history_combo, 2)
        self.delay_label = QLabel()
        self.character_delay = QSpinBox(objectName="characterDelay")
        self.character_delay.setRange(0, MAX_CHARACTER_DELAY_MS)
        self.character_delay.setValue(self._load_character_delay())
        self.file_button = QPushButton(objectName="sendFileButton")
        self.file_button.setAutoDefault(False)
        self.progress = QProgressBar(objectName="fileProgress")
        self.progress.setRange(0, 1000)
        self.progress.setTextVisible(True)
        self.cancel_button = QPushButton(objectName="cancelSendButton")
        self.cancel_button.setAutoDefault(False)
        # Always there, enabled while something goes out: the row does not jump.
        self.progress.setEnabled(False)
        self.cancel_button.setEnabled(False)
        paced = QHBoxLayout()
        paced.addWidget(self.delay_label)
        paced.addWidget(self.character_delay)
        paced.addSpacing(12)
        paced.addWidget(self.file_button)
        paced.addWidget(self.progress, 1)
        paced.addWidget(self.cancel_button)
        quick = QHBoxLayout()
        self.quick_label = QLabel()
        quick.addWidget(self.quick_label)
        quick.addWidget(self.quick_bar, 1)
        quick.addWidget(self.save_button)
        outer = QVBoxLayout(self)
        outer.setContentsMargins(4, 4, 4, 4)
        outer.setSpacing(3)
        outer.addLayout(top)
        outer.addWidget(self.preview)
        outer.addWidget(self.detail)
        outer.addLayout(repeat)
        outer.addLayout(paced)
        outer.addLayout(quick)
        outer.addStretch(1)  # in a tall splitter slot the rows stay together at the top

        self.mode_combo.currentIndexChanged.connect(self._on_mode_changed)
        self.ending_combo.currentIndexChanged.connect(self._refresh)
        self.encoding_combo.currentIndexChanged.connect(self._refresh)
        self.input.textChanged.connect(self._refresh)
        self.input.returnPressed.connect(self.send)
        self.send_button.clicked.connect(self.send)
        self.repeat_check.toggled.connect(self._on_repeat_toggled)
        self.repeat_interval.valueChanged.connect(self._on_interval_changed)
        self.history_combo.activated.connect(self._on_history_picked)
        self.save_button.clicked.connect(self._ask_macro)
        self.character_delay.valueChanged.connect(self._on_character_delay_changed)
        self.file_button.clicked.connect(self._ask_file)
        self.cancel_button.clicked.connect(self._cancel)

    # -- the public face --------------------------------------------------------------------

    @Slot(bool)
    def set_link_open(self, is_open: bool) -> None:
        """Sending needs an open link; closing it also stops the repeat.  Calling it again
        with the same state changes nothing (the window calls it on every status change)."""
        if is_open == self.stream.link_open:
            return
        stop_said, self._stop_said = self._stop_said, False
        if self.stream.set_link_open(is_open):
            pass  # what ended is said
        elif not is_open and stop_said:
            pass  # what the stop ended stays said; the buttons' tips say to open a port
        elif not is_open:
            self._say(self.tr("Open a port first."))
            self._showing_port_hint = True
        elif self._showing_port_hint:
            self._say("")
        self._sync()

    def show_refused(self, text: str) -> None:
        """What the port refused to take (a replayed capture takes no bytes): said in red on
        the status line, so nothing typed is dropped without a word."""
        self._say(text, bad=True)

    def set_language(self, lang: str) -> None:
        """'en' or 'zh': the language of the decoded meaning, which comes from the field table."""
        self._lang = lang
        self._refresh()
        self._retip_quick_bar()

    def entry(self) -> SendEntry:
        """What is in the box, and how it is read."""
        mode: SendMode = self.mode_combo.currentData()
        if mode is SendMode.TEXT:
            return SendEntry(mode, self.input.text(), self.ending_combo.currentData(),
                             self.encoding_combo.currentData())
        return SendEntry(mode, self.input.text())

    def set_entry(self, entry: SendEntry) -> None:
        """Put ``entry`` in the box, in its mode."""
        # One refresh for the whole change: a half-set entry (new mode, old text) must not
        # stop a running repeat.
        with QSignalBlocker(self.mode_combo), QSignalBlocker(self.input), \
                QSignalBlocker(self.ending_combo), QSignalBlocker(self.encoding_combo):
            if entry.mode is SendMode.TEXT:
                self.ending_combo.setCurrentIndex(self.ending_combo.findData(entry.ending))
                self.encoding_combo.setCurrentIndex(self.encoding_combo.findData(entry.encoding))
            self.mode_combo.setCurrentIndex(self.mode_combo.findData(entry.mode))
            self.input.setText(entry.text)
        self._on_mode_changed()

    def composition(self) -> Composition | None:
        """The bytes the box would send, or None while the entry is invalid."""
        return self.stream.composition

    def error(self) -> ComposeError | None:
        return self.stream.error

    @Slot()
    def send(self) -> bool:
        """Send the entry once, if it is valid, the link is open and no file is going out; with
        "Send every" ticked, start sending it at that interval (the first one now)."""
        sent = self.stream.send()
        self._sync()
        return sent

    def set_baud(self, baud: int) -> None:
        """The line's baud rate: a file is paced to what it carries."""
        self.stream.baud = max(1, int(baud))

    def character_delay_ms(self) -> int:
        return self.character_delay.value()

    def send_file(self, path: str) -> bool:
        """Send the raw bytes of the file at ``path`` in chunks (progress below the box,
        Cancel or Stop ends it).  A file that cannot be read is said so, and nothing is sent."""
        name = os.path.basename(path) or path
        sent = self.stream.send_file(name, lambda: self._read_file(path, name))
        self._sync()
        return sent

    def _read_file(self, path: str, name: str) -> bytes | None:
        """The file's bytes, or None with the reason said."""
        try:
            size = os.path.getsize(path)
            if size > MAX_FILE_BYTES:
                self._say(lambda: self.tr("{name} is {size} MB: files up to {limit} MB can be sent.")
                          .format(name=name, size=round(size / 2**20, 1),
                                  limit=MAX_FILE_BYTES // 2**20), bad=True)
                return None
            with open(path, "rb") as f:
                data = f.read(MAX_FILE_BYTES + 1)
        except OSError as e:
            reason = e.strerror or str(e)  # (e is gone once the except block ends)
            self._say(lambda: self.tr("Cannot read {name}: {reason}").format(
                name=name, reason=reason), bad=True)
            return None
        if not data:
            self._say(lambda: self.tr("{name} is empty: nothing was sent.").format(name=name), bad=True)
            return None
        return data

    def transmission(self) -> Transmission | None:
        """The file or paced entry going out now, or None."""
        return self.stream.transmission

    def history(self) -> list[SendEntry]:
        """The entries sent, most recent first, one per distinct payload."""
        return [entry for entry, _ in self._history]

    def quick_sends(self) -> list[tuple[str, SendEntry]]:
        """Every quick-send button, presets first."""
        return self._presets() + [(m.name, m.entry) for m in self._quick_sends]

    def macros(self) -> list[Macro]:
        """The user's macros, in their order on the bar."""
        return list(self._quick_sends)

    def set_macros(self, macros: list[Macro]) -> None:
        """Replace every macro (a session loaded); a repeating one that runs is stopped."""
        self.stream.end_macro(Ended.REPLACED)
        self._quick_sends = list(macros)
        self._store_quick_sends()
        self._rebuild_quick_bar()

    def set_history(self, entries: list[SendEntry]) -> None:
        """Replace the history (a session loaded), most recent first."""
        history: list[tuple[SendEntry, bytes]] = []
        for entry in entries:
            data = _payload_or_none(entry)
            if data is not None and all(d != data for _, d in history):
                history.append((entry, data))
        self._history = history[:HISTORY_LIMIT]
        self._store(HISTORY_KEY, [e.to_strings() for e, _ in self._history])
        self._rebuild_history()

    def save_macro(self, macro: Macro, replacing: str | None = None) -> None:
        """Keep ``macro`` (in the place of ``replacing``, or of one of its name, else last);
        MacroError when its name is another macro's."""
        self._quick_sends = put(self._quick_sends, macro, replacing)
        self.stream.end_macro(Ended.MACRO_CHANGED, (macro.name, replacing))
        self._store_quick_sends()
        self._rebuild_quick_bar()

    def rename_macro(self, old: str, new: str) -> None:
        self._quick_sends = renamed(self._quick_sends, old, new)
        self.stream.rename_macro(old, next(m for m in self._quick_sends if m.name == new.strip()))
        self._store_quick_sends()
        self._rebuild_quick_bar()

    def move_macro(self, name: str, step: int) -> None:
        self._quick_sends = moved(self._quick_sends, name, step)
        self._store_quick_sends()
        self._rebuild_quick_bar()

    def send_macro(self, name: str) -> bool:
        """A click on a macro: sent once; or, for one that repeats, its repeat started (or,
        if it is the one repeating, stopped)."""
        macro = next((m for m in self._quick_sends if m.name == name), None)
        if macro is None:
            raise KeyError(name)
        sent = self.stream.click_macro(macro)
        self._sync()
        self._rebuild_macro_checks()  # a click toggles a refused macro's button by itself
        return sent

    def repeating_macro(self) -> str | None:
        """The name of the macro whose repeat runs, or None."""
        return self.stream.macro_name

    def quick_send(self, name: str) -> bool:
        """Send the quick-send called ``name`` at once, if the link is open."""
        for label, entry in self.quick_sends():
            if label == name:
                return self._send_entry(entry)
        raise KeyError(name)

    def save_quick_send(self, name: str, period_ms: int = 0) -> bool:
        """Keep the entry in the box as a macro (sent once, or every ``period_ms``); a saved
        one of the same name is replaced.  Only a valid, non-empty entry can be saved."""
        if self.stream.composition is None or self.stream.composition.empty:
            return False
        try:
            self.save_macro(Macro(name, self.entry(), period_ms))
        except MacroError:
            return False
        return True

    def remove_quick_send(self, name: str) -> None:
        """Forget a saved macro (presets cannot be removed)."""
        self.stream.end_macro(Ended.REPLACED, (name,))
        self._quick_sends = removed(self._quick_sends, name)
        self._store_quick_sends()
        self._rebuild_quick_bar()

    # -- reading the box --------------------------------------------------------------------

    def _presets(self) -> list[tuple[str, SendEntry]]:
        return [(self.tr("Stop"), SendEntry(SendMode.FRAME, "7B 00 00 00 00 00 00 00 00 7B 7D")),
                (self.tr("vx 100 mm/s (manual example)"),
                 SendEntry(SendMode.FRAME, "7B 00 00 00 64 00 00 00 00 1F 7D"))]

    @Slot()
    def _on_mode_changed(self) -> None:
        mode = self.mode_combo.currentData()
        is_text = mode is SendMode.TEXT
        self.ending_combo.setVisible(is_text)
        self.encoding_combo.setVisible(is_text)
        self.input.setPlaceholderText({
            SendMode.FRAME: self.tr("7B 00 00 00 64 00 00 00 00   (9 bytes: BCC and 7D are added)"),
            SendMode.HEX: self.tr("any bytes, e.g. 7B 00 00 00 00 00 00 00 00 7B 7D"),
            SendMode.TEXT: self.tr("text to send"),
        }[mode])
        self._refresh()

    @Slot()
    def _refresh(self) -> None:
        """Re-read the box: preview, meaning or error, and what may be sent."""
        entry = self.entry()
        self.stream.set_entry(entry)  # composed if it changed; a repeat of it ends if invalid
        comp, error = self.stream.composition, self.stream.error
        if comp is None:
            self.preview.setText(self._marked_entry(entry.text, error))
            message = as_text(error.message, QCoreApplication.translate)
            self.error_label.setText(message)
            self.error_label.setToolTip(message)  # the line may be cut short
            self.detail.setCurrentWidget(self.error_label)
        elif comp.empty:
            nothing = self.tr("nothing to send")  # outside the f-string, where lupdate sees it
            self.preview.setText(f'<span style="color:{self._muted}">{nothing}</span>')
            self.meaning.setText("")
            self.detail.setCurrentWidget(self.meaning)
        else:
            self.preview.setText(self._bytes_html(comp))
            self.meaning.setText(comp.describe(self._lang) or self._plain_meaning(entry, comp))
            self.detail.setCurrentWidget(self.meaning)
        self.preview.setToolTip(format_hex(comp.data) if comp is not None else "")
        self._sync(force=True)

    def _update_controls(self) -> None:
        comp = self.stream.composition
        link_open = self.stream.link_open
        valid = comp is not None and not comp.empty
        can_send = valid and link_open
        if not link_open:
            why = self.tr("Open a port first.")
        elif comp is None:
            why = self.tr("The entry is not valid: nothing can be sent.")
        elif comp.empty:
            why = self.tr("Type something to send.")
        else:
            why = self.tr("Send these {bytes} (Enter)").format(bytes=self._bytes(len(comp.data)))
        self.send_button.setEnabled(can_send)
        self.send_button.setToolTip(why)
        # Checked-and-disabled cannot happen: invalid entries and a closed link stop it first.
        self.repeat_check.setEnabled(can_send or self.repeat_check.isChecked())
        self.repeat_check.setToolTip(why if not can_send else self.tr(
            "Ticked, Send sends the entry again and again at this interval; it stops when you "
            "untick it, on Stop, when the entry becomes invalid or the link closes"))
        self.save_button.setEnabled(valid)
        sending_file = self.stream.sending_file
        if sending_file:
            self.send_button.setEnabled(False)
            self.repeat_check.setEnabled(False)
        self.file_button.setEnabled(link_open and not sending_file)

    def _say(self, text: str | Callable[[], str], bad: bool = False) -> None:
        """The status line: what just happened (sent, repeat stopped, why nothing was sent).
        A function gives the text, and gives it again after a switch of language."""
        self._status_make = text if callable(text) else None
        if callable(text):
            text = text()
        self.status.setText(text)
        self.status.setToolTip(text)  # the line may be cut short
        self.status.setStyleSheet(f"color: {BAD if bad else self._muted};")
        self._showing_port_hint = False
        self._stop_said = False

    # -- rendering --------------------------------------------------------------------------

    def _bytes_html(self, comp: Composition) -> str:
        """The bytes, those added automatically in bold colour, then what was done to them."""
        import html  # here, not at the top: it brings html.entities, ~10 ms of the start

        shown = comp.data[:PREVIEW_BYTES]
        cells = []
        for i, b in enumerate(shown):
            cell = f"{b:02X}"
            if i in comp.added:
                cell = f'<b style="color:{SENT}">{cell}</b>'
            cells.append(cell)
        text = " ".join(cells)
        if len(comp.data) > len(shown):
            text += " " + html.escape(self.tr("… ({bytes} in all)").format(
                bytes=self._bytes(len(comp.data))))
        note = html.escape(self._note(comp))
        return f'{text}&nbsp;&nbsp;<span style="color:{self._muted}">{note}</span>'

    def _bytes(self, n: int) -> str:
        # Two strings rather than %n: plural forms need a translation file, English included.
        return self.tr("1 byte") if n == 1 else self.tr("{n} bytes").format(n=n)

    def _note(self, comp: Composition) -> str:
        n = self._bytes(len(comp.data))
        note = as_text(comp.note, QCoreApplication.translate)
        return f"{n}; {note}" if note else n

    def _plain_meaning(self, entry: SendEntry, comp: Composition) -> str:
        if entry.mode is SendMode.TEXT:
            return self.tr("text in {encoding}").format(encoding=entry.encoding.upper())
        return ""

    def _marked_entry(self, text: str, error: ComposeError | None) -> str:
        """The typed text with the characters at fault marked: the box itself is left alone,
        since selecting them would make the next keystroke replace them."""
        import html

        cross = f'<span style="color:{BAD}">✗</span>'
        if error is None or error.column is None:
            return f"{cross} {html.escape(text)}"
        start = error.column - 1
        end = start + error.width
        culprit = html.escape(text[start:end]) or "&nbsp;"
        return (f"{cross} {html.escape(text[:start])}"
                f'<span style="color:{BAD}; text-decoration:underline; font-weight:bold">'
                f"{culprit}</span>{html.escape(text[end:])}")

    # -- sending: the stream decides, the pane shows -----------------------------------------

    def _sync(self, force: bool = False) -> None:
        """The timers, the tick box, the macro buttons, the progress and the controls as the
        stream says (after every intent, tick and report).  A tick that changed nothing but
        the progress costs one comparison."""
        s = self.stream
        state = (s.armed, s.repeat_period_ms, s.repeat_serial, s.macro_name, s.transmission,
                 s.link_open, s.composition)
        changed = force or state != self._synced
        t = s.last_transmission  # (one just finished keeps its full bar)
        if t is not None and (s.transmission is not None or changed):
            self.progress.setValue(round(1000 * t.fraction))
            self.progress.setFormat(f"{t.sent} / {t.total}")
        if not changed:
            return
        self._synced = state
        period = s.repeat_period_ms
        if period is None:
            self._repeat.stop()
        elif not self._repeat.isActive() or self._repeat_serial != s.repeat_serial:
            self._repeat_serial = s.repeat_serial
            self._repeat.start(period)  # a repeat's next one an interval after its first
        elif self._repeat.interval() != period:
            self._repeat.setInterval(period)
        gap = s.piece_gap_ms
        if gap is None:
            self._pieces.stop()
        elif not self._pieces.isActive() or self._pieces.interval() != gap:
            self._pieces.start(gap)
        going = s.transmission is not None
        self.progress.setEnabled(going)
        self.cancel_button.setEnabled(going)
        if self.repeat_check.isChecked() != s.armed:
            with QSignalBlocker(self.repeat_check):
                self.repeat_check.setChecked(s.armed)
        self._rebuild_macro_checks()
        self._update_controls()

    @Slot()
    def _repeat_tick(self) -> None:
        self.stream.repeat_tick()
        self._sync()

    @Slot()
    def _piece_tick(self) -> None:
        self.stream.piece_tick()
        self._sync()

    @Slot()
    def _cancel(self) -> None:
        self.stream.cancel()
        self._sync()

    @Slot(int)
    def _on_interval_changed(self, ms: int) -> None:
        self.stream.set_interval(ms)
        self._sync(force=True)

    def _on_report(self, r: Report) -> None:
        """What the stream did, said on the status line (again after a switch of language)."""
        note = r.note
        if note is Note.SENT:
            self._say(lambda: self.tr("Sent {bytes}.").format(bytes=self._bytes(r.total)))
        elif note is Note.SENT_AGAIN:
            self._say(lambda: self.tr("Sent {count} times.").format(count=r.count))
        elif note is Note.FILE_SENT:
            self._say(lambda: self.tr("Sent the file {name}: {bytes}.").format(
                name=r.name, bytes=self._bytes(r.total)))
        elif note is Note.ARMED:
            self._say(lambda: self.tr("Send starts it: every {ms} ms until you untick it or "
                                      "stop.").format(ms=r.count))
        elif note is Note.REPEAT_ENDED:
            self._say(self._reason(r))
        elif note is Note.CANCELLED:
            reason = self._reason(r)
            self._say(lambda: reason() + " " + self.tr("{sent} of {total} sent.").format(
                sent=self._bytes(r.sent), total=self._bytes(r.total)))
        elif note is Note.NOT_OPEN:
            self._say(lambda: self.tr("Open a port first: nothing was sent."))
        elif note is Note.BUSY:
            self._say(lambda: self.tr("Something is still being sent: cancel it first."), bad=True)
        elif note is Note.BAD_ENTRY and r.error is not None:
            self._say(as_text(r.error.message, QCoreApplication.translate), bad=True)
        if r.stopped:
            self._stop_said = True  # what the stop ended stays said when the port closes
        self._sync()

    def _reason(self, r: Report) -> Callable[[], str]:
        """Why a repeat or a transmission ended (a function: said again after a switch)."""
        why = r.why

        def text() -> str:
            if isinstance(why, StopCause):
                return {StopCause.STOP: self.tr("Stopped: STOP, Space or Esc."),
                        StopCause.TYPED_SPACE: self.tr("Stopped by the space key."),
                        StopCause.PORT_CLOSED: self.tr("Stopped: the port closed."),
                        StopCause.LINK_LOST: self.tr("Stopped: the link closed."),
                        StopCause.WINDOW_CLOSED: self.tr("Stopped: the window closed."),
                        StopCause.SUSPENDED: self.tr("Stopped: the program was suspended "
                                                     "(Ctrl-Z).")}[why]
            return {Ended.REPLACED: self.tr("Repeat stopped."),
                    Ended.LINK_CLOSED: self.tr("Repeat stopped: the link closed."),
                    Ended.FILE: self.tr("Repeat stopped: a file is being sent."),
                    Ended.MACRO_CHANGED: self.tr("Repeat stopped: the macro was changed."),
                    Ended.CLICKED_AGAIN: self.tr("Repeat of “{name}” stopped.").format(
                        name=r.name),
                    Ended.INVALID: self.tr("Repeat stopped: the entry is not valid."),
                    Ended.CANCELLED: self.tr("Cancelled.")}.get(why, "")
        return text

    @Slot()
    def _ask_file(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, self.tr("Send a file"))
        if path:
            self.send_file(path)

    @Slot(int)
    def _on_character_delay_changed(self, ms: int) -> None:
        self.stream.character_delay_ms = ms
        self._settings.setValue(f"{SETTINGS_GROUP}/{CHARACTER_DELAY_KEY}", ms)

    def _load_character_delay(self) -> int:
        try:
            ms = int(float(self._settings.value(f"{SETTINGS_GROUP}/{CHARACTER_DELAY_KEY}", 0)))
        except (TypeError, ValueError, OverflowError):
            return 0
        return max(0, min(MAX_CHARACTER_DELAY_MS, ms))

    def _send_entry(self, entry: SendEntry) -> bool:
        sent = self.stream.send_entry(entry)
        self._sync()
        return sent

    @Slot(bool)
    def _on_repeat_toggled(self, checked: bool) -> None:
        """Ticked, the repeat is armed only: nothing moves until Send is pressed."""
        self.stream.arm(checked)
        self._sync(force=True)

    # -- history ----------------------------------------------------------------------------

    def _remember(self, entry: SendEntry, data: bytes) -> None:
        self._history = [(entry, data)] + [(e, d) for e, d in self._history if d != data]
        del self._history[HISTORY_LIMIT:]
        self._store(HISTORY_KEY, [e.to_strings() for e, _ in self._history])
        self._rebuild_history()

    def _rebuild_history(self) -> None:
        combo = self.history_combo
        combo.clear()
        for entry, data in self._history:
            combo.addItem(self._entry_label(entry, data))
            combo.setItemData(combo.count() - 1, self._mode_name(entry.mode),
                              Qt.ItemDataRole.ToolTipRole)
        combo.setCurrentIndex(-1)
        combo.setPlaceholderText(self.tr("{count} sent").format(count=len(self._history)))
        combo.setEnabled(bool(self._history))

    @Slot(int)
    def _on_history_picked(self, index: int) -> None:
        if 0 <= index < len(self._history):
            self.set_entry(self._history[index][0])
            self.input.setFocus()
        self.history_combo.setCurrentIndex(-1)  # so the same one can be picked again

    def _entry_label(self, entry: SendEntry, data: bytes) -> str:
        if entry.mode is SendMode.TEXT:
            ending = "" if entry.ending is LineEnding.NONE else f" + {entry.ending.name}"
            return f"“{entry.text}”{ending}"
        hex_text = format_hex(data[:PREVIEW_BYTES])
        return hex_text + (" …" if len(data) > PREVIEW_BYTES else "")

    def _mode_name(self, mode: SendMode) -> str:
        return self.mode_combo.itemText(self.mode_combo.findData(mode))

    # -- quick sends ------------------------------------------------------------------------

    def _rebuild_quick_bar(self) -> None:
        bar = self.quick_bar
        for action in bar.actions():
            bar.removeAction(action)
            action.deleteLater()
        for i, (name, entry) in enumerate(self._presets()):
            action = self._quick_action(name, entry)
            action.setObjectName(("quickSendStop", "quickSendManualExample")[i])
            bar.addAction(action)
            bar.widgetForAction(action).setAutoRaise(False)
        if self._quick_sends:
            bar.addSeparator()
        for macro in self._quick_sends:
            name = macro.name
            action = self._quick_action(name, macro.entry, macro)
            action.setObjectName(f"quickSend:{name}")
            bar.addAction(action)
            # Not button.addAction: a tool button with actions grows a press-and-hold menu.
            button = bar.widgetForAction(action)
            button.setAutoRaise(False)  # flat text does not look clickable
            menu = []
            for key, text, slot in (
                    ("editMacro", self.tr("Edit…"), lambda _=False, n=name: self._ask_edit(n)),
                    ("renameMacro", self.tr("Rename…"),
                     lambda _=False, n=name: self._ask_rename(n)),
                    ("moveMacroLeft", self.tr("Move left"),
                     lambda _=False, n=name: self.move_macro(n, -1)),
                    ("moveMacroRight", self.tr("Move right"),
                     lambda _=False, n=name: self.move_macro(n, 1)),
                    ("removeQuickSend", self.tr("Remove “{name}”").format(name=name),
                     lambda _=False, n=name: self.remove_quick_send(n))):
                item = QAction(text, button)
                item.setObjectName(key)
                item.triggered.connect(slot)
                menu.append(item)
            button.setContextMenuPolicy(Qt.ContextMenuPolicy.CustomContextMenu)
            button.customContextMenuRequested.connect(
                lambda pos, b=button, m=menu: self._show_menu(b, pos, m))
        self._rebuild_macro_checks()

    def _rebuild_macro_checks(self) -> None:
        """A repeating macro's button is pressed in while its repeat runs."""
        running = self.repeating_macro()
        for action in self.quick_bar.actions():
            if action.isCheckable():
                action.setChecked(action.objectName() == f"quickSend:{running}")

    def _quick_action(self, name: str, entry: SendEntry, macro: Macro | None = None) -> QAction:
        action = QAction(name, self.quick_bar)
        action.setData(entry)  # for its tooltip, made again in another language
        period_ms = macro.period_ms if macro is not None and macro.repeats else 0
        action.setProperty("repeatMs", period_ms)
        if period_ms:
            action.setCheckable(True)
        action.setToolTip(self._quick_tip(name, entry, period_ms))
        if macro is not None:
            action.triggered.connect(lambda _=False, n=name: self.send_macro(n))
        else:
            action.triggered.connect(lambda _=False, e=entry: self._send_entry(e))
        return action

    def _quick_tip(self, name: str, entry: SendEntry, period_ms: int = 0) -> str:
        try:
            comp = compose(entry)
            tip = format_hex(comp.data)
            if comp.describe(self._lang):
                tip += "\n" + comp.describe(self._lang)
        except ComposeError as e:
            tip = as_text(e.message, QCoreApplication.translate)
        if period_ms:
            tip += "\n" + self.tr("every {ms} ms from a click until it is clicked again, STOP, "
                                  "Space or Esc").format(ms=period_ms)
        return f"{name}\n{tip}"

    def _retip_quick_bar(self) -> None:
        """The buttons' tooltips (their name, bytes and meaning) in the language of now."""
        for action in self.quick_bar.actions():
            entry = action.data()
            if isinstance(entry, SendEntry):
                action.setToolTip(self._quick_tip(action.text(), entry,
                                                  int(action.property("repeatMs") or 0)))

    def _show_menu(self, widget: QWidget, pos: QPoint, actions: list[QAction]) -> None:
        QMenu.exec(actions, widget.mapToGlobal(pos), None, widget)

    @Slot()
    def _ask_macro(self) -> None:
        """Save as macro…: the dialog, with the box's entry and its repeat interval if ticked."""
        if self.stream.composition is None or self.stream.composition.empty:
            return
        period = self.repeat_interval.value() if self.repeat_check.isChecked() else 0
        self._open_macro_dialog(Macro(self.input.text().strip()[:24] or "macro", self.entry(),
                                      period), self.tr("Save as macro"), None)

    def _ask_edit(self, name: str) -> None:
        macro = next((m for m in self._quick_sends if m.name == name), None)
        if macro is not None:
            self._open_macro_dialog(macro, self.tr("Edit macro"), name)

    def _open_macro_dialog(self, macro: Macro, title: str, replacing: str | None) -> None:
        from .macro_dialog import MacroDialog
        dialog = self.macro_dialog = MacroDialog(self, macro, title=title)

        def done() -> None:
            try:
                self.save_macro(dialog.result_macro, replacing)
            except MacroError as e:
                self._say(as_text(e.args[0], QCoreApplication.translate), bad=True)
        dialog.accepted.connect(done)
        dialog.open()

    def _ask_rename(self, name: str) -> None:
        new, ok = QInputDialog.getText(self, self.tr("Rename macro"), self.tr("New name:"),
                                       text=name)
        if ok and new.strip() != name:
            try:
                self.rename_macro(name, new)
            except MacroError as e:
                self._say(as_text(e.args[0], QCoreApplication.translate), bad=True)

    # -- settings ---------------------------------------------------------------------------

    def _load_history(self) -> list[tuple[SendEntry, bytes]]:
        out: list[tuple[SendEntry, bytes]] = []
        for row in self._load(HISTORY_KEY):
            entry = _entry_or_none(row)
            data = _payload_or_none(entry)
            if data is not None and all(d != data for _, d in out):
                out.append((entry, data))  # type: ignore[arg-type]
        return out[:HISTORY_LIMIT]

    def _load_quick_sends(self) -> list[Macro]:
        return load_macros(self._load(QUICK_SENDS_KEY))

    def _store_quick_sends(self) -> None:
        self._store(QUICK_SENDS_KEY, [{k: str(v) for k, v in m.to_dict().items()}
                                      for m in self._quick_sends])

    def _load(self, key: str) -> list[dict[str, str]]:
        s = self._settings
        s.beginGroup(SETTINGS_GROUP)
        try:
            n = s.beginReadArray(key)
            rows = []
            for i in range(n):
                s.setArrayIndex(i)
                rows.append({k: str(s.value(k)) for k in ("name", "period_ms") + _ENTRY_KEYS
                             if s.contains(k)})
            s.endArray()
        finally:
            s.endGroup()
        return rows

    def _store(self, key: str, rows: list[dict[str, str]]) -> None:
        s = self._settings
        s.beginGroup(SETTINGS_GROUP)
        try:
            s.remove(key)  # a shorter list must not keep the old tail
            s.beginWriteArray(key, len(rows))
            for i, row in enumerate(rows):
                s.setArrayIndex(i)
                for k, v in row.items():
                    s.setValue(k, v)
            s.endArray()
        finally:
            s.endGroup()
        s.sync()  # a crash later must not lose what was saved


def _mix(a: QColor, b: QColor, t: float) -> str:
    """``a`` moved ``t`` of the way towards ``b``: a muted text colour that suits the palette."""
    return QColor(round(a.red() + (b.red() - a.red()) * t),
                  round(a.green() + (b.green() - a.green()) * t),
                  round(a.blue() + (b.blue() - a.blue()) * t)).name()


def _entry_or_none(row: dict[str, str]) -> SendEntry | None:
    try:
        return SendEntry.from_strings(row)
    except ValueError:
        return None


def _payload_or_none(entry: SendEntry | None) -> bytes | None:
    if entry is None:
        return None
    try:
        data = compose(entry).data
    except ComposeError:
        return None
    return data or None
