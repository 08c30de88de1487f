"""Benchmark: several chassis in one window (issue 23).  Prints one JSON object.

    python bench/multi_port.py [--seconds 20] [--stall-seconds 10] [--stops 10]

The real window, with 1, 2 and 4 ports open (File → Open another port… for each after the
first), each a pty fed by one feeder process (not this one) at 100 frames/s, one after the
other in the same run:
  cpu_percent          this process (the window, its link threads, its parsers) as a share
                       of one core, per number of ports; ``ratio_2`` and ``ratio_4`` against
                       one port (the targets: ≤ 2.1 and ≤ 4.2)
  frames_counted       every port's count against what its feeder wrote
  max_stall_ms         4 ports at 480 frames/s each (the 115200-baud line rate): the worst
                       lateness of a 10 ms timer on the GUI thread (target < 100 ms)
  stop_ms              4 ports, each streaming a command (the drive panel armed at 0.2 m/s on
                       the driven port, the send pane repeating on the others): Space, and
                       the time until a zero frame is read on each wire, per stop the worst
                       wire's (target ≤ 50 ms); p50 and max over ``--stops``
Run it offscreen (the default) or under Xvfb.  Wall-clock figures: a loaded machine shows
it; run it twice.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import select
import struct
import subprocess
import sys
import time
import tty
from functools import reduce
from operator import xor

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

FEEDER = r"""
import os, sys, time
rate, seconds = float(sys.argv[1]), float(sys.argv[2])
fds = [int(v) for v in sys.argv[3].split(",")]
frame = bytes.fromhex(sys.argv[4])
start = time.monotonic()
sent = 0
while (now := time.monotonic()) < start + seconds:
    due = int((now - start) * rate) - sent
    if due > 0:
        chunk = frame * due
        for fd in fds:
            os.write(fd, chunk)
        sent += due
    time.sleep(0.005)  # a burst every 5 ms, as a USB bridge delivers them
print(sent)
"""


READER = r"""
import json, os, select, sys, time
fds = [int(v) for v in sys.argv[1].split(",")]
end = time.monotonic() + float(sys.argv[2])
zero = bytes.fromhex(sys.argv[3])
data = {fd: bytearray() for fd in fds}
seen = {fd: [] for fd in fds}
while time.monotonic() < end:
    for fd in select.select(fds, [], [], 0.005)[0]:
        try:
            chunk = os.read(fd, 65536)
        except OSError:
            continue
        now = time.monotonic()
        buf = data[fd]
        start = max(0, len(buf) - len(zero) + 1)
        buf += chunk
        if zero in buf[start:]:
            seen[fd].append(now)
        del buf[:max(0, len(buf) - len(zero))]
