"""Every way a program is told to end stops the robot: SIGTERM, SIGHUP (its terminal closed, an
ssh session dropped) and SIGQUIT, in the window, ``send`` and ``monitor`` as real processes
against a pty; Windows' console events through the same path; the desktop session ending.
The last frame on the wire is the stop frame, and it is there within a few milliseconds."""
from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest
from wire import MANUAL_COMMAND, MANUAL_UPLINK, STOP_COMMAND, command

posix_only = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")
linux_only = pytest.mark.skipif(not os.path.exists("/proc/self/stat"),
                                reason="a process's state is read from /proc")


def _params(*names: str) -> list:
    found = [pytest.param(getattr(signal, name), id=name) for name in names
             if hasattr(signal, name)]
    # none of them (Windows): one skipped case that says so, not pytest's "empty parameter set"
    return found or [pytest.param(None, id="none", marks=pytest.mark.skip(
        reason=f"this system has no {', '.join(names)} (POSIX signals)"))]


# Every signal whose default action ends the process (signal(7)), written out here rather than
# taken from the code under test.  Not here: SIGINT (its own tests), SIGKILL (cannot be caught),
# SIGPIPE and SIGXFSZ (ignored, as documented: a test below), the faults SIGSEGV, SIGBUS, SIGILL
# and SIGFPE (link/safety.py says why).
ENDING = ("SIGHUP", "SIGQUIT", "SIGTERM", "SIGUSR1", "SIGUSR2", "SIGALRM", "SIGXCPU", "SIGABRT",
          "SIGPWR", "SIGVTALRM", "SIGPROF", "SIGIO", "SIGSTKFLT", "SIGSYS", "SIGTRAP", "SIGRTMIN",
          "SIGRTMAX")
SIGNALS = _params(*ENDING)
# monitor and the window take the same path as send for each (one handler): these are the old
# three and the ones issue 18 found unguarded; send is tried with every one.
FOUND_SIGNALS = _params("SIGHUP", "SIGQUIT", "SIGTERM", "SIGUSR1", "SIGUSR2", "SIGALRM",
                         "SIGXCPU", "SIGABRT", "SIGPWR", "SIGVTALRM", "SIGPROF")
SUSPENDING = _params("SIGTSTP", "SIGTTIN", "SIGTTOU")
# The zero is on the wire in about a millisecond here; the bound leaves room for a loaded CI
# machine while catching the 1.0 s a signal used to wait for a helper thread's join.
ZERO_WITHIN_S = 0.5
DRIVING = command(vx=200)

# The window, offscreen, on the pty; it drives at vx 0.2 once it is up, as the drive panel would.
WINDOW = textwrap.dedent("""
    import sys
    from PySide6.QtCore import SIGNAL, QThread, QTimer
    from PySide6.QtWidgets import QApplication
    from assistant.app import run_window
    from assistant.ui.main_window import MainWindow

    def window():
        return next(w for w in QApplication.topLevelWidgets() if isinstance(w, MainWindow))

    def drive():
        window().controller.set_command(vx=0.2)
        print("session receivers", app.receivers(SIGNAL("commitDataRequest(QSessionManager&)")),
              flush=True)
        if sys.argv[2] == "quit":  # aboutToQuit, a moment after the drive began
            QTimer.singleShot(300, app.quit)
        elif sys.argv[2] == "busy":  # a GUI thread stuck in C++ for 2 s (a paint, a driver)
            QTimer.singleShot(300, busy)
        elif sys.argv[2] == "repeat":  # the send pane repeats the manual's forward frame too
            QTimer.singleShot(700, repeat)  # once the pane has heard that the port is open

    def repeat():
        pane = window().send_pane
        pane.input.setText("7B 00 00 00 64 00 00 00 00")
        pane.repeat_interval.setValue(100)
        pane.repeat_check.setChecked(True)  # arms the repeat; Send starts it
        pane.send_button.click()
        print("repeating", pane.repeat_check.isChecked(), flush=True)

    def busy():
        print("busy", flush=True)
        QThread.msleep(2000)

    def prewarmed():
        # The Plots tab's pyqtgraph is imported on a helper thread a moment after the start; a
        # process that ends during that import can crash in the interpreter's teardown (a
        # daemon thread inside shiboken then): tests that end the window wait for it.
        import threading
        if "pyqtgraph" in sys.modules and not any(
                t.name == "prewarm plots" for t in threading.enumerate()):
            print("prewarmed", flush=True)
            ticker.stop()

    app = QApplication(sys.argv[:1])  # run_window takes it; the timer needs it first
    QTimer.singleShot(300, drive)
    ticker = QTimer(interval=100)
    ticker.timeout.connect(prewarmed)
    ticker.start()
    raise SystemExit(run_window(sys.argv[1]))
""")


