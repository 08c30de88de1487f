"""Open without a reset (issue 25.4): DTR and RTS held from the first moment of the open and
through the close, and the chassis's restart said when it happened anyway.

A pty has no modem lines: TIOCMGET on either side fails with ENOTTY (checked on this
machine's 6.18 kernel), so the order of what the port does cannot be read back from one.
``KernelTty`` below records every call pyserial and the assistant make on the port's file
descriptor (os.open, the TIOCM ioctls, tcsetattr, os.close; the pty serves the termios
calls for real) and keeps the modem lines as Linux does (drivers/tty/tty_port.c): the open
raises DTR and RTS, TIOCMBIS/TIOCMBIC set and clear them, the last close lowers both while
HUPCL is set.  What the board sees is the list of line states, in order.
"""
from __future__ import annotations

import os
import sys
import threading
import time

import numpy as np
import pytest

from assistant.link import LineSettings, Link
from assistant.link import line as line_module
from assistant.link.ports import is_chassis_port
from assistant.link.restart_watch import RestartWatch
from assistant.sim import SimConfig
from assistant.sim.serve import serve_pty

try:
    import termios
except ImportError:  # Windows: every test that uses it is @posix
    termios = None

posix = pytest.mark.skipif(os.name != "posix", reason="ptys and termios are POSIX")


class KernelTty:
    """The modem lines of one tty as the kernel keeps them, and the calls made on it."""

    def __init__(self, monkeypatch, path: str) -> None:
        import fcntl
        self.path = path
        self.fds: set[int] = set()
        self.dtr = self.rts = False
        self.hupcl = True
        self.calls: list[tuple[str, bool, bool]] = []  # (call, DTR, RTS after it)
        real_open, real_close = os.open, os.close
        real_ioctl, real_tcsetattr = fcntl.ioctl, termios.tcsetattr

        def fake_open(path, flags, *args, **kwargs):
            fd = real_open(path, flags, *args, **kwargs)
            if os.path.realpath(path) == os.path.realpath(self.path):
                self.fds.add(fd)
                self.dtr = self.rts = True  # tty_port_block_til_ready: tty_port_raise_dtr_rts
                self._note("open")
            return fd

        def fake_close(fd):
            if fd in self.fds:
                self.fds.discard(fd)
                if self.hupcl:  # tty_port_shutdown: C_HUPCL -> tty_port_lower_dtr_rts
                    self.dtr = self.rts = False
                self._note("close")
            return real_close(fd)

        def fake_ioctl(fd, request, arg=0, *rest):
            if fd in self.fds and request in (termios.TIOCMBIS, termios.TIOCMBIC,
                                              termios.TIOCMSET, termios.TIOCMGET):
                bits = int.from_bytes(arg, sys.byteorder) if isinstance(arg, bytes) else arg
                on = request != termios.TIOCMBIC
                if request == termios.TIOCMSET:
                    self.dtr, self.rts = bool(bits & termios.TIOCM_DTR), bool(bits & termios.TIOCM_RTS)
                elif request != termios.TIOCMGET:
                    if bits & termios.TIOCM_DTR:
                        self.dtr = on
                    if bits & termios.TIOCM_RTS:
                        self.rts = on
                self._note({termios.TIOCMBIS: "TIOCMBIS", termios.TIOCMBIC: "TIOCMBIC",
                            termios.TIOCMSET: "TIOCMSET", termios.TIOCMGET: "TIOCMGET"}[request])
                if request == termios.TIOCMGET:
                    value = (termios.TIOCM_DTR if self.dtr else 0) | (
                        termios.TIOCM_RTS if self.rts else 0)
                    return value.to_bytes(len(arg), sys.byteorder)
                return arg
            return real_ioctl(fd, request, arg, *rest)

        def fake_tcsetattr(fd, when, attrs):
            real_tcsetattr(fd, when, attrs)
            if fd in self.fds:
                self.hupcl = bool(attrs[2] & termios.HUPCL)
                self._note("tcsetattr")

        monkeypatch.setattr(os, "open", fake_open)
        monkeypatch.setattr(os, "close", fake_close)
        monkeypatch.setattr(fcntl, "ioctl", fake_ioctl)
        monkeypatch.setattr(termios, "tcsetattr", fake_tcsetattr)

    def _note(self, call: str) -> None:
        self.calls.append((call, self.dtr, self.rts))

    def states(self) -> list[tuple[bool, bool]]:
        """The line states the board saw, a new entry at each change."""
        out: list[tuple[bool, bool]] = []
        for _, dtr, rts in self.calls:
            if not out or out[-1] != (dtr, rts):
                out.append((dtr, rts))
        return out


