"""Several chassis in one window (issue 23, points 1 and 4): a connection tab per port, each
with its own views over its own connection; which port the keyboard drives is the tab chosen
(marked, and said in the status bar) and changes only by a click on a tab; STOP, Space and Esc
stop every port with zero last on each wire; closing the window zeroes every port; a port
lost is said on its own tab while the others count on; a port marked as the same board's
second port hands its 0x7C frames to that chassis.  Pty peers play the chassis (expected
bytes from tests/wire.py), the simulator plays four."""
from __future__ import annotations

import os

import pytest
from PySide6.QtCore import QSettings, Qt
from wire import MANUAL_COMMAND, STOP_COMMAND, command, recharge, uplink

from assistant.link import LineSettings, LinkState
from assistant.session.connection import Connection
from assistant.ui.hotplug import PortWatcher
from assistant.ui.main_window import MainWindow

posix_only = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")


@pytest.fixture
def settings(tmp_path):
    return QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)


def make_window(qtbot, settings, tmp_path):
    w = MainWindow(settings, watcher=PortWatcher(scan=lambda: [], interval_ms=1000))
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    return w


@pytest.fixture
def window(qtbot, settings, tmp_path):
    w = make_window(qtbot, settings, tmp_path)
    yield w
    w.close()



def open_on(qtbot, page, url: str, reconnect: bool = False) -> None:
    page.open_port(LineSettings(url), reconnect)
    qtbot.waitUntil(lambda: page.controller.status is not None
                    and page.controller.status.state == LinkState.OPEN, timeout=10000)


def frames(page) -> int:
    return page.session.stats.snapshot().frames


def pages_on_ptys(qtbot, window, peers, n: int, reconnect: bool = False):
    """``n`` pages (the first and n-1 opened with File → Open another port…), each open on a
    pty of its own, with its Wire."""
    from test_stop_everything import Wire
    pages, wires = [window.pages[0]], []
    for _ in range(n - 1):
        pages.append(window.add_port())
    for page in pages:
        peer = peers()
        open_on(qtbot, page, peer.path, reconnect)
        wires.append(Wire(peer))
    return pages, wires


def last_command(wire) -> bytes:
    data = wire.pump()
    i = data.rfind(b"\x7b", 0, len(data) - 10)
    while i >= 0 and data[i:i + 11][-1:] != b"\x7d":
        i = data.rfind(b"\x7b", 0, i)
    return data[i:i + 11]


# -- one port: the window as it was ---------------------------------------------------------

def test_one_port_shows_no_connection_tabs_and_no_driving_label(window):
    assert len(window.pages) == 1 and window.connection is window.connections[0]
    assert not window.tab_row.isVisible()
    assert not window.driving_label.isVisible()
    assert window.add_port_action.text() == "Open &another port…"
    assert not window.pair_menu.menuAction().isVisible()  # nothing to pair with
    window.add_port()
    assert window.pair_menu.menuAction().isVisible()
    window.close_page(1)
    assert not window.pair_menu.menuAction().isVisible()


def test_a_port_typed_into_another_ports_picker_replaces_the_one_offered(qtbot, window):
    from PySide6.QtCore import Qt
    window.pages[0].port_bar.select_url("sim://diff")
    window.show()
    page = window.add_port("sim://diff")  # offered: the port the person last used
    combo = page.port_bar.port_combo
    qtbot.waitUntil(combo.hasFocus, timeout=5000)
    qtbot.keyClicks(combo, "sim://mec")
    assert combo.currentText() == "sim://mec"  # not "sim://mec" run into the offered text
    qtbot.keyClick(combo, Qt.Key.Key_Escape)


# -- several ports --------------------------------------------------------------------------

