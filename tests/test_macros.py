"""Macros (issue 21.4): quick-send buttons of the user's own (a name, a frame, hex or text,
an optional repeat), saved from the send box, edited, renamed, moved and removed, kept with
the settings; a repeating one is a stream like the box's "Send every": Space ends it and
zero is last on the wire (a real pty peer)."""
from __future__ import annotations

import os

import pytest
from PySide6.QtCore import QSettings, Qt
from PySide6.QtGui import QAction
from wire import MANUAL_COMMAND, STOP_COMMAND

from assistant.protocol.compose import LineEnding, SendEntry, SendMode
from assistant.session.macros import (Macro, MacroError, load_macros, moved, put, removed,
                                      renamed)

MANUAL_BODY = "7B 00 00 00 64 00 00 00 00"


# -- the rules -------------------------------------------------------------------------------

def test_a_frame_macro_gets_its_bcc_as_the_send_box_adds_it_and_round_trips():
    m = Macro("forward", SendEntry(SendMode.FRAME, MANUAL_BODY), 50)
    assert m.composition().data == MANUAL_COMMAND
    assert Macro.from_dict(m.to_dict()) == m
    text = Macro("hi", SendEntry(SendMode.TEXT, "hello", LineEnding.CRLF, "gbk"))
    assert Macro.from_dict(text.to_dict()) == text and text.composition().data == b"hello\r\n"


def test_a_macro_needs_a_name_and_a_period_of_0_or_10_ms_to_an_hour():
    entry = SendEntry(SendMode.HEX, "01")
    for name, period in (("", 0), ("  ", 0), ("a\nb", 0), ("x" * 41, 0), ("ok", 5),
                         ("ok", 3_600_001), ("ok", -10)):
        with pytest.raises(MacroError):
            Macro(name, entry, period)
    assert Macro("  ok ", entry, 10).name == "ok"


def test_names_stay_unique_and_the_order_is_the_users():
    a, b, c = (Macro(n, SendEntry(SendMode.HEX, "01")) for n in "abc")
    macros = put(put(put([], a), b), c)
    assert [m.name for m in moved(macros, "c", -1)] == ["a", "c", "b"]
    assert [m.name for m in moved(macros, "a", -1)] == ["a", "b", "c"]  # kept within the list
    assert [m.name for m in renamed(macros, "b", "B")] == ["a", "B", "c"]
    with pytest.raises(MacroError):
        renamed(macros, "b", "c")
    edited = put(macros, Macro("b2", SendEntry(SendMode.HEX, "02")), replacing="b")
    assert [m.name for m in edited] == ["a", "b2", "c"]
    assert [m.name for m in removed(macros, "a")] == ["b", "c"]


def test_rows_saved_before_macros_had_a_period_load_as_macros_sent_once():
    rows = [{"name": "old", "mode": "hex", "text": "01 02"},
            {"name": "bad", "mode": "frame", "text": "7B 00"},  # does not compose: dropped
            {"name": "old", "mode": "hex", "text": "03"},  # a second of the same name
            {"name": "rep", "mode": "hex", "text": "04", "period_ms": "250"}]
    assert [(m.name, m.period_ms) for m in load_macros(rows)] == [("old", 0), ("rep", 250)]


# -- the pane --------------------------------------------------------------------------------

@pytest.fixture
def settings(tmp_path):
    return QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)


def make_pane(qtbot, settings):
    from assistant.ui.send_pane import SendPane
    pane = SendPane(settings)
    qtbot.addWidget(pane)
    return pane


def action(pane, name: str) -> QAction:
    return next(a for a in pane.quick_bar.actions() if a.objectName() == name)


def menu_item(pane, macro: str, key: str) -> QAction:
    return pane.quick_bar.widgetForAction(action(pane, f"quickSend:{macro}")).findChild(QAction,
                                                                                          key)


def test_save_as_macro_edit_rename_move_and_remove_are_kept_with_the_settings(qtbot, settings):
    pane = make_pane(qtbot, settings)
    pane.input.setText(MANUAL_BODY)
    qtbot.mouseClick(pane.save_button, Qt.MouseButton.LeftButton)  # Save as macro…
    dialog = pane.macro_dialog
    assert dialog.bytes_label.text() == "7B 00 00 00 64 00 00 00 00 1F 7D"  # with its BCC
    dialog.name_edit.setText("forward")
    dialog.period.setValue(100)
    dialog.accept()
    pane.input.setText("AA BB")
    pane.mode_combo.setCurrentIndex(pane.mode_combo.findData(SendMode.HEX))
    assert pane.save_quick_send("ping")
    assert [(m.name, m.period_ms) for m in pane.macros()] == [("forward", 100), ("ping", 0)]
    assert action(pane, "quickSend:forward").isCheckable()  # pressed in while it repeats

    menu_item(pane, "ping", "editMacro").trigger()
    dialog = pane.macro_dialog
    assert dialog.text_edit.text() == "AA BB"
    dialog.text_edit.setText("AA BB CC")
    dialog.name_edit.setText("ping3")
    dialog.accept()
    menu_item(pane, "ping3", "moveMacroLeft").trigger()
    pane.rename_macro("forward", "go")
    assert [m.name for m in pane.macros()] == ["ping3", "go"]
    assert pane.macros()[0].entry == SendEntry(SendMode.HEX, "AA BB CC")

    again = make_pane(qtbot, settings)  # read back from the settings
    assert again.macros() == pane.macros()
    menu_item(again, "ping3", "removeQuickSend").trigger()
    assert [m.name for m in make_pane(qtbot, settings).macros()] == ["go"]


