"""The baud finder names the rate a chassis speaks at, listening only.

A pty has no baud rate of its own, so the test's chassis plays a UART at a fixed rate: before
each write it reads the speed the finder set on the slave (``tcgetattr`` on the master shows
the slave's settings) and, unless the two match, turns its bytes into what a UART at the
finder's rate would make of them (the line's bits resampled at the other rate, framing errors
as NUL).  Whatever the finder writes would arrive at the master: nothing may."""
from __future__ import annotations

import errno
import io
import json
import os
import select
import threading
import tty

import pytest
from wire import uplink

import assistant.doctor
from assistant.cli import main
from assistant.doctor import Environment
from assistant.doctor.baud import STANDARD_BAUDS, find_baud

termios = pytest.importorskip("termios")
pytestmark = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")

SPEEDS = {getattr(termios, f"B{b}"): b for b in (*STANDARD_BAUDS, 1200, 4800, 250000)
          if hasattr(termios, f"B{b}")}


def uart_bits(data: bytes) -> list[int]:
    """The line level, one entry per bit time of the sender: idle, then per byte a start bit,
    8 data bits LSB first and a stop bit; then idle again."""
    bits = [1, 1]
    for byte in data:
        bits += [0] + [(byte >> i) & 1 for i in range(8)] + [1]
    return bits + [1, 1]


def as_received(data: bytes, sent_at: int, read_at: int) -> bytes:
    """What a UART reading at ``read_at`` baud makes of ``data`` sent at ``sent_at``."""
    if sent_at == read_at:
        return data
    bits = uart_bits(data)
    tx, rx = 1.0 / sent_at, 1.0 / read_at

    def level(t: float) -> int:
        i = int(t / tx)
        return bits[i] if i < len(bits) else 1

    out, t = bytearray(), 0.0
    while True:
        # the next falling edge at or after t (edges fall on the sender's bit boundaries)
        i = max(1, int(t / tx + 0.999999))
        while i < len(bits) and not (bits[i] == 0 and bits[i - 1] == 1):
            i += 1
        if i >= len(bits):
            return bytes(out)
        start = i * tx
        value = sum(level(start + (k + 1.5) * rx) << k for k in range(8))
        framing_error = level(start + 9.5 * rx) == 0
        out.append(0 if framing_error else value)
        t = start + 9.5 * rx


class UartChassis(threading.Thread):
    """Sends uplink frames at ``baud`` into the pty's master, garbled for any other rate the
    reader set; keeps whatever the reader wrote."""

    def __init__(self, baud: int | None) -> None:
        super().__init__(daemon=True, name=f"uart chassis {baud}")
        self.baud = baud  # None: silent
        self.master, slave = os.openpty()
        self.path = os.ttyname(slave)
        tty.setraw(slave)  # no echo of what the chassis sends back into its own ears
        os.close(slave)  # the finder opens the slave by its name, as a port
        os.set_blocking(self.master, False)
        self.frames = uplink(vx=120, vz=-300) + uplink(battery_mv=23800)
        self.received = bytearray()
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.wait(0.01):
            try:
                readable, _, _ = select.select([self.master], [], [], 0)
                if readable:
                    self.received += os.read(self.master, 4096)
            except OSError as e:
                if e.errno != errno.EIO:  # EIO: no one has the slave open right now
                    raise
            if self.baud is None:
                continue
            reader = SPEEDS.get(termios.tcgetattr(self.master)[5], 0)
            try:
                os.write(self.master, as_received(self.frames, self.baud, reader))
            except OSError as e:
                if e.errno not in (errno.EAGAIN, errno.EIO):
                    raise

    def __enter__(self) -> "UartChassis":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop.set()
        self.join()
        try:
            self.received += os.read(self.master, 4096)
        except OSError:
            pass
        os.close(self.master)


def test_the_resampler_garbles_a_mismatched_rate_and_keeps_a_matched_one():
    frame = uplink(vx=120)
    assert as_received(frame, 115200, 115200) == frame
    for other in (9600, 57600, 230400, 921600):
        assert as_received(frame, 115200, other) != frame
    # a slightly fast clock (1 %) still reads right, as a real UART does
    assert as_received(frame, 115200, 116352) == frame


@pytest.mark.parametrize("baud", STANDARD_BAUDS)
def test_the_finder_names_the_rate_the_chassis_speaks_at_and_sends_nothing(baud):
    with UartChassis(baud) as chassis:
        scan = find_baud(chassis.path, listen_s=0.4)
    assert scan.fits == baud
    assert scan.heard[0].baud == 115200  # the chassis default is tried first
    last = scan.heard[-1]
    assert last.baud == baud and last.frames >= 3
    assert all(h.frames == 0 for h in scan.heard[:-1])
    assert chassis.received == b""  # not one byte reached the chassis


def test_bytes_at_no_standard_rate_and_a_silent_port_are_told_apart():
    with UartChassis(250000) as chassis:  # a rate the finder does not try
        scan = find_baud(chassis.path, listen_s=0.2)
    assert scan.fits is None and not scan.silent
    assert [h.baud for h in scan.heard] == list(STANDARD_BAUDS)
    assert chassis.received == b""
    with UartChassis(None) as chassis:
        scan = find_baud(chassis.path, listen_s=0.1)
    assert scan.fits is None and scan.silent


def _plain_machine(tmp_path) -> Environment:
    (tmp_path / "proc").mkdir()
    return Environment(platform="linux", sysfs=str(tmp_path / "sys"), proc=str(tmp_path / "proc"),
                       rules_dirs=(), lock_dirs=(str(tmp_path),), uid=0)


def test_doctor_port_baud_names_a_non_default_rate_with_its_fix(tmp_path, monkeypatch):
    monkeypatch.setattr(assistant.doctor, "system", lambda: _plain_machine(tmp_path))
    with UartChassis(57600) as chassis:
        out = io.StringIO()
        code = main(["doctor", chassis.path, "--baud", "--lang", "en"], out=out)
    assert code == 0, out.getvalue()
    assert f"{chassis.path} speaks at 57600 baud" in out.getvalue()
    assert "--baud 57600" in out.getvalue()
    assert chassis.received == b""


def test_doctor_port_baud_exits_1_when_no_rate_fits(tmp_path, monkeypatch):
    monkeypatch.setattr(assistant.doctor, "system", lambda: _plain_machine(tmp_path))
    monkeypatch.setattr("assistant.doctor.baud.LISTEN_S", 0.1)  # a silent port costs 8 of these
    with UartChassis(None) as chassis:
        out = io.StringIO()
        code = main(["doctor", chassis.path, "--baud", "--json"], out=out)
    report = json.loads(out.getvalue())
    assert code == 1 and report["exit_status"] == 1
    baud = next(f for f in report["findings"] if f["cause"] == "baud")
    assert baud["level"] == "problem" and "said nothing" in baud["said"]["en"]
    assert baud["facts"]["fits"] is None