@posix_only
@pytest.mark.parametrize("n", [2, 4])
def test_every_frame_is_counted_on_every_port(qtbot, window, peers, n):
    pages, wires = pages_on_ptys(qtbot, window, peers, n)
    assert window.tab_row.isVisible() and window.connection_tabs.count() == n
    # each chassis its own number of frames, sent in bursts the drain slices
    for i, wire in enumerate(wires):
        frame = uplink(vx=10 * (i + 1))
        for _ in range(4):
            wire.peer.write(frame * (50 + 10 * i))
    want = [4 * (50 + 10 * i) for i in range(n)]
    qtbot.waitUntil(lambda: [frames(p) for p in pages] == want, timeout=15000)
    for i, page in enumerate(pages):
        assert page.session.newest().data == uplink(vx=10 * (i + 1))
        assert page.session.stats.snapshot().bad_checksum == 0


def test_four_simulated_chassis_each_count_their_own_frames(qtbot, window):
    pages = [window.pages[0]] + [window.add_port() for _ in range(3)]
    models = ("diff", "mec", "akm", "omni")
    for page, model in zip(pages, models):
        open_on(qtbot, page, f"sim://{model}?rate=50")
    qtbot.waitUntil(lambda: all(frames(p) >= 25 for p in pages), timeout=15000)
    titles = [window.connection_tabs.tabText(i) for i in range(4)]
    for title, model, page in zip(titles, models, pages):
        assert f"sim://{model}?rate=50" in title and page.drive_panel.model.chassis in title
    assert titles[3].startswith("▶ ") and not any(t.startswith("▶") for t in titles[:3])
    assert window.driving_label.text() == "Driving: sim://omni?rate=50"
    before = [frames(p) for p in pages]
    qtbot.waitUntil(lambda: all(frames(p) > b + 10 for p, b in zip(pages, before)),
                    timeout=15000)


def test_the_driven_port_changes_only_by_a_click_on_its_tab(qtbot, window):
    second = window.add_port()
    assert window.page is second  # the person asked for it: it is shown and driven
    open_on(qtbot, window.pages[0], "sim://diff?rate=20")
    open_on(qtbot, second, "sim://mec?rate=20")
    qtbot.waitUntil(lambda: frames(window.pages[0]) > 5 and frames(second) > 5, timeout=10000)
    assert window.page is second  # traffic, opening another port: no change
    assert window.dock_stack.currentWidget() is second.dock_body
    tabs = window.connection_tabs
    qtbot.mouseClick(tabs, Qt.MouseButton.LeftButton, pos=tabs.tabRect(0).center())
    assert window.page is window.pages[0]
    assert window.dock_stack.currentWidget() is window.pages[0].dock_body
    assert window.driving_label.text() == "Driving: sim://diff?rate=20"
    assert tabs.tabText(0).startswith("▶ ") and not tabs.tabText(1).startswith("▶")


@posix_only
@pytest.mark.parametrize("key", [Qt.Key.Key_Space, Qt.Key.Key_Escape])
def test_space_with_two_ports_driving_leaves_zero_last_on_both_wires(qtbot, window, peers,
                                                                     key):
    from test_stop_everything import settled_at_zero, start_repeat
    (first, second), (wire1, wire2) = pages_on_ptys(qtbot, window, peers, 2)
    window.select_page(0)
    start_repeat(qtbot, window, wire1)  # the first port: the send pane repeats forward
    window.select_page(1)
    panel = second.drive_panel  # the second: driven from the keyboard
    panel.arm_check.click()
    panel.hold_check.setChecked(False)
    panel.axes["X"].spin.setValue(0.2)
    qtbot.waitUntil(lambda: wire2.count(command(vx=200)) >= 2, timeout=5000)
    assert wire1.count(MANUAL_COMMAND) >= 3  # the first still repeats out of sight
    since1, since2 = len(wire1.pump()), len(wire2.pump())
    qtbot.keyClick(window, key)
    settled_at_zero(qtbot, wire1, since1)
    settled_at_zero(qtbot, wire2, since2)
    assert not first.outgoing.busy and not second.outgoing.busy and not panel.armed
    assert not first.send_pane.repeat_check.isChecked()


