"""The drive panel as a person uses it, offscreen, over a real pty: keys, sliders and the Stop
button put the expected frames on the wire (compared with wire.py's bytes, never with the
project's encoder), and every way of stopping leaves zero as the last frame."""
from __future__ import annotations

import os

import pytest
from PySide6.QtCore import QEvent, QSettings, Qt
from PySide6.QtGui import QKeyEvent
from PySide6.QtWidgets import QApplication, QLineEdit, QMainWindow, QVBoxLayout, QWidget
from wire import STOP_COMMAND, command

from assistant.link import LineSettings, LinkState
from assistant.ui.link_worker import LinkController, running_link_threads
from assistant.ui.drive_panel import DrivePanel

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")

FRAME = 11
FORWARD = command(vx=300)  # W at the default limit of 0.3 m/s


@pytest.fixture
def controller(qtbot):
    c = LinkController()
    try:
        yield c
    finally:
        c.close()
        assert not running_link_threads()


@pytest.fixture
def settings(tmp_path):
    return QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)


class Window(QMainWindow):
    """A stand-in for the main window: the panel beside a hex box one can type into."""

    def __init__(self, controller, settings):
        super().__init__()
        central = QWidget()
        layout = QVBoxLayout(central)
        self.hex_box = QLineEdit(objectName="hexInput")
        self.panel = DrivePanel(controller, settings)
        layout.addWidget(self.hex_box)
        layout.addWidget(self.panel)
        self.setCentralWidget(central)


@pytest.fixture
def window(qtbot, controller, settings):
    w = Window(controller, settings)
    qtbot.addWidget(w)
    w.resize(420, 600)
    w.show()
    qtbot.waitExposed(w)
    yield w
    w.close()


@pytest.fixture
def panel(window):
    return window.panel


@pytest.fixture
def opened(qtbot, controller, peer, window):
    """The port open and the panel armed; returns the peer."""
    controller.open(LineSettings(peer.path))
    qtbot.waitUntil(lambda: controller.status is not None
                    and controller.status.state == LinkState.OPEN, timeout=5000)
    qtbot.waitUntil(window.panel.arm_check.isEnabled, timeout=2000)
    window.panel.arm_check.click()
    assert window.panel.armed
    return peer


def frames(data: bytes) -> list[bytes]:
    assert len(data) % FRAME == 0, data.hex(" ")
    return [data[i:i + FRAME] for i in range(0, len(data), FRAME)]


def settles_at_zero(peer, seconds: float = 0.3) -> None:
    """Zero is on the wire and nothing but zero follows it."""
    got = peer.read_until(lambda b: STOP_COMMAND in b)
    got += peer.read_for(seconds)
    tail = got[got.index(STOP_COMMAND):]
    assert set(frames(tail)) == {STOP_COMMAND}, tail.hex(" ")
    assert peer.received.endswith(STOP_COMMAND)


def release(qtbot, widget, key) -> None:
    """Let go of a key: it counts once no press of it followed within the auto-repeat
    debounce (X11 sends unflagged release+press pairs while a key is held)."""
    qtbot.keyRelease(widget, key)
    qtbot.waitUntil(lambda: not widget.window().panel.releasing, timeout=1000)


def wire_hex(frame: bytes) -> str:
    return " ".join(f"{b:02X}" for b in frame)


def test_holding_w_streams_forward_at_the_stream_rate_and_releasing_sends_zero(qtbot, window,
                                                                               opened):
    qtbot.keyPress(window, Qt.Key.Key_W)
    got = opened.read_for(1.0)
    sent = frames(got)
    assert set(sent) == {FORWARD}
    assert 12 <= len(sent) <= 30  # 20 Hz, generously
    assert window.panel.frame_label.text() == wire_hex(FORWARD)
    assert window.panel.frame_state.text() == "streaming at 20 Hz"
    release(qtbot, window, Qt.Key.Key_W)
    settles_at_zero(opened)
    assert window.panel.frame_state.text() == "stopped"
    assert window.panel.frame_label.text() == wire_hex(STOP_COMMAND)


