"""The port bar: the row at the top of the window where the user picks a port (or the simulated
chassis), sets the line, opens and closes it, and sees the link's state and why it failed.

It never opens a port itself.  It emits ``open_requested(LineSettings, bool reconnect)`` and
``close_requested()``; the window hands those to ``LinkController`` and feeds
``LinkController.status_changed`` back into ``show_status``.  Everything here runs in the GUI
thread; the port list arrives from a ``PortWatcher`` that polls on a thread of its own.
"""
from __future__ import annotations

import os

from PySide6.QtCore import QCoreApplication, QPoint, QSettings, Qt, Signal
from PySide6.QtWidgets import (QCheckBox, QComboBox, QFormLayout, QFrame, QHBoxLayout, QLabel,
                               QPushButton, QSizePolicy, QToolButton, QVBoxLayout, QWidget)

from assistant.link.core import LinkState, LinkStatus
from assistant.ui.hotplug import PortWatcher
from assistant.link.line import COMMON_BAUDS, FLOW_CONTROLS, PARITIES, LineSettings
from assistant.link.ports import CONTROLLER_LINK, PortInfo
from assistant.messages import as_text
from assistant.sim import MODELS as SIM_MODELS

from .elided import ElidedLabel
from .retranslating import Retranslating

DEFAULT_URL = "sim://diff"  # what a first-time user with no robot can open at once
_DEFAULTS = LineSettings(DEFAULT_URL)
_URL_ROLE = Qt.ItemDataRole.UserRole
_STOP_BITS = (1, 1.5, 2)
# "Open without a reset" (LineSettings.open_without_reset) as the pop-up offers it.
_RESET_CHOICES = {"auto": None, "hold": True, "plain": False}
_DATA_BITS = (5, 6, 7, 8)

# Dot colours: grey closed, amber on the way, green open, red when something went wrong.
_COLOURS = {
    "closed": "#9e9e9e",
    "opening": "#e6a100",
    "open": "#2e9e44",
    "reconnecting": "#e6a100",
    "problem": "#d32f2f",
}
_PROBLEM_STYLE = "color: #b71c1c;"
_INVALID_FIELD_STYLE = "QLineEdit { background: #fde0de; color: #8b0000; }"


class PortCombo(QComboBox):
    """The editable port picker.  It says when its drop-down closes, so a hotplug refresh that
    arrived while the list was open can be applied then instead of moving rows under the
    pointer."""
    popup_hidden = Signal()

    def hidePopup(self) -> None:
        super().hidePopup()
        self.popup_hidden.emit()


