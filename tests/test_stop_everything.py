"""Stop stops everything (issue 12, point 1), in the real window over a pty: with the send
pane repeating the manual's forward frame, or sending a file, each of Space, Esc, the STOP
button, closing the port and closing the window ends it, leaves zero last on the wire, and the
drive panel says what is really being sent.  The window's own settings (point 10) too: the
command rate and the preamble, the character delay and "Send file…".  Expected bytes come
from tests/wire.py."""
from __future__ import annotations

import os
import select

import pytest
from PySide6.QtCore import QSettings, Qt
from wire import MANUAL_COMMAND, STOP_COMMAND, command

from assistant.link import LineSettings, LinkState
from assistant.ui.hotplug import PortWatcher
from assistant.session.outgoing import Source
from assistant.ui.main_window import MainWindow

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")

MANUAL_BODY = "7B 00 00 00 64 00 00 00 00"


def make_window(qtbot, settings):
    watcher = PortWatcher(scan=lambda: [], interval_ms=50)
    w = MainWindow(settings, watcher=watcher)
    qtbot.addWidget(w)
    watcher.start()
    w.show()
    qtbot.waitExposed(w)
    return w, watcher


@pytest.fixture
def settings(tmp_path):
    return QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)


@pytest.fixture
def window(qtbot, settings):
    w, watcher = make_window(qtbot, settings)
    yield w
    w.close()
    watcher.stop()


class Wire:
    """What the window wrote to the pty, read without blocking the event loop."""

    def __init__(self, peer) -> None:
        self.peer = peer
        self.data = bytearray()

    def pump(self) -> bytes:
        while self.peer.master is not None:
            r, _, _ = select.select([self.peer.master], [], [], 0)
            if not r:
                break
            try:
                chunk = os.read(self.peer.master, 4096)
            except OSError:
                break
            if not chunk:
                break
            self.data += chunk
        return bytes(self.data)

    def count(self, frame: bytes) -> int:
        return self.pump().count(frame)


def open_port(qtbot, window, peer) -> Wire:
    window.open_port(LineSettings(peer.path), False)
    qtbot.waitUntil(lambda: window.controller.status is not None
                    and window.controller.status.state == LinkState.OPEN, timeout=5000)
    return Wire(peer)


def start_repeat(qtbot, window, wire: Wire) -> None:
    """The issue's steps: the manual's forward frame in the box, "Send every 100 ms" ticked
    with the mouse and Send clicked (the check box has the focus, as it had for the person)."""
    pane = window.send_pane
    pane.input.setText(MANUAL_BODY)
    pane.repeat_interval.setValue(100)
    qtbot.mouseClick(pane.repeat_check, Qt.MouseButton.LeftButton)
    assert pane.repeat_check.isChecked()
    qtbot.mouseClick(pane.send_button, Qt.MouseButton.LeftButton)
    pane.repeat_check.setFocus()
    qtbot.waitUntil(lambda: wire.count(MANUAL_COMMAND) >= 3, timeout=5000)