def test_keys_combine_and_each_release_counts(qtbot, window, opened):
    qtbot.keyPress(window, Qt.Key.Key_W)
    qtbot.keyPress(window, Qt.Key.Key_A)
    opened.read_until(lambda b: command(vx=300, vz=1000) in b)
    release(qtbot, window, Qt.Key.Key_W)
    opened.read_until(lambda b: command(vz=1000) in b)
    qtbot.keyPress(window, Qt.Key.Key_D)  # left and right cancel: nothing turns
    settles_at_zero(opened)
    release(qtbot, window, Qt.Key.Key_A)
    opened.read_until(lambda b: command(vz=-1000) in b)
    release(qtbot, window, Qt.Key.Key_D)
    settles_at_zero(opened)


def test_auto_repeat_is_ignored_so_a_held_key_is_sent_once_to_the_link(qtbot, window, opened,
                                                                       monkeypatch):
    calls = []
    original = window.panel.controller.set_command
    monkeypatch.setattr(window.panel.controller, "set_command",
                        lambda *a: calls.append(a) or original(*a))
    qtbot.keyPress(window, Qt.Key.Key_W)
    for _ in range(5):  # what a held key looks like: repeated release/press pairs
        for kind in (QEvent.Type.KeyRelease, QEvent.Type.KeyPress):
            QApplication.sendEvent(window, QKeyEvent(kind, Qt.Key.Key_W,
                                                     Qt.KeyboardModifier.NoModifier, "w", True))
    assert calls == [(0.3, 0.0, 0.0, 0, 0)]  # in the stream's mode and flag (0, 0)
    assert window.panel.velocity.vx == 0.3
    opened.read_for(0.2)
    assert opened.received.endswith(FORWARD)
    release(qtbot, window, Qt.Key.Key_W)
    settles_at_zero(opened)


def test_strafe_keys_move_a_mecanum_chassis_sideways_only(qtbot, window, opened):
    panel = window.panel
    qtbot.keyPress(window, Qt.Key.Key_Q)
    opened.read_for(0.2)
    assert opened.received == b""  # diff: Q has no axis, so nothing is asked for
    release(qtbot, window, Qt.Key.Key_Q)
    panel.model_combo.setCurrentIndex(panel.model_combo.findData("mec"))
    qtbot.keyPress(window, Qt.Key.Key_E)
    opened.read_until(lambda b: command(vy=-300) in b)
    release(qtbot, window, Qt.Key.Key_E)
    settles_at_zero(opened)


def test_the_stop_button_sends_zero_and_disarms(qtbot, window, opened):
    panel = window.panel
    qtbot.keyPress(window, Qt.Key.Key_W)
    opened.read_until(lambda b: FORWARD in b)
    qtbot.mouseClick(panel.stop_button, Qt.MouseButton.LeftButton)
    assert not panel.armed
    settles_at_zero(opened)
    release(qtbot, window, Qt.Key.Key_W)
    qtbot.keyPress(window, Qt.Key.Key_W)  # disarmed: the key does nothing now
    assert opened.read_for(0.3) == b""


def test_stop_puts_zero_on_the_wire_even_when_the_panel_was_not_driving(qtbot, window, opened):
    # The hex box may have sent a velocity the firmware latched; Stop must still reach it.
    qtbot.mouseClick(window.panel.stop_button, Qt.MouseButton.LeftButton)
    assert opened.read_until(lambda b: len(b) >= FRAME) == STOP_COMMAND


@pytest.mark.parametrize("key", [Qt.Key.Key_Space, Qt.Key.Key_Escape])
def test_space_and_esc_anywhere_in_the_window_send_zero(qtbot, window, opened, key):
    qtbot.keyPress(window, Qt.Key.Key_W)
    opened.read_until(lambda b: FORWARD in b)
    qtbot.keyPress(window.panel.stop_button, key)  # a child of the window, not the panel
    assert not window.panel.armed
    settles_at_zero(opened)


