"""In the window: a port that gives bytes but no valid frame for a few seconds gets the offer
to find the baud rate; pressed, the finder listens and the port is reopened at the rate the
chassis speaks."""
from __future__ import annotations

import os

import pytest
from PySide6.QtCore import QSettings

from assistant.link import LineSettings, LinkState
from assistant.ui.hotplug import PortWatcher
from assistant.ui.main_window import MainWindow

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")
if os.name == "posix":
    from uart_chassis import UartChassis


@pytest.fixture
def window(qtbot, tmp_path, monkeypatch):
    monkeypatch.setattr("assistant.doctor.garble.OFFER_AFTER_S", 1.0)
    monkeypatch.setattr("assistant.doctor.baud.LISTEN_S", 0.3)
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    watcher = PortWatcher(scan=lambda: [], interval_ms=50)
    w = MainWindow(settings, watcher=watcher)
    qtbot.addWidget(w)
    watcher.start()
    w.show()
    yield w
    w.baud_offer.finish()
    w.close()
    watcher.stop()


def test_garble_at_the_wrong_rate_offers_the_finder_which_reopens_at_the_right_one(qtbot,
                                                                                   window):
    offer = window.baud_offer
    with UartChassis(57600) as chassis:
        window.open_port(LineSettings(chassis.path, baud=115200), False)
        qtbot.waitUntil(lambda: offer.button.isVisible(), timeout=10000)
        assert window.session.stats.frames == 0 and window.session.stats.bytes_in >= 48
        assert "find the baud rate" in offer.button.text()
        # Every message the status bar shows from here on: the reopen's message may be
        # followed by the health checks' own (this chassis sends 200 frames/s, which the
        # rate check rightly calls off any firmware rate), so the current message is no test.
        shown: list[str] = []
        window.statusBar().messageChanged.connect(shown.append)
        with qtbot.waitSignal(offer.scanned, timeout=15000) as done:
            offer.button.click()
        assert done.args[0].fits == 57600
        assert not offer.button.isVisible()
        assert window.port_bar.baud() == 57600
        qtbot.waitUntil(lambda: window.controller.status.state == LinkState.OPEN
                        and window.session.stats.frames >= 3, timeout=10000)
        assert window.controller.status.url == chassis.path
        assert any("57600" in m for m in shown), shown
        window.close_port()



def test_a_finder_that_breaks_is_said_and_the_offer_can_be_pressed_again(qtbot, window,
                                                                          monkeypatch):
    def broken(url, **kwargs):
        raise ValueError("no rate table")  # a bug in the finder, not a port that won't open
    monkeypatch.setattr("assistant.doctor.baud.find_baud", broken)
    offer = window.baud_offer
    with UartChassis(57600) as chassis:
        window.open_port(LineSettings(chassis.path, baud=115200), False)
        qtbot.waitUntil(lambda: offer.button.isVisible(), timeout=10000)
        shown: list[str] = []
        window.statusBar().messageChanged.connect(shown.append)
        with qtbot.waitSignal(offer.scanned, timeout=15000) as done:
            offer.button.click()
        assert done.args[0] is None and not offer.running and offer.button.isEnabled()
        assert any("could not be looked for: ValueError: no rate table" in m for m in shown), shown
