"""The guided check in the window (issue 14, point 4): Tools → Verify chassis… on the simulated
chassis runs the stand check to a pass with every judged row green and saves a report that
validates; a reversed Z turns its row red; Space, Esc or closing the dialog in the middle of a
motion step end the run and leave zero last on the wire; meanwhile the drive panel says what
the check sends and cannot be armed, and the send pane is disabled."""
from __future__ import annotations

import json
from pathlib import Path
import os
import subprocess
import sys
import textwrap

import pytest
from PySide6.QtCore import QSettings, Qt
from PySide6.QtGui import QDesktopServices

from assistant.link import LineSettings, LinkState
from assistant.traffic import Sent
from assistant.ui.hotplug import PortWatcher
from assistant.session.telemetry import command_values
from assistant.ui.main_window import MainWindow

# (half the speed on Windows, whose waits end on a timer tick: see tests/test_verify.py)
GOOD = f"sim://diff?timescale={4 if os.name == 'posix' else 2}&stand=1"
# The tests that stop a run in the middle of a motion step: on the real clock, so the step
# (1.5 s each way) is still on when the test, seeing it, stops it, however loaded the machine
# (at 4x a step is 0.4 s, and at load 10 it had been judged before the key press arrived).
MID_RUN = "sim://diff?timescale=1&stand=1"
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture
def window(qtbot, tmp_path):
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    watcher = PortWatcher(scan=lambda: [], interval_ms=50)
    w = MainWindow(settings, watcher=watcher)
    qtbot.addWidget(w)
    watcher.start()
    w.show()
    qtbot.waitExposed(w)
    yield w
    w.close()
    watcher.stop()


class SentLog:
    """Every frame the link wrote, tapped where the link reports it (its own thread)."""

    def __init__(self, window) -> None:
        self.items: list[Sent] = []
        inbox = window.controller._inbox
        forward = inbox.on_traffic

        def tap(item):
            if isinstance(item, Sent):
                self.items.append(item)
            forward(item)
        inbox.on_traffic = tap

    def commands(self) -> list[tuple[float, float, float]]:
        out = []
        for item in list(self.items):
            values = command_values(item.data)
            if values is not None:
                out.append(tuple(values))
        return out

    def zeros_after_last_motion(self) -> int:
        commands = self.commands()
        moving = [i for i, c in enumerate(commands) if any(c)]
        start = moving[-1] + 1 if moving else 0
        return sum(1 for c in commands[start:] if not any(c))


def open_dialog(qtbot, window, url: str, tmp_path):
    window.open_port(LineSettings(url), False)
    qtbot.waitUntil(lambda: window.controller.status is not None
                    and window.controller.status.state == LinkState.OPEN, timeout=5000)
    window.verify_action.trigger()  # Tools → Verify chassis…
    dialog = window._verify_dialog
    qtbot.waitExposed(dialog)
    dialog.folder_edit.setText(str(tmp_path / "reports"))
    dialog.set_setup("stand")
    return dialog


def start_stand(qtbot, dialog):
    assert not dialog.start_button.isEnabled()  # stand: not before the wheels are confirmed
    dialog.confirm_check.setChecked(True)
    assert dialog.start_button.isEnabled()
    qtbot.mouseClick(dialog.start_button, Qt.MouseButton.LeftButton)
    assert dialog.running


def test_the_guided_stand_check_passes_every_row_and_saves_a_report_that_validates(
        qtbot, window, tmp_path, monkeypatch):
    from assistant.verify import validate
    from assistant.ui.verify_dialog import COLOURS
    opened = []
    monkeypatch.setattr(QDesktopServices, "openUrl", lambda url: opened.append(url) or True)
    dialog = open_dialog(qtbot, window, GOOD, tmp_path)
    ids = [c.id for c in dialog._checks]
    assert "motion.vz.sign" in ids and all(dialog.verdict_of(i) is None for i in ids)  # grey
    assert not dialog.save_button.isEnabled()
    with qtbot.waitSignal(dialog.finished_run, timeout=30000) as done:
        start_stand(qtbot, dialog)
    assert done.args == ["pass", ""]
    verdicts = {i: dialog.verdict_of(i) for i in ids}
    judged = [i for i, v in verdicts.items() if v not in ("n/a", "info")]
    assert len(judged) >= 12 and all(verdicts[i] == "pass" for i in judged), verdicts
    for i in judged:  # green, with the value the check measured
        row = dialog.row_of(i)
        assert dialog.table.item(row, 1).foreground().color().name() == COLOURS["pass"]
        assert dialog.table.item(row, 2).text() not in ("", "–")
    assert verdicts["boot.gate"] == "n/a"  # not watched from power-on
    assert dialog.save_button.isEnabled()
    json_path, html_path = dialog.save()
    assert os.path.dirname(json_path) == str(tmp_path / "reports")
    report = json.loads(Path(json_path).read_text(encoding="utf-8"))
    assert validate(report) == []
    assert report["verdict"] == "pass" and report["setup"] == "stand"
    assert report["model"] == {"name": "diff", "source": "url", "axes": ["vx", "vz"]}
    assert report["motion"]["confirmed_by"] == "window" and report["port"]["url"] == GOOD
    # the remarks the command line writes for the same run (verify/report.py, run_remarks)
    assert any("mirrored harness" in r for r in report["remarks"])  # a stand run's blind spot
    assert any("real time" in r for r in report["remarks"])  # the sim's time scale
    page = Path(html_path).read_text(encoding="utf-8")
    assert page.lstrip().lower().startswith("<!doctype html") and "motion.vz.sign" in page
    # (Qt's local file names use / on Windows too)
    assert [os.path.normpath(u.toLocalFile()) for u in opened] == [os.path.normpath(html_path)]
    # the window is itself again: nothing locked, the drive panel no longer "verifying"
    assert window.drive_panel.arm_check.isEnabled() and window.send_pane.isEnabled()
    assert "verifying" not in window.drive_panel.frame_state.text()
    assert window.verify_evidence is None