def test_a_space_typed_in_the_hex_box_stops_and_is_still_typed(qtbot, window, opened):
    window.panel.hold_check.setChecked(False)
    window.panel.axes["X"].spin.setValue(0.2)  # latched
    opened.read_until(lambda b: command(vx=200) in b)
    window.hex_box.setFocus()
    qtbot.keyClicks(window.hex_box, "7B 00")
    assert window.hex_box.text() == "7B 00"
    settles_at_zero(opened)
    assert not window.panel.armed


def test_closing_the_window_while_driving_leaves_zero_last_on_the_wire(qtbot, window, opened,
                                                                       controller):
    qtbot.keyPress(window, Qt.Key.Key_W)
    opened.read_until(lambda b: FORWARD in b)
    window.close()
    assert controller.active  # the panel stopped the robot, not the link's own close
    settles_at_zero(opened)


def test_unarmed_keys_send_nothing_and_letters_still_type(qtbot, window, controller, peer):
    controller.open(LineSettings(peer.path))
    qtbot.waitUntil(lambda: controller.status is not None
                    and controller.status.state == LinkState.OPEN, timeout=5000)
    assert not window.panel.armed
    for key in (Qt.Key.Key_W, Qt.Key.Key_A, Qt.Key.Key_S, Qt.Key.Key_D):
        qtbot.keyPress(window, key)
        release(qtbot, window, key)
    window.hex_box.setFocus()
    qtbot.keyClicks(window.hex_box, "wasdqe")
    assert window.hex_box.text() == "wasdqe"
    assert peer.read_for(0.4) == b""


def test_armed_letters_typed_in_a_text_box_are_typed_not_driven(qtbot, window, opened):
    window.hex_box.setFocus()
    qtbot.keyClicks(window.hex_box, "wasd")
    assert window.hex_box.text() == "wasd"
    assert opened.read_for(0.3) == b""
    assert window.panel.armed


def test_a_key_released_in_a_text_box_still_stops(qtbot, window, opened):
    qtbot.keyPress(window, Qt.Key.Key_W)
    opened.read_until(lambda b: FORWARD in b)
    release(qtbot, window.hex_box, Qt.Key.Key_W)
    settles_at_zero(opened)


def test_nothing_can_be_armed_without_an_open_port(window):
    panel = window.panel
    assert not panel.arm_check.isEnabled()
    panel.set_armed(True)
    assert not panel.armed
    assert "Open a port" in panel.hint_label.text()
    assert panel.frame_state.text() == "no port open: nothing is sent"


def test_y_is_live_only_on_mecanum_and_omni(qtbot, window, opened):
    panel = window.panel
    y_slider, y_spin = panel.axes["Y"].slider, panel.axes["Y"].spin
    assert y_slider.objectName() == "driveYSlider" and y_spin.objectName() == "driveYSpin"
    assert not y_slider.isEnabled() and not y_spin.isEnabled()  # diff by default
    assert panel.axes["X"].slider.isEnabled()
    panel.model_combo.setCurrentIndex(panel.model_combo.findData("mec"))
    assert y_slider.isEnabled() and y_spin.isEnabled()
    panel.hold_check.setChecked(False)
    y_spin.setValue(0.1)
    opened.read_until(lambda b: command(vy=100) in b)
    panel.model_combo.setCurrentIndex(panel.model_combo.findData("diff"))
    assert not y_slider.isEnabled() and y_spin.value() == 0.0
    settles_at_zero(opened)  # vy forced to 0 on diff: nothing else was asked for


def test_the_limits_clamp_every_input_and_the_slider_ranges(qtbot, window, opened):
    panel = window.panel
    panel.hold_check.setChecked(False)
    panel.axes["X"].spin.setValue(1.0)
    opened.read_until(lambda b: FORWARD in b)
    assert panel.axes["X"].slider.maximum() == 300
    panel.axes["Z"].slider.setValue(-5000)
    opened.read_until(lambda b: command(vx=300, vz=-1000) in b)
    panel.max_linear.setValue(0.2)  # lowering the limit pulls the running command down
    opened.read_until(lambda b: command(vx=200, vz=-1000) in b)
    assert panel.axes["X"].slider.maximum() == 200
    panel.max_linear.setValue(9.0)
    assert panel.max_linear.value() == 3.5  # never beyond the firmware's clamp
    panel.stop()
    settles_at_zero(opened)


