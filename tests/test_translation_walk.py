"""Every string in both languages (issue 21, point 3): the window is used in English against a
live simulated chassis (a guided check run at the bench, a repeat stopped by Space, a file that
is no capture opened and exported, the port doctor asked), then switched to 中文 live, and
every page, tab, dock section (unfolded), dialog (Verify in each setup, the port doctor,
Export, About, the file dialogs' titles) and menu (every action's text and tooltip) is walked:
any visible text with English words in it fails the test (tests/untranslated.py says what
counts: hex, numbers, units, file names, port paths and proper names do not).  Then the same
things are done again in Chinese, and every status message shown meanwhile must be Chinese too.
"""
from __future__ import annotations

import html
import os
import re

import pytest
from PySide6.QtCore import QCoreApplication, QSettings, Qt, QTimer
from PySide6.QtWidgets import QApplication, QFileDialog, QWidget

from untranslated import leftovers, widget_texts

from assistant.link import LineSettings, LinkState
from assistant.ui.hotplug import PortWatcher

# A chassis on a stand whose line garbles a frame now and then: bad frames in the log, and a
# health badge that turns red.
SIM = (f"sim://diff?timescale={4 if os.name == 'posix' else 2}&stand=1&bad_bcc=0.05&seed=3"
       "&recharge=1&s_series=1")  # and the Modes page's charger and lights


@pytest.fixture
def walk(qtbot, tmp_path, monkeypatch):
    from assistant.ui.translation import Translations
    from assistant.ui.main_window import MainWindow
    translations = Translations(QCoreApplication.instance())
    translations.install("en")
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    settings.setValue("capture/folder", str(tmp_path / "captures"))  # no spaces in the path
    settings.setValue("verify/folder", str(tmp_path / "reports"))
    window = MainWindow(settings, watcher=PortWatcher(scan=lambda: []),
                        translations=translations)
    qtbot.addWidget(window)
    window.capture.interactive = False  # a problem in the status bar, not a modal box
    window.show()
    qtbot.waitExposed(window)
    w = Walk(qtbot, window, tmp_path, monkeypatch)
    yield w
    for dialog in w.dialogs:
        dialog.close()
    window.close()
    translations.install("en")