class LineSettingsPopup(Retranslating, QFrame):
    """The "Settings…" pop-up: data bits, parity, stop bits, flow control, DTR and RTS."""

    def __init__(self, parent: QWidget) -> None:
        # A Qt.Popup frame rather than a QMenu: combo boxes inside a menu fight it for the
        # mouse, and a popup still closes on Escape or a click outside.
        super().__init__(parent, Qt.WindowType.Popup)
        self.setObjectName("lineSettingsPopup")
        self.setFrameShape(QFrame.Shape.StyledPanel)
        self.data_bits = _combo(self, "dataBitsCombo", [(str(b), b) for b in _DATA_BITS])
        self.parity = _combo(self, "parityCombo", [(key, key) for key in PARITIES])
        self.stop_bits = _combo(self, "stopBitsCombo", [(str(b), b) for b in _STOP_BITS])
        self.flow = _combo(self, "flowCombo", [(key, key) for key in FLOW_CONTROLS])
        self.dtr = QCheckBox(self)
        self.dtr.setObjectName("dtrCheck")
        self.rts = QCheckBox(self)
        self.rts.setObjectName("rtsCheck")
        self.reset = _combo(self, "resetOnOpenCombo", [(key, key) for key in _RESET_CHOICES])
        self.note = QLabel(self)
        self.note.setObjectName("lineSettingsNote")
        self.note.setWordWrap(True)
        self.defaults = QPushButton(self)
        self.defaults.setObjectName("lineDefaultsButton")
        self.defaults.clicked.connect(self.restore_defaults)

        self._row_labels = [QLabel(self) for _ in range(6)]
        form = QFormLayout()
        lines = QHBoxLayout()
        lines.addWidget(self.dtr)
        lines.addWidget(self.rts)
        lines.addStretch(1)
        for label, field in zip(self._row_labels, (self.data_bits, self.parity, self.stop_bits,
                                                   self.flow, lines, self.reset)):
            form.addRow(label, field)
        column = QVBoxLayout(self)
        column.addLayout(form)
        column.addWidget(self.note)
        column.addWidget(self.defaults, 0, Qt.AlignmentFlag.AlignRight)
        self.setMinimumWidth(320)
        self.retranslate()
        self.restore_defaults()

    def retranslate(self) -> None:
        """Every text again, in the current language (values and selections are kept)."""
        for label, text in zip(self._row_labels, (
                self.tr("Data bits:"), self.tr("Parity:"), self.tr("Stop bits:"),
                self.tr("Flow control:"), self.tr("Modem lines:"), self.tr("On open:"))):
            label.setText(text)
        _name_items(self.parity, {"none": self.tr("None"), "even": self.tr("Even"),
                                  "odd": self.tr("Odd"), "mark": self.tr("Mark"),
                                  "space": self.tr("Space")})
        _name_items(self.flow, {"none": self.tr("None"), "rtscts": self.tr("Hardware (RTS/CTS)"),
                                "xonxoff": self.tr("Software (XON/XOFF)")})
        lines_tip = self.tr(
            "On WHEELTEC boards with one-click flashing, DTR and RTS are wired to reset and "
            "boot the microcontroller. They are set when the port opens (DTR on, RTS off, as "
            "the vendor's ROS driver holds them) and changed only when you change them here.")
        _name_items(self.reset, {
            "auto": self.tr("No reset for chassis adapters (automatic)"),
            "hold": self.tr("Open without a reset (hold DTR/RTS)"),
            "plain": self.tr("Let the system reset the board")})
        self.reset.setToolTip(self.tr(
            "Opening a port makes the system raise DTR and RTS, and closing it drops them: "
            "that restarts a board wired for one-click flashing, which then ignores commands "
            "for about 10 s. Without a reset, DTR and RTS are set to the state above right "
            "after the open, before anything else, and stay so when the port closes. "
            "Automatic: without a reset for the USB bridges WHEELTEC boards carry. "
            "The status bar says when the chassis restarted anyway."))
        self.dtr.setText(self.tr("DTR on"))
        self.dtr.setToolTip(lines_tip)
        self.rts.setText(self.tr("RTS on"))
        self.rts.setToolTip(lines_tip)
        self.note.setText(self.tr(
            "Data bits, parity, stop bits and flow control apply the next time the port "
            "opens. DTR and RTS change at once while it is open."))
        self.defaults.setText(self.tr("Defaults (8N1, DTR on, RTS off)"))

    def restore_defaults(self) -> None:
        """Back to 8N1, no flow control, DTR on, RTS off.  DTR and RTS are changed only through
        ``clicked`` (a user's action), so this never pulses a line on an open port by itself."""
        self.set_values(_DEFAULTS)

    def set_values(self, settings: LineSettings) -> None:
        """Show ``settings`` (its URL and baud rate are not shown here)."""
        _select_data(self.data_bits, settings.data_bits)
        _select_data(self.parity, settings.parity)
        _select_data(self.stop_bits, settings.stop_bits)
        _select_data(self.flow, settings.flow)
        self.dtr.setChecked(settings.dtr)
        self.rts.setChecked(settings.rts)
        _select_data(self.reset, next(key for key, value in _RESET_CHOICES.items()
                                      if value is settings.open_without_reset))

    def open_without_reset(self) -> bool | None:
        """The choice for LineSettings.open_without_reset (None: automatic)."""
        return _RESET_CHOICES.get(self.reset.currentData())

    def summary(self) -> str:
        """e.g. "8N1, no flow control, DTR on, RTS off" for the Settings button's tooltip."""
        frame = f"{self.data_bits.currentData()}{PARITIES[self.parity.currentData()]}" \
                f"{self.stop_bits.currentText()}"
        flow = self.flow.currentData()
        flow_text = self.tr("no flow control") if flow == "none" else self.flow.currentText()
        dtr = self.tr("DTR on") if self.dtr.isChecked() else self.tr("DTR off")
        rts = self.tr("RTS on") if self.rts.isChecked() else self.tr("RTS off")
        return f"{frame}, {flow_text}, {dtr}, {rts}"


def _combo(parent: QWidget, name: str, items: list[tuple[str, object]]) -> QComboBox:
    combo = QComboBox(parent)
    combo.setObjectName(name)
    for text, value in items:
        combo.addItem(text, value)
    return combo


def _name_items(combo: QComboBox, names: dict[str, str]) -> None:
    """Label each item by its data (the LineSettings value), in the current language."""
    for index in range(combo.count()):
        key = combo.itemData(index)
        combo.setItemText(index, names.get(key, str(key)))


def _select_data(combo: QComboBox, value: object) -> None:
    index = combo.findData(value)
    if index >= 0:
        combo.setCurrentIndex(index)


