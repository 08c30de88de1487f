"""The port bar: what a user sees and gets when picking a port, setting the line, opening it and
watching the link's state."""
from __future__ import annotations

import threading

import pytest
from PySide6.QtCore import QCoreApplication, QSettings, Qt, QTranslator
from PySide6.QtWidgets import QWidget

from assistant.link.core import LinkState, LinkStatus
from assistant.ui.hotplug import PortWatcher
from assistant.link.line import LineSettings
from assistant.link.ports import PortInfo, UsbIdentity
from assistant.ui.port_bar import PortBar

CH9102 = PortInfo("/dev/ttyUSB0", "USB Single Serial", UsbIdentity(0x1A86, 0x55D4, "5434"),
                  "WCH.CN")
SERIAL_PORT = PortInfo("/dev/ttyS0", "ttyS0")
PERMISSION_DENIED = ("permission denied on /dev/ttyUSB0: your user is not in the 'dialout' "
                     "group. Fix: sudo usermod -aG dialout alice , then log out and back in")


class FakeMachine:
    """The ports a scan finds; tests plug and unplug adapters by changing ``present``."""

    def __init__(self, *ports: PortInfo) -> None:
        self._lock = threading.Lock()
        self._present = list(ports)

    def scan(self) -> list[PortInfo]:
        with self._lock:
            return list(self._present)

    def plug(self, port: PortInfo) -> None:
        with self._lock:
            self._present.append(port)

    def unplug(self, device: str) -> None:
        with self._lock:
            self._present = [p for p in self._present if p.device != device]


@pytest.fixture
def rig(qtbot):
    """A bar fed by a fast-polling watcher on a fake machine; the watcher is stopped after."""
    made: list[tuple[PortBar, PortWatcher]] = []

    def make(*ports: PortInfo, start: bool = True) -> tuple[PortBar, PortWatcher, FakeMachine]:
        machine = FakeMachine(*ports)
        watcher = PortWatcher(scan=machine.scan, interval_ms=20)
        bar = PortBar(watcher)
        qtbot.addWidget(bar)
        made.append((bar, watcher))
        if start:
            with qtbot.waitSignal(watcher.ports_changed, timeout=3000):
                watcher.start()
        return bar, watcher, machine

    yield make
    for bar, watcher in made:
        bar.shutdown()
        watcher.stop()


def urls(bar: PortBar) -> list[str]:
    combo = bar.port_combo
    return [combo.itemData(i) for i in range(combo.count()) if combo.itemData(i)]


def index_of(bar: PortBar, url: str) -> int:
    index = bar.port_combo.findData(url)
    assert index >= 0, f"{url} is not listed: {urls(bar)}"
    return index


def pick(bar: PortBar, url: str) -> None:
    """What choosing an entry from the drop-down does."""
    index = index_of(bar, url)
    bar.port_combo.setCurrentIndex(index)
    bar.port_combo.activated.emit(index)


def opened(qtbot, bar: PortBar) -> tuple[LineSettings, bool]:
    with qtbot.waitSignal(bar.open_requested, timeout=1000) as blocker:
        qtbot.mouseClick(bar.open_button, Qt.MouseButton.LeftButton)
    return blocker.args[0], blocker.args[1]


def test_a_machine_with_no_ports_offers_every_simulated_chassis_and_selects_one(qtbot, rig):
    bar, _, _ = rig()
    assert urls(bar) == ["sim://diff", "sim://akm", "sim://mec", "sim://omni", "sim://4wd"]
    assert bar.current_url() == "sim://diff"
    assert bar.port_combo.currentText() == "Simulated chassis (diff)"
    settings, reconnect = opened(qtbot, bar)
    assert settings == LineSettings("sim://diff")  # 115200 8N1, DTR on, RTS off
    assert reconnect is True