class Walk:
    """The window, the dialogs it opened, and what the walk found."""

    def __init__(self, qtbot, window, tmp_path, monkeypatch) -> None:
        self.qtbot, self.window, self.tmp_path = qtbot, window, tmp_path
        self.found: list[tuple[str, str]] = []
        self.dialogs: list[QWidget] = []
        self.status_shown: list[str] = []
        self.captions: list[str] = []
        bar = window.statusBar()
        bar.messageChanged.connect(lambda text: text and self.status_shown.append(
            bar.currentMessage()))
        for name in ("getOpenFileName", "getSaveFileName", "getExistingDirectory"):
            monkeypatch.setattr(QFileDialog, name, self._file_dialog(name))
        self.garbage = tmp_path / "not-a-capture.wtcap"
        self.garbage.write_bytes(b"\x7b\x00\x00 this is not a capture\n" * 4)

    def _file_dialog(self, name):
        def ask(parent=None, caption="", *args, **kwargs):
            self.captions.append(caption)
            return "" if name == "getExistingDirectory" else ("", "")
        return ask

    # -- using the window ---------------------------------------------------------------

    def open_sim(self) -> None:
        w = self.window
        w.open_port(LineSettings(SIM), False)
        self.qtbot.waitUntil(lambda: w.controller.status is not None
                             and w.controller.status.state == LinkState.OPEN, timeout=10000)
        self.qtbot.waitUntil(lambda: w.session.stats.snapshot().frames >= 20, timeout=10000)

    def open_a_missing_port(self) -> None:
        """A port that is not there: the port bar and the status bar say why."""
        w = self.window
        url = str(self.tmp_path / "ttyUSB9")
        w.open_port(LineSettings(url), False)
        self.qtbot.waitUntil(lambda: w.controller.status is not None
                             and w.controller.status.url == url
                             and w.controller.status.state != LinkState.OPEN
                             and bool(w.controller.status.reason), timeout=10000)
        self.qtbot.wait(100)

    def verify_at_the_bench(self):
        w = self.window
        w.verify_action.trigger()
        dialog = w._verify_dialog
        if dialog not in self.dialogs:
            self.dialogs.append(dialog)
        self.qtbot.waitExposed(dialog)
        dialog.set_setup("bench")
        with self.qtbot.waitSignal(dialog.finished_run, timeout=60000):
            dialog.start()
        return dialog

    def verify_stopped_on_the_stand(self, key):
        """A stand run ended by a key once it is under way: incomplete, with its reason."""
        w = self.window
        dialog = w._verify_dialog
        dialog.set_setup("stand")
        dialog.confirm_check.setChecked(True)
        with self.qtbot.waitSignal(dialog.finished_run, timeout=60000):
            dialog.start()
            self.qtbot.waitUntil(lambda: dialog.progress.value() > 0, timeout=30000)
            self.qtbot.keyClick(dialog.table, key)
        return dialog

    def repeat_stopped_by(self, key) -> None:
        """A frame sent every 100 ms, started with Send, ended by a key in the window."""
        w = self.window
        pane = w.send_pane
        pane.input.setText("7B 00 00 00 00 00 00 00 00 7B 7D")
        pane.repeat_interval.setValue(100)
        pane.repeat_check.setChecked(True)
        pane.send()
        self.qtbot.waitUntil(lambda: w.session.stats.snapshot().writes >= 2, timeout=5000)
        self.qtbot.keyClick(w.receive_pane, key)
        self.qtbot.waitUntil(lambda: not pane.repeat_check.isChecked(), timeout=3000)

    def capture_problems(self) -> None:
        """The capture core's errors: a file that is no capture opened, then exported."""
        capture = self.window.capture
        assert not capture.open_capture(str(self.garbage))
        with self.qtbot.waitSignal(capture.job_done, timeout=20000):
            capture.start_export(str(self.garbage), "csv", str(self.tmp_path / "out.csv"))

    def modes(self) -> None:
        """The Modes page used: auto-recharge asked for and ended, docking speeds, lights."""
        panel = self.window.modes_panel
        panel.request_recharge(1)
        panel.send_docking_speeds()
        panel.s_series_check.setChecked(True)
        panel.send_lights((255, 0, 0))
        panel.toggle_buzzer()
        self.qtbot.wait(300)
        panel.request_recharge(0)
        self.qtbot.wait(200)

    def record_and_replay(self) -> None:
        """A recording made, then opened: the replay's transport bar and its messages."""
        capture = self.window.capture
        assert capture.start_recording()
        self.qtbot.wait(600)
        path = capture.stop_recording()
        assert path is not None
        assert capture.open_capture(path)
        self.qtbot.wait(300)

    def ask_the_doctor(self):
        from assistant.ui.doctor_dialog import show_doctor
        dialog = show_doctor(self.window)
        if dialog not in self.dialogs:
            self.dialogs.append(dialog)
        self.qtbot.waitUntil(lambda: not dialog.running, timeout=30000)
        return dialog

    # -- looking ------------------------------------------------------------------------

    def look(self, widget: QWidget, where: str) -> None:
        self.found += [(f"{where}: {place}", text) for place, text in
                       leftovers(widget_texts(widget))]

    def look_everywhere(self, label: str) -> None:
        """Every tab with every dock section unfolded, every dialog open, the about box,
        the export dialog and the file dialogs' titles."""
        from assistant.ui.capture_controls import ExportDialog
        from assistant.ui.fold import FoldingGroupBox
        w = self.window
        folds = w.findChildren(FoldingGroupBox)
        was_folded = {box: box.folded for box in folds}
        for box in folds:
            box.set_folded(False)
        for index in range(w.tabs.count()):
            w.tabs.setCurrentIndex(index)
            self.qtbot.wait(150)  # a page built on first sight, its plots drawn
            self.look(w, f"{label}, tab {index}")
        for box, folded in was_folded.items():
            box.set_folded(folded)
        w.tabs.setCurrentIndex(0)
        for dialog in self.dialogs:
            if dialog.isVisible():
                self.look(dialog, f"{label}, {dialog.objectName()}")
        verify = w._verify_dialog
        if verify is not None and not verify.running:
            for setup in ("stand", "floor"):  # their plans: the motion checks' limits
                verify.set_setup(setup)
                self.qtbot.wait(10)
                self.look(verify, f"{label}, verify plan {setup}")
        w.port_bar.show_settings_popup()  # the line settings
        popup = w.port_bar.settings_popup
        self.qtbot.waitExposed(popup)
        self.look(popup, f"{label}, line settings")
        popup.hide()
        w.drive_panel.set_port_model("mec")  # the sideways axis and its texts
        self.qtbot.wait(50)
        self.look(w, f"{label}, mecanum")
        w.drive_panel.set_port_model(None)
        export = ExportDialog(w.capture.export_sources(), w.capture.folder(), w)
        export.show()
        self.qtbot.waitExposed(export)
        self.look(export, f"{label}, export dialog")
        export.close()
        self.look(self._modal(w.about_action.trigger), f"{label}, about")
        del self.captions[:]
        for action in (w.capture.folder_action, w.capture.open_action):
            action.trigger()
        if verify is not None:
            verify.firmware_button.click()
            verify.folder_button.click()
        w.send_pane.file_button.click()
        self.found += [(f"{label}, file dialog title", c) for c in self.captions
                       if leftovers([("", c)])]

    def _modal(self, trigger) -> QWidget:
        """What a modal box (QMessageBox.about ...) shows: read while it is open, closed."""
        seen: list[QWidget] = []

        def grab():
            box = QApplication.activeModalWidget()
            if box is None:
                QTimer.singleShot(20, grab)
                return
            seen.append(box)
            self.found.extend(leftovers(widget_texts(box)))
            box.close()
        QTimer.singleShot(20, grab)
        trigger()
        assert seen, "no modal box came up"
        return QWidget()  # already read: nothing more to see

    def report(self) -> str:
        lines = sorted({f"{where}: {text!r}" for where, text in self.found})
        return f"{len(lines)} English texts left in the Chinese window:\n" + "\n".join(lines)