def test_a_held_slider_drives_and_letting_go_returns_to_zero(qtbot, window, opened):
    slider = window.panel.axes["X"].slider
    slider.setValue(150)  # a click on the groove: no handle held, so in hold mode nothing
    assert opened.read_for(0.2) == b"" and slider.value() == 0
    slider.setSliderDown(True)
    slider.setValue(150)
    opened.read_until(lambda b: command(vx=150) in b)
    slider.setSliderDown(False)
    assert slider.value() == 0
    settles_at_zero(opened)


def test_in_hold_mode_the_spin_boxes_only_show_the_command(window, opened):
    spin = window.panel.axes["X"].spin
    assert spin.isReadOnly()
    spin.setValue(0.2)
    assert spin.value() == 0.0
    assert opened.read_for(0.2) == b""


def test_turning_hold_back_on_stops_a_latched_command(window, opened):
    panel = window.panel
    panel.hold_check.setChecked(False)
    panel.axes["X"].spin.setValue(0.1)
    opened.read_until(lambda b: command(vx=100) in b)
    panel.hold_check.setChecked(True)
    settles_at_zero(opened)


def test_losing_the_port_resets_and_disarms(qtbot, window, opened, controller):
    panel = window.panel
    qtbot.keyPress(window, Qt.Key.Key_W)
    opened.read_until(lambda b: FORWARD in b)
    opened.close_master()
    qtbot.waitUntil(lambda: not panel.armed, timeout=5000)
    assert controller.status.state in (LinkState.LOST, LinkState.RECONNECTING)
    assert panel.velocity.is_zero and not panel.arm_check.isEnabled()
    assert panel.axes["X"].slider.value() == 0
    assert controller.link.command.is_zero
    release(qtbot, window, Qt.Key.Key_W)


def test_focus_loss_in_hold_mode_sends_zero(qtbot, window, opened):
    qtbot.keyPress(window, Qt.Key.Key_W)
    opened.read_until(lambda b: FORWARD in b)
    QApplication.sendEvent(window, QEvent(QEvent.Type.WindowDeactivate))
    settles_at_zero(opened)
    assert window.panel.armed  # focus loss stops but does not disarm
    release(qtbot, window, Qt.Key.Key_W)
    assert opened.read_for(0.2) == b""


def test_focus_loss_in_latch_mode_keeps_a_latched_slider_but_stops_keys(qtbot, window, opened):
    panel = window.panel
    panel.hold_check.setChecked(False)
    panel.axes["X"].spin.setValue(0.2)
    opened.read_until(lambda b: command(vx=200) in b)
    QApplication.sendEvent(window, QEvent(QEvent.Type.WindowDeactivate))
    later = frames(opened.read_for(0.4)[-5 * FRAME:])
    assert set(later) == {command(vx=200)}
    qtbot.keyPress(window, Qt.Key.Key_D)
    opened.read_until(lambda b: command(vz=-1000) in b)
    QApplication.sendEvent(window, QEvent(QEvent.Type.WindowDeactivate))
    settles_at_zero(opened)


def test_ackermann_preview_of_a_known_turn_and_its_warnings(qtbot, window, opened):
    panel = window.panel
    label = panel.ackermann_label
    assert label.isHidden()  # diff
    panel.model_combo.setCurrentIndex(panel.model_combo.findData("akm"))
    assert not label.isHidden()
    panel.hold_check.setChecked(False)
    panel.axes["X"].spin.setValue(0.3)
    panel.axes["Z"].spin.setValue(0.5)
    opened.read_until(lambda b: command(vx=300, vz=500) in b)
    # R = 0.3 / 0.5 = 0.6 m; L = 0.322 m: atan(0.322 / 0.6) = 28.2 degrees
    assert "Steering 28.2° left, turning radius 0.60 m" in label.text()
    assert "limit" not in label.text()
    panel.axes["Z"].spin.setValue(1.0)  # R = 0.3 m would need 47 degrees
    assert "clamps the wheels to 30°, a 0.56 m radius, turning at 0.54 rad/s" in label.text()
    panel.axes["X"].spin.setValue(0.0)
    opened.read_until(lambda b: command(vz=1000) in b)
    assert "does nothing on an Ackermann chassis" in label.text()
    panel.stop()
    settles_at_zero(opened)


