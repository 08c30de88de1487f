"""Getting the device back: promptly, without leaking, and never by writing to whatever else
turned up at the same path."""
from __future__ import annotations

import os
import threading
import time

import pytest
from peers import LinkRunner, PtyPeer, Recorder, Streaming
from wire import MANUAL_UPLINK, STOP_COMMAND

from assistant.link import LineSettings, Link, LinkState
from assistant.traffic import Gap, Received, Sent
from assistant.link import core

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")
linux_only = pytest.mark.skipif(not os.path.isdir("/proc/self/fd"), reason="/proc/self/fd")


def reconnected(rec: Recorder) -> bool:
    return rec.statuses[-1].state == LinkState.OPEN and "reconnected" in rec.statuses[-1].reason


def after_last_gap(rec: Recorder) -> list:
    with rec.cond:
        items = list(rec.traffic)
    last = max(i for i, t in enumerate(items) if isinstance(t, Gap))
    return items[last + 1:]


def first_frame_after_gap(rec: Recorder) -> Received | None:
    for item in after_last_gap(rec):
        if isinstance(item, Received) and item.batch.frame_count:
            return item
    return None


def lose(rec: Recorder, peer: PtyPeer) -> None:
    peer.close()
    rec.wait(lambda r: r.statuses[-1].state == LinkState.RECONNECTING)


def test_a_new_pty_at_the_path_that_does_not_answer_like_a_chassis_is_never_written_to(tmp_path):
    path = str(tmp_path / "wheeltec_controller")
    first = PtyPeer(link=path)
    rec = Recorder()
    link = Link(LineSettings(path), rec)
    stranger = chassis = None
    try:
        with LinkRunner(link):
            rec.wait_state(LinkState.OPEN)
            link.set_command(vx=0.2)
            first.read_until(lambda b: STOP_COMMAND not in b and len(b) >= 11)
            lose(rec, first)
            stranger = PtyPeer(link=path)  # a terminal that took the path: it types a prompt
            stranger.write(b"user@host:~$ ")
            rec.wait(lambda r: any("did not answer like a chassis" in n for n in r.notices),
                     timeout=core.ANSWER_S + 2)
            assert stranger.read_for(0.5) == b""  # not one byte, not a zero frame
            assert rec.statuses[-1].state == LinkState.RECONNECTING
            assert stranger.received == b""
            # The chassis comes back: taken at once, and told to stand still.
            chassis = PtyPeer(link=path)
            with Streaming(chassis, MANUAL_UPLINK):
                rec.wait(reconnected)
                chassis.read_until(lambda b: STOP_COMMAND in b)
        assert stranger.received == b""
    finally:
        for p in (first, stranger, chassis):
            if p:
                p.close()


def test_a_reused_pty_number_is_not_written_to(tmp_path):
    """The peer is killed, and the next pty opened on the machine gets its number."""
    first = PtyPeer()
    path = first.device
    rec = Recorder()
    link = Link(LineSettings(path), rec)
    strangers = []
    try:
        with LinkRunner(link):
            rec.wait_state(LinkState.OPEN)
            first.read_until(lambda b: True, timeout=0.1)
            first.close()
            rec.wait(lambda r: r.statuses[-1].state == LinkState.RECONNECTING)
            while len(strangers) < 4:
                strangers.append(PtyPeer())
                if strangers[-1].device == path:
                    break
            else:
                pytest.skip("the pty number was not reused here")
            stranger = strangers[-1]
            rec.wait(lambda r: any("did not answer like a chassis" in n for n in r.notices),
                     timeout=core.ANSWER_S + 2)
            assert stranger.read_for(0.3) == b""
            # While the same node stays it is not listened to again (a terminal's keys are
            # not for us): no second notice.
            time.sleep(0.6)
            assert sum("did not answer" in n for n in rec.notices) == 1
        assert stranger.received == b""
    finally:
        first.close()
        for p in strangers:
            p.close()


def test_a_chassis_that_answers_is_heard_before_anything_is_written(tmp_path):
    path = str(tmp_path / "ttyWHEELTEC")
    first = PtyPeer(link=path)
    rec = Recorder()
    second = None
    try:
        with LinkRunner(Link(LineSettings(path), rec)):
            rec.wait_state(LinkState.OPEN)
            lose(rec, first)
            second = PtyPeer(link=path)
            with Streaming(second, MANUAL_UPLINK):
                rec.wait(reconnected)
                second.read_until(lambda b: STOP_COMMAND in b)
            rec.wait(lambda r: any(isinstance(t, Sent) for t in after_last_gap(r)))
            items = after_last_gap(rec)
            kinds = [type(t) for t in items if isinstance(t, (Received, Sent))]
            assert kinds[0] is Received and items[0].batch.frame_count >= 1, items[:3]
            assert Sent in kinds
    finally:
        first.close()
        if second:
            second.close()