class PortBar(Retranslating, QWidget):
    """Port picker, baud rate, line settings, Open/Close, auto-reconnect and the link's state.

    Signals (all emitted in the GUI thread):
      ``open_requested(LineSettings, bool reconnect)`` — the user wants this port open;
      ``close_requested()``;
      ``modem_line_changed(str line, bool on)`` — "dtr" or "rts" toggled while a link runs
      (forward to ``LinkController.set_modem_line``).
    """
    open_requested = Signal(object, bool)
    close_requested = Signal()
    modem_line_changed = Signal(str, bool)

    def __init__(self, watcher: PortWatcher | None = None, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("portBar")
        # A watcher passed in is the caller's to start and stop; one made here is started here
        # and stopped by shutdown().
        self._owns_watcher = watcher is None
        self.watcher = watcher if watcher is not None else PortWatcher(self)
        self._ports: list[PortInfo] = list(self.watcher.ports)
        self._pending_ports: list[PortInfo] | None = None
        # Until the user picks or types a port (or one is restored), the bar offers the best
        # default it has: the first likely chassis, else the simulated one.
        self._user_chose = False
        self._status = LinkStatus(LinkState.CLOSED, "")
        self._look = "closed"  # how the status is drawn: the state, or what it means here
        self._replay: tuple[str, str] | None = None  # (capture path, its replay:// URL)
        self._close_requested = False
        self._settings_problem = ""
        self._link_problem = ""
        self._scan_problem = ""
        self._baud_problem = ""

        self.port_combo = PortCombo(self)
        self.port_combo.setObjectName("portCombo")
        self.port_combo.setEditable(True)
        self.port_combo.setInsertPolicy(QComboBox.InsertPolicy.NoInsert)
        # Inline completion would turn a typed "s" into "Simulated chassis…"; a URL box must
        # keep exactly what is typed.
        self.port_combo.setCompleter(None)
        self.port_combo.setSizeAdjustPolicy(
            QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        # (a port's name and what it is get the row's spare width; this is its least)
        self.port_combo.setMinimumContentsLength(12)
        self.port_combo.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)
        self.port_label = QLabel(self)
        self.port_label.setBuddy(self.port_combo)

        self.baud_combo = QComboBox(self)
        self.baud_combo.setObjectName("baudCombo")
        self.baud_combo.setEditable(True)
        self.baud_combo.setInsertPolicy(QComboBox.InsertPolicy.NoInsert)
        self.baud_combo.setCompleter(None)
        for baud in COMMON_BAUDS:
            self.baud_combo.addItem(str(baud), baud)
        self.baud_combo.setSizeAdjustPolicy(
            QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.baud_combo.setMinimumContentsLength(7)
        _select_data(self.baud_combo, _DEFAULTS.baud)
        self.baud_label = QLabel(self)
        self.baud_label.setBuddy(self.baud_combo)

        self.settings_popup = LineSettingsPopup(self)
        self.settings_button = QToolButton(self)
        self.settings_button.setObjectName("settingsButton")
        self.settings_button.setFocusPolicy(Qt.FocusPolicy.StrongFocus)
        self.settings_button.clicked.connect(self.show_settings_popup)

        self.open_button = QPushButton(self)
        self.open_button.setObjectName("openButton")
        self.open_button.setAutoDefault(False)
        self.open_button.clicked.connect(self._toggle_open)

        self.reconnect_check = QCheckBox(self)
        self.reconnect_check.setObjectName("reconnectCheck")
        self.reconnect_check.setChecked(True)

        self.state_dot = QLabel(self)
        self.state_dot.setObjectName("stateDot")
        self.state_dot.setFixedSize(12, 12)
        self.state_label = ElidedLabel(self)
        self.state_label.setObjectName("stateLabel")

        # The reason something failed gets a line of its own: "permission denied … Fix: sudo
        # usermod -aG dialout …" is too long to elide, and the user may want to copy it.
        self.problem_label = QLabel(self)
        self.problem_label.setObjectName("problemLabel")
        self.problem_label.setWordWrap(True)
        self.problem_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.problem_label.setStyleSheet(_PROBLEM_STYLE)
        # Its two lines are kept while it is hidden, so a reason appearing or going (a lost
        # cable, a reconnect) does not move the tabs and the panes below it.
        policy = self.problem_label.sizePolicy()
        policy.setRetainSizeWhenHidden(True)
        self.problem_label.setSizePolicy(policy)
        self.problem_label.setFixedHeight(2 * self.problem_label.fontMetrics().lineSpacing() + 2)
        self.problem_label.hide()

        row = QHBoxLayout()
        row.setSpacing(6)
        row.addWidget(self.port_label)
        row.addWidget(self.port_combo, 2)
        row.addWidget(self.baud_label)
        row.addWidget(self.baud_combo)
        row.addWidget(self.settings_button)
        row.addWidget(self.open_button)
        row.addWidget(self.reconnect_check)
        row.addSpacing(8)
        row.addWidget(self.state_dot)
        # Most of the spare width to the state (its news is whole on a 1280-px screen), the
        # rest to the port list; neither width follows what the state says, so nothing in
        # the row moves when it changes.
        row.addWidget(self.state_label, 3)
        column = QVBoxLayout(self)
        column.setContentsMargins(6, 4, 6, 4)
        column.setSpacing(2)
        column.addLayout(row)
        column.addWidget(self.problem_label)

        QWidget.setTabOrder(self.port_combo, self.baud_combo)
        QWidget.setTabOrder(self.baud_combo, self.settings_button)
        QWidget.setTabOrder(self.settings_button, self.open_button)
        QWidget.setTabOrder(self.open_button, self.reconnect_check)

        self.port_combo.activated.connect(self._on_port_picked)
        self.port_combo.currentIndexChanged.connect(self._update_port_tooltip)
        self.port_combo.lineEdit().textEdited.connect(self._on_port_typed)
        self.port_combo.lineEdit().returnPressed.connect(self._open_from_keyboard)
        self.port_combo.popup_hidden.connect(self._apply_pending_ports)
        self.baud_combo.editTextChanged.connect(self._on_baud_text)
        self.baud_combo.lineEdit().returnPressed.connect(self._open_from_keyboard)
        self.settings_popup.dtr.clicked.connect(lambda on: self._on_modem_line("dtr", on))
        self.settings_popup.rts.clicked.connect(lambda on: self._on_modem_line("rts", on))
        for combo in (self.settings_popup.data_bits, self.settings_popup.parity,
                      self.settings_popup.stop_bits, self.settings_popup.flow):
            combo.currentIndexChanged.connect(self._update_settings_tooltip)
        for check in (self.settings_popup.dtr, self.settings_popup.rts):
            check.toggled.connect(self._update_settings_tooltip)
        self.watcher.ports_changed.connect(self._on_ports_changed)
        self.watcher.error.connect(self._on_scan_error)

        self.retranslate()
        if self._owns_watcher:
            self.watcher.start()

    # -- what the window asks ----------------------------------------------------------------

    def set_open_without_reset(self, choice: bool | None) -> None:
        """``--no-reset`` / ``--reset-on-open`` on the command line: the pop-up's choice."""
        _select_data(self.settings_popup.reset, next(
            key for key, value in _RESET_CHOICES.items() if value is choice))

    def shutdown(self) -> None:
        """Stop the port watcher if this bar made it (joins its thread).  Call it before the
        window goes away; a watcher passed in is left to its owner."""
        self.settings_popup.hide()
        if self._owns_watcher:
            self.watcher.stop()

    def select_url(self, url: str) -> None:
        """Show ``url`` as the chosen port (``--port`` on the command line), listed or not."""
        self._user_chose = True
        self._select_url(url.strip())

    def current_url(self) -> str:
        """The port to open: a listed entry's device or URL, else the typed text, stripped."""
        index = self.port_combo.currentIndex()
        text = self.port_combo.currentText()
        if index >= 0 and text == self.port_combo.itemText(index):
            url = self.port_combo.itemData(index, _URL_ROLE)
            if url:
                return str(url)
        return text.strip()

    def baud(self) -> int | None:
        """The baud rate typed or picked, or None when it is not a positive whole number."""
        text = self.baud_combo.currentText().strip()
        # ASCII digits only: str.isdigit() also takes "²" or "٣", which int() refuses or reads
        if not text or not text.isascii() or not text.isdigit():
            return None
        value = int(text)
        return value if value > 0 else None

    def reconnect_enabled(self) -> bool:
        return self.reconnect_check.isChecked()

    def line_settings(self) -> LineSettings:
        """What Open would ask for; ValueError (with a message worth showing) if it is not a
        line that can be opened."""
        baud = self.baud()
        if baud is None:
            raise ValueError(self.tr("the baud rate must be a positive whole number, got {text!r}")
                             .format(text=self.baud_combo.currentText()))
        popup = self.settings_popup
        return LineSettings(url=self.current_url(), baud=baud,
                            data_bits=int(popup.data_bits.currentData()),
                            parity=str(popup.parity.currentData()),
                            stop_bits=popup.stop_bits.currentData(),
                            flow=str(popup.flow.currentData()),
                            dtr=popup.dtr.isChecked(), rts=popup.rts.isChecked(),
                            open_without_reset=popup.open_without_reset())

    def status(self) -> LinkStatus:
        """The last status shown."""
        return self._status

    def show_replay(self, path: str | None, url: str = "") -> None:
        """A capture is being played as the port (``url``, its replay:// URL): the state says
        "Replay: FILE" while that link is open, not the port picked above; None: no replay."""
        self._replay = (path, url) if path else None
        self._render_status()

    def show_status(self, status: LinkStatus) -> None:
        """Show the link's state; connect it to ``LinkController.status_changed``."""
        previous = self._status.state
        self._status = status
        state = status.state
        # kept as the link said it (a Message): put in words when shown, so a switch of
        # language says it again (see _update_problem_line)
        reason = status.reason or ""
        if state is LinkState.CLOSED:
            if status.failure:
                self._look = "failed"
                self._link_problem = reason
            elif previous in (LinkState.LOST, LinkState.RECONNECTING) \
                    and not self._close_requested:
                self._look = "ended_by_loss"  # auto-reconnect off, or it gave up
                self._link_problem = reason or self._link_problem
            else:
                self._look = "closed"
                if self._close_requested:
                    self._link_problem = ""
        elif state is LinkState.LOST:
            self._look = "lost"
            self._link_problem = reason
        elif state is LinkState.RECONNECTING:
            # Why the port was lost and what the link waits for, both in full.
            self._look = "reconnecting"
            if previous is LinkState.LOST and self._link_problem:
                if reason:
                    self._link_problem = (self._link_problem, reason)  # "; " between
            elif reason:
                self._link_problem = reason
        else:  # OPENING, OPEN: whatever went wrong before is over
            self._look = state.value
            self._link_problem = ""
        self._render_status()

    def _render_status(self) -> None:
        status = self._status
        words = {"closed": self.tr("Closed"), "failed": self.tr("Open failed"),
                 "ended_by_loss": self.tr("Closed"), "opening": self.tr("Opening…"),
                 "open": self.tr("Open", "link state"), "lost": self.tr("Lost"),
                 "reconnecting": self.tr("Reconnecting…")}
        colours = {"failed": "problem", "ended_by_loss": "problem", "lost": "problem"}
        inline = ""
        if self._look == "opening":
            inline = status.url
        elif self._look == "open":
            inline = as_text(status.reason, QCoreApplication.translate)
            if status.device and status.device != status.url:
                # A replugged adapter may come back under another name: say which.
                inline = self.tr("{reason} on {device}").format(reason=inline,
                                                                device=status.device)
        word = words[self._look]
        text = f"{word} — {inline}" if inline else word
        replay = self._replay
        replaying = replay is not None and self._look in ("opening", "open") \
            and status.url == replay[1]
        if replaying:  # not the port picked above: that one was closed for the replay
            text = self.tr("Replay: %1").replace("%1", os.path.basename(replay[0]))
        self.state_label.setText(text)
        if replaying:
            self.state_label.setToolTip(replay[0])
        colour = _COLOURS[colours.get(self._look, self._look)]
        self.state_dot.setStyleSheet(f"background: {colour}; border-radius: 6px;")
        self.state_dot.setToolTip(text)
        closed = status.state is LinkState.CLOSED
        self.open_button.setText(self.tr("Open") if closed else self.tr("Close"))
        # What the next open will use; they cannot change a port that is already open.
        self.port_combo.setEnabled(closed)
        self.baud_combo.setEnabled(closed)
        self._update_open_button()
        self._update_problem_line()

    def retranslate(self) -> None:
        """Every text again, in the current language; what is selected, typed and shown stays.
        Runs on construction and on every LanguageChange."""
        self.port_label.setText(self.tr("&Port:"))
        self.port_combo.lineEdit().setPlaceholderText(self.tr("port, e.g. COM7 or /dev/ttyUSB0"))
        self.baud_label.setText(self.tr("&Baud:"))
        self.settings_button.setText(self.tr("Settings…"))
        self.reconnect_check.setText(self.tr("Auto-reconnect"))
        self.reconnect_check.setToolTip(self.tr(
            "When the port goes away (cable pulled, board reset), wait for the same USB adapter "
            "to come back, even under a new name, and reopen it. Applies the next time the "
            "port opens."))
        # The state must never be elided away: room for the longest word, and for the line
        # settings an open port shows.  Longer news ("Open — reconnected after 12.3 s on
        # /dev/ttyUSB1") takes the row's spare width, and is cut in the middle only in a
        # window at its narrowest (the whole of it in the tooltip).
        metrics = self.fontMetrics()
        self.state_label.setMinimumWidth(8 + max(
            metrics.horizontalAdvance(self.tr("Reconnecting…")),
            metrics.horizontalAdvance(self.tr("Open", "link state") + " — 921600 8N1")))
        self._rebuild_port_list()
        self._show_baud_validity()
        self._update_settings_tooltip()
        self._render_status()

    def save_state(self, settings: QSettings) -> None:
        """Remember the port, baud rate, line settings and auto-reconnect (keys under port/)."""
        url = self.current_url()
        if url:
            settings.setValue("port/url", url)
        baud = self.baud()
        if baud is not None:
            settings.setValue("port/baud", baud)
        popup = self.settings_popup
        settings.setValue("port/data_bits", int(popup.data_bits.currentData()))
        settings.setValue("port/parity", str(popup.parity.currentData()))
        settings.setValue("port/stop_bits", str(popup.stop_bits.currentData()))
        settings.setValue("port/flow", str(popup.flow.currentData()))
        settings.setValue("port/dtr", popup.dtr.isChecked())
        settings.setValue("port/rts", popup.rts.isChecked())
        settings.setValue("port/reset_on_open", str(popup.reset.currentData()))
        settings.setValue("port/auto_reconnect", self.reconnect_check.isChecked())

    def restore_state(self, settings: QSettings) -> None:
        """Put back what save_state stored.  A value that is missing or unreadable (an old or
        hand-edited file) keeps the default rather than failing."""
        popup = self.settings_popup
        url = str(settings.value("port/url", "") or "").strip()
        if url:
            self._user_chose = True
            self._select_url(url)
        baud = _as_int(settings.value("port/baud"))
        if baud is not None and baud > 0:
            index = self.baud_combo.findData(baud)
            if index >= 0:
                self.baud_combo.setCurrentIndex(index)
            else:
                self.baud_combo.setEditText(str(baud))
        data_bits = _as_int(settings.value("port/data_bits"))
        if data_bits in _DATA_BITS:
            _select_data(popup.data_bits, data_bits)
        parity = str(settings.value("port/parity", ""))
        if parity in PARITIES:
            _select_data(popup.parity, parity)
        stop_bits = _as_stop_bits(settings.value("port/stop_bits"))
        if stop_bits is not None:
            _select_data(popup.stop_bits, stop_bits)
        flow = str(settings.value("port/flow", ""))
        if flow in FLOW_CONTROLS:
            _select_data(popup.flow, flow)
        reset = str(settings.value("port/reset_on_open", ""))
        if reset in _RESET_CHOICES:
            _select_data(popup.reset, reset)
        for key, widget in (("port/dtr", popup.dtr), ("port/rts", popup.rts),
                            ("port/auto_reconnect", self.reconnect_check)):
            value = _as_bool(settings.value(key))
            if value is not None:
                widget.setChecked(value)

    def show_settings_popup(self) -> None:
        """Open the line-settings pop-up under the Settings button."""
        popup = self.settings_popup
        popup.adjustSize()
        below = self.settings_button.mapToGlobal(QPoint(0, self.settings_button.height()))
        popup.move(below)
        popup.show()
        popup.data_bits.setFocus()

    # -- the port list -----------------------------------------------------------------------

    def _on_ports_changed(self, ports: list[PortInfo]) -> None:
        self._ports = list(ports)
        self._scan_problem = ""
        if self.port_combo.view().isVisible():
            # Moving rows under the user's pointer would make them pick the wrong port.
            self._pending_ports = self._ports
        else:
            self._rebuild_port_list()
        self._update_problem_line()

    def _apply_pending_ports(self) -> None:
        if self._pending_ports is not None:
            self._pending_ports = None
            self._rebuild_port_list()

    def _on_scan_error(self, message: str) -> None:
        self._scan_problem = message
        self._update_problem_line()

    def _rebuild_port_list(self) -> None:
        """Refill the list, keeping what the user sees: the selected entry when it is still
        there (its device path as text when it is not), the typed text as typed."""
        combo = self.port_combo
        edit = combo.lineEdit()
        typed = self._typed_text()
        selected = self.current_url() if typed is None else ""
        editing = edit.hasFocus() and typed is not None
        cursor = edit.cursorPosition()

        combo.blockSignals(True)
        try:
            combo.clear()
            for port in self._ports:
                combo.addItem(self._port_label(port), port.device)
                combo.setItemData(combo.count() - 1, self._port_tooltip(port),
                                  Qt.ItemDataRole.ToolTipRole)
            if self._ports:
                combo.insertSeparator(combo.count())
            for model in SIM_MODELS:
                url = f"sim://{model}"
                combo.addItem(self._sim_label(model), url)
                combo.setItemData(combo.count() - 1, self._sim_tooltip(model, url),
                                  Qt.ItemDataRole.ToolTipRole)

            if not self._user_chose:
                self._select_url(self._best_default())
            elif typed is not None:
                index = combo.findData(typed.strip(), _URL_ROLE) if typed.strip() else -1
                if index >= 0 and not editing:
                    # A typed or restored path that is now listed becomes that entry (so it
                    # shows what the adapter is).
                    combo.setCurrentIndex(index)
                else:
                    combo.setCurrentIndex(-1)
                    combo.setEditText(typed)
                    if editing:
                        edit.setCursorPosition(cursor)
            else:
                self._select_url(selected)
        finally:
            combo.blockSignals(False)
        # The drop-down may be wider than the box: full labels there, elided text in the box.
        view = combo.view()
        view.setMinimumWidth(max(combo.width(), view.sizeHintForColumn(0) + 24))
        if not editing:
            edit.setCursorPosition(0)  # a long label shows its start: the device name
        self._update_port_tooltip()
        self._update_open_button()

    def _typed_text(self) -> str | None:
        """The edit text when it is not a listed entry's label (typed, restored, or a device
        that went away), else None."""
        index = self.port_combo.currentIndex()
        text = self.port_combo.currentText()
        if index >= 0 and text == self.port_combo.itemText(index):
            return None
        return text

    def _select_url(self, url: str) -> None:
        combo = self.port_combo
        index = combo.findData(url, _URL_ROLE)
        if index >= 0:
            combo.setCurrentIndex(index)
        else:
            combo.setCurrentIndex(-1)
            combo.setEditText(url)

    def _best_default(self) -> str:
        likely = next((p for p in self._ports if p.likely_chassis), None)
        return likely.device if likely is not None else DEFAULT_URL

    def _port_label(self, port: PortInfo) -> str:
        if port.device == CONTROLLER_LINK:
            if port.link_target:
                return self.tr("★ {device} → {target} (WHEELTEC controller)").format(
                    device=port.device, target=port.link_target)
            return self.tr("★ {device} (WHEELTEC controller)").format(device=port.device)
        if port.adapter:
            return self.tr("★ {device} — {adapter} (likely chassis)").format(
                device=port.device, adapter=port.adapter)
        description = port.description
        if description and description not in ("n/a", port.device.rsplit("/", 1)[-1]):
            return self.tr("{device} — {description}").format(device=port.device,
                                                              description=description)
        return port.device

    def _port_tooltip(self, port: PortInfo) -> str:
        lines = [port.device]
        if port.link_target:
            lines.append(self.tr("link to {target} (the vendor's udev rule)")
                         .format(target=port.link_target))
        if port.description and port.description != "n/a":
            lines.append(port.description)
        if port.usb is not None:
            usb = self.tr("USB {vid:04x}:{pid:04x}").format(vid=port.usb.vid, pid=port.usb.pid)
            if port.usb.serial_number:
                usb += self.tr(", serial {serial}").format(serial=port.usb.serial_number)
            if port.usb.location:
                usb += self.tr(", at {location}").format(location=port.usb.location)
            lines.append(usb)
        if port.manufacturer:
            lines.append(port.manufacturer)
        if port.adapter:
            lines.append(self.tr("{adapter} is a USB-serial bridge WHEELTEC boards carry")
                         .format(adapter=port.adapter))
        return "\n".join(lines)

    def _sim_label(self, model: str) -> str:
        return self.tr("Simulated chassis ({model})").format(model=model)

    def _sim_tooltip(self, model: str, url: str) -> str:
        kinds = {"diff": self.tr("differential drive"), "akm": self.tr("Ackermann steering"),
                 "mec": self.tr("mecanum wheels"), "omni": self.tr("three omni wheels"),
                 "4wd": self.tr("four-wheel drive")}
        return self.tr("{url}: a {kind} chassis simulated in this program; no robot needed. "
                       "Parameters can be typed, e.g. {url}?rate=50").format(
            url=url, kind=kinds.get(model, model))

    def _on_port_picked(self, _index: int) -> None:
        self._user_chose = True
        self.port_combo.lineEdit().setCursorPosition(0)
        self._settings_problem = ""
        self._update_port_tooltip()
        self._update_problem_line()

    def _on_port_typed(self, _text: str) -> None:
        self._user_chose = True
        self._settings_problem = ""
        self._update_open_button()
        self._update_problem_line()

    def _update_port_tooltip(self, *_args) -> None:
        index = self.port_combo.currentIndex()
        tip = self.port_combo.itemData(index, Qt.ItemDataRole.ToolTipRole) \
            if index >= 0 and self._typed_text() is None else None
        self.port_combo.setToolTip(str(tip) if tip else self.tr(
            "Pick a port, or type a device path or URL: COM7, /dev/ttyACM0, "
            "socket://127.0.0.1:5000, loop://, sim://mec?rate=50. Enter opens it."))

    # -- baud rate, line settings, modem lines -------------------------------------------------

    def _on_baud_text(self, _text: str) -> None:
        self._settings_problem = ""
        self._show_baud_validity()
        self._update_problem_line()

    def _show_baud_validity(self) -> None:
        valid = self.baud() is not None
        # Said in words too, or a greyed Open button would be a riddle.
        self._baud_problem = "" if valid else self.tr(
            "{text!r} is not a baud rate: type a positive whole number, e.g. 115200").format(
            text=self.baud_combo.currentText())
        self.baud_combo.lineEdit().setStyleSheet("" if valid else _INVALID_FIELD_STYLE)
        self.baud_combo.setToolTip(self.tr(
            "Baud rate: WHEELTEC chassis use 115200; some boards 921600. Type any other rate.")
            if valid else self.tr("Not a baud rate: type a positive whole number, e.g. 115200"))
        self._update_open_button()

    def _update_settings_tooltip(self, *_args) -> None:
        self.settings_button.setToolTip(self.tr(
            "Line settings: {summary}. Data bits, parity, stop bits and flow control apply "
            "the next time the port opens.").format(summary=self.settings_popup.summary()))

    def _on_modem_line(self, line: str, on: bool) -> None:
        # Any state but closed means a link is running (or about to): the controller queues
        # the change for the port.  Closed, the box only says what the next open will set.
        if self._status.state is not LinkState.CLOSED:
            self.modem_line_changed.emit(line, on)

    # -- open and close ------------------------------------------------------------------------

    def _toggle_open(self) -> None:
        if self._status.state is LinkState.CLOSED:
            self._request_open()
        else:
            self._close_requested = True
            self.close_requested.emit()

    def _open_from_keyboard(self) -> None:
        if self._status.state is LinkState.CLOSED:
            self._request_open()

    def _request_open(self) -> None:
        try:
            settings = self.line_settings()
        except ValueError as e:
            self._settings_problem = str(e)
            self._update_problem_line()
            return
        self._settings_problem = ""
        self._close_requested = False
        reconnect = self.reconnect_check.isChecked()
        # Shown before emitting: a window that fails synchronously and calls show_status from
        # its slot must not be overwritten by this.
        self.show_status(LinkStatus(LinkState.OPENING, settings.url))
        self.open_requested.emit(settings, reconnect)

    def _update_open_button(self) -> None:
        closed = self._status.state is LinkState.CLOSED
        baud_ok = self.baud() is not None
        # Close must always be possible; Open only with a baud rate that can be opened.
        self.open_button.setEnabled(not closed or baud_ok)
        self.open_button.setToolTip(
            self.tr("Close the port (the chassis is sent zero velocity first)") if not closed
            else self.tr("Open the port") if baud_ok
            else self.tr("Fix the baud rate first"))

    def _update_problem_line(self) -> None:
        text = self._settings_problem or self._baud_problem \
            or _in_words(self._link_problem) or self._scan_problem
        self.problem_label.setText(text)
        self.problem_label.setToolTip(text)  # the whole of it, when two lines cut it short
        self.problem_label.setVisible(bool(text))


def _in_words(problem) -> str:
    """What the link said (a Message, or a lost port's reason and then the reconnect's),
    in the window's language."""
    if isinstance(problem, tuple):
        return "; ".join(_in_words(p) for p in problem)
    return as_text(problem, QCoreApplication.translate)


def _as_int(value: object) -> int | None:
    try:
        return int(str(value))
    except (TypeError, ValueError):
        return None


def _as_stop_bits(value: object) -> float | None:
    try:
        number = float(str(value))
    except (TypeError, ValueError):
        return None
    for bits in _STOP_BITS:
        if number == bits:
            return bits
    return None


def _as_bool(value: object) -> bool | None:
    # An ini file gives back "true"/"false" strings; the native backends give bools.
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    if text in ("true", "1", "yes", "on"):
        return True
    if text in ("false", "0", "no", "off"):
        return False
    return None


__all__ = ["DEFAULT_URL", "ElidedLabel", "LineSettingsPopup", "PortBar", "PortCombo"]
