"""Benchmark of getting the device back: unplug and replug a pty chassis again and again.
Prints one JSON object.

    python bench/reconnect.py [--cycles 1000] [--warmup 10] [--rate 20] [--away 0.1]
                              [--window]

A link (on a thread, as in the window) has a path that is a symlink to a pty, the way
``/dev/wheeltec_controller`` points to the adapter.  Each cycle the chassis is unplugged (the pty
is closed and the symlink removed: the link sees EIO), stays away ``--away`` s, and comes back
as a new pty at the same path, streaming uplink frames at ``--rate`` Hz from a random phase, as
a chassis that was already powered does.  No USB identity: the link must hear a frame before it
writes anything (issue 11), and that is what it does in use with a pty or the vendor's link.

  latency_ms   from the node reappearing (the symlink made) to the first frame delivered to the
               link's listener after the gap (``--window``: to the GUI thread's drain of the
               LinkController, what the window puts on screen): median, p95, max
  fds, threads, rss_kb   before (after ``--warmup`` cycles) and after the cycles, and the growth
  missed_zero  cycles where the new pty did not read the stop frame the link owes it

Target (issue 11): latency <= 600 ms; no fd, thread or MB leaked over 1000 cycles.
Linux only (ptys, /proc/self).
"""
from __future__ import annotations

import argparse
import gc
import json
import os
import random
import statistics
import sys
import tempfile
import threading
import time
import tty

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from assistant.link import LineSettings, Link, LinkListener, LinkState  # noqa: E402
from assistant.traffic import Gap, Received  # noqa: E402

STOP = bytes.fromhex("7B 00 00 00 00 00 00 00 00 7B 7D")
# protocol.md's uplink example (built from the manual, not by the project's encoder)
UPLINK = bytes.fromhex("7B 00 00 9B 00 00 FF DF 00 60 00 0C 40 A8 FF FD 00 06 00 1E 5B 87 82 7D")