def test_plugging_an_adapter_lists_it_marked_and_keeps_the_users_choice(qtbot, rig):
    bar, _, machine = rig(SERIAL_PORT)
    pick(bar, "/dev/ttyS0")
    machine.plug(CH9102)
    qtbot.waitUntil(lambda: "/dev/ttyUSB0" in urls(bar), timeout=3000)
    index = index_of(bar, "/dev/ttyUSB0")
    label = bar.port_combo.itemText(index)
    assert label.startswith("★ /dev/ttyUSB0") and "CH9102" in label and "likely chassis" in label
    tooltip = bar.port_combo.itemData(index, Qt.ItemDataRole.ToolTipRole)
    assert "1a86:55d4" in tooltip and "5434" in tooltip
    assert "★" not in bar.port_combo.itemText(index_of(bar, "/dev/ttyS0"))
    assert bar.current_url() == "/dev/ttyS0"  # the refresh did not move the selection

    machine.unplug("/dev/ttyUSB0")
    qtbot.waitUntil(lambda: "/dev/ttyUSB0" not in urls(bar), timeout=3000)
    assert bar.current_url() == "/dev/ttyS0"
    assert bar.port_combo.currentIndex() == index_of(bar, "/dev/ttyS0")


def test_a_selected_port_that_is_unplugged_stays_as_its_path_and_is_selected_again(qtbot, rig):
    bar, _, machine = rig(SERIAL_PORT, CH9102)
    pick(bar, "/dev/ttyUSB0")
    machine.unplug("/dev/ttyUSB0")
    qtbot.waitUntil(lambda: "/dev/ttyUSB0" not in urls(bar), timeout=3000)
    assert bar.current_url() == "/dev/ttyUSB0"
    assert bar.port_combo.currentText() == "/dev/ttyUSB0"
    machine.plug(CH9102)
    qtbot.waitUntil(lambda: "/dev/ttyUSB0" in urls(bar), timeout=3000)
    assert bar.port_combo.currentIndex() == index_of(bar, "/dev/ttyUSB0")
    assert bar.port_combo.currentText().startswith("★")


def test_until_the_user_chooses_a_plugged_in_chassis_becomes_the_default(qtbot, rig):
    bar, _, machine = rig(SERIAL_PORT)
    assert bar.current_url() == "sim://diff"  # a plain serial port is no reason to move
    machine.plug(CH9102)
    qtbot.waitUntil(lambda: bar.current_url() == "/dev/ttyUSB0", timeout=3000)


def test_typed_url_survives_a_refresh_and_enter_opens_it(qtbot, rig):
    bar, _, machine = rig(SERIAL_PORT)
    edit = bar.port_combo.lineEdit()
    edit.clear()
    qtbot.keyClicks(edit, "sim://mec?rate=50")
    machine.plug(CH9102)
    qtbot.waitUntil(lambda: "/dev/ttyUSB0" in urls(bar), timeout=3000)
    assert bar.port_combo.currentText() == "sim://mec?rate=50"  # neither clobbered nor replaced
    with qtbot.waitSignal(bar.open_requested, timeout=1000) as blocker:
        qtbot.keyClick(edit, Qt.Key.Key_Return)
    assert blocker.args[0].url == "sim://mec?rate=50"


def test_typed_text_is_stripped_and_any_url_is_accepted(qtbot, rig):
    bar, _, _ = rig(start=False)
    for typed, url in (("  COM7 ", "COM7"), ("socket://127.0.0.1:5000", "socket://127.0.0.1:5000"),
                       ("loop://", "loop://")):
        bar.port_combo.setEditText(typed)
        assert bar.current_url() == url
        settings, _ = opened(qtbot, bar)
        assert settings.url == url
        bar.show_status(LinkStatus(LinkState.CLOSED, url, reason="closed"))