print(json.dumps({str(fd): t for fd, t in seen.items()}))
"""


def uplink(vx: int = 0) -> bytes:
    body = struct.pack(">BBhhhhhhhhhH", 0x7B, 0, vx, 0, 0, 0, 0, 16384, 0, 0, 0, 24000)
    return body + bytes([reduce(xor, body, 0), 0x7D])


STOP_COMMAND = bytes.fromhex("7B 00 00 00 00 00 00 00 00 7B 7D")


def cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


class Ptys:
    def __init__(self, n: int) -> None:
        self.pairs = []
        for _ in range(n):
            master, slave = os.openpty()
            tty.setraw(slave)
            self.pairs.append((master, slave, os.ttyname(slave)))

    @property
    def masters(self) -> list[int]:
        return [m for m, _, _ in self.pairs]

    def drain(self) -> None:
        """What the window wrote, thrown away (a full pty would block its writes)."""
        for m in self.masters:
            while select.select([m], [], [], 0)[0]:
                try:
                    if not os.read(m, 65536):
                        break
                except OSError:
                    break

    def close(self) -> None:
        for m, s, _ in self.pairs:
            for fd in (m, s):
                try:
                    os.close(fd)
                except OSError:
                    pass


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--stall-seconds", type=float, default=10.0)
    ap.add_argument("--stops", type=int, default=10)
    args = ap.parse_args()
    if os.name != "posix":
        print("multi_port: pty pairs are POSIX", file=sys.stderr)
        return 2

    from PySide6.QtCore import QSettings, Qt, QTimer
    from PySide6.QtTest import QTest
    from PySide6.QtWidgets import QApplication
    import tempfile

    from assistant import url_schemes
    from assistant.link import LineSettings, LinkState
    from assistant.ui.hotplug import PortWatcher
    from assistant.ui.main_window import MainWindow
    url_schemes.register()
    app = QApplication.instance() or QApplication(sys.argv[:1])
    tmp = tempfile.mkdtemp(prefix="wheeltec-bench-")
    frame_hex = uplink(vx=100).hex()

    def pump(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            app.processEvents()
            time.sleep(0.002)

    def window_with(n: int, ptys: Ptys) -> MainWindow:
        settings = QSettings(os.path.join(tmp, f"s{n}.ini"), QSettings.Format.IniFormat)
        w = MainWindow(settings, watcher=PortWatcher(scan=lambda: [], interval_ms=1000))
        w.resize(1280, 720)
        w.show()
        pages = [w.pages[0]] + [w.add_port() for _ in range(n - 1)]
        for page, (_, _, path) in zip(pages, ptys.pairs):
            page.open_port(LineSettings(path), False)
        end = time.monotonic() + 10
        while time.monotonic() < end and not all(
                p.controller.status is not None and p.controller.status.state == LinkState.OPEN
                for p in pages):
            pump(0.05)
        w.select_page(0)
        return w

    def feed(ptys: Ptys, rate: float, seconds: float) -> subprocess.Popen:
        masters = ptys.masters
        return subprocess.Popen([sys.executable, "-c", FEEDER, str(rate), str(seconds),
                                 ",".join(map(str, masters)), frame_hex],
                                pass_fds=masters, stdout=subprocess.PIPE, text=True)

    result: dict = {"seconds": args.seconds, "rate_per_port": 100}
    cpu, counted = {}, {}
    for n in (1, 2, 4):
        ptys = Ptys(n)
        w = window_with(n, ptys)
        pump(1.0)
        feeder = feed(ptys, 100, args.seconds)
        c0, t0 = cpu_s(), time.monotonic()
        while feeder.poll() is None:
            pump(0.05)
        c1, t1 = cpu_s(), time.monotonic()
        sent = int(feeder.stdout.read().strip() or 0)
        pump(1.0)  # the last frames drained
        cpu[n] = round(100 * (c1 - c0) / (t1 - t0), 2)
        counted[n] = {"sent_each": sent,
                      "counted": [p.session.stats.snapshot().frames for p in w.pages]}
        w.close()
        ptys.close()
        pump(0.3)
    result["cpu_percent"] = cpu
    result["ratio_2"] = round(cpu[2] / cpu[1], 2) if cpu[1] else None
    result["ratio_4"] = round(cpu[4] / cpu[1], 2) if cpu[1] else None
    result["frames_counted"] = counted

    # the worst GUI stall: 4 ports at 480 frames/s each
    ptys = Ptys(4)
    w = window_with(4, ptys)
    pump(1.0)
    worst = [0.0]
    last = [time.monotonic()]

    def tick() -> None:
        now = time.monotonic()
        worst[0] = max(worst[0], now - last[0] - 0.010)
        last[0] = now
    timer = QTimer(interval=10, timerType=Qt.TimerType.PreciseTimer)
    timer.timeout.connect(tick)
    feeder = feed(ptys, 480, args.stall_seconds)
    last[0] = time.monotonic()
    timer.start()
    while feeder.poll() is None:
        pump(0.02)
    timer.stop()
    sent = int(feeder.stdout.read().strip() or 0)
    pump(1.0)
    result["max_stall_ms"] = round(1000 * worst[0], 1)
    result["stall_frames"] = {"sent_each": sent,
                              "counted": [p.session.stats.snapshot().frames for p in w.pages]}

    # a Stop reaching every wire: every port streaming a command, Space, a zero on each
    stops, gui_ms = [], []
    for _ in range(args.stops):
        for i, page in enumerate(w.pages):
            if i == 0:
                continue
            pane = page.send_pane
            pane.input.setText("7B 00 00 00 64 00 00 00 00")
            pane.repeat_interval.setValue(50)
            pane.repeat_check.setChecked(True)
            pane.send_button.click()
        w.select_page(0)
        panel = w.pages[0].drive_panel
        panel.arm_check.setChecked(True)
        panel.hold_check.setChecked(False)
        panel.axes["X"].spin.setValue(0.2)
        pump(0.4)
        ptys.drain()
        # the wires read by a process of its own (threads here would wait for the GIL the
        # window's threads hold): when each zero frame was complete, by CLOCK_MONOTONIC
        masters = ptys.masters
        reader = subprocess.Popen([sys.executable, "-c", READER, ",".join(map(str, masters)),
                                   "1.5", STOP_COMMAND.hex()], pass_fds=masters,
                                  stdout=subprocess.PIPE, text=True)
        pump(0.3)
        t0 = time.monotonic()
        QTest.keyClick(w, Qt.Key.Key_Space)
        gui_ms.append(1000 * (time.monotonic() - t0))
        while reader.poll() is None:
            pump(0.01)
        zeros = json.loads(reader.stdout.read())
        worst_wire = 0.0
        for master in masters:
            at = next((t for t in zeros[str(master)] if t >= t0), None)
            worst_wire = max(worst_wire, float("inf") if at is None else 1000 * (at - t0))
        stops.append(worst_wire)
        pump(0.3)
    stops.sort()
    result["stop_ms"] = {"p50": round(stops[len(stops) // 2], 1), "max": round(stops[-1], 1),
                         "all": [round(s, 1) for s in stops],
                         # of which the window's own work: the key to every port stopped
                         "gui_max": round(max(gui_ms), 1)}
    w.close()
    ptys.close()
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
