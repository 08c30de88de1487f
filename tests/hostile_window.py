"""The real window, offscreen, fed a hostile line for a while; run as a child process by
tests/test_hostile_window.py so that a crash (PySide6 dies with SIGSEGV when an exception
escapes a Qt override) is seen as the child's exit status instead of killing the test run.

    python tests/hostile_window.py random SECONDS     random bytes at the line rate on a pty
    python tests/hostile_window.py sim SECONDS URL     a sim:// URL (noise, bad BCCs)

Prints one JSON line: what was fed and what the window counted.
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
from assistant.link import LineSettings  # noqa: E402
from assistant.ui.hotplug import PortWatcher  # noqa: E402
from assistant.ui import boundary  # noqa: E402
from assistant.ui.main_window import MainWindow  # noqa: E402

url_schemes.register()  # this script builds the window itself, as app.run_window does
LINE_BYTES_PER_S = 11520  # 115200 baud, 8N1


def main() -> int:
    mode, seconds = sys.argv[1], float(sys.argv[2])
    app = QApplication([])
    tmp = tempfile.mkdtemp()
    settings = QSettings(os.path.join(tmp, "settings.ini"), QSettings.Format.IniFormat)
    window = MainWindow(settings, watcher=PortWatcher(scan=lambda: [], interval_ms=1000))
    window.resize(1000, 700)
    window.show()
    fed = [0]
    stop = threading.Event()
    feeder = None
    if mode == "random":
        master, slave = os.openpty()
        tty.setraw(master)
        tty.setraw(slave)
        url = os.ttyname(slave)
        rng = random.Random(int(os.environ.get("HOSTILE_SEED", "5")))

        def feed() -> None:
            start = time.monotonic()
            while not stop.is_set():
                due = int((time.monotonic() - start) * LINE_BYTES_PER_S) - fed[0]
                if due > 0:
                    chunk = rng.randbytes(min(due, 2048))
                    while chunk and not stop.is_set():
                        n = os.write(master, chunk)  # a full pty buffer takes part of it
                        fed[0] += n
                        chunk = chunk[n:]
                time.sleep(0.005)

        feeder = threading.Thread(target=feed, daemon=True)
    else:
        url = sys.argv[3]
    window.open_port(LineSettings(url), False)
    if feeder is not None:
        # Feed only once the port is open: opening flushes the tty's input (pyserial's open()
        # ends in reset_input_buffer), so bytes written before it are gone by design, and on
        # a busy machine the link's thread opens the port tens of ms after open_port returns
        # (87 and 177 bytes were lost so, one run in two).
        from assistant.link import LinkState

        def start_when_open() -> None:
            status = window.controller.status
            if status is not None and status.state == LinkState.OPEN:
                feeder.start()
            else:
                QTimer.singleShot(5, start_when_open)
        start_when_open()

    # Let the panes scroll and paint as a person watching would see them; switch tabs so the
    # plots paint too.
    order = [0, 0, 1, 0, 0, 2]  # the traffic pane most of the time
    step = [0]

    def flip() -> None:
        step[0] += 1
        window.tabs.setCurrentIndex(order[step[0] % len(order)] % window.tabs.count())
        window.repaint()

    flipper = QTimer(interval=2000)
    flipper.timeout.connect(flip)
    flipper.start()

    def finish() -> None:
        # The feeder stops first; the window reads the rest and decides what the parser
        # holds (as a quiet line does) before the port is closed.
        stop.set()
        if feeder is not None:
            feeder.join()
        # close once every byte fed has been read (or 10 s): on a busy machine 1.5 s was not
        # always enough for the last reads, and the count came out short of what was fed
        deadline = time.monotonic() + 10

        def close_when_read() -> None:
            window.drain()
            if (feeder is None or window.session.stats.bytes_in >= fed[0]
                    or time.monotonic() > deadline):
                QTimer.singleShot(1500, close)
            else:
                QTimer.singleShot(100, close_when_read)
        close_when_read()

    def close() -> None:
        window.close_port()
        QTimer.singleShot(300, app.quit)

    QTimer.singleShot(int(seconds * 1000), finish)
    app.exec()
    window.drain()
    s = window.session.stats
    lengths = {"uplink": 24, "recharge": 8, "ultrasonic": 19}
    accounted = sum(lengths[k] * n for k, n in s.frames_by_type.items()) + s.stray_bytes
    print(json.dumps({"fed": fed[0] if feeder is not None else None, "bytes_in": s.bytes_in,
                      "accounted": accounted, "frames": s.frames, "bad": s.bad_checksum,
                      "stray": s.stray_bytes, "rows": len(window.receive_pane.view.rows),
                      "caught": sum(boundary.failures.values())}), flush=True)
    window.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