def test_a_custom_baud_rate_is_used_and_an_invalid_one_disables_open(qtbot, rig):
    bar, _, _ = rig(start=False)
    assert bar.baud_combo.currentText() == "115200"
    bar.baud_combo.setEditText("250000")
    settings, _ = opened(qtbot, bar)
    assert settings.baud == 250000
    bar.show_status(LinkStatus(LinkState.CLOSED, settings.url, reason="closed"))

    for bad in ("fast", "0", "-9600", "1152OO", "", "9600²", "١١٥٢٠٠"):  # not ASCII digits
        bar.baud_combo.setEditText(bad)
        assert not bar.open_button.isEnabled(), bad
        assert "background" in bar.baud_combo.lineEdit().styleSheet(), bad  # shown in red
        assert "not a baud rate" in bar.problem_label.text(), bad  # and said why
        with qtbot.assertNotEmitted(bar.open_requested):
            qtbot.keyClick(bar.baud_combo.lineEdit(), Qt.Key.Key_Return)
    bar.baud_combo.setCurrentIndex(bar.baud_combo.findData(921600))
    assert bar.open_button.isEnabled()
    assert bar.baud_combo.lineEdit().styleSheet() == ""
    assert bar.problem_label.isHidden()
    assert opened(qtbot, bar)[0].baud == 921600


def test_an_empty_port_is_explained_and_nothing_is_requested(qtbot, rig):
    bar, _, _ = rig(start=False)
    bar.port_combo.setEditText("   ")
    with qtbot.assertNotEmitted(bar.open_requested):
        qtbot.mouseClick(bar.open_button, Qt.MouseButton.LeftButton)
    assert "no port given" in bar.problem_label.text()
    assert not bar.problem_label.isHidden()
    assert bar.status().state is LinkState.CLOSED


def test_the_settings_popup_values_end_up_in_the_line_settings(qtbot, rig):
    bar, _, _ = rig(start=False)
    qtbot.mouseClick(bar.settings_button, Qt.MouseButton.LeftButton)
    popup = bar.settings_popup
    assert popup.isVisible()
    popup.data_bits.setCurrentIndex(popup.data_bits.findData(7))
    popup.parity.setCurrentIndex(popup.parity.findData("even"))
    popup.stop_bits.setCurrentIndex(popup.stop_bits.findData(2))
    popup.flow.setCurrentIndex(popup.flow.findData("xonxoff"))
    popup.dtr.click()
    popup.hide()
    assert "7E2" in bar.settings_button.toolTip() and "DTR off" in bar.settings_button.toolTip()
    settings, _ = opened(qtbot, bar)
    assert (settings.data_bits, settings.parity, settings.stop_bits, settings.flow,
            settings.dtr, settings.rts) == (7, "even", 2, "xonxoff", False, False)

    popup.defaults.click()
    assert bar.line_settings() == LineSettings(bar.current_url())


def test_dtr_and_rts_toggles_reach_the_link_only_while_it_runs(qtbot, rig):
    bar, _, _ = rig(start=False)
    seen: list[tuple[str, bool]] = []
    bar.modem_line_changed.connect(lambda line, on: seen.append((line, on)))
    popup = bar.settings_popup
    popup.dtr.click()  # closed: only what the next open will set
    assert seen == []
    bar.show_status(LinkStatus(LinkState.OPEN, "sim://diff", "sim://diff", "115200 8N1"))
    popup.rts.click()
    popup.dtr.click()
    assert seen == [("rts", True), ("dtr", True)]
    popup.restore_defaults()  # a programmatic reset never pulses a line by itself
    assert seen == [("rts", True), ("dtr", True)]
    bar.show_status(LinkStatus(LinkState.CLOSED, "sim://diff", reason="closed"))
    popup.rts.click()
    assert len(seen) == 2


