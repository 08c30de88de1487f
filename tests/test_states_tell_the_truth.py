"""What the window shows is true of the port it shows it for (issue 21, point 2): the guided
check opens fresh on another port, the health badges say "no data" when there is none and
know the setup, the Modes page's "Sent:" belongs to its port, "Send every" waits for Send,
Esc says Esc, and the black box's CSV has the pane's times."""
from __future__ import annotations

import csv
import os
import threading
import time

import pytest
from PySide6.QtCore import QSettings, Qt
from wire import MANUAL_COMMAND, MANUAL_UPLINK

from assistant.link import LineSettings, LinkState
from assistant.ui.hotplug import PortWatcher
from assistant.session import FRAME
from assistant.ui import health_badges
from assistant.ui.main_window import MainWindow

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")

MANUAL_BODY = "7B 00 00 00 64 00 00 00 00"


@pytest.fixture
def window(qtbot, tmp_path):
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    w = MainWindow(settings, watcher=PortWatcher(scan=lambda: [], interval_ms=1000))
    qtbot.addWidget(w)
    w.capture.interactive = False
    w.capture.set_folder(str(tmp_path / "captures"))
    w.show()
    qtbot.waitExposed(w)
    yield w
    w.close()


def open_on(qtbot, window, url):
    window.open_port(LineSettings(url), False)
    qtbot.waitUntil(lambda: window.controller.status is not None
                    and window.controller.status.state == LinkState.OPEN, timeout=5000)


def verdict(window, bid):
    result = window.health.results.get(bid)
    return None if result is None else result.verdict


def grey(window) -> bool:
    """Every badge grey, saying there is no data."""
    health = window.health
    return bool(health.badges) and health.no_data is not None and all(
        health_badges.COLOURS["n/a"][1] in label.styleSheet()
        and health.no_data in label.toolTip() for label in health.badges.values())


# -- the guided check -----------------------------------------------------------------------

def test_verify_opens_fresh_on_another_port(qtbot, window, tmp_path):
    open_on(qtbot, window, "sim://diff?timescale=4&stand=1")
    window.verify_action.trigger()  # Tools → Verify chassis…
    dialog = window._verify_dialog
    dialog.folder_edit.setText(str(tmp_path / "reports"))
    dialog.confirm_check.setChecked(True)  # stand: the wheels are off the ground
    with qtbot.waitSignal(dialog.finished_run, timeout=10000):
        dialog.start()
        qtbot.waitUntil(lambda: dialog.runner is not None, timeout=2000)
        dialog.stop()  # STOP: the run ends with its verdict and report
    assert dialog.verdict_label.text() and dialog.report is not None
    assert dialog.save_button.isEnabled()
    dialog.hide()
    window.close_port()
    open_on(qtbot, window, "sim://mec?timescale=4")
    window.verify_action.trigger()  # the same menu, on another port
    qtbot.waitUntil(lambda: dialog.model == "mec", timeout=2000)  # it heard of the port
    assert dialog.isVisible()
    assert all(dialog.verdict_of(c.id) is None for c in dialog._checks)  # a grey table
    assert dialog.verdict_label.text() == "" and dialog.now_label.text() == ""
    assert dialog.report is None and not dialog.save_button.isEnabled()


# -- the health badges ----------------------------------------------------------------------

def test_health_badges_go_grey_without_data_and_come_back_with_it(qtbot, window, peer):
    open_on(qtbot, window, peer.path)
    writing = {"on": True}

    def chassis():  # 20 frames a second while "on"
        while writing["on"] is not None:
            if writing["on"]:
                peer.write(MANUAL_UPLINK)
            time.sleep(0.05)
    thread = threading.Thread(target=chassis, daemon=True)
    thread.start()
    try:
        qtbot.waitUntil(lambda: verdict(window, "flag_stop") == "pass", timeout=8000)
        assert not grey(window)
        writing["on"] = False  # the frames stop
        qtbot.waitUntil(lambda: grey(window), timeout=5000)
        assert "no status frame" in window.health.no_data
        assert window.health.results == {}  # and nothing turns red meanwhile
        writing["on"] = True  # and come back
        qtbot.waitUntil(lambda: verdict(window, "flag_stop") == "pass", timeout=5000)
        assert not grey(window)
        assert health_badges.COLOURS["pass"][1] in window.health.badges["flag_stop"].styleSheet()
        window.close_port()  # closed: grey at once, not the last seconds' verdicts
        qtbot.waitUntil(lambda: grey(window), timeout=2000)
        assert "not open" in window.health.no_data
    finally:
        writing["on"] = None
        thread.join()


