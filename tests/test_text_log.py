"""The text log (File → Log to text file…, monitor --log): what the pane shows, line by line
with its time, appended, flushed per line, rotated, through a reconnect; a failed write ends
the log and nothing else."""
from __future__ import annotations

import errno
import io
import os
import sys

import pytest
from wire import uplink

from assistant.link.core import Gap, Received
from assistant.protocol.parser import StreamParser
from assistant.session.log import TrafficLog
from assistant.session.text_log import (EVENT_TAG, LineWords, TextLog, TextLogOptions,
                                        entry_lines, rotated_name)

posix_only = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")


def received(parser: StreamParser, data: bytes, t: float, offset: int) -> Received:
    return Received(t=t, mono=t, offset=offset, data=data, batch=parser.feed(data))


def a_log(frames: int = 3, stray: bytes = b"") -> TrafficLog:
    log = TrafficLog()
    parser = StreamParser()
    data = stray + b"".join(uplink(vx=i) for i in range(frames))
    log.ingest([received(parser, data, 1_700_000_000.25, 0)])
    return log


def lines_of(path) -> list[str]:
    with open(path, encoding="utf-8") as f:
        return f.read().splitlines()


# -- the lines -------------------------------------------------------------------------------

def test_a_frame_line_is_stamp_tag_hex_and_reading_and_hex_only_leaves_the_reading_out():
    e = a_log(1).entries_since(0)[0]
    full, = entry_lines(e)
    bare, = entry_lines(e, decoded=False)
    hexes = uplink(vx=0).hex(" ").upper()
    assert bare.endswith("RX " + hexes) and bare[12] == " "  # HH:MM:SS.mmm
    assert full.startswith(bare + "  flag_stop 0  vx 0.000 m/s")


def test_a_long_stray_run_is_cut_as_the_pane_cuts_it_and_the_words_are_the_callers():
    log = a_log(1, stray=bytes(range(0x30, 0x30 + 70)))
    stray = [e for e in log.entries_since(0) if e.kind == "stray"][0]
    lines = entry_lines(stray)
    assert len(lines) == 3 and all(" ?? " in line for line in lines)
    assert lines[0].endswith("|0123456789:;<=>?@ABCDEFGHIJKLMNO|")
    gap = TrafficLog()
    gap.ingest([Gap(t_lost=5.0, t_back=9.0, offset=0)])
    line, = entry_lines(gap.entries_since(0)[0], words=LineWords(gap="链路中断 {seconds} 秒"))
    assert line.endswith("-- 链路中断 4.0 秒 --")


# -- the file --------------------------------------------------------------------------------

def test_the_log_appends_in_utf8_and_writes_each_line_as_it_comes(tmp_path):
    path = tmp_path / "log.txt"
    path.write_text("earlier session\n", encoding="utf-8")
    log = a_log(0)
    parser = StreamParser()
    text_log = TextLog(TextLogOptions(str(path)), words=LineWords(gap="链路中断 {seconds} 秒"))
    text_log.start_at(log.next_seq)
    for i in range(3):
        log.ingest([received(parser, uplink(vx=i), 100.0 + i, 24 * i)])
        text_log.follow(log)
        assert len(lines_of(path)) == 2 + i  # there on disk before the next one comes
    text_log.event(104.0, "端口丢失")
    text_log.close()
    got = lines_of(path)
    assert got[0] == "earlier session" and got[-1].endswith(f" {EVENT_TAG} 端口丢失")
    assert [line.split(" RX ")[1][:2] for line in got[1:4]] == ["7B"] * 3


def test_the_log_rotates_past_its_size_and_keeps_k_older_files(tmp_path):
    path = str(tmp_path / "log.txt")
    options = TextLogOptions(path, rotate_mb=1000 / 2**20, keep=2)  # 1000 bytes a file
    text_log = TextLog(options)
    line = "x" * 99  # 100 bytes with its newline
    for i in range(55):
        assert text_log.write_lines([f"{i:02d}" + line[2:]]) == 1
    text_log.close()
    sizes = [os.path.getsize(p) for p in (path, rotated_name(path, 1), rotated_name(path, 2))]
    assert sizes == [500, 1000, 1000]
    assert not os.path.exists(rotated_name(path, 3))  # the oldest went
    assert lines_of(path)[0].startswith("50") and lines_of(rotated_name(path, 2))[0].startswith("30")
    assert text_log.rotations == 5


