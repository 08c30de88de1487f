"""The pty and TCP servers and the ``sim`` sub-command: a serial program opens the simulated
chassis by path or socket:// URL, reads valid frames and drives it."""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import threading
import time
from typing import Iterator, NoReturn

import pytest
import serial

from assistant.sim import SimConfig
from assistant.sim.cli import add_parser, run_sim
from assistant.sim.serve import ServeError, serve_pty, serve_tcp
from wire import command, reference_scan

posix_only = pytest.mark.skipif(os.name != "posix", reason="pty is POSIX-only")


@contextlib.contextmanager
def serving(target, *args, **kwargs) -> Iterator[str]:
    """Run a server in a thread; yield what it announced; always stop and join it."""
    ready: list[str] = []
    announced = threading.Event()
    stop = threading.Event()
    errors: list[BaseException] = []

    def run() -> None:
        try:
            target(*args, on_ready=lambda where: (ready.append(where), announced.set()),
                   stop=stop, **kwargs)
        except BaseException as e:  # reported to the test below
            errors.append(e)
            announced.set()

    thread = threading.Thread(target=run)
    thread.start()
    try:
        assert announced.wait(5.0)
        if errors:
            raise errors[0]
        yield ready[0]
    finally:
        stop.set()
        thread.join(5.0)
        assert not thread.is_alive()
    if errors:
        raise errors[0]


def vx_of_frames(data: bytes) -> list[int]:
    events = reference_scan(data)
    frames = [e[3] for e in events if e[0] == "frame" and e[1] == "uplink"]
    return [int.from_bytes(f[2:4], "big", signed=True) for f in frames]


def drive_and_check(port: serial.SerialBase, vx_mm: int) -> None:
    """Valid frames come in; a command written changes the reported vx."""
    data = port.read(24 * 4)
    assert len(vx_of_frames(data)) == 4 and len(data) == 96
    port.write(command(vx=vx_mm))
    time.sleep(0.5)
    port.reset_input_buffer()
    assert vx_of_frames(port.read(48))[-1] == pytest.approx(vx_mm, abs=6)


# -- pty ----------------------------------------------------------------------------------------

@posix_only
def test_a_client_opens_the_pty_reads_frames_and_drives_the_chassis(tmp_path):
    link = tmp_path / "wheeltec_controller"
    with serving(serve_pty, SimConfig(rate=50), link=str(link)) as path:
        assert path.startswith("/dev/") and os.readlink(link) == path
        with serial.Serial(str(link), 115200, timeout=1) as port:
            drive_and_check(port, 300)
        # closed and opened again: the same chassis is still running with its latched command
        with serial.Serial(path, 115200, timeout=1) as port:
            assert vx_of_frames(port.read(48))[-1] == pytest.approx(300, abs=6)
            drive_and_check(port, -200)
    assert not os.path.lexists(link)


@posix_only
def test_the_pty_is_raw_no_echo_no_newline_translation(tmp_path):
    with serving(serve_pty, SimConfig(rate=5)) as path:
        fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
        try:
            os.write(fd, b"\r\n\x03" + command(vx=100))
            time.sleep(0.25)
            data = os.read(fd, 4096)
        finally:
            os.close(fd)
        assert b"\r\n\x03" not in data  # no echo
        assert vx_of_frames(data)  # frames intact: no 0x0A -> 0x0D 0x0A
    assert len(data) % 24 == 0


@posix_only
def test_an_existing_symlink_is_replaced_and_a_regular_file_is_refused(tmp_path):
    link = tmp_path / "port"
    os.symlink("/nonexistent", link)
    with serving(serve_pty, SimConfig(), link=str(link)) as path:
        assert os.readlink(link) == path
    assert not os.path.lexists(link)
    regular = tmp_path / "file"
    regular.write_text("keep me")
    with pytest.raises(ServeError, match="not a symlink"):
        with serving(serve_pty, SimConfig(), link=str(regular)):
            pass
    assert regular.read_text() == "keep me"


@posix_only
def test_a_client_that_never_reads_does_not_block_the_server(tmp_path):
    with serving(serve_pty, SimConfig(rate=1000)) as path:
        fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
        try:
            time.sleep(1.0)  # 24 kB came due; the pty holds less than that
            os.write(fd, command(vx=150))
            time.sleep(0.3)
            os.set_blocking(fd, False)
            data = b""
            with contextlib.suppress(BlockingIOError):
                while True:
                    data += os.read(fd, 65536)
        finally:
            os.close(fd)
    assert 0 < len(data) < 24000
    assert vx_of_frames(data)[-1] == pytest.approx(150, abs=5)  # the server kept serving


linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="only Linux tells who holds a pty (inotify)")