def test_the_hint_explains_the_boot_gate_and_flag_stop(qtbot, window, opened):
    hint = window.panel.hint_label
    assert "12 s" in hint.text()
    window.panel.set_flag_stop(1)
    assert "flag_stop = 1" in hint.text() and "below 20 V" in hint.text()
    assert "e-stop" in hint.text() and "self-check" in hint.text()
    window.panel.set_flag_stop(0)
    assert "motors are enabled" in hint.text()


def test_the_chassis_and_the_limits_are_remembered(qtbot, controller, settings):
    first = DrivePanel(controller, settings)
    qtbot.addWidget(first)
    first.model_combo.setCurrentIndex(first.model_combo.findData("omni"))
    first.max_linear.setValue(0.5)
    first.max_angular.setValue(2.0)
    first.key_speed.setValue(50)
    second = DrivePanel(controller, settings)
    qtbot.addWidget(second)
    assert second.model.chassis == "omni"
    assert second.model.limits.linear == 0.5 and second.model.limits.angular == 2.0
    assert second.key_speed.value() == 50 and second.hold_to_drive and not second.armed


def test_bad_stored_settings_fall_back_to_safe_defaults(qtbot, controller, settings):
    settings.setValue("drivePanel/model", "tank")
    settings.setValue("drivePanel/maxLinear", "fast")
    settings.setValue("drivePanel/maxAngular", 99)
    panel = DrivePanel(controller, settings)
    qtbot.addWidget(panel)
    assert panel.model.chassis == "diff"
    assert panel.model.limits.linear == 0.3 and panel.model.limits.angular == 3.5


def test_key_widgets_carry_their_object_names(panel):
    for name in ("driveXSlider", "driveYSlider", "driveZSlider", "driveXSpin", "driveYSpin",
                 "driveZSpin", "armCheck", "holdCheck", "stopButton", "modelCombo", "maxLinear",
                 "maxAngular", "frameLabel", "hintLabel", "ackermannLabel", "keySpeed"):
        assert panel.findChild(QWidget, name) is not None, name


def test_hiding_the_panel_stops_and_disarms(qtbot, window, opened):
    # e.g. the window switches to another tab: nobody can see what is being sent.
    window.panel.hold_check.setChecked(False)
    window.panel.axes["X"].spin.setValue(0.2)
    opened.read_until(lambda b: command(vx=200) in b)
    window.panel.hide()
    assert not window.panel.armed
    settles_at_zero(opened)


@pytest.mark.parametrize("key", [Qt.Key.Key_Space, Qt.Key.Key_Escape])
def test_disarmed_space_and_esc_still_send_zero_without_watching_every_event(
        qtbot, window, opened, key):
    window.panel.arm_check.click()  # disarm
    assert not window.panel.armed
    assert not window.panel._filtering  # no Python call on every event while disarmed
    opened.read_for(0.3)
    qtbot.keyClick(window.panel.stop_button, key)
    assert opened.read_until(lambda b: STOP_COMMAND in b).endswith(STOP_COMMAND)


def x11_repeat_pair(window, key: Qt.Key, text: str, flagged: bool) -> None:
    """What X11 delivers about every 33 ms while a key is held with auto-repeat on: a release
    and a press together, which Qt flags as auto-repeat most of the time, not always."""
    for kind in (QEvent.Type.KeyRelease, QEvent.Type.KeyPress):
        QApplication.sendEvent(window, QKeyEvent(kind, key, Qt.KeyboardModifier.NoModifier,
                                                 text, flagged))
        # The press may come in a later turn of the event loop than its release (when Qt
        # did not see it queued, it did not flag the pair): whatever is due now runs first.
        QApplication.processEvents()