def test_a_stop_zeroes_every_link_before_any_ports_panes_are_told(qtbot, window):
    """The zero goes to every wire first: the panes' work (ending repeats, disarming, the
    state lines) is a few ms a port, and the last port's zero must not wait for it."""
    pages = [window.pages[0], window.add_port(), window.add_port()]
    for page, model in zip(pages, ("diff", "mec", "akm")):
        open_on(qtbot, page, f"sim://{model}?rate=20")
        page.controller.set_command(vx=0.2)
    assert not any(p.controller.link.command.is_zero for p in pages)
    seen = []
    for page in pages:
        told = page.drive_panel.stop_everything

        def record(cause, told=told):
            seen.append([p.controller.link.command.is_zero for p in pages])
            told(cause)
        page.drive_panel.stop_everything = record
    window.stop_all()
    assert seen == [[True, True, True]] * 3


@posix_only
def test_the_stop_button_stops_every_port(qtbot, window, peers):
    from test_stop_everything import settled_at_zero, start_repeat
    (first, second), (wire1, wire2) = pages_on_ptys(qtbot, window, peers, 2)
    window.select_page(0)
    start_repeat(qtbot, window, wire1)
    window.select_page(1)
    since1, since2 = len(wire1.pump()), len(wire2.pump())
    qtbot.mouseClick(second.drive_panel.stop_button, Qt.MouseButton.LeftButton)
    settled_at_zero(qtbot, wire1, since1)
    settled_at_zero(qtbot, wire2, since2)


@posix_only
def test_closing_the_window_zeroes_every_port(qtbot, settings, tmp_path, peers):
    from test_stop_everything import start_repeat
    window = make_window(qtbot, settings, tmp_path)
    (first, second, third), wires = pages_on_ptys(qtbot, window, peers, 3)
    window.select_page(0)
    start_repeat(qtbot, window, wires[0])
    window.select_page(2)
    panel = third.drive_panel
    panel.arm_check.click()
    panel.hold_check.setChecked(False)
    panel.axes["X"].spin.setValue(0.2)
    qtbot.waitUntil(lambda: wires[2].count(command(vx=200)) >= 2, timeout=5000)
    window.close()
    for wire in wires:
        data = wire.pump()
        assert data.endswith(STOP_COMMAND), data[-33:].hex(" ")
    assert all(not p.controller.active for p in (first, second, third))


@posix_only
def test_closing_a_tab_zeroes_its_port_and_leaves_the_others_running(qtbot, window, peers):
    from test_stop_everything import start_repeat
    (first, second), (wire1, wire2) = pages_on_ptys(qtbot, window, peers, 2)
    start_repeat(qtbot, window, wire2)  # the second port repeats forward
    views = list(second.clock.views)
    assert views and all(v in window.clock.views for v in views)
    window.connection_tabs.tabCloseRequested.emit(1)
    data = wire2.pump()
    assert data.endswith(STOP_COMMAND), data[-33:].hex(" ")
    assert window.pages == [first] and window.page is first
    assert not any(v in window.clock.views for v in views)  # its views off the clock
    assert not window.tab_row.isVisible() and not window.driving_label.isVisible()
    wire1.peer.write(uplink() * 30)
    qtbot.waitUntil(lambda: frames(first) == 30, timeout=5000)
    assert first.controller.status.state == LinkState.OPEN


def test_the_first_ports_tab_cannot_be_closed(qtbot, window):
    window.add_port()
    window.connection_tabs.tabCloseRequested.emit(0)
    assert len(window.pages) == 2
    assert window.connection_tabs.tabButton(0, window.connection_tabs.ButtonPosition.RightSide) \
        is None


