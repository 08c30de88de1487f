"""Tools → Verify chassis…: the guided post-flash check in the window.  The person picks the
setup, reads what to do for it, confirms, and watches each check of ``assistant.verify`` turn
green, amber, red or grey with its value; then saves the report (JSON and HTML) and opens it.

The run is the command line's (``assistant.verify.Runner``) on the window's open link, in a
thread of its own; its evidence is fed from the window's drain.  It registers with the window's
``Outgoing`` as an activity, so STOP, Space and Esc (here or in the window), closing this
dialog or the window end it, and zero is sent.  Meanwhile the drive panel cannot be armed and
the send pane and the modes page are disabled: nothing fights the check's commands.

Which thread: everything here runs in the GUI thread, except ``_run`` (the runner's thread)
and the operator's questions, which block that thread until the GUI thread has the answer.
"""
from __future__ import annotations

import hashlib
import html
import json
import os
import pathlib
import threading
import time

from PySide6.QtCore import QStandardPaths, Qt, QTimer, QUrl, Signal, Slot
from PySide6.QtGui import QBrush, QCloseEvent, QColor, QDesktopServices, QKeySequence, QShortcut
from PySide6.QtWidgets import (QAbstractItemView, QButtonGroup, QCheckBox, QComboBox, QDialog,
                               QFileDialog, QFormLayout, QGroupBox, QHBoxLayout, QHeaderView,
                               QInputDialog, QLabel, QLineEdit, QMessageBox, QProgressBar,
                               QPushButton, QRadioButton, QTableWidget, QTableWidgetItem,
                               QVBoxLayout)

from .. import __version__
from ..link import LinkState
from ..messages import Both, in_language
from ..protocol import encode_command
from ..protocol.fields import Text
from ..chassis_models import model_from_url
from ..session.outgoing import Activity, Source, StopCause
from ..verify import (CheckDone, CheckStarted, Driving, Evidence, Finished, Plan, Runner, Waiting,
                      build_report, to_html, validate)
from ..verify.checks import unit_in
from ..verify.runner import INCOMPLETE, MODELS, port_lost
from ..verify.report import port_and_line, run_remarks
from .boundary import qt_override
from .retranslating import Retranslating
from .task import Task

SETUPS = ("bench", "stand", "floor")
# The verdicts' colours: green, amber, red, grey (n/a and info), and a check not judged yet.
COLOURS = {"pass": "#2e7d32", "warn": "#b35900", "fail": "#c62828", "n/a": "#757575",
           "info": "#546e7a"}
PENDING = "#9e9e9e"
RUNNING_BG = "#fff8e1"
VERDICT_BG = {"pass": "#e8f5e9", "warn": "#fff3e0", "fail": "#ffebee"}
COMMAND_RATE_HZ = 20.0  # chassis seconds: a sim at timescale K streams K times as often
MAX_COMMAND_RATE_HZ = 200.0
COL_CHECK, COL_VERDICT, COL_VALUE, COL_LIMIT, COL_WHY = range(5)
UNITS = {"vx": "m/s", "vy": "m/s", "vz": "rad/s"}
# Why a run was stopped from the window: the report keeps the English, the window says the
# Chinese (Both.get), and the checks not judged say it in their own "why".
STOP_REASONS = {StopCause.STOP: Both("Stop", "停止"),
                StopCause.TYPED_SPACE: Both("Stop (Space)", "停止（输入了空格）"),
                StopCause.PORT_CLOSED: Both("the port was closed", "串口已关闭"),
                StopCause.LINK_LOST: Both("the port went away", "串口已断开"),
                StopCause.WINDOW_CLOSED: Both("the window was closed", "主窗口已关闭"),
                StopCause.SUSPENDED: Both("the program was suspended", "程序已挂起")}
DIALOG_CLOSED = Both("the dialog was closed", "对话框已关闭")


def sha256_of(path: str) -> dict:
    """The flashed file's name, SHA-256 and size, as the report records them."""
    digest, size = hashlib.sha256(), 0
    with open(path, "rb") as f:
        while chunk := f.read(1 << 20):
            digest.update(chunk)
            size += len(chunk)
    return {"name": os.path.basename(path), "sha256": digest.hexdigest(), "bytes": size}


def value_text(result, lang: str = "en") -> str:
    value = result.value
    if value is None:
        return "–"
    if isinstance(value, (int, float)):
        return f"{value:g} {unit_in(result.unit, lang)}".strip()
    return str(value)


def default_folder() -> str:
    """Where reports go unless the person picks another folder: Documents/WHEELTEC verify."""
    docs = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.DocumentsLocation)
    return str(pathlib.Path(docs or pathlib.Path.home()) / "WHEELTEC verify")


class _Question:
    """One question to the person, asked in the GUI thread, waited for in the runner's."""

    def __init__(self, kind: str, text: Text) -> None:
        self.kind, self.text = kind, text
        self.answer: bool | float | None = None
        self.answered = threading.Event()


