"""The window as a person uses it, offscreen, against a pty whose other end the test drives
and against the simulated chassis."""
from __future__ import annotations

import os

import pytest
from PySide6.QtCore import QSettings, Qt
from wire import MANUAL_UPLINK, STOP_COMMAND, uplink

from assistant.link import LineSettings, LinkState
from assistant.ui.hotplug import PortWatcher
from assistant.session import BAD, FRAME, SENT
from assistant.ui.main_window import MainWindow

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")


@pytest.fixture
def window(qtbot, tmp_path):
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    watcher = PortWatcher(scan=lambda: [], interval_ms=50)
    w = MainWindow(settings, watcher=watcher)
    qtbot.addWidget(w)
    watcher.start()
    w.show()
    yield w
    w.close()
    watcher.stop()


def open_on(qtbot, window, url):
    window.open_port(LineSettings(url), False)
    qtbot.waitUntil(lambda: window.controller.status is not None
                    and window.controller.status.state == LinkState.OPEN, timeout=5000)


def rows(window, kind=None):
    return [r for r in window.receive_pane.view.rows if kind is None or r.entry.kind == kind]


def test_the_title_names_wheeltec_and_the_simulator_is_offered(window):
    assert "WHEELTEC" in window.windowTitle()
    combo = window.port_bar.port_combo
    texts = [combo.itemText(i) for i in range(combo.count())]
    assert any("Simulated chassis (diff)" in t for t in texts)


def test_picking_the_simulator_from_the_list_shows_live_frames(qtbot, window):
    combo = window.port_bar.port_combo
    index = next(i for i in range(combo.count()) if "Simulated chassis (diff)" in combo.itemText(i))
    combo.setCurrentIndex(index)
    qtbot.mouseClick(window.port_bar.open_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: len(rows(window, FRAME)) >= 10, timeout=5000)
    assert window.controller.status.url.startswith("sim://diff")
    assert window.session.stats.frames >= 10
    window.update_status()
    assert "frames/s" in window._status_labels["rate"].text()


def test_the_manual_frame_from_a_pty_is_shown_field_by_field(qtbot, window, peer):
    open_on(qtbot, window, peer.path)
    peer.write(MANUAL_UPLINK)
    qtbot.waitUntil(lambda: len(rows(window, FRAME)) == 1, timeout=5000)
    pane = window.receive_pane
    pane.view.set_current(0)
    t = pane.table
    values = {t.item(r, 0).text(): t.item(r, 3).text() for r in range(t.rowCount())}
    assert values["X velocity"] == "0.155 m/s" and values["Z velocity"] == "-0.033 rad/s"
    assert values["battery"] == "23.431 V" and values["gyro X"] == "-0.0008 rad/s"


def test_a_corrupted_frame_is_marked_and_counted(qtbot, window, peer):
    open_on(qtbot, window, peer.path)
    peer.write(MANUAL_UPLINK + uplink(vx=77, bcc_delta=0x10) + MANUAL_UPLINK)
    qtbot.waitUntil(lambda: len(rows(window, FRAME)) == 2, timeout=5000)
    assert len(rows(window, BAD)) == 1
    window.update_status()
    assert window.session.stats.bad_checksum == 1
    assert window._status_labels["bad"].text().endswith("1")


def test_an_invalid_hex_entry_sends_nothing(qtbot, window, peer):
    open_on(qtbot, window, peer.path)
    pane = window.send_pane
    for text in ("7B 00 00 00 64 00 00 00 0", "7B 00 00 00 64 00 00 00 0G",
                 "7B 00 00 00 64 00 00 00 00 20 7D"):  # odd digits, not hex, wrong BCC
        pane.input.setText(text)
        assert not pane.send_button.isEnabled()
        qtbot.keyClick(pane.input, Qt.Key.Key_Return)
        assert pane.error_label.text()
    assert peer.read_for(0.3) == b""


