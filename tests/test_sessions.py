"""Sessions (issue 21.4): a named set-up (port, baud, line settings, chassis model, limits,
command rate, preamble, send history, macros) saved, loaded, renamed and deleted, kept with
the settings, the last one used back at start, and ``--session NAME`` on the command line."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from PySide6.QtCore import QSettings

from assistant.protocol.compose import SendEntry, SendMode
from assistant.session.macros import Macro
from assistant.session.profiles import (BOOK_KEY, MemoryStore, Profile, ProfileBook,
                                        ProfileError)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


# -- the book --------------------------------------------------------------------------------

def test_save_load_rename_delete_and_the_last_used_survive_a_new_book():
    store = MemoryStore()
    book = ProfileBook(store)
    a = Profile(port={"url": "/dev/ttyUSB0", "baud": 230400, "parity": "even"}, model="mec",
                max_linear=0.5, command_rate_hz=50, preamble=True,
                history=[{"mode": "hex", "text": "01"}],
                macros=[Macro("go", SendEntry(SendMode.FRAME, "7B 00 00 00 64 00 00 00 00"),
                              100).to_dict()])
    book.save("robot A", a)
    book.save("小车 B", Profile(port={"url": "COM7"}))
    json.loads(store[BOOK_KEY])  # one JSON text
    again = ProfileBook(store)
    assert again.names() == ["robot A", "小车 B"] and again.last_used == "小车 B"
    assert again.get("robot A") == a
    assert again.use("robot A") == a and ProfileBook(store).last_used == "robot A"
    again.rename("robot A", "robot C")
    assert ProfileBook(store).names() == ["robot C", "小车 B"]  # in its place
    assert ProfileBook(store).last_used == "robot C"
    with pytest.raises(ProfileError, match="exists already"):
        again.rename("robot C", "小车 B")
    again.delete("robot C")
    assert ProfileBook(store).names() == ["小车 B"] and ProfileBook(store).last_used is None
    with pytest.raises(ProfileError) as e:
        again.get("robot C")
    assert str(e.value) == "no session named 'robot C' (saved: 小车 B)"


def test_a_name_must_be_one_line_and_a_damaged_book_is_set_aside_not_fatal():
    book = ProfileBook(MemoryStore())
    for bad in ("", "   ", "a\tb", "x" * 65):
        with pytest.raises(ProfileError):
            book.save(bad, Profile())
    store = MemoryStore({BOOK_KEY: '{"sessions": {"x": {"port": 5}}}'})
    damaged = ProfileBook(store)
    assert damaged.names() == [] and "could not be read" in damaged.problem
    assert store[BOOK_KEY + ".unreadable"]  # kept for whoever wants it back
    with pytest.raises(ValueError):
        Profile.from_dict({"max_linear": "fast"})
    assert Profile.from_dict({"model": "diff", "future": 1}).model == "diff"  # a newer version's key


# -- the window ------------------------------------------------------------------------------

@pytest.fixture
def settings(tmp_path):
    return QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)


def make_window(qtbot, settings):
    from assistant.ui.hotplug import PortWatcher
    from assistant.ui.main_window import MainWindow
    w = MainWindow(settings, watcher=PortWatcher(scan=lambda: [], interval_ms=1000))
    qtbot.addWidget(w)
    return w


def set_up(w, url, baud, parity, model, linear, rate, preamble, hex_text, macro):
    w.port_bar.select_url(url)
    w.port_bar.baud_combo.setEditText(str(baud))
    popup = w.port_bar.settings_popup
    popup.parity.setCurrentIndex(popup.parity.findData(parity))
    d = w.drive_panel
    d.model_combo.setCurrentIndex(d.model_combo.findData(model))
    d.max_linear.setValue(linear)
    d.command_rate.setValue(rate)
    d.preamble_check.setChecked(preamble)
    w.send_pane.set_history([SendEntry(SendMode.HEX, hex_text)])
    w.send_pane.set_macros([macro])


def shown(w):
    d, popup = w.drive_panel, w.port_bar.settings_popup
    ls = w.port_bar.line_settings()
    return (ls.url, ls.baud, popup.parity.currentData(), d.model_combo.currentData(),
            d.max_linear.value(), d.command_rate.value(), d.preamble_check.isChecked(),
            [e.text for e in w.send_pane.history()], w.send_pane.macros())


def test_a_session_round_trips_through_the_menu_and_comes_back_at_start(qtbot, settings):
    w = make_window(qtbot, settings)
    go = Macro("go", SendEntry(SendMode.FRAME, "7B 00 00 00 64 00 00 00 00"), 100)
    ping = Macro("ping", SendEntry(SendMode.HEX, "A5"))
    set_up(w, "sim://mec", 230400, "even", "mec", 0.8, 50, True, "01 02", go)
    assert w.sessions.save("bench") == "bench"
    a = shown(w)
    set_up(w, "sim://diff", 9600, "none", "akm", 0.3, 20, False, "03", ping)
    w.sessions.save("field")
    b = shown(w)
    assert a != b
    w.sessions.session_actions["bench"].trigger()  # File → Sessions → bench
    assert shown(w) == a
    assert w.sessions.session_actions["bench"].isChecked()
    assert w.sessions.save_action.text() == "Save session “bench”"
    assert w.sessions.rename("bench", "bench 2") and "bench 2" in w.sessions.session_actions
    w.save_settings()
    w.close()
    settings.setValue("drivePanel/commandRateHz", 33)  # the window's own keys are not the session
    settings.setValue("port/url", "sim://akm")

    again = make_window(qtbot, settings)  # the last used, at start
    assert again.sessions.current == "bench 2" and shown(again) == a
    assert again.sessions.session_actions["bench 2"].isChecked()
    again.sessions.load("field")
    assert shown(again) == b
    assert again.sessions.delete("field")
    assert list(again.sessions.session_actions) == ["bench 2"]
    assert again.sessions.current is None and not again.sessions.delete_action.isEnabled()
    again.close()


def test_a_change_made_in_the_current_session_is_kept_in_it_at_close(qtbot, settings):
    w = make_window(qtbot, settings)
    w.sessions.save("bench")
    w.drive_panel.command_rate.setValue(37)
    w.save_settings()  # (as closing does)
    w.close()
    assert ProfileBook(settings).get("bench").command_rate_hz == 37


def test_the_sessions_menu_fits_in_both_languages(qtbot, settings):
    """The submenu adds no width to the window (its minimum stays within 1280×720)."""
    from assistant.ui.translation import Translations
    from PySide6.QtWidgets import QApplication
    w = make_window(qtbot, settings)
    w.sessions.save("a very long session name for the bench robot")
    translations = Translations(QApplication.instance())
    try:
        for lang in ("en", "zh"):
            translations.install(lang)
            QApplication.processEvents()
            size = w.minimumSizeHint().expandedTo(w.minimumSize())
            assert size.width() <= 1280 and size.height() <= 720, (lang, size)
            title = w.sessions.menu.title()
            assert title == ("&Sessions" if lang == "en" else "会话(&S)")
    finally:
        translations.install("en")
        w.close()


# -- the command line ------------------------------------------------------------------------

@pytest.fixture
def config(tmp_path):
    """A home for the window's settings that the command line reads (XDG on Linux)."""
    if sys.platform != "linux":
        pytest.skip("QSettings' native store is a file only on Linux")
    from assistant.app import APPLICATION, ORGANIZATION
    path = tmp_path / ORGANIZATION / f"{APPLICATION}.conf"
    path.parent.mkdir()
    store = QSettings(str(path), QSettings.Format.IniFormat)
    ProfileBook(store).save("sim", Profile(port={"url": "sim://diff", "baud": 115200,
                                                 "parity": "none"}, command_rate_hz=50))
    store.sync()
    return tmp_path