def test_a_live_switch_to_chinese_leaves_no_english_anywhere(walk, qtbot):
    w = walk.window
    # In English first: what the window says now must follow the switch.
    walk.open_sim()
    walk.verify_at_the_bench()
    walk.verify_stopped_on_the_stand(Qt.Key.Key_Space)
    walk.repeat_stopped_by(Qt.Key.Key_Space)
    walk.capture_problems()
    walk.modes()
    walk.ask_the_doctor()
    walk.record_and_replay()
    w.capture.close_capture()
    walk.open_a_missing_port()
    w.raise_()
    w.set_language("zh")
    qtbot.wait(50)  # LanguageChange is posted
    assert w.windowTitle() == "WHEELTEC 底盘调试助手"
    walk.look_everywhere("after the switch")
    # And in Chinese from the start: the same things said anew.
    walk.open_sim()
    del walk.status_shown[:]
    walk.verify_at_the_bench()
    walk.repeat_stopped_by(Qt.Key.Key_Escape)
    walk.capture_problems()
    walk.modes()
    walk.ask_the_doctor().run()
    qtbot.waitUntil(lambda: not walk.dialogs[-1].running, timeout=30000)
    walk.record_and_replay()
    walk.look_everywhere("in Chinese, replaying")
    w.capture.close_capture()
    w.close_port()
    walk.open_a_missing_port()
    walk.look_everywhere("in Chinese, closed")
    walk.found += [("status message in Chinese", text) for text in walk.status_shown
                   if leftovers([("", text)])]
    if os.environ.get("WALK_REPORT"):  # the whole list, for whoever fixes what it found
        with open(os.environ["WALK_REPORT"], "w", encoding="utf-8") as f:
            f.write(walk.report() + "\n")
    assert not walk.found, walk.report()