class FullDisk(io.StringIO):
    def __init__(self, room: int) -> None:
        super().__init__()
        self.room = room

    def write(self, s: str) -> int:
        if self.tell() + len(s) > self.room:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return super().write(s)


def test_a_failed_write_ends_the_log_with_one_clear_line_and_nothing_after(tmp_path):
    text_log = TextLog(TextLogOptions(str(tmp_path / "log.txt")),
                       opener=lambda _path: FullDisk(250))
    assert text_log.write_lines(["a" * 99] * 5) == 2
    assert not text_log.active
    assert str(text_log.failure) == f"The text log {tmp_path / 'log.txt'} stopped: No space left on device"
    assert text_log.write_lines(["b"]) == 0


def test_options_out_of_range_are_refused_in_one_line():
    for kwargs in ({"path": ""}, {"path": "x", "keep": -1}, {"path": "x", "rotate_mb": -1.0},
                   {"path": "x", "rotate_mb": float("nan")}):
        with pytest.raises(ValueError):
            TextLogOptions(**kwargs)


# -- the window ------------------------------------------------------------------------------

@pytest.fixture
def window(qtbot, tmp_path):
    from PySide6.QtCore import QSettings

    from assistant.ui.hotplug import PortWatcher
    from assistant.ui.main_window import MainWindow
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    w = MainWindow(settings, watcher=PortWatcher(scan=lambda: [], interval_ms=1000))
    qtbot.addWidget(w)
    w.show()
    yield w
    w.close()


def state(window):
    status = window.controller.status
    return status.state if status is not None else None


def pane_lines(window) -> list[str]:
    painter = window.receive_pane.delegate
    return ["".join(t for t, _ in painter.runs(row)).rstrip()
            for row in window.receive_pane.view.rows]


def settle(qtbot, window) -> None:
    """Everything the link read is in the session, the pane and the log."""
    def done():
        window.drain()
        return not window.controller.backlog and not window.receive_pane.behind(window.session)
    qtbot.waitUntil(done, timeout=5000)


def feed(qtbot, window, peer, frames: list[bytes]) -> None:
    for i in range(0, len(frames), 50):
        peer.write(b"".join(frames[i:i + 50]))
        qtbot.wait(20)  # a few reads, as a chassis streams


@posix_only
def test_the_text_log_is_the_panes_lines_for_1000_frames_through_a_reconnect(qtbot, window,
                                                                             tmp_path):
    from peers import PtyPeer

    from assistant.link import LineSettings, LinkState
    path = str(tmp_path / "log.txt")
    port = str(tmp_path / "ttyUSB0")
    first, second = PtyPeer(link=port), None
    frames = [uplink(vx=i % 500, vz=-i) for i in range(1000)]
    try:
        assert window.text_log.start(TextLogOptions(path))
        window.open_port(LineSettings(port), True)
        qtbot.waitUntil(lambda: state(window) == LinkState.OPEN, timeout=5000)
        feed(qtbot, window, first, frames[:500])
        settle(qtbot, window)
        first.close()  # unplugged
        qtbot.waitUntil(lambda: state(window) == LinkState.RECONNECTING,
                        timeout=5000)
        assert window.text_log.log is not None  # the reconnect does not close it
        second = PtyPeer(link=port)
        sent = 500
        while state(window) != LinkState.OPEN:  # streaming, as a chassis that is back
            assert sent < 700, "the link did not come back"
            second.write(frames[sent])
            sent += 1
            qtbot.wait(20)
        # (what came before the port was open again may have been flushed by the open)
        at_least = 1000 - (sent - 500)
        feed(qtbot, window, second, frames[sent:])
        qtbot.waitUntil(lambda: settle(qtbot, window) or
                        sum(" RX 7B " in line for line in pane_lines(window)) >= at_least,
                        timeout=8000)
        settle(qtbot, window)
        window.text_log.follow()
        logged = lines_of(path)
        shown = pane_lines(window)
        events = [line for line in logged if f" {EVENT_TAG} " in line]
        assert [line for line in logged if f" {EVENT_TAG} " not in line] == shown
        assert at_least <= sum(" RX 7B " in line for line in shown) <= 1000
        assert any("-- link lost for" in line for line in shown)  # the gap, in both
        assert [e.split(f" {EVENT_TAG} ")[1].split(":")[0] for e in events] == \
            ["log started", "port open", "port lost", "port back"]
    finally:
        window.close_port()
        first.close()
        if second:
            second.close()