def test_nine_typed_bytes_put_exactly_the_frame_with_its_bcc_on_the_wire(qtbot, window, peer):
    open_on(qtbot, window, peer.path)
    pane = window.send_pane
    pane.input.setText("7B 00 00 00 64 00 00 00 00")
    qtbot.waitUntil(pane.send_button.isEnabled, timeout=2000)
    qtbot.mouseClick(pane.send_button, Qt.MouseButton.LeftButton)
    got = peer.read_until(lambda b: len(b) >= 11)
    assert got == bytes.fromhex("7B 00 00 00 64 00 00 00 00 1F 7D")
    qtbot.waitUntil(lambda: len(rows(window, SENT)) == 1, timeout=3000)
    assert rows(window, SENT)[0].entry.data == got  # shown in the log, marked as sent


def test_pause_loses_nothing(qtbot, window, peer):
    open_on(qtbot, window, peer.path)
    pane = window.receive_pane
    pane.pause_button.click()
    frames = [uplink(vx=v) for v in range(1, 31)]
    for f in frames:
        peer.write(f)
    qtbot.waitUntil(lambda: window.session.stats.frames == 30, timeout=5000)
    assert rows(window, FRAME) == []
    pane.pause_button.click()
    qtbot.waitUntil(lambda: len(rows(window, FRAME)) == 30, timeout=3000)
    assert [r.entry.data for r in rows(window, FRAME)] == frames


def test_closing_the_window_leaves_zero_on_the_wire_and_saves_settings(qtbot, window, peer):
    open_on(qtbot, window, peer.path)
    window.controller.set_command(vx=0.2)
    peer.read_until(lambda b: len(b) >= 22)
    window.close()
    peer.read_for(0.1)
    assert peer.received.endswith(STOP_COMMAND)
    assert window.settings.value("port/lastUrl") == peer.path
    assert not window.controller.active


def test_lines_too_fast_to_read_are_read_at_the_panes_pace_and_still_all_shown(qtbot, window):
    from assistant.session.pacing import FAST_PANE_TICKS, LIVE_TICK_S, TICK_S
    open_on(qtbot, window, "sim://diff?rate=100")
    qtbot.waitUntil(lambda: window.controller.poll_interval == FAST_PANE_TICKS * TICK_S,
                    timeout=5000)
    assert window.controller.link.poll_interval == pytest.approx(FAST_PANE_TICKS * TICK_S)
    # the decoded table under the pane, and the readout, keep the pane's pace
    assert window.receive_pane._live_turn.period == pytest.approx(FAST_PANE_TICKS * TICK_S)
    assert window.readout._turn.period == pytest.approx(FAST_PANE_TICKS * TICK_S)
    # the health badges judge at every other of those drains, when the pane shows
    from assistant.session.pacing import FAST_PULL_TICKS
    assert window.health._turn.period == pytest.approx(FAST_PULL_TICKS * TICK_S)
    before = window.session.log.next_seq
    # 2.5 s of 100 frames/s: the link hands over and the pane shows at most a pace (0.6 s)
    # late each, so at least 100 of the 250 lines are in sight by then
    qtbot.wait(2500)
    window.drain()
    shown = [r.entry.seq for r in rows(window)]
    assert shown[-1] >= before + 100 and shown == list(range(shown[0], shown[-1] + 1))
    window.tabs.setCurrentWidget(window.plots)  # live plots: fresh data again
    assert window.controller.link.poll_interval == pytest.approx(LIVE_TICK_S)
    window.tabs.setCurrentWidget(window.splitter)
    open_on(qtbot, window, "sim://diff?rate=20")
    # a second of the slower lines (longer on a loaded machine) sets the pace back
    qtbot.waitUntil(lambda: window.controller.poll_interval == TICK_S, timeout=15000)
    from assistant.session.pacing import LIVE_TABLE_S
    qtbot.waitUntil(lambda: window.receive_pane._live_turn.period == pytest.approx(LIVE_TABLE_S),
                    timeout=5000)
    from assistant.ui.readout import REFRESH_MS
    assert window.readout._turn.period == pytest.approx(REFRESH_MS / 1000)
    from assistant.ui import health_badges
    assert window.health._turn.period == pytest.approx(health_badges.REFRESH_MS / 1000)


