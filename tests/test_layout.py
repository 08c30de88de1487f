"""The window fits a student's laptop (issue 21): its minimum size is at most 1280×720 in
English and in Chinese, whatever it shows — every simulated chassis model, a recording, a
replay, each tab — nothing grows the window by itself, and STOP, the tabs and the panes stay
where they are when a port opens or closes, the model changes or a message is shown."""
from __future__ import annotations

import os

import pytest
from PySide6.QtCore import QCoreApplication, QPoint, QSettings
from PySide6.QtWidgets import QApplication

from assistant.link import LineSettings, LinkState
from assistant.ui.hotplug import PortWatcher
from assistant.sim import MODELS
from assistant.ui.translation import Translations
from assistant.ui.main_window import MainWindow

pytestmark = pytest.mark.skipif(os.name != "posix", reason="the simulator's pty is POSIX")

LIMIT_W, LIMIT_H = 1280, 720
LONG_MESSAGE = ("Recording saved (26.2 kB): /home/student/Documents/WHEELTEC captures/"
                "wheeltec-20261219-183654.wtcap")


@pytest.fixture(params=["en", "zh"])
def window(request, qtbot, tmp_path):
    translations = Translations(QCoreApplication.instance())
    translations.install(request.param)
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    w = MainWindow(settings, watcher=PortWatcher(scan=lambda: []), lang=request.param,
                   translations=translations)
    qtbot.addWidget(w)
    w.capture.interactive = False  # no message boxes
    w.capture.set_folder(str(tmp_path / "captures"))
    w.resize(LIMIT_W, LIMIT_H)
    w.show()
    qtbot.waitExposed(w)
    yield w
    w.close()
    translations.install("en")


def settle(qtbot, ms: int = 50) -> None:
    qtbot.wait(ms)
    QApplication.processEvents()


def open_sim(qtbot, window, model: str) -> None:
    window.open_port(LineSettings(f"sim://{model}"), False)
    qtbot.waitUntil(lambda: window.controller.status is not None
                    and window.controller.status.state == LinkState.OPEN, timeout=5000)
    # frames in: the readout, the badges (made once shown) and the model check have spoken
    qtbot.waitUntil(lambda: window.session.stats.frames >= 10, timeout=5000)
    qtbot.waitUntil(lambda: bool(window.health.results), timeout=5000)
    settle(qtbot, 600)  # a status tick or two


def fits(window) -> tuple[int, int, int, int]:
    """The window's minimum, from its layout, and its size."""
    hint = window.minimumSizeHint().expandedTo(window.minimumSize())
    return hint.width(), hint.height(), window.width(), window.height()


def assert_fits(window, state: str, seen: dict) -> None:
    QApplication.processEvents()
    seen[state] = fits(window)
    min_w, min_h, w, h = seen[state]
    assert min_w <= LIMIT_W and min_h <= LIMIT_H, (state, seen)
    assert (w, h) == (LIMIT_W, LIMIT_H), ("the window grew by itself", state, seen)


def where(window, widget) -> QPoint:
    return widget.mapTo(window, QPoint(0, 0))


def test_the_window_fits_1280_by_720_in_every_state(qtbot, window):
    seen: dict = {}
    assert_fits(window, "closed", seen)
    for model in MODELS:
        open_sim(qtbot, window, model)
        assert_fits(window, f"open {model}", seen)
        assert window.drive_panel.model.chassis == model
    assert window.capture.start_recording()
    recorder = window.capture.recorder
    qtbot.waitUntil(lambda: recorder.rx_bytes >= 24 * 20, timeout=5000)
    assert_fits(window, "recording", seen)
    for tab in range(window.tabs.count()):
        window.tabs.setCurrentIndex(tab)
        settle(qtbot, 200)
        assert_fits(window, f"recording, tab {tab}", seen)
    window.tabs.setCurrentIndex(0)
    window.close_port()  # the recording is complete
    path = window.capture.last_recording
    assert path and os.path.exists(path)
    assert_fits(window, "closed after a recording", seen)
    assert window.capture.open_capture(path)
    qtbot.waitUntil(lambda: window.session.stats.frames >= 3, timeout=5000)
    settle(qtbot, 300)
    assert window.capture.transport_bar.isVisible()
    assert_fits(window, "replay", seen)
    window.statusBar().showMessage(LONG_MESSAGE, 5000)
    assert_fits(window, "replay, a long message", seen)


