"""The window's captures (issue 13): Record with its Marker, the black box that always holds the
last ten minutes, File → Open capture… with its transport bar, and File → Export….

``assistant.capture`` is imported when first needed (the first port opened, a menu chosen),
not while the window starts.  Which thread: the GUI thread, except a ``Task``'s work (an
export, a black box saved; ui/task.py) and a recording's failure callback, which comes from
the link's thread and is handed over through a queued signal.
"""
from __future__ import annotations

import logging
import os
import shutil
import tempfile
import time
from typing import Callable

from PySide6.QtCore import QCoreApplication, QObject, QPointF, QRectF, QSettings, QStandardPaths, \
    Qt, QTimer, Signal, Slot
from PySide6.QtGui import QAction, QColor, QCursor, QGuiApplication, QKeySequence, QPainter, \
    QPen, QPolygonF
from PySide6.QtWidgets import (QComboBox, QDialog, QDialogButtonBox, QFileDialog, QFormLayout,
                               QHBoxLayout, QLabel, QLineEdit, QMenu, QMessageBox, QProgressBar,
                               QPushButton, QSizePolicy, QSlider, QStyle, QStyleOptionSlider,
                               QToolButton, QVBoxLayout, QWidget)

from ..chassis_models import model_from_url
from ..link import LineSettings, LinkState
from ..messages import as_text, reason_of
from ..session.drive import model_from_header
from .boundary import qt_override
from .display_clock import DisplayClock
from .retranslating import Retranslating
from .task import Task

log = logging.getLogger("wheeltec.ui")

FOLDER_KEY = "capture/folder"
TOGETHER_KEY = "capture/oneForAllPorts"  # several ports open: one capture for all (default)
DEFAULT_FOLDER_NAME = "WHEELTEC captures"
# The Record button's clock and size, and the replay's position: on the window's display clock,
# 300 ms (a multiple of its other periods, so they take no wake-ups of their own).
RECORD_TICK_MS = 300
TRANSPORT_TICK_MS = 300
SEEK_SETTLE_MS = 150  # keys held on the slider seek once they rest, not at every step
MESSAGE_MS = 15000  # what the captures say stays in the status bar this long
SPEEDS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 0.0)  # 0: as fast as it can be read
EXPORT_FORMATS = ("csv", "mcap", "pcap")
BLACK_BOX_SOURCE = "black box"
# The link says a refused write in these words (ReplayWriteRefused); the window says it again
# in the user's language, where the user looks.
REFUSED_PREFIX = "not sent: this port is a replayed capture"
MARKER_COLOUR = QColor("#e68a00")
GAP_COLOUR = QColor(211, 47, 47, 170)


def _reason(error: BaseException) -> str:
    """What a capture error says, in the window's language when the core said it as a
    Message (assistant.messages)."""
    return as_text(reason_of(error), QCoreApplication.translate)


def format_duration(seconds: float) -> str:
    """``1:02.3`` (or ``1:02:03.4`` from an hour on): a position in recorded time."""
    seconds = max(0.0, float(seconds))
    tenths = int(seconds * 10)
    h, rest = divmod(tenths, 36000)
    m, rest = divmod(rest, 600)
    s, t = divmod(rest, 10)
    return f"{h}:{m:02d}:{s:02d}.{t}" if h else f"{m}:{s:02d}.{t}"


def format_size(n: int) -> str:
    if n < 1000:
        return f"{n} B"
    for unit, scale in (("kB", 1e3), ("MB", 1e6), ("GB", 1e9)):
        if n < scale * 1000 or unit == "GB":
            return f"{n / scale:.1f} {unit}"
    return f"{n} B"  # pragma: no cover


def default_folder() -> str:
    """Where recordings go until the user picks a folder: a folder of their own in the
    platform's documents folder."""
    docs = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.DocumentsLocation)
    return os.path.join(docs or os.path.expanduser("~"), DEFAULT_FOLDER_NAME)


def unique_path(folder: str, name: str) -> str:
    """``folder/name``, or ``name-2`` and on when a capture of that second is there already."""
    path = os.path.join(folder, name)
    stem, ext = os.path.splitext(path)
    n = 2
    while os.path.exists(path):
        path, n = f"{stem}-{n}{ext}", n + 1
    return path


class MarkSlider(QSlider):
    """The replay's seek slider, with the capture's markers drawn as ticks and its gaps (the
    port lost) as red spans along the groove."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(Qt.Orientation.Horizontal, parent)
        self.setObjectName("replaySlider")
        self._duration = 0.0
        self._markers: tuple[float, ...] = ()
        self._gaps: tuple[tuple[float, float], ...] = ()
        self.setMinimumHeight(24)

    def set_marks(self, duration_s: float, markers, gaps) -> None:
        """``markers``: times (s); ``gaps``: (from, to) spans (s) of the capture."""
        self._duration = max(0.0, float(duration_s))
        self._markers = tuple(float(t) for t in markers)
        self._gaps = tuple((float(a), float(b)) for a, b in gaps)
        self.update()

    def x_of(self, t_s: float) -> float:
        """Where the handle's centre is when the slider stands at ``t_s``."""
        opt = QStyleOptionSlider()
        self.initStyleOption(opt)
        style = self.style()
        groove = style.subControlRect(QStyle.ComplexControl.CC_Slider, opt,
                                      QStyle.SubControl.SC_SliderGroove, self)
        handle = style.subControlRect(QStyle.ComplexControl.CC_Slider, opt,
                                      QStyle.SubControl.SC_SliderHandle, self)
        span = max(1, groove.width() - handle.width())
        frac = 0.0 if self._duration <= 0 else min(1.0, max(0.0, t_s / self._duration))
        return groove.left() + handle.width() / 2 + frac * span

    @qt_override(lambda self, event: QSlider.paintEvent(self, event))
    def paintEvent(self, event) -> None:
        super().paintEvent(event)
        if self._duration <= 0 or not (self._markers or self._gaps):
            return
        painter = QPainter(self)
        try:
            painter.setRenderHint(QPainter.RenderHint.Antialiasing)
            h = self.height()
            for a, b in self._gaps:
                x0, x1 = self.x_of(a), self.x_of(b)
                painter.fillRect(QRectF(x0, h - 6, max(2.0, x1 - x0), 5), GAP_COLOUR)
            painter.setPen(QPen(MARKER_COLOUR, 2))
            painter.setBrush(MARKER_COLOUR)
            for t in self._markers:
                x = self.x_of(t)
                painter.drawLine(QPointF(x, 5), QPointF(x, h - 2))
                painter.drawPolygon(QPolygonF([QPointF(x - 4, 0), QPointF(x + 4, 0),
                                               QPointF(x, 5)]))
        finally:
            painter.end()


