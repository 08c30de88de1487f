"""File → Log to text file…: the dialog that starts a text log (file, hex only or hex +
decoded, rotation) and the thin shell that feeds ``session/text_log.py`` the window's log on
every drain, in the pane's language and with the fields its lines show.

The log belongs to a port's page (each port its own, File's entry acting on the page driven),
not to the link: a reconnect is more lines, a lost port an event line.  Two pages never write
one file: its lines would interleave with no port to tell them apart.  A write that fails
ends the log, says why, and leaves the port alone.
"""
from __future__ import annotations

import os
import re
import time
from collections.abc import Callable

from PySide6.QtCore import QCoreApplication, QObject, QSettings, QStandardPaths, Slot
from PySide6.QtGui import QAction
from PySide6.QtWidgets import (QCheckBox, QDialog, QDialogButtonBox, QDoubleSpinBox,
                               QFileDialog, QFormLayout, QHBoxLayout, QLineEdit, QMessageBox,
                               QPushButton, QRadioButton, QSpinBox, QVBoxLayout, QWidget)

from ..link.core import LinkState, LinkStatus
from ..messages import as_text
from ..pathcheck import PathError, check_output, names_one_file, per_port
from ..session.text_log import (DEFAULT_KEEP, DEFAULT_ROTATE_MB, MAX_KEEP, LineWords, TextLog,
                                TextLogOptions)

SETTINGS_GROUP = "textLog"  # the dialog's last choices (the log itself is not restarted)


def default_path() -> str:
    """The first offer: a file in the Documents folder (as the recordings' folder is)."""
    folder = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.DocumentsLocation)
    return os.path.join(folder or os.path.expanduser("~"), "wheeltec-log.txt")




