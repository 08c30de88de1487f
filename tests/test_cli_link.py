"""``monitor``, ``send`` and ``ports`` against pty peers, and the exit guards: however the
program ends, the last frame on the wire is the stop frame."""
from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from types import SimpleNamespace

import pytest
from peers import PtyPeer
from wire import MANUAL_UPLINK, STOP_COMMAND, command

import assistant.link
from assistant.cli import main
from assistant.link.ports import CONTROLLER_LINK, UsbIdentity, find_again, identity_of, list_ports

posix_only = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")


@pytest.fixture(autouse=True)
def no_process_wide_guards(monkeypatch):
    # In-process runs must not leave signal handlers and hooks in the test runner; the
    # subprocess tests below check the real guards.
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)


class Chassis20Hz(threading.Thread):
    """The peer plays a chassis: the manual's frame at 20 Hz until stopped."""

    def __init__(self, peer: PtyPeer) -> None:
        super().__init__(daemon=True)
        self.peer, self.stop = peer, threading.Event()

    def run(self) -> None:
        while not self.stop.wait(0.05):
            try:
                self.peer.write(MANUAL_UPLINK)
            except OSError:
                return

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.join()


@posix_only
def test_monitor_json_has_host_time_and_the_summary_has_the_measured_rate(peer):
    out = io.StringIO()
    with Chassis20Hz(peer):
        t0 = time.time()
        assert main(["monitor", peer.path, "--json", "--duration", "1.5"], out=out) == 0
        t1 = time.time()
    lines = [json.loads(line) for line in out.getvalue().splitlines()]
    frames, summary = lines[:-1], lines[-1]
    assert frames and all(f["kind"] == "uplink" for f in frames)
    assert all(t0 <= f["t"] <= t1 for f in frames)
    assert [f["t"] for f in frames] == sorted(f["t"] for f in frames)
    assert frames[0]["vx"] == pytest.approx(0.155) and frames[0]["battery"] == pytest.approx(23.431)
    assert summary["kind"] == "summary" and summary["frames"]["uplink"] == len(frames)
    assert 15 <= summary["rate_hz"] <= 25
    assert 20 <= len(frames) <= 36


@posix_only
def test_monitor_text_is_one_line_per_frame_with_the_clock(peer):
    out = io.StringIO()
    # Opening a port discards what was waiting in it, so the chassis speaks once it is open.
    later = threading.Timer(0.3, peer.write, [MANUAL_UPLINK + b"boot ok\r\n" + MANUAL_UPLINK])
    later.start()
    try:
        assert main(["monitor", peer.path, "--duration", "1"], out=out) == 0
    finally:
        later.join()
    text = out.getvalue().splitlines()
    assert "uplink" in text[0] and "vx=0.155 m/s" in text[0] and text[0][2] == ":"
    assert any("boot ok" in line for line in text)
    assert text[-1].startswith("summary:")


def test_monitor_on_a_missing_port_says_so_and_fails(tmp_path, capsys):
    assert main(["monitor", str(tmp_path / "ttyUSB5"), "--duration", "1"], out=io.StringIO()) == 3
    err = capsys.readouterr().err
    assert "does not exist" in err and "Traceback" not in err


@pytest.mark.parametrize("argv", [["monitor", "loop://", "--duration", "0"],
                                  ["monitor", "loop://", "--baud", "fast"],
                                  ["send", "loop://", "--vx", "5"],
                                  ["send", "loop://", "--vx", "0.1", "--rate", "0"],
                                  ["send", "loop://", "--vx", "abc"]])
def test_bad_arguments_are_one_line_and_exit_2(argv, capsys):
    assert main(argv, out=io.StringIO()) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("wheeltec-assistant: error:")