def test_gyro_vs_reported_yaw_is_not_judged_on_a_stand(qtbot, window):
    health = window.health
    assert health.setup == "stand"  # as the guided check's first choice
    open_on(qtbot, window, "sim://diff?stand=1")  # the wheels turn, the body does not
    qtbot.waitUntil(lambda: verdict(window, "battery") == "pass", timeout=8000)
    panel = window.drive_panel
    panel.set_armed(True)
    panel.hold_check.setChecked(False)
    panel.axes["Z"].spin.setValue(0.5)
    try:
        qtbot.waitUntil(lambda: verdict(window, "motion.sign") == "pass", timeout=8000)
        yaw = health.results["floor.yaw_vs_gyro"]
        assert yaw.verdict == "n/a" and "stand" in yaw.why.en, yaw
        assert health_badges.COLOURS["n/a"][1] in health.badges["floor.yaw_vs_gyro"].styleSheet()
        health.set_setup("floor")  # said to be on the floor: now the gyro's stillness is a fault
        qtbot.waitUntil(lambda: verdict(window, "floor.yaw_vs_gyro") == "fail", timeout=5000)
        assert window.settings.value("health/setup") == "floor"
    finally:
        panel.stop()


# -- the Modes page -------------------------------------------------------------------------

def test_the_modes_sent_line_belongs_to_its_port(qtbot, window):
    open_on(qtbot, window, "sim://diff?s_series=1")
    window.tabs.setCurrentIndex(3)  # Modes
    modes = window.modes_panel
    modes.toggle_buzzer()
    assert modes.last_sent.text().startswith("Sent: 7B")
    window.close_port()
    assert modes.last_sent.text().startswith("Sent: 7B")  # still true of that port
    open_on(qtbot, window, "sim://mec")
    # nothing was sent to this one (once the panel has heard of it)
    qtbot.waitUntil(lambda: modes.last_sent.text() == "", timeout=2000)


# -- the send pane --------------------------------------------------------------------------

class Wire:
    def __init__(self, peer) -> None:
        self.peer, self.data = peer, bytearray()

    def pump(self) -> bytes:
        import select
        while select.select([self.peer.master], [], [], 0)[0]:
            try:
                chunk = os.read(self.peer.master, 4096)
            except OSError:
                break
            if not chunk:
                break
            self.data += chunk
        return bytes(self.data)


def test_send_every_waits_for_send(qtbot, window, peer):
    open_on(qtbot, window, peer.path)
    wire = Wire(peer)
    pane = window.send_pane
    pane.input.setText(MANUAL_BODY)
    pane.repeat_interval.setValue(50)
    qtbot.mouseClick(pane.repeat_check, Qt.MouseButton.LeftButton)
    assert pane.repeat_check.isChecked()
    qtbot.wait(400)  # eight intervals: armed, nothing goes out
    assert MANUAL_COMMAND not in wire.pump()
    assert not window.outgoing.busy and window.drive_panel.frame_state.text() == "stopped"
    assert "Send" in pane.status.text()
    qtbot.mouseClick(pane.send_button, Qt.MouseButton.LeftButton)  # the first one now
    assert window.outgoing.busy
    qtbot.waitUntil(lambda: wire.pump().count(MANUAL_COMMAND) >= 4, timeout=3000)
    qtbot.mouseClick(pane.repeat_check, Qt.MouseButton.LeftButton)  # unticked: it ends
    assert not window.outgoing.busy


def test_esc_in_a_text_box_says_esc(qtbot, window, peer):
    open_on(qtbot, window, peer.path)
    wire = Wire(peer)
    pane = window.send_pane
    pane.input.setText(MANUAL_BODY)
    pane.repeat_check.setChecked(True)
    pane.send()
    qtbot.waitUntil(lambda: wire.pump().count(MANUAL_COMMAND) >= 2, timeout=3000)
    pane.input.setFocus()
    qtbot.keyClick(pane.input, Qt.Key.Key_Escape)
    assert not pane.repeat_check.isChecked() and not window.outgoing.busy
    assert pane.status.text() == "Stopped: STOP, Space or Esc."
    pane.repeat_check.setChecked(True)
    pane.send()
    qtbot.waitUntil(lambda: wire.pump().count(MANUAL_COMMAND) >= 4, timeout=3000)
    qtbot.keyClick(pane.input, Qt.Key.Key_Space)  # a space typed in the box is one still
    assert pane.status.text() == "Stopped by the space key."


# -- the black box --------------------------------------------------------------------------

def test_the_black_box_csv_has_the_panes_times(qtbot, window, tmp_path):
    from assistant import capture
    open_on(qtbot, window, "sim://diff")
    qtbot.waitUntil(lambda: window.session.stats.frames >= 20, timeout=5000)
    window.drain()
    pane = {e.offset: e.t for e in window.session.log.entries_since(0) if e.kind == FRAME}
    box = window.capture._box
    # The link appends to the box under its lock; a save that waits for it (a busy line, a
    # long decompression, a loaded machine) must not shift the times it writes.
    held, go = threading.Event(), threading.Event()

    def busy_link():
        with box._lock:
            held.set()
            go.wait(2.0)
            time.sleep(0.3)
    holder = threading.Thread(target=busy_link)
    holder.start()
    held.wait(2.0)
    go.set()
    path = str(tmp_path / "box.wtcap")
    box.save(path)
    holder.join()
    capture.export(path, "csv", str(tmp_path / "box"))
    with open(tmp_path / "box.uplink.csv", newline="", encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(f) if int(r["offset"]) in pane]
    assert len(rows) >= 15
    worst = max(abs(float(r["time_s"]) - pane[int(r["offset"])]) for r in rows)
    assert worst < 0.02, f"the black box's CSV is {worst * 1000:.1f} ms off the pane"
