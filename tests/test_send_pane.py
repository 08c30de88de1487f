"""The send pane as a person uses it: type, see the exact bytes, send once or every N ms, reuse
history and quick-sends.  Expected bytes come from tests/wire.py, never from the encoder."""
from __future__ import annotations

import time

import pytest
from PySide6.QtCore import QSettings, Qt
from PySide6.QtGui import QAction
from PySide6.QtWidgets import QCheckBox, QLabel, QLineEdit, QPushButton
from wire import MANUAL_COMMAND, STOP_COMMAND, VX02_VZ05_COMMAND, command

from assistant.protocol.compose import LineEnding, SendEntry, SendMode
from assistant.ui.send_pane import HISTORY_LIMIT, SendPane

MANUAL_BODY = "7B 00 00 00 64 00 00 00 00"


def make_settings(tmp_path) -> QSettings:
    return QSettings(str(tmp_path / "assistant.ini"), QSettings.Format.IniFormat)


@pytest.fixture
def pane(qtbot, tmp_path):
    p = SendPane(make_settings(tmp_path))
    qtbot.addWidget(p)
    p.set_link_open(True)
    return p


@pytest.fixture
def sent(pane):
    """Every payload the pane asks to send, with the time it asked."""
    got: list[tuple[float, bytes]] = []
    pane.send_requested.connect(lambda data: got.append((time.monotonic(), data)))
    return got


def box(pane) -> QLineEdit:
    return pane.findChild(QLineEdit, "hexInput")


def send_button(pane) -> QPushButton:
    return pane.findChild(QPushButton, "sendButton")


def quick_action(pane, object_name: str) -> QAction:
    action = pane.findChild(QAction, object_name)
    assert action is not None, object_name
    return action


def type_into(qtbot, pane, text: str) -> None:
    box(pane).clear()
    qtbot.keyClicks(box(pane), text)


# -- what the person sees -------------------------------------------------------------------

def test_typing_the_manuals_nine_bytes_previews_the_whole_frame(qtbot, pane):
    type_into(qtbot, pane, MANUAL_BODY)
    preview = pane.findChild(QLabel, "preview").text()
    assert preview.startswith("7B 00 00 00 64 00 00 00 00 ")
    assert ">1F</b>" in preview and ">7D</b>" in preview  # the added bytes stand out
    assert "BCC 0x1F and tail 7D appended" in preview
    assert pane.findChild(QLabel, "meaning").text().startswith(
        "vx 0.100 m/s, vy 0.000 m/s, vz 0.000 rad/s")
    assert send_button(pane).isEnabled()
    assert not pane.findChild(QLabel, "errorLabel").isVisible()


def test_the_preview_follows_every_keystroke(qtbot, pane):
    type_into(qtbot, pane, MANUAL_BODY)
    assert pane.composition().data == MANUAL_COMMAND
    qtbot.keyClick(box(pane), Qt.Key.Key_Backspace)  # "... 00 0": odd digits now
    assert pane.composition() is None
    qtbot.keyClicks(box(pane), "0")
    assert pane.composition().data == MANUAL_COMMAND


def test_an_invalid_entry_is_shown_inline_and_cannot_be_sent(qtbot, pane, sent):
    pane.show()
    type_into(qtbot, pane, "7B 00 00 00 6G 00 00 00 00")
    error = pane.findChild(QLabel, "errorLabel")
    assert error.isVisible()
    assert error.text() == "'G' at column 14 is not a hex digit"
    assert "underline" in pane.findChild(QLabel, "preview").text()
    assert ">G</span>" in pane.findChild(QLabel, "preview").text()  # the culprit, marked
    assert not send_button(pane).isEnabled()
    with qtbot.assertNotEmitted(pane.send_requested):
        qtbot.keyClick(box(pane), Qt.Key.Key_Return)
    assert not pane.send()
    assert sent == []


def test_a_wrong_length_is_an_error_and_empty_is_not(qtbot, pane):
    pane.show()
    type_into(qtbot, pane, "7B 00 00")
    assert "you typed 3" in pane.findChild(QLabel, "errorLabel").text()
    box(pane).clear()
    assert not pane.findChild(QLabel, "errorLabel").isVisible()
    assert "nothing to send" in pane.findChild(QLabel, "preview").text()
    assert not send_button(pane).isEnabled()


# -- sending --------------------------------------------------------------------------------