class Watch(LinkListener):
    """The link's thread reports here; the bench's thread waits on it."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.state = LinkState.CLOSED
        self.first_frame: float | None = None
        self.after_gap = False

    def on_status(self, status) -> None:
        with self.cond:
            self.state = status.state
            self.cond.notify_all()

    def on_traffic(self, item) -> None:
        if isinstance(item, Gap):
            with self.cond:
                self.after_gap = True
            return
        if isinstance(item, Received) and item.batch.frame_count and self.after_gap \
                and self.first_frame is None:
            with self.cond:
                self.first_frame = time.monotonic()
                self.cond.notify_all()

    def arm(self) -> None:
        with self.cond:
            self.first_frame, self.after_gap = None, False

    def wait_state(self, state: LinkState, timeout: float = 10.0) -> None:
        with self.cond:
            if not self.cond.wait_for(lambda: self.state == state, timeout):
                raise SystemExit(f"the link did not reach {state.value} in {timeout} s")


class Pty:
    def __init__(self, link: str) -> None:
        self.master, self.slave = os.openpty()
        tty.setraw(self.master)
        tty.setraw(self.slave)
        os.set_blocking(self.master, False)
        self.device = os.ttyname(self.slave)
        temp = f"{link}.tmp"
        os.symlink(self.device, temp)
        os.replace(temp, link)  # the node appears at the path at once, whole
        self.link = link
        self.heard = bytearray()

    def write(self, data: bytes) -> None:
        try:
            os.write(self.master, data)
        except BlockingIOError:
            pass

    def read(self) -> None:
        while True:
            try:
                chunk = os.read(self.master, 4096)
            except (BlockingIOError, OSError):
                return
            if not chunk:
                return
            self.heard += chunk

    def unplug(self) -> None:
        try:
            os.unlink(self.link)
        except FileNotFoundError:
            pass
        os.close(self.master)
        os.close(self.slave)


def counts() -> dict:
    with open("/proc/self/status", encoding="ascii") as f:
        rss = next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))
    return {"fds": len(os.listdir("/proc/self/fd")), "threads": threading.active_count(),
            "native_threads": len(os.listdir("/proc/self/task")), "rss_kb": rss}


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(q * (len(ordered) - 1))))]


class WindowSide:
    """``--window``: the link through the window's LinkController; the first frame counts when
    the GUI thread drains it, as the window does on ``traffic_ready``."""

    def __init__(self, path: str, watch: Watch) -> None:
        from PySide6.QtCore import QCoreApplication
        from assistant.ui.link_worker import LinkController
        self.app = QCoreApplication.instance() or QCoreApplication([])
        self.watch = watch
        self.controller = LinkController()
        self.controller.status_changed.connect(lambda s: watch.on_status(s))
        self.controller.traffic_ready.connect(self._drain)
        self.controller.open(LineSettings(path))

    def _drain(self) -> None:
        for item in self.controller.drain():
            self.watch.on_traffic(item)

    def pump(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.app.processEvents()
            time.sleep(0.001)

    def close(self) -> None:
        self.controller.close()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=1000)
    ap.add_argument("--warmup", type=int, default=10)
    ap.add_argument("--rate", type=float, default=20.0, help="the chassis's uplink rate, Hz")
    ap.add_argument("--away", type=float, default=0.1, help="seconds unplugged per cycle")
    ap.add_argument("--window", action="store_true", help="through the window's LinkController")
    args = ap.parse_args()
    if not sys.platform.startswith("linux"):
        raise SystemExit("Linux only (ptys, /proc/self)")
    period = 1.0 / args.rate
    rng = random.Random(11)
    workdir = tempfile.mkdtemp(prefix="reconnect-bench-")
    path = os.path.join(workdir, "wheeltec_controller")
    watch = Watch()
    pty = Pty(path)
    side = thread = link = None
    if args.window:
        side = WindowSide(path, watch)
        wait = side.pump
    else:
        link = Link(LineSettings(path), watch)
        thread = threading.Thread(target=link.run, name="bench link", daemon=True)
        thread.start()
        wait = time.sleep
    deadline = time.monotonic() + 10
    while watch.state != LinkState.OPEN and time.monotonic() < deadline:
        wait(0.01)
    latencies: list[float] = []
    missed_zero = 0
    before = None
    started = time.monotonic()
    for cycle in range(args.warmup + args.cycles):
        if cycle == args.warmup:
            gc.collect()
            before = counts()
        pty.unplug()
        end = time.monotonic() + 5
        while watch.state not in (LinkState.RECONNECTING, LinkState.LOST) \
                and time.monotonic() < end:
            wait(0.001)
        wait(args.away)
        watch.arm()
        pty = Pty(path)
        back = time.monotonic()
        next_frame = back + rng.uniform(0, period)  # a chassis already streaming
        end = back + 10
        while time.monotonic() < end:
            now = time.monotonic()
            if now >= next_frame:
                pty.write(UPLINK)
                next_frame += period
            pty.read()
            if watch.first_frame is not None and STOP in pty.heard:
                break
            wait(min(0.002, max(0.0, next_frame - time.monotonic())))
        if watch.first_frame is None:
            raise SystemExit(f"cycle {cycle}: no frame delivered within 10 s")
        if STOP not in pty.heard:
            missed_zero += 1
        if cycle >= args.warmup:
            latencies.append(watch.first_frame - back)
    elapsed = time.monotonic() - started
    gc.collect()
    after = counts()  # where ``before`` was taken: the link open on a pty, before unplugging
    pty.unplug()
    if side is not None:
        side.close()
    else:
        link.close()
        thread.join(5)
    os.rmdir(workdir)
    ms = [x * 1000 for x in latencies]
    result = {
        "cycles": args.cycles, "warmup": args.warmup, "uplink_hz": args.rate,
        "away_s": args.away, "through": "window LinkController" if args.window else "Link",
        "latency_ms": {"median": round(statistics.median(ms), 1),
                       "p95": round(percentile(ms, 0.95), 1), "max": round(max(ms), 1)},
        "before": before, "after": after,
        "growth": {k: after[k] - before[k] for k in before},
        "missed_zero": missed_zero, "seconds": round(elapsed, 1),
        "load_avg_1m": round(os.getloadavg()[0], 2),
    }
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