def settled_at_zero(qtbot, wire: Wire, since: int) -> bytes:
    """Three zero frames (the link's zero burst, 150 ms: the 100 ms repeat would have ticked
    in between) after byte ``since``, and nothing else after the first of them."""
    qtbot.waitUntil(lambda: wire.pump()[since:].count(STOP_COMMAND) >= 3, timeout=5000)
    after = wire.pump()[since:]
    tail = after[after.index(STOP_COMMAND):]
    assert tail == STOP_COMMAND * (len(tail) // len(STOP_COMMAND)), tail.hex(" ")
    return after


def assert_everything_stopped(window) -> None:
    pane = window.send_pane
    assert not pane.repeat_check.isChecked()
    assert not pane._repeat.isActive()
    assert pane.transmission() is None
    assert not window.outgoing.busy


def test_the_drive_panel_says_what_the_send_pane_is_sending(qtbot, window, peer):
    from PySide6.QtWidgets import QApplication
    wire = open_port(qtbot, window, peer)
    QApplication.processEvents()
    dock, stop = window.drive_dock.width(), window.drive_panel.stop_button.geometry()
    start_repeat(qtbot, window, wire)
    QApplication.processEvents()
    # the long state line wraps in its own room: the dock and STOP stay where they were
    assert (window.drive_dock.width(), window.drive_panel.stop_button.geometry()) == (dock, stop)
    state = window.drive_panel.frame_state.text()
    assert state == "sending 7B 00 00 00 64 00 00 00 00 1F 7D every 100 ms from the send pane"
    window.send_pane.repeat_check.click()
    qtbot.waitUntil(lambda: window.drive_panel.frame_state.text().startswith(
        "the chassis keeps the last frame the send pane sent: vx 0.100 m/s"), timeout=1000)


@pytest.mark.parametrize("key", [Qt.Key.Key_Space, Qt.Key.Key_Escape])
def test_space_or_esc_during_a_repeating_send_ends_it_and_leaves_zero_last(
        qtbot, window, peer, key):
    wire = open_port(qtbot, window, peer)
    start_repeat(qtbot, window, wire)
    since = len(wire.pump())
    qtbot.keyClick(window.send_pane.repeat_check, key)
    settled_at_zero(qtbot, wire, since)
    assert_everything_stopped(window)
    assert window.drive_panel.frame_state.text() == "stopped"


def test_space_typed_in_the_hex_box_during_a_repeat_ends_it_too(qtbot, window, peer):
    wire = open_port(qtbot, window, peer)
    start_repeat(qtbot, window, wire)
    since = len(wire.pump())
    window.send_pane.input.setFocus()
    window.send_pane.input.end(False)
    qtbot.keyClick(window.send_pane.input, Qt.Key.Key_Space)
    settled_at_zero(qtbot, wire, since)
    assert_everything_stopped(window)
    assert window.send_pane.input.text() == MANUAL_BODY + " "  # and the space is typed


def test_the_stop_button_during_a_repeating_send_ends_it_and_leaves_zero_last(
        qtbot, window, peer):
    wire = open_port(qtbot, window, peer)
    start_repeat(qtbot, window, wire)
    since = len(wire.pump())
    qtbot.mouseClick(window.drive_panel.stop_button, Qt.MouseButton.LeftButton)
    settled_at_zero(qtbot, wire, since)
    assert_everything_stopped(window)


def test_stop_while_the_drive_panel_and_the_send_pane_both_send(qtbot, window, peer):
    wire = open_port(qtbot, window, peer)
    panel = window.drive_panel
    start_repeat(qtbot, window, wire)
    panel.arm_check.click()
    panel.hold_check.setChecked(False)
    panel.axes["X"].spin.setValue(0.2)
    qtbot.waitUntil(lambda: wire.count(command(vx=200)) >= 2, timeout=5000)
    assert panel.frame_state.text() == ("streaming at 20 Hz; sending 7B 00 00 00 64 00 00 00 00 "
                                        "1F 7D every 100 ms from the send pane")
    since = len(wire.pump())
    qtbot.keyClick(panel.stop_button, Qt.Key.Key_Escape)
    settled_at_zero(qtbot, wire, since)
    assert_everything_stopped(window)
    assert not panel.armed


def test_closing_the_port_during_a_repeating_send_leaves_zero_last(qtbot, window, peer):
    wire = open_port(qtbot, window, peer)
    start_repeat(qtbot, window, wire)
    window.close_port()
    assert_everything_stopped(window)
    data = wire.pump()
    assert data.endswith(STOP_COMMAND), data[-33:].hex(" ")
    assert "Stopped: the port closed." in window.send_pane.status.text()


def test_closing_the_window_during_a_repeating_send_leaves_zero_last(qtbot, settings, peer):
    window, watcher = make_window(qtbot, settings)
    try:
        wire = open_port(qtbot, window, peer)
        start_repeat(qtbot, window, wire)
        window.close()
        assert_everything_stopped(window)
        data = wire.pump()
        assert data.endswith(STOP_COMMAND), data[-33:].hex(" ")
    finally:
        watcher.stop()


# -- "Send file…" ----------------------------------------------------------------------------

def test_a_file_goes_out_raw_with_progress(qtbot, window, peer, tmp_path):
    wire = open_port(qtbot, window, peer)
    data = bytes(range(256)) * 8
    path = tmp_path / "firmware bytes.bin"
    path.write_bytes(data)
    pane = window.send_pane
    assert pane.send_file(str(path))
    assert pane.progress.isEnabled() and pane.cancel_button.isEnabled()
    qtbot.waitUntil(lambda: pane.transmission() is None, timeout=5000)
    qtbot.waitUntil(lambda: len(wire.pump()) >= len(data), timeout=5000)
    assert wire.pump() == data
    assert pane.progress.value() == pane.progress.maximum()
    assert pane.status.text() == "Sent the file firmware bytes.bin: 2048 bytes."
    assert not window.outgoing.busy


def test_stop_cancels_a_file_being_sent_and_zero_is_last(qtbot, window, peer, tmp_path):
    wire = open_port(qtbot, window, peer)
    path = tmp_path / "big.bin"
    path.write_bytes(b"\x55" * 200_000)  # 17 s at 115200 baud
    pane = window.send_pane
    assert pane.send_file(str(path))
    qtbot.waitUntil(lambda: len(wire.pump()) >= 2000, timeout=5000)
    state = window.drive_panel.frame_state.text()
    assert state.startswith("sending the file big.bin from the send pane: ")
    assert window.outgoing.get(Source.FILE) is not None
    qtbot.mouseClick(window.drive_panel.stop_button, Qt.MouseButton.LeftButton)
    assert pane.transmission() is None
    after = settled_at_zero(qtbot, wire, 0)
    assert set(after[:after.index(STOP_COMMAND)]) == {0x55}
    assert len(after) < 100_000  # it really stopped
    assert pane.status.text().startswith("Stopped: STOP, Space or Esc.")
    assert_everything_stopped(window)


def test_a_file_that_cannot_be_read_is_said_so_and_nothing_is_sent(qtbot, window, peer, tmp_path):
    wire = open_port(qtbot, window, peer)
    pane = window.send_pane
    missing = tmp_path / "nowhere.bin"
    assert not pane.send_file(str(missing))
    assert pane.status.text() == "Cannot read nowhere.bin: No such file or directory"
    assert not pane.send_file(str(tmp_path))  # a directory
    assert pane.status.text().startswith(f"Cannot read {tmp_path.name}: ")
    empty = tmp_path / "empty.bin"
    empty.write_bytes(b"")
    assert not pane.send_file(str(empty))
    assert pane.status.text() == "empty.bin is empty: nothing was sent."
    assert pane.transmission() is None and wire.pump() == b""


def test_a_character_delay_spreads_the_bytes_out_and_stop_ends_it(qtbot, window, peer):
    wire = open_port(qtbot, window, peer)
    pane = window.send_pane
    pane.character_delay.setValue(200)
    pane.input.setText(MANUAL_BODY)
    assert pane.send()
    qtbot.waitUntil(lambda: len(wire.pump()) >= 2, timeout=2000)
    assert pane.transmission() is not None  # 11 bytes at 200 ms each: still going
    assert window.drive_panel.frame_state.text().startswith(
        "sending 7B 00 00 00 64 00 00 00 00 1F 7D from the send pane, byte by byte")
    qtbot.mouseClick(window.drive_panel.stop_button, Qt.MouseButton.LeftButton)
    after = settled_at_zero(qtbot, wire, 0)
    head = after[:after.index(STOP_COMMAND)]
    assert MANUAL_COMMAND.startswith(head) and head != MANUAL_COMMAND
    assert_everything_stopped(window)


def test_the_character_delay_is_remembered(qtbot, settings):
    window, watcher = make_window(qtbot, settings)
    window.send_pane.character_delay.setValue(7)
    window.close()
    watcher.stop()
    again, watcher = make_window(qtbot, settings)
    try:
        assert again.send_pane.character_delay_ms() == 7
    finally:
        again.close()
        watcher.stop()


# -- the command stream's own settings -------------------------------------------------------

def test_the_preamble_goes_before_every_drive_and_stop_frame(qtbot, window, peer):
    panel = window.drive_panel
    panel.preamble_check.setChecked(True)
    wire = open_port(qtbot, window, peer)
    assert window.controller.link.preamble
    panel.arm_check.click()
    qtbot.keyPress(window, Qt.Key.Key_W)
    qtbot.waitUntil(lambda: wire.count(bytes(9) + command(vx=300)) >= 2, timeout=5000)
    data = wire.pump()
    assert data.startswith(bytes(9) + command(vx=300))
    qtbot.mouseClick(panel.stop_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: wire.pump().endswith(bytes(9) + STOP_COMMAND), timeout=5000)


def test_the_command_rate_and_preamble_are_remembered_and_given_to_the_link(qtbot, settings,
                                                                            peer):
    window, watcher = make_window(qtbot, settings)
    window.drive_panel.command_rate.setValue(50)
    window.drive_panel.preamble_check.setChecked(True)
    window.close()
    watcher.stop()
    again, watcher = make_window(qtbot, settings)
    try:
        assert again.drive_panel.command_rate.value() == 50
        assert again.drive_panel.preamble_check.isChecked()
        open_port(qtbot, again, peer)
        link = again.controller.link
        assert (link.command_rate, link.preamble) == (50.0, True)
        again.drive_panel.command_rate.setValue(10)  # applies to the open link at once
        assert link.command_rate == 10.0
        again.drive_panel.arm_check.click()
        qtbot.keyPress(again, Qt.Key.Key_W)
        assert again.drive_panel.frame_state.text() == "streaming at 10 Hz"
        qtbot.keyRelease(again, Qt.Key.Key_W)
    finally:
        again.close()
        watcher.stop()
