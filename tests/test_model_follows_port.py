"""The chassis model follows the port: a sim:// URL that names its model sets the drive
panel's, a port that names none gives the person's pick back, and a chassis that reports what
the selected model cannot do (sideways speed on a diff) is pointed out."""
from __future__ import annotations

import os

import pytest
from wire import uplink

from assistant.chassis_models import model_from_url
from assistant.link import LineSettings, LinkState
from assistant.traffic import Received
from assistant.protocol import StreamParser
from assistant.session.drive import Mismatch, ModelCheck


def test_the_url_names_the_model_or_none():
    assert model_from_url("sim://mec?rate=50") == "mec"
    assert model_from_url("sim://") == "diff"  # what the simulator runs then
    assert model_from_url("SIM://Akm") == "akm"
    assert model_from_url("/dev/ttyUSB0") is None
    assert model_from_url("socket://localhost:7000") is None
    assert model_from_url("sim://tank") is None  # no such model: nothing to take


def test_sideways_speed_on_a_diff_is_pointed_out_after_a_few_frames_not_one():
    check = ModelCheck()
    assert check.update("diff", 0.1, 0.2, 0.0) is None  # one frame: a push by hand, noise
    assert check.update("diff", 0.1, 0.0, 0.0) is None
    for _ in range(ModelCheck.FRAMES - 1):
        assert check.update("diff", 0.0, 0.2, 0.0) is None
    assert check.update("diff", 0.0, 0.2, 0.0) is Mismatch.SIDEWAYS
    assert check.update("mec", 0.0, 0.2, 0.0) is None  # a mecanum may
    for _ in range(ModelCheck.FRAMES):
        got = check.update("akm", 0.0, 0.0, 0.5)
    assert got is Mismatch.SPINS
    assert all(check.update("diff", 0.0, 0.0, 0.5) is None for _ in range(10))  # diff spins


def open_on(qtbot, window, url):
    window.open_port(LineSettings(url), False)
    qtbot.waitUntil(lambda: window.controller.status is not None
                    and window.controller.status.url == url
                    and window.controller.status.state == LinkState.OPEN, timeout=5000)


@pytest.mark.skipif(os.name != "posix", reason="a pty is the port that names no model")
def test_the_mec_url_selects_mec_and_a_plain_port_gives_the_pick_back(qtbot, window, peer):
    panel = window.drive_panel
    panel.model_combo.setCurrentIndex(panel.model_combo.findData("akm"))  # the person's pick
    assert panel.model.chassis == "akm"
    open_on(qtbot, window, "sim://mec")
    assert panel.model.chassis == "mec" and panel.model_combo.currentData() == "mec"
    window.close_port()
    open_on(qtbot, window, peer.path)  # a device: it names no model
    assert panel.model.chassis == "akm"
    window.close_port()
    open_on(qtbot, window, "sim://omni")
    panel.model_combo.setCurrentIndex(panel.model_combo.findData("diff"))  # picked now: theirs
    window.close_port()
    open_on(qtbot, window, peer.path)
    assert panel.model.chassis == "diff"


def test_a_chassis_that_moves_sideways_on_a_diff_is_pointed_out(qtbot, window):
    panel = window.drive_panel
    panel.model_combo.setCurrentIndex(panel.model_combo.findData("diff"))
    panel.port_opened()
    parser = StreamParser()
    for i in range(ModelCheck.FRAMES + 1):
        data = uplink(vy=250)
        window.session.ingest([Received(100.0 + i, 10.0 + i, parser.offset, data,
                                        parser.feed(data))])
        window.update_status()
    text = panel.hint_label.text()
    assert "sideways speed (vy = 0.25 m/s)" in text and "mecanum or omni" in text
    panel.model_combo.setCurrentIndex(panel.model_combo.findData("mec"))  # the fix
    data = uplink(vy=250)
    window.session.ingest([Received(200.0, 110.0, parser.offset, data, parser.feed(data))])
    window.update_status()
    assert "sideways" not in panel.hint_label.text()