@posix_only
def test_send_streams_for_the_duration_then_stops(peer):
    out = io.StringIO()
    assert main(["send", peer.path, "--vx", "0.1", "--duration", "1", "--rate", "20"], out=out) == 0
    wire = peer.read_for(0.2)
    n = wire.count(command(vx=100))
    assert 14 <= n <= 26
    assert wire.endswith(STOP_COMMAND)
    assert wire == command(vx=100) * n + STOP_COMMAND
    assert f"sent {n + 1} frames" in out.getvalue()


@posix_only
def test_send_in_recharge_mode_keeps_the_mode_and_ends_with_a_mode_0_zero(peer):
    out = io.StringIO()
    assert main(["send", peer.path, "--vx", "0.1", "--mode", "1", "--duration", "0.5"],
                out=out) == 0
    wire = peer.read_for(0.2)
    n = wire.count(command(vx=100, mode=1))
    assert n >= 5 and wire == command(vx=100, mode=1) * n + STOP_COMMAND
    assert "last: 7B 00 00 00 00 00 00 00 00 7B 7D" in out.getvalue()


@posix_only
def test_send_of_a_zero_in_recharge_mode_turns_it_on_then_the_last_frame_turns_it_off(peer):
    # Zero frames keep the mode: before, a mode-1 zero went out as three plain (mode-0) zeros,
    # which cancel recharge instead of starting it.
    assert main(["send", peer.path, "--mode", "2", "--flag", "1", "--duration", "0.3"],
                out=io.StringIO()) == 0
    wire = peer.read_for(0.2)
    assert wire == command(mode=2, flag=1) * 3 + STOP_COMMAND


@posix_only
def test_send_with_the_preamble(peer):
    assert main(["send", peer.path, "--vz", "0.5", "--duration", "0.2", "--preamble"],
                out=io.StringIO()) == 0
    wire = peer.read_for(0.2)
    assert wire.startswith(bytes(9) + command(vz=500))
    assert wire.endswith(bytes(9) + STOP_COMMAND)


# -- the exit guards, in real processes --------------------------------------------------------

def _start(args: list[str]) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "assistant", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@posix_only
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 128 + 15)])
def test_a_signal_while_sending_leaves_zero_as_the_last_frame(peer, sig, code):
    proc = _start(["send", peer.path, "--vx", "0.2", "--duration", "60"])
    try:
        peer.read_until(lambda b: b.count(command(vx=200)) >= 3, timeout=20)
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    peer.read_for(0.2)
    assert peer.received.endswith(STOP_COMMAND), err
    assert proc.returncode == code, err
    assert "Traceback" not in err


def run_driving_script(peer, ending: str) -> subprocess.CompletedProcess:
    """A program with the exit guards and a link driving at vx 0.3 on its own thread, which
    then runs ``ending``."""
    script = textwrap.dedent(f"""
        import os, signal, threading, time
        from assistant.link import Link, LineSettings, install_exit_guards
        install_exit_guards()
        link = Link(LineSettings({peer.path!r}))
        threading.Thread(target=link.run, daemon=True).start()
        link.set_command(vx=0.3)
        time.sleep(0.5)
    """) + textwrap.dedent(ending)
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=30)


@posix_only
def test_an_unhandled_exception_leaves_zero_as_the_last_frame(peer):
    proc = run_driving_script(peer, """
        raise RuntimeError("a bug somewhere in the program")
    """)
    assert proc.returncode == 1 and "a bug somewhere" in proc.stderr
    wire = peer.read_for(0.3)
    assert command(vx=300) in wire
    assert wire.endswith(STOP_COMMAND)


@posix_only
def test_sigterm_inside_the_command_lock_still_stops_the_robot_and_exits(peer):
    # Signal handlers run in the main thread between two bytecodes, so SIGTERM can arrive
    # while the main thread holds a link's command lock (set_command does, from the window).
    proc = run_driving_script(peer, """
        with link._lock:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)  # the handler runs here, lock held
    """)
    assert proc.returncode == 128 + signal.SIGTERM, proc.stderr
    wire = peer.read_for(0.3)
    assert command(vx=300) in wire and wire.endswith(STOP_COMMAND)