def _fake_inbox(window, reads: int = 0):
    """The link's inbox with ``reads`` reads of one frame waiting (no link behind it)."""
    import time
    from types import SimpleNamespace

    from assistant.traffic import Received
    from assistant.ui.link_worker import _Inbox
    from assistant.protocol.parser import StreamParser

    parser = StreamParser()
    signals = []
    inbox = _Inbox(SimpleNamespace(traffic=SimpleNamespace(emit=lambda: signals.append(1))))

    def read(vx: int) -> None:
        data = uplink(vx=vx)
        inbox.on_traffic(Received(time.time(), time.monotonic(), parser.offset, data,
                                  parser.feed(data)))

    for i in range(reads):
        read(i)
    window.controller._inbox = inbox
    return read, signals


def test_traffic_after_a_quiet_tick_is_drained_at_once_and_a_burst_waits_for_the_tick(
        qtbot, window):
    import time
    calls = []
    connection = window.connection
    real = connection.drain
    connection.drain = lambda: (calls.append(time.monotonic()), real())
    read, signals = _fake_inbox(window)
    view = connection._drain_view
    assert not view.active  # nothing came: the drain has no turns, the port wakes nothing
    read(1)  # the link's signal after a quiet spell...
    assert signals == [1]
    connection.schedule_drain()
    assert len(calls) == 1 and window.controller.backlog == 0  # ...is drained at once
    assert view.active  # and the drain has its turns while traffic comes
    read(2)
    assert signals == [1]  # the link hands over without waking the window meanwhile
    connection.schedule_drain()  # (as if it had)
    assert len(calls) == 1  # throttled to the drain's next turn
    # its next turn on its grid: at least half a period after the poked one, at most 1.5
    assert 0.5 * view.period - 0.001 <= view.due() - calls[0] <= 1.5 * view.period + 0.001
    qtbot.waitUntil(lambda: window.controller.backlog == 0, timeout=3000)
    assert len(calls) == 2 and calls[1] - calls[0] >= 0.5 * view.period - 0.005
    # a turn that finds nothing gives up the turns and asks the link to signal again
    qtbot.waitUntil(lambda: not view.active, timeout=3000)
    read(3)
    assert signals == [1, 1]


def test_at_a_hundred_frames_a_second_the_views_share_the_windows_few_wake_ups(qtbot, window):
    """The drain, the decoded table, the readout, the health badges and the status bar each
    had a timer of their own and woke the window on their own (about 19 times a second at
    100 frames/s).  On the display clock their turns fall on the pane's pace (600 ms when
    lines come this fast; the readout's 300 ms), and the link does not wake the window while the drain has its
    turns."""
    from PySide6.QtCore import QEvent, QObject
    from PySide6.QtWidgets import QApplication

    class TimerEvents(QObject):
        count = 0

        def eventFilter(self, obj, event):  # noqa: N802 - Qt's name
            if event.type() == QEvent.Type.Timer:
                TimerEvents.count += 1
            return False

    signals = []
    window.controller.traffic_ready.connect(lambda: signals.append(1))
    open_on(qtbot, window, "sim://diff?rate=100")
    from assistant.session.pacing import FAST_PANE_TICKS, TICK_S
    fast = FAST_PANE_TICKS * TICK_S
    qtbot.waitUntil(lambda: window.controller.poll_interval == pytest.approx(fast),
                    timeout=5000)  # the pane's fast pace
    qtbot.wait(600)
    counter = TimerEvents()
    QApplication.instance().installEventFilter(counter)
    try:
        signals.clear()
        frames0, t0 = window.session.stats.frames, window.clock.wakeups
        qtbot.wait(3000)
    finally:
        QApplication.instance().removeEventFilter(counter)
    frames = window.session.stats.frames - frames0
    assert frames >= 200  # the stream was drained all along
    # 3 s at 300 ms: 10 turns of the readout, with everything else on them (and a few pokes
    # where the link's hand-over and the drain's turn cross; qtbot.wait's own timer counts)
    assert window.clock.wakeups - t0 <= 16
    assert TimerEvents.count <= 20
    assert len(signals) <= 4


