"""Every duration and rate the command line takes is bounded (issue 18, point 7): ``send
--duration 1e12`` killed send's timer thread with an OverflowError (the platform cannot time
such a wait), zeros went out, and the program never ended.  Now each such value is refused
with one argparse-style line and exit status 2, and a timer whose wait fails ends the drive
instead of dying."""
from __future__ import annotations

import io
import subprocess
import sys
import threading
import types

import pytest

from assistant.cli import _SendReporter, main

ERROR_START = "wheeltec-assistant: error: argument "


@pytest.mark.parametrize("argv, says", [
    (["send", "loop://", "--vx", "0.1", "--duration", "1e12"],
     "--duration: must be above 0 and at most 604800 s, got 1e12"),
    (["send", "loop://", "--vx", "0.1", "--duration", "1e308"], "--duration: must be above 0"),
    (["send", "loop://", "--vx", "0.1", "--duration", "0"], "--duration: must be above 0"),
    (["send", "loop://", "--vx", "0.1", "--duration", "-1"], "--duration: must be above 0"),
    (["send", "loop://", "--vx", "0.1", "--rate", "1e308"],
     "--rate: must be above 0 and at most 1000 Hz, got 1e308"),
    (["send", "loop://", "--vx", "0.1", "--rate", "0"], "--rate: must be above 0"),
    (["send", "loop://", "--vx", "0.1", "--reconnect-for", "1e12"],
     "--reconnect-for: must be at least 0 and at most 3600 s, got 1e12"),
    (["send", "loop://", "--vx", "0.1", "--reconnect-for", "-1"], "--reconnect-for: must be at"),
    (["monitor", "loop://", "--duration", "1e12"],
     "--duration: must be above 0 and at most 604800 s, got 1e12"),
    (["monitor", "loop://", "--duration", "0"], "--duration: must be above 0"),
    (["send", "loop://", "--duration", "1e400"], "--duration: '1e400' is not a finite number"),
])
def test_an_impossible_duration_or_rate_is_one_line_and_exit_2(argv, says, capsys):
    if "1e12" in argv or "1e308" in argv:
        # A real process with a deadline: before the fix these ran (and never ended).
        proc = subprocess.run([sys.executable, "-m", "assistant", *argv], capture_output=True,
                              text=True, timeout=60)
        code, out, err = proc.returncode, proc.stdout, proc.stderr
    else:
        out = io.StringIO()
        code = main(argv, out=out)
        out, err = out.getvalue(), capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith(ERROR_START + says), err
    assert lines[0].endswith("(see 'wheeltec-assistant " + argv[0] + " --help')"), err
    assert out == ""


@pytest.mark.parametrize("argv", [["send", "loop://", "--duration", "604800", "--rate", "1000",
                                   "--reconnect-for", "0"],
                                  ["monitor", "loop://", "--duration", "604800"]])
def test_the_bounds_themselves_are_taken(argv):
    from assistant.cli import build_parser
    args = build_parser().parse_args(argv)
    assert args.duration == 604800


def test_a_timer_whose_wait_cannot_be_timed_ends_the_drive_instead_of_dying():
    # What --duration 1e12 reached before it was refused: threading's wait raises
    # OverflowError beyond threading.TIMEOUT_MAX; the timer thread died without closing the
    # link, and send waited for ever.
    closed = threading.Event()
    died = []
    hook, threading.excepthook = threading.excepthook, died.append
    try:
        reporter = _SendReporter(io.StringIO(), 1.0, 0.0)
        reporter.link = types.SimpleNamespace(close=closed.set)
        reporter._close_in(threading.TIMEOUT_MAX * 100)
        assert closed.wait(10), f"the link was never closed; the timer died of {died}"
        reporter.cancel()
    finally:
        threading.excepthook = hook
    assert not died


def test_a_cancelled_timer_does_not_close_the_link():
    closed = threading.Event()
    reporter = _SendReporter(io.StringIO(), 1.0, 0.0)
    reporter.link = types.SimpleNamespace(close=closed.set)
    reporter._close_in(60)
    reporter.cancel()
    assert not closed.wait(0.2)
