"""The real window, offscreen, with four ports open at once and three of them hostile; run as a
child process by tests/test_hostile_window.py (a crash is the child's exit status).

    python tests/hostile_ports.py SECONDS

The pages, each on a pty of its own (the feeders are threads writing the pty masters):
  0  random bytes at the line rate (what a wrong baud rate looks like)
  1  damaged frames (uplink frames with a byte flipped, cut short, run together, bad BCCs,
     and some whole), and the cable pulled every PULL_S: its pty closed and a new one put
     behind the same path, which the page reconnects to once it answers with a frame (a pty
     has no USB identity: link/core.py's ANSWER_S)
  2  a good chassis at 100 frames/s, every frame of which must be counted
  3  sim:// with noise and bad BCCs
while the window flips between the tabs and the pages' views, as a person looking would.

Prints one JSON line: per page what was fed and counted, the pulls, and what boundary caught.
"""
from __future__ import annotations

import json
import os
import random
import sys
import tempfile
import threading
import time
import tty

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

from PySide6.QtCore import QSettings, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from assistant import url_schemes  # noqa: E402
from assistant.link import LineSettings, LinkState  # noqa: E402
from assistant.ui import boundary  # noqa: E402
from assistant.ui.hotplug import PortWatcher  # noqa: E402
from assistant.ui.main_window import MainWindow  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from wire import uplink  # noqa: E402

url_schemes.register()
LINE_BYTES_PER_S = 11520  # 115200 baud, 8N1
PULL_S = 3.0
GOOD_RATE_HZ = 100


class Pty:
    """A pty whose slave is reached through ``path`` (a symlink), so that it can be replaced."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.master = -1
        self.replace()

    def replace(self) -> None:
        if self.master >= 0:
            os.close(self.master)  # the pull: the window's read sees the hang-up
        self.master, slave = os.openpty()
        tty.setraw(self.master)
        tty.setraw(slave)
        tmp = self.path + ".new"
        os.symlink(os.ttyname(slave), tmp)
        os.replace(tmp, self.path)
        self._slave = slave  # kept open: a pty whose slave is closed gives EIO to the master

    def write(self, data: bytes) -> int:
        try:
            return os.write(self.master, data)
        except OSError:
            return len(data)  # a write to a pty being replaced: as a cable pulled mid-byte


def damaged(rng: random.Random) -> bytes:
    frame = bytearray(uplink(vx=rng.randrange(-500, 500), battery_mv=24000))
    kind = rng.randrange(5)
    if kind == 0:
        frame[rng.randrange(len(frame))] ^= 1 << rng.randrange(8)
    elif kind == 1:
        frame = frame[:rng.randrange(1, len(frame))]
    elif kind == 2:
        frame = frame + frame[:rng.randrange(len(frame))]
    elif kind == 3:
        frame = bytearray(uplink(bcc_delta=rng.randrange(1, 256)))
    return bytes(frame)


def main() -> int:
    seconds = float(sys.argv[1])
    app = QApplication([])
    tmp = tempfile.mkdtemp()
    settings = QSettings(os.path.join(tmp, "settings.ini"), QSettings.Format.IniFormat)
    window = MainWindow(settings, watcher=PortWatcher(scan=lambda: [], interval_ms=1000))
    window.resize(1280, 720)
    window.show()
    pages = [window.pages[0]] + [window.add_port() for _ in range(3)]
    ptys = [Pty(os.path.join(tmp, f"tty{i}")) for i in range(3)]
    fed = [0, 0, 0]
    good_frames = [0]
    pulls = [0]
    stop = threading.Event()
    rng = random.Random(int(os.environ.get("HOSTILE_SEED", "7")))

    def feed_random() -> None:
        start = time.monotonic()
        while not stop.is_set():
            due = int((time.monotonic() - start) * LINE_BYTES_PER_S) - fed[0]
            if due > 0:
                fed[0] += ptys[0].write(rng.randbytes(min(due, 2048)))
            time.sleep(0.005)

    def feed_damaged() -> None:
        local = random.Random(11)
        last_pull = time.monotonic()
        # no pull in the last 2 s: the page has taken the new pty back (on its first whole
        # frame) before the feed stops
        pull_until = last_pull + seconds - 2.0
        while not stop.is_set():
            if time.monotonic() - last_pull >= PULL_S and time.monotonic() < pull_until:
                ptys[1].replace()
                pulls[0] += 1
                last_pull = time.monotonic()
            chunk = b"".join(damaged(local) for _ in range(8))
            fed[1] += ptys[1].write(chunk)
            time.sleep(0.02)

    def feed_good() -> None:
        frame = uplink(vx=100, battery_mv=24000)
        start = time.monotonic()
        while not stop.is_set():
            due = int((time.monotonic() - start) * GOOD_RATE_HZ) - good_frames[0]
            for _ in range(max(0, due)):
                data = frame
                while data:  # a full pty buffer takes part of it: every frame goes whole
                    n = os.write(ptys[2].master, data)
                    data = data[n:]
                good_frames[0] += 1
                fed[2] += len(frame)
            time.sleep(0.005)

    feeders = [threading.Thread(target=f, daemon=True)
               for f in (feed_random, feed_damaged, feed_good)]
    for page, pty in zip(pages[:3], ptys):
        page.open_port(LineSettings(pty.path), True)
    pages[3].open_port(LineSettings("sim://mec?noise=0.2&bad_bcc=0.05&rate=100"), True)

    def start_when_open() -> None:
        # opening flushes the tty's input: the good line is fed only once its port is open
        if all(p.controller.status is not None and p.controller.status.state == LinkState.OPEN
               for p in pages):
            for f in feeders:
                f.start()
            QTimer.singleShot(int(seconds * 1000), finish)
        else:
            QTimer.singleShot(5, start_when_open)

    step = [0]

    def flip() -> None:  # another port's tab, and another view of it
        step[0] += 1
        window.select_page(step[0] % len(pages))
        page = window.page
        page.tabs.setCurrentIndex(step[0] // len(pages) % page.tabs.count())
        window.repaint()

    flipper = QTimer(interval=700)
    flipper.timeout.connect(flip)
    flipper.start()

    def finish() -> None:
        stop.set()
        for f in feeders:
            f.join()
        deadline = time.monotonic() + 10

        def close_when_read() -> None:
            for p in pages:
                p.drain()
            if pages[2].session.stats.bytes_in >= fed[2] or time.monotonic() > deadline:
                QTimer.singleShot(1000, close)
            else:
                QTimer.singleShot(100, close_when_read)
        close_when_read()

    def close() -> None:
        flipper.stop()
        window.stop_all()
        QTimer.singleShot(300, app.quit)

    start_when_open()
    app.exec()
    out = {"pulls": pulls[0], "caught": sum(boundary.failures.values()),
           "good_sent": good_frames[0], "pages": []}
    for i, page in enumerate(pages):
        page.drain()
        s = page.session.stats
        out["pages"].append({"fed": fed[i] if i < 3 else None, "bytes_in": s.bytes_in,
                             "frames": s.frames, "bad": s.bad_checksum, "stray": s.stray_bytes,
                             "gaps": s.gaps, "state": page.controller.status.state.name})
    print(json.dumps(out), flush=True)
    window.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