def test_the_checks_evidence_keeps_up_while_the_gui_thread_is_busy(qtbot, window):
    # It is fed in the link's thread: a busy GUI thread (a paint, an import, a loaded machine)
    # does not make the check see the link go quiet and abort ("no status frame for 7.4 s: the
    # link went away", at half a CPU on the 4x simulator), as it did when the drain fed it.
    import time

    from assistant.verify.evidence import Evidence
    window.open_port(LineSettings("sim://diff"), False)
    evidence = Evidence(1.0)
    window.set_verifying(evidence)
    qtbot.waitUntil(lambda: evidence.frames >= 3, timeout=10000)
    time.sleep(2.0)  # the GUI thread runs nothing meanwhile: no drain
    stale = time.monotonic() - evidence.last_frame_t
    window.set_verifying(None)
    window.close_port()
    assert stale < 1.0, f"the newest frame the check has is {stale:.2f} s old"
    assert window.controller.traffic_tap is None  # the check is over: nothing taps the link


def test_a_reversed_z_turns_the_vz_sign_row_red(qtbot, window, tmp_path):
    from assistant.ui.verify_dialog import COLOURS
    dialog = open_dialog(qtbot, window, GOOD + "&reverse_z=1", tmp_path)
    with qtbot.waitSignal(dialog.finished_run, timeout=30000) as done:
        start_stand(qtbot, dialog)
    assert done.args[0] == "fail"
    assert dialog.verdict_of("motion.vz.sign") == "fail"
    assert dialog.verdict_of("motion.vx.sign") == "pass"
    row = dialog.row_of("motion.vz.sign")
    assert dialog.table.item(row, 1).foreground().color().name() == COLOURS["fail"]
    assert "FAIL" in dialog.verdict_label.text()


def wait_for_driving(qtbot, window):
    qtbot.waitUntil(lambda: "verifying: driving vx 0.1 m/s"
                    in window.drive_panel.frame_state.text(), timeout=60000)


@pytest.mark.parametrize("key", [Qt.Key.Key_Space, Qt.Key.Key_Escape])
def test_space_or_esc_during_a_motion_step_ends_the_run_with_zero_last(qtbot, window, tmp_path,
                                                                       key):
    dialog = open_dialog(qtbot, window, MID_RUN, tmp_path)
    sent = SentLog(window)
    start_stand(qtbot, dialog)
    wait_for_driving(qtbot, window)
    # nothing else may drive meanwhile
    assert not window.drive_panel.arm_check.isEnabled() and not window.send_pane.isEnabled()
    assert any(c[0] > 0 for c in sent.commands())
    with qtbot.waitSignal(dialog.finished_run, timeout=5000) as done:
        qtbot.keyClick(dialog.table, key)
    assert done.args[1] == "Stop"
    assert dialog.isVisible()  # Esc during a run is Stop, not Close: the table stays in sight
    qtbot.waitUntil(lambda: sent.zeros_after_last_motion() >= 3, timeout=3000)
    assert window.controller.link.command.is_zero
    assert dialog.report is not None and dialog.report["aborted"] == "Stop"
    assert dialog.verdict_of("motion.vx.sign") == "n/a"  # not judged: the step was cut short
    assert window.drive_panel.arm_check.isEnabled()


