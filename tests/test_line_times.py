"""A line's time is when its bytes reached the host, measured against a feeder that stamps
what it writes with its own clock; lines are in the order things happened, a sent frame
between the reads around it.  Debugging evidence, not a period spread over a read."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from assistant.link import LineSettings, LinkState
from assistant.protocol import encode_command
from assistant.session import FRAME, SENT

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")

# The feeder: one uplink frame every PERIOD s, its index in vx, stamped with time.time()
# right after the write; prints the stamps when done.
FEEDER = r"""
import json, os, struct, sys, time
from functools import reduce
fd, period, count = int(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
def frame(i):
    body = struct.pack(">BBhhhhhhhhhH", 0x7B, 0, i, 0, 0, 0, 0, 16384, 0, 0, 0, 24000)
    return body + bytes([reduce(lambda a, b: a ^ b, body, 0), 0x7D])
stamps = []
start = time.monotonic() + 0.2
for i in range(count):
    while time.monotonic() < start + i * period:
        time.sleep(0.0005)
    os.write(fd, frame(i))
    stamps.append(time.time())
print(json.dumps(stamps))
"""


@pytest.mark.parametrize("period", [0.05, 0.01])  # 20 Hz (the firmware's) and 100 frames/s
def test_pane_times_are_the_arrival_times_and_in_order(qtbot, window, period):
    import tty  # POSIX only, as the whole module (pytestmark): not imported on Windows
    master, slave = os.openpty()
    tty.setraw(master)
    tty.setraw(slave)
    try:
        window.open_port(LineSettings(os.ttyname(slave)), False)
        qtbot.waitUntil(lambda: window.controller.status is not None
                        and window.controller.status.state == LinkState.OPEN, timeout=5000)
        count = int(2.0 / period)
        feeder = subprocess.Popen([sys.executable, "-c", FEEDER, str(master), str(period),
                                   str(count)], pass_fds=(master,), stdout=subprocess.PIPE,
                                  text=True)
        # Sends while frames come in: each TX line must sit between the reads around it.
        sends = iter(range(1, 6))

        def send_some():
            i = next(sends, None)
            if i is not None:
                window.controller.send(encode_command(0.01 * i, 0, 0))
        from PySide6.QtCore import QTimer
        timer = QTimer(interval=300)
        timer.timeout.connect(send_some)
        timer.start()
        qtbot.waitUntil(lambda: feeder.poll() is not None, timeout=30000)  # the window runs
        stamps = json.loads(feeder.communicate()[0])
        timer.stop()
        qtbot.waitUntil(lambda: sum(1 for e in window.session.log.entries_since(0)
                                    if e.kind == FRAME) >= count, timeout=5000)
        entries = window.session.log.entries_since(0)
    finally:
        window.close_port()
        os.close(master)
        os.close(slave)
    frames = [e for e in entries if e.kind == FRAME]
    raw = [(int.from_bytes(e.data[2:4], "big", signed=True), e.t) for e in frames]
    if os.environ.get("LINE_TIMES_DEBUG"):
        print([(i, round((t - stamps[i]) * 1000, 1)) for i, t in raw])
    errors = sorted(abs(t - stamps[i]) for i, t in raw)
    median = errors[len(errors) // 2]
    # 10 ms is the target (bench/gui_ingest.py measures it on a quiet machine); a shared CI
    # machine gets a margin for the odd late wake-up, never the 33-300 ms of a read's spread.
    assert median <= 0.010, f"median {median * 1000:.1f} ms"
    assert errors[int(0.8 * len(errors))] <= 0.020, errors[-10:]
    # in order: the times never go back, TX lines included
    times = [e.t for e in entries if e.kind in (FRAME, SENT)]
    assert all(b >= a for a, b in zip(times, times[1:]))
    assert sum(1 for e in entries if e.kind == SENT) == 5
    # consecutive frames are as far apart as the feeder wrote them, not a clump
    steps = [b.t - a.t for a, b in zip(frames, frames[1:])]
    steps.sort()
    assert abs(steps[len(steps) // 2] - period) <= 0.003
