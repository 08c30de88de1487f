"""Help → Why is there no port?: the port doctor's report (``assistant.doctor``) in the
window's language, with a button to check again after a fix.  The doctor reads sysfs, /proc
and the kernel log (Windows: SetupAPI, which can take seconds), so it runs on a thread of its
own (a ``Task``, ``task.py``); this dialog only renders what it found, in the GUI thread.
"""
from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import Signal
from PySide6.QtGui import QFontDatabase, QGuiApplication
from PySide6.QtWidgets import (QDialog, QDialogButtonBox, QLabel, QPlainTextEdit, QPushButton,
                               QVBoxLayout, QWidget)

from ..doctor import Report, examine
from ..doctor.render import render_text
from .retranslating import Retranslating
from .task import Task


class DoctorDialog(Retranslating, QDialog):
    """Signals (GUI thread): ``checked(Report)`` after each run."""
    checked = Signal(object)

    def __init__(self, parent: QWidget | None = None, *, language: Callable[[], str] = lambda: "en",
                 doctor: Callable[[], Report] | None = None) -> None:
        super().__init__(parent, objectName="doctorDialog")
        self._language, self._doctor = language, doctor
        self.report: Report | None = None
        self._error: str | None = None
        self._task: Task | None = None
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
        self.resize(860, 480)
        self.retranslate()

    def retranslate(self) -> None:
        self.setWindowTitle(self.tr("Why is there no port?"))
        self.again.setText(self.tr("Check again"))
        self.copy.setText(self.tr("Copy"))
        self._show()

    @property
    def running(self) -> bool:
        return self._task is not None

    def run(self) -> None:
        """Check again (off the GUI thread); ignored while a check is going."""
        if self._task is not None:
            return
        self.again.setEnabled(False)
        doctor = self._doctor or examine
        self._task = Task(lambda report: doctor(), "port doctor", self)
        self._task.done.connect(self._on_found)
        self._show()
        self._task.start()

    def _on_found(self, result, error) -> None:
        self._task = None
        self.again.setEnabled(True)
        if error is None and isinstance(result, Report):
            self.report, self._error = result, None
        else:  # a broken probe is said, not a crash
            error = error or TypeError(f"the doctor returned {type(result).__name__}")
            self.report, self._error = None, str(error) or type(error).__name__
        self._show()
        if self.report is not None:
            self.checked.emit(self.report)

    def _show(self) -> None:
        if self._task is not None:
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
        """Wait for a check still running (it ends by itself within seconds); its result is
        not shown (the window is closing)."""
        if self._task is not None:
            self._task.done.disconnect(self._on_found)
            self._task.wait()
            self._task = None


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