# -- ports -------------------------------------------------------------------------------------

def _fake(device, vid=None, pid=None, serial_number=None, location=None, description="n/a"):
    return SimpleNamespace(device=device, vid=vid, pid=pid, serial_number=serial_number,
                           location=location, description=description, manufacturer=None)


def test_likely_chassis_adapters_are_marked_and_listed_first():
    ports = list_ports(lambda: [
        _fake("/dev/ttyS0"),
        _fake("/dev/ttyACM0", 0x2341, 0x0043, description="Arduino Uno"),
        _fake("/dev/ttyUSB1", 0x1A86, 0x7523, description="USB Serial"),
        _fake("/dev/ttyACM1", 0x1A86, 0x55D4, "5434012345", description="USB Single Serial"),
        _fake("/dev/ttyUSB0", 0x10C4, 0xEA60, "0001", description="CP2102"),
    ])
    names = [p.device for p in ports if p.device != CONTROLLER_LINK]
    assert names[:3] == ["/dev/ttyACM1", "/dev/ttyUSB0", "/dev/ttyUSB1"]
    assert {p.device: p.adapter for p in ports if p.adapter} == {
        "/dev/ttyACM1": "CH9102", "/dev/ttyUSB0": "CP2102", "/dev/ttyUSB1": "CH340"}
    label = ports[0].label()
    assert "1a86:55d4" in label and "CH9102" in label and "likely chassis" in label
    assert not next(p for p in ports if p.device == "/dev/ttyACM0").likely_chassis


def test_the_same_adapter_is_found_again_under_a_new_name():
    before = list_ports(lambda: [_fake("/dev/ttyUSB0", 0x1A86, 0x55D4, "A1"),
                                 _fake("/dev/ttyUSB1", 0x1A86, 0x55D4, "B2")])
    who = identity_of("/dev/ttyUSB0", before)
    assert who == UsbIdentity(0x1A86, 0x55D4, "A1")
    after = list_ports(lambda: [_fake("/dev/ttyUSB1", 0x1A86, 0x55D4, "B2"),
                                _fake("/dev/ttyUSB2", 0x1A86, 0x55D4, "A1")])
    assert find_again(who, after) == "/dev/ttyUSB2"
    assert find_again(who, list_ports(lambda: [_fake("/dev/ttyUSB1", 0x1A86, 0x55D4, "B2")])) is None


def test_adapters_without_a_serial_number_are_told_apart_by_their_usb_socket():
    who = UsbIdentity(0x1A86, 0x7523, None, "1-1.2")
    ports = list_ports(lambda: [_fake("/dev/ttyUSB0", 0x1A86, 0x7523, None, "1-1.3"),
                                _fake("/dev/ttyUSB1", 0x1A86, 0x7523, None, "1-1.2")])
    assert find_again(who, ports) == "/dev/ttyUSB1"


def test_ports_command_lists_and_mentions_the_simulator():
    out = io.StringIO()
    assert main(["ports"], out=out) == 0
    assert "sim://diff" in out.getvalue()
    out = io.StringIO()
    assert main(["ports", "--json"], out=out) == 0
    for line in out.getvalue().splitlines():
        assert set(json.loads(line)) >= {"device", "vid", "pid", "likely_chassis"}


def test_the_monitor_rate_does_not_count_the_first_reads_frames_as_arrived_in_the_span():
    from assistant.cli import _Reporter
    from assistant.traffic import Received
    from assistant.protocol import StreamParser
    reporter = _Reporter(io.StringIO(), as_json=True, show=False)
    p = StreamParser()
    for i in range(11):  # 20 Hz, read every 0.15 s: three frames a read
        data = MANUAL_UPLINK * 3
        reporter.on_traffic(Received(1000 + 0.15 * i, 5 + 0.15 * i, p.offset, data, p.feed(data)))
    assert reporter.rate_hz() == pytest.approx(20.0)  # not 32 / 1.5 = 21.3