def test_a_failed_write_stops_the_log_says_so_and_leaves_the_link_running(qtbot, window,
                                                                          tmp_path, monkeypatch):
    from assistant.link import LineSettings, LinkState
    from assistant.session import text_log
    disk = FullDisk(300)
    monkeypatch.setattr(text_log, "_append", lambda _path: disk)
    window.text_log.action.trigger()  # File → Log to text file…
    dialog = window.text_log.dialog
    dialog.path_edit.setText(str(tmp_path / "log.txt"))
    dialog.accept()
    assert window.text_log.action.isChecked()
    window.open_port(LineSettings("sim://diff"), True)
    qtbot.waitUntil(lambda: window.text_log.log is None, timeout=8000)  # the disk filled
    assert not window.text_log.action.isChecked()
    assert "No space left on device" in window.text_log.failure_box.text()
    assert window.controller.status.state == LinkState.OPEN
    before = window.session.stats.frames
    qtbot.waitUntil(lambda: window.session.stats.frames > before + 5, timeout=5000)


def test_a_folder_that_is_not_there_is_said_in_the_dialog_and_nothing_starts(qtbot, window,
                                                                            tmp_path):
    window.text_log.action.trigger()
    dialog = window.text_log.dialog
    dialog.path_edit.setText(str(tmp_path / "gone" / "log.txt"))
    dialog.accept()
    assert dialog.isVisible() and "does not exist" in dialog.error.text()
    assert window.text_log.log is None and not window.text_log.action.isChecked()


# -- the command line ------------------------------------------------------------------------

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def monitor(*argv: str, limit: int | None = None):
    import subprocess

    def limit_files() -> None:
        import resource
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return subprocess.run([sys.executable, "-m", "assistant", "monitor", "sim://diff",
                           "--duration", "1.5", *argv], capture_output=True, text=True,
                          timeout=60, cwd=ROOT, stdin=subprocess.DEVNULL,
                          preexec_fn=limit_files if limit else None)


def test_monitor_log_writes_the_panes_lines_and_rotates(tmp_path):
    path = tmp_path / "m.log"
    run = monitor("--log", str(path), "--log-rotate-mb", str(1500 / 2**20), "--log-keep", "1")
    assert run.returncode == 0, run.stderr
    older, newest = lines_of(rotated_name(str(path), 1)), lines_of(path)
    assert 1000 < os.path.getsize(rotated_name(str(path), 1)) <= 1500
    assert not os.path.exists(rotated_name(str(path), 2))
    rx = [line for line in older + newest if " RX 7B " in line]
    assert rx and all(line.endswith(" 7D") for line in rx)  # hex only, by default
    decoded = tmp_path / "d.log"
    assert monitor("--log", str(decoded), "--log-decoded").returncode == 0
    got = lines_of(decoded)
    assert got[0].endswith(f"{EVENT_TAG} log started: sim://diff")
    assert all("  flag_stop " in line for line in got if " RX 7B " in line)


@pytest.mark.skipif(os.name != "posix", reason="RLIMIT_FSIZE is POSIX")
def test_monitor_says_a_failed_log_once_and_monitors_on_with_status_4(tmp_path):
    run = monitor("--log", str(tmp_path / "m.log"), "--log-decoded", limit=2048)
    assert run.returncode == 4
    said = [line for line in run.stderr.splitlines() if "text log" in line]
    assert said == [f"wheeltec-assistant: error: The text log {tmp_path / 'm.log'} stopped: "
                    "File too large"]
    assert run.stdout.count(" uplink ") > 20  # the monitor went on after it (1.5 s at 20 Hz)
    assert "summary" in run.stdout


def test_monitor_refuses_a_log_it_cannot_write_before_the_port_opens(tmp_path):
    run = monitor("--log", str(tmp_path / "gone" / "m.log"))
    assert run.returncode == 2 and "does not exist" in run.stderr and "open:" not in run.stderr