class RecordBar(Retranslating, QWidget):
    """Record (with the time and size while recording), the next marker's note, Marker."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("recordBar")
        row = QHBoxLayout(self)
        row.setContentsMargins(0, 0, 0, 0)
        self.record_button = QToolButton(self, objectName="recordButton", checkable=True)
        self.record_button.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextOnly)
        # Room for "■ 0:00:00 · 999.9 MB" up front: the row is not laid out again each tick.
        self.record_button.setMinimumWidth(
            self.record_button.fontMetrics().horizontalAdvance("■ 0:00:00.0 · 999.9 MB") + 16)
        self.note_edit = QLineEdit(self, objectName="markerNote")
        self.note_edit.setMinimumWidth(110)
        self.note_edit.setMaximumWidth(150)
        self.note_edit.setClearButtonEnabled(True)
        self.marker_button = QToolButton(self, objectName="markerButton")
        row.addWidget(self.record_button)
        row.addWidget(self.note_edit)
        row.addWidget(self.marker_button)

    def retranslate(self) -> None:
        self.note_edit.setPlaceholderText(self.tr("marker note"))
        self.note_edit.setToolTip(self.tr(
            "The note the next marker carries (Enter or Ctrl+M writes it); left empty, the "
            "marker is numbered"))
        self.marker_button.setText(self.tr("Marker"))
        self.marker_button.setToolTip(self.tr(
            "Write a marker at this moment into the recording and the black box (Ctrl+M)"))

    def show_recording(self, text: str | None, tip: str) -> None:
        """``text`` None: not recording."""
        button = self.record_button
        blocked = button.blockSignals(True)
        try:
            button.setChecked(text is not None)
        finally:
            button.blockSignals(blocked)
        shown = text if text is not None else self.tr("● Record")
        if button.text() != shown:
            button.setText(shown)
        button.setStyleSheet("QToolButton { color: #c62828; font-weight: bold; }"
                             if text is not None else "")
        button.setToolTip(tip)


class TransportBar(Retranslating, QWidget):
    """A replay's controls: play/pause, speed, the seek slider with markers and gaps, the
    position in recorded time, the markers to jump to, and closing the capture."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("transportBar")
        row = QHBoxLayout(self)
        row.setContentsMargins(0, 2, 0, 2)
        self.title = QLabel(self, objectName="replayTitle")
        self.play_button = QToolButton(self, objectName="playButton")
        self.play_button.setToolButtonStyle(Qt.ToolButtonStyle.ToolButtonTextBesideIcon)
        self.speed_combo = QComboBox(self, objectName="speedCombo")
        for speed in SPEEDS:
            self.speed_combo.addItem("", speed)
        self.speed_combo.setCurrentIndex(SPEEDS.index(1.0))
        self.slider = MarkSlider(self)
        self.slider.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)
        self.position_label = QLabel(self, objectName="replayPosition")
        self.position_label.setMinimumWidth(
            self.position_label.fontMetrics().horizontalAdvance("0:00:00.0 / 0:00:00.0") + 8)
        self.markers_button = QToolButton(self, objectName="markersButton")
        self.markers_button.setPopupMode(QToolButton.ToolButtonPopupMode.InstantPopup)
        self.markers_menu = QMenu(self.markers_button)
        self.markers_button.setMenu(self.markers_menu)
        self.close_button = QToolButton(self, objectName="closeReplayButton")
        for w in (self.title, self.play_button, self.speed_combo):
            row.addWidget(w)
        row.addWidget(self.slider, 1)
        for w in (self.position_label, self.markers_button, self.close_button):
            row.addWidget(w)
        self._paused = False

    def retranslate(self) -> None:
        for i, speed in enumerate(SPEEDS):
            self.speed_combo.setItemText(i, self.tr("max") if speed == 0 else f"{speed:g}×")
        self.speed_combo.setToolTip(self.tr(
            "Replay speed: the recorded pace times this; max: as fast as it can be read"))
        self.slider.setToolTip(self.tr(
            "Where the replay is; drag or click to seek. Orange ticks: markers; red: the port "
            "was lost"))
        self.markers_button.setText(self.tr("Markers"))
        self.markers_button.setToolTip(self.tr("Go to a marker"))
        self.close_button.setText(self.tr("Close capture"))
        self.show_paused(self._paused)

    def show_paused(self, paused: bool) -> None:
        self._paused = paused
        text = self.tr("Play") if paused else self.tr("Pause")
        if self.play_button.text() != text:
            self.play_button.setText(text)
            self.play_button.setIcon(self.style().standardIcon(
                QStyle.StandardPixmap.SP_MediaPlay if paused
                else QStyle.StandardPixmap.SP_MediaPause))