def test_with_a_second_port_open_the_chinese_window_has_no_english_either(walk, qtbot):
    """Issue 23: the connection tabs, 'Driving: …', File → Open another port… and Second
    port of (filled with the other tab), both pages walked, a notice said on the second."""
    w = walk.window
    walk.open_sim()
    second = w.add_port()
    second.open_port(LineSettings("sim://mec?timescale=4&recharge=1"), False)
    qtbot.waitUntil(lambda: second.controller.status is not None
                    and second.controller.status.state == LinkState.OPEN, timeout=10000)
    qtbot.waitUntil(lambda: second.session.stats.snapshot().frames >= 20, timeout=10000)
    walk.repeat_stopped_by(Qt.Key.Key_Space)  # on the second: both ports stopped
    w.set_language("zh")
    qtbot.wait(50)  # LanguageChange is posted
    assert w.driving_label.text().startswith("遥控中：")
    w.file_menu.aboutToShow.emit()  # Second port of: the other tab listed
    assert len(w.pair_menu.actions()) == 2
    walk.look_everywhere("two ports, the second")
    w.select_page(0)
    walk.look_everywhere("two ports, the first")
    w.add_port()  # a third, not yet open: its tab says so in Chinese
    walk.look(w, "a port not yet open")
    assert not walk.found, walk.report()


def test_every_check_says_its_limit_in_both_languages_and_the_report_keeps_the_english():
    import json

    from untranslated import english_words

    from assistant.verify.checks import catalogue, unit_in
    from assistant.verify.live import FLAG_STOP
    for check in [*catalogue(), FLAG_STOP]:
        limit = check.limit
        assert limit.get("en") == str(limit) and not english_words(limit.get("zh")), check.id
        assert not english_words(unit_in(check.unit, "zh")), check.id
    battery = {c.id: c for c in catalogue()}["battery"]
    # the report, the command line and the logs read the English, as before
    assert json.loads(json.dumps({"limit": battery.limit})) == {
        "limit": "6S: warn < 21 V, fail < 20 or > 25.5 V"}
    assert battery.limit.get("zh") == "6S：低于 21 V 警告，低于 20 V 或高于 25.5 V 失败"


def test_the_capture_core_says_its_errors_as_messages_the_window_translates(tmp_path):
    from assistant.capture import Capture, NotACapture
    from assistant.messages import Message, reason_of
    bad = tmp_path / "x.wtcap"
    bad.write_bytes(b"garbage\n")
    with pytest.raises(NotACapture) as caught:
        Capture(bad)
    said = reason_of(caught.value)
    assert isinstance(said, Message) and str(caught.value) == str(said)
    assert "is not a wheeltec capture" in str(caught.value)  # the command line's English


def test_the_chinese_html_report_says_the_limits_in_chinese_and_the_json_keeps_the_english():
    from untranslated import english_words

    from assistant.verify import Plan, build_report, to_html
    from assistant.verify.checks import Measured
    from assistant.verify.evidence import Evidence
    plan = Plan("bench", "diff", motion=False)
    checks = plan.checks()
    measured = Measured(Evidence(1.0), "bench")
    results = [c.evaluate(measured) for c in checks]
    report = build_report(checks, results, measured, plan,
                          port={"url": "sim://diff", "device": "sim://diff", "usb": None},
                          line={"baud": 115200, "framing": "8N1", "flow": "none", "dtr": True,
                                "rts": False}, model_source="url")
    battery = next(c for c in report["checks"] if c["id"] == "battery")
    assert battery["limit"] == "6S: warn < 21 V, fail < 20 or > 25.5 V"
    page = to_html(report, "zh")
    assert "6S：低于 21 V 警告，低于 20 V 或高于 25.5 V 失败" in page
    cells = re.findall(r"<td>([^<]*)</td>", page)
    assert cells and not [c for c in cells if english_words(html.unescape(c))]
    assert "6S: warn &lt; 21 V" in to_html(report, "en")
