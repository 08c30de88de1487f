"""Help → Why is there no port?: the port doctor's report (``assistant.doctor``) in the
window's language, with a button to check again after a fix.  The doctor reads sysfs, /proc
and the kernel log (Windows: SetupAPI, which can take seconds), so it runs on a thread of its
own; this dialog only renders what it found.

Which thread: everything here runs in the GUI thread except ``_run``, which hands its report
back through the ``_found`` signal (queued to the GUI thread).
"""
from __future__ import annotations

import threading
from collections.abc import Callable

from PySide6.QtCore import Signal, Slot
from PySide6.QtGui import QFontDatabase, QGuiApplication
from PySide6.QtWidgets import (QDialog, QDialogButtonBox, QLabel, QPlainTextEdit, QPushButton,
                               QVBoxLayout, QWidget)

from ..doctor import Report, examine
from ..doctor.render import render_text
from .retranslating import Retranslating


class DoctorDialog(Retranslating, QDialog):
    """Signals (GUI thread): ``checked(Report)`` after each run."""
    checked = Signal(object)
    _found = Signal(object)  # from the doctor's thread: a Report, or the exception it raised

    def __init__(self, parent: QWidget | None = None, *, language: Callable[[], str] = lambda: "en",
                 doctor: Callable[[], Report] | None = None) -> None:
        super().__init__(parent, objectName="doctorDialog")
        self._language, self._doctor = language, doctor
        self.report: Report | None = None
        self._error: str | None = None
        self._thread: threading.Thread | None = None
        self.summary = QLabel(wordWrap=True)
        self.text = QPlainTextEdit(readOnly=True, objectName="doctorReport")
        self.text.setFont(QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont))
        self.text.setLineWrapMode(QPlainTextEdit.LineWrapMode.WidgetWidth)
        self.again = QPushButton(objectName="doctorAgain")
        self.copy = QPushButton(objectName="doctorCopy")
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        buttons.addButton(self.again, QDialogButtonBox.ButtonRole.ActionRole)
        buttons.addButton(self.copy, QDialogButtonBox.ButtonRole.ActionRole)
        buttons.rejected.connect(self.reject)
        self.again.clicked.connect(self.run)
        self.copy.clicked.connect(self._copy)
        layout = QVBoxLayout(self)
        layout.addWidget(self.summary)
        layout.addWidget(self.text, 1)
        layout.addWidget(buttons)
        self._found.connect(self._on_found)
        self.resize(860, 480)
        self.retranslate()

    def retranslate(self) -> None:
        self.setWindowTitle(self.tr("Why is there no port?"))
        self.again.setText(self.tr("Check again"))
        self.copy.setText(self.tr("Copy"))
        self._show()

    @property
    def running(self) -> bool:
        return self._thread is not None

    def run(self) -> None:
        """Check again (in the doctor's thread); ignored while a check is going."""
        if self._thread is not None:
            return
        self.again.setEnabled(False)
        self._thread = threading.Thread(target=self._run, name="port doctor", daemon=True)
        self._show()
        self._thread.start()

    def _run(self) -> None:  # the doctor's thread
        try:
            result = (self._doctor or examine)()
        except Exception as e:  # noqa: BLE001 - a broken probe is said, not a crash
            result = e
        try:
            self._found.emit(result)
        except RuntimeError:  # the dialog was deleted meanwhile (the window closed)
            pass

    @Slot(object)
    def _on_found(self, result) -> None:
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        self.again.setEnabled(True)
        if isinstance(result, Report):
            self.report, self._error = result, None
        else:
            self.report, self._error = None, str(result) or type(result).__name__
        self._show()
        if self.report is not None:
            self.checked.emit(self.report)

    def _show(self) -> None:
        if self._thread is not None:
            self.summary.setText(self.tr("Checking the USB devices, drivers and ports…"))
            return
        if self._error is not None:
            self.summary.setText(self.tr("The check failed: {error}").format(error=self._error))
            self.text.clear()
            return
        if self.report is None:
            self.summary.clear()
            return
        if self.report.usable:
            self.summary.setText(self.tr("A chassis port can be opened: {ports}").format(
                ports=", ".join(self.report.usable)))
        else:
            self.summary.setText(self.tr(
                "No chassis port can be opened yet. Do the fix under the first PROBLEM, then "
                "press Check again."))
        self.text.setPlainText(render_text(self.report, self._language()))

    def _copy(self) -> None:
        QGuiApplication.clipboard().setText(self.text.toPlainText())

    def finish(self) -> None:
        """Wait for a check still running (it ends by itself within seconds)."""
        if self._thread is not None:
            self._thread.join()
            self._thread = None


def show_doctor(window) -> DoctorDialog:
    """Open the window's doctor dialog (built the first time) and run a check."""
    dialog = getattr(window, "_doctor_dialog", None)
    if dialog is None:
        dialog = DoctorDialog(window, language=lambda: getattr(window, "lang", "en"))
        window._doctor_dialog = dialog
    dialog.show()
    dialog.raise_()
    dialog.activateWindow()
    dialog.run()
    return dialog