class TextLogDialog(QDialog):
    """Where to log and how: the file (appended to), hex only or hex + decoded, and a size
    past which a new file is begun with K older ones kept."""

    def __init__(self, parent: QWidget | None, settings: QSettings,
                 in_use: Callable[[str], str | None] = lambda path: None, tag: str = "") -> None:
        """``in_use(path)``: the port another page logs to ``path``, or None; the file offered
        is then one named after this port (``tag``) beside it."""
        super().__init__(parent)
        self.setObjectName("textLogDialog")
        self.setWindowTitle(self.tr("Log to text file"))
        s = settings
        self._in_use = in_use
        offer = str(s.value(f"{SETTINGS_GROUP}/path", "") or default_path())
        if in_use(offer) is not None:
            offer = per_port(offer, tag or "port", ".txt")
        self.path_edit = QLineEdit(offer, objectName="textLogPath")
        self.path_edit.setMinimumWidth(320)
        self.browse_button = QPushButton(self.tr("Browse…"), objectName="textLogBrowse")
        self.browse_button.clicked.connect(self._browse)
        self.hex_only = QRadioButton(self.tr("Hex only"), objectName="textLogHexOnly")
        self.decoded = QRadioButton(self.tr("Hex and the decoded reading, as the pane shows"),
                                    objectName="textLogDecoded")
        decoded = str(s.value(f"{SETTINGS_GROUP}/decoded", "true")).lower() in ("true", "1")
        (self.decoded if decoded else self.hex_only).setChecked(True)
        self.rotate_check = QCheckBox(self.tr("Begin a new file past"),
                                      objectName="textLogRotate")
        self.rotate_mb = QDoubleSpinBox(objectName="textLogRotateMb")
        self.rotate_mb.setRange(0.1, 100000.0)
        self.rotate_mb.setDecimals(1)
        self.rotate_mb.setSuffix(self.tr(" MB"))
        self.keep = QSpinBox(objectName="textLogKeep")
        self.keep.setRange(0, MAX_KEEP)
        self.keep.setSuffix(self.tr(" older files kept"))
        try:
            mb = float(s.value(f"{SETTINGS_GROUP}/rotateMb", 0.0))
            keep = int(s.value(f"{SETTINGS_GROUP}/keep", DEFAULT_KEEP))
        except (TypeError, ValueError):
            mb, keep = 0.0, DEFAULT_KEEP
        self.rotate_check.setChecked(mb > 0)
        self.rotate_mb.setValue(mb if mb > 0 else DEFAULT_ROTATE_MB)
        self.keep.setValue(max(0, min(MAX_KEEP, keep)))
        self.rotate_check.toggled.connect(self._update)
        self.error = QLineEdit(objectName="textLogError", readOnly=True, frame=False)
        self.error.setStyleSheet("color: #c62828; background: transparent;")

        path_row = QHBoxLayout()
        path_row.addWidget(self.path_edit, 1)
        path_row.addWidget(self.browse_button)
        rotate_row = QHBoxLayout()
        rotate_row.addWidget(self.rotate_check)
        rotate_row.addWidget(self.rotate_mb)
        rotate_row.addWidget(self.keep)
        rotate_row.addStretch(1)
        form = QFormLayout()
        form.addRow(self.tr("File (appended to):"), path_row)
        form.addRow(self.tr("Lines:"), self.hex_only)
        form.addRow("", self.decoded)
        form.addRow(self.tr("Size:"), rotate_row)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok
                                   | QDialogButtonBox.StandardButton.Cancel)
        buttons.button(QDialogButtonBox.StandardButton.Ok).setText(self.tr("Start logging"))
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        layout.addLayout(form)
        layout.addWidget(self.error)
        layout.addWidget(buttons)
        self._settings = settings
        self._update()

    def _update(self) -> None:
        on = self.rotate_check.isChecked()
        self.rotate_mb.setEnabled(on)
        self.keep.setEnabled(on)

    def _browse(self) -> None:
        path, _ = QFileDialog.getSaveFileName(
            self, self.tr("Log to text file"), self.path_edit.text() or "wheeltec-log.txt",
            self.tr("Text files (*.txt *.log);;All files (*)"),
            options=QFileDialog.Option.DontConfirmOverwrite)  # appended to, not replaced
        if path:
            self.path_edit.setText(path)

    def options(self) -> TextLogOptions:
        """What the dialog says; ValueError (one line) when it cannot be used."""
        return TextLogOptions(self.path_edit.text().strip(), self.decoded.isChecked(),
                              self.rotate_mb.value() if self.rotate_check.isChecked() else 0.0,
                              self.keep.value())

    def accept(self) -> None:
        try:
            options = self.options()
            check_output(options.path, "text log")
            other = self._in_use(options.path)
            if other is not None:
                raise ValueError(self.tr("{path} is the text log of {port}: pick another file")
                                 .format(path=options.path, port=other))
        except (ValueError, PathError) as e:
            self.error.setText(str(e))
            self.error.setToolTip(str(e))
            return
        s = self._settings
        s.setValue(f"{SETTINGS_GROUP}/path", options.path)
        s.setValue(f"{SETTINGS_GROUP}/decoded", options.decoded)
        s.setValue(f"{SETTINGS_GROUP}/rotateMb", options.rotate_mb)
        s.setValue(f"{SETTINGS_GROUP}/keep", options.keep)
        super().accept()