@pytest.mark.parametrize("status, word, colour, button", [
    (LinkStatus(LinkState.CLOSED, "sim://diff", reason="closed"), "Closed", "#9e9e9e", "Open"),
    (LinkStatus(LinkState.OPENING, "sim://diff"), "Opening… — sim://diff", "#e6a100", "Close"),
    (LinkStatus(LinkState.OPEN, "sim://diff", "sim://diff", "115200 8N1"), "Open — 115200 8N1",
     "#2e9e44", "Close"),
    (LinkStatus(LinkState.LOST, "/dev/ttyUSB0", "/dev/ttyUSB0", "the port went away (EIO)"),
     "Lost", "#d32f2f", "Close"),
    (LinkStatus(LinkState.RECONNECTING, "/dev/ttyUSB0", "/dev/ttyUSB0", "waiting"),
     "Reconnecting…", "#e6a100", "Close"),
    (LinkStatus(LinkState.CLOSED, "/dev/ttyUSB0", "/dev/ttyUSB0", PERMISSION_DENIED,
                "permission"), "Open failed", "#d32f2f", "Open"),
])
def test_each_state_shows_its_word_colour_and_button(qtbot, rig, status, word, colour, button):
    bar, _, _ = rig(start=False)
    bar.show_status(status)
    assert bar.state_label.text() == word
    assert colour in bar.state_dot.styleSheet()
    assert bar.open_button.text() == button
    assert bar.port_combo.isEnabled() == (status.state is LinkState.CLOSED)


def test_a_permission_failure_shows_the_dialout_fix_in_full(qtbot, rig):
    bar, _, _ = rig(start=False)
    bar.show()
    bar.show_status(LinkStatus(LinkState.CLOSED, "/dev/ttyUSB0", "/dev/ttyUSB0",
                               PERMISSION_DENIED, "permission"))
    assert bar.problem_label.isVisible()
    assert bar.problem_label.text() == PERMISSION_DENIED
    assert "sudo usermod -aG dialout" in bar.problem_label.text()
    bar.show_status(LinkStatus(LinkState.OPENING, "/dev/ttyUSB0"))  # the next attempt
    assert not bar.problem_label.isVisible()


def test_a_lost_port_keeps_its_reason_while_reconnecting_until_it_is_back(qtbot, rig):
    bar, _, _ = rig(start=False)
    bar.show_status(LinkStatus(LinkState.OPEN, "/dev/ttyUSB0", "/dev/ttyUSB0", "115200 8N1"))
    bar.show_status(LinkStatus(LinkState.LOST, "/dev/ttyUSB0", "/dev/ttyUSB0",
                               "the port went away (device disconnected)"))
    bar.show_status(LinkStatus(LinkState.RECONNECTING, "/dev/ttyUSB0", "/dev/ttyUSB0",
                               "waiting for the same device to come back (1a86:55d4 SN 5434)"))
    text = bar.problem_label.text()
    assert "device disconnected" in text and "1a86:55d4" in text
    bar.show_status(LinkStatus(LinkState.OPEN, "/dev/ttyUSB0", "/dev/ttyUSB1",
                               "reconnected after 2.1 s"))
    assert bar.problem_label.isHidden()
    assert bar.state_label.text() == "Open — reconnected after 2.1 s on /dev/ttyUSB1"


def test_closing_by_hand_while_reconnecting_is_not_shown_as_a_failure(qtbot, rig):
    bar, _, _ = rig(start=False)
    bar.show_status(LinkStatus(LinkState.LOST, "/dev/ttyUSB0", "/dev/ttyUSB0", "gone"))
    bar.show_status(LinkStatus(LinkState.RECONNECTING, "/dev/ttyUSB0", "/dev/ttyUSB0", "waiting"))
    with qtbot.waitSignal(bar.close_requested, timeout=1000):
        qtbot.mouseClick(bar.open_button, Qt.MouseButton.LeftButton)
    bar.show_status(LinkStatus(LinkState.CLOSED, "/dev/ttyUSB0", "/dev/ttyUSB0", "waiting"))
    assert bar.state_label.text() == "Closed"
    assert "#9e9e9e" in bar.state_dot.styleSheet()
    assert bar.problem_label.isHidden()