class _Operator:
    """The runner's operator (imu.tilt, floor.distance): each question is a dialog in the GUI
    thread; the runner's thread waits for it, and an aborted run stops waiting (no answer)."""

    def __init__(self, report, aborted) -> None:
        self._report, self._aborted = report, aborted

    def _ask(self, kind: str, text: Text):
        q = _Question(kind, text)
        self._report(q)  # to the GUI thread (Task.report), where _on_progress asks it
        while not q.answered.wait(0.05):
            if self._aborted():
                return None
        return q.answer

    def confirm(self, text: Text) -> bool:
        return bool(self._ask("confirm", text))

    def ask_number(self, text: Text) -> float | None:
        answer = self._ask("number", text)
        return float(answer) if isinstance(answer, (int, float)) else None


class VerifyDialog(Retranslating, QDialog):
    """The guided check.  ``start()`` begins a run with what the form says; ``stop()`` ends it
    through the window's Stop path; ``save()`` writes the report.  Signals (GUI thread):
    ``finished_run(verdict, aborted)`` once a run has ended and its report is built."""

    finished_run = Signal(str, str)

    def __init__(self, window, connection=None) -> None:
        super().__init__(window)
        self.setObjectName("verifyDialog")
        self.main_window = window
        # the port it checks (ui/connection.py; the window's current one)
        self.connection = connection if connection is not None else window.connection
        self.runner: Runner | None = None
        self.report: dict | None = None
        self.saved: tuple[str, str] | None = None  # (json, html) of the last save
        self.open_after_save = True
        self._task: Task | None = None  # the run's, from start() until _end_run()
        self._plan: Plan | None = None
        self._rows: dict[str, int] = {}
        self._results: dict[str, object] = {}
        self._running_id: str | None = None
        self._started_at = 0.0
        self._t0 = 0.0
        self._firmware: dict | None = None
        self._context: dict = {}
        self._saved_rate: float | None = None
        self._link = None
        self._planned_for = self.connection.controller.link  # the link the table was last set out for
        self._drive_text = self._wait_text = ""  # what the run drives, what it waits for
        self._said: dict = {}  # label -> what makes its text (see _put)
        self._build()
        self.connection.outgoing.add_stopper(self._on_outgoing_stop)
        self.connection.controller.status_changed.connect(self._on_link_status)
        self.retranslate()
        self._show_plan()
        self._update_buttons()

    # -- building ---------------------------------------------------------------------------

    def _build(self) -> None:
        self.setMinimumWidth(860)
        self.setup_group = QButtonGroup(self)
        self.setup_buttons = {}
        setups = QHBoxLayout()
        for i, setup in enumerate(SETUPS):
            button = QRadioButton(objectName=f"setup_{setup}")
            self.setup_group.addButton(button, i)
            self.setup_buttons[setup] = button
            setups.addWidget(button)
        setups.addStretch(1)
        self.setup_buttons["stand"].setChecked(True)
        self.instruction = QLabel(objectName="verifyInstruction")
        self.instruction.setWordWrap(True)
        self.instruction.setTextFormat(Qt.TextFormat.RichText)
        self.confirm_check = QCheckBox(objectName="verifyConfirm")
        self.boot_check = QCheckBox(objectName="verifyBoot")
        self.ask_check = QCheckBox(objectName="verifyAsk")

        self.model_combo = QComboBox(objectName="verifyModel")
        for model in MODELS + ("unknown",):
            self.model_combo.addItem(model, model)
        self.firmware_edit = QLineEdit(objectName="verifyFirmware", readOnly=True)
        self.firmware_button = QPushButton(objectName="verifyFirmwareButton")
        self.firmware_sha = QLabel(objectName="verifyFirmwareSha")
        self.firmware_sha.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        firmware = QHBoxLayout()
        firmware.addWidget(self.firmware_edit, 1)
        firmware.addWidget(self.firmware_button)
        self.operator_edit = QLineEdit(objectName="verifyOperator")
        self.notes_edit = QLineEdit(objectName="verifyNotes")
        self.folder_edit = QLineEdit(objectName="verifyFolder")
        saved_folder = self.main_window.settings.value("verify/folder")
        self.folder_edit.setText(saved_folder if isinstance(saved_folder, str) and saved_folder
                                 else default_folder())
        self.folder_button = QPushButton(objectName="verifyFolderButton")
        folder = QHBoxLayout()
        folder.addWidget(self.folder_edit, 1)
        folder.addWidget(self.folder_button)
        self.form = QFormLayout()
        self._form_labels = [QLabel() for _ in range(5)]
        for label, field in zip(self._form_labels, (self.model_combo, firmware, self.firmware_sha,
                                                    self.operator_edit, self.notes_edit)):
            self.form.addRow(label, field)
        self._folder_label = QLabel()
        self.form.addRow(self._folder_label, folder)
        self.setup_box = QGroupBox()
        box = QVBoxLayout(self.setup_box)
        box.addLayout(setups)
        box.addWidget(self.instruction)
        box.addWidget(self.confirm_check)
        box.addWidget(self.boot_check)
        box.addWidget(self.ask_check)
        box.addLayout(self.form)

        self.table = QTableWidget(0, 5, objectName="verifyTable")
        self.table.setEditTriggers(QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.table.verticalHeader().setVisible(False)
        # one line a row: the whole stand check (18 rows) in sight without scrolling
        self.table.verticalHeader().setDefaultSectionSize(self.fontMetrics().height() + 8)
        self.table.setWordWrap(False)
        header = self.table.horizontalHeader()
        for col in (COL_CHECK, COL_VERDICT, COL_VALUE, COL_LIMIT):
            header.setSectionResizeMode(col, QHeaderView.ResizeMode.ResizeToContents)
        header.setSectionResizeMode(COL_WHY, QHeaderView.ResizeMode.Stretch)

        self.now_label = QLabel(objectName="verifyNow")
        self.now_label.setWordWrap(True)
        self.progress = QProgressBar(objectName="verifyProgress")
        self.progress.setRange(0, 1000)
        self.progress.setValue(0)
        self.progress.setTextVisible(False)
        self.verdict_label = QLabel(objectName="verifyVerdict")
        self.verdict_label.setTextFormat(Qt.TextFormat.RichText)
        self.verdict_label.setWordWrap(True)
        self.verdict_label.setMinimumHeight(2 * self.verdict_label.fontMetrics().height() + 8)
        self.saved_label = QLabel(objectName="verifySaved")
        self.saved_label.setTextFormat(Qt.TextFormat.RichText)
        self.saved_label.setWordWrap(True)
        self.saved_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextBrowserInteraction)
        self.saved_label.setOpenExternalLinks(True)

        self.start_button = QPushButton(objectName="verifyStart")
        self.start_button.setDefault(True)
        self.stop_button = QPushButton(objectName="verifyStop")
        self.stop_button.setFocusPolicy(Qt.FocusPolicy.NoFocus)  # Space is Stop, not a click
        self.stop_button.setStyleSheet(
            "QPushButton#verifyStop { background: #c62828; color: white; font-weight: bold;"
            " padding: 6px 18px; border-radius: 4px; } QPushButton#verifyStop:disabled"
            " { background: #e0a0a0; }")
        self.save_button = QPushButton(objectName="verifySave")
        self.close_button = QPushButton(objectName="verifyClose")
        self.close_button.setAutoDefault(False)
        buttons = QHBoxLayout()
        buttons.addWidget(self.start_button)
        buttons.addWidget(self.stop_button)
        buttons.addStretch(1)
        buttons.addWidget(self.save_button)
        buttons.addWidget(self.close_button)

        outer = QVBoxLayout(self)
        outer.addWidget(self.setup_box)
        outer.addWidget(self.verdict_label)
        outer.addWidget(self.table, 1)
        outer.addWidget(self.now_label)
        outer.addWidget(self.progress)
        outer.addWidget(self.saved_label)
        outer.addLayout(buttons)
        # 1000×900, or the screen's room less a title bar: on a 1366×768 laptop its buttons
        # were below the screen's edge
        room = self.main_window.screen().availableGeometry()
        self.resize(min(1000, room.width()), min(900, room.height() - 48))

        # Space and Esc stop a run (as in the window); they are live only while one runs, so
        # a space typed into the operator's name before it is a space.
        self._stop_keys = []
        for key in (Qt.Key.Key_Space, Qt.Key.Key_Escape):
            shortcut = QShortcut(QKeySequence(key), self)
            shortcut.setContext(Qt.ShortcutContext.WindowShortcut)
            shortcut.setEnabled(False)
            shortcut.activated.connect(self.stop)
            self._stop_keys.append(shortcut)

        self.setup_group.idToggled.connect(lambda _id, on: on and self._on_setup())
        self.confirm_check.toggled.connect(self._update_buttons)
        self.model_combo.currentIndexChanged.connect(self._on_model_picked)
        self.firmware_button.clicked.connect(self._pick_firmware)
        self.folder_button.clicked.connect(self._pick_folder)
        self.start_button.clicked.connect(self.start)
        self.stop_button.clicked.connect(self.stop)
        self.save_button.clicked.connect(self.save)
        self.close_button.clicked.connect(self.close)
        self._model_source = "unknown"
        self._follow_port_model()

    def retranslate(self) -> None:
        self.setWindowTitle(self.tr("Verify chassis"))
        self.setup_box.setTitle(self.tr("Setup"))
        names = {"bench": self.tr("Bench: no motion"),
                 "stand": self.tr("Stand: wheels off the ground"),
                 "floor": self.tr("Floor: room to move")}
        for setup, button in self.setup_buttons.items():
            button.setText(names[setup])
        self.boot_check.setText(self.tr("I am switching it on now: watch the boot gate and the "
                                        "self-test as checks"))
        self.ask_check.setText(self.tr("Ask me for the optional checks (tilt it by 20°, the "
                                       "distance it drove on the floor)"))
        for label, text in zip(self._form_labels, (self.tr("Model"), self.tr("Firmware file"),
                                                   self.tr("SHA-256"), self.tr("Operator"),
                                                   self.tr("Notes"))):
            label.setText(text)
        self._folder_label.setText(self.tr("Reports folder"))
        self.firmware_button.setText(self.tr("Choose…"))
        self.folder_button.setText(self.tr("Change…"))
        self.firmware_edit.setPlaceholderText(self.tr("optional: the flashed .hex or .bin"))
        self.operator_edit.setPlaceholderText(self.tr("who runs the check"))
        self.notes_edit.setPlaceholderText(self.tr("free text for the report"))
        self.table.setHorizontalHeaderLabels([self.tr("Check"), self.tr("Verdict"),
                                              self.tr("Value"), self.tr("Limit"),
                                              self.tr("Why")])
        self.start_button.setText(self.tr("Start"))
        self.stop_button.setText(self.tr("STOP (Space)"))
        self.save_button.setText(self.tr("Save report"))
        self.close_button.setText(self.tr("Close"))
        self.model_combo.setItemText(self.model_combo.findData("unknown"), self.tr("unknown"))
        for label, make in self._said.items():
            if make is not None:
                label.setText(make())
        self._setup_texts()
        if hasattr(self, "start_button"):
            self._update_buttons()  # its tooltips
        # The window switches its language after Qt's catalogs: the check texts follow then.
        # (with the dialog as the context: a dialog deleted meanwhile is not called)
        QTimer.singleShot(0, self, self._refresh_texts)

    @property
    def lang(self) -> str:
        return self.main_window.lang

    # -- the form ---------------------------------------------------------------------------

    @property
    def setup(self) -> str:
        return SETUPS[max(0, self.setup_group.checkedId())]

    def set_setup(self, setup: str) -> None:
        self.setup_buttons[setup].setChecked(True)

    @property
    def model(self) -> str:
        return self.model_combo.currentData()

    def _instruction(self, setup: str) -> str:
        boot = self.tr(
            "After power-on the firmware ignores every command for about 10 s (the boot gate; "
            "on C50X flag_stop stays 0 through it) and then drives itself briefly as a "
            "self-test. A failed self-test sets flag_stop to 1 for good. If you switch it on "
            "now, tick the box below; otherwise a flag_stop of 1 at the start fails the "
            "self-test check at once, and a chassis that answers no command with flag_stop 0 "
            "is reported as the self-test / enable switch case (older firmware).")
        if setup == "bench":
            text = self.tr(
                "<b>Bench.</b> Nothing is driven. Switch the chassis on (or leave it on), keep "
                "it still and level: the link, the battery and the IMU are checked at rest.")
        elif setup == "stand":
            text = self.tr(
                "<b>Stand.</b> Put the chassis on a stand with <b>every wheel off the "
                "ground</b>, then switch it on. Each axis it has is driven at 0.1 m/s or "
                "0.5 rad/s, forward and back, for a few seconds; then zero.")
        else:
            text = self.tr(
                "<b>Floor.</b> Put the chassis on the floor with <b>about 1 m clear all "
                "around</b>, then switch it on. It drives each axis at 0.1 m/s or 0.5 rad/s, "
                "forward and back, and turns on the spot; then zero.")
        return f"{text}<br>{boot}<br>" + self.tr(
            "STOP, Space or Esc ends the check at once and sends zero.")

    def _setup_texts(self) -> None:
        setup = self.setup
        self.instruction.setText(self._instruction(setup))
        self.confirm_check.setVisible(setup != "bench")
        self.confirm_check.setText(
            self.tr("The wheels are off the ground: it may drive") if setup == "stand"
            else self.tr("The floor is clear around it: it may drive"))

    @Slot()
    def _on_setup(self) -> None:
        self._setup_texts()
        self.confirm_check.setChecked(False)  # a new setup is confirmed anew
        if self._task is None:
            self._show_plan()
        self._update_buttons()

    def _follow_port_model(self) -> None:
        """The model the port names (sim://mec); else the drive panel's pick."""
        status = self.connection.controller.status
        url_model = model_from_url(status.url) if status is not None else None
        model = url_model or self.main_window.drive_panel.model.chassis
        blocked = self.model_combo.blockSignals(True)
        self.model_combo.setCurrentIndex(max(0, self.model_combo.findData(model)))
        self.model_combo.blockSignals(blocked)
        self._model_source = "url" if url_model else "window"

    @Slot()
    def _on_model_picked(self) -> None:
        self._model_source = "window"
        self._show_plan()

    @Slot()
    def _pick_firmware(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, self.tr("The flashed firmware file"), "",
                                              self.tr("Firmware (*.hex *.bin *.elf *.axf);;"
                                                      "All files (*)"))
        if path:
            self.set_firmware(path)

    def set_firmware(self, path: str) -> None:
        try:
            self._firmware = sha256_of(path)
        except OSError as e:
            self._firmware = None
            self.firmware_edit.clear()
            self.firmware_sha.setText(self.tr("cannot read it: {error}").format(error=e.strerror))
            return
        self.firmware_edit.setText(path)
        self.firmware_sha.setText(f"{self._firmware['sha256']}  ({self._firmware['bytes']} B)")

    @Slot()
    def _pick_folder(self) -> None:
        folder = QFileDialog.getExistingDirectory(self, self.tr("Where the reports go"),
                                                  self.folder_edit.text())
        if folder:
            self.folder_edit.setText(folder)

    @property
    def running(self) -> bool:
        return self._task is not None and not self._task.wait(0)

    @Slot()
    def _update_buttons(self) -> None:
        status = self.connection.controller.status
        port_open = status is not None and status.state == LinkState.OPEN
        running = self._task is not None
        confirmed = self.setup == "bench" or self.confirm_check.isChecked()
        self.start_button.setEnabled(port_open and not running and confirmed)
        self.start_button.setToolTip("" if port_open else self.tr("Open a port first."))
        self.stop_button.setEnabled(running)
        self.save_button.setEnabled(self.report is not None and not running)
        self.setup_box.setEnabled(not running)
        for shortcut in self._stop_keys:
            shortcut.setEnabled(running)

    # -- the table --------------------------------------------------------------------------

    def _show_plan(self) -> None:
        """Every check the run will report, grey, before it starts; nothing of an earlier run
        (its verdict, its report) stays over the grey table — another port opened, another
        setup or model picked."""
        self._plan = Plan(self.setup, self.model, motion=self.setup != "bench")
        self._results = {}
        self._running_id = None
        self._fill_rows(self._plan.checks())
        self.report, self.saved = None, None
        for label in (self.verdict_label, self.now_label, self.saved_label):
            self._put(label, None)
        self._update_buttons()  # nothing to save

    def _fill_rows(self, checks) -> None:
        self._checks = list(checks)
        self._rows = {c.id: i for i, c in enumerate(self._checks)}
        self.table.setRowCount(len(self._checks))
        for row, check in enumerate(self._checks):
            for col in range(5):
                if self.table.item(row, col) is None:
                    self.table.setItem(row, col, QTableWidgetItem())
            self._paint_row(check.id)

    def _refresh_texts(self) -> None:
        for check in getattr(self, "_checks", []):
            self._paint_row(check.id)

    def row_of(self, check_id: str) -> int:
        return self._rows[check_id]

    def verdict_of(self, check_id: str) -> str | None:
        """The verdict the table shows for a check (None: not judged yet)."""
        result = self._results.get(check_id)
        return result.verdict if result is not None else None

    def _paint_row(self, check_id: str) -> None:
        row = self._rows.get(check_id)
        if row is None:
            return
        check = self._checks[row]
        result = self._results.get(check_id)
        lang = self.lang
        items = [self.table.item(row, col) for col in range(5)]
        items[COL_CHECK].setText(f"{check.id}  {check.title.get(lang)}")
        items[COL_CHECK].setToolTip(check.explain.get(lang))
        if result is None:
            running = check_id == self._running_id
            items[COL_VERDICT].setText(self.tr("running…") if running else "–")
            items[COL_VALUE].setText("")
            items[COL_LIMIT].setText(in_language(check.limit, lang))
            items[COL_WHY].setText("")
            items[COL_WHY].setToolTip("")  # no why of an earlier run over an empty cell
            colour, background = PENDING, RUNNING_BG if running else None
        else:
            items[COL_VERDICT].setText(self._verdict_word(result.verdict))
            items[COL_VALUE].setText(value_text(result, lang))
            items[COL_LIMIT].setText(in_language(result.limit, lang))
            items[COL_WHY].setText(result.why.get(lang))
            items[COL_WHY].setToolTip(result.why.get(lang))
            colour, background = COLOURS[result.verdict], VERDICT_BG.get(result.verdict)
        for col, item in enumerate(items):
            item.setForeground(QBrush(QColor(colour if col in (COL_VERDICT, COL_VALUE)
                                             or result is None else "#202020")))
            item.setBackground(QBrush(QColor(background)) if background else QBrush())
        font = items[COL_VERDICT].font()
        font.setBold(result is not None)
        items[COL_VERDICT].setFont(font)

    def _verdict_word(self, verdict: str) -> str:
        return {"pass": self.tr("pass"), "warn": self.tr("warn"), "fail": self.tr("FAIL"),
                "n/a": self.tr("n/a"), "info": self.tr("info")}[verdict]

    # -- a run ------------------------------------------------------------------------------

    @Slot()
    def start(self) -> None:
        """Begin a run with what the form says (the port must be open; stand and floor must
        be confirmed)."""
        w = self.main_window
        link = self.connection.controller.link
        status = self.connection.controller.status
        if self._task is not None or link is None or status is None \
                or status.state != LinkState.OPEN:
            return
        setup = self.setup
        motion = setup != "bench" and self.confirm_check.isChecked()
        if setup != "bench" and not motion:
            return
        # Whatever else was sending ends, zero goes out, the drive panel disarms.
        w.drive_panel.stop_everything(StopCause.STOP)
        scale = 1.0
        if status.url.lower().startswith("sim://"):
            from ..sim.url import parse_sim_url
            try:
                scale = parse_sim_url(status.url).timescale
            except ValueError:
                scale = 1.0
        model = self.model
        self._plan = plan = Plan(setup, model, motion=motion, boot=self.boot_check.isChecked())
        remarks = run_remarks(model, scale, setup, self.lang, front="window")
        self._context = {"url": status.url, "device": status.device or status.url,
                         "settings": link.settings, "identity": link.identity, "scale": scale,
                         "remarks": remarks, "model_source": self._model_source,
                         "operator": self.operator_edit.text().strip(),
                         "notes": self.notes_edit.text().strip(),
                         "firmware": dict(self._firmware) if self._firmware else None,
                         "confirmed_by": "window" if motion else ""}
        evidence = Evidence(scale)
        task = Task(self._run, "verify run", self)
        task.progress.connect(self._on_progress)
        operator = _Operator(task.report, lambda: self.runner is not None
                             and self.runner.aborted) if self.ask_check.isChecked() else None
        self.runner = Runner(link, evidence, plan, on_event=task.report,
                             operator=operator)
        self.report, self.saved = None, None
        self._results, self._running_id = {}, None
        self._fill_rows(self.runner.checks)
        self._put(self.verdict_label, None)
        self._put(self.saved_label, None)
        self.progress.setValue(0)
        # Commands at the command line's pace in chassis time (a sim at 4× real time is given
        # them 4× as often), restored when the run ends.
        self._saved_rate = link.command_rate
        link.command_rate = min(MAX_COMMAND_RATE_HZ, max(link.command_rate,
                                                         COMMAND_RATE_HZ * scale))
        self._link = link
        self.connection.set_verifying(evidence)
        w.drive_panel.set_locked(True)
        w.send_pane.setEnabled(False)
        modes = getattr(w, "_modes_panel", None)
        if modes is not None:
            modes.setEnabled(False)
        self._drive_text = self._wait_text = ""
        self._show_activity()
        self._started_at, self._t0 = time.time(), time.monotonic()
        self._task = task
        self._update_buttons()
        task.start()

    def _run(self, report) -> None:
        """The runner's thread (a Task's work): run() always ends by sending zero, then
        Finished."""
        runner = self.runner
        try:
            runner.run()
        except Exception as e:  # the run ends, zero was sent; the GUI hears it as aborted
            runner.abort(Both(f"the check failed: {e!r}", f"检查出错：{e!r}"))
            try:
                runner.commander.stop_motion(resend=True)
            finally:
                report(Finished((), runner.abort_reason))

    @Slot()
    def stop(self) -> None:
        """STOP, Space, Esc: the window's Stop path (every pane's sending ends, this run with
        them through its stopper, and zero goes out)."""
        self.main_window.drive_panel.stop()

    def _on_outgoing_stop(self, cause: StopCause) -> None:
        """Outgoing.stop: any stop of the window (STOP, Space, Esc, closing the port or the
        window, the port lost) ends the run; the runner sends zero on its way out."""
        runner = self.runner
        if runner is not None and self._task is not None and not runner.aborted:
            runner.abort(STOP_REASONS[cause])
        self.connection.outgoing.end(Source.VERIFY)

    @Slot(object)
    def _on_link_status(self, status) -> None:
        if self.runner is not None and self._task is not None and status is not None \
                and status.state != LinkState.OPEN and not self.runner.aborted:
            self.runner.abort(port_lost(status.reason or status.state.value))
        self._update_buttons()
        link = self.connection.controller.link
        # Another port (not the same one back after a reconnect, nor a status said again):
        # a fresh plan, and nothing of the last port's run (see _show_plan).
        if self._task is None and status is not None and status.state == LinkState.OPEN \
                and link is not self._planned_for:
            self._planned_for = link
            self._follow_port_model()
            self._show_plan()

    def abort_and_wait(self, reason: str, timeout_s: float = 3.0) -> None:
        """End a run now (zero from the window's Stop path and from the runner) and join its
        thread; what it judged stays in the table."""
        if self._task is None:
            return
        if self.runner is not None:
            self.runner.abort(reason)
        self.main_window.drive_panel.stop_everything(StopCause.STOP)
        self._task.wait(timeout_s)

    def shutdown(self) -> None:
        """The window closes: the run ends and its thread is joined (before the port closes,
        which sends zero once more)."""
        task = self._task
        if task is not None:
            if self.runner is not None:
                self.runner.abort(STOP_REASONS[StopCause.WINDOW_CLOSED])
            task.wait(3.0)
        self._end_run()

    def _show_activity(self) -> None:
        """What the run does now, on the drive panel's state line (through Outgoing)."""
        what = "; ".join(t for t in (self._drive_text, self._wait_text) if t) \
            or self.tr("starting")
        frame = b""
        runner = self.runner
        if runner is not None and runner.aborted:
            return  # stopped: the last events of its way out are no activity
        if self._link is not None:
            c = self._link.command
            frame = encode_command(c.vx, c.vy, c.vz)
        self.connection.outgoing.show(Activity(Source.VERIFY, frame, name=what))
        self._put(self.now_label, None)
        self.now_label.setText(self.tr("Now: {what}").format(what=what))

    @Slot(object)
    def _on_progress(self, event) -> None:
        """What the run's thread handed over: a question for the operator, or the runner's
        event (GUI thread)."""
        if isinstance(event, _Question):
            self._on_question(event)
        else:
            self._on_event(event)

    def _on_event(self, event) -> None:
        if isinstance(event, CheckStarted):
            self._running_id = event.id
            self._paint_row(event.id)
            self.table.scrollToItem(self.table.item(self._rows.get(event.id, 0), 0))
        elif isinstance(event, CheckDone):
            r = event.result
            self._results[r.id] = r
            if self._running_id == r.id:
                self._running_id = None
            self._paint_row(r.id)
        elif isinstance(event, Waiting):
            if self._task is None:
                return
            what = event.what.get(self.lang)
            total = event.total_s or 1.0
            self.progress.setValue(1000 if event.finished else
                                   int(1000 * min(1.0, event.done_s / total)))
            self._wait_text = "" if event.finished else self.tr(
                "{what} ({done:.1f} of {total:.1f} s)").format(what=what, done=event.done_s,
                                                               total=event.total_s)
            self._show_activity()
        elif isinstance(event, Driving):
            if self._task is None:
                return
            i = ("vx", "vy", "vz").index(event.axis)
            value = event.command[i]
            self._drive_text = self.tr("driving {axis} {value:g} {unit}").format(
                axis=event.axis, value=value, unit=UNITS[event.axis]) if any(event.command) \
                else self.tr("zero sent")
            self._show_activity()
        elif isinstance(event, Finished):
            self._finished(event)

    def _finished(self, event: Finished) -> None:
        runner, task = self.runner, self._task
        if task is not None:
            task.wait(1.0)  # Finished is the runner's last word: it ends at once
        results = list(event.results)
        for r in results:
            self._results[r.id] = r
        self._refresh_texts()
        self._end_run()
        if runner is None or not results:
            self._put(self.verdict_label, lambda: f"<b style='color:{COLOURS['fail']}'>"
                      + html.escape(self.tr("INCOMPLETE") + "  " + self.tr(
                          "The check ended: {reason}").format(
                          reason=self._reason_text(event.aborted))) + "</b>")
            self.finished_run.emit(INCOMPLETE, event.aborted)
            return
        c = self._context
        port, line = port_and_line(c["url"], c["device"], c["settings"], c["identity"])
        self.report = build_report(
            runner.checks, results, runner.measured, runner.plan, port=port, line=line,
            model_source=c["model_source"], firmware=c["firmware"], operator=c["operator"],
            notes=c["notes"], remarks=c["remarks"], motion_confirmed_by=c["confirmed_by"],
            started=self._started_at, duration_s=time.monotonic() - self._t0,
            tool_version=__version__, aborted=event.aborted, time_scale=c["scale"])
        verdict = self.report["verdict"]  # incomplete when it was cut short: never a pass
        self._put(self.verdict_label, lambda: self._verdict_html(verdict, event.aborted))
        self._put(self.now_label, lambda: self.tr("Done. Save the report to keep it."))
        self._update_buttons()
        self.finished_run.emit(verdict, event.aborted)

    def _verdict_html(self, verdict: str, aborted: str) -> str:
        s = self.report["summary"]
        counts = self.tr("{p} pass, {w} warn, {f} fail, {n} n/a, {i} info").format(
            p=s["pass"], w=s["warn"], f=s["fail"], n=s["n/a"], i=s["info"])
        if verdict == INCOMPLETE:
            head = self.tr("INCOMPLETE") + "  " + self.tr(
                "Stopped: {reason}. Zero was sent.").format(reason=self._reason_text(aborted))
            colour = COLOURS["warn"]
        elif verdict == "pass":
            head, colour = self.tr("PASS"), COLOURS["pass"]
        else:
            head, colour = self.tr("FAIL"), COLOURS["fail"]
        return (f"<span style='font-size:16pt; color:{colour}'><b>{html.escape(head)}</b></span>"
                f"  {html.escape(counts)}")

    def _put(self, label: QLabel, make) -> None:
        """A text the run says (its verdict, what it did): ``make()`` now and again after a
        switch of language (None: empty)."""
        self._said[label] = make
        label.setText("" if make is None else make())

    def _reason_text(self, reason: str) -> str:
        """Why a run ended, in the window's language (the report keeps the English)."""
        if isinstance(reason, Both):  # the runner's own words, in both languages
            return reason.get(self.lang)
        return {"Stop": self.tr("STOP"), "Stop (Space)": self.tr("STOP (a space typed)"),
                "the port was closed": self.tr("the port was closed"),
                "the port went away": self.tr("the port went away"),
                "the window was closed": self.tr("the window was closed"),
                "the dialog was closed": self.tr("the dialog was closed")}.get(
            reason, self._port_lost_text(reason))

    def _port_lost_text(self, reason: str) -> str:
        """"the port went away (the link's words)": the words stay, the sentence is translated."""
        lead = "the port went away ("
        if reason.startswith(lead) and reason.endswith(")"):
            return self.tr("the port went away") + " (" + reason[len(lead):]
        return reason

    def _end_run(self) -> None:
        """Everything the run changed in the window goes back (GUI thread)."""
        if self._task is None:
            return
        self._task.deleteLater()  # its thread has ended (or, cut short, says no more)
        self._task = None
        w = self.main_window
        link = getattr(self, "_link", None)
        if link is not None and self._saved_rate is not None:
            link.command_rate = self._saved_rate
        self._saved_rate = None
        self.connection.set_verifying(None)
        w.drive_panel.set_locked(False)
        w.send_pane.setEnabled(True)
        modes = getattr(w, "_modes_panel", None)
        if modes is not None:
            modes.setEnabled(True)
        self.connection.outgoing.end(Source.VERIFY)
        self.progress.setValue(0)
        self.confirm_check.setChecked(False)  # the next run is confirmed anew
        self._update_buttons()

    # -- the operator's questions (GUI thread; the runner's thread waits) -------------------

    @Slot(object)
    def _on_question(self, q: _Question) -> None:
        text = q.text.get(self.lang)
        if self.runner is None or self.runner.aborted:
            q.answered.set()
            return
        if q.kind == "confirm":
            q.answer = QMessageBox.question(self, self.tr("Verify chassis"), text) \
                == QMessageBox.StandardButton.Yes
        else:
            value, ok = QInputDialog.getDouble(self, self.tr("Verify chassis"), text, 0.0, 0.0,
                                               100.0, 3)
            q.answer = value if ok and value > 0 else None
        q.answered.set()

    # -- the report -------------------------------------------------------------------------

    def default_names(self) -> tuple[str, str]:
        r = self.report or {}
        stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(self._started_at or time.time()))
        model = (r.get("model") or {}).get("name", self.model)
        base = f"verify-{r.get('setup', self.setup)}-{model}-{stamp}"
        folder = pathlib.Path(self.folder_edit.text().strip() or default_folder())
        return str(folder / f"{base}.json"), str(folder / f"{base}.html")

    @Slot()
    def save(self) -> tuple[str, str] | None:
        """Write the report as JSON (the source of truth) and HTML in the reports folder, and
        open the HTML.  Returns the two paths (None when nothing was written)."""
        if self.report is None:
            return None
        problems = validate(self.report)
        json_path, html_path = self.default_names()
        try:
            if problems:
                raise ValueError("; ".join(problems[:3]))
            os.makedirs(os.path.dirname(json_path), exist_ok=True)
            with open(json_path, "w", encoding="utf-8") as f:
                f.write(json.dumps(self.report, ensure_ascii=False, indent=1) + "\n")
            with open(html_path, "w", encoding="utf-8") as f:
                f.write(to_html(self.report, "zh" if self.lang.startswith("zh") else "en"))
        except (OSError, ValueError) as e:
            error = getattr(e, "strerror", None) or str(e)
            self._put(self.saved_label, lambda: f"<span style='color:{COLOURS['fail']}'>"
                      + html.escape(self.tr("The report was not saved: {error}").format(
                          error=error)) + "</span>")
            return None
        self.main_window.settings.setValue("verify/folder", self.folder_edit.text().strip())
        self.saved = (json_path, html_path)
        links = " · ".join(f"<a href='{QUrl.fromLocalFile(p).toString()}'>{html.escape(p)}</a>"
                           for p in (html_path, json_path))
        self._put(self.saved_label, lambda: html.escape(self.tr("Saved:")) + " " + links)
        if self.open_after_save:
            QDesktopServices.openUrl(QUrl.fromLocalFile(html_path))
        return self.saved

    # -- closing ----------------------------------------------------------------------------

    @qt_override(degrade=lambda self, event: self.abort_and_wait(DIALOG_CLOSED))
    def closeEvent(self, event: QCloseEvent) -> None:
        # Closed during a run: it ends, zero is sent, and the table keeps what it judged.
        if self._task is not None:
            self.abort_and_wait(DIALOG_CLOSED)
        super().closeEvent(event)

    @qt_override()
    def reject(self) -> None:  # Esc, when no run is going (during one, Esc is STOP)
        if self.running:
            self.stop()
            return
        super().reject()


__all__ = ["VerifyDialog", "default_folder", "sha256_of"]