@linux_only
def test_while_no_client_holds_the_pty_nothing_is_sent_nor_tapped(tmp_path):
    taps: list[tuple[str, int]] = []
    said: list[bool] = []
    changed = threading.Condition()

    def tap(direction: str, data: bytes) -> None:
        taps.append((direction, len(data)))

    def on_clients(present: bool) -> None:
        with changed:
            said.append(present)
            changed.notify_all()

    with serving(serve_pty, SimConfig(rate=500), tap=tap, on_clients=on_clients) as path:
        with serial.Serial(path, timeout=1) as port:
            assert len(vx_of_frames(port.read(48))) == 2
        with changed:
            assert changed.wait_for(lambda: said == [True, False], 5.0), said
            heard = len(taps)  # no write follows the notice in the server's loop
        time.sleep(0.5)  # 6 kB came due meanwhile, with nobody to hear them
        assert len(taps) == heard
        with serial.Serial(path, timeout=1) as port:  # a new client hears fresh frames
            data = port.read(24 * 3)
            assert len(vx_of_frames(data)) == 3
        with changed:
            assert changed.wait_for(lambda: said == [True, False, True, False], 5.0), said
    assert len(taps) > heard


@linux_only
def test_sim_record_stops_recording_rx_when_its_client_closes_the_pty(tmp_path):
    from assistant.capture import EVENT, RX, Capture

    def monitor(pty: str) -> None:  # a process of its own: the exit guards start a thread
        r = subprocess.run([sys.executable, "-m", "assistant", "monitor", pty, "--duration", "0.3"],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr

    path = str(tmp_path / "sim.wtcap")
    proc = subprocess.Popen([sys.executable, "-m", "assistant", "sim", "--pty", "--rate", "200",
                             "--record", path], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)

    def events() -> list[dict]:
        with Capture(path) as cap:
            return [r.event for r in cap.records() if r.kind == EVENT]

    try:
        pty = proc.stdout.readline().strip()
        monitor(pty)
        deadline = time.monotonic() + 10
        while sum(e["event"] == "close" for e in events()) < 1:  # the client's close, said
            assert time.monotonic() < deadline, events()
            time.sleep(0.05)
        time.sleep(0.5)  # 2.4 kB came due with nobody to hear them
        monitor(pty)
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(10)
        proc.stdout.close()
    with Capture(path) as cap:
        records = list(cap.records())
    marks = [(i, r.event) for i, r in enumerate(records) if r.kind == EVENT]
    assert [e["event"] for _, e in marks] == ["open", "open", "close", "open", "close", "close"]
    assert "no client holds the pty" in marks[2][1]["reason"]
    rx_at = [i for i, r in enumerate(records) if r.kind == RX]
    # RX only while a client held the pty: between each client's open and its close
    held = [(marks[1][0], marks[2][0]), (marks[3][0], marks[4][0])]
    assert rx_at and all(any(lo < i < hi for lo, hi in held) for i in rx_at)
    assert any(held[1][0] < i < held[1][1] for i in rx_at)  # the second client was heard


# -- TCP ----------------------------------------------------------------------------------------

def test_tcp_serves_socket_clients_one_at_a_time_each_on_a_fresh_power_on():
    with serving(serve_tcp, SimConfig(rate=50, model="mec"), 0) as url:
        assert url.startswith("socket://127.0.0.1:")
        with contextlib.closing(serial.serial_for_url(url, timeout=1)) as port:
            drive_and_check(port, 250)
            with contextlib.closing(serial.serial_for_url(url, timeout=1)) as second:
                with pytest.raises(serial.SerialException, match="disconnected"):
                    second.read(24)  # refused while the first one is connected
            drive_and_check(port, 350)  # and the first one never noticed
        with contextlib.closing(serial.serial_for_url(url, timeout=1)) as port:
            assert vx_of_frames(port.read(48)) == [0, 0]  # a new connection, a new power-on
            drive_and_check(port, 100)


def test_tcp_refuses_a_port_it_cannot_bind():
    with serving(serve_tcp, SimConfig(), 0) as url:
        port = int(url.rsplit(":", 1)[1])
        with pytest.raises(ServeError, match="cannot listen"):
            serve_tcp(SimConfig(), port)


def test_monitor_of_the_tcp_server_reads_every_frame_not_a_byte_a_poll(monkeypatch):
    """pyserial's socket:// says 0 or 1 byte waiting; a read of that much got 1 frame in 5 s
    of a 20-frame/s chassis.  The path the --pty message sends Windows users down."""
    import assistant.link
    from assistant.cli import main
    # in-process: no signal handlers left in the test runner (tests/test_cli_link.py does so)
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)
    with serving(serve_tcp, SimConfig(rate=50), 0) as url:
        out = io.StringIO()
        assert main(["monitor", url, "--duration", "2", "--json", "--no-reconnect"], out=out) == 0
    summary = json.loads(out.getvalue().splitlines()[-1])
    assert summary["kind"] == "summary" and summary["bad_checksum"] == 0
    assert summary["frames"]["uplink"] >= 50  # 100 are sent in the 2 s; a byte a poll read 1