def test_space_in_the_window_ends_the_run_too(qtbot, window, tmp_path):
    dialog = open_dialog(qtbot, window, MID_RUN, tmp_path)
    sent = SentLog(window)
    start_stand(qtbot, dialog)
    wait_for_driving(qtbot, window)
    with qtbot.waitSignal(dialog.finished_run, timeout=5000) as done:
        qtbot.keyClick(window.receive_pane, Qt.Key.Key_Space)
    assert done.args[1].startswith("Stop")
    qtbot.waitUntil(lambda: sent.zeros_after_last_motion() >= 3, timeout=3000)


def test_closing_the_dialog_mid_run_aborts_it_with_zero(qtbot, window, tmp_path):
    dialog = open_dialog(qtbot, window, MID_RUN, tmp_path)
    sent = SentLog(window)
    start_stand(qtbot, dialog)
    wait_for_driving(qtbot, window)
    with qtbot.waitSignal(dialog.finished_run, timeout=5000) as done:
        dialog.close()
    assert done.args[1] == "the dialog was closed"
    assert not dialog.isVisible() and not dialog.running
    qtbot.waitUntil(lambda: sent.zeros_after_last_motion() >= 3, timeout=3000)
    assert window.controller.link.command.is_zero


def test_closing_the_window_mid_run_ends_it_and_joins_its_thread(qtbot, window, tmp_path):
    dialog = open_dialog(qtbot, window, MID_RUN, tmp_path)
    start_stand(qtbot, dialog)
    wait_for_driving(qtbot, window)
    runner = dialog.runner
    window.close()
    assert runner.aborted and runner.abort_reason == "the window was closed"
    assert not dialog.running


def test_the_window_starts_without_the_checks_and_imports_them_for_the_dialog(tmp_path):
    result = subprocess.run([sys.executable, "-c", textwrap.dedent(f"""
        import sys
        from PySide6.QtCore import QSettings
        from PySide6.QtWidgets import QApplication
        app = QApplication([])
        from assistant.ui.main_window import MainWindow
        w = MainWindow(QSettings({str(tmp_path / "s.ini")!r}, QSettings.Format.IniFormat))
        w.show()
        app.processEvents()
        print("shown", "assistant.verify" in sys.modules)
        w.verify_action.trigger()
        print("dialog", "assistant.verify" in sys.modules, w._verify_dialog.isVisible())
        w.shutdown()
    """)], cwd=ROOT, capture_output=True, text=True, timeout=60,
        env={**os.environ, "QT_QPA_PLATFORM": "offscreen",
             "WHEELTEC_ASSISTANT_LOG_DIR": str(tmp_path / "logs")})
    assert result.returncode == 0, result.stderr
    assert "shown False" in result.stdout and "dialog True True" in result.stdout


def test_the_dialog_follows_the_window_into_chinese_and_back(qtbot, tmp_path):
    from PySide6.QtCore import QCoreApplication
    from assistant.ui.translation import Translations
    translations = Translations(QCoreApplication.instance())
    settings = QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat)
    w = MainWindow(settings, watcher=PortWatcher(scan=lambda: []), translations=translations)
    qtbot.addWidget(w)
    w.show()
    try:
        w.verify_action.trigger()
        dialog = w._verify_dialog
        row = dialog.row_of("motion.vz.sign")
        w.set_language("zh")
        qtbot.waitUntil(lambda: "方向" in dialog.table.item(row, 0).text(), timeout=2000)
        assert dialog.start_button.text() == "开始" and dialog.windowTitle() == "校验底盘"
        assert dialog.table.horizontalHeaderItem(1).text() == "结论"
        assert "支架" in dialog.instruction.text()
        w.set_language("en")
        qtbot.waitUntil(lambda: "vz sign" in dialog.table.item(row, 0).text(), timeout=2000)
        assert dialog.start_button.text() == "Start"
    finally:
        w.close()
        translations.install("en")


@pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")
def test_a_run_whose_port_is_lost_shows_incomplete_not_pass(qtbot, window, tmp_path):
    """Issue 18, point 2: the port lost at rest ended the run with "Stopped" in amber but the
    verdict the dialog gave (and the report kept) was "pass"."""
    from assistant.verify import validate
    from pty_chassis import Chassis
    with Chassis() as chassis:
        dialog = open_dialog(qtbot, window, chassis.path, tmp_path)
        start_stand(qtbot, dialog)
        qtbot.waitUntil(lambda: dialog.verdict_of("boot.gate") is not None, timeout=10000)
        with qtbot.waitSignal(dialog.finished_run, timeout=15000) as done:
            chassis.unplug()  # at rest: the link checks are still to be judged
    verdict, reason = done.args
    assert verdict == "incomplete" and reason.startswith("the port went away")
    assert reason.count("the port went away") == 1, reason
    assert "INCOMPLETE" in dialog.verdict_label.text() and "PASS" not in dialog.verdict_label.text()
    assert dialog.report["verdict"] == "incomplete" and validate(dialog.report) == []