class ExportDialog(QDialog):
    """What to export (the open capture, the last recording, the black box or another file),
    to which format, and where."""

    def __init__(self, sources: list[tuple[str, str]], folder: str,
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("exportDialog")
        self.setWindowTitle(self.tr("Export a capture"))
        self._folder = folder
        self.source_combo = QComboBox(self)
        for label, source in sources:
            self.source_combo.addItem(label, source)
        self.source_combo.addItem(self.tr("Another capture file…"), "")
        self.format_combo = QComboBox(self)
        for fmt, label in (("csv", self.tr("CSV (pandas, PlotJuggler, spreadsheets)")),
                           ("mcap", self.tr("MCAP (Foxglove, PlotJuggler)")),
                           ("pcap", self.tr("pcap (Wireshark)"))):
            self.format_combo.addItem(label, fmt)
        self.out_edit = QLineEdit(self)
        self.out_edit.setMinimumWidth(420)
        browse = QPushButton(self.tr("Browse…"), self)
        browse.clicked.connect(self._browse)
        where = QHBoxLayout()
        where.addWidget(self.out_edit, 1)
        where.addWidget(browse)
        self.note = QLabel(self)
        self.note.setWordWrap(True)
        form = QFormLayout()
        form.addRow(self.tr("Capture:"), self.source_combo)
        form.addRow(self.tr("Format:"), self.format_combo)
        form.addRow(self.tr("Save as:"), where)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok
                                   | QDialogButtonBox.StandardButton.Cancel, self)
        buttons.button(QDialogButtonBox.StandardButton.Ok).setText(self.tr("Export"))
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        column = QVBoxLayout(self)
        column.addLayout(form)
        column.addWidget(self.note)
        column.addWidget(buttons)
        self.source_combo.activated.connect(self._on_source)
        self.format_combo.currentIndexChanged.connect(self._suggest)
        self._other = ""
        self._suggest()

    @property
    def source(self) -> str:
        data = self.source_combo.currentData()
        return data if data else self._other

    @property
    def fmt(self) -> str:
        return self.format_combo.currentData()

    @property
    def out(self) -> str:
        return self.out_edit.text().strip()

    def _on_source(self, _index: int) -> None:
        if not self.source_combo.currentData():
            path, _ = QFileDialog.getOpenFileName(self, self.tr("Export which capture?"),
                                                  self._folder,
                                                  self.tr("Captures (*.wtcap);;All files (*)"))
            if path:
                self._other = path
                self.source_combo.setItemText(self.source_combo.currentIndex(), path)
        self._suggest()

    def _suggest(self, *_args) -> None:
        source = self.source
        if source == BLACK_BOX_SOURCE or not source:
            base = os.path.join(self._folder, time.strftime("wheeltec-blackbox-%Y%m%d-%H%M%S"))
        else:
            base = os.path.splitext(source)[0]
        self.out_edit.setText(f"{base}.{self.fmt}")
        if self.fmt == "csv":
            self.note.setText(self.tr(
                "CSV: one file per frame type that occurs, NAME.uplink.csv, NAME.command.csv "
                "…, one row per frame, the units in the column names."))
        elif self.fmt == "mcap":
            self.note.setText(self.tr("MCAP needs the mcap package (the mcap extra)."))
        else:
            self.note.setText(self.tr("pcap: one packet per read and write, serial link type "
                                      "250 (Wireshark decodes it as serial TX/RX)."))

    def _browse(self) -> None:
        filters = {"csv": self.tr("CSV (*.csv)"), "mcap": self.tr("MCAP (*.mcap)"),
                   "pcap": self.tr("pcap (*.pcap)")}
        path, _ = QFileDialog.getSaveFileName(self, self.tr("Export to"), self.out,
                                              filters[self.fmt])
        if path:
            self.out_edit.setText(path)


def _tell_group(group: list, error: str) -> None:
    """A failed write of one capture of every port (from a link's thread): told to each port
    still recording it (the first to hear stops them all; a tab closed meanwhile is gone)."""
    for c in group:
        try:
            if c._recorder is not None:
                c._record_failed.emit(error)
        except RuntimeError:  # its page was closed and deleted
            pass


