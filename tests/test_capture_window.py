"""The window's captures (issue 13): Record and Marker, the black box, Open capture with its
transport bar, refused commands during a replay, Export, and a recording folder that cannot
be written or a disk that fills."""
from __future__ import annotations

import csv
import logging
import os
import re
import threading
import time

import pytest
from wire import MANUAL_UPLINK

from assistant import capture
from assistant.link import LineSettings, LinkState
from assistant.link.core import Link, LinkListener
from assistant.protocol import StreamParser
from assistant.protocol.compose import SendEntry, SendMode
from assistant.ui.capture_controls import BLACK_BOX_SOURCE, MarkSlider

NAME = re.compile(r"^wheeltec-\d{8}-\d{6}(-\d+)?\.wtcap$")


def open_sim(qtbot, window, url="sim://diff?noise=0.1"):
    window.open_port(LineSettings(url), False)
    qtbot.waitUntil(lambda: window.controller.status is not None
                    and window.controller.status.state == LinkState.OPEN, timeout=5000)


def frames_in_log(window) -> int:
    return sum(1 for e in window.session.log.entries_since(0) if e.kind == "frame")


def record_with_marker(qtbot, window, note="wheel slipped") -> str:
    """Record a sim session with a marker in its middle; the file's path."""
    open_sim(qtbot, window)
    assert window.capture.start_recording()
    recorder = window.capture.recorder
    qtbot.waitUntil(lambda: recorder.rx_bytes >= 24 * 10, timeout=5000)
    window.capture.record_bar.note_edit.setText(note)
    window.capture.marker_action.trigger()
    seen = recorder.rx_bytes
    qtbot.waitUntil(lambda: recorder.rx_bytes >= seen + 24 * 10, timeout=5000)
    window.close_port()  # the recording of the port is complete
    assert window.capture.recorder is None
    return window.capture.last_recording


class _Count(LinkListener):
    def __init__(self) -> None:
        self.frames = 0

    def on_traffic(self, item) -> None:
        batch = getattr(item, "batch", None)
        if batch is not None:
            self.frames += sum(len(b) for b in batch.blocks.values())


def replay_frames(path: str, expected: int) -> int:
    """The capture played back through assistant.capture as fast as it can be read: the
    frames decoded once ``expected`` were (or the line held its last frame 5 s)."""
    player = capture.Player(path, speed=0)
    listener = _Count()
    link = Link(LineSettings(player.url()), listener, reconnect=False, zero_on_close=False)
    thread = threading.Thread(target=link.run)
    thread.start()
    end = time.monotonic() + 5
    while (not player.finished or listener.frames < expected) and time.monotonic() < end:
        time.sleep(0.01)
    link.close()
    thread.join()
    player.close()
    return listener.frames


def test_the_window_records_a_sim_session_with_a_marker_that_replays(qtbot, window, tmp_path):
    open_sim(qtbot, window)
    button = window.capture.record_bar.record_button
    assert not button.isChecked() and "Record" in button.text()
    button.click()
    recorder = window.capture.recorder
    assert recorder is not None and button.isChecked()
    assert window.capture.record_action.isChecked()
    qtbot.waitUntil(lambda: recorder.rx_bytes >= 24 * 10, timeout=5000)
    # the button shows the elapsed time and the size while recording
    qtbot.waitUntil(lambda: bool(re.match(r"■ 0:0\d · \d+(\.\d)? k?B", button.text())),
                    timeout=3000)
    window.capture.record_bar.note_edit.setText("wheel slipped")
    window.capture.marker_action.trigger()
    assert window.capture.record_bar.note_edit.text() == ""
    window.capture.marker_action.trigger()  # nothing typed: numbered
    seen = recorder.rx_bytes
    qtbot.waitUntil(lambda: recorder.rx_bytes >= seen + 24 * 5, timeout=5000)
    button.click()  # stop
    assert window.capture.recorder is None and not button.isChecked()
    path = window.capture.last_recording
    assert os.path.dirname(path) == str(tmp_path / "captures")
    assert NAME.match(os.path.basename(path))
    assert path in window.statusBar().currentMessage()

    player = capture.Player(path)
    assert [m.text for m in player.markers] == ["wheel slipped", "marker 2"]
    assert 0 < player.markers[0].t_s < player.duration_s
    player.close()
    with capture.Capture(path) as cap:
        rx = b"".join(r.data for r in cap.records() if r.kind == capture.RX)
    recorded = len(StreamParser().parse(rx).blocks["uplink"])
    assert recorded >= 10
    assert replay_frames(path, recorded) == recorded


@pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")
def test_recording_goes_on_across_a_reconnect_of_the_same_link(qtbot, window, tmp_path):
    from peers import PtyPeer, Streaming
    path = str(tmp_path / "ttyUSB0")
    first = PtyPeer(link=path)
    second = None
    streams = [Streaming(first, MANUAL_UPLINK)]
    streams[0].start()
    states = []
    window.controller.status_changed.connect(lambda s: states.append(s.state))
    try:
        window.open_port(LineSettings(path), True)
        qtbot.waitUntil(lambda: LinkState.OPEN in states, timeout=3000)
        assert window.capture.start_recording()
        recorder = window.capture.recorder
        qtbot.waitUntil(lambda: recorder.rx_bytes >= 24 * 5, timeout=3000)
        streams[0].stop()
        first.close()
        qtbot.waitUntil(lambda: LinkState.RECONNECTING in states, timeout=3000)
        before = recorder.rx_bytes
        second = PtyPeer(link=path)
        streams.append(Streaming(second, MANUAL_UPLINK))
        streams[1].start()
        qtbot.waitUntil(lambda: states[-1] == LinkState.OPEN, timeout=5000)
        qtbot.waitUntil(lambda: recorder.rx_bytes >= before + 24 * 5, timeout=3000)
        assert window.capture.recorder is recorder  # the same recording
    finally:
        for s in streams:
            s.stop()
        window.close_port()
        first.close()
        if second:
            second.close()
    player = capture.Player(window.capture.last_recording)
    assert len(player.gaps) == 1 and player.gaps[0].back_s is not None
    player.close()


def test_saving_the_black_box_writes_a_capture_with_the_last_traffic(qtbot, window, tmp_path):
    open_sim(qtbot, window)
    box = window.capture.black_box
    assert box is not None
    qtbot.waitUntil(lambda: frames_in_log(window) >= 10, timeout=5000)
    window.capture.record_bar.note_edit.setText("just now")
    window.capture.add_marker()  # no recording: the marker goes into the black box
    qtbot.waitUntil(lambda: frames_in_log(window) >= 14, timeout=5000)
    out = str(tmp_path / "box.wtcap")
    # the newest frame shown when saving (the link tapped it into the box before the window
    # saw it); one read after the save may have arrived since, on a busy machine
    newest = window.session.newest()
    with qtbot.waitSignal(window.capture.job_done, timeout=10000) as done:
        assert window.capture.save_black_box(out) is not None
    what, count, said = done.args
    assert what == "black box" and count > 10 and out in said
    assert window.controller.active  # the link went on
    with capture.Capture(out) as cap:
        records = list(cap.records())
        assert cap.header["source"] == "black box"
    rx = b"".join(r.data for r in records if r.kind == capture.RX)
    assert newest is not None and len(rx) >= 24 * 10
    # the last traffic: the newest frame the window had shown when saving is in the file
    assert newest.data in rx
    player = capture.Player(out)
    assert [m.text for m in player.markers] == ["just now"]
    player.close()


def test_an_empty_black_box_is_said_and_writes_nothing(qtbot, window, tmp_path):
    out = tmp_path / "box.wtcap"
    assert window.capture.save_black_box(str(out)) is None
    assert not out.exists()
    assert "empty" in window.statusBar().currentMessage()