def test_enter_sends_exactly_the_frame_once(qtbot, pane, sent):
    type_into(qtbot, pane, MANUAL_BODY)
    with qtbot.waitSignal(pane.send_requested) as blocker:
        qtbot.keyClick(box(pane), Qt.Key.Key_Return)
    assert blocker.args == [bytes.fromhex("7B 00 00 00 64 00 00 00 00 1F 7D")]
    assert [data for _, data in sent] == [MANUAL_COMMAND]


def test_the_send_button_sends_once(qtbot, pane, sent):
    type_into(qtbot, pane, "7b,00,00,00,c8,00,00,01,f4")
    qtbot.mouseClick(send_button(pane), Qt.MouseButton.LeftButton)
    assert [data for _, data in sent] == [VX02_VZ05_COMMAND]


def test_text_goes_out_encoded_with_its_line_ending(qtbot, pane, sent):
    pane.set_entry(SendEntry(SendMode.TEXT, "你好", LineEnding.CRLF, "gbk"))
    assert pane.findChild(QLineEdit, "hexInput").text() == "你好"
    assert pane.send()
    assert [data for _, data in sent] == [b"\xc4\xe3\xba\xc3\r\n"]


def test_raw_hex_goes_out_as_typed_even_when_it_is_no_frame(qtbot, pane, sent):
    pane.set_entry(SendEntry(SendMode.HEX, "7B 00 00 00 64 00 00 00 00 20 7D"))
    assert pane.send()
    assert [data for _, data in sent] == [command(vx=100, bcc_delta=0x3F)]


def test_a_closed_link_sends_nothing_and_says_why(qtbot, pane, sent):
    type_into(qtbot, pane, MANUAL_BODY)
    pane.set_link_open(False)
    assert not send_button(pane).isEnabled()
    assert "Open a port first" in send_button(pane).toolTip()
    assert not pane.findChild(QCheckBox, "repeatCheck").isEnabled()
    with qtbot.assertNotEmitted(pane.send_requested):
        qtbot.keyClick(box(pane), Qt.Key.Key_Return)
    assert sent == []
    pane.set_link_open(True)
    assert send_button(pane).isEnabled()


# -- send every N ms ------------------------------------------------------------------------

def start_repeat(qtbot, pane, interval_ms: int) -> None:
    """Tick "Send every" (which arms it) and press Send (which starts it)."""
    pane.findChild(type(pane.repeat_interval), "repeatInterval").setValue(interval_ms)
    pane.findChild(QCheckBox, "repeatCheck").setChecked(True)
    qtbot.mouseClick(send_button(pane), Qt.MouseButton.LeftButton)


def test_send_every_repeats_at_roughly_the_interval(qtbot, pane, sent):
    type_into(qtbot, pane, MANUAL_BODY)
    start_repeat(qtbot, pane, 20)
    qtbot.waitUntil(lambda: len(sent) >= 6, timeout=10000)
    assert {data for _, data in sent} == {MANUAL_COMMAND}
    gaps = [b[0] - a[0] for a, b in zip(sent, sent[1:])]
    mean = sum(gaps[1:]) / len(gaps[1:])  # the first one goes out at once
    # never faster than asked; the upper bound leaves a loaded machine its late timers
    assert 0.015 <= mean <= 0.5, gaps
    pane.findChild(QCheckBox, "repeatCheck").setChecked(False)
    with qtbot.assertNotEmitted(pane.send_requested, wait=80):
        pass


def test_send_every_stops_and_unchecks_when_the_entry_turns_invalid(qtbot, pane, sent):
    type_into(qtbot, pane, MANUAL_BODY)
    start_repeat(qtbot, pane, 10)
    qtbot.waitUntil(lambda: len(sent) >= 3, timeout=3000)
    qtbot.keyClicks(box(pane), "G")
    check = pane.findChild(QCheckBox, "repeatCheck")
    assert not check.isChecked()
    assert "not valid" in pane.findChild(QLabel, "sendStatus").text()
    with qtbot.assertNotEmitted(pane.send_requested, wait=60):
        pass


def test_send_every_stops_when_the_link_closes(qtbot, pane, sent):
    type_into(qtbot, pane, MANUAL_BODY)
    start_repeat(qtbot, pane, 10)
    qtbot.waitUntil(lambda: len(sent) >= 3, timeout=3000)
    pane.set_link_open(False)
    pane.set_link_open(False)  # the window repeats it on every status change
    assert not pane.findChild(QCheckBox, "repeatCheck").isChecked()
    assert "link closed" in pane.findChild(QLabel, "sendStatus").text()
    with qtbot.assertNotEmitted(pane.send_requested, wait=60):
        pass
    pane.set_link_open(True)  # reopening does not resume: the robot must not start by itself
    with qtbot.assertNotEmitted(pane.send_requested, wait=40):
        pass