def test_a_link_that_is_not_a_chassis_takes_the_device_back_without_writing(tmp_path):
    """Plain-text mode (no stop frame): nothing is written on reconnect, so nothing to check."""
    path = str(tmp_path / "ttyGPS")
    first = PtyPeer(link=path)
    rec = Recorder()
    second = None
    try:
        with LinkRunner(Link(LineSettings(path), rec, zero_on_close=False)):
            rec.wait_state(LinkState.OPEN)
            lose(rec, first)
            second = PtyPeer(link=path)
            rec.wait(reconnected, timeout=2)
            second.write(b"$GPGGA,hello\r\n")
            rec.wait(lambda r: any(isinstance(t, Received) for t in after_last_gap(r)))
            assert second.read_for(0.3) == b""
    finally:
        first.close()
        if second:
            second.close()


def test_retry_now_ends_the_wait_at_once(tmp_path, monkeypatch):
    """What the window's port watcher calls on hotplug (the only prompt for a COM port)."""
    monkeypatch.setattr(core, "RECONNECT_INTERVAL_S", 30.0)
    monkeypatch.setattr(core, "WATCH_S", 30.0)
    path = str(tmp_path / "ttyACM9")
    first = PtyPeer(link=path)
    rec = Recorder()
    link = Link(LineSettings(path), rec)
    second = None
    try:
        with LinkRunner(link):
            rec.wait_state(LinkState.OPEN)
            lose(rec, first)
            time.sleep(0.1)  # the loop is in its (now 30 s) wait
            second = PtyPeer(link=path)
            with Streaming(second, MANUAL_UPLINK):
                time.sleep(0.2)
                assert not reconnected(rec)  # nothing looked yet
                link.retry_now()
                rec.wait(reconnected, timeout=2)
    finally:
        first.close()
        if second:
            second.close()


def _fds() -> int:
    return len(os.listdir("/proc/self/fd"))


@linux_only
def test_fifty_unplug_replug_cycles_are_prompt_and_leak_no_fd_or_thread(tmp_path, monkeypatch):
    # Prompt means the path watch took the node back, not the next full attempt: with those
    # 30 s apart, any return well within that was the watch, however loaded the machine
    # (bench/reconnect.py measures how prompt: a frame every 50 ms, a stat poll every 20 ms).
    monkeypatch.setattr(core, "RECONNECT_INTERVAL_S", 30.0)
    path = str(tmp_path / "wheeltec_controller")
    peer = PtyPeer(link=path)
    rec = Recorder()
    link = Link(LineSettings(path), rec)
    latencies = []
    runner = LinkRunner(link)
    try:
        runner.__enter__()
        rec.wait_state(LinkState.OPEN)
        chassis = Streaming(peer, MANUAL_UPLINK)
        chassis.start()
        rec.wait(lambda r: len(r.frames()) >= 1)
        fds, threads = _fds(), threading.active_count()
        for _ in range(50):
            chassis.stop()
            lose(rec, peer)
            time.sleep(0.1)  # unplugged a while: the link is waiting, not in its first look
            peer = PtyPeer(link=path)
            back = time.monotonic()  # the node reappears
            chassis = Streaming(peer, MANUAL_UPLINK)
            chassis.start()
            rec.wait(lambda r: reconnected(r) and first_frame_after_gap(r) is not None,
                     timeout=15)
            latencies.append(first_frame_after_gap(rec).mono - back)
        assert _fds() == fds
        assert threading.active_count() == threads
        chassis.stop()
    finally:
        runner.stop()
        peer.close()
    assert max(latencies) < 15, latencies


def test_a_hotplug_in_the_window_makes_its_reconnecting_link_look_at_once(qtbot, tmp_path,
                                                                         monkeypatch):
    """The window's port watcher is the prompt (on Windows the only one: a COM port is no
    file to watch): the list changing makes the reconnecting link look at once."""
    from PySide6.QtCore import QSettings

    from assistant.ui.hotplug import PortWatcher
    from assistant.ui.main_window import MainWindow
    monkeypatch.setattr(core, "RECONNECT_INTERVAL_S", 30.0)
    monkeypatch.setattr(core, "WATCH_S", 30.0)
    watcher = PortWatcher(scan=lambda: [], interval_ms=50)
    window = MainWindow(QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat),
                        watcher=watcher)
    qtbot.addWidget(window)
    path = str(tmp_path / "ttyUSB0")
    first = PtyPeer(link=path)
    second = None
    states = []
    window.controller.status_changed.connect(lambda s: states.append(s.state))
    try:
        window.open_port(LineSettings(path), True)
        qtbot.waitUntil(lambda: LinkState.OPEN in states, timeout=3000)
        first.close()
        qtbot.waitUntil(lambda: states[-1] == LinkState.RECONNECTING, timeout=3000)
        qtbot.wait(100)
        second = PtyPeer(link=path)
        with Streaming(second, MANUAL_UPLINK):
            qtbot.wait(200)
            assert states[-1] == LinkState.RECONNECTING  # nothing looked yet
            with qtbot.waitSignal(watcher.ports_changed, timeout=3000):
                watcher.start()  # its first scan is a change of the list
            qtbot.waitUntil(lambda: states[-1] == LinkState.OPEN, timeout=2000)
    finally:
        window.close_port()
        window.close()
        watcher.stop()
        first.close()
        if second:
            second.close()