@pytest.fixture
def tty(monkeypatch):
    master, slave = os.openpty()
    path = os.ttyname(slave)
    # A USB serial tty starts with HUPCL set (tty_std_termios); a pty without it.
    attrs = termios.tcgetattr(slave)
    attrs[2] |= termios.HUPCL
    termios.tcsetattr(slave, termios.TCSANOW, attrs)
    kernel = KernelTty(monkeypatch, path)
    yield kernel
    os.close(slave)
    os.close(master)


@posix
def test_held_lines_are_set_before_the_line_settings_and_survive_the_close(tty):
    """The board held DTR on, RTS off (the ROS driver's state) before this program opened the
    port: RTS is cleared by the first call after the open, before any tcsetattr (the baud
    rate), and the close leaves DTR on and RTS off; a second open gives DTR no edge."""
    tty.dtr, tty.rts = True, False  # as the ROS driver left them (HUPCL cleared by it too)
    settings = LineSettings(tty.path, open_without_reset=True)
    for _ in range(2):
        port = line_module.open_port(settings)
        port.close()
    calls = [c for c, _, _ in tty.calls]
    first_open = calls.index("open")
    # the very next call on the port after each open puts RTS down
    for i, call in enumerate(calls):
        if call == "open":
            assert tty.calls[i + 1] == ("TIOCMBIC", True, False), tty.calls
    assert calls.index("TIOCMBIC") < calls.index("tcsetattr"), tty.calls
    assert tty.calls[-1] == ("close", True, False), tty.calls
    # DTR never dropped: no edge for a DTR-wired reset, from before the first open to now
    assert all(dtr for _, dtr, _ in tty.calls[first_open:]), tty.calls
    # what remains of RTS is the kernel's own raise inside open(), undone by the next call
    assert tty.states() == [(True, True), (True, False)] * 2, tty.states()
    assert not tty.hupcl


@posix
def test_plain_open_is_what_pyserial_does_and_resets_a_dtr_wired_board(tty):
    """The other choice (--reset-on-open), and what the held open is measured against:
    pyserial sets the lines after tcsetattr, so RTS stays on through the line settings, and
    HUPCL drops DTR at the close, so the next open raises it again."""
    tty.dtr, tty.rts = True, False
    settings = LineSettings(tty.path, open_without_reset=False)
    for _ in range(2):
        port = line_module.open_port(settings)
        port.close()
    rts_at_tcsetattr = [rts for call, _, rts in tty.calls if call == "tcsetattr"]
    assert rts_at_tcsetattr and all(rts_at_tcsetattr)
    assert tty.calls[-1] == ("close", False, False)
    assert (False, False) in tty.states()  # DTR fell, and rose at the next open


@posix
def test_without_the_fake_layer_a_pty_refuses_modem_lines_and_still_opens():
    master, slave = os.openpty()
    try:
        port = line_module.open_port(LineSettings(os.ttyname(slave), open_without_reset=True))
        try:
            assert port.has_modem_lines is False
            os.write(master, b"\x7b")
            port.timeout = 1
            assert port.read(1) == b"\x7b"
        finally:
            port.close()
        assert not termios.tcgetattr(slave)[2] & termios.HUPCL  # kept for the next open
    finally:
        os.close(slave)
        os.close(master)


