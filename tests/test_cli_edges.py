"""The command line's hard edges (issue 11, point 9): a baud rate no port has, a standard
output that fails, a port that goes away under ``send``, an input that never ends, the
simulator's host and URL errors.  Each is a clear line or the right behaviour, never a
traceback, and zero is on the wire whenever a drive ends."""
from __future__ import annotations

import io
import os
import socket
import subprocess
import sys
import threading
import time

import pytest
from peers import PtyPeer
from wire import MANUAL_UPLINK, STOP_COMMAND, command

import assistant.cli as cli
import assistant.link
from assistant.cli import main
from assistant.link import LineSettings
from assistant.traffic import Gap, Received
from assistant.link.line import describe_open_error, open_port, PortOpenError
from assistant.protocol import UPLINK_SPECS, StreamParser

posix_only = pytest.mark.skipif(os.name != "posix", reason="pty pairs and FIFOs are POSIX")
ASSISTANT = [sys.executable, "-m", "assistant"]


@pytest.fixture(autouse=True)
def no_process_wide_guards(monkeypatch):
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("wheeltec-assistant: error:"), err
    return lines[0]


def run_program(args, timeout=20, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([*ASSISTANT, *args], capture_output=True, text=True,
                          timeout=timeout, **kw)


class Chassis(threading.Thread):
    """The peer plays a chassis: the manual's uplink frame at 20 Hz until stopped."""

    def __init__(self, peer: PtyPeer) -> None:
        super().__init__(daemon=True)
        self.peer, self.stop = peer, threading.Event()

    def run(self) -> None:
        while not self.stop.wait(0.05):
            try:
                self.peer.write(MANUAL_UPLINK)
            except (OSError, TypeError):  # closed by the test
                return

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.join()


# -- --baud ------------------------------------------------------------------------------------

@posix_only
@pytest.mark.parametrize("command_name", ["send", "monitor"])
def test_a_baud_rate_no_port_has_is_one_line_and_exit_2(peer, capsys, command_name):
    argv = [command_name, peer.path, "--baud", str(2 ** 31), "--duration", "0.2"]
    assert main(argv, out=io.StringIO()) == 2  # pyserial raised OverflowError here
    assert "beyond any serial port" in one_error_line(capsys.readouterr().err)
    assert peer.read_for(0.1) == b""


def test_line_settings_refuse_a_baud_rate_beyond_any_port():
    with pytest.raises(ValueError, match="beyond any serial port"):
        LineSettings("/dev/ttyUSB0", baud=2 ** 31)
    assert LineSettings("/dev/ttyUSB0", baud=12_000_000).baud == 12_000_000


# -- standard output that fails ----------------------------------------------------------------

needs_dev_full = pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")


@needs_dev_full
@pytest.mark.parametrize("args", [["encode", "--vx", "0.1"], ["encode", "--binary"],
                                  ["decode", "7B"], ["udev-rule"],
                                  ["monitor", "sim://diff", "--duration", "0.5"],
                                  ["send", "sim://diff", "--duration", "0.2"]])
def test_a_full_disk_on_stdout_is_one_line_and_exit_4(args):
    with open("/dev/full", "w") as full:
        proc = subprocess.run([*ASSISTANT, *args], stdout=full, stderr=subprocess.PIPE,
                              text=True, timeout=20)
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr
    assert proc.returncode == 4, proc.stderr  # an output failed: not bad input, not the port
    assert "cannot write to standard output: No space left on device" in proc.stderr


@posix_only
@pytest.mark.parametrize("args", [["encode", "--vx", "0.1"], ["decode", "7B"], ["udev-rule"]])
def test_a_closed_stdout_is_one_line_and_exit_4(args):
    proc = subprocess.run([*ASSISTANT, *args], stderr=subprocess.PIPE, text=True, timeout=20,
                          preexec_fn=lambda: os.close(1))
    assert proc.returncode == 4, proc.stderr
    assert "standard output: it is closed" in one_error_line(proc.stderr)


@posix_only
def test_monitor_piped_into_head_ends_quietly_with_zero_sent(peer):
    """``monitor PORT | head -1``: the reader going away is not the port going away."""
    with Chassis(peer):
        proc = subprocess.Popen([*ASSISTANT, "monitor", peer.path], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        try:
            assert proc.stdout.readline().strip()
            proc.stdout.close()  # what head does after its line
            proc.wait(timeout=10)  # it kept reconnecting before
            err = proc.stderr.read()
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            proc.stderr.close()
    assert proc.returncode == 0, err
    assert "went away" not in err and "reconnect" not in err and "Traceback" not in err
    assert peer.read_for(0.3).endswith(STOP_COMMAND)


class FailingOutput(io.StringIO):
    def __init__(self, error: OSError, after: int) -> None:
        super().__init__()
        self.error, self.left = error, after

    def write(self, text: str) -> int:
        if self.left <= 0:
            raise self.error
        self.left -= 1
        return super().write(text)


@posix_only
@pytest.mark.parametrize("error, code", [(BrokenPipeError(32, "Broken pipe"), 0),
                                         (OSError(28, "No space left on device"), 4)])
def test_monitor_ends_on_a_failing_stdout_and_sends_zero(peer, capsys, error, code):
    out = FailingOutput(error, after=2)
    with Chassis(peer):
        assert main(["monitor", peer.path, "--duration", "10"], out=out) == code
    err = capsys.readouterr().err
    assert "went away" not in err
    assert ("No space left" in err) == (code == 4)
    assert peer.read_for(0.2).endswith(STOP_COMMAND)


# -- send when the port goes away --------------------------------------------------------------

def _send_in_thread(argv):
    result = {}
    thread = threading.Thread(target=lambda: result.setdefault("code", main(argv, out=io.StringIO())),
                              daemon=True)
    thread.start()
    return thread, result


@posix_only
def test_send_waits_for_the_port_to_come_back_and_sends_zero_to_it(tmp_path, capsys):
    path = str(tmp_path / "chassis")
    first = PtyPeer(link=path)
    thread, result = _send_in_thread(["send", path, "--vx", "0.2", "--duration", "30",
                                      "--reconnect-for", "8"])
    second = None
    try:
        first.read_until(lambda b: b.count(command(vx=200)) >= 2)
        first.close()  # the cable is pulled
        time.sleep(0.3)
        second = PtyPeer(link=path)  # and plugged in again
        with Chassis(second):
            wire = second.read_until(lambda b: b.endswith(STOP_COMMAND), timeout=8)
            thread.join(8)
    finally:
        first.close()
        if second is not None:
            second.close()
    assert not thread.is_alive() and result["code"] == 3
    assert command(vx=200) not in wire  # the robot does not pick up where it left off
    err = capsys.readouterr().err
    assert "came back" in err and "zero was sent" in err, err


@posix_only
def test_send_says_the_chassis_may_still_drive_when_the_port_stays_away(tmp_path, capsys):
    path = str(tmp_path / "chassis")
    peer = PtyPeer(link=path)
    thread, result = _send_in_thread(["send", path, "--vx", "0.2", "--duration", "30",
                                      "--reconnect-for", "0.6"])
    try:
        peer.read_until(lambda b: b.count(command(vx=200)) >= 2)
        lost = time.monotonic()
        peer.close()
        thread.join(8)
        waited = time.monotonic() - lost
    finally:
        peer.close()
    assert not thread.is_alive() and result["code"] == 3
    assert 0.5 <= waited < 8  # it waited for the port; not its default 10 s (nor for ever)
    err = capsys.readouterr().err
    assert "did not come back within 0.6 s: the chassis may still be driving" in err, err


@posix_only
def test_send_to_a_port_that_cannot_be_opened_does_not_say_sending(tmp_path, capsys):
    assert main(["send", str(tmp_path / "nothing"), "--vx", "0.1"], out=io.StringIO()) == 3
    err = capsys.readouterr().err
    assert "sending" not in err and "does not exist" in one_error_line(err)


def test_send_says_sending_once_the_port_is_open(capsys):
    assert main(["send", "sim://diff", "--vx", "0.1", "--duration", "0.1"],
                out=io.StringIO()) == 0
    err = capsys.readouterr().err
    assert err.index("open: sim://diff") < err.index("sending 7B 00 00 00 64")


# -- decode's input ----------------------------------------------------------------------------

def test_decode_file_with_an_empty_path_is_a_usage_error(capsys):
    assert main(["decode", "--file", ""], out=io.StringIO(),
                stdin=io.StringIO(MANUAL_UPLINK.hex())) == 2  # it read stdin before
    assert "--file needs a path" in one_error_line(capsys.readouterr().err)


@posix_only
@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
@pytest.mark.parametrize("args", [["decode", "--file", "/dev/zero"], ["decode", "--file", "-"],
                                  ["decode"]])
def test_decode_refuses_a_device_that_never_ends(args):
    with open("/dev/zero", "rb") as zero:
        proc = run_program(args, timeout=10, stdin=zero)  # it read for ever before
    assert proc.returncode == 2
    assert "its bytes would never end" in one_error_line(proc.stderr)


def test_decode_reads_the_null_device_as_empty():
    out = io.StringIO()
    assert main(["decode", "--file", os.devnull], out=out) == 0
    assert "0 bytes" in out.getvalue()


@posix_only
def test_decode_refuses_a_fifo_nobody_writes_to(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    started = time.monotonic()
    proc = run_program(["decode", "--file", str(fifo)], timeout=15)  # it waited for ever before
    assert proc.returncode == 2 and time.monotonic() - started < 10
    assert "a FIFO that no program wrote to" in one_error_line(proc.stderr)


@posix_only
def test_decode_reads_a_fifo_once_its_writer_starts(tmp_path, monkeypatch):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)

    def writer():
        time.sleep(0.2)
        with open(fifo, "wb") as f:
            f.write(MANUAL_UPLINK * 3)

    t = threading.Thread(target=writer)
    t.start()
    out = io.StringIO()
    try:
        assert main(["decode", "--brief", "--file", str(fifo)], out=out) == 0
    finally:
        t.join()
    assert "uplink 3" in out.getvalue()


# -- monitor's rate ----------------------------------------------------------------------------

def test_the_monitor_rate_is_the_rate_while_connected():
    """Two seconds of a 20 Hz chassis with a 9 s gap between: 20 Hz, not 40 frames / 11 s."""
    reporter = cli._Reporter(io.StringIO(), as_json=True, show=False)
    parser = StreamParser(UPLINK_SPECS)

    def second_of_frames(start: float) -> None:
        for i in range(20):
            batch = parser.feed(MANUAL_UPLINK)
            reporter.on_traffic(Received(start + i * 0.05, start + i * 0.05, 0, MANUAL_UPLINK,
                                         batch))

    second_of_frames(100.0)
    reporter.on_traffic(Gap(101.0, 110.0, parser.offset))
    second_of_frames(110.0)
    assert reporter.rate_hz() == pytest.approx(20.0)  # 38 frames after firsts / 1.9 s
    assert len(reporter.gaps) == 1


# -- the simulator's host and URLs -------------------------------------------------------------

def _ipv6_loopback() -> bool:
    try:
        with socket.socket(socket.AF_INET6, socket.SOCK_STREAM) as s:
            s.bind(("::1", 0))
        return True
    except OSError:
        return False


@pytest.mark.skipif(not _ipv6_loopback(), reason="no IPv6 loopback here")
def test_sim_serves_on_an_ipv6_address():
    import serial

    from assistant.sim import SimConfig
    from assistant.sim.serve import serve_tcp
    ready, stop = [], threading.Event()
    t = threading.Thread(target=serve_tcp, args=(SimConfig(), 0),
                         kwargs={"host": "::1", "on_ready": ready.append, "stop": stop})
    t.start()
    try:
        for _ in range(200):
            if ready or not t.is_alive():
                break
            time.sleep(0.01)
        assert ready and ready[0].startswith("socket://[::1]:")
        port = serial.serial_for_url(ready[0], timeout=2)
        try:
            assert len(port.read(24)) == 24
        finally:
            port.close()
    finally:
        stop.set()
        t.join(5)


def test_sim_refuses_a_host_name_too_long_to_encode_in_one_line(capsys):
    assert main(["sim", "--tcp", "0", "--host", "机" * 70], out=io.StringIO()) == 2
    assert "not a host name" in one_error_line(capsys.readouterr().err)


@pytest.mark.parametrize("url, words", [
    ("sim://nope", "sim:// has no model 'nope'"),
    ("sim://diff?rate=abc", "rate must be a finite number"),
    ("sim://diff?speed=1", "no parameter 'speed'"),
    ("sim://[", "sim:// takes a model name"),
    ("replayed://capture.bin", "'replayed://' is not a kind of port this program opens"),
    ("replay://no-such-capture.wtcap", "cannot replay: cannot read 'no-such-capture.wtcap'"),
    ("replay://x.wtcap?speed=fast", "replay:// parameter speed must be a number"),
    ("socket://localhost", "the form is socket://HOST:PORT"),
    ("socket://localhost:99999", "the form is socket://HOST:PORT"),
    ("loop://?bad=1", "loop:// takes no such option"),
])
def test_a_url_error_names_the_url_problem_not_the_line_settings(url, words):
    with pytest.raises(PortOpenError) as caught:
        open_port(LineSettings(url))
    text = str(caught.value)
    assert "line settings" not in text and words in text, text
    assert caught.value.reason == "url"


def test_a_real_line_settings_error_still_says_so():
    error = describe_open_error("/dev/ttyUSB0", ValueError("Not a valid baudrate: 12"))
    assert error.reason == "settings" and "refused the line settings" in str(error)


def test_monitor_of_a_bad_sim_url_is_one_line(capsys):
    assert main(["monitor", "sim://nope"], out=io.StringIO()) == 2  # the URL itself: bad input
    line = one_error_line(capsys.readouterr().err)
    assert "has no model 'nope'" in line and "line settings" not in line


@pytest.mark.parametrize("argv", [["encode", "--flag", "\r"], ["encode", "--vx", "1\n2"],
                                  ["decode", "7B\x1b[2J"]])
def test_a_control_character_in_a_bad_value_is_spelled_out_in_the_one_line(argv, capsys):
    """Found by tests/test_fuzz.py: a CR in a value split the message (and would have sent
    the cursor home on a terminal); an escape sequence would have cleared the screen."""
    assert main(argv, out=io.StringIO()) == 2
    line = one_error_line(capsys.readouterr().err)
    assert "\r" not in line and "\x1b" not in line
    assert "\\r" in line or "\\n" in line or "U+001B" in line


@pytest.mark.parametrize("command", ["monitor", "send"])
@pytest.mark.parametrize("port", ["sim://\x1e", "/dev/tty\x1bUSB9"])
def test_a_control_character_in_the_port_is_spelled_out_in_the_one_line(command, port, capsys):
    """Found by tests/test_fuzz.py under Windows (its paths differ there, so it drew another
    port): the port as typed went into the error line raw, and str.splitlines() cuts a line
    at the record separator U+001E; an escape would reach the terminal."""
    assert main([command, port, "--duration", "0.02"], out=io.StringIO()) in (2, 3)
    line = one_error_line(capsys.readouterr().err)
    assert "\x1e" not in line and "\x1b" not in line
    assert "\\x1e" in line or "\\x1b" in line


def test_decode_files_without_the_posix_only_names(tmp_path, monkeypatch, capsys):
    """Windows has no O_NONBLOCK (nor FIFOs): a capture and a directory are still told apart."""
    monkeypatch.delattr(os, "O_NONBLOCK", raising=False)
    capture = tmp_path / "capture.bin"
    capture.write_bytes(MANUAL_UPLINK * 2)
    out = io.StringIO()
    assert main(["decode", "--brief", "--file", str(capture)], out=out) == 0
    assert "uplink 2" in out.getvalue()
    assert main(["decode", "--file", str(tmp_path)], out=io.StringIO()) == 2
    assert "is a directory" in one_error_line(capsys.readouterr().err)