def test_send_every_sends_the_entry_as_it_is_now(qtbot, pane, sent):
    type_into(qtbot, pane, MANUAL_BODY)
    start_repeat(qtbot, pane, 10)
    qtbot.waitUntil(lambda: len(sent) >= 2, timeout=3000)
    pane.set_entry(SendEntry(SendMode.FRAME, "7B 00 00 00 00 00 00 00 00"))
    n = len(sent)
    qtbot.waitUntil(lambda: len(sent) >= n + 2, timeout=3000)
    assert sent[-1][1] == STOP_COMMAND
    pane.findChild(QCheckBox, "repeatCheck").setChecked(False)


def test_the_interval_cannot_go_below_10_ms(pane):
    spin = pane.findChild(type(pane.repeat_interval), "repeatInterval")
    spin.setValue(1)
    assert spin.value() == 10


# -- history --------------------------------------------------------------------------------

def test_history_keeps_distinct_payloads_most_recent_first(qtbot, pane):
    for body in (MANUAL_BODY, "7B 00 00 00 00 00 00 00 00", MANUAL_BODY):
        pane.set_entry(SendEntry(SendMode.FRAME, body))
        pane.send()
    pane.set_entry(SendEntry(SendMode.HEX, "7B 00 00 00 64 00 00 00 00 1F 7D"))  # same bytes
    pane.send()
    combo = pane.history_combo
    assert combo.objectName() == "historyCombo"
    assert [combo.itemText(i) for i in range(combo.count())] == [
        "7B 00 00 00 64 00 00 00 00 1F 7D", "7B 00 00 00 00 00 00 00 00 7B 7D"]
    assert pane.history()[0].mode is SendMode.HEX


def test_history_is_capped(qtbot, pane):
    for vx in range(HISTORY_LIMIT + 5):
        pane.set_entry(SendEntry(SendMode.HEX, command(vx=vx).hex(" ")))
        pane.send()
    assert len(pane.history()) == HISTORY_LIMIT
    assert pane.history()[0].text == command(vx=HISTORY_LIMIT + 4).hex(" ")


def test_picking_history_fills_the_box_in_its_mode(qtbot, pane, sent):
    pane.set_entry(SendEntry(SendMode.TEXT, "你好", LineEnding.CRLF, "gbk"))
    pane.send()
    pane.set_entry(SendEntry(SendMode.FRAME, MANUAL_BODY))
    pane.send()
    pane.history_combo.activated.emit(1)  # the text entry
    assert pane.entry() == SendEntry(SendMode.TEXT, "你好", LineEnding.CRLF, "gbk")
    assert pane.history_combo.currentIndex() == -1  # ready to be picked again
    pane.send()
    assert sent[-1][1] == b"\xc4\xe3\xba\xc3\r\n"


def test_history_survives_a_new_pane(qtbot, tmp_path):
    first = SendPane(make_settings(tmp_path))
    qtbot.addWidget(first)
    first.set_link_open(True)
    first.set_entry(SendEntry(SendMode.FRAME, MANUAL_BODY))
    first.send()
    second = SendPane(make_settings(tmp_path))
    qtbot.addWidget(second)
    assert second.history() == [SendEntry(SendMode.FRAME, MANUAL_BODY)]


# -- quick sends ----------------------------------------------------------------------------

def test_the_stop_preset_sends_the_stop_frame_at_once(qtbot, pane, sent):
    pane.show()
    type_into(qtbot, pane, "7B 7G")  # whatever is in the box does not matter
    button = pane.quick_bar.widgetForAction(quick_action(pane, "quickSendStop"))
    qtbot.mouseClick(button, Qt.MouseButton.LeftButton)
    assert [data for _, data in sent] == [STOP_COMMAND]
    quick_action(pane, "quickSendManualExample").trigger()
    assert sent[-1][1] == MANUAL_COMMAND


def test_a_preset_with_the_link_closed_sends_nothing(qtbot, pane, sent):
    pane.set_link_open(False)
    quick_action(pane, "quickSendStop").trigger()
    assert sent == []
    assert "Open a port first" in pane.findChild(QLabel, "sendStatus").text()