def test_automatic_choice_is_no_reset_for_chassis_adapters(tmp_path, monkeypatch):
    """A CH9102 (a chassis bridge) is opened without a reset, an FTDI cable plainly, by the
    tty's own sysfs entry; URLs have no lines to hold."""
    from fake_sysfs import FakeSysfs
    if not sys.platform.startswith("linux"):
        pytest.skip("sysfs is Linux")
    fake = FakeSysfs(tmp_path)
    fake.add_adapter(0x1A86, 0x55D4, socket="1-1", driver="cdc_acm", tty="ttyACM0")
    fake.add_adapter(0x0403, 0x6001, socket="1-2", driver="ftdi_sio", tty="ttyUSB0")
    sysfs = str(fake.root)
    assert is_chassis_port(str(fake.dev / "ttyACM0"), sysfs)
    assert not is_chassis_port(str(fake.dev / "ttyUSB0"), sysfs)
    assert not is_chassis_port("sim://diff", sysfs)
    monkeypatch.setattr(line_module, "is_chassis_port", lambda url: url.endswith("ACM0"))
    assert LineSettings("/dev/ttyACM0").holds_lines()
    assert not LineSettings("/dev/ttyUSB0").holds_lines()
    assert not LineSettings("/dev/ttyACM0", open_without_reset=False).holds_lines()
    assert LineSettings("/dev/ttyUSB0", open_without_reset=True).holds_lines()


def test_command_line_choices():
    from assistant.cli import UsageError, _line_settings, build_parser
    parser = build_parser()
    for argv, want in ((["monitor", "X"], None), (["monitor", "X", "--no-reset"], True),
                       (["send", "X", "--reset-on-open"], False),
                       (["verify", "X", "--setup", "stand", "--no-reset"], True), (["--no-reset"], True)):
        assert parser.parse_args(argv).open_without_reset is want, argv
    assert _line_settings(parser.parse_args(["send", "X", "--no-reset"])).open_without_reset
    with pytest.raises(UsageError, match="not allowed with"):
        parser.parse_args(["monitor", "X", "--no-reset", "--reset-on-open"])


# -- the restart watch ------------------------------------------------------------------------

def _stream(start: float, seconds: float, rate: float = 20.0):
    times = start + np.arange(0, seconds, 1 / rate)
    return times, np.zeros_like(times), np.zeros_like(times)


def test_a_running_chassis_answers_at_once_and_nothing_is_said():
    watch = RestartWatch(opened=100.0)
    times, vx, vz = _stream(100.04, 21.0)
    said = [m for i in range(0, len(times), 3) for m in watch.frames(times[i:i + 3], vx[i:i + 3],
                                                                        vz[i:i + 3])]
    assert said == [] and watch.gap == 0.0 and watch.done


def test_a_gap_after_the_open_is_said_once_with_the_boot_gate():
    watch = RestartWatch(opened=100.0, holds_lines=False)
    times, vx, vz = _stream(100.9, 5.0)
    said = [m for i in range(len(times)) for m in watch.frames(times[i:i + 1], vx[i:i + 1],
                                                                  vz[i:i + 1])]
    assert len(said) == 1 and "0.9 s" in said[0] and "boot gate" in said[0]
    assert "--no-reset" in said[0]  # opened plainly: the way out is named
    assert said[0].template.startswith("The chassis sent nothing")


def test_a_slow_chassis_is_allowed_its_period():
    """A 1 Hz chassis's first frame may come a second after the open: no gap."""
    watch = RestartWatch(opened=0.0)
    times, vx, vz = _stream(0.95, 12.0, rate=1.0)
    assert watch.frames(times, vx, vz) == [] and watch.gap == 0.0


def test_the_self_test_drive_is_not_claimed_while_the_host_drives():
    watch = RestartWatch(opened=0.0)
    times, vx, vz = _stream(0.05, 14.0)
    vx[(times > 10) & (times < 12)] = 0.2
    watch.sent(9.5, moving=True)  # the user was driving forward just before
    assert watch.frames(times, vx, vz) == []
    fresh = RestartWatch(opened=0.0)
    said = fresh.frames(times, vx, vz)
    assert len(said) == 1 and "drove itself forward 10 s" in said[0]


def _notices(url: str, seconds: float) -> list[str]:
    said: list[str] = []

    class Listener:
        def on_status(self, status):
            pass

        def on_traffic(self, item):
            pass

        def on_notice(self, text):
            said.append(text)

    Link(LineSettings(url), Listener(), reconnect=False).run(duration=seconds)
    return said