def _default_dispositions() -> None:
    # A test runner started under nohup (or as a background job) passes SIGHUP (or SIGQUIT)
    # on ignored, and the guards rightly leave an ignored signal alone.
    for sig in SIGNALS + SUSPENDING:
        signal.signal(sig.values[0], signal.SIG_DFL)


def _own_process_group() -> None:
    """A job of its own, as a shell starts one: the kernel stops a process group on SIGTSTP
    only while some member's parent (here the test) is in the same session but outside it."""
    _default_dispositions()
    os.setpgrp()


def _start(argv: list[str], tmp_path, preexec=_default_dispositions) -> subprocess.Popen:
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", HOME=str(tmp_path),
               XDG_CONFIG_HOME=str(tmp_path), WHEELTEC_ASSISTANT_LOG_DIR=str(tmp_path / "logs"))
    return subprocess.Popen([sys.executable, *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, preexec_fn=preexec)


class _Finish:
    """Kills the process if the test did not see it end, so nothing is left behind."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.proc = proc

    def __enter__(self) -> subprocess.Popen:
        return self.proc

    def __exit__(self, *exc) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.communicate(timeout=10)


def _signal_and_time_the_zero(proc, peer, sig) -> float:
    """Send ``sig`` and return the seconds until the stop frame is readable at the far end."""
    before = len(peer.received)
    t0 = time.monotonic()
    proc.send_signal(sig)
    peer.read_until(lambda b: STOP_COMMAND in b, timeout=5)
    latency = time.monotonic() - t0
    assert STOP_COMMAND in peer.received[before:]
    return latency


def _feed_uplink(peer, stop: threading.Event) -> None:
    while not stop.wait(0.05):
        try:
            peer.write(MANUAL_UPLINK)
        except OSError:
            return


@posix_only
@pytest.mark.parametrize("sig", SIGNALS)
def test_send_stops_the_robot_at_once_on_a_termination_signal(peer, tmp_path, sig):
    with _Finish(_start(["-m", "assistant", "send", peer.path, "--vx", "0.2", "--duration", "60"],
                        tmp_path)) as proc:
        peer.read_until(lambda b: b.count(DRIVING) >= 3, timeout=20)
        latency = _signal_and_time_the_zero(proc, peer, sig)
        out, err = proc.communicate(timeout=10)
    peer.read_for(0.1)
    assert latency < ZERO_WITHIN_S, f"zero {latency * 1000:.0f} ms after {sig.name}"
    assert peer.received.endswith(STOP_COMMAND), err
    assert proc.returncode == 128 + sig, err
    assert f"{sig.name}; sent" in err and "the last one zero" in err and "Traceback" not in err


@posix_only
@pytest.mark.parametrize("sig", FOUND_SIGNALS)
def test_monitor_sends_zero_at_once_and_still_prints_its_summary(peer, tmp_path, sig):
    stop = threading.Event()
    feeder = threading.Thread(target=_feed_uplink, args=(peer, stop), daemon=True)
    with _Finish(_start(["-m", "assistant", "monitor", peer.path, "--json"], tmp_path)) as proc:
        try:
            assert "open:" in proc.stderr.readline()
            feeder.start()
            first = proc.stdout.readline()  # a frame decoded: it is reading
            assert '"uplink"' in first
            latency = _signal_and_time_the_zero(proc, peer, sig)
        finally:
            stop.set()
            if feeder.is_alive():
                feeder.join()
        out, err = proc.communicate(timeout=10)
    peer.read_for(0.1)
    assert latency < ZERO_WITHIN_S, f"zero {latency * 1000:.0f} ms after {sig.name}"
    assert peer.received.endswith(STOP_COMMAND), err
    assert proc.returncode == 128 + sig, err
    summary = out.strip().splitlines()[-1]
    assert '"kind": "summary"' in summary and '"uplink":' in summary, out
    assert "Traceback" not in err


@posix_only
@pytest.mark.parametrize("sig", FOUND_SIGNALS)
def test_the_window_stops_the_robot_at_once_on_a_termination_signal(peer, tmp_path, sig):
    # Signalled while its GUI thread is busy: the zero must not wait for the GUI thread (the
    # signal's Python handler can only run there, after the 2 s).
    with _Finish(_start(["-c", WINDOW, peer.path, "busy"], tmp_path)) as proc:
        peer.read_until(lambda b: b.count(DRIVING) >= 3, timeout=30)
        while proc.stdout.readline().strip() != "busy":
            pass
        latency = _signal_and_time_the_zero(proc, peer, sig)
        out, err = proc.communicate(timeout=10)
    peer.read_for(0.1)
    assert latency < ZERO_WITHIN_S, f"zero {latency * 1000:.0f} ms after {sig.name}"
    assert peer.received.endswith(STOP_COMMAND), err
    assert proc.returncode == 128 + sig, err
    assert "Traceback" not in err


@posix_only
def test_the_window_quits_with_zero_and_ends_with_the_desktop_session(peer, tmp_path):
    # aboutToQuit sends the zero; commitDataRequest (the session ending, which Qt cannot be
    # made to emit offscreen) is connected: test_the_session_ending_stops_the_robot runs it.
    with _Finish(_start(["-c", WINDOW, peer.path, "quit"], tmp_path)) as proc:
        peer.read_until(lambda b: DRIVING in b, timeout=30)
        out, err = proc.communicate(timeout=10)
    peer.read_for(0.1)
    assert proc.returncode == 0, err
    assert peer.received.endswith(STOP_COMMAND), err
    assert "session receivers 1" in out, out


@posix_only
def test_the_session_ending_stops_the_robot_before_it_returns_and_then_quits(qtbot, tmp_path,
                                                                             peer):
    from PySide6.QtCore import QSettings

    from assistant.app import end_with_the_session
    from assistant.link import LineSettings, LinkState
    from assistant.ui.hotplug import PortWatcher
    from assistant.ui.main_window import MainWindow

    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    watcher = PortWatcher(scan=lambda: [], interval_ms=50)
    window = MainWindow(settings, watcher=watcher)
    qtbot.addWidget(window)
    window.show()
    quits = []

    class App:  # the test's QApplication must not quit; this one records the request
        def quit(self):
            quits.append(True)

    try:
        window.open_port(LineSettings(peer.path), False)
        qtbot.waitUntil(lambda: window.controller.status is not None
                        and window.controller.status.state == LinkState.OPEN, timeout=5000)
        window.controller.set_command(vx=0.2)
        peer.read_until(lambda b: DRIVING in b, timeout=5)
        end_with_the_session(App(), window)
        wire = peer.read_for(0.2)  # the zero was written before the call returned
        assert wire.endswith(STOP_COMMAND) and not window.controller.active
        assert not quits  # not inside the session manager's call
        qtbot.waitUntil(lambda: quits == [True], timeout=2000)
    finally:
        window.close()
        watcher.stop()


DRIVING_IN_THE_MAIN_THREAD = """
    import sys, threading
    from assistant.link import Link, LineSettings, install_exit_guards
    from assistant.link import safety
    from assistant.link.safety import Terminated
    install_exit_guards()
    link = Link(LineSettings(sys.argv[1]))
    link.set_command(vx=0.2)
    event = int(sys.argv[2])
    # Windows calls the console handler in a thread of its own.
    threading.Timer(0.5, safety._on_console_event, [event]).start()
    try:
        link.run(5)
        safety.raise_if_terminated()
    except Terminated as e:
        print("terminated", e.signum)
        raise
"""


@posix_only
@pytest.mark.parametrize("event", [2, 5, 6], ids=["close", "logoff", "shutdown"])
def test_a_windows_console_event_takes_the_sigterm_path(peer, tmp_path, event):
    # The console handler's logic, run here the way Windows runs it: from another thread,
    # while the link's loop runs in the main thread as in send and monitor.
    with _Finish(_start(["-c", textwrap.dedent(DRIVING_IN_THE_MAIN_THREAD), peer.path,
                         str(event)], tmp_path)) as proc:
        out, err = proc.communicate(timeout=20)
    wire = peer.read_for(0.2)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert f"terminated {int(signal.SIGTERM)}" in out
    assert DRIVING in peer.received and wire.endswith(STOP_COMMAND)
    assert peer.received.count(DRIVING) <= 15  # stopped at 0.5 s, not at the 5 s the run had


@posix_only
def test_a_drive_started_under_nohup_outlives_its_terminal_and_still_stops_on_sigterm(
        peer, tmp_path):
    def nohup():
        _default_dispositions()
        signal.signal(signal.SIGHUP, signal.SIG_IGN)

    with _Finish(_start(["-m", "assistant", "send", peer.path, "--vx", "0.2", "--duration", "60"],
                        tmp_path, preexec=nohup)) as proc:
        peer.read_until(lambda b: DRIVING in b, timeout=20)
        proc.send_signal(signal.SIGHUP)
        peer.read_for(0.3)
        assert proc.poll() is None  # asked for: the drive goes on
        assert peer.read_for(0.3).count(DRIVING) >= 3
        latency = _signal_and_time_the_zero(proc, peer, signal.SIGTERM)
        out, err = proc.communicate(timeout=10)
    assert latency < ZERO_WITHIN_S
    assert proc.returncode == 128 + signal.SIGTERM, err


@posix_only
def test_a_second_signal_does_not_cut_the_first_ones_zero_short(peer, tmp_path):
    with _Finish(_start(["-m", "assistant", "send", peer.path, "--vx", "0.2", "--duration", "60"],
                        tmp_path)) as proc:
        peer.read_until(lambda b: b.count(DRIVING) >= 3, timeout=20)
        proc.send_signal(signal.SIGHUP)  # what a closing terminal sends, then often SIGTERM
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=10)
    peer.read_for(0.1)
    assert peer.received.endswith(STOP_COMMAND), err
    assert proc.returncode == 128 + signal.SIGHUP, err


def test_the_exit_guards_install_without_the_posix_signals_and_use_the_windows_console():
    """Windows has no SIGHUP and no SIGQUIT, and the console's events come through
    SetConsoleCtrlHandler: the guards import and install with the POSIX names gone and a
    kernel32 that records the call."""
    code = textwrap.dedent("""
        import ctypes, signal, sys, types
        # Windows' signal module has these signals and no others.
        windows = {"SIGABRT", "SIGFPE", "SIGILL", "SIGINT", "SIGSEGV", "SIGTERM"}
        for name in dir(signal):
            posix_signal = name.startswith("SIG") and not name.startswith("SIG_")
            if (posix_signal and name not in windows) or name in (
                    "pthread_sigmask", "pthread_kill", "setitimer", "siginterrupt", "alarm"):
                delattr(signal, name)
        signal.SIGBREAK = 21  # Windows' Ctrl-Break; SIGTERM exists on Windows too
        import assistant.link
        from assistant.link import safety
        # After the import: on Windows, pyserial's port listing loads its DLLs through the real
        # ctypes.windll at import; the guards look kernel32 up only when they install.
        calls = []
        kernel32 = types.SimpleNamespace(SetConsoleCtrlHandler=lambda f, add: calls.append((f, add)) or 1)
        ctypes.windll = types.SimpleNamespace(kernel32=kernel32)
        ctypes.WINFUNCTYPE = lambda *types_: (lambda f: ("callback", f))
        sys.platform = "win32"  # after pyserial chose its back end
        assert safety.TERMINATION_SIGNALS == (signal.SIGTERM, 21, signal.SIGABRT), \
            safety.TERMINATION_SIGNALS
        assert safety.SUSPEND_SIGNALS == (), safety.SUSPEND_SIGNALS
        assistant.link.install_exit_guards()
        assert len(calls) == 1 and calls[0][1] is True, calls
        assert calls[0][0] == ("callback", safety._on_console_event)
        assert signal.getsignal(signal.SIGTERM) is signal.getsignal(21)
        assert callable(signal.getsignal(21))
        assert safety._on_console_event(0) is False  # Ctrl-C: Python's own SIGINT
        print("installed")
    """)
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "installed"


# The child: ``send`` on the socket, and a thread that, when told on stdin, calls the console
# handler the guards registered with the real kernel32 (the ctypes callback itself, in a
# thread of its own, as Windows calls it when the console closes).
CONSOLE_CLOSE = textwrap.dedent("""
    import sys, threading
    from assistant.cli import main
    from assistant.link import safety

    def close_the_console():
        sys.stdin.readline()
        assert safety._console_handler is not None, "no console handler registered"
        safety._console_handler(safety.CTRL_CLOSE_EVENT)  # the main thread ends the program

    threading.Thread(target=close_the_console, daemon=True).start()
    raise SystemExit(main(["send", sys.argv[1], "--vx", "0.2", "--duration", "60"]))
""")


@pytest.mark.skipif(sys.platform != "win32",
                    reason="the console's close event is Windows' (SetConsoleCtrlHandler)")
def test_the_console_closing_stops_send_through_the_handler_kernel32_holds(tmp_path):
    """Wine sends no CTRL_CLOSE_EVENT, but its kernel32 registers the handler: the handler
    Windows would call sends the zero, holds Windows off until it is out, and the program
    exits with SIGTERM's status."""
    import socket
    with socket.create_server(("127.0.0.1", 0)) as server:
        server.settimeout(30)
        url = f"socket://127.0.0.1:{server.getsockname()[1]}"
        env = dict(os.environ, HOME=str(tmp_path), WHEELTEC_ASSISTANT_LOG_DIR=str(tmp_path))
        proc = subprocess.Popen([sys.executable, "-c", CONSOLE_CLOSE, url], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                env=env)
        with _Finish(proc):
            connection, _ = server.accept()
            with connection:
                connection.settimeout(10)
                received = bytearray()
                while received.count(DRIVING) < 3:
                    received += connection.recv(4096)
                proc.stdin.write("close\n")
                proc.stdin.flush()
                while True:  # until the program closes the socket
                    chunk = connection.recv(4096)
                    if not chunk:
                        break
                    received += chunk
            out, err = proc.communicate(timeout=20)
    assert received.endswith(STOP_COMMAND), err
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "SIGTERM; sent" in err and "the last one zero" in err and "Traceback" not in err


@posix_only
@pytest.mark.parametrize("program", ["send", "monitor"])
def test_closing_the_terminal_it_runs_in_stops_the_robot(peer, tmp_path, program):
    # The real thing, not a kill: the program's standard streams and controlling terminal are
    # a pty of their own; closing its master is the terminal window closing (the kernel sends
    # SIGHUP, and every write to the terminal fails from then on).
    import fcntl
    import termios
    terminal, tty_slave = os.openpty()

    def in_the_terminal():
        _default_dispositions()
        os.setsid()
        fcntl.ioctl(0, termios.TIOCSCTTY, 0)

    argv = (["send", peer.path, "--vx", "0.2", "--duration", "60"] if program == "send"
            else ["monitor", peer.path])
    env = dict(os.environ, HOME=str(tmp_path), XDG_CONFIG_HOME=str(tmp_path))
    proc = subprocess.Popen([sys.executable, "-m", "assistant", *argv], stdin=tty_slave,
                            stdout=tty_slave, stderr=tty_slave, env=env,
                            preexec_fn=in_the_terminal)
    os.close(tty_slave)
    stop = threading.Event()
    feeder = threading.Thread(target=_feed_uplink, args=(peer, stop), daemon=True)
    try:
        if program == "send":
            peer.read_until(lambda b: b.count(DRIVING) >= 3, timeout=20)
        else:
            feeder.start()
            text, end = b"", time.monotonic() + 20
            while b"uplink" not in text:  # it prints frames: it is reading
                assert time.monotonic() < end, text
                if select.select([terminal], [], [], 0.1)[0]:
                    text += os.read(terminal, 4096)
        before = len(peer.received)
        t0 = time.monotonic()
        os.close(terminal)
        terminal = None
        peer.read_until(lambda b: STOP_COMMAND in b, timeout=5)
        latency = time.monotonic() - t0
        assert proc.wait(timeout=10) == 128 + signal.SIGHUP
    finally:
        stop.set()
        if feeder.is_alive():
            feeder.join()
        if terminal is not None:
            os.close(terminal)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    peer.read_for(0.1)
    assert STOP_COMMAND in peer.received[before:] and peer.received.endswith(STOP_COMMAND)
    assert latency < ZERO_WITHIN_S, f"zero {latency * 1000:.0f} ms after the terminal closed"


@posix_only
@pytest.mark.parametrize("sig", _params("SIGPIPE", "SIGXFSZ"))
def test_sigpipe_and_sigxfsz_stay_ignored_as_documented(peer, tmp_path, sig):
    # Python ignores both from the start: a closed pipe is an EPIPE write error (monitor | head
    # ends quietly, zero sent: test_cli_edges), a file past ulimit -f an EFBIG one.  A kill of
    # either changes nothing; the drive goes on until it is stopped.
    with _Finish(_start(["-m", "assistant", "send", peer.path, "--vx", "0.2", "--duration", "60"],
                        tmp_path)) as proc:
        peer.read_until(lambda b: b.count(DRIVING) >= 3, timeout=20)
        proc.send_signal(sig)
        assert peer.read_until(lambda b: b.count(DRIVING) >= 5, timeout=5)
        assert proc.poll() is None
        _signal_and_time_the_zero(proc, peer, signal.SIGTERM)
        out, err = proc.communicate(timeout=10)
    assert proc.returncode == 128 + signal.SIGTERM, err


# -- Ctrl-Z: SIGTSTP, and SIGTTIN/SIGTTOU (a background job at its terminal) ---------------------

def _state(pid: int) -> str:
    """The process's state letter in /proc (T: stopped)."""
    with open(f"/proc/{pid}/stat", encoding="ascii") as f:
        return f.read().rsplit(")", 1)[1].split()[0]


def _until_stopped(proc, peer, timeout: float = 10.0) -> None:
    end = time.monotonic() + timeout
    while _state(proc.pid) != "T":
        assert proc.poll() is None, "it ended instead of stopping"
        assert time.monotonic() < end, f"not stopped: state {_state(proc.pid)}"
        peer.read_for(0.02)
    peer.read_for(0.1)  # what was on its way before it stopped


class _Lines:
    """A child's standard output, read a line at a time up to the one wanted."""

    def __init__(self, stream) -> None:
        self.stream, self.seen = stream, []

    def until(self, start: str) -> str:
        while not any(line.startswith(start) for line in self.seen):
            line = self.stream.readline()
            assert line, f"it ended before printing {start!r}: {self.seen}"
            self.seen.append(line.strip())
        return next(line for line in self.seen if line.startswith(start))


def _moving(data: bytes) -> list[bytes]:
    """The frames in what the program wrote that are not the stop frame (it writes whole
    11-byte command frames, back to back)."""
    assert len(data) % 11 == 0, data.hex(" ")
    frames = [data[i:i + 11] for i in range(0, len(data), 11)]
    return [f for f in frames if f != STOP_COMMAND]


def _suspend_and_continue(proc, peer, sig, stopped_s: float = 0.4) -> bytes:
    """``sig`` while it drives: it must stop with zero last and stay silent while stopped.
    Then SIGCONT; returns what it wrote from then on for ``stopped_s`` more."""
    proc.send_signal(sig)
    _until_stopped(proc, peer)
    assert peer.received.endswith(STOP_COMMAND), peer.received[-33:].hex(" ")
    assert peer.read_for(stopped_s) == b"", "it wrote while stopped"
    assert _state(proc.pid) == "T"
    since = len(peer.received)
    proc.send_signal(signal.SIGCONT)
    peer.read_for(1.0)
    return bytes(peer.received[since:])


@linux_only
@pytest.mark.parametrize("sig", SUSPENDING)
def test_ctrl_z_puts_zero_on_the_wire_before_send_stops_and_fg_does_not_resume_the_drive(
        peer, tmp_path, sig):
    with _Finish(_start(["-m", "assistant", "send", peer.path, "--vx", "0.2", "--duration", "60"],
                        tmp_path, preexec=_own_process_group)) as proc:
        peer.read_until(lambda b: b.count(DRIVING) >= 3, timeout=20)
        after = _suspend_and_continue(proc, peer, sig)
        out, err = proc.communicate(timeout=10)
    peer.read_for(0.1)
    assert not _moving(after), after.hex(" ")
    assert peer.received.endswith(STOP_COMMAND), err
    assert proc.returncode == 128 + sig, err
    assert f"{sig.name}: zero was sent before it stopped, and the drive is not resumed" in err
    assert "Traceback" not in err


@linux_only
def test_ctrl_z_twice_and_a_kill_while_stopped_still_end_with_zero(peer, tmp_path):
    with _Finish(_start(["-m", "assistant", "monitor", peer.path], tmp_path,
                        preexec=_own_process_group)) as proc:
        assert "open:" in proc.stderr.readline()
        for _ in range(2):  # each Ctrl-Z stops it; each fg lets it go on monitoring
            after = _suspend_and_continue(proc, peer, signal.SIGTSTP, stopped_s=0.1)
            assert not _moving(after) and proc.poll() is None
        proc.send_signal(signal.SIGTSTP)
        _until_stopped(proc, peer)
        proc.send_signal(signal.SIGTERM)  # what a shell's kill %1 sends a stopped job ...
        proc.send_signal(signal.SIGCONT)  # ... with this
        out, err = proc.communicate(timeout=10)
    peer.read_for(0.1)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert peer.received.endswith(STOP_COMMAND) and not _moving(bytes(peer.received))


@linux_only
def test_ctrl_z_stops_monitor_with_zero_sent_and_fg_goes_on_monitoring(peer, tmp_path):
    stop = threading.Event()
    feeder = threading.Thread(target=_feed_uplink, args=(peer, stop), daemon=True)
    with _Finish(_start(["-m", "assistant", "monitor", peer.path, "--json"], tmp_path,
                        preexec=_own_process_group)) as proc:
        try:
            assert "open:" in proc.stderr.readline()
            feeder.start()
            assert '"uplink"' in proc.stdout.readline()
            after = _suspend_and_continue(proc, peer, signal.SIGTSTP)
            for _ in range(40):  # continued: it reads and prints again (the backlog first)
                assert '"uplink"' in proc.stdout.readline()
            assert proc.poll() is None
            _signal_and_time_the_zero(proc, peer, signal.SIGTERM)
        finally:
            stop.set()
            if feeder.is_alive():
                feeder.join()
        out, err = proc.communicate(timeout=10)
    assert not _moving(after)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert '"kind": "summary"' in out.strip().splitlines()[-1]


@linux_only
def test_ctrl_z_ends_a_verify_run_with_zero_sent_before_it_stops(peer, tmp_path):
    from peers import Streaming
    from wire import uplink
    with Streaming(peer, uplink(), period=0.02), \
            _Finish(_start(["-m", "assistant", "verify", peer.path, "--setup", "stand", "--yes"],
                           tmp_path, preexec=_own_process_group)) as proc:
        # at rest for 2.5 s, then the first step: vx 0.1 until the chassis answers (it will not)
        peer.read_until(lambda b: bool(_moving(b)), timeout=30)
        after = _suspend_and_continue(proc, peer, signal.SIGTSTP)
        out, err = proc.communicate(timeout=20)
    peer.read_for(0.1)
    assert not _moving(after), after.hex(" ")
    assert peer.received.endswith(STOP_COMMAND), err
    assert proc.returncode == 128 + signal.SIGTSTP, err
    assert "SIGTSTP: the run was ended when it was suspended" in err and "Traceback" not in err


@linux_only
@pytest.mark.parametrize("mode", ["drive", "repeat"])
def test_ctrl_z_stops_the_window_with_zero_last_and_nothing_drives_when_it_goes_on(
        peer, tmp_path, mode):
    # "repeat": the send pane repeats the manual's forward frame too; once continued it must
    # not start again (the window stops every pane before it stops).
    with _Finish(_start(["-c", WINDOW, peer.path, mode], tmp_path,
                        preexec=_own_process_group)) as proc:
        peer.read_until(lambda b: b.count(DRIVING) >= 3, timeout=30)
        lines = _Lines(proc.stdout)
        if mode == "repeat":
            assert lines.until("repeating") == "repeating True"
            peer.read_until(lambda b: b.count(MANUAL_COMMAND) >= 2, timeout=10)
        after = _suspend_and_continue(proc, peer, signal.SIGTSTP)
        assert proc.poll() is None  # the window is still there
        lines.until("prewarmed")  # (see WINDOW)
        _signal_and_time_the_zero(proc, peer, signal.SIGTERM)
        out, err = proc.communicate(timeout=10)
    assert not _moving(after), after.hex(" ")
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "Traceback" not in err


ABORT_IN_A_WINDOW_WITHOUT_A_CONSOLE = """
    import faulthandler, os, signal, sys, threading, time
    from pathlib import Path
    result = open(sys.argv[3], "w", encoding="utf-8")
    sys.stdout = sys.stderr = None  # a window started from the desktop: no console
    from assistant.logfile import setup_logging
    setup_logging(Path(sys.argv[2]))  # faulthandler writes its crash file there
    from assistant.link import Link, LineSettings, install_exit_guards
    ended = []
    install_exit_guards(on_terminate=ended.append)  # as the window does: its loop would quit
    link = Link(LineSettings(sys.argv[1]))
    link.set_command(vx=0.2)
    loop = threading.Thread(target=link.run, daemon=True)
    loop.start()
    time.sleep(0.5)
    os.kill(os.getpid(), signal.SIGABRT)
    end = time.monotonic() + 10
    while not ended and time.monotonic() < end:
        time.sleep(0.01)
    result.write(f"{ended} {link.running} {faulthandler.is_enabled()}\\n")
    result.close()
"""


@posix_only
def test_sigabrt_in_a_window_without_a_console_is_reported_by_faulthandler_then_stops(
        peer, tmp_path):
    # The crash file keeps SIGABRT (a qFatal's abort() is reported there), and a kill -ABRT
    # still takes the zero path after it: faulthandler passes the signal on to the guards.
    result = tmp_path / "result.txt"
    with _Finish(_start(["-c", textwrap.dedent(ABORT_IN_A_WINDOW_WITHOUT_A_CONSOLE), peer.path,
                         str(tmp_path / "logs"), str(result)], tmp_path)) as proc:
        peer.read_until(lambda b: b.count(DRIVING) >= 3, timeout=20)
        out, err = proc.communicate(timeout=20)
    peer.read_for(0.1)
    assert proc.returncode == 0, err
    assert result.read_text(encoding="utf-8").split() == [f"[{int(signal.SIGABRT)}]", "False",
                                                          "True"]
    assert peer.received.endswith(STOP_COMMAND)
    assert "Fatal Python error: Aborted" in (tmp_path / "logs" / "faults.log").read_text(
        encoding="utf-8")
