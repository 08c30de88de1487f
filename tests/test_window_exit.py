"""The window closes cleanly, every time: 50 real window processes (offscreen), opened on the
simulator and on a pty with frames flowing, closed, and each must exit with status 0 (it
segfaulted 1 run in 20-30, 1 in 6 under load: pyqtgraph imported on a helper thread made
shiboken types while the GUI thread read shiboken's type map, and at exit while the
interpreter finalized) and, on the pty, leave the stop frame last on the wire.  The crash was
mostly at process exit, so each run is a process of its own; two run at a time.  The window
is closed at two moments: as soon as it drives (before pyqtgraph is imported: the prewarm
timer is still pending), and in a fifth of the runs after pyqtgraph has been imported.  About
a minute on a quiet 2-core machine (1.3-2.3 s of CPU a run)."""
from __future__ import annotations

import os
import select
import subprocess
import sys
import textwrap
import threading
from concurrent.futures import ThreadPoolExecutor

import pytest
from peers import PtyPeer
from wire import MANUAL_UPLINK, STOP_COMMAND, command

posix_only = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")
RUNS = 50
AT_ONCE = 2
LATE_EVERY = 5  # a fifth of the runs wait for the import (a second of CPU each)
DRIVING = command(vx=200)

# argv: port, moment.  Prints the moment it closed at, then exits with run_window's status.
WINDOW = textwrap.dedent("""
    import sys
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication
    from assistant.app import run_window
    from assistant.ui.main_window import MainWindow

    port, moment = sys.argv[1], sys.argv[2]
    app = QApplication(sys.argv[:1])
    state = {"driving": False}

    def look():
        w = next((w for w in QApplication.topLevelWidgets() if isinstance(w, MainWindow)), None)
        if w is None or w.session.stats.frames < 3:
            return
        if not state["driving"]:
            w.controller.set_command(vx=0.2)  # as the drive panel would: the zero must follow
            state["driving"] = True
            return
        if w.controller.link is None or w.controller.link.frames_sent < 2:
            return
        imported = "pyqtgraph" in sys.modules
        if moment == "early" or imported:
            print("closed", "late" if imported else "early", flush=True)
            timer.stop()
            w.close()
            app.quit()

    timer = QTimer(interval=5)
    timer.timeout.connect(look)
    timer.start()
    raise SystemExit(run_window(port))
""")


class Chassis:
    """The far end of a pty: uplink frames every 50 ms, and everything the window wrote."""

    def __init__(self) -> None:
        self.peer = PtyPeer()
        self.received = bytearray()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="test chassis", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        master = self.peer.master
        os.set_blocking(master, False)
        while not self._stop.is_set():
            try:
                os.write(master, MANUAL_UPLINK)
            except OSError:
                pass  # nobody reads and the pty is full: a frame lost, as on a wire
            while select.select([master], [], [], 0.05)[0]:
                try:
                    chunk = os.read(master, 4096)
                except (BlockingIOError, OSError):
                    break
                self.received += chunk

    def close(self) -> bytes:
        self._stop.set()
        self._thread.join()
        self.peer.close()
        return bytes(self.received)


def _open_and_close(i: int, tmp_path) -> str:
    """One window process: "closed early" or "closed late", else what went wrong."""
    on_pty, moment = i % 2 == 1, "late" if i % LATE_EVERY == LATE_EVERY - 1 else "early"
    chassis = Chassis() if on_pty else None
    home = tmp_path / f"run{i}"
    home.mkdir()
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", HOME=str(home),
               XDG_CONFIG_HOME=str(home), WHEELTEC_ASSISTANT_LOG_DIR=str(home / "logs"))
    port = chassis.peer.path if on_pty else "sim://diff"
    try:
        proc = subprocess.run([sys.executable, "-c", WINDOW, port, moment], capture_output=True,
                              text=True, timeout=90, env=env)
    finally:
        wire = chassis.close() if chassis is not None else b""
    where = f"run {i} on {port}, closed {moment}"
    if proc.returncode != 0:
        return f"{where}: exit status {proc.returncode}; stderr ends {proc.stderr[-600:]!r}"
    closed = [line.split()[1] for line in proc.stdout.splitlines() if line.startswith("closed ")]
    if not closed:
        return f"{where}: it never closed; stdout {proc.stdout!r}"
    if on_pty and not (DRIVING in wire and wire.endswith(STOP_COMMAND)):
        return f"{where}: the wire does not end with the stop frame: ...{wire[-33:].hex(' ')}"
    return "closed " + closed[0]


@posix_only
@pytest.mark.timeout(1200)  # a minute on a quiet machine; over 300 s (the default) at load 12
def test_the_window_opens_and_closes_fifty_times_without_a_crash_and_leaves_zero_last(tmp_path):
    with ThreadPoolExecutor(max_workers=AT_ONCE) as pool:
        results = list(pool.map(lambda i: _open_and_close(i, tmp_path), range(RUNS)))
    failures = [r for r in results if not r.startswith("closed ")]
    assert not failures, "\n".join(failures)
    # both moments were met, not only aimed at
    assert results.count("closed late") >= RUNS // LATE_EVERY and "closed early" in results, \
        results
