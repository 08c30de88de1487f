"""One capture of every port in the window, and its replay as a page per stream (issue 23,
points 1 and 3 in the window): Record with two ports open writes one capture (format 2.0) with
a stream per port; opening it gives two replay pages, each named by its port, whose frame
counts are the recording's per stream; one transport seeks and pauses both on one clock.
Pty peers play the chassis (frames from tests/wire.py)."""
from __future__ import annotations

import os
import re
import threading
import time

import pytest
from test_multi_port import frames, make_window, pages_on_ptys  # noqa: F401 - fixtures below
from wire import uplink

from assistant import capture

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")

COUNTS = (30, 45)  # frames per port: different, so that a swapped stream shows


@pytest.fixture
def settings(tmp_path):
    from PySide6.QtCore import QSettings
    return QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)


@pytest.fixture
def window(qtbot, settings, tmp_path):
    w = make_window(qtbot, settings, tmp_path)
    for page in w.pages:
        page.capture.interactive = False
    yield w
    w.close()



def sent_by(port: int) -> list[bytes]:
    """Port ``port``'s chassis: frame k has vx = 1000 * port + k mm/s (distinct everywhere)."""
    return [uplink(vx=1000 * port + k + 1) for k in range(COUNTS[port])]


def feed(peer, data: list[bytes], period: float = 0.01) -> None:
    """Write ``data`` a frame every ``period`` s (100 frames/s: the replay lasts a while)."""
    start = time.monotonic()
    for k, frame in enumerate(data):
        delay = start + k * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        peer.write(frame)


def record_two_ports(qtbot, window, peers, tmp_path) -> tuple[str, list[str]]:
    pages, wires = pages_on_ptys(qtbot, window, peers, 2)
    for page in pages:
        page.capture.interactive = False
    c = pages[0].capture
    c.set_folder(str(tmp_path / "rec"))
    assert c.together()  # the default: one capture for every port
    assert c.start_recording()
    shared = [p.capture.recorder for p in pages]
    assert all(r is not None for r in shared) and shared[0].path == shared[1].path
    feeders = [threading.Thread(target=feed, args=(w.peer, sent_by(port)), daemon=True)
               for port, w in enumerate(wires)]
    for f in feeders:
        f.start()
    for f in feeders:
        f.join(30)
    qtbot.waitUntil(lambda: [frames(p) for p in pages] == list(COUNTS), timeout=15000)
    path = pages[1].capture.stop_recording()  # either port's Record stops the one capture
    assert path is not None and all(p.capture.recorder is None for p in pages)
    return path, [w.peer.path for w in wires]


def test_two_open_ports_record_one_capture_with_a_stream_each(qtbot, window, peers, tmp_path):
    path, ports = record_two_ports(qtbot, window, peers, tmp_path)
    assert re.fullmatch(r"wheeltec-\d{8}-\d{6}(-\d+)?\.wtcap", os.path.basename(path))  # no tag
    with capture.open_capture(path) as cap:
        assert cap.header["version"] == "2.0"
        assert [s["port"] for s in cap.streams] == ports
    for port in range(2):
        with capture.open_capture(path, port) as one:
            rx = b"".join(r.data for r in one.records() if r.kind == capture.RX)
        assert rx == b"".join(sent_by(port))


def test_one_capture_per_port_when_chosen(qtbot, window, peers, tmp_path):
    pages, wires = pages_on_ptys(qtbot, window, peers, 2)
    c = pages[0].capture
    c.set_folder(str(tmp_path / "rec"))
    c.together_action.setChecked(False)  # File → Record every port into one capture: off
    assert not c.together() and not pages[1].capture.together()
    assert c.start_recording()
    assert pages[1].capture.recorder is None  # this port only, its file named after it
    wires[0].peer.write(b"".join(sent_by(0)))
    qtbot.waitUntil(lambda: frames(pages[0]) == COUNTS[0], timeout=15000)
    path = c.stop_recording()
    assert path.endswith("-" + window.port_tag(pages[0]) + capture.SUFFIX)
    with capture.open_capture(path) as cap:
        assert not cap.multi


def test_a_capture_of_two_ports_replays_as_two_pages(qtbot, window, peers, tmp_path):
    path, ports = record_two_ports(qtbot, window, peers, tmp_path)
    window.close_page(1)
    window.close_port()
    first = window.pages[0].capture
    first.set_speed(0.0)  # as fast as it reads: every stream, not only the first
    assert first.open_capture(path)
    assert len(window.pages) == 2 and window.page is window.pages[0]
    players = [p.capture.player for p in window.pages]
    assert [pl.stream for pl in players] == [0, 1]
    assert all(pl.speed == 0.0 for pl in players)
    qtbot.waitUntil(lambda: all(pl.finished for pl in players), timeout=15000)
    for page in window.pages:
        page.connection.drain()
    qtbot.waitUntil(lambda: [frames(p) for p in window.pages] == list(COUNTS), timeout=10000)
    # each page named by the port its stream was (once its queued status has come)
    names = [os.path.basename(x) for x in ports]
    qtbot.waitUntil(lambda: [p.port_name() for p in window.pages] == names, timeout=5000)
    assert all(os.path.basename(x) in p.title() for p, x in zip(window.pages, ports))
    # Close capture on either page ends the replay of both
    window.pages[1].capture.close_capture()
    qtbot.waitUntil(lambda: all(p.capture.player is None for p in window.pages), timeout=10000)


