"""The Modes tab against the simulated chassis: auto-recharge requested, confirmed by byte 5 of
the 0x7C frame, dropped with its reason; every streamed frame in the recharge mode until Stop,
whose mode-0 zero is the last frame on the wire; the docking speeds' exact frame; the S-series
controls once 0xFA frames arrive.  What went on the wire is read from the link's capture tap
(every write, in the link's thread)."""
from __future__ import annotations

import threading

from wire import STOP_COMMAND, command

from assistant.link import LineSettings, LinkState
from assistant.session.modes import RechargeState
from assistant.ui.main_window import MODES_TAB


class WireTap:
    """The link's recorder tap: keeps every write (command frames on the wire)."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.writes: list[bytes] = []

    def tx(self, link, mono, data) -> None:
        with self.lock:
            self.writes.append(bytes(data))

    def rx(self, *args) -> None: ...

    def state(self, *args) -> None: ...

    def modem(self, *args) -> None: ...

    def frames(self) -> list[bytes]:
        with self.lock:
            wire = b"".join(self.writes)
        return [wire[i:i + 11] for i in range(0, len(wire), 11)]


def open_sim(qtbot, window, url: str) -> WireTap:
    tap = WireTap()
    window.controller.recorder = None
    window.open_port(LineSettings(url), False)
    window.controller.link.recorder = tap
    qtbot.waitUntil(lambda: window.controller.status is not None
                    and window.controller.status.state == LinkState.OPEN, timeout=5000)
    return tap


def chassis(window):
    return window.controller.link._port.chassis


def show_modes(window):
    window.tabs.setCurrentIndex(MODES_TAB)
    panel = window.modes_panel
    assert window.tabs.currentWidget() is panel
    return panel


def test_the_modes_tab_is_built_only_when_first_shown(window):
    assert window._modes_panel is None
    assert window.tabs.widget(MODES_TAB).objectName() == "modesPlaceholder"
    panel = show_modes(window)
    assert "Stop also cancels docking" in panel.stop_note.text()


def test_recharge_on_is_confirmed_streams_its_mode_and_stop_ends_it_with_a_mode_0_zero(
        qtbot, window):
    tap = open_sim(qtbot, window, "sim://diff?recharge=1&dock=5")
    panel = show_modes(window)
    qtbot.waitUntil(lambda: window.session.newest("recharge") is not None, timeout=3000)
    start = len(tap.frames())
    panel.recharge_buttons[1].click()
    assert panel.view.state is RechargeState.REQUESTED
    assert "requested, not confirmed" in panel.state_label.text()
    qtbot.waitUntil(lambda: panel.view.state is RechargeState.CONFIRMED, timeout=3000)
    assert "confirmed by the chassis" in panel.state_label.text()
    assert chassis(window).recharge_on
    # Driving while it is on: every frame, the zeros of the key release included, in mode 1.
    drive = window.drive_panel
    drive.set_armed(True)
    drive._drive(drive.model.clamp(vx=0.2))
    qtbot.waitUntil(lambda: command(vx=200, mode=1) in tap.frames(), timeout=3000)
    drive._zero()
    qtbot.waitUntil(lambda: tap.frames()[-3:] == [command(mode=1)] * 3, timeout=3000)
    assert all(f[1] == 1 for f in tap.frames()[start:])
    assert chassis(window).recharge_on and panel.view.state is RechargeState.CONFIRMED
    # Space: the Stop.  Its zero is mode 0: motion and recharge both end.
    drive.stop()
    qtbot.waitUntil(lambda: tap.frames()[-1:] == [STOP_COMMAND], timeout=3000)
    assert panel.recharge_buttons[0].isChecked()
    qtbot.waitUntil(lambda: panel.view.state is RechargeState.OFF, timeout=3000)
    assert not chassis(window).recharge_on
    assert panel.charger_values["recharge_mode"].text() == "off"


def test_without_a_charger_board_it_is_dropped_by_the_chassis_with_the_reason(qtbot, window):
    open_sim(qtbot, window, "sim://diff")
    panel = show_modes(window)
    panel.request_recharge(2)
    assert "requested, not confirmed" in panel.state_label.text()
    qtbot.waitUntil(lambda: panel.view.state is RechargeState.DROPPED, timeout=4000)
    assert "dropped by the chassis: no 0x7C frames: no charger board" in \
        panel.state_label.text()
    assert panel.recharge_buttons[0].isChecked()
    assert window.outgoing.stream_mode == (0, 0)


def test_a_charger_that_goes_quiet_shows_dropped_after_it_was_confirmed(qtbot, window):
    open_sim(qtbot, window, "sim://diff?recharge=1&charger_quiet=3&timescale=4")
    panel = show_modes(window)
    panel.request_recharge(1)
    qtbot.waitUntil(lambda: panel.view.state is RechargeState.CONFIRMED, timeout=3000)
    qtbot.waitUntil(lambda: panel.view.state is RechargeState.DROPPED, timeout=5000)
    assert "turned recharge off by itself" in panel.state_label.text()


def test_the_docking_speeds_put_the_exact_mode_3_frame_on_the_wire(qtbot, window):
    tap = open_sim(qtbot, window, "sim://diff?recharge=1")
    panel = show_modes(window)
    panel.docking_spins["vx"].setValue(-0.2)
    panel.docking_spins["vz"].setValue(0.3)
    expected = command(vx=-200, vz=300, mode=3)
    assert panel.docking_frame_label.text() == expected.hex(" ").upper()  # shown before it goes
    panel.docking_send.click()
    qtbot.waitUntil(lambda: expected in tap.frames(), timeout=3000)
    qtbot.waitUntil(lambda: chassis(window).docking_speed.vx == -0.2, timeout=3000)
    assert not chassis(window).recharge_on and chassis(window).target.vx == 0


def test_the_s_series_controls_appear_when_0xfa_frames_arrive(qtbot, window):
    tap = open_sim(qtbot, window, "sim://diff")
    panel = show_modes(window)
    qtbot.wait(300)
    panel.refresh()
    assert not panel.s_series_visible
    window.close_port()
    tap = open_sim(qtbot, window, "sim://diff?s_series=1")
    qtbot.waitUntil(lambda: panel.s_series_visible, timeout=3000)
    panel.send_lights((0x12, 0x34, 0x56))
    qtbot.waitUntil(lambda: chassis(window).rgb == (0x12, 0x34, 0x56), timeout=3000)
    panel.toggle_buzzer()
    qtbot.waitUntil(lambda: chassis(window).buzzer, timeout=3000)
    panel.watchdog_check.setChecked(True)  # the flag byte of every streamed frame
    assert window.outgoing.stream_mode == (0, 1)
    qtbot.waitUntil(lambda: command(flag=1) in tap.frames(), timeout=3000)
    qtbot.waitUntil(lambda: chassis(window).last_flag == 1, timeout=3000)


def test_saying_the_chassis_is_an_s_series_shows_its_controls(qtbot, window):
    panel = show_modes(window)
    assert not panel.s_series_visible
    panel.s_series_check.setChecked(True)
    assert panel.s_series_visible
    assert window.settings.value("modes/sSeries", False, bool)