class CaptureControls(QObject):
    """Recording, the black box, replay and export for one window.  The window calls
    ``before_open`` and ``port_closed`` around its link, ``retranslate`` and ``shutdown``."""
    _record_failed = Signal(str)  # from the link's thread
    job_done = Signal(str, object, str)  # what ("export", "black box"), result or None, said
    message = Signal(str)  # everything said about captures (also in the status bar)

    def __init__(self, window, connection=None) -> None:
        super().__init__(window)
        self.window = window
        # the port it records and replays into (ui/connection.py; the window's current one)
        self.connection = connection if connection is not None else window.connection
        self.controller = self.connection.controller
        self.settings: QSettings = window.settings
        self.interactive = True  # tests turn the message boxes off
        self._capture_module = None
        self._box = None
        self._tee = None
        self._recorder = None
        self.last_recording: str | None = None
        self.last_error: str | None = None  # the last thing that went wrong, in words
        self._player = None
        self._replay_baud = 115200
        self._saved_last_url = None
        self._generation = 0
        self._marker_count = 0
        self._jobs: list[Task] = []
        self._busy: QProgressBar | None = None
        # A window of several ports names each port's files after it ("-ttyUSB0"): its
        # black box, and its recording when each port records a capture of its own (see
        # with_port_tag and together); '' with one port.
        self.port_tag: Callable[[], str] = lambda: ""
        # The window's other ports' controls (ui/port_page.py sets it): Record with several
        # ports open records them all into one capture, a stream each (format 2.0), unless
        # File → "Record every port into one capture" is off; then one capture per port.
        self.all_ports: Callable[[], list[CaptureControls]] = lambda: [self]
        # Opening a capture of several ports: the window opens a replay page per stream
        # (MainWindow.open_capture_streams); None: this port plays one stream at a time.
        self.open_streams: Callable[[str, list], bool] | None = None
        self._record_group: list[CaptureControls] = []  # who records into the same capture
        self._replay_group: list[CaptureControls] = []  # the streams one transport plays

        self.record_bar = RecordBar(window)
        self.transport_bar = TransportBar(window)
        self.transport_bar.hide()
        self._build_actions()

        clock = getattr(window, "clock", None) or DisplayClock(self)
        self._record_timer = clock.add("recording", self._show_recording, RECORD_TICK_MS / 1000)
        self._transport_timer = clock.add("replay position", self._transport_tick,
                                          TRANSPORT_TICK_MS / 1000)
        self._seek_timer = QTimer(self, singleShot=True, interval=SEEK_SETTLE_MS)
        self._seek_timer.timeout.connect(self._seek_to_slider)

        self._record_failed.connect(self._on_record_failed)
        self.controller.status_changed.connect(self._on_status)
        self.controller.notice.connect(self._on_notice)
        bar = self.record_bar
        bar.record_button.clicked.connect(self.toggle_recording)
        bar.marker_button.clicked.connect(self.add_marker)
        bar.note_edit.returnPressed.connect(self.add_marker)
        t = self.transport_bar
        t.play_button.clicked.connect(self.toggle_play)
        t.speed_combo.currentIndexChanged.connect(self._on_speed)
        t.slider.valueChanged.connect(self._on_slider_value)
        t.slider.sliderReleased.connect(self._seek_to_slider)
        t.close_button.clicked.connect(self.close_capture)
        self._update_actions()

    # -- actions and text ------------------------------------------------------------------

    def _build_actions(self) -> None:
        w = self.window
        self.record_action = QAction(w, checkable=True, shortcut=QKeySequence("Ctrl+R"))
        self.record_action.triggered.connect(self.toggle_recording)
        self.marker_action = QAction(w, shortcut=QKeySequence("Ctrl+M"))
        self.marker_action.triggered.connect(self.add_marker)
        self.folder_action = QAction(w)
        self.folder_action.triggered.connect(self.choose_folder)
        self.save_box_action = QAction(w)
        self.save_box_action.triggered.connect(lambda: self.save_black_box())
        self.open_action = QAction(w, shortcut=QKeySequence.StandardKey.Open)
        self.open_action.triggered.connect(lambda: self.open_capture())
        self.close_action = QAction(w)
        self.close_action.triggered.connect(self.close_capture)
        self.export_action = QAction(w, shortcut=QKeySequence("Ctrl+E"))
        self.export_action.triggered.connect(self.export_dialog)
        self.together_action = QAction(w, checkable=True)
        self.together_action.toggled.connect(
            lambda on: self.settings.setValue(TOGETHER_KEY, bool(on)))

    def add_to_menu(self, menu: QMenu) -> None:
        """The capture actions, at the top of the File menu."""
        for action in (self.record_action, self.together_action, self.marker_action,
                       self.folder_action):
            menu.addAction(action)
        menu.addSeparator()
        menu.addAction(self.save_box_action)
        menu.addSeparator()
        for action in (self.open_action, self.close_action, self.export_action):
            menu.addAction(action)
        menu.addSeparator()

    def retranslate(self) -> None:
        self.record_action.setText(self.tr("&Record"))
        self.marker_action.setText(self.tr("&Marker"))
        self.folder_action.setText(self.tr("Recording &folder…"))
        self.together_action.setText(self.tr("Record every port into one capture"))
        self.together_action.setToolTip(self.tr(
            "On: Record with several ports open writes one capture holding a stream per port, "
            "on one clock. Off: each port records a capture of its own, named after it."))
        self.save_box_action.setText(self.tr("Save the last 10 minutes…"))
        self.save_box_action.setToolTip(self.tr(
            "The window always keeps the last 10 minutes of traffic in memory; save them as "
            "a capture"))
        self.open_action.setText(self.tr("&Open capture…"))
        self.close_action.setText(self.tr("&Close capture"))
        self.export_action.setText(self.tr("&Export…"))
        self.folder_action.setStatusTip(self.folder())
        self.record_bar.retranslate()
        self.transport_bar.retranslate()
        self._show_recording()
        self._show_position()
        self._show_title()
        self._fill_markers_menu()

    def update_actions(self) -> None:
        """What File offers now (the window calls it when this port's items come into File:
        with several ports it offers one capture for all)."""
        self._update_actions()

    def _update_actions(self) -> None:
        replaying = self._player is not None
        recording = self._recorder is not None
        self.record_action.setEnabled(not replaying)
        self.record_bar.record_button.setEnabled(not replaying)
        live = self.controller.active and not replaying
        can_mark = recording or live
        self.marker_action.setEnabled(can_mark)
        self.record_bar.marker_button.setEnabled(can_mark)
        self.record_bar.note_edit.setEnabled(not replaying)
        self.close_action.setEnabled(replaying)
        blocked = self.record_action.blockSignals(True)
        self.record_action.setChecked(recording)
        self.record_action.blockSignals(blocked)
        self.export_action.setEnabled(not self._jobs)
        self.save_box_action.setEnabled(not replaying)
        blocked = self.together_action.blockSignals(True)
        self.together_action.setChecked(self.together())
        self.together_action.blockSignals(blocked)
        self.together_action.setVisible(len(self.all_ports()) > 1)
        self.together_action.setEnabled(not recording)

    def _say(self, text: str | Callable[[], str], *, problem: bool = False) -> None:
        """In the status bar and the window's log; a problem also in a message box when a
        person asked for what failed.  A function gives the text, and gives it again when the
        window's language changes while it is shown."""
        make = text if callable(text) else (lambda: text)
        self.window.statusBar().say(make, MESSAGE_MS)
        text = make()
        (log.warning if problem else log.info)("%s", text)
        if problem:
            self.last_error = text
        self.message.emit(text)

    def _problem_box(self, title: str, text: str) -> None:
        if self.interactive:
            QMessageBox.warning(self.window, title, text)

    # -- the capture package, lazily -------------------------------------------------------

    def _capture(self):
        if self._capture_module is None:
            import assistant.capture as capture  # ~25 ms: not while the window starts
            self._capture_module = capture
        return self._capture_module

    @property
    def black_box(self):
        """The black box (made with the first port opened)."""
        return self._box

    @property
    def recorder(self):
        return self._recorder

    @property
    def player(self):
        return self._player

    def _ensure_black_box(self) -> None:
        if self._tee is None:
            capture = self._capture()
            self._box = capture.BlackBox()
            self._tee = capture.Tee(self._box)
        if self._player is None:
            self.controller.recorder = self._tee

    # -- the window's link -----------------------------------------------------------------

    def before_open(self, settings: LineSettings) -> None:
        """A port is about to be opened from the port bar: a replay gives way to it, and the
        black box (and a recording waiting for a port) will hear from it."""
        if self._player is not None and settings.url != self._player.url():
            self._end_replay()
        self._ensure_black_box()
        QTimer.singleShot(0, self._update_actions)

    def port_closed(self) -> None:
        """The user closed the port: a recording of it is complete (one of every port goes
        on: this stream records its close, and its next open if any); a replay is over."""
        if self._recorder is not None and len(self._record_group) < 2:
            self.stop_recording()
        if self._player is not None:
            self._end_replay()
        self._update_actions()

    @Slot(object)
    def _on_status(self, status) -> None:
        if self._player is not None and status.state == LinkState.OPEN:
            # a replay is no port to open again at the next start
            self.settings.setValue("port/lastUrl", self._saved_last_url or "")
        self._update_actions()

    @Slot(object)
    def _on_notice(self, text: str) -> None:
        if self._player is not None and str(text).startswith(REFUSED_PREFIX):
            said = self.tr("Not sent: this port is a replayed capture, it takes no commands. "
                           "Close the capture to talk to a chassis.")
            self.window.send_pane.show_refused(said)
            # after the window's own slot, which shows the link's words
            QTimer.singleShot(0, lambda: self.window.statusBar().showMessage(said, MESSAGE_MS))
            self.message.emit(said)

    # -- recording -------------------------------------------------------------------------

    def folder(self) -> str:
        value = self.settings.value(FOLDER_KEY)
        return str(value) if value else default_folder()

    def set_folder(self, folder: str) -> None:
        self.settings.setValue(FOLDER_KEY, folder)
        self.folder_action.setStatusTip(folder)
        self._show_recording()

    def choose_folder(self) -> None:
        folder = QFileDialog.getExistingDirectory(self.window, self.tr("Recording folder"),
                                                  self.folder())
        if folder:
            self.set_folder(folder)
            self._say(lambda: self.tr("Recordings go to %1").replace("%1", folder))

    @Slot()
    def with_port_tag(self, name: str) -> str:
        """``name`` with the port's tag before its extension, when the window has several."""
        tag = self.port_tag()
        if not tag:
            return name
        base, ext = os.path.splitext(name)
        return f"{base}-{tag}{ext}"

    def toggle_recording(self) -> None:
        if self._recorder is not None:
            self.stop_recording()
        else:
            self.start_recording()

    def start_recording(self) -> bool:
        """Record the open port (or the next one opened) into an auto-named file in the
        recording folder; False (and said why) when it cannot."""
        if self._recorder is not None:
            return True
        if self._player is not None:
            self._say(lambda: self.tr("A replay is not recorded again: close the capture first."))
            self._update_actions()
            return False
        capture = self._capture()
        self._ensure_black_box()
        folder = self.folder()
        group = self._recording_together()
        try:
            os.makedirs(folder, exist_ok=True)
            if group:  # one capture, a stream per open port (this one first)
                path = unique_path(folder, capture.default_name())
                links = [c.controller.link for c in group]
                models = {id(c.controller.link): c for c in group}
                recorder = capture.StreamsRecorder(
                    path, links, attach=False, on_error=lambda error: _tell_group(group, error),
                    model=lambda link: models[id(link)]._recorded_model(link)
                    if id(link) in models else None)
            else:
                path = unique_path(folder, self.with_port_tag(capture.default_name()))
                recorder = capture.Recorder(path, on_error=self._record_failed.emit,
                                            model=self._recorded_model)
        except (OSError, capture.CaptureError) as e:
            reason = getattr(e, "strerror", None) or reason_of(e)

            def text():
                return self.tr("Cannot record into %1: %2. Choose another folder in File → "
                               "Recording folder…").replace("%1", folder).replace(
                    "%2", as_text(reason, QCoreApplication.translate))
            self._say(text, problem=True)
            self._show_recording(tip=text())
            self._update_actions()
            self._problem_box(self.tr("Record"), text())
            return False
        if group:
            for c, tap in zip(group, recorder.taps):
                c._join_recording(tap, group)
            ports = str(len(group))
            self._say(lambda: self.tr("Recording %1 ports into one capture: %2").replace(
                "%1", ports).replace("%2", path))
            return True
        self._join_recording(recorder, [])
        self._say(lambda: self.tr("Recording to %1").replace("%1", path))
        return True

    def together(self) -> bool:
        """Record every open port into one capture (the default) or one capture per port."""
        value = self.settings.value(TOGETHER_KEY, True)
        return value not in (False, "false", "0", 0)

    def _recording_together(self) -> list:
        """The controls to record into one capture with this one first, or [] (one port
        open, the choice is one capture per port, or this port is not open)."""
        if not self.together() or not self.controller.active:
            return []
        group = [self] + [c for c in self.all_ports() if c is not self and c._player is None
                          and c._recorder is None and c.controller.active
                          and c.controller.link is not None]
        return group if len(group) > 1 else []

    def _join_recording(self, recorder, group: list) -> None:
        self._ensure_black_box()
        self._recorder = recorder
        self._record_group = group
        self._tee.add(recorder)
        self._record_timer.start()
        self._show_recording()
        self._update_actions()

    def _leave_recording(self) -> None:
        recorder, self._recorder = self._recorder, None
        self._record_group = []
        self._record_timer.stop()
        if self._tee is not None and recorder is not None:
            self._tee.remove(recorder)
        self._show_recording()
        self._update_actions()

    def stop_recording(self) -> str | None:
        """Stop and close the file; the path when something was recorded."""
        recorder = self._recorder
        if recorder is None:
            return None
        for c in self._record_group or [self]:  # one capture of every port: all stop
            c._leave_recording()
        recorder = getattr(recorder, "owner", recorder)  # (a stream's tap: its capture)
        recorder.close()
        kept = recorder.bytes_written > 0 and os.path.exists(recorder.path)
        if kept:
            self.last_recording = recorder.path
            if recorder.error is None:
                self._say(lambda: self.tr("Recording saved (%1): %2").replace(
                    "%1", format_size(recorder.bytes_written)).replace("%2", recorder.path))
        else:
            self._say(lambda: self.tr("Recording stopped: nothing was recorded (no port was open)."))
        self._show_recording()
        self._update_actions()
        return recorder.path if kept else None

    def _recorded_model(self, link) -> str | None:
        """The model a recording's header names (a replay takes it back): a simulated chassis
        names its own ("sim mec"); for any other port, the drive panel's, what the window
        drove it as.  Called in the link's thread, once, when the port first reports."""
        if model_from_url(link.settings.url) is not None:
            return None
        return self.window.drive_panel.model.chassis

    @Slot(str)
    def _on_record_failed(self, error: str) -> None:
        """A write failed (a full disk, a pulled stick): the recording stops, what was written
        stays, the link runs on."""
        recorder = self._recorder
        if recorder is None:
            return
        path = recorder.path
        self.stop_recording()
        text = self.tr("Recording stopped: %1. What was recorded until then is kept in %2; "
                       "the port stays open.").replace("%1", str(error)).replace("%2", path)
        self._say(text, problem=True)
        self._show_recording(tip=text)

    @Slot()
    def add_marker(self) -> None:
        """A marker at this moment, in the recording and the black box, with the note typed
        beside the button or numbered."""
        if self._player is not None:
            return
        note = self.record_bar.note_edit.text().strip()
        self._marker_count += 1
        text = note or self.tr("marker %1").replace("%1", str(self._marker_count))
        recorded = self._recorder.marker(text) if self._recorder is not None else False
        if self._box is not None and self.controller.active:
            self._box.marker(text)
        self.record_bar.note_edit.clear()
        if recorded:
            at = format_duration(self._recorder.elapsed_s)  # (said again later: not then's)
            self._say(lambda: self.tr("Marker “%1” at %2 in the recording").replace("%1", text)
                      .replace("%2", at))
        elif self._box is not None and self.controller.active:
            self._say(lambda: self.tr("Marker “%1” kept in the black box").replace("%1", text))
        else:
            self._say(lambda: self.tr("No marker: nothing is being recorded yet."))

    def _show_recording(self, tip: str | None = None) -> None:
        recorder = self._recorder
        if recorder is None:
            self.record_bar.show_recording(None, tip or self.tr(
                "Record the traffic into a new file in %1 (Ctrl+R)").replace("%1", self.folder()))
            return
        text = "■ " + format_duration(recorder.elapsed_s).rsplit(".", 1)[0] + " · " + \
            format_size(recorder.bytes_written)
        self.record_bar.show_recording(text, tip or self.tr(
            "Recording to %1. Click to stop.").replace("%1", recorder.path))

    # -- the black box ---------------------------------------------------------------------

    def save_black_box(self, path: str | None = None) -> Task | None:
        """Write the last 10 minutes as a capture (off the GUI thread); asks where when no
        ``path`` is given."""
        box = self._box
        if box is None or box.memory_bytes == 0:
            self._say(lambda: self.tr("The black box is empty: nothing has been received yet."),
                      problem=True)
            return None
        if path is None:
            suggested = os.path.join(self.folder(),
                                     self.with_port_tag(time.strftime(
                                         "wheeltec-blackbox-%Y%m%d-%H%M%S.wtcap")))
            path, _ = QFileDialog.getSaveFileName(self.window, self.tr("Save the last 10 minutes"),
                                                  suggested, self.tr("Captures (*.wtcap)"))
            if not path:
                return None
        span = box.span_s
        link = self.controller.link
        model = self._recorded_model(link) if link is not None else None
        replayed = [self._player.path] if self._player is not None else []

        def work():
            return box.save(path, notes="saved from the window's black box", model=model,
                            inputs=replayed)

        def said(result, error):
            if error is not None:
                return self.tr("The black box could not be saved: %1").replace("%1", _reason(error))
            return (self.tr("Saved the last %1 (%2 records) to %3")
                    .replace("%1", format_duration(span)).replace("%2", str(result))
                    .replace("%3", path))
        return self._run("black box", work, said)

    # -- replay ----------------------------------------------------------------------------

    def open_capture(self, path: str | None = None, stream: int | None = None) -> bool:
        """Open a capture as the port (a replay); asks which when no ``path`` is given.  A
        capture of several ports opens a replay page per stream (the window's
        ``open_streams``), one transport playing them all; ``stream``: play that one here."""
        if path is None:
            path, _ = QFileDialog.getOpenFileName(self.window, self.tr("Open capture"),
                                                  self.folder(),
                                                  self.tr("Captures (*.wtcap);;All files (*)"))
            if not path:
                return False
        capture = self._capture()
        try:
            if stream is None and self.open_streams is not None:
                listed = capture.streams(path)
                if len(listed) > 1:
                    return self.open_streams(path, listed)
            player = capture.Player(path, hold_at_end=True, stream=stream)
        except (capture.CaptureError, OSError, ValueError) as e:
            reason = reason_of(e)

            def text():
                return self.tr("Cannot open the capture: %1").replace(
                    "%1", as_text(reason, QCoreApplication.translate))
            self._say(text, problem=True)
            self._problem_box(self.tr("Open capture"), text())
            return False
        if self._player is not None:
            self._end_replay(close_link=True)
        closed = ""
        if self.controller.active:  # the port first, and said: a replay is not that port
            status = self.controller.status
            closed = (status.device or status.url) if status is not None else ""
            self.window.close_port()  # a recording of it is complete
        self._saved_last_url = self.settings.value("port/lastUrl")
        self._player = player
        line = player.header.get("line") or {}
        try:
            self._replay_baud = int(line.get("baud") or 115200)
        except (TypeError, ValueError):
            self._replay_baud = 115200
        player.set_speed(self.transport_bar.speed_combo.currentData())
        self.window.port_bar.show_replay(path, player.url())
        self._start_replay_link()
        t = self.transport_bar
        t.slider.blockSignals(True)
        t.slider.setRange(0, max(1, round(player.duration_s * 1000)))
        t.slider.setPageStep(max(1, round(player.duration_s * 100)))
        t.slider.setSingleStep(max(1, round(player.duration_s * 10)))
        t.slider.setValue(0)
        t.slider.blockSignals(False)
        t.slider.set_marks(player.duration_s, [m.t_s for m in player.markers],
                           [(g.lost_s, g.back_s if g.back_s is not None else player.duration_s)
                            for g in player.gaps])
        self._show_title()
        self._fill_markers_menu()
        t.show()
        self._transport_timer.start()
        self._show_position()
        self._update_actions()
        # (what it says taken now: it may be said again after the replay has ended)
        long, markers = format_duration(player.duration_s), str(len(player.markers))
        damage, truncation = player.damage, player.truncation if player.truncated else None

        def text():
            said = self.tr("Replaying %1: %2 long, %3 markers").replace("%1", path) \
                .replace("%2", long).replace("%3", markers)
            if damage:
                said += " — " + self.tr("the file is damaged: %1").replace("%1", damage)
            if truncation is not None:
                said += " — " + self.tr("the file ends early: %1").replace("%1", str(truncation))
            if closed:
                said = self.tr("Closed %1 for the replay.").replace("%1", closed) + " " + said
            return said
        self._say(text)
        return True

    def port_model(self, url: str) -> str | None:
        """The chassis model the port ``url`` names when it is this replay's: the capture's
        header's (None for any other port, or a header that names none)."""
        player = self._player
        if player is None or url != player.url():
            return None
        return model_from_header(player.header)

    def replayed_port(self) -> str | None:
        """The port a stream of a capture of several was (what its page is named by)."""
        player = self._player
        if player is None or player.stream is None:
            return None
        return str(player.header.get("port") or player.header.get("stream_name") or "")

    def _show_title(self) -> None:
        if self._player is not None:
            path = self._player.path
            name = os.path.basename(path)
            port = self.replayed_port()
            if port:
                name += " · " + os.path.basename(port)
            self.transport_bar.title.setText(self.tr("Replay: %1").replace("%1", name))
            self.transport_bar.title.setToolTip(path)

    def _start_replay_link(self) -> None:
        """The views start afresh and a link reads from the player (again: after a seek, the
        old link with its read in flight is gone, so nothing from before the seek shows)."""
        w = self.window
        session = self.connection.session
        session.new_link(self._replay_baud)
        session.log.clear()
        w.receive_pane.clear()
        w.send_pane.set_baud(self._replay_baud)
        mono0 = float(self._player.header.get("mono_ns", 0)) / 1e9
        player = self._player
        # the age of the last frame and the rates by the replay's clock, not the host's
        session.clock = lambda: mono0 + player.position_s
        self.controller.recorder = None  # a replay is neither recorded nor in the black box
        self.controller.open(LineSettings(self._player.url(), baud=self._replay_baud),
                             reconnect=False, zero_on_close=False)
        self._generation = self._player.generation

    @Slot()
    def close_capture(self) -> None:
        """Back to normal: the replay's link closed, the transport bar gone."""
        for c in self._replay_group or [self]:  # one transport: every stream closes
            if c._player is not None:
                c.window.close_port()  # (port_closed ends the replay)

    def join_replay(self, group: list) -> None:
        """Play in step with ``group`` (the streams of one capture, this among them): its
        transport plays, pauses, seeks and changes speed for all of them, on one clock."""
        self._replay_group = group
        self._align_replay()

    def _leave_replay_group(self) -> None:
        group, self._replay_group = self._replay_group, []
        others = [c for c in group if c is not self]
        for c in others:
            c._replay_group = others if len(others) > 1 else []

    def _align_replay(self) -> None:
        """Every stream on the first one's clock (each seek or play anchors its own)."""
        players = [c._player for c in self._replay_group if c._player is not None]
        for player in players[1:]:
            player.follow(players[0])

    def _end_replay(self, close_link: bool = False) -> None:
        self._leave_replay_group()
        player, self._player = self._player, None
        self._transport_timer.stop()
        self._seek_timer.stop()
        if close_link or self.controller.active:
            self.controller.close()
        if player is not None:
            player.close()
        self.settings.setValue("port/lastUrl", self._saved_last_url or "")
        self.connection.session.clock = None  # the host's clock again
        self.window.port_bar.show_replay(None)
        self.transport_bar.hide()
        self.controller.recorder = self._tee
        self._update_actions()

    def seek(self, t_s: float) -> None:
        """Go to ``t_s`` recorded seconds; the log, the plots and the readout start afresh
        (on every stream of the capture, when it holds several)."""
        if self._replay_group:
            for c in self._replay_group:
                c._seek_one(t_s)
            self._align_replay()
            return
        self._seek_one(t_s)

    def _seek_one(self, t_s: float) -> None:
        player = self._player
        if player is None:
            return
        self.controller.close()  # the read in flight goes with the old link
        ended = player.finished  # held at its end: a seek plays on from there
        player.seek(t_s)
        if ended:
            player.play()
        self._start_replay_link()
        self._show_position()

    def seek_marker(self, index: int) -> None:
        player = self._player
        if player is not None and 0 <= index < len(player.markers):
            self.seek(player.markers[index].t_s)

    @Slot()
    def toggle_play(self) -> None:
        player = self._player
        if player is None:
            return
        group = [c for c in self._replay_group if c._player is not None] or [self]
        players = [c._player for c in group]
        if player.paused or player.finished:
            if all(p.finished for p in players):
                self.seek(0.0)  # play after the end starts again, with fresh views
            for p in players:
                if not p.finished:  # (a shorter stream held at its end stays there)
                    p.play()
        else:
            for p in players:
                p.pause()
        self._align_replay()
        for c in group:
            c._show_position()

    def set_speed(self, speed: float) -> None:
        combo = self.transport_bar.speed_combo
        combo.setCurrentIndex(SPEEDS.index(speed))  # -> _on_speed

    @Slot(int)
    def _on_speed(self, _index: int) -> None:
        combo = self.transport_bar.speed_combo
        for c in self._replay_group or [self]:
            if c is not self:
                blocked = c.transport_bar.speed_combo.blockSignals(True)
                c.transport_bar.speed_combo.setCurrentIndex(combo.currentIndex())
                c.transport_bar.speed_combo.blockSignals(blocked)
            if c._player is not None:
                c._player.set_speed(combo.currentData())
        self._align_replay()

    @Slot(int)
    def _on_slider_value(self, value: int) -> None:
        """The user moved the slider (the tick sets it with signals blocked)."""
        if self._player is None:
            return
        slider = self.transport_bar.slider
        self._show_position(value / 1000)
        if not slider.isSliderDown():
            self._seek_timer.start()  # a click or a key; a drag seeks on release

    @Slot()
    def _seek_to_slider(self) -> None:
        self._seek_timer.stop()
        if self._player is not None:
            self.seek(self.transport_bar.slider.value() / 1000)

    def _transport_tick(self) -> None:
        player = self._player
        if player is None:
            return
        if not self.controller.active:
            # the link ended by itself (an unreadable file): the replay is over
            self._end_replay()
            self._say(lambda: self.tr("The replay has ended."))
            return
        if player.generation != self._generation:  # the player jumped on its own
            self._seek_one(player.position_s)
            self._align_replay()
            return
        self._show_position()

    def _show_position(self, dragged: float | None = None) -> None:
        player = self._player
        t = self.transport_bar
        if player is None:
            return
        at = player.position_s if dragged is None else dragged
        if dragged is None and not t.slider.isSliderDown() and not self._seek_timer.isActive():
            blocked = t.slider.blockSignals(True)
            t.slider.setValue(round(at * 1000))
            t.slider.blockSignals(blocked)
        text = f"{format_duration(at)} / {format_duration(player.duration_s)}"
        if t.position_label.text() != text:
            t.position_label.setText(text)
            t.position_label.setToolTip(time.strftime(
                "%Y-%m-%d %H:%M:%S", time.localtime(player.wall_time(at))))
        t.show_paused(player.paused or player.finished)

    def _fill_markers_menu(self) -> None:
        menu = self.transport_bar.markers_menu
        menu.clear()
        player = self._player
        markers = player.markers if player is not None else []
        for i, m in enumerate(markers):
            action = menu.addAction(f"{format_duration(m.t_s)}  {m.text}")
            action.triggered.connect(lambda _=False, i=i: self.seek_marker(i))
        self.transport_bar.markers_button.setEnabled(bool(markers))

    # -- export ----------------------------------------------------------------------------

    def export_sources(self) -> list[tuple[str, str]]:
        sources = []
        if self._player is not None:
            sources.append((self.tr("The open capture: %1").replace("%1", self._player.path),
                            self._player.path))
        if self.last_recording and (self._player is None
                                    or self.last_recording != self._player.path):
            sources.append((self.tr("The last recording: %1").replace("%1", self.last_recording),
                            self.last_recording))
        if self._box is not None and self._box.memory_bytes:
            sources.append((self.tr("The black box (the last 10 minutes)"), BLACK_BOX_SOURCE))
        return sources

    @Slot()
    def export_dialog(self) -> None:
        dialog = ExportDialog(self.export_sources(), self.folder(), self.window)
        if dialog.exec() != QDialog.DialogCode.Accepted:
            return
        if not dialog.source or not dialog.out:
            self._say(lambda: self.tr("Nothing exported: choose a capture and where to save it."),
                      problem=True)
            return
        self.start_export(dialog.source, dialog.fmt, dialog.out)

    def start_export(self, source: str, fmt: str, out: str) -> Task | None:
        """Export ``source`` (a capture's path, or BLACK_BOX_SOURCE: saved to a temporary
        capture first) to ``fmt`` at ``out``, off the GUI thread."""
        capture = self._capture()
        box = self._box
        if source == BLACK_BOX_SOURCE and (box is None or box.memory_bytes == 0):
            self._say(lambda: self.tr("The black box is empty: nothing has been received yet."),
                      problem=True)
            return None

        # never written over: the capture the window replays, whatever is exported
        replayed = [self._player.path] if self._player is not None else []

        def work():
            if source != BLACK_BOX_SOURCE:
                return capture.export(source, fmt, out, inputs=replayed)
            folder = tempfile.mkdtemp(prefix="wheeltec-blackbox-")
            try:
                path = os.path.join(folder, "black-box" + capture.SUFFIX)
                box.save(path, notes="the window's black box, exported")
                return capture.export(path, fmt, out, inputs=replayed)
            finally:
                shutil.rmtree(folder, ignore_errors=True)

        def said(result, error):
            if isinstance(error, capture.MissingDependency):
                return self.tr("Not exported: %1").replace("%1", _reason(error))
            if error is not None:
                return self.tr("Export failed: %1").replace("%1", _reason(error))
            if fmt == "pcap":  # a packet per read, write and event: no frames decoded
                text = self.tr("Exported %1 packets to %2").replace(
                    "%1", str(result.messages)).replace("%2", ", ".join(result.paths))
            else:
                text = self.tr("Exported %1 frames to %2").replace(
                    "%1", str(result.frame_count)).replace("%2", ", ".join(result.paths))
            if result.damage:
                text += " — " + self.tr("the file is damaged: %1").replace("%1", result.damage)
            if result.truncated:
                text += " — " + self.tr("the capture ends early: %1").replace(
                    "%1", result.truncated)
            return text
        return self._run("export", work, said)

    def _run(self, what: str, work, said) -> Task:
        job = Task(lambda report: work(), f"capture {what}", self)
        self._jobs.append(job)

        def finished(result, error):
            if job in self._jobs:
                self._jobs.remove(job)
            job.deleteLater()
            self._show_busy()
            self._update_actions()
            self._say(lambda: said(result, error), problem=error is not None)
            text = said(result, error)
            if error is not None:
                self._problem_box(self.tr("Export") if what == "export"
                                  else self.tr("Save the last 10 minutes"), text)
            self.job_done.emit(what, result, text)
        job.done.connect(finished)
        self._show_busy()
        self._update_actions()
        job.start()
        return job

    def _show_busy(self) -> None:
        """A busy bar in the status bar and a busy cursor while a job runs; the window stays
        usable."""
        busy = bool(self._jobs)
        if busy and self._busy is None:
            self._busy = QProgressBar(objectName="captureBusy")
            self._busy.setRange(0, 0)
            self._busy.setMaximumWidth(120)
            self.window.statusBar().addWidget(self._busy)
            QGuiApplication.setOverrideCursor(QCursor(Qt.CursorShape.BusyCursor))
            self.window.statusBar().showMessage(self.tr("Working on the capture…"))
        elif not busy and self._busy is not None:
            self.window.statusBar().removeWidget(self._busy)
            self._busy.deleteLater()
            self._busy = None
            QGuiApplication.restoreOverrideCursor()

    # -- closing ---------------------------------------------------------------------------

    def shutdown(self) -> None:
        """After the link closed: the recording's file closed, the replay's player closed,
        any export finished (its thread joined)."""
        self._record_timer.stop()
        self._transport_timer.stop()
        self._seek_timer.stop()
        if self._recorder is not None:
            recorder, self._recorder = self._recorder, None
            group, self._record_group = self._record_group, []
            if self._tee is not None:
                self._tee.remove(recorder)
            others = [c for c in group if c is not self and c._recorder is not None]
            for c in others:  # the other ports record on into the capture; its stream ends
                c._record_group = others
            if not others:
                getattr(recorder, "owner", recorder).close()
        self._leave_replay_group()
        if self._player is not None:
            player, self._player = self._player, None
            player.close()
            self.settings.setValue("port/lastUrl", self._saved_last_url or "")
        for job in list(self._jobs):
            job.wait()