# -- the sim sub-command ------------------------------------------------------------------------

class Refused(Exception):
    pass


class RaisingParser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise Refused(message)


def sim_parser() -> argparse.ArgumentParser:
    parser = RaisingParser(prog="wheeltec-assistant")
    add_parser(parser.add_subparsers(dest="command", parser_class=RaisingParser), RaisingParser)
    return parser


def test_the_options_reach_the_config():
    args = sim_parser().parse_args(
        "sim --model akm --rate 50 --battery 12 --boot 10 --watchdog 1 --bad-bcc 0.1 "
        "--noise 0.2 --seed 5 --recharge --firmware c50c --motor ideal --tcp 0".split())
    assert args.run is run_sim and args.tcp == 0 and not args.pty
    from assistant.sim.cli import config_from_args
    assert config_from_args(args) == SimConfig(model="akm", rate=50, battery=12, boot=10,
                                               watchdog=1, bad_bcc=0.1, noise=0.2, seed=5,
                                               recharge=True, firmware="c50c", motor="ideal")
    defaults = config_from_args(sim_parser().parse_args(["sim", "--tcp", "0"]))
    assert (defaults.firmware, defaults.motor) == ("c50x", "firmware")


@pytest.mark.parametrize("argv, message", [
    ("sim --pty --rate 0", "argument --rate: must be above 0 and at most 1000 Hz, got 0"),
    ("sim --pty --rate x", "argument --rate: must be a number, got 'x'"),
    ("sim --pty --bad-bcc 2", "argument --bad-bcc: must be a probability between 0 and 1"),
    ("sim --pty --seed 1.5", "argument --seed: must be a whole number"),
    ("sim --pty --model tank", "invalid choice: 'tank'"),
    ("sim --tcp 70000", "argument --tcp: a port is 0..65535, got 70000"),
    ("sim --pty --tcp 1", "not allowed with argument"),
    ("sim", "one of the arguments --pty --tcp is required"),
])
def test_bad_options_are_refused_in_one_line(argv, message):
    with pytest.raises(Refused, match=message):
        sim_parser().parse_args(argv.split())


def test_link_without_pty_is_a_value_error():
    args = sim_parser().parse_args("sim --tcp 0 --link /tmp/x".split())
    with pytest.raises(ValueError, match="--link goes with --pty"):
        run_sim(args, io.StringIO(), io.StringIO())


def test_run_sim_prints_the_url_first_and_serves_until_stopped():
    args = sim_parser().parse_args("sim --tcp 0 --rate 50".split())
    out = io.StringIO()
    stop = threading.Event()
    result: list[int] = []
    thread = threading.Thread(target=lambda: result.append(run_sim(args, out, None, stop=stop)))
    thread.start()
    try:
        deadline = time.monotonic() + 5
        while "\n" not in out.getvalue() and time.monotonic() < deadline:
            time.sleep(0.01)
        url = out.getvalue().splitlines()[0]
        with contextlib.closing(serial.serial_for_url(url, timeout=1)) as port:
            assert len(vx_of_frames(port.read(48))) == 2
    finally:
        stop.set()
        thread.join(5)
    assert result == [0]


@posix_only
def test_the_sim_command_in_a_process_removes_its_link_on_sigterm(tmp_path):
    link = tmp_path / "ttySIM"
    code = ("import sys, argparse\n"
            "from assistant.sim.cli import add_parser\n"
            "p = argparse.ArgumentParser(); add_parser(p.add_subparsers())\n"
            "a = p.parse_args(sys.argv[1:]); sys.exit(a.run(a, sys.stdout, sys.stdin))\n")
    proc = subprocess.Popen([sys.executable, "-c", code, "sim", "--pty", "--link", str(link)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/") and os.readlink(link) == path
        with serial.Serial(str(link), timeout=1) as port:
            assert len(vx_of_frames(port.read(48))) == 2
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(5) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(5)
        proc.stdout.close()
        proc.stderr.close()
    assert not os.path.lexists(link)


def test_every_sim_module_imports_and_runs_with_qt_blocked():
    from test_qt_free import run_with_qt_blocked
    result = run_with_qt_blocked("""
import serial
import assistant.sim, assistant.sim.serve, assistant.sim.cli, assistant.sim.protocol_sim
port = serial.serial_for_url('sim://omni?rate=100', timeout=1)
assert len(port.read(24)) == 24
port.close()
print('qt-free')
""")
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "qt-free"
