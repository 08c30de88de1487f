"""The baud finder names the rate a chassis speaks at, listening only: against a pty chassis
that garbles its bytes unless the finder's rate is its own (tests/uart_chassis.py), and whose
master would receive whatever the finder wrote: nothing may arrive."""
from __future__ import annotations

import io
import json
import os

import pytest

import assistant.doctor
from assistant.cli import main
from assistant.doctor import Environment
from assistant.doctor.baud import STANDARD_BAUDS, find_baud
from assistant.doctor.garble import GarbleWatch

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")
if os.name == "posix":
    from uart_chassis import UartChassis, as_received
    from wire import uplink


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


def test_the_finder_is_offered_after_seconds_of_bytes_with_no_valid_frame():
    watch = GarbleWatch()
    assert not watch.observe(0.0, 0, 0, True)
    assert not watch.observe(1.0, 100, 0, True)  # garble starts at t = 1
    assert not watch.observe(3.5, 400, 0, True)
    assert watch.observe(4.1, 500, 0, True)  # 3 s of garble: offer, once
    assert not watch.observe(5.0, 600, 0, True)
    assert not watch.observe(6.0, 700, 3, True)  # frames came: the watch starts again
    assert not watch.observe(10.0, 2000, 3, True)  # frames (3) and bytes since: again garble
    assert watch.observe(10.0 + 3.0 + 0.1, 2100, 3, True)


def test_the_finder_is_not_offered_for_a_quiet_port_a_trickle_or_a_closed_one():
    watch = GarbleWatch()
    assert not any(watch.observe(t, 0, 0, True) for t in range(20))  # silent: nothing to fix
    watch = GarbleWatch()
    assert not any(watch.observe(t, t, 0, True) for t in range(0, 40))  # < 48 bytes in all
    watch = GarbleWatch()
    assert not any(watch.observe(t, 1000 * t, 0, False) for t in range(10))


def test_doctor_port_baud_on_a_port_that_cannot_be_opened_says_why_it_did_not_listen(
        tmp_path, monkeypatch):
    monkeypatch.setattr(assistant.doctor, "system", lambda: _plain_machine(tmp_path))
    out = io.StringIO()
    assert main(["doctor", str(tmp_path / "ttyUSB9"), "--baud", "--lang", "en"], out=out) == 1
    assert "does not exist" in out.getvalue()
    assert "was not looked for: the port cannot be opened yet" in out.getvalue()