@posix_only
def test_a_pulled_cable_on_one_port_keeps_the_others_counting(qtbot, window, peers):
    (first, second), (wire1, wire2) = pages_on_ptys(qtbot, window, peers, 2, reconnect=True)
    window.select_page(1)
    wire1.peer.write(uplink() * 20)
    wire2.peer.write(uplink() * 20)
    qtbot.waitUntil(lambda: frames(first) == 20 and frames(second) == 20, timeout=5000)
    wire1.peer.close_master()  # the first port's cable is pulled
    qtbot.waitUntil(lambda: first.controller.status.state in (LinkState.LOST,
                                                              LinkState.RECONNECTING),
                    timeout=5000)
    assert window.connection_tabs.tabText(0).endswith("— lost")
    assert window.connection_tabs.tabTextColor(0) == Qt.GlobalColor.red
    assert "lost" not in window.connection_tabs.tabText(1)
    for n in (40, 60):
        wire2.peer.write(uplink() * 20)
        qtbot.waitUntil(lambda n=n: frames(second) == n, timeout=5000)
    assert second.controller.status.state == LinkState.OPEN


@posix_only
def test_ctrl_r_records_the_driven_port_into_a_capture_of_its_own(qtbot, window, peers,
                                                                  tmp_path):
    (first, second), (wire1, wire2) = pages_on_ptys(qtbot, window, peers, 2)
    for page in (first, second):
        page.capture.interactive = False
        page.capture.set_folder(str(tmp_path / "captures"))
    assert window.capture is second.capture
    assert second.capture.record_action in window.file_menu.actions()
    assert first.capture.record_action not in window.file_menu.actions()
    # one capture per port chosen (the default is one capture of every port: test_window_streams)
    second.capture.together_action.setChecked(False)
    second.capture.toggle_recording()
    wire2.peer.write(uplink() * 10)
    qtbot.waitUntil(lambda: frames(second) == 10, timeout=5000)
    path = second.capture.stop_recording()
    assert path and not first.capture._recorder
    # the port's name in the file's: two ports recording in the same second do not clash
    assert os.path.basename(path).endswith(f"-{window.port_tag(second)}.wtcap"), path
    assert window.port_tag(second) == os.path.basename(wire2.peer.path)


# -- two ports of one board -----------------------------------------------------------------

def test_a_second_port_hands_its_0x7c_frames_to_its_chassis():
    """Qt-free: a connection marked as another's second port gives that chassis its newest
    0x7C frame; unmarked, the first chassis never hears of it."""
    from assistant.protocol.parser import StreamParser
    from assistant.traffic import Received

    class Inbox:
        def __init__(self, items):
            self.items = items

        @property
        def backlog(self):
            return len(self.items)

        def drain(self, limit=None, *, signal_next=True):
            items, self.items = self.items, []
            return items

    def reads(data):
        return [Received(0.0, 1.0, 0, data, StreamParser().feed(data))]
    usart3, usart1 = Connection(), Connection()
    usart1.take(Inbox(reads(recharge(current_ma=900, charging=1))), 0.0, pull=False,
                signal_next=False, series=False)
    assert usart3.session.newest("recharge") is None
    usart1.pair(usart3)
    assert usart3.session.newest("recharge").data == recharge(current_ma=900, charging=1)
    usart1.take(Inbox(reads(recharge(current_ma=1200, charging=1, mode=1))), 0.0, pull=False,
                signal_next=False, series=False)
    assert usart3.session.newest("recharge").data == recharge(current_ma=1200, charging=1,
                                                               mode=1)
    assert usart3.session.newest() is None  # only the 0x7C frames: the status is USART3's
    usart1.pair(None)
    usart1.take(Inbox(reads(recharge(current_ma=5))), 0.0, pull=False, signal_next=False,
                series=False)
    assert usart3.session.newest("recharge").data[1:3] != recharge(current_ma=5)[1:3]
    with pytest.raises(ValueError):
        usart1.pair(usart1)