def test_opening_a_capture_replays_it_with_the_transport(qtbot, window):
    path = record_with_marker(qtbot, window)
    with capture.Player(path) as player:
        marker_t = player.markers[0].t_s
    c = window.capture
    assert not c.transport_bar.isVisible()
    assert c.open_capture(path)
    assert c.transport_bar.isVisible()
    assert not c.record_action.isEnabled()  # a replay is not recorded again
    qtbot.waitUntil(lambda: frames_in_log(window) >= 3, timeout=5000)
    assert window.controller.status.url.startswith("replay://")
    assert os.path.basename(path) in c.transport_bar.title.text()
    player = c.player
    slider = c.transport_bar.slider
    assert slider._markers == (pytest.approx(marker_t),)

    c.toggle_play()  # pause
    assert player.paused and "Play" in c.transport_bar.play_button.text()
    held = player.position_s
    c._transport_tick()
    assert player.position_s == held

    c.set_speed(4.0)
    assert player.speed == 4.0
    c.set_speed(0.0)  # max
    assert player.speed == 0.0
    c.set_speed(1.0)

    window.tabs.setCurrentIndex(1)  # the plots, fed from the replay
    qtbot.waitUntil(lambda: window.plots.isVisible(), timeout=3000)
    generation = player.generation
    link_seq = window.session.log.link_seq
    c.seek_marker(0)
    assert player.generation == generation + 1
    assert player.position_s == pytest.approx(marker_t, abs=0.01)
    # the views start afresh: the log, the counts, the plots' series
    assert len(window.session.log) == 0
    assert window.session.stats.snapshot().frames == 0
    assert window.session.telemetry.frames == 0
    assert window.session.log.link_seq >= link_seq
    assert c.transport_bar.position_label.text().startswith(
        f"0:0{int(marker_t)}")
    c.toggle_play()
    qtbot.waitUntil(lambda: frames_in_log(window) >= 3, timeout=5000)
    qtbot.waitUntil(lambda: window.session.telemetry.frames >= 3, timeout=5000)
    # what came after the seek is what was recorded after the marker
    first = window.session.log.entries_since(0)[0]
    assert first.t >= player.wall_time(marker_t) - 0.06
    # the last frame's age is told by the replay's clock: fresh, not seconds old
    age = window.session.stats.snapshot().last_frame_age_s
    assert age is not None and age < 0.5

    window.tabs.setCurrentIndex(0)
    c.close_capture()
    assert c.player is None and not c.transport_bar.isVisible()
    assert not window.controller.active
    assert c.record_action.isEnabled()
    assert window.controller.recorder is not None  # the black box listens again
    assert window.session.clock is None  # ages by the host's clock again
    assert not str(window.settings.value("port/lastUrl", "")).startswith("replay:")


def test_a_seek_after_the_end_plays_on_from_there(qtbot, window):
    path = record_with_marker(qtbot, window)
    c = window.capture
    c.set_speed(0.0)  # max
    assert c.open_capture(path)
    qtbot.waitUntil(lambda: c.player.finished, timeout=5000)
    c._transport_tick()
    assert "Play" in c.transport_bar.play_button.text()  # held at the end
    c.seek_marker(0)
    assert not c.player.paused
    c.close_capture()


def test_a_command_typed_during_a_replay_is_refused_where_it_was_typed(qtbot, window):
    path = record_with_marker(qtbot, window)
    assert window.capture.open_capture(path)
    window.send_pane.set_entry(SendEntry(SendMode.HEX, "7B 00 00 00 64 00 00 00 00 1F 7D"))
    qtbot.waitUntil(lambda: window.send_pane.send_button.isEnabled(), timeout=5000)
    with qtbot.waitSignal(window.capture.message, timeout=5000) as said:
        assert window.send_pane.send()
    assert "replayed capture" in said.args[0]
    status = window.send_pane.status
    assert "replayed capture" in status.text() and "#" in status.styleSheet()
    qtbot.waitUntil(lambda: "replayed capture" in window.statusBar().currentMessage(),
                    timeout=2000)
    assert window.controller.active  # the replay went on
    window.capture.close_capture()


