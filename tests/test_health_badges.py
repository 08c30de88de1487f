"""The health badges in the window, offscreen, on the simulated chassis: the verify checks on
live telemetry turn red for the right reason, say why in the status bar once, and a good
chassis shows green."""
from __future__ import annotations

import os

import pytest

from assistant.link import LineSettings, LinkState
from assistant.ui import health_badges

pytestmark = pytest.mark.skipif(os.name != "posix", reason="the simulator's pty is POSIX")


def open_on(qtbot, window, url):
    window.open_port(LineSettings(url), False)
    qtbot.waitUntil(lambda: window.controller.status is not None
                    and window.controller.status.state == LinkState.OPEN, timeout=5000)


def verdict(window, bid):
    result = window.health.results.get(bid)
    return None if result is None else result.verdict


def colour_of(window, bid):
    return window.health.badges[bid].styleSheet()


def test_a_flat_battery_turns_the_battery_badge_red_and_says_why_once(qtbot, window):
    said = []
    window.health.turned_red.connect(said.append)
    open_on(qtbot, window, "sim://diff?battery=19.5")
    qtbot.waitUntil(lambda: verdict(window, "battery") == "fail", timeout=8000)
    assert health_badges.COLOURS["fail"][1] in colour_of(window, "battery")
    assert "19." in window.health.badges["battery"].toolTip()
    assert "Battery: 19." in window.statusBar().currentMessage()
    assert "below 20 V" in window.statusBar().currentMessage()
    assert len([s for s in said if "Battery" in s]) == 1
    n = round(window.health._turn.period * 1000)
    qtbot.wait(3 * n)  # more refreshes, still red: not said again
    assert verdict(window, "battery") == "fail"
    assert len([s for s in said if "Battery" in s]) == 1


def test_a_good_chassis_shows_green_for_the_link_battery_and_imu(qtbot, window):
    open_on(qtbot, window, "sim://diff")
    good = ("link.rate", "link.bcc", "battery", "imu.gravity", "imu.gyro_bias")
    qtbot.waitUntil(lambda: all(verdict(window, b) == "pass" for b in good), timeout=8000)
    for bid in good:
        assert health_badges.COLOURS["pass"][1] in colour_of(window, bid)
    assert verdict(window, "motion.sign") == "n/a"  # nothing driven


def test_a_reversed_z_turns_the_sign_badge_red_while_turning(qtbot, window):
    open_on(qtbot, window, "sim://diff?reverse_z=1")
    qtbot.waitUntil(lambda: verdict(window, "battery") == "pass", timeout=8000)
    assert verdict(window, "motion.sign") == "n/a"
    panel = window.drive_panel
    panel.set_armed(True)
    panel.hold_check.setChecked(False)  # the turn latches: a held key or slider otherwise
    panel.axes["Z"].spin.setValue(0.5)
    qtbot.waitUntil(lambda: verdict(window, "motion.sign") == "fail", timeout=8000)
    result = window.health.results["motion.sign"]
    assert result.detail["axis"] == "vz" and "reversed" in result.why.en
    message = window.statusBar().currentMessage()
    assert message.startswith("Sign: vz reported -0.") and "reversed" in message
    panel.stop()


def test_the_badges_speak_the_windows_language(qtbot, window):
    open_on(qtbot, window, "sim://diff?battery=19.5")
    qtbot.waitUntil(lambda: verdict(window, "battery") == "fail", timeout=8000)
    window.set_language("zh")
    assert window.health.badges["battery"].text() == "电池"
    assert "低于" in window.health.badges["battery"].toolTip()
    window.set_language("en")