def test_the_simulator_restarted_by_its_open_is_told():
    """sim:// is powered on by its open; with a start-up silence and the boot gate it is a
    board its port's opening reset: the gap is said at once, the self-test when it runs."""
    said = _notices("sim://diff?boot=10&startup=0.8&timescale=4", 3.6)
    assert [m.template.split(" ")[2] for m in said] == ["sent", "drove"], said
    assert "It did restart as the port opened" in said[1]


@posix
def test_a_chassis_that_kept_running_across_the_open_says_nothing():
    """``sim --pty``: the chassis is powered on with the server and keeps running while
    clients come and go, as a board opened without a reset does: its frames come at once
    after the open, and no restart is said."""
    ready, stop = [], threading.Event()
    server = threading.Thread(target=serve_pty, args=(SimConfig(stand=True),),
                              kwargs={"on_ready": ready.append, "stop": stop})
    server.start()
    try:
        deadline = time.monotonic() + 5
        while not ready and time.monotonic() < deadline:
            time.sleep(0.01)
        time.sleep(0.3)  # running for a while before the port is opened
        said = _notices(ready[0], 1.5)
    finally:
        stop.set()
        server.join(5)
    assert said == []


# -- the window's line setting -------------------------------------------------------------

def test_the_port_bar_offers_the_choice_and_keeps_it(qtbot, tmp_path):
    from PySide6.QtCore import QSettings
    from assistant.ui.hotplug import PortWatcher
    from assistant.ui.port_bar import PortBar

    def bar() -> PortBar:
        made = PortBar(PortWatcher(scan=list, interval_ms=20))
        qtbot.addWidget(made)
        return made

    first = bar()
    first.select_url("/dev/ttyUSB0")
    assert first.line_settings().open_without_reset is None  # automatic by default
    reset = first.settings_popup.reset
    reset.setCurrentIndex(reset.findData("plain"))
    assert first.line_settings().open_without_reset is False
    store = QSettings(str(tmp_path / "a.ini"), QSettings.Format.IniFormat)
    first.save_state(store)
    store.sync()
    second = bar()
    second.restore_state(QSettings(str(tmp_path / "a.ini"), QSettings.Format.IniFormat))
    assert second.line_settings().open_without_reset is False
    second.set_open_without_reset(True)  # --no-reset on the command line
    assert second.line_settings().open_without_reset is True
    second.settings_popup.restore_defaults()
    assert second.line_settings().open_without_reset is None


def test_the_window_says_the_restart_in_its_language(qtbot, qapp, tmp_path):
    """The restart watch's words reach the status bar, in Chinese when the window speaks it."""
    from PySide6.QtCore import QSettings
    from assistant.ui.hotplug import PortWatcher
    from assistant.ui.translation import Translations
    from assistant.ui.main_window import MainWindow
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    translations = Translations(qapp)
    window = MainWindow(settings, watcher=PortWatcher(scan=lambda: [], interval_ms=1000),
                        translations=translations)
    qtbot.addWidget(window)
    shown: list[str] = []
    window.statusBar().messageChanged.connect(shown.append)
    try:
        assert translations.install("zh")
        window.open_port(LineSettings("sim://diff?boot=10&startup=0.8&timescale=4"), False)
        qtbot.waitUntil(lambda: any("很可能在串口打开时重启了" in m for m in shown), timeout=10000)
        qtbot.waitUntil(lambda: any("确实在串口打开时重启了" in m for m in shown), timeout=10000)
    finally:
        window.controller.close()
        window.close()
        translations.install("en")


@posix
def test_a_port_another_program_holds_is_refused_before_its_lines_are_touched(tty):
    """flock first: the held open never moves the lines of a port in another's hands (only
    the kernel's own raise inside open() happens, which no program can prevent)."""
    import fcntl
    other = os.open(tty.path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)  # another copy of the assistant
        calls_before = len(tty.calls)
        with pytest.raises(line_module.PortOpenError) as refused:
            line_module.open_port(LineSettings(tty.path, open_without_reset=True))
        assert refused.value.reason == "busy"
        ours = [call for call, _, _ in tty.calls[calls_before:]]
        assert ours[0] == "open" and not {"TIOCMBIC", "TIOCMBIS", "tcsetattr"} & set(ours), ours
    finally:
        os.close(other)