def test_an_edit_to_a_name_another_macro_has_is_refused_in_the_dialog(qtbot, settings):
    pane = make_pane(qtbot, settings)
    pane.input.setText("01")
    pane.mode_combo.setCurrentIndex(pane.mode_combo.findData(SendMode.HEX))
    pane.save_quick_send("one")
    pane.save_quick_send("two")
    menu_item(pane, "two", "editMacro").trigger()
    pane.macro_dialog.name_edit.setText("one")
    pane.macro_dialog.accept()  # put() refuses it: said on the status line, nothing changed
    assert [m.name for m in pane.macros()] == ["one", "two"]
    assert "exists already" in pane.status.text()
    pane.macro_dialog.mode_combo.setCurrentIndex(0)  # a frame of one byte: said in the dialog
    pane.macro_dialog.text_edit.setText("7B")
    pane.macro_dialog.result_macro = None
    pane.macro_dialog.accept()
    assert pane.macro_dialog.result_macro is None and pane.macro_dialog.error.text()


# -- on the wire -----------------------------------------------------------------------------

@pytest.fixture
def window(qtbot, settings):
    from assistant.ui.hotplug import PortWatcher
    from assistant.ui.main_window import MainWindow
    watcher = PortWatcher(scan=lambda: [], interval_ms=1000)
    w = MainWindow(settings, watcher=watcher)
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    yield w
    w.close()


@pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")
@pytest.mark.parametrize("key", [Qt.Key.Key_Space, Qt.Key.Key_Escape])
def test_space_ends_a_repeating_motion_macro_and_zero_is_last_on_the_wire(qtbot, window, peer,
                                                                         key):
    from test_stop_everything import Wire, settled_at_zero

    from assistant.link import LineSettings, LinkState
    pane = window.send_pane
    pane.save_macro(Macro("forward", SendEntry(SendMode.FRAME, MANUAL_BODY), 50))
    window.open_port(LineSettings(peer.path), False)
    qtbot.waitUntil(lambda: window.controller.status is not None
                    and window.controller.status.state == LinkState.OPEN, timeout=5000)
    wire = Wire(peer)
    button = pane.quick_bar.widgetForAction(action(pane, "quickSend:forward"))
    qtbot.mouseClick(button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: wire.count(MANUAL_COMMAND) >= 3, timeout=5000)
    assert pane.repeating_macro() == "forward" and action(pane, "quickSend:forward").isChecked()
    assert window.drive_panel.frame_state.text().startswith(
        "sending 7B 00 00 00 64 00 00 00 00 1F 7D every 50 ms")
    since = len(wire.pump())
    button.setFocus()  # the worst place for Space: a button it would press
    qtbot.keyClick(button, key)
    after = settled_at_zero(qtbot, wire, since)
    assert STOP_COMMAND in after
    assert pane.repeating_macro() is None and not pane._repeat.isActive()
    assert not action(pane, "quickSend:forward").isChecked()
    assert not window.outgoing.busy
    assert window.drive_panel.frame_state.text() == "stopped"
    qtbot.wait(200)  # and it stays stopped: no tick after the zero
    tail = wire.pump()[since:]
    assert tail[tail.index(STOP_COMMAND):].count(MANUAL_COMMAND) == 0


@pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")
def test_a_second_click_ends_the_macros_repeat_and_the_box_repeat_takes_the_timer_over(
        qtbot, window, peer):
    from test_stop_everything import Wire

    from assistant.link import LineSettings, LinkState
    pane = window.send_pane
    pane.save_macro(Macro("ping", SendEntry(SendMode.HEX, "A5"), 20))
    window.open_port(LineSettings(peer.path), False)
    qtbot.waitUntil(lambda: window.controller.status is not None
                    and window.controller.status.state == LinkState.OPEN, timeout=5000)
    wire = Wire(peer)
    action(pane, "quickSend:ping").trigger()
    qtbot.waitUntil(lambda: wire.count(b"\xa5") >= 3, timeout=5000)
    action(pane, "quickSend:ping").trigger()  # clicked again: stopped
    assert pane.repeating_macro() is None and not window.outgoing.busy
    action(pane, "quickSend:ping").trigger()
    pane.input.setText("5A")
    pane.mode_combo.setCurrentIndex(pane.mode_combo.findData(SendMode.HEX))
    pane.repeat_check.setChecked(True)
    pane.send()  # the box's repeat: the macro's ends, one stream at a time
    assert pane.repeating_macro() is None and pane._repeat.isActive()
    count = wire.count(b"\xa5")
    qtbot.waitUntil(lambda: wire.count(b"\x5a") >= 3, timeout=5000)
    assert wire.count(b"\xa5") == count
    pane.repeat_check.setChecked(False)


@pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")
def test_loading_a_session_while_a_macro_streams_stops_it_with_zero_last(qtbot, window, peer):
    from test_stop_everything import Wire, settled_at_zero

    from assistant.link import LineSettings, LinkState
    pane = window.send_pane
    window.sessions.save("empty")
    pane.save_macro(Macro("forward", SendEntry(SendMode.FRAME, MANUAL_BODY), 50))
    window.open_port(LineSettings(peer.path), False)
    qtbot.waitUntil(lambda: window.controller.status is not None
                    and window.controller.status.state == LinkState.OPEN, timeout=5000)
    wire = Wire(peer)
    pane.send_macro("forward")
    qtbot.waitUntil(lambda: wire.count(MANUAL_COMMAND) >= 3, timeout=5000)
    since = len(wire.pump())
    assert window.sessions.load("empty")  # its macros: none
    settled_at_zero(qtbot, wire, since)
    assert pane.macros() == [] and not window.outgoing.busy