class TextLogControls(QObject):
    """The menu's toggle and the running log of one port's page (``page.text_log``; ``window``
    is that page: its pane, its session, its link).  ``peers()``: every page's controls,
    this one's too (the files they write)."""

    def __init__(self, window, peers: Callable[[], list["TextLogControls"]] = lambda: []
                 ) -> None:
        super().__init__(window)
        self.window = window
        self._peers = peers
        self.log: TextLog | None = None
        self._lost = False  # the port was lost: its return is an event line
        self._open = False  # the port is open (as the log last heard)
        self.action = QAction(window, checkable=True, objectName="textLogAction")
        self.action.triggered.connect(self._on_triggered)
        self.dialog: TextLogDialog | None = None

    def add_to_menu(self, menu) -> None:
        menu.addAction(self.action)

    def retranslate(self) -> None:
        self.action.setText(self.tr("Log to &text file…"))
        self.action.setToolTip(self.tr("Write every line of the traffic pane to a text file, "
                                       "with its time"))

    @Slot(bool)
    def _on_triggered(self, checked: bool) -> None:
        if not checked:
            self.stop()
            return
        self.action.setChecked(False)  # ticked once the log has started
        self.dialog = TextLogDialog(self.window, self.window.settings, in_use=self.logged_by,
                                    tag=self._port_tag())
        self.dialog.accepted.connect(lambda: self.start(self.dialog.options()))
        self.dialog.open()

    def logged_by(self, path: str) -> str | None:
        """The port another page logs to ``path`` ('' for a page with no port open), or None."""
        for other in self._peers():
            if other is not self and other.log is not None \
                    and names_one_file(other.log.options.path, path):
                return other.port_label()
        return None

    def port_label(self) -> str:
        name = getattr(self.window, "port_name", None)
        return (name() if callable(name) else "") or self.tr("another port")

    def _port_tag(self) -> str:
        return re.sub(r"[^A-Za-z0-9._-]+", "_", self.port_label()).strip("_.")

    def start(self, options: TextLogOptions) -> bool:
        """Begin (append to) the log; from the pane's newest line on."""
        other = self.logged_by(options.path)
        if other is not None:  # (the dialog says so first; a session's log is checked here)
            self._say_failure(self.tr("{path} is the text log of {port}: pick another file")
                              .format(path=options.path, port=other))
            return False
        self.stop(quiet=True)
        self.window.drain()  # what came before is not this log's
        try:
            log = TextLog(options, words=self._words(), groups=self._groups())
        except OSError as e:
            self._say_failure(self.tr("Cannot write the text log {path}: {reason}").format(
                path=options.path, reason=e.strerror or str(e)))
            return False
        log.translate = QCoreApplication.translate
        log.start_at(self.window.session.log.next_seq)
        self.log = log
        self._lost = False
        status = self.window.controller.status
        self._open = status is not None and status.state == LinkState.OPEN
        where = status.device or status.url if status is not None else ""
        log.event(time.time(), self.tr("log started{port}").format(
            port=f": {where}" if where and status.state == LinkState.OPEN else ""))
        self.action.setChecked(True)
        self.window.statusBar().showMessage(
            self.tr("Logging to {path}").format(path=options.path), 8000)
        return log.active

    def stop(self, quiet: bool = False) -> None:
        log, self.log = self.log, None
        self.action.setChecked(False)
        if log is None:
            return
        self.follow(log)
        log.event(time.time(), self.tr("log stopped"))
        log.close()
        if not quiet:
            self.window.statusBar().showMessage(self.tr("Text log closed: {n} line(s) in {path}")
                                                .format(n=log.lines, path=log.options.path), 8000)

    def follow(self, log: TextLog | None = None) -> None:
        """Write what the session logged since (the window calls this on every drain)."""
        log = log or self.log
        if log is None:
            return
        log.words, log.groups = self._words(), self._groups()  # as the pane shows them now
        log.follow(self.window.session.log)
        self._check(log)

    def link_status(self, status: LinkStatus) -> None:
        """A lost port, and its return, as event lines (the link keeps the log going)."""
        log = self.log
        if log is None:
            return
        where = status.device or status.url
        if status.state == LinkState.LOST:
            self.window.drain()  # the lines that came before it are written before it
            self._lost = True
            log.event(status.t, self.tr("port lost: {reason}").format(
                reason=as_text(status.reason, QCoreApplication.translate) or where))
        elif status.state == LinkState.OPEN and not self._open:
            log.event(status.t, (self.tr("port back: {device}") if self._lost
                                 else self.tr("port open: {device}")).format(device=where))
            self._lost = False
        elif status.state == LinkState.CLOSED and self._open:
            log.event(status.t, self.tr("port closed: {device}").format(device=where))
            self._lost = False
        self._open = status.state == LinkState.OPEN
        self._check(log)

    def _check(self, log: TextLog) -> None:
        if log.failure is not None and log is self.log:
            self.log = None
            self.action.setChecked(False)
            self._say_failure(as_text(log.failure, QCoreApplication.translate))

    def _say_failure(self, text: str) -> None:
        """A clear message that stays (the status bar, and a box that does not block the
        window: the link and the panes go on)."""
        self.window.statusBar().showMessage(text, 30000)
        box = QMessageBox(QMessageBox.Icon.Warning, self.tr("Text log"), text,
                          QMessageBox.StandardButton.Ok, self.window)
        box.setObjectName("textLogFailure")
        box.open()
        self.failure_box = box

    def _words(self) -> LineWords:
        painter = self.window.receive_pane.delegate
        return LineWords(bad=painter.tr_bad, gap=painter.tr_gap)

    def _groups(self) -> frozenset[str]:
        return self.window.receive_pane.delegate.summary_groups

    def shutdown(self) -> None:
        self.stop(quiet=True)