def test_a_capture_of_two_ports_reopened_takes_the_idle_tab_rather_than_adding_one(
        qtbot, window, peers, tmp_path):
    path, _ = record_two_ports(qtbot, window, peers, tmp_path)
    for page in window.pages:  # both ports closed: the second tab stays, idle
        page.close_port()
    qtbot.waitUntil(lambda: all(not p.port_name() for p in window.pages), timeout=5000)
    second = window.pages[1]
    assert window.pages[0].capture.open_capture(path)
    assert len(window.pages) == 2 and window.pages[1] is second
    assert [p.capture.player.stream for p in window.pages] == [0, 1]
    window.pages[0].capture.close_capture()
    qtbot.waitUntil(lambda: all(p.capture.player is None for p in window.pages), timeout=10000)


def test_one_transport_seeks_and_pauses_every_stream_on_one_clock(qtbot, window, peers,
                                                                   tmp_path):
    path, _ports = record_two_ports(qtbot, window, peers, tmp_path)
    window.close_page(1)
    window.close_port()
    first = window.pages[0].capture
    first.set_speed(0.25)  # slow: the replay is still going when the test acts
    assert first.open_capture(path)
    second = window.pages[1].capture
    players = [first.player, second.player]
    assert all(pl.speed == 0.25 for pl in players)
    second.toggle_play()  # the second page's Pause pauses both
    assert all(pl.paused for pl in players)
    assert players[0].position_s == players[1].position_s  # one clock, not two
    generations = [pl.generation for pl in players]
    second.seek(0.2)  # the second page's slider moves both
    assert [pl.generation for pl in players] == [g + 1 for g in generations]
    assert [pl.position_s for pl in players] == [0.2, 0.2]
    first.toggle_play()  # play both, then pause: still one clock
    assert not any(pl.paused for pl in players)
    first.toggle_play()
    assert all(pl.paused for pl in players)
    assert players[0].position_s == players[1].position_s
    first.set_speed(2.0)  # the speed is every stream's
    assert [pl.speed for pl in players] == [2.0, 2.0]
    assert second.transport_bar.speed_combo.currentData() == 2.0
    first.close_capture()
    qtbot.waitUntil(lambda: all(p.capture.player is None for p in window.pages), timeout=10000)


def test_a_port_closed_while_recording_leaves_the_other_recording(qtbot, window, peers,
                                                                   tmp_path):
    pages, wires = pages_on_ptys(qtbot, window, peers, 2)
    c = pages[0].capture
    c.set_folder(str(tmp_path / "rec"))
    assert c.start_recording()
    wires[0].peer.write(sent_by(0)[0])
    qtbot.waitUntil(lambda: frames(pages[0]) == 1, timeout=10000)
    pages[0].close_port()  # this stream records its close; the capture goes on
    assert pages[1].capture.recorder is not None
    wires[1].peer.write(b"".join(sent_by(1)))
    qtbot.waitUntil(lambda: frames(pages[1]) == COUNTS[1], timeout=15000)
    path = pages[1].capture.stop_recording()
    for stream, want in ((0, sent_by(0)[:1]), (1, sent_by(1))):
        with capture.open_capture(path, stream) as one:
            records = list(one.records())
        assert b"".join(r.data for r in records if r.kind == capture.RX) == b"".join(want)
    with capture.open_capture(path, 0) as one:
        assert any(r.kind == capture.EVENT and b'"close"' in r.data for r in one.records())


def test_a_full_disk_stops_the_one_capture_though_the_tab_that_began_it_is_closed(
        qtbot, window, peers, tmp_path):
    from peers import Streaming
    pages, wires = pages_on_ptys(qtbot, window, peers, 2)
    c = pages[1].capture  # the second tab begins it, then is closed
    c.set_folder(str(tmp_path / "rec"))
    assert c.start_recording()
    owner = pages[0].capture.recorder.owner
    window.close_page(1)
    assert pages[0].capture.recorder is not None  # the first port records on
    with Streaming(wires[0].peer, uplink(vx=9), period=0.01):
        qtbot.waitUntil(lambda: owner.bytes_written > 24 * 5, timeout=5000)
        full = os.open("/dev/full", os.O_WRONLY)
        try:
            with qtbot.waitSignal(pages[0].capture.message, timeout=5000,
                                  check_params_cb=lambda t: t.startswith("Recording stopped")):
                os.dup2(full, owner._writer._fd)  # the disk is full from the next write on
        finally:
            os.close(full)
    assert pages[0].capture.recorder is None
    assert os.path.getsize(owner.path) > 0  # what was written stays


def test_the_one_capture_choice_is_in_file_once_there_are_two_ports(qtbot, window, peers):
    first = window.pages[0].capture
    assert not first.together_action.isVisible()  # one port: File as it always was
    window.add_port()
    assert window.pages[1].capture.together_action.isVisible()
    assert window.pages[1].capture.together_action.isChecked()  # the default
    window.select_page(0)  # back to the first port (no port opened meanwhile)
    assert first.together_action.isVisible() and first.together_action in \
        window.file_menu.actions()
    window.close_page(1)
    assert not first.together_action.isVisible()