@posix_only
def test_the_second_port_of_one_board_shows_its_charger_on_the_first_chassis(
        qtbot, window, peers):
    (usart3, usart1), (wire3, wire1) = pages_on_ptys(qtbot, window, peers, 2)
    window.file_menu.aboutToShow.emit()
    names = [a.text() for a in window.pair_menu.actions()]
    assert names == ["No other port", usart3.title()]
    window.pair_menu.actions()[1].trigger()  # USART1 is the USART3 chassis's second port
    assert usart1.connection.core.primary is usart3.connection.core
    wire3.peer.write(uplink() * 5)
    wire1.peer.write(recharge(current_ma=1500, ir=1, charging=1, mode=1) * 3)
    qtbot.waitUntil(lambda: usart3.session.newest("recharge") is not None, timeout=5000)
    assert usart3.session.newest("recharge").data == recharge(current_ma=1500, ir=1,
                                                               charging=1, mode=1)
    window.select_page(0)
    modes = usart3.modes_panel  # the first chassis's Modes page shows the charger
    modes.refresh()
    shown = modes.charger_values["charge_current"].text()
    assert "1.5" in shown or "1500" in shown, shown


@posix_only
def test_ctrl_z_ends_every_ports_senders_not_the_driven_ones_only(qtbot, window, peers):
    """The suspension's hook (app.stop_everything_when_suspended) ends what every port sends,
    so that nothing drives again on any port once the program is continued."""
    import signal
    import threading

    from test_stop_everything import start_repeat

    from assistant.app import stop_everything_when_suspended
    from assistant.link import safety
    (first, second), (wire1, wire2) = pages_on_ptys(qtbot, window, peers, 2)
    window.select_page(0)
    start_repeat(qtbot, window, wire1)  # the first port repeats forward, out of sight
    window.select_page(1)
    remove = stop_everything_when_suspended(window)
    try:
        hook = threading.Thread(target=safety._run_hooks, args=(0, signal.SIGTSTP))
        hook.start()
        qtbot.waitUntil(lambda: not hook.is_alive(), timeout=5000)
        hook.join()
    finally:
        remove()
    assert not first.send_pane.repeat_check.isChecked() and not first.outgoing.busy


def test_what_a_port_says_in_the_status_bar_names_it_when_there_are_several(qtbot, window):
    first = window.pages[0]
    open_on(qtbot, first, "sim://diff?rate=20")
    first.controller.notice.emit("DTR on")
    assert window.statusBar()._full == "DTR on"  # one port: as it always was
    second = window.add_port()
    open_on(qtbot, second, "sim://mec?rate=20")
    window.select_page(0)
    second.controller.notice.emit("DTR on")  # said by the port out of sight
    assert window.statusBar()._full == "sim://mec?rate=20: DTR on"


def test_a_capture_of_one_port_replays_in_another_while_the_first_runs_on(qtbot, window,
                                                                         tmp_path):
    """Record, replay and the guided check are each port's: the second port's tab replays
    what the first recorded, the first's port stays open and counting meanwhile."""
    first = window.pages[0]
    first.capture.interactive = False
    first.capture.set_folder(str(tmp_path / "captures"))
    open_on(qtbot, first, "sim://diff?rate=50")
    assert first.capture.start_recording()
    recorder = first.capture.recorder
    qtbot.waitUntil(lambda: recorder.rx_bytes >= 24 * 30, timeout=10000)
    first.capture.stop_recording()
    path = first.capture.last_recording
    assert path and os.path.exists(path)
    second = window.add_port()
    second.capture.interactive = False
    assert window.capture is second.capture
    assert second.capture.open_capture(path)
    qtbot.waitUntil(lambda: frames(second) >= 10, timeout=10000)
    assert second.controller.status.url.startswith("replay://")
    assert second.capture.transport_bar.isVisible()
    assert first.controller.status.state == LinkState.OPEN  # not closed for the replay
    before = frames(first)
    qtbot.waitUntil(lambda: frames(first) > before + 10, timeout=10000)
    # the guided check: one dialog a port, on that port
    window.open_verify()
    dialog2 = window._verify_dialog
    assert dialog2.connection is second.connection
    qtbot.mouseClick(window.connection_tabs, Qt.MouseButton.LeftButton,
                     pos=window.connection_tabs.tabRect(0).center())
    window.open_verify()
    assert window._verify_dialog is not dialog2
    assert window._verify_dialog.connection is first.connection
    for dialog in (dialog2, window._verify_dialog):
        dialog.close()