def test_a_flood_from_a_pty_is_counted_whole_with_a_bounded_backlog(qtbot, window, peer,
                                                                   monkeypatch):
    import threading

    import assistant.ui.link_worker as worker
    monkeypatch.setattr(worker, "INBOX_HIGH", 16)  # unchecked, this flood piles up ~350 reads
    open_on(qtbot, window, peer.path)
    frames = 100_000  # 2.4 MB, read 4 KB at a time
    block = uplink(vx=7) * 1000
    writer = threading.Thread(target=lambda: [peer.write(block) for _ in range(frames // 1000)])
    most = [0]
    real = window.controller.drain

    def drain(limit=None, **kw):
        most[0] = max(most[0], window.controller.backlog)
        return real(limit, **kw)

    window.controller.drain = drain
    writer.start()
    # a deadline, not a speed: at load 12 the 2.4 MB took over a minute
    qtbot.waitUntil(lambda: window.session.stats.frames >= frames, timeout=240000)
    writer.join()
    assert window.session.stats.frames == frames and window.session.stats.bad_checksum == 0
    assert most[0] <= 16 + 1  # the link waited for the window instead of piling up


def test_a_closed_port_shows_no_stale_rate_and_no_warning_age(qtbot, window, peer, monkeypatch):
    import dataclasses
    open_on(qtbot, window, peer.path)
    peer.write(MANUAL_UPLINK * 3)
    qtbot.waitUntil(lambda: len(rows(window, FRAME)) == 3, timeout=5000)
    stats = window.session.stats
    real = stats.snapshot
    # as if the chassis had kept 20 Hz and its last frame came 5 s ago
    monkeypatch.setattr(stats, "snapshot", lambda: dataclasses.replace(
        real(), frames_per_s=20.0, fitted_rate_hz=20.0, last_frame_age_s=5.0))
    quality, status = window.link_quality.values, window._status_labels
    window.update_status()
    assert "20.00 Hz" in quality["rate"].text() and "clock" in quality["rate"].toolTip()
    assert "b35900" in quality["age"].styleSheet() and "b35900" in status["age"].styleSheet()
    window.close_port()
    qtbot.waitUntil(lambda: window.controller.status.state == LinkState.CLOSED, timeout=5000)
    window.update_status()
    assert quality["rate"].text() == "–" and "20" not in status["rate"].text()
    assert "5.0 s" in quality["age"].text()  # still said, as a fact, not as a warning
    assert quality["age"].styleSheet() == "" and status["age"].styleSheet() == ""


def test_a_lost_port_and_its_reconnect_do_not_move_the_tabs_or_cut_the_state(qtbot, window):
    from assistant.link import LinkStatus
    from assistant.messages import Message
    bar = window.port_bar
    window.resize(1280, 700)  # a 1280-px screen: the state has its whole text there
    qtbot.wait(50)
    top = window.tabs.mapTo(window, window.tabs.rect().topLeft()).y()
    bar.show_status(LinkStatus(LinkState.OPEN, "/dev/ttyUSB0", reason="115200 8N1"))
    bar.show_status(LinkStatus(LinkState.LOST, "/dev/ttyUSB0", reason=(
        "the port went away (device reports readiness to read but returned no data (device "
        "disconnected or multiple access on port?))")))
    bar.show_status(LinkStatus(LinkState.RECONNECTING, "/dev/ttyUSB0",
                               reason="waiting for the same device to come back"))
    qtbot.wait(50)
    assert bar.problem_label.isVisible()
    assert window.tabs.mapTo(window, window.tabs.rect().topLeft()).y() == top
    back = Message("link", "reconnected after {seconds:.1f} s", seconds=12.3)
    bar.show_status(LinkStatus(LinkState.OPEN, "/dev/ttyUSB0", reason=back))
    qtbot.wait(50)
    assert bar.problem_label.isHidden()
    assert window.tabs.mapTo(window, window.tabs.rect().topLeft()).y() == top
    label = bar.state_label
    assert label.text() == "Open — reconnected after 12.3 s"
    assert label.fontMetrics().horizontalAdvance(label.text()) <= label.contentsRect().width()