def test_saved_quick_sends_survive_a_new_pane_and_can_be_removed(qtbot, tmp_path):
    first = SendPane(make_settings(tmp_path))
    qtbot.addWidget(first)
    first.set_entry(SendEntry(SendMode.FRAME, "7B 00 00 00 C8 00 00 01 F4"))
    assert first.save_quick_send("forward + turn")
    first.set_entry(SendEntry(SendMode.TEXT, "hello", LineEnding.LF))
    assert first.save_quick_send("greet")
    first.set_entry(SendEntry(SendMode.FRAME, "7B 00"))
    assert not first.save_quick_send("broken")  # an invalid entry cannot be saved

    second = SendPane(make_settings(tmp_path))
    qtbot.addWidget(second)
    second.set_link_open(True)
    got = []
    second.send_requested.connect(got.append)
    quick_action(second, "quickSend:forward + turn").trigger()
    quick_action(second, "quickSend:greet").trigger()
    assert got == [VX02_VZ05_COMMAND, b"hello\n"]

    # the context menu's Remove
    button = second.quick_bar.widgetForAction(quick_action(second, "quickSend:greet"))
    button.findChild(QAction, "removeQuickSend").trigger()
    assert [name for name, _ in second.quick_sends()][2:] == ["forward + turn"]
    assert [a.text() for a in second.quick_bar.actions() if not a.isSeparator()] == [
        "Stop", "vx 100 mm/s (manual example)", "forward + turn"]

    third = SendPane(make_settings(tmp_path))
    qtbot.addWidget(third)
    assert [name for name, _ in third.quick_sends()] == [
        "Stop", "vx 100 mm/s (manual example)", "forward + turn"]


def test_saving_under_a_used_name_replaces_it(qtbot, pane, sent):
    pane.set_entry(SendEntry(SendMode.FRAME, MANUAL_BODY))
    pane.save_quick_send("go")
    pane.set_entry(SendEntry(SendMode.FRAME, "7B 00 00 00 C8 00 00 01 F4"))
    pane.save_quick_send("go")
    assert [n for n, _ in pane.quick_sends()].count("go") == 1
    pane.quick_send("go")
    assert sent[-1][1] == VX02_VZ05_COMMAND


def test_a_mangled_settings_file_is_skipped_not_fatal(qtbot, tmp_path):
    s = make_settings(tmp_path)
    s.beginGroup("sendPane")
    s.beginWriteArray("quickSends", 2)
    s.setArrayIndex(0)
    for k, v in {"name": "odd", "mode": "morse", "text": "..."}.items():
        s.setValue(k, v)
    s.setArrayIndex(1)
    for k, v in {"name": "ok", "mode": "frame", "text": MANUAL_BODY}.items():
        s.setValue(k, v)
    s.endArray()
    s.endGroup()
    p = SendPane(s)
    qtbot.addWidget(p)
    assert [n for n, _ in p.quick_sends()][2:] == ["ok"]


# -- the box's repeat and a macro's share one timer -------------------------------------------

def test_unticking_send_every_leaves_a_running_macros_repeat_alone(qtbot, pane, sent):
    from assistant.session.macros import Macro
    pane.save_macro(Macro("turn", SendEntry(SendMode.FRAME, "7B 00 00 00 C8 00 00 01 F4"), 30))
    type_into(qtbot, pane, MANUAL_BODY)
    pane.send_macro("turn")
    pane.repeat_check.setChecked(True)  # armed while the macro runs
    pane.repeat_interval.setValue(500)  # the box's interval, not the macro's
    pane.repeat_check.setChecked(False)
    # it was: the timer stopped while the macro's button stayed pressed in, "repeating"
    assert pane.repeating_macro() == "turn" and pane._repeat.isActive()
    assert pane._repeat.interval() == 30
    assert quick_action(pane, "quickSend:turn").isChecked()
    qtbot.waitUntil(lambda: len(sent) >= 3, timeout=5000)
    assert {data for _, data in sent} == {VX02_VZ05_COMMAND}
    pane.send_macro("turn")  # its second click ends it
    assert not pane._repeat.isActive() and not quick_action(pane, "quickSend:turn").isChecked()


def test_the_boxs_repeat_taking_over_from_a_macro_stays_ticked_so_unticking_ends_it(qtbot,
                                                                                    pane):
    from assistant.session.macros import Macro
    pane.save_macro(Macro("turn", SendEntry(SendMode.FRAME, "7B 00 00 00 C8 00 00 01 F4"), 30))
    type_into(qtbot, pane, MANUAL_BODY)
    pane.send_macro("turn")
    pane.repeat_check.setChecked(True)
    pane.send()  # the box's repeat takes the timer over
    assert pane.repeating_macro() is None and pane._repeat.isActive()
    assert pane.repeat_check.isChecked()  # it was unticked: unticking could not end the repeat
    pane.repeat_check.setChecked(False)
    assert not pane._repeat.isActive() and not pane.outgoing.busy