def test_a_loss_that_ends_the_link_stays_explained(qtbot, rig):
    bar, _, _ = rig(start=False)
    bar.show_status(LinkStatus(LinkState.LOST, "/dev/ttyUSB0", "/dev/ttyUSB0",
                               "the port went away (EIO)"))
    bar.show_status(LinkStatus(LinkState.CLOSED, "/dev/ttyUSB0", "/dev/ttyUSB0",
                               "the port went away (EIO)"))  # auto-reconnect was off
    assert "#d32f2f" in bar.state_dot.styleSheet()
    assert "EIO" in bar.problem_label.text() and not bar.problem_label.isHidden()


def test_open_shows_opening_at_once_and_a_synchronous_failure_is_not_overwritten(qtbot, rig):
    bar, _, _ = rig(start=False)
    failure = LinkStatus(LinkState.CLOSED, "sim://diff", reason="sim:// has no model", failure="settings")
    bar.open_requested.connect(lambda settings, reconnect: bar.show_status(failure))
    opened(qtbot, bar)
    assert bar.status() == failure
    assert bar.state_label.text() == "Open failed"

    bar.open_requested.disconnect()
    opened(qtbot, bar)
    assert bar.state_label.text().startswith("Opening…")
    assert bar.open_button.text() == "Close"  # a second click cancels, it does not reopen


def test_auto_reconnect_off_is_what_open_requested_carries(qtbot, rig):
    bar, _, _ = rig(start=False)
    assert bar.reconnect_check.isChecked()
    bar.reconnect_check.click()
    assert opened(qtbot, bar)[1] is False


def test_save_and_restore_round_trip_through_an_ini_file(qtbot, rig, tmp_path):
    path = str(tmp_path / "assistant.ini")
    first, _, _ = rig(start=False)
    first.port_combo.setEditText("/dev/ttyUSB0")
    first.baud_combo.setEditText("921600")
    popup = first.settings_popup
    popup.data_bits.setCurrentIndex(popup.data_bits.findData(7))
    popup.parity.setCurrentIndex(popup.parity.findData("odd"))
    popup.stop_bits.setCurrentIndex(popup.stop_bits.findData(1.5))
    popup.flow.setCurrentIndex(popup.flow.findData("rtscts"))
    popup.dtr.click()
    popup.rts.click()
    first.reconnect_check.click()
    expected = first.line_settings()
    store = QSettings(path, QSettings.Format.IniFormat)
    first.save_state(store)
    store.sync()
    assert all(key.startswith("port/") for key in store.allKeys())

    second, _, machine = rig(start=False)
    second.restore_state(QSettings(path, QSettings.Format.IniFormat))
    assert second.line_settings() == expected
    assert expected == LineSettings("/dev/ttyUSB0", 921600, 7, "odd", 1.5, "rtscts", False, True)
    assert second.reconnect_check.isChecked() is False


def test_a_restored_port_becomes_its_entry_once_the_scan_lists_it(qtbot, rig, tmp_path):
    store = QSettings(str(tmp_path / "a.ini"), QSettings.Format.IniFormat)
    store.setValue("port/url", "/dev/ttyUSB0")
    bar, watcher, _ = rig(CH9102, start=False)
    bar.restore_state(store)
    assert bar.current_url() == "/dev/ttyUSB0"  # before any scan: the path as text
    with qtbot.waitSignal(watcher.ports_changed, timeout=3000):
        watcher.start()
    assert bar.port_combo.currentIndex() == index_of(bar, "/dev/ttyUSB0")
    assert bar.port_combo.currentText().startswith("★")


def test_unreadable_stored_values_keep_the_defaults(qtbot, rig, tmp_path):
    store = QSettings(str(tmp_path / "old.ini"), QSettings.Format.IniFormat)
    for key, value in (("port/baud", "fast"), ("port/data_bits", "9"), ("port/parity", "purple"),
                       ("port/stop_bits", "3"), ("port/flow", "dtrdsr"), ("port/dtr", "maybe"),
                       ("port/auto_reconnect", "")):
        store.setValue(key, value)
    bar, _, _ = rig(start=False)
    bar.restore_state(store)
    assert bar.line_settings() == LineSettings("sim://diff")
    assert bar.reconnect_check.isChecked()


