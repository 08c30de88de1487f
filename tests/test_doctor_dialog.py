"""Help → Why is there no port? shows the port doctor's report in the window's language, and
Check again runs it anew after the fix."""
from __future__ import annotations

import os

import pytest
from fake_sysfs import ALICE, DIALOUT, Machine
from PySide6.QtCore import QSettings

import assistant.ui.doctor_dialog as doctor_dialog
from assistant.doctor import examine
from assistant.ui.hotplug import PortWatcher
from assistant.ui.translation import Translations
from assistant.ui.main_window import MainWindow

pytestmark = pytest.mark.skipif(os.name != "posix", reason="the fake machine uses symlinks")


@pytest.fixture
def machine(tmp_path, monkeypatch):
    m = Machine(tmp_path)
    m.sysfs.add_adapter(0x1A86, 0x7523, driver="ch341", tty="ttyUSB0")
    m.session = {ALICE}  # not in dialout: the report has a problem to show
    m.login = {ALICE}
    monkeypatch.setattr(doctor_dialog, "examine", lambda: examine(m.env()))
    return m


@pytest.fixture
def window(qtbot, tmp_path, qapp):
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    watcher = PortWatcher(scan=lambda: [], interval_ms=50)
    translations = Translations(qapp)
    w = MainWindow(settings, watcher=watcher, translations=translations)
    qtbot.addWidget(w)
    watcher.start()
    w.show()
    yield w
    dialog = getattr(w, "_doctor_dialog", None)
    if dialog is not None:
        dialog.finish()
    w.close()
    watcher.stop()
    translations.install("en")


def test_the_help_menu_opens_the_report_and_check_again_sees_the_fix(qtbot, window, machine):
    actions = {a.objectName(): a for a in window.help_menu.actions()}
    action = actions["doctorAction"]
    assert action.text().replace("&", "") == "Why is there no port?"
    action.trigger()
    dialog = window._doctor_dialog
    qtbot.waitUntil(lambda: dialog.report is not None, timeout=5000)
    assert dialog.isVisible()
    text = dialog.text.toPlainText()
    assert "PROBLEM" in text and "fix: sudo usermod -aG dialout alice" in text
    assert "No chassis port can be opened yet" in dialog.summary.text()
    machine.session = {ALICE, DIALOUT}  # the user logged in again
    with qtbot.waitSignal(dialog.checked, timeout=5000) as done:
        dialog.again.click()
    assert done.args[0].usable == (machine.node("ttyUSB0"),)
    assert machine.node("ttyUSB0") in dialog.summary.text()
    assert "PROBLEM" not in dialog.text.toPlainText()


def test_the_report_follows_the_windows_language(qtbot, window, machine):
    window.open_doctor()
    dialog = window._doctor_dialog
    qtbot.waitUntil(lambda: dialog.report is not None, timeout=5000)
    window.set_language("zh")
    qtbot.waitUntil(lambda: "解决：sudo usermod -aG dialout alice" in dialog.text.toPlainText(),
                    timeout=5000)
    assert dialog.windowTitle() == "为什么没有串口？"
    assert "串口" in dialog.summary.text()
    assert "为什么没有串口" in window.doctor_action.text()


def test_a_check_that_fails_says_so_in_one_line(qtbot):
    def broken():
        raise OSError("sysfs is not mounted")

    dialog = doctor_dialog.DoctorDialog(doctor=broken)
    qtbot.addWidget(dialog)
    dialog.run()
    assert dialog.running and not dialog.again.isEnabled()
    qtbot.waitUntil(lambda: not dialog.running, timeout=5000)
    assert dialog.summary.text() == "The check failed: sysfs is not mounted"
    assert dialog.again.isEnabled()