def test_stop_the_tabs_and_the_panes_stay_put(qtbot, window):
    panel = window.drive_panel
    parts = {"STOP": panel.stop_button, "tabs": window.tabs,
             "receive pane": window.receive_pane, "send pane": window.send_pane}
    places: dict[str, dict] = {}

    def look(state: str) -> None:
        settle(qtbot)
        places[state] = {name: where(window, w) for name, w in parts.items()}

    look("closed")
    open_sim(qtbot, window, "diff")
    look("open diff")
    window.statusBar().showMessage(LONG_MESSAGE, 5000)
    look("a long message")
    panel.model_combo.setCurrentIndex(panel.model_combo.findData("akm"))
    look("model picked: akm")
    open_sim(qtbot, window, "mec")  # a port that names its model sets the panel's
    look("open mec")
    panel.set_flag_stop(1)  # the chassis holds its motors: the panel says so at length
    look("flag_stop 1")
    window.close_port()
    look("closed again")
    first = places["closed"]
    moved = {state: {name: (p.x(), p.y()) for name, p in spots.items() if p != first[name]}
             for state, spots in places.items()}
    assert not any(moved.values()), (first, moved)


def test_a_long_message_is_cut_in_the_middle_not_covered_by_the_counters(qtbot, window,
                                                                          caplog):
    bar = window.statusBar()
    with caplog.at_level("INFO", logger="wheeltec.ui"):
        bar.showMessage(LONG_MESSAGE, 5000)
    settle(qtbot)
    assert LONG_MESSAGE in caplog.text  # the window's log keeps it whole
    # the whole message is still what the bar says, and its tooltip
    assert bar.currentMessage() == LONG_MESSAGE
    assert bar.toolTip() == LONG_MESSAGE
    drawn = QStatusBar_text(bar)
    assert drawn != LONG_MESSAGE and "…" in drawn
    assert drawn.startswith(LONG_MESSAGE[:10]) and drawn.endswith(".wtcap")
    counters = min(label.geometry().left() for label in window._status_labels.values())
    assert bar.fontMetrics().horizontalAdvance(drawn) < counters


def QStatusBar_text(bar) -> str:  # noqa: N802 - what Qt's own status bar draws
    from PySide6.QtWidgets import QStatusBar
    return QStatusBar.currentMessage(bar)


def test_the_dock_sections_fold_and_the_window_remembers(qtbot, window, tmp_path):
    from PySide6.QtCore import Qt
    box = window.readout
    assert not box.folded and box.body.isVisible()
    width = window.drive_dock.width()
    title = QPoint(box.width() // 2, box.fontMetrics().height() // 2)
    qtbot.mouseClick(box, Qt.MouseButton.LeftButton, pos=title)
    assert box.folded and not box.body.isVisible()
    assert not box._turn.isActive()  # folded, it does not refresh
    assert box.title().startswith("▸")
    settle(qtbot)
    assert window.drive_dock.width() == width  # folding does not move the panes
    window.save_settings()
    again = MainWindow(window.settings, watcher=PortWatcher(scan=lambda: []))
    qtbot.addWidget(again)
    assert again.readout.folded
    qtbot.mouseClick(again.readout, Qt.MouseButton.LeftButton, pos=title)
    assert not again.readout.folded
    again.close()


def test_the_verify_dialog_fits_the_screen(qtbot, window):
    window.open_verify()  # Tools → Verify chassis…
    dialog = window._verify_dialog
    qtbot.waitExposed(dialog)
    least = dialog.minimumSizeHint().expandedTo(dialog.minimumSize())
    assert least.width() <= LIMIT_W and least.height() <= LIMIT_H - 48, least
    room = dialog.screen().availableGeometry()
    # it opens no larger than the screen holds (less a title bar), unless that is below its least
    assert dialog.height() <= max(room.height() - 48, least.height()), (dialog.size(), room)
    assert dialog.width() <= max(room.width(), least.width()), (dialog.size(), room)
    dialog.close()


def test_with_four_ports_the_window_still_fits_1280_by_720(qtbot, window):
    """Issue 23: the connection tabs and 'Driving: …' take their room; the window does not
    grow, in either language, with every port open on a chassis of its own."""
    seen: dict = {}
    open_sim(qtbot, window, "diff")
    for model in ("mec", "akm", "omni"):
        window.add_port()
        open_sim(qtbot, window, model)
        assert_fits(window, f"{len(window.pages)} ports, the last {model}", seen)
    assert window.tab_row.isVisible() and window.driving_label.isVisible()
    for tab in range(window.tabs.count()):
        window.tabs.setCurrentIndex(tab)
        settle(qtbot, 200)
        assert_fits(window, f"4 ports, tab {tab}", seen)
    window.select_page(0)
    assert_fits(window, "4 ports, the first driven", seen)