def test_a_bar_that_owns_its_watcher_lists_this_machine_and_stops_it(qtbot):
    bar = PortBar()
    qtbot.addWidget(bar)
    try:
        with qtbot.waitSignal(bar.watcher.ports_changed, timeout=5000):
            pass
        assert "sim://diff" in urls(bar)
    finally:
        bar.shutdown()  # the autouse fixture fails the test if the poll thread is left running


def test_keys_and_object_names_the_window_relies_on(qtbot, rig):
    bar, _, _ = rig(start=False)
    for name in ("portCombo", "baudCombo", "settingsButton", "openButton", "reconnectCheck",
                 "stateLabel", "stateDot", "problemLabel"):
        assert bar.findChild(QWidget, name) is not None, name
    order = [bar.port_combo, bar.baud_combo, bar.settings_button, bar.open_button,
             bar.reconnect_check]
    for before, after in zip(order, order[1:]):
        assert before.nextInFocusChain() is after or _tab_reaches(before, after)
    for widget in order:
        assert widget.focusPolicy() & Qt.FocusPolicy.TabFocus


def _tab_reaches(start, target) -> bool:
    # An editable combo's line edit sits between it and the next widget in the chain.
    widget = start.nextInFocusChain()
    for _ in range(3):
        if widget is target:
            return True
        widget = widget.nextInFocusChain()
    return False


class BracketTranslator(QTranslator):
    """Every port-bar string "translated" to «…», so a test can see which texts follow."""

    def isEmpty(self) -> bool:  # an empty translator would not announce a LanguageChange
        return False

    def translate(self, context, source, disambiguation=None, n=-1):
        if context in ("PortBar", "LineSettingsPopup"):
            return f"«{source}»"
        return ""


def test_a_language_change_retranslates_every_text_and_keeps_the_state(qtbot, rig):
    bar, _, _ = rig(SERIAL_PORT, CH9102)
    pick(bar, "/dev/ttyS0")
    bar.show_status(LinkStatus(LinkState.LOST, "/dev/ttyS0", "/dev/ttyS0", "gone (EIO)"))
    bar.show_status(LinkStatus(LinkState.RECONNECTING, "/dev/ttyS0", "/dev/ttyS0", "waiting"))
    problem = bar.problem_label.text()
    translator = BracketTranslator()
    app = QCoreApplication.instance()
    app.installTranslator(translator)
    try:
        qtbot.waitUntil(lambda: bar.open_button.text() == "«Close»", timeout=1000)
        assert bar.state_label.text() == "«Reconnecting…»"
        assert bar.settings_button.text() == "«Settings…»"
        assert bar.reconnect_check.text() == "«Auto-reconnect»"
        assert bar.settings_popup.dtr.text() == "«DTR on»"
        assert bar.settings_popup.parity.itemText(0) == "«None»"
        assert bar.port_combo.itemText(index_of(bar, "sim://akm")) == "«Simulated chassis (akm)»"
        assert bar.current_url() == "/dev/ttyS0"  # still the user's pick
        assert bar.problem_label.text() == problem  # the link's words, not re-derived
    finally:
        app.removeTranslator(translator)
    qtbot.waitUntil(lambda: bar.open_button.text() == "Close", timeout=1000)
    assert bar.port_combo.itemText(index_of(bar, "sim://akm")) == "Simulated chassis (akm)"


def test_the_vendor_udev_link_is_marked_as_the_controller(qtbot, rig):
    link = PortInfo("/dev/wheeltec_controller", "USB Single Serial", CH9102.usb, None,
                    "/dev/ttyUSB0")
    bar, _, _ = rig(link, CH9102)
    label = bar.port_combo.itemText(index_of(bar, "/dev/wheeltec_controller"))
    assert label == "★ /dev/wheeltec_controller → /dev/ttyUSB0 (WHEELTEC controller)"
    assert bar.current_url() == "/dev/wheeltec_controller"  # the first likely chassis listed