@pytest.mark.parametrize("flagged", [False, True], ids=["unflagged", "flagged"])
@pytest.mark.parametrize("chassis, keys, expected", [
    ("diff", ((Qt.Key.Key_W, "w"),), command(vx=300)),
    ("mec", ((Qt.Key.Key_W, "w"), (Qt.Key.Key_E, "e")), command(vx=300, vy=-300)),
], ids=["W", "W+E"])
def test_a_key_held_under_x11_auto_repeat_sends_no_zero_until_its_real_release(
        qtbot, window, opened, monkeypatch, flagged, chassis, keys, expected):
    panel = window.panel
    panel.model_combo.setCurrentIndex(panel.model_combo.findData(chassis))
    handed = []  # every command the panel hands to the link, in order
    controller = panel.controller
    set_command, stop_motion = controller.set_command, controller.stop_motion
    monkeypatch.setattr(controller, "set_command",
                        lambda *a: handed.append(a) or set_command(*a))
    monkeypatch.setattr(controller, "stop_motion",
                        lambda *a, **k: handed.append("zero") or stop_motion(*a, **k))
    for key, text in keys:
        QApplication.sendEvent(window, QKeyEvent(QEvent.Type.KeyPress, key,
                                                 Qt.KeyboardModifier.NoModifier, text))
    key, text = keys[-1]  # X11 repeats the key pressed last
    for i in range(8):
        x11_repeat_pair(window, key, text, flagged)
        # the event loop runs (and the debounce could fire) until the next frame is out
        qtbot.waitUntil(lambda: opened.read_for(0.005) is not None
                        and opened.received.count(expected) >= i + 1, timeout=2000)
    assert "zero" not in handed
    assert len(handed) == len(keys)  # one command per real press, none for the repeats
    assert STOP_COMMAND not in opened.received
    received = bytes(opened.received)  # (W may go out alone before E is pressed)
    assert set(frames(received[received.index(expected):])) == {expected}
    for key, text in reversed(keys):  # the real releases
        QApplication.sendEvent(window, QKeyEvent(QEvent.Type.KeyRelease, key,
                                                 Qt.KeyboardModifier.NoModifier, text))
    qtbot.waitUntil(lambda: "zero" in handed, timeout=1000)
    assert panel.velocity.is_zero and not panel.held_keys
    settles_at_zero(opened)


def test_the_stop_button_stays_put_whatever_the_ackermann_preview_says(qtbot, window, opened):
    panel = window.panel
    window.resize(360, 700)  # a narrow dock: the warnings wrap to several lines

    def stop_top() -> int:
        QApplication.processEvents()  # the layout settles
        return panel.stop_button.mapTo(window, panel.stop_button.rect().topLeft()).y()

    on_diff = stop_top()
    panel.model_combo.setCurrentIndex(panel.model_combo.findData("akm"))
    panel.hold_check.setChecked(False)
    panel.axes["X"].spin.setValue(0.3)
    tops = {"diff": on_diff, "akm straight": stop_top()}
    panel.axes["Z"].spin.setValue(1.0)
    assert panel.model.preview().clamped
    tops["clamped"] = stop_top()
    panel.axes["X"].spin.setValue(0.0)
    assert panel.model.preview().pure_rotation
    tops["pure rotation"] = stop_top()
    assert len(set(tops.values())) == 1, tops
    panel.stop()
    settles_at_zero(opened)


def test_unarmed_sliders_look_disabled(qtbot, window, opened):
    from PySide6.QtGui import QColor

    def contrast(widget) -> float:
        QApplication.processEvents()
        image = widget.grab().toImage()
        values = [QColor(image.pixel(x, y)).lightnessF()
                  for x in range(0, image.width(), 2) for y in range(image.height())]
        return max(values) - min(values)

    slider = window.panel.axes["X"].slider
    armed = contrast(slider)
    window.panel.arm_check.click()  # disarm
    assert not slider.isEnabled()
    assert contrast(slider) < 0.6 * armed  # faded, not the live handle on a grey groove
    assert not window.panel.axes["X"].label.isEnabled()