def cli(config, *argv):
    env = dict(os.environ, XDG_CONFIG_HOME=str(config), PYTHONPATH=ROOT,
               QT_QPA_PLATFORM="offscreen")
    return subprocess.run([sys.executable, "-m", "assistant", *argv], capture_output=True,
                          text=True, timeout=60, cwd=ROOT, env=env, stdin=subprocess.DEVNULL)


def test_monitor_and_send_take_the_port_and_the_rate_from_a_session(config):
    run = cli(config, "monitor", "--session", "sim", "--duration", "0.5")
    assert run.returncode == 0, run.stderr
    assert "open: sim://diff (115200 8N1)" in run.stderr
    run = cli(config, "send", "--session", "sim", "--duration", "0.2", "--vx", "0.1")
    assert run.returncode == 0, run.stderr
    assert " at 50 Hz " in run.stderr  # the session's command rate
    run = cli(config, "send", "--session", "sim", "--duration", "0.2", "--rate", "10")
    assert " at 10 Hz " in run.stderr  # what is given wins


def test_an_unknown_session_is_one_line_and_status_2_everywhere(config):
    for argv in (("monitor", "--session", "nope"), ("send", "--session", "nope"),
                 ("--session", "nope")):
        run = cli(config, *argv)
        assert run.returncode == 2, (argv, run.stderr)
        assert run.stderr.strip().splitlines()[-1] == \
            "wheeltec-assistant: error: no session named 'nope' (saved: sim)", argv
    run = cli(config, "monitor")
    assert run.returncode == 2 and "give a PORT, or --session NAME" in run.stderr


def test_the_cores_of_the_log_the_sessions_and_the_macros_import_without_qt():
    from test_qt_free import run_with_qt_blocked
    run = run_with_qt_blocked("""
import assistant.session.text_log, assistant.session.profiles, assistant.session.macros
assert not any(m.split('.')[0] in ('PySide6', 'shiboken6') for m in sys.modules)
print('qt-free')
""")
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "qt-free"


def test_the_window_opens_with_the_session_named_on_the_command_line(config):
    """``wheeltec-assistant --session NAME``: the window comes up with that session loaded
    (the event loop is replaced by a look at the window)."""
    from assistant.app import APPLICATION, ORGANIZATION
    store = QSettings(str(config / ORGANIZATION / f"{APPLICATION}.conf"), QSettings.Format.IniFormat)
    ProfileBook(store).save("other", Profile(port={"url": "sim://mec"}, command_rate_hz=30))
    store.sync()  # the last used is now "other"
    script = """
import sys
from PySide6.QtWidgets import QApplication
from assistant.ui.main_window import MainWindow
def look(self=None):
    w = next(x for x in QApplication.topLevelWidgets() if isinstance(x, MainWindow))
    print("SESSION", w.sessions.current, w.port_bar.line_settings().url,
          w.drive_panel.command_rate.value())
    return 0
QApplication.exec = look
from assistant.cli import main
sys.exit(main(["--session", "sim"]))
"""
    env = dict(os.environ, XDG_CONFIG_HOME=str(config), PYTHONPATH=ROOT,
               QT_QPA_PLATFORM="offscreen")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=60, cwd=ROOT, env=env, stdin=subprocess.DEVNULL)
    assert run.returncode == 0, run.stderr
    assert "SESSION sim sim://diff 50" in run.stdout
