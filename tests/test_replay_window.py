"""A replay in the window shows what the live window showed (issue 19, point 3): the TX lines
in the hex pane and the command trace in Plots, "Replay: FILE" in the port bar once the live
port is closed (and said), and the chassis model of the capture's header."""
from __future__ import annotations

import io
import os
import threading

import pytest
from wire import uplink

import assistant.link
from assistant import capture
from assistant.cli import main
from assistant.link import LineSettings, LinkState
from assistant.session import SENT
from assistant.ui.receive_pane import row_text


@pytest.fixture(autouse=True)
def no_process_wide_guards(monkeypatch):
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)


@pytest.fixture(scope="module")
def drive(tmp_path_factory) -> str:
    """``send`` driving a simulated mecanum sideways for a second, recorded."""
    path = str(tmp_path_factory.mktemp("drive") / "mec.wtcap")
    old = assistant.link.install_exit_guards
    assistant.link.install_exit_guards = lambda *a, **k: None
    try:
        assert main(["send", "sim://mec", "--vy", "0.2", "--duration", "1", "--record", path],
                    out=io.StringIO()) == 0
    finally:
        assistant.link.install_exit_guards = old
    return path


def writes_in(path: str) -> list[bytes]:
    with capture.Capture(path) as cap:
        return [r.data for r in cap.records() if r.kind == capture.TX]


def play_to_the_end(qtbot, window, path: str) -> None:
    c = window.capture
    c.set_speed(0.0)  # as fast as it reads
    assert c.open_capture(path)
    qtbot.waitUntil(lambda: c.player.finished, timeout=10000)
    window.drain()


def test_a_replay_shows_the_recorded_tx_lines_and_the_command_trace(qtbot, window, drive):
    sent = writes_in(drive)
    assert len(sent) >= 15 and sent[-1] == bytes.fromhex("7B 00 00 00 00 00 00 00 00 7B 7D")
    play_to_the_end(qtbot, window, drive)
    qtbot.waitUntil(lambda: sum(e.kind == SENT for e in window.session.log.entries_since(0))
                    == len(sent), timeout=5000)
    logged = [e for e in window.session.log.entries_since(0) if e.kind == SENT]
    assert [e.data for e in logged] == sent
    # in the hex pane, as sent lines, among the received ones and in time order
    window.receive_pane.pull(window.session)
    lines = [row_text(r) for r in window.receive_pane.view.rows]
    tx = [line for line in lines if " TX " in line]
    assert len(tx) == len(sent) and "vy 0.200 m/s" in tx[0]
    assert any(" RX " in line for line in lines[lines.index(tx[0]):])
    stamps = [e.t for e in window.session.log.entries_since(0)]
    assert stamps == sorted(stamps)
    # the command trace in Plots: the commanded vy steps up to 0.2 and back to 0
    window.tabs.setCurrentIndex(1)
    qtbot.waitUntil(lambda: window.plots.isVisible(), timeout=3000)
    telemetry = window.session.telemetry
    assert telemetry.commands == len(sent)
    x, y = telemetry.command_steps(60.0, channels=["vy"])
    assert x.size and max(y["vy"]) == pytest.approx(0.2) and y["vy"][-1] == 0.0
    qtbot.waitUntil(lambda: window.plots.curves["command.vy"].getData()[0] is not None
                    and len(window.plots.curves["command.vy"].getData()[0]) > 0, timeout=5000)
    window.tabs.setCurrentIndex(0)
    window.capture.close_capture()


def test_the_port_bar_says_replay_and_the_model_comes_from_the_header(qtbot, window, drive,
                                                                      peer):
    panel = window.drive_panel
    panel.model_combo.setCurrentIndex(panel.model_combo.findData("akm"))  # the person's pick
    window.open_port(LineSettings(peer.path), False)  # a live port: it names no model
    qtbot.waitUntil(lambda: window.controller.status is not None
                    and window.controller.status.state == LinkState.OPEN, timeout=5000)
    bar = window.port_bar
    assert bar.state_label.text().startswith("Open")
    c = window.capture
    assert c.open_capture(drive)
    # the live port was closed first, and the status bar says so
    assert f"Closed {peer.path} for the replay." in window.statusBar().currentMessage()
    qtbot.waitUntil(lambda: window.controller.status.state == LinkState.OPEN
                    and window.controller.status.url.startswith("replay://"), timeout=5000)
    assert bar.state_label.text() == "Replay: mec.wtcap"
    assert bar.state_label.toolTip() == drive
    assert panel.model.chassis == "mec" and panel.model_combo.currentData() == "mec"
    c.close_capture()
    assert not bar.state_label.text().startswith("Replay")
    window.open_port(LineSettings(peer.path), False)  # a port naming none: the pick back
    qtbot.waitUntil(lambda: window.controller.status.state == LinkState.OPEN
                    and window.controller.status.url == peer.path, timeout=5000)
    assert panel.model.chassis == "akm" and bar.state_label.text().startswith("Open")
    window.close_port()


@pytest.mark.skipif(os.name != "posix", reason="a pty is the port that names no model")
def test_a_recording_of_a_real_port_keeps_the_drive_panels_model(qtbot, window, peer):
    """A real chassis never says its model: the window writes the one it drove it as."""
    panel = window.drive_panel
    panel.model_combo.setCurrentIndex(panel.model_combo.findData("omni"))
    stop = threading.Event()

    def chassis():
        while not stop.wait(0.05):
            peer.write(uplink(vy=120))

    feeder = threading.Thread(target=chassis, daemon=True)
    feeder.start()
    try:
        window.open_port(LineSettings(peer.path), False)
        qtbot.waitUntil(lambda: window.controller.status is not None
                        and window.controller.status.state == LinkState.OPEN, timeout=5000)
        assert window.capture.start_recording()
        recorder = window.capture.recorder
        qtbot.waitUntil(lambda: recorder.rx_bytes >= 24 * 5, timeout=5000)
        window.close_port()
    finally:
        stop.set()
        feeder.join()
    path = window.capture.last_recording
    with capture.Capture(path) as cap:
        assert cap.header["model"] == "omni" and cap.header["port"] == peer.path
    panel.model_combo.setCurrentIndex(panel.model_combo.findData("diff"))
    assert window.capture.open_capture(path)
    qtbot.waitUntil(lambda: window.controller.status.state == LinkState.OPEN
                    and window.controller.status.url.startswith("replay://"), timeout=5000)
    assert panel.model.chassis == "omni"
    window.capture.close_capture()


def test_a_header_names_the_model_as_the_recorder_writes_it():
    from assistant.session.drive import model_from_header
    assert model_from_header({"model": "sim mec"}) == "mec"
    assert model_from_header({"model": "omni"}) == "omni"
    assert model_from_header({"model": None, "port": "sim://akm?rate=50"}) == "akm"
    assert model_from_header({"model": None, "port": "/dev/ttyUSB0"}) is None
    assert model_from_header({"model": "tank", "port": 7}) is None  # nothing it could take