def test_the_text_log_speaks_the_windows_language_as_the_pane_does(qtbot, tmp_path, qapp):
    from PySide6.QtCore import QSettings

    from assistant.link import LineSettings, LinkState
    from assistant.ui.hotplug import PortWatcher
    from assistant.ui.translation import Translations
    from assistant.ui.main_window import MainWindow
    translations = Translations(qapp)
    w = MainWindow(QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat),
                   watcher=PortWatcher(scan=lambda: [], interval_ms=1000),
                   translations=translations)
    qtbot.addWidget(w)
    try:
        w.show()
        w.set_language("zh")
        qapp.processEvents()  # the LanguageChange
        assert w.text_log.action.text() == "记录到文本文件(&T)…"
        path = tmp_path / "log.txt"
        w.open_port(LineSettings("sim://diff"), True)
        qtbot.waitUntil(lambda: state(w) == LinkState.OPEN, timeout=5000)
        assert w.text_log.start(TextLogOptions(str(path)))
        qtbot.waitUntil(lambda: len(lines_of(path)) > 5, timeout=5000)
        w.text_log.stop()
        got = lines_of(path)
        assert got[0].endswith("## 日志开始: sim://diff") and got[-1].endswith("## 日志停止")
        assert w.text_log._words().gap == "连接中断 {seconds} s"  # the pane's own words
        assert all(" RX 7B " in line for line in got[1:-1])
    finally:
        w.close_port()
        w.close()
        translations.install("en")


@posix_only
def test_each_port_logs_its_own_pane_and_two_never_share_a_file(qtbot, window, peers, tmp_path):
    from assistant.link import LineSettings, LinkState
    pages = [window.pages[0], window.add_port()]
    far = [peers(), peers()]
    paths = [str(tmp_path / "a.txt"), str(tmp_path / "b.txt")]
    try:
        for page, peer, path in zip(pages, far, paths):
            assert page.text_log.start(TextLogOptions(path))
            page.open_port(LineSettings(peer.path), False)
            qtbot.waitUntil(lambda p=page: state(p) == LinkState.OPEN, timeout=5000)
        for k, (page, peer) in enumerate(zip(pages, far)):
            feed(qtbot, page, peer, [uplink(vx=100 * (k + 1) + i) for i in range(40)])
        for page in pages:
            def arrived(p=page) -> bool:
                p.drain()
                return p.session.stats.frames >= 40
            qtbot.waitUntil(arrived, timeout=5000)
            settle(qtbot, page)
            page.text_log.follow()
        for i, (page, path) in enumerate(zip(pages, paths)):  # each file: its page's lines
            window.select_page(i)  # (a page out of sight makes its pane's rows when shown)
            settle(qtbot, page)
            page.text_log.follow()
            logged = [line for line in lines_of(path) if f" {EVENT_TAG} " not in line]
            assert logged == pane_lines(page) and sum(" RX 7B " in line for line in logged) == 40
        assert lines_of(paths[0]) != lines_of(paths[1])
        # File → Log to text file… is the driven page's
        window.select_page(1)
        actions = window.file_menu.actions()
        assert pages[1].text_log.action in actions and pages[0].text_log.action not in actions
        assert window.text_log is pages[1].text_log
        # the second page asked to log into the first page's file: refused, the first goes on
        pages[1].text_log.stop()
        assert not pages[1].text_log.start(TextLogOptions(paths[0]))
        assert pages[1].text_log.log is None and pages[0].text_log.log is not None
        assert "is the text log of" in pages[1].text_log.failure_box.text()
        # and its dialog offers a file of its own beside the one in use
        window.settings.setValue("textLog/path", paths[0])
        pages[1].text_log.action.trigger()
        dialog = pages[1].text_log.dialog
        offered = dialog.path_edit.text()
        assert offered != paths[0] and offered.startswith(str(tmp_path / "a."))
        dialog.path_edit.setText(paths[0])
        dialog.accept()  # typed back in by hand: said in the dialog, nothing starts
        assert "is the text log of" in dialog.error.text() and pages[1].text_log.log is None
        dialog.reject()
    finally:
        for page in pages:
            page.close_port()