def test_a_broken_file_is_refused_in_one_line_and_the_window_goes_on(qtbot, window, tmp_path):
    bad = tmp_path / "notes.wtcap"
    bad.write_text("hello\n")
    assert not window.capture.open_capture(str(bad))
    assert window.capture.player is None and not window.capture.transport_bar.isVisible()
    message = window.statusBar().currentMessage()
    assert message.startswith("Cannot open the capture:") and "\n" not in message


def test_the_recording_exports_to_csv(qtbot, window, tmp_path):
    path = record_with_marker(qtbot, window)
    out = str(tmp_path / "export" / "run.csv")
    os.makedirs(os.path.dirname(out))
    assert window.capture.export_sources()[0][1] == path
    with qtbot.waitSignal(window.capture.job_done, timeout=20000) as done:
        window.capture.start_export(path, "csv", out)
        assert not window.capture.export_action.isEnabled()  # one export at a time
    what, result, said = done.args
    assert what == "export" and result is not None, said
    uplink = str(tmp_path / "export" / "run.uplink.csv")
    assert uplink in result.paths and uplink in said
    with open(uplink, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == result.frames["uplink"] >= 15
    assert {"time_s", "t_rel_s", "offset", "vx_m_s", "battery_v"} <= set(rows[0])
    assert window.capture.export_action.isEnabled()


def test_the_black_box_exports_to_pcap_through_a_temporary_capture(qtbot, window, tmp_path):
    open_sim(qtbot, window)
    qtbot.waitUntil(lambda: frames_in_log(window) >= 5, timeout=5000)
    out = str(tmp_path / "box.pcap")
    with qtbot.waitSignal(window.capture.job_done, timeout=20000) as done:
        window.capture.start_export(BLACK_BOX_SOURCE, "pcap", out)
    assert done.args[1] is not None, done.args[2]
    with open(out, "rb") as f:
        assert f.read(4) == bytes.fromhex("d4c3b2a1")  # a little-endian pcap
    # what it wrote: packets (it said "Exported 0 frames", a pcap decoding none)
    assert done.args[2].startswith(f"Exported {done.args[1].messages} packets to {out}")
    assert done.args[1].messages >= 5


def test_an_export_that_cannot_write_is_said(qtbot, window, tmp_path):
    path = record_with_marker(qtbot, window)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with qtbot.waitSignal(window.capture.job_done, timeout=20000) as done:
        window.capture.start_export(path, "pcap", str(blocker / "out.pcap"))
    what, result, said = done.args
    assert result is None and said.startswith("Export failed: cannot write")


def test_a_missing_mcap_package_is_said_plainly(qtbot, window, tmp_path, monkeypatch):
    import builtins
    path = record_with_marker(qtbot, window)
    real_import = builtins.__import__

    def no_mcap(name, *args, **kwargs):
        if name == "mcap" or name.startswith("mcap."):
            raise ImportError("No module named 'mcap'")
        return real_import(name, *args, **kwargs)
    monkeypatch.setattr(builtins, "__import__", no_mcap)
    with qtbot.waitSignal(window.capture.job_done, timeout=20000) as done:
        window.capture.start_export(path, "mcap", str(tmp_path / "out.mcap"))
    said = done.args[2]
    assert said.startswith("Not exported: MCAP export needs the mcap package")
    assert "pip install" in said


def test_a_recording_folder_that_cannot_be_made_is_said_and_the_link_runs_on(
        qtbot, window, tmp_path, caplog):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    folder = str(blocker / "captures")  # under a regular file: fails even as root
    window.capture.set_folder(folder)
    open_sim(qtbot, window)
    with caplog.at_level(logging.WARNING, logger="wheeltec.ui"):
        assert not window.capture.start_recording()
    message = window.statusBar().currentMessage()
    assert message.startswith(f"Cannot record into {folder}")
    assert any(folder in r.getMessage() for r in caplog.records)  # the window's log
    assert window.capture.recorder is None
    assert not window.capture.record_bar.record_button.isChecked()
    assert folder in window.capture.record_bar.record_button.toolTip()
    seen = frames_in_log(window)
    qtbot.waitUntil(lambda: frames_in_log(window) >= seen + 5, timeout=5000)
    assert window.controller.status.state == LinkState.OPEN


def test_a_disk_that_fills_stops_the_recording_keeps_the_file_and_the_link(
        qtbot, window, caplog):
    open_sim(qtbot, window)
    assert window.capture.start_recording()
    recorder = window.capture.recorder
    qtbot.waitUntil(lambda: recorder.bytes_written > 24 * 5, timeout=5000)
    full = os.open("/dev/full", os.O_WRONLY)
    try:
        with caplog.at_level(logging.WARNING, logger="wheeltec.ui"):
            with qtbot.waitSignal(window.capture.message, timeout=5000,
                                  check_params_cb=lambda t: t.startswith("Recording stopped")):
                os.dup2(full, recorder._writer._fd)  # the disk is full from the next write on
    finally:
        os.close(full)
    assert window.capture.recorder is None
    message = window.statusBar().currentMessage()
    assert message.startswith("Recording stopped:") and "the port stays open" in message
    assert recorder.path in message
    assert any("Recording stopped" in r.getMessage() for r in caplog.records)
    assert os.path.getsize(recorder.path) > 0  # what was written stays
    seen = frames_in_log(window)
    qtbot.waitUntil(lambda: frames_in_log(window) >= seen + 5, timeout=5000)
    assert window.controller.active


def test_the_seek_slider_draws_its_markers_and_gaps(qtbot):
    slider = MarkSlider()
    qtbot.addWidget(slider)
    slider.resize(400, 28)
    slider.setRange(0, 10000)
    slider.set_marks(10.0, [5.0], [(2.0, 3.0)])
    image = slider.grab().toImage()
    x = round(slider.x_of(5.0))
    colours = {image.pixelColor(x, y).name() for y in range(1, 4)}
    assert "#e68a00" in colours  # the marker's tick
    gx = round(slider.x_of(2.5))
    red = image.pixelColor(gx, slider.height() - 3)
    assert red.red() > 150 and red.green() < 120  # the gap's span


def test_the_record_controls_sit_beside_the_tabs_without_widening_the_window(qtbot, window):
    bar = window.capture.record_bar
    assert window.tabs.cornerWidget() is bar and bar.isVisible()
    with_bar = window.minimumSizeHint().width()
    bar.hide()
    assert window.minimumSizeHint().width() == with_bar


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="FIFOs are POSIX")
def test_opening_a_fifo_is_refused_at_once(qtbot, window, tmp_path):
    """Issue 18.8: File → Open capture… on a FIFO waited for a writer for ever, in the GUI
    thread (the window froze)."""
    fifo = tmp_path / "fifo.wtcap"
    os.mkfifo(fifo)
    started = time.monotonic()
    assert not window.capture.open_capture(str(fifo))
    assert time.monotonic() - started < 5
    message = window.statusBar().currentMessage()
    assert message.startswith("Cannot open the capture:") and "FIFO" in message
    assert window.capture.player is None


def test_exporting_over_the_capture_itself_is_refused_and_it_is_kept(qtbot, window, tmp_path):
    """Issue 18.3: an export whose output is the capture destroyed it."""
    path = record_with_marker(qtbot, window)
    with open(path, "rb") as f:
        blob = f.read()
    with qtbot.waitSignal(window.capture.job_done, timeout=20000) as done:
        window.capture.start_export(path, "pcap", path)
    what, result, said = done.args
    assert result is None and said.startswith("Export failed: cannot write")
    assert "the file being read" in said
    with open(path, "rb") as f:
        assert f.read() == blob
